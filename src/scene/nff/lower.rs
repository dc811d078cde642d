//! From an [`Nff`] as read to the [`Scene`] snell renders: SPD light levels, NFF
//! materials as spectra, shapes as primitives, and the BVH.

use super::{Nff, Object, Surface};
use crate::geometry::{Cone, Geometry, Primitive, Sphere, Transform};
use crate::ior::Ior;
use crate::scene::{Falloff, Light, LightShape, Material, Scene, SceneError, SceneParts};
use crate::spectrum::{Spectrum, rgb_illuminant, rgb_reflectance};
use glam::Vec3A;
use std::collections::HashMap;
use std::path::Path;

/// The scene snell renders from an NFF file.
pub(super) fn lower(nff: Nff, path: &Path) -> Result<Scene, SceneError> {
    let level = nff.light_level();
    let lights: Vec<Light> = nff
        .lights
        .iter()
        .map(|l| Light {
            shape: LightShape::Point { position: l.position },
            intensity: rgb_illuminant(l.rgb).scaled(level),
            specular: None,
            ambient: Spectrum::ZERO,
            falloff: Falloff::NONE,
        })
        .collect();
    let ambient = if lights.is_empty() {
        Spectrum::ZERO
    } else {
        rgb_illuminant([1.0; 3]).scaled(level)
    };
    // A surface repeated (the SPD's lattice writes an `f` line before each of its
    // 8,281 primitives, of four kinds) reuses the first one's spectra: the same
    // values, shared, and upsampled from RGB once.
    let mut seen: HashMap<[u32; 8], Material> = HashMap::new();
    let materials = nff
        .surfaces
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let key = [s.rgb[0], s.rgb[1], s.rgb[2], s.kd, s.ks, s.shine, s.t, s.ior].map(f32::to_bits);
            Material {
                name: format!("surface{i}"),
                ..seen.entry(key).or_insert_with(|| material(s)).clone()
            }
        })
        .collect();
    let background = if nff.background == [0.0; 3] {
        Spectrum::ZERO
    } else {
        rgb_illuminant(nff.background)
    };

    let mut geometry = Geometry::default();
    let mut skipped = nff.skipped;
    let mut objects = Vec::new();
    for (i, object) in nff.objects.iter().enumerate() {
        geometry.begin_object();
        objects.push(format!("{}{i}", object.kind()));
        match object {
            Object::Sphere {
                center,
                radius,
                material,
            } => {
                let s = Sphere::new(*center, radius.abs(), *material, &Transform::IDENTITY);
                geometry
                    .prims
                    .push(Primitive::Sphere(if *radius < 0.0 { s.inside_only() } else { s }));
            }
            Object::Cone {
                base,
                r_base,
                apex,
                r_apex,
                material,
            } => {
                let inside = *r_base < 0.0 || *r_apex < 0.0;
                if let Some(c) = Cone::new(*base, r_base.abs(), *apex, r_apex.abs(), inside, *material) {
                    geometry.prims.push(Primitive::Cone(Box::new(c)));
                }
            }
            Object::Polygon {
                vertices,
                normals,
                triangles,
                material,
            } => {
                for &[a, b, c] in triangles {
                    let ns = normals
                        .as_ref()
                        .map(|n| [n[a], n[b], n[c]].map(|n| n.normalize_or_zero()))
                        .filter(|n| n.iter().all(|v| *v != Vec3A::ZERO));
                    if geometry
                        .add_triangle([vertices[a], vertices[b], vertices[c]], *material, ns)
                        .is_err()
                    {
                        skipped += 1;
                    }
                }
            }
        }
    }

    let mut warnings = Vec::new();
    if skipped > 0 {
        warnings.push(format!(
            "{}: skipped {skipped} polygons or triangles with no area",
            path.display()
        ));
    }
    Scene::assemble(
        path,
        SceneParts {
            camera: nff.camera,
            lights,
            materials,
            background,
            ambient,
            geometry,
            objects,
            render: Default::default(),
            inputs: Vec::new(),
            warnings,
        },
    )
}

fn material(s: &Surface) -> Material {
    let diffuse = if s.kd == 0.0 {
        Spectrum::ZERO
    } else if s.rgb[0] == s.rgb[1] && s.rgb[1] == s.rgb[2] {
        Spectrum::Constant(s.rgb[0].min(1.0) * s.kd)
    } else {
        rgb_reflectance(s.rgb).scaled(s.kd)
    };
    Material {
        name: String::new(),
        emission: Spectrum::ZERO,
        ambient: diffuse.clone(),
        diffuse,
        specular: Spectrum::Constant(s.ks),
        exponent: s.shine,
        transmission: Spectrum::Constant(s.t),
        ior: Ior::Constant(if s.t > 0.0 { s.ior } else { 1.0 }),
        two_sided: s.t == 0.0,
        absorption: Spectrum::ZERO,
        priority: 0,
        textures: Default::default(),
    }
}

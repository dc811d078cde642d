//! The parts of a `.ray` file that become the scene's by themselves: its camera (or
//! one that frames the scene), its lights and its materials, as spectra.

use super::parse::*;
use crate::ior::Ior;
use crate::scene::{Camera, Falloff, Light, LightShape, Material};
use crate::spectrum::{Spectrum, rgb_illuminant, rgb_reflectance};
use crate::texture::Texture;
use glam::{DVec3, Vec3A};
use std::sync::Arc;

/// The camera of a sub-file: every number zero.
pub(super) fn is_placeholder(c: &RayCamera) -> bool {
    c.forward == DVec3::ZERO && c.up == DVec3::ZERO && c.fov == 0.0
}

/// A camera on +z that sees the whole box, looking at its centre (the course's
/// 0.523-radian field of view).
pub(super) fn framing_camera(bounds: Option<(Vec3A, Vec3A)>, width: u32, height: u32) -> Camera {
    let (lo, hi) = bounds.unwrap_or((Vec3A::splat(-1.0), Vec3A::ONE));
    let centre = (lo + hi) * 0.5;
    let radius = ((hi - lo).length() * 0.5).max(f32::MIN_POSITIVE * 1e6);
    let fov = 30.0f32;
    let distance = radius / (fov.to_radians() * 0.5).sin() * 1.1;
    let position = centre + Vec3A::new(0.0, 0.3, 1.0).normalize() * distance;
    Camera::new(position, centre, Vec3A::Y, fov, width, height).unwrap_or_else(|| {
        Camera::new(Vec3A::Z * 5.0, Vec3A::ZERO, Vec3A::Y, fov, width, height).expect("a fixed camera")
    })
}

/// A white directional light shining along the camera's view.
pub(super) fn headlight(camera: &Camera) -> Light {
    Light {
        shape: LightShape::Directional {
            to_light: -camera.forward(),
        },
        intensity: rgb_illuminant([1.0; 3]),
        specular: None,
        ambient: Spectrum::ZERO,
        falloff: Falloff::NONE,
    }
}

pub(super) fn light(l: &RayLight) -> Result<Light, String> {
    let unit = |v: DVec3, what: &str| {
        v.try_normalize()
            .map(|v| v.as_vec3a())
            .ok_or_else(|| format!("the light's {what} must not be zero"))
    };
    let falloff = match l.attenuation {
        None => Falloff::NONE,
        Some([ca, la, qa]) => {
            if ca + la + qa <= 0.0 {
                return Err(
                    "the light's attenuation (ca, la, qa) is all zero: 1 / (ca + la d + qa d²) needs one above 0"
                        .into(),
                );
            }
            Falloff::Classic {
                constant: ca as f32,
                linear: la as f32,
                quadratic: qa as f32,
            }
        }
    };
    let shape = match &l.kind {
        LightKind::Directional { direction } => LightShape::Directional {
            to_light: -unit(*direction, "direction")?,
        },
        LightKind::Point { position } => LightShape::Point {
            position: position.as_vec3a(),
        },
        LightKind::Spot {
            position,
            direction,
            cutoff,
            dropoff,
        } => LightShape::Spot {
            position: position.as_vec3a(),
            axis: unit(*direction, "direction")?,
            cos_cutoff: (cutoff.min(std::f64::consts::PI) as f32).cos(),
            dropoff: *dropoff as f32,
        },
        LightKind::Sphere { position, radius } => LightShape::Sphere {
            center: position.as_vec3a(),
            radius: *radius as f32,
        },
    };
    let colour = |rgb: [f32; 3]| {
        if rgb == [0.0; 3] {
            Spectrum::ZERO
        } else {
            rgb_illuminant(rgb)
        }
    };
    // A light whose specular colour is its diffuse one (every V2 light) needs no
    // second spectrum.
    let specular = (l.specular != l.diffuse).then(|| colour(l.specular));
    Ok(Light {
        shape,
        intensity: colour(l.diffuse),
        specular,
        ambient: colour(l.ambient),
        falloff,
    })
}

/// A `.ray` material as spectra: E emits, A, D, S, T are reflectances, and a
/// texture multiplies A and D.
pub(super) fn material(m: &RayMaterial, texture: Option<Arc<Texture>>) -> Material {
    let refl = |rgb: [f32; 3]| {
        if rgb == [0.0; 3] {
            Spectrum::ZERO
        } else if rgb[0] == rgb[1] && rgb[1] == rgb[2] {
            Spectrum::Constant(rgb[0].min(1.0))
        } else {
            rgb_reflectance(rgb)
        }
    };
    let transmission = refl(m.transparent);
    Material {
        name: String::new(),
        emission: if m.emissive == [0.0; 3] {
            Spectrum::ZERO
        } else {
            rgb_illuminant(m.emissive)
        },
        ambient: refl(m.ambient),
        diffuse: refl(m.diffuse),
        specular: refl(m.specular),
        exponent: m.exponent as f32,
        ior: Ior::Constant(if transmission.is_zero() { 1.0 } else { m.ior as f32 }),
        transmission,
        two_sided: false,
        absorption: Spectrum::ZERO,
        priority: 0,
        textures: [texture.clone(), texture, None, None],
    }
}

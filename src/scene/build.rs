//! From scene text to a validated [`Scene`]: parse the TOML, resolve every spectrum,
//! material reference, transform and mesh, and lower the shapes into primitives.

use super::file::*;
use super::{Camera, Falloff, Light, LightShape, Location, Material, Scene, SceneError, SceneParts};
use crate::geometry::{
    Block, Corners, Frustum, Geometry, ObjectSpace, Primitive, Solid, SolidShape, Sphere, Torus, Transform, load_obj,
};
use crate::ior::Ior;
use crate::spectrum::{Spectrum, illuminant, planck, rgb_illuminant, rgb_reflectance, rgb_unbounded};
use glam::{Affine3A, Mat3A, Vec3, Vec3A};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// What a spectrum describes decides how RGB is turned into a spectrum.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpectrumKind {
    /// K_A, K_D, K_S, K_T: RGB becomes a reflectance in [0, 1].
    Reflectance,
    /// Emission, light intensity, background: RGB scales D65, with no upper bound.
    Illuminant,
    /// Absorption σ_a per unit length: RGB becomes a spectrum with no upper bound.
    Coefficient,
}

/// Where errors point: the file, its text, and the folder for relative paths.
struct Ctx<'a> {
    text: &'a str,
    path: &'a Path,
    base: &'a Path,
    /// Every file read on the way (meshes, spectrum tables, textures).
    inputs: std::cell::RefCell<Vec<PathBuf>>,
    textures: std::cell::RefCell<crate::texture::TextureCache>,
}

impl Ctx<'_> {
    fn at(&self, span: std::ops::Range<usize>) -> Location {
        Location::of_offset(self.text, span.start)
    }

    fn invalid(&self, span: std::ops::Range<usize>, message: impl Into<String>) -> SceneError {
        SceneError::Invalid {
            path: self.path.to_owned(),
            at: self.at(span),
            message: message.into(),
        }
    }

    /// The path of a file the scene names, recorded as one of its inputs.
    fn resolve(&self, relative: &str) -> PathBuf {
        let path = self.base.join(relative);
        self.inputs.borrow_mut().push(path.clone());
        path
    }
}

pub(super) fn build(text: &str, path: &Path, base: &Path) -> Result<Scene, SceneError> {
    let ctx = Ctx {
        text,
        path,
        base,
        inputs: Default::default(),
        textures: Default::default(),
    };
    // Parse and type-check the file
    let file: SceneFile = toml::from_str(text).map_err(|e| SceneError::Syntax {
        path: path.to_owned(),
        at: ctx.at(e.span().unwrap_or(0..0)),
        message: e.message().trim_end().to_owned(),
    })?;

    // Materials, by name
    let mut names = HashMap::new();
    let mut materials = Vec::new();
    for (name, def) in &file.materials {
        names.insert(name.clone(), materials.len() as u32);
        let mut m =
            material(&ctx, def.get_ref()).map_err(|m| ctx.invalid(def.span(), format!("material `{name}`: {m}")))?;
        m.name = name.clone();
        m.textures = textures(&ctx, name, def.get_ref())?;
        materials.push(m);
    }

    // Lights
    let mut lights = Vec::new();
    for def in &file.lights {
        lights.push(light(&ctx, def.get_ref()).map_err(|m| ctx.invalid(def.span(), m))?);
    }

    // Shapes, lowered into primitives
    let shapes = Shapes {
        names: &names,
        prototypes: &file.prototypes,
        built: Default::default(),
        building: Default::default(),
    };
    let mut geometry = Geometry::default();
    let mut objects = Vec::new();
    for (i, def) in file.shapes.iter().enumerate() {
        geometry.begin_object();
        objects.push(
            def.get_ref()
                .name
                .clone()
                .unwrap_or_else(|| def.get_ref().kind.default_name(i)),
        );
        let first = geometry.prims.len();
        shape(&ctx, def, &shapes, &mut geometry)?;
        geometry
            .check_extent_of(first..geometry.prims.len())
            .map_err(|m| ctx.invalid(def.span(), m))?;
    }

    // Camera
    let cam = &file.camera;
    let (width, height) = cam.resolution.map_or((640, 480), |[w, h]| (w.0, h.0));
    let position = vec3(&cam.position);
    let camera = Camera::new(
        position,
        vec3(&cam.look_at),
        cam.up.as_ref().map_or(Vec3A::Y, vec3),
        cam.fov.map_or(45.0, |f| f.0) as f32,
        width,
        height,
    )
    .ok_or_else(|| SceneError::Scene {
        path: path.to_owned(),
        message:
            "camera: look_at must differ from position, up must not be parallel to the view, fov must be in (0, 180)"
                .into(),
    })?;

    let background = match &file.background {
        Some(def) => spectrum(&ctx, def, SpectrumKind::Illuminant).map_err(|m| SceneError::Scene {
            path: path.to_owned(),
            message: format!("background: {m}"),
        })?,
        None => Spectrum::ZERO,
    };

    let ambient = Spectrum::sum(lights.iter().map(|l| &l.ambient));
    Scene::assemble(
        path,
        SceneParts {
            camera,
            lights,
            materials,
            background,
            ambient,
            geometry,
            objects,
            render: file.render,
            inputs: ctx.inputs.take(),
            warnings: Vec::new(),
        },
    )
}

/// One spectrum written as in a scene file (`0.5`, `{ rgb = [1, 0, 0] }`, …), for
/// tools that probe the colour pipeline. Paths are relative to `base`.
pub fn parse_spectrum(text: &str, kind: SpectrumKind, base: &Path) -> Result<Spectrum, String> {
    #[derive(serde::Deserialize)]
    struct One {
        s: SpectrumDef,
    }
    let one: One = toml::from_str(&format!("s = {text}")).map_err(|e| format!("`{text}`: {}", e.message()))?;
    let ctx = Ctx {
        text,
        path: Path::new("<spectrum>"),
        base,
        inputs: Default::default(),
        textures: Default::default(),
    };
    spectrum(&ctx, &one.s, kind)
}

fn vec3(v: &Vec3Def) -> Vec3A {
    Vec3A::new(v[0].0 as f32, v[1].0 as f32, v[2].0 as f32)
}

fn spectrum(ctx: &Ctx, def: &SpectrumDef, kind: SpectrumKind) -> Result<Spectrum, String> {
    let s = spectrum_unchecked(ctx, def, kind)?;
    if !s.max_value().is_finite() {
        return Err("this spectrum overflows single precision (its values times its scale pass 3.4e38)".into());
    }
    Ok(s)
}

fn spectrum_unchecked(ctx: &Ctx, def: &SpectrumDef, kind: SpectrumKind) -> Result<Spectrum, String> {
    let f32s = |rgb: &[f64; 3]| rgb.map(|c| c as f32);
    Ok(match def {
        SpectrumDef::Constant(c) => Spectrum::Constant(*c as f32),
        SpectrumDef::Rgb(rgb) => match kind {
            SpectrumKind::Reflectance => rgb_reflectance(f32s(rgb)),
            SpectrumKind::Illuminant => rgb_illuminant(f32s(rgb)),
            SpectrumKind::Coefficient => rgb_unbounded(f32s(rgb)),
        },
        SpectrumDef::Illuminant { name, scale } => illuminant(*name).scaled(*scale as f32),
        SpectrumDef::Blackbody { kelvin, scale } => {
            let s = Spectrum::from_fn(|l| planck(l, *kelvin));
            s.scaled((*scale / s.luminance()) as f32)
        }
        SpectrumDef::Samples { samples, scale } => Spectrum::from_samples(samples).scaled(*scale as f32),
        SpectrumDef::File { path, scale } => {
            Spectrum::from_samples(&read_spectrum_csv(&ctx.resolve(path))?).scaled(*scale as f32)
        }
    })
}

/// A spectrum CSV file (see [`parse_spectrum_csv`]).
fn read_spectrum_csv(path: &Path) -> Result<Vec<(f64, f64)>, String> {
    let text = crate::input::read_text(path, crate::input::MAX_TABLE_BYTES, "a spectrum table")
        .map_err(|e| format!("cannot read spectrum file: {e}"))?;
    parse_spectrum_csv(&text, path)
}

/// A spectrum CSV: `nm,value` rows, `#` comments and blank lines skipped. The first
/// row may be a header, if every field of it starts with a letter (`nm,value`,
/// `wavelength,S`); any other row that is not two numbers is an error at its line
/// and column. Values must be finite in f32, the type they are used in.
pub fn parse_spectrum_csv(text: &str, path: &Path) -> Result<Vec<(f64, f64)>, String> {
    let mut samples = Vec::new();
    let mut first = true;
    for (i, line) in text.lines().enumerate() {
        let trimmed = line.trim();
        if trimmed.is_empty() || trimmed.starts_with('#') {
            continue;
        }
        let header = first
            && trimmed
                .split(',')
                .all(|f| f.trim().starts_with(|c: char| c.is_alphabetic()));
        first = false;
        if header {
            continue;
        }
        let at = |field: &str| {
            let col = field.as_ptr() as usize - line.as_ptr() as usize;
            format!("{}:{}:{}", path.display(), i + 1, line[..col].chars().count() + 1)
        };
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != 2 {
            return Err(format!(
                "{}: expected two fields, `nm,value`, found {}",
                at(fields[0]),
                fields.len()
            ));
        }
        let number = |f: &str, what: &str, ok: fn(f64) -> bool| -> Result<f64, String> {
            match f.parse::<f64>() {
                Ok(v) if v.is_finite() && v.abs() <= f32::MAX as f64 && ok(v) => Ok(v),
                _ => Err(format!("{}: expected {what}, found `{f}`", at(f))),
            }
        };
        let nm = number(fields[0], "a wavelength in nm, a finite number", |_| true)?;
        let v = number(fields[1], "a finite value at least 0", |v| v >= 0.0)?;
        samples.push((nm, v));
    }
    check_samples(&samples, "spectrum file").map_err(|m| format!("{}: {m}", path.display()))?;
    Ok(samples)
}

fn texture(ctx: &Ctx, def: &TextureDef) -> Result<std::sync::Arc<crate::texture::Texture>, String> {
    Ok(match def {
        TextureDef::File(name) => ctx.textures.borrow_mut().image(&ctx.resolve(name))?,
        TextureDef::Checker(c) => std::sync::Arc::new(crate::texture::Texture::Checker {
            squares: glam::Vec2::new(c.checker[0].0 as f32, c.checker[1].0 as f32),
            even: c.even.map(|v| v.0 as f32),
            odd: c.odd.map(|v| v.0 as f32),
        }),
    })
}

/// A material's textures, for K_A, K_D, K_S and K_T, each error at its key.
fn textures(
    ctx: &Ctx,
    name: &str,
    def: &MaterialDef,
) -> Result<[Option<std::sync::Arc<crate::texture::Texture>>; 4], SceneError> {
    let mut out: [Option<std::sync::Arc<crate::texture::Texture>>; 4] = Default::default();
    let keys = [
        ("ambient_texture", &def.ambient_texture),
        ("diffuse_texture", &def.diffuse_texture),
        ("specular_texture", &def.specular_texture),
        ("transmission_texture", &def.transmission_texture),
    ];
    for (slot, (key, t)) in keys.into_iter().enumerate() {
        if let Some(t) = t {
            out[slot] = Some(
                texture(ctx, t.get_ref())
                    .map_err(|m| ctx.invalid(t.span(), format!("material `{name}`: {key}: {m}")))?,
            );
        }
    }
    Ok(out)
}

fn material(ctx: &Ctx, def: &MaterialDef) -> Result<Material, String> {
    let textured = [
        &def.ambient_texture,
        &def.diffuse_texture,
        &def.specular_texture,
        &def.transmission_texture,
    ]
    .map(Option::is_some);
    // A texture with no reflectance to multiply multiplies 1.
    let refl = |d: &Option<SpectrumDef>, what: &str, slot: usize| match d {
        Some(d) => spectrum(ctx, d, SpectrumKind::Reflectance).map_err(|m| format!("{what}: {m}")),
        None if textured[slot] => Ok(Spectrum::Constant(1.0)),
        None => Ok(Spectrum::ZERO),
    };
    Ok(Material {
        name: String::new(),
        emission: match &def.emission {
            Some(d) => spectrum(ctx, d, SpectrumKind::Illuminant).map_err(|m| format!("emission: {m}"))?,
            None => Spectrum::ZERO,
        },
        ambient: refl(&def.ambient, "ambient", 0)?,
        diffuse: refl(&def.diffuse, "diffuse", 1)?,
        specular: refl(&def.specular, "specular", 2)?,
        exponent: def.exponent.map_or(1.0, |e| e.0) as f32,
        transmission: refl(&def.transmission, "transmission", 3)?,
        ior: def.ior.as_ref().map_or(Ior::Constant(1.0), |i| i.0.clone()),
        two_sided: false,
        absorption: absorption(ctx, def)?,
        priority: def.priority.unwrap_or(0),
        textures: Default::default(),
    })
}

/// σ_a, given directly or as the transmittance T seen through a distance d:
/// σ_a = −ln T / d.
fn absorption(ctx: &Ctx, def: &MaterialDef) -> Result<Spectrum, String> {
    match (&def.absorption, &def.transmittance, def.transmittance_distance) {
        (None, None, None) => Ok(Spectrum::ZERO),
        (Some(a), None, None) => spectrum(ctx, a, SpectrumKind::Coefficient).map_err(|m| format!("absorption: {m}")),
        (None, Some(t), Some(d)) => {
            let t = spectrum(ctx, t, SpectrumKind::Reflectance).map_err(|m| format!("transmittance: {m}"))?;
            if t.min_value() <= 0.0 || t.max_value() > 1.0 {
                return Err(format!(
                    "transmittance must lie in (0, 1] at every wavelength, found {} to {}",
                    t.min_value(),
                    t.max_value()
                ));
            }
            let d = d.0;
            Ok(Spectrum::from_fn(|l| -(t.eval(l as f32) as f64).ln() / d))
        }
        (None, Some(_), None) | (None, None, Some(_)) => {
            Err("transmittance and transmittance_distance go together".into())
        }
        _ => Err("give absorption, or transmittance with transmittance_distance, not both".into()),
    }
}

fn light(ctx: &Ctx, def: &LightDef) -> Result<Light, String> {
    let need = |v: &Option<Vec3Def>, key: &str| {
        v.as_ref()
            .map(vec3)
            .ok_or_else(|| format!("a {:?} light needs `{key}`", def.kind).to_lowercase())
    };
    let unit = |v: Vec3A, key: &str| {
        v.try_normalize()
            .ok_or_else(|| format!("light `{key}` must not be zero"))
    };
    let shape = match def.kind {
        LightKind::Point => LightShape::Point {
            position: need(&def.position, "position")?,
        },
        LightKind::Directional => LightShape::Directional {
            to_light: -unit(need(&def.direction, "direction")?, "direction")?,
        },
        LightKind::Sphere => LightShape::Sphere {
            center: need(&def.position, "position")?,
            radius: def.radius.ok_or("a sphere light needs `radius`")?.0 as f32,
        },
        LightKind::Rectangle => {
            let [u, v] = def
                .edges
                .as_ref()
                .ok_or("a rectangle light needs `edges`, its two edge vectors")?;
            let (u, v) = (vec3(u), vec3(v));
            let normal = crate::geometry::unit(u.cross(v))
                .ok_or("a rectangle light's two edges must be non-zero and not parallel")?;
            LightShape::Rectangle {
                center: need(&def.position, "position")?,
                u,
                v,
                normal,
            }
        }
        LightKind::Spot => {
            let cutoff = def.cutoff.ok_or("a spot light needs `cutoff` (degrees)")?.0;
            if cutoff > 180.0 {
                return Err(format!(
                    "spot `cutoff` is a half-angle in degrees, at most 180; found {cutoff}"
                ));
            }
            LightShape::Spot {
                position: need(&def.position, "position")?,
                axis: unit(need(&def.direction, "direction")?, "direction")?,
                cos_cutoff: (cutoff.to_radians() as f32).cos(),
                dropoff: def.dropoff.map_or(0.0, |d| d.0) as f32,
            }
        }
    };
    let falloff = match &def.falloff {
        None | Some(FalloffDef::Named(FalloffName::InverseSquare)) => Falloff::InverseSquare,
        Some(FalloffDef::Named(FalloffName::None)) => Falloff::NONE,
        Some(FalloffDef::Classic(c)) => {
            let get = |v: &Option<NonNegative>| v.map_or(0.0, |x| x.0) as f32;
            let f = Falloff::Classic {
                constant: get(&c.constant),
                linear: get(&c.linear),
                quadratic: get(&c.quadratic),
            };
            if let Falloff::Classic {
                constant: 0.0,
                linear: 0.0,
                quadratic: 0.0,
            } = f
            {
                return Err("falloff needs at least one of constant, linear, quadratic above 0".into());
            }
            f
        }
    };
    Ok(Light {
        shape,
        intensity: spectrum(ctx, &def.intensity, SpectrumKind::Illuminant).map_err(|m| format!("intensity: {m}"))?,
        specular: None,
        ambient: match &def.ambient {
            Some(a) => spectrum(ctx, a, SpectrumKind::Illuminant).map_err(|m| format!("ambient: {m}"))?,
            None => Spectrum::ZERO,
        },
        falloff,
    })
}

fn transform(def: &Option<TransformDef>) -> Result<Transform, String> {
    let Some(def) = def else {
        return Ok(Transform::IDENTITY);
    };
    let m = if let Some(rows) = &def.matrix {
        if def.scale.is_some() || def.rotate.is_some() || def.translate.is_some() {
            return Err("transform: `matrix` can not be combined with scale, rotate or translate".into());
        }
        let r = |i: usize, j: usize| rows[i][j].0 as f32;
        Affine3A {
            matrix3: Mat3A::from_cols(
                Vec3A::new(r(0, 0), r(1, 0), r(2, 0)),
                Vec3A::new(r(0, 1), r(1, 1), r(2, 1)),
                Vec3A::new(r(0, 2), r(1, 2), r(2, 2)),
            ),
            translation: Vec3A::new(r(0, 3), r(1, 3), r(2, 3)),
        }
    } else {
        let scale = match &def.scale {
            None => Vec3::ONE,
            Some(ScaleDef::Uniform(s)) => Vec3::splat(s.0 as f32),
            Some(ScaleDef::Axes(a)) => Vec3::new(a[0].0 as f32, a[1].0 as f32, a[2].0 as f32),
        };
        let rotation = match &def.rotate {
            None => glam::Quat::IDENTITY,
            Some(r) => {
                let axis = Vec3::from(vec3(&r.axis))
                    .try_normalize()
                    .ok_or("transform: rotation axis must not be zero")?;
                glam::Quat::from_axis_angle(axis, (r.degrees.0 as f32).to_radians())
            }
        };
        let translation = def.translate.as_ref().map_or(Vec3::ZERO, |t| Vec3::from(vec3(t)));
        Affine3A::from_scale_rotation_translation(scale, rotation, translation)
    };
    Transform::new(m).ok_or_else(|| "transform: the matrix is singular".into())
}

/// Prototypes placing prototypes deeper than this are refused (each level is a
/// frame of the lowering's recursion).
const MAX_PROTOTYPE_NESTING: usize = 64;

/// What lowering a shape needs besides the shape: material names, and the
/// prototypes that instances place, each built into its BVH once.
struct Shapes<'a> {
    names: &'a HashMap<String, u32>,
    prototypes: &'a std::collections::BTreeMap<String, toml::Spanned<PrototypeDef>>,
    built: std::cell::RefCell<HashMap<String, std::sync::Arc<crate::accel::Accel>>>,
    /// The prototypes being built, to refuse one that contains itself.
    building: std::cell::RefCell<Vec<String>>,
}

impl Shapes<'_> {
    /// The BVH of prototype `name`, built on first use.
    fn prototype(
        &self,
        ctx: &Ctx,
        name: &toml::Spanned<String>,
    ) -> Result<std::sync::Arc<crate::accel::Accel>, SceneError> {
        let key = name.get_ref();
        if let Some(a) = self.built.borrow().get(key) {
            return Ok(a.clone());
        }
        let def = self.prototypes.get(key).ok_or_else(|| {
            let known: Vec<&str> = self.prototypes.keys().map(String::as_str).collect();
            ctx.invalid(
                name.span(),
                format!(
                    "unknown prototype `{key}`; the file defines: {}",
                    if known.is_empty() {
                        "none".to_string()
                    } else {
                        known.join(", ")
                    }
                ),
            )
        })?;
        if self.building.borrow().contains(key) {
            return Err(ctx.invalid(name.span(), format!("prototype `{key}` contains itself")));
        }
        if self.building.borrow().len() >= MAX_PROTOTYPE_NESTING {
            return Err(ctx.invalid(
                name.span(),
                format!(
                    "prototypes nest deeper than {MAX_PROTOTYPE_NESTING} (an instance of a prototype of an instance …)"
                ),
            ));
        }
        self.building.borrow_mut().push(key.clone());
        let mut geometry = Geometry::default();
        for shape_def in &def.get_ref().shapes {
            shape(ctx, shape_def, self, &mut geometry)?;
        }
        self.building.borrow_mut().pop();
        if geometry.prims.is_empty() {
            return Err(ctx.invalid(def.span(), format!("prototype `{key}` has no shapes")));
        }
        let accel = std::sync::Arc::new(crate::accel::Accel::build(geometry));
        self.built.borrow_mut().insert(key.clone(), accel.clone());
        Ok(accel)
    }
}

fn shape(ctx: &Ctx, def: &toml::Spanned<ShapeDef>, shapes: &Shapes, out: &mut Geometry) -> Result<(), SceneError> {
    let names = shapes.names;
    let span = def.span();
    let s = def.get_ref();
    let kind = format!("{:?}", s.kind).to_lowercase();
    let tf = transform(&s.transform).map_err(|m| ctx.invalid(span.clone(), m))?;
    let missing = |key: &str| ctx.invalid(span.clone(), format!("a {kind} needs `{key}`"));
    if s.kind == ShapeKind::Instance {
        let name = s.prototype.as_ref().ok_or_else(|| missing("prototype"))?;
        if s.material.is_some() {
            return Err(ctx.invalid(
                span,
                "an instance takes its materials from its prototype's shapes: remove `material`",
            ));
        }
        let accel = shapes.prototype(ctx, name)?;
        let space = ObjectSpace::from_transform(&tf);
        if let Some(i) = crate::accel::Instance::new(accel, space) {
            out.prims.push(Primitive::Instance(Box::new(i)));
        }
        return Ok(());
    }
    let material = s.material.as_ref().ok_or_else(|| missing("material"))?;
    let material = *names.get(material.get_ref()).ok_or_else(|| {
        let mut known: Vec<&str> = names.keys().map(String::as_str).collect();
        known.sort();
        ctx.invalid(
            material.span(),
            format!(
                "unknown material `{}`; the file defines: {}",
                material.get_ref(),
                known.join(", ")
            ),
        )
    })?;
    let vertices = |n: usize| -> Result<Vec<Vec3A>, SceneError> {
        let v = s.vertices.as_ref().ok_or_else(|| missing("vertices"))?;
        if v.len() != n {
            return Err(ctx.invalid(span.clone(), format!("a {kind} needs {n} vertices, found {}", v.len())));
        }
        Ok(v.iter().map(|p| tf.point(vec3(p))).collect())
    };
    // A solid's object space: the transform after moving it to its centre.
    let solid = |shape: SolidShape| -> Result<Primitive, SceneError> {
        let c = s.center.as_ref().map(vec3).ok_or_else(|| missing("center"))?;
        let space = ObjectSpace::from_transform(&tf);
        let space = ObjectSpace::new(space.matrix() * glam::DAffine3::from_translation(c.as_dvec3()))
            .ok_or_else(|| ctx.invalid(span.clone(), "the transform is singular"))?;
        Ok(Primitive::Solid(Box::new(Solid::new(shape, space, material))))
    };
    let get = |v: Option<Positive>, key: &str| v.map(|v| v.0).ok_or_else(|| missing(key));
    match s.kind {
        ShapeKind::Instance => unreachable!("handled above"),
        ShapeKind::Box => {
            let size = s.size.ok_or_else(|| missing("size"))?;
            let half = glam::DVec3::new(size[0].0, size[1].0, size[2].0) * 0.5;
            out.prims.push(solid(SolidShape::Block(Block { half }))?);
        }
        ShapeKind::Cylinder | ShapeKind::Cone => {
            let (r, h) = (get(s.radius, "radius")?, get(s.height, "height")?);
            let f = if s.kind == ShapeKind::Cone {
                Frustum::cone(r, h)
            } else {
                Frustum::cylinder(r, h)
            };
            out.prims.push(solid(SolidShape::Frustum(f))?);
        }
        ShapeKind::Torus => {
            let (ring, tube) = (get(s.ring, "ring")?, get(s.tube, "tube")?);
            if tube >= ring {
                return Err(ctx.invalid(
                    span,
                    format!("a torus's `tube` ({tube}) must be smaller than its `ring` ({ring})"),
                ));
            }
            out.prims.push(solid(SolidShape::Torus(Torus { ring, tube }))?);
        }
        ShapeKind::Triangles => {
            let v = s.vertices.as_ref().ok_or_else(|| missing("vertices"))?;
            let indices = s.indices.as_ref().ok_or_else(|| missing("indices"))?;
            let count = |what: &str, n: Option<usize>| match n {
                Some(n) if n != v.len() => Err(ctx.invalid(
                    span.clone(),
                    format!("`{what}` has {n} entries; it needs one per vertex ({})", v.len()),
                )),
                _ => Ok(()),
            };
            count("normals", s.normals.as_ref().map(Vec::len))?;
            count("uvs", s.uvs.as_ref().map(Vec::len))?;
            let p: Vec<Vec3A> = v.iter().map(|p| tf.point(vec3(p))).collect();
            let n: Option<Vec<Vec3A>> = s
                .normals
                .as_ref()
                .map(|n| n.iter().map(|n| tf.normal(vec3(n))).collect());
            let uv: Option<Vec<glam::Vec2>> = s.uvs.as_ref().map(|u| {
                u.iter()
                    .map(|u| glam::Vec2::new(u[0].0 as f32, u[1].0 as f32))
                    .collect()
            });
            let mut added = 0;
            for (k, tri) in indices.get_ref().iter().enumerate() {
                if let Some(bad) = tri.iter().find(|&&i| i as usize >= v.len()) {
                    return Err(ctx.invalid(
                        indices.span(),
                        format!("triangle {k} names vertex {bad}; there are {} vertices", v.len()),
                    ));
                }
                let pick = |a: &Vec<Vec3A>| tri.map(|i| a[i as usize]);
                let corners = Corners {
                    normals: n.as_ref().map(pick).filter(|n| n.iter().all(|v| v.is_finite())),
                    uvs: uv.as_ref().map(|u| tri.map(|i| u[i as usize])),
                };
                added += out.add_triangle_with(pick(&p), material, corners).is_ok() as usize;
            }
            if added == 0 {
                return Err(ctx.invalid(indices.span(), "the triangles are all degenerate (or there are none)"));
            }
        }
        ShapeKind::Sphere => {
            let center = s.center.as_ref().map(vec3).ok_or_else(|| missing("center"))?;
            let radius = s.radius.ok_or_else(|| missing("radius"))?.0 as f32;
            out.prims
                .push(Primitive::Sphere(Sphere::new(center, radius, material, &tf)));
        }
        ShapeKind::Triangle => {
            let v = vertices(3)?;
            out.add_triangle([v[0], v[1], v[2]], material, None)
                .map_err(|m| ctx.invalid(span.clone(), m))?;
        }
        ShapeKind::Quad => {
            let v = vertices(4)?;
            // Judged on the quad scaled to unit size, so that the test means the same
            // at 1e-20 as at 1e20.
            let size = v.iter().map(|p| (*p - v[0]).abs().max_element()).fold(0.0, f32::max);
            let w: Vec<Vec3A> = v.iter().map(|p| (*p - v[0]) / size).collect();
            let n0 = w[1].cross(w[2]);
            let n1 = w[2].cross(w[3]);
            if !(size > 0.0 && size.is_finite())
                || n0.dot(n1) <= 0.0
                || w[3].dot(n0.normalize_or_zero()).abs() > 1e-4 * w[2].length()
            {
                return Err(ctx.invalid(
                    span,
                    "a quad's 4 vertices must be planar, convex and in order around it",
                ));
            }
            for t in [[v[0], v[1], v[2]], [v[0], v[2], v[3]]] {
                out.add_triangle(t, material, None)
                    .map_err(|m| ctx.invalid(span.clone(), m))?;
            }
        }
        ShapeKind::Mesh => {
            let file = s.file.as_ref().ok_or_else(|| missing("file"))?;
            let mesh_path = ctx.resolve(file.get_ref());
            let mesh = load_obj(&mesh_path).map_err(|source| SceneError::Mesh {
                path: ctx.path.to_owned(),
                at: ctx.at(file.span()),
                mesh: mesh_path.clone(),
                source: Box::new(source),
            })?;
            if mesh.triangles.is_empty() {
                return Err(ctx.invalid(file.span(), format!("mesh {} has no triangles", mesh_path.display())));
            }
            if out.add_mesh(&mesh, &tf, material, s.smooth.unwrap_or(true)) == 0 {
                return Err(ctx.invalid(
                    file.span(),
                    format!("mesh {} has only degenerate triangles", mesh_path.display()),
                ));
            }
        }
    }
    Ok(())
}

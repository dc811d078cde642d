//! The TOML scene file as it is written: typed serde structures that reject bad
//! values where they stand, so an error points at the offending line and column.
//! docs/scene-format.md documents every key; `scene::build` turns these into a
//! validated [`Scene`](super::Scene).

use crate::spectrum::Illuminant;
use serde::Deserialize;
use serde::de::{self, Deserializer, MapAccess, Visitor};
use std::collections::BTreeMap;
use std::fmt;
use toml::Spanned;

/// A number that is finite in f32, the type the renderer computes in (integers are
/// accepted too). NaN, infinities and values beyond ±3.4e38 are rejected.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Real(pub f64);

impl<'de> Deserialize<'de> for Real {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Real;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a finite number")
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Real, E> {
                Ok(Real(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Real, E> {
                Ok(Real(v as f64))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Real, E> {
                if !v.is_finite() {
                    Err(E::custom(format!("expected a finite number, found {v}")))
                } else if v.abs() > f32::MAX as f64 {
                    Err(E::custom(format!(
                        "{v:e} is beyond the largest single-precision number (3.4e38), the type snell computes in"
                    )))
                } else {
                    Ok(Real(v))
                }
            }
        }
        d.deserialize_any(V)
    }
}

macro_rules! bounded_real {
    ($name:ident, $test:expr, $what:literal) => {
        #[doc = concat!("A finite number that is ", $what, ".")]
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct $name(pub f64);
        impl<'de> Deserialize<'de> for $name {
            fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let Real(v) = Real::deserialize(d)?;
                let ok: fn(f64) -> bool = $test;
                if ok(v) {
                    Ok($name(v))
                } else {
                    Err(de::Error::custom(format!(
                        concat!("expected a number that is ", $what, ", found {}"),
                        v
                    )))
                }
            }
        }
    };
}
bounded_real!(Positive, |v| v > 0.0, "greater than 0");
bounded_real!(NonNegative, |v| v >= 0.0, "at least 0");
bounded_real!(
    FieldOfView,
    |v| v > 0.0 && v < 180.0,
    "greater than 0 and less than 180 (degrees)"
);

pub type Vec3Def = [Real; 3];

/// A number as a message shows it: in exponent form when it is very large or small.
pub fn short(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-5..1e16).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// The whole file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    #[serde(default)]
    pub render: crate::options::RenderOptions,
    pub camera: CameraDef,
    pub background: Option<SpectrumDef>,
    #[serde(default)]
    pub materials: BTreeMap<String, Spanned<MaterialDef>>,
    #[serde(default)]
    pub lights: Vec<Spanned<LightDef>>,
    #[serde(default)]
    pub shapes: Vec<Spanned<ShapeDef>>,
    /// Sub-scenes stored once and placed by `instance` shapes.
    #[serde(default)]
    pub prototypes: BTreeMap<String, Spanned<PrototypeDef>>,
}

/// `[prototypes.NAME]`: shapes stored once, placed by `{ type = "instance",
/// prototype = "NAME", transform = … }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PrototypeDef {
    pub shapes: Vec<Spanned<ShapeDef>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraDef {
    pub position: Vec3Def,
    pub look_at: Vec3Def,
    pub up: Option<Vec3Def>,
    /// Vertical field of view in degrees.
    pub fov: Option<FieldOfView>,
    pub resolution: Option<[Pixels; 2]>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialDef {
    pub emission: Option<SpectrumDef>,
    pub ambient: Option<SpectrumDef>,
    pub diffuse: Option<SpectrumDef>,
    pub specular: Option<SpectrumDef>,
    pub exponent: Option<NonNegative>,
    pub transmission: Option<SpectrumDef>,
    pub ior: Option<IorDef>,
    /// σ_a per unit length (Beer–Lambert).
    pub absorption: Option<SpectrumDef>,
    /// The colour seen through `transmittance_distance` of the material.
    pub transmittance: Option<SpectrumDef>,
    pub transmittance_distance: Option<Positive>,
    pub priority: Option<i32>,
    /// Textures multiplying the reflectances (src/texture.rs).
    pub ambient_texture: Option<Spanned<TextureDef>>,
    pub diffuse_texture: Option<Spanned<TextureDef>>,
    pub specular_texture: Option<Spanned<TextureDef>>,
    pub transmission_texture: Option<Spanned<TextureDef>>,
}

/// An image file, or `{ checker = [nu, nv], even = [r, g, b], odd = [r, g, b] }`.
#[derive(Debug, Deserialize)]
#[serde(
    untagged,
    expecting = "a texture: an image file name, or { checker = [nu, nv], even = [r, g, b], odd = [r, g, b] }"
)]
pub enum TextureDef {
    File(String),
    Checker(CheckerDef),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckerDef {
    /// Squares across u and v.
    pub checker: [Positive; 2],
    pub even: [NonNegative; 3],
    pub odd: [NonNegative; 3],
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LightKind {
    Point,
    Directional,
    Spot,
    Sphere,
    Rectangle,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightDef {
    #[serde(rename = "type")]
    pub kind: LightKind,
    pub position: Option<Vec3Def>,
    /// Directional: the direction the light travels. Spot: the axis of its cone.
    pub direction: Option<Vec3Def>,
    pub intensity: SpectrumDef,
    pub ambient: Option<SpectrumDef>,
    pub falloff: Option<FalloffDef>,
    /// Spot: half-angle of the cone in degrees.
    pub cutoff: Option<NonNegative>,
    /// Spot: the exponent of cos(angle from the axis).
    pub dropoff: Option<NonNegative>,
    /// Sphere: its radius.
    pub radius: Option<Positive>,
    /// Rectangle: its two full edges, from its centre at `position`.
    pub edges: Option<[Vec3Def; 2]>,
}

/// `"inverse_square"` or `{ constant = ca, linear = la, quadratic = qa }`.
#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub enum FalloffDef {
    Named(FalloffName),
    Classic(ClassicFalloff),
}

#[derive(Debug, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FalloffName {
    InverseSquare,
    None,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClassicFalloff {
    #[serde(default)]
    pub constant: Option<NonNegative>,
    #[serde(default)]
    pub linear: Option<NonNegative>,
    #[serde(default)]
    pub quadratic: Option<NonNegative>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShapeKind {
    Sphere,
    Triangle,
    Quad,
    Mesh,
    Box,
    Cylinder,
    Cone,
    Torus,
    Triangles,
    Instance,
}

impl ShapeKind {
    /// The name of the `index`th shape when the file gives none: `sphere3`.
    pub fn default_name(self, index: usize) -> String {
        let kind = match self {
            ShapeKind::Sphere => "sphere",
            ShapeKind::Triangle => "triangle",
            ShapeKind::Quad => "quad",
            ShapeKind::Mesh => "mesh",
            ShapeKind::Box => "box",
            ShapeKind::Cylinder => "cylinder",
            ShapeKind::Cone => "cone",
            ShapeKind::Torus => "torus",
            ShapeKind::Triangles => "triangles",
            ShapeKind::Instance => "instance",
        };
        format!("{kind}{index}")
    }
}

/// One `[[shapes]]` entry. Which keys are required depends on `type`; `scene::build`
/// checks that and reports the entry's position.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShapeDef {
    #[serde(rename = "type")]
    pub kind: ShapeKind,
    /// The object's name, for Cryptomatte and the objectId pass [default: the type
    /// and the shape's index in the file, `sphere3`].
    pub name: Option<String>,
    /// Every shape but an instance has one.
    pub material: Option<Spanned<String>>,
    pub center: Option<Vec3Def>,
    pub radius: Option<Positive>,
    /// Box: full side lengths.
    pub size: Option<[Positive; 3]>,
    /// Cylinder, cone: along the axis (object-space y).
    pub height: Option<Positive>,
    /// Torus: the ring's radius and the tube's.
    pub ring: Option<Positive>,
    pub tube: Option<Positive>,
    pub vertices: Option<Vec<Vec3Def>>,
    /// Triangles: vertex indices, three per triangle, and optional per-vertex
    /// normals and texture coordinates.
    pub indices: Option<Spanned<Vec<[u32; 3]>>>,
    pub normals: Option<Vec<Vec3Def>>,
    pub uvs: Option<Vec<[Real; 2]>>,
    /// Instance: the prototype it places.
    pub prototype: Option<Spanned<String>>,
    pub file: Option<Spanned<String>>,
    pub smooth: Option<bool>,
    pub transform: Option<TransformDef>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransformDef {
    pub scale: Option<ScaleDef>,
    pub rotate: Option<RotateDef>,
    pub translate: Option<Vec3Def>,
    /// Three rows of four: the top of a 4×4 affine matrix.
    pub matrix: Option<[[Real; 4]; 3]>,
}

#[derive(Debug)]
pub enum ScaleDef {
    Uniform(Positive),
    Axes([Positive; 3]),
}

impl<'de> Deserialize<'de> for ScaleDef {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            One(f64),
            Int(i64),
            Three(Vec<f64>),
        }
        let raw = Raw::deserialize(d)
            .map_err(|_| de::Error::custom("expected a scale: a number, or [x, y, z], each greater than 0"))?;
        let positive = |v: f64| -> Result<Positive, D::Error> {
            if v.is_finite() && v > 0.0 && v <= f32::MAX as f64 {
                Ok(Positive(v))
            } else {
                Err(de::Error::custom(format!(
                    "expected a scale greater than 0 and finite in f32, found {}",
                    short(v)
                )))
            }
        };
        match raw {
            Raw::One(v) => Ok(ScaleDef::Uniform(positive(v)?)),
            Raw::Int(v) => Ok(ScaleDef::Uniform(positive(v as f64)?)),
            Raw::Three(v) if v.len() == 3 => Ok(ScaleDef::Axes([positive(v[0])?, positive(v[1])?, positive(v[2])?])),
            Raw::Three(v) => Err(de::Error::custom(format!(
                "expected a scale: a number, or [x, y, z]; found a list of {}",
                v.len()
            ))),
        }
    }
}

/// An image width or height: a whole number from 1 to 65536.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pixels(pub u32);

impl<'de> Deserialize<'de> for Pixels {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let max = crate::options::MAX_RESOLUTION as i64;
        let expected = format!("expected a whole number of pixels from 1 to {max}");
        let v = i64::deserialize(d).map_err(|_| de::Error::custom(&expected))?;
        if (1..=max).contains(&v) {
            Ok(Pixels(v as u32))
        } else {
            Err(de::Error::custom(format!("{expected}, found {v}")))
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotateDef {
    pub axis: Vec3Def,
    pub degrees: Real,
}

/// A spectrum as written: a number, or a table naming its form.
#[derive(Clone, Debug, PartialEq)]
pub enum SpectrumDef {
    Constant(f64),
    Rgb([f64; 3]),
    Illuminant { name: Illuminant, scale: f64 },
    Blackbody { kelvin: f64, scale: f64 },
    Samples { samples: Vec<(f64, f64)>, scale: f64 },
    File { path: String, scale: f64 },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SpectrumTable {
    rgb: Option<[NonNegative; 3]>,
    illuminant: Option<Illuminant>,
    blackbody: Option<Positive>,
    samples: Option<Vec<[Real; 2]>>,
    file: Option<String>,
    scale: Option<NonNegative>,
}

impl<'de> Deserialize<'de> for SpectrumDef {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = SpectrumDef;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a spectrum: a number, or a table with one of rgb, illuminant, blackbody, samples, file")
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<SpectrumDef, E> {
                self.visit_f64(v as f64)
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<SpectrumDef, E> {
                self.visit_f64(v as f64)
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<SpectrumDef, E> {
                if v.is_finite() && v >= 0.0 && v <= f32::MAX as f64 {
                    Ok(SpectrumDef::Constant(v))
                } else {
                    Err(E::custom(format!(
                        "expected a spectrum value that is at least 0 and finite in f32 (at most 3.4e38), found {}",
                        crate::scene::file::short(v)
                    )))
                }
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<SpectrumDef, A::Error> {
                let t = SpectrumTable::deserialize(de::value::MapAccessDeserializer::new(map))?;
                t.into_def().map_err(de::Error::custom)
            }
        }
        d.deserialize_any(V)
    }
}

impl SpectrumTable {
    fn into_def(self) -> Result<SpectrumDef, String> {
        let scale = self.scale.map_or(1.0, |s| s.0);
        let forms = [
            self.rgb.is_some(),
            self.illuminant.is_some(),
            self.blackbody.is_some(),
            self.samples.is_some(),
            self.file.is_some(),
        ];
        match forms.iter().filter(|f| **f).count() {
            1 => {}
            0 => {
                return Err("a spectrum table needs one of rgb, illuminant, blackbody, samples, file".into());
            }
            _ => {
                return Err("a spectrum table takes only one of rgb, illuminant, blackbody, samples, file".into());
            }
        }
        if let Some(rgb) = self.rgb {
            return Ok(SpectrumDef::Rgb(rgb.map(|c| c.0 * scale)));
        }
        if let Some(name) = self.illuminant {
            return Ok(SpectrumDef::Illuminant { name, scale });
        }
        if let Some(k) = self.blackbody {
            return Ok(SpectrumDef::Blackbody { kelvin: k.0, scale });
        }
        if let Some(s) = self.samples {
            let samples: Vec<(f64, f64)> = s.iter().map(|[l, v]| (l.0, v.0)).collect();
            check_samples(&samples, "spectrum")?;
            if samples.iter().any(|s| s.1 < 0.0) {
                return Err("spectrum samples must be at least 0".into());
            }
            return Ok(SpectrumDef::Samples { samples, scale });
        }
        Ok(SpectrumDef::File {
            path: self.file.unwrap_or_default(),
            scale,
        })
    }
}

/// Tabulated `(nm, value)` samples must be non-empty with increasing wavelengths.
pub fn check_samples(samples: &[(f64, f64)], what: &str) -> Result<(), String> {
    if samples.is_empty() {
        return Err(format!("{what} samples are empty; expected [[nm, value], ...]"));
    }
    if samples.windows(2).any(|w| w[1].0 <= w[0].0) {
        return Err(format!("{what} samples must have strictly increasing wavelengths"));
    }
    Ok(())
}

/// An index of refraction as written: a number, a catalogue name, or a model table.
#[derive(Clone, Debug, PartialEq)]
pub struct IorDef(pub crate::ior::Ior);

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct IorTable {
    cauchy: Option<Vec<Real>>,
    sellmeier: Option<SellmeierDef>,
    samples: Option<Vec<[Real; 2]>>,
    abbe: Option<AbbeDef>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct AbbeDef {
    nd: Real,
    vd: Real,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SellmeierDef {
    b: Vec<Real>,
    c: Vec<Real>,
}

impl<'de> Deserialize<'de> for IorDef {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use crate::ior::{Ior, catalogue, named_glass};
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = IorDef;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(
                    "an index of refraction: a number, a glass name, or a table with cauchy, sellmeier, samples or abbe",
                )
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<IorDef, E> {
                self.visit_f64(v as f64)
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<IorDef, E> {
                self.visit_f64(v as f64)
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<IorDef, E> {
                if v.is_finite() && v >= 1.0 {
                    Ok(IorDef(Ior::Constant(v as f32)))
                } else {
                    Err(E::custom(format!(
                        "expected an index of refraction of at least 1, found {v}"
                    )))
                }
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<IorDef, E> {
                named_glass(v).map(IorDef).ok_or_else(|| {
                    let names: Vec<&str> = catalogue().keys().map(String::as_str).collect();
                    E::custom(format!("unknown glass `{v}`, expected one of {}", names.join(", ")))
                })
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<IorDef, A::Error> {
                let t = IorTable::deserialize(de::value::MapAccessDeserializer::new(map))?;
                let ior = match (t.cauchy, t.sellmeier, t.samples, t.abbe) {
                    (None, None, None, Some(a)) => {
                        if !(a.nd.0 >= 1.0 && a.vd.0 > 0.0) {
                            return Err(de::Error::custom(format!(
                                "abbe needs nd >= 1 and vd > 0, found nd = {} and vd = {}",
                                a.nd.0, a.vd.0
                            )));
                        }
                        Ior::from_abbe(a.nd.0, a.vd.0)
                    }
                    (Some(c), None, None, None) if (1..=3).contains(&c.len()) => {
                        let mut k = [0.0; 3];
                        for (i, v) in c.iter().enumerate() {
                            k[i] = v.0;
                        }
                        Ior::Cauchy(k)
                    }
                    (Some(_), None, None, None) => {
                        return Err(de::Error::custom("cauchy takes 1 to 3 coefficients [A, B, C]"));
                    }
                    (None, Some(s), None, None) if s.b.len() == s.c.len() && !s.b.is_empty() => {
                        Ior::Sellmeier(s.b.iter().zip(&s.c).map(|(b, c)| (b.0, c.0)).collect())
                    }
                    (None, Some(_), None, None) => {
                        return Err(de::Error::custom(
                            "sellmeier needs b and c lists of the same, non-zero length",
                        ));
                    }
                    (None, None, Some(s), None) => {
                        let samples: Vec<(f64, f64)> = s.iter().map(|[l, n]| (l.0, n.0)).collect();
                        check_samples(&samples, "ior").map_err(de::Error::custom)?;
                        Ior::Tabulated(samples)
                    }
                    _ => {
                        return Err(de::Error::custom(
                            "an ior table takes exactly one of cauchy, sellmeier, samples, abbe",
                        ));
                    }
                };
                let min = ior.min_visible();
                if min.is_nan() {
                    return Err(de::Error::custom(
                        "this ior model is not a finite number somewhere in 360-830 nm (n² < 0, or a \
                         Sellmeier pole λ² = C there); expected a finite n >= 1 throughout",
                    ));
                }
                if !(min.is_finite() && min >= 1.0) {
                    return Err(de::Error::custom(format!(
                        "this ior model gives n = {min:.4} somewhere in 360-830 nm; expected n >= 1 throughout"
                    )));
                }
                Ok(IorDef(ior))
            }
        }
        d.deserialize_any(V)
    }
}

//! Eric Haines' Neutral File Format (NFF), the format of the Standard Procedural
//! Databases. Every entity is read: `v` (viewpoint), `b` (background), `l` (light),
//! `f` (material), `c` (cone or cylinder), `s` (sphere), `p` (polygon) and `pp`
//! (polygonal patch), with `#` comments.
//!
//! How NFF maps onto snell (docs/scene-format.md, "NFF"):
//! - `f r g b Kd Ks Shine T ior`: K_D = K_A = Kd·colour (as an RGB reflectance),
//!   K_S = Ks (grey: highlights and mirror reflection), n = Shine, K_T = T, and a
//!   constant index `ior`. Opaque surfaces (T = 0) are two-sided, so open meshes such
//!   as the SPD teapot shade the same from both sides.
//! - Lights are points with no falloff. Each has the SPD's intensity √L/(2L) for L
//!   lights, times its colour (white by default); the ambient light is √L/(2L) too.
//!   Colours of lights and the background scale CIE D65 of unit luminance.
//! - `angle` spans the centres of the top and bottom pixel rows (Haines' wording),
//!   so the image's edge-to-edge field of view is a little wider.
//! - Negative sphere or cone radii make a surface visible only from inside.
//! - Polygons and patches with more than 3 vertices are triangulated (concave ones
//!   too); degenerate polygons, which have no area to show, are skipped and counted.

mod lower;

use super::words::{Tokens, split};
use super::{Camera, Location, Scene, SceneError};
use crate::geometry::{Cone, PolygonError, triangulate};
use glam::Vec3A;
use std::path::Path;

/// The viewpoint as read, before it becomes a camera.
#[derive(Clone, Debug, Default)]
pub struct View {
    pub from: Option<Vec3A>,
    pub at: Option<Vec3A>,
    pub up: Option<Vec3A>,
    /// Degrees between the centres of the top and bottom pixel rows.
    pub angle: Option<f64>,
    pub resolution: Option<(u32, u32)>,
}

/// A material as NFF gives it: `f r g b Kd Ks Shine T ior`.
#[derive(Clone, Debug)]
pub struct Surface {
    pub rgb: [f32; 3],
    pub kd: f32,
    pub ks: f32,
    pub shine: f32,
    pub t: f32,
    pub ior: f32,
}

/// A light as NFF gives it: a position and a colour (white when not given).
#[derive(Clone, Debug)]
pub struct PointLight {
    pub position: Vec3A,
    pub rgb: [f32; 3],
}

/// One shape, with the index of the `f` material in force where it was read.
#[derive(Clone, Debug)]
pub enum Object {
    /// A negative radius: visible only from inside.
    Sphere { center: Vec3A, radius: f32, material: u32 },
    /// Negative radii: visible only from inside.
    Cone {
        base: Vec3A,
        r_base: f32,
        apex: Vec3A,
        r_apex: f32,
        material: u32,
    },
    /// A polygon (`p`), or a patch (`pp`) when it has per-vertex normals; already
    /// checked and cut into triangles.
    Polygon {
        vertices: Vec<Vec3A>,
        normals: Option<Vec<Vec3A>>,
        triangles: Vec<[usize; 3]>,
        material: u32,
    },
}

impl Object {
    /// What the entity is, for its default object name (`sphere12`).
    pub fn kind(&self) -> &'static str {
        match self {
            Object::Sphere { .. } => "sphere",
            Object::Cone { .. } => "cone",
            Object::Polygon { .. } => "polygon",
        }
    }
}

/// An NFF file as read, entity by entity.
#[derive(Clone, Debug)]
pub struct Nff {
    pub view: View,
    pub background: [f32; 3],
    pub lights: Vec<PointLight>,
    pub surfaces: Vec<Surface>,
    pub objects: Vec<Object>,
    /// Polygons left out because they have no area.
    pub skipped: usize,
    camera: Camera,
}

impl Nff {
    /// Read NFF text; `path` names it in errors.
    pub fn read(text: &str, path: &Path) -> Result<Nff, SceneError> {
        read(text, path)
    }

    /// The camera of the viewpoint.
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// The edge-to-edge vertical field of view, in degrees.
    pub fn edge_fov(&self) -> f64 {
        edge_fov(self.view.angle.unwrap_or(45.0), self.camera.height)
    }

    /// The SPD's suggested intensity √L/(2L) for L lights, for each light and for
    /// the ambient term.
    pub fn light_level(&self) -> f32 {
        let n = self.lights.len().max(1) as f32;
        n.sqrt() / (2.0 * n)
    }
}

/// Parse an NFF file into a scene; `path` names it in errors.
pub(super) fn parse(text: &str, path: &Path) -> Result<Scene, SceneError> {
    lower::lower(Nff::read(text, path)?, path)
}

fn read(text: &str, path: &Path) -> Result<Nff, SceneError> {
    let (words, end) = split(text, Some('#'));
    let mut tok = Tokens {
        words,
        next: 0,
        path,
        end,
    };
    let mut view: Option<(View, Location)> = None;
    let mut background = [0.0f32; 3];
    let mut lights: Vec<PointLight> = Vec::new();
    let mut surfaces: Vec<Surface> = Vec::new();
    let mut objects = Vec::new();
    let mut skipped = 0usize;

    while let Some(t) = tok.take() {
        match t.text {
            "v" => {
                if view.is_some() {
                    return Err(tok.error(t.at, "a second viewpoint `v`; NFF has one"));
                }
                view = Some((read_view(&mut tok)?, t.at));
            }
            "b" => background = tok.rgb("the background colour")?,
            "l" => {
                let position = tok.vec3("the light position")?;
                let rgb = if tok.next_is_number() {
                    tok.rgb("the light colour")?
                } else {
                    [1.0; 3]
                };
                lights.push(PointLight { position, rgb });
            }
            "f" => {
                if view.is_none() {
                    return Err(tok.error(t.at, "a material `f` before the viewpoint `v`; NFF puts `v` first"));
                }
                surfaces.push(read_surface(&mut tok, t.at)?);
            }
            "c" | "s" | "p" | "pp" => {
                if surfaces.is_empty() {
                    return Err(tok.error(t.at, format!("a shape `{}` before any material `f`", t.text)));
                }
                let material = (surfaces.len() - 1) as u32;
                let object = match t.text {
                    "s" => Some(read_sphere(&mut tok, t.at, material)?),
                    "c" => Some(read_cone(&mut tok, t.at, material)?),
                    kind => read_polygon(&mut tok, t.at, kind == "pp", material)?,
                };
                match object {
                    Some(o) => objects.push(o),
                    None => skipped += 1,
                }
            }
            other => {
                return Err(tok.error(
                    t.at,
                    format!("unknown keyword `{other}`; NFF has v, b, l, f, c, s, p and pp"),
                ));
            }
        }
    }

    let Some((view, view_at)) = view else {
        return Err(SceneError::Scene {
            path: path.to_owned(),
            message: "the file has no viewpoint `v`".into(),
        });
    };
    let camera = camera(&view).map_err(|m| tok.invalid(view_at, m))?;
    Ok(Nff {
        view,
        background,
        lights,
        surfaces,
        objects,
        skipped,
        camera,
    })
}

/// `f r g b Kd Ks Shine T ior`, the material of the shapes that follow.
fn read_surface(tok: &mut Tokens, at: Location) -> Result<Surface, SceneError> {
    let rgb = tok.rgb("the material colour")?;
    let kd = tok.number_f32("the material's Kd")?;
    let ks = tok.number_f32("the material's Ks")?;
    let shine = tok.number_f32("the material's Shine")?;
    let tr = tok.number_f32("the material's T")?;
    let ior = tok.number_f32("the material's ior")?;
    if rgb.iter().chain([kd, ks, tr].iter()).any(|v| *v < 0.0) || shine < 0.0 {
        return Err(tok.invalid(at, "material colour, Kd, Ks, Shine and T must not be negative"));
    }
    if tr > 0.0 && ior < 1.0 {
        return Err(tok.invalid(
            at,
            format!("a transmitting material (T = {tr}) needs ior >= 1 (a solid in air), found {ior}"),
        ));
    }
    Ok(Surface {
        rgb,
        kd,
        ks,
        shine,
        t: tr,
        ior,
    })
}

/// `s x y z r`.
fn read_sphere(tok: &mut Tokens, at: Location, material: u32) -> Result<Object, SceneError> {
    let center = tok.vec3("the sphere centre")?;
    let radius = tok.number_f32("the sphere radius")?;
    if radius == 0.0 {
        return Err(tok.invalid(at, "a sphere needs a radius other than 0"));
    }
    Ok(Object::Sphere {
        center,
        radius,
        material,
    })
}

/// `c base r_base apex r_apex`.
fn read_cone(tok: &mut Tokens, at: Location, material: u32) -> Result<Object, SceneError> {
    let base = tok.vec3("the cone base")?;
    let r_base = tok.number_f32("the cone base radius")?;
    let apex = tok.vec3("the cone apex")?;
    let r_apex = tok.number_f32("the cone apex radius")?;
    let inside = r_base < 0.0 || r_apex < 0.0;
    if inside && (r_base > 0.0 || r_apex > 0.0) {
        return Err(tok.invalid(
            at,
            format!("cone radii {r_base} and {r_apex}: both must be ≥ 0, or both ≤ 0 (inside only)"),
        ));
    }
    if Cone::new(base, r_base.abs(), apex, r_apex.abs(), inside, material).is_none() {
        return Err(tok.invalid(at, "a cone needs distinct end points and a radius other than 0"));
    }
    Ok(Object::Cone {
        base,
        r_base,
        apex,
        r_apex,
        material,
    })
}

/// `p n` or `pp n` and its vertices (with normals for a patch), triangulated; None
/// for a polygon with no area, which is skipped and counted.
fn read_polygon(tok: &mut Tokens, at: Location, patch: bool, material: u32) -> Result<Option<Object>, SceneError> {
    let what = if patch { "patch" } else { "polygon" };
    let n = tok.count(format_args!("the {what}'s vertex count"))?;
    let mut vertices = Vec::with_capacity(n);
    let mut normals = Vec::with_capacity(if patch { n } else { 0 });
    for i in 0..n {
        vertices.push(tok.vec3(format_args!("vertex {} of the {what}'s {n}", i + 1))?);
        if patch {
            normals.push(tok.vec3(format_args!("the normal of vertex {} of the patch's {n}", i + 1))?);
        }
    }
    let triangles = match triangulate(&vertices) {
        Ok(tris) => tris,
        Err(PolygonError::NoArea) => return Ok(None),
        Err(e) => return Err(tok.invalid(at, e.to_string())),
    };
    Ok(Some(Object::Polygon {
        vertices,
        normals: patch.then_some(normals),
        triangles,
        material,
    }))
}

fn read_view(tok: &mut Tokens) -> Result<View, SceneError> {
    let mut v = View::default();
    while let Some(t) = tok.peek() {
        match t.text {
            "from" | "at" | "up" | "angle" | "hither" | "resolution" => {
                tok.take();
            }
            _ => break,
        }
        match t.text {
            "from" => v.from = Some(tok.vec3("the eye position `from`")?),
            "at" => v.at = Some(tok.vec3("the point looked at `at`")?),
            "up" => v.up = Some(tok.vec3("the up vector `up`")?),
            "angle" => {
                let at = tok.peek().map_or(tok.end, |t| t.at);
                let angle = tok.number("the field of view `angle`")?;
                if !(angle > 0.0 && angle < 180.0) {
                    return Err(tok.error(
                        at,
                        format!("the field of view `angle` must be between 0 and 180 degrees, found {angle}"),
                    ));
                }
                v.angle = Some(angle);
            }
            "hither" => {
                tok.number("the near distance `hither`")?;
            }
            _ => {
                let at = tok.peek().map_or(tok.end, |t| t.at);
                let w = tok.number("the image width")?;
                let h = tok.number("the image height")?;
                let ok = |x: f64| x.fract() == 0.0 && (1.0..=65536.0).contains(&x);
                if !ok(w) || !ok(h) {
                    return Err(tok.error(
                        at,
                        format!("resolution must be two whole numbers from 1 to 65536, found {w} {h}"),
                    ));
                }
                v.resolution = Some((w as u32, h as u32));
            }
        }
    }
    Ok(v)
}

fn camera(v: &View) -> Result<Camera, String> {
    let missing = |what: &str| format!("the viewpoint has no `{what}`");
    let from = v.from.ok_or_else(|| missing("from"))?;
    let at = v.at.ok_or_else(|| missing("at"))?;
    let up = v.up.ok_or_else(|| missing("up"))?;
    let angle = v.angle.ok_or_else(|| missing("angle"))?;
    let (w, h) = v.resolution.unwrap_or((512, 512));
    if !(angle > 0.0 && angle < 180.0) {
        return Err(format!("angle must be between 0 and 180 degrees, found {angle}"));
    }
    Camera::new(from, at, up, edge_fov(angle, h) as f32, w, h)
        .ok_or_else(|| "the viewpoint needs `at` apart from `from`, and `up` not along the view".into())
}

/// `angle` spans the centres of the first and last of `h` pixel rows; the camera
/// wants the angle from edge to edge.
fn edge_fov(angle: f64, h: u32) -> f64 {
    let half = (angle.to_radians() / 2.0).tan();
    let edge = if h > 1 { half * h as f64 / (h - 1) as f64 } else { half };
    2.0 * edge.atan().to_degrees()
}

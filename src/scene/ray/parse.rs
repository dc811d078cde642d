//! From `.ray` text to directives and then to a [`RayFile`]: the file's camera,
//! lights, materials, vertices, textures, sub-files and shape tree, each with where
//! it was written. Nothing is resolved here (indices, files, transforms' validity);
//! `lower.rs` does that.

use super::super::words::{Token, split};
use super::super::{Location, SceneError};
use glam::{DAffine3, DMat3, DVec3};
use std::path::Path;

/// The dialect, told apart by its features (RAY.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variant {
    /// About 2009–16: `#…_num` counts, one-colour lights, `#group_begin` row-major.
    V2,
    /// 2017–18: `#group_begin`, `#shape_triangles_begin`, no counts.
    V3,
    /// 2019 on: `#static_affine` column-major, `#shape_list_begin`, `#shape_triangles`.
    V4,
}

/// One directive and its arguments: every word up to the next directive.
#[derive(Clone, Debug)]
pub struct Directive<'a> {
    pub name: &'a str,
    pub at: Location,
    pub args: Vec<Token<'a>>,
}

/// A number written in the file, and where.
#[derive(Clone, Copy, Debug)]
pub struct Index {
    pub value: i64,
    pub at: Location,
}

#[derive(Clone, Debug)]
pub struct RayCamera {
    pub position: DVec3,
    pub forward: DVec3,
    pub up: DVec3,
    /// Full vertical field of view, radians.
    pub fov: f64,
    pub at: Location,
}

#[derive(Clone, Debug)]
pub enum LightKind {
    Directional {
        direction: DVec3,
    },
    Point {
        position: DVec3,
    },
    Spot {
        position: DVec3,
        direction: DVec3,
        cutoff: f64,
        dropoff: f64,
    },
    Sphere {
        position: DVec3,
        radius: f64,
    },
}

#[derive(Clone, Debug)]
pub struct RayLight {
    pub kind: LightKind,
    pub ambient: [f32; 3],
    pub diffuse: [f32; 3],
    pub specular: [f32; 3],
    /// (ca, la, qa); directional lights have none.
    pub attenuation: Option<[f64; 3]>,
    pub at: Location,
}

#[derive(Clone, Debug)]
pub struct RayMaterial {
    pub emissive: [f32; 3],
    pub ambient: [f32; 3],
    pub diffuse: [f32; 3],
    pub specular: [f32; 3],
    pub exponent: f64,
    pub transparent: [f32; 3],
    pub ior: f64,
    pub texture: Option<Index>,
    /// The free text between the `!`s.
    pub text: String,
    pub at: Location,
}

#[derive(Clone, Copy, Debug)]
pub struct RayVertex {
    pub position: DVec3,
    pub normal: DVec3,
    pub uv: [f64; 2],
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Boolean {
    Union,
    Intersection,
    Difference,
}

/// A node of the shape tree.
#[derive(Clone, Debug)]
pub enum Node {
    Sphere {
        m: Index,
        c: DVec3,
        r: f64,
    },
    Box {
        m: Index,
        c: DVec3,
        size: DVec3,
    },
    Cylinder {
        m: Index,
        c: DVec3,
        r: f64,
        h: f64,
    },
    Cone {
        m: Index,
        c: DVec3,
        r: f64,
        h: f64,
    },
    Torus {
        m: Index,
        c: DVec3,
        inner: f64,
        outer: f64,
    },
    /// Triangles, each with its vertex indices and (V2) its own material; `m` is
    /// the mesh's material (V3, V4).
    Triangles {
        m: Option<Index>,
        tris: Vec<([Index; 3], Option<Index>)>,
    },
    Group(Vec<Node>),
    Affine(DAffine3, Box<Node>),
    Instance(Index),
    Boolean(Boolean, Vec<Node>),
}

/// A shape node and the directive that made it (for errors and object names).
#[derive(Clone, Debug)]
pub struct Placed {
    pub node: Node,
    pub name: String,
}

#[derive(Clone, Debug, Default)]
pub struct RayFile {
    pub variant: Option<Variant>,
    pub camera: Option<RayCamera>,
    pub background: Option<[f32; 3]>,
    /// V2's global ambient light.
    pub ambient: Option<[f32; 3]>,
    pub lights: Vec<RayLight>,
    pub textures: Vec<(String, Location)>,
    pub materials: Vec<RayMaterial>,
    pub vertices: Vec<RayVertex>,
    pub ray_files: Vec<(String, Location)>,
    pub shapes: Vec<Placed>,
    pub warnings: Vec<String>,
}

/// The words of `text` with `//` comments removed (the words keep their columns).
fn words(text: &str) -> (Vec<Token<'_>>, Location) {
    let (all, end) = split(text, None);
    let mut out = Vec::with_capacity(all.len());
    let mut comment_line = 0;
    for mut w in all {
        if w.at.line == comment_line {
            continue;
        }
        if let Some(i) = w.text.find("//") {
            // The rest of the line is a comment; what is before it (`1.0//note`) stays.
            comment_line = w.at.line;
            w.text = &w.text[..i];
            if w.text.is_empty() {
                continue;
            }
        }
        out.push(w);
    }
    (out, end)
}

/// The directives of `text`; words before the first directive are an error.
pub fn directives<'a>(text: &'a str, path: &Path) -> Result<(Vec<Directive<'a>>, Location), SceneError> {
    let (words, end) = words(text);
    let mut out: Vec<Directive> = Vec::new();
    for w in words {
        if w.text.starts_with('#') && w.text.len() > 1 && !w.text[1..].starts_with(|c: char| c.is_ascii_digit()) {
            out.push(Directive {
                name: w.text,
                at: w.at,
                args: Vec::new(),
            });
        } else if let Some(d) = out.last_mut() {
            d.args.push(w);
        } else {
            return Err(SceneError::Syntax {
                path: path.to_owned(),
                at: w.at,
                message: format!("expected a directive such as #camera, found `{}`", w.text),
            });
        }
    }
    Ok((out, end))
}

/// Which dialect the directives are in.
pub fn variant(ds: &[Directive]) -> Variant {
    let has = |f: &dyn Fn(&str) -> bool| ds.iter().any(|d| f(d.name));
    if has(&|n| n.ends_with("_num")) {
        Variant::V2
    } else if has(&|n| n == "#group_begin" || n == "#shape_triangles_begin") {
        Variant::V3
    } else {
        Variant::V4
    }
}

/// The arguments of one directive, read in order.
pub struct Args<'d, 'a> {
    d: &'d Directive<'a>,
    next: usize,
    path: &'d Path,
}

impl<'d, 'a> Args<'d, 'a> {
    pub fn new(d: &'d Directive<'a>, path: &'d Path) -> Self {
        Args { d, next: 0, path }
    }

    pub fn error(&self, at: Location, message: impl Into<String>) -> SceneError {
        SceneError::Syntax {
            path: self.path.to_owned(),
            at,
            message: message.into(),
        }
    }

    pub fn len(&self) -> usize {
        self.d.args.len()
    }

    fn take(&mut self, what: &str) -> Result<Token<'a>, SceneError> {
        match self.d.args.get(self.next) {
            Some(t) => {
                self.next += 1;
                Ok(*t)
            }
            None => Err(self.error(
                self.d.at,
                format!(
                    "{} ends where {what} was expected (it has {} arguments)",
                    self.d.name,
                    self.d.args.len()
                ),
            )),
        }
    }

    pub fn number(&mut self, what: &str) -> Result<f64, SceneError> {
        let t = self.take(what)?;
        match t.text.parse::<f64>() {
            Ok(v) if v.is_finite() && v.abs() <= f32::MAX as f64 => Ok(v),
            Ok(_) => Err(self.error(t.at, format!("{what} must be finite in f32, found `{}`", t.text))),
            Err(_) => Err(self.error(t.at, format!("expected {what} (a number), found `{}`", t.text))),
        }
    }

    pub fn non_negative(&mut self, what: &str) -> Result<f64, SceneError> {
        let at = self.peek_at();
        let v = self.number(what)?;
        if v < 0.0 {
            return Err(self.error(at, format!("{what} must be at least 0, found {v}")));
        }
        Ok(v)
    }

    pub fn positive(&mut self, what: &str) -> Result<f64, SceneError> {
        let at = self.peek_at();
        let v = self.number(what)?;
        if v <= 0.0 {
            return Err(self.error(at, format!("{what} must be greater than 0, found {v}")));
        }
        Ok(v)
    }

    fn peek_at(&self) -> Location {
        self.d.args.get(self.next).map_or(self.d.at, |t| t.at)
    }

    pub fn vec3(&mut self, what: &str) -> Result<DVec3, SceneError> {
        Ok(DVec3::new(
            self.number(&format!("{what} x"))?,
            self.number(&format!("{what} y"))?,
            self.number(&format!("{what} z"))?,
        ))
    }

    /// A colour: three numbers, each at least 0.
    pub fn rgb(&mut self, what: &str) -> Result<[f32; 3], SceneError> {
        Ok([
            self.non_negative(&format!("{what} red"))? as f32,
            self.non_negative(&format!("{what} green"))? as f32,
            self.non_negative(&format!("{what} blue"))? as f32,
        ])
    }

    pub fn index(&mut self, what: &str) -> Result<Index, SceneError> {
        let t = self.take(what)?;
        match t.text.parse::<f64>() {
            Ok(v) if v.fract() == 0.0 && v.abs() < 1e15 => Ok(Index {
                value: v as i64,
                at: t.at,
            }),
            _ => Err(self.error(t.at, format!("expected {what} (a whole number), found `{}`", t.text))),
        }
    }

    pub fn word(&mut self, what: &str) -> Result<Token<'a>, SceneError> {
        self.take(what)
    }

    /// 16 numbers: a 4×4 matrix, `column_major` (V4) or row-major (V2, V3); its last
    /// row must be 0 0 0 1.
    pub fn matrix(&mut self, column_major: bool) -> Result<DAffine3, SceneError> {
        let at = self.peek_at();
        let mut m = [0.0; 16];
        for (i, v) in m.iter_mut().enumerate() {
            *v = self.number(&format!("matrix entry {}", i + 1))?;
        }
        // e(r, c): row r, column c.
        let e = |r: usize, c: usize| if column_major { m[c * 4 + r] } else { m[r * 4 + c] };
        let last = [e(3, 0), e(3, 1), e(3, 2), e(3, 3)];
        if last != [0.0, 0.0, 0.0, 1.0] {
            return Err(self.error(
                at,
                format!(
                    "the matrix's last row is {last:?}; an affine transform needs 0 0 0 1 ({})",
                    if column_major {
                        "column-major: the 4th, 8th, 12th and 16th numbers"
                    } else {
                        "row-major: the last four numbers"
                    }
                ),
            ));
        }
        Ok(DAffine3 {
            matrix3: DMat3::from_cols(
                DVec3::new(e(0, 0), e(1, 0), e(2, 0)),
                DVec3::new(e(0, 1), e(1, 1), e(2, 1)),
                DVec3::new(e(0, 2), e(1, 2), e(2, 2)),
            ),
            translation: DVec3::new(e(0, 3), e(1, 3), e(2, 3)),
        })
    }

    /// An error unless every argument was read.
    pub fn done(&self) -> Result<(), SceneError> {
        match self.d.args.get(self.next) {
            None => Ok(()),
            Some(t) => Err(self.error(
                t.at,
                format!(
                    "{} takes {} arguments here; `{}` is one too many",
                    self.d.name, self.next, t.text
                ),
            )),
        }
    }
}

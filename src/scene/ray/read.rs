//! The directives of one `.ray` file read into a [`RayFile`], in any of the three
//! dialects (docs/scene-format.md, ".ray").

use super::parse::*;
use crate::scene::{Location, SceneError};
use std::path::Path;

/// The three parts of a V4 file, in the order they must come.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Part {
    Global,
    Local,
    Shapes,
}

struct Reader<'d, 'a> {
    ds: &'d [Directive<'a>],
    next: usize,
    path: &'d Path,
    variant: Variant,
    end: Location,
    file: RayFile,
    /// The furthest part seen so far (V4's order).
    part: Part,
    /// How deep the shape being read is nested (lists, transforms, booleans).
    depth: usize,
}

/// Shapes nested deeper than this (lists in lists, transforms of transforms) are
/// refused: each level is a frame of the reader's and the lowering's recursion.
pub const MAX_SHAPE_NESTING: usize = 1000;

/// Read `text` (the file at `path`).
pub fn read(text: &str, path: &Path) -> Result<RayFile, SceneError> {
    let (ds, end) = directives(text, path)?;
    let variant = variant(&ds);
    let mut r = Reader {
        ds: &ds,
        next: 0,
        path,
        variant,
        end,
        file: RayFile {
            variant: Some(variant),
            ..Default::default()
        },
        part: Part::Global,
        depth: 0,
    };
    while r.next < r.ds.len() {
        r.top()?;
    }
    Ok(r.file)
}

impl<'d, 'a> Reader<'d, 'a> {
    fn args(&self, d: &'d Directive<'a>) -> Args<'d, 'a> {
        Args::new(d, self.path)
    }

    fn error(&self, at: Location, message: impl Into<String>) -> SceneError {
        SceneError::Syntax {
            path: self.path.to_owned(),
            at,
            message: message.into(),
        }
    }

    /// V4 wants global, then local, then shapes: a directive of an earlier part after a
    /// later one is kept, with a warning (the course's parser skips it).
    fn order(&mut self, d: &Directive, part: Part) {
        if self.variant != Variant::V4 {
            return;
        }
        if part < self.part {
            let name = |p: Part| match p {
                Part::Global => "global (camera, lights)",
                Part::Local => "local (textures, materials, vertices, sub-files)",
                Part::Shapes => "shape",
            };
            self.file.warnings.push(format!(
                "{}:{}: {} is a {} directive after a {} one; the course's parser skips it, snell uses it",
                self.path.display(),
                d.at,
                d.name,
                name(part),
                name(self.part)
            ));
        } else {
            self.part = part;
        }
    }

    /// One top-level directive.
    fn top(&mut self) -> Result<(), SceneError> {
        let d = &self.ds[self.next];
        match d.name {
            "#camera" | "#light_dir" | "#light_point" | "#light_spot" | "#light_sphere" | "#shader" | "#background"
            | "#ambient" => {
                self.order(d, Part::Global);
                self.next += 1;
                self.global(d)
            }
            "#texture" | "#material" | "#vertex" | "#ray_file" | "#key_file" => {
                self.order(d, Part::Local);
                self.next += 1;
                self.local(d)
            }
            n if n.ends_with("_num") => {
                // V2's counts: checked against what follows only by the course's
                // parser, which needs them to allocate; snell counts as it reads.
                self.next += 1;
                let mut a = self.args(d);
                a.index("the count")?;
                a.done()
            }
            _ => {
                self.order(d, Part::Shapes);
                if let Some(shape) = self.shape()? {
                    self.file.shapes.push(shape);
                }
                Ok(())
            }
        }
    }

    fn global(&mut self, d: &'d Directive<'a>) -> Result<(), SceneError> {
        let mut a = self.args(d);
        match d.name {
            "#camera" => {
                let position = a.vec3("the camera position")?;
                let forward = a.vec3("the camera's forward direction")?;
                let up = a.vec3("the camera's up direction")?;
                let fov = a.number("the vertical field of view (radians)")?;
                self.file.camera = Some(RayCamera {
                    position,
                    forward,
                    up,
                    fov,
                    at: d.at,
                });
            }
            "#background" => self.file.background = Some(a.rgb("the background colour")?),
            "#ambient" => self.file.ambient = Some(a.rgb("the ambient light")?),
            "#shader" => {
                // OpenGL shaders: nothing to render.
                while a.len() > 0 && a.word("a shader file").is_ok() {}
                return Ok(());
            }
            _ => {
                let light = self.light(d, &mut a)?;
                self.file.lights.push(light);
            }
        }
        a.done()
    }

    /// A light, with one colour (V2) or ambient, diffuse and specular (V3, V4): told
    /// apart by the number of arguments.
    fn light(&self, d: &'d Directive<'a>, a: &mut Args<'d, 'a>) -> Result<RayLight, SceneError> {
        let n = a.len();
        let one_colour = match d.name {
            "#light_dir" => n == 6,
            "#light_point" => n == 9,
            "#light_spot" => n == 14,
            _ => false,
        };
        let (ambient, diffuse, specular) = if one_colour {
            let c = a.rgb("the light's colour")?;
            ([0.0; 3], c, c)
        } else {
            (
                a.rgb("the light's ambient colour")?,
                a.rgb("the light's diffuse colour")?,
                a.rgb("the light's specular colour")?,
            )
        };
        let attenuation = |a: &mut Args| -> Result<[f64; 3], SceneError> {
            Ok([
                a.non_negative("the constant attenuation ca")?,
                a.non_negative("the linear attenuation la")?,
                a.non_negative("the quadratic attenuation qa")?,
            ])
        };
        let (kind, att) = match d.name {
            "#light_dir" => (
                LightKind::Directional {
                    direction: a.vec3("the light's direction")?,
                },
                None,
            ),
            "#light_point" => {
                let position = a.vec3("the light's position")?;
                (LightKind::Point { position }, Some(attenuation(a)?))
            }
            "#light_spot" => {
                let position = a.vec3("the light's position")?;
                let direction = a.vec3("the light's direction")?;
                let att = attenuation(a)?;
                let cutoff = a.non_negative("the cut-off angle (radians)")?;
                let dropoff = a.non_negative("the drop-off exponent")?;
                (
                    LightKind::Spot {
                        position,
                        direction,
                        cutoff,
                        dropoff,
                    },
                    Some(att),
                )
            }
            _ => {
                let position = a.vec3("the light's centre")?;
                let radius = a.positive("the light's radius")?;
                (LightKind::Sphere { position, radius }, Some(attenuation(a)?))
            }
        };
        Ok(RayLight {
            kind,
            ambient,
            diffuse,
            specular,
            attenuation: att,
            at: d.at,
        })
    }

    fn local(&mut self, d: &'d Directive<'a>) -> Result<(), SceneError> {
        let mut a = self.args(d);
        match d.name {
            "#texture" => {
                let w = a.word("an image file name")?;
                self.file.textures.push((w.text.to_owned(), w.at));
            }
            "#ray_file" => {
                let w = a.word("a .ray file name")?;
                self.file.ray_files.push((w.text.to_owned(), w.at));
            }
            "#key_file" => {
                let w = a.word("a key file name")?;
                self.file.warnings.push(format!(
                    "{}:{}: key file {} is not read: snell renders animated shapes in their rest pose",
                    self.path.display(),
                    d.at,
                    w.text
                ));
            }
            "#vertex" => {
                let position = a.vec3("the vertex position")?;
                let normal = a.vec3("the vertex normal")?;
                let uv = [a.number("the vertex u")?, a.number("the vertex v")?];
                self.file.vertices.push(RayVertex { position, normal, uv });
            }
            _ => {
                let m = self.material(d, &mut a)?;
                self.file.materials.push(m);
            }
        }
        a.done()
    }

    fn material(&self, d: &'d Directive<'a>, a: &mut Args<'d, 'a>) -> Result<RayMaterial, SceneError> {
        let emissive = a.rgb("the emissive colour E")?;
        let ambient = a.rgb("the ambient colour A")?;
        let diffuse = a.rgb("the diffuse colour D")?;
        let specular = a.rgb("the specular colour S")?;
        let exponent = a.non_negative("the specular fall-off n")?;
        let transparent = a.rgb("the transparency T")?;
        let ior = a.positive("the index of refraction ir")?;
        // The texture index, then the `!…!` text; some files leave out either.
        let mut texture = None;
        let mut text = String::new();
        while a.len() > 0 {
            let Ok(w) = a.word("a texture index or `!!`") else {
                break;
            };
            if w.text.starts_with('!') {
                if w.text.len() < 2 || !w.text.ends_with('!') {
                    return Err(self.error(
                        w.at,
                        format!(
                            "expected the material's `!text!` (no spaces inside), found `{}`",
                            w.text
                        ),
                    ));
                }
                text = w.text[1..w.text.len() - 1].to_owned();
                break;
            }
            match w.text.parse::<f64>() {
                Ok(v) if v.fract() == 0.0 && texture.is_none() && v.abs() < 1e9 => {
                    texture = Some(Index {
                        value: v as i64,
                        at: w.at,
                    })
                }
                _ => {
                    return Err(self.error(
                        w.at,
                        format!(
                            "expected the texture index (a whole number, -1 for none) or `!!`, found `{}`",
                            w.text
                        ),
                    ));
                }
            }
        }
        Ok(RayMaterial {
            emissive,
            ambient,
            diffuse,
            specular,
            exponent,
            transparent,
            ior,
            texture: texture.filter(|t| t.value >= 0),
            text,
            at: d.at,
        })
    }

    /// The directive after the current one, which must exist.
    fn expect_shape(&mut self, after: &Directive) -> Result<Placed, SceneError> {
        if self.next >= self.ds.len() {
            return Err(self.error(
                self.end,
                format!("the file ends where the shape after {} was expected", after.name),
            ));
        }
        self.shape()?
            .ok_or_else(|| self.error(after.at, format!("{} must be followed by a shape", after.name)))
    }

    /// Shapes up to the directive named `end`, which is consumed.
    fn until(&mut self, start: &Directive, end: &str) -> Result<Vec<Node>, SceneError> {
        let mut out = Vec::new();
        loop {
            let Some(d) = self.ds.get(self.next) else {
                return Err(self.error(
                    start.at,
                    format!("{} at {} has no {end}: the file ends first", start.name, start.at),
                ));
            };
            if d.name == end {
                self.next += 1;
                self.args(d).done()?;
                return Ok(out);
            }
            match d.name {
                "#texture" | "#material" | "#vertex" | "#ray_file" | "#key_file" => {
                    // V3 writes a mesh's vertices inside it.
                    self.next += 1;
                    self.local(d)?;
                }
                _ => {
                    if let Some(s) = self.shape()? {
                        out.push(s.node);
                    }
                }
            }
        }
    }

    /// One shape directive (with what it contains), or None for a directive that
    /// adds nothing (an empty list).
    fn shape(&mut self) -> Result<Option<Placed>, SceneError> {
        let d = &self.ds[self.next];
        if self.depth >= MAX_SHAPE_NESTING {
            return Err(self.error(
                d.at,
                format!("shapes nest deeper than {MAX_SHAPE_NESTING} levels (lists, transforms, booleans) here"),
            ));
        }
        self.depth += 1;
        let shape = self.shape_here();
        self.depth -= 1;
        shape
    }

    fn shape_here(&mut self) -> Result<Option<Placed>, SceneError> {
        let d = &self.ds[self.next];
        self.next += 1;
        let mut a = self.args(d);
        let name = d.name.trim_start_matches('#').to_owned();
        let node = match d.name {
            "#shape_sphere" => Node::Sphere {
                m: a.index("the material index")?,
                c: a.vec3("the centre")?,
                r: a.positive("the radius")?,
            },
            "#shape_box" => Node::Box {
                m: a.index("the material index")?,
                c: a.vec3("the centre")?,
                size: [
                    a.positive("the x length")?,
                    a.positive("the y length")?,
                    a.positive("the z length")?,
                ]
                .into(),
            },
            "#shape_cylinder" | "#shape_cone" => {
                let m = a.index("the material index")?;
                let c = a.vec3("the centre")?;
                let r = a.positive("the radius")?;
                let h = a.positive("the height")?;
                if d.name == "#shape_cone" {
                    Node::Cone { m, c, r, h }
                } else {
                    Node::Cylinder { m, c, r, h }
                }
            }
            "#shape_torus" => Node::Torus {
                m: a.index("the material index")?,
                c: a.vec3("the centre")?,
                inner: a.positive("the inner (tube) radius")?,
                outer: a.positive("the outer (ring) radius")?,
            },
            "#shape_triangle" => {
                // V2: `m i j k`; inside a mesh: `i j k`.
                let m = (a.len() == 4).then(|| a.index("the material index")).transpose()?;
                let v = [
                    a.index("vertex index 1")?,
                    a.index("vertex index 2")?,
                    a.index("vertex index 3")?,
                ];
                Node::Triangles {
                    m: None,
                    tris: vec![(v, m)],
                }
            }
            "#shape_triangles" => {
                let m = a.index("the material index")?;
                a.done()?;
                let list = self.expect_shape(d)?;
                Node::Triangles {
                    m: Some(m),
                    tris: triangles(&list.node),
                }
            }
            "#shape_triangles_begin" => {
                let m = a.index("the material index")?;
                a.done()?;
                let inner = self.until(d, "#shape_triangles_end")?;
                Node::Triangles {
                    m: Some(m),
                    tris: inner.iter().flat_map(triangles).collect(),
                }
            }
            "#shape_list_begin" => {
                a.done()?;
                Node::Group(self.until(d, "#shape_list_end")?)
            }
            "#group_begin" => {
                let m = a.matrix(false)?;
                a.done()?;
                Node::Affine(m, Box::new(Node::Group(self.until(d, "#group_end")?)))
            }
            "#joint_begin" => {
                // V2 animation: the rest pose (the joint's own transform is keyed).
                self.file.warnings.push(format!(
                    "{}:{}: #joint_begin is animated; snell renders its rest pose",
                    self.path.display(),
                    d.at
                ));
                while a.len() > 0 && a.word("").is_ok() {}
                Node::Group(self.until(d, "#joint_end")?)
            }
            "#static_affine" => {
                let m = a.matrix(true)?;
                a.done()?;
                let inner = self.expect_shape(d)?;
                Node::Affine(m, Box::new(inner.node))
            }
            "#dynamic_affine" => {
                let key = a.word("the name of the key-framed transform")?;
                a.done()?;
                self.file.warnings.push(format!(
                    "{}:{}: #dynamic_affine {} is animated; snell renders its rest pose (the identity)",
                    self.path.display(),
                    d.at,
                    key.text
                ));
                self.expect_shape(d)?.node
            }
            "#ray_file_instance" => Node::Instance(a.index("the index of the #ray_file")?),
            "#shape_union" | "#shape_intersection" => {
                a.done()?;
                let list = self.expect_shape(d)?;
                let parts = match list.node {
                    Node::Group(g) => g,
                    other => vec![other],
                };
                let op = if d.name == "#shape_union" {
                    Boolean::Union
                } else {
                    Boolean::Intersection
                };
                Node::Boolean(op, parts)
            }
            "#shape_difference" => {
                a.done()?;
                let first = self.expect_shape(d)?;
                let second = self.expect_shape(d)?;
                Node::Boolean(Boolean::Difference, vec![first.node, second.node])
            }
            "#shape_list_end" | "#group_end" | "#shape_triangles_end" | "#joint_end" => {
                return Err(self.error(d.at, format!("{} with no list open", d.name)));
            }
            other => {
                return Err(self.error(
                    d.at,
                    format!(
                        "unknown directive `{other}`; .ray files have #camera, #light_*, #material, #texture, #vertex, \
                         #ray_file, #shape_*, #static_affine, #ray_file_instance and #group_begin (docs/scene-format.md)"
                    ),
                ));
            }
        };
        a.done()?;
        Ok(Some(Placed { node, name }))
    }
}

/// The triangles of a mesh's list, flattened through nested lists.
fn triangles(node: &Node) -> Vec<([Index; 3], Option<Index>)> {
    match node {
        Node::Triangles { tris, .. } => tris.clone(),
        Node::Group(g) => g.iter().flat_map(triangles).collect(),
        _ => Vec::new(),
    }
}

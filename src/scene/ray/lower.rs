//! From [`RayFile`]s to the scene: materials and lights as spectra, the shape tree
//! lowered under its transforms, and every `#ray_file` built once into its own BVH
//! and placed by `#ray_file_instance` (a two-level BVH).

use super::parse::*;
use super::parts::{framing_camera, headlight, is_placeholder, light, material};
use super::read::read;
use crate::accel::{Accel, Instance};
use crate::geometry::{
    Block, Corners, Csg, CsgChild, CsgOp, Frustum, Geometry, ObjectSpace, Primitive, Solid, SolidShape, Sphere, Torus,
    Transform,
};
use crate::ior::named_glass;
use crate::scene::{Camera, LoadOptions, Location, Material, Scene, SceneError, SceneParts};
use crate::spectrum::{Spectrum, rgb_illuminant};
use crate::texture::TextureCache;
use glam::{DAffine3, DVec3, Vec2, Vec3A};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Sub-files nested deeper than this are refused (a chain of includes, not a cycle,
/// which is caught at once).
const MAX_NESTING: usize = 64;

/// The resolution the course renders at when the command line gives none.
const DEFAULT_RESOLUTION: (u32, u32) = (640, 480);

/// What loading a tree of files shares.
struct Loader {
    /// Textures resolve against the top-level file's folder.
    top_dir: PathBuf,
    materials: Vec<Material>,
    inputs: Vec<PathBuf>,
    warnings: Vec<String>,
    textures: TextureCache,
    /// Every sub-file built so far, by path: each is built once however often it
    /// is placed.
    built: HashMap<PathBuf, Option<Arc<Accel>>>,
    /// The files being read, outermost first, to refuse a file that includes itself.
    stack: Vec<PathBuf>,
    /// Missing sub-files and textures are left out, with a warning.
    allow_missing: bool,
}

/// One file's indices resolved to the loader's: its materials' offset, its
/// textures, its sub-scenes.
struct Local<'f> {
    path: &'f Path,
    file: &'f RayFile,
    material_offset: u32,
    subs: Vec<Option<Arc<Accel>>>,
}

fn invalid(path: &Path, at: Location, message: impl Into<String>) -> SceneError {
    SceneError::Invalid {
        path: path.to_owned(),
        at,
        message: message.into(),
    }
}

/// The scene of the `.ray` text of `path`.
pub fn parse(text: &str, path: &Path, options: &LoadOptions) -> Result<Scene, SceneError> {
    let file = read(text, path)?;
    let top_dir = path.parent().unwrap_or(Path::new(".")).to_owned();
    let mut loader = Loader {
        top_dir,
        materials: Vec::new(),
        inputs: Vec::new(),
        warnings: Vec::new(),
        textures: TextureCache::default(),
        built: HashMap::new(),
        stack: vec![path.to_owned()],
        allow_missing: options.allow_missing,
    };
    loader.warnings.append(&mut file.warnings.clone());
    let mut geometry = Geometry::default();
    let mut objects = Vec::new();
    loader.lower_file(&file, path, &mut geometry, Some(&mut objects))?;

    let variant = file.variant.unwrap_or(Variant::V4);
    let mut lights = Vec::new();
    for l in &file.lights {
        lights.push(light(l).map_err(|m| invalid(path, l.at, m))?);
    }
    let (width, height) = DEFAULT_RESOLUTION;
    let bounds = geometry
        .prims
        .iter()
        .map(Primitive::bounds)
        .reduce(|a, b| (a.0.min(b.0), a.1.max(b.1)));
    let camera = match &file.camera {
        Some(c) if !is_placeholder(c) => {
            let p = c.position.as_vec3a();
            let fov = c.fov.to_degrees() as f32;
            if !(fov > 0.0 && fov < 180.0) {
                return Err(invalid(
                    path,
                    c.at,
                    format!(
                        "the camera's field of view is {} radians; it must be between 0 and π",
                        c.fov
                    ),
                ));
            }
            Camera::new(p, p + c.forward.as_vec3a(), c.up.as_vec3a(), fov, width, height).ok_or_else(|| {
                invalid(
                    path,
                    c.at,
                    "the camera's forward and up directions must be non-zero and not parallel",
                )
            })?
        }
        _ => {
            loader.warnings.push(format!(
                "{}: the file has no camera (or the all-zero one of a sub-file); snell frames the scene from +z",
                path.display()
            ));
            framing_camera(bounds, width, height)
        }
    };
    if lights.is_empty() {
        loader.warnings.push(format!(
            "{}: the file has no lights; snell lights it with a white light from the camera",
            path.display()
        ));
        lights.push(headlight(&camera));
    }
    let background = match (file.background, variant) {
        (Some(rgb), _) => rgb_illuminant(rgb),
        // V2's background is white unless the file says otherwise (RAY.md).
        (None, Variant::V2) => rgb_illuminant([1.0; 3]),
        (None, _) => Spectrum::ZERO,
    };
    let mut ambients: Vec<Spectrum> = lights.iter().map(|l| l.ambient.clone()).collect();
    if let Some(a) = file.ambient {
        ambients.push(rgb_illuminant(a));
    }
    let ambient = Spectrum::sum(ambients.iter());
    Scene::assemble(
        path,
        SceneParts {
            camera,
            lights,
            materials: loader.materials,
            background,
            ambient,
            geometry,
            objects,
            render: Default::default(),
            inputs: loader.inputs,
            warnings: loader.warnings,
        },
    )
}

impl Loader {
    /// Lower `file` (read from `path`) into `out`; the top-level file also names its
    /// objects.
    fn lower_file(
        &mut self,
        file: &RayFile,
        path: &Path,
        out: &mut Geometry,
        mut objects: Option<&mut Vec<String>>,
    ) -> Result<(), SceneError> {
        // Textures, resolved against the top-level file's folder
        let mut textures = Vec::new();
        for (name, at) in &file.textures {
            let p = self.top_dir.join(name);
            if self.allow_missing && !p.exists() {
                self.warnings.push(format!(
                    "{}:{at}: #texture {name}: {} does not exist; left out (--allow-missing)",
                    path.display(),
                    p.display()
                ));
                textures.push(None);
                continue;
            }
            self.inputs.push(p.clone());
            textures.push(Some(
                self.textures
                    .image(&p)
                    .map_err(|m| invalid(path, *at, format!("#texture {name}: {m}")))?,
            ));
        }
        // Materials, appended to the scene's
        let material_offset = self.materials.len() as u32;
        let stem = path
            .file_name()
            .map_or("ray".into(), |n| n.to_string_lossy().into_owned());
        for (i, m) in file.materials.iter().enumerate() {
            let texture = match m.texture {
                None => None,
                Some(t) => textures.get(t.value as usize).cloned().ok_or_else(|| {
                    invalid(
                        path,
                        t.at,
                        format!(
                            "texture index {} is not one of this file's {} #texture lines{}",
                            t.value,
                            textures.len(),
                            if textures.is_empty() {
                                String::new()
                            } else {
                                format!(" (0 to {})", textures.len() - 1)
                            }
                        ),
                    )
                })?,
            };
            let mut mat = material(m, texture);
            if !m.text.is_empty() {
                match named_glass(&m.text) {
                    Some(ior) if !m.transparent.iter().all(|t| *t == 0.0) => mat.ior = ior,
                    Some(_) => {}
                    None => self.warnings.push(format!(
                        "{}:{}: the material's text `!{}!` is not a glass snell knows; its ir {} is used",
                        path.display(),
                        m.at,
                        m.text,
                        m.ior
                    )),
                }
            }
            mat.name = format!("{stem}/material{i}");
            self.materials.push(mat);
        }
        // Sub-files, each built once
        let dir = path.parent().unwrap_or(Path::new("."));
        let mut subs = Vec::new();
        for (name, at) in &file.ray_files {
            subs.push(self.sub_file(&dir.join(name), path, *at)?);
        }
        let local = Local {
            path,
            file,
            material_offset,
            subs,
        };
        for (k, shape) in file.shapes.iter().enumerate() {
            if let Some(names) = objects.as_deref_mut() {
                out.begin_object();
                names.push(match &shape.node {
                    Node::Instance(i) => file
                        .ray_files
                        .get(i.value.max(0) as usize)
                        .map_or_else(|| format!("instance{k}"), |f| f.0.clone()),
                    _ => format!("{}{k}", shape.name),
                });
            }
            self.node(&local, &shape.node, DAffine3::IDENTITY, out)?;
        }
        Ok(())
    }

    /// The BVH of sub-file `path` (named at `at` in `from`), built on first use;
    /// None when it has no shapes.
    fn sub_file(&mut self, path: &Path, from: &Path, at: Location) -> Result<Option<Arc<Accel>>, SceneError> {
        let key = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_owned());
        if let Some(b) = self.built.get(&key) {
            return Ok(b.clone());
        }
        if self
            .stack
            .iter()
            .any(|p| std::fs::canonicalize(p).unwrap_or_else(|_| p.clone()) == key)
        {
            return Err(invalid(
                from,
                at,
                format!("#ray_file {} includes itself", path.display()),
            ));
        }
        if self.allow_missing && !path.exists() {
            self.warnings.push(format!(
                "{}:{at}: #ray_file {} does not exist; left out (--allow-missing)",
                from.display(),
                path.display()
            ));
            self.built.insert(key, None);
            return Ok(None);
        }
        if self.stack.len() > MAX_NESTING {
            return Err(invalid(
                from,
                at,
                format!("#ray_file {}: sub-files nest deeper than {MAX_NESTING}", path.display()),
            ));
        }
        let text = crate::input::read_text(path, crate::input::MAX_SCENE_BYTES, "a .ray sub-file")
            .map_err(|e| invalid(from, at, format!("#ray_file {}: {e}", path.display())))?;
        self.inputs.push(path.to_owned());
        let file = read(&text, path)?;
        self.warnings.extend(file.warnings.iter().cloned());
        self.stack.push(path.to_owned());
        let mut geometry = Geometry::default();
        self.lower_file(&file, path, &mut geometry, None)?;
        self.stack.pop();
        if geometry.prims.is_empty() {
            self.warnings
                .push(format!("{}: the sub-file has no shapes", path.display()));
            self.built.insert(key, None);
            return Ok(None);
        }
        geometry
            .check_extent()
            .map_err(|m| invalid(from, at, format!("#ray_file {}: {m}", path.display())))?;
        let accel = Arc::new(Accel::build(geometry));
        self.built.insert(key, Some(accel.clone()));
        Ok(Some(accel))
    }

    fn material_index(&self, local: &Local, m: Index) -> Result<u32, SceneError> {
        let n = local.file.materials.len();
        if m.value < 0 || m.value as usize >= n {
            return Err(invalid(
                local.path,
                m.at,
                format!(
                    "material index {} is not one of this file's {n} #material lines{}",
                    m.value,
                    if n == 0 {
                        String::new()
                    } else {
                        format!(" (0 to {})", n - 1)
                    }
                ),
            ));
        }
        Ok(local.material_offset + m.value as u32)
    }

    /// The object space of a shape centred at `c` under `m`.
    fn space(local: &Local, m: DAffine3, c: DVec3, at: Location) -> Result<ObjectSpace, SceneError> {
        ObjectSpace::new(m * DAffine3::from_translation(c))
            .ok_or_else(|| invalid(local.path, at, "the shape's transform is singular"))
    }

    /// Lower one node under the transform `m`.
    fn node(&mut self, local: &Local, node: &Node, m: DAffine3, out: &mut Geometry) -> Result<(), SceneError> {
        let at = node_at(node).unwrap_or(Location { line: 1, column: 1 });
        match node {
            Node::Group(list) => {
                for n in list {
                    self.node(local, n, m, out)?;
                }
            }
            Node::Affine(a, inner) => {
                let combined = m * *a;
                if combined.matrix3.determinant() == 0.0 || !combined.is_finite() {
                    return Err(invalid(
                        local.path,
                        at,
                        "this transform (with those around it) is singular",
                    ));
                }
                self.node(local, inner, combined, out)?;
            }
            Node::Instance(k) => {
                let sub = local
                    .subs
                    .get(k.value.max(0) as usize)
                    .filter(|_| k.value >= 0)
                    .ok_or_else(|| {
                        invalid(
                            local.path,
                            k.at,
                            format!(
                                "#ray_file_instance {} names none of this file's {} #ray_file lines",
                                k.value,
                                local.subs.len()
                            ),
                        )
                    })?;
                if let Some(accel) = sub {
                    let space =
                        ObjectSpace::new(m).ok_or_else(|| invalid(local.path, k.at, "the transform is singular"))?;
                    if let Some(i) = Instance::new(accel.clone(), space) {
                        out.prims.push(Primitive::Instance(Box::new(i)));
                    }
                }
            }
            Node::Triangles { m: mesh_m, tris } => self.triangles(local, *mesh_m, tris, m, out)?,
            // Solids and booleans of them
            _ => out.prims.push(match self.csg_child(local, node, m)? {
                CsgChild::Sphere(s) => Primitive::Sphere(s),
                CsgChild::Solid(s) => Primitive::Solid(s),
                CsgChild::Csg(c) => Primitive::Csg(Box::new(c)),
            }),
        }
        Ok(())
    }

    /// A solid node (sphere, box, cylinder, cone, torus, or a boolean of solids).
    fn csg_child(&mut self, local: &Local, node: &Node, m: DAffine3) -> Result<CsgChild, SceneError> {
        let at = node_at(node).unwrap_or(Location { line: 1, column: 1 });
        let solid = |this: &Self, mi: Index, c: DVec3, shape: SolidShape| -> Result<CsgChild, SceneError> {
            let material = this.material_index(local, mi)?;
            Ok(CsgChild::Solid(Box::new(Solid::new(
                shape,
                Self::space(local, m, c, mi.at)?,
                material,
            ))))
        };
        match node {
            Node::Sphere { m: mi, c, r } => {
                let material = self.material_index(local, *mi)?;
                let a = m.matrix3;
                let tf = Transform::new(glam::Affine3A {
                    matrix3: glam::Mat3A::from_cols(a.x_axis.as_vec3a(), a.y_axis.as_vec3a(), a.z_axis.as_vec3a()),
                    translation: m.translation.as_vec3a(),
                })
                .ok_or_else(|| invalid(local.path, mi.at, "the sphere's transform is singular"))?;
                Ok(CsgChild::Sphere(Sphere::new(c.as_vec3a(), *r as f32, material, &tf)))
            }
            Node::Box { m: mi, c, size } => solid(self, *mi, *c, SolidShape::Block(Block { half: *size * 0.5 })),
            Node::Cylinder { m: mi, c, r, h } => solid(self, *mi, *c, SolidShape::Frustum(Frustum::cylinder(*r, *h))),
            Node::Cone { m: mi, c, r, h } => solid(self, *mi, *c, SolidShape::Frustum(Frustum::cone(*r, *h))),
            Node::Torus { m: mi, c, inner, outer } => {
                if inner >= outer {
                    return Err(invalid(
                        local.path,
                        mi.at,
                        format!(
                            "a torus's inner (tube) radius {inner} must be smaller than its outer (ring) radius {outer}"
                        ),
                    ));
                }
                solid(
                    self,
                    *mi,
                    *c,
                    SolidShape::Torus(Torus {
                        ring: *outer,
                        tube: *inner,
                    }),
                )
            }
            Node::Affine(a, inner) => self.csg_child(local, inner, m * *a),
            Node::Group(list) | Node::Boolean(Boolean::Union, list) => self.boolean(local, CsgOp::Union, list, m, at),
            Node::Boolean(Boolean::Intersection, list) => self.boolean(local, CsgOp::Intersection, list, m, at),
            Node::Boolean(Boolean::Difference, list) => self.boolean(local, CsgOp::Difference, list, m, at),
            Node::Triangles { .. } | Node::Instance(_) => Err(invalid(
                local.path,
                at,
                "#shape_union, #shape_intersection and #shape_difference combine closed solids (spheres, boxes, \
                 cylinders, cones, tori); triangles and #ray_file_instance can not take part",
            )),
        }
    }

    fn boolean(
        &mut self,
        local: &Local,
        op: CsgOp,
        list: &[Node],
        m: DAffine3,
        at: Location,
    ) -> Result<CsgChild, SceneError> {
        let mut children = Vec::new();
        for n in list {
            children.push(self.csg_child(local, n, m)?);
        }
        if children.len() == 1 && op != CsgOp::Difference {
            return Ok(children.pop().expect("one child"));
        }
        Csg::new(op, children).map(CsgChild::Csg).ok_or_else(|| {
            invalid(
                local.path,
                at,
                format!(
                    "a boolean needs 1 to {} solids ({} for a difference)",
                    crate::geometry::MAX_CSG_CHILDREN,
                    2
                ),
            )
        })
    }

    fn triangles(
        &mut self,
        local: &Local,
        mesh_m: Option<Index>,
        tris: &[([Index; 3], Option<Index>)],
        m: DAffine3,
        out: &mut Geometry,
    ) -> Result<(), SceneError> {
        let vertices = &local.file.vertices;
        let normal_m = m.matrix3.inverse().transpose();
        let mut skipped = 0;
        for (idx, own_m) in tris {
            let mi = own_m.or(mesh_m).ok_or_else(|| {
                invalid(
                    local.path,
                    idx[0].at,
                    "#shape_triangle outside #shape_triangles needs a material index first: `#shape_triangle m i j k`",
                )
            })?;
            let material = self.material_index(local, mi)?;
            for i in idx {
                if i.value < 0 || i.value as usize >= vertices.len() {
                    return Err(invalid(
                        local.path,
                        i.at,
                        format!(
                            "vertex index {} is not one of this file's {} #vertex lines",
                            i.value,
                            vertices.len()
                        ),
                    ));
                }
            }
            let v = idx.map(|i| vertices[i.value as usize]);
            let p = v.map(|v| m.transform_point3(v.position).as_vec3a());
            let n = v.map(|v| (normal_m * v.normal).try_normalize().map(|n| n.as_vec3a()));
            let normals = (n.iter().all(Option::is_some)).then(|| n.map(|n| n.unwrap_or(Vec3A::Y)));
            let uvs = Some(v.map(|v| Vec2::new(v.uv[0] as f32, v.uv[1] as f32)));
            if out.add_triangle_with(p, material, Corners { normals, uvs }).is_err() {
                skipped += 1;
            }
        }
        if skipped > 0 {
            self.warnings.push(format!(
                "{}: skipped {skipped} triangles with no area",
                local.path.display()
            ));
        }
        Ok(())
    }
}

/// Where a node was written, when it knows.
fn node_at(node: &Node) -> Option<Location> {
    match node {
        Node::Sphere { m, .. }
        | Node::Box { m, .. }
        | Node::Cylinder { m, .. }
        | Node::Cone { m, .. }
        | Node::Torus { m, .. } => Some(m.at),
        Node::Triangles { tris, .. } => tris.first().map(|t| t.0[0].at),
        Node::Instance(k) => Some(k.at),
        Node::Affine(_, inner) => node_at(inner),
        Node::Group(l) | Node::Boolean(_, l) => l.first().and_then(node_at),
    }
}

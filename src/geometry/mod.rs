//! Shapes and the ray–shape intersection code, with floating-point error bounds on
//! every hit point so that spawned rays never re-hit the surface they leave.
//!
//! Shapes are a closed set ([`Primitive`]): each variant's data and math live in its
//! own file. Scene-level shapes (quads, OBJ meshes) are lowered into these primitives
//! when the scene is loaded (see `scene::build`).

mod cone;
mod mesh;
mod polygon;
mod sphere;
mod transform;
mod triangle;

pub use cone::Cone;
pub use mesh::{MeshData, load_obj};
pub use polygon::{PolygonError, triangulate};
pub use sphere::Sphere;
pub use transform::Transform;
pub use triangle::{Triangle, TriangleHit, WoopRay};

use glam::Vec3A;

/// A ray with unit direction `d`.
#[derive(Clone, Copy, Debug)]
pub struct Ray {
    pub o: Vec3A,
    pub d: Vec3A,
}

impl Ray {
    pub fn new(o: Vec3A, d: Vec3A) -> Ray {
        Ray { o, d }
    }

    pub fn at(&self, t: f32) -> Vec3A {
        self.o + self.d * t
    }
}

/// What a ray hit, with what the shading code needs.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceHit {
    /// Distance along the (unit) ray direction.
    pub t: f32,
    /// The hit point.
    pub p: Vec3A,
    /// A bound on the absolute error of each component of `p`.
    pub p_error: Vec3A,
    /// Unit geometric normal; it points out of closed shapes.
    pub ng: Vec3A,
    /// Unit shading normal (interpolated for smooth meshes), in ng's hemisphere.
    pub ns: Vec3A,
    /// Index into the scene's materials.
    pub material: u32,
}

/// One place where a ray crosses a surface: the distance, and whether the ray goes
/// in there (against the outward normal).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cross {
    pub t: f32,
    pub entering: bool,
}

/// The primitives the BVH holds.
#[derive(Clone, Debug)]
pub enum Primitive {
    Sphere(Sphere),
    Triangle(Triangle),
    /// Boxed: cones are rare and larger than the other two.
    Cone(Box<Cone>),
}

impl Primitive {
    pub fn material(&self) -> u32 {
        match self {
            Primitive::Sphere(s) => s.material,
            Primitive::Triangle(t) => t.material,
            Primitive::Cone(c) => c.material,
        }
    }

    pub fn bounds(&self) -> (Vec3A, Vec3A) {
        match self {
            Primitive::Sphere(s) => s.bounds(),
            Primitive::Triangle(t) => t.bounds(),
            Primitive::Cone(c) => c.bounds(),
        }
    }
}

/// Geometry lowered from a scene: primitives, plus the per-vertex normals of smooth
/// triangles (indexed by [`Triangle::normals`]).
#[derive(Clone, Debug, Default)]
pub struct Geometry {
    pub prims: Vec<Primitive>,
    pub normals: Vec<[Vec3A; 3]>,
}

/// γ(n) = nε / (1 − nε), the bound on the relative error of n floating-point
/// operations (Higham; pbrt-v4 §6.8), with ε = 2⁻²⁴ for f32.
#[inline]
pub const fn gamma(n: i32) -> f32 {
    let e = f32::EPSILON * 0.5 * n as f32;
    e / (1.0 - e)
}

/// The origin of a ray leaving a surface toward `w`: `p` pushed along the geometric
/// normal by the projection of its error box onto the normal, to the side `w` goes,
/// then rounded one ulp further away (pbrt-v4 §6.8.6). This is the smallest offset
/// that is provably outside the error box, so it holds at any scene scale.
#[inline]
pub fn spawn_origin(p: Vec3A, p_error: Vec3A, ng: Vec3A, w: Vec3A) -> Vec3A {
    let d = ng.abs().dot(p_error);
    let mut offset = ng * d;
    if w.dot(ng) < 0.0 {
        offset = -offset;
    }
    let po = p + offset;
    let bump = |v: f32, o: f32| {
        if o > 0.0 {
            v.next_up()
        } else if o < 0.0 {
            v.next_down()
        } else {
            v
        }
    };
    Vec3A::new(bump(po.x, offset.x), bump(po.y, offset.y), bump(po.z, offset.z))
}

impl Geometry {
    /// Add one triangle; degenerate or non-finite ones are refused.
    pub fn add_triangle(&mut self, p: [Vec3A; 3], material: u32, normals: Option<[Vec3A; 3]>) -> Result<(), String> {
        if p.iter().any(|v| !v.is_finite()) {
            return Err("a vertex is not finite after the transform".into());
        }
        if (p[1] - p[0]).cross(p[2] - p[0]).length_squared() == 0.0 {
            return Err("the triangle is degenerate (its vertices are collinear)".into());
        }
        let normals = normals.map(|n| {
            self.normals.push(n);
            (self.normals.len() - 1) as u32
        });
        self.prims.push(Primitive::Triangle(Triangle { p, normals, material }));
        Ok(())
    }

    /// Add a mesh placed by `tf`, smooth-shaded when `smooth` and the mesh has normals;
    /// degenerate faces are dropped. Returns how many triangles were added.
    pub fn add_mesh(&mut self, mesh: &MeshData, tf: &Transform, material: u32, smooth: bool) -> usize {
        let positions: Vec<Vec3A> = mesh.positions.iter().map(|p| tf.point(*p)).collect();
        let normals: Vec<Vec3A> = mesh
            .normals
            .iter()
            .map(|n| if *n == Vec3A::ZERO { *n } else { tf.normal(*n) })
            .collect();
        let mut added = 0;
        for t in &mesh.triangles {
            let p = t.map(|i| positions[i as usize]);
            let n = t.map(|i| normals[i as usize]);
            let n = (smooth && n.iter().all(|v| *v != Vec3A::ZERO)).then_some(n);
            added += self.add_triangle(p, material, n).is_ok() as usize;
        }
        added
    }
}

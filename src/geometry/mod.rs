//! Shapes and the ray–shape intersection code, with floating-point error bounds on
//! every hit point so that spawned rays never re-hit the surface they leave.
//!
//! Shapes are a closed set ([`Primitive`]): each variant's data and math live in its
//! own file. Scene-level shapes (quads, OBJ meshes) are lowered into these primitives
//! when the scene is loaded (see `scene::build`).

mod block;
mod cone;
mod csg;
mod cylinder;
mod mesh;
mod object_space;
mod polygon;
mod solid;
mod sphere;
mod torus;
mod transform;
mod triangle;

pub use block::Block;
pub use cone::Cone;
pub use csg::{Csg, CsgChild, CsgOp, MAX_CSG_CHILDREN};
pub use cylinder::Frustum;
pub use mesh::{MeshData, MeshError, load_obj, read_obj};
pub use object_space::ObjectSpace;
pub use polygon::{PolygonError, triangulate};
pub use solid::{Shape, Solid, SolidShape};
pub use sphere::Sphere;
pub use torus::Torus;
pub use transform::Transform;
pub use triangle::{Triangle, TriangleHit, WoopRay};

use crate::accel::Instance;
use crate::stats::RayCounts;
use glam::{Vec2, Vec3A};
use std::ops::ControlFlow;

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
    /// Texture coordinates (each shape's file says how it maps them).
    pub uv: Vec2,
    /// Index into the scene's materials.
    pub material: u32,
    /// Index into the scene's objects (set by the BVH, 0 from a shape alone).
    pub object: u32,
    /// The primitive hit, when it is a triangle, a sphere or a cone of the scene's
    /// own BVH (not of an instance), for [`SurfaceHit::leaving`]; [`NO_PRIM`]
    /// otherwise.
    pub prim: u32,
    /// Whether that primitive is part of a convex solid's boundary (a sphere, a
    /// cone's side), which a ray meets again only if it leaves into the solid; a
    /// triangle's plane is met by a ray leaving it nowhere else.
    pub convex: bool,
}

impl SurfaceHit {
    /// The primitive that a ray spawned here in direction `d` can never meet again,
    /// and whose test its BVH walks may skip: the triangle, or the sphere or cone
    /// when `d` leaves it (along the outward normal); [`NO_PRIM`] when there is none.
    #[inline]
    pub fn leaving(&self, d: Vec3A) -> u32 {
        if !self.convex || d.dot(self.ng) > 0.0 {
            self.prim
        } else {
            NO_PRIM
        }
    }
}

/// No primitive: what [`SurfaceHit::prim`] holds for curved surfaces and instances,
/// and what a camera ray skips.
pub const NO_PRIM: u32 = u32::MAX;

/// One place where a ray crosses a surface: the distance, and whether the ray goes
/// in there (against the outward normal).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cross {
    pub t: f32,
    pub entering: bool,
}

/// A ray prepared once for every primitive test: the watertight triangle test's
/// shear is computed here, not per triangle.
#[derive(Clone, Copy, Debug)]
pub struct TestRay {
    pub ray: Ray,
    pub woop: WoopRay,
}

impl TestRay {
    #[inline]
    pub fn new(ray: &Ray) -> TestRay {
        TestRay {
            ray: *ray,
            woop: WoopRay::new(ray),
        }
    }
}

/// A primitive's nearest crossing: its distance and what the primitive needs to
/// build the surface there (a triangle's barycentrics), or, for an instance, the
/// surface itself, already in world space.
#[derive(Clone, Copy, Debug)]
pub enum Hit {
    At { t: f32, local: [f32; 3] },
    Surface(SurfaceHit),
}

impl Hit {
    #[inline]
    pub fn t(&self) -> f32 {
        match self {
            Hit::At { t, .. } => *t,
            Hit::Surface(s) => s.t,
        }
    }

    #[inline]
    pub fn at(t: f32) -> Hit {
        Hit::At { t, local: [0.0; 3] }
    }
}

/// The per-vertex normals and texture coordinates of the triangles that have them,
/// indexed by [`Triangle::attrs`].
#[derive(Clone, Debug, Default)]
pub struct VertexAttributes {
    pub corners: Vec<Corners>,
}

/// One triangle's vertex normals (smooth shading) and uvs.
#[derive(Clone, Copy, Debug, Default)]
pub struct Corners {
    pub normals: Option<[Vec3A; 3]>,
    pub uvs: Option<[Vec2; 3]>,
}

/// The primitives the BVH holds. Every method is a one-line forward to the shape's
/// own file: adding a shape is its file plus its arm in each match here.
#[derive(Clone, Debug)]
pub enum Primitive {
    Sphere(Sphere),
    Triangle(Triangle),
    /// Boxed: cones are rare and larger than the other two.
    Cone(Box<Cone>),
    /// Boxes, capped cylinders and cones, tori, in their object space.
    Solid(Box<Solid>),
    /// A scene stored once and placed by a transform (a two-level BVH).
    Instance(Box<Instance>),
    /// A union, intersection or difference of solids.
    Csg(Box<Csg>),
}

impl Primitive {
    pub fn material(&self) -> u32 {
        match self {
            Primitive::Sphere(s) => s.material,
            Primitive::Triangle(t) => t.material,
            Primitive::Cone(c) => c.material,
            Primitive::Solid(s) => s.material,
            // Each crossing of these carries its own part's material.
            Primitive::Instance(_) | Primitive::Csg(_) => 0,
        }
    }

    /// The nearest crossing in `(0, tmax)`.
    #[inline(always)]
    pub fn intersect(&self, r: &TestRay, tmax: f32, counts: &mut RayCounts) -> Option<Hit> {
        match self {
            Primitive::Triangle(t) => t.intersect(&r.woop, tmax).map(|h| Hit::At { t: h.t, local: h.b }),
            Primitive::Sphere(s) => s.intersect(&r.ray, tmax).map(Hit::at),
            Primitive::Cone(c) => c.intersect(&r.ray, tmax).map(Hit::at),
            Primitive::Solid(s) => s.intersect(&r.ray, tmax).map(Hit::at),
            Primitive::Instance(i) => i.intersect(&r.ray, tmax, counts).map(Hit::Surface),
            Primitive::Csg(c) => c.intersect(&r.ray, tmax).map(Hit::at),
        }
    }

    /// The surface at a hit that [`Primitive::intersect`] found. Spheres and cones
    /// compute their uv only when `uvs` asks for it ([`Geometry::skip_uvs`]).
    #[inline]
    pub fn surface(&self, r: &TestRay, h: &Hit, attrs: &VertexAttributes, uvs: bool) -> SurfaceHit {
        let (t, local) = match h {
            Hit::Surface(s) => return *s,
            Hit::At { t, local } => (*t, *local),
        };
        match self {
            Primitive::Triangle(tri) => tri.surface(&TriangleHit { t, b: local }, attrs),
            Primitive::Sphere(s) => s.surface(&r.ray, t, uvs),
            Primitive::Cone(c) => c.surface(&r.ray, t, uvs),
            Primitive::Solid(s) => s.surface(&r.ray, t),
            Primitive::Csg(c) => c.surface(&r.ray, t),
            Primitive::Instance(_) => unreachable!("an instance's hit is its surface"),
        }
    }

    /// Every crossing in `(0, tmax)`, in no particular order across primitives,
    /// handed to `visit` with the material crossed, until it breaks.
    #[inline]
    pub fn crossings(
        &self,
        r: &TestRay,
        tmax: f32,
        attrs: &VertexAttributes,
        counts: &mut RayCounts,
        visit: &mut dyn FnMut(u32, Cross) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let m = self.material();
        let mut each = |c: Option<Cross>| c.map_or(ControlFlow::Continue(()), |c| visit(m, c));
        match self {
            Primitive::Triangle(tri) => each(tri.intersect(&r.woop, tmax).map(|h| Cross {
                t: h.t,
                entering: tri.faces(r.ray.d, attrs),
            })),
            Primitive::Sphere(s) => {
                let [a, b] = s.crossings(&r.ray, tmax);
                each(a)?;
                each(b)
            }
            Primitive::Cone(c) => {
                let [a, b] = c.crossings(&r.ray, tmax);
                each(a)?;
                each(b)
            }
            Primitive::Solid(s) => s.crossings(&r.ray, tmax, &mut |c| visit(m, c)),
            Primitive::Instance(i) => i.crossings(&r.ray, tmax, counts, visit),
            Primitive::Csg(c) => c.crossings(&r.ray, tmax, visit),
        }
    }

    /// The primitive's name, its smallest feature (a sphere's or cone's smallest
    /// extent, a triangle's shortest edge) and the largest coordinate it has, all in
    /// world space: what decides whether f32 can represent it where it is.
    pub fn detail(&self) -> (&'static str, f32, f32) {
        let (lo, hi) = self.bounds();
        let far = lo.abs().max(hi.abs()).max_element();
        match self {
            Primitive::Sphere(_) => ("sphere", (hi - lo).min_element() * 0.5, far),
            Primitive::Cone(_) => ("cone", (hi - lo).min_element() * 0.5, far),
            Primitive::Solid(s) => (s.shape.name(), s.detail(), far),
            // An instance's own primitives were checked when its scene was built.
            Primitive::Instance(_) => ("instance", f32::INFINITY, far),
            Primitive::Csg(_) => ("csg", (hi - lo).min_element() * 0.5, far),
            Primitive::Triangle(t) => {
                let [a, b, c] = t.p;
                (
                    "triangle",
                    (b - a).length().min((c - b).length()).min((a - c).length()),
                    far,
                )
            }
        }
    }

    pub fn bounds(&self) -> (Vec3A, Vec3A) {
        match self {
            Primitive::Sphere(s) => s.bounds(),
            Primitive::Triangle(t) => t.bounds(),
            Primitive::Cone(c) => c.bounds(),
            Primitive::Solid(s) => s.bounds(),
            Primitive::Instance(i) => i.bounds(),
            Primitive::Csg(c) => c.bounds(),
        }
    }
}

/// Geometry lowered from a scene: primitives, plus the per-vertex normals and uvs of
/// the triangles that have them.
#[derive(Clone, Debug, Default)]
pub struct Geometry {
    pub prims: Vec<Primitive>,
    pub attributes: VertexAttributes,
    /// Where each object's primitives start in `prims`, in object order (see
    /// [`Geometry::begin_object`]); primitives before the first start are object 0.
    pub object_starts: Vec<usize>,
    /// No material reads texture coordinates (none is textured), so hits on spheres
    /// and cones skip their uv: an arctangent and an arcsine per hit. False, the
    /// default, computes them.
    pub skip_uvs: bool,
}

/// γ(n) = nε / (1 − nε), the bound on the relative error of n floating-point
/// operations (Higham; pbrt-v4 §6.8), with ε = 2⁻²⁴ for f32.
#[inline]
pub const fn gamma(n: i32) -> f32 {
    let e = f32::EPSILON * 0.5 * n as f32;
    e / (1.0 - e)
}

/// `v` at unit length, or None when it is zero or not finite. It is scaled by its
/// largest component first, so that neither a tiny vector (whose squared length
/// underflows) nor a huge one (whose squared length overflows) is lost.
#[inline]
pub fn unit(v: Vec3A) -> Option<Vec3A> {
    // The plain normalisation where the squared length is a normal f32: the same bits
    // as before for every ordinary scene
    if v.length_squared().is_normal() {
        return v.try_normalize();
    }
    let m = v.abs().max_element();
    if !(m > 0.0 && m.is_finite()) {
        return None;
    }
    (v / m).try_normalize()
}

/// The unit normal of the triangle `p` by its winding, at any scale (see [`unit`]):
/// the edges are scaled before the cross product, which would otherwise overflow for
/// edges over about 4e9 and underflow below about 1e-19.
#[inline]
pub fn triangle_normal(p: [Vec3A; 3]) -> Option<Vec3A> {
    let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
    let n = e1.cross(e2);
    if n.length_squared().is_normal() {
        return n.try_normalize();
    }
    let s = e1.abs().max_element().max(e2.abs().max_element());
    if !(s > 0.0 && s.is_finite()) {
        return None;
    }
    unit((e1 / s).cross(e2 / s))
}

/// The origin of a ray leaving a surface toward `w`: `p` pushed along the geometric
/// normal by the projection of its error box onto the normal, to the side `w` goes,
/// then rounded one ulp further away (pbrt-v4 §6.8.6). This is the smallest offset
/// that is provably outside the error box, so it holds at any scene scale.
///
/// The push is at least twice the smallest normal f32 (2.4e-38). A point of an
/// axis-aligned plane through 0 (a ground at z = 0) is exact, its error bound along
/// the normal is 0, and without the floor the ray would start on the plane, inside
/// the plane's own box (which every box's padding of `f32::MIN_POSITIVE` gives a
/// thickness), and test its triangles for nothing. Far below any scene's scale, it
/// hides nothing (tests/kernel.rs, `rays_leaving_an_exact_plane_through_zero_test_nothing`).
#[inline]
pub fn spawn_origin(p: Vec3A, p_error: Vec3A, ng: Vec3A, w: Vec3A) -> Vec3A {
    let d = ng.abs().dot(p_error).max(2.0 * f32::MIN_POSITIVE);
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

/// The largest coordinate a scene may have. Beyond it the BVH builder's surface-area
/// costs (areas times primitive counts) overflow f32, and obvhs 0.4 then indexes out
/// of bounds: at 1e20 a single quad panics it. A grid of 10,000 quads reaching 1e18
/// still builds (tests/stability.rs, `extent_limit`).
pub const MAX_COORDINATE: f32 = 1e18;

/// Below this many f32 steps across, a primitive's shape is lost to rounding: a
/// sphere 16 steps across renders as a faceted blob, and one step across vanishes.
pub const MIN_STEPS: f32 = 64.0;

impl Geometry {
    /// A warning when some primitives are too small for f32 where they are: fewer than
    /// [`MIN_STEPS`] representable steps across their smallest feature. It names the
    /// worst one with its figures, and what to do.
    pub fn precision_warning(&self) -> Option<String> {
        let mut count = 0;
        let mut worst: Option<(f32, &'static str, f32, f32)> = None;
        for p in &self.prims {
            let (kind, detail, far) = p.detail();
            let step = far * f32::EPSILON;
            let steps = detail / step;
            if step > 0.0 && steps < MIN_STEPS {
                count += 1;
                if worst.is_none_or(|w| steps < w.0) {
                    worst = Some((steps, kind, detail, far));
                }
            }
        }
        let (steps, kind, detail, far) = worst?;
        Some(format!(
            "{count} of {} primitives are too small for f32 where they are (under {MIN_STEPS} representable steps across): \
             the worst, a {kind} whose smallest feature is {detail:.3e}, at {far:.3e} from the origin, spans {steps:.2} steps of {:.3e}; \
             they may render faceted or not at all. Move the scene toward the origin or scale it up.",
            self.prims.len(),
            far * f32::EPSILON
        ))
    }

    /// An error when some primitive reaches beyond ±[`MAX_COORDINATE`].
    pub fn check_extent(&self) -> Result<(), String> {
        self.check_extent_of(0..self.prims.len())
    }

    /// [`Geometry::check_extent`] for the primitives in `range` (one shape's, say).
    pub fn check_extent_of(&self, range: std::ops::Range<usize>) -> Result<(), String> {
        let reach: Vec<f32> = self.prims[range].iter().map(|p| p.detail().2).collect();
        if reach.iter().any(|r| !r.is_finite()) {
            return Err(format!(
                "a shape's coordinates or size overflow f32 (beyond 3.4e38) once placed; \
                 snell supports coordinates up to ±{MAX_COORDINATE:.0e}: scale the scene down"
            ));
        }
        let far = reach.into_iter().fold(0.0f32, f32::max);
        if far > MAX_COORDINATE {
            return Err(format!(
                "the scene reaches {far:.3e} from the origin; snell supports coordinates up to ±{MAX_COORDINATE:.0e} \
                 (the BVH's costs overflow beyond): scale the scene down"
            ));
        }
        Ok(())
    }

    /// Start a new object: the primitives added from now on belong to it. Returns its
    /// index.
    pub fn begin_object(&mut self) -> u32 {
        self.object_starts.push(self.prims.len());
        (self.object_starts.len() - 1) as u32
    }

    /// The object of every primitive, in `prims` order.
    pub fn object_of_each(&self) -> Vec<u32> {
        let mut out = Vec::with_capacity(self.prims.len());
        let mut object = 0u32;
        for i in 0..self.prims.len() {
            while (object as usize + 1) < self.object_starts.len() && self.object_starts[object as usize + 1] <= i {
                object += 1;
            }
            out.push(object);
        }
        out
    }

    /// Add one triangle; degenerate or non-finite ones are refused.
    pub fn add_triangle(&mut self, p: [Vec3A; 3], material: u32, normals: Option<[Vec3A; 3]>) -> Result<(), String> {
        self.add_triangle_with(p, material, Corners { normals, uvs: None })
    }

    /// Add one triangle with vertex normals and uvs (either may be absent).
    pub fn add_triangle_with(&mut self, p: [Vec3A; 3], material: u32, corners: Corners) -> Result<(), String> {
        if p.iter().any(|v| !v.is_finite()) {
            return Err("a vertex is not finite after the transform".into());
        }
        if triangle_normal(p).is_none() {
            return Err("the triangle is degenerate (its vertices are collinear)".into());
        }
        let attrs = (corners.normals.is_some() || corners.uvs.is_some()).then(|| {
            self.attributes.corners.push(corners);
            (self.attributes.corners.len() - 1) as u32
        });
        self.prims.push(Primitive::Triangle(Triangle { p, attrs, material }));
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

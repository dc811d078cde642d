//! The acceleration structure: a BVH of 8-wide nodes over every primitive, spheres
//! and triangles alike, built by obvhs and traversed by snell's own kernel
//! ([`wide`]).
//!
//! obvhs builds a binary tree (PLOC and reinsertion); snell collapses it into 8-wide
//! nodes with full-precision boxes and leaves of up to eight triangles ([`collapse`])
//! and walks it with its own 8-wide node test, near to far for closest hits, and stopping early
//! for shadow rays. The node test counts boxes from t = 0 and widens every slab by
//! its rounding error, so no ray is rounded out of a box and no fixed epsilon hides a
//! small scene. Each primitive's box is padded only by the rounding of its own
//! bounds, a few ulps of its own coordinates, so a far object does not swell the
//! boxes of near ones. snell's code intersects the primitives in the leaves (the
//! watertight triangle test, the analytic sphere and cone).

use crate::geometry::{
    Cross, Geometry, Hit, NO_PRIM, Primitive, Ray, SurfaceHit, TestRay, Triangle, VertexAttributes, gamma,
};
use crate::stats::RayCounts;
use glam::Vec3A;
use obvhs::aabb::Aabb;
use obvhs::bvh2::reinsertion::ReinsertionOptimizer;
use obvhs::ploc::PlocBuilder;
use obvhs::{Boundable, BvhBuildParams};
use std::ops::ControlFlow;

mod collapse;
mod instance;
mod wide;

pub use instance::Instance;
use wide::{Baseline, Decided, Found, NodeRay, NodeTest, Root, WideBvh};

/// Padding of each primitive's box, relative to its own coordinates: bounds such as a
/// sphere's centre ± radius are rounded, and this covers that rounding many times.
const BOX_PADDING: f32 = gamma(16);

/// Each box also grows by a hashed fraction, up to this, of its extent on each axis.
/// obvhs's PLOC builder pairs each node with its cheapest neighbour and, among equal
/// costs, the last one; a row of equally spaced equal boxes (a fence, a line of
/// spheres) then has one mutual pair per pass, and the build is quadratic (200,000
/// spheres in a line: 232 s). Distinct costs make it pair about a third of the nodes
/// per pass, as for any scene. A box 0.025% larger costs traversal nothing measurable.
const TIE_BREAK: f32 = 1.0 / 4096.0;

struct PaddedBox(Aabb);

impl Boundable for PaddedBox {
    fn aabb(&self) -> Aabb {
        self.0
    }
}

/// The BVHs and the primitives, stored in their leaf order: one BVH, or two when a
/// few primitives lie far outside the rest ([`OUTLIER_DISTANCE`]).
pub struct Accel {
    parts: Vec<Part>,
    prims: Vec<Primitive>,
    /// The object each primitive belongs to, in the same order.
    objects: Vec<u32>,
    attributes: VertexAttributes,
    /// Whether hits carry texture coordinates ([`Geometry::skip_uvs`]).
    uvs: bool,
    kernel: Kernel,
}

/// Which node test the walks run ([`wide::NodeTest`]), picked by CPU detection when
/// the BVH is built: 8 lanes in AVX on an x86-64-v3 CPU (AVX2, FMA, BMI, popcnt;
/// the walk is then compiled for it, as a whole), two 4-lane halves on baseline
/// x86-64. Both give the same bits: the same IEEE operations on the same values in
/// the same order (Rust never fuses a multiply and an add), so the choice changes
/// the speed and nothing else.
#[derive(Clone, Copy, Debug)]
pub enum Kernel {
    Baseline,
    #[cfg(target_arch = "x86_64")]
    Avx(pulp::x86::V3),
}

impl Kernel {
    /// The fastest kernel this CPU runs, unless the environment variable
    /// `SNELL_KERNEL` asks for another (for comparisons): `baseline`, or `avx2`
    /// (the default where the CPU has it). Decided once per process; an unknown
    /// value, or `avx2` on a CPU without it, is said once on stderr and the
    /// fastest kernel is used.
    pub fn detect() -> Kernel {
        static KERNEL: std::sync::OnceLock<Kernel> = std::sync::OnceLock::new();
        *KERNEL.get_or_init(|| {
            let best = Kernel::best();
            match std::env::var("SNELL_KERNEL").as_deref() {
                Err(_) => best,
                Ok("baseline") => Kernel::Baseline,
                Ok("avx2") if matches!(best, Kernel::Baseline) => {
                    eprintln!("snell: SNELL_KERNEL=avx2, but this CPU has no AVX2: the baseline node test is used");
                    best
                }
                Ok("avx2") => best,
                Ok(other) => {
                    eprintln!(
                        "snell: SNELL_KERNEL={other:?} is not a node test (expected baseline or avx2): {} is used",
                        best.name()
                    );
                    best
                }
            }
        })
    }

    /// The fastest kernel this CPU runs.
    fn best() -> Kernel {
        #[cfg(target_arch = "x86_64")]
        if let Some(v3) = pulp::x86::V3::try_new() {
            return Kernel::Avx(v3);
        }
        Kernel::Baseline
    }

    /// Its name, as `SNELL_KERNEL` spells it (for messages and the kernel bench).
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Baseline => "baseline",
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx(_) => "avx2",
        }
    }
}

/// A ray's nearest hit, as [`Accel::nearest`] finds it.
#[derive(Clone, Copy, Debug)]
pub struct Nearest {
    prim: u32,
    hit: Hit,
}

impl Nearest {
    /// The primitive hit, by its index in the BVH's leaf order.
    pub fn prim(&self) -> u32 {
        self.prim
    }

    /// The distance along the ray.
    pub fn t(&self) -> f32 {
        self.hit.t()
    }
}

/// A primitive and its object, as the build moves them.
type Item = (Primitive, u32);

/// One BVH, over `prims[first..]` in its leaf order.
struct Part {
    bvh: WideBvh,
    first: usize,
}

/// A primitive whose box reaches further than this many times the size of the box of
/// the central 98% of primitive centres, from that box's centre, goes in a BVH of its
/// own. A far object stretches the box that obvhs's builder sorts Morton codes in,
/// and (before snell laid out its own full-precision boxes) made every nearby
/// subtree quantise to the same few cells of obvhs's 8-bit grid (knot.toml with one
/// sphere at 1e6: 66% more node visits). Two BVHs keep each build fitted to what is
/// in it.
const OUTLIER_DISTANCE: f32 = 64.0;

/// The deepest tree kept whole: [`Accel::build`] splits a deeper one (a chain that
/// PLOC makes of nested or coincident boxes) in two at the median, since each ray
/// would visit much of the chain. The kernel's stack grows as it needs to, so no
/// depth loses nodes. (obvhs's own traversal, used before, overwrote the top of its
/// 32-entry stack without a word.)
pub const TRAVERSAL_STACK: u32 = 32;

/// The primitives in two halves, split at the median centre along the axis on which
/// the centres spread most.
fn split_median(mut prims: Vec<Item>) -> (Vec<Item>, Vec<Item>) {
    let centre = |p: &Item| {
        let (lo, hi) = p.0.bounds();
        (lo + hi) * 0.5
    };
    let (mut lo, mut hi) = (Vec3A::splat(f32::INFINITY), Vec3A::splat(f32::NEG_INFINITY));
    for p in &prims {
        let c = centre(p);
        lo = lo.min(c);
        hi = hi.max(c);
    }
    let spread = hi - lo;
    let axis = if spread.x >= spread.y && spread.x >= spread.z {
        0
    } else if spread.y >= spread.z {
        1
    } else {
        2
    };
    let mid = prims.len() / 2;
    prims.select_nth_unstable_by(mid, |a, b| centre(a)[axis].total_cmp(&centre(b)[axis]));
    let right = prims.split_off(mid);
    (prims, right)
}

/// The most primitives for which every node of obvhs's binary tree is a candidate
/// for reinsertion ([`build_params`]).
const FULL_REINSERTION: usize = 16_384;

/// obvhs's build settings for a tree of `n` primitives: its medium build up to
/// 100,000 primitives, its fast build above. The medium build's reinsertion pass
/// takes the 5% of nodes whose move would save the most surface area; here every
/// node up to [`FULL_REINSERTION`] primitives, and a share that keeps the pass's
/// work about the same above (`FULL_REINSERTION / n`), down to obvhs's 5%. On the
/// SPD scenes the fuller pass saves 10–17% of the node visits per ray on balls, tree
/// and teapot (3–5% on the others) and traces in 0.92× the time on balls, 0.97–1.0×
/// on the others, for 3–35 ms more setup, which a render of a few rays per
/// primitive does not win back (docs/benchmarks.md, "A better tree from the same
/// build").
fn build_params(n: usize) -> BvhBuildParams {
    if n > 100_000 {
        return BvhBuildParams::fast_build();
    }
    let medium = BvhBuildParams::medium_build();
    let share = (FULL_REINSERTION as f32 / n.max(1) as f32).min(1.0);
    BvhBuildParams {
        reinsertion_batch_ratio: share.max(medium.reinsertion_batch_ratio),
        ..medium
    }
}

/// What a shadow-ray visitor decides at each crossing.
pub enum Crossing {
    /// Keep going toward the light.
    Continue,
    /// The light is blocked (or what gets through no longer matters).
    Stop,
}

impl Accel {
    /// Build the BVH (or two) over `geometry`.
    pub fn build(geometry: Geometry) -> Accel {
        let objects = geometry.object_of_each();
        let Geometry {
            prims,
            attributes,
            skip_uvs,
            ..
        } = geometry;
        let (core, outliers) = split_outliers(prims.into_iter().zip(objects).collect());
        let mut out = Accel {
            parts: Vec::new(),
            prims: Vec::new(),
            objects: Vec::new(),
            attributes,
            uvs: !skip_uvs,
            kernel: Kernel::detect(),
        };
        for group in [core, outliers] {
            if !group.is_empty() {
                out.add_part(group);
            }
        }
        out
    }

    /// A BVH over `prims`, appended.
    fn add_part(&mut self, prims: Vec<Item>) {
        if prims.len() > wide::MAX_PRIMITIVES {
            // Too many for a leaf reference: halve before building.
            let (left, right) = split_median(prims);
            self.add_part(left);
            self.add_part(right);
            return;
        }
        let boxes: Vec<PaddedBox> = prims
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let (lo, hi) = p.0.bounds();
                let rounding = lo.abs().max(hi.abs()) * BOX_PADDING + Vec3A::splat(f32::MIN_POSITIVE);
                let tie_break = (hi - lo) * (TIE_BREAK * crate::sampler::unit_hash(i as u64));
                let pad = rounding + tie_break;
                PaddedBox(Aabb::new(lo - pad, hi + pad))
            })
            .collect();
        let params = build_params(prims.len());
        // obvhs's own build without its debug validation, whose asserts are for
        // obvhs's development; the one check that matters here is the depth.
        let indices = (0..boxes.len() as u32).collect();
        let mut bvh2 = PlocBuilder::with_capacity(boxes.len()).build(
            params.ploc_search_distance,
            &boxes,
            indices,
            params.sort_precision,
            params.search_depth_threshold,
        );
        ReinsertionOptimizer::default().run(&mut bvh2, params.reinsertion_batch_ratio, None);
        let corners: Vec<(Vec3A, Vec3A)> = boxes.iter().map(|b| (b.0.min, b.0.max)).collect();
        let attributes = &self.attributes;
        let triangle = |i: usize| match &prims[i].0 {
            Primitive::Triangle(t) => Some((t.p, t.outward(attributes), t.material, prims[i].1)),
            _ => None,
        };
        // Plain spheres (no transform) go to 4-wide sphere leaves.
        let sphere = |i: usize| match &prims[i].0 {
            Primitive::Sphere(s) if s.transform.is_none() => Some((s.center, s.radius, s.material, s.inside_only)),
            _ => None,
        };
        let (bvh, order) = collapse::collapse(&bvh2, &corners, &triangle, &sphere);
        // Lay the primitives out in leaf order, so that a leaf index is a primitive
        // index.
        let first = self.prims.len();
        for &i in &order {
            let (prim, object) = &prims[i as usize];
            self.prims.push(prim.clone());
            self.objects.push(*object);
        }
        if bvh.depth() >= TRAVERSAL_STACK && prims.len() > 1 {
            // A chain too deep to walk quickly: split the primitives in two at the
            // median centre along the widest axis and give each half its BVH.
            self.prims.truncate(first);
            self.objects.truncate(first);
            let (left, right) = split_median(prims);
            self.add_part(left);
            self.add_part(right);
            return;
        }
        self.parts.push(Part { bvh, first });
    }

    /// The depth of each BVH: one, or more for far outliers and for degenerate
    /// layouts too deep for one; each less than [`TRAVERSAL_STACK`].
    pub fn depths(&self) -> Vec<u32> {
        self.parts.iter().map(|p| p.bvh.depth()).collect()
    }

    /// Each BVH's shape ([`WideBvh::shape`]): inner nodes, leaves, primitives and
    /// surface-area cost.
    pub fn shapes(&self) -> Vec<(usize, usize, usize, f64)> {
        self.parts.iter().map(|p| p.bvh.shape()).collect()
    }

    /// The box around every primitive, or None for an empty scene.
    pub fn bounds(&self) -> Option<(Vec3A, Vec3A)> {
        self.prims
            .iter()
            .map(Primitive::bounds)
            .reduce(|(a, b), (c, d)| (a.min(c), b.max(d)))
    }

    pub fn primitive_count(&self) -> usize {
        self.prims.len()
    }

    /// Run the walks with `kernel` from now on (the tests compare the kernels).
    pub fn set_kernel(&mut self, kernel: Kernel) {
        self.kernel = kernel;
    }

    /// The nearest surface in `(0, tmax)`.
    pub fn closest_hit(&self, ray: &Ray, tmax: f32) -> Option<SurfaceHit> {
        self.closest_hit_counted(ray, tmax, &mut RayCounts::default())
    }

    /// [`Accel::closest_hit`], adding the node visits and primitive tests to `counts`.
    #[inline]
    pub fn closest_hit_counted(&self, ray: &Ray, tmax: f32, counts: &mut RayCounts) -> Option<SurfaceHit> {
        closest_hit(self, ray, tmax, NO_PRIM, counts)
    }

    /// True when `ray` surely meets nothing before `tmax`: the scene is one tree
    /// and the ray enters none of its root's children (or the scene is empty).
    /// Then that node visit is counted, as [`Accel::closest_hit_counted`] counts
    /// it, so the counts are the same; otherwise nothing is. The root's test
    /// alone, without the closest-hit walk's set-up, for a camera that sees much
    /// background (jacks sees little else). A false answer says nothing: the ray
    /// may still hit nothing.
    #[inline]
    pub fn surely_misses(&self, ray: &Ray, tmax: f32, counts: &mut RayCounts) -> bool {
        match &self.parts[..] {
            [] => true,
            // The baseline node test: this one test runs outside the walks'
            // `V3::vectorize`, where the AVX test's intrinsics would not be inlined
            // (the same bits either way).
            [part] => match part.bvh.root(Baseline, &NodeRay::new(ray.o, ray.d), tmax) {
                None => true,
                Some((_, mask)) => {
                    counts.node_visits += u64::from(mask == 0);
                    mask == 0
                }
            },
            _ => false,
        }
    }

    /// [`Accel::closest_hit_counted`] for a ray spawned from a surface, `from` being
    /// the primitive it leaves and cannot meet again ([`SurfaceHit::leaving`]: a
    /// triangle, or a sphere the ray leaves outward): that primitive is not tested.
    /// The hits are the same, without the near-zero distances to the ray's own
    /// origin that the watertight test hands to its f64 fallback, and without the
    /// sphere's quadratic.
    #[inline]
    pub fn closest_hit_from(&self, ray: &Ray, tmax: f32, from: u32, counts: &mut RayCounts) -> Option<SurfaceHit> {
        closest_hit(self, ray, tmax, from, counts)
    }

    /// The nearest hit before `tmax` as a traversal kernel reports it: which
    /// primitive, how far, and where on it (a triangle's barycentrics), without the
    /// surface point, normals and texture coordinates that [`Accel::closest_hit`]
    /// builds from it. This is what Embree's `rtcIntersect1` does, and what the
    /// kernel bench races against it (tests/bench/kernel.rs).
    #[inline]
    pub fn nearest(&self, ray: &Ray, tmax: f32, counts: &mut RayCounts) -> Option<Nearest> {
        nearest_only(self, ray, tmax, counts)
    }

    /// Walk every surface crossing in `(0, tmax)` in no particular order, calling
    /// `visit` with the crossed primitive's material and the crossing, until it says
    /// stop. Returns true when the walk reached `tmax` without being stopped.
    #[inline]
    pub fn shadow(
        &self,
        ray: &Ray,
        tmax: f32,
        counts: &mut RayCounts,
        visit: impl FnMut(u32, Cross) -> Crossing,
    ) -> bool {
        self.shadow_from(ray, tmax, NO_PRIM, counts, visit)
    }

    /// [`Accel::shadow`] for a ray spawned from the primitive `from`
    /// ([`SurfaceHit::leaving`]), which is not tested ([`Accel::closest_hit_from`]).
    #[inline]
    pub fn shadow_from(
        &self,
        ray: &Ray,
        tmax: f32,
        from: u32,
        counts: &mut RayCounts,
        visit: impl FnMut(u32, Cross) -> Crossing,
    ) -> bool {
        let mut no_hint = NO_PRIM;
        self.shadow_hinted(ray, tmax, from, &mut no_hint, counts, visit)
    }

    /// [`Accel::shadow_from`] that tests the primitive `hint` first, unless it is
    /// [`NO_PRIM`] or `from`. When `visit` stops at one of its crossings, no walk
    /// follows. On return `hint` is the primitive at whose crossing `visit`
    /// stopped, or [`NO_PRIM`] when the ray reached `tmax`.
    ///
    /// This is the shadow cache of `crate::integrator::Occluders`: the last
    /// primitive that blocked a light is likely to block the next point's too. The
    /// caller hints only a primitive whose every crossing stops `visit` (an opaque
    /// one), so the answer is the walk's own: a primitive's test gives the crossings
    /// that the leaf tests give it, to the bit (tests/kernel.rs).
    #[inline]
    pub fn shadow_hinted(
        &self,
        ray: &Ray,
        tmax: f32,
        from: u32,
        hint: &mut u32,
        counts: &mut RayCounts,
        mut visit: impl FnMut(u32, Cross) -> Crossing,
    ) -> bool {
        let mut each = |m: u32, c: Cross| match visit(m, c) {
            Crossing::Continue => ControlFlow::Continue(()),
            Crossing::Stop => ControlFlow::Break(()),
        };
        shadow(self, ray, tmax, from, hint, counts, &mut each)
    }

    /// [`Accel::shadow_hinted`] for a scene whose every surface stops a shadow ray
    /// (no material transmits): whether the ray reaches `tmax` without crossing any
    /// surface. The same walk, answer, hint and counts as `shadow_hinted` with a
    /// `visit` that always says stop, without calling one through a pointer at
    /// each crossing.
    #[inline]
    pub fn occluded_hinted(&self, ray: &Ray, tmax: f32, from: u32, hint: &mut u32, counts: &mut RayCounts) -> bool {
        !unblocked(self, ray, tmax, from, hint, counts)
    }

    /// The closest-hit walk: every primitive whose box the ray enters before `tmax`,
    /// over every part, near to far, handed to `visit` with the current `tmax`, which
    /// it lowers at each hit, from the ray's [`Entry`]. Counts node visits and
    /// primitive tests.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn walk_closest<'a>(
        &'a self,
        k: impl NodeTest,
        ray: &TestRay,
        entry: &Entry,
        mut tmax: f32,
        from: u32,
        counts: &mut RayCounts,
        mut visit: impl FnMut(usize, Found<'a>, &mut f32),
    ) {
        let (mut nodes, mut tests) = (0u64, 0u64);
        for (i, part) in self.parts.iter().enumerate() {
            // The first part's root was tested with this tmax; the others' are
            // tested with the tmax as the parts before it left it.
            let root = if i == 0 {
                entry.root
            } else {
                part.bvh.root(k, &entry.ray, tmax)
            };
            if let Some(root) = root {
                part.bvh.closest(
                    k,
                    root,
                    &entry.ray,
                    &ray.woop,
                    from.wrapping_sub(part.first as u32),
                    &mut tmax,
                    (&mut nodes, &mut tests),
                    |id, hit, tmax| visit(part.first + id, hit, tmax),
                );
            }
        }
        counts.node_visits += nodes;
        counts.prim_tests += tests;
    }

    /// A closest-hit ray's way in: its node-test form and the first BVH's root test,
    /// or None (that one node visit counted) when it enters no child of the only
    /// root, so that a ray leaving the scene sets up no triangle test.
    #[inline(always)]
    fn enter(&self, k: impl NodeTest, ray: &Ray, tmax: f32, counts: &mut RayCounts) -> Option<Entry> {
        let nray = NodeRay::new(ray.o, ray.d);
        let root = self.parts.first().and_then(|p| p.bvh.root(k, &nray, tmax));
        if self.parts.len() <= 1 && root.is_none_or(|(_, mask)| mask == 0) {
            counts.node_visits += u64::from(root.is_some());
            return None;
        }
        Some(Entry { ray: nray, root })
    }

    /// The any-hit walk: every primitive whose box the ray enters before `tmax`, in
    /// no order, until `visit` breaks. Counts node visits and primitive tests.
    #[inline(always)]
    fn walk_any(
        &self,
        k: impl NodeTest,
        ray: &TestRay,
        tmax: f32,
        from: u32,
        counts: &mut RayCounts,
        mut visit: impl FnMut(usize, Option<(u32, Cross)>) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let nray = NodeRay::new(ray.ray.o, ray.ray.d);
        let (mut nodes, mut tests) = (0u64, 0u64);
        let mut flow = ControlFlow::Continue(());
        for part in &self.parts {
            let skip = from.wrapping_sub(part.first as u32);
            flow = part
                .bvh
                .any(k, &nray, &ray.woop, skip, tmax, (&mut nodes, &mut tests), |id, c| {
                    visit(part.first + id, c)
                });
            if flow.is_break() {
                break;
            }
        }
        counts.node_visits += nodes;
        counts.prim_tests += tests;
        flow
    }
}

/// A ray as the closest-hit walk starts it ([`Accel::enter`]).
struct Entry {
    ray: NodeRay,
    /// The first BVH's root test (None for an empty tree).
    root: Option<Root>,
}

/// The primitives in the core of the scene, and the outliers far outside it
/// ([`OUTLIER_DISTANCE`]); none are outliers in a scene of fewer than 8 primitives.
fn split_outliers(prims: Vec<Item>) -> (Vec<Item>, Vec<Item>) {
    if prims.len() < 8 {
        return (prims, Vec::new());
    }
    let centres: Vec<Vec3A> = prims
        .iter()
        .map(|p| {
            let (lo, hi) = p.0.bounds();
            (lo + hi) * 0.5
        })
        .collect();
    // The box of the central 98% of centres, per axis
    let (k_lo, k_hi) = (centres.len() / 100, centres.len() - 1 - centres.len() / 100);
    let mut lo = Vec3A::ZERO;
    let mut hi = Vec3A::ZERO;
    for axis in 0..3 {
        let mut v: Vec<f32> = centres.iter().map(|c| c[axis]).collect();
        lo[axis] = *v.select_nth_unstable_by(k_lo, f32::total_cmp).1;
        hi[axis] = *v.select_nth_unstable_by(k_hi, f32::total_cmp).1;
    }
    let centre = (lo + hi) * 0.5;
    let reach = (hi - lo).max_element().max(f32::MIN_POSITIVE) * OUTLIER_DISTANCE;
    let far = |p: &Item| {
        let (a, b) = p.0.bounds();
        (a - centre).abs().max((b - centre).abs()).max_element() > reach
    };
    let (outliers, core): (Vec<Item>, Vec<Item>) = prims.into_iter().partition(far);
    if core.is_empty() {
        return (outliers, Vec::new());
    }
    (core, outliers)
}

// The walks, kept out of line so that profiles can tell traversal from shading
// (tests/bench/breakdown.py); the call costs nothing measurable. Each runs its body
// with the accel's kernel: on an x86-64-v3 CPU inside `V3::vectorize`, so that the
// whole walk, its leaf tests and its visitor are compiled for AVX2 and the 8-lane
// node test's intrinsics are inlined into it (docs/benchmarks.md, "The node test
// in AVX").

/// Run `$body` with the accel's node test bound to `$k`, in a function compiled for
/// that kernel's instructions.
macro_rules! with_kernel {
    ($accel:expr, |$k:ident| $body:expr) => {
        match $accel.kernel {
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx(v3) => v3.vectorize(move || {
                let $k = v3;
                $body
            }),
            Kernel::Baseline => {
                let $k = Baseline;
                $body
            }
        }
    };
}

#[inline(never)]
fn closest_hit(accel: &Accel, ray: &Ray, tmax: f32, from: u32, counts: &mut RayCounts) -> Option<SurfaceHit> {
    with_kernel!(accel, |k| closest_hit_with(k, accel, ray, tmax, from, counts))
}

/// [`closest_hit`] with the node test `k`.
#[inline(always)]
fn closest_hit_with(
    k: impl NodeTest,
    accel: &Accel,
    ray: &Ray,
    tmax: f32,
    from: u32,
    counts: &mut RayCounts,
) -> Option<SurfaceHit> {
    let entry = accel.enter(k, ray, tmax, counts)?;
    let r = TestRay::new(ray);
    let (id, h, decided) = nearest(k, accel, &r, &entry, tmax, from, counts)?;
    if let Some(d) = decided {
        // A triangle the leaf test decided. A flat one's surface point is built from
        // the leaf, which the walk has just read, not from the primitive, which would
        // be a cache miss on a large mesh (the same values, so the same bits).
        let mut hit = if accel.attributes.corners.is_empty() {
            let triangle = Triangle {
                p: d.vertices(),
                attrs: None,
                material: d.material(),
            };
            triangle.surface(&d.hit, &accel.attributes)
        } else {
            accel.prims[id].surface(&r, &h, &accel.attributes, accel.uvs)
        };
        (hit.object, hit.prim) = (d.object(), id as u32);
        return Some(hit);
    }
    let mut hit = accel.prims[id].surface(&r, &h, &accel.attributes, accel.uvs);
    hit.object = accel.objects[id];
    match &accel.prims[id] {
        Primitive::Triangle(_) => hit.prim = id as u32,
        // A sphere, or a cone's lateral surface (one nappe: NFF refuses radii of mixed
        // sign), bounds a convex solid, which a ray leaving outward never re-enters.
        Primitive::Sphere(_) | Primitive::Cone(_) => (hit.prim, hit.convex) = (id as u32, true),
        _ => {}
    }
    Some(hit)
}

/// [`Accel::nearest`], out of line as [`closest_hit`] is.
#[inline(never)]
fn nearest_only(accel: &Accel, ray: &Ray, tmax: f32, counts: &mut RayCounts) -> Option<Nearest> {
    with_kernel!(accel, |k| {
        let entry = accel.enter(k, ray, tmax, counts)?;
        let r = TestRay::new(ray);
        nearest(k, accel, &r, &entry, tmax, NO_PRIM, counts).map(|(id, hit, _)| Nearest { prim: id as u32, hit })
    })
}

/// The closest-hit walk and its primitive tests: the nearest primitive hit before
/// `tmax` (other than `from`), where, and when the leaf test decided it, the
/// triangle's place in its leaf.
#[inline(always)]
fn nearest<'a>(
    k: impl NodeTest,
    accel: &'a Accel,
    r: &TestRay,
    entry: &Entry,
    tmax: f32,
    from: u32,
    counts: &mut RayCounts,
) -> Option<(usize, Hit, Option<Decided<'a>>)> {
    let mut best: Option<(usize, Hit, Option<Decided<'a>>)> = None;
    let mut inner = RayCounts::default();
    accel.walk_closest(k, r, entry, tmax, from, counts, |id, found, tmax| {
        if id as u32 == from {
            return;
        }
        let (hit, decided) = match found {
            Found::Triangle(d) => (
                Some(Hit::At {
                    t: d.hit.t,
                    local: d.hit.b,
                }),
                Some(d),
            ),
            Found::Sphere(t) => (Some(Hit::at(t)), None),
            Found::Test => (accel.prims[id].intersect(r, *tmax, &mut inner), None),
        };
        if let Some(h) = hit {
            *tmax = h.t();
            best = Some((id, h, decided));
        }
    });
    counts.node_visits += inner.node_visits;
    counts.prim_tests += inner.prim_tests;
    best
}

#[inline(never)]
fn shadow(
    accel: &Accel,
    ray: &Ray,
    tmax: f32,
    from: u32,
    hint: &mut u32,
    counts: &mut RayCounts,
    each: &mut dyn FnMut(u32, Cross) -> ControlFlow<()>,
) -> bool {
    with_kernel!(accel, |k| shadow_with(k, accel, ray, tmax, from, (hint, counts), each))
}

/// [`Accel::occluded_hinted`]'s walk, out of line as [`shadow`] is: true when the
/// ray reaches `tmax`.
#[inline(never)]
fn unblocked(accel: &Accel, ray: &Ray, tmax: f32, from: u32, hint: &mut u32, counts: &mut RayCounts) -> bool {
    with_kernel!(accel, |k| shadow_with(
        k,
        accel,
        ray,
        tmax,
        from,
        (hint, counts),
        &mut |_, _| ControlFlow::Break(())
    ))
}

/// [`shadow`] with the node test `k`; `hint` and `counts` as there.
#[inline(always)]
fn shadow_with<F>(
    k: impl NodeTest,
    accel: &Accel,
    ray: &Ray,
    tmax: f32,
    from: u32,
    (hint, counts): (&mut u32, &mut RayCounts),
    each: &mut F,
) -> bool
where
    F: FnMut(u32, Cross) -> ControlFlow<()> + ?Sized,
{
    let r = TestRay::new(ray);
    let mut inner = RayCounts::default();
    let hinted = accel.prims.get(*hint as usize).filter(|_| *hint != from);
    let stopped = hinted.is_some_and(|p| {
        counts.prim_tests += 1;
        p.crossings(&r, tmax, &accel.attributes, &mut inner, &mut |m, c| each(m, c))
            .is_break()
    });
    let reached = !stopped && {
        let mut blocker = NO_PRIM;
        let walked = accel.walk_any(k, &r, tmax, from, counts, |id, decided| {
            let flow = match decided {
                _ if id as u32 == from => ControlFlow::Continue(()),
                Some((material, cross)) => each(material, cross),
                None => accel.prims[id].crossings(&r, tmax, &accel.attributes, &mut inner, &mut |m, c| each(m, c)),
            };
            if flow.is_break() {
                blocker = id as u32;
            }
            flow
        });
        *hint = blocker;
        walked.is_continue()
    };
    counts.node_visits += inner.node_visits;
    counts.prim_tests += inner.prim_tests;
    reached
}

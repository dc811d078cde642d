//! snell's own 8-wide BVH and its traversal kernel.
//!
//! obvhs builds a binary tree (PLOC, reinsertion), and [`super::collapse`] turns it
//! into this one, with leaves of one or two blocks of four triangles (and blocks of
//! two to four spheres, [`SphereLeaf`]):
//!
//! - **Full-precision boxes.** Each child's box is the exact f32 union of its
//!   primitives' boxes, not the 8-bit grid of obvhs's compressed wide BVH, so a ray
//!   enters fewer boxes and no box needs unpacking on every visit.
//! - **One 8-wide test per node.** The six planes of the eight children are stored as
//!   lanes (`lo[axis]`, `hi[axis]`, two `Vec4`s of four children each), and the slab
//!   test runs over all eight children at once, with no unpacking and no shuffles,
//!   in SSE on baseline x86-64.
//! - **Near to far.** A closest-hit walk visits the children it enters in order of
//!   entry distance and skips, when it pops one, any child entered beyond the nearest
//!   hit found so far. A shadow walk needs no order and stops at the first crossing
//!   its visitor says blocks the light.
//! - **No fixed epsilon, and rounding cannot lose a box.** Boxes count from t = 0.
//!   Each near distance `(p − o)·(1/d)` is within γ₃ of its exact value (three
//!   roundings: the difference, the reciprocal, the product), and rounding keeps its
//!   sign. Each far distance is computed as `(p − o)·((1/d)(1 + 2γ₃))`, four
//!   roundings and the widening of pbrt-v4 §6.8.2, which leaves it above its exact
//!   value. So a ray enters a box whenever its exact slabs overlap, and no fixed
//!   epsilon is needed. Direction components smaller than 1e-20 are taken as
//!   ±1e-20: such a ray moves sideways by less than 1e-20 of its length.
//!
//! The stack grows as it needs to, so no tree is too deep for it;
//! [`super::Accel::build`] splits trees deeper than [`super::TRAVERSAL_STACK`]
//! anyway, as they are slow to walk.

use crate::geometry::{Cross, TriangleHit, WoopRay, gamma};
use glam::{Vec3A, Vec4};
use std::cell::Cell;
use std::ops::ControlFlow;

/// Lanes per node.
pub const WIDTH: usize = 8;

/// A leaf reference: this bit set, and either [`TRIANGLES`] and the index of a
/// [`TriangleLeaf`] in the low 30 bits, or the first primitive in the bits above a
/// two-bit count.
const LEAF: u32 = 1 << 31;
const TRIANGLES: u32 = 1 << 30;
/// In a [`TRIANGLES`] reference: the leaf is two [`TriangleLeaf`]s, this one and the
/// next (five to eight triangles), so that a subtree of up to eight costs no node.
const PAIR: u32 = 1 << 29;
const INDEX: u32 = PAIR - 1;
/// In a reference with [`LEAF`] and not [`TRIANGLES`]: the leaf is a
/// [`SphereLeaf`], whose index is in the low 29 bits.
const SPHERES: u32 = 1 << 29;

/// The most primitives one tree may hold, so that a plain leaf reference has room
/// for its first primitive below [`SPHERES`] ([`super::Accel::build`] splits larger
/// sets).
pub const MAX_PRIMITIVES: usize = 1 << 27;

/// One node: the boxes of up to eight children and what each child is.
#[derive(Clone, Debug)]
#[repr(C, align(64))]
pub struct WideNode {
    /// The children's lower planes per axis (`lo[axis][half]` holds four lanes), and
    /// their upper planes. An empty child's box is [+∞, −∞], which no ray enters.
    lo: [[Vec4; 2]; 3],
    hi: [[Vec4; 2]; 3],
    /// An inner child's node index, or a leaf reference ([`LEAF`]).
    child: [u32; WIDTH],
    /// Which lanes hold a child. An empty lane's box alone would keep every ray out,
    /// but not a ray whose slab distances are NaN (an infinite origin), which the
    /// comparisons below let in.
    used: u32,
}

/// A BVH of [`WideNode`]s; node 0 is the root. Leaf references index the
/// primitives in obvhs's leaf order, directly or through a [`TriangleLeaf`].
#[derive(Clone, Debug, Default)]
pub struct WideBvh {
    nodes: Vec<WideNode>,
    triangles: Vec<TriangleLeaf>,
    spheres: Vec<SphereLeaf>,
}

/// A leaf of two to four plain spheres (no transform; the collapse makes leaves of
/// at most three), their centres and radii as
/// lanes, so that one 4-wide pass finds the roots of all of them, with the very
/// operations of [`crate::geometry::Sphere`]'s own test, so with the same bits.
#[derive(Clone, Debug)]
pub struct SphereLeaf {
    c: [Vec4; 3],
    r: Vec4,
    material: [u32; 4],
    /// The lanes whose sphere is seen only from inside (its entry ignored).
    inside_only: u32,
    /// The leaf's first primitive; lane i is primitive `first + i`.
    first: u32,
    used: u32,
}

/// What a sphere leaf needs of a sphere: its centre, radius, material and whether
/// only its inside is seen.
pub type LeafSphere = (Vec3A, f32, u32, bool);

/// Both roots of each lane's sphere, `t0 ≤ t1`, and the lanes with a real root
/// ([`SphereLeaf::roots`]).
struct SphereRoots {
    real: u32,
    t0: [f32; 4],
    t1: [f32; 4],
}

impl SphereLeaf {
    /// Each sphere's two roots along the ray from `o` in the unit direction `d`,
    /// computed as `Sphere::roots` computes them (the same operations in the same
    /// order, lane by lane): `real` has the lanes whose discriminant is not negative.
    #[inline(always)]
    fn roots(&self, o: Vec3A, d: Vec3A) -> SphereRoots {
        let [ox, oy, oz] = o.to_array().map(Vec4::splat);
        let [dx, dy, dz] = d.to_array().map(Vec4::splat);
        let (fx, fy, fz) = (ox - self.c[0], oy - self.c[1], oz - self.c[2]);
        // Vec3A::dot's order: (x·x' + y·y') + z·z'.
        let b = (fx * dx + fy * dy) + fz * dz;
        let (px, py, pz) = (fx - dx * b, fy - dy * b, fz - dz * b);
        let r2 = self.r * self.r;
        let disc = r2 - ((px * px + py * py) + pz * pz);
        let c = ((fx * fx + fy * fy) + fz * fz) - r2;
        let q = -b - disc.sqrt().copysign(b);
        let zero = q.cmpeq(Vec4::ZERO);
        let (a0, a1) = (c / q, q);
        let ordered = a0.cmple(a1);
        let t0 = Vec4::select(zero, Vec4::ZERO, Vec4::select(ordered, a0, a1));
        let t1 = Vec4::select(zero, Vec4::ZERO, Vec4::select(ordered, a1, a0));
        SphereRoots {
            real: !disc.cmplt(Vec4::ZERO).bitmask() & self.used,
            t0: t0.to_array(),
            t1: t1.to_array(),
        }
    }

    /// For each sphere of the lanes in `keep` with a real root along `r`: its
    /// primitive, both roots, and whether its entry is seen (not an inside-only
    /// sphere).
    #[inline(always)]
    fn real_roots(&self, r: &WoopRay, keep: u32) -> impl Iterator<Item = (usize, f32, f32, bool)> + '_ {
        let roots = self.roots(r.o, r.d);
        let mut lanes = roots.real & keep;
        std::iter::from_fn(move || {
            if lanes == 0 {
                return None;
            }
            let i = lanes.trailing_zeros() as usize;
            lanes &= lanes - 1;
            let seen = self.inside_only & (1 << i) == 0;
            Some((self.first as usize + i, roots.t0[i], roots.t1[i], seen))
        })
    }
}

/// A block of up to four triangles (a leaf holds one or two), their vertices as lanes (`v[vertex][axis]`), so
/// that one 4-wide test rejects the triangles the ray passes beside.
#[derive(Clone, Debug)]
pub struct TriangleLeaf {
    v: [[Vec4; 3]; 3],
    /// Each triangle's outward normal and material, so that a shadow ray's crossing
    /// needs nothing else.
    /// (Three floats each, not a `Vec3A`, whose padding would make the block 16
    /// bytes longer with the objects below: a million-triangle mesh's shadow rays
    /// ran at 0.8× with the longer block.)
    outward: [[f32; 3]; 4],
    material: [u32; 4],
    /// Each triangle's object, for a closest hit's surface point.
    object: [u32; 4],
    /// The leaf's first primitive; lane i is primitive `first + i`.
    first: u32,
    /// Which lanes hold a triangle.
    used: u32,
}

/// What a child of a node is ([`WideBvh::children`]): a node, or a leaf of `count`
/// primitives from position `first` of the leaf order, triangles tested 4-wide or
/// others.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Child {
    Node(u32),
    Triangles { first: u32, count: u32 },
    Others { first: u32, count: u32 },
}

/// What a leaf needs of a triangle: its vertices, its outward normal, material and
/// object.
pub type LeafTriangle = ([Vec3A; 3], Vec3A, u32, u32);

impl TriangleLeaf {
    /// The lanes whose triangle the ray may cross before `tmax`. Every quantity is
    /// computed exactly as [`crate::geometry::Triangle::intersect`] computes it (the
    /// same operations on the same values, so the same bits), and a lane is rejected
    /// only where that test returns None at once, with its own numbers:
    ///
    /// - the edge functions are all non-zero and of mixed signs (the ray passes
    ///   beside the triangle);
    /// - or, all of them non-zero and every value finite, the scaled distance lies
    ///   beyond `tmax`, or the distance is negative beyond its error bound.
    ///
    /// The rest go to the scalar test, which decides them exactly as it always has:
    /// the f64 recomputation of zero edge functions, the undecided distances, the
    /// non-finite cases.
    ///
    /// Of the lanes kept, those whose hit is decided here as the scalar test decides
    /// it (all three edge functions non-zero of one sign, every value finite, the
    /// distance beyond its error bound) come with that hit's distance and
    /// barycentrics, the same bits as the scalar test's.
    #[inline(always)]
    fn test(&self, r: &WoopRay, tmax: f32, keep: u32) -> LeafTest {
        let [kx, ky, kz] = r.k;
        let (sx, sy, sz) = (Vec4::splat(r.s[0]), Vec4::splat(r.s[1]), Vec4::splat(r.s[2]));
        let o = r.o.to_array();
        let rel = |vertex: usize, axis: usize| self.v[vertex][axis] - Vec4::splat(o[axis]);
        let sheared = |vertex: usize| {
            let z = rel(vertex, kz);
            (rel(vertex, kx) - sx * z, rel(vertex, ky) - sy * z, z)
        };
        let (ax, ay, az) = sheared(0);
        let (bx, by, bz) = sheared(1);
        let (cx, cy, cz) = sheared(2);
        let u = cx * by - cy * bx;
        let v = ax * cy - ay * cx;
        let w = bx * ay - by * ax;
        let zero = Vec4::ZERO;
        let any_zero = u.cmpeq(zero) | v.cmpeq(zero) | w.cmpeq(zero);
        let negative = u.cmplt(zero) | v.cmplt(zero) | w.cmplt(zero);
        let positive = u.cmpgt(zero) | v.cmpgt(zero) | w.cmpgt(zero);
        let beside = (negative & positive) & !any_zero;
        let mut rejected = beside.bitmask();
        let used = self.used & keep;
        let open = !rejected & used;
        if open == 0 {
            return LeafTest::default();
        }
        // The distance, for the lanes still open.
        let det = u + v + w;
        let t_scaled = u * (sz * az) + v * (sz * bz) + w * (sz * cz);
        let tmax = Vec4::splat(tmax);
        let beyond = (det.cmplt(zero) & t_scaled.cmplt(tmax * det)) | (det.cmpgt(zero) & t_scaled.cmpgt(tmax * det));
        let inv_det = Vec4::ONE / det;
        let t = t_scaled * inv_det;
        let max_z = az.abs().max(bz.abs()).max(cz.abs()) * sz.abs();
        let max_x = ax.abs().max(bx.abs()).max(cx.abs());
        let max_y = ay.abs().max(by.abs()).max(cy.abs());
        let delta_z = Vec4::splat(gamma(3)) * max_z;
        let delta_x = Vec4::splat(gamma(5)) * (max_x + max_z);
        let delta_y = Vec4::splat(gamma(5)) * (max_y + max_z);
        let delta_e = Vec4::splat(2.0) * (Vec4::splat(gamma(2)) * max_x * max_y + delta_y * max_x + delta_x * max_y);
        let max_e = u.abs().max(v.abs()).max(w.abs());
        let delta_t = Vec4::splat(3.0)
            * (Vec4::splat(gamma(3)) * max_e * max_z + delta_e * max_z + delta_z * max_e)
            * inv_det.abs();
        let behind = t.cmplt(-delta_t) & t_scaled.abs().cmpgt(Vec4::splat(1e-30));
        let finite = det.is_finite_mask() & t_scaled.is_finite_mask() & t.is_finite_mask() & delta_t.is_finite_mask();
        let exact = finite & det.cmpne(zero) & !any_zero;
        let decided = (beyond | behind) & exact;
        rejected |= decided.bitmask();
        let open = !rejected & used;
        let hit = t.cmpgt(delta_t) & t_scaled.abs().cmpgt(Vec4::splat(1e-30)) & exact;
        LeafTest {
            open,
            hits: hit.bitmask() & open,
            t: t.to_array(),
            t_scaled: t_scaled.to_array(),
            det: det.to_array(),
            b: [
                (u * inv_det).to_array(),
                (v * inv_det).to_array(),
                (w * inv_det).to_array(),
            ],
        }
    }
}

/// A triangle hit that the 4-wide leaf test decided, and where the triangle lies in
/// the leaf, whose vertices the walk has just read: building the surface point from
/// them rather than from the primitive saves a cache miss per hit on a large mesh.
#[derive(Clone, Copy)]
pub struct Decided<'a> {
    pub hit: TriangleHit,
    leaf: &'a TriangleLeaf,
    lane: usize,
}

impl Decided<'_> {
    /// The triangle's vertices, the same values as its primitive's.
    #[inline]
    pub fn vertices(&self) -> [Vec3A; 3] {
        let v = &self.leaf.v;
        [0, 1, 2].map(|k| Vec3A::new(v[k][0][self.lane], v[k][1][self.lane], v[k][2][self.lane]))
    }

    /// The triangle's material.
    #[inline]
    pub fn material(&self) -> u32 {
        self.leaf.material[self.lane]
    }

    /// The triangle's object.
    #[inline]
    pub fn object(&self) -> u32 {
        self.leaf.object[self.lane]
    }
}

/// What the closest-hit walk hands its visitor for a primitive: a triangle or
/// sphere whose hit a leaf test decided (closer than the current tmax), or one for
/// the primitive's own test.
#[derive(Clone, Copy)]
pub enum Found<'a> {
    Test,
    Triangle(Decided<'a>),
    Sphere(f32),
}

/// What the 4-wide test found in a triangle leaf ([`TriangleLeaf::test`]).
#[derive(Default)]
struct LeafTest {
    /// The lanes the ray may cross.
    open: u32,
    /// Of those, the lanes whose hit is decided, with these values.
    hits: u32,
    t: [f32; 4],
    t_scaled: [f32; 4],
    det: [f32; 4],
    b: [[f32; 4]; 3],
}

/// The ray as the node test wants it: origin, inverse direction (components below
/// 1e-20 in size clamped to ±1e20, −0.0 taken as +), and which of each axis's two
/// planes is its near one.
#[derive(Clone, Copy, Debug)]
pub struct NodeRay {
    origin: [f32; 3],
    inv_d: [f32; 3],
    near_side: [usize; 3],
}

impl NodeRay {
    #[inline]
    pub fn new(origin: Vec3A, d: Vec3A) -> NodeRay {
        // Branch-free, lanes at once: the rays of a render point every way, and a
        // branch per axis is mispredicted on a third of them. The same values as
        // 1/x in f32 (one division rounds the same in any lane).
        let negative = d.cmplt(Vec3A::ZERO);
        let clamped = Vec3A::select(negative, Vec3A::splat(-1e20), Vec3A::splat(1e20));
        let inv = Vec3A::select(d.abs().cmplt(Vec3A::splat(1e-20)), clamped, Vec3A::ONE / d);
        let side = negative.bitmask();
        NodeRay {
            origin: origin.to_array(),
            inv_d: inv.to_array(),
            near_side: [
                (side & 1) as usize,
                ((side >> 1) & 1) as usize,
                ((side >> 2) & 1) as usize,
            ],
        }
    }
}

/// A root's node test ([`WideBvh::root`]): each child's entry distance and the mask
/// of the children entered.
pub type Root = ([Vec4; 2], u32);

/// 1 + 2γ₃, the widening of each far distance.
const FAR_SCALE: f32 = 1.0 + 2.0 * gamma(3);

/// How a walk runs the node test ([`WideNode::intersect`]'s arithmetic): as two
/// 4-lane halves on baseline x86-64 ([`Baseline`]), or as one 8-lane test in 256-bit
/// AVX registers ([`pulp::x86::V3`], an x86-64-v3 CPU's token). Both compute the same
/// operations on the same values in the same order, lane by lane, so they give the
/// same bits (tests/kernel.rs checks it); the walks are generic over it, and
/// [`super::Kernel`] picks one at run time.
pub trait NodeTest: Copy {
    /// Each child's entry distance and the mask of the children the ray enters.
    fn test(self, node: &WideNode, ray: &NodeRay, tmax: f32) -> ([Vec4; 2], u32);
}

/// The baseline x86-64 (SSE) node test.
#[derive(Clone, Copy, Debug, Default)]
pub struct Baseline;

impl NodeTest for Baseline {
    #[inline(always)]
    fn test(self, node: &WideNode, ray: &NodeRay, tmax: f32) -> ([Vec4; 2], u32) {
        node.intersect(ray, tmax)
    }
}

/// The 8-lane node test in AVX. `vmaxps`, `vminps` and `vcmpps` (LE, ordered,
/// signalling) are `maxps`, `minps` and `cmpleps` on eight lanes, NaN rules
/// included, and the operands go in the order [`WideNode::intersect`] gives them.
/// Outside a walk that [`pulp::x86::V3::vectorize`] runs it would still be right,
/// only slow (the intrinsics would not be inlined).
#[cfg(target_arch = "x86_64")]
impl NodeTest for pulp::x86::V3 {
    #[inline(always)]
    fn test(self, node: &WideNode, ray: &NodeRay, tmax: f32) -> ([Vec4; 2], u32) {
        use std::arch::x86_64::{__m256, _CMP_LE_OS};
        let avx = self.avx;
        let lanes = |p: &[Vec4; 2]| -> __m256 { bytemuck::cast(*p) };
        let [px, py, pz] = [0, 1, 2].map(|axis| node.planes(ray, axis));
        let o = ray.origin.map(|v| avx._mm256_set1_ps(v));
        let inv = ray.inv_d.map(|v| avx._mm256_set1_ps(v));
        let far_inv = ray.inv_d.map(|v| avx._mm256_set1_ps(v * FAR_SCALE));
        let slab = |plane: &[Vec4; 2], axis: usize, scale: &[__m256; 3]| {
            avx._mm256_mul_ps(avx._mm256_sub_ps(lanes(plane), o[axis]), scale[axis])
        };
        let t_near = avx._mm256_max_ps(
            avx._mm256_max_ps(slab(px.0, 0, &inv), slab(py.0, 1, &inv)),
            avx._mm256_max_ps(slab(pz.0, 2, &inv), avx._mm256_setzero_ps()),
        );
        let t_far = avx._mm256_min_ps(
            avx._mm256_min_ps(slab(px.1, 0, &far_inv), slab(py.1, 1, &far_inv)),
            avx._mm256_min_ps(slab(pz.1, 2, &far_inv), avx._mm256_set1_ps(tmax)),
        );
        let entered = avx._mm256_movemask_ps(avx._mm256_cmp_ps::<_CMP_LE_OS>(t_near, t_far)) as u32;
        (bytemuck::cast(t_near), entered & node.used)
    }
}

impl WideNode {
    /// The children's near planes on `axis` for `ray`, and their far planes.
    #[inline(always)]
    fn planes(&self, ray: &NodeRay, axis: usize) -> (&[Vec4; 2], &[Vec4; 2]) {
        if ray.near_side[axis] == 0 {
            (&self.lo[axis], &self.hi[axis])
        } else {
            (&self.hi[axis], &self.lo[axis])
        }
    }

    /// The entry distance of each child, and the mask of the children the ray enters
    /// in [0, tmax]. Two halves of four lanes, in glam's `Vec4` (SSE): the
    /// compiler's own vectorising of an 8-lane loop shuffled more than it computed.
    #[inline(always)]
    fn intersect(&self, ray: &NodeRay, tmax: f32) -> ([Vec4; 2], u32) {
        let mut near = [Vec4::ZERO; 2];
        let mut mask = 0u32;
        let [px, py, pz] = [0, 1, 2].map(|axis| self.planes(ray, axis));
        let o = ray.origin.map(Vec4::splat);
        let inv = ray.inv_d.map(Vec4::splat);
        let far_inv = ray.inv_d.map(|v| Vec4::splat(v * FAR_SCALE));
        for (half, near) in near.iter_mut().enumerate() {
            // max and min as SSE computes them (no NaN arises: the inverse direction
            // is finite and non-zero, and an infinite origin's NaN lanes are let in,
            // which costs only a visit).
            // Paired as a tree, two steps deep rather than three in a chain: the
            // walk's next node waits on this.
            let t_near = ((px.0[half] - o[0]) * inv[0])
                .max((py.0[half] - o[1]) * inv[1])
                .max(((pz.0[half] - o[2]) * inv[2]).max(Vec4::ZERO));
            let t_far = ((px.1[half] - o[0]) * far_inv[0])
                .min((py.1[half] - o[1]) * far_inv[1])
                .min(((pz.1[half] - o[2]) * far_inv[2]).min(Vec4::splat(tmax)));
            *near = t_near;
            mask |= (t_near.cmple(t_far).bitmask()) << (half * 4);
        }
        (near, mask & self.used)
    }
}

/// A stack of node and leaf references with their entry distances, packed as
/// `(t bits << 32) | reference`. Its storage is borrowed from the thread for the
/// walk and handed back after, so a ray neither clears a fresh array nor allocates
/// (a walk nested inside another, an instance's, takes a fresh one).
struct Stack {
    entries: Vec<u64>,
}

thread_local! {
    static STACKS: Cell<Vec<u64>> = const { Cell::new(Vec::new()) };
}

impl Stack {
    #[inline(always)]
    fn new() -> Stack {
        let mut entries = STACKS.with(Cell::take);
        entries.clear();
        Stack { entries }
    }

    #[inline(always)]
    fn push(&mut self, t: f32, reference: u32) {
        self.entries.push((u64::from(t.to_bits()) << 32) | u64::from(reference));
    }

    #[inline(always)]
    fn pop(&mut self) -> Option<(f32, u32)> {
        let entry = self.entries.pop()?;
        Some((f32::from_bits((entry >> 32) as u32), entry as u32))
    }
}

impl Drop for Stack {
    #[inline(always)]
    fn drop(&mut self) {
        let entries = std::mem::take(&mut self.entries);
        STACKS.with(|s| s.set(entries));
    }
}

/// The lanes of a 4-wide leaf whose first primitive is `first` that a walk skipping
/// primitive `skip` (an index in leaf order, or any value past the leaves) tests:
/// all four but `skip`'s, without a branch. The visitor's own check of the skipped
/// primitive, met at random among the lanes, was mispredicted about once in ten.
#[inline(always)]
fn keep_lanes(skip: u32, first: u32) -> u32 {
    let lane = skip.wrapping_sub(first);
    !(u32::from(lane < 4) << (lane & 3))
}

/// Of the two or more children in `first` and the mask `rest`, push all but the
/// nearest, farthest first, and return the nearest.
#[inline(always)]
fn nearest_first(node: &WideNode, near: &[Vec4; 2], first: usize, mut rest: u32, stack: &mut Stack) -> u32 {
    let near = [near[0].to_array(), near[1].to_array()];
    let t = |i: usize| near[i / 4][i % 4];
    let second = rest.trailing_zeros() as usize;
    rest &= rest - 1;
    let (a, b) = if t(first) <= t(second) {
        (first, second)
    } else {
        (second, first)
    };
    if rest == 0 {
        stack.push(t(b), node.child[b]);
        return node.child[a];
    }
    // Three or more: sort by distance, farthest first, by insertion.
    let mut order = [(0.0f32, 0u32); WIDTH];
    order[0] = (t(b), node.child[b]);
    order[1] = (t(a), node.child[a]);
    let mut n = 2;
    while rest != 0 {
        let i = rest.trailing_zeros() as usize;
        rest &= rest - 1;
        let entry = (t(i), node.child[i]);
        let mut k = n;
        while k > 0 && order[k - 1].0 < entry.0 {
            order[k] = order[k - 1];
            k -= 1;
        }
        order[k] = entry;
        n += 1;
    }
    for &(t, r) in &order[..n - 1] {
        stack.push(t, r);
    }
    order[n - 1].1
}

impl WideBvh {
    /// A new node with no children, and its index.
    pub(super) fn add_node(&mut self) -> u32 {
        self.nodes.push(WideNode {
            lo: [[Vec4::INFINITY; 2]; 3],
            hi: [[Vec4::NEG_INFINITY; 2]; 3],
            child: [0; WIDTH],
            used: 0,
        });
        (self.nodes.len() - 1) as u32
    }

    /// Make `reference` (a node index or a leaf reference) child `lane` of `node`,
    /// with the box `(lo, hi)`.
    pub(super) fn set_child(&mut self, node: u32, lane: usize, reference: u32, (lo, hi): (Vec3A, Vec3A)) {
        let n = &mut self.nodes[node as usize];
        n.child[lane] = reference;
        n.used |= 1 << lane;
        let (half, l) = (lane / 4, lane % 4);
        for axis in 0..3 {
            n.lo[axis][half][l] = lo[axis];
            n.hi[axis][half][l] = hi[axis];
        }
    }

    /// The reference to a leaf of the primitives `ids` (at most three, or eight
    /// triangles), which sit at positions `first..` of the leaf order: one or two
    /// [`TriangleLeaf`]s when they are all triangles, the second from `ids[split..]`
    /// when there are more than four (`split` is then in `len - 4..=4`), else a plain
    /// leaf. `triangle` is by the primitive's index in `ids`.
    pub(super) fn leaf(
        &mut self,
        first: u32,
        ids: &[u32],
        split: usize,
        triangle: &dyn Fn(usize) -> Option<LeafTriangle>,
        sphere: &dyn Fn(usize) -> Option<LeafSphere>,
    ) -> u32 {
        let tris: Option<Vec<LeafTriangle>> = ids.iter().map(|&i| triangle(i as usize)).collect();
        // (A tree holds at most MAX_PRIMITIVES, so the index of a TriangleLeaf or a
        // SphereLeaf fits in INDEX.)
        let Some(tris) = tris.filter(|t| t.len() <= 8) else {
            let balls: Option<Vec<LeafSphere>> = ids.iter().map(|&i| sphere(i as usize)).collect();
            if let Some(balls) = balls.filter(|b| (2..=4).contains(&b.len())) {
                let index = self.spheres.len() as u32;
                self.sphere_block(first, &balls);
                return LEAF | SPHERES | index;
            }
            return LEAF | (first << 2) | ids.len() as u32;
        };
        let index = self.triangles.len() as u32;
        if tris.len() <= 4 {
            self.block(first, &tris);
            return LEAF | TRIANGLES | index;
        }
        let split = split.clamp(tris.len() - 4, 4);
        self.block(first, &tris[..split]);
        self.block(first + split as u32, &tris[split..]);
        LEAF | TRIANGLES | PAIR | index
    }

    /// Append a [`SphereLeaf`] of up to four spheres, from position `first`. An
    /// unused lane is a sphere of radius 0 at the origin, which `used` masks off.
    fn sphere_block(&mut self, first: u32, balls: &[LeafSphere]) {
        let mut c = [[0.0f32; 4]; 3];
        let mut r = [0.0f32; 4];
        let mut material = [0; 4];
        let mut inside_only = 0;
        for (lane, (centre, radius, m, inside)) in balls.iter().enumerate() {
            for axis in 0..3 {
                c[axis][lane] = centre[axis];
            }
            r[lane] = *radius;
            material[lane] = *m;
            inside_only |= u32::from(*inside) << lane;
        }
        self.spheres.push(SphereLeaf {
            c: c.map(Vec4::from_array),
            r: Vec4::from_array(r),
            material,
            inside_only,
            first,
            used: (1 << balls.len()) - 1,
        });
    }

    /// Append a [`TriangleLeaf`] of up to four triangles, from position `first`.
    fn block(&mut self, first: u32, tris: &[LeafTriangle]) {
        let mut v = [[[0.0f32; 4]; 3]; 3];
        let mut outward = [[0.0; 3]; 4];
        let mut material = [0; 4];
        let mut object = [0; 4];
        for (lane, (t, n, m, o)) in tris.iter().enumerate() {
            for (vertex, p) in t.iter().enumerate() {
                for axis in 0..3 {
                    v[vertex][axis][lane] = p[axis];
                }
            }
            outward[lane] = n.to_array();
            material[lane] = *m;
            object[lane] = *o;
        }
        self.triangles.push(TriangleLeaf {
            v: v.map(|vertex| vertex.map(Vec4::from_array)),
            outward,
            material,
            object,
            first,
            used: (1 << tris.len()) - 1,
        });
    }

    /// Hand every primitive of the plain leaf `reference` (not a [`TriangleLeaf`])
    /// to `visit`, counting them in `tests`.
    #[inline(always)]
    fn leaf_primitives(
        reference: u32,
        tests: &mut u64,
        mut visit: impl FnMut(usize) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let (first, count) = (((reference & !LEAF) >> 2) as usize, (reference & 3) as usize);
        *tests += count as u64;
        for id in first..first + count {
            visit(id)?;
        }
        ControlFlow::Continue(())
    }

    /// The root's node test for a ray: its children's entry distances and the mask
    /// of those it enters before `tmax`, where [`WideBvh::closest`] starts; None for
    /// an empty tree.
    #[inline(always)]
    pub fn root(&self, k: impl NodeTest, ray: &NodeRay, tmax: f32) -> Option<Root> {
        self.nodes.first().map(|n| k.test(n, ray, tmax))
    }

    /// Every primitive (by its index in leaf order) in a leaf whose box the ray enters
    /// before `tmax`, handed to `visit` with the current `tmax`, which it may lower;
    /// for a triangle whose hit the 4-wide leaf test decided, with that hit (closer
    /// than `tmax`), which `visit` takes as the triangle's own test would give it.
    /// Children are visited near to far, and any entered beyond `tmax` when it is
    /// popped is skipped. Adds the node visits to `nodes`.
    ///
    /// `entry` is [`WideBvh::root`] for the same ray and `tmax`, which the caller
    /// tests first (`Accel::enter`), so that a ray entering none of the root's
    /// children (most of an SPD scene's sky) sets up no triangle test; here it
    /// borrows no stack either.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn closest<'a>(
        &'a self,
        k: impl NodeTest,
        entry: Root,
        ray: &NodeRay,
        woop: &WoopRay,
        skip: u32,
        tmax: &mut f32,
        (nodes, tests): (&mut u64, &mut u64),
        mut visit: impl FnMut(usize, Found<'a>, &mut f32),
    ) {
        *nodes += 1;
        let root = &self.nodes[0];
        let (near, mask) = entry;
        if mask == 0 {
            return;
        }
        let mut stack = Stack::new();
        // The node or leaf being visited; the stack holds the rest, nearest on top.
        let first = mask.trailing_zeros() as usize;
        let rest = mask & (mask - 1);
        let mut current = if rest == 0 {
            root.child[first]
        } else {
            nearest_first(root, &near, first, rest, &mut stack)
        };
        loop {
            if current & (LEAF | TRIANGLES) == LEAF | TRIANGLES {
                let index = (current & INDEX) as usize;
                for leaf in &self.triangles[index..=index + usize::from(current & PAIR != 0)] {
                    *tests += u64::from(leaf.used.count_ones());
                    let found = leaf.test(woop, *tmax, keep_lanes(skip, leaf.first));
                    let mut lanes = found.open;
                    while lanes != 0 {
                        let i = lanes.trailing_zeros() as usize;
                        lanes &= lanes - 1;
                        let id = (leaf.first as usize) + i;
                        if found.hits & (1 << i) == 0 {
                            visit(id, Found::Test, tmax);
                            continue;
                        }
                        // The scalar test's own comparison with tmax, which an earlier
                        // lane of this leaf may have lowered.
                        let (det, t_scaled) = (found.det[i], found.t_scaled[i]);
                        if (det < 0.0 && t_scaled < *tmax * det) || (det > 0.0 && t_scaled > *tmax * det) {
                            continue;
                        }
                        let hit = TriangleHit {
                            t: found.t[i],
                            b: [found.b[0][i], found.b[1][i], found.b[2][i]],
                        };
                        visit(id, Found::Triangle(Decided { hit, leaf, lane: i }), tmax);
                    }
                }
            } else if current & SPHERES != 0 {
                let leaf = &self.spheres[(current & INDEX) as usize];
                *tests += u64::from(leaf.used.count_ones());
                for (id, t0, t1, seen) in leaf.real_roots(woop, keep_lanes(skip, leaf.first)) {
                    // `Sphere::intersect` with the tmax as earlier lanes left it: the
                    // entry when it lies in (0, tmax) and is seen, else the exit.
                    let ok = |t: f32| t > 0.0 && t < *tmax;
                    let t = if seen && ok(t0) {
                        t0
                    } else if ok(t1) {
                        t1
                    } else {
                        continue;
                    };
                    visit(id, Found::Sphere(t), tmax);
                }
            } else if current & LEAF != 0 {
                let _ = Self::leaf_primitives(current, tests, |id| {
                    visit(id, Found::Test, tmax);
                    ControlFlow::Continue(())
                });
            } else {
                *nodes += 1;
                let node = &self.nodes[current as usize];
                let (near, mask) = k.test(node, ray, *tmax);
                if mask != 0 {
                    let first = mask.trailing_zeros() as usize;
                    let rest = mask & (mask - 1);
                    if rest == 0 {
                        // One child entered, the common case: straight to it.
                        current = node.child[first];
                        continue;
                    }
                    current = nearest_first(node, &near, first, rest, &mut stack);
                    continue;
                }
            }
            // Next: the nearest stacked entry not beyond the nearest hit so far.
            loop {
                match stack.pop() {
                    None => return,
                    Some((t, r)) if t <= *tmax => {
                        current = r;
                        break;
                    }
                    Some(_) => {}
                }
            }
        }
    }

    /// Every primitive in a leaf whose box the ray enters before `tmax`, in no
    /// particular order, until `visit` breaks; for a triangle whose crossing the
    /// 4-wide leaf test decided, with its material and that crossing, as the
    /// triangle's own test would give them. Adds the node visits to `nodes`.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn any(
        &self,
        k: impl NodeTest,
        ray: &NodeRay,
        woop: &WoopRay,
        skip: u32,
        tmax: f32,
        (nodes, tests): (&mut u64, &mut u64),
        mut visit: impl FnMut(usize, Option<(u32, Cross)>) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        if self.nodes.is_empty() {
            return ControlFlow::Continue(());
        }
        let mut stack = Stack::new();
        let mut current = 0u32;
        loop {
            if current & (LEAF | TRIANGLES) == LEAF | TRIANGLES {
                let index = (current & INDEX) as usize;
                for leaf in &self.triangles[index..=index + usize::from(current & PAIR != 0)] {
                    *tests += u64::from(leaf.used.count_ones());
                    let found = leaf.test(woop, tmax, keep_lanes(skip, leaf.first));
                    let mut lanes = found.open;
                    while lanes != 0 {
                        let i = lanes.trailing_zeros() as usize;
                        lanes &= lanes - 1;
                        let id = (leaf.first as usize) + i;
                        let crossing = (found.hits & (1 << i) != 0).then(|| {
                            let entering = woop.d.dot(Vec3A::from_array(leaf.outward[i])) < 0.0;
                            let cross = Cross {
                                t: found.t[i],
                                entering,
                            };
                            (leaf.material[i], cross)
                        });
                        visit(id, crossing)?;
                    }
                }
            } else if current & SPHERES != 0 {
                let leaf = &self.spheres[(current & INDEX) as usize];
                *tests += u64::from(leaf.used.count_ones());
                for (id, t0, t1, seen) in leaf.real_roots(woop, keep_lanes(skip, leaf.first)) {
                    // `Sphere::crossings`: where it enters (if seen), then where it
                    // leaves, each in (0, tmax).
                    let ok = |t: f32| t > 0.0 && t < tmax;
                    let material = leaf.material[id - leaf.first as usize];
                    if seen && ok(t0) {
                        visit(id, Some((material, Cross { t: t0, entering: true })))?;
                    }
                    if ok(t1) {
                        visit(id, Some((material, Cross { t: t1, entering: false })))?;
                    }
                }
            } else if current & LEAF != 0 {
                Self::leaf_primitives(current, tests, |id| visit(id, None))?;
            } else {
                *nodes += 1;
                let node = &self.nodes[current as usize];
                let (_, mut mask) = k.test(node, ray, tmax);
                if mask != 0 {
                    // Any order will do: the first entered child next, the rest
                    // stacked.
                    current = node.child[mask.trailing_zeros() as usize];
                    mask &= mask - 1;
                    while mask != 0 {
                        stack.push(0.0, node.child[mask.trailing_zeros() as usize]);
                        mask &= mask - 1;
                    }
                    continue;
                }
            }
            match stack.pop() {
                Some((_, r)) => current = r,
                None => return ControlFlow::Continue(()),
            }
        }
    }

    /// Every child of every node reached from the root, handed to `f` with its
    /// node's index, its box and what it is.
    pub(super) fn children(&self, mut f: impl FnMut(u32, (Vec3A, Vec3A), Child)) {
        if self.nodes.is_empty() {
            return;
        }
        let mut stack = vec![0u32];
        while let Some(index) = stack.pop() {
            let n = &self.nodes[index as usize];
            for c in 0..WIDTH {
                if n.used & (1 << c) == 0 {
                    continue;
                }
                let get = |a: &[[Vec4; 2]; 3]| Vec3A::new(a[0][c / 4][c % 4], a[1][c / 4][c % 4], a[2][c / 4][c % 4]);
                let r = n.child[c];
                let child = if r & LEAF == 0 {
                    stack.push(r);
                    Child::Node(r)
                } else if r & TRIANGLES != 0 {
                    let index = (r & INDEX) as usize;
                    let blocks = &self.triangles[index..=index + usize::from(r & PAIR != 0)];
                    Child::Triangles {
                        first: blocks[0].first,
                        count: blocks.iter().map(|b| b.used.count_ones()).sum(),
                    }
                } else if r & SPHERES != 0 {
                    let leaf = &self.spheres[(r & INDEX) as usize];
                    Child::Others {
                        first: leaf.first,
                        count: leaf.used.count_ones(),
                    }
                } else {
                    Child::Others {
                        first: (r & !LEAF) >> 2,
                        count: r & 3,
                    }
                };
                f(index, (get(&n.lo), get(&n.hi)), child);
            }
        }
    }

    /// The tree's shape, as Embree's statistics give it: inner nodes, leaves, the
    /// primitives in leaves, and the surface-area cost with each inner node and each
    /// leaf counted once, weighted by its box's area relative to the root's.
    pub fn shape(&self) -> (usize, usize, usize, f64) {
        let area = |(lo, hi): (Vec3A, Vec3A)| {
            let e = (hi - lo).max(Vec3A::ZERO);
            f64::from(e.x * e.y + e.y * e.z + e.z * e.x)
        };
        let mut root = (Vec3A::INFINITY, Vec3A::NEG_INFINITY);
        let (mut inner, mut leaves, mut prims, mut areas) = (usize::from(!self.nodes.is_empty()), 0, 0, 0.0);
        self.children(|node, b, child| {
            if node == 0 {
                root = (root.0.min(b.0), root.1.max(b.1));
            }
            areas += area(b);
            match child {
                Child::Node(_) => inner += 1,
                Child::Triangles { count, .. } | Child::Others { count, .. } => {
                    leaves += 1;
                    prims += count as usize;
                }
            }
        });
        // The root counts once, at its own area.
        let sah = if self.nodes.is_empty() {
            0.0
        } else {
            1.0 + areas / area(root)
        };
        (inner, leaves, prims, sah)
    }

    /// The depth of the tree: inner nodes on the longest path below the root.
    pub fn depth(&self) -> u32 {
        if self.nodes.is_empty() {
            return 0;
        }
        let mut deepest = 0;
        let mut stack = vec![(0u32, 0u32)];
        while let Some((index, d)) = stack.pop() {
            deepest = deepest.max(d);
            let node = &self.nodes[index as usize];
            for c in 0..WIDTH {
                if node.used & (1 << c) != 0 && node.child[c] & LEAF == 0 {
                    stack.push((node.child[c], d + 1));
                }
            }
        }
        deepest
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A triangle block fills 240 bytes, as it did before it held the objects
    /// (see [`TriangleLeaf::outward`]).
    #[test]
    fn a_triangle_block_is_240_bytes() {
        assert_eq!(std::mem::size_of::<TriangleLeaf>(), 240);
    }

    /// The AVX node test gives the baseline's entry distances and masks to the
    /// bit, at the edges where rounding decides: nodes of random boxes (some lanes
    /// empty, some flat, some unbounded) at scales from 1e-6 to 1e9, and rays from
    /// random points, from box corners and through them (entering and leaving at one
    /// distance, where the far distance's widening keeps the box), along box faces,
    /// with zero, tiny and negative-zero direction components, infinite and NaN
    /// origins, and tmax from 0 to infinity. Hits on the rays through corners show
    /// that the widening is exercised.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_avx_node_test_is_the_baseline_to_the_bit() {
        use crate::sampler::SampleRng;
        let Some(v3) = pulp::x86::V3::try_new() else {
            eprintln!("skipped: this CPU has no AVX2");
            return;
        };
        let mut rng = SampleRng::new(41, 0, 0);
        let (mut checked, mut corner_hits) = (0, 0);
        for scale in [1e-6f32, 1.0, 3e4, 1e9] {
            for _ in 0..200 {
                let mut bvh = WideBvh::default();
                let node = bvh.add_node();
                let mut corners = Vec::new();
                let lanes = 1 + (rng.uniform() * 8.0) as usize % 8;
                for lane in 0..lanes {
                    let p = Vec3A::new(rng.uniform(), rng.uniform(), rng.uniform()) * scale;
                    let mut e = Vec3A::new(rng.uniform(), rng.uniform(), rng.uniform()) * (scale * 0.3);
                    if lane == 1 {
                        e.y = 0.0; // flat
                    }
                    let (lo, mut hi) = (p, p + e);
                    if lane == 2 {
                        hi.x = f32::INFINITY;
                    }
                    bvh.set_child(node, lane, lane as u32, (lo, hi));
                    corners.push(lo);
                    corners.push(Vec3A::new(hi.x.min(scale * 2.0), lo.y, hi.z));
                }
                let n = &bvh.nodes[node as usize];
                for k in 0..60 {
                    let o = Vec3A::new(rng.uniform(), rng.uniform(), rng.uniform()) * (scale * 3.0) - scale;
                    let c = corners[k % corners.len()];
                    let d = Vec3A::new(rng.uniform(), rng.uniform(), rng.uniform()) - 0.5;
                    let (o, d) = match k % 6 {
                        0 => (o, (c - o).normalize()),
                        1 => (c, d.normalize()),
                        2 => (c, Vec3A::new(0.0, -0.0, 1.0)),
                        3 => (o, Vec3A::new(1e-30, -1e-30, 1.0)),
                        4 if k % 4 == 0 => (Vec3A::new(f32::INFINITY, o.y, f32::NAN), d.normalize()),
                        _ => (o, d.normalize()),
                    };
                    let tmax = [f32::INFINITY, 0.0, scale * rng.uniform(), (c - o).length()][k % 4];
                    let ray = NodeRay::new(o, d);
                    let (a_near, a_mask) = Baseline.test(n, &ray, tmax);
                    let (b_near, b_mask) = v3.test(n, &ray, tmax);
                    let bits = |v: [Vec4; 2]| v.map(|h| h.to_array().map(f32::to_bits));
                    assert_eq!(
                        (bits(a_near), a_mask),
                        (bits(b_near), b_mask),
                        "scale {scale}: {o} {d} {tmax}"
                    );
                    checked += 1;
                    corner_hits += usize::from(k % 6 == 0 && a_mask != 0);
                }
            }
        }
        assert!(
            checked > 40_000 && corner_hits > 1000,
            "{checked} rays, {corner_hits} through corners"
        );
    }
}

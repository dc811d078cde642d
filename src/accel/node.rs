//! The ray–node test of the compressed wide BVH, written here instead of taken from
//! obvhs, for two guarantees obvhs's own test does not give:
//!
//! - **No fixed epsilon.** obvhs clamps every child's entry distance to t ≥ 1e-4 and
//!   inverts direction components below 1.2e-7 as if they were 1.2e-7
//!   (`CwBvhNode::intersect_ray`, `ray::safe_inverse` in obvhs 0.4). The first drops
//!   every box nearer than 1e-4 to the ray origin, so a scene a few thousandths of a
//!   unit across loses its hits; the second mis-places slabs for rays within 1.2e-7 of
//!   an axis. Here boxes count from t = 0, and only components below 1e-20 are
//!   clamped (such a ray moves sideways by less than 1e-20 of its length).
//! - **Rounding cannot lose a box.** Each slab distance `t = q·(e/d) + (p − o)/d` is
//!   widened by a bound on its rounding error, `γ₈ ((q + 1)|e/d| + |(p − o)/d|)`,
//!   which also covers obvhs's quantisation of each child plane to the grid
//!   `p + q·e` (rounded outward, but computed in f32). So a primitive's box needs no
//!   padding beyond its own rounding, whatever the size of the rest of the scene.
//!
//! Four children at a time, as obvhs does, in glam's `Vec4` (SSE on x86-64, no
//! `unsafe` here).

use crate::geometry::gamma;
use glam::{Vec3A, Vec4};
use obvhs::cwbvh::node::CwBvhNode;

/// The ray as the node test wants it: origin, inverse direction (components below
/// 1e-20 in size clamped to ±1e20, the sign of −0.0 taken as +), and whether each
/// component is negative, as obvhs's octant order has it.
#[derive(Clone, Copy, Debug)]
pub struct NodeRay {
    pub origin: Vec3A,
    pub inv_d: Vec3A,
    pub negative: [bool; 3],
}

impl NodeRay {
    pub fn new(origin: Vec3A, d: Vec3A) -> NodeRay {
        let inv = |x: f32| {
            if x.abs() < 1e-20 {
                if x < 0.0 { -1e20 } else { 1e20 }
            } else {
                1.0 / x
            }
        };
        NodeRay {
            origin,
            inv_d: Vec3A::new(inv(d.x), inv(d.y), inv(d.z)),
            negative: [d.x < 0.0, d.y < 0.0, d.z < 0.0],
        }
    }
}

/// The children of `node` that the ray enters in [0, tmax], as the hit mask obvhs's
/// `traverse!` expects.
#[inline(always)]
pub fn intersect(node: &CwBvhNode, ray: &NodeRay, tmax: f32, oct_inv4: u32) -> u32 {
    // Per axis, t = q·a + b at grid plane q; its rounding error is at most
    // q·|a|γ + (|a| + |b|)γ, and q ≥ 0, so the widened near and far distances are
    // again affine in q: q·(a ∓ |a|γ) + (b ∓ (|a| + |b|)γ).
    let a = node.compute_extent() * ray.inv_d;
    let b = (Vec3A::from(node.p) - ray.origin) * ray.inv_d;
    let g = gamma(8);
    let (ea, eb) = (a.abs() * g, (a.abs() + b.abs()) * g);
    let (a_near, b_near, a_far, b_far) = (a - ea, b - eb, a + ea, b + eb);
    // The near and far planes of each axis, by the ray's direction
    let planes = [
        (&node.child_min_x, &node.child_max_x),
        (&node.child_min_y, &node.child_max_y),
        (&node.child_min_z, &node.child_max_z),
    ];
    let pick = |axis: usize| {
        let (lo, hi) = planes[axis];
        if ray.negative[axis] { (hi, lo) } else { (lo, hi) }
    };
    let (nx, fx) = pick(0);
    let (ny, fy) = pick(1);
    let (nz, fz) = pick(2);
    let quad = |v: &[u8; 8], i: usize| {
        Vec4::new(
            v[4 * i] as f32,
            v[4 * i + 1] as f32,
            v[4 * i + 2] as f32,
            v[4 * i + 3] as f32,
        )
    };
    let (child_bits8, bit_index8) = node.get_child_and_index_bits(oct_inv4);
    let mut hit_mask = 0u32;
    for i in 0..2 {
        let near_x = quad(nx, i) * a_near.x + Vec4::splat(b_near.x);
        let far_x = quad(fx, i) * a_far.x + Vec4::splat(b_far.x);
        let near_y = quad(ny, i) * a_near.y + Vec4::splat(b_near.y);
        let far_y = quad(fy, i) * a_far.y + Vec4::splat(b_far.y);
        let near_z = quad(nz, i) * a_near.z + Vec4::splat(b_near.z);
        let far_z = quad(fz, i) * a_far.z + Vec4::splat(b_far.z);
        let near = near_x.max(near_y).max(near_z).max(Vec4::ZERO);
        let far = far_x.min(far_y).min(far_z).min(Vec4::splat(tmax));
        let mask = near.cmple(far).bitmask();
        for j in 0..4 {
            if mask & (1 << j) != 0 {
                let child = i * 4 + j;
                let child_bits = ((child_bits8 >> (child * 8)) & 0xff) as u32;
                let bit_index = ((bit_index8 >> (child * 8)) & 0xff) as u32;
                hit_mask |= child_bits << bit_index;
            }
        }
    }
    hit_mask
}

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
    let extent = node.compute_extent();
    let a = extent * ray.inv_d;
    let b = (Vec3A::from(node.p) - ray.origin) * ray.inv_d;
    // Rounding error per unit of q, and the part that does not depend on q
    let g = gamma(8);
    let ea = a.abs() * g;
    let eb = (a.abs() + b.abs()) * g;
    let (child_bits8, bit_index8) = node.get_child_and_index_bits(oct_inv4);
    let mut hit_mask = 0u32;
    let quad = |v: &[u8; 8], i: usize| {
        Vec4::new(
            v[4 * i] as f32,
            v[4 * i + 1] as f32,
            v[4 * i + 2] as f32,
            v[4 * i + 3] as f32,
        )
    };
    for i in 0..2 {
        let mut near = Vec4::ZERO;
        let mut far = Vec4::splat(tmax);
        for (axis, (lo, hi)) in [
            (&node.child_min_x, &node.child_max_x),
            (&node.child_min_y, &node.child_max_y),
            (&node.child_min_z, &node.child_max_z),
        ]
        .into_iter()
        .enumerate()
        {
            let (q_near, q_far) = if ray.negative[axis] {
                (quad(hi, i), quad(lo, i))
            } else {
                (quad(lo, i), quad(hi, i))
            };
            let (a, b, ea, eb) = (a[axis], b[axis], ea[axis], eb[axis]);
            let t_near = q_near * a + Vec4::splat(b) - (q_near * ea + Vec4::splat(eb));
            let t_far = q_far * a + Vec4::splat(b) + (q_far * ea + Vec4::splat(eb));
            near = near.max(t_near);
            far = far.min(t_far);
        }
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

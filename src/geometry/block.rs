//! Axis-aligned boxes in object space (any box, under a transform).
//!
//! Scene syntax: `{ type = "box", center = [0, 0.5, 0], size = [1, 1, 1], material = "m" }`
//! (full side lengths; `transform` turns and places it).
//!
//! The slab test runs in f64 on the object-space ray. uv: each face maps its square to
//! [0, 1]², u along the first of its other two axes and v along the second.

use super::solid::{Shape, interval, slab};
use glam::{DVec3, Vec2};
use std::ops::ControlFlow;

#[derive(Clone, Debug)]
pub struct Block {
    /// Half the side lengths, all above 0; centred on the origin.
    pub half: DVec3,
}

impl Shape for Block {
    fn crossings(&self, o: DVec3, d: DVec3, visit: &mut dyn FnMut(f64, bool) -> ControlFlow<()>) -> ControlFlow<()> {
        let h = self.half;
        let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
        for axis in 0..3 {
            let Some((a, b)) = slab(o[axis], d[axis], -h[axis], h[axis]) else {
                return ControlFlow::Continue(());
            };
            t0 = t0.max(a);
            t1 = t1.min(b);
        }
        interval((t0, t1), visit)
    }

    fn project(&self, p: DVec3) -> (DVec3, DVec3, Vec2) {
        let h = self.half;
        // The face whose plane is nearest, measured relative to the box's size.
        let r = (p.abs() - h).abs() / h.max_element();
        let axis = if r.x <= r.y && r.x <= r.z {
            0
        } else if r.y <= r.z {
            1
        } else {
            2
        };
        let mut q = p.clamp(-h, h);
        let side = if p[axis] >= 0.0 { 1.0 } else { -1.0 };
        q[axis] = side * h[axis];
        let mut n = DVec3::ZERO;
        n[axis] = side;
        let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
        let (a, b) = (a.min(b), a.max(b));
        let uv = Vec2::new(((q[a] / h[a] + 1.0) * 0.5) as f32, ((q[b] / h[b] + 1.0) * 0.5) as f32);
        (q, n, uv)
    }

    fn bounds(&self) -> (DVec3, DVec3) {
        (-self.half, self.half)
    }

    fn inside(&self, p: DVec3) -> bool {
        p.abs().cmple(self.half).all()
    }

    fn detail(&self) -> f64 {
        self.half.min_element()
    }
}

//! Capped cylinders and cones: solids of revolution about the object-space y axis
//! between `y = −h/2` (radius `r0`) and `y = +h/2` (radius `r1`). A cylinder has
//! `r0 = r1`; a cone has its apex at the top, `r1 = 0` (the course's cones point up:
//! the torch and pawn scenes only make sense so).
//!
//! Scene syntax:
//! `{ type = "cylinder", center = [0, 0, 0], radius = 1, height = 2, material = "m" }`,
//! `{ type = "cone", center = [0, 0, 0], radius = 1, height = 2, material = "m" }`
//! (centre of the axis; `transform` turns and places them).
//!
//! The solid is convex, so the line's interval inside it is the slab between the
//! caps intersected with the interval inside the lateral quadric, solved in f64.
//! uv: the side maps the angle about the axis to u and the height to v; each cap
//! maps its disc onto [0, 1]² from above.

use super::solid::{Shape, interval, quadratic, slab};
use glam::{DVec3, Vec2};
use std::f64::consts::TAU;
use std::ops::ControlFlow;

#[derive(Clone, Debug)]
pub struct Frustum {
    /// Half the height, above 0.
    pub half_height: f64,
    /// The radius at the bottom and top caps, each at least 0 and not both 0.
    pub r0: f64,
    pub r1: f64,
}

impl Frustum {
    pub fn cylinder(radius: f64, height: f64) -> Frustum {
        Frustum {
            half_height: height * 0.5,
            r0: radius,
            r1: radius,
        }
    }

    pub fn cone(radius: f64, height: f64) -> Frustum {
        Frustum {
            half_height: height * 0.5,
            r0: radius,
            r1: 0.0,
        }
    }

    pub fn is_cone(&self) -> bool {
        self.r1 == 0.0
    }

    /// The radius's change per unit height, and the radius at y = 0.
    #[inline]
    fn slope(&self) -> (f64, f64) {
        let k = (self.r1 - self.r0) / (2.0 * self.half_height);
        (k, 0.5 * (self.r0 + self.r1))
    }
}

impl Shape for Frustum {
    fn crossings(&self, o: DVec3, d: DVec3, visit: &mut dyn FnMut(f64, bool) -> ControlFlow<()>) -> ControlFlow<()> {
        let h = self.half_height;
        let Some((s0, s1)) = slab(o.y, d.y, -h, h) else {
            return ControlFlow::Continue(());
        };
        let (k, rm) = self.slope();
        let r_o = rm + k * o.y;
        let a = d.x * d.x + d.z * d.z - k * k * d.y * d.y;
        let b = 2.0 * (o.x * d.x + o.z * d.z - k * d.y * r_o);
        let c = o.x * o.x + o.z * o.z - r_o * r_o;
        let span = if a > 0.0 {
            // Inside between the roots.
            match quadratic(a, b, c) {
                None => return ControlFlow::Continue(()),
                Some((t0, t1)) => (s0.max(t0), s1.min(t1)),
            }
        } else if a < 0.0 {
            // A line steeper than the cone's side: inside outside the roots (the two
            // nappes); within the slab only the lower nappe is solid.
            match quadratic(a, b, c) {
                None => (s0, s1),
                Some((t0, t1)) => {
                    let low = (s0, s1.min(t0));
                    let high = (s0.max(t1), s1);
                    if low.1 - low.0 >= high.1 - high.0 { low } else { high }
                }
            }
        } else if b == 0.0 {
            // Parallel to the side (or the axis): inside everywhere or nowhere.
            if c > 0.0 {
                return ControlFlow::Continue(());
            }
            (s0, s1)
        } else {
            let t = -c / b;
            if b > 0.0 { (s0, s1.min(t)) } else { (s0.max(t), s1) }
        };
        interval(span, visit)
    }

    fn project(&self, p: DVec3) -> (DVec3, DVec3, Vec2) {
        let h = self.half_height;
        let (k, rm) = self.slope();
        let rho = (p.x * p.x + p.z * p.z).sqrt();
        let root = (1.0 + k * k).sqrt();
        let side = ((rho - (rm + k * p.y)) / root).abs();
        let (top, bottom) = ((p.y - h).abs(), (p.y + h).abs());
        let (ux, uz) = if rho > 0.0 { (p.x / rho, p.z / rho) } else { (1.0, 0.0) };
        if side <= top.min(bottom) {
            // The nearest point of the slanted line ρ = rm + k y, within the caps.
            let along = ((rho - rm) * k + p.y) / (1.0 + k * k);
            let y = along.clamp(-h, h);
            let r = (rm + k * y).max(0.0);
            let q = DVec3::new(ux * r, y, uz * r);
            let n = DVec3::new(ux, -k, uz) / root;
            let u = (p.z.atan2(p.x) / TAU).rem_euclid(1.0);
            return (q, n, Vec2::new(u as f32, ((y + h) / (2.0 * h)) as f32));
        }
        let (y, r, ny) = if top < bottom {
            (h, self.r1, 1.0)
        } else {
            (-h, self.r0, -1.0)
        };
        let s = if rho > r { r / rho } else { 1.0 };
        let q = DVec3::new(p.x * s, y, p.z * s);
        let r = r.max(f64::MIN_POSITIVE);
        let uv = Vec2::new(((q.x / r + 1.0) * 0.5) as f32, ((q.z / r + 1.0) * 0.5) as f32);
        (q, DVec3::new(0.0, ny, 0.0), uv)
    }

    fn bounds(&self) -> (DVec3, DVec3) {
        let r = self.r0.max(self.r1);
        let h = self.half_height;
        (DVec3::new(-r, -h, -r), DVec3::new(r, h, r))
    }

    fn inside(&self, p: DVec3) -> bool {
        let (k, rm) = self.slope();
        let r = rm + k * p.y;
        p.y.abs() <= self.half_height && p.x * p.x + p.z * p.z <= r * r
    }

    fn detail(&self) -> f64 {
        self.half_height.min(self.r0.max(self.r1))
    }
}

//! Constructive solid geometry: the union, intersection or difference of closed
//! solids (spheres, boxes, cylinders, cones, tori, and other CSG), as the course's
//! `#shape_union`, `#shape_intersection` and `#shape_difference` make them.
//!
//! Along a ray, each child's crossings say where the ray enters and leaves it; the
//! combined solid is entered or left wherever the boolean of the children's inside
//! states changes. Where the ray starts inside a child is decided by that child's
//! own point test. A surface of the subtracted solid faces the other way in the
//! result, so its normals are turned. The combined surface keeps each child's
//! material.

use super::{Cross, Ray, Solid, Sphere, SurfaceHit};
use glam::Vec3A;
use std::ops::ControlFlow;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CsgOp {
    Union,
    Intersection,
    /// The first child minus the union of the others.
    Difference,
}

/// A solid that CSG can combine.
#[derive(Clone, Debug)]
pub enum CsgChild {
    Sphere(Sphere),
    Solid(Box<Solid>),
    Csg(Csg),
}

#[derive(Clone, Debug)]
pub struct Csg {
    pub op: CsgOp,
    pub children: Vec<CsgChild>,
    bounds: (Vec3A, Vec3A),
}

/// Children beyond this many are refused (each ray tests them all).
pub const MAX_CSG_CHILDREN: usize = 64;

impl CsgChild {
    fn bounds(&self) -> (Vec3A, Vec3A) {
        match self {
            CsgChild::Sphere(s) => s.bounds(),
            CsgChild::Solid(s) => s.bounds(),
            CsgChild::Csg(c) => c.bounds,
        }
    }

    fn inside(&self, p: Vec3A) -> bool {
        match self {
            CsgChild::Sphere(s) => s.inside(p),
            CsgChild::Solid(s) => s.inside(p),
            CsgChild::Csg(c) => c.inside(p),
        }
    }

    fn crossings(&self, ray: &Ray, tmax: f32, out: &mut Vec<Cross>) {
        match self {
            CsgChild::Sphere(s) => out.extend(s.crossings(ray, tmax).into_iter().flatten()),
            CsgChild::Solid(s) => {
                let _ = s.crossings(ray, tmax, &mut |c| {
                    out.push(c);
                    ControlFlow::Continue(())
                });
            }
            CsgChild::Csg(c) => c.all_crossings(ray, tmax, out),
        }
    }

    fn surface(&self, ray: &Ray, t: f32) -> SurfaceHit {
        match self {
            CsgChild::Sphere(s) => s.surface(ray, t, true),
            CsgChild::Solid(s) => s.surface(ray, t),
            CsgChild::Csg(c) => c.surface(ray, t),
        }
    }

    fn material(&self) -> u32 {
        match self {
            CsgChild::Sphere(s) => s.material,
            CsgChild::Solid(s) => s.material,
            CsgChild::Csg(c) => c.children.first().map_or(0, |c| c.material()),
        }
    }
}

impl Csg {
    /// None without children; a difference needs two at least.
    pub fn new(op: CsgOp, children: Vec<CsgChild>) -> Option<Csg> {
        if children.is_empty() || children.len() > MAX_CSG_CHILDREN || (op == CsgOp::Difference && children.len() < 2) {
            return None;
        }
        let boxes: Vec<_> = children.iter().map(CsgChild::bounds).collect();
        let union = |a: (Vec3A, Vec3A), b: (Vec3A, Vec3A)| (a.0.min(b.0), a.1.max(b.1));
        let bounds = match op {
            CsgOp::Union => boxes.iter().copied().reduce(union),
            CsgOp::Intersection => boxes.iter().copied().reduce(|a, b| (a.0.max(b.0), a.1.min(b.1))),
            CsgOp::Difference => Some(boxes[0]),
        }?;
        // An empty intersection keeps a point box (it is never hit).
        let bounds = (bounds.0.min(bounds.1), bounds.1.max(bounds.0.min(bounds.1)));
        Some(Csg { op, children, bounds })
    }

    pub fn bounds(&self) -> (Vec3A, Vec3A) {
        self.bounds
    }

    /// The boolean of the children's states.
    #[inline]
    fn combine(&self, inside: &[bool]) -> bool {
        match self.op {
            CsgOp::Union => inside.iter().any(|&b| b),
            CsgOp::Intersection => inside.iter().all(|&b| b),
            CsgOp::Difference => inside[0] && !inside[1..].iter().any(|&b| b),
        }
    }

    pub fn inside(&self, p: Vec3A) -> bool {
        let states: Vec<bool> = self.children.iter().map(|c| c.inside(p)).collect();
        self.combine(&states)
    }

    /// The crossings of the combined solid in `(0, tmax)`, in order, each with the
    /// child it lies on. Whether the ray starts inside a child is read off the
    /// child's own first crossing beyond 0 (a way out means inside), not a point
    /// test, whose rounding could disagree with the crossings for a ray that starts
    /// a hair off the child's surface.
    fn walk(&self, ray: &Ray, tmax: f32) -> Vec<(Cross, usize)> {
        let mut all: Vec<(Cross, usize)> = Vec::new();
        let mut each = Vec::new();
        let mut states = Vec::with_capacity(self.children.len());
        for (i, c) in self.children.iter().enumerate() {
            each.clear();
            c.crossings(ray, f32::INFINITY, &mut each);
            each.sort_by(|a, b| a.t.total_cmp(&b.t));
            states.push(each.first().is_some_and(|x| !x.entering));
            all.extend(each.iter().filter(|x| x.t < tmax).map(|x| (*x, i)));
        }
        all.sort_by(|a, b| a.0.t.total_cmp(&b.0.t));
        let mut out = Vec::new();
        let mut was = self.combine(&states);
        for (c, i) in all {
            states[i] = c.entering;
            let now = self.combine(&states);
            if now != was {
                out.push((Cross { t: c.t, entering: now }, i));
                was = now;
            }
        }
        out
    }

    fn all_crossings(&self, ray: &Ray, tmax: f32, out: &mut Vec<Cross>) {
        out.extend(self.walk(ray, tmax).into_iter().map(|(c, _)| c));
    }

    /// Every crossing in `(0, tmax)` with its child's material, until `visit` breaks.
    pub fn crossings(
        &self,
        ray: &Ray,
        tmax: f32,
        visit: &mut dyn FnMut(u32, Cross) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        for (c, i) in self.walk(ray, tmax) {
            visit(self.children[i].material(), c)?;
        }
        ControlFlow::Continue(())
    }

    /// The nearest crossing in `(0, tmax)`.
    #[inline(never)]
    pub fn intersect(&self, ray: &Ray, tmax: f32) -> Option<f32> {
        self.walk(ray, tmax).first().map(|(c, _)| c.t)
    }

    /// The surface at distance `t`: the child's, with its normal turned when the
    /// child is subtracted.
    pub fn surface(&self, ray: &Ray, t: f32) -> SurfaceHit {
        // The crossing at t (the nearest one, which `intersect` found).
        let found = self.walk(ray, f32::INFINITY).into_iter().find(|(c, _)| c.t >= t);
        let i = found.map_or(0, |(_, i)| i);
        let mut hit = self.children[i].surface(ray, t);
        if self.op == CsgOp::Difference && i > 0 {
            hit.ng = -hit.ng;
            hit.ns = -hit.ns;
        }
        hit
    }
}

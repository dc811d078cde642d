//! Instances: a scene built once into its own BVH (the bottom level) and placed any
//! number of times by a transform, each placement one primitive of the BVH above
//! (the top level). A ray is taken into the instance's space (in f64, then rounded
//! once to f32 with a unit direction), traced there, and its hit brought back with
//! the error of both roundings added to the hit point's bound.

use super::{Accel, Crossing};
use crate::geometry::{Cross, ObjectSpace, Ray, SurfaceHit, gamma};
use crate::stats::RayCounts;
use glam::Vec3A;
use std::ops::ControlFlow;
use std::sync::Arc;

#[derive(Clone)]
pub struct Instance {
    accel: Arc<Accel>,
    space: ObjectSpace,
    bounds: (Vec3A, Vec3A),
}

impl std::fmt::Debug for Instance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Instance")
            .field("primitives", &self.accel.primitive_count())
            .field("space", &self.space)
            .finish()
    }
}

impl Instance {
    /// `accel` placed by `space`; None when the instanced scene is empty.
    pub fn new(accel: Arc<Accel>, space: ObjectSpace) -> Option<Instance> {
        let (lo, hi) = accel.bounds()?;
        let bounds = space.bounds(lo.as_dvec3(), hi.as_dvec3());
        Some(Instance { accel, space, bounds })
    }

    pub fn bounds(&self) -> (Vec3A, Vec3A) {
        self.bounds
    }

    /// The ray in the instance's space and the factor from its distances to world
    /// distances; `tmax` mapped likewise.
    #[inline]
    fn local(&self, ray: &Ray, tmax: f32) -> Option<(Ray, f32, f32)> {
        let (local, scale) = self.space.unit_ray(ray)?;
        let scale = scale as f32;
        Some((local, scale, tmax / scale))
    }

    /// The nearest hit in `(0, tmax)`, in world space.
    #[inline(never)]
    pub fn intersect(&self, ray: &Ray, tmax: f32, counts: &mut RayCounts) -> Option<SurfaceHit> {
        let (local, scale, tmax_local) = self.local(ray, tmax)?;
        let h = self.accel.closest_hit_counted(&local, tmax_local, counts)?;
        let t = h.t * scale;
        if !(t > 0.0 && t < tmax) {
            return None;
        }
        // The local ray's origin was rounded to f32: a few ulps of the hit's own
        // coordinates more.
        let err = h.p_error + h.p.abs() * gamma(2);
        let (p, p_error) = self.space.point_with_error(h.p, err);
        Some(SurfaceHit {
            t,
            p,
            p_error,
            ng: self.space.normal(h.ng),
            ns: self.space.normal(h.ns),
            // The prototype's triangles are not the scene's: nothing to skip.
            prim: crate::geometry::NO_PRIM,
            convex: false,
            ..h
        })
    }

    /// Every crossing in `(0, tmax)`, until `visit` breaks.
    pub fn crossings(
        &self,
        ray: &Ray,
        tmax: f32,
        counts: &mut RayCounts,
        visit: &mut dyn FnMut(u32, Cross) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let Some((local, scale, tmax_local)) = self.local(ray, tmax) else {
            return ControlFlow::Continue(());
        };
        let reached = self.accel.shadow(&local, tmax_local, counts, |m, c| {
            let c = Cross {
                t: c.t * scale,
                entering: c.entering,
            };
            match visit(m, c) {
                ControlFlow::Continue(()) => Crossing::Continue,
                ControlFlow::Break(()) => Crossing::Stop,
            }
        });
        if reached {
            ControlFlow::Continue(())
        } else {
            ControlFlow::Break(())
        }
    }
}

//! Closed analytic solids in their own object space: boxes, capped cylinders and
//! cones, tori. Each shape finds every crossing of the whole line in f64, in order,
//! with whether the line goes in there; [`ObjectSpace`] places it in the world, so
//! each shape works under any affine transform.
//!
//! A hit is re-projected onto the surface (the nearest point of the nearest face) in
//! object space, so the hit point's error is its rounding to f32 and a few f64 ulps
//! (see `object_space.rs`).

use super::block::Block;
use super::cylinder::Frustum;
use super::object_space::ObjectSpace;
use super::torus::Torus;
use super::{Cross, Ray, SurfaceHit};
use glam::{DVec3, Vec2, Vec3A};
use std::ops::ControlFlow;

/// The shape of a solid, in object space.
#[derive(Clone, Debug)]
pub enum SolidShape {
    Block(Block),
    /// Capped cylinders and cones (a cone is a frustum whose top radius is 0).
    Frustum(Frustum),
    Torus(Torus),
}

/// What each solid shape provides, in its object space.
pub trait Shape {
    /// Every crossing of the line `o + t d`, in increasing `t`, with whether the line
    /// goes in there. Stops when `visit` breaks.
    fn crossings(&self, o: DVec3, d: DVec3, visit: &mut dyn FnMut(f64, bool) -> ControlFlow<()>) -> ControlFlow<()>;
    /// The nearest point of the surface to `p`, its outward unit normal and its uv.
    fn project(&self, p: DVec3) -> (DVec3, DVec3, Vec2);
    /// The object-space box.
    fn bounds(&self) -> (DVec3, DVec3);
    /// Whether an object-space point is inside (or on) the solid.
    fn inside(&self, p: DVec3) -> bool;
    /// The smallest feature (for the precision warning), in object units.
    fn detail(&self) -> f64;
}

impl SolidShape {
    #[inline]
    fn shape(&self) -> &dyn Shape {
        match self {
            SolidShape::Block(s) => s,
            SolidShape::Frustum(s) => s,
            SolidShape::Torus(s) => s,
        }
    }

    pub fn name(&self) -> &'static str {
        match self {
            SolidShape::Block(_) => "box",
            SolidShape::Frustum(f) if f.is_cone() => "cone",
            SolidShape::Frustum(_) => "cylinder",
            SolidShape::Torus(_) => "torus",
        }
    }
}

/// A solid placed in the world.
#[derive(Clone, Debug)]
pub struct Solid {
    pub shape: SolidShape,
    pub space: ObjectSpace,
    pub material: u32,
    bounds: (Vec3A, Vec3A),
}

impl Solid {
    pub fn new(shape: SolidShape, space: ObjectSpace, material: u32) -> Solid {
        let (lo, hi) = shape.shape().bounds();
        let bounds = space.bounds(lo, hi);
        Solid {
            shape,
            space,
            material,
            bounds,
        }
    }

    /// Every crossing in `(0, tmax)`, nearest first, until `visit` breaks.
    #[inline(never)]
    pub fn crossings(&self, ray: &Ray, tmax: f32, visit: &mut dyn FnMut(Cross) -> ControlFlow<()>) -> ControlFlow<()> {
        let (o, d) = self.space.ray(ray);
        let tmax = tmax as f64;
        // Whether `visit` stopped the walk (rather than the crossings passing tmax).
        let mut stopped = false;
        let _ = self.shape.shape().crossings(o, d, &mut |t, entering| {
            if t >= tmax {
                return ControlFlow::Break(());
            }
            if t > 0.0 && visit(Cross { t: t as f32, entering }).is_break() {
                stopped = true;
                return ControlFlow::Break(());
            }
            ControlFlow::Continue(())
        });
        if stopped {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }

    /// [`Solid::crossings`], but stopping at the first crossing, or None.
    #[inline]
    pub fn intersect(&self, ray: &Ray, tmax: f32) -> Option<f32> {
        let (o, d) = self.space.ray(ray);
        let tmax = tmax as f64;
        let mut found = None;
        let _ = self.shape.shape().crossings(o, d, &mut |t, _| {
            if t >= tmax {
                return ControlFlow::Break(());
            }
            // A crossing that rounds to 0 in f32 is no hit: the ray starts on it.
            if t > 0.0 && (t as f32) > 0.0 && (t as f32) < tmax as f32 {
                found = Some(t as f32);
                return ControlFlow::Break(());
            }
            ControlFlow::Continue(())
        });
        found
    }

    /// The surface at distance `t` along `ray`.
    pub fn surface(&self, ray: &Ray, t: f32) -> SurfaceHit {
        let (o, d) = self.space.ray(ray);
        let (p, n, uv) = self.shape.shape().project(o + d * t as f64);
        let (p, p_error, n) = self.space.surface(p, n);
        SurfaceHit {
            t,
            p,
            p_error,
            ng: n,
            ns: n,
            uv,
            material: self.material,
            object: 0,
            prim: super::NO_PRIM,
            convex: false,
        }
    }

    pub fn bounds(&self) -> (Vec3A, Vec3A) {
        self.bounds
    }

    /// Whether world point `p` is inside (or on) the solid.
    pub fn inside(&self, p: Vec3A) -> bool {
        let (o, _) = self.space.ray(&Ray::new(p, Vec3A::X));
        self.shape.shape().inside(o)
    }

    /// The smallest feature in world units (an estimate: the object-space feature
    /// times the smallest column length of the map).
    pub fn detail(&self) -> f32 {
        let m = self.space.matrix().matrix3;
        let s = m.x_axis.length().min(m.y_axis.length()).min(m.z_axis.length());
        (self.shape.shape().detail() * s) as f32
    }
}

/// The parameter interval where the line `o + t d` is between the planes
/// `x_axis = lo` and `x_axis = hi`: (−∞, ∞) when it runs inside parallel to them,
/// None when it runs outside.
#[inline]
pub(super) fn slab(o: f64, d: f64, lo: f64, hi: f64) -> Option<(f64, f64)> {
    if d == 0.0 {
        return (o >= lo && o <= hi).then_some((f64::NEG_INFINITY, f64::INFINITY));
    }
    let (a, b) = ((lo - o) / d, (hi - o) / d);
    Some(if a <= b { (a, b) } else { (b, a) })
}

/// The two roots of `a t² + b t + c`, in order (the stable form: no cancellation).
#[inline]
pub(super) fn quadratic(a: f64, b: f64, c: f64) -> Option<(f64, f64)> {
    if a == 0.0 {
        if b == 0.0 {
            return None;
        }
        let t = -c / b;
        return Some((t, t));
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return None;
    }
    let q = -0.5 * (b + disc.sqrt().copysign(b));
    if q == 0.0 {
        return Some((0.0, 0.0));
    }
    let (x, y) = (q / a, c / q);
    Some(if x <= y { (x, y) } else { (y, x) })
}

/// Report a convex solid's interval `(t0, t1)` as its two crossings.
#[inline]
pub(super) fn interval((t0, t1): (f64, f64), visit: &mut dyn FnMut(f64, bool) -> ControlFlow<()>) -> ControlFlow<()> {
    if t0.partial_cmp(&t1).is_none_or(|o| o.is_gt()) || !t0.is_finite() || !t1.is_finite() {
        return ControlFlow::Continue(());
    }
    visit(t0, true)?;
    visit(t1, false)
}

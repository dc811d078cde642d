//! Open cones and cylinders: the lateral surface between two points, with a radius
//! at each end that varies linearly along the axis (NFF's `c` entity). There are no
//! end caps.
//!
//! The quadratic is solved in f64: for a point `o + t d` with axial coordinate
//! `z = (o + t d − b)·w` and radial offset `q` from the axis, the surface is
//! `|q|² = (r_b + k z)²` with `k = (r_a − r_b)/h`. A hit is kept when `0 ≤ z ≤ h`.
//! The hit point is then re-projected onto the surface in f64, so its error is the
//! rounding to f32 plus a few ulps of the surface's own size.

use super::{Cross, Ray, SurfaceHit, gamma};
use glam::{DVec3, Vec3A};

#[derive(Clone, Debug)]
pub struct Cone {
    /// Centre of the base circle.
    pub base: DVec3,
    /// Unit axis from base to apex.
    pub axis: DVec3,
    /// Distance from base to apex along the axis.
    pub height: f64,
    /// Radius at the base, and its change per unit length along the axis.
    pub r_base: f64,
    pub slope: f64,
    /// Only the inside of the surface is visible (NFF: both radii negative).
    pub inside_only: bool,
    pub material: u32,
    bounds: (Vec3A, Vec3A),
}

impl Cone {
    /// The surface between `base` (radius `r_base`) and `apex` (radius `r_apex`); None
    /// when the two points coincide, a radius is negative or both are zero.
    pub fn new(base: Vec3A, r_base: f32, apex: Vec3A, r_apex: f32, inside_only: bool, material: u32) -> Option<Cone> {
        let (b, a) = (base.as_dvec3(), apex.as_dvec3());
        let height = (a - b).length();
        let (rb, ra) = (r_base as f64, r_apex as f64);
        if !(height > 0.0 && height.is_finite()) || rb < 0.0 || ra < 0.0 || rb + ra == 0.0 || !(rb + ra).is_finite() {
            return None;
        }
        let axis = (a - b) / height;
        // The box of the two end discs: each disc spans r·sqrt(1 − w_i²) along axis i.
        let spread = (DVec3::ONE - axis * axis).max(DVec3::ZERO).map(f64::sqrt);
        let (ext_b, ext_a) = (spread * rb, spread * ra);
        let lo = (b - ext_b).min(a - ext_a);
        let hi = (b + ext_b).max(a + ext_a);
        let pad = |v: DVec3, s: f32| v.as_vec3a() + Vec3A::splat(s);
        let slack = (lo.abs().max(hi.abs()).max_element() * 4.0 * f32::EPSILON as f64) as f32;
        Some(Cone {
            base: b,
            axis,
            height,
            r_base: rb,
            slope: (ra - rb) / height,
            inside_only,
            material,
            bounds: (pad(lo, -slack), pad(hi, slack)),
        })
    }

    /// The axial coordinate of a point and its offset from the axis.
    #[inline]
    fn local(&self, p: DVec3) -> (f64, DVec3) {
        let rel = p - self.base;
        let z = rel.dot(self.axis);
        (z, rel - self.axis * z)
    }

    /// Up to two crossings in `(0, tmax)`, nearest first; for an inside-only surface,
    /// crossings seen from outside are left out.
    // Not inlined, so that profiles can tell primitive tests from traversal
    // (docs/spd.md); the call costs nothing measurable.
    #[inline(never)]
    pub fn crossings(&self, ray: &Ray, tmax: f32) -> [Option<Cross>; 2] {
        let o = ray.o.as_dvec3() - self.base;
        let d = ray.d.as_dvec3();
        let (oz, dz) = (o.dot(self.axis), d.dot(self.axis));
        let (op, dp) = (o - self.axis * oz, d - self.axis * dz);
        let r0 = self.r_base + self.slope * oz;
        let dr = self.slope * dz;
        let a = dp.length_squared() - dr * dr;
        let b = 2.0 * (op.dot(dp) - r0 * dr);
        let c = op.length_squared() - r0 * r0;
        let (t0, t1) = if a.abs() < 1e-12 {
            // The ray runs parallel to a generator line: one crossing at most.
            if b == 0.0 {
                return [None, None];
            }
            let t = -c / b;
            (t, f64::NAN)
        } else {
            let disc = b * b - 4.0 * a * c;
            if disc < 0.0 {
                return [None, None];
            }
            let q = -0.5 * (b + disc.sqrt().copysign(b));
            let (x, y) = if q == 0.0 { (0.0, 0.0) } else { (q / a, c / q) };
            (x.min(y), x.max(y))
        };
        let keep = |t: f64| -> Option<Cross> {
            if !(t > 0.0 && t < tmax as f64) {
                return None;
            }
            let z = oz + t * dz;
            if !(0.0..=self.height).contains(&z) {
                return None;
            }
            // The gradient of |q|² − r², which points out.
            let q = op + dp * t;
            let r = r0 + dr * t;
            let entering = (q - self.axis * (r * self.slope)).dot(d) < 0.0;
            if self.inside_only && entering {
                return None;
            }
            Some(Cross { t: t as f32, entering })
        };
        let (a, b) = (keep(t0), keep(t1));
        if a.is_none() { [b, None] } else { [a, b] }
    }

    /// The nearest crossing in `(0, tmax)`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, tmax: f32) -> Option<f32> {
        self.crossings(ray, tmax)[0].map(|c| c.t)
    }

    /// The surface at distance `t` along `ray`.
    /// The surface at distance `t` along `ray`; its uv only when `uv` asks for it
    /// (else zero), as the angle costs an arctangent.
    pub fn surface(&self, ray: &Ray, t: f32, uv: bool) -> SurfaceHit {
        let p = ray.o.as_dvec3() + ray.d.as_dvec3() * t as f64;
        let (z, q) = self.local(p);
        let z = z.clamp(0.0, self.height);
        let r = (self.r_base + self.slope * z).max(0.0);
        // Re-project onto the surface: the point at the same axial position and angle.
        let qn = q.try_normalize().unwrap_or_else(|| self.axis.any_orthonormal_vector());
        let on = self.base + self.axis * z + qn * r;
        let n = (qn - self.axis * self.slope).normalize();
        let p32 = on.as_vec3a();
        let scale = (self.base.abs().max_element() + self.height + r) as f32;
        let p_error = p32.abs() * gamma(2) + Vec3A::splat(scale * gamma(4));
        let n = n.as_vec3a();
        // uv: the angle about the axis (from any fixed perpendicular), and z / h.
        let uv = if uv {
            let e1 = self.axis.any_orthonormal_vector();
            let e2 = self.axis.cross(e1);
            let u = (qn.dot(e2).atan2(qn.dot(e1)) / std::f64::consts::TAU).rem_euclid(1.0);
            glam::Vec2::new(u as f32, (z / self.height) as f32)
        } else {
            glam::Vec2::ZERO
        };
        SurfaceHit {
            t,
            p: p32,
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
}

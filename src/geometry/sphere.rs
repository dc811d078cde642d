//! Spheres (and, through a non-uniform transform, ellipsoids), intersected
//! analytically.
//!
//! Scene syntax: `{ type = "sphere", center = [0, 1, 0], radius = 1, material = "glass" }`.
//!
//! The quadratic uses the discriminant form of Hearn & Baker (as in Ray Tracing Gems,
//! ch. 7): `r² − |f − (f·d)d|²` with `f = o − c`, which stays accurate for rays far
//! from the sphere; the hit point is re-projected onto the surface and its error
//! bounded by γ₅|p − c| (pbrt-v4 §6.8.5).

use super::{Cross, ObjectSpace, Ray, SurfaceHit, Transform, gamma};
use glam::Vec3A;

#[derive(Clone, Debug)]
pub struct Sphere {
    pub center: Vec3A,
    pub radius: f32,
    pub material: u32,
    /// Only the inside is visible: the crossing where a ray enters is ignored (an
    /// NFF sphere with a negative radius).
    pub inside_only: bool,
    /// Object-to-world map when the sphere is not a plain sphere in world space (an
    /// ellipsoid): the object space every transformed shape shares.
    pub transform: Option<Box<ObjectSpace>>,
}

impl Sphere {
    /// A sphere placed by `transform`; similarity transforms are baked into the
    /// centre and radius so that only true ellipsoids pay for the general path.
    pub fn new(center: Vec3A, radius: f32, material: u32, transform: &Transform) -> Sphere {
        if transform.is_identity() {
            return Sphere {
                center,
                radius,
                material,
                inside_only: false,
                transform: None,
            };
        }
        if let Some(s) = transform.uniform_scale() {
            return Sphere {
                center: transform.point(center),
                radius: radius * s,
                material,
                inside_only: false,
                transform: None,
            };
        }
        Sphere {
            center,
            radius,
            material,
            inside_only: false,
            transform: Some(Box::new(ObjectSpace::from_transform(transform))),
        }
    }

    /// The same sphere, visible only from inside.
    pub fn inside_only(self) -> Sphere {
        Sphere {
            inside_only: true,
            ..self
        }
    }

    /// Both roots `t0 ≤ t1` along a unit-direction ray in the sphere's own space.
    #[inline]
    fn roots(&self, o: Vec3A, d: Vec3A) -> Option<(f32, f32)> {
        let f = o - self.center;
        let b = f.dot(d);
        let perp = f - d * b;
        let r2 = self.radius * self.radius;
        let disc = r2 - perp.length_squared();
        if disc < 0.0 {
            return None;
        }
        let c = f.length_squared() - r2;
        let q = -b - disc.sqrt().copysign(b);
        if q == 0.0 {
            return Some((0.0, 0.0));
        }
        let (t0, t1) = (c / q, q);
        Some(if t0 <= t1 { (t0, t1) } else { (t1, t0) })
    }

    /// How far the distance to a crossing may be from the exact one, for a ray from
    /// `o`: γ₆(|o − c| + r). The Hearn–Baker roots round b = f·d and f − (f·d)d to
    /// a few γ of |f| = |o − c|, and c/q adds its own; the deepest a computed point
    /// was found inside a neighbour in the SPD's shells (sizes 2 to 6) was
    /// γ₄·₄(|o − c| + r), so γ₆ leaves room (docs/stability.md).
    ///
    /// The re-projection makes the point exact on this sphere, but which of two
    /// surfaces a ray meets first was decided by these distances: where another
    /// surface passes within this error of the point (shells' spheres are 1% apart
    /// and coincide over most of their area), the point can lie inside it, and a
    /// shadow ray from there was blocked where it left that sphere. Counting this
    /// error along the ray in the point's error moves spawned rays out of any surface
    /// that close.
    #[inline]
    fn distance_error(&self, o: Vec3A) -> f32 {
        gamma(6) * ((o - self.center).length() + self.radius)
    }

    /// The ray in the space where the sphere is round, and the factor that turns
    /// distances there into world distances.
    #[inline]
    fn local_ray(&self, ray: &Ray) -> (Vec3A, Vec3A, f32) {
        match &self.transform {
            None => (ray.o, ray.d, 1.0),
            Some(space) => match space.unit_ray(ray) {
                Some((r, scale)) => (r.o, r.d, scale as f32),
                None => (ray.o, ray.d, f32::NAN),
            },
        }
    }

    /// Up to two crossings in `(0, tmax)`: where the ray enters, then where it leaves.
    // Not inlined, so that profiles can tell primitive tests from traversal
    // (docs/spd.md); the call costs nothing measurable.
    #[inline(never)]
    pub fn crossings(&self, ray: &Ray, tmax: f32) -> [Option<Cross>; 2] {
        let (o, d, scale) = self.local_ray(ray);
        match self.roots(o, d) {
            None => [None, None],
            Some((t0, t1)) => {
                let ok = |t: f32, entering: bool| {
                    let t = t * scale;
                    (t > 0.0 && t < tmax).then_some(Cross { t, entering })
                };
                let enter = if self.inside_only { None } else { ok(t0, true) };
                [enter, ok(t1, false)]
            }
        }
    }

    /// The nearest crossing in `(0, tmax)`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, tmax: f32) -> Option<f32> {
        let [a, b] = self.crossings(ray, tmax);
        a.or(b).map(|c| c.t)
    }

    /// Whether `p` is inside (or on) the sphere.
    pub fn inside(&self, p: Vec3A) -> bool {
        let q = match &self.transform {
            None => p,
            Some(space) => space.to_object(p),
        };
        (q - self.center).length_squared() <= self.radius * self.radius
    }

    /// The surface at distance `t` along `ray`; its uv only when `uv` asks for it
    /// (else zero), as the longitude and latitude cost two inverse trigonometric
    /// functions.
    pub fn surface(&self, ray: &Ray, t: f32, uv: bool) -> SurfaceHit {
        let (o, d, scale) = self.local_ray(ray);
        let p_hit = o + d * (t / scale);
        // Re-project onto the surface, so the error is that of the projection only.
        let rel = p_hit - self.center;
        let rel = rel * (self.radius / rel.length());
        let p_local = self.center + rel;
        // (For an ellipsoid, the object-space ray's origin was rounded to f32 once
        // more: one rounding of the point's own size more.)
        let rounding = if self.transform.is_some() { gamma(2) } else { gamma(1) };
        let err_local = rel.abs() * gamma(5) + p_local.abs() * rounding + d.abs() * self.distance_error(o);
        let n_local = rel / self.radius;
        let (p, p_error, n) = match &self.transform {
            None => (p_local, err_local, n_local),
            Some(tf) => {
                let (p, e) = tf.point_with_error(p_local, err_local);
                (p, e, tf.normal(n_local))
            }
        };
        SurfaceHit {
            t,
            p,
            p_error,
            ng: n,
            ns: n,
            uv: if uv { sphere_uv(n_local) } else { glam::Vec2::ZERO },
            material: self.material,
            object: 0,
            prim: super::NO_PRIM,
            convex: false,
        }
    }

    pub fn bounds(&self) -> (Vec3A, Vec3A) {
        let r = Vec3A::splat(self.radius);
        match &self.transform {
            None => (self.center - r, self.center + r),
            Some(space) => space.bounds((self.center - r).as_dvec3(), (self.center + r).as_dvec3()),
        }
    }
}

/// A sphere's texture coordinates at the unit object-space normal `n`: u is the
/// longitude about +y, 0 (and 1) facing −z and ½ facing +z; v the latitude, 0 at the
/// bottom pole and 1 at the top.
pub fn sphere_uv(n: Vec3A) -> glam::Vec2 {
    let u = 0.5 + n.x.atan2(n.z) / std::f32::consts::TAU;
    let v = (n.y.clamp(-1.0, 1.0)).asin() / std::f32::consts::PI + 0.5;
    glam::Vec2::new(u, v)
}

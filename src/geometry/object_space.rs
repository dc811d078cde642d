//! Object space: the one helper every transformed shape (box, cylinder, cone, torus,
//! instance) uses to take a ray into its own frame and the hit back out, in f64.
//!
//! The map is kept in f64 both ways, so the ray in object space is the world ray to
//! 16 digits. The direction is not renormalised there: a world ray `o + t d` is
//! `M⁻¹o + t M⁻¹d` in object space, so an object-space root `t` is the world
//! distance itself. A hit is re-projected onto the surface in object space, mapped
//! back in f64 and rounded to f32 once, so its error bound is that rounding plus a
//! margin for the f64 arithmetic.

use super::{Ray, gamma};
use glam::{DAffine3, DMat3, DVec3, Vec3A};

/// An invertible affine map from a shape's object space to world space, in f64.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObjectSpace {
    world_from_object: DAffine3,
    object_from_world: DAffine3,
    /// The inverse transpose of the linear part: what normals map by.
    normal_from_object: DMat3,
    /// |M|, for bounding the error of mapped points.
    abs_linear: DMat3,
}

/// A relative margin for the f64 steps between an object-space point and its f32
/// world coordinates: far below f32's own rounding, so bounds stay tight.
const F64_MARGIN: f64 = 64.0 * f64::EPSILON;

impl ObjectSpace {
    pub const IDENTITY: ObjectSpace = ObjectSpace {
        world_from_object: DAffine3::IDENTITY,
        object_from_world: DAffine3::IDENTITY,
        normal_from_object: DMat3::IDENTITY,
        abs_linear: DMat3::IDENTITY,
    };

    /// The object space of `tf` (already checked to be invertible).
    pub fn new(world_from_object: DAffine3) -> Option<ObjectSpace> {
        let det = world_from_object.matrix3.determinant();
        if !det.is_finite() || det == 0.0 || !world_from_object.is_finite() {
            return None;
        }
        let object_from_world = world_from_object.inverse();
        let m = world_from_object.matrix3;
        Some(ObjectSpace {
            world_from_object,
            object_from_world,
            normal_from_object: object_from_world.matrix3.transpose(),
            abs_linear: DMat3::from_cols(m.x_axis.abs(), m.y_axis.abs(), m.z_axis.abs()),
        })
    }

    /// From an f32 transform (the scene's `Transform`).
    pub fn from_transform(tf: &super::Transform) -> ObjectSpace {
        let a = tf.world_from_object;
        let m = a.matrix3;
        let d = |v: Vec3A| v.as_dvec3();
        ObjectSpace::new(DAffine3 {
            matrix3: DMat3::from_cols(d(m.x_axis), d(m.y_axis), d(m.z_axis)),
            translation: d(a.translation),
        })
        .unwrap_or(ObjectSpace::IDENTITY)
    }

    /// This space placed inside `parent` (parent × self).
    pub fn within(&self, parent: &ObjectSpace) -> Option<ObjectSpace> {
        ObjectSpace::new(parent.world_from_object * self.world_from_object)
    }

    pub fn matrix(&self) -> DAffine3 {
        self.world_from_object
    }

    pub fn is_identity(&self) -> bool {
        self.world_from_object == DAffine3::IDENTITY
    }

    /// The world ray in object space; its parameter is the world distance.
    #[inline]
    pub fn ray(&self, ray: &Ray) -> (DVec3, DVec3) {
        (
            self.object_from_world.transform_point3(ray.o.as_dvec3()),
            self.object_from_world.transform_vector3(ray.d.as_dvec3()),
        )
    }

    /// A world point for an object-space point on the surface, with the bound on
    /// the error of its f32 coordinates; and the unit world normal for an
    /// object-space normal.
    #[inline]
    pub fn surface(&self, p: DVec3, n: DVec3) -> (Vec3A, Vec3A, Vec3A) {
        let w = self.world_from_object.transform_point3(p);
        let p32 = w.as_vec3a();
        let reach = self.abs_linear * p.abs() + self.world_from_object.translation.abs();
        let err = p32.abs() * gamma(1) + (reach * F64_MARGIN).as_vec3a();
        let n = (self.normal_from_object * n).normalize_or(DVec3::Y).as_vec3a();
        (p32, err, n)
    }

    /// The world box of an object-space box, rounded outward.
    pub fn bounds(&self, lo: DVec3, hi: DVec3) -> (Vec3A, Vec3A) {
        let mut min = DVec3::INFINITY;
        let mut max = DVec3::NEG_INFINITY;
        for i in 0..8 {
            let c = DVec3::new(
                if i & 1 == 0 { lo.x } else { hi.x },
                if i & 2 == 0 { lo.y } else { hi.y },
                if i & 4 == 0 { lo.z } else { hi.z },
            );
            let w = self.world_from_object.transform_point3(c);
            min = min.min(w);
            max = max.max(w);
        }
        let pad = min.abs().max(max.abs()) * (2.0 * f32::EPSILON as f64);
        ((min - pad).as_vec3a(), (max + pad).as_vec3a())
    }

    /// A world point from an object-space f32 point with error bound `err` (for
    /// instances: a hit inside the instanced scene), and its error bound.
    pub fn point_with_error(&self, p: Vec3A, err: Vec3A) -> (Vec3A, Vec3A) {
        let w = self.world_from_object.transform_point3(p.as_dvec3());
        let p32 = w.as_vec3a();
        let reach = self.abs_linear * p.as_dvec3().abs() + self.world_from_object.translation.abs();
        let e = (self.abs_linear * err.as_dvec3()) * (1.0 + F64_MARGIN) + reach * F64_MARGIN;
        (p32, p32.abs() * gamma(1) + e.as_vec3a())
    }

    /// A world point in object space, rounded to f32.
    pub fn to_object(&self, p: Vec3A) -> Vec3A {
        self.object_from_world.transform_point3(p.as_dvec3()).as_vec3a()
    }

    /// A world normal from an object-space normal.
    pub fn normal(&self, n: Vec3A) -> Vec3A {
        (self.normal_from_object * n.as_dvec3())
            .normalize_or(DVec3::Y)
            .as_vec3a()
    }

    /// The world ray in object space as an f32 ray with a unit direction, and the
    /// factor that turns object-space distances along it into world distances.
    pub fn unit_ray(&self, ray: &Ray) -> Option<(Ray, f64)> {
        let (o, d) = self.ray(ray);
        let len = d.length();
        if !(len > 0.0 && len.is_finite()) {
            return None;
        }
        Some((Ray::new(o.as_vec3a(), (d / len).as_vec3a()), 1.0 / len))
    }
}

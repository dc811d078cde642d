//! Affine transforms for shapes, with the error bound of a transformed point.
//!
//! Scene syntax (applied in this order: scale, rotate, translate), or a full matrix:
//! ```toml
//! transform = { scale = [1, 2, 1], rotate = { axis = [0, 1, 0], degrees = 30 }, translate = [0, 1, 0] }
//! transform = { matrix = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]] }   # rows; the last row is 0 0 0 1
//! ```

use super::gamma;
use glam::{Affine3A, Mat3A, Vec3A};

/// An invertible affine map from a shape's object space to world space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    pub world_from_object: Affine3A,
    pub object_from_world: Affine3A,
}

impl Transform {
    pub const IDENTITY: Transform = Transform {
        world_from_object: Affine3A::IDENTITY,
        object_from_world: Affine3A::IDENTITY,
    };

    /// None when the matrix is singular or not finite. Singular is judged relative to
    /// the matrix's own size, |det| against the product of its column lengths (1 for a
    /// rotation, s³ for a uniform scale s), so `scale = 5e-5` is as regular as
    /// `scale = 1`; only columns within 1e-6 of coplanar are refused.
    pub fn new(world_from_object: Affine3A) -> Option<Transform> {
        let m = world_from_object.matrix3;
        let cols = [m.x_axis, m.y_axis, m.z_axis].map(|c| glam::DVec3::new(c.x as f64, c.y as f64, c.z as f64));
        let det = glam::DMat3::from_cols(cols[0], cols[1], cols[2]).determinant();
        let size = cols.iter().map(|c| c.length()).product::<f64>();
        if !det.is_finite() || det.abs() <= 1e-6 * size || size.is_nan() || !world_from_object.is_finite() {
            return None;
        }
        Some(Transform {
            world_from_object,
            object_from_world: world_from_object.inverse(),
        })
    }

    pub fn is_identity(&self) -> bool {
        self.world_from_object == Affine3A::IDENTITY
    }

    pub fn point(&self, p: Vec3A) -> Vec3A {
        self.world_from_object.transform_point3a(p)
    }

    /// A normal: the inverse transpose, renormalised.
    pub fn normal(&self, n: Vec3A) -> Vec3A {
        (self.object_from_world.matrix3.transpose() * n).normalize()
    }

    /// If the linear part is a rotation times a uniform scale, that scale.
    pub fn uniform_scale(&self) -> Option<f32> {
        let m: Mat3A = self.world_from_object.matrix3;
        let s = m.x_axis.length();
        let ortho = (m.transpose() * m - Mat3A::from_diagonal(glam::Vec3::splat(s * s)))
            .to_cols_array()
            .iter()
            .all(|v| v.abs() <= 1e-6 * s * s);
        ortho.then_some(s)
    }

    /// Transform an object-space point with error bound `err` to world space, and
    /// bound the error of the result (pbrt-v4 §6.8.4, affine case).
    pub fn point_with_error(&self, p: Vec3A, err: Vec3A) -> (Vec3A, Vec3A) {
        let m = self.world_from_object.matrix3;
        let abs_m = Mat3A::from_cols(m.x_axis.abs(), m.y_axis.abs(), m.z_axis.abs());
        let t = self.world_from_object.translation;
        let out = self.point(p);
        let e = abs_m * err * (gamma(3) + 1.0) + (abs_m * p.abs() + t.abs()) * gamma(3);
        (out, e)
    }
}

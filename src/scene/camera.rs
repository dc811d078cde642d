//! A pinhole camera.
//!
//! Scene syntax:
//! ```toml
//! [camera]
//! position = [0, 1, 5]
//! look_at = [0, 1, 0]
//! up = [0, 1, 0]          # default
//! fov = 45                # vertical field of view in degrees (default 45)
//! resolution = [640, 480] # default
//! ```

use crate::geometry::Ray;
use glam::Vec3A;

#[derive(Clone, Debug)]
pub struct Camera {
    pub position: Vec3A,
    /// Unit vectors: right, up and forward of the image plane.
    right: Vec3A,
    up: Vec3A,
    forward: Vec3A,
    /// tan(fov/2): half the image height at unit distance.
    tan_half: f32,
    pub width: u32,
    pub height: u32,
}

impl Camera {
    /// None when `look_at` equals `position` or `up` is parallel to the view direction.
    pub fn new(position: Vec3A, look_at: Vec3A, up: Vec3A, fov_deg: f32, width: u32, height: u32) -> Option<Camera> {
        let forward = crate::geometry::unit(look_at - position)?;
        let right = forward.cross(crate::geometry::unit(up)?).try_normalize()?;
        let up = right.cross(forward);
        let tan_half = (fov_deg.to_radians() * 0.5).tan();
        (tan_half.is_finite() && tan_half > 0.0).then_some(Camera {
            position,
            right,
            up,
            forward,
            tan_half,
            width,
            height,
        })
    }

    /// The unit view direction.
    pub fn forward(&self) -> Vec3A {
        self.forward
    }

    /// The same camera at another resolution.
    pub fn with_resolution(&self, width: u32, height: u32) -> Camera {
        Camera {
            width,
            height,
            ..self.clone()
        }
    }

    /// The vertical field of view.
    pub fn fov_degrees(&self) -> f32 {
        (2.0 * self.tan_half.atan()).to_degrees()
    }

    /// World to camera space, the camera looking down −z with y up (OpenEXR's
    /// `worldToCamera`, in glam's column-vector form).
    pub fn world_to_camera(&self) -> glam::Mat4 {
        let (r, u, b) = (self.right, self.up, -self.forward);
        let m = glam::Mat4::from_cols(r.extend(0.0), u.extend(0.0), b.extend(0.0), self.position.extend(1.0));
        m.inverse()
    }

    /// World to normalised device coordinates: x and y from −1 to 1 across the image
    /// (y up), z from an OpenGL projection with near plane 1e-3 and far plane 1e6.
    pub fn world_to_ndc(&self) -> glam::Mat4 {
        let aspect = self.width as f32 / self.height as f32;
        let f = 1.0 / self.tan_half;
        let (near, far) = (1e-3f32, 1e6f32);
        let projection = glam::Mat4::from_cols(
            glam::Vec4::new(f / aspect, 0.0, 0.0, 0.0),
            glam::Vec4::new(0.0, f, 0.0, 0.0),
            glam::Vec4::new(0.0, 0.0, (far + near) / (near - far), -1.0),
            glam::Vec4::new(0.0, 0.0, 2.0 * far * near / (near - far), 0.0),
        );
        projection * self.world_to_camera()
    }

    /// The angle, in radians, one pixel subtends at the centre of the image.
    pub fn pixel_angle(&self) -> f32 {
        2.0 * (self.tan_half / self.height as f32).atan()
    }

    /// The ray through film position `(x, y)` in pixels: (0, 0) is the top-left
    /// corner of the image, (width, height) the bottom-right.
    #[inline]
    pub fn ray(&self, x: f32, y: f32) -> Ray {
        let aspect = self.width as f32 / self.height as f32;
        let sx = (2.0 * x / self.width as f32 - 1.0) * self.tan_half * aspect;
        let sy = (1.0 - 2.0 * y / self.height as f32) * self.tan_half;
        let d = (self.forward + self.right * sx + self.up * sy).normalize();
        Ray::new(self.position, d)
    }
}

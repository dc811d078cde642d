//! Lights: point, directional and spot, and two area lights, sphere and rectangle,
//! each with an intensity spectrum I_L and an optional ambient spectrum I_L^A.
//!
//! An area light is its intensity spread over its shape: each shading point averages
//! `--light-samples` point lights of intensity I_L placed on it, each with its own
//! shadow ray, so its shadows are soft. A sphere is sampled uniformly in the solid
//! angle it fills as seen from the shading point (its visible cap); a rectangle
//! uniformly over its area, emitting from the side its normal (edge u × edge v)
//! faces, with Lambert's cosine there. The samples are stratified: an n × m grid
//! over the two sample dimensions, jittered by the camera sample's own random
//! stream. Area lights are not seen by camera rays.
//!
//! Scene syntax:
//! ```toml
//! [[lights]]
//! type = "point"                    # or "directional", "spot"
//! position = [0, 4, 0]              # point, spot
//! direction = [0, -1, 0]            # directional: where the light travels; spot: cone axis
//! intensity = { rgb = [1, 1, 1], scale = 20 }
//! ambient = 0.05                    # I_L^A, default 0
//! falloff = "inverse_square"        # default; or "none", or { constant = 1, linear = 0, quadratic = 0.1 }
//! cutoff = 30                       # spot: half-angle of the cone, degrees
//! dropoff = 8                       # spot: exponent of cos(angle to the axis), default 0
//! ```

use crate::spectrum::Spectrum;
use glam::Vec3A;

#[derive(Clone, Debug)]
pub enum LightShape {
    Point {
        position: Vec3A,
    },
    /// `to_light` is the unit vector toward the light (opposite its direction).
    Directional {
        to_light: Vec3A,
    },
    Spot {
        position: Vec3A,
        axis: Vec3A,
        cos_cutoff: f32,
        dropoff: f32,
    },
    Sphere {
        center: Vec3A,
        radius: f32,
    },
    /// The rectangle `center + s·u + t·v`, s and t in [−½, ½], facing `normal`.
    Rectangle {
        center: Vec3A,
        u: Vec3A,
        v: Vec3A,
        normal: Vec3A,
    },
}

/// How the intensity of a point or spot light falls with distance d.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Falloff {
    /// 1/d².
    InverseSquare,
    /// 1 / (ca + la·d + qa·d²), the classic OpenGL attenuation.
    Classic { constant: f32, linear: f32, quadratic: f32 },
}

impl Falloff {
    /// No falloff: 1 / (1 + 0·d + 0·d²).
    pub const NONE: Falloff = Falloff::Classic {
        constant: 1.0,
        linear: 0.0,
        quadratic: 0.0,
    };

    #[inline]
    pub fn factor(&self, d: f32) -> f32 {
        match *self {
            Falloff::InverseSquare => 1.0 / (d * d),
            Falloff::Classic {
                constant,
                linear,
                quadratic,
            } => 1.0 / (constant + linear * d + quadratic * d * d),
        }
    }
}

#[derive(Clone, Debug)]
pub struct Light {
    pub shape: LightShape,
    /// I_L: what lights the diffuse term, and the highlight unless `specular` is set.
    pub intensity: Spectrum,
    /// The highlight's own I_L (a `.ray` light's specular colour).
    pub specular: Option<Spectrum>,
    pub ambient: Spectrum,
    pub falloff: Falloff,
}

/// The light arriving at a point: unit direction toward the light, distance to it
/// (infinite for directional lights) and the scalar that multiplies I_L there.
#[derive(Clone, Copy, Debug)]
pub struct Incident {
    pub wi: Vec3A,
    pub distance: f32,
    pub scale: f32,
}

impl Light {
    /// Whether the light has an area (and is sampled `--light-samples` times).
    pub fn is_area(&self) -> bool {
        matches!(self.shape, LightShape::Sphere { .. } | LightShape::Rectangle { .. })
    }

    /// What the point of an area light chosen by `(u1, u2)` in [0, 1)² sends toward
    /// `p`; for a light with no area, [`Light::incident`].
    #[inline]
    pub fn sample_incident(&self, p: Vec3A, u1: f32, u2: f32) -> Option<Incident> {
        match &self.shape {
            LightShape::Sphere { center, radius } => {
                let to_c = (*center - p).as_dvec3();
                let dc = to_c.length();
                let r = *radius as f64;
                if dc <= r {
                    // Inside the light: it shines from its centre.
                    return self.toward_point(p, *center);
                }
                // A direction uniform in the cone the sphere fills, about its axis.
                let axis = to_c / dc;
                let sin2_max = (r / dc) * (r / dc);
                let cos_max = (1.0 - sin2_max).max(0.0).sqrt();
                // 1 − cos θ, kept accurate for small cones.
                let one_minus = u1 as f64 * sin2_max / (1.0 + cos_max);
                let cos_t = 1.0 - one_minus;
                let sin_t = (one_minus * (2.0 - one_minus)).max(0.0).sqrt();
                let phi = std::f64::consts::TAU * u2 as f64;
                let (e1, e2) = axis.any_orthonormal_pair();
                let w = axis * cos_t + (e1 * phi.cos() + e2 * phi.sin()) * sin_t;
                // The near side of the sphere along w.
                let b = dc * cos_t;
                let t = b - (r * r - dc * dc * sin_t * sin_t).max(0.0).sqrt();
                let d = t.max(0.0) as f32;
                Some(Incident {
                    wi: w.as_vec3a(),
                    distance: d,
                    scale: self.falloff.factor(d),
                })
            }
            LightShape::Rectangle { center, u, v, normal } => {
                let q = *center + *u * (u1 - 0.5) + *v * (u2 - 0.5);
                let inc = self.toward_point(p, q)?;
                let cos_l = -inc.wi.dot(*normal);
                (cos_l > 0.0).then_some(Incident {
                    scale: inc.scale * cos_l,
                    ..inc
                })
            }
            _ => self.incident(p),
        }
    }

    /// A point light at `q` seen from `p`.
    #[inline]
    fn toward_point(&self, p: Vec3A, q: Vec3A) -> Option<Incident> {
        let v = q - p;
        let d = v.length();
        (d > 0.0).then(|| Incident {
            wi: v / d,
            distance: d,
            scale: self.falloff.factor(d),
        })
    }

    /// What this light sends toward `p`, or None where it sends nothing. An area
    /// light answers for its centre.
    #[inline]
    pub fn incident(&self, p: Vec3A) -> Option<Incident> {
        match &self.shape {
            LightShape::Sphere { center, .. } | LightShape::Rectangle { center, .. } => self.toward_point(p, *center),
            LightShape::Directional { to_light } => Some(Incident {
                wi: *to_light,
                distance: f32::INFINITY,
                scale: 1.0,
            }),
            LightShape::Point { position } => {
                let v = *position - p;
                let d = v.length();
                (d > 0.0).then(|| Incident {
                    wi: v / d,
                    distance: d,
                    scale: self.falloff.factor(d),
                })
            }
            LightShape::Spot {
                position,
                axis,
                cos_cutoff,
                dropoff,
            } => {
                let v = *position - p;
                let d = v.length();
                if d <= 0.0 {
                    return None;
                }
                let wi = v / d;
                let cos_a = (-wi).dot(*axis);
                (cos_a >= *cos_cutoff).then(|| Incident {
                    wi,
                    distance: d,
                    scale: cos_a.max(0.0).powf(*dropoff) * self.falloff.factor(d),
                })
            }
        }
    }
}

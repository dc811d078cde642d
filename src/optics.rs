//! Mirror reflection, refraction by Snell's law, and the Fresnel equations.
//!
//! Directions are unit vectors; `n` is the unit normal on the side the incident
//! ray comes from (`d·n < 0`), and `eta = eta_i / eta_t` is the ratio of the indices
//! on the incident and transmitted sides.

use glam::Vec3A;

/// Mirror reflection of direction `d` about `n`: `r = d − 2(d·n)n`.
#[inline]
pub fn reflect(d: Vec3A, n: Vec3A) -> Vec3A {
    d - n * (2.0 * d.dot(n))
}

/// The cosine of the transmitted angle, or None past the critical angle.
/// Snell: eta_i sin(theta_i) = eta_t sin(theta_t), so sin²θt = eta² sin²θi; total
/// internal reflection starts where sin²θt reaches 1, at the critical angle itself.
///
/// `cos_i` comes from f32 unit vectors and carries a few units of rounding, which
/// sin²θt amplifies by eta². A ray that left a parallel slab at 89.99° meets the far
/// face with sin²θt = 1 − 3e-8, closer to 1 than that error, and f32 would call it
/// totally reflected about half the time. So sin²θt within its rounding bound of 1 is
/// a grazing transmission (cosθt = 0), not total internal reflection: the critical
/// angle moves by less than 0.001° (for indices up to diamond's), and no grazing ray
/// is spuriously trapped.
#[inline]
pub fn cos_transmitted(cos_i: f32, eta: f32) -> Option<f32> {
    let sin2_i = (1.0 - cos_i * cos_i).max(0.0);
    let sin2_t = eta * eta * sin2_i;
    if sin2_t < 1.0 {
        return Some((1.0 - sin2_t).sqrt());
    }
    let rounding = eta * eta * (32.0 * cos_i.abs() + 8.0) * f32::EPSILON;
    (sin2_t <= 1.0 + rounding).then_some(0.0)
}

/// The refracted direction of `d` through a surface with normal `n`, or None under
/// total internal reflection: `t = eta d + (eta cosθi − cosθt) n`.
#[inline]
pub fn refract(d: Vec3A, n: Vec3A, eta: f32) -> Option<Vec3A> {
    let cos_i = -d.dot(n);
    let cos_t = cos_transmitted(cos_i, eta)?;
    Some((d * eta + n * (eta * cos_i - cos_t)).normalize_or(d))
}

/// [`refract`] about the shading normal `ns`, kept on the far side of the geometric
/// surface (`ng`, facing the incident ray): an interpolated normal can bend a
/// refracted ray back to the side it came from, where it would hit its own surface
/// again and be trapped. Then the geometric normal refracts it instead, as reflection
/// falls back to it for a mirror ray sent under the surface.
#[inline]
pub fn refract_shaded(d: Vec3A, ns: Vec3A, ng: Vec3A, eta: f32) -> Option<Vec3A> {
    match refract(d, ns, eta) {
        Some(t) if t.dot(ng) < 0.0 => Some(t),
        _ if ns == ng => None,
        _ => refract(d, ng, eta).filter(|t| t.dot(ng) < 0.0),
    }
}

/// Unpolarised Fresnel reflectance of a dielectric interface: the mean of
/// r_s = (ηi cosθi − ηt cosθt)/(ηi cosθi + ηt cosθt) and
/// r_p = (ηt cosθi − ηi cosθt)/(ηt cosθi + ηi cosθt), squared. 1 under total
/// internal reflection.
#[inline]
pub fn fresnel_dielectric(cos_i: f32, eta: f32) -> f32 {
    let cos_i = cos_i.clamp(0.0, 1.0);
    match cos_transmitted(cos_i, eta) {
        None => 1.0,
        Some(cos_t) => {
            // Divide through by eta_t: eta_i → eta, eta_t → 1.
            let rs = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
            let rp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
            0.5 * (rs * rs + rp * rp)
        }
    }
}

//! Dielectric interfaces: which media meet at a transmissive surface, the weights of
//! the reflected and refracted rays (Fresnel in physical mode), and refraction by
//! Snell's law per wavelength under the dispersion strategy (docs/dispersion.md).

use super::{Cx, DISPERSION, Integrator, Local, MaterialTables, Slot};
use crate::geometry::{Ray, SurfaceHit, spawn_origin};
use crate::media::Media;
use crate::optics::{cos_transmitted, fresnel_dielectric, refract_shaded};
use crate::options::Dispersion;
use crate::options::ShadingMode;
use crate::spectrum::{SampledSpectrum, Wavelengths};
use glam::Vec3A;

/// What a ray meets at a surface, as a medium boundary.
pub(super) enum Side<const N: usize> {
    /// An opaque surface: no medium behind it.
    Opaque,
    /// A surface of a medium nested in one of higher priority: no optical interface;
    /// the ray goes straight on, into these media.
    Nested(Media),
    Interface(Interface<N>),
}

impl Integrator<'_> {
    /// The media on the two sides of `hit`'s surface for a ray in `media`.
    pub(super) fn interface<const N: usize>(
        &self,
        hit: &SurfaceHit,
        front: bool,
        media: Media,
        wl: &Wavelengths,
    ) -> Side<N> {
        if self.materials[hit.material as usize].transmission.is_zero() {
            return Side::Opaque;
        }
        let mats = &self.scene.materials;
        let id = hit.material;
        let (child, real, incident, transmitted) = if front {
            let inner = media.with(id);
            (inner, inner.top(mats) == Some(id), media.top(mats), Some(id))
        } else {
            let outer = media.without(id);
            let nested = media.contains(id) && media.top(mats) != Some(id);
            (outer, !nested, Some(id), outer.top(mats))
        };
        if !real {
            return Side::Nested(child);
        }
        // η = η_i / η_t per wavelength (air, n = 1, where there is no medium); one
        // division when both indices are constants, the same bits as one per lane.
        let constant = |m: Option<u32>| match m {
            None => Some(1.0),
            Some(i) => self.materials[i as usize].ior.constant(),
        };
        if let (Some(a), Some(b)) = (constant(incident), constant(transmitted)) {
            return Side::Interface(Interface {
                eta: SampledSpectrum::splat(a / b),
                dispersive: false,
                media: child,
            });
        }
        let n = |m: Option<u32>| m.map(|i| self.materials[i as usize].ior.get(wl));
        let dispersive = [incident, transmitted]
            .iter()
            .flatten()
            .any(|i| self.materials[*i as usize].ior.is_dispersive());
        let eta = match (n(incident), n(transmitted)) {
            (Some(a), Some(b)) => a / b,
            (Some(a), None) => a,
            (None, Some(b)) => SampledSpectrum::splat(1.0) / b,
            (None, None) => SampledSpectrum::splat(1.0),
        };
        Side::Interface(Interface {
            eta,
            dispersive,
            media: child,
        })
    }

    /// The weights of the reflected and refracted rays: K_S and K_T (classic), or for a
    /// transmissive material in physical mode Fresnel's F and (1 − F)·K_T per wavelength.
    pub(super) fn weights<const N: usize>(
        &self,
        at: &Local<N>,
        interface: Option<&Interface<N>>,
        mt: &MaterialTables,
        wl: &Wavelengths,
    ) -> (SampledSpectrum<N>, SampledSpectrum<N>) {
        let k_t = match interface {
            None => SampledSpectrum::ZERO,
            Some(_) => at.tinted(Slot::Transmission, mt.transmission.get(wl)),
        };
        match (self.mode, interface) {
            (ShadingMode::Classic, _) => {
                let k_s = if mt.specular.is_zero() {
                    SampledSpectrum::ZERO
                } else {
                    at.tinted(Slot::Specular, mt.specular.get(wl))
                };
                (k_s, k_t)
            }
            (ShadingMode::Physical, None) => (at.tinted(Slot::Specular, mt.specular.get(wl)), k_t),
            (ShadingMode::Physical, Some(i)) => {
                // Fresnel's F, or 1 where no refracted ray can leave: the shading
                // normal may allow one that the geometric side does not
                // (optics::refract_shaded), and that light must be reflected, not lost.
                let cos_i = -at.d.dot(at.ns);
                let fresnel = |eta: f32| match refract_shaded(at.d, at.ns, at.ng, eta) {
                    Some(_) => fresnel_dielectric(cos_i, eta),
                    None => 1.0,
                };
                let f = if DISPERSION && i.dispersive {
                    SampledSpectrum::from_fn(|k| fresnel(i.eta.0[k]))
                } else {
                    SampledSpectrum::splat(fresnel(i.eta.0[0]))
                };
                (f, (SampledSpectrum::splat(1.0) - f) * k_t)
            }
        }
    }

    /// K_T I_T: one refracted ray for a constant index or a single wavelength; at a
    /// dispersive interface, as the dispersion strategy says (docs/dispersion.md).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn refracted<const N: usize>(
        &self,
        at: &Local<N>,
        interface: &Interface<N>,
        k_t: &SampledSpectrum<N>,
        depth: u32,
        beta: &SampledSpectrum<N>,
        cx: &mut Cx,
    ) -> SampledSpectrum<N> {
        let beta_t = *beta * *k_t;
        if !self.worth_tracing(&beta_t) {
            return SampledSpectrum::ZERO;
        }
        if !DISPERSION || !interface.dispersive || beta_t.nonzero_lanes() == 1 {
            // The packet stays whole: one direction serves every wavelength.
            let lane = beta_t.0.iter().position(|v| *v != 0.0).unwrap_or(0);
            return match refract_shaded(at.d, at.ns, at.ng, interface.eta.0[lane]) {
                Some(dir) => *k_t * self.refracted_ray(at, interface, dir, depth, &beta_t, cx),
                None => SampledSpectrum::ZERO, // total internal reflection
            };
        }
        self.dispersed(at, interface, k_t, depth, &beta_t, cx)
    }

    /// K_T I_T at a dispersive interface for a packet of several wavelengths. Kept
    /// out of line: scenes without dispersion never come here, and their shading code
    /// stays as small as if this did not exist.
    #[inline(never)]
    #[allow(clippy::too_many_arguments)]
    fn dispersed<const N: usize>(
        &self,
        at: &Local<N>,
        interface: &Interface<N>,
        k_t: &SampledSpectrum<N>,
        depth: u32,
        beta_t: &SampledSpectrum<N>,
        cx: &mut Cx,
    ) -> SampledSpectrum<N> {
        let wl = cx.wl;
        let beta_t = *beta_t;
        // Each wavelength's direction; None under total internal reflection.
        let mut dirs = [None; N];
        for (i, d) in dirs.iter_mut().enumerate().take(wl.n) {
            if beta_t.0[i] != 0.0 {
                *d = refract_shaded(at.d, at.ns, at.ng, interface.eta.0[i]);
            }
        }
        let mut out = SampledSpectrum::ZERO;
        match self.dispersion {
            Dispersion::Split => {
                cx.counts.splits += 1;
                for (i, dir) in dirs.iter().enumerate().take(wl.n) {
                    let beta_i = beta_t.only_lane(i);
                    if let (Some(dir), true) = (*dir, self.worth_tracing(&beta_i)) {
                        let l = self.refracted_ray(at, interface, dir, depth, &beta_i, cx);
                        out.0[i] = k_t.0[i] * l.0[i];
                    }
                }
            }
            Dispersion::Hero => {
                // One lane, chosen by a hash of where the packet is, carries the
                // packet: its weight times the number of lanes keeps the estimate
                // unbiased over the choice.
                cx.counts.splits += 1;
                let active = beta_t.nonzero_lanes();
                let pick = hash_point(at.hit.p) as usize % active;
                let h = (0..wl.n).filter(|&i| beta_t.0[i] != 0.0).nth(pick).unwrap_or(0);
                let scale = active as f32;
                let mut beta_h = beta_t.only_lane(h);
                beta_h.0[h] *= scale;
                if let Some(dir) = dirs[h] {
                    let l = self.refracted_ray(at, interface, dir, depth, &beta_h, cx);
                    out.0[h] = k_t.0[h] * l.0[h] * scale;
                }
            }
            Dispersion::Adaptive => {
                // The wavelengths still carrying light: not zero, not totally reflected.
                let mut live = [0usize; N];
                let mut m = 0;
                for (i, d) in dirs.iter().enumerate().take(wl.n) {
                    if d.is_some() && beta_t.0[i] != 0.0 {
                        live[m] = i;
                        m += 1;
                    }
                }
                // Greedy groups in wavelength order: a group takes wavelengths while
                // their directions stay within the tolerance of its first (the chord
                // equals the angle to third order). Directions move monotonically with
                // the index, so this is the fewest groups whose spread is within it.
                let dir = |k: usize| dirs[live[k]].unwrap_or_default();
                // A wavelength may ride on another's direction only if it could
                // refract back out along it: otherwise, near its critical angle, the
                // borrowed direction would totally reflect it at every later surface
                // (inside a ball, for ever) where splitting lets it out.
                let escapes =
                    |k: usize, d: Vec3A| cos_transmitted(-d.dot(at.ns).abs(), 1.0 / interface.eta.0[live[k]]).is_some();
                let (mut start, mut groups) = (0, 0);
                while start < m {
                    let mut end = start + 1;
                    while end < m && (dir(end) - dir(start)).length() <= self.tolerance {
                        end += 1;
                    }
                    while end - start > 1 && !(start..end).all(|k| escapes(k, dir((start + end - 1) / 2))) {
                        end -= 1;
                    }
                    let group = &live[start..end];
                    let mut beta = SampledSpectrum::ZERO;
                    for &i in group {
                        beta.0[i] = beta_t.0[i];
                    }
                    if self.worth_tracing(&beta) {
                        // The middle wavelength's direction carries the group.
                        let centre = dir((start + end - 1) / 2);
                        let l = self.refracted_ray(at, interface, centre, depth, &beta, cx);
                        for &i in group {
                            out.0[i] = k_t.0[i] * l.0[i];
                        }
                    }
                    groups += 1;
                    start = end;
                }
                cx.counts.splits += (groups > 1) as u64;
            }
        }
        out
    }

    /// One refracted ray into the medium on the far side of `interface`.
    #[allow(clippy::too_many_arguments)]
    fn refracted_ray<const N: usize>(
        &self,
        at: &Local<N>,
        interface: &Interface<N>,
        dir: Vec3A,
        depth: u32,
        beta: &SampledSpectrum<N>,
        cx: &mut Cx,
    ) -> SampledSpectrum<N> {
        let origin = spawn_origin(at.hit.p, at.hit.p_error, at.ng, dir);
        cx.counts.refraction += 1;
        self.trace(
            &Ray::new(origin, dir),
            at.hit.leaving(dir),
            depth + 1,
            beta,
            interface.media,
            cx,
        )
    }
}

/// The two sides of a transmissive surface: η = η_i / η_t per wavelength, whether
/// it varies with wavelength, and the media on the far side.
pub(super) struct Interface<const N: usize> {
    eta: SampledSpectrum<N>,
    dispersive: bool,
    media: Media,
}

/// A well-mixed 32-bit hash of a point's bits, for choices that must be the same on
/// every run.
fn hash_point(p: Vec3A) -> u32 {
    let mut h = 0x9e37_79b9_7f4a_7c15u64;
    for v in p.to_array() {
        h = (h ^ v.to_bits() as u64).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        h ^= h >> 31;
    }
    (h >> 32) as u32
}

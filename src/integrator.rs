//! The Whitted recursion, per wavelength (docs/shading.md):
//!
//! `I = I_E + Σ_L [K_A I_L^A + (K_D <N,L> + K_S <V,R>^n) I_L S_L] + K_S I_R + K_T I_T`
//!
//! - Reflected rays leave only from outside a shape (`d·n < 0`); in physical mode also
//!   from inside, so that a dielectric conserves energy.
//! - Refracted rays follow Snell's law per wavelength. A packet that meets a
//!   dispersive interface splits into single-wavelength rays; with a constant index
//!   it stays whole.
//! - A child is cast only while some wavelength's path throughput β (the product of
//!   the K_S and K_T on the way) is at least the cutoff: the seed's "divide the
//!   cutoff by K_S (or K_T)" rule, written as a product.
//! - S_L multiplies the K_T of every surface a shadow ray crosses; an opaque one ends it.

use crate::geometry::{Cross, Ray, SurfaceHit, spawn_origin};
use crate::media::Media;
use crate::optics::{fresnel_dielectric, reflect, refract};
use crate::scene::{Incident, Material, Scene, ShadingMode};
use crate::settings::Dispersion;
use crate::settings::RenderSettings;
use crate::spectrum::{
    MAX_WAVELENGTHS, SampledSpectrum, Spectrum, Tabulated, TabulatedIor, WavelengthSampler, Wavelengths,
};
pub use crate::stats::RayCounts;
use glam::Vec3A;
use std::f32::consts::PI;

/// Shadow rays stop this fraction short of a point light, so the light's own
/// position is never counted as a blocker.
const SHADOW_EPSILON: f32 = 1e-4;

/// False only in the benchmark build that measures what dispersion support costs.
const DISPERSION: bool = !cfg!(feature = "bench-no-dispersion");

/// Evaluates the recursion for one scene and one set of settings.
pub struct Integrator<'a> {
    scene: &'a Scene,
    max_depth: u32,
    cutoff: f32,
    mode: ShadingMode,
    dispersion: Dispersion,
    /// Adaptive splitting: the largest chord between two unit directions kept together.
    tolerance: f32,
    /// The packets this render draws, and every scene spectrum tabulated over them.
    sampler: WavelengthSampler,
    materials: Vec<MaterialTables>,
    lights: Vec<Tabulated>,
    background: Tabulated,
}

/// A material's spectra, tabulated over the render's packets.
struct MaterialTables {
    emission: Tabulated,
    /// K_A times the scene's ambient light.
    ambient: Tabulated,
    diffuse: Tabulated,
    specular: Tabulated,
    transmission: Tabulated,
    /// Beer–Lambert σ_a per unit length.
    absorption: Tabulated,
    ior: TabulatedIor,
}

/// The geometry of one shading point, normals turned toward the incoming ray.
struct Local<'h> {
    hit: &'h SurfaceHit,
    /// Incoming direction.
    d: Vec3A,
    ng: Vec3A,
    ns: Vec3A,
}

impl<'a> Integrator<'a> {
    pub fn new(scene: &'a Scene, settings: &RenderSettings) -> Integrator<'a> {
        let sampler = WavelengthSampler::new(settings.sampling, settings.wavelengths);
        let tab = |s: &Spectrum| Tabulated::new(s, &sampler);
        let materials = scene
            .materials
            .iter()
            .map(|m| MaterialTables {
                emission: tab(&m.emission),
                ambient: Tabulated::product(&m.ambient, &scene.ambient, &sampler),
                diffuse: tab(&m.diffuse),
                specular: tab(&m.specular),
                transmission: tab(&m.transmission),
                absorption: tab(&m.absorption),
                ior: TabulatedIor::new(&m.ior, &sampler),
            })
            .collect();
        let lights = scene.lights.iter().map(|l| tab(&l.intensity)).collect();
        let background = tab(&scene.background);
        Integrator {
            scene,
            max_depth: settings.max_depth,
            cutoff: settings.cutoff,
            mode: settings.mode,
            dispersion: settings.dispersion,
            tolerance: settings.dispersion_tolerance,
            sampler,
            materials,
            lights,
            background,
        }
    }

    /// The wavelength packets of this render; camera rays must draw from these for
    /// the tabulated spectra to be used.
    pub fn wavelengths(&self) -> &WavelengthSampler {
        &self.sampler
    }

    /// Radiance along a camera ray, and whether it hit a surface.
    pub fn camera_ray(&self, ray: &Ray, wl: &Wavelengths, counts: &mut RayCounts) -> (SampledSpectrum, bool) {
        counts.camera += 1;
        let beta = SampledSpectrum::from_fn(|i| if i < wl.n { 1.0 } else { 0.0 });
        match self.scene.accel.closest_hit_counted(ray, f32::INFINITY, counts) {
            None => (self.background.get(wl), false),
            Some(hit) => {
                counts.camera_hits += 1;
                (self.shade(ray, &hit, 1, &beta, wl, Media::AIR, counts), true)
            }
        }
    }

    /// Radiance arriving along `ray`, which travels through `media`: Beer–Lambert
    /// absorption of the innermost medium over the distance to the hit.
    #[allow(clippy::too_many_arguments)]
    fn trace(
        &self,
        ray: &Ray,
        depth: u32,
        beta: &SampledSpectrum,
        wl: &Wavelengths,
        media: Media,
        counts: &mut RayCounts,
    ) -> SampledSpectrum {
        let hit = self.scene.accel.closest_hit_counted(ray, f32::INFINITY, counts);
        let absorbing = media
            .top(&self.scene.materials)
            .map(|m| &self.materials[m as usize].absorption)
            .filter(|a| !a.is_zero());
        match (hit, absorbing) {
            (None, None) => self.background.get(wl),
            (None, Some(_)) => SampledSpectrum::ZERO, // an endless absorbing path
            (Some(hit), None) => self.shade(ray, &hit, depth, beta, wl, media, counts),
            (Some(hit), Some(sigma)) => {
                let att = (sigma.get(wl) * -hit.t).exp();
                att * self.shade(ray, &hit, depth, &(*beta * att), wl, media, counts)
            }
        }
    }

    /// A child whose throughput is below the cutoff at every wavelength is not cast.
    #[inline]
    fn worth_tracing(&self, beta: &SampledSpectrum) -> bool {
        let m = beta.max();
        m > 0.0 && m >= self.cutoff
    }

    #[allow(clippy::too_many_arguments)]
    fn shade(
        &self,
        ray: &Ray,
        hit: &SurfaceHit,
        depth: u32,
        beta: &SampledSpectrum,
        wl: &Wavelengths,
        media: Media,
        counts: &mut RayCounts,
    ) -> SampledSpectrum {
        let m = &self.scene.materials[hit.material as usize];
        let mt = &self.materials[hit.material as usize];
        // Orient the normals toward the incoming ray. A two-sided surface is seen from
        // outside from either side.
        let front = ray.d.dot(hit.ng) < 0.0;
        let entering = front || m.two_sided;
        let (ng, ns) = if front { (hit.ng, hit.ns) } else { (-hit.ng, -hit.ns) };
        let at = Local { hit, d: ray.d, ng, ns };

        // The media on the two sides of a transmissive surface. A surface of a medium
        // nested inside one of higher priority is not there optically: the ray goes on.
        let interface = if mt.transmission.is_zero() {
            None
        } else {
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
                counts.refraction += 1;
                let origin = spawn_origin(hit.p, hit.p_error, ng, ray.d);
                return self.trace(&Ray::new(origin, ray.d), depth, beta, wl, child, counts);
            }
            // η = η_i / η_t per wavelength (air, n = 1, where there is no medium).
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
            Some(Interface {
                eta,
                dispersive,
                media: child,
            })
        };

        // Emitted light, I_E
        let mut l = if mt.emission.is_zero() {
            SampledSpectrum::ZERO
        } else {
            mt.emission.get(wl)
        };

        // Ambient light, Σ_L K_A I_L^A (the lights' ambient spectra, summed at load)
        if !mt.ambient.is_zero() {
            l += mt.ambient.get(wl);
        }

        // Direct light from each source
        for (light, intensity) in self.scene.lights.iter().zip(&self.lights) {
            if let Some(inc) = light.incident(hit.p) {
                l += self.direct(&at, m, mt, intensity, &inc, beta, wl, counts);
            }
        }
        if depth >= self.max_depth {
            return l;
        }

        // Weights of the reflected and refracted rays
        let (k_r, k_t) = self.weights(&at, interface.as_ref(), mt, wl);

        // Reflected ray, K_S I_R
        let may_reflect = entering || self.mode == ShadingMode::Physical;
        if may_reflect && !k_r.is_zero() {
            let beta_r = *beta * k_r;
            if self.worth_tracing(&beta_r) {
                let mut dir = reflect(ray.d, ns);
                if dir.dot(ng) <= 0.0 {
                    // A shading normal can send the mirror ray under the surface.
                    dir = reflect(ray.d, ng);
                }
                counts.reflection += 1;
                let child = Ray::new(spawn_origin(hit.p, hit.p_error, ng, dir), dir);
                l += k_r * self.trace(&child, depth + 1, &beta_r, wl, media, counts);
            }
        }

        // Refracted ray(s), K_T I_T
        if let Some(interface) = interface.as_ref().filter(|_| !k_t.is_zero()) {
            l += self.refracted(&at, interface, &k_t, depth, beta, wl, counts);
        }
        l
    }

    /// `(K_D <N,L> + K_S <V,R>^n) I_L S_L` for one light (classic), or its
    /// energy-conserving form `(K_D/π + K_S (n+2)/2π <V,R>^n) <N,L> I_L S_L` (physical).
    #[allow(clippy::too_many_arguments)]
    fn direct(
        &self,
        at: &Local,
        m: &Material,
        mt: &MaterialTables,
        intensity: &Tabulated,
        inc: &Incident,
        beta: &SampledSpectrum,
        wl: &Wavelengths,
        counts: &mut RayCounts,
    ) -> SampledSpectrum {
        let cos = at.ns.dot(inc.wi);
        // No shadow ray when the surface faces away from the light.
        if cos <= 0.0 || at.ng.dot(inc.wi) <= 0.0 || inc.scale <= 0.0 {
            return SampledSpectrum::ZERO;
        }
        let has_d = !m.diffuse.is_zero();
        let has_s = !m.specular.is_zero();
        if !has_d && !has_s {
            return SampledSpectrum::ZERO;
        }
        // Phong: R is the light direction mirrored about N, V points to the viewer.
        let phong = if has_s {
            (-at.d).dot(reflect(-inc.wi, at.ns)).max(0.0).powf(m.exponent)
        } else {
            0.0
        };
        let (kd, ks) = match self.mode {
            ShadingMode::Classic => (cos, phong),
            ShadingMode::Physical => (cos / PI, (m.exponent + 2.0) / (2.0 * PI) * phong * cos),
        };
        let mut f = SampledSpectrum::ZERO;
        if has_d {
            f += mt.diffuse.get(wl) * kd;
        }
        if has_s && ks > 0.0 {
            f += mt.specular.get(wl) * ks;
        }
        if f.is_zero() {
            return SampledSpectrum::ZERO;
        }
        let s_l = self.shadow(at, inc, beta, wl, counts);
        if s_l.is_zero() {
            return SampledSpectrum::ZERO;
        }
        f * intensity.get(wl) * s_l * inc.scale
    }

    /// S_L: the product of K_T over every surface between the point and the light,
    /// times the Beer–Lambert transmittance of each absorbing medium along the way.
    fn shadow(
        &self,
        at: &Local,
        inc: &Incident,
        beta: &SampledSpectrum,
        wl: &Wavelengths,
        counts: &mut RayCounts,
    ) -> SampledSpectrum {
        counts.shadow += 1;
        let origin = spawn_origin(at.hit.p, at.hit.p_error, at.ng, inc.wi);
        let tmax = if inc.distance.is_finite() {
            inc.distance * (1.0 - SHADOW_EPSILON)
        } else {
            f32::INFINITY
        };
        let mut s = SampledSpectrum::splat(1.0);
        let (materials, tables) = (&self.scene.materials, &self.materials);
        // Crossings of absorbing materials, to measure the path inside each.
        let mut absorbing: Vec<(u32, Cross)> = Vec::new();
        let reached = self
            .scene
            .accel
            .shadow(&Ray::new(origin, inc.wi), tmax, counts, |mat, c| {
                let m = &materials[mat as usize];
                if m.is_opaque() {
                    return crate::accel::Crossing::Stop;
                }
                let t = &tables[mat as usize];
                s *= t.transmission.get(wl);
                if !t.absorption.is_zero() {
                    absorbing.push((mat, c));
                }
                if (*beta * s).max() < self.cutoff {
                    crate::accel::Crossing::Stop
                } else {
                    crate::accel::Crossing::Continue
                }
            });
        if !reached {
            return SampledSpectrum::ZERO;
        }
        if !absorbing.is_empty() {
            absorbing.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.t.total_cmp(&b.1.t)));
            for group in absorbing.chunk_by(|a, b| a.0 == b.0) {
                let length = inside_length(group.iter().map(|(_, c)| *c), tmax);
                s *= (tables[group[0].0 as usize].absorption.get(wl) * -length).exp();
            }
        }
        s
    }

    /// The weights of the reflected and refracted rays: K_S and K_T (classic), or for a
    /// transmissive material in physical mode Fresnel's F and (1 − F)·K_T per wavelength.
    fn weights(
        &self,
        at: &Local,
        interface: Option<&Interface>,
        mt: &MaterialTables,
        wl: &Wavelengths,
    ) -> (SampledSpectrum, SampledSpectrum) {
        let k_t = match interface {
            None => SampledSpectrum::ZERO,
            Some(_) => mt.transmission.get(wl),
        };
        match (self.mode, interface) {
            (ShadingMode::Classic, _) => {
                let k_s = if mt.specular.is_zero() {
                    SampledSpectrum::ZERO
                } else {
                    mt.specular.get(wl)
                };
                (k_s, k_t)
            }
            (ShadingMode::Physical, None) => (mt.specular.get(wl), k_t),
            (ShadingMode::Physical, Some(i)) => {
                let cos_i = -at.d.dot(at.ns);
                let f = if DISPERSION && i.dispersive {
                    SampledSpectrum::from_fn(|k| fresnel_dielectric(cos_i, i.eta.0[k]))
                } else {
                    SampledSpectrum::splat(fresnel_dielectric(cos_i, i.eta.0[0]))
                };
                (f, (SampledSpectrum::splat(1.0) - f) * k_t)
            }
        }
    }

    /// K_T I_T: one refracted ray for a constant index or a single wavelength; at a
    /// dispersive interface, as the dispersion strategy says (docs/dispersion.md).
    #[allow(clippy::too_many_arguments)]
    fn refracted(
        &self,
        at: &Local,
        interface: &Interface,
        k_t: &SampledSpectrum,
        depth: u32,
        beta: &SampledSpectrum,
        wl: &Wavelengths,
        counts: &mut RayCounts,
    ) -> SampledSpectrum {
        let beta_t = *beta * *k_t;
        if !self.worth_tracing(&beta_t) {
            return SampledSpectrum::ZERO;
        }
        let lanes = beta_t.nonzero_lanes();
        if !DISPERSION || !interface.dispersive || lanes == 1 {
            // The packet stays whole: one direction serves every wavelength.
            let lane = beta_t.0.iter().position(|v| *v != 0.0).unwrap_or(0);
            return match refract(at.d, at.ns, interface.eta.0[lane]) {
                Some(dir) => *k_t * self.refracted_ray(at, interface, dir, depth, &beta_t, wl, counts),
                None => SampledSpectrum::ZERO, // total internal reflection
            };
        }
        // Each wavelength's direction; None under total internal reflection.
        let mut dirs = [None; MAX_WAVELENGTHS];
        for (i, d) in dirs.iter_mut().enumerate().take(wl.n) {
            if beta_t.0[i] != 0.0 {
                *d = refract(at.d, at.ns, interface.eta.0[i]);
            }
        }
        let mut out = SampledSpectrum::ZERO;
        match self.dispersion {
            Dispersion::Split => {
                counts.splits += 1;
                for (i, dir) in dirs.iter().enumerate().take(wl.n) {
                    let beta_i = beta_t.only_lane(i);
                    if let (Some(dir), true) = (*dir, self.worth_tracing(&beta_i)) {
                        let l = self.refracted_ray(at, interface, dir, depth, &beta_i, wl, counts);
                        out.0[i] = k_t.0[i] * l.0[i];
                    }
                }
            }
            Dispersion::Hero => {
                // One lane, chosen by a hash of where the packet is, carries the
                // packet: its weight times the number of lanes keeps the estimate
                // unbiased over the choice.
                counts.splits += 1;
                let active: Vec<usize> = (0..wl.n).filter(|&i| beta_t.0[i] != 0.0).collect();
                let h = active[hash_point(at.hit.p) as usize % active.len()];
                let scale = active.len() as f32;
                let mut beta_h = beta_t.only_lane(h);
                beta_h.0[h] *= scale;
                if let Some(dir) = dirs[h] {
                    let l = self.refracted_ray(at, interface, dir, depth, &beta_h, wl, counts);
                    out.0[h] = k_t.0[h] * l.0[h] * scale;
                }
            }
            Dispersion::Adaptive => {
                // The wavelengths still carrying light: not zero, not totally reflected.
                let mut live = [0usize; MAX_WAVELENGTHS];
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
                let (mut start, mut groups) = (0, 0);
                while start < m {
                    let mut end = start + 1;
                    while end < m && (dir(end) - dir(start)).length() <= self.tolerance {
                        end += 1;
                    }
                    let group = &live[start..end];
                    let mut beta = SampledSpectrum::ZERO;
                    for &i in group {
                        beta.0[i] = beta_t.0[i];
                    }
                    if self.worth_tracing(&beta) {
                        // The middle wavelength's direction carries the group.
                        let centre = dir((start + end - 1) / 2);
                        let l = self.refracted_ray(at, interface, centre, depth, &beta, wl, counts);
                        for &i in group {
                            out.0[i] = k_t.0[i] * l.0[i];
                        }
                    }
                    groups += 1;
                    start = end;
                }
                counts.splits += (groups > 1) as u64;
            }
        }
        out
    }

    /// One refracted ray into the medium on the far side of `interface`.
    #[allow(clippy::too_many_arguments)]
    fn refracted_ray(
        &self,
        at: &Local,
        interface: &Interface,
        dir: Vec3A,
        depth: u32,
        beta: &SampledSpectrum,
        wl: &Wavelengths,
        counts: &mut RayCounts,
    ) -> SampledSpectrum {
        let origin = spawn_origin(at.hit.p, at.hit.p_error, at.ng, dir);
        counts.refraction += 1;
        self.trace(&Ray::new(origin, dir), depth + 1, beta, wl, interface.media, counts)
    }
}

/// The two sides of a transmissive surface: η = η_i / η_t per wavelength, whether
/// it varies with wavelength, and the media on the far side.
struct Interface {
    eta: SampledSpectrum,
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

/// The length of a ray inside one closed medium, from its crossings sorted by
/// distance: inside from the start if the first crossing leaves, to `tmax` if the
/// last one enters.
fn inside_length(crossings: impl Iterator<Item = Cross>, tmax: f32) -> f32 {
    let mut crossings = crossings.peekable();
    let mut inside = crossings.peek().is_some_and(|c| !c.entering);
    let (mut prev, mut length) = (0.0f32, 0.0f32);
    for c in crossings {
        if inside {
            length += c.t - prev;
        }
        inside = c.entering;
        prev = c.t;
    }
    if inside {
        length += tmax - prev;
    }
    length
}

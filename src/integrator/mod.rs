//! The Whitted recursion, per wavelength (docs/shading.md):
//!
//! `I = I_E + Σ_L [K_A I_L^A + (K_D <N,L> + K_S <V,R>^n) I_L S_L] + K_S I_R + K_T I_T`
//!
//! - Reflected rays leave only from outside a shape (`d·n < 0`); in physical mode also
//!   from inside, so that a dielectric conserves energy.
//! - Refracted rays follow Snell's law per wavelength ([`dielectric`]). A packet that
//!   meets a dispersive interface is grouped or split by the dispersion strategy;
//!   with a constant index it stays whole. Rays carry the stack of media they are
//!   in (src/media.rs), which absorb by Beer–Lambert.
//! - A child is cast only while some wavelength's path throughput β (the product of
//!   the K_S and K_T on the way) is at least the cutoff: the classic "divide the
//!   cutoff by K_S (or K_T)" rule, written as a product.
//! - S_L multiplies the K_T of every surface a shadow ray crosses; an opaque one ends it.

use crate::geometry::{Cross, NO_PRIM, Ray, SurfaceHit, spawn_origin};
use crate::media::Media;
use crate::optics::reflect;
use crate::options::Dispersion;
use crate::options::ShadingMode;
use crate::sampler::SampleRng;
use crate::scene::{Incident, Material, Scene};
use crate::settings::RenderSettings;
use crate::spectrum::{
    Emitters, MAX_WAVELENGTHS, SampledSpectrum, Tables, Tabulated, TabulatedIor, WavelengthSampler, WavelengthSampling,
    Wavelengths,
};
pub use crate::stats::RayCounts;
use dielectric::Side;
use glam::Vec3A;
use std::f32::consts::PI;

mod dielectric;
mod occluders;

pub use occluders::Occluders;

/// Shadow rays stop this fraction short of a point light, so the light's own
/// position is never counted as a blocker.
const SHADOW_EPSILON: f32 = 1e-4;

/// A ray that crosses this many surfaces of nested media without reaching a real one
/// is taken as lost (it carries no light).
const MAX_CROSSINGS: u32 = 1 << 20;

/// False only in the benchmark build that measures what dispersion support costs.
const DISPERSION: bool = !cfg!(feature = "bench-no-dispersion");

/// One camera sample's context through the recursion: its wavelengths, its ray
/// counts and its random stream (DESIGN.md §3).
pub struct Cx<'c> {
    pub wl: &'c Wavelengths,
    pub counts: &'c mut RayCounts,
    pub rng: &'c mut SampleRng,
    /// The shadow cache of the row being traced.
    pub occluders: &'c mut Occluders,
    /// Where this sample sits among its pixel's, for light samples stratified over
    /// the whole pixel.
    pub pixel: Option<PixelSample>,
}

/// Sample `index` of a pixel's `count`, and the pixel's key. At the camera ray's hit
/// an area light's samples are stratified jointly over all the pixel's samples (an
/// `n × count` grid, its cells shared out among the samples by a permutation keyed
/// by the pixel): the pixel's estimate then has the variance of one stratified
/// estimate of `n × count` points, not `count` independent ones of `n`.
#[derive(Clone, Copy, Debug)]
pub struct PixelSample {
    pub key: u64,
    pub index: u32,
    pub count: u32,
}

/// Evaluates the recursion for one scene and one set of settings.
pub struct Integrator<'a> {
    scene: &'a Scene,
    max_depth: u32,
    cutoff: f32,
    mode: ShadingMode,
    /// Whether a hit from inside spawns a reflection ray.
    reflect_inside: bool,
    dispersion: Dispersion,
    /// Adaptive splitting: the largest chord between two unit directions kept together.
    tolerance: f32,
    /// The packets this render draws, and every scene spectrum tabulated over them.
    sampler: WavelengthSampler,
    materials: Vec<MaterialTables>,
    lights: Vec<LightTables>,
    /// The first light of each light group ([`LightTables::group`]).
    light_groups: Vec<usize>,
    background: Tabulated,
    /// The background's XYZ for each of the sampler's packets.
    background_xyz: Vec<[f64; 3]>,
    /// Read before every ray: true stops the render (Ctrl-C), so that one pixel whose
    /// ray tree is exponential does not hold the render up.
    stop: &'a (dyn Fn() -> bool + Sync),
    /// Whether camera samples carry the reflected and refracted terms' XYZ.
    keep_terms: bool,
    /// The RGB upsampling's three basis spectra, for texels.
    basis: [Tabulated; 3],
    /// Points per area light per shading point, and their strata.
    light_samples: u32,
    light_strata: (u32, u32),
    /// No material transmits: every surface blocks a shadow ray.
    opaque: bool,
}

/// The largest f32 below 1.
const ONE_BELOW: f32 = 1.0 - f32::EPSILON / 2.0;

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
    /// Textures multiplying K_A, K_D, K_S, K_T, and whether there is any.
    textures: [Option<std::sync::Arc<crate::texture::Texture>>; 4],
    textured: bool,
}

/// A light's spectra, tabulated: I_L, and the specular colour when it has its own.
struct LightTables {
    intensity: Tabulated,
    specular: Option<Tabulated>,
    /// The light's group: the lights with the same I_L and no specular colour of
    /// their own, up to [`LIGHT_GROUPS`] of them. A shading point sums the scalar
    /// weights of a group's unshadowed lights and multiplies the spectra once.
    group: Option<u8>,
}

/// How many groups of lights of one spectrum a shading point keeps apart; the
/// lights of any further spectra are summed one by one.
const LIGHT_GROUPS: usize = 8;

/// A shading point's reflectances, K_D and K_S times their texels, once for all its
/// lights; None where the material has none (or its texel is black).
struct Reflectances<const N: usize> {
    diffuse: Option<SampledSpectrum<N>>,
    specular: Option<SampledSpectrum<N>>,
}

/// What a shadow ray found between a point and a light.
enum Transmittance<const N: usize> {
    /// An opaque surface, or a product of K_T below the cutoff.
    Blocked,
    /// Nothing at all: S_L = 1 at every wavelength.
    Clear,
    /// Transparent surfaces or absorbing media: S_L per wavelength.
    Partial(SampledSpectrum<N>),
}

/// One light's direct term at a shading point.
enum Direct<const N: usize> {
    Dark,
    /// Unshadowed, from a light of group `group`: the term is
    /// `I_L (K_D diffuse + K_S specular)`, summed over the group before the spectra
    /// are multiplied.
    Weights {
        group: usize,
        diffuse: f32,
        specular: f32,
    },
    Light(SampledSpectrum<N>),
}

impl<const N: usize> Direct<N> {
    /// Add this light's term, times `scale`, to the group weights or to `l`.
    #[inline(always)]
    fn add_to(self, weights: &mut [(f32, f32); LIGHT_GROUPS], l: &mut SampledSpectrum<N>, scale: f32) {
        match self {
            Direct::Dark => {}
            Direct::Weights {
                group,
                diffuse,
                specular,
            } => {
                weights[group].0 += diffuse * scale;
                weights[group].1 += specular * scale;
            }
            Direct::Light(c) => *l += c * scale,
        }
    }
}

/// What the light from one source at a shading point depends on besides the light
/// itself: the point, its material and its tables, the reflectances (looked up by
/// the first light that reaches the point), the light's tables and index, and the
/// depth. (One argument of [`Integrator::area_light`]: as separate arguments, with
/// the tables looked up there, point-lit scenes ran 0.4–0.7% more instructions.)
type Lit<'a, const N: usize> = (
    &'a Local<'a, N>,
    &'a Material,
    &'a MaterialTables,
    &'a mut Option<Reflectances<N>>,
    &'a LightTables,
    usize,
    u32,
);

/// A textured surface's texel spectra at one hit, for K_A, K_D, K_S and K_T.
type Tints<const N: usize> = [Option<SampledSpectrum<N>>; 4];

/// Which reflectance a texture multiplies.
#[derive(Clone, Copy)]
enum Slot {
    Ambient = 0,
    Diffuse = 1,
    Specular = 2,
    Transmission = 3,
}

/// The geometry of one shading point, normals turned toward the incoming ray.
struct Local<'h, const N: usize> {
    hit: &'h SurfaceHit,
    /// Incoming direction.
    d: Vec3A,
    ng: Vec3A,
    ns: Vec3A,
    /// The texel spectra here, when the material is textured.
    tints: Option<&'h Tints<N>>,
}

impl<const N: usize> Local<'_, N> {
    /// A reflectance times its texture's texel here, if it has one.
    #[inline(always)]
    fn tinted(&self, slot: Slot, s: SampledSpectrum<N>) -> SampledSpectrum<N> {
        match self.tints.and_then(|t| t[slot as usize].as_ref()) {
            None => s,
            Some(t) => s * *t,
        }
    }
}

/// One shading point's radiance in the parts the film can keep apart.
#[derive(Clone, Copy, Debug)]
struct Terms<const N: usize> {
    /// Emission, ambient and direct light.
    local: SampledSpectrum<N>,
    /// K_S I_R.
    reflect: SampledSpectrum<N>,
    /// K_T I_T.
    refract: SampledSpectrum<N>,
    /// Whether each child was cast (the sum adds exactly the terms the recursion adds).
    has_reflect: bool,
    has_refract: bool,
}

impl<const N: usize> Terms<N> {
    /// The radiance: local + K_S I_R + K_T I_T, added in the order the recursion
    /// adds them ([`Radiance`] for a spectrum), so the beauty keeps its bits.
    #[inline]
    fn total(&self) -> SampledSpectrum<N> {
        let mut l = self.local;
        if self.has_reflect {
            l += self.reflect;
        }
        if self.has_refract {
            l += self.refract;
        }
        l
    }
}

/// What `shade` builds: a plain sum inside the recursion, or the terms kept
/// apart at the camera's first hit. One shading function serves both, compiled once
/// for each, so the recursion pays nothing for the passes.
trait Radiance<const N: usize> {
    fn local(l: SampledSpectrum<N>) -> Self;
    fn reflect(&mut self, v: SampledSpectrum<N>);
    fn refract(&mut self, v: SampledSpectrum<N>);
}

impl<const N: usize> Radiance<N> for SampledSpectrum<N> {
    #[inline(always)]
    fn local(l: SampledSpectrum<N>) -> Self {
        l
    }
    #[inline(always)]
    fn reflect(&mut self, v: SampledSpectrum<N>) {
        *self += v;
    }
    #[inline(always)]
    fn refract(&mut self, v: SampledSpectrum<N>) {
        *self += v;
    }
}

impl<const N: usize> Radiance<N> for Terms<N> {
    #[inline(always)]
    fn local(l: SampledSpectrum<N>) -> Self {
        Terms {
            local: l,
            reflect: SampledSpectrum::ZERO,
            refract: SampledSpectrum::ZERO,
            has_reflect: false,
            has_refract: false,
        }
    }
    #[inline(always)]
    fn reflect(&mut self, v: SampledSpectrum<N>) {
        self.reflect = v;
        self.has_reflect = true;
    }
    #[inline(always)]
    fn refract(&mut self, v: SampledSpectrum<N>) {
        self.refract = v;
        self.has_refract = true;
    }
}

/// What one camera ray brings the film (pbrt-v4's `AddSample` inputs).
#[derive(Clone, Copy, Debug)]
pub struct CameraSample<const N: usize = MAX_WAVELENGTHS> {
    /// Spectral radiance over the packet's lanes.
    pub l: SampledSpectrum<N>,
    /// The first surface hit; None when the ray saw the background.
    pub first: Option<VisibleSurface>,
}

/// The first surface a camera ray hit, for the data passes.
#[derive(Clone, Copy, Debug)]
pub struct VisibleSurface {
    /// Distance from the camera along the (unit) ray.
    pub t: f32,
    pub p: Vec3A,
    /// Outward geometric and shading normals, as the shape defines them.
    pub ng: Vec3A,
    pub ns: Vec3A,
    /// 1 when the ray met the outside of the surface, −1 the inside.
    pub facing: f32,
    pub object: u32,
    pub material: u32,
    /// Texture coordinates (for a textured albedo).
    pub uv: glam::Vec2,
    /// XYZ of K_S I_R and K_T I_T at this hit, when the integrator keeps them
    /// ([`Integrator::with_terms`]); zero otherwise.
    pub reflect: [f64; 3],
    pub refract: [f64; 3],
}

impl<'a> Integrator<'a> {
    pub fn new(scene: &'a Scene, settings: &RenderSettings) -> Integrator<'a> {
        let emitters = match settings.sampling {
            WavelengthSampling::Scene => Emitters::of(scene.emitters()),
            _ => None,
        };
        let sampler = WavelengthSampler::new(settings.sampling, settings.wavelengths, emitters.as_ref());
        let mut tables = Tables::new(&sampler);
        let materials = scene
            .materials
            .iter()
            .map(|m| MaterialTables {
                emission: tables.of(&m.emission),
                ambient: tables.product(&m.ambient, &scene.ambient),
                diffuse: tables.of(&m.diffuse),
                specular: tables.of(&m.specular),
                transmission: tables.of(&m.transmission),
                absorption: tables.of(&m.absorption),
                ior: TabulatedIor::new(&m.ior, &sampler),
                textures: m.textures.clone(),
                textured: m.textures.iter().any(Option::is_some),
            })
            .collect();
        let basis = crate::spectrum::rgb_basis().clone().map(|b| tables.of(&b));
        // Each group's first light, in the order of the scene's lights.
        let mut light_groups: Vec<usize> = Vec::new();
        let lights = scene
            .lights
            .iter()
            .enumerate()
            .map(|(i, l)| {
                let same = |g: &usize| scene.lights[*g].intensity == l.intensity;
                let group = match light_groups.iter().position(same) {
                    _ if l.specular.is_some() => None,
                    Some(g) => Some(g as u8),
                    None if light_groups.len() < LIGHT_GROUPS => {
                        light_groups.push(i);
                        Some((light_groups.len() - 1) as u8)
                    }
                    None => None,
                };
                LightTables {
                    intensity: tables.of(&l.intensity),
                    specular: l.specular.as_ref().map(|s| tables.of(s)),
                    group,
                }
            })
            .collect();
        let background = tables.of(&scene.background);
        // What a camera ray that misses adds, per packet: the same sum `to_xyz`
        // makes of the same spectrum (every lane width gives the same bits), once.
        let background_xyz = sampler.tabulate(|wl| wl.to_xyz(&background.get::<MAX_WAVELENGTHS>(wl)));
        Integrator {
            scene,
            max_depth: settings.max_depth,
            cutoff: settings.cutoff,
            mode: settings.mode,
            reflect_inside: settings.mode == ShadingMode::Physical
                || settings.spawning == crate::settings::Spawning::Spd,
            dispersion: settings.dispersion,
            tolerance: settings.dispersion_tolerance,
            sampler,
            materials,
            lights,
            light_groups,
            background,
            background_xyz,
            stop: &|| false,
            keep_terms: false,
            basis,
            light_samples: settings.light_samples.max(1),
            light_strata: crate::sampler::strata(settings.light_samples.max(1)),
            opaque: scene.materials.iter().all(Material::is_opaque),
        }
    }

    /// The same integrator, its camera samples carrying the XYZ of K_S I_R and
    /// K_T I_T at the first hit (for the reflect and refract passes).
    pub fn with_terms(self, keep: bool) -> Integrator<'a> {
        Integrator {
            keep_terms: keep,
            ..self
        }
    }

    /// The same integrator, abandoning every ray once `stop` turns true (the render
    /// is then thrown away).
    pub fn with_stop(self, stop: &'a (dyn Fn() -> bool + Sync)) -> Integrator<'a> {
        Integrator { stop, ..self }
    }

    /// The XYZ of the background seen in the packet `wl`, [`Wavelengths::to_xyz`]
    /// of its radiance, looked up rather than summed; None for a packet the render's
    /// sampler did not build.
    #[inline]
    pub fn background_xyz(&self, wl: &Wavelengths) -> Option<[f64; 3]> {
        self.sampler
            .index_of(wl)
            .and_then(|i| self.background_xyz.get(i).copied())
    }

    /// The XYZ that the camera ray `ray` sees in the packet `wl` when it surely
    /// meets no surface ([`crate::accel::Accel::surely_misses`]), counted as
    /// [`Integrator::pixel_sample_in`] counts a miss and the same to the bit as the
    /// XYZ of its radiance there; None when the ray may hit something, which
    /// nothing is counted for. The root's node test and a table lookup: the SPD's
    /// corner rays try it after a corner that saw the background.
    #[inline]
    pub fn background_seen<const N: usize>(
        &self,
        ray: &Ray,
        wl: &Wavelengths,
        counts: &mut RayCounts,
    ) -> Option<[f64; 3]> {
        self.surely_background(ray, counts).then(|| {
            self.background_xyz(wl)
                .unwrap_or_else(|| wl.to_xyz(&self.background.get::<N>(wl)))
        })
    }

    /// [`Integrator::background_seen`] for the film's samples, which may keep the
    /// radiance (spectral layers): the camera sample of `ray` when it surely meets
    /// no surface, as [`Integrator::pixel_sample_in`] gives it and counts it (the
    /// background's radiance, no surface); None, with nothing counted, when the ray
    /// may hit something.
    #[inline]
    pub fn background_sample<const N: usize>(
        &self,
        ray: &Ray,
        wl: &Wavelengths,
        counts: &mut RayCounts,
    ) -> Option<CameraSample<N>> {
        self.surely_background(ray, counts).then(|| CameraSample {
            l: self.background.get(wl),
            first: None,
        })
    }

    /// Whether the camera ray `ray` surely sees the background, counted then as
    /// [`Integrator::pixel_sample_in`] counts a miss (one camera ray, the root's
    /// visit), and not at all otherwise.
    #[inline(always)]
    fn surely_background(&self, ray: &Ray, counts: &mut RayCounts) -> bool {
        let missed = self.scene.accel.surely_misses(ray, f32::INFINITY, counts);
        counts.camera += u64::from(missed);
        missed
    }

    /// The wavelength packets of this render; camera rays must draw from these for
    /// the tabulated spectra to be used.
    pub fn wavelengths(&self) -> &WavelengthSampler {
        &self.sampler
    }

    /// The lane width this render's spectra are carried in: the narrowest that holds
    /// its packets, so that 8 wavelengths cost a quarter of 32 in the shading.
    pub fn lanes(&self) -> usize {
        self.sampler.lanes()
    }

    /// Radiance along a camera ray, and whether it hit a surface (area lights drawn
    /// from a fixed stream: for tests and tools that trace single rays).
    pub fn camera_ray(&self, ray: &Ray, wl: &Wavelengths, counts: &mut RayCounts) -> (SampledSpectrum, bool) {
        let mut rng = SampleRng::new(0, 0, 0);
        let s = self.camera_sample(ray, wl, &mut rng, counts);
        (s.l, s.first.is_some())
    }

    /// Everything the film may keep of one camera ray: its radiance, and the first
    /// surface it hit with the reflected and refracted terms there (DESIGN.md §1).
    /// `rng` is the sample's own stream (keyed by seed, pixel and sample), which the
    /// area lights draw from.
    pub fn camera_sample(
        &self,
        ray: &Ray,
        wl: &Wavelengths,
        rng: &mut SampleRng,
        counts: &mut RayCounts,
    ) -> CameraSample {
        self.pixel_sample(ray, wl, rng, None, counts)
    }

    /// [`Integrator::camera_sample`] for sample `pixel` of a pixel.
    pub fn pixel_sample(
        &self,
        ray: &Ray,
        wl: &Wavelengths,
        rng: &mut SampleRng,
        pixel: Option<PixelSample>,
        counts: &mut RayCounts,
    ) -> CameraSample {
        self.pixel_sample_in::<MAX_WAVELENGTHS>(ray, wl, rng, pixel, counts, &mut Occluders::default())
    }

    /// [`Integrator::pixel_sample`] with spectra `N` lanes wide, and the shadow cache
    /// of the samples traced before it in its row. Any width that holds the packet
    /// gives the same radiance on its lanes, to the bit; renders use
    /// [`Integrator::lanes`], the narrowest. The cache changes only the work done,
    /// never the radiance.
    pub fn pixel_sample_in<const N: usize>(
        &self,
        ray: &Ray,
        wl: &Wavelengths,
        rng: &mut SampleRng,
        pixel: Option<PixelSample>,
        counts: &mut RayCounts,
        occluders: &mut Occluders,
    ) -> CameraSample<N> {
        let cx = &mut Cx {
            wl,
            counts,
            rng,
            occluders,
            pixel,
        };
        cx.counts.camera += 1;
        let beta = wl.ones::<N>();
        match self.scene.accel.closest_hit_counted(ray, f32::INFINITY, cx.counts) {
            None => CameraSample {
                l: self.background.get(wl),
                first: None,
            },
            Some(hit) => {
                cx.counts.camera_hits += 1;
                // In air every surface is a real interface (never a nested one).
                let side = self.interface(&hit, ray.d.dot(hit.ng) < 0.0, Media::AIR, wl);
                // The terms are kept apart only when a pass needs them.
                let (l, reflect, refract) = if self.keep_terms {
                    let terms: Terms<N> = self.shade(ray, &hit, side, 1, &beta, Media::AIR, cx);
                    (terms.total(), wl.to_xyz(&terms.reflect), wl.to_xyz(&terms.refract))
                } else {
                    (
                        self.shade::<N, SampledSpectrum<N>>(ray, &hit, side, 1, &beta, Media::AIR, cx),
                        [0.0; 3],
                        [0.0; 3],
                    )
                };
                let facing = if ray.d.dot(hit.ng) < 0.0 { 1.0 } else { -1.0 };
                CameraSample {
                    l,
                    first: Some(VisibleSurface {
                        t: hit.t,
                        p: hit.p,
                        ng: hit.ng,
                        ns: hit.ns,
                        facing,
                        object: hit.object,
                        material: hit.material,
                        uv: hit.uv,
                        reflect,
                        refract,
                    }),
                }
            }
        }
    }

    /// Radiance arriving along `ray`, which travels through `media`: Beer–Lambert
    /// absorption of the innermost medium over the distance to the hit. Surfaces of a
    /// nested medium are no optical interface: the ray goes straight on through them,
    /// in a loop (not a recursion, so a thousand nested shells take no stack), and
    /// they do not count against the depth. `from` is the primitive the ray leaves
    /// and cannot meet again ([`crate::geometry::SurfaceHit::leaving`]), which its
    /// walk skips.
    #[allow(clippy::too_many_arguments)]
    fn trace<const N: usize>(
        &self,
        ray: &Ray,
        from: u32,
        depth: u32,
        beta: &SampledSpectrum<N>,
        media: Media,
        cx: &mut Cx,
    ) -> SampledSpectrum<N> {
        let wl = cx.wl;
        if (self.stop)() {
            return SampledSpectrum::ZERO;
        }
        let (mut ray, mut media, mut from) = (*ray, media, from);
        let mut att: Option<SampledSpectrum<N>> = None;
        for _ in 0..MAX_CROSSINGS {
            let hit = self.scene.accel.closest_hit_from(&ray, f32::INFINITY, from, cx.counts);
            let absorbing = media
                .top(&self.scene.materials)
                .map(|m| &self.materials[m as usize].absorption)
                .filter(|a| !a.is_zero());
            let Some(hit) = hit else {
                return match (absorbing, att) {
                    (Some(_), _) => SampledSpectrum::ZERO, // an endless absorbing path
                    (None, None) => self.background.get(wl),
                    (None, Some(a)) => a * self.background.get(wl),
                };
            };
            if let Some(sigma) = absorbing {
                let a = (sigma.get(wl) * -hit.t).exp();
                att = Some(att.map_or(a, |t| t * a));
            }
            let front = ray.d.dot(hit.ng) < 0.0;
            match self.interface(&hit, front, media, wl) {
                Side::Nested(inner) => {
                    cx.counts.refraction += 1;
                    let ng = if front { hit.ng } else { -hit.ng };
                    ray = Ray::new(spawn_origin(hit.p, hit.p_error, ng, ray.d), ray.d);
                    media = inner;
                    from = hit.leaving(ray.d);
                }
                side => {
                    return match att {
                        None => self.shade::<N, SampledSpectrum<N>>(&ray, &hit, side, depth, beta, media, cx),
                        Some(a) => {
                            a * self.shade::<N, SampledSpectrum<N>>(&ray, &hit, side, depth, &(*beta * a), media, cx)
                        }
                    };
                }
            }
        }
        SampledSpectrum::ZERO
    }

    /// The texel spectra of a textured material at `uv`: each texel's RGB upsampled as
    /// an RGB reflectance is, from the basis spectra tabulated for this packet.
    #[inline(never)]
    fn tints<const N: usize>(&self, mt: &MaterialTables, uv: glam::Vec2, wl: &Wavelengths) -> Tints<N> {
        mt.textures.each_ref().map(|t| {
            let rgb = t.as_ref()?.rgb(uv);
            if rgb[0] == rgb[1] && rgb[1] == rgb[2] {
                // The basis sums to one: greys are constant.
                return Some(SampledSpectrum::splat(rgb[0].clamp(0.0, 1.0)));
            }
            let [w0, w1, w2] = crate::spectrum::rgb_basis_weights(rgb);
            let (b0, b1, b2) = (
                self.basis[0].get::<N>(wl),
                self.basis[1].get::<N>(wl),
                self.basis[2].get::<N>(wl),
            );
            Some(SampledSpectrum::from_fn(|i| {
                (w0 * b0.0[i] + w1 * b1.0[i] + w2 * b2.0[i]).clamp(0.0, 1.0)
            }))
        })
    }

    /// A child whose throughput is below the cutoff at every wavelength is not cast.
    #[inline]
    fn worth_tracing<const N: usize>(&self, beta: &SampledSpectrum<N>) -> bool {
        let m = beta.max();
        m > 0.0 && m >= self.cutoff
    }

    /// The shading equation at one hit: its sum (`R` = a spectrum) inside the
    /// recursion, or its three parts (`R` = [`Terms`]: the local terms, emission,
    /// ambient and direct light, then K_S I_R and K_T I_T) at the camera's first hit.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn shade<const N: usize, R: Radiance<N>>(
        &self,
        ray: &Ray,
        hit: &SurfaceHit,
        side: Side<N>,
        depth: u32,
        beta: &SampledSpectrum<N>,
        media: Media,
        cx: &mut Cx,
    ) -> R {
        let wl = cx.wl;
        let m = &self.scene.materials[hit.material as usize];
        let mt = &self.materials[hit.material as usize];
        // Orient the normals toward the incoming ray. A two-sided surface is seen from
        // outside from either side.
        let front = ray.d.dot(hit.ng) < 0.0;
        let entering = front || m.two_sided;
        let (ng, ns) = if front { (hit.ng, hit.ns) } else { (-hit.ng, -hit.ns) };
        let tints: Tints<N>;
        let at = Local {
            hit,
            d: ray.d,
            ng,
            ns,
            tints: if mt.textured {
                tints = self.tints(mt, hit.uv, wl);
                Some(&tints)
            } else {
                None
            },
        };

        // The media on the two sides of a transmissive surface (never a nested one:
        // `trace` goes on through those).
        let interface = match side {
            Side::Opaque | Side::Nested(_) => None,
            Side::Interface(i) => Some(i),
        };

        // Emitted light, I_E
        let mut l = if mt.emission.is_zero() {
            SampledSpectrum::ZERO
        } else {
            mt.emission.get(wl)
        };

        // Ambient light, Σ_L K_A I_L^A (the lights' ambient spectra, summed at load)
        if !mt.ambient.is_zero() {
            l += at.tinted(Slot::Ambient, mt.ambient.get(wl));
        }

        // Direct light from each source; an area light is the mean of its samples.
        // The reflectances are looked up once for all the lights, and the unshadowed
        // lights of one spectrum are summed as scalar weights (see `Direct`).
        if !self.lights.is_empty() {
            // Looked up when the first light reaches the point.
            let mut refl: Option<Reflectances<N>> = None;
            let mut weights = [(0.0f32, 0.0f32); LIGHT_GROUPS];
            for (light_index, (light, tables)) in self.scene.lights.iter().zip(&self.lights).enumerate() {
                let occluder = Occluders::slot(light_index, depth);
                if light.is_area() {
                    let lit = (&at, m, mt, &mut refl, tables, light_index, depth);
                    self.area_light(lit, beta, cx, &mut weights, &mut l);
                } else if let Some(inc) = light.incident(hit.p) {
                    let direct = self.direct(&at, m, mt, &mut refl, tables, &inc, beta, occluder, cx);
                    direct.add_to(&mut weights, &mut l, 1.0);
                }
            }
            for (group, &(wd, ws)) in weights[..self.light_groups.len()].iter().enumerate() {
                let Some(refl) = refl.as_ref().filter(|_| wd != 0.0 || ws != 0.0) else {
                    continue;
                };
                let mut f = SampledSpectrum::ZERO;
                if let Some(d) = &refl.diffuse {
                    f += *d * wd;
                }
                if let Some(sp) = &refl.specular {
                    f += *sp * ws;
                }
                l += f * self.lights[self.light_groups[group]].intensity.get(wl);
            }
        }
        let mut terms = R::local(l);
        if depth >= self.max_depth {
            return terms;
        }

        // Weights of the reflected and refracted rays
        let (k_r, k_t) = self.weights(&at, interface.as_ref(), mt, wl);

        // Reflected ray, K_S I_R
        let may_reflect = entering || self.reflect_inside;
        if may_reflect && !k_r.is_zero() {
            let beta_r = *beta * k_r;
            if self.worth_tracing(&beta_r) {
                let mut dir = reflect(ray.d, ns);
                if dir.dot(ng) <= 0.0 {
                    // A shading normal can send the mirror ray under the surface.
                    dir = reflect(ray.d, ng);
                }
                cx.counts.reflection += 1;
                let child = Ray::new(spawn_origin(hit.p, hit.p_error, ng, dir), dir);
                terms.reflect(k_r * self.trace(&child, hit.leaving(dir), depth + 1, &beta_r, media, cx));
            }
        }

        // Refracted ray(s), K_T I_T
        if let Some(interface) = interface.as_ref().filter(|_| !k_t.is_zero()) {
            terms.refract(self.refracted(&at, interface, &k_t, depth, beta, cx));
        }
        terms
    }

    /// The direct light from area light `light_index`: the mean of its samples, each
    /// added to `weights` and `l` as [`Direct::add_to`] does. Out of line, so that
    /// the stratification's set-up is not hoisted into the shading of every point
    /// lit by point lights.
    #[inline(never)]
    fn area_light<const N: usize>(
        &self,
        (at, m, mt, refl, tables, light_index, depth): Lit<'_, N>,
        beta: &SampledSpectrum<N>,
        cx: &mut Cx,
        weights: &mut [(f32, f32); LIGHT_GROUPS],
        l: &mut SampledSpectrum<N>,
    ) {
        let light = &self.scene.lights[light_index];
        let occluder = Occluders::slot(light_index, depth);
        let n = self.light_samples;
        // At the camera's hit, strata over the whole pixel (see PixelSample).
        let joint = cx.pixel.filter(|p| depth == 1 && p.count > 1);
        let (total, (nx, ny)) = match joint {
            Some(p) => (n * p.count, crate::sampler::strata(n * p.count)),
            None => (n, self.light_strata),
        };
        let inv_n = 1.0 / n as f32;
        for k in 0..n {
            let cell = match joint {
                Some(p) => crate::sampler::permute(p.index * n + k, total, p.key ^ light_index as u64),
                None => k,
            };
            let u1 = ((cell % nx) as f32 + cx.rng.uniform()) / nx as f32;
            let u2 = ((cell / nx) as f32 + cx.rng.uniform()) / ny as f32;
            if let Some(inc) = light.sample_incident(at.hit.p, u1.min(ONE_BELOW), u2.min(ONE_BELOW)) {
                let direct = self.direct(at, m, mt, refl, tables, &inc, beta, occluder, cx);
                direct.add_to(weights, l, inv_n);
            }
        }
    }

    /// `(K_D <N,L> + K_S <V,R>^n) I_L S_L` for one light (classic), or its
    /// energy-conserving form `(K_D/π + K_S (n+2)/2π <V,R>^n) <N,L> I_L S_L` (physical),
    /// times the light's falloff.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn direct<const N: usize>(
        &self,
        at: &Local<N>,
        m: &Material,
        mt: &MaterialTables,
        refl: &mut Option<Reflectances<N>>,
        light: &LightTables,
        inc: &Incident,
        beta: &SampledSpectrum<N>,
        occluder: usize,
        cx: &mut Cx,
    ) -> Direct<N> {
        let wl = cx.wl;
        let cos = at.ns.dot(inc.wi);
        // No shadow ray when the surface faces away from the light.
        if cos <= 0.0 || at.ng.dot(inc.wi) <= 0.0 || inc.scale <= 0.0 {
            return Direct::Dark;
        }
        let refl = refl.get_or_insert_with(|| {
            let reflectance =
                |slot: Slot, has: bool, t: &Tabulated| has.then(|| at.tinted(slot, t.get(wl))).filter(|r| !r.is_zero());
            Reflectances {
                diffuse: reflectance(Slot::Diffuse, !m.diffuse.is_zero(), &mt.diffuse),
                specular: reflectance(Slot::Specular, !m.specular.is_zero(), &mt.specular),
            }
        });
        if refl.diffuse.is_none() && refl.specular.is_none() {
            return Direct::Dark;
        }
        // Phong: R is the light direction mirrored about N, V points to the viewer.
        let phong = if refl.specular.is_some() {
            (-at.d).dot(reflect(-inc.wi, at.ns)).max(0.0).powf(m.exponent)
        } else {
            0.0
        };
        let (kd, ks) = match self.mode {
            ShadingMode::Classic => (cos, phong),
            ShadingMode::Physical => (cos / PI, (m.exponent + 2.0) / (2.0 * PI) * phong * cos),
        };
        // The weights of the two reflectances there are.
        let kd = if refl.diffuse.is_some() { kd } else { 0.0 };
        let ks = if refl.specular.is_some() && ks > 0.0 { ks } else { 0.0 };
        if kd == 0.0 && ks == 0.0 {
            return Direct::Dark;
        }
        let s_l = if self.opaque {
            if self.blocked(at, inc, occluder, cx) {
                return Direct::Dark;
            }
            None
        } else {
            match self.shadow(at, inc, beta, occluder, cx) {
                Transmittance::Blocked => return Direct::Dark,
                Transmittance::Clear => None,
                Transmittance::Partial(s) => Some(s),
            }
        };
        if let (None, Some(group), None) = (&s_l, light.group, &light.specular) {
            return Direct::Weights {
                group: usize::from(group),
                diffuse: kd * inc.scale,
                specular: ks * inc.scale,
            };
        }
        let mut f = SampledSpectrum::ZERO;
        if let Some(d) = refl.diffuse.as_ref().filter(|_| kd > 0.0) {
            f += *d * kd;
        }
        let specular = refl.specular.as_ref().filter(|_| ks > 0.0);
        let mut c = match (&light.specular, specular) {
            (None, Some(sp)) => (f + *sp * ks) * light.intensity.get(wl),
            (None, None) => f * light.intensity.get(wl),
            // A light with its own specular colour lights the highlight with it.
            (Some(i_s), sp) => {
                let mut c = f * light.intensity.get(wl);
                if let Some(sp) = sp {
                    c += *sp * ks * i_s.get(wl);
                }
                c
            }
        };
        if let Some(s) = s_l {
            c *= s;
        }
        Direct::Light(c * inc.scale)
    }

    /// A shadow ray's origin and length, counted.
    #[inline(always)]
    fn shadow_ray<const N: usize>(&self, at: &Local<N>, inc: &Incident, cx: &mut Cx) -> (Vec3A, f32) {
        cx.counts.shadow += 1;
        let origin = spawn_origin(at.hit.p, at.hit.p_error, at.ng, inc.wi);
        let tmax = if inc.distance.is_finite() {
            inc.distance * (1.0 - SHADOW_EPSILON)
        } else {
            f32::INFINITY
        };
        (origin, tmax)
    }

    /// [`Integrator::shadow`] in a scene where no material transmits, so that every
    /// surface stops a shadow ray: whether one does. The same walk, with its first
    /// crossing as the blocker, without the transmittance's bookkeeping.
    fn blocked<const N: usize>(&self, at: &Local<N>, inc: &Incident, occluder: usize, cx: &mut Cx) -> bool {
        let (origin, tmax) = self.shadow_ray(at, inc, cx);
        let mut blocker = cx.occluders.hint(occluder);
        let ray = Ray::new(origin, inc.wi);
        let from = at.hit.leaving(inc.wi);
        let blocked = self
            .scene
            .accel
            .occluded_hinted(&ray, tmax, from, &mut blocker, cx.counts);
        cx.occluders.set(occluder, blocker);
        blocked
    }

    /// S_L: the product of K_T over every surface between the point and the light,
    /// times the Beer–Lambert transmittance of each absorbing medium along the way.
    /// The opaque primitive that blocked this light's last shadow ray at this depth
    /// (`occluder`, the slot in [`Occluders`]) is tested first.
    fn shadow<const N: usize>(
        &self,
        at: &Local<N>,
        inc: &Incident,
        beta: &SampledSpectrum<N>,
        occluder: usize,
        cx: &mut Cx,
    ) -> Transmittance<N> {
        let wl = cx.wl;
        let (origin, tmax) = self.shadow_ray(at, inc, cx);
        let mut s = SampledSpectrum::splat(1.0);
        // Whether any surface was crossed: until one is, S_L is exactly 1.
        let mut crossed = false;
        let (materials, tables) = (&self.scene.materials, &self.materials);
        // Crossings of absorbing materials, to measure the path inside each.
        let mut absorbing: Vec<(u32, Cross)> = Vec::new();
        // Whether the walk stopped at an opaque surface: only such a blocker is kept
        // as a hint, since its test stops a walk the way the walk itself would.
        let mut opaque = false;
        let mut blocker = cx.occluders.hint(occluder);
        let reached = self.scene.accel.shadow_hinted(
            &Ray::new(origin, inc.wi),
            tmax,
            at.hit.leaving(inc.wi),
            &mut blocker,
            cx.counts,
            |mat, c| {
                let m = &materials[mat as usize];
                if m.is_opaque() {
                    opaque = true;
                    return crate::accel::Crossing::Stop;
                }
                let t = &tables[mat as usize];
                crossed = true;
                s *= t.transmission.get(wl);
                if !t.absorption.is_zero() {
                    absorbing.push((mat, c));
                }
                if (*beta * s).max() < self.cutoff {
                    crate::accel::Crossing::Stop
                } else {
                    crate::accel::Crossing::Continue
                }
            },
        );
        cx.occluders.set(occluder, if opaque { blocker } else { NO_PRIM });
        if !reached {
            return Transmittance::Blocked;
        }
        if !crossed {
            return Transmittance::Clear;
        }
        if !absorbing.is_empty() {
            absorbing.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.t.total_cmp(&b.1.t)));
            for group in absorbing.chunk_by(|a, b| a.0 == b.0) {
                let length = inside_length(group.iter().map(|(_, c)| *c), tmax);
                s *= (tables[group[0].0 as usize].absorption.get(wl) * -length).exp();
            }
        }
        if s.is_zero() {
            Transmittance::Blocked
        } else {
            Transmittance::Partial(s)
        }
    }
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

//! Render settings, validated before any work starts: the renderer never sees an
//! unchecked number. Values come from the command line, then the scene's `[render]`
//! table, then the defaults below.

use crate::film::Filter;
use crate::options::{Dispersion, MAX_DEPTH, MAX_RESOLUTION, MAX_SPP, MAX_TOLERANCE_DEG, RenderOptions, ShadingMode};
use crate::scene::Scene;
use crate::spectrum::{MAX_WAVELENGTHS, WavelengthSampling};

/// Default packet size for scenes without dispersion: the best error per unit time
/// measured (docs/spectral-sampling.md).
pub const DEFAULT_WAVELENGTHS: usize = 32;
/// Default packet size for scenes with a dispersive material: refraction there traces
/// one ray per wavelength, so cost grows with the packet and 16 measured best.
pub const DEFAULT_WAVELENGTHS_DISPERSIVE: usize = 16;
/// The default adaptive-dispersion tolerance, as a fraction of the angle a pixel
/// subtends: the best error for the time on the example scenes (docs/dispersion.md).
pub const DISPERSION_TOLERANCE_PIXELS: f32 = 0.25;
/// The SPD's maximum tree depth, the eye ray being depth 1.
pub const SPD_DEPTH: u32 = 5;
/// Points sampled on each area light per shading point, unless the scene or
/// `--light-samples` says otherwise.
pub const DEFAULT_LIGHT_SAMPLES: u32 = 16;
/// Default wavelength sampling; see docs/spectral-sampling.md.
pub const DEFAULT_SAMPLING: WavelengthSampling = WavelengthSampling::Scene;

#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    pub wavelengths: usize,
    pub sampling: WavelengthSampling,
    /// Longest path, counting the camera ray as depth 1.
    pub max_depth: u32,
    pub cutoff: f32,
    pub seed: u64,
    pub mode: ShadingMode,
    pub pixel_sampling: PixelSampling,
    pub dispersion: Dispersion,
    /// Adaptive splitting: the largest angle, in radians, between the refracted
    /// directions of the first and last wavelength that one ray may carry.
    pub dispersion_tolerance: f32,
    pub filter: Filter,
    /// Points sampled on each area light per shading point.
    pub light_samples: u32,
    /// Which hits spawn reflection rays.
    pub spawning: Spawning,
}

/// Which hits spawn a reflection ray (a refraction ray is spawned at every hit on a
/// transmitting surface in both, total internal reflection aside).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Spawning {
    /// The classic Whitted rule: no reflection ray from inside a shape (classic
    /// shading; physical shading reflects on both sides, as Fresnel says).
    #[default]
    Whitted,
    /// The SPD procedure (`--spd`): a reflection ray at every hit on a surface with
    /// K_S > 0, inside an object as well as outside.
    Spd,
}

/// Where in each pixel the camera rays go.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PixelSampling {
    /// `spp` stratified, jittered samples inside each pixel.
    #[default]
    Jittered,
    /// The SPD's procedure: one ray through every pixel corner, each pixel the mean
    /// of its four corners.
    Corners,
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SettingsError {
    #[error("--{what} must be from {min} to {max}, got {got}")]
    OutOfRange {
        what: &'static str,
        min: u64,
        max: u64,
        got: u64,
    },
    #[error("--cutoff must be a finite number at least 0, got {0}")]
    BadCutoff(f64),
    #[error("--dispersion-tolerance must be a finite angle from 0 to {MAX_TOLERANCE_DEG} degrees, got {0}")]
    BadTolerance(f64),
    #[error("--spd traces one ray per pixel corner; it takes no --spp")]
    SpdSpp,
    #[error("--spd averages pixel corners; it takes no --filter")]
    SpdFilter,
    #[error("the image would have {0} pixels; at most 2^31 are supported")]
    TooLarge(u64),
}

impl RenderSettings {
    /// Merge `o` (the command line, say) over the scene's `[render]` table, over
    /// snell's defaults, and check every value: this is the one validator, for values
    /// that clap and serde have checked already and for a library caller's.
    pub fn for_scene(o: &RenderOptions, scene: &Scene) -> Result<RenderSettings, SettingsError> {
        // The SPD procedure fixes depth, cutoff and mode unless the command line sets
        // them; the scene file's values do not apply to it.
        let (spd, cli) = (o.spd, o);
        let o = o.or(&scene.render);
        let dispersive = scene.has_dispersion();
        let range = |what, min: u64, max: u64, got: u64| {
            if got < min || got > max {
                Err(SettingsError::OutOfRange { what, min, max, got })
            } else {
                Ok(())
            }
        };
        let width = o.width.unwrap_or(scene.camera.width);
        let height = o.height.unwrap_or(scene.camera.height);
        range("width", 1, MAX_RESOLUTION as u64, width as u64)?;
        range("height", 1, MAX_RESOLUTION as u64, height as u64)?;
        if width as u64 * height as u64 > 1 << 31 {
            return Err(SettingsError::TooLarge(width as u64 * height as u64));
        }
        if spd && o.spp.is_some_and(|s| s != 1) {
            return Err(SettingsError::SpdSpp);
        }
        if spd && cli.filter.is_some_and(|f| f != Filter::Box) {
            return Err(SettingsError::SpdFilter);
        }
        let spp = if spd { 1 } else { o.spp.unwrap_or(1) };
        range("spp", 1, MAX_SPP as u64, spp as u64)?;
        let wavelengths = o.wavelengths.unwrap_or(if dispersive {
            DEFAULT_WAVELENGTHS_DISPERSIVE
        } else {
            DEFAULT_WAVELENGTHS
        } as u32);
        range("wavelengths", 1, MAX_WAVELENGTHS as u64, wavelengths as u64)?;
        let max_depth = if spd {
            cli.max_depth.unwrap_or(SPD_DEPTH)
        } else {
            o.max_depth.unwrap_or(5)
        };
        range("max-depth", 1, MAX_DEPTH as u64, max_depth as u64)?;
        let cutoff = if spd {
            cli.cutoff.unwrap_or(0.0)
        } else {
            o.cutoff.unwrap_or(1e-4)
        };
        if !(cutoff.is_finite() && cutoff >= 0.0) {
            return Err(SettingsError::BadCutoff(cutoff));
        }
        let tolerance = match o.dispersion_tolerance {
            Some(t) if !(t.is_finite() && (0.0..=MAX_TOLERANCE_DEG).contains(&t)) => {
                return Err(SettingsError::BadTolerance(t));
            }
            Some(t) => t.to_radians() as f32,
            None => DISPERSION_TOLERANCE_PIXELS * scene.camera.with_resolution(width, height).pixel_angle(),
        };
        Ok(RenderSettings {
            width,
            height,
            spp,
            wavelengths: wavelengths as usize,
            sampling: o.wavelength_sampling.unwrap_or(DEFAULT_SAMPLING),
            max_depth,
            cutoff: cutoff as f32,
            seed: o.seed.unwrap_or(0),
            mode: if spd {
                cli.mode.unwrap_or(ShadingMode::Classic)
            } else {
                o.mode.unwrap_or_default()
            },
            pixel_sampling: if spd {
                PixelSampling::Corners
            } else {
                PixelSampling::Jittered
            },
            dispersion: o.dispersion.unwrap_or_default(),
            dispersion_tolerance: tolerance,
            filter: if spd { Filter::Box } else { o.filter.unwrap_or_default() },
            light_samples: o.light_samples.unwrap_or(DEFAULT_LIGHT_SAMPLES),
            spawning: if spd { Spawning::Spd } else { Spawning::Whitted },
        })
    }
}

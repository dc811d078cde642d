//! Render settings, validated before any work starts: the renderer never sees an
//! unchecked number. Values come from the command line, then the scene's `[render]`
//! table, then the defaults below.

use crate::scene::{Scene, ShadingMode};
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
}

/// What a packet does at an interface whose index varies with wavelength
/// (docs/dispersion.md).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Dispersion {
    /// Stay together while every wavelength's refracted direction agrees within the
    /// tolerance; otherwise split in halves, down to single wavelengths.
    #[default]
    Adaptive,
    /// Always split into single-wavelength rays.
    Split,
    /// Keep one wavelength (the hero), its weight scaled by the packet's size, as
    /// pbrt-v4 does: no splitting, but colour noise.
    Hero,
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

/// Settings as asked for, each optional: a command line, say.
#[derive(Clone, Debug, Default)]
pub struct Overrides {
    pub width: Option<u32>,
    pub height: Option<u32>,
    pub spp: Option<u32>,
    pub wavelengths: Option<u32>,
    pub sampling: Option<WavelengthSampling>,
    pub max_depth: Option<u32>,
    pub cutoff: Option<f64>,
    pub seed: Option<u64>,
    pub mode: Option<ShadingMode>,
    /// Follow the SPD procedure: corner rays, depth 5, no adaptive cutoff.
    pub spd: bool,
    pub dispersion: Option<Dispersion>,
    /// Degrees; by default a quarter of the angle a pixel subtends.
    pub dispersion_tolerance: Option<f64>,
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SettingsError {
    #[error("{what} must be at least {min}, got {got}")]
    TooSmall { what: &'static str, min: u64, got: u64 },
    #[error("--wavelengths must be at most {MAX_WAVELENGTHS}, got {0}")]
    TooManyWavelengths(u32),
    #[error("--cutoff must be a finite number at least 0, got {0}")]
    BadCutoff(f64),
    #[error("--dispersion-tolerance must be a finite angle in degrees, at least 0, got {0}")]
    BadTolerance(f64),
    #[error("--spd traces one ray per pixel corner; it takes no --spp")]
    SpdSpp,
    #[error("the image would have {0} pixels; at most 2^31 are supported")]
    TooLarge(u64),
}

impl RenderSettings {
    /// Merge the overrides over the scene's `[render]` table, over snell's defaults,
    /// and check every value.
    pub fn for_scene(o: &Overrides, scene: &Scene) -> Result<RenderSettings, SettingsError> {
        let defaults = &scene.defaults;
        let dispersive = scene.has_dispersion();
        let at_least = |what, min: u64, got: u64| {
            if got < min {
                Err(SettingsError::TooSmall { what, min, got })
            } else {
                Ok(())
            }
        };
        let width = o.width.unwrap_or(scene.camera.width);
        let height = o.height.unwrap_or(scene.camera.height);
        at_least("--width", 1, width as u64)?;
        at_least("--height", 1, height as u64)?;
        if width as u64 * height as u64 > 1 << 31 {
            return Err(SettingsError::TooLarge(width as u64 * height as u64));
        }
        if o.spd && o.spp.is_some_and(|s| s != 1) {
            return Err(SettingsError::SpdSpp);
        }
        let spp = if o.spd { 1 } else { o.spp.or(defaults.spp).unwrap_or(1) };
        at_least("--spp", 1, spp as u64)?;
        let wavelengths = o.wavelengths.or(defaults.wavelengths).unwrap_or(if dispersive {
            DEFAULT_WAVELENGTHS_DISPERSIVE
        } else {
            DEFAULT_WAVELENGTHS
        } as u32);
        at_least("--wavelengths", 1, wavelengths as u64)?;
        if wavelengths as usize > MAX_WAVELENGTHS {
            return Err(SettingsError::TooManyWavelengths(wavelengths));
        }
        let max_depth = o
            .max_depth
            .or(if o.spd { Some(SPD_DEPTH) } else { defaults.max_depth })
            .unwrap_or(5);
        at_least("--max-depth", 1, max_depth as u64)?;
        let cutoff = o
            .cutoff
            .or(if o.spd { Some(0.0) } else { defaults.cutoff.map(|c| c.0) })
            .unwrap_or(1e-4);
        if !(cutoff.is_finite() && cutoff >= 0.0) {
            return Err(SettingsError::BadCutoff(cutoff));
        }
        let tolerance = match o.dispersion_tolerance.or(defaults.dispersion_tolerance.map(|t| t.0)) {
            Some(t) if !(t.is_finite() && t >= 0.0) => return Err(SettingsError::BadTolerance(t)),
            Some(t) => t.to_radians() as f32,
            None => DISPERSION_TOLERANCE_PIXELS * scene.camera.with_resolution(width, height).pixel_angle(),
        };
        Ok(RenderSettings {
            width,
            height,
            spp,
            wavelengths: wavelengths as usize,
            sampling: o.sampling.or(defaults.wavelength_sampling).unwrap_or(DEFAULT_SAMPLING),
            max_depth,
            cutoff: cutoff as f32,
            seed: o.seed.or(defaults.seed).unwrap_or(0),
            mode: o.mode.unwrap_or(if o.spd { ShadingMode::Classic } else { scene.mode }),
            pixel_sampling: if o.spd {
                PixelSampling::Corners
            } else {
                PixelSampling::Jittered
            },
            dispersion: o.dispersion.or(defaults.dispersion).unwrap_or_default(),
            dispersion_tolerance: tolerance,
        })
    }
}

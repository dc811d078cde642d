//! The render options: one type that clap reads from the command line and serde reads
//! from a scene's `[render]` table, with the limits every value must keep
//! (docs/reliability.md). A leaf module: `cli`, `scene` and `settings` use it, it uses
//! none of them. [`crate::settings::RenderSettings::for_scene`] merges the two sources
//! and checks what depends on the scene.

use crate::spectrum::{MAX_WAVELENGTHS, WavelengthSampling};
use serde::de::{Deserialize, Deserializer, Error as _};

/// The longest path, counting the camera ray as depth 1. Each level of the recursion
/// takes stack; render threads get a stack sized for this many ([`STACK_PER_DEPTH`]).
pub const MAX_DEPTH: u32 = 1000;
/// Stack reserved per level of the recursion: over five times what one level was
/// measured to use (a mirror box at depth 1000 overflows 1 MiB + 2 KiB per level and
/// renders in 1 MiB + 3 KiB per level; tests/reliability.rs renders it and a trap of
/// total internal reflection at [`MAX_DEPTH`]).
pub const STACK_PER_DEPTH: usize = 16 << 10;
/// The most camera samples per pixel.
pub const MAX_SPP: u32 = 1 << 20;
/// The most points sampled on an area light per shading point.
pub const MAX_LIGHT_SAMPLES: u32 = 4096;
/// The widest or tallest image, in pixels.
pub const MAX_RESOLUTION: u32 = 1 << 16;
/// The most worker threads.
pub const MAX_THREADS: usize = 1024;
/// The largest dispersion tolerance, in degrees.
pub const MAX_TOLERANCE_DEG: f64 = 180.0;

/// Which form of the shading equation to evaluate (docs/shading.md).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum ShadingMode {
    /// The Whitted equation as written (K_D <N,L> + K_S <V,R>^n), as NFF scenes expect.
    #[default]
    Classic,
    /// Energy-conserving: K_D/π, normalised Phong, Fresnel dielectrics.
    Physical,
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

/// How to render, each option unset until a source sets it. On the command line every
/// field is a flag; in a scene file, the `[render]` table may set the ones that are not
/// marked `serde(skip)` (the image size is the camera's `resolution` there).
#[derive(Clone, Debug, Default, PartialEq, clap::Args, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderOptions {
    /// Image width in pixels, 1 to 65536 [default: the scene camera's].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=MAX_RESOLUTION as i64))]
    #[serde(skip)]
    pub width: Option<u32>,
    /// Image height in pixels, 1 to 65536 [default: the scene camera's].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=MAX_RESOLUTION as i64))]
    #[serde(skip)]
    pub height: Option<u32>,
    /// Camera samples per pixel, stratified over the pixel, 1 to 1048576 [default: the scene's [render] spp, else 1].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=MAX_SPP as i64))]
    #[serde(default, deserialize_with = "in_range::<_, 1, { MAX_SPP as u64 }>")]
    pub spp: Option<u32>,
    /// Wavelengths per camera ray, 1 to 32, carried in the narrowest of 4, 8, 16 or 32 lanes that holds them [default: the scene's, else 32, or 16 if the scene disperses].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=MAX_WAVELENGTHS as i64))]
    #[serde(default, deserialize_with = "in_range::<_, 1, { MAX_WAVELENGTHS as u64 }>")]
    pub wavelengths: Option<u32>,
    /// How wavelengths are chosen [default: the scene's, else scene].
    #[arg(long, value_enum)]
    pub wavelength_sampling: Option<WavelengthSampling>,
    /// Longest path, 1 to 1000; the camera ray is depth 1 [default: the scene's, else 5].
    #[arg(long, alias = "rLimit", value_parser = clap::value_parser!(u32).range(1..=MAX_DEPTH as i64))]
    #[serde(default, deserialize_with = "in_range::<_, 1, { MAX_DEPTH as u64 }>")]
    pub max_depth: Option<u32>,
    /// Child rays whose throughput is below this at every wavelength are not cast;
    /// 0 casts every child up to --max-depth [default: the scene's, else 1e-4].
    #[arg(long, alias = "cutOff", value_parser = parse_cutoff)]
    #[serde(default, deserialize_with = "cutoff")]
    pub cutoff: Option<f64>,
    /// Points sampled on each area light (sphere, rectangle) per shading point, 1 to
    /// 4096, stratified [default: the scene's, else 16].
    #[arg(long, alias = "lSamples", value_parser = clap::value_parser!(u32).range(1..=MAX_LIGHT_SAMPLES as i64))]
    #[serde(default, deserialize_with = "in_range::<_, 1, { MAX_LIGHT_SAMPLES as u64 }>")]
    pub light_samples: Option<u32>,
    /// Shading mode [default: the scene's, else classic].
    #[arg(long, value_enum)]
    pub mode: Option<ShadingMode>,
    /// Seed of the sample generator [default: the scene's, else 0].
    #[arg(long)]
    pub seed: Option<u64>,
    /// What a packet does at a dispersive interface [default: the scene's, else adaptive].
    #[arg(long, value_enum)]
    pub dispersion: Option<Dispersion>,
    /// Adaptive dispersion: degrees, 0 to 180, within which a packet's refracted
    /// directions stay one ray [default: the scene's, else a quarter of a pixel's angle].
    #[arg(long, value_name = "DEG", value_parser = parse_tolerance)]
    #[serde(default, deserialize_with = "tolerance")]
    pub dispersion_tolerance: Option<f64>,
    /// Pixel filter: box (each sample in its own pixel), gaussian or mitchell
    /// [default: the scene's, else box].
    #[arg(long, value_enum)]
    pub filter: Option<crate::film::Filter>,
    /// Follow the SPD procedure: one ray per pixel corner averaged into pixels,
    /// depth 5, no adaptive cutoff, classic shading.
    #[arg(long, conflicts_with = "spp")]
    #[serde(skip)]
    pub spd: bool,
}

impl RenderOptions {
    /// These options, with every unset one taken from `file`.
    pub fn or(&self, file: &RenderOptions) -> RenderOptions {
        RenderOptions {
            width: self.width.or(file.width),
            height: self.height.or(file.height),
            spp: self.spp.or(file.spp),
            wavelengths: self.wavelengths.or(file.wavelengths),
            wavelength_sampling: self.wavelength_sampling.or(file.wavelength_sampling),
            max_depth: self.max_depth.or(file.max_depth),
            cutoff: self.cutoff.or(file.cutoff),
            mode: self.mode.or(file.mode),
            light_samples: self.light_samples.or(file.light_samples),
            seed: self.seed.or(file.seed),
            dispersion: self.dispersion.or(file.dispersion),
            dispersion_tolerance: self.dispersion_tolerance.or(file.dispersion_tolerance),
            filter: self.filter.or(file.filter),
            spd: self.spd || file.spd,
        }
    }
}

/// Why a number is refused: shared by the flag parsers and the file readers, so that
/// both say the same thing.
fn check_real(v: f64, max: f64) -> Result<f64, String> {
    if v.is_finite() && (0.0..=max).contains(&v) {
        Ok(v)
    } else if max.is_finite() {
        Err(format!("expected a number from 0 to {max}, found {v}"))
    } else {
        Err(format!("expected a finite number at least 0, found {v}"))
    }
}

fn parse_real(s: &str, max: f64) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("expected a number, found `{s}`"))?;
    check_real(v, max)
}

fn parse_cutoff(s: &str) -> Result<f64, String> {
    parse_real(s, f64::INFINITY)
}

fn parse_tolerance(s: &str) -> Result<f64, String> {
    parse_real(s, MAX_TOLERANCE_DEG)
}

/// A file number as f64, integers accepted too.
fn file_real<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    #[derive(serde::Deserialize)]
    #[serde(untagged)]
    enum Num {
        Int(i64),
        Float(f64),
    }
    Ok(
        match Num::deserialize(d).map_err(|_| D::Error::custom("expected a number"))? {
            Num::Int(i) => i as f64,
            Num::Float(f) => f,
        },
    )
}

fn cutoff<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    check_real(file_real(d)?, f64::INFINITY)
        .map(Some)
        .map_err(D::Error::custom)
}

fn tolerance<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    check_real(file_real(d)?, MAX_TOLERANCE_DEG)
        .map(Some)
        .map_err(D::Error::custom)
}

/// An integer from `MIN` to `MAX`, read as i64 so that a negative or huge value gets
/// this message rather than a type error.
fn in_range<'de, D: Deserializer<'de>, const MIN: u64, const MAX: u64>(d: D) -> Result<Option<u32>, D::Error> {
    let v =
        i64::deserialize(d).map_err(|_| D::Error::custom(format!("expected a whole number from {MIN} to {MAX}")))?;
    if v < MIN as i64 || v > MAX as i64 {
        return Err(D::Error::custom(format!(
            "expected a whole number from {MIN} to {MAX}, found {v}"
        )));
    }
    Ok(Some(v as u32))
}

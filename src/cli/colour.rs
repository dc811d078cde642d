//! `snell colour`: the colour pipeline for one spectrum, stage by stage, as JSON.
//!
//! ```text
//! snell colour --emission '{ blackbody = 5000 }'
//! snell colour --reflectance '{ rgb = [0.2, 0.5, 0.7] }' --illuminant '{ illuminant = "D65" }'
//! snell colour --spaces
//! ```
//! Spectra are written as in a scene file (docs/scene-format.md#spectra).

use crate::colour::ColourSpace;
use crate::probe::probe;
use crate::scene::{SpectrumKind, parse_spectrum};
use crate::settings::{DEFAULT_SAMPLING, DEFAULT_WAVELENGTHS};
use crate::spectrum::{Emitters, MAX_WAVELENGTHS, Spectrum, WavelengthSampler, WavelengthSampling};
use anyhow::{Context, Result, anyhow, bail};
use std::path::Path;

#[derive(Debug, clap::Args)]
pub struct ColourArgs {
    /// An emitted spectrum (an illuminant: RGB scales D65).
    #[arg(long, conflicts_with_all = ["reflectance", "spaces"])]
    pub emission: Option<String>,
    /// A reflectance (RGB becomes a reflectance in [0, 1]), seen under --illuminant.
    #[arg(long, requires = "illuminant", conflicts_with = "spaces")]
    pub reflectance: Option<String>,
    /// The light on the reflectance.
    #[arg(long, requires = "reflectance")]
    pub illuminant: Option<String>,
    /// Output colour space.
    #[arg(long, value_enum, default_value_t)]
    pub colour_space: ColourSpace,
    /// White adaptation from D65 to the output space's white, as for `render`.
    #[arg(long, value_enum, default_value_t)]
    pub adapt: crate::colour::Adaptation,
    /// Wavelengths per packet, as for `render`.
    #[arg(long, default_value_t = DEFAULT_WAVELENGTHS as u32,
          value_parser = clap::value_parser!(u32).range(1..=MAX_WAVELENGTHS as i64))]
    pub wavelengths: u32,
    /// Wavelength sampling, as for `render`.
    #[arg(long, value_enum, default_value_t = DEFAULT_SAMPLING)]
    pub wavelength_sampling: WavelengthSampling,
    /// Packets to average in the renderer's estimate, 1 to 1048576, as a pixel's samples (their
    /// wavelength jitter stratified over them). With `scene` sampling the density is
    /// the one a scene lit by this light would get.
    #[arg(long, default_value_t = 1024,
          value_parser = clap::value_parser!(u32).range(1..=crate::options::MAX_SPP as i64))]
    pub samples: u32,
    /// Seed of the sample generator.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Print every output colour space's chromaticities and matrix instead.
    #[arg(long)]
    pub spaces: bool,
}

#[derive(serde::Serialize)]
struct SpaceInfo {
    name: &'static str,
    description: &'static str,
    red: [f64; 2],
    green: [f64; 2],
    blue: [f64; 2],
    white: [f64; 2],
    /// The space's own matrix, for XYZ relative to its white.
    rgb_from_xyz: [[f64; 3]; 3],
    /// What `render` applies to snell's D65-relative XYZ under `--adapt`.
    rgb_from_d65_xyz: [[f64; 3]; 3],
}

pub fn run(args: &ColourArgs) -> Result<()> {
    if args.spaces {
        let spaces: Vec<SpaceInfo> = ColourSpace::ALL
            .iter()
            .map(|s| {
                let c = s.chromaticities();
                SpaceInfo {
                    name: s.key(),
                    description: s.description(),
                    red: c.red,
                    green: c.green,
                    blue: c.blue,
                    white: c.white,
                    rgb_from_xyz: s.rgb_from_xyz(),
                    rgb_from_d65_xyz: s.rgb_from_xyz_adapted(args.adapt),
                }
            })
            .collect();
        super::print_stdout(&(serde_json::to_string_pretty(&spaces)? + "\n"))?;
        return Ok(());
    }
    let parse = |text: &str, kind| parse_spectrum(text, kind, Path::new(".")).map_err(|m| anyhow!(m));
    let (spectrum, emitter, reflectance_range) = match (&args.emission, &args.reflectance, &args.illuminant) {
        (Some(e), None, None) => {
            let e = parse(e, SpectrumKind::Illuminant).context("--emission")?;
            (e.clone(), e, None)
        }
        (None, Some(r), Some(i)) => {
            let r = parse(r, SpectrumKind::Reflectance).context("--reflectance")?;
            let i = parse(i, SpectrumKind::Illuminant).context("--illuminant")?;
            let lit = Spectrum::from_fn(|l| (r.eval(l as f32) * i.eval(l as f32)) as f64);
            (lit, i, Some([r.min_value(), r.max_value()]))
        }
        _ => bail!("give --emission, or --reflectance with --illuminant, or --spaces"),
    };
    // The wavelength density a scene lit by this emitter would get
    let emitters = match args.wavelength_sampling {
        WavelengthSampling::Scene => Emitters::of([&emitter]),
        _ => None,
    };
    let sampler = WavelengthSampler::new(args.wavelength_sampling, args.wavelengths as usize, emitters.as_ref());
    let p = probe(
        &spectrum,
        &sampler,
        args.samples,
        args.seed,
        args.colour_space,
        args.adapt,
    );
    #[derive(serde::Serialize)]
    struct Out {
        #[serde(flatten)]
        probe: crate::probe::Probe,
        /// The smallest and largest value of the reflectance, over 360–830 nm.
        #[serde(skip_serializing_if = "Option::is_none")]
        reflectance_range: Option<[f32; 2]>,
    }
    let out = Out {
        probe: p,
        reflectance_range,
    };
    super::print_stdout(&(serde_json::to_string_pretty(&out)? + "\n"))?;
    Ok(())
}

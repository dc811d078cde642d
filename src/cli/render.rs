//! `snell render`: one scene to one EXR.

use crate::colour::ColourSpace;
use crate::output::{ExrWriter, FilmJsonWriter, ImageInfo, ImageWriter, PngWriter, write_text_atomically};
use crate::render::render;
use crate::scene::{Scene, ShadingMode};
use crate::settings::{Dispersion, Overrides, RenderSettings};
use crate::spectrum::WavelengthSampling;
use crate::stats::Report;
use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Debug, Default, clap::Args)]
pub struct RenderArgs {
    /// The scene file.
    pub scene: PathBuf,
    /// Output EXR [default: the scene's name with .exr, in the current folder].
    #[arg(short, long, value_name = "OUT.exr")]
    pub output: Option<PathBuf>,
    /// Also write an 8-bit sRGB PNG preview here.
    #[arg(long, value_name = "OUT.png")]
    pub preview: Option<PathBuf>,
    /// Image width in pixels [default: the scene camera's].
    #[arg(long)]
    pub width: Option<u32>,
    /// Image height in pixels [default: the scene camera's].
    #[arg(long)]
    pub height: Option<u32>,
    /// Camera samples per pixel, stratified over the pixel [default: 1].
    #[arg(long)]
    pub spp: Option<u32>,
    /// Wavelengths per camera ray, 1 to 32 [default: 32, or 16 if the scene disperses].
    #[arg(long)]
    pub wavelengths: Option<u32>,
    /// How wavelengths are chosen [default: stratified].
    #[arg(long, value_enum)]
    pub wavelength_sampling: Option<WavelengthSampling>,
    /// Longest path; the camera ray is depth 1 [default: 5].
    #[arg(long)]
    pub max_depth: Option<u32>,
    /// Child rays whose throughput is below this at every wavelength are not cast [default: 1e-4].
    #[arg(long)]
    pub cutoff: Option<f64>,
    /// Shading mode [default: the scene's, else classic].
    #[arg(long, value_enum)]
    pub mode: Option<ShadingMode>,
    /// Worker threads [default: all cores]. The image does not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Seed of the sample generator [default: 0].
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output colour space [default: srgb, linear Rec.709 primaries].
    #[arg(long, value_enum)]
    pub colour_space: Option<ColourSpace>,
    /// Also write every pixel's XYZ and RGBA as JSON here (for tests and debugging).
    #[arg(long, value_name = "OUT.json")]
    pub film_json: Option<PathBuf>,
    /// What a packet does at a dispersive interface [default: adaptive].
    #[arg(long, value_enum)]
    pub dispersion: Option<Dispersion>,
    /// Adaptive dispersion: degrees within which a packet's refracted directions
    /// stay one ray [default: a quarter of a pixel's angle].
    #[arg(long, value_name = "DEG")]
    pub dispersion_tolerance: Option<f64>,
    /// Follow the SPD procedure: one ray per pixel corner averaged into pixels,
    /// depth 5, no adaptive cutoff, classic shading.
    #[arg(long, conflicts_with = "spp")]
    pub spd: bool,
    /// Print SPD-style statistics on stderr: rays by kind, primitive tests, BVH node
    /// visits, and the input, setup and trace times.
    #[arg(long)]
    pub stats: bool,
    /// Write the same statistics as JSON here.
    #[arg(long, value_name = "OUT.json")]
    pub stats_json: Option<PathBuf>,
    /// Print nothing but errors.
    #[arg(short, long)]
    pub quiet: bool,
}

/// Render `args.scene`, or the given built-in scene text.
pub fn run(args: &RenderArgs, builtin: Option<&str>) -> Result<()> {
    // Validate the flags before any work
    if args.threads == Some(0) {
        bail!("--threads must be at least 1");
    }
    let output = match &args.output {
        Some(o) => o.clone(),
        None => PathBuf::from(args.scene.file_stem().unwrap_or("snell".as_ref())).with_extension("exr"),
    };
    if output.extension().is_none_or(|e| !e.eq_ignore_ascii_case("exr")) {
        bail!("output {} must end in .exr", output.display());
    }

    // Read the scene and build the BVH
    let pre_start = Instant::now();
    let scene = match builtin {
        Some(text) => Scene::parse(text, &args.scene, Path::new(".")),
        None => Scene::load(&args.scene),
    }
    .context("cannot load the scene")?;
    let overrides = Overrides {
        width: args.width,
        height: args.height,
        spp: args.spp,
        wavelengths: args.wavelengths,
        sampling: args.wavelength_sampling,
        max_depth: args.max_depth,
        cutoff: args.cutoff,
        seed: args.seed,
        mode: args.mode,
        spd: args.spd,
        dispersion: args.dispersion,
        dispersion_tolerance: args.dispersion_tolerance,
    };
    let settings = RenderSettings::for_scene(&overrides, &scene)?;
    let preprocess = pre_start.elapsed();
    if !args.quiet {
        for w in &scene.warnings {
            eprintln!("warning: {w}");
        }
    }

    // Trace, on the requested number of threads
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = args.threads {
        pool = pool.num_threads(n);
    }
    let pool = pool.build().context("cannot start worker threads")?;
    let bar = progress_bar(settings.height as u64, args.quiet);
    let rendered = pool.install(|| render(&scene, &settings, &|| bar.inc(1)));
    bar.finish_and_clear();

    // Write the image
    let info = ImageInfo {
        scene: scene.name.clone(),
        settings: settings.clone(),
        background_is_black: scene.background.is_zero(),
        colour_space: args.colour_space.unwrap_or_default(),
        scene_weight: rendered.scene_weight,
    };
    ExrWriter.write(&rendered.film, &info, &output)?;
    if let Some(png) = &args.preview {
        PngWriter.write(&rendered.film, &info, png)?;
    }
    if let Some(json) = &args.film_json {
        FilmJsonWriter.write(&rendered.film, &info, json)?;
    }

    if rendered.nonfinite > 0 {
        let (x, y, s) = rendered.first_nonfinite.unwrap_or_default();
        eprintln!(
            "warning: {} samples were NaN or infinite and were dropped; the first is pixel ({x}, {y}) sample {s}",
            rendered.nonfinite
        );
    }
    let report = Report {
        scene: scene.name.clone(),
        width: settings.width,
        height: settings.height,
        primitives: scene.accel.primitive_count(),
        lights: scene.lights.len(),
        counts: rendered.counts,
        input_seconds: scene.times.input.as_secs_f64(),
        setup_seconds: scene.times.setup.as_secs_f64(),
        spectral_seconds: rendered.spectral_time.as_secs_f64(),
        trace_seconds: rendered.trace_time.as_secs_f64(),
        total_seconds: (scene.times.input + scene.times.setup + rendered.spectral_time + rendered.trace_time)
            .as_secs_f64(),
        rays_per_second: rendered.counts.total() as f64 / rendered.trace_time.as_secs_f64().max(1e-9),
    };
    if let Some(path) = &args.stats_json {
        let text = serde_json::to_string_pretty(&report)? + "\n";
        write_text_atomically(path, &text)?;
    }
    if args.stats {
        eprintln!("{report}");
    }
    if !args.quiet {
        let c = &rendered.counts;
        let secs = rendered.trace_time.as_secs_f64();
        eprintln!(
            "wrote {}: preprocess {:.3} s, trace {:.3} s, {} rays ({} camera, {} reflection, {} refraction, {} shadow), {:.2} Mrays/s",
            output.display(),
            (preprocess + rendered.spectral_time).as_secs_f64(),
            secs,
            c.total(),
            c.camera,
            c.reflection,
            c.refraction,
            c.shadow,
            c.total() as f64 / secs.max(1e-9) / 1e6
        );
    }
    Ok(())
}

fn progress_bar(rows: u64, quiet: bool) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(rows);
    if let Ok(style) =
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} rows, eta {eta}")
    {
        bar.set_style(style);
    }
    bar
}

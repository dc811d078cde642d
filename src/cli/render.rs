//! `snell render`: one scene to one EXR.

use crate::budget::{RayTree, available_memory, image_bytes};
use crate::colour::ColourSpace;
use crate::interrupt::{self, Interrupted};
use crate::options::{MAX_DEPTH, MAX_THREADS, RenderOptions, STACK_PER_DEPTH};
use crate::output::{
    ExrWriter, FilmJsonWriter, ImageInfo, ImageWriter, PngWriter, Target, check_outputs, write_text_atomically,
};
use crate::render::render_until;
use crate::scene::Scene;
use crate::settings::RenderSettings;
use crate::stats::Report;
use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A render whose ray tree may hold more rays than this gets a warning.
const RAY_WARNING: f64 = 1e10;

#[derive(Debug, Default, clap::Args)]
pub struct RenderArgs {
    /// The scene file: TOML (.toml) or NFF (.nff); see docs/scene-format.md.
    pub scene: PathBuf,
    /// Output EXR [default: the scene's name with .exr, in the current folder].
    #[arg(short, long, value_name = "OUT.exr")]
    pub output: Option<PathBuf>,
    /// Also write an 8-bit sRGB PNG preview here.
    #[arg(long, value_name = "OUT.png")]
    pub preview: Option<PathBuf>,
    #[command(flatten)]
    pub options: RenderOptions,
    /// Worker threads, 1 to 1024 [default: all cores]. The image does not depend on it.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=MAX_THREADS as i64))]
    pub threads: Option<u32>,
    /// Output colour space [default: srgb, linear Rec.709 primaries].
    #[arg(long, value_enum)]
    pub colour_space: Option<ColourSpace>,
    /// Also write every pixel's XYZ and RGBA as JSON here (for tests and debugging).
    #[arg(long, value_name = "OUT.json")]
    pub film_json: Option<PathBuf>,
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
    interrupt::install();
    // Validate the flags before any work (clap has checked each one's range)
    let output = match &args.output {
        Some(o) => o.clone(),
        None => PathBuf::from(args.scene.file_stem().unwrap_or("snell".as_ref())).with_extension("exr"),
    };
    let has_ext = |p: &Path, ext: &str| p.extension().is_some_and(|e| e.eq_ignore_ascii_case(ext));
    if !has_ext(&output, "exr") {
        bail!("output {} must end in .exr", output.display());
    }
    if let Some(png) = args.preview.as_ref().filter(|p| !has_ext(p, "png")) {
        bail!("--preview {} must end in .png", png.display());
    }

    // Read the scene and build the BVH
    let pre_start = Instant::now();
    let scene = match builtin {
        Some(text) => Scene::parse(text, &args.scene, Path::new(".")),
        None => Scene::load(&args.scene),
    }
    .context("cannot load the scene")?;
    let settings = RenderSettings::for_scene(&args.options, &scene)?;

    // Every output must be writable, and none may replace an input or another output
    let mut targets = vec![Target {
        flag: if args.output.is_some() { "-o" } else { "the output" },
        path: &output,
    }];
    for (flag, path) in [
        ("--preview", &args.preview),
        ("--film-json", &args.film_json),
        ("--stats-json", &args.stats_json),
    ] {
        if let Some(path) = path {
            targets.push(Target { flag, path });
        }
    }
    check_outputs(&targets, &scene.inputs)?;

    // The image must fit in memory
    let need = image_bytes(&settings, args.film_json.is_some());
    if let Some(free) = available_memory().filter(|free| need > *free) {
        bail!(
            "a {}x{} image needs about {:.1} GB{}, and {:.1} GB is free; render it smaller (--width, --height) or in parts",
            settings.width,
            settings.height,
            need as f64 / 1e9,
            if args.film_json.is_some() {
                " with --film-json"
            } else {
                ""
            },
            free as f64 / 1e9
        );
    }
    let preprocess = pre_start.elapsed();
    if !args.quiet {
        for w in &scene.warnings {
            eprintln!("warning: {w}");
        }
        let tree = RayTree::bound(&scene, &settings);
        if tree.total > RAY_WARNING {
            let count = |n: f64| {
                if n.is_finite() {
                    format!("{n:.1e}")
                } else {
                    "over 1e308".into()
                }
            };
            eprintln!(
                "warning: this render may trace up to {} rays ({} per camera sample: {} children per hit, to depth {}); \
                 bound it with a smaller --max-depth or a larger --cutoff",
                count(tree.total),
                count(tree.rays_per_sample),
                tree.branching,
                tree.depth
            );
        }
    }

    // Trace, on the requested number of threads
    // The recursion takes stack in proportion to the depth.
    let stack = (1 << 20) + STACK_PER_DEPTH * settings.max_depth.min(MAX_DEPTH) as usize;
    let mut pool = rayon::ThreadPoolBuilder::new().stack_size(stack);
    if let Some(n) = args.threads {
        pool = pool.num_threads(n as usize);
    }
    let pool = pool.build().context("cannot start worker threads")?;
    let bar = progress_bar(settings.height as u64, args.quiet);
    let rendered = pool.install(|| render_until(&scene, &settings, &|| bar.inc(1), &interrupt::requested));
    bar.finish_and_clear();
    let Some(rendered) = rendered else {
        return Err(Interrupted {
            kept: format!(
                "the render was stopped and nothing was written; {} is as it was",
                output.display()
            ),
        }
        .into());
    };

    // Write the image
    let info = ImageInfo {
        scene: scene.name.clone(),
        settings: settings.clone(),
        background_is_black: scene.background.is_zero(),
        colour_space: args.colour_space.unwrap_or_default(),
        scene_weight: rendered.scene_weight,
        threads: args.threads.map(|n| n as usize),
    };
    let mut written: Vec<PathBuf> = Vec::new();
    let mut write = |path: &Path, writer: &dyn ImageWriter| -> Result<()> {
        writer.write(&rendered.film, &info, path).map_err(|e| match e {
            crate::output::OutputError::Interrupted(i) if !written.is_empty() => anyhow::Error::new(Interrupted {
                kept: format!("{}; {} written in full", i.kept, list(&written)),
            }),
            e => e.into(),
        })?;
        written.push(path.to_owned());
        Ok(())
    };
    write(&output, &ExrWriter)?;
    if let Some(png) = &args.preview {
        write(png, &PngWriter)?;
    }
    if let Some(json) = &args.film_json {
        write(json, &FilmJsonWriter)?;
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

fn list(paths: &[PathBuf]) -> String {
    paths
        .iter()
        .map(|p| p.display().to_string())
        .collect::<Vec<_>>()
        .join(", ")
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

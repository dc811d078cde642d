//! `snell render`: one scene to one EXR.

use crate::budget::{RayTree, available_memory, image_bytes_with};
use crate::colour::Adaptation;
use crate::colour::ColourSpace;
use crate::film::{Aov, Bins, Film, Layers, Window};
use crate::interrupt::{self, Interrupted};
use crate::options::{MAX_DEPTH, MAX_THREADS, RenderOptions, STACK_PER_DEPTH};
use crate::output::Codec;
use crate::output::{
    ExrWriter, FilmJsonWriter, ImageInfo, ImageWriter, PngWriter, Target, check_outputs, write_text_atomically,
};
use crate::render::{FilmOptions, render_film};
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
    /// The scene file: TOML (.toml), NFF (.nff) or a .ray file of the JHU 601.457
    /// ray tracer; see docs/scene-format.md.
    #[arg(required_unless_present = "input")]
    pub scene: Option<PathBuf>,
    /// The scene file, as the JHU ray tracer's command line gives it (`--in scene.ray`).
    #[arg(long = "in", value_name = "SCENE", conflicts_with = "scene")]
    pub input: Option<PathBuf>,
    /// Output EXR, or an 8-bit sRGB .png, .bmp or .jpg with colours clamped to
    /// [0, 1] [default: the scene's name with .exr, in the current folder].
    #[arg(short, long, alias = "out", value_name = "OUT.exr")]
    pub output: Option<PathBuf>,
    /// Also write an 8-bit sRGB PNG preview here.
    #[arg(long, value_name = "OUT.png")]
    pub preview: Option<PathBuf>,
    #[command(flatten)]
    pub options: RenderOptions,
    /// Worker threads, 1 to 1024 [default: all cores]. The image does not depend on it.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=MAX_THREADS as i64))]
    pub threads: Option<u32>,
    /// Leave the worker threads to the scheduler. By default, a render with one
    /// thread per CPU it may use pins each thread to a CPU of its own.
    #[arg(long)]
    pub no_pin: bool,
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
    /// Leave out a .ray file's missing sub-files (#ray_file) and textures, with a
    /// warning for each, instead of refusing the scene.
    #[arg(long)]
    pub allow_missing: bool,
    #[command(flatten)]
    pub exr: ExrArgs,
}

/// What goes into the EXR besides the beauty image (docs/output.md).
#[derive(Clone, Debug, Default, clap::Args)]
pub struct ExrArgs {
    /// Data passes, comma-separated, or `all`: Z, P, N, Ng, albedo, objectId,
    /// materialId, coverage, reflect, refract.
    #[arg(long, value_name = "LIST", value_delimiter = ',', value_parser = parse_aov)]
    pub aov: Vec<Vec<Aov>>,
    /// Cryptomatte object and material layers (CryptoObject, CryptoMaterial).
    #[arg(long)]
    pub cryptomatte: bool,
    /// Spectral layers in the Fichet et al. 2021 layout (`S0.<λ>nm` channels).
    #[arg(long)]
    pub spectral: bool,
    /// Width of the spectral bins, 1 to 470 nm.
    #[arg(long, value_name = "NM", default_value_t = 10.0, value_parser = parse_bin)]
    pub spectral_bin: f64,
    /// Alpha: `auto` is coverage when the background is black, else 1; `coverage`
    /// is always coverage, and camera rays that miss then add no colour.
    #[arg(long, value_enum, default_value_t = AlphaMode::Auto)]
    pub alpha: AlphaMode,
    /// White adaptation from D65 to the output space's white.
    #[arg(long, value_enum, default_value_t = Adaptation::Bradford)]
    pub adapt: Adaptation,
    /// Half-float colour channels (depth, position and ids stay float32).
    #[arg(long)]
    pub half: bool,
    /// EXR compression: none by default, as every codec costs more than 5% of a
    /// short render; zip for files a third smaller.
    #[arg(long, value_enum, default_value_t = Codec::None)]
    pub compression: Codec,
    /// Write tiles of SIZE×SIZE pixels instead of scan lines.
    #[arg(long, value_name = "SIZE", value_parser = clap::value_parser!(u32).range(1..=65536))]
    pub tile: Option<u32>,
    /// Render only pixels x0..x1, y0..y1 (ends exclusive, from the top left) and write
    /// them as the data window of the whole image; `snell merge` joins crops.
    #[arg(long, value_name = "X0,Y0,X1,Y1", value_parser = parse_crop)]
    pub crop: Option<Window>,
    /// Write the image so far every SECONDS seconds (atomically, to the output path).
    #[arg(long, value_name = "SECONDS", value_parser = parse_checkpoint)]
    pub checkpoint: Option<f64>,
}

/// Alpha's meaning (`--alpha`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum AlphaMode {
    #[default]
    Auto,
    Coverage,
}

fn parse_aov(s: &str) -> Result<Vec<Aov>, String> {
    use clap::ValueEnum;
    if s == "all" {
        return Ok(Aov::ALL.to_vec());
    }
    Aov::from_str(s, false).map(|a| vec![a]).map_err(|_| {
        format!(
            "unknown pass `{s}`; expected all, Z, P, N, Ng, albedo, objectId, materialId, coverage, reflect or refract"
        )
    })
}

fn parse_bin(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && (1.0..=470.0).contains(&v) => Ok(v),
        _ => Err(format!("expected a bin width from 1 to 470 nm, found `{s}`")),
    }
}

fn parse_checkpoint(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.1 => Ok(v),
        _ => Err(format!("expected a number of seconds, at least 0.1, found `{s}`")),
    }
}

fn parse_crop(s: &str) -> Result<Window, String> {
    let v: Vec<&str> = s.split(',').collect();
    let n: Vec<u32> = v
        .iter()
        .map(|p| p.trim().parse::<u32>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("expected four whole numbers x0,y0,x1,y1, found `{s}`"))?;
    let [x0, y0, x1, y1] = n[..] else {
        return Err(format!("expected four whole numbers x0,y0,x1,y1, found `{s}`"));
    };
    if x0 >= x1 || y0 >= y1 {
        return Err(format!("the crop {s} is empty: x0 < x1 and y0 < y1 are needed"));
    }
    Ok(Window { x0, y0, x1, y1 })
}

impl RenderArgs {
    /// The scene file, given as the first argument or with `--in`.
    pub fn scene_path(&self) -> &Path {
        self.input
            .as_deref()
            .or(self.scene.as_deref())
            .unwrap_or(Path::new("scene"))
    }
}

/// The kinds of main output, by extension.
#[derive(Clone, Copy, Debug, PartialEq)]
enum OutputKind {
    Exr,
    Png,
    EightBit(image::ImageFormat),
}

fn output_kind(path: &Path) -> Option<OutputKind> {
    let ext = path.extension()?.to_str()?.to_ascii_lowercase();
    Some(match ext.as_str() {
        "exr" => OutputKind::Exr,
        "png" => OutputKind::Png,
        "bmp" => OutputKind::EightBit(image::ImageFormat::Bmp),
        "jpg" | "jpeg" => OutputKind::EightBit(image::ImageFormat::Jpeg),
        _ => return None,
    })
}

/// Render `args.scene`, or the given built-in scene text.
pub fn run(args: &RenderArgs, builtin: Option<&str>) -> Result<()> {
    interrupt::install();
    // Validate the flags before any work (clap has checked each one's range)
    let scene_path = args.scene_path();
    let output = match &args.output {
        Some(o) => o.clone(),
        None => PathBuf::from(scene_path.file_stem().unwrap_or("snell".as_ref())).with_extension("exr"),
    };
    let has_ext = |p: &Path, ext: &str| p.extension().is_some_and(|e| e.eq_ignore_ascii_case(ext));
    let Some(kind) = output_kind(&output) else {
        bail!(
            "output {} must end in .exr (or .png, .bmp, .jpg for an 8-bit image)",
            output.display()
        );
    };
    let e = &args.exr;
    if kind != OutputKind::Exr
        && (!e.aov.is_empty() || e.cryptomatte || e.spectral || e.crop.is_some() || e.checkpoint.is_some())
    {
        bail!(
            "--aov, --cryptomatte, --spectral, --crop and --checkpoint write EXR layers; {} is an 8-bit image: \
             give an .exr output",
            output.display()
        );
    }
    if let Some(png) = args.preview.as_ref().filter(|p| !has_ext(p, "png")) {
        bail!("--preview {} must end in .png", png.display());
    }

    // Read the scene and build the BVH
    let pre_start = Instant::now();
    let scene = match builtin {
        Some(text) => Scene::parse(text, scene_path, Path::new(".")),
        None => Scene::load_with(
            scene_path,
            &crate::scene::LoadOptions {
                allow_missing: args.allow_missing,
            },
        ),
    }
    .context("cannot load the scene")?;
    let settings = RenderSettings::for_scene(&args.options, &scene)?;
    let film_options = film_options(&args.exr, &settings)?;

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
    let need = image_bytes_with(
        &settings,
        args.film_json.is_some(),
        &film_options.layers,
        film_options.window,
    );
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
    let workers = crate::workers::workers(args.threads.map(|n| n as usize), stack, !args.no_pin)
        .context("cannot start worker threads")?;
    let pool = &workers.pool;
    let mut info = ImageInfo::new(&scene, &settings);
    info.alpha_is_coverage = film_options.transparent_background || scene.background.is_zero();
    info.colour_space = args.colour_space.unwrap_or_default();
    info.adapt = args.exr.adapt;
    info.half = args.exr.half;
    info.codec = args.exr.compression;
    info.tile = args.exr.tile;
    info.threads = args.threads.map(|n| n as usize);
    info.date = date();
    let rows = {
        let m = settings.filter.margin();
        let w = film_options
            .window
            .unwrap_or(Window::full(settings.width, settings.height));
        ((w.y1 + m).min(settings.height) - w.y0.saturating_sub(m)) as u64
    };
    let bar = progress_bar(rows, args.quiet);
    let log = ProgressLog::new(rows, args.quiet);
    let on_row = || {
        bar.inc(1);
        log.row();
    };
    let checkpoint_info = info.clone();
    let checkpoints = std::sync::atomic::AtomicU32::new(0);
    let checkpoint_write = |film: &Film| {
        let mut i = checkpoint_info.clone();
        i.checkpoint = Some(format!("{} of {} rows", log.done(), rows));
        let written = ExrWriter.write(film, &i, &output);
        if written.is_ok() {
            checkpoints.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        }
        match written {
            Ok(()) if !args.quiet => eprintln!("snell: checkpoint written to {}", output.display()),
            Ok(()) => {}
            Err(e) => eprintln!("warning: the checkpoint was not written: {e}"),
        }
    };
    let film_options = FilmOptions {
        checkpoint: args.exr.checkpoint.map(|s| {
            (
                std::time::Duration::from_secs_f64(s),
                &checkpoint_write as &(dyn Fn(&Film) + Sync),
            )
        }),
        ..film_options
    };
    let rendered = pool.install(|| render_film(&scene, &settings, &film_options, &on_row, &interrupt::requested));
    bar.finish_and_clear();
    let Some(rendered) = rendered else {
        let kept = if checkpoints.load(std::sync::atomic::Ordering::Relaxed) > 0 {
            format!("the render was stopped; {} holds its last checkpoint", output.display())
        } else {
            format!(
                "the render was stopped and nothing was written; {} is as it was",
                output.display()
            )
        };
        return Err(Interrupted { kept }.into());
    };

    // Write the image
    info.scene_weight = rendered.scene_weight;
    if std::env::var_os("SOURCE_DATE_EPOCH").is_none() {
        info.render_seconds = Some(rendered.trace_time.as_secs_f64());
    }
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
    match kind {
        OutputKind::Exr => write(&output, &ExrWriter)?,
        OutputKind::Png => write(&output, &PngWriter)?,
        OutputKind::EightBit(format) => write(&output, &crate::output::EightBitWriter(format))?,
    }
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
        threads: pool.current_num_threads(),
        pinned_cpus: workers.cpus.clone(),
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

/// The film's window and layers from the flags, checked against the image.
pub(crate) fn film_options(exr: &ExrArgs, settings: &RenderSettings) -> Result<FilmOptions<'static>> {
    let spd = settings.pixel_sampling == crate::settings::PixelSampling::Corners;
    let mut aovs: Vec<Aov> = exr.aov.iter().flatten().copied().collect();
    aovs.sort();
    aovs.dedup();
    if spd {
        for (on, flag) in [
            (!aovs.is_empty(), "--aov"),
            (exr.cryptomatte, "--cryptomatte"),
            (exr.spectral, "--spectral"),
            (exr.crop.is_some(), "--crop"),
            (exr.checkpoint.is_some(), "--checkpoint"),
            (exr.alpha == AlphaMode::Coverage, "--alpha coverage"),
        ] {
            if on {
                bail!("--spd writes the SPD's corner-averaged image only; it takes no {flag}");
            }
        }
    }
    if let Some(c) = exr.crop
        && (c.x1 > settings.width || c.y1 > settings.height)
    {
        bail!(
            "--crop {},{},{},{} reaches outside the {}x{} image; x1 and y1 may be at most {} and {}",
            c.x0,
            c.y0,
            c.x1,
            c.y1,
            settings.width,
            settings.height,
            settings.width,
            settings.height
        );
    }
    Ok(FilmOptions {
        window: exr.crop,
        layers: Layers {
            aovs,
            cryptomatte: exr.cryptomatte,
            spectral: exr.spectral.then(|| Bins::new(exr.spectral_bin)),
        },
        transparent_background: exr.alpha == AlphaMode::Coverage,
        checkpoint: None,
    })
}

/// The render's date for `capDate`: now, or `SOURCE_DATE_EPOCH` when it is set (the
/// reproducible-builds convention), so that a file's bytes can be reproduced.
fn date() -> Option<String> {
    let now = match std::env::var("SOURCE_DATE_EPOCH") {
        Ok(v) => std::time::UNIX_EPOCH + std::time::Duration::from_secs(v.trim().parse().ok()?),
        Err(_) => std::time::SystemTime::now(),
    };
    // 2026-12-16T10:45:00Z -> 2026:12:16 10:45:00
    let t = humantime::format_rfc3339_seconds(now).to_string();
    Some(format!("{} {}", t[..10].replace('-', ":"), &t[11..19]))
}

/// Progress for a log: without a terminal, a plain line on stderr at most every
/// [`LOG_EVERY`] (or `SNELL_PROGRESS_SECONDS`), with the rows done, the time so far
/// and an estimate of what is left.
struct ProgressLog {
    rows: u64,
    done: std::sync::atomic::AtomicU64,
    start: Instant,
    last: std::sync::Mutex<Instant>,
    every: std::time::Duration,
    on: bool,
}

const LOG_EVERY: std::time::Duration = std::time::Duration::from_secs(5);

impl ProgressLog {
    fn new(rows: u64, quiet: bool) -> ProgressLog {
        ProgressLog {
            rows,
            done: 0.into(),
            start: Instant::now(),
            last: std::sync::Mutex::new(Instant::now()),
            every: std::env::var("SNELL_PROGRESS_SECONDS")
                .ok()
                .and_then(|v| v.trim().parse::<f64>().ok())
                .filter(|s| s.is_finite() && *s >= 0.0)
                .map_or(LOG_EVERY, |s| std::time::Duration::from_secs_f64(s.min(86_400.0))),
            on: !quiet && !std::io::stderr().is_terminal(),
        }
    }
    fn done(&self) -> u64 {
        self.done.load(std::sync::atomic::Ordering::Relaxed)
    }
    fn row(&self) {
        let done = self.done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        if !self.on {
            return;
        }
        let Ok(mut last) = self.last.lock() else { return };
        if last.elapsed() < self.every {
            return;
        }
        *last = Instant::now();
        let secs = self.start.elapsed().as_secs_f64();
        let left = secs * (self.rows - done.min(self.rows)) as f64 / done.max(1) as f64;
        eprintln!(
            "snell: {done} of {} rows ({:.0}%), {secs:.0} s elapsed, about {left:.0} s left",
            self.rows,
            100.0 * done as f64 / self.rows.max(1) as f64
        );
    }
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

//! EXR output: file size, write time and error for each pixel type, compression and
//! block layout, on the default room scene at 640 × 480, spp 4 (a noisy render, as
//! real ones are), with every data pass and without. The write time is compared with
//! the render's own time, measured in the same run.
//!
//! A second table writes the five SPD scenes (from ../shared, when it is here),
//! rendered with `--spd` on the default threads, with each lossless codec: short
//! renders, where the write weighs most.
//!
//! Run: `cargo bench --bench exr` (add `-- --quick` for one write each). Prints two
//! Markdown tables; docs/output.md keeps the results with their date and machine.

use snell::colour::{ColourSpace, delta_e2000, xyz_from_rgb};
use snell::film::{Aov, Layers};
use snell::options::RenderOptions;
use snell::output::{Codec, ExrWriter, ImageInfo, ImageWriter, read_exr_rgba};
use snell::render::{FilmOptions, render_film};
use snell::scene::{DEFAULT_SCENE, Scene};
use snell::settings::RenderSettings;
use std::path::Path;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let runs = if quick { 1 } else { 5 };
    let scene = Scene::parse(DEFAULT_SCENE, Path::new("room.toml"), Path::new("data/scenes")).unwrap();
    let options = RenderOptions {
        width: Some(640),
        height: Some(480),
        spp: Some(4),
        ..Default::default()
    };
    let settings = RenderSettings::for_scene(&options, &scene).unwrap();
    let dir = tempfile::tempdir().unwrap();
    println!(
        "| layers | pixel type | compression | blocks | size (MB) | write (ms) | write / render | max rel. error | mean ΔE2000 |"
    );
    println!("|---|---|---|---|---:|---:|---:|---:|---:|");
    for (label, layers) in [
        ("RGBA", Layers::default()),
        (
            "RGBA + all passes",
            Layers {
                aovs: Aov::ALL.to_vec(),
                ..Default::default()
            },
        ),
    ] {
        let film_options = FilmOptions {
            layers,
            ..Default::default()
        };
        let start = Instant::now();
        let rendered = render_film(&scene, &settings, &film_options, &|| {}, &|| false).unwrap();
        let render_ms = start.elapsed().as_secs_f64() * 1e3;
        let reference = dir.path().join("reference.exr");
        let info = ImageInfo::new(&scene, &settings);
        ExrWriter.write(&rendered.film, &info, &reference).unwrap();
        let (_, _, exact) = read_exr_rgba(&reference).unwrap();
        let to_xyz = xyz_from_rgb(ColourSpace::LinearSrgb.chromaticities());
        let xyz = |p: &[f32; 4]| {
            let v = to_xyz * glam::DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64);
            [v.x, v.y, v.z]
        };
        let configs: Vec<(bool, Codec, Option<u32>)> = [false, true]
            .into_iter()
            .flat_map(|half| {
                [
                    Codec::None,
                    Codec::Rle,
                    Codec::Zips,
                    Codec::Zip,
                    Codec::Piz,
                    Codec::Pxr24,
                ]
                .into_iter()
                .map(move |c| (half, c, None))
            })
            .chain([(false, Codec::Zip, Some(64)), (true, Codec::Zip, Some(64))])
            .collect();
        for (half, codec, tile) in configs {
            let mut info = ImageInfo::new(&scene, &settings);
            info.half = half;
            info.codec = codec;
            info.tile = tile;
            let out = dir.path().join("out.exr");
            let times: Vec<f64> = (0..runs)
                .map(|_| {
                    let t = Instant::now();
                    ExrWriter.write(&rendered.film, &info, &out).unwrap();
                    t.elapsed().as_secs_f64() * 1e3
                })
                .collect();
            let size = std::fs::metadata(&out).unwrap().len() as f64 / 1e6;
            let (_, _, px) = read_exr_rgba(&out).unwrap();
            let (mut max_rel, mut de) = (0.0f64, 0.0f64);
            for (a, b) in exact.iter().zip(&px) {
                for c in 0..3 {
                    let scale = a[c].abs().max(1e-3) as f64;
                    max_rel = max_rel.max((a[c] - b[c]).abs() as f64 / scale);
                }
                de += delta_e2000(xyz(a), xyz(b));
            }
            let t = median(times);
            println!(
                "| {label} | {} | {codec:?} | {} | {size:.2} | {t:.1} | {:.1}% | {max_rel:.1e} | {:.4} |",
                if half { "half" } else { "float" },
                tile.map_or("scan lines".to_string(), |t| format!("{t}² tiles")),
                100.0 * t / render_ms,
                de / exact.len() as f64
            );
        }
        println!("| {label} | (render) | | | | {render_ms:.0} | | | |");
    }
    spd_table(runs, dir.path());
}

/// Each lossless codec on each SPD scene: write time against the render's.
fn spd_table(runs: usize, dir: &Path) {
    let spd = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/scenes/spd");
    if !spd.join("balls.nff").is_file() {
        eprintln!("SKIPPED the SPD table: ../shared/scenes/spd is not here");
        return;
    }
    println!();
    println!("| SPD scene | compression | size (MB) | write (ms) | render (ms) | write / render |");
    println!("|---|---|---:|---:|---:|---:|");
    for name in ["balls", "mount", "teapot", "tetra", "tree"] {
        let scene = Scene::load(&spd.join(format!("{name}.nff"))).unwrap();
        let options = RenderOptions {
            spd: true,
            ..Default::default()
        };
        let settings = RenderSettings::for_scene(&options, &scene).unwrap();
        let mut rendered = None;
        let render_ms = median(
            (0..runs.max(3))
                .map(|_| {
                    let start = Instant::now();
                    rendered = render_film(&scene, &settings, &FilmOptions::default(), &|| {}, &|| false);
                    start.elapsed().as_secs_f64() * 1e3
                })
                .collect(),
        );
        let rendered = rendered.unwrap();
        for codec in [Codec::None, Codec::Rle, Codec::Zips, Codec::Zip, Codec::Piz] {
            let mut info = ImageInfo::new(&scene, &settings);
            info.codec = codec;
            let out = dir.join("spd.exr");
            let t = median(
                (0..runs)
                    .map(|_| {
                        let t = Instant::now();
                        ExrWriter.write(&rendered.film, &info, &out).unwrap();
                        t.elapsed().as_secs_f64() * 1e3
                    })
                    .collect(),
            );
            let size = std::fs::metadata(&out).unwrap().len() as f64 / 1e6;
            println!(
                "| {name} | {codec:?} | {size:.2} | {t:.1} | {render_ms:.0} | {:.1}% |",
                100.0 * t / render_ms
            );
        }
    }
}

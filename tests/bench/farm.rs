//! The farm's numbers, on one machine: how much balanced strips shorten the slowest
//! tile against equal ones (the frame's time on a farm of that many nodes), what the
//! pre-pass costs, and the fixed costs the cost model of docs/farm.md needs (a tile's
//! start-up: load, BVH build, write; the merge's throughput).
//!
//! Run: `cargo bench --bench farm` (add `-- --quick` for fewer scenes). Prints
//! Markdown tables; docs/farm.md keeps the results with their date and machine.

use snell::farm::plan::{Tile, equal_strips, plan_strips};
use snell::farm::row_costs;
use snell::options::RenderOptions;
use snell::render::{FilmOptions, render_film};
use snell::scene::Scene;
use snell::settings::RenderSettings;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

/// Each tile's render time on one thread, the median of 3.
fn tile_times(scene: &Scene, settings: &RenderSettings, tiles: &[Tile]) -> Vec<f64> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    tiles
        .iter()
        .map(|t| {
            let options = FilmOptions {
                window: Some(t.window()),
                ..Default::default()
            };
            let mut runs: Vec<f64> = (0..3)
                .map(|_| {
                    let start = Instant::now();
                    pool.install(|| render_film(scene, settings, &options, &|| {}, &|| false).unwrap());
                    start.elapsed().as_secs_f64()
                })
                .collect();
            runs.sort_by(f64::total_cmp);
            runs[1]
        })
        .collect()
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes");
    let scenes: &[&str] = if quick {
        &["prism.toml"]
    } else {
        &["prism.toml", "room.toml", "gem.toml"]
    };
    println!(
        "| scene | tiles | pre-pass (s) | equal: slowest tile (s) | balanced: slowest tile (s) | mean tile (s) | gain | samples/s, 1 thread |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|");
    for name in scenes {
        let path = data.join(name);
        if !path.is_file() {
            continue;
        }
        let scene = Scene::load(&path).unwrap();
        let options = RenderOptions {
            width: Some(320),
            height: Some(240),
            spp: Some(8),
            ..Default::default()
        };
        let settings = RenderSettings::for_scene(&options, &scene).unwrap();
        let t = Instant::now();
        let costs = row_costs(&scene, &settings);
        let prepass = t.elapsed().as_secs_f64();
        for n in [4, 8] {
            let equal = tile_times(&scene, &settings, &equal_strips(&costs, settings.width, n));
            let balanced = tile_times(&scene, &settings, &plan_strips(&costs, settings.width, n));
            let max = |v: &[f64]| v.iter().cloned().fold(0.0, f64::max);
            let mean = balanced.iter().sum::<f64>() / n as f64;
            let samples = (settings.width * settings.height * settings.spp) as f64;
            println!(
                "| {name} | {n} | {prepass:.3} | {:.3} | {:.3} | {mean:.3} | {:.2}× | {:.0} |",
                max(&equal),
                max(&balanced),
                max(&equal) / max(&balanced),
                samples / balanced.iter().sum::<f64>()
            );
        }
    }

    // Fixed costs of a tile job: a one-row crop of a 4K frame through the CLI (process
    // start, scene load, BVH build, one row, EXR write), against the scene load alone.
    let snell = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/release/snell");
    let dir = tempfile::tempdir().unwrap();
    println!();
    println!("| what | time (s) |");
    println!("|---|---:|");
    for name in ["room.toml", "prism.toml"] {
        let path = data.join(name);
        let t = Instant::now();
        let _ = Scene::load(&path).unwrap();
        println!("| {name}: load and BVH build | {:.4} |", t.elapsed().as_secs_f64());
        let out = dir.path().join("row.exr");
        let t = Instant::now();
        let ok = Command::new(&snell)
            .args(["render", path.to_str().unwrap(), "-o", out.to_str().unwrap(), "-q"])
            .args([
                "--width",
                "3840",
                "--height",
                "2160",
                "--spp",
                "1",
                "--crop",
                "0,1000,3840,1001",
            ])
            .status()
            .is_ok_and(|s| s.success());
        if ok {
            println!(
                "| {name}: a one-row tile of a 4K frame, whole process | {:.3} |",
                t.elapsed().as_secs_f64()
            );
        }
    }
    // The merge's throughput: 8 strips of a 1920 × 1080 frame with every pass and Cryptomatte.
    let room = data.join("room.toml");
    let mut crops = Vec::new();
    for k in 0..8u32 {
        let out = dir.path().join(format!("c{k}.exr"));
        let crop = format!("0,{},1920,{}", k * 135, (k + 1) * 135);
        let ok = Command::new(&snell)
            .args(["render", room.to_str().unwrap(), "-o", out.to_str().unwrap(), "-q"])
            .args([
                "--width",
                "1920",
                "--height",
                "1080",
                "--spp",
                "1",
                "--aov",
                "all",
                "--cryptomatte",
            ])
            .args(["--crop", &crop])
            .status()
            .is_ok_and(|s| s.success());
        if !ok {
            return;
        }
        crops.push(out);
    }
    let bytes: u64 = crops.iter().map(|c| std::fs::metadata(c).unwrap().len()).sum();
    let merged = dir.path().join("merged.exr");
    let t = Instant::now();
    let ok = Command::new(&snell)
        .arg("merge")
        .args(&crops)
        .args(["-o", merged.to_str().unwrap()])
        .status()
        .is_ok_and(|s| s.success());
    let secs = t.elapsed().as_secs_f64();
    if ok {
        println!(
            "| merge of 8 strips of a 1920 × 1080 frame, every pass + Cryptomatte ({:.0} MB in, {:.0} MB out) | {secs:.3} |",
            bytes as f64 / 1e6,
            std::fs::metadata(&merged).unwrap().len() as f64 / 1e6
        );
    }
}

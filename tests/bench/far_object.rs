//! A far object must cost nothing: knot.toml against knot.toml with one unit sphere
//! added at z = −1e6 (docs/stability.md). Before per-box padding, that sphere padded
//! every box by 1e-5 of 1e6 and the trace went from 0.18 s to 97 s.
//!
//! Run: `cargo bench --bench far_object [-- RUNS]`. Renders both at 320 × 240, in
//! alternating pairs, and prints the median trace times and their ratio.

use snell::options::RenderOptions;
use snell::render::render;
use snell::scene::Scene;
use snell::settings::RenderSettings;
use std::path::Path;

fn main() {
    let runs: usize = std::env::args().filter_map(|a| a.parse().ok()).next().unwrap_or(9);
    let scenes = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes");
    let knot = std::fs::read_to_string(scenes.join("knot.toml")).unwrap();
    let far =
        format!("{knot}\n[[shapes]]\ntype = \"sphere\"\ncenter = [0, 0, -1e6]\nradius = 1\nmaterial = \"floor\"\n");
    let time = |text: &str| {
        let scene = Scene::parse(text, Path::new("knot.toml"), &scenes).unwrap();
        let o = RenderOptions {
            width: Some(320),
            height: Some(240),
            ..Default::default()
        };
        let s = RenderSettings::for_scene(&o, &scene).unwrap();
        let r = render(&scene, &s, &|| {});
        (
            r.trace_time.as_secs_f64(),
            r.counts.prim_tests as f64 / r.counts.total() as f64,
        )
    };
    let (mut a, mut b) = (Vec::new(), Vec::new());
    let (mut pa, mut pb) = (0.0, 0.0);
    for _ in 0..runs {
        let (t, p) = time(&knot);
        a.push(t);
        pa = p;
        let (t, p) = time(&far);
        b.push(t);
        pb = p;
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (ma, mb) = (median(&mut a), median(&mut b));
    println!("knot.toml: trace {ma:.4} s, {pa:.2} primitive tests per ray");
    println!("with a far sphere: trace {mb:.4} s, {pb:.2} primitive tests per ray");
    println!("ratio {:.3} (median of {runs} alternating runs)", mb / ma);
}

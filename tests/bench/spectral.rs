//! Error per unit time of the three wavelength-sampling modes, for choosing the default
//! packet size and mode (docs/spectral-sampling.md).
//!
//! Each scene is rendered at 160 × 120 by stratified and quadrature sampling with
//! 4 to 32 wavelengths and 1 to 16 spp; the error is the mean CIEDE2000 against a
//! reference render (stratified, 32 wavelengths, 1024 spp: 32,768 wavelength samples
//! per pixel). Run: `cargo bench --bench spectral`; prints CSV on stdout.

use snell::colour::delta_e2000;
use snell::options::RenderOptions;
use snell::render::render;
use snell::scene::Scene;
use snell::settings::RenderSettings;
use snell::spectrum::WavelengthSampling;
use std::path::Path;

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes");
    let room = std::fs::read_to_string(data.join("room.toml")).unwrap();
    // The same room under a spiky fluorescent light: the hard case for quadrature.
    let fluorescent = room.replace(
        "intensity = { rgb = [1, 1, 1], scale = 5 }",
        "intensity = { illuminant = \"F11\", scale = 6 }",
    );
    assert_ne!(room, fluorescent);
    let scenes = [
        ("room (D65-like light)", room),
        ("room under F11", fluorescent),
        (
            "prism (N-SF11)",
            std::fs::read_to_string(data.join("prism.toml")).unwrap(),
        ),
    ];
    let (w, h) = (160, 120);
    let ref_spp = if quick { 64 } else { 1024 };
    println!("scene,mode,wavelengths,spp,seconds,mean_de2000,p95_de2000");
    for (name, text) in &scenes {
        let scene = Scene::parse(text, Path::new("bench.toml"), &data).unwrap();
        let run = |mode, n: u32, spp: u32, seed: u64| {
            let o = RenderOptions {
                width: Some(w),
                height: Some(h),
                spp: Some(spp),
                wavelengths: Some(n),
                wavelength_sampling: Some(mode),
                seed: Some(seed),
                ..Default::default()
            };
            let s = RenderSettings::for_scene(&o, &scene).unwrap();
            render(&scene, &s, &|| {})
        };
        let reference = run(WavelengthSampling::Stratified, 32, ref_spp, 999);
        for mode in [
            WavelengthSampling::Scene,
            WavelengthSampling::Stratified,
            WavelengthSampling::Quadrature,
        ] {
            for n in [4u32, 8, 16, 32] {
                for spp in [1u32, 4, 16] {
                    let mut times = Vec::new();
                    let mut r = None;
                    for _ in 0..3 {
                        let x = run(mode, n, spp, 1);
                        times.push(x.trace_time.as_secs_f64());
                        r = Some(x);
                    }
                    times.sort_by(f64::total_cmp);
                    let r = r.unwrap();
                    let mut de: Vec<f64> = r
                        .film
                        .xyz
                        .iter()
                        .zip(&reference.film.xyz)
                        .map(|(a, b)| delta_e2000(*a, *b))
                        .collect();
                    let mean = de.iter().sum::<f64>() / de.len() as f64;
                    de.sort_by(f64::total_cmp);
                    let p95 = de[de.len() * 95 / 100];
                    println!("{name},{mode:?},{n},{spp},{:.4},{mean:.4},{p95:.4}", times[1]);
                }
            }
        }
    }
}

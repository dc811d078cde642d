//! Time against error of the three dispersion strategies (docs/dispersion.md).
//!
//! For each dispersive example scene, at 160 × 120 and 4 samples per pixel:
//! - a 1 nm reference: at exactly the pixel positions the renderer uses, every
//!   wavelength from 360 to 830 nm at 1 nm (471, trapezoid weights), always split;
//! - renders with adaptive splitting (the default tolerance, half a pixel's angle),
//!   always-split and hero termination, at the default 16 stratified wavelengths, at
//!   4 and 16 spp;
//! - the same scene with every index replaced by its constant n_d: the time the
//!   scene would take with no dispersion.
//!
//! The error is CIEDE2000 per pixel against the reference (the 16 spp renders against
//! a 16 spp reference). Each strategy's renders alternate with the constant-index
//! scene's, 7 pairs: the time is the median, the ratio the median of the 7 ratios. Run:
//! `cargo bench --bench dispersion [-- --quick]`; prints CSV on stdout. For sweeps:
//! `SNELL_SPP=4,16` (the sample counts), `SNELL_TOL=0.3,0.6` (adaptive tolerances in
//! degrees, one row each), `SNELL_WL=16` (wavelengths per packet).

use rayon::prelude::*;
use snell::colour::delta_e2000;
use snell::integrator::{Integrator, RayCounts};
use snell::ior::{Ior, LAMBDA_D};
use snell::options::{Dispersion, RenderOptions};
use snell::render::render;
use snell::sampler::{SampleRng, strata};
use snell::scene::Scene;
use snell::settings::RenderSettings;
use snell::spectrum::{Wavelengths, cie_y_integral, cmf_at};
use std::path::Path;

/// Alternating pairs of timed renders per strategy.
const RUNS: usize = 7;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

const W: u32 = 160;
const H: u32 = 120;

fn overrides(spp: u32, dispersion: Dispersion) -> RenderOptions {
    RenderOptions {
        width: Some(W),
        height: Some(H),
        spp: Some(spp),
        dispersion: Some(dispersion),
        seed: Some(7),
        wavelengths: std::env::var("SNELL_WL").ok().and_then(|v| v.parse().ok()),
        ..Default::default()
    }
}

/// The 1 nm reference at the renderer's own pixel sample positions.
fn reference(scene: &Scene, spp: u32) -> Vec<[f64; 3]> {
    let set = RenderSettings::for_scene(&overrides(spp, Dispersion::Split), scene).unwrap();
    let integrator = Integrator::new(scene, &set);
    let camera = scene.camera.with_resolution(W, H);
    let norm = 1.0 / cie_y_integral();
    let lambdas: Vec<f32> = (360..=830).map(|l| l as f32).collect();
    let packets: Vec<Wavelengths> = lambdas
        .chunks(32)
        .map(|chunk| {
            Wavelengths::new(chunk, |_, l| {
                let end = l == 360.0 || l == 830.0;
                cmf_at(l).map(|c| (c * norm * if end { 0.5 } else { 1.0 }) as f32)
            })
        })
        .collect();
    let (nx, ny) = strata(spp);
    (0..H)
        .into_par_iter()
        .flat_map_iter(|y| {
            let mut row = Vec::with_capacity(W as usize);
            for x in 0..W {
                let pixel = y as u64 * W as u64 + x as u64;
                let mut sum = [0.0f64; 3];
                for s in 0..spp {
                    // The same draws, in the same order, as render::render.
                    let mut rng = SampleRng::new(set.seed, pixel, s as u64);
                    let (sx, sy) = (s % nx, s / nx);
                    let fx = x as f32 + (sx as f32 + rng.uniform()) / nx as f32;
                    let fy = y as f32 + (sy as f32 + rng.uniform()) / ny as f32;
                    let ray = camera.ray(fx, fy);
                    for wl in &packets {
                        let (l, _) = integrator.camera_ray(&ray, wl, &mut RayCounts::default());
                        let xyz = wl.to_xyz(&l);
                        for c in 0..3 {
                            sum[c] += xyz[c];
                        }
                    }
                }
                row.push(sum.map(|v| v / spp as f64));
            }
            row
        })
        .collect()
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes");
    let scenes = if quick {
        vec!["prism"]
    } else {
        vec!["prism", "gem", "checker_sphere"]
    };
    println!("scene,strategy,spp,seconds,refraction_rays,splits,mean_de2000,p95_de2000,time_vs_constant_ior");
    for name in scenes {
        let scene = Scene::load(&data.join(format!("{name}.toml"))).unwrap();
        let mut constant = Scene::load(&data.join(format!("{name}.toml"))).unwrap();
        for m in &mut constant.materials {
            m.ior = Ior::Constant(m.ior.eval_f64(LAMBDA_D) as f32);
        }
        // Renders of the dispersive scene alternate with renders of the constant-index
        // one, so that both see the same machine; the ratio is the median of the
        // ratios of each pair, the time the median time.
        let time = |o: &RenderOptions| {
            let set = RenderSettings::for_scene(o, &scene).unwrap();
            let mut c = o.clone();
            c.dispersion = Some(Dispersion::Adaptive);
            let set_c = RenderSettings::for_scene(&c, &constant).unwrap();
            let mut last = None;
            let (mut times, mut ratios) = (Vec::new(), Vec::new());
            for _ in 0..RUNS {
                let tc = render(&constant, &set_c, &|| {}).trace_time.as_secs_f64();
                let r = render(&scene, &set, &|| {});
                let t = r.trace_time.as_secs_f64();
                times.push(t);
                ratios.push(t / tc);
                last = Some(r);
            }
            (median(times), median(ratios), last.unwrap())
        };
        let spps: Vec<u32> =
            std::env::var("SNELL_SPP").map_or(vec![4, 16], |v| v.split(',').filter_map(|x| x.parse().ok()).collect());
        for spp in spps {
            let reference = reference(&scene, spp);
            let tols: Vec<Option<f64>> = match std::env::var("SNELL_TOL") {
                Ok(v) => v.split(',').map(|x| x.parse().ok()).collect(),
                Err(_) => vec![None],
            };
            let mut runs: Vec<(Dispersion, Option<f64>)> = tols.iter().map(|t| (Dispersion::Adaptive, *t)).collect();
            runs.push((Dispersion::Split, None));
            runs.push((Dispersion::Hero, None));
            for (strategy, tol) in runs {
                let mut o = overrides(spp, strategy);
                o.dispersion_tolerance = tol;
                let (t, ratio, r) = time(&o);
                let mut de: Vec<f64> = r
                    .film
                    .xyz
                    .iter()
                    .zip(&reference)
                    .map(|(a, b)| delta_e2000(*a, *b))
                    .collect();
                let mean = de.iter().sum::<f64>() / de.len() as f64;
                de.sort_by(f64::total_cmp);
                let p95 = de[de.len() * 95 / 100];
                println!(
                    "{name},{}{},{spp},{t:.4},{},{},{mean:.4},{p95:.4},{:.2}",
                    format!("{strategy:?}").to_lowercase(),
                    tol.map_or(String::new(), |t| format!(" {t}°")),
                    r.counts.refraction,
                    r.counts.splits,
                    ratio
                );
            }
        }
    }
}

//! What the lane width saves: the same camera samples traced with spectra 4, 8, 16
//! and 32 lanes wide (the packet's own size, so the radiance is the same bits at
//! every width), and, for the depth-1 scenes, the same geometric queries alone (the
//! camera ray's closest hit and one shadow ray per light the hit faces), so that
//! the time left over, the spectral part and the rest of the shading, can be compared.
//!
//! Run: `cargo bench --bench lanes` (add `-- --quick` for one run each). Prints a
//! Markdown table; docs/benchmarks.md keeps the results with their date and machine.

use snell::geometry::{Ray, spawn_origin};
use snell::integrator::{Integrator, RayCounts};
use snell::options::RenderOptions;
use snell::sampler::SampleRng;
use snell::scene::Scene;
use snell::settings::RenderSettings;
use std::path::Path;
use std::time::Instant;

const W: u32 = 320;
const H: u32 = 240;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The sphere on a plane of the render bench, lit by `lights` point lights.
fn sphere_scene(lights: usize) -> String {
    let mut s = String::from(
        r#"
        [camera]
        position = [0, 1.5, 5]
        look_at = [0, 0.5, 0]
        fov = 45
        [materials.red]
        diffuse = { rgb = [0.8, 0.2, 0.1] }
        specular = { rgb = [0.3, 0.3, 0.2] }
        exponent = 20
        [materials.grey]
        diffuse = { rgb = [0.5, 0.6, 0.55] }
        [[shapes]]
        type = "sphere"
        center = [0, 1, 0]
        radius = 1
        material = "red"
        [[shapes]]
        type = "quad"
        vertices = [[-20, 0, -20], [-20, 0, 20], [20, 0, 20], [20, 0, -20]]
        material = "grey"
        "#,
    );
    for k in 0..lights {
        let a = k as f32 * 1.7;
        s += &format!(
            "[[lights]]\ntype = \"point\"\nposition = [{}, 5, {}]\nintensity = {{ illuminant = \"D65\", scale = {} }}\n",
            4.0 * a.cos(),
            4.0 * a.sin(),
            40.0 / lights as f32
        );
    }
    s
}

/// Every camera sample of the image through spectra `N` lanes wide; returns the
/// seconds and the sum of the samples' XYZ (the same bits at every width).
fn shade_pass<const N: usize>(scene: &Scene, int: &Integrator) -> (f64, [f64; 3]) {
    let camera = scene.camera.with_resolution(W, H);
    let mut sum = [0.0f64; 3];
    let mut counts = RayCounts::default();
    let start = Instant::now();
    for y in 0..H {
        for x in 0..W {
            let mut rng = SampleRng::new(0, (y * W + x) as u64, 0);
            let wl = int.wavelengths().sample(rng.uniform());
            let ray = camera.ray(x as f32 + 0.5, y as f32 + 0.5);
            let s = int.pixel_sample_in::<N>(&ray, wl, &mut rng, None, &mut counts, &mut Default::default());
            let xyz = wl.to_xyz(&s.l);
            for c in 0..3 {
                sum[c] += xyz[c];
            }
        }
    }
    (start.elapsed().as_secs_f64(), sum)
}

/// The geometric queries of a depth-1 render of point lights alone: each camera
/// ray's closest hit and a shadow ray to each light the hit faces. Returns the
/// seconds and the number of shadow rays that reached their light.
fn geometry_pass(scene: &Scene, int: &Integrator) -> (f64, u64) {
    let camera = scene.camera.with_resolution(W, H);
    let mut reached = 0u64;
    let mut counts = RayCounts::default();
    let start = Instant::now();
    for y in 0..H {
        for x in 0..W {
            // The same generator draws as a sample, so the work around them matches.
            let mut rng = SampleRng::new(0, (y * W + x) as u64, 0);
            let _ = int.wavelengths().sample(rng.uniform());
            let ray: Ray = camera.ray(x as f32 + 0.5, y as f32 + 0.5);
            let Some(hit) = scene.accel.closest_hit_counted(&ray, f32::INFINITY, &mut counts) else {
                continue;
            };
            let front = ray.d.dot(hit.ng) < 0.0;
            let (ng, ns) = if front { (hit.ng, hit.ns) } else { (-hit.ng, -hit.ns) };
            for light in &scene.lights {
                let Some(inc) = light.incident(hit.p) else { continue };
                if ns.dot(inc.wi) <= 0.0 || ng.dot(inc.wi) <= 0.0 {
                    continue;
                }
                let origin = spawn_origin(hit.p, hit.p_error, ng, inc.wi);
                let tmax = inc.distance * (1.0 - 1e-4);
                let open = scene
                    .accel
                    .shadow(&Ray::new(origin, inc.wi), tmax, &mut counts, |_, _| {
                        snell::accel::Crossing::Stop
                    });
                reached += open as u64;
            }
        }
    }
    (start.elapsed().as_secs_f64(), reached)
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let runs = if quick { 1 } else { 7 };
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes");
    let load = |text: &str| Scene::parse(text, Path::new("bench.toml"), &data).unwrap();
    let read = |name: &str| std::fs::read_to_string(data.join(name)).unwrap();
    // (name, scene, depth, whether the geometry pass reproduces its queries)
    let cases = [
        ("sphere on a plane, 1 light, depth 1", load(&sphere_scene(1)), 1, true),
        ("sphere on a plane, 4 lights, depth 1", load(&sphere_scene(4)), 1, true),
        ("room (example), depth 5", load(&read("room.toml")), 5, false),
        ("prism (dispersive), depth 5", load(&read("prism.toml")), 5, false),
    ];
    println!(
        "| scene | wavelengths | µs per sample at 4 / 8 / 16 / 32 lanes | geometry alone | rest at its width / at 32 |"
    );
    println!("|---|---:|---|---:|---:|");
    for (name, scene, depth, geometric) in &cases {
        for n in [4u32, 8, 16] {
            let o = RenderOptions {
                wavelengths: Some(n),
                max_depth: Some(*depth),
                light_samples: Some(4),
                ..Default::default()
            };
            let settings = RenderSettings::for_scene(&o, scene).unwrap();
            let int = Integrator::new(scene, &settings);
            let mut times: [Vec<f64>; 4] = Default::default();
            let mut geometry = Vec::new();
            for _ in 0..runs {
                let passes = [
                    shade_pass::<4>(scene, &int),
                    shade_pass::<8>(scene, &int),
                    shade_pass::<16>(scene, &int),
                    shade_pass::<32>(scene, &int),
                ];
                let own = int.lanes().trailing_zeros() as usize - 2;
                for (k, (t, sum)) in passes.iter().enumerate() {
                    // A width narrower than the packet drops lanes: not a valid render.
                    if k >= own {
                        assert_eq!(
                            sum.map(f64::to_bits),
                            passes[3].1.map(f64::to_bits),
                            "{name}: widths disagree"
                        );
                        times[k].push(*t);
                    }
                }
                if *geometric {
                    geometry.push(geometry_pass(scene, &int).0);
                }
            }
            let samples = (W * H) as f64;
            let us = |v: &Vec<f64>| {
                if v.is_empty() {
                    None
                } else {
                    Some(median(v.clone()) / samples * 1e6)
                }
            };
            let cells: Vec<String> = times
                .iter()
                .map(|v| us(v).map_or("–".into(), |t| format!("{t:.3}")))
                .collect();
            let own = us(&times[int.lanes().trailing_zeros() as usize - 2]).unwrap();
            let wide = us(&times[3]).unwrap();
            let (geo, rest) = match us(&geometry) {
                Some(g) => (format!("{g:.3}"), format!("{:.2}", (own - g) / (wide - g))),
                None => ("–".into(), format!("{:.2} (whole sample)", own / wide)),
            };
            println!("| {name} | {n} | {} | {geo} | {rest} |", cells.join(" / "));
        }
    }
}

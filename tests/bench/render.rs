//! Render benchmarks: rays per second on the default scene, a simple primary-ray
//! scene and a 100,000-triangle mesh, with 1 and 2 threads, and how the time splits
//! between finding hits and shading them.
//!
//! Run: `cargo bench --bench render` (add `-- --quick` for one run each). Prints a
//! Markdown table; docs/benchmarks.md keeps the results with their date and machine.

use snell::geometry::Ray;
use snell::options::RenderOptions;
use snell::render::render;
use snell::scene::{DEFAULT_SCENE, Scene};
use snell::settings::RenderSettings;
use std::path::Path;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// A 224 × 224 height field of 100,352 triangles, as OBJ text.
fn bumpy_mesh_obj() -> String {
    let n = 224;
    let mut s = String::new();
    for j in 0..=n {
        for i in 0..=n {
            let (x, z) = (i as f32 / n as f32 * 4.0 - 2.0, j as f32 / n as f32 * 4.0 - 2.0);
            let y = 0.15 * (3.0 * x).sin() * (2.0 * z).cos();
            s += &format!("v {x} {y} {z}\n");
        }
    }
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i + 1;
            let (b, c, d) = (a + 1, a + n + 2, a + n + 1);
            s += &format!("f {a} {d} {c}\nf {a} {c} {b}\n");
        }
    }
    s
}

struct Case {
    name: &'static str,
    scene: Scene,
    overrides: RenderOptions,
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let runs = if quick { 1 } else { 5 };
    let dir = std::env::temp_dir().join(format!("snell-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("bumps.obj"), bumpy_mesh_obj()).unwrap();
    let mesh_scene = format!(
        r#"
        [camera]
        position = [0, 2.5, 3.5]
        look_at = [0, 0, 0]
        fov = 45
        resolution = [640, 480]
        [materials.m]
        diffuse = {{ rgb = [0.6, 0.5, 0.3] }}
        specular = 0.2
        exponent = 30
        [[lights]]
        type = "point"
        position = [2, 4, 2]
        intensity = {{ illuminant = "D65", scale = 20 }}
        [[shapes]]
        type = "mesh"
        file = "{}"
        material = "m"
        "#,
        dir.join("bumps.obj").display()
    );
    let sphere_scene = r#"
        [camera]
        position = [0, 1.5, 5]
        look_at = [0, 0.5, 0]
        fov = 45
        resolution = [640, 480]
        [materials.red]
        diffuse = { rgb = [0.8, 0.2, 0.1] }
        [materials.grey]
        diffuse = 0.6
        [[lights]]
        type = "point"
        position = [3, 5, 4]
        intensity = { illuminant = "D65", scale = 40 }
        [[shapes]]
        type = "sphere"
        center = [0, 1, 0]
        radius = 1
        material = "red"
        [[shapes]]
        type = "quad"
        vertices = [[-20, 0, -20], [-20, 0, 20], [20, 0, 20], [20, 0, -20]]
        material = "grey"
        "#;
    let here = Path::new(".");
    let load = |text: &str| Scene::parse(text, Path::new("bench.toml"), here).unwrap();
    let cases = [
        Case {
            name: "default scene (room, spp 4, depth 5)",
            scene: load(DEFAULT_SCENE),
            overrides: RenderOptions::default(),
        },
        Case {
            name: "simple: room, depth 1 (camera + shadow rays)",
            scene: load(DEFAULT_SCENE),
            overrides: RenderOptions {
                max_depth: Some(1),
                ..Default::default()
            },
        },
        Case {
            name: "simple, 16 wavelengths",
            scene: load(DEFAULT_SCENE),
            overrides: RenderOptions {
                max_depth: Some(1),
                wavelengths: Some(16),
                ..Default::default()
            },
        },
        Case {
            name: "sphere on a plane, 1 light, spp 4",
            scene: load(sphere_scene),
            overrides: RenderOptions {
                spp: Some(4),
                ..Default::default()
            },
        },
        Case {
            name: "sphere on a plane, 16 wavelengths",
            scene: load(sphere_scene),
            overrides: RenderOptions {
                spp: Some(4),
                wavelengths: Some(16),
                ..Default::default()
            },
        },
        Case {
            name: "100,352-triangle mesh, spp 4",
            scene: load(&mesh_scene),
            overrides: RenderOptions {
                spp: Some(4),
                ..Default::default()
            },
        },
    ];
    println!("| scene | threads | rays/s (all) | camera rays/s | hits only: camera rays/s | shading share |");
    println!("|---|---|---|---|---|---|");
    for case in &cases {
        let settings = RenderSettings::for_scene(&case.overrides, &case.scene).unwrap();
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let mut all = Vec::new();
            let mut camera = Vec::new();
            let mut hits_only = Vec::new();
            for _ in 0..runs {
                let r = pool.install(|| render(&case.scene, &settings, &|| {}));
                let secs = r.trace_time.as_secs_f64();
                all.push(r.counts.total() as f64 / secs);
                camera.push(r.counts.camera as f64 / secs);
                hits_only.push(pool.install(|| camera_hits_per_second(&case.scene, &settings)));
            }
            let (all, camera, hits) = (median(all), median(camera), median(hits_only));
            println!(
                "| {} | {threads} | {:.2} M | {:.2} M | {:.2} M | {:.0}% |",
                case.name,
                all / 1e6,
                camera / 1e6,
                hits / 1e6,
                100.0 * (1.0 - camera / hits)
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The same camera rays as a render, but only the closest-hit query: traversal and
/// primitive tests, no shading, no shadow rays.
fn camera_hits_per_second(scene: &Scene, s: &RenderSettings) -> f64 {
    use rayon::prelude::*;
    let camera = scene.camera.with_resolution(s.width, s.height);
    let (nx, ny) = snell::sampler::strata(s.spp);
    let start = Instant::now();
    let hits: u64 = (0..s.height)
        .into_par_iter()
        .map(|y| {
            let mut hits = 0u64;
            for x in 0..s.width {
                for k in 0..s.spp {
                    let fx = x as f32 + ((k % nx) as f32 + 0.5) / nx as f32;
                    let fy = y as f32 + ((k / nx) as f32 + 0.5) / ny as f32;
                    let ray: Ray = camera.ray(fx, fy);
                    hits += scene.accel.closest_hit(&ray, f32::INFINITY).is_some() as u64;
                }
            }
            hits
        })
        .sum();
    std::hint::black_box(hits);
    let rays = s.width as f64 * s.height as f64 * s.spp as f64;
    rays / start.elapsed().as_secs_f64()
}

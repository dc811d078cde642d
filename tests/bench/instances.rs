//! Instances against flattened geometry: BVH build time, resident memory and the
//! time to trace one ray per pixel of a 320 × 240 view, for N copies of a
//! 10,000-triangle mesh on a grid, N from 1 to 10,000 (flattened up to 100 copies,
//! one million triangles; 10,000 flattened copies would need over 10 GB).
//!
//! `cargo bench --bench instances`: a table; docs/scene-format.md (instances) quotes it.

use glam::{DAffine3, DVec3, Vec3A};
use snell::accel::{Accel, Instance};
use snell::geometry::{Geometry, ObjectSpace, Primitive, Ray};
use std::sync::Arc;
use std::time::Instant;

/// A 100 × 50 grid of quads over [0, 1]², wavy: 10,000 triangles.
fn mesh(at: DVec3, g: &mut Geometry) {
    let p = |i: usize, j: usize| {
        let (x, z) = (i as f64 / 100.0, j as f64 / 50.0);
        (DVec3::new(x, 0.1 * (x * 20.0).sin() * (z * 13.0).cos(), z) + at).as_vec3a()
    };
    for j in 0..50 {
        for i in 0..100 {
            g.add_triangle([p(i, j), p(i + 1, j + 1), p(i + 1, j)], 0, None)
                .unwrap();
            g.add_triangle([p(i, j), p(i, j + 1), p(i + 1, j + 1)], 0, None)
                .unwrap();
        }
    }
}

fn resident_bytes() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").unwrap_or_default();
    statm
        .split_whitespace()
        .nth(1)
        .and_then(|p| p.parse::<u64>().ok())
        .unwrap_or(0)
        * 4096
}

fn place(k: usize) -> DVec3 {
    let side = (k as f64).sqrt().ceil().max(1.0) as usize;
    DVec3::new((k % side) as f64 * 1.1, 0.0, (k / side) as f64 * 1.1)
}

fn trace(a: &Accel, n: usize) -> (f64, usize) {
    let side = (n as f64).sqrt().ceil().max(1.0) as f32 * 1.1;
    let eye = Vec3A::new(side * 0.5, side * 0.6 + 1.0, side * 1.3 + 1.0);
    let target = Vec3A::new(side * 0.5, 0.0, side * 0.5);
    let start = Instant::now();
    let mut hits = 0;
    for y in 0..240 {
        for x in 0..320 {
            let t = target + Vec3A::new((x as f32 / 320.0 - 0.5) * side, 0.0, (y as f32 / 240.0 - 0.5) * side);
            let r = Ray::new(eye, (t - eye).normalize());
            hits += a.closest_hit(&r, f32::INFINITY).is_some() as usize;
        }
    }
    (start.elapsed().as_secs_f64(), hits)
}

/// One configuration, in this process (fresh, so that resident memory counts only it).
fn one(n: usize, instanced: bool) {
    let before = resident_bytes();
    let start = Instant::now();
    let a = if instanced {
        let mut g = Geometry::default();
        mesh(DVec3::ZERO, &mut g);
        let bottom = Arc::new(Accel::build(g));
        let mut top = Geometry::default();
        for k in 0..n {
            let space = ObjectSpace::new(DAffine3::from_translation(place(k))).unwrap();
            top.prims.push(Primitive::Instance(Box::new(
                Instance::new(bottom.clone(), space).unwrap(),
            )));
        }
        Accel::build(top)
    } else {
        let mut g = Geometry::default();
        for k in 0..n {
            mesh(place(k), &mut g);
        }
        Accel::build(g)
    };
    let build = start.elapsed().as_secs_f64();
    let mem = resident_bytes().saturating_sub(before) as f64 / 1e6;
    let (t, hits) = trace(&a, n);
    let kind = if instanced { "instanced" } else { "flattened" };
    println!(
        "| {n} | {} | {kind} | {build:.3} | {mem:.1} | {t:.3} | {hits} |",
        n * 10_000
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let [_, flag, n, kind] = &args[..]
        && flag == "--one"
    {
        one(n.parse().unwrap(), kind == "instanced");
        return;
    }
    println!("| copies | triangles | kind | build (s) | memory (MB) | trace 320×240 (s) | hits |");
    println!("|---:|---:|---|---:|---:|---:|---:|");
    let me = std::env::current_exe().unwrap();
    for n in [1usize, 10, 100, 1000, 10_000] {
        let kinds: &[&str] = if n <= 100 {
            &["instanced", "flattened"]
        } else {
            &["instanced"]
        };
        for kind in kinds {
            let o = std::process::Command::new(&me)
                .args(["--one", &n.to_string(), kind])
                .output()
                .unwrap();
            print!("{}", String::from_utf8_lossy(&o.stdout));
        }
    }
}

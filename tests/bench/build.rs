//! BVH build time on degenerate layouts (docs/reliability.md): equally spaced
//! primitives in a line, a fence of quads, a grid, against the same number jittered.
//! obvhs's PLOC builder was quadratic on the first three (200,000 spheres in a line:
//! 232 s); snell breaks its cost ties (src/accel/mod.rs, TIE_BREAK).
//!
//! `cargo bench --bench build`: the median of 3 builds of each, in seconds, and
//! whether the 200,000-sphere line builds in under 1 s.

use glam::Vec3A;
use snell::accel::Accel;
use snell::geometry::{Geometry, Primitive, Sphere, Transform};
use std::time::Instant;

fn spheres(centres: impl Iterator<Item = Vec3A>) -> Geometry {
    let mut g = Geometry::default();
    for c in centres {
        g.prims
            .push(Primitive::Sphere(Sphere::new(c, 0.4, 0, &Transform::IDENTITY)));
    }
    g
}

fn quads_fence(n: usize) -> Geometry {
    let mut g = Geometry::default();
    for i in 0..n {
        let x = i as f32;
        let p = [
            Vec3A::new(x, 0.0, 0.0),
            Vec3A::new(x + 1.0, 0.0, 0.0),
            Vec3A::new(x + 1.0, 1.0, 0.0),
            Vec3A::new(x, 1.0, 0.0),
        ];
        g.add_triangle([p[0], p[1], p[2]], 0, None).unwrap();
        g.add_triangle([p[0], p[2], p[3]], 0, None).unwrap();
    }
    g
}

fn jitter(i: usize) -> f32 {
    snell::sampler::unit_hash(i as u64 ^ 0xabcdef) - 0.5
}

fn median_seconds(make: &dyn Fn() -> Geometry) -> f64 {
    let mut t: Vec<f64> = (0..3)
        .map(|_| {
            let g = make();
            let start = Instant::now();
            let accel = Accel::build(g);
            let s = start.elapsed().as_secs_f64();
            assert!(accel.primitive_count() > 0);
            s
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[1]
}

fn main() {
    let n = 200_000;
    type Layout = Box<dyn Fn() -> Geometry>;
    let cases: [(&str, Layout); 5] = [
        (
            "200,000 spheres in a line",
            Box::new(move || spheres((0..n).map(|i| Vec3A::new(i as f32, 0.0, 0.0)))),
        ),
        (
            "200,000 spheres in a line, jittered",
            Box::new(move || spheres((0..n).map(|i| Vec3A::new(i as f32 + 0.3 * jitter(i), 0.3 * jitter(i + n), 0.0)))),
        ),
        (
            "202,500 spheres on a 450 x 450 grid",
            Box::new(|| spheres((0..450 * 450).map(|i| Vec3A::new((i % 450) as f32, (i / 450) as f32, 0.0)))),
        ),
        ("10,000 touching quads in a fence", Box::new(|| quads_fence(10_000))),
        ("100,000 touching quads in a fence", Box::new(|| quads_fence(100_000))),
    ];
    let mut line = 0.0;
    println!("{:<40} {:>10}", "layout", "build s");
    for (name, make) in &cases {
        let s = median_seconds(make.as_ref());
        if line == 0.0 {
            line = s;
        }
        println!("{name:<40} {s:>10.3}");
    }
    println!(
        "the 200,000-sphere line builds in {line:.3} s: {}",
        if line < 1.0 { "under 1 s" } else { "OVER 1 s" }
    );
}

//! The traversal kernel against native Embree 3, single rays on one thread: closest
//! hits and any hits (shadow rays) per second on the same triangles and rays.
//!
//! `cargo bench --bench kernel` prints a Markdown table (docs/benchmarks.md quotes
//! it). Meshes: a bumpy sphere (a closed, evenly tessellated surface) and a
//! Sierpinski tetrahedron (sparse, much empty space), from 2k to 1M triangles. Rays:
//!
//! - coherent: a 512 × 512 pinhole camera framing the mesh (closest hit), and the
//!   shadow rays from each camera hit to a point light (any hit, up to the light;
//!   snell skips the triangle a shadow ray leaves, as its renderer does, Embree is
//!   given the same rays);
//! - random: 262,144 rays from points in the mesh's box in uniform directions
//!   (closest hit), and the same as segments a quarter of the box's diagonal long
//!   (any hit).
//!
//! Embree is the Debian `libembree-dev` package, for this benchmark only: the bench
//! compiles tests/bench/embree.c with `cc` and runs it on the files it writes; with
//! no Embree it prints snell's figures alone. Each figure is the best of
//! `KERNEL_ROUNDS` (default 3) rounds, which run snell's figures and Embree's in
//! turn, of the median of `REPEATS` passes over the rays.
//! `cargo bench --bench kernel -- N` runs only the meshes of at most N triangles. With `KERNEL_COUNTS` set it also prints, on
//! stderr, each tree's shape, the node visits and tests per ray, and both kernels'
//! speed on rays that miss the mesh (the fixed cost of a ray). With
//! `KERNEL_SNELL_ONLY` set it runs snell alone, for quick comparisons of two builds.

use glam::Vec3A;
use snell::accel::{Accel, Crossing};
use snell::geometry::{Geometry, NO_PRIM, Ray, spawn_origin};
use snell::stats::RayCounts;
use std::io::Write;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

const REPEATS: usize = 5;
const SIDE: usize = 512;

/// Rounds of each comparison (`KERNEL_ROUNDS`, default 3); each figure is the best
/// round's.
fn rounds() -> usize {
    std::env::var("KERNEL_ROUNDS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(3)
        .max(1)
}

/// A sphere of radius 1 with a ripple, tessellated as an n × 2n latitude–longitude
/// grid: 4n² triangles, less the degenerate ones at the poles.
fn bumpy_sphere(n: usize) -> Vec<[Vec3A; 3]> {
    let p = |i: usize, j: usize| {
        let theta = std::f64::consts::PI * i as f64 / n as f64;
        let phi = std::f64::consts::PI * j as f64 / n as f64;
        let r = 1.0 + 0.05 * (7.0 * theta).sin() * (5.0 * phi).cos();
        Vec3A::new(
            (r * theta.sin() * phi.cos()) as f32,
            (r * theta.cos()) as f32,
            (r * theta.sin() * phi.sin()) as f32,
        )
    };
    let mut out = Vec::new();
    for i in 0..n {
        for j in 0..2 * n {
            let (a, b, c, d) = (p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1));
            if i + 1 < n {
                out.push([a, b, c]);
            }
            if i > 0 {
                out.push([a, c, d]);
            }
        }
    }
    out
}

/// A Sierpinski tetrahedron of 4^depth tetrahedra: 4^(depth+1) triangles.
fn tetra(depth: u32) -> Vec<[Vec3A; 3]> {
    fn go(v: [Vec3A; 4], depth: u32, out: &mut Vec<[Vec3A; 3]>) {
        if depth == 0 {
            let [a, b, c, d] = v;
            out.extend([[a, b, c], [a, d, b], [a, c, d], [b, d, c]]);
            return;
        }
        for k in 0..4 {
            let corner = v[k];
            go(v.map(|w| (w + corner) * 0.5), depth - 1, out);
        }
    }
    let mut out = Vec::new();
    let s = 1.0 / 3f32.sqrt();
    go(
        [
            Vec3A::new(s, s, s),
            Vec3A::new(-s, -s, s),
            Vec3A::new(-s, s, -s),
            Vec3A::new(s, -s, -s),
        ],
        depth,
        &mut out,
    );
    out
}

/// A small, fast, reproducible generator (SplitMix64).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f32 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    }

    fn direction(&mut self) -> Vec3A {
        let z = 2.0 * self.next() - 1.0;
        let phi = std::f32::consts::TAU * self.next();
        let r = (1.0 - z * z).max(0.0).sqrt();
        Vec3A::new(r * phi.cos(), r * phi.sin(), z)
    }
}

struct RaySet {
    rays: Vec<(Ray, f32)>,
    /// For each ray spawned from a hit, the primitive it leaves
    /// ([`snell::geometry::SurfaceHit::leaving`]), which snell's renderer tells the
    /// walk to skip; empty for rays that leave no surface.
    from: Vec<u32>,
}

fn camera_rays(lo: Vec3A, hi: Vec3A) -> RaySet {
    let centre = (lo + hi) * 0.5;
    let radius = (hi - lo).length() * 0.5;
    let eye = centre + Vec3A::new(0.3, 0.5, 1.0).normalize() * radius * 2.6;
    let w = (centre - eye).normalize();
    let u = w.cross(Vec3A::Y).normalize();
    let v = u.cross(w);
    let half = 0.42;
    let mut rays = Vec::with_capacity(SIDE * SIDE);
    for y in 0..SIDE {
        for x in 0..SIDE {
            let sx = ((x as f32 + 0.5) / SIDE as f32 * 2.0 - 1.0) * half;
            let sy = ((y as f32 + 0.5) / SIDE as f32 * 2.0 - 1.0) * half;
            rays.push((Ray::new(eye, (w + u * sx + v * sy).normalize()), f32::INFINITY));
        }
    }
    RaySet { rays, from: Vec::new() }
}

/// From each camera hit toward a light above and beside the mesh.
fn shadow_rays(accel: &Accel, camera: &RaySet, lo: Vec3A, hi: Vec3A) -> RaySet {
    let light = (lo + hi) * 0.5 + Vec3A::new(-1.0, 2.0, 0.7) * (hi - lo).length();
    let mut rays = Vec::new();
    let mut from = Vec::new();
    for (r, _) in &camera.rays {
        if let Some(h) = accel.closest_hit(r, f32::INFINITY) {
            let to = light - h.p;
            let d = to.normalize();
            let n = if h.ng.dot(d) > 0.0 { h.ng } else { -h.ng };
            let o = spawn_origin(h.p, h.p_error, n, d);
            rays.push((Ray::new(o, d), (light - o).length()));
            from.push(h.leaving(d));
        }
    }
    RaySet { rays, from }
}

fn random_rays(lo: Vec3A, hi: Vec3A, seed: u64, length: f32) -> RaySet {
    let mut rng = Rng(seed);
    let rays = (0..SIDE * SIDE)
        .map(|_| {
            let t = Vec3A::new(rng.next(), rng.next(), rng.next());
            let o = lo + (hi - lo) * t;
            (Ray::new(o, rng.direction()), length)
        })
        .collect();
    RaySet { rays, from: Vec::new() }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// With `KERNEL_COUNTS` set, the node visits and tests per ray of one pass.
fn print_counts(kind: &str, counts: &RayCounts, rays: usize) {
    if std::env::var_os("KERNEL_COUNTS").is_some() {
        let n = rays as f64;
        eprintln!(
            "{kind}: {:.1} nodes, {:.1} tests per ray",
            counts.node_visits as f64 / n,
            counts.prim_tests as f64 / n
        );
    }
}

/// Mrays/s of closest hits, and the hit count: the kernel's hit alone
/// ([`Accel::nearest`], as Embree's `rtcIntersect1` reports it), or with the surface
/// point built from it (`surface`, [`Accel::closest_hit_counted`], what the renderer
/// calls).
fn snell_closest(accel: &Accel, set: &RaySet, surface: bool) -> (f64, usize) {
    let mut times = Vec::new();
    let mut hits = 0;
    for _ in 0..REPEATS {
        let mut counts = RayCounts::default();
        let start = Instant::now();
        hits = 0;
        if surface {
            for (r, tmax) in &set.rays {
                hits += accel.closest_hit_counted(r, *tmax, &mut counts).is_some() as usize;
            }
        } else {
            for (r, tmax) in &set.rays {
                hits += accel.nearest(r, *tmax, &mut counts).is_some() as usize;
            }
        }
        times.push(start.elapsed().as_secs_f64());
        print_counts("closest", &counts, set.rays.len());
    }
    (set.rays.len() as f64 / median(times) * 1e-6, hits)
}

/// Mrays/s of any hits (stopping at the first crossing), and the occluded count.
fn snell_any(accel: &Accel, set: &RaySet) -> (f64, usize) {
    let mut times = Vec::new();
    let mut blocked = 0;
    for _ in 0..REPEATS {
        let mut counts = RayCounts::default();
        let start = Instant::now();
        blocked = 0;
        for (i, (r, tmax)) in set.rays.iter().enumerate() {
            let from = set.from.get(i).copied().unwrap_or(NO_PRIM);
            blocked += !accel.shadow_from(r, *tmax, from, &mut counts, |_, _| Crossing::Stop) as usize;
        }
        times.push(start.elapsed().as_secs_f64());
        print_counts("any", &counts, set.rays.len());
    }
    (set.rays.len() as f64 / median(times) * 1e-6, blocked)
}

fn write_f32s(path: &Path, count: usize, values: impl Iterator<Item = f32>) {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    f.write_all(&(count as u32).to_le_bytes()).unwrap();
    for v in values {
        f.write_all(&v.to_le_bytes()).unwrap();
    }
}

fn write_rays(path: &Path, set: &RaySet) {
    let values = set.rays.iter().flat_map(|(r, tmax)| {
        let t = if tmax.is_finite() { *tmax } else { f32::INFINITY };
        [r.o.x, r.o.y, r.o.z, r.d.x, r.d.y, r.d.z, t]
    });
    write_f32s(path, set.rays.len(), values);
}

/// The Embree harness, compiled into `dir`, or None without Embree or a C compiler.
fn embree_harness(dir: &Path) -> Option<std::path::PathBuf> {
    if std::env::var_os("KERNEL_SNELL_ONLY").is_some() {
        return None;
    }
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bench/embree.c");
    let exe = dir.join("embree_kernel");
    let ok = Command::new("cc")
        .args(["-O2", "-o"])
        .arg(&exe)
        .arg(&src)
        .arg("-lembree3")
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    ok.then_some(exe)
}

/// Embree's closest Mrays/s, hits, any-hit Mrays/s and occluded count.
fn embree(exe: &Path, dir: &Path, tris: &[[Vec3A; 3]], closest: &RaySet, any: &RaySet) -> (f64, usize, f64, usize) {
    let (m, c, a) = (dir.join("mesh.bin"), dir.join("closest.bin"), dir.join("any.bin"));
    write_f32s(
        &m,
        tris.len(),
        tris.iter().flat_map(|t| t.iter().flat_map(|v| v.to_array())),
    );
    write_rays(&c, closest);
    write_rays(&a, any);
    let out = Command::new(exe)
        .arg(&m)
        .arg(&c)
        .arg(&a)
        .arg(REPEATS.to_string())
        .output()
        .expect("run the Embree harness");
    assert!(out.status.success(), "the Embree harness failed");
    let text = String::from_utf8_lossy(&out.stdout);
    let f: Vec<f64> = text.split_whitespace().map(|w| w.parse().unwrap()).collect();
    (f[0], f[1] as usize, f[2], f[3] as usize)
}

fn main() {
    let dir = tempfile::tempdir().unwrap();
    let harness = embree_harness(dir.path());
    if harness.is_none() {
        eprintln!("Embree (libembree-dev) or cc is missing: snell's figures alone");
    }
    println!(
        "snell's node test: {} ([`snell::accel::Kernel`]; `SNELL_KERNEL=baseline` for the baseline)\n",
        snell::accel::Kernel::detect().name()
    );
    println!(
        "| mesh | triangles | rays | snell closest Mrays/s | Embree closest | ratio | snell closest + surface | snell any-hit Mrays/s | Embree any-hit | ratio | hits (snell / Embree) |"
    );
    println!("|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---|");
    let meshes: Vec<(&str, Vec<[Vec3A; 3]>)> = vec![
        ("bumpy sphere", bumpy_sphere(23)),
        ("tetra", tetra(5)),
        ("bumpy sphere", bumpy_sphere(90)),
        ("tetra", tetra(7)),
        ("bumpy sphere", bumpy_sphere(512)),
        ("tetra", tetra(9)),
    ];
    let most: usize = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(usize::MAX);
    for (name, tris) in meshes.into_iter().filter(|(_, t)| t.len() <= most) {
        let mut g = Geometry::default();
        for t in &tris {
            g.add_triangle(*t, 0, None).unwrap();
        }
        let accel = Accel::build(g);
        let (lo, hi) = accel.bounds().unwrap();
        if std::env::var_os("KERNEL_COUNTS").is_some() {
            eprintln!(
                "{name} {}: (inner nodes, leaves, primitives, SAH) {:?}",
                tris.len(),
                accel.shapes()
            );
        }
        let camera = camera_rays(lo, hi);
        let shadow = shadow_rays(&accel, &camera, lo, hi);
        let random = random_rays(lo, hi, 1, f32::INFINITY);
        if std::env::var_os("KERNEL_COUNTS").is_some() {
            // Rays that miss the root's box: the fixed cost of a ray.
            let away = RaySet {
                rays: random
                    .rays
                    .iter()
                    .map(|(r, t)| (Ray::new(hi + (hi - lo) + r.o, Vec3A::new(0.6, 0.64, 0.48)), *t))
                    .collect(),
                from: Vec::new(),
            };
            eprintln!(
                "missing rays: {:.2} Mrays/s closest, {:.2} any",
                snell_closest(&accel, &away, false).0,
                snell_any(&accel, &away).0
            );
            if let Some(exe) = &harness {
                let (ec, _, ea, _) = embree(exe, dir.path(), &tris, &away, &away);
                eprintln!("missing rays, Embree: {ec:.2} Mrays/s closest, {ea:.2} any");
            }
            if std::env::var_os("KERNEL_MISS_ONLY").is_some() {
                return;
            }
        }
        let segments = random_rays(lo, hi, 1, (hi - lo).length() * 0.25);
        for (kind, closest, any) in [("coherent", &camera, &shadow), ("random", &random, &segments)] {
            // Rounds of every figure in turn, each figure its best round: a slow
            // spell on this shared machine then costs one round of one side, not the
            // comparison.
            let (mut sc, mut ss, mut sa, mut ec, mut ea) = (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
            let (mut sh, mut so, mut eh, mut eo) = (0, 0, 0, 0);
            for _ in 0..rounds() {
                let (c, h) = snell_closest(&accel, closest, false);
                let (a, o) = snell_any(&accel, any);
                (sc, sa, sh, so) = (sc.max(c), sa.max(a), h, o);
                ss = ss.max(snell_closest(&accel, closest, true).0);
                if let Some(exe) = &harness {
                    let (c, h, a, o) = embree(exe, dir.path(), &tris, closest, any);
                    (ec, ea, eh, eo) = (ec.max(c), ea.max(a), h, o);
                }
            }
            match &harness {
                Some(_) => {
                    println!(
                        "| {name} | {} | {kind} | {sc:.2} | {ec:.2} | {:.2}× | {ss:.2} | {sa:.2} | {ea:.2} | {:.2}× | {sh}/{eh}, {so}/{eo} |",
                        tris.len(),
                        sc / ec,
                        sa / ea
                    );
                }
                None => println!(
                    "| {name} | {} | {kind} | {sc:.2} | – | – | {ss:.2} | {sa:.2} | – | – | {sh}, {so} |",
                    tris.len()
                ),
            }
        }
    }
}

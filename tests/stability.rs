//! The named hard-case suite (docs/stability.md): scales from 1e-20 to 1e13, grazing
//! angles, near hits on huge triangles, far small ones, the BVH near its origin and
//! with a far object, adaptive dispersion at a critical angle, smooth-normal glass,
//! and validation at extreme scales. Each case has a name, an answer that is analytic
//! or computed in f64 here, and a tolerance. One test runs them all and names every
//! case that fails; with SNELL_STABILITY_REPORT=path it also writes each measured
//! error there (the table in docs/stability.md).

use crate::common::{data_dir, icosphere, render_with, scene};
use glam::{DVec3, Vec3A};
use snell::accel::Accel;
use snell::geometry::{Geometry, Primitive, Ray, Sphere, Transform, spawn_origin, triangle_normal};
use snell::optics::{cos_transmitted, refract};
use snell::options::{Dispersion, RenderOptions};
use snell::scene::Scene;
use std::path::Path;

/// What a case measured, against what it may be.
struct Outcome {
    error: f64,
    tolerance: f64,
    /// What the error is: "relative", "pixels", "rad", …
    unit: &'static str,
}

fn within(error: f64, tolerance: f64, unit: &'static str) -> Outcome {
    Outcome { error, tolerance, unit }
}

type Case = (&'static str, &'static str, fn() -> Outcome);

fn accel(g: Geometry) -> Accel {
    Accel::build(g)
}

fn quad(g: &mut Geometry, c: [Vec3A; 4]) {
    g.add_triangle([c[0], c[1], c[2]], 0, None).unwrap();
    g.add_triangle([c[0], c[2], c[3]], 0, None).unwrap();
}

/// A ground quad of half-size h at z = 0, and a ray at 30° below the horizon from a
/// point above it whose exact hit distance is `t`: the near hit the old triangle test
/// rejected below about 1.1e-5 h.
fn big_floor(h: f32, t: f64) -> Outcome {
    let mut g = Geometry::default();
    quad(
        &mut g,
        [
            Vec3A::new(-h, -h, 0.0),
            Vec3A::new(h, -h, 0.0),
            Vec3A::new(h, h, 0.0),
            Vec3A::new(-h, h, 0.0),
        ],
    );
    let a = accel(g);
    let z = (t * 0.5) as f32; // sin 30°
    let o = Vec3A::new(0.3 * h, -0.2 * h, z);
    let d = Vec3A::new(30f32.to_radians().cos(), 0.0, -0.5).normalize();
    let expected = z as f64 / -(d.z as f64);
    match a.closest_hit(&Ray::new(o, d), f32::INFINITY) {
        Some(hit) => within((hit.t as f64 / expected - 1.0).abs(), 1e-5, "relative"),
        None => within(f64::INFINITY, 1e-5, "relative"),
    }
}

/// A 32 × 32 grid of cells `cell` wide at distance `dist`, and one ray through each
/// cell's centre: the fraction that miss.
fn far_grid(dist: f32, cell: f32) -> Outcome {
    let mut g = Geometry::default();
    let n = 32;
    let x0 = -(n as f32) * cell * 0.5;
    for i in 0..n {
        for j in 0..n {
            let (x, y) = (x0 + i as f32 * cell, x0 + j as f32 * cell);
            quad(
                &mut g,
                [
                    Vec3A::new(x, y, -dist),
                    Vec3A::new(x + cell, y, -dist),
                    Vec3A::new(x + cell, y + cell, -dist),
                    Vec3A::new(x, y + cell, -dist),
                ],
            );
        }
    }
    let a = accel(g);
    let mut missed = 0;
    for i in 0..n {
        for j in 0..n {
            let p = Vec3A::new(x0 + (i as f32 + 0.5) * cell, x0 + (j as f32 + 0.5) * cell, -dist);
            if a.closest_hit(&Ray::new(Vec3A::ZERO, p.normalize()), f32::INFINITY)
                .is_none()
            {
                missed += 1;
            }
        }
    }
    within(missed as f64 / (n * n) as f64, 0.0, "fraction missed")
}

/// A sphere of radius s at 3s, rays from the origin through a 24 × 24 grid across it:
/// hit or miss as the f64 ray–sphere test says (rays within 1e-3 of tangent are not
/// judged), and the distance to 1e-5.
fn sphere_at_scale(s: f32) -> Outcome {
    let c = Vec3A::new(0.0, 0.0, -3.0 * s);
    let mut g = Geometry::default();
    g.prims
        .push(Primitive::Sphere(Sphere::new(c, s, 0, &Transform::IDENTITY)));
    let a = accel(g);
    let mut worst = 0.0f64;
    for i in 0..24 {
        for j in 0..24 {
            let p = Vec3A::new((i as f32 - 11.5) / 10.0 * s, (j as f32 - 11.5) / 10.0 * s, -2.0 * s);
            let d = p.normalize();
            let (dd, cc) = (d.as_dvec3(), c.as_dvec3());
            let b = dd.dot(cc);
            let disc = b * b - (cc.length_squared() - (s as f64).powi(2));
            let hit = a.closest_hit(&Ray::new(Vec3A::ZERO, d), f32::INFINITY);
            if disc.abs() < 1e-3 * (s as f64).powi(2) {
                continue;
            }
            let err = match (disc > 0.0, hit) {
                (true, Some(h)) => (h.t as f64 / (b - disc.sqrt()) - 1.0).abs(),
                (false, None) => 0.0,
                _ => f64::INFINITY,
            };
            worst = worst.max(err);
        }
    }
    within(worst, 1e-5, "relative")
}

/// The SPD's shells at size 4 (2,881 spheres along a spiral, each 1% from the next,
/// so that neighbours coincide to within 1e-5 of their distance over most of their
/// area), from its own camera 70 away. A point the camera sees from the air lies
/// outside every sphere, so a shadow or mirror ray spawned from it, going outward,
/// may enter a sphere but never leave one first. Counts the corners (257², every
/// other one of the SPD's 513²) whose shadow ray's nearest crossing, or whose mirror
/// ray's hit, is a sphere left from inside: there were 18 (dark dots in the render)
/// before a sphere hit's error counted the error of its distance.
fn shells_spawned_rays() -> Outcome {
    use snell::accel::Crossing;
    let text = snell::generate::Generator::Shells.nff(4);
    let scene = Scene::parse_format(
        &text,
        snell::scene::Format::Nff,
        Path::new("shells.nff"),
        Path::new("."),
    )
    .unwrap();
    let light = Vec3A::new(-100.0, -100.0, 100.0);
    let a = &scene.accel;
    let mut counts = snell::stats::RayCounts::default();
    let (mut bad, mut seen) = (0usize, 0usize);
    for y in (0..=512).step_by(2) {
        for x in (0..=512).step_by(2) {
            let ray = scene.camera.ray(x as f32, y as f32);
            let Some(hit) = a.closest_hit(&ray, f32::INFINITY) else {
                continue;
            };
            seen += 1;
            let ng = if ray.d.dot(hit.ng) < 0.0 { hit.ng } else { -hit.ng };
            // The shadow ray, as the integrator casts it (docs/stability.md).
            let to = light - hit.p;
            let wi = to.normalize();
            if ng.dot(wi) > 0.0 {
                let shadow = Ray::new(spawn_origin(hit.p, hit.p_error, ng, wi), wi);
                let mut crossings = Vec::new();
                a.shadow_from(
                    &shadow,
                    to.length() * (1.0 - 1e-4),
                    hit.leaving(wi),
                    &mut counts,
                    |_, c| {
                        crossings.push(c);
                        Crossing::Continue
                    },
                );
                let nearest = crossings.iter().min_by(|p, q| p.t.total_cmp(&q.t));
                bad += usize::from(nearest.is_some_and(|c| !c.entering));
            }
            // The mirror ray.
            let dir = ray.d - ng * (2.0 * ray.d.dot(ng));
            let mirror = Ray::new(spawn_origin(hit.p, hit.p_error, ng, dir), dir);
            if let Some(h) = a.closest_hit_from(&mirror, f32::INFINITY, hit.leaving(dir), &mut counts) {
                bad += usize::from(h.ng.dot(dir) > 0.0);
            }
        }
    }
    assert!(seen > 5_000, "the camera sees the shell at {seen} corners");
    within(bad as f64, 0.0, "rays")
}

/// Rays spawned from hits on a sphere of radius s: outward ones never hit it again;
/// inward ones cross it and meet the far side at the chord 2 r cos θ.
fn spawned_from_sphere(s: f32) -> Outcome {
    spawned_from_sphere_at(s, Vec3A::new(s * 0.25, -s * 0.5, s * 2.0))
}

/// The same, for a sphere of radius s centred at `c`.
fn spawned_from_sphere_at(s: f32, c: Vec3A) -> Outcome {
    // Chord errors in f32 steps at the sphere's position: a few steps are rounding
    let step = (c.abs().max_element() + s) as f64 * f32::EPSILON as f64;
    let mut g = Geometry::default();
    g.prims
        .push(Primitive::Sphere(Sphere::new(c, s, 0, &Transform::IDENTITY)));
    let a = accel(g);
    let mut worst = 0.0f64;
    for k in 0..200 {
        let phi = k as f32 * 0.731;
        let z = 1.0 - 2.0 * ((k as f32 + 0.5) / 200.0);
        let dir = Vec3A::new((1.0 - z * z).sqrt() * phi.cos(), (1.0 - z * z).sqrt() * phi.sin(), z);
        // Aim at the sphere from outside, get the hit
        let o = c + dir * (4.0 * s);
        let Some(hit) = a.closest_hit(&Ray::new(o, -dir), f32::INFINITY) else {
            return within(f64::INFINITY, 8.0, "f32 steps");
        };
        let n = hit.ng;
        let out_dir = (n + Vec3A::new(0.3, -0.2, 0.1)).normalize();
        let out = Ray::new(spawn_origin(hit.p, hit.p_error, n, out_dir), out_dir);
        if out_dir.dot(n) > 0.0 && a.closest_hit(&out, f32::INFINITY).is_some() {
            worst = f64::INFINITY;
        }
        let in_dir = (-n + Vec3A::new(0.2, 0.1, -0.3)).normalize();
        let inward = Ray::new(spawn_origin(hit.p, hit.p_error, n, in_dir), in_dir);
        match a.closest_hit(&inward, f32::INFINITY) {
            Some(far) => {
                let chord = 2.0 * s as f64 * (-(in_dir.as_dvec3().dot(n.as_dvec3())));
                worst = worst.max((far.t as f64 - chord).abs() / step);
            }
            None => worst = f64::INFINITY,
        }
    }
    within(worst, 8.0, "f32 steps")
}

/// A unit-area-scaled triangle of size s seen from 2s: the hit distance.
fn triangle_at_scale(s: f32) -> Outcome {
    let mut g = Geometry::default();
    g.add_triangle(
        [
            Vec3A::new(-s, -s, -2.0 * s),
            Vec3A::new(s, -s, -2.0 * s),
            Vec3A::new(0.0, s, -2.0 * s),
        ],
        0,
        None,
    )
    .unwrap();
    let a = accel(g);
    let d = Vec3A::new(0.1, 0.05, -1.0).normalize();
    let expected = 2.0 * s as f64 / -(d.z as f64);
    match a.closest_hit(&Ray::new(Vec3A::ZERO, d), f32::INFINITY) {
        Some(h) => within((h.t as f64 / expected - 1.0).abs(), 1e-5, "relative"),
        None => within(f64::INFINITY, 1e-5, "relative"),
    }
}

/// Leaving a parallel slab of index 1.5 entered at `deg` from the normal: over 2,000
/// orientations, no spurious total internal reflection, and the exit direction is the
/// entry direction (parallel faces), to 1e-3 rad.
fn grazing_slab(deg: f64) -> Outcome {
    let mut worst = 0.0f64;
    for k in 0..2000 {
        // A slab normal n in some orientation, and a direction at `deg` from it
        let a = k as f64 * 0.61803;
        let b = (k as f64 * 0.41421).sin();
        let n = DVec3::new(a.cos() * (1.0 - b * b).sqrt(), a.sin() * (1.0 - b * b).sqrt(), b);
        let t = n.any_orthonormal_vector();
        let th = deg.to_radians();
        let d = (t * th.sin() - n * th.cos()).as_vec3a();
        let n = n.as_vec3a();
        let Some(inside) = refract(d, n, 1.0 / 1.5) else {
            return within(f64::INFINITY, 1e-3, "rad");
        };
        match refract(inside, n, 1.5) {
            Some(out) => worst = worst.max(out.as_dvec3().angle_between(d.as_dvec3())),
            None => return within(f64::INFINITY, 1e-3, "rad"),
        }
    }
    within(worst, 1e-3, "rad")
}

/// Total internal reflection is exact to within 0.001° of the critical angle, for
/// glass and diamond: the error is how far from it the switch happens.
fn critical_angle() -> Outcome {
    let mut worst = 0.0f64;
    for n in [1.5f64, 2.42] {
        let critical = (1.0 / n).asin().to_degrees();
        let mut lo = critical - 0.01;
        let mut hi = critical + 0.01;
        // Bisect the angle where cos_transmitted switches to None
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if cos_transmitted(mid.to_radians().cos() as f32, n as f32).is_some() {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        worst = worst.max((lo - critical).abs());
    }
    within(worst, 1e-3, "degrees")
}

/// Rendered furnace (background 1, physical mode, no absorption, deep recursion): every
/// pixel should be 1. The error is the worst pixel's shortfall.
fn furnace(shapes: &str, dispersion: Dispersion, tolerance_deg: f64, size: u32, depth: u32) -> f64 {
    let text = format!(
        r#"
        background = 1
        [render]
        mode = "physical"
        max_depth = {depth}
        cutoff = 0
        [camera]
        position = [0, 0, 4]
        look_at = [0, 0, 0]
        fov = 32
        resolution = [{size}, {size}]
        {shapes}
        "#
    );
    let s = scene(&text);
    let r = render_with(
        &s,
        RenderOptions {
            dispersion: Some(dispersion),
            dispersion_tolerance: Some(tolerance_deg),
            ..Default::default()
        },
    );
    r.film.xyz.iter().map(|x| 1.0 - x[1]).fold(0.0, f64::max)
}

const DIAMOND: &str = r#"
[materials.diamond]
transmission = 1
ior = "diamond"
[[shapes]]
type = "sphere"
center = [0, 0, 0]
radius = 1
material = "diamond"
"#;

fn icosphere_obj(dir: &Path) -> std::path::PathBuf {
    // An icosahedron subdivided once (80 faces), its vertex normals radial: smooth glass.
    let mesh = icosphere(1);
    let mut text = String::new();
    for p in &mesh.positions {
        text += &format!("v {} {} {}\nvn {} {} {}\n", p.x, p.y, p.z, p.x, p.y, p.z);
    }
    for f in &mesh.triangles {
        text += &format!("f {0}//{0} {1}//{1} {2}//{2}\n", f[0] + 1, f[1] + 1, f[2] + 1);
    }
    let path = dir.join("icosphere.obj");
    std::fs::write(&path, text).unwrap();
    path
}

/// Parse scene text, for the validation cases.
fn parses(text: &str) -> Result<Scene, String> {
    Scene::parse(text, Path::new("case.toml"), &data_dir()).map_err(|e| e.to_string())
}

fn sphere_scene(extra: &str) -> String {
    format!(
        r#"
        [camera]
        position = [0, 0, 5]
        look_at = [0, 0, 0]
        [materials.m]
        diffuse = 0.5
        [[shapes]]
        type = "sphere"
        center = [0, 0, 0]
        radius = 1
        material = "m"
        {extra}
        "#
    )
}

fn pass_fail(ok: bool) -> Outcome {
    within(if ok { 0.0 } else { 1.0 }, 0.0, "failures")
}

const CASES: &[Case] = &[
    (
        "big_floor_1e2",
        "near hit (t = 1e-6 H) on a ground quad of half-size H = 1e2, ray at 30°",
        || big_floor(1e2, 1e-4),
    ),
    (
        "big_floor_1e4",
        "the same at H = 1e4 (sky showed under a glass ball)",
        || big_floor(1e4, 1e-2),
    ),
    ("big_floor_1e5", "the same at H = 1e5", || big_floor(1e5, 0.1)),
    ("big_floor_1e7", "the same at H = 1e7", || big_floor(1e7, 10.0)),
    ("big_floor_1e9", "the same at H = 1e9", || big_floor(1e9, 1e3)),
    (
        "big_floor_nearer",
        "H = 1e5, t = 1e-9 H: far inside the old rejection band",
        || big_floor(1e5, 1e-4),
    ),
    (
        "far_grid_5e3",
        "32² grid of cells 1e-6 of their distance 5e3, a ray per cell",
        || far_grid(5e3, 5e-3),
    ),
    (
        "far_grid_1e4",
        "the same at 1e4 (a 512² grid's coverage was 0.017)",
        || far_grid(1e4, 1e-2),
    ),
    ("far_grid_1e6", "the same at 1e6", || far_grid(1e6, 1.0)),
    (
        "sphere_1e-6",
        "sphere of radius 1e-6 at 3e-6 (below obvhs's t ≥ 1e-4 clamp)",
        || sphere_at_scale(1e-6),
    ),
    ("sphere_1e-4", "sphere of radius 1e-4", || sphere_at_scale(1e-4)),
    ("sphere_3e-4", "sphere of radius 3e-4 (66 pixels were wrong)", || {
        sphere_at_scale(3e-4)
    }),
    ("sphere_1e3", "sphere of radius 1e3", || sphere_at_scale(1e3)),
    ("sphere_1e9", "sphere of radius 1e9", || sphere_at_scale(1e9)),
    (
        "spawn_sphere_1e-6",
        "rays spawned from 200 hits on a radius 1e-6 sphere: out never re-hit, in meets the far side at the chord (error in f32 steps at the sphere)",
        || spawned_from_sphere(1e-6),
    ),
    ("spawn_sphere_1", "the same at radius 1", || spawned_from_sphere(1.0)),
    ("spawn_sphere_1e6", "the same at radius 1e6", || {
        spawned_from_sphere(1e6)
    }),
    (
        "spawn_sphere_offset_1e4",
        "the same for a unit sphere translated to (1e4, −2e4, 3e4)",
        || spawned_from_sphere_at(1.0, Vec3A::new(1e4, -2e4, 3e4)),
    ),
    (
        "spawn_sphere_offset_1e5",
        "the same at (1e5, 1e5, −1e5), where f32 steps are 0.008 (128 steps across)",
        || spawned_from_sphere_at(1.0, Vec3A::new(1e5, 1e5, -1e5)),
    ),
    (
        "spawn_shells",
        "shadow and mirror rays from 257² corners of the SPD's shells (spheres 1% apart): none leaves a sphere it never entered",
        shells_spawned_rays,
    ),
    ("triangle_1e-6", "triangle 1e-6 across seen from 2e-6", || {
        triangle_at_scale(1e-6)
    }),
    ("triangle_1e-15", "triangle 1e-15 across", || triangle_at_scale(1e-15)),
    (
        "triangle_1e13",
        "triangle 1e13 across (it vanished from about 1e13)",
        || triangle_at_scale(1e13),
    ),
    (
        "triangle_normal_1e10",
        "a triangle with 1e10 edges has a unit normal (it was zero from about 4e9)",
        || {
            let s = 1e10f32;
            let n = triangle_normal([Vec3A::ZERO, Vec3A::new(s, 0.0, 0.0), Vec3A::new(0.0, s, 0.0)]);
            within(
                n.map_or(f64::INFINITY, |n| (n - Vec3A::Z).length() as f64),
                1e-6,
                "absolute",
            )
        },
    ),
    (
        "triangle_1e-20_kept",
        "a triangle with 1e-20 edges is not refused as degenerate",
        || {
            let s = 1e-20f32;
            let mut g = Geometry::default();
            pass_fail(
                g.add_triangle([Vec3A::ZERO, Vec3A::new(s, 0.0, 0.0), Vec3A::new(0.0, s, 0.0)], 0, None)
                    .is_ok(),
            )
        },
    ),
    (
        "near_axis_ray",
        "rays whose direction has components of 1e-10, 0 and −0.0 hit a box face",
        || {
            let mut g = Geometry::default();
            let h = 1e-3f32;
            quad(
                &mut g,
                [
                    Vec3A::new(-h, -h, -1.0),
                    Vec3A::new(h, -h, -1.0),
                    Vec3A::new(h, h, -1.0),
                    Vec3A::new(-h, h, -1.0),
                ],
            );
            let a = accel(g);
            let dirs = [
                Vec3A::new(1e-10, 0.0, -1.0),
                Vec3A::new(0.0, -0.0, -1.0),
                Vec3A::new(-0.0, 1e-10, -1.0),
            ];
            let missed = dirs
                .iter()
                .filter(|d| {
                    a.closest_hit(&Ray::new(Vec3A::new(0.9 * h, 0.9 * h, 0.0), **d), 2.0)
                        .is_none()
                })
                .count();
            within(missed as f64, 0.0, "rays missed")
        },
    ),
    (
        "far_object_costs_nothing",
        "knot.toml with a unit sphere at z = −1e6: primitive tests and node visits per ray, against without (tests per ray went from 3.7 to 16,629)",
        || {
            let text = std::fs::read_to_string(data_dir().join("scenes/knot.toml")).unwrap();
            let far = format!(
                "{text}\n[[shapes]]\ntype = \"sphere\"\ncenter = [0, 0, -1e6]\nradius = 1\nmaterial = \"floor\"\n"
            );
            let per_ray = |t: &str| {
                let s = Scene::parse(t, Path::new("knot.toml"), &data_dir().join("scenes")).unwrap();
                let r = render_with(
                    &s,
                    RenderOptions {
                        width: Some(64),
                        height: Some(48),
                        ..Default::default()
                    },
                );
                (r.counts.prim_tests + r.counts.node_visits) as f64 / r.counts.total() as f64
            };
            within(per_ray(&far) / per_ray(&text) - 1.0, 0.2, "relative increase")
        },
    ),
    (
        "grazing_slab_89.99",
        "through a parallel n = 1.5 slab at 89.99°, 2,000 orientations (39% were black)",
        || grazing_slab(89.99),
    ),
    ("grazing_slab_89.999", "the same at 89.999° (all were black)", || {
        grazing_slab(89.999)
    }),
    ("grazing_slab_89.9999", "the same at 89.9999°", || {
        grazing_slab(89.9999)
    }),
    (
        "critical_angle",
        "total internal reflection switches on within 0.001° of the critical angle (n = 1.5, 2.42)",
        critical_angle,
    ),
    (
        "diamond_rim_adaptive",
        "diamond ball in a white furnace, adaptive dispersion at 0.6°: worst pixel's loss (the rim fell to 0.195)",
        || within(furnace(DIAMOND, Dispersion::Adaptive, 0.6, 48, 40), 0.1, "shortfall"),
    ),
    (
        "diamond_rim_split",
        "the same with always-split, the reference the adaptive case must approach",
        || within(furnace(DIAMOND, Dispersion::Split, 0.6, 48, 40), 0.05, "shortfall"),
    ),
    (
        "checker_sphere_adaptive",
        "checker_sphere.toml as written (640×480, spp 4, 0.6°): pixels over 10% darker with adaptive than with always-split, less those over 10% brighter (sampling noise is symmetric; a trap is not: this was 146 − 120)",
        || {
            let text = std::fs::read_to_string(data_dir().join("scenes/checker_sphere.toml")).unwrap();
            let s = Scene::parse(&text, Path::new("checker_sphere.toml"), &data_dir().join("scenes")).unwrap();
            let run = |d| {
                render_with(
                    &s,
                    RenderOptions {
                        dispersion: Some(d),
                        ..Default::default()
                    },
                )
            };
            let (a, b) = (run(Dispersion::Adaptive), run(Dispersion::Split));
            let pairs = || a.film.xyz.iter().zip(&b.film.xyz);
            let darker = pairs().filter(|(a, b)| a[1] < 0.9 * b[1] - 1e-3).count() as f64;
            let brighter = pairs().filter(|(a, b)| b[1] < 0.9 * a[1] - 1e-3).count() as f64;
            within((darker - brighter).max(0.0), 0.0, "pixels")
        },
    ),
    (
        "extent_limit",
        "a 50 × 50 quad grid reaching 1e18 builds and renders; one reaching 1e20, and a sphere of radius 1e39 (beyond f32, refused as it is read), are refused with a message, not a panic in obvhs",
        || {
            let grid = |s: f64| {
                let mut t = format!(
                    "[camera]\nposition = [0, 0, {:e}]\nlook_at = [0, 0, 0]\n[materials.m]\ndiffuse = 1\n",
                    150.0 * s
                );
                for i in 0..50 {
                    for j in 0..50 {
                        let (x, y) = (i as f64 * s, j as f64 * s);
                        t += &format!(
                            "[[shapes]]\ntype = \"quad\"\nvertices = [[{x:e}, {y:e}, 0], [{:e}, {y:e}, 0], [{:e}, {:e}, 0], [{x:e}, {:e}, 0]]\nmaterial = \"m\"\n",
                            x + s,
                            x + s,
                            y + s,
                            y + s
                        );
                    }
                }
                t
            };
            let ok = match parses(&grid(2e16)) {
                Ok(s) => {
                    render_with(
                        &s,
                        RenderOptions {
                            width: Some(8),
                            height: Some(8),
                            ..Default::default()
                        },
                    )
                    .counts
                    .camera_hits
                        > 0
                }
                Err(_) => false,
            };
            let refused = parses(&grid(2e18)).is_err_and(|e| e.contains("supports coordinates up to"));
            let overflow = parses(&sphere_scene("").replace("radius = 1\n", "radius = 1e39\n"))
                .is_err_and(|e| e.contains("beyond the largest single-precision number"));
            pass_fail(ok && refused && overflow)
        },
    ),
    (
        "smooth_glass_icosphere",
        "80-face smooth-normal glass icosphere in a white furnace at depth 400: worst pixel's loss (47% was lost at the rim)",
        || {
            let dir = tempfile::tempdir().unwrap();
            let obj = icosphere_obj(dir.path());
            let shapes = format!(
                "[materials.glass]\ntransmission = 1\nior = 1.5\n[[shapes]]\ntype = \"mesh\"\nfile = \"{}\"\nmaterial = \"glass\"\n",
                obj.display()
            );
            within(furnace(&shapes, Dispersion::Split, 0.0, 48, 400), 0.05, "shortfall")
        },
    ),
    (
        "transform_scale_5e-5",
        "a sphere scaled by 5e-5 is accepted (it was refused as singular); a flat matrix is refused",
        || {
            let small = parses(&sphere_scene("transform = { scale = 5e-5 }")).is_ok();
            let flat = parses(&sphere_scene("transform = { scale = [1, 1, 0] }")).is_err();
            pass_fail(small && flat)
        },
    ),
    (
        "quad_at_1e-20_and_1e15",
        "planar quads at 1e-20 and 1e15 are accepted, a bent one at 1e-20 refused",
        || {
            let q = |s: f64, bend: f64| {
                format!(
                    "[camera]\nposition = [0, 0, {z}]\nlook_at = [0, 0, 0]\n[materials.m]\ndiffuse = 1\n[[shapes]]\ntype = \"quad\"\nvertices = [[0, 0, 0], [{s}, 0, 0], [{s}, {s}, {b}], [0, {s}, 0]]\nmaterial = \"m\"\n",
                    z = 3.0 * s,
                    b = bend * s
                )
            };
            pass_fail(
                parses(&q(1e-20, 0.0)).is_ok() && parses(&q(1e15, 0.0)).is_ok() && parses(&q(1e-20, 0.5)).is_err(),
            )
        },
    ),
    (
        "camera_at_1e-20",
        "a camera 1e-20 from what it looks at is accepted",
        || {
            let t = "[camera]\nposition = [0, 0, 1e-20]\nlook_at = [0, 0, 0]\n[materials.m]\ndiffuse = 1\n[[shapes]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1e-21\nmaterial = \"m\"\n";
            pass_fail(parses(t).is_ok())
        },
    ),
    (
        "f32_resolution_warning",
        "a unit ball at 1e7 gets a warning that names it and the figure; at 1e3 none",
        || {
            let at = |x: &str| {
                let t = format!(
                    "[camera]\nposition = [{x}, 0, 5]\nlook_at = [{x}, 0, 0]\n[materials.m]\ndiffuse = 1\n[[shapes]]\ntype = \"sphere\"\ncenter = [{x}, 0, 0]\nradius = 1\nmaterial = \"m\"\n"
                );
                parses(&t).unwrap().warnings
            };
            let far = at("1e7");
            let ok = far.len() == 1 && far[0].contains("sphere") && far[0].contains("1.000e7") && at("1e3").is_empty();
            pass_fail(ok)
        },
    ),
];

#[test]
fn every_hard_case_holds() {
    let mut failed = Vec::new();
    let mut report = String::from("| case | what it checks | measured | tolerance |\n|---|---|---|---|\n");
    for (name, what, run) in CASES {
        let o = run();
        let ok = o.error <= o.tolerance;
        report += &format!(
            "| `{name}` | {what} | {:.2e} {} | ≤ {:.0e} |\n",
            o.error, o.unit, o.tolerance
        );
        if !ok {
            failed.push(format!("{name}: {} {} > {}", o.error, o.unit, o.tolerance));
        }
    }
    if let Ok(path) = std::env::var("SNELL_STABILITY_REPORT") {
        std::fs::write(path, &report).unwrap();
    }
    assert!(CASES.len() >= 30);
    assert!(
        failed.is_empty(),
        "{} of {} hard cases fail:\n{}",
        failed.len(),
        CASES.len(),
        failed.join("\n")
    );
}

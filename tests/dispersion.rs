//! Dispersion and dielectrics: the Abbe form and published line indices, the image
//! of a thin line through a prism against an independent Snell's-law trace, energy
//! through a slab, total internal reflection inside one packet, adaptive splitting
//! converging to always-split, media nesting and Beer–Lambert absorption.

use crate::common::{render_with, scene};
use glam::Vec3A;
use snell::geometry::Ray;
use snell::integrator::{Integrator, RayCounts};
use snell::ior::{Ior, LAMBDA_C, LAMBDA_D, LAMBDA_F, named_glass};
use snell::options::{Dispersion, RenderOptions};
use snell::scene::Scene;
use snell::settings::RenderSettings;
use snell::spectrum::{WavelengthSampling, Wavelengths};

fn settings_for(s: &Scene, o: RenderOptions) -> RenderSettings {
    RenderSettings::for_scene(&o, s).unwrap()
}

#[test]
fn the_abbe_form_gives_its_nd_and_vd() {
    for (nd, vd) in [(1.5168, 64.17), (2.4175, 55.3), (1.33, 55.7), (1.9, 20.0)] {
        let ior = Ior::from_abbe(nd, vd);
        assert!((ior.eval_f64(LAMBDA_D) - nd).abs() < 1e-12);
        assert!((ior.abbe_number() - vd).abs() < 1e-9, "{}", ior.abbe_number());
    }
    // In a scene file.
    let s = scene(
        r#"
        [camera]
        position = [0, 0, 5]
        look_at = [0, 0, 0]
        [materials.g]
        transmission = 1
        ior = { abbe = { nd = 1.5168, vd = 64.17 } }
        "#,
    );
    assert!((s.materials[0].ior.abbe_number() - 64.17).abs() < 1e-9);
    // A zero or negative Abbe number is refused with its place.
    let bad = Scene::parse(
        "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n[materials.g]\nior = { abbe = { nd = 1.5, vd = 0 } }\n",
        std::path::Path::new("t.toml"),
        std::path::Path::new("."),
    );
    let msg = bad.err().expect("refused").to_string();
    assert!(msg.contains("t.toml:5:") && msg.contains("vd > 0"), "{msg}");
}

#[test]
fn schott_glasses_match_their_published_f_and_c_line_indices() {
    // SCHOTT data sheets: (n_d, n_F, n_C).
    for (name, nd, nf, nc) in [("N-BK7", 1.5168, 1.52238, 1.51432), ("F2", 1.62004, 1.63208, 1.61503)] {
        let g = named_glass(name).unwrap();
        for (lambda, published) in [(LAMBDA_D, nd), (LAMBDA_F, nf), (LAMBDA_C, nc)] {
            let n = g.eval_f64(lambda);
            assert!(
                (n - published).abs() <= 1e-5,
                "{name} at {lambda} nm: {n:.6}, published {published}"
            );
        }
    }
}

/// The prism of the deviation test: an equilateral N-SF11 prism with a vertical axis,
/// a black background, and a thin emissive vertical strip behind it.
const STRIP_X: f32 = -4.0;
const STRIP_HALF: f32 = 0.03;
const STRIP_Z: f32 = -6.0;
/// The prism's cross-section in the xz plane, counter-clockwise: a 30° apex at +x.
const PRISM: [(f32, f32); 3] = [(1.0, 0.0), (-1.0, 0.536), (-1.0, -0.536)];

fn prism_scene() -> Scene {
    let corner = |k: usize| PRISM[k % 3];
    let mut shapes = String::new();
    for k in 0..3 {
        let ((x0, z0), (x1, z1)) = (corner(k), corner(k + 1));
        // Wound so that the normal points out of the prism.
        shapes += &format!(
            "[[shapes]]\ntype = \"quad\"\nvertices = [[{x0}, -3, {z0}], [{x0}, 3, {z0}], [{x1}, 3, {z1}], [{x1}, -3, {z1}]]\nmaterial = \"glass\"\n"
        );
    }
    let (a, b, c) = (corner(0), corner(1), corner(2));
    for (y, tri) in [(3.0, [a, c, b]), (-3.0, [a, b, c])] {
        shapes += &format!(
            "[[shapes]]\ntype = \"triangle\"\nvertices = [[{}, {y}, {}], [{}, {y}, {}], [{}, {y}, {}]]\nmaterial = \"glass\"\n",
            tri[0].0, tri[0].1, tri[1].0, tri[1].1, tri[2].0, tri[2].1
        );
    }
    scene(&format!(
        r#"
        [camera]
        position = [0, 0, 8]
        look_at = [0, 0, 0]
        fov = 20
        resolution = [400, 300]
        [materials.glass]
        transmission = 1
        ior = "N-SF11"
        [materials.strip]
        emission = 1
        [[shapes]]
        type = "quad"
        vertices = [[{x0}, -20, {STRIP_Z}], [{x1}, -20, {STRIP_Z}], [{x1}, 20, {STRIP_Z}], [{x0}, 20, {STRIP_Z}]]
        material = "strip"
        {shapes}
        "#,
        x0 = STRIP_X - STRIP_HALF,
        x1 = STRIP_X + STRIP_HALF,
    ))
}

/// An independent 2-D trace in the xz plane through the same prism, with Snell's law
/// written out: where a ray from the camera lands on the plane of the strip, and its
/// direction there.
fn landing_x(origin: (f64, f64), dir: (f64, f64), n: f64) -> Option<(f64, (f64, f64))> {
    let corner = |k: usize| (PRISM[k % 3].0 as f64, PRISM[k % 3].1 as f64);
    let (mut o, mut d) = (origin, dir);
    let mut inside = false;
    let mut last = usize::MAX;
    for _ in 0..8 {
        // The nearest prism face ahead.
        let mut best: Option<(f64, usize)> = None;
        for k in 0..3 {
            if k == last {
                continue;
            }
            let (p, q) = (corner(k), corner(k + 1));
            let e = (q.0 - p.0, q.1 - p.1);
            let den = d.0 * e.1 - d.1 * e.0;
            if den.abs() < 1e-15 {
                continue;
            }
            let w = (p.0 - o.0, p.1 - o.1);
            let t = (w.0 * e.1 - w.1 * e.0) / den;
            let s = (w.0 * d.1 - w.1 * d.0) / den;
            if t > 1e-9 && (0.0..=1.0).contains(&s) && best.is_none_or(|(bt, _)| t < bt) {
                best = Some((t, k));
            }
        }
        let Some((t, k)) = best else {
            break;
        };
        o = (o.0 + t * d.0, o.1 + t * d.1);
        let (p, q) = (corner(k), corner(k + 1));
        // Outward normal of face k (the prism's centre is the origin).
        let mut nrm = (q.1 - p.1, -(q.0 - p.0));
        let len = (nrm.0 * nrm.0 + nrm.1 * nrm.1).sqrt();
        nrm = (nrm.0 / len, nrm.1 / len);
        if nrm.0 * p.0 + nrm.1 * p.1 < 0.0 {
            nrm = (-nrm.0, -nrm.1);
        }
        let eta = if inside { n } else { 1.0 / n };
        let facing = if inside { (-nrm.0, -nrm.1) } else { nrm }; // on the ray's side
        let cos_i = -(d.0 * facing.0 + d.1 * facing.1);
        let sin2_t = eta * eta * (1.0 - cos_i * cos_i);
        if sin2_t >= 1.0 {
            return None; // total internal reflection: the strip is not seen this way
        }
        let cos_t = (1.0 - sin2_t).sqrt();
        d = (
            eta * d.0 + (eta * cos_i - cos_t) * facing.0,
            eta * d.1 + (eta * cos_i - cos_t) * facing.1,
        );
        inside = !inside;
        last = k;
        if !inside {
            break;
        }
    }
    if inside || d.1 >= 0.0 {
        return None;
    }
    let t = (STRIP_Z as f64 - o.1) / d.1;
    Some((o.0 + t * d.0, d))
}

#[test]
fn a_thin_line_seen_through_a_prism_lands_where_snells_law_says() {
    let s = prism_scene();
    let o = RenderOptions {
        dispersion: Some(Dispersion::Split),
        ..Default::default()
    };
    let set = settings_for(&s, o);
    let integrator = Integrator::new(&s, &set);
    let (w, h) = (set.width, set.height);
    let cam = s.camera.with_resolution(w, h);
    let mut seen = Vec::new();
    for lambda in [420.0f32, 480.0, 540.0, 600.0, 660.0, 720.0] {
        let wl = Wavelengths::fixed(&[lambda]);
        let n = named_glass("N-SF11").unwrap().eval_f64(lambda as f64);
        // snell's columns that see the strip, on the middle row.
        let mut ours = Vec::new();
        let mut expected = Vec::new();
        let mut deviation = Vec::new();
        for x in 0..w {
            let ray = cam.ray(x as f32 + 0.5, h as f32 / 2.0);
            let (l, _) = integrator.camera_ray(&ray, &wl, &mut RayCounts::default());
            if l.0[0] > 0.0 {
                ours.push(x as f64);
            }
            let d0 = (ray.d.x as f64, ray.d.z as f64);
            if let Some((lx, d1)) = landing_x((ray.o.x as f64, ray.o.z as f64), d0, n)
                && (lx - STRIP_X as f64).abs() <= STRIP_HALF as f64
            {
                expected.push(x as f64);
                // The deviation: the angle between the ray's first and last directions.
                let len = (d0.0 * d0.0 + d0.1 * d0.1).sqrt() * (d1.0 * d1.0 + d1.1 * d1.1).sqrt();
                deviation.push(((d0.0 * d1.0 + d0.1 * d1.1) / len).clamp(-1.0, 1.0).acos());
            }
        }
        assert!(
            !expected.is_empty(),
            "the test's geometry must show the strip at {lambda} nm"
        );
        assert!(!ours.is_empty(), "snell shows no strip at {lambda} nm");
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let (a, b) = (mean(&ours), mean(&expected));
        assert!(
            (a - b).abs() <= 1.0,
            "{lambda} nm: snell column {a}, Snell's law column {b}"
        );
        seen.push((lambda, a, mean(&deviation).to_degrees()));
    }
    eprintln!("(nm, snell's image column, deviation °): {seen:?}");
    // Red deviates least: the deviation falls with wavelength, and snell's image of the
    // strip moves steadily across the image with it.
    for pair in seen.windows(2) {
        assert!(pair[1].2 < pair[0].2, "deviation must fall with wavelength: {seen:?}");
        assert!(
            pair[1].1 < pair[0].1,
            "the image must move with the deviation: {seen:?}"
        );
    }
}

/// A slab of glass 0.2 thick in a white furnace.
fn slab(ior: &str) -> Scene {
    scene(&format!(
        r#"
        background = 1
        [render]
        mode = "physical"
        [camera]
        position = [0, 3, 3]
        look_at = [0, 0, 0]
        fov = 10
        resolution = [8, 8]
        [materials.glass]
        transmission = 1
        ior = {ior}
        [[shapes]]
        type = "quad"
        vertices = [[-5, 0, -5], [-5, 0, 5], [5, 0, 5], [5, 0, -5]]
        material = "glass"
        [[shapes]]
        type = "quad"
        vertices = [[-5, -0.2, -5], [5, -0.2, -5], [5, -0.2, 5], [-5, -0.2, 5]]
        material = "glass"
        "#
    ))
}

#[test]
fn a_slab_reflects_plus_transmits_one_per_wavelength() {
    let lambdas: Vec<f32> = (0..16).map(|i| 380.0 + 25.0 * i as f32).collect();
    let wl = Wavelengths::fixed(&lambdas);
    for ior in ["1.5", "\"N-SF11\"", "\"diamond\""] {
        let s = slab(ior);
        for dispersion in [Dispersion::Split, Dispersion::Adaptive] {
            let o = RenderOptions {
                max_depth: Some(24),
                cutoff: Some(0.0),
                dispersion: Some(dispersion),
                ..Default::default()
            };
            let set = settings_for(&s, o);
            let integrator = Integrator::new(&s, &set);
            let cam = s.camera.with_resolution(8, 8);
            let mut counts = RayCounts::default();
            let (l, hit) = integrator.camera_ray(&cam.ray(4.0, 4.0), &wl, &mut counts);
            assert!(hit && counts.refraction > 0 && counts.reflection > 0);
            for (i, lambda) in lambdas.iter().enumerate() {
                assert!(
                    (l.0[i] - 1.0).abs() < 1e-4,
                    "{ior} {dispersion:?} at {lambda} nm: R + T = {}",
                    l.0[i]
                );
            }
        }
    }
}

#[test]
fn total_internal_reflection_splits_a_packet_by_wavelength() {
    // A camera inside a big N-SF11 sphere, its centre ray meeting the surface at an
    // angle between the critical angles of red and of blue. Classic mode, K_T = 1 and a
    // background of 1: a wavelength that gets out sees 1; one totally reflected
    // sees 0 (classic mode casts no mirror ray from inside).
    let glass = named_glass("N-SF11").unwrap();
    let theta = (1.0 / glass.eval_f64(560.0)).asin(); // blue is reflected, red is not
    let radius = 10.0f64;
    let h = radius * theta.sin();
    let s = scene(&format!(
        r#"
        background = 1
        [camera]
        position = [-1, {h}, 0]
        look_at = [5, {h}, 0]
        fov = 1
        resolution = [1, 1]
        [materials.glass]
        transmission = 1
        ior = "N-SF11"
        [[shapes]]
        type = "sphere"
        center = [0, 0, 0]
        radius = {radius}
        material = "glass"
        "#
    ));
    let lambdas: Vec<f32> = (0..32).map(|i| 400.0 + 10.0 * i as f32).collect();
    let wl = Wavelengths::fixed(&lambdas);
    for dispersion in [Dispersion::Split, Dispersion::Adaptive] {
        let set = settings_for(
            &s,
            RenderOptions {
                dispersion: Some(dispersion),
                ..Default::default()
            },
        );
        let integrator = Integrator::new(&s, &set);
        let ray = Ray::new(Vec3A::new(-1.0, h as f32, 0.0), Vec3A::X);
        let mut counts = RayCounts::default();
        let (l, _) = integrator.camera_ray(&ray, &wl, &mut counts);
        // The incidence angle of this ray, from the geometry.
        let x = (radius * radius - h * h).sqrt();
        let sin_i = (Vec3A::new(x as f32, h as f32, 0.0).normalize().cross(Vec3A::X)).length() as f64;
        let (mut reflected, mut out) = (0, 0);
        for (i, lambda) in lambdas.iter().enumerate() {
            let tir = glass.eval_f64(*lambda as f64) * sin_i >= 1.0;
            let expect = if tir { 0.0 } else { 1.0 };
            assert!(
                (l.0[i] - expect).abs() < 1e-6,
                "{dispersion:?} {lambda} nm: {} (TIR {tir})",
                l.0[i]
            );
            if tir { reflected += 1 } else { out += 1 }
        }
        assert!(
            reflected >= 5 && out >= 5,
            "the packet must be mixed: {reflected} reflected, {out} out"
        );
    }
}

#[test]
fn adaptive_splitting_converges_to_always_split() {
    let mut s = Scene::load(&crate::common::data_dir().join("scenes/prism.toml")).unwrap();
    s.camera = s.camera.with_resolution(160, 120);
    let base = RenderOptions {
        width: Some(160),
        height: Some(120),
        spp: Some(1),
        wavelength_sampling: Some(WavelengthSampling::Quadrature),
        ..Default::default()
    };
    let split = render_with(
        &s,
        RenderOptions {
            dispersion: Some(Dispersion::Split),
            ..base.clone()
        },
    );
    let mut errors = Vec::new();
    for tol in [20.0, 5.0, 1.0, 0.2, 0.05, 0.0] {
        let r = render_with(
            &s,
            RenderOptions {
                dispersion: Some(Dispersion::Adaptive),
                dispersion_tolerance: Some(tol),
                ..base.clone()
            },
        );
        let err: f64 = r
            .film
            .xyz
            .iter()
            .zip(&split.film.xyz)
            .map(|(a, b)| (0..3).map(|c| (a[c] - b[c]).abs()).sum::<f64>())
            .sum::<f64>()
            / r.film.xyz.len() as f64;
        errors.push((tol, err, r.counts.refraction));
    }
    eprintln!("adaptive against always-split (tolerance °, mean |ΔXYZ|, refraction rays): {errors:?}");
    for pair in errors.windows(2) {
        assert!(
            pair[1].1 <= pair[0].1 + 1e-9,
            "the error must shrink with the tolerance: {errors:?}"
        );
    }
    assert!(errors[0].1 > 1e-4, "a coarse tolerance must differ: {errors:?}");
    assert_eq!(errors.last().unwrap().1, 0.0, "tolerance 0 is always-split");
    assert!(
        errors[0].2 < split.counts.refraction,
        "a coarse tolerance traces fewer rays"
    );
}

#[test]
fn hero_wavelengths_are_unbiased_in_a_white_furnace() {
    // The furnace sphere: with the hero strategy each pixel is noisy, but the mean
    // over the image is still 1.
    let s = slab("\"N-SF11\"");
    let r = render_with(
        &s,
        RenderOptions {
            dispersion: Some(Dispersion::Hero),
            max_depth: Some(24),
            cutoff: Some(0.0),
            width: Some(32),
            height: Some(32),
            spp: Some(16),
            ..Default::default()
        },
    );
    let mean = r.film.xyz.iter().map(|v| v[1]).sum::<f64>() / r.film.xyz.len() as f64;
    assert!((mean - 1.0).abs() < 0.02, "hero mean Y = {mean}");
    assert!(r.counts.splits > 0);
}

/// A sphere of `inner` nested in a sphere of `outer`, camera looking through both.
fn nested(outer: &str, inner: &str, inner_radius: f32) -> Scene {
    scene(&format!(
        r#"
        background = 1
        [camera]
        position = [0, 0, 6]
        look_at = [0, 0, 0]
        fov = 30
        resolution = [32, 32]
        [materials.outer]
        transmission = 1
        {outer}
        [materials.inner]
        transmission = 1
        {inner}
        [[shapes]]
        type = "sphere"
        center = [0, 0, 0]
        radius = 1
        material = "outer"
        [[shapes]]
        type = "sphere"
        center = [0, 0, 0]
        radius = {inner_radius}
        material = "inner"
        "#
    ))
}

#[test]
fn an_air_bubble_in_glass_refracts_as_glass_to_air() {
    // Along the axis every interface is at normal incidence, and off it the bubble
    // bends rays as a glass–air interface: compare a bubble of n = 1 in glass with
    // the same glass ball with no bubble, and with a "bubble" of glass (no interface).
    let with_bubble = nested("ior = 1.5", "ior = 1.0\npriority = 1", 0.5);
    let same_glass = nested("ior = 1.5", "ior = 1.5\npriority = 1", 0.5);
    let ball = scene(
        r#"
        background = 1
        [camera]
        position = [0, 0, 6]
        look_at = [0, 0, 0]
        fov = 30
        resolution = [32, 32]
        [materials.outer]
        transmission = 1
        ior = 1.5
        [[shapes]]
        type = "sphere"
        center = [0, 0, 0]
        radius = 1
        material = "outer"
        "#,
    );
    let o = RenderOptions {
        spp: Some(1),
        ..Default::default()
    };
    let a = render_with(&same_glass, o.clone());
    let b = render_with(&ball, o.clone());
    // A nested sphere of the same glass is optically absent (classic K_T = 1 on every
    // surface, so only the directions matter).
    for (p, q) in a.film.xyz.iter().zip(&b.film.xyz) {
        assert!((p[1] - q[1]).abs() < 1e-5, "same-index nesting changed the image");
    }
    // Inside the glass, a ray meeting the bubble sees η = 1.5 / 1 (the medium stack),
    // so past 41.8° it is totally reflected, and classic mode, with K_S = 0, shows
    // black there: a dark ring. The solid–air rule would see 1 / 1 there, and no ring.
    let c = render_with(&with_bubble, o);
    let dark = |r: &snell::render::Rendered| r.film.xyz.iter().filter(|v| v[1] < 0.05).count();
    assert_eq!(dark(&a), 0);
    assert!(
        dark(&c) > 10,
        "the bubble's ring of total internal reflection: {} dark pixels",
        dark(&c)
    );
}

#[test]
fn beer_lambert_dims_refracted_and_shadow_rays_by_the_path_length() {
    // A ball of radius 1 with σ_a = 0.5, index 1 (no bending): through its centre the
    // path is 2 long, so the transmitted radiance is e^−1.
    let s = scene(
        r#"
        background = 1
        [camera]
        position = [0, 0, 6]
        look_at = [0, 0, 0]
        fov = 0.5
        resolution = [1, 1]
        [materials.tinted]
        transmission = 1
        absorption = 0.5
        [[shapes]]
        type = "sphere"
        center = [0, 0, 0]
        radius = 1
        material = "tinted"
        "#,
    );
    let r = render_with(&s, RenderOptions::default());
    let y = r.film.xyz[0][1];
    assert!(
        (y - (-1.0f64).exp()).abs() < 2e-4,
        "Y = {y}, e^-1 = {}",
        (-1.0f64).exp()
    );

    // The same ball over a white floor lit from straight above, seen from above
    // through the ball: the eye ray crosses 2 units of it (e^−1) and so does the
    // shadow ray from the floor to the light (e^−1), K_T = 1 at every surface.
    let floor_above = scene(
        r#"
        [camera]
        position = [0.0, 5, 0.0001]
        look_at = [0, -2, 0]
        up = [0, 0, 1]
        fov = 0.2
        resolution = [1, 1]
        [materials.tinted]
        transmission = 1
        absorption = 0.5
        [materials.white]
        diffuse = 1
        [[lights]]
        type = "point"
        position = [0, 10, 0]
        intensity = 1
        falloff = "none"
        [[shapes]]
        type = "sphere"
        center = [0, 0, 0]
        radius = 1
        material = "tinted"
        [[shapes]]
        type = "quad"
        vertices = [[-5, -2, -5], [-5, -2, 5], [5, -2, 5], [5, -2, -5]]
        material = "white"
        "#,
    );
    let y = render_with(&floor_above, RenderOptions::default()).film.xyz[0][1];
    assert!(
        (y - (-2.0f64).exp()).abs() < 2e-3,
        "Y = {y}, e^-2 = {}",
        (-2.0f64).exp()
    );
}

#[test]
fn a_transmittance_colour_at_a_distance_sets_the_absorption() {
    let s = scene(
        r#"
        [camera]
        position = [0, 0, 6]
        look_at = [0, 0, 0]
        [materials.g]
        transmission = 1
        transmittance = 0.25
        transmittance_distance = 2
        "#,
    );
    // σ = −ln(0.25) / 2 = ln 2.
    let sigma = s.materials[0].absorption.eval(550.0);
    assert!((sigma - std::f32::consts::LN_2).abs() < 1e-6, "σ = {sigma}");
}

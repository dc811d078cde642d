//! The shading recursion against hand-worked and analytic expectations.

use crate::common::{data_dir, render_with, scene, settings};
use glam::Vec3A;
use snell::geometry::Ray;
use snell::integrator::{Integrator, RayCounts};
use snell::options::RenderOptions;
use snell::scene::Scene;
use snell::spectrum::{WavelengthSampling, Wavelengths, cie_cmf};

/// Two parallel K_S = 0.5 mirrors 2 apart, a camera between them looking at one.
fn mirrors() -> Scene {
    scene(
        r#"
        [camera]
        position = [0, 0, 0]
        look_at = [0, 0, -1]
        fov = 10
        resolution = [8, 8]

        [materials.mirror]
        specular = 0.5

        [[shapes]]
        type = "quad"
        vertices = [[-50, -50, -1], [50, -50, -1], [50, 50, -1], [-50, 50, -1]]
        material = "mirror"

        [[shapes]]
        type = "quad"
        vertices = [[-50, -50, 1], [-50, 50, 1], [50, 50, 1], [50, -50, 1]]
        material = "mirror"
        "#,
    )
}

#[test]
fn cutoff_casts_exactly_the_rays_the_seed_rule_predicts() {
    let s = mirrors();
    // The seed rule: a child is cast while cutoff / K_S^k stays at most 1, i.e. while
    // 0.5^k >= cutoff; and never past the depth limit (the camera ray is depth 1).
    let predicted = |cutoff: f64, max_depth: u32| {
        let mut k = 0u32;
        while k + 1 < max_depth && 0.5f64.powi(k as i32 + 1) >= cutoff {
            k += 1;
        }
        k as u64
    };
    for (cutoff, depth) in [(0.1, 20), (0.1, 3), (0.125, 20), (0.13, 20), (0.0, 6), (0.6, 20)] {
        let r = render_with(
            &s,
            RenderOptions {
                cutoff: Some(cutoff),
                max_depth: Some(depth),
                ..Default::default()
            },
        );
        let pixels = 64;
        assert_eq!(r.counts.camera, pixels, "cutoff {cutoff}");
        assert_eq!(
            r.counts.reflection,
            pixels * predicted(cutoff, depth),
            "cutoff {cutoff} depth {depth}"
        );
        assert_eq!((r.counts.refraction, r.counts.shadow, r.counts.splits), (0, 0, 0));
    }
    // The case the issue names: K_S = 0.5, cutoff 0.1 gives 3 reflections per camera ray.
    assert_eq!(predicted(0.1, 20), 3);
}

/// A diffuse sphere of radius 2 with a point light of intensity 3 at its centre, seen
/// from the centre.
fn lit_sphere(mode: &str) -> Scene {
    scene(&format!(
        r#"
        [render]
        mode = "{mode}"
        [camera]
        position = [0, 0, 0]
        look_at = [0.3, 0.2, -1]
        fov = 90
        resolution = [16, 12]
        [materials.wall]
        diffuse = 0.5
        [[lights]]
        type = "point"
        position = [0, 0, 0]
        intensity = 3
        [[shapes]]
        type = "sphere"
        center = [0, 0, 0]
        radius = 2
        material = "wall"
        "#
    ))
}

#[test]
fn point_light_at_the_centre_of_a_diffuse_sphere_gives_the_analytic_radiance() {
    let cmf = cie_cmf();
    let x_over_y = cmf.iter().map(|c| c[0]).sum::<f64>() / cmf.iter().map(|c| c[1]).sum::<f64>();
    // Irradiance I/r² at normal incidence; classic L = K_D E, physical L = (K_D/π) E.
    for (mode, expected) in [
        ("classic", 0.5 * 3.0 / 4.0),
        ("physical", 0.5 / std::f64::consts::PI * 3.0 / 4.0),
    ] {
        let s = lit_sphere(mode);
        let r = render_with(
            &s,
            RenderOptions {
                wavelength_sampling: Some(WavelengthSampling::Quadrature),
                ..Default::default()
            },
        );
        for (i, xyz) in r.film.xyz.iter().enumerate() {
            assert!(
                (xyz[1] - expected).abs() <= 1e-5 * expected,
                "{mode} pixel {i}: Y = {} expected {expected}",
                xyz[1]
            );
            assert!(
                (xyz[0] / xyz[1] - x_over_y).abs() < 1e-4,
                "{mode}: a constant spectrum has X/Y = ∫x̄/∫ȳ"
            );
        }
        assert_eq!(r.counts.shadow, r.counts.camera, "one unblocked shadow ray per hit");
    }
}

/// A floor under a point light, seen from above, with an optional extra shape.
fn floor_scene(extra: &str) -> Scene {
    scene(&format!(
        r#"
        [camera]
        position = [0, 2.5, 3]
        look_at = [0, 0, 0]
        fov = 50
        resolution = [48, 36]
        [materials.floor]
        diffuse = {{ rgb = [0.7, 0.6, 0.4] }}
        specular = 0.3
        exponent = 10
        [materials.ghost]
        transmission = 1
        ior = 1
        [materials.half]
        transmission = 0.5
        [[lights]]
        type = "point"
        position = [0, 3, 0]
        intensity = {{ illuminant = "D65", scale = 9 }}
        [[shapes]]
        type = "quad"
        vertices = [[-5, 0, -5], [-5, 0, 5], [5, 0, 5], [5, 0, -5]]
        material = "floor"
        {extra}
        "#
    ))
}

const SPHERE_AT: &str = r#"
        [[shapes]]
        type = "sphere"
        center = [0, 1.2, 0]
        radius = 0.6
        material = "MATERIAL"
"#;

#[test]
fn an_ior_1_fully_transmissive_object_is_invisible_and_casts_no_shadow() {
    let o = || RenderOptions {
        wavelength_sampling: Some(WavelengthSampling::Quadrature),
        spp: Some(2),
        ..Default::default()
    };
    let without = render_with(&floor_scene(""), o());
    let ghost = render_with(&floor_scene(&SPHERE_AT.replace("MATERIAL", "ghost")), o());
    let half = render_with(&floor_scene(&SPHERE_AT.replace("MATERIAL", "half")), o());
    let peak = without.film.xyz.iter().map(|p| p[1]).fold(0.0, f64::max);
    let max_diff = |a: &snell::render::Rendered, b: &snell::render::Rendered| {
        a.film
            .xyz
            .iter()
            .zip(&b.film.xyz)
            .flat_map(|(p, q)| (0..3).map(move |c| (p[c] - q[c]).abs()))
            .fold(0.0, f64::max)
    };
    assert!(
        max_diff(&without, &ghost) <= 1e-5 * peak,
        "ghost differs by {}",
        max_diff(&without, &ghost)
    );
    // The ghost really is in view and in the light's path: a K_T = 0.5 sphere there
    // shows, and its shadow darkens the floor.
    assert!(ghost.counts.refraction > 0);
    assert!(max_diff(&without, &half) > 0.05 * peak);
}

/// Radiance of one ray at a packet, through the renderer's integrator.
fn radiance(s: &Scene, ray: Ray, wl: &Wavelengths) -> snell::spectrum::SampledSpectrum {
    let set = settings(s, RenderOptions::default());
    let mut counts = RayCounts::default();
    Integrator::new(s, &set).camera_ray(&ray, wl, &mut counts).0
}

#[test]
fn a_kt_half_pane_halves_the_shadow_at_every_wavelength() {
    let pane = |material: &str| {
        format!(
            r#"
        [materials.spectral]
        transmission = {{ samples = [[360, 0.1], [600, 0.5], [830, 0.9]] }}
        [[shapes]]
        type = "quad"
        vertices = [[-1, 1.5, -1], [1, 1.5, -1], [1, 1.5, 1], [-1, 1.5, 1]]
        material = "{material}"
        "#
        )
    };
    let lambdas: Vec<f32> = (0..32).map(|i| 365.0 + 14.6 * i as f32).collect();
    let wl = Wavelengths::fixed(&lambdas);
    // A camera ray to the floor under the pane that does not itself cross the pane.
    let target = Vec3A::new(0.1, 0.0, 0.2);
    let origin = Vec3A::new(4.0, 0.5, 0.2);
    let ray = Ray::new(origin, (target - origin).normalize());
    let open = radiance(&floor_scene(""), ray, &wl);
    let halved = radiance(&floor_scene(&pane("half")), ray, &wl);
    let filtered = radiance(&floor_scene(&pane("spectral")), ray, &wl);
    let kt = |l: f32| {
        if l < 600.0 {
            0.1 + 0.4 * (l - 360.0) / 240.0
        } else {
            0.5 + 0.4 * (l - 600.0) / 230.0
        }
    };
    for (i, l) in lambdas.iter().enumerate() {
        assert!(open.0[i] > 0.0);
        assert!(
            (halved.0[i] / open.0[i] - 0.5).abs() < 1e-6,
            "λ={l}: {} / {}",
            halved.0[i],
            open.0[i]
        );
        assert!(
            (filtered.0[i] / open.0[i] - kt(*l)).abs() < 1e-4,
            "λ={l}: ratio {}",
            filtered.0[i] / open.0[i]
        );
    }
}

#[test]
fn a_transmissive_sphere_multiplies_its_kt_at_both_crossings() {
    let lambdas = [450.0, 550.0, 650.0];
    let wl = Wavelengths::fixed(&lambdas);
    let origin = Vec3A::new(4.0, 0.5, 0.0);
    let ray = Ray::new(origin, (Vec3A::ZERO - origin).normalize());
    let open = radiance(&floor_scene(""), ray, &wl);
    let shadowed = radiance(&floor_scene(&SPHERE_AT.replace("MATERIAL", "half")), ray, &wl);
    for i in 0..3 {
        assert!((shadowed.0[i] / open.0[i] - 0.25).abs() < 1e-6);
    }
}

#[test]
fn an_opaque_occluder_blocks_the_light() {
    let wl = Wavelengths::fixed(&[550.0]);
    let origin = Vec3A::new(4.0, 0.5, 0.0);
    let ray = Ray::new(origin, (Vec3A::ZERO - origin).normalize());
    let blocked = radiance(&floor_scene(&SPHERE_AT.replace("MATERIAL", "floor")), ray, &wl);
    assert_eq!(blocked.0[0], 0.0);
}

#[test]
fn constant_ior_scenes_never_split_and_dispersive_ones_do() {
    let room = Scene::load(&data_dir().join("scenes/room.toml")).unwrap();
    let small = RenderOptions {
        width: Some(64),
        height: Some(48),
        spp: Some(1),
        ..Default::default()
    };
    let r = render_with(&room, small.clone());
    assert!(r.counts.refraction > 0, "the room's glass sphere is in view");
    assert_eq!(r.counts.splits, 0);
    assert!(!room.has_dispersion());
    assert_eq!(
        settings(&room, RenderOptions::default()).wavelengths,
        32,
        "default packet without dispersion"
    );

    let prism = Scene::load(&data_dir().join("scenes/prism.toml")).unwrap();
    assert!(prism.has_dispersion());
    assert_eq!(
        settings(&prism, RenderOptions::default()).wavelengths,
        16,
        "default packet with dispersion"
    );
    let r = render_with(&prism, small);
    assert!(r.counts.splits > 0);
}

/// A glass sphere in a uniform white "furnace": every path ends in the background.
fn furnace(ior: &str) -> Scene {
    scene(&format!(
        r#"
        background = 1
        [render]
        mode = "physical"
        [camera]
        position = [0, 0, 4]
        look_at = [0, 0, 0]
        fov = 40
        resolution = [24, 24]
        [materials.glass]
        transmission = 1
        ior = {ior}
        [[shapes]]
        type = "sphere"
        center = [0, 0, 0]
        radius = 1
        material = "glass"
        "#
    ))
}

#[test]
fn physical_dielectrics_conserve_energy_in_a_white_furnace() {
    // Fresnel: K_S = F and K_T = 1 − F at every wavelength, so with no absorption the
    // sphere must vanish into a background of radiance 1, dispersive or not.
    for ior in ["1.5", "\"N-SF11\""] {
        let s = furnace(ior);
        // Always split: a packet kept together follows one direction, which can trap
        // a wavelength near the critical angle (docs/dispersion.md).
        let deep = RenderOptions {
            wavelength_sampling: Some(WavelengthSampling::Quadrature),
            max_depth: Some(24),
            cutoff: Some(0.0),
            dispersion: Some(snell::options::Dispersion::Split),
            ..Default::default()
        };
        let r = render_with(&s, deep.clone());
        assert!(r.counts.refraction > 0 && r.counts.reflection > 0);
        for (i, xyz) in r.film.xyz.iter().enumerate() {
            assert!((xyz[1] - 1.0).abs() < 1e-4, "ior {ior}, pixel {i}: Y = {}", xyz[1]);
        }
        // Shallow, the energy left inside the sphere is lost: the check can fail.
        let shallow = render_with(
            &s,
            RenderOptions {
                max_depth: Some(2),
                ..deep
            },
        );
        let centre = shallow.film.xyz[12 * 24 + 12][1];
        assert!(
            centre < 0.1,
            "ior {ior}: only the Fresnel reflection should remain, got {centre}"
        );
    }
}

/// A piecewise-linear spectrum through `(λ, value)` knots, held flat past the ends.
fn linear(knots: &[(f64, f64)], l: f64) -> f64 {
    let i = knots.partition_point(|k| k.0 <= l).clamp(1, knots.len() - 1);
    let ((l0, v0), (l1, v1)) = (knots[i - 1], knots[i]);
    v0 + (v1 - v0) * ((l - l0) / (l1 - l0)).clamp(0.0, 1.0)
}

/// Many point lights of few and of many spectra over a diffuse and Phong floor, some
/// behind a spectral K_T pane and one behind an opaque ball: the shading point sums
/// its unshadowed lights of one spectrum as scalar weights (up to eight spectra) and
/// the rest one by one. Each wavelength must match the Whitted sum worked out here
/// in f64, light by light.
#[test]
fn many_lights_of_shared_and_distinct_spectra_sum_to_the_whitted_terms() {
    let diffuse = [(360.0, 0.2), (550.0, 0.7), (830.0, 0.4)];
    let specular = [(360.0, 0.5), (830.0, 0.1)];
    let pane_kt = [(360.0, 0.9), (600.0, 0.3), (830.0, 0.6)];
    let warm = [(360.0, 0.5), (500.0, 3.0), (830.0, 1.5)];
    let knots = |k: &[(f64, f64)]| {
        let v: Vec<String> = k.iter().map(|(l, v)| format!("[{l}, {v}]")).collect();
        format!("{{ samples = [{}] }}", v.join(", "))
    };
    // (position, spectrum): three lights share `warm`, two share the constant 2, and
    // nine have spectra of their own, so there are more spectra than groups.
    type Knots = Vec<(f64, f64)>;
    let mut lights: Vec<([f64; 3], Knots)> = vec![
        ([0.3, 3.0, 0.1], warm.to_vec()),
        ([5.0, 2.0, -1.0], warm.to_vec()),
        ([-4.0, 3.0, 0.2], warm.to_vec()),
        ([-0.2, 4.0, 0.5], vec![(360.0, 2.0), (830.0, 2.0)]),
        ([2.0, 1.0, 4.0], vec![(360.0, 2.0), (830.0, 2.0)]),
    ];
    for k in 0..9 {
        let a = k as f64 * 0.7;
        let c = 0.5 + 0.15 * k as f64;
        lights.push((
            [3.0 * a.cos(), 2.0 + 0.3 * k as f64, 3.0 * a.sin()],
            vec![(360.0, c), (830.0, c)],
        ));
    }
    let mut text = String::from(
        r#"
        [camera]
        position = [4, 0.5, 0.2]
        look_at = [0, 0, 0]
        [materials.floor]
        diffuse = DIFFUSE
        specular = SPECULAR
        exponent = 7
        [materials.pane]
        transmission = PANE
        [materials.ball]
        diffuse = 0.5
        [[shapes]]
        type = "quad"
        vertices = [[-20, 0, -20], [-20, 0, 20], [20, 0, 20], [20, 0, -20]]
        material = "floor"
        [[shapes]]
        type = "quad"
        vertices = [[-1, 1.5, -1], [1, 1.5, -1], [1, 1.5, 1], [-1, 1.5, 1]]
        material = "pane"
        [[shapes]]
        type = "sphere"
        center = [-1.95, 1.5, 0.2]
        radius = 0.3
        material = "ball"
        "#,
    )
    .replace("DIFFUSE", &knots(&diffuse))
    .replace("SPECULAR", &knots(&specular))
    .replace("PANE", &knots(&pane_kt));
    for (p, spectrum) in &lights {
        text += &format!(
            "[[lights]]\ntype = \"point\"\nposition = [{}, {}, {}]\nintensity = {}\n",
            p[0],
            p[1],
            p[2],
            knots(spectrum)
        );
    }
    let s = scene(&text);
    let lambdas: Vec<f32> = (0..32).map(|i| 365.0 + 14.6 * i as f32).collect();
    let wl = Wavelengths::fixed(&lambdas);
    let hit = glam::DVec3::new(0.1, 0.0, 0.2);
    let origin = glam::DVec3::new(4.0, 0.5, 0.2);
    let d = (hit - origin).normalize();
    let ray = Ray::new(origin.as_vec3a(), d.as_vec3a());
    let got = radiance(&s, ray, &wl);

    let n = glam::DVec3::Y;
    let (mut behind_pane, mut blocked) = (0, 0);
    for (i, &l) in lambdas.iter().enumerate() {
        let l = f64::from(l);
        let mut expected = 0.0;
        for (p, spectrum) in &lights {
            let to = glam::DVec3::from_array(*p) - hit;
            let wi = to.normalize();
            // The segment to the light crosses the pane's plane inside the pane, or
            // passes the ball.
            let at_pane = hit + to * (1.5 / to.y);
            let through_pane = to.y > 1.5 && at_pane.x.abs() < 1.0 && at_pane.z.abs() < 1.0;
            let ball = glam::DVec3::new(-1.95, 1.5, 0.2);
            let closest = hit + to * ((ball - hit).dot(to) / to.length_squared()).clamp(0.0, 1.0);
            if closest.distance(ball) < 0.3 {
                blocked += usize::from(i == 0);
                continue;
            }
            let r = 2.0 * wi.dot(n) * n - wi;
            let phong = (-d).dot(r).max(0.0).powf(7.0);
            let mut term = (linear(&diffuse, l) * wi.dot(n) + linear(&specular, l) * phong) * linear(spectrum, l)
                / to.length_squared();
            if through_pane {
                behind_pane += usize::from(i == 0);
                term *= linear(&pane_kt, l);
            }
            expected += term;
        }
        let g = f64::from(got.0[i]);
        assert!(
            (g - expected).abs() <= 2e-6 * expected,
            "λ={l}: {g} against {expected} (relative {:e})",
            (g - expected).abs() / expected
        );
    }
    assert!(
        behind_pane >= 2 && blocked == 1,
        "pane {behind_pane}, blocked {blocked}"
    );
}

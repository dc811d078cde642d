//! Colour under every light: RGB emitters and absorption without clamps, the
//! scene-driven wavelength density (unbiased, following the lines, uniform where the
//! scene is flat), and renders that repeat bit for bit with it.

use crate::common::{data_dir, render_with, scene, snell_bin};
use glam::{DMat3, DVec3};
use snell::colour::{ColourSpace, linear_srgb_from_xyz};
use snell::options::RenderOptions;
use snell::sampler::SampleRng;
use snell::scene::{SpectrumKind, parse_spectrum};
use snell::spectrum::*;
use std::path::Path;

fn spectrum(text: &str, kind: SpectrumKind) -> Spectrum {
    parse_spectrum(text, kind, Path::new(".")).unwrap()
}

/// Linear sRGB of a spectrum by the 1 nm sum.
fn rgb_1nm(s: &Spectrum) -> [f64; 3] {
    linear_srgb_from_xyz(s.xyz())
}

fn close(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
    a.iter().zip(b).all(|(a, b)| (a - b).abs() <= tol * b.abs().max(1.0))
}

#[test]
fn rgb_emitters_keep_their_luminance_and_chromaticity_at_any_brightness() {
    // What docs/scene-format.md promises: the emitter's XYZ is the linear sRGB colour's,
    // by the IEC 61966-2-1 matrix that snell's sRGB output uses.
    let m = DMat3::from_cols_array_2d(&ColourSpace::LinearSrgb.rgb_from_xyz()).transpose();
    let xyz_of = |rgb: [f64; 3]| m.inverse() * DVec3::from(rgb);
    let xy = |v: DVec3| [v.x / (v.x + v.y + v.z), v.y / (v.x + v.y + v.z)];
    for (text, rgb) in [
        ("{ rgb = [1, 1, 0.99], scale = 5 }", [5.0, 5.0, 4.95]),
        ("{ rgb = [1, 1, 1], scale = 5 }", [5.0, 5.0, 5.0]),
        ("{ rgb = [3, 0.5, 0.1] }", [3.0, 0.5, 0.1]),
        ("{ rgb = [0.2, 40, 7] }", [0.2, 40.0, 7.0]),
    ] {
        let e = spectrum(text, SpectrumKind::Illuminant);
        let (got, want) = (DVec3::from(e.xyz()), xyz_of(rgb));
        assert!(
            (got.y - want.y).abs() <= 1e-4 * want.y,
            "{text}: Y = {}, expected {}",
            got.y,
            want.y
        );
        let (a, b) = (xy(got), xy(want));
        assert!(
            (a[0] - b[0]).abs() <= 1e-4 && (a[1] - b[1]).abs() <= 1e-4,
            "{text}: xy {a:?}, expected {b:?}"
        );
        assert!(e.min_value() >= 0.0);
    }
    // Non-grey colours come back exactly in linear sRGB (the calibrated basis).
    let e = spectrum("{ rgb = [3, 0.5, 0.1] }", SpectrumKind::Illuminant);
    assert!(close(rgb_1nm(&e), [3.0, 0.5, 0.1], 1e-4), "{:?}", rgb_1nm(&e));
    // The two whites of the issue: 1 % less blue is not 5x dimmer
    let a = spectrum("{ rgb = [1, 1, 0.99], scale = 5 }", SpectrumKind::Illuminant).luminance();
    let b = spectrum("{ rgb = [1, 1, 1], scale = 5 }", SpectrumKind::Illuminant).luminance();
    assert!((a / b - 0.999278).abs() < 1e-4, "{a} against {b}");
}

#[test]
fn reflectances_stay_in_0_1_and_absorption_is_linear_in_rgb() {
    let r = spectrum("{ rgb = [3, 0.5, 0.1] }", SpectrumKind::Reflectance);
    assert!(r.max_value() <= 1.0 && r.min_value() >= 0.0);
    let strong = spectrum("{ rgb = [3, 2, 0.5] }", SpectrumKind::Coefficient);
    let weak = spectrum("{ rgb = [1, 0.6666667, 0.16666667] }", SpectrumKind::Coefficient);
    assert!(strong.max_value() > 2.9, "σ_a is clamped: max {}", strong.max_value());
    for l in 360..=830 {
        let (s, w) = (strong.eval(l as f32), weak.eval(l as f32));
        assert!((s - 3.0 * w).abs() <= 1e-5 * s.max(1.0), "{l} nm: {s} against 3 × {w}");
    }
}

#[test]
fn an_rgb_emitter_renders_as_its_rgb() {
    // A bright emissive quad filling the view, nothing else: the pixel is its RGB.
    let s = scene(
        r#"
        [camera]
        position = [0, 0, 5]
        look_at = [0, 0, 0]
        fov = 10
        resolution = [8, 8]
        [materials.lamp]
        emission = { rgb = [3, 0.5, 0.1] }
        [[shapes]]
        type = "quad"
        vertices = [[-5, -5, 0], [5, -5, 0], [5, 5, 0], [-5, 5, 0]]
        material = "lamp"
        "#,
    );
    let r = render_with(
        &s,
        RenderOptions {
            spp: Some(64),
            ..Default::default()
        },
    );
    let mean = r
        .film
        .xyz
        .iter()
        .fold([0.0; 3], |a, x| [a[0] + x[0], a[1] + x[1], a[2] + x[2]]);
    let rgb = linear_srgb_from_xyz(mean.map(|v| v / r.film.xyz.len() as f64));
    // Before, the upsampling clamped this to (1.09, 0.52, 0.14).
    assert!(close(rgb, [3.0, 0.5, 0.1], 2e-3), "{rgb:?}");
}

/// The packet of each jitter level, in order: every packet the sampler can draw.
fn all_packets(s: &WavelengthSampler) -> Vec<&Wavelengths> {
    (0..JITTER_LEVELS)
        .map(|q| s.sample((q as f32 + 0.5) / JITTER_LEVELS as f32))
        .collect()
}

#[test]
fn scene_sampling_is_unbiased_under_spiky_lights() {
    for (light, n) in [
        (Illuminant::F11, 32),
        (Illuminant::LedRgb1, 16),
        (Illuminant::F2, 8),
        (Illuminant::D65, 32),
    ] {
        let e = illuminant(light);
        let emitters = Emitters::of([e]).unwrap();
        let sampler = WavelengthSampler::new(WavelengthSampling::Scene, n, Some(&emitters));
        for rgb in [[0.8, 0.3, 0.1], [0.1, 0.5, 0.9], [1.0, 1.0, 1.0]] {
            let r = rgb_reflectance(rgb);
            let lit = Spectrum::from_fn(|l| (e.eval(l as f32) * r.eval(l as f32)) as f64);
            let truth = lit.xyz();
            // The exact expectation: the jitter is uniform over the packets.
            let packets = all_packets(&sampler);
            let mut mean = [0.0; 3];
            for wl in &packets {
                let xyz = wl.to_xyz(&lit.sample(wl));
                (0..3).for_each(|k| mean[k] += xyz[k] / packets.len() as f64);
            }
            assert!(
                close(mean, truth, 2e-4),
                "{light:?} {rgb:?}: E = {mean:?}, 1 nm {truth:?}"
            );
            // And the mean over many random draws converges to it (5 standard errors).
            let mut rng = SampleRng::new(11, 0, 0);
            let draws = 4000;
            let ys: Vec<f64> = (0..draws)
                .map(|_| {
                    let wl = sampler.sample(rng.uniform());
                    wl.to_xyz(&lit.sample(wl))[1]
                })
                .collect();
            let m = ys.iter().sum::<f64>() / draws as f64;
            let sd = (ys.iter().map(|y| (y - m).powi(2)).sum::<f64>() / (draws - 1) as f64).sqrt();
            assert!(
                (m - truth[1]).abs() <= 5.0 * sd / (draws as f64).sqrt() + 2e-4 * truth[1],
                "{light:?}: {m} against {}",
                truth[1]
            );
        }
    }
}

#[test]
fn the_density_follows_the_lines_of_a_fluorescent_lamp() {
    let emitters = Emitters::of([illuminant(Illuminant::F11)]).unwrap();
    let sampler = WavelengthSampler::new(WavelengthSampling::Scene, 32, Some(&emitters));
    let alpha = sampler.scene_weight().unwrap();
    assert!(alpha > 0.0, "F11 chose uniform sampling");
    // F11's terbium line at 545 nm: far more lanes within 540–550 nm than uniform's share.
    let near = all_packets(&sampler)
        .iter()
        .flat_map(|wl| wl.lambda[..wl.n].to_vec())
        .filter(|l| (540.0..550.0).contains(l))
        .count() as f64
        / JITTER_LEVELS as f64;
    let uniform = 32.0 * 10.0 / 470.0;
    assert!(
        near > 2.0 * uniform,
        "{near} lanes per packet near 545 nm, uniform gives {uniform}"
    );
    // Lanes stay in wavelength order (adaptive dispersion groups neighbours).
    for wl in all_packets(&sampler) {
        assert!(wl.lambda[..wl.n].windows(2).all(|w| w[0] <= w[1]));
    }
}

const FLAT_LIT: &str = r#"
[camera]
position = [0, 1, 6]
look_at = [0, 0, 0]
fov = 40
resolution = [48, 36]
[[lights]]
type = "point"
position = [2, 4, 3]
intensity = 20
[materials.red]
diffuse = { rgb = [0.8, 0.2, 0.1] }
specular = 0.2
[materials.glass]
transmission = 0.9
specular = 0.1
ior = 1.5
[[shapes]]
type = "sphere"
center = [-0.8, 0, 0]
radius = 0.7
material = "red"
[[shapes]]
type = "sphere"
center = [0.8, 0, 0]
radius = 0.7
material = "glass"
"#;

#[test]
fn a_scene_with_flat_emitters_renders_exactly_as_uniform_sampling() {
    // Flat lights say nothing about where the light is: the scene density is uniform
    // and the image is stratified sampling's, bit for bit.
    let s = scene(FLAT_LIT);
    for spp in [1, 4] {
        let run = |mode| {
            render_with(
                &s,
                RenderOptions {
                    spp: Some(spp),
                    wavelength_sampling: Some(mode),
                    ..Default::default()
                },
            )
        };
        let default = render_with(
            &s,
            RenderOptions {
                spp: Some(spp),
                ..Default::default()
            },
        );
        let stratified = run(WavelengthSampling::Stratified);
        assert_eq!(default.film.xyz, stratified.film.xyz, "spp {spp}");
        assert_eq!(default.film.xyz, run(WavelengthSampling::Scene).film.xyz);
    }
    // The check can fail: an F11 light changes the packets, and so the image.
    let f11 = FLAT_LIT.replace("intensity = 20", "intensity = { illuminant = \"F11\", scale = 20 }");
    let s = scene(&f11);
    let scene_mode = render_with(&s, RenderOptions::default());
    let uniform = render_with(
        &s,
        RenderOptions {
            wavelength_sampling: Some(WavelengthSampling::Stratified),
            ..Default::default()
        },
    );
    assert_ne!(scene_mode.film.xyz, uniform.film.xyz);
}

#[test]
fn scene_sampling_gives_the_same_bits_on_1_and_2_threads() {
    let dir = tempfile::tempdir().unwrap();
    let text = FLAT_LIT.replace(
        "intensity = 20",
        "intensity = { illuminant = \"LED-RGB1\", scale = 20 }",
    );
    let path = dir.path().join("led.toml");
    std::fs::write(&path, text).unwrap();
    let mut files = Vec::new();
    for threads in ["1", "2"] {
        let out = dir.path().join(format!("t{threads}.exr"));
        let o = std::process::Command::new(snell_bin())
            .args(["render", path.to_str().unwrap(), "-o", out.to_str().unwrap(), "-q"])
            .args(["--spp", "4", "--threads", threads])
            .env("SOURCE_DATE_EPOCH", "1700000000")
            .current_dir(data_dir())
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        files.push(std::fs::read(out).unwrap());
    }
    assert_eq!(files[0], files[1]);
}

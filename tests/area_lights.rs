//! Sphere and rectangle lights: the penumbra of a sphere light over a plane against
//! its analytic unoccluded fraction, the irradiance under a square light against a
//! quadrature of its definition, transmissive soft shadows, and renders with area
//! lights and textures bit-identical for 1 and 2 threads.

use crate::common::{scene, settings, snell_bin};
use glam::{DVec3, Vec3A};
use snell::geometry::Ray;
use snell::integrator::{Integrator, PixelSample, RayCounts};
use snell::options::RenderOptions;
use snell::sampler::SampleRng;
use snell::scene::Scene;
use std::process::Command;

/// A sphere light of radius ½ at height 4 over the origin, with no falloff.
const SPHERE_LIGHT: &str = r#"type = "sphere"
position = [0, 4, 0]
radius = 0.5
intensity = 1
falloff = "none""#;

/// A white diffuse floor at y = 0, lit only by `light`, with an opaque half-plane
/// x < 0 at y = 2 when `occluder` says so (and a K_T = ½ one when `half`).
fn floor_scene(light: &str, occluder: Option<&str>) -> Scene {
    let occ = match occluder {
        None => String::new(),
        Some(m) => format!(
            r#"
[[shapes]]
type = "quad"
material = "{m}"
vertices = [[-20, 2, -20], [0, 2, -20], [0, 2, 20], [-20, 2, 20]]
"#
        ),
    };
    scene(&format!(
        r#"
[render]
mode = "classic"
[camera]
position = [0, 1, 0.5]
look_at = [0, 0, 0]
[materials.white]
diffuse = 1
[materials.black]
diffuse = 0
[materials.half]
transmission = 0.5
[[lights]]
{light}
[[shapes]]
type = "quad"
material = "white"
vertices = [[-20, 0, -20], [-20, 0, 20], [20, 0, 20], [20, 0, -20]]
{occ}
"#
    ))
}

/// The luminance that reaches the eye from the floor point `p`, seen from straight
/// above, with the light sampled `n` times from the stream keyed by `key`.
fn luminance_at(s: &Scene, p: DVec3, n: u32, key: u64) -> f64 {
    luminance_in_pixel(s, p, n, key, None)
}

/// [`luminance_at`] as sample `pixel` of a pixel.
fn luminance_in_pixel(s: &Scene, p: DVec3, n: u32, key: u64, pixel: Option<PixelSample>) -> f64 {
    let set = settings(
        s,
        RenderOptions {
            light_samples: Some(n),
            wavelengths: Some(8),
            ..Default::default()
        },
    );
    let int = Integrator::new(s, &set);
    let wl = int.wavelengths().sample(0.5);
    let ray = Ray::new((p + DVec3::Y * 0.5).as_vec3a(), -Vec3A::Y);
    let mut rng = SampleRng::new(11, key, 0);
    let l = int.pixel_sample(&ray, wl, &mut rng, pixel, &mut RayCounts::default()).l;
    wl.to_xyz(&l)[1]
}

/// ∫ over the cone of directions from `p` to the sphere (centre `c`, radius `r`) of
/// visible(ω)·cos(ω, +y) dω, by a midpoint rule in (cos θ, φ) about the cone's axis.
fn cap_integral(p: DVec3, c: DVec3, r: f64, visible: &dyn Fn(DVec3) -> bool) -> f64 {
    let to_c = c - p;
    let dc = to_c.length();
    let axis = to_c / dc;
    let cos_max = (1.0 - (r / dc).powi(2)).sqrt();
    let (e1, e2) = axis.any_orthonormal_pair();
    let (nu, nphi) = (600, 600);
    let mut sum = 0.0;
    for i in 0..nu {
        let cos_t = 1.0 - (1.0 - cos_max) * (i as f64 + 0.5) / nu as f64;
        let sin_t = (1.0 - cos_t * cos_t).sqrt();
        for j in 0..nphi {
            let phi = std::f64::consts::TAU * (j as f64 + 0.5) / nphi as f64;
            let w = axis * cos_t + (e1 * phi.cos() + e2 * phi.sin()) * sin_t;
            if visible(w) {
                sum += w.y.max(0.0);
            }
        }
    }
    sum / (nu * nphi) as f64
}

#[test]
fn a_sphere_lights_penumbra_matches_the_unoccluded_fraction() {
    let light = SPHERE_LIGHT;
    let open = floor_scene(light, None);
    let shaded = floor_scene(light, Some("black"));
    let (c, r) = (DVec3::new(0.0, 4.0, 0.0), 0.5);
    // The half-plane x < 0 at y = 2 hides the directions that cross it there.
    let blocked = |p: DVec3| {
        move |w: DVec3| {
            let s = (2.0 - p.y) / w.y;
            p.x + s * w.x >= 0.0
        }
    };
    // The penumbra spans |x| < r·(2/2)/… ≈ 0.26: points across it and beyond.
    // Each point's estimate is the mean of `spp` shading points' 64-sample
    // estimates, as a pixel of that many camera samples makes it (their light
    // samples stratified over the pixel).
    let profile = |spp: u64| {
        let (mut worst, mut sum, mut sum2) = (0.0f64, 0.0, 0.0);
        let n = 81;
        for k in 0..n {
            let x = -0.4 + 0.8 * k as f64 / (n - 1) as f64;
            let p = DVec3::new(x, 0.0, 0.0);
            let want = cap_integral(p, c, r, &blocked(p)) / cap_integral(p, c, r, &|_| true);
            let full = luminance_at(&open, p, 64, 0);
            let sample = |s: u64| PixelSample {
                key: k,
                index: s as u32,
                count: spp as u32,
            };
            let got = (0..spp)
                .map(|s| luminance_in_pixel(&shaded, p, 64, k * 1000 + s, Some(sample(s))))
                .sum::<f64>()
                / spp as f64
                / full;
            let err = got - want;
            worst = worst.max(err.abs());
            sum += err;
            sum2 += err * err;
        }
        (worst, sum / n as f64, (sum2 / n as f64).sqrt())
    };
    let (worst1, bias1, rms1) = profile(1);
    let (worst16, bias16, rms16) = profile(16);
    eprintln!(
        "penumbra, 64 light samples per shading point: one point: worst {worst1:.2e}, rms {rms1:.2e}, mean {bias1:+.1e}; \
         16 points per pixel: worst {worst16:.2e}, rms {rms16:.2e}, mean {bias16:+.1e}"
    );
    // The estimate is unbiased, and a pixel of 16 camera samples is within 1e-2 of
    // the analytic fraction everywhere in the penumbra (one shading point's 64
    // samples alone are Monte Carlo noise of about 2.5e-2 there).
    assert!(bias1.abs() < 1e-2 && bias16.abs() < 2e-3, "bias {bias1} {bias16}");
    assert!(worst16 < 1e-2, "worst error {worst16}");
    assert!(rms1 < 4e-2, "rms {rms1}");
}

#[test]
fn a_transmissive_occluder_casts_a_partial_soft_shadow() {
    let light = SPHERE_LIGHT;
    let open = floor_scene(light, None);
    let half = floor_scene(light, Some("half"));
    // Wholly under the K_T = ½ half-plane: half the light; wholly outside: all.
    for (x, want) in [(-1.0, 0.5), (1.0, 1.0)] {
        let p = DVec3::new(x, 0.0, 0.0);
        let got = luminance_at(&half, p, 16, 1) / luminance_at(&open, p, 16, 1);
        assert!((got - want).abs() < 1e-6, "x = {x}: {got}");
    }
}

#[test]
fn a_square_lights_irradiance_matches_a_quadrature_of_its_definition() {
    // A 1 × 1 light facing down at height 1.5, inverse-square falloff: each point of
    // it is I / A with Lambert's cosine at the light, so a floor point receives
    // (1/A) ∫ I cos_l cos_p / d² dA.
    let light = r#"type = "rectangle"
position = [0, 1.5, 0]
edges = [[1, 0, 0], [0, 0, 1]]
intensity = 1"#;
    let s = floor_scene(light, None);
    let quad = |p: DVec3| {
        let n = 400;
        let mut sum = 0.0;
        for i in 0..n {
            for j in 0..n {
                let q = DVec3::new(
                    -0.5 + (i as f64 + 0.5) / n as f64,
                    1.5,
                    -0.5 + (j as f64 + 0.5) / n as f64,
                );
                let v = q - p;
                let d2 = v.length_squared();
                let cos = v.y / d2.sqrt();
                sum += cos * cos / d2;
            }
        }
        sum / (n * n) as f64
    };
    // The same point's luminance under a point light of intensity 1 straight above
    // at distance 1 is the unit the ratio is measured in.
    let unit = luminance_at(
        &floor_scene(
            r#"type = "point"
position = [0, 1, 0]
intensity = 1"#,
            None,
        ),
        DVec3::ZERO,
        1,
        0,
    );
    for x in [0.0, 0.4, 1.0, 2.0] {
        let p = DVec3::new(x, 0.0, 0.3);
        let want = quad(p);
        let got = luminance_at(&s, p, 256, 3) / unit;
        assert!((got - want).abs() < 5e-3 * want.max(0.05), "x = {x}: {got} vs {want}");
    }
}

#[test]
fn renders_with_area_lights_and_textures_are_bit_identical_for_1_and_2_threads() {
    let dir = tempfile::tempdir().unwrap();
    let img = image::RgbImage::from_fn(16, 16, |x, y| image::Rgb([(x * 16) as u8, (y * 16) as u8, 128]));
    img.save(dir.path().join("t.png")).unwrap();
    let text = r#"
[render]
spp = 2
light_samples = 9
[camera]
position = [0, 2, 5]
look_at = [0, 0.5, 0]
resolution = [64, 48]
[materials.floor]
diffuse_texture = "t.png"
[materials.check]
diffuse = 0.8
specular = 0.2
exponent = 30
diffuse_texture = { checker = [6, 3], even = [1, 1, 1], odd = [0.2, 0.3, 0.8] }
[materials.glass]
transmission = 0.8
specular = 0.1
ior = 1.5
[[lights]]
type = "sphere"
position = [1, 4, 2]
radius = 0.6
intensity = 30
[[lights]]
type = "rectangle"
position = [-2, 3, 0]
edges = [[1, 0, 0], [0, 0, 1]]
intensity = 10
[[shapes]]
type = "triangles"
material = "floor"
vertices = [[-4, 0, -4], [4, 0, -4], [4, 0, 4], [-4, 0, 4]]
indices = [[0, 2, 1], [0, 3, 2]]
uvs = [[0, 0], [1, 0], [1, 1], [0, 1]]
[[shapes]]
type = "sphere"
material = "check"
center = [-0.8, 0.7, 0]
radius = 0.7
[[shapes]]
type = "torus"
material = "glass"
center = [1, 0.3, 0.5]
ring = 0.6
tube = 0.2
"#;
    std::fs::write(dir.path().join("s.toml"), text).unwrap();
    let render = |threads: &str, out: &str| {
        let o = Command::new(snell_bin())
            .args(["render", "s.toml", "-o", out, "--threads", threads, "-q"])
            .env("SOURCE_DATE_EPOCH", "0")
            .current_dir(dir.path())
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read(dir.path().join(out)).unwrap()
    };
    let one = render("1", "one.exr");
    let two = render("2", "two.exr");
    assert!(one == two, "1 and 2 threads differ");
    // And the soft shadows are there: a render with one light sample differs.
    let o = Command::new(snell_bin())
        .args(["render", "s.toml", "-o", "ls1.exr", "--light-samples", "1", "-q"])
        .env("SOURCE_DATE_EPOCH", "0")
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(o.status.success());
    assert!(std::fs::read(dir.path().join("ls1.exr")).unwrap() != one);
}

//! Textures: bilinear lookups between texel centres with wrapping, v up, checkers,
//! images decoded from sRGB, and a texel's spectrum the same as the RGB
//! reflectance's (the upsampling is linear in RGB before its clamp).

use crate::common::{render_with, scene};
use glam::Vec2;
use snell::options::RenderOptions;
use snell::texture::{Image, Texture};

#[test]
fn lookups_are_bilinear_between_texel_centres_and_wrap() {
    // Rows bottom-up: (0,0) red, (1,0) green; (0,1) blue, (1,1) white.
    let t = Texture::Image(
        Image::from_texels(
            2,
            2,
            vec![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 1.0, 1.0]],
        )
        .unwrap(),
    );
    let at = |u: f32, v: f32| t.rgb(Vec2::new(u, v));
    assert_eq!(at(0.25, 0.25), [1.0, 0.0, 0.0], "bottom-left texel centre");
    assert_eq!(at(0.75, 0.25), [0.0, 1.0, 0.0]);
    assert_eq!(at(0.25, 0.75), [0.0, 0.0, 1.0], "v = 1 is the top row");
    assert_eq!(at(0.5, 0.5), [0.5, 0.5, 0.5], "the middle is the mean of all four");
    assert_eq!(at(0.5, 0.25), [0.5, 0.5, 0.0]);
    // Wrapping: a whole period away is the same; the edge blends with the far side.
    assert_eq!(at(1.25, -0.75), at(0.25, 0.25));
    assert_eq!(at(0.0, 0.25), [0.5, 0.5, 0.0], "u = 0 is halfway to the last column");
}

#[test]
fn checkers_alternate_by_square() {
    let t = Texture::Checker {
        squares: Vec2::new(4.0, 2.0),
        even: [1.0; 3],
        odd: [0.0; 3],
    };
    assert_eq!(t.rgb(Vec2::new(0.1, 0.1)), [1.0; 3]);
    assert_eq!(t.rgb(Vec2::new(0.3, 0.1)), [0.0; 3]);
    assert_eq!(t.rgb(Vec2::new(0.3, 0.6)), [1.0; 3]);
    assert_eq!(
        t.rgb(Vec2::new(-0.1, 0.1)),
        [0.0; 3],
        "negative u continues the pattern"
    );
}

#[test]
fn image_files_decode_from_srgb() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("t.png");
    image::RgbImage::from_raw(1, 1, vec![188, 0, 255])
        .unwrap()
        .save(&p)
        .unwrap();
    let t = Texture::Image(Image::load(&p).unwrap());
    let [r, g, b] = t.rgb(Vec2::splat(0.5));
    // The sRGB transfer function (IEC 61966-2-1): 188/255 → 0.5029.
    let want = ((188.0f64 / 255.0 + 0.055) / 1.055).powf(2.4);
    assert!(
        (r as f64 - want).abs() < 1e-5 && g == 0.0 && (b - 1.0).abs() < 1e-6,
        "{r} {g} {b}"
    );
    // Not an image: a clear error.
    std::fs::write(dir.path().join("x.png"), "not an image").unwrap();
    let e = Image::load(&dir.path().join("x.png")).unwrap_err();
    assert!(e.contains("x.png"), "{e}");
}

/// A unit sphere of material `material` (its TOML body) before a camera and a light.
fn unit_sphere(material: &str) -> String {
    format!(
        r#"
[render]
mode = "classic"
spp = 1
wavelengths = 32
[camera]
position = [0, 0, 4]
look_at = [0, 0, 0]
resolution = [16, 16]
[materials.m]
{material}
[[lights]]
type = "point"
position = [0, 3, 4]
intensity = 20
ambient = 0.2
[[shapes]]
type = "sphere"
material = "m"
center = [0, 0, 0]
radius = 1
"#
    )
}

#[test]
fn a_texel_renders_as_the_same_rgb_reflectance_would() {
    // One texture of a single colour against the same colour as a material's RGB.
    let rgb = [0.8f32, 0.3, 0.1];
    let plain = scene(&unit_sphere(&format!(
        "diffuse = {{ rgb = [{}, {}, {}] }}\nambient = {{ rgb = [{}, {}, {}] }}",
        rgb[0], rgb[1], rgb[2], rgb[0], rgb[1], rgb[2]
    )));
    let checker = format!(
        "diffuse_texture = {{ checker = [1, 1], even = [{r}, {g}, {b}], odd = [{r}, {g}, {b}] }}\n\
         ambient_texture = {{ checker = [1, 1], even = [{r}, {g}, {b}], odd = [{r}, {g}, {b}] }}",
        r = rgb[0],
        g = rgb[1],
        b = rgb[2]
    );
    let textured = scene(&unit_sphere(&checker));
    let a = render_with(&plain, RenderOptions::default());
    let b = render_with(&textured, RenderOptions::default());
    let peak = a.film.xyz.iter().flatten().fold(0.0f64, |m, v| m.max(*v));
    assert!(peak > 0.1);
    for (p, q) in a.film.xyz.iter().zip(&b.film.xyz) {
        for k in 0..3 {
            assert!((p[k] - q[k]).abs() <= 2e-6 * peak, "{p:?} vs {q:?}");
        }
    }
}

/// A sphere's hits carry its uv when a material of the scene is textured, and skip it
/// (an arctangent and an arcsine) when none is.
#[test]
fn hits_carry_uvs_only_where_a_material_is_textured() {
    let plain = scene(&unit_sphere("diffuse = { rgb = [0.5, 0.5, 0.5] }"));
    let textured = scene(&unit_sphere(
        "diffuse_texture = { checker = [4, 2], even = [1, 1, 1], odd = [0, 0, 0] }",
    ));
    let ray = snell::geometry::Ray::new(
        glam::Vec3A::new(0.0, 0.0, 4.0),
        glam::Vec3A::new(0.3, 0.2, -4.0).normalize(),
    );
    let hit = |s: &snell::scene::Scene| {
        s.accel
            .closest_hit(&ray, f32::INFINITY)
            .expect("the ray hits the sphere")
    };
    assert_eq!(hit(&plain).uv, glam::Vec2::ZERO);
    // The uv of the unit normal, longitude about +y and latitude (src/geometry/sphere.rs).
    let h = hit(&textured);
    let n = h.p.as_dvec3().normalize();
    let u = 0.5 + n.x.atan2(n.z) / std::f64::consts::TAU;
    let v = n.y.asin() / std::f64::consts::PI + 0.5;
    assert!(u > 0.5 && v > 0.5, "{u} {v}");
    assert!(
        (f64::from(h.uv.x) - u).abs() < 1e-5 && (f64::from(h.uv.y) - v).abs() < 1e-5,
        "{:?} vs {u} {v}",
        h.uv
    );
    // Otherwise the hits agree.
    assert_eq!((hit(&plain).t, hit(&plain).p, hit(&plain).ng), (h.t, h.p, h.ng));
}

#[test]
fn the_albedo_pass_carries_the_texture() {
    use snell::film::{Aov, Layers, Pass};
    use snell::render::{FilmOptions, render_film};
    // A 2 × 2 checker of red and blue seen straight from above, filling the frame.
    let s = scene(
        r#"
[camera]
position = [0, 5, 0]
look_at = [0, 0, 0]
up = [0, 0, -1]
fov = 20
resolution = [32, 32]
[materials.floor]
diffuse = 1
diffuse_texture = { checker = [2, 2], even = [0.8, 0.2, 0.1], odd = [0.1, 0.3, 0.9] }
[[lights]]
type = "point"
position = [0, 5, 0]
intensity = 1
[[shapes]]
type = "triangles"
material = "floor"
vertices = [[-1, 0, -1], [1, 0, -1], [1, 0, 1], [-1, 0, 1]]
indices = [[0, 2, 1], [0, 3, 2]]
uvs = [[0, 1], [1, 1], [1, 0], [0, 0]]
"#,
    );
    let set = crate::common::settings(&s, RenderOptions::default());
    let options = FilmOptions {
        layers: Layers {
            aovs: vec![Aov::Albedo],
            ..Default::default()
        },
        ..Default::default()
    };
    let film = render_film(&s, &set, &options, &|| {}, &|| false).unwrap().film;
    let albedo = &film.passes.iter().find(|(p, _)| *p == Pass::AlbedoXyz).unwrap().1;
    // XYZ of linear sRGB (IEC 61966-2-1).
    let xyz = |rgb: [f64; 3]| -> [f64; 3] {
        let m = [
            [0.4124, 0.3576, 0.1805],
            [0.2126, 0.7152, 0.0722],
            [0.0193, 0.1192, 0.9505],
        ];
        std::array::from_fn(|r| (0..3).map(|c| m[r][c] * rgb[c]).sum())
    };
    let (red, blue) = (xyz([0.8, 0.2, 0.1]), xyz([0.1, 0.3, 0.9]));
    let (mut seen_red, mut seen_blue) = (0, 0);
    for py in 0..32 {
        for px in 0..32 {
            // Away from the squares' edges (the centre lines) and the frame's.
            if (12..20).contains(&px) || (12..20).contains(&py) || px < 2 || py < 2 || px > 29 || py > 29 {
                continue;
            }
            let i = (py * 32 + px) as usize;
            // u grows to the right; v = 1 at the top of the image (the −z side).
            let even = (px < 16) != (py < 16);
            let want = if even { red } else { blue };
            let got = &albedo[3 * i..3 * i + 3];
            for k in 0..3 {
                assert!(
                    (got[k] as f64 - want[k]).abs() < 3e-3,
                    "pixel ({px}, {py}): {got:?} against {want:?}"
                );
            }
            if even { seen_red += 1 } else { seen_blue += 1 }
        }
    }
    assert!(seen_red > 100 && seen_blue > 100);
}

//! NFF and the SPD: every entity parses, malformed files get located errors, open
//! cones and inside-only shapes intersect as the geometry says, concave polygons are
//! triangulated exactly, the statistics count rays exactly on scenes worked out by
//! hand, and the five SPD scenes render in --spd mode (when ../shared is present).

use crate::common::snell_bin;
use glam::Vec3A;
use snell::geometry::{Cone, Geometry, Primitive, Ray, triangulate};
use snell::options::RenderOptions;
use snell::render::render;
use snell::scene::nff::{Nff, Object};
use snell::scene::{Format, Scene, SceneError};
use snell::settings::RenderSettings;
use std::path::{Path, PathBuf};
use std::process::Command;

fn nff(text: &str) -> Result<Scene, SceneError> {
    Scene::parse_format(text, Format::Nff, Path::new("test.nff"), Path::new("."))
}

fn spd_settings(scene: &Scene, width: u32) -> RenderSettings {
    let o = RenderOptions {
        spd: true,
        width: Some(width),
        height: Some(width),
        ..Default::default()
    };
    RenderSettings::for_scene(&o, scene).unwrap()
}

const VIEW: &str = "v\nfrom 0 -10 0\nat 0 0 0\nup 0 0 1\nangle 40\nhither 1\nresolution 64 48\n";

#[test]
fn every_entity_parses() {
    let text = format!(
        "# a comment line\n{VIEW}b 0.1 0.2 0.3 # trailing comment\n\
         l 1 2 3\nl 4 5 6 0.5 0.25 1\n\
         f 1 0.5 0.25 0.7 0.3 20 0 1\n\
         s 0 0 0 1\ns 5 0 0 -2\n\
         c 0 0 0 1 0 0 2 0.5\nc 3 0 0 -1\n3 0 1 -1\n\
         f 0 1 0 1 0 1 0.5 1.5\n\
         p 6\n0 0 0\n2 0 0\n2 0 1\n1 0 1\n1 0 2\n0 0 2\n\
         pp 3\n0 -1 0 0 -1 0\n1 -1 0 0 -1 0\n0 -1 1 0 -1 1\n"
    );
    let n = Nff::read(&text, Path::new("t.nff")).unwrap();
    assert_eq!(n.view.from, Some(Vec3A::new(0.0, -10.0, 0.0)));
    assert_eq!(n.view.at, Some(Vec3A::ZERO));
    assert_eq!(n.view.up, Some(Vec3A::Z));
    assert_eq!(n.view.angle, Some(40.0));
    assert_eq!(n.view.resolution, Some((64, 48)));
    assert_eq!(n.background, [0.1, 0.2, 0.3]);
    assert_eq!(n.lights.len(), 2);
    assert_eq!(n.lights[0].rgb, [1.0; 3], "a light without a colour is white");
    assert_eq!(n.lights[1].rgb, [0.5, 0.25, 1.0]);
    assert_eq!(n.lights[1].position, Vec3A::new(4.0, 5.0, 6.0));
    assert_eq!(n.surfaces.len(), 2);
    let f = &n.surfaces[1];
    assert_eq!(
        (f.rgb, f.kd, f.ks, f.shine, f.t, f.ior),
        ([0.0, 1.0, 0.0], 1.0, 0.0, 1.0, 0.5, 1.5)
    );
    assert_eq!(n.objects.len(), 6);
    assert!(matches!(n.objects[1], Object::Sphere { radius, material: 0, .. } if radius == -2.0));
    assert!(matches!(n.objects[3], Object::Cone { r_base, r_apex, .. } if r_base == -1.0 && r_apex == -1.0));
    match &n.objects[4] {
        Object::Polygon {
            vertices,
            normals: None,
            triangles,
            material: 1,
        } => {
            assert_eq!(vertices.len(), 6);
            assert_eq!(triangles.len(), 4, "a 6-gon is 4 triangles");
        }
        o => panic!("expected the polygon, got {o:?}"),
    }
    assert!(matches!(&n.objects[5], Object::Polygon { normals: Some(ns), .. } if ns.len() == 3));
    // The SPD light level for 2 lights: sqrt(2) / 4.
    assert!((n.light_level() - 2f32.sqrt() / 4.0).abs() < 1e-7);

    // Lowered: 2 spheres + 2 cones + 4 + 1 triangles; the patch is smooth.
    let scene = nff(&text).unwrap();
    assert_eq!(scene.accel.primitive_count(), 9);
    assert_eq!(scene.lights.len(), 2);
    assert_eq!(scene.materials.len(), 2);
    assert!(scene.materials[0].two_sided, "opaque NFF surfaces are two-sided");
    assert!(!scene.materials[1].two_sided, "transmitters have an inside");
    assert_eq!(scene.camera.width, 64);
    // The patch: its interpolated normal is (0,-1,1)/√2 at the top vertex.
    let hit = scene
        .accel
        .closest_hit(&Ray::new(Vec3A::new(0.02, -5.0, 0.96), Vec3A::Y), f32::INFINITY)
        .expect("the ray meets the patch");
    assert!(hit.ns.z > 0.6 && hit.ns.y < -0.6, "smooth normal {:?}", hit.ns);
    assert!(hit.ng.z.abs() < 1e-6, "flat normal {:?}", hit.ng);
}

#[test]
fn malformed_files_get_located_errors() {
    let cases: &[(&str, String, &str)] = &[
        (
            "truncated polygon",
            format!("{VIEW}f 1 1 1 1 0 1 0 1\np 4\n0 0 0\n1 0 0\n1 1 0\n"),
            "the file ends where vertex 4 of the polygon's 4 (x) was expected",
        ),
        (
            "a polygon cut short by the next entity",
            format!("{VIEW}f 1 1 1 1 0 1 0 1\np 4\n0 0 0\n1 0 0\n1 1 0\ns 0 0 0 1\n"),
            "13:1: expected vertex 4 of the polygon's 4 (x), found `s`",
        ),
        (
            "missing numbers",
            format!("{VIEW}f 1 1 1 1 0 1 0\ns 0 0 0 1\n"),
            "9:1: expected the material's ior, found `s`",
        ),
        (
            "unknown keyword",
            format!("{VIEW}q 1 2 3\n"),
            "8:1: unknown keyword `q`",
        ),
        (
            "an f before any v",
            "f 1 1 1 1 0 1 0 1\n".to_string(),
            "1:1: a material `f` before the viewpoint `v`",
        ),
        (
            "a shape before any f",
            format!("{VIEW}s 0 0 0 1\n"),
            "8:1: a shape `s` before any material `f`",
        ),
        (
            "not a number",
            format!("{VIEW}b 0.1 x 0.3\n"),
            "8:7: expected the background colour (green), found `x`",
        ),
        ("no viewpoint", "b 0 0 0\n".to_string(), "the file has no viewpoint"),
        (
            "a vertex count that is not a count",
            format!("{VIEW}f 1 1 1 1 0 1 0 1\np 2.5\n"),
            "9:3: the polygon's vertex count must be a whole number from 3 to 10000000",
        ),
        (
            "mixed cone radii",
            format!("{VIEW}f 1 1 1 1 0 1 0 1\nc 0 0 0 1 0 0 1 -1\n"),
            "9:1: cone radii 1 and -1",
        ),
        (
            "viewpoint without angle",
            "v\nfrom 0 0 0\nat 0 1 0\nup 0 0 1\n".into(),
            "1:1: the viewpoint has no `angle`",
        ),
        (
            "a self-intersecting polygon (a pentagram)",
            format!(
                "{VIEW}f 1 1 1 1 0 1 0 1\np 5\n0.0000 0 1.0000\n-0.5878 0 -0.8090\n0.9511 0 0.3090\n-0.9511 0 0.3090\n0.5878 0 -0.8090\n"
            ),
            "9:1: the polygon's 5 vertices do not outline a simple planar polygon",
        ),
    ];
    for (what, text, expected) in cases {
        match nff(text) {
            Ok(_) => panic!("{what}: accepted"),
            Err(e) => {
                let msg = e.to_string();
                assert!(msg.starts_with("test.nff"), "{what}: the message names the file: {msg}");
                assert!(msg.contains(expected), "{what}: expected `{expected}` in `{msg}`");
            }
        }
    }
}

#[test]
fn a_malformed_nff_leaves_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("bad.nff");
    std::fs::write(&scene, format!("{VIEW}f 1 1 1 1 0 1 0 1\np 3\n0 0 0\n1 0 0\n")).unwrap();
    let out = dir.path().join("bad.exr");
    let o = Command::new(snell_bin())
        .args(["render", scene.to_str().unwrap(), "-o", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("bad.nff:") && err.contains("the file ends where"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        1,
        "only the scene is left"
    );
}

/// One primitive in a BVH of its own.
fn accel_of(p: Primitive) -> snell::accel::Accel {
    let mut g = Geometry::default();
    g.prims.push(p);
    snell::accel::Accel::build(g)
}

#[test]
fn open_cones_and_cylinders() {
    // A cylinder of radius 1 along z from 0 to 2.
    let cyl = accel_of(Primitive::Cone(Box::new(
        Cone::new(Vec3A::ZERO, 1.0, Vec3A::new(0.0, 0.0, 2.0), 1.0, false, 0).unwrap(),
    )));
    let hit = cyl
        .closest_hit(&Ray::new(Vec3A::new(-5.0, 0.0, 1.0), Vec3A::X), f32::INFINITY)
        .unwrap();
    assert!((hit.t - 4.0).abs() < 1e-5, "t = {}", hit.t);
    assert!((hit.ng - Vec3A::new(-1.0, 0.0, 0.0)).length() < 1e-6);
    // Above the top and below the base: no caps, nothing there.
    assert!(
        cyl.closest_hit(&Ray::new(Vec3A::new(-5.0, 0.0, 2.01), Vec3A::X), f32::INFINITY)
            .is_none()
    );
    assert!(
        cyl.closest_hit(&Ray::new(Vec3A::new(0.0, 0.0, 5.0), -Vec3A::Z), f32::INFINITY)
            .is_none(),
        "open ends"
    );
    // From inside, looking out through the wall.
    let hit = cyl
        .closest_hit(&Ray::new(Vec3A::new(0.0, 0.0, 1.0), Vec3A::Y), f32::INFINITY)
        .unwrap();
    assert!((hit.t - 1.0).abs() < 1e-6);

    // A cone: radius 1 at z = 0 to radius 0.5 at z = 1. At height z the radius is
    // 1 − z/2, so a ray along x at z = 0.5 meets it at x = −0.75.
    let cone = accel_of(Primitive::Cone(Box::new(
        Cone::new(Vec3A::ZERO, 1.0, Vec3A::Z, 0.5, false, 0).unwrap(),
    )));
    let hit = cone
        .closest_hit(&Ray::new(Vec3A::new(-5.0, 0.0, 0.5), Vec3A::X), f32::INFINITY)
        .unwrap();
    assert!((hit.t - 4.25).abs() < 1e-5, "t = {}", hit.t);
    // Its outward normal leans up: proportional to (−1, 0, 1/2).
    let n = Vec3A::new(-1.0, 0.0, 0.5).normalize();
    assert!((hit.ng - n).length() < 1e-5, "{:?}", hit.ng);

    // Inside only: from outside the first wall is invisible, the far wall is seen.
    let inside = accel_of(Primitive::Cone(Box::new(
        Cone::new(Vec3A::ZERO, 1.0, Vec3A::new(0.0, 0.0, 2.0), 1.0, true, 0).unwrap(),
    )));
    let hit = inside
        .closest_hit(&Ray::new(Vec3A::new(-5.0, 0.0, 1.0), Vec3A::X), f32::INFINITY)
        .unwrap();
    assert!((hit.t - 6.0).abs() < 1e-5, "t = {}", hit.t);
    // Degenerate cones are refused.
    assert!(Cone::new(Vec3A::ZERO, 1.0, Vec3A::ZERO, 1.0, false, 0).is_none());
    assert!(Cone::new(Vec3A::ZERO, 0.0, Vec3A::Z, 0.0, false, 0).is_none());
}

#[test]
fn inside_only_spheres() {
    let scene = nff(&format!("{VIEW}f 1 1 1 1 0 1 0 1\ns 0 0 0 -1\n")).unwrap();
    let hit = scene
        .accel
        .closest_hit(&Ray::new(Vec3A::new(0.0, -5.0, 0.0), Vec3A::Y), f32::INFINITY)
        .unwrap();
    assert!((hit.t - 6.0).abs() < 1e-5, "the near side is invisible; t = {}", hit.t);
}

/// Twice the signed area, and an even-odd point-in-polygon test, in the xz plane.
fn inside_polygon(p: &[Vec3A], x: f32, z: f32) -> bool {
    let mut inside = false;
    for i in 0..p.len() {
        let (a, b) = (p[i], p[(i + 1) % p.len()]);
        if (a.z > z) != (b.z > z) && x < a.x + (z - a.z) / (b.z - a.z) * (b.x - a.x) {
            inside = !inside;
        }
    }
    inside
}

#[test]
fn concave_polygons_are_triangulated_exactly() {
    // A gear: 36 teeth, 144 vertices, in the plane y = 0 (as SPD's gears).
    let teeth = 36;
    let mut gear = Vec::new();
    for k in 0..teeth {
        for (j, r) in [(0, 1.0f32), (1, 1.0), (2, 0.8), (3, 0.8)] {
            let a = (k * 4 + j) as f32 / (teeth * 4) as f32 * std::f32::consts::TAU;
            gear.push(Vec3A::new(r * a.cos(), 0.0, r * a.sin()));
        }
    }
    let tris = triangulate(&gear).unwrap();
    assert_eq!(tris.len(), gear.len() - 2);
    let mut text = format!("{VIEW}f 1 1 1 1 0 1 0 1\np {}\n", gear.len());
    for v in &gear {
        text += &format!("{} {} {}\n", v.x, v.y, v.z);
    }
    let scene = nff(&text).unwrap();
    // Rays through a grid over the gear hit exactly where the polygon is.
    let mut checked = 0;
    for i in 0..200 {
        for j in 0..200 {
            let (x, z) = (
                -1.05 + 2.1 * (i as f32 + 0.5) / 200.0,
                -1.05 + 2.1 * (j as f32 + 0.5) / 200.0,
            );
            let expect = inside_polygon(&gear, x, z);
            let hit = scene
                .accel
                .closest_hit(&Ray::new(Vec3A::new(x, -3.0, z), Vec3A::Y), f32::INFINITY)
                .is_some();
            // Rays within a hair of an edge may go either way.
            let near_edge = (0..gear.len()).any(|k| {
                let (a, b) = (gear[k], gear[(k + 1) % gear.len()]);
                let p = Vec3A::new(x, 0.0, z);
                let t = ((p - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
                (a + (b - a) * t - p).length() < 1e-4
            });
            if !near_edge {
                assert_eq!(hit, expect, "at x = {x}, z = {z}");
                checked += 1;
            }
        }
    }
    assert!(checked > 39_000);
}

/// A camera inside a mirror sphere seen only from inside, with the light inside
/// too: every eye ray hits, every hit reflects until depth 5, and every hit faces the
/// light. By hand, per eye ray: 1 hit, 4 reflections, 5 shadow rays, and one
/// primitive test per ray.
#[test]
fn statistics_are_exact_inside_a_mirror_sphere() {
    let scene =
        nff("v\nfrom 0 0 0\nat 0 1 0\nup 0 0 1\nangle 60\nresolution 8 8\nl 0.1 0.2 0.3\nf 1 1 1 0.5 0.5 10 0 1\ns 0 0 0 -10\n")
            .unwrap();
    let r = render(&scene, &spd_settings(&scene, 8), &|| {});
    let eye = 9 * 9;
    let c = r.counts;
    assert_eq!(c.camera, eye);
    assert_eq!(c.camera_hits, eye);
    assert_eq!(c.reflection, 4 * eye);
    assert_eq!(c.refraction, 0);
    assert_eq!(c.shadow, 5 * eye);
    assert_eq!(c.prim_tests, c.total());
    assert_eq!(c.splits, 0);
    assert!(c.node_visits >= c.total());
}

/// The same sphere made of glass, K_S = K_T = 1/2, with the camera at its centre:
/// every ray meets the wall from inside, at normal incidence, so there is no total
/// internal reflection. The SPD procedure spawns a reflection ray at every hit with
/// K_S > 0, inside as well as outside, and a refraction ray at every hit with T > 0.
/// Each reflection comes back through the centre to the wall; each refraction leaves
/// the sphere and meets nothing. By hand, per eye ray: hits at depths 1 to 5, each of
/// the first four spawning one reflection (which hits) and one refraction (which
/// misses): 4 reflections, 4 refractions, 5 shadow rays, one primitive test per ray.
#[test]
fn spd_statistics_are_exact_inside_a_glass_sphere() {
    let scene = nff(
        "v\nfrom 0 0 0\nat 0 1 0\nup 0 0 1\nangle 60\nresolution 4 4\nl 0.1 0.2 0.3\nf 1 1 1 0.5 0.5 10 0.5 1.5\ns 0 0 0 -10\n",
    )
    .unwrap();
    let r = render(&scene, &spd_settings(&scene, 4), &|| {});
    let eye = 5 * 5;
    let c = r.counts;
    assert_eq!((c.camera, c.camera_hits), (eye, eye));
    assert_eq!((c.reflection, c.refraction, c.shadow), (4 * eye, 4 * eye, 5 * eye));
    assert_eq!(c.prim_tests, c.total());
    assert_eq!(c.prim_tests, 14 * eye);
}

/// Without `--spd`, classic shading keeps the Whitted rule: no reflection ray from
/// inside a shape. Each camera ray refracts out once and escapes: per camera ray one
/// refraction, one shadow ray, three primitive tests.
#[test]
fn classic_statistics_are_exact_inside_a_glass_sphere() {
    let scene = nff(
        "v\nfrom 0 0 0\nat 0 1 0\nup 0 0 1\nangle 60\nresolution 4 4\nl 0.1 0.2 0.3\nf 1 1 1 0.5 0.5 10 0.5 1.5\ns 0 0 0 -10\n",
    )
    .unwrap();
    let o = RenderOptions {
        cutoff: Some(0.0),
        mode: Some(snell::options::ShadingMode::Classic),
        ..Default::default()
    };
    let settings = RenderSettings::for_scene(&o, &scene).unwrap();
    assert_eq!((settings.spp, settings.max_depth), (1, 5));
    let r = render(&scene, &settings, &|| {});
    let eye = 4 * 4;
    let c = r.counts;
    assert_eq!((c.camera, c.camera_hits), (eye, eye));
    assert_eq!((c.reflection, c.refraction, c.shadow), (0, eye, eye));
    assert_eq!(c.prim_tests, 3 * eye);
}

/// The camera inside a closed box of six thin glass walls (K_S = 0.3, T = 0.6), each
/// wall one NFF polygon. A reflection stays in the box and meets another wall (the
/// walls share their edges exactly, and the triangle test is watertight); a
/// refraction leaves the convex box and meets nothing. The light is inside, so no
/// shadow ray crosses a wall. Two boxes, neither with total internal reflection:
///
/// - walls of index 1.5 whose normals point into the box, so a ray from inside meets
///   their front and enters the glass (η = 1/1.5 always refracts);
/// - walls of index 1 whose normals point out of the box, so every hit is from
///   inside a shape: the SPD procedure reflects there all the same (and the classic
///   rule, checked too, would not).
///
/// Per eye ray, in both, whatever the angles: 5 hits, 4 reflections, 4 refractions,
/// 5 shadow rays.
#[test]
fn spd_statistics_are_exact_inside_a_box_of_glass_walls() {
    // The box [-2, 2] x [-3, 5] x [-1.5, 2.5], off-centre around the camera so that
    // rays meet the walls at many angles.
    let (x0, x1, y0, y1, z0, z1) = (-2.0, 2.0, -3.0, 5.0, -1.5, 2.5);
    let p = |x: f64, y: f64, z: f64| format!("{x} {y} {z}\n");
    // Each wall's corners, wound so that the normal (right hand) points inward.
    let walls = [
        [p(x0, y0, z0), p(x0, y1, z0), p(x0, y1, z1), p(x0, y0, z1)],
        [p(x1, y0, z0), p(x1, y0, z1), p(x1, y1, z1), p(x1, y1, z0)],
        [p(x0, y0, z0), p(x0, y0, z1), p(x1, y0, z1), p(x1, y0, z0)],
        [p(x0, y1, z0), p(x1, y1, z0), p(x1, y1, z1), p(x0, y1, z1)],
        [p(x0, y0, z0), p(x1, y0, z0), p(x1, y1, z0), p(x0, y1, z0)],
        [p(x0, y0, z1), p(x0, y1, z1), p(x1, y1, z1), p(x1, y0, z1)],
    ];
    let centre = Vec3A::new(0.0, 1.0, 0.5);
    let middles = [
        Vec3A::new(x0 as f32, 1.0, 0.5),
        Vec3A::new(x1 as f32, 1.0, 0.5),
        Vec3A::new(0.0, y0 as f32, 0.5),
        Vec3A::new(0.0, y1 as f32, 0.5),
        Vec3A::new(0.0, 1.0, z0 as f32),
        Vec3A::new(0.0, 1.0, z1 as f32),
    ];
    for (inward, ior) in [(true, 1.5), (false, 1.0)] {
        let mut text =
            String::from("v\nfrom 0.3 -0.7 0.2\nat 0.9 4 0.8\nup 0 0 1\nangle 100\nresolution 16 16\nl 0.1 0.2 0.3\n");
        text += &format!("f 0.8 0.9 1 0.4 0.3 20 0.6 {ior}\n");
        for w in &walls {
            text += "p 4\n";
            let mut corners = w.to_vec();
            if !inward {
                corners.reverse();
            }
            text.extend(corners);
        }
        let scene = nff(&text).unwrap();
        // The winding: from the box's centre, the ray to each wall's middle meets
        // that wall's front when the normals point inward, its back otherwise.
        for target in middles {
            let d = (target - centre).normalize();
            let hit = scene.accel.closest_hit(&Ray::new(centre, d), f32::INFINITY).unwrap();
            assert_eq!(hit.ng.dot(d) < 0.0, inward, "the wall at {target}");
        }
        let r = render(&scene, &spd_settings(&scene, 16), &|| {});
        let eye = 17 * 17;
        let c = r.counts;
        assert_eq!((c.camera, c.camera_hits), (eye, eye));
        assert_eq!(
            (c.reflection, c.refraction, c.shadow),
            (4 * eye, 4 * eye, 5 * eye),
            "reflections, refractions and shadow rays, inward = {inward}"
        );
        if !inward {
            // The classic rule: no reflection from inside, so one refraction per
            // camera ray and nothing more.
            let o = RenderOptions {
                cutoff: Some(0.0),
                mode: Some(snell::options::ShadingMode::Classic),
                ..Default::default()
            };
            let r = render(&scene, &RenderSettings::for_scene(&o, &scene).unwrap(), &|| {});
            let c = r.counts;
            let cam = 16 * 16;
            assert_eq!(
                (c.camera_hits, c.reflection, c.refraction, c.shadow),
                (cam, 0, cam, cam)
            );
        }
    }
}

/// Where ../shared/scenes/spd is, if it is here.
fn spd_dir() -> Option<PathBuf> {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/scenes/spd");
    d.join("balls.nff").is_file().then_some(d)
}

#[test]
fn the_spd_scenes_render_in_spd_mode() {
    let Some(dir) = spd_dir() else {
        eprintln!("SKIPPED the_spd_scenes_render_in_spd_mode: ../shared/scenes/spd is not here");
        return;
    };
    // Coverage (fraction of pixels showing a surface): balls shows no background,
    // tetra mostly background; the others are in between.
    let expect: &[(&str, f64, f64, usize)] = &[
        ("balls", 1.0, 1.0, 7383),
        ("mount", 0.4, 0.9, 8196),
        ("teapot", 0.4, 0.9, 2328),
        ("tetra", 0.05, 0.35, 4096),
        ("tree", 0.4, 0.9, 8192),
    ];
    for &(name, lo, hi, prims) in expect {
        let scene = Scene::load(&dir.join(format!("{name}.nff"))).unwrap();
        assert_eq!(scene.accel.primitive_count(), prims, "{name}");
        assert!(scene.warnings.is_empty(), "{name}: {:?}", scene.warnings);
        let r = render(&scene, &spd_settings(&scene, 512), &|| {});
        assert_eq!(r.nonfinite, 0, "{name}: NaN or Inf samples");
        assert_eq!(r.counts.camera, 513 * 513, "{name}: corner rays");
        assert!(
            r.film.xyz.iter().flatten().all(|v| v.is_finite() && *v >= 0.0),
            "{name}"
        );
        let coverage = r.film.coverage.iter().map(|c| *c as f64).sum::<f64>() / r.film.coverage.len() as f64;
        assert!(coverage >= lo && coverage <= hi, "{name}: coverage {coverage}");
        eprintln!("{name}: coverage {coverage:.3}, {} rays", r.counts.total());
    }
}

#[test]
fn the_pov_converter_keeps_every_object() {
    let text = format!(
        "{VIEW}l 1 2 3\nf 1 0.5 0.25 0.7 0.3 20 0 1\ns 0 0 0 1\nc 0 0 0 1 0 0 2 0.5\n\
         f 0 1 0 1 0 1 0.5 1.5\np 5\n0 0 0\n2 0 0\n2 0 1\n1 0 0.5\n0 0 1\npp 3\n0 0 0 0 -1 0\n1 0 0 0 -1 0\n0 0 1 0 -1 1\n"
    );
    let n = Nff::read(&text, Path::new("t.nff")).unwrap();
    let pov = snell::pov::to_pov(&n, 5);
    let count = |s: &str| pov.matches(s).count();
    assert_eq!(count("\nsphere {"), 1);
    assert_eq!(count("\ncone {"), 1);
    assert_eq!(count(" open "), 1);
    assert_eq!(count("  triangle {"), 3, "the pentagon");
    assert_eq!(count("  smooth_triangle {"), 1);
    assert_eq!(count("light_source"), 1);
    assert!(pov.contains("max_trace_level 5") && pov.contains("adc_bailout 0"));
    assert!(pov.contains("interior { ior 1.5 }"));
}

#[test]
fn spd_mode_is_deterministic_across_threads() {
    let Some(dir) = spd_dir() else {
        eprintln!("SKIPPED spd_mode_is_deterministic_across_threads: ../shared/scenes/spd is not here");
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let mut files = Vec::new();
    for threads in ["1", "2"] {
        let out = tmp.path().join(format!("t{threads}.exr"));
        let o = Command::new(snell_bin())
            .args([
                "render",
                dir.join("mount.nff").to_str().unwrap(),
                "--spd",
                "--width",
                "128",
                "--height",
                "128",
            ])
            .args(["--threads", threads, "--quiet", "-o", out.to_str().unwrap()])
            .env("SOURCE_DATE_EPOCH", "1700000000")
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        files.push(std::fs::read(out).unwrap());
    }
    assert!(files[0] == files[1]);
}

/// How many lines of a generated NFF start each entity: spheres, cylinders and
/// polygons of 4 and of 144 vertices.
fn entity_counts(text: &str) -> [usize; 4] {
    let mut counts = [0; 4];
    for line in text.lines() {
        match line {
            _ if line.starts_with("s ") => counts[0] += 1,
            "c" => counts[1] += 1,
            "p 4" => counts[2] += 1,
            "p 144" => counts[3] += 1,
            _ => {}
        }
    }
    counts
}

#[test]
fn generated_rings_and_gears_have_haines_published_counts() {
    use snell::generate::Generator;
    // rings.c's table: 5n(n+1)(2n+1) spheres and as many cylinders, one wall.
    for (n, each) in [(1, 30), (2, 150), (3, 420), (7, 4200)] {
        let text = Generator::Rings.nff(n);
        assert_eq!(entity_counts(&text), [each, each, 1, 0], "rings, size {n}");
        let scene = nff(&text).unwrap();
        assert_eq!(scene.accel.primitive_count() as u64, Generator::Rings.primitives(n));
        assert_eq!(scene.lights.len(), 3);
    }
    // gears.c's table: n³ gears, 2n³ gear faces and 144 n³ rectangles (36 teeth),
    // and the floor.
    for (n, gears) in [(1, 1), (2, 8), (3, 27), (4, 64)] {
        let text = Generator::Gears.nff(n);
        assert_eq!(
            entity_counts(&text),
            [0, 0, 144 * gears + 1, 2 * gears],
            "gears, size {n}"
        );
        let scene = nff(&text).unwrap();
        assert_eq!(scene.accel.primitive_count() as u64, Generator::Gears.primitives(n));
        assert_eq!(scene.lights.len(), 5);
        // Every fifth gear is glass (T 0.8, index 1.1).
        let glass = text
            .lines()
            .filter(|l| l.starts_with('f') && l.ends_with(" 0.8 1.1"))
            .count();
        assert_eq!(
            glass,
            (0..n)
                .flat_map(|z| (0..n).flat_map(move |y| (0..n).map(move |x| (x * 4 + y * 2 + z) % 5)))
                .filter(|r| *r == 0)
                .count()
        );
        assert!(glass > 0);
    }
    assert_eq!(Generator::Rings.default_depth(), 7);
    assert_eq!(Generator::Gears.default_depth(), 4);
}

#[test]
fn generated_lattice_shells_jacks_and_sombrero_have_the_spd_counts() {
    use snell::generate::Generator;
    let count = |text: &str, f: &dyn Fn(&str) -> bool| text.lines().filter(|l| f(l)).count();
    // lattice.c's table: (n+1)³ spheres and 3n(n+1)² cylinders, six lights.
    for (n, spheres, cylinders) in [(1, 8, 12), (2, 27, 54), (3, 64, 144), (5, 216, 540), (12, 2197, 6084)] {
        let text = Generator::Lattice.nff(n);
        assert_eq!(entity_counts(&text), [spheres, cylinders, 0, 0], "lattice, size {n}");
        let scene = nff(&text).unwrap();
        assert_eq!(scene.accel.primitive_count() as u64, Generator::Lattice.primitives(n));
        assert_eq!(scene.lights.len(), 6);
    }
    // shells.c: steps = 180·2ⁿ and the spiral from step −2·steps/3 to steps/3, both
    // ends included (its table rounds this to 180·2ⁿ spheres).
    for n in [1, 2, 5] {
        let text = Generator::Shells.nff(n);
        let steps = 180 << n;
        assert_eq!(entity_counts(&text), [steps + 1, 0, 0, 0], "shells, size {n}");
        let scene = nff(&text).unwrap();
        assert_eq!(scene.accel.primitive_count() as u64, Generator::Shells.primitives(n));
        assert_eq!(scene.lights.len(), 1);
    }
    // jacks.c: each jack three cylinders and six spheres, and eight half-size jacks
    // in its octants down to depth n: (8ⁿ − 1)/7 jacks.
    for n in [1, 2, 3] {
        let jacks = (8usize.pow(n) - 1) / 7;
        let text = Generator::Jacks.nff(n);
        assert_eq!(entity_counts(&text), [6 * jacks, 3 * jacks, 0, 0], "jacks, size {n}");
        let scene = nff(&text).unwrap();
        assert_eq!(scene.accel.primitive_count() as u64, Generator::Jacks.primitives(n));
        // The sphere radii: 0.2 × 0.75 for the first jack, halved at each depth.
        let mut radii: Vec<f64> = text
            .lines()
            .filter_map(|l| l.strip_prefix("s "))
            .map(|l| l.split_whitespace().nth(3).unwrap().parse().unwrap())
            .collect();
        radii.sort_by(f64::total_cmp);
        radii.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
        let expect: Vec<f64> = (0..n).rev().map(|d| 0.15 / f64::from(1 << d)).collect();
        assert_eq!(radii.len(), expect.len());
        for (r, e) in radii.iter().zip(&expect) {
            assert!((r - e).abs() < 1e-12, "jacks, size {n}: radius {r}, expected {e}");
        }
    }
    // sombrero.c's table: a 32·2ⁿ⁻¹ grid a side, two triangles per cell, its
    // heights −3 + cos(2πr)·e^(−r), within [−4, −2].
    for (n, w) in [(1, 32), (2, 64)] {
        let text = Generator::Sombrero.nff(n);
        assert_eq!(
            count(&text, &|l| l == "p 3"),
            2 * (w - 1) * (w - 1),
            "sombrero, size {n}"
        );
        let scene = nff(&text).unwrap();
        assert_eq!(scene.accel.primitive_count() as u64, Generator::Sombrero.primitives(n));
        let heights = text
            .lines()
            .filter(|l| l.split_whitespace().count() == 3 && !l.starts_with(char::is_alphabetic))
            .map(|l| l.split_whitespace().nth(1).unwrap().parse::<f64>().unwrap());
        let (lo, hi) = heights.fold((f64::MAX, f64::MIN), |(lo, hi), y| (lo.min(y), hi.max(y)));
        assert!(
            (-4.0..=-2.0).contains(&lo) && (-4.0..=-2.0).contains(&hi),
            "sombrero heights {lo}..{hi}"
        );
        // The grid reaches the peak at its centre sample (r = 0, cos 0 · e⁰ = 1).
        assert_eq!(hi, -2.0);
    }
    assert_eq!(
        [
            Generator::Lattice,
            Generator::Shells,
            Generator::Jacks,
            Generator::Sombrero
        ]
        .map(|g| g.default_depth()),
        [12, 5, 1, 1]
    );
}

/// The default lattice's eye rays, against the invariants Havran and Sixta published
/// for it ("Comparison of hierarchical grids", Ray Tracing News 12(1), 1999; the
/// SPD's docs/havran_stats_grids.txt): of 263,169 eye rays (513²), 261,170 hit. Their
/// camera is not exactly snell's (on the five SPD scenes of ../shared snell's eye
/// hits are 0–0.3% fewer than theirs), so the count is held to 0.1%: a view or a
/// lattice built wrong by one sphere spacing misses by far more.
#[test]
fn the_generated_lattice_meets_havrans_eye_ray_invariant() {
    let scene = nff(&snell::generate::Generator::Lattice.nff(12)).unwrap();
    let r = render(&scene, &spd_settings(&scene, 512), &|| {});
    assert_eq!(r.counts.camera, 263_169);
    let hits = r.counts.camera_hits as f64;
    assert!(
        (hits - 261_170.0).abs() <= 261_170.0 * 1e-3,
        "lattice: {hits} eye rays hit, Havran and Sixta count 261,170"
    );
}

#[test]
fn a_ring_object_is_the_edge_midpoints_of_a_dodecahedron() {
    // The 30 sphere centres of one object (size 1) are the vertices of an
    // icosidodecahedron, the dodecahedron's edge midpoints: 30 distinct points on one
    // sphere, symmetric through its centre, each with four nearest neighbours at the
    // circumradius over the golden ratio.
    let text = snell::generate::Generator::Rings.nff(1);
    let centres: Vec<glam::DVec3> = text
        .lines()
        .filter_map(|l| l.strip_prefix("s "))
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
            glam::DVec3::new(v[0], v[1], v[2])
        })
        .collect();
    assert_eq!(centres.len(), 30);
    let centre = centres.iter().sum::<glam::DVec3>() / 30.0;
    let radius = 1.0 / (1.0 + 0.07412);
    let phi = (1.0 + 5f64.sqrt()) / 2.0;
    for (i, p) in centres.iter().enumerate() {
        assert!(
            ((*p - centre).length() - radius).abs() < 1e-12,
            "point {i} off the sphere"
        );
        let mirror = 2.0 * centre - *p;
        assert!(
            centres.iter().any(|q| (*q - mirror).length() < 1e-12),
            "point {i} has no opposite"
        );
        let mut d: Vec<f64> = centres
            .iter()
            .map(|q| (*q - *p).length())
            .filter(|d| *d > 1e-9)
            .collect();
        assert_eq!(d.len(), 29, "point {i} repeated");
        d.sort_by(f64::total_cmp);
        for (k, dk) in d.iter().take(4).enumerate() {
            assert!((dk - radius / phi).abs() < 1e-12, "point {i}: neighbour {k} at {dk}");
        }
        assert!(d[4] > radius / phi * 1.1, "point {i} has a fifth nearest neighbour");
    }
}

/// A wall on y = 0 covering x ≥ 0.3 − 0.6 z in front of the camera (a slanted edge,
/// so that every corner row differs), in an image of odd, unequal sides, rendered the
/// SPD's way on `threads` threads.
fn half_wall(threads: usize) -> (Scene, snell::render::Rendered) {
    let text = "v\nfrom 0 -10 0\nat 0 0 0\nup 0 0 1\nangle 40\nhither 1\nresolution 9 5\n\
                b 0.2 0.3 0.4\nl 0 -10 0\nf 1 1 1 1 0 1 0 1\n\
                p 4\n60.3 0 -100\n200 0 -100\n200 0 100\n-59.7 0 100\n";
    let scene = nff(text).unwrap();
    let o = RenderOptions {
        spd: true,
        ..Default::default()
    };
    let settings = RenderSettings::for_scene(&o, &scene).unwrap();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    let r = pool.install(|| render(&scene, &settings, &|| {}));
    (scene, r)
}

#[test]
fn spd_pixels_are_the_mean_of_their_four_corners() {
    let (scene, r) = half_wall(2);
    let (w, h) = (9u32, 5u32);
    assert_eq!((r.film.width, r.film.height), (w, h));
    // Which corner rays meet the wall, from the camera's own rays and the plane,
    // not from the renderer's walk.
    let camera = scene.camera.with_resolution(w, h);
    let hits = |x: u32, y: u32| {
        let ray = camera.ray(x as f32, y as f32);
        let t = -ray.o.y / ray.d.y;
        let p = ray.o + ray.d * t;
        let edge = 0.3 - 0.6 * p.z;
        // No corner lies within 0.05 of the edge, so rounding cannot decide one.
        assert!(
            (p.x - edge).abs() > 0.05,
            "corner ({x}, {y}) at {p}, the edge at x = {edge}"
        );
        t > 0.0 && p.x >= edge
    };
    let mut partial = 0;
    for y in 0..h {
        for x in 0..w {
            let corners = [hits(x, y), hits(x + 1, y), hits(x, y + 1), hits(x + 1, y + 1)];
            let expected = corners.iter().filter(|&&c| c).count() as f32 / 4.0;
            let got = r.film.coverage[(y * w + x) as usize];
            assert_eq!(got, expected, "pixel ({x}, {y})");
            partial += usize::from(expected > 0.0 && expected < 1.0);
        }
    }
    // The edge crosses the image: some pixels are partly covered.
    assert!(partial >= h as usize, "{partial} partly covered pixels");
    // The same bits on one thread.
    let (_, one) = half_wall(1);
    assert_eq!(one.film.xyz, r.film.xyz);
    assert_eq!(one.film.coverage, r.film.coverage);
}

#[test]
fn an_spd_render_stopped_at_any_point_returns_nothing() {
    let scene = nff(&format!(
        "{VIEW}b 0.2 0.3 0.4\nl 0 -10 0\nf 1 1 1 1 0 1 0 1\ns 0 0 0 1\n"
    ))
    .unwrap();
    let settings = spd_settings(&scene, 24);
    for after in [0usize, 1, 7, 100, 400] {
        let calls = std::sync::atomic::AtomicUsize::new(0);
        let stop = || calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed) >= after;
        let r = snell::render::render_until(&scene, &settings, &|| {}, &stop);
        assert!(r.is_none(), "stopped after {after} checks");
    }
    // Never stopped, it renders.
    assert!(snell::render::render_until(&scene, &settings, &|| {}, &|| false).is_some());
}

/// The shadow cache (src/integrator/occluders.rs) changes the work, never the light.
/// On the SPD lattice at size 3 (six lights; most of its shadow rays are blocked)
/// and rings at size 2, every camera sample of a 96 × 96 grid traced row by row with
/// the row's cache gives the radiance bits of the same sample traced with a fresh,
/// empty cache, while the cache saves node visits; and the renders on one and two
/// threads give the same film bits and the same ray, node and test counts (each row
/// starts with an empty cache, whichever thread traces it).
#[test]
fn the_shadow_cache_changes_the_work_not_the_image() {
    use snell::integrator::{Integrator, Occluders, RayCounts};
    use snell::sampler::SampleRng;
    use snell::spectrum::MAX_WAVELENGTHS;
    for (generator, size) in [
        (snell::generate::Generator::Lattice, 3),
        (snell::generate::Generator::Rings, 2),
    ] {
        let scene = nff(&generator.nff(size)).unwrap();
        let settings = spd_settings(&scene, 96);
        let int = Integrator::new(&scene, &settings);
        let camera = scene.camera.with_resolution(96, 96);
        let (mut cached, mut fresh) = (RayCounts::default(), RayCounts::default());
        let mut lit = 0;
        for y in 0..96 {
            let mut occluders = Occluders::default();
            for x in 0..96 {
                let ray = camera.ray(x as f32, y as f32);
                let key = (y * 96 + x) as u64;
                let trace = |occluders: &mut Occluders, counts: &mut RayCounts| {
                    let mut rng = SampleRng::new(5, key, 0);
                    let wl = int.wavelengths().sample(rng.uniform());
                    let s = int.pixel_sample_in::<MAX_WAVELENGTHS>(&ray, wl, &mut rng, None, counts, occluders);
                    s.l.0[..wl.n].iter().map(|v| v.to_bits()).collect::<Vec<u32>>()
                };
                let with = trace(&mut occluders, &mut cached);
                let without = trace(&mut Occluders::default(), &mut fresh);
                assert_eq!(with, without, "{generator:?}: sample ({x}, {y})");
                lit += usize::from(with.iter().any(|&b| b != 0));
            }
        }
        assert_eq!(
            (cached.shadow, cached.camera_hits),
            (fresh.shadow, fresh.camera_hits),
            "{generator:?}"
        );
        assert!(
            lit > 2000 && cached.shadow > 10_000,
            "{generator:?}: {lit} lit, {cached:?}"
        );
        assert!(
            (cached.node_visits as f64) < 0.95 * fresh.node_visits as f64,
            "{generator:?}: {} node visits with the cache, {} without",
            cached.node_visits,
            fresh.node_visits
        );
        let on = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| render(&scene, &settings, &|| {}))
        };
        let (one, two) = (on(1), on(2));
        assert_eq!(one.counts, two.counts, "{generator:?}: counts on 1 and 2 threads");
        let bits = |r: &snell::render::Rendered| r.film.xyz.iter().flatten().map(|v| v.to_bits()).collect::<Vec<u64>>();
        assert_eq!(bits(&one), bits(&two), "{generator:?}: film on 1 and 2 threads");
    }
}

/// A scene whose every surface is opaque traces its shadow rays with the walk that
/// stops at the first crossing (`Accel::occluded_hinted`); with one transmissive
/// material anywhere in the scene, the shadow rays go through the walk that sums
/// transmittances. Lattice at size 3, and the same lattice with a tiny glass sphere
/// far below it (which no ray meets), give the same film bits and ray counts, on
/// one thread and on two.
#[test]
fn an_opaque_scene_shades_as_the_transmittance_walk_does() {
    let opaque = snell::generate::Generator::Lattice.nff(3);
    let with_glass = format!("{opaque}f 1 1 1 0 0 1 0.9 1.5\ns 0 0 -10000 0.001\n");
    let mut films = Vec::new();
    for text in [&opaque, &with_glass] {
        let scene = nff(text).unwrap();
        assert_eq!(
            scene.materials.iter().any(|m| !m.is_opaque()),
            text == &with_glass,
            "which scene transmits"
        );
        let settings = spd_settings(&scene, 96);
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let r = pool.install(|| render(&scene, &settings, &|| {}));
            let c = r.counts;
            let bits: Vec<u64> = r.film.xyz.iter().flatten().map(|v| v.to_bits()).collect();
            films.push((bits, [c.camera, c.camera_hits, c.shadow, c.reflection, c.refraction]));
        }
    }
    assert!(films[0].1[2] > 10_000, "shadow rays: {:?}", films[0].1);
    for (i, f) in films.iter().enumerate().skip(1) {
        assert_eq!(f.1, films[0].1, "render {i}: ray counts");
        assert!(f.0 == films[0].0, "render {i}: film bits");
    }
}

/// Repeated `f` lines (the SPD's lattice writes one before each primitive) give
/// materials of their own, named by their line, whose spectra are the first such
/// line's, shared rather than upsampled from RGB again; a line that differs in any
/// field gets spectra of its own.
#[test]
fn repeated_nff_surfaces_share_their_spectra() {
    use snell::spectrum::Spectrum;
    let text = "v\nfrom 0 -10 0\nat 0 0 0\nup 0 0 1\nangle 40\nhither 1\nresolution 8 8\n\
                l 0 -10 0\n\
                f 0.9 0.1 0.1 0.8 0 1 0 1\ns 0 0 0 1\n\
                f 0.9 0.1 0.1 0.8 0 1 0 1\ns 3 0 0 1\n\
                f 0.9 0.1 0.1 0.7 0 1 0 1\ns -3 0 0 1\n\
                f 0.9 0.1 0.2 0.8 0 1 0 1\ns 0 0 3 1\n";
    let scene = nff(text).unwrap();
    let m = &scene.materials;
    assert_eq!(m.len(), 4);
    let names: Vec<&str> = m.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["surface0", "surface1", "surface2", "surface3"]);
    let table = |i: usize| match &m[i].diffuse {
        Spectrum::Dense(t) => t.clone(),
        other => panic!("surface{i}: a coloured diffuse should be dense, got {other:?}"),
    };
    assert!(std::sync::Arc::ptr_eq(&table(0), &table(1)));
    assert_eq!(m[0].diffuse, m[1].diffuse);
    assert_ne!(m[0].diffuse, m[2].diffuse, "kd 0.8 and 0.7");
    assert_ne!(m[0].diffuse, m[3].diffuse, "blue 0.1 and 0.2");
}

/// The SPD corner loop's shortcut for background corners
/// (`Integrator::background_seen`): a camera ray it says surely misses is one that
/// the full trace finds hitting nothing, with the same XYZ to the bit and the same
/// counts; a ray it lets through is counted for nothing. The film's form of it
/// (`Integrator::background_sample`) takes the same rays and gives the full trace's
/// radiance to the bit. Over jacks (mostly background), a scene of spheres, a cone
/// and a polygon at scales 1e-6 to 1e9, an empty scene and a scene of two trees,
/// with rays on a fine grid and rays aimed a hair inside and outside each sphere's
/// silhouette and each polygon corner, where a box test is closest to wrong.
#[test]
fn a_corner_that_surely_misses_is_what_the_full_trace_sees() {
    use snell::integrator::{Integrator, Occluders, RayCounts};
    use snell::sampler::SampleRng;
    use snell::spectrum::MAX_WAVELENGTHS;
    let scaled = |s: f64| {
        format!(
            "b 0.2 0.3 0.5\nv\nfrom 0 0 {}\nat 0 0 0\nup 0 1 0\nangle 30\nhither {}\nresolution 8 8\n\
             l {} {} {}\nf 0.8 0.4 0.2 0.6 0.3 10 0 1\n\
             s {} 0 0 {}\ns {} {} 0 {}\nc 0 {} 0 {} 0 {} 0 {}\n\
             p 3\n{} {} 0\n{} {} 0\n{} {} {}\n",
            -8.0 * s,
            0.001 * s,
            5.0 * s,
            5.0 * s,
            -5.0 * s,
            -s,
            0.4 * s,
            1.1 * s,
            0.9 * s,
            0.2 * s,
            -1.5 * s,
            0.1 * s,
            -0.5 * s,
            0.05 * s,
            0.6 * s,
            -1.2 * s,
            1.6 * s,
            -1.2 * s,
            1.2 * s,
            -0.2 * s,
            0.3 * s,
        )
    };
    let jacks = snell::generate::Generator::Jacks.nff(1);
    let mut scenes = vec![("jacks".to_string(), jacks.clone())];
    for s in [1e-6, 1.0, 1e9] {
        scenes.push((format!("scale {s:e}"), scaled(s)));
    }
    // No primitive at all: every ray surely misses. And 657 primitives of jacks
    // with a sphere far out (two trees, the outlier's its own): the shortcut is
    // never taken.
    scenes.push(("empty".to_string(), scaled(1.0).split("s ").next().unwrap().to_string()));
    let deeper = snell::generate::Generator::Jacks.nff(3);
    scenes.push(("two trees".to_string(), format!("{deeper}s 0 0 5000 1\n")));
    for (name, text) in scenes {
        let scene = nff(&text).unwrap();
        let settings = spd_settings(&scene, 8);
        let int = Integrator::new(&scene, &settings);
        let camera = scene.camera.with_resolution(160, 160);
        let mut rays: Vec<Ray> = Vec::new();
        for y in 0..=160 {
            for x in 0..=160 {
                rays.push(camera.ray(x as f32, y as f32));
            }
        }
        // Rays through points a relative 1e-6 inside and outside each sphere's
        // silhouette, and each vertex of the polygon.
        let eye = camera.ray(80.0, 80.0).o;
        let mut aims: Vec<Vec3A> = Vec::new();
        let numbers = |l: &str| {
            l.split_whitespace()
                .skip(1)
                .map(|w| w.parse::<f32>().unwrap())
                .collect::<Vec<_>>()
        };
        let lines: Vec<&str> = text.lines().collect();
        for (k, l) in lines.iter().enumerate() {
            if l.starts_with("s ") {
                let v = numbers(l);
                let (c, r) = (Vec3A::new(v[0], v[1], v[2]), v[3]);
                for k in 0..16 {
                    let a = k as f32 * std::f32::consts::TAU / 16.0;
                    for f in [1.0 - 1e-6, 1.0 + 1e-6] {
                        aims.push(c + Vec3A::new(a.cos(), a.sin(), 0.0) * r * f);
                    }
                }
            } else if l.starts_with("p ") {
                for v in &lines[k + 1..k + 4] {
                    let v: Vec<f32> = v.split_whitespace().map(|w| w.parse().unwrap()).collect();
                    aims.push(Vec3A::new(v[0], v[1], v[2]));
                }
            }
        }
        assert!(aims.len() >= 64 || name == "empty", "{name}: {} aims", aims.len());
        for a in aims {
            rays.push(Ray::new(eye, (a - eye).normalize()));
        }
        let (mut shortcuts, mut misses) = (0, 0);
        for (i, ray) in rays.iter().enumerate() {
            let mut rng = SampleRng::new(3, i as u64, 0);
            let wl = int.wavelengths().sample(rng.uniform());
            let mut quick = RayCounts::default();
            let seen = int.background_seen::<MAX_WAVELENGTHS>(ray, wl, &mut quick);
            let mut full = RayCounts::default();
            let s =
                int.pixel_sample_in::<MAX_WAVELENGTHS>(ray, wl, &mut rng, None, &mut full, &mut Occluders::default());
            misses += usize::from(s.first.is_none());
            // The film's form of it, which keeps the radiance: the same sample.
            let mut film = RayCounts::default();
            let sample = int.background_sample::<MAX_WAVELENGTHS>(ray, wl, &mut film);
            assert_eq!(
                sample.is_some(),
                seen.is_some(),
                "{name}: ray {i}: the two shortcuts disagree"
            );
            assert_eq!(film, quick, "{name}: ray {i}: the two shortcuts count differently");
            if let Some(sample) = sample {
                assert!(sample.first.is_none());
                let bits = |l: &[f32]| l.iter().map(|v| v.to_bits()).collect::<Vec<u32>>();
                assert_eq!(bits(&sample.l.0), bits(&s.l.0), "{name}: ray {i}: radiance");
            }
            match seen {
                Some(xyz) => {
                    shortcuts += 1;
                    assert!(s.first.is_none(), "{name}: ray {i} {ray:?} was said to miss but hit");
                    let traced = int.background_xyz(wl).unwrap_or_else(|| wl.to_xyz(&s.l));
                    assert_eq!(xyz.map(f64::to_bits), traced.map(f64::to_bits), "{name}: ray {i}");
                    assert_eq!(quick, full, "{name}: ray {i}: counts");
                }
                None => assert_eq!(
                    quick,
                    RayCounts::default(),
                    "{name}: ray {i}: counted though let through"
                ),
            }
        }
        let n = rays.len();
        match name.as_str() {
            "empty" => assert_eq!((shortcuts, misses), (n, n), "{name}"),
            "two trees" => assert!(
                shortcuts == 0 && misses > 10_000,
                "{name}: {shortcuts} shortcuts, {misses} misses"
            ),
            // Most misses take the shortcut; some rays near the objects do not.
            _ => assert!(
                shortcuts > n / 2 && shortcuts <= misses && misses < n,
                "{name}: {shortcuts} shortcuts, {misses} misses of {n} rays"
            ),
        }
    }
}

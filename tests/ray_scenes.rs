//! The course's `.ray` scenes: every directive parses into what it says, the three
//! dialects lower to the same scene, out-of-order directives warn with their line,
//! instances hit where the flattened geometry does, the course's command line runs
//! as typed, and every file of ../shared/scenes/ray renders (or names the include
//! that is missing) without NaN or Inf.

use crate::common::snell_bin;
use snell::geometry::Ray;
use snell::options::RenderOptions;
use snell::render::render;
use snell::scene::{LightShape, LoadOptions, Scene};
use snell::settings::RenderSettings;
use std::path::{Path, PathBuf};
use std::process::Command;

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// A 2×2 PNG: red, green / blue, white (rows from the top).
fn write_png(path: &Path) {
    let img = image::RgbImage::from_raw(2, 2, vec![255, 0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 255]).unwrap();
    img.save(path).unwrap();
}

fn small(scene: &Scene) -> RenderSettings {
    RenderSettings::for_scene(
        &RenderOptions {
            width: Some(48),
            height: Some(36),
            spp: Some(1),
            light_samples: Some(4),
            ..Default::default()
        },
        scene,
    )
    .unwrap()
}

#[test]
fn every_v4_directive_parses_into_what_it_says() {
    let dir = tempfile::tempdir().unwrap();
    write_png(&dir.path().join("tex.png"));
    write(
        dir.path(),
        "sub.ray",
        "#camera 0 0 0  0 0 0  0 0 0  0\n\
         #light_point 1 1 1  1 1 1  1 1 1  0 9 0  1 0 0  // a sub-file's lights are ignored\n\
         #material 0 0 0  0 0 0  0.5 0.5 0.5  0 0 0 1  0 0 0  1  -1  !!\n\
         #shape_sphere 0  0 0 0  0.5\n",
    );
    let text = "\
#camera  0 2 8  0 -0.2 -1  0 1 0  0.6
#light_dir    0.1 0.1 0.1  1 1 1  0.5 0.5 0.5  0 -1 -1
#light_point  0 0 0  1 0.5 0.5  1 1 1  0 5 5  1 0.1 0.01
#light_spot   0 0 0  1 1 1  1 1 1  0 5 0  0 -1 0  1 0 0  0.5 2
#light_sphere 0 0 0  1 1 1  1 1 1  2 5 2  0.5  1 0 0
#shader vertex.glsl fragment.glsl
// local
#texture tex.png
#material 0 0 0  0.1 0.1 0.1  0.8 0.8 0.8  0.2 0.2 0.2 20  0 0 0  1  0  !!
#material 0 0 0  0 0 0  0 0 0  0.1 0.1 0.1 100  0.9 0.9 0.9  1.5  -1  !N-BK7!
#vertex -3 0 -3  0 1 0  0 0
#vertex  3 0 -3  0 1 0  1 0
#vertex  3 0  3  0 1 0  1 1
#vertex -3 0  3  0 1 0  0 1
#ray_file sub.ray
#key_file motion.key
// shapes
#shape_sphere 1  0 1 0  1
#shape_box 0  2 0.5 0  1 1 1
#shape_cylinder 0  -2 0.5 0  0.5 1
#shape_cone 0  -2 1.5 0  0.5 1
#shape_torus 0  0 0.2 2  0.1 0.5
#shape_triangles 0
  #shape_list_begin
    #shape_triangle 0 2 1
    #shape_list_begin
      #shape_triangle 0 3 2
    #shape_list_end
  #shape_list_end
#static_affine 1 0 0 0  0 1 0 0  0 0 1 0  3 1 3 1
  #static_affine 2 0 0 0  0 2 0 0  0 0 2 0  0 0 0 1
    #ray_file_instance 0
#dynamic_affine walk
  #ray_file_instance 0
#shape_list_begin
  #shape_sphere 0  -3 3 0  0.2
#shape_list_end
#shape_union
  #shape_list_begin
    #shape_sphere 0  3 3 0  0.3
    #shape_box 0  3.3 3 0  0.4 0.4 0.4
  #shape_list_end
#shape_intersection
  #shape_list_begin
    #shape_sphere 1  0 3 -2  0.5
    #shape_box 1  0 3 -2  0.6 0.6 0.6
  #shape_list_end
#shape_difference
  #shape_cylinder 0  -3 3 -2  0.5 0.2
  #shape_cylinder 0  -3 3 -2  0.3 1
";
    let path = write(dir.path(), "all.ray", text);
    let scene = Scene::load(&path).unwrap();
    // Four lights of four kinds, with their own specular colours where they differ.
    let kinds: Vec<&str> = scene
        .lights
        .iter()
        .map(|l| match l.shape {
            LightShape::Directional { .. } => "dir",
            LightShape::Point { .. } => "point",
            LightShape::Spot { .. } => "spot",
            LightShape::Sphere { .. } => "sphere",
            LightShape::Rectangle { .. } => "rect",
        })
        .collect();
    assert_eq!(kinds, ["dir", "point", "spot", "sphere"]);
    assert!(scene.lights[0].specular.is_some() && scene.lights[2].specular.is_none());
    // The spot's cut-off is in radians.
    if let LightShape::Spot { cos_cutoff, .. } = scene.lights[2].shape {
        assert!((cos_cutoff - 0.5f32.cos()).abs() < 1e-6);
    }
    // Two materials of the top file and one of the sub-file; the glass is N-BK7.
    assert_eq!(scene.materials.len(), 3);
    assert!(scene.materials[1].ior.is_dispersive(), "!N-BK7! names the glass");
    assert!(scene.materials[0].textures[1].is_some(), "texture 0 multiplies D");
    // Shapes: sphere, box, cylinder, cone, torus, 2 triangles, 2 instances, the
    // list's sphere, and 3 booleans.
    assert_eq!(scene.objects.len(), 12, "{:?}", scene.objects);
    assert_eq!(scene.accel.primitive_count(), 13);
    let warnings = scene.warnings.join("\n");
    assert!(
        warnings.contains("all.ray:16:1: key file motion.key is not read"),
        "{warnings}"
    );
    assert!(
        warnings.contains("all.ray:33:1: #dynamic_affine walk is animated"),
        "{warnings}"
    );
    // The camera's field of view is the full vertical angle in radians.
    assert!((scene.camera.fov_degrees() - 0.6f32.to_degrees()).abs() < 1e-3);
    assert!(scene.inputs.iter().any(|p| p.ends_with("tex.png")) && scene.inputs.iter().any(|p| p.ends_with("sub.ray")));
    let r = render(&scene, &small(&scene), &|| {});
    assert_eq!(r.nonfinite, 0);
    assert!(r.film.coverage.iter().any(|c| *c > 0.0));
}

/// One scene in the three dialects: a red sphere and a square under a transform,
/// a directional light, the ambient light, a black background (V4 has no other).
const V2: &str = "\
#camera 0 3 8  0 -0.3 -1  0 1 0  0.6
#background 0 0 0
#ambient 0.1 0.1 0.1
#light_num 1
#light_dir 1 1 1  -1 -1 -1
#material_num 1
#material 0 0 0  1 1 1  0.8 0.2 0.1  0.5 0.5 0.5 40  0 0 0  1  -1  !!
#vertex_num 4
#vertex -2 0 -2  0 1 0  0 0
#vertex  2 0 -2  0 1 0  1 0
#vertex  2 0  2  0 1 0  1 1
#vertex -2 0  2  0 1 0  0 1
#shape_sphere 0  0 1 0  1
#group_begin
  2 0 0 0
  0 1 0 -0.5
  0 0 1 0
  0 0 0 1
  #shape_triangle 0  0 2 1
  #shape_triangle 0  0 3 2
#group_end
";

const V3: &str = "\
#camera 0 3 8  0 -0.3 -1  0 1 0  0.6
#background 0 0 0
#light_dir 0.1 0.1 0.1  1 1 1  1 1 1  -1 -1 -1
#material 0 0 0  1 1 1  0.8 0.2 0.1  0.5 0.5 0.5 40  0 0 0  1  -1  !!
#shape_sphere 0  0 1 0  1
#group_begin
  2 0 0 0
  0 1 0 -0.5
  0 0 1 0
  0 0 0 1
  #shape_triangles_begin 0
    #vertex -2 0 -2  0 1 0  0 0
    #vertex  2 0 -2  0 1 0  1 0
    #vertex  2 0  2  0 1 0  1 1
    #vertex -2 0  2  0 1 0  0 1
    #shape_triangle 0 2 1
    #shape_triangle 0 3 2
  #shape_triangles_end
#group_end
";

const V4: &str = "\
#camera 0 3 8  0 -0.3 -1  0 1 0  0.6
#light_dir 0.1 0.1 0.1  1 1 1  1 1 1  -1 -1 -1
#material 0 0 0  1 1 1  0.8 0.2 0.1  0.5 0.5 0.5 40  0 0 0  1  -1  !!
#vertex -2 0 -2  0 1 0  0 0
#vertex  2 0 -2  0 1 0  1 0
#vertex  2 0  2  0 1 0  1 1
#vertex -2 0  2  0 1 0  0 1
#shape_sphere 0  0 1 0  1
#static_affine 2 0 0 0  0 1 0 0  0 0 1 0  0 -0.5 0 1
  #shape_triangles 0
    #shape_list_begin
      #shape_triangle 0 2 1
      #shape_triangle 0 3 2
    #shape_list_end
";

#[test]
fn the_three_dialects_lower_to_the_same_scene() {
    let dir = tempfile::tempdir().unwrap();
    let mut images = Vec::new();
    for (name, text) in [("v2.ray", V2), ("v3.ray", V3), ("v4.ray", V4)] {
        let scene = Scene::load(&write(dir.path(), name, text)).unwrap();
        assert_eq!(scene.accel.primitive_count(), 3, "{name}");
        let r = render(&scene, &small(&scene), &|| {});
        images.push((name, r.film));
    }
    let (_, v2) = &images[0];
    assert!(v2.coverage.iter().any(|c| *c > 0.0));
    for (name, film) in &images[1..] {
        for (i, (a, b)) in v2.xyz.iter().zip(&film.xyz).enumerate() {
            for k in 0..3 {
                assert!(
                    (a[k] - b[k]).abs() <= 1e-6 * a[k].abs().max(1.0),
                    "{name}: pixel {i}: {a:?} vs {b:?}"
                );
            }
        }
    }
}

#[test]
fn out_of_order_directives_warn_with_their_line() {
    let dir = tempfile::tempdir().unwrap();
    let text = "#camera 0 0 5  0 0 -1  0 1 0  0.5\n\
                #shape_sphere 0  0 0 0  1\n\
                #material 0 0 0  0 0 0  0.5 0.5 0.5  0 0 0 1  0 0 0  1  -1  !!\n\
                #light_point 0 0 0  1 1 1  1 1 1  0 5 5  1 0 0\n";
    let scene = Scene::load(&write(dir.path(), "o.ray", text)).unwrap();
    let w = scene.warnings.join("\n");
    assert!(w.contains("o.ray:3:1: #material is a local"), "{w}");
    assert!(w.contains("o.ray:4:1: #light_point is a global"), "{w}");
    assert!(w.contains("the course's parser skips it, snell uses it"), "{w}");
    assert_eq!(scene.lights.len(), 1);
}

#[test]
fn instances_hit_where_the_flattened_geometry_does() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = "#material 0 0 0  0 0 0  0.5 0.5 0.5  0 0 0 1  0 0 0  1  -1  !!\n\
                #vertex 0 0 0  0 0 0  0 0\n#vertex 1 0 0  0 0 0  0 0\n#vertex 0 1 0  0 0 0  0 0\n#vertex 0 0 1  0 0 0  0 0\n\
                #shape_triangles 0\n#shape_list_begin\n\
                #shape_triangle 0 2 1\n#shape_triangle 0 1 3\n#shape_triangle 0 3 2\n#shape_triangle 1 2 3\n\
                #shape_list_end\n#shape_torus 0  0.3 0.3 0.3  0.05 0.2\n";
    write(dir.path(), "tet.ray", mesh);
    let placements = [
        "1 0 0 0  0 1 0 0  0 0 1 0  0 0 0 1",
        "0 1 0 0  -1 0 0 0  0 0 1 0  2 0 0 1",
        "2 0 0 0  0 0.5 0 0  0 0 1.5 0  -2 0.5 -1 1",
    ];
    let head = "#camera 0 1 5  0 -0.1 -1  0 1 0  0.8\n#light_dir 0 0 0  1 1 1  1 1 1  0 -1 -1\n";
    let mut instanced = format!("{head}#ray_file tet.ray\n");
    let mut flat = format!("{head}{}", mesh.split("#shape_triangles").next().unwrap());
    for p in placements {
        instanced += &format!("#static_affine {p}\n  #ray_file_instance 0\n");
        flat += &format!(
            "#static_affine {p}\n#shape_list_begin\n#shape_triangles 0\n#shape_list_begin\n\
             #shape_triangle 0 2 1\n#shape_triangle 0 1 3\n#shape_triangle 0 3 2\n#shape_triangle 1 2 3\n\
             #shape_list_end\n#shape_torus 0  0.3 0.3 0.3  0.05 0.2\n#shape_list_end\n"
        );
    }
    let a = Scene::load(&write(dir.path(), "inst.ray", &instanced)).unwrap();
    let b = Scene::load(&write(dir.path(), "flat.ray", &flat)).unwrap();
    assert_eq!(a.accel.primitive_count(), 3, "three instances at the top level");
    assert_eq!(b.accel.primitive_count(), 15);
    let cam = a.camera.with_resolution(120, 90);
    let (mut hits, mut misses) = (0, 0);
    for y in 0..90 {
        for x in 0..120 {
            let r: Ray = cam.ray(x as f32 + 0.5, y as f32 + 0.5);
            match (
                a.accel.closest_hit(&r, f32::INFINITY),
                b.accel.closest_hit(&r, f32::INFINITY),
            ) {
                (None, None) => misses += 1,
                (Some(h), Some(g)) => {
                    hits += 1;
                    assert!((h.t - g.t).abs() <= 1e-5 * g.t, "pixel {x},{y}: {} vs {}", h.t, g.t);
                    assert!((h.ng - g.ng).length() < 1e-4, "pixel {x},{y}");
                    assert!((h.p - g.p).length() <= 1e-5 * g.p.length().max(1.0), "pixel {x},{y}");
                }
                // A ray through an edge shared by two triangles may round either
                // way in two different frames; none does on this grid.
                (h, g) => panic!(
                    "pixel {x},{y}: instance {:?}, flattened {:?}",
                    h.map(|h| h.t),
                    g.map(|g| g.t)
                ),
            }
        }
    }
    assert!(hits > 300 && misses > 300, "{hits} hits, {misses} misses");
}

#[test]
fn the_course_command_line_runs_as_typed() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "v4.ray", V4);
    for (args, out) in [
        (
            vec![
                "--in",
                "v4.ray",
                "--out",
                "a.bmp",
                "--width",
                "32",
                "--height",
                "24",
                "--rLimit",
                "3",
                "--cutOff",
                "0.001",
                "--lSamples",
                "4",
            ],
            "a.bmp",
        ),
        (
            vec![
                "render", "--in", "v4.ray", "--out", "b.png", "--width", "32", "--height", "24",
            ],
            "b.png",
        ),
        (
            vec!["render", "v4.ray", "--out", "c.jpg", "--width", "32", "--height", "24"],
            "c.jpg",
        ),
        (
            vec!["render", "v4.ray", "-o", "d.exr", "--width", "32", "--height", "24"],
            "d.exr",
        ),
    ] {
        let o = Command::new(snell_bin())
            .args(&args)
            .current_dir(dir.path())
            .output()
            .unwrap();
        assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
        let bytes = std::fs::read(dir.path().join(out)).unwrap();
        if out != "d.exr" {
            let img = image::load_from_memory(&bytes).unwrap();
            assert_eq!((img.width(), img.height()), (32, 24), "{out}");
        }
    }
    // An 8-bit output takes no EXR layers.
    let o = Command::new(snell_bin())
        .args(["--in", "v4.ray", "--out", "e.bmp", "--aov", "Z"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("give an .exr output"));
    assert!(!dir.path().join("e.bmp").exists());
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    let dir = tempfile::tempdir().unwrap();
    let head = "#camera 0 0 5  0 0 -1  0 1 0  0.5\n#material 0 0 0  0 0 0  1 1 1  0 0 0 1  0 0 0  1  -1  !!\n";
    // 900 lists in lists, and 900 transforms of transforms, hold a sphere.
    let lists = format!(
        "{head}{}#shape_sphere 0  0 0 0  1\n{}",
        "#shape_list_begin\n".repeat(900),
        "#shape_list_end\n".repeat(900)
    );
    assert_eq!(
        Scene::load(&write(dir.path(), "lists.ray", &lists))
            .unwrap()
            .accel
            .primitive_count(),
        1
    );
    let affine = format!(
        "{head}{}#shape_sphere 0  0 0 0  1\n",
        "#static_affine 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n".repeat(900)
    );
    assert_eq!(
        Scene::load(&write(dir.path(), "affine.ray", &affine))
            .unwrap()
            .accel
            .primitive_count(),
        1
    );
    // 100,000 deep: refused at the line where it passes the limit.
    let deep = format!("{head}{}", "#shape_list_begin\n".repeat(100_000));
    let e = Scene::load(&write(dir.path(), "deep.ray", &deep))
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("deep.ray:1003:1: shapes nest deeper than 1000 levels"),
        "{e}"
    );
}

#[test]
fn toml_prototypes_nest_only_so_deep() {
    let mut text = String::from("[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n[materials.m]\ndiffuse = 1\n");
    for i in 0..100 {
        text += &format!(
            "[prototypes.p{i}]\nshapes = [{{ type = \"instance\", prototype = \"p{}\" }}]\n",
            i + 1
        );
    }
    text += "[prototypes.p100]\nshapes = [{ type = \"sphere\", material = \"m\", center = [0, 0, 0], radius = 1 }]\n";
    let deep = format!("{text}[[shapes]]\ntype = \"instance\"\nprototype = \"p0\"\n");
    let e = Scene::parse(&deep, Path::new("p.toml"), Path::new("."))
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("prototypes nest deeper than 64"), "{e}");
    // 40 deep is fine.
    let ok = format!("{text}[[shapes]]\ntype = \"instance\"\nprototype = \"p60\"\n");
    assert_eq!(
        Scene::parse(&ok, Path::new("p.toml"), Path::new("."))
            .unwrap()
            .accel
            .primitive_count(),
        1
    );
}

/// A `.ray` sub-file of a 100 × 50 grid of quads: 10,000 triangles.
pub fn grid_mesh_ray() -> String {
    let mut t = String::from("#material 0 0 0  0.1 0.1 0.1  0.7 0.7 0.7  0 0 0 1  0 0 0  1  -1  !!\n");
    for j in 0..=50 {
        for i in 0..=100 {
            let (x, z) = (i as f64 / 100.0, j as f64 / 50.0);
            let y = 0.1 * ((x * 20.0).sin() * (z * 13.0).cos());
            t += &format!("#vertex {x} {y} {z}  0 0 0  {x} {z}\n");
        }
    }
    t += "#shape_triangles 0\n#shape_list_begin\n";
    for j in 0..50 {
        for i in 0..100 {
            let v = |a: usize, b: usize| b * 101 + a;
            t += &format!("#shape_triangle {} {} {}\n", v(i, j), v(i + 1, j + 1), v(i + 1, j));
            t += &format!("#shape_triangle {} {} {}\n", v(i, j), v(i, j + 1), v(i + 1, j + 1));
        }
    }
    t + "#shape_list_end\n"
}

#[test]
fn ten_thousand_instances_of_a_ten_thousand_triangle_mesh_render_in_the_memory_of_one() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "grid.ray", &grid_mesh_ray());
    let mut top = String::from(
        "#camera 50 60 130  0 -0.5 -1  0 1 0  0.7\n#light_dir 0.1 0.1 0.1  1 1 1  1 1 1  -1 -2 -1\n#ray_file grid.ray\n",
    );
    for j in 0..100 {
        for i in 0..100 {
            top += &format!("#static_affine 1 0 0 0  0 1 0 0  0 0 1 0  {i} 0 {j} 1\n  #ray_file_instance 0\n");
        }
    }
    write(dir.path(), "field.ray", &top);
    // 1e8 triangles flattened would take over 10 GB; the instanced scene renders
    // inside 1 GB of address space.
    let o = Command::new("sh")
        .args([
            "-c",
            &format!(
                "ulimit -v 1000000; exec {} render field.ray -o f.exr --width 64 --height 48 --stats",
                snell_bin()
            ),
        ])
        .current_dir(dir.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("field.ray: 64x48, 10000 primitives"), "{err}");
}

/// ../shared/scenes/ray, when it is here.
fn shared_ray_dir() -> Option<PathBuf> {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/scenes/ray");
    d.is_dir().then_some(d)
}

fn ray_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            ray_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "ray") {
            out.push(p);
        }
    }
}

#[test]
fn every_shared_course_scene_renders_or_names_its_missing_include() {
    let Some(dir) = shared_ray_dir() else {
        eprintln!(
            "SKIPPED every_shared_course_scene_renders_or_names_its_missing_include: ../shared/scenes/ray is not here"
        );
        return;
    };
    let mut files = Vec::new();
    ray_files(&dir, &mut files);
    assert_eq!(files.len(), 35, "the 35 scenes of SOURCES.tsv");
    let (mut whole, mut missing) = (0, 0);
    for f in &files {
        match Scene::load(f) {
            Ok(_) => whole += 1,
            Err(e) => {
                // The only error allowed: an include that is not there, named with
                // the file, line and column that asks for it.
                let m = e.to_string();
                let named = m
                    .split(": cannot read ")
                    .nth(1)
                    .and_then(|r| r.split(": ").next())
                    .map(PathBuf::from);
                let named = named.unwrap_or_else(|| panic!("{}: not a missing include: {m}", f.display()));
                assert!(!named.exists(), "{}: {m}", f.display());
                assert!(
                    m.split(':').nth(1).is_some_and(|l| l.parse::<usize>().is_ok()),
                    "{}: no line in {m}",
                    f.display()
                );
                missing += 1;
            }
        }
        // With the missing includes left out, every file renders, finite.
        let scene = Scene::load_with(f, &LoadOptions { allow_missing: true })
            .unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        let r = render(&scene, &small(&scene), &|| {});
        assert_eq!(r.nonfinite, 0, "{}: NaN or Inf samples", f.display());
        assert!(
            r.film.xyz.iter().flatten().all(|v| v.is_finite() && *v >= 0.0),
            "{}",
            f.display()
        );
    }
    eprintln!("{whole} course scenes load whole, {missing} name a missing include");
    assert_eq!(whole + missing, 35);
}

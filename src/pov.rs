//! NFF to POV-Ray 3.7 scene language, for the side-by-side benchmark
//! (tests/bench/povray.py, docs/povray.md).
//!
//! The POV-Ray scene asks for the same work snell does in `--spd` mode: the same
//! camera, lights at the SPD's intensity √L/(2L) and the same ambient, Phong
//! highlights `Ks·(R·V)^Shine`, mirror reflection `Ks`, refraction by `T` through an
//! `ior`, trace depth 5 and no adaptive cutoff (`adc_bailout 0`). Spheres and open
//! cones stay analytic; polygons and patches become one `mesh` per material, cut
//! into the same triangles snell traces, patches as `smooth_triangle`s.
//!
//! POV-Ray is left-handed and NFF right-handed: the camera's `right` vector is
//! negated, the usual way to render right-handed data without a mirror image.

use crate::scene::nff::{Nff, Object};
use glam::Vec3A;
use std::fmt::Write;

/// The POV-Ray scene for `nff`; `depth` is `max_trace_level` (the eye ray is 1).
pub fn to_pov(nff: &Nff, depth: u32) -> String {
    let mut s = String::new();
    let v = |p: Vec3A| format!("<{}, {}, {}>", p.x, p.y, p.z);
    let level = nff.light_level();
    let cam = nff.camera();
    let aspect = cam.width as f64 / cam.height as f64;
    // POV's `angle` is horizontal and edge to edge.
    let half_v = (nff.edge_fov().to_radians() / 2.0).tan();
    let h_fov = 2.0 * (half_v * aspect).atan().to_degrees();
    let view = &nff.view;
    let (from, at, up) = (
        view.from.unwrap_or_default(),
        view.at.unwrap_or_default(),
        view.up.unwrap_or(Vec3A::Z),
    );
    let _ = writeln!(s, "// Converted from NFF by snell (src/pov.rs).\n#version 3.7;");
    let _ = writeln!(
        s,
        "global_settings {{ max_trace_level {depth} adc_bailout 0 assumed_gamma 1.0 ambient_light rgb <1, 1, 1> }}"
    );
    let [r, g, b] = nff.background;
    let _ = writeln!(s, "background {{ color rgb <{r}, {g}, {b}> }}");
    let _ = writeln!(
        s,
        "camera {{ perspective location {} sky {} up y right -x*{aspect} angle {h_fov} look_at {} }}",
        v(from),
        v(up),
        v(at)
    );
    for l in &nff.lights {
        let [r, g, b] = l.rgb.map(|c| c * level);
        let _ = writeln!(s, "light_source {{ {} color rgb <{r}, {g}, {b}> }}", v(l.position));
    }
    for (i, m) in nff.surfaces.iter().enumerate() {
        let [r, g, b] = m.rgb;
        let phong = if m.ks > 0.0 {
            format!(" phong {} phong_size {}", m.ks, m.shine)
        } else {
            String::new()
        };
        let reflection = if m.ks > 0.0 {
            format!(" reflection {}", m.ks)
        } else {
            String::new()
        };
        let interior = if m.t > 0.0 {
            format!(" interior {{ ior {} }}", m.ior)
        } else {
            String::new()
        };
        let _ = writeln!(
            s,
            "#declare M{i} = material {{ texture {{ pigment {{ color rgbt <{r}, {g}, {b}, {t}> }} \
             finish {{ ambient {a} diffuse {d}{phong}{reflection} }} }}{interior} }}",
            t = m.t,
            a = m.kd * level,
            d = m.kd,
        );
    }
    // Triangles, gathered into one mesh per material.
    let mut meshes: Vec<String> = vec![String::new(); nff.surfaces.len()];
    for object in &nff.objects {
        match object {
            Object::Sphere {
                center,
                radius,
                material,
            } => {
                let _ = writeln!(
                    s,
                    "sphere {{ {}, {} material {{ M{material} }} }}",
                    v(*center),
                    radius.abs()
                );
            }
            Object::Cone {
                base,
                r_base,
                apex,
                r_apex,
                material,
            } => {
                let _ = writeln!(
                    s,
                    "cone {{ {}, {}, {}, {} open material {{ M{material} }} }}",
                    v(*base),
                    r_base.abs(),
                    v(*apex),
                    r_apex.abs()
                );
            }
            Object::Polygon {
                vertices,
                normals,
                triangles,
                material,
            } => {
                let mesh = &mut meshes[*material as usize];
                for &[a, b, c] in triangles {
                    let _ = match normals {
                        Some(n) => writeln!(
                            mesh,
                            "  smooth_triangle {{ {}, {}, {}, {}, {}, {} }}",
                            v(vertices[a]),
                            v(n[a]),
                            v(vertices[b]),
                            v(n[b]),
                            v(vertices[c]),
                            v(n[c])
                        ),
                        None => writeln!(
                            mesh,
                            "  triangle {{ {}, {}, {} }}",
                            v(vertices[a]),
                            v(vertices[b]),
                            v(vertices[c])
                        ),
                    };
                }
            }
        }
    }
    for (i, mesh) in meshes.iter().enumerate().filter(|(_, m)| !m.is_empty()) {
        let _ = writeln!(s, "mesh {{\n{mesh}  material {{ M{i} }}\n}}");
    }
    s
}

//! Helpers shared by the test modules.

use glam::Vec3A;
use snell::geometry::MeshData;
use snell::options::RenderOptions;
use snell::render::{Rendered, render};
use snell::scene::Scene;
use snell::settings::RenderSettings;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// The repository's data folder.
pub fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data")
}

/// A scene from TOML text; relative paths resolve against data/scenes.
pub fn scene(text: &str) -> Scene {
    match Scene::parse(text, Path::new("test.toml"), &data_dir().join("scenes")) {
        Ok(s) => s,
        Err(e) => panic!("test scene does not parse: {e}"),
    }
}

/// Settings for `scene` with the given overrides.
pub fn settings(scene: &Scene, o: RenderOptions) -> RenderSettings {
    RenderSettings::for_scene(&o, scene).expect("valid test settings")
}

pub fn render_with(scene: &Scene, o: RenderOptions) -> Rendered {
    let s = settings(scene, o);
    render(scene, &s, &|| {})
}

/// The snell binary built for these tests.
pub fn snell_bin() -> &'static str {
    env!("CARGO_BIN_EXE_snell")
}

/// An icosphere: an icosahedron subdivided `levels` times, pushed onto the unit sphere.
pub fn icosphere(levels: u32) -> MeshData {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let mut p: Vec<Vec3A> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|v| Vec3A::from_array(*v).normalize())
    .collect();
    let mut f: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..levels {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut next = Vec::new();
        for [a, b, c] in f {
            let mut m = |i: u32, j: u32| {
                *mid.entry((i.min(j), i.max(j))).or_insert_with(|| {
                    p.push(((p[i as usize] + p[j as usize]) * 0.5).normalize());
                    (p.len() - 1) as u32
                })
            };
            let (ab, bc, ca) = (m(a, b), m(b, c), m(c, a));
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        f = next;
    }
    MeshData::from_triangles(p, f)
}

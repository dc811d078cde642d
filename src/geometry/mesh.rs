//! Triangle meshes loaded from Wavefront OBJ files (through tobj), smooth-shaded.
//!
//! Scene syntax: `{ type = "mesh", file = "bunny.obj", material = "m", smooth = true }`;
//! the path is relative to the scene file. Faces with more than three vertices are
//! fanned into triangles. Where the file gives no normals, snell computes
//! area-weighted vertex normals.

use glam::Vec3A;
use std::path::Path;

/// Vertex positions, per-vertex normals and triangle indices of a mesh.
#[derive(Clone, Debug, Default)]
pub struct MeshData {
    pub positions: Vec<Vec3A>,
    pub normals: Vec<Vec3A>,
    pub triangles: Vec<[u32; 3]>,
}

/// Why an OBJ mesh could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    #[error(transparent)]
    Read(#[from] crate::input::InputError),
    #[error("not a valid OBJ file ({0})")]
    Obj(tobj::LoadError),
    #[error("{}:{line}:1: vertex {index} is not finite in f32 (a coordinate is NaN, or beyond ±3.4e38)", path.display())]
    NonFinite {
        path: std::path::PathBuf,
        index: usize,
        line: usize,
    },
    #[error("{}:{line}:{column}: {message}", path.display())]
    BadIndex {
        path: std::path::PathBuf,
        line: usize,
        column: usize,
        message: String,
    },
}

/// Load every model in an OBJ file as one mesh (its materials are not read).
pub fn load_obj(path: &Path) -> Result<MeshData, MeshError> {
    let bytes = crate::input::read_bytes(path, crate::input::MAX_MESH_BYTES, "a mesh")?;
    read_obj(&bytes, path)
}

/// OBJ text as one mesh, checked: every face index refers to an element defined
/// before it, and every vertex is finite in f32. `path` names the file in errors.
pub fn read_obj(bytes: &[u8], path: &Path) -> Result<MeshData, MeshError> {
    check_indices(bytes, path)?;
    let mesh = parse_obj(bytes).map_err(MeshError::Obj)?;
    if mesh.positions.iter().any(|p| !p.is_finite()) {
        let (index, line) = first_non_finite_vertex(bytes).unwrap_or((0, 0));
        return Err(MeshError::NonFinite {
            path: path.to_owned(),
            index,
            line,
        });
    }
    Ok(mesh)
}

/// Check every index of the `f`, `l` and `p` statements before tobj sees them: 1 to
/// the file's count of that element, or −1 down to minus the count so far (relative).
/// tobj does arithmetic on an index before its bounds check, which overflows on a far
/// negative one (found by the obj fuzzer). Texture and normal indices are checked only
/// where the file has some, as tobj ignores them otherwise.
fn check_indices(bytes: &[u8], path: &Path) -> Result<(), MeshError> {
    let text = String::from_utf8_lossy(bytes);
    let kind = |line: &str| match line.split_whitespace().next() {
        Some("v") => Some(0),
        Some("vt") => Some(1),
        Some("vn") => Some(2),
        _ => None,
    };
    let mut total = [0i64; 3];
    for line in text.lines() {
        if let Some(k) = kind(line) {
            total[k] += 1;
        }
    }
    let mut so_far = [0i64; 3];
    for (i, line) in text.lines().enumerate() {
        if let Some(k) = kind(line) {
            so_far[k] += 1;
            continue;
        }
        let mut words = line.split_whitespace();
        if !matches!(words.next(), Some("f" | "l" | "p")) {
            continue;
        }
        for word in words {
            for (k, part) in word.split('/').enumerate().take(3) {
                let Ok(index) = part.parse::<i64>() else {
                    continue; // empty, or not a number: tobj reports that
                };
                if k > 0 && total[k] == 0 {
                    continue;
                }
                if index == 0 || index > total[k] || index < -so_far[k] {
                    let column = word.as_ptr() as usize - line.as_ptr() as usize;
                    let (what, whats) = [
                        ("vertex", "vertices"),
                        ("texture coordinate", "texture coordinates"),
                        ("normal", "normals"),
                    ][k];
                    let range = if index < 0 {
                        format!("{} {whats} come before this line", so_far[k])
                    } else {
                        format!("the file has {} {whats}", total[k])
                    };
                    return Err(MeshError::BadIndex {
                        path: path.to_owned(),
                        line: i + 1,
                        column: line[..column].chars().count() + 1,
                        message: format!("{what} index {index} is out of range: {range}"),
                    });
                }
            }
        }
    }
    Ok(())
}

/// The first `v` statement with a coordinate that is not finite in f32, as the
/// vertex's number and its line (both 1-based).
fn first_non_finite_vertex(bytes: &[u8]) -> Option<(usize, usize)> {
    let text = String::from_utf8_lossy(bytes);
    let mut vertex = 0;
    for (i, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        if words.next() != Some("v") {
            continue;
        }
        vertex += 1;
        if words.take(3).any(|w| w.parse::<f32>().map_or(true, |v| !v.is_finite())) {
            return Some((vertex, i + 1));
        }
    }
    None
}

/// Every model in OBJ text as one mesh.
fn parse_obj(bytes: &[u8]) -> Result<MeshData, tobj::LoadError> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    let no_materials = |_: &Path| Ok((Vec::new(), Default::default()));
    let (models, _materials) = tobj::load_obj_buf(&mut std::io::Cursor::new(bytes), &options, no_materials)?;
    let mut mesh = MeshData::default();
    for model in models {
        let m = model.mesh;
        let base = mesh.positions.len() as u32;
        let has_normals = m.normals.len() == m.positions.len();
        for (i, p) in m.positions.chunks_exact(3).enumerate() {
            mesh.positions.push(Vec3A::new(p[0], p[1], p[2]));
            mesh.normals.push(if has_normals {
                Vec3A::new(m.normals[3 * i], m.normals[3 * i + 1], m.normals[3 * i + 2])
            } else {
                Vec3A::ZERO
            });
        }
        for t in m.indices.chunks_exact(3) {
            mesh.triangles.push([base + t[0], base + t[1], base + t[2]]);
        }
        if !has_normals {
            accumulate_normals(&mut mesh, base as usize);
        }
    }
    for n in &mut mesh.normals {
        *n = n.normalize_or_zero();
    }
    Ok(mesh)
}

/// Area-weighted vertex normals for the vertices from `first` on.
fn accumulate_normals(mesh: &mut MeshData, first: usize) {
    for t in &mesh.triangles {
        if (t[0] as usize) < first {
            continue;
        }
        let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
        // The cross product's length is twice the area: the weight.
        let n = (b - a).cross(c - a);
        for i in t {
            mesh.normals[*i as usize] += n;
        }
    }
}

impl MeshData {
    /// A mesh from positions and triangles, with area-weighted normals.
    pub fn from_triangles(positions: Vec<Vec3A>, triangles: Vec<[u32; 3]>) -> MeshData {
        let mut mesh = MeshData {
            normals: vec![Vec3A::ZERO; positions.len()],
            positions,
            triangles,
        };
        accumulate_normals(&mut mesh, 0);
        for n in &mut mesh.normals {
            *n = n.normalize_or_zero();
        }
        mesh
    }
}

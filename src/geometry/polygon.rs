//! Planar polygons with any number of vertices, cut into triangles.
//!
//! SPD polygons can be concave (a gear face has 144 vertices and its teeth), so a fan
//! from the first vertex is not enough. The polygon is projected onto its own plane
//! (the plane of its Newell normal) and triangulated by ear clipping with the
//! `earcut` crate. The result is checked: its triangles must cover the polygon's
//! area, and each keeps the polygon's winding, so the front stays the front.

use glam::{DVec3, Vec3A};

/// Why a polygon gives no triangles.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PolygonError {
    #[error("a polygon needs at least 3 vertices, found {0}")]
    TooFew(usize),
    /// Nothing to show: a reader may skip it.
    #[error("the polygon has no area (its vertices are collinear)")]
    NoArea,
    #[error(
        "the polygon's {vertices} vertices do not outline a simple planar polygon \
         (triangles cover {covered:.6e} of its area {area:.6e})"
    )]
    NotSimple { vertices: usize, covered: f64, area: f64 },
}

/// Triangles (as vertex indices) covering the polygon `p`, wound as `p` is.
pub fn triangulate(p: &[Vec3A]) -> Result<Vec<[usize; 3]>, PolygonError> {
    let n = p.len();
    if n < 3 {
        return Err(PolygonError::TooFew(n));
    }
    let v: Vec<DVec3> = p.iter().map(|q| q.as_dvec3()).collect();
    // Newell's normal: its length is twice the polygon's area.
    let mut normal = DVec3::ZERO;
    for i in 0..n {
        normal += v[i].cross(v[(i + 1) % n]);
    }
    let area = 0.5 * normal.length();
    if area.is_nan() || area <= 0.0 {
        return Err(PolygonError::NoArea);
    }
    if n == 3 {
        return Ok(vec![[0, 1, 2]]);
    }
    let unit = normal / (2.0 * area);
    let flat: Vec<[f64; 3]> = v.iter().map(|q| q.to_array()).collect();
    let mut plane = Vec::with_capacity(n);
    if !earcut::utils3d::project3d_to_2d(&flat, n, &mut plane) {
        return Err(PolygonError::NoArea);
    }
    let mut indices: Vec<u32> = Vec::with_capacity(3 * (n - 2));
    earcut::Earcut::new().earcut(plane.iter().copied(), &[] as &[u32], &mut indices);
    let mut tris = Vec::with_capacity(indices.len() / 3);
    let mut covered = 0.0;
    for t in indices.chunks_exact(3) {
        let [a, b, c] = [t[0] as usize, t[1] as usize, t[2] as usize];
        let cross = (v[b] - v[a]).cross(v[c] - v[a]);
        covered += 0.5 * cross.length();
        tris.push(if cross.dot(unit) >= 0.0 { [a, b, c] } else { [a, c, b] });
    }
    if tris.is_empty() || (covered - area).abs() > 1e-6 * area.max(covered) {
        return Err(PolygonError::NotSimple {
            vertices: n,
            covered,
            area,
        });
    }
    Ok(tris)
}

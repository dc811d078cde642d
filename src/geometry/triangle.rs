//! Triangles, with the watertight ray–triangle test of Woop, Benthin & Wald,
//! "Watertight Ray/Triangle Intersection", JCGT 2(1), 2013.
//!
//! Scene syntax: `{ type = "triangle", vertices = [[0,0,0], [1,0,0], [0,1,0]], material = "m" }`.
//! Quads and OBJ meshes become triangles of this kind.
//!
//! The ray is turned into a shear that maps it onto +z from the origin; the edge
//! functions of the sheared triangle then decide the hit. Two triangles that share an
//! edge compute that edge's function from the same two vertices in the same
//! order, so a ray through the edge can not slip between them. Edge functions that
//! come out exactly zero are recomputed in f64, as the paper prescribes.

use super::{Ray, SurfaceHit, gamma};
use glam::Vec3A;

#[derive(Clone, Debug)]
pub struct Triangle {
    pub p: [Vec3A; 3],
    /// Index of the per-vertex normals in `Geometry::normals`, for smooth meshes.
    pub normals: Option<u32>,
    pub material: u32,
}

/// A ray prepared for the watertight test: the axis permutation and the shear.
#[derive(Clone, Copy, Debug)]
pub struct WoopRay {
    o: Vec3A,
    k: [usize; 3],
    s: [f32; 3],
}

impl WoopRay {
    pub fn new(ray: &Ray) -> WoopRay {
        let d = ray.d;
        let a = d.abs();
        // kz: the dimension where the direction is largest.
        let kz = if a.x > a.y {
            if a.x > a.z { 0 } else { 2 }
        } else if a.y > a.z {
            1
        } else {
            2
        };
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        // Swap kx and ky to preserve winding.
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let sz = 1.0 / d[kz];
        WoopRay {
            o: ray.o,
            k: [kx, ky, kz],
            s: [d[kx] * sz, d[ky] * sz, sz],
        }
    }
}

/// Where a ray crosses a triangle: distance and barycentric weights of the vertices.
#[derive(Clone, Copy, Debug)]
pub struct TriangleHit {
    pub t: f32,
    pub b: [f32; 3],
}

impl Triangle {
    /// The crossing in `(0, tmax)`, if any.
    // Not inlined, so that profiles can tell primitive tests from traversal
    // (docs/spd.md); the call costs nothing measurable.
    #[inline(never)]
    pub fn intersect(&self, r: &WoopRay, tmax: f32) -> Option<TriangleHit> {
        let [kx, ky, kz] = r.k;
        let [sx, sy, sz] = r.s;
        // Vertices relative to the ray origin, permuted.
        let a = self.p[0] - r.o;
        let b = self.p[1] - r.o;
        let c = self.p[2] - r.o;
        let (az, bz, cz) = (a[kz], b[kz], c[kz]);
        // Shear so the ray runs along +z.
        let (ax, ay) = (a[kx] - sx * az, a[ky] - sy * az);
        let (bx, by) = (b[kx] - sx * bz, b[ky] - sy * bz);
        let (cx, cy) = (c[kx] - sx * cz, c[ky] - sy * cz);
        // Edge functions: u weights vertex a, v weights b, w weights c.
        let mut u = cx * by - cy * bx;
        let mut v = ax * cy - ay * cx;
        let mut w = bx * ay - by * ax;
        if u == 0.0 || v == 0.0 || w == 0.0 {
            let f = |p: f32, q: f32, s: f32, t: f32| (p as f64 * q as f64 - s as f64 * t as f64) as f32;
            u = f(cx, by, cy, bx);
            v = f(ax, cy, ay, cx);
            w = f(bx, ay, by, ax);
        }
        if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
            return None;
        }
        let det = u + v + w;
        if det == 0.0 {
            return None;
        }
        // Scaled distance, compared against 0 and tmax with det's sign folded in.
        let (saz, sbz, scz) = (sz * az, sz * bz, sz * cz);
        let t_scaled = u * saz + v * sbz + w * scz;
        if det < 0.0 && (t_scaled >= 0.0 || t_scaled < tmax * det) {
            return None;
        }
        if det > 0.0 && (t_scaled <= 0.0 || t_scaled > tmax * det) {
            return None;
        }
        let inv_det = 1.0 / det;
        let t = t_scaled * inv_det;
        // Conservative check that t is positive beyond its rounding error
        // (pbrt-v4 §6.8.7, the error analysis of this same test).
        let max_z = az.abs().max(bz.abs()).max(cz.abs()) * sz.abs();
        let max_x = ax.abs().max(bx.abs()).max(cx.abs());
        let max_y = ay.abs().max(by.abs()).max(cy.abs());
        let delta_z = gamma(3) * max_z;
        let delta_x = gamma(5) * (max_x + max_z);
        let delta_y = gamma(5) * (max_y + max_z);
        let delta_e = 2.0 * (gamma(2) * max_x * max_y + delta_y * max_x + delta_x * max_y);
        let max_e = u.abs().max(v.abs()).max(w.abs());
        let delta_t = 3.0 * (gamma(3) * max_e * max_z + delta_e * max_z + delta_z * max_e) * inv_det.abs();
        if t <= delta_t {
            return None;
        }
        Some(TriangleHit {
            t,
            b: [u * inv_det, v * inv_det, w * inv_det],
        })
    }

    /// The surface at a crossing found by [`Triangle::intersect`].
    pub fn surface(&self, hit: &TriangleHit, normals: &[[Vec3A; 3]]) -> SurfaceHit {
        let [b0, b1, b2] = hit.b;
        let [p0, p1, p2] = self.p;
        let p = p0 * b0 + p1 * b1 + p2 * b2;
        let p_error = ((p0 * b0).abs() + (p1 * b1).abs() + (p2 * b2).abs()) * gamma(7);
        let mut ng = (p1 - p0).cross(p2 - p0).normalize();
        let ns = match self.normals {
            None => ng,
            Some(i) => {
                let [n0, n1, n2] = normals[i as usize];
                let ns = (n0 * b0 + n1 * b1 + n2 * b2).normalize_or(ng);
                // The mesh's normals say which way is out.
                if ns.dot(ng) < 0.0 {
                    ng = -ng;
                }
                ns
            }
        };
        SurfaceHit {
            t: hit.t,
            p,
            p_error,
            ng,
            ns,
            material: self.material,
        }
    }

    /// True when `d` goes against the triangle's outward side: its winding normal, or
    /// for a smooth triangle the side its vertex normals point to.
    pub fn faces(&self, d: Vec3A, normals: &[[Vec3A; 3]]) -> bool {
        let [p0, p1, p2] = self.p;
        let mut ng = (p1 - p0).cross(p2 - p0);
        if let Some(i) = self.normals {
            let [n0, n1, n2] = normals[i as usize];
            if (n0 + n1 + n2).dot(ng) < 0.0 {
                ng = -ng;
            }
        }
        d.dot(ng) < 0.0
    }

    pub fn bounds(&self) -> (Vec3A, Vec3A) {
        let [a, b, c] = self.p;
        (a.min(b).min(c), a.max(b).max(c))
    }
}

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

use super::{Ray, SurfaceHit, VertexAttributes, gamma, triangle_normal};
use glam::{Vec2, Vec3A};

#[derive(Clone, Debug)]
pub struct Triangle {
    pub p: [Vec3A; 3],
    /// Index of the per-vertex normals and uvs in [`VertexAttributes`], for smooth or
    /// textured meshes.
    pub attrs: Option<u32>,
    pub material: u32,
}

/// A ray prepared for the watertight test: the axis permutation and the shear.
#[derive(Clone, Copy, Debug)]
pub struct WoopRay {
    pub(crate) o: Vec3A,
    pub(crate) d: Vec3A,
    /// The axes permuted so that the direction's largest component is the last.
    pub(crate) k: [usize; 3],
    /// The shear: the x and y slopes along the largest axis, and its reciprocal.
    pub(crate) s: [f32; 3],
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
            d,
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
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        // Scaled distance, compared against tmax with det's sign folded in. Its sign
        // is not trusted yet: a near hit on a large triangle can round either way.
        let (saz, sbz, scz) = (sz * az, sz * bz, sz * cz);
        let t_scaled = u * saz + v * sbz + w * scz;
        // (t_scaled overflows for a near hit on a triangle over about 1e13 across: then
        // only the f64 distance below can tell.)
        if t_scaled.is_finite() && ((det < 0.0 && t_scaled < tmax * det) || (det > 0.0 && t_scaled > tmax * det)) {
            return None;
        }
        let inv_det = 1.0 / det;
        let t = t_scaled * inv_det;
        // The bound on t's rounding error (pbrt-v4 §6.8.7, the error analysis of this
        // same test). It grows with the triangle's extent along the ray and with its
        // distance, so a near hit on a big floor, or any hit on a far, small triangle,
        // can fall inside it.
        let max_z = az.abs().max(bz.abs()).max(cz.abs()) * sz.abs();
        let max_x = ax.abs().max(bx.abs()).max(cx.abs());
        let max_y = ay.abs().max(by.abs()).max(cy.abs());
        let delta_z = gamma(3) * max_z;
        let delta_x = gamma(5) * (max_x + max_z);
        let delta_y = gamma(5) * (max_y + max_z);
        let delta_e = 2.0 * (gamma(2) * max_x * max_y + delta_y * max_x + delta_x * max_y);
        let max_e = u.abs().max(v.abs()).max(w.abs());
        let delta_t = 3.0 * (gamma(3) * max_e * max_z + delta_e * max_z + delta_z * max_e) * inv_det.abs();
        let b = [u * inv_det, v * inv_det, w * inv_det];
        // (Below about 1e-30 the products above are near f32's subnormal range and
        // lose their digits, as for a triangle 1e-15 across: f64 decides those too.)
        if t > delta_t && t.is_finite() && t_scaled.abs() > 1e-30 {
            return Some(TriangleHit { t, b });
        }
        if t < -delta_t && t_scaled.abs() > 1e-30 {
            return None;
        }
        // Undecided in f32 (or overflowed): the distance to the triangle's plane in f64,
        // where the same inputs carry 29 more bits. The edge tests above still decide
        // whether the ray is inside, so neighbours stay watertight.
        let t = self.plane_distance_f64(r)?;
        (t <= tmax as f64).then_some(TriangleHit { t: t as f32, b })
    }

    /// The distance along the ray to the triangle's plane, computed in f64, if it is
    /// positive beyond its rounding error.
    #[cold]
    fn plane_distance_f64(&self, r: &WoopRay) -> Option<f64> {
        let v = |a: Vec3A| [a.x as f64, a.y as f64, a.z as f64];
        let [p0, p1, p2] = self.p.map(v);
        let (o, d) = (v(r.o), v(r.d));
        let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        let (e1, e2, a) = (sub(p1, p0), sub(p2, p0), sub(p0, o));
        let n = [
            e1[1] * e2[2] - e1[2] * e2[1],
            e1[2] * e2[0] - e1[0] * e2[2],
            e1[0] * e2[1] - e1[1] * e2[0],
        ];
        let dot = |x: [f64; 3], y: [f64; 3]| x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
        let abs_dot =
            |x: [f64; 3], y: [f64; 3]| x[0].abs() * y[0].abs() + x[1].abs() * y[1].abs() + x[2].abs() * y[2].abs();
        let (num, den) = (dot(a, n), dot(d, n));
        if den == 0.0 || !den.is_finite() || !num.is_finite() {
            return None;
        }
        let t = num / den;
        // Each of n's terms is a difference of products of exact differences; the dot
        // products add a few roundings more: 16 units of f64 rounding covers them.
        let g = 16.0 * f64::EPSILON;
        let err = g * (abs_dot(a, n) + t.abs() * abs_dot(d, n)) / den.abs();
        (t > err).then_some(t)
    }

    /// The surface at a crossing found by [`Triangle::intersect`].
    pub fn surface(&self, hit: &TriangleHit, attrs: &VertexAttributes) -> SurfaceHit {
        let [b0, b1, b2] = hit.b;
        let [p0, p1, p2] = self.p;
        let p = p0 * b0 + p1 * b1 + p2 * b2;
        let p_error = ((p0 * b0).abs() + (p1 * b1).abs() + (p2 * b2).abs()) * gamma(7);
        // Degenerate triangles are refused when they are added, so this is Some.
        let mut ng = triangle_normal(self.p).unwrap_or(Vec3A::Z);
        let corners = self.attrs.map(|i| attrs.corners[i as usize]).unwrap_or_default();
        // Without uvs, the barycentrics of the second and third vertex.
        let uv = match corners.uvs {
            None => Vec2::new(b1, b2),
            Some([u0, u1, u2]) => u0 * b0 + u1 * b1 + u2 * b2,
        };
        let ns = match corners.normals {
            None => ng,
            Some([n0, n1, n2]) => {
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
            uv,
            material: self.material,
            object: 0,
            prim: super::NO_PRIM,
            convex: false,
        }
    }

    /// True when `d` goes against the triangle's outward side: its winding normal, or
    /// for a smooth triangle the side its vertex normals point to.
    pub fn faces(&self, d: Vec3A, attrs: &VertexAttributes) -> bool {
        d.dot(self.outward(attrs)) < 0.0
    }

    /// The unit normal on the triangle's outward side ([`Triangle::faces`]).
    pub fn outward(&self, attrs: &VertexAttributes) -> Vec3A {
        let mut ng = triangle_normal(self.p).unwrap_or(Vec3A::Z);
        if let Some([n0, n1, n2]) = self.attrs.and_then(|i| attrs.corners[i as usize].normals)
            && (n0 + n1 + n2).dot(ng) < 0.0
        {
            ng = -ng;
        }
        ng
    }

    pub fn bounds(&self) -> (Vec3A, Vec3A) {
        let [a, b, c] = self.p;
        (a.min(b).min(c), a.max(b).max(c))
    }
}

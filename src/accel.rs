//! The acceleration structure: an obvhs compressed wide BVH (CWBVH, Ylitie et al.
//! 2017) over every primitive, spheres and triangles alike.
//!
//! obvhs decides which leaves a ray reaches (its `traverse!` loop, which snell runs
//! itself so that it can count node visits and primitive tests); snell's own code intersects the
//! primitives in them (the watertight triangle test, the analytic sphere). obvhs's
//! node test is a plain slab test on quantised boxes, so each primitive's box is padded
//! by a margin proportional to the scene's size before the build: a ray that grazes a
//! primitive's box can not be rounded out of it.

use crate::geometry::{Cross, Geometry, Primitive, Ray, SurfaceHit, TriangleHit, WoopRay};
use crate::stats::RayCounts;
use glam::{UVec2, Vec3A};
use obvhs::aabb::Aabb;
use obvhs::cwbvh::CwBvh;
use obvhs::cwbvh::builder::build_cwbvh;
use obvhs::{Boundable, BvhBuildParams};
use std::time::Duration;

/// Relative padding of primitive boxes, as a fraction of the scene's largest coordinate.
const BOX_PADDING: f32 = 1e-5;

struct PaddedBox(Aabb);

impl Boundable for PaddedBox {
    fn aabb(&self) -> Aabb {
        self.0
    }
}

/// The BVH and the primitives, stored in the BVH's leaf order.
pub struct Accel {
    bvh: Option<CwBvh>,
    prims: Vec<Primitive>,
    normals: Vec<[Vec3A; 3]>,
}

/// What a shadow-ray visitor decides at each crossing.
pub enum Crossing {
    /// Keep going toward the light.
    Continue,
    /// The light is blocked (or what gets through no longer matters).
    Stop,
}

impl Accel {
    /// Build the BVH over `geometry`; `extra_extent` widens the padding scale (the
    /// camera may sit far outside the geometry).
    pub fn build(geometry: Geometry, extra_extent: f32) -> Accel {
        let Geometry { prims, normals } = geometry;
        if prims.is_empty() {
            return Accel {
                bvh: None,
                prims,
                normals,
            };
        }
        let bounds: Vec<(Vec3A, Vec3A)> = prims.iter().map(|p| p.bounds()).collect();
        let scale = bounds
            .iter()
            .map(|(lo, hi)| lo.abs().max(hi.abs()).max_element())
            .fold(extra_extent.abs(), f32::max);
        let pad = Vec3A::splat(scale * BOX_PADDING + f32::MIN_POSITIVE);
        let boxes: Vec<PaddedBox> = bounds
            .iter()
            .map(|(lo, hi)| PaddedBox(Aabb::new(*lo - pad, *hi + pad)))
            .collect();
        let params = if prims.len() > 100_000 {
            BvhBuildParams::fast_build()
        } else {
            BvhBuildParams::medium_build()
        };
        let bvh = build_cwbvh(&boxes, params, &mut Duration::default());
        // Lay the primitives out in leaf order so a leaf index is a primitive index.
        let prims = bvh
            .primitive_indices
            .iter()
            .map(|&i| prims[i as usize].clone())
            .collect();
        Accel {
            bvh: Some(bvh),
            prims,
            normals,
        }
    }

    pub fn primitive_count(&self) -> usize {
        self.prims.len()
    }

    /// The nearest surface in `(0, tmax)`.
    pub fn closest_hit(&self, ray: &Ray, tmax: f32) -> Option<SurfaceHit> {
        self.closest_hit_counted(ray, tmax, &mut RayCounts::default())
    }

    /// [`Accel::closest_hit`], adding the node visits and primitive tests to `counts`.
    pub fn closest_hit_counted(&self, ray: &Ray, tmax: f32, counts: &mut RayCounts) -> Option<SurfaceHit> {
        let bvh = self.bvh.as_ref()?;
        let woop = WoopRay::new(ray);
        let mut best: Option<(usize, f32, [f32; 3])> = None;
        let mut bray = bvh_ray(ray, tmax);
        let mut state = bvh.new_traversal(bray.direction);
        let (mut nodes, mut tests) = (0u64, 0u64);
        let mut node;
        obvhs::traverse!(
            bvh,
            node,
            state,
            {
                nodes += 1;
                node.intersect_ray(&bray, state.oct_inv4)
            },
            {
                let id = state.primitive_id as usize;
                tests += 1;
                let found = match &self.prims[id] {
                    Primitive::Triangle(tri) => tri.intersect(&woop, bray.tmax).map(|h| (h.t, h.b)),
                    Primitive::Sphere(s) => s.intersect(ray, bray.tmax).map(|t| (t, [0.0; 3])),
                    Primitive::Cone(c) => c.intersect(ray, bray.tmax).map(|t| (t, [0.0; 3])),
                };
                if let Some((t, b)) = found {
                    best = Some((id, t, b));
                    bray.tmax = t;
                }
            }
        );
        counts.node_visits += nodes;
        counts.prim_tests += tests;
        let (id, t, b) = best?;
        Some(match &self.prims[id] {
            Primitive::Triangle(tri) => tri.surface(&TriangleHit { t, b }, &self.normals),
            Primitive::Sphere(s) => s.surface(ray, t),
            Primitive::Cone(c) => c.surface(ray, t),
        })
    }

    /// Walk every surface crossing in `(0, tmax)` in no particular order, calling
    /// `visit` with the crossed primitive's material and the crossing, until it says
    /// stop. Returns true when the walk reached `tmax` without being stopped.
    #[inline(never)]
    pub fn shadow(
        &self,
        ray: &Ray,
        tmax: f32,
        counts: &mut RayCounts,
        mut visit: impl FnMut(u32, Cross) -> Crossing,
    ) -> bool {
        let Some(bvh) = self.bvh.as_ref() else {
            return true;
        };
        let woop = WoopRay::new(ray);
        let bray = bvh_ray(ray, tmax);
        let mut state = bvh.new_traversal(bray.direction);
        let (mut nodes, mut tests) = (0u64, 0u64);
        let mut reached = true;
        let mut node;
        'walk: {
            obvhs::traverse!(
                bvh,
                node,
                state,
                {
                    nodes += 1;
                    node.intersect_ray(&bray, state.oct_inv4)
                },
                {
                    let prim = &self.prims[state.primitive_id as usize];
                    tests += 1;
                    let crossings = match prim {
                        Primitive::Triangle(tri) => [
                            tri.intersect(&woop, tmax).map(|h| Cross {
                                t: h.t,
                                entering: tri.faces(ray.d, &self.normals),
                            }),
                            None,
                        ],
                        Primitive::Sphere(s) => s.crossings(ray, tmax),
                        Primitive::Cone(c) => c.crossings(ray, tmax),
                    };
                    for c in crossings.into_iter().flatten() {
                        if let Crossing::Stop = visit(prim.material(), c) {
                            reached = false;
                            break 'walk;
                        }
                    }
                }
            );
        }
        counts.node_visits += nodes;
        counts.prim_tests += tests;
        reached
    }
}

/// The ray as obvhs wants it. A direction component of −0.0 becomes +0.0: obvhs picks
/// the traversal octant from the comparison `d < 0` but inverts −0.0 to −∞, and the
/// mismatch makes axis-aligned rays miss everything.
#[inline]
fn bvh_ray(ray: &Ray, tmax: f32) -> obvhs::ray::Ray {
    obvhs::ray::Ray::new(ray.o, ray.d + Vec3A::ZERO, 0.0, tmax)
}

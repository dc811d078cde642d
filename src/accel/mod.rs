//! The acceleration structure: an obvhs compressed wide BVH (CWBVH, Ylitie et al.
//! 2017) over every primitive, spheres and triangles alike.
//!
//! obvhs builds the tree and runs its `traverse!` loop, which snell drives itself so
//! that it can count node visits and primitive tests. The node test is snell's own
//! ([`node`]): it counts boxes from t = 0 and widens every slab by its rounding error,
//! so no ray is rounded out of a box and no fixed epsilon hides a small scene. Each
//! primitive's box is padded only by the rounding of its own bounds, a few ulps of its
//! own coordinates, so a far object does not swell the boxes of near ones. snell's
//! code intersects the primitives in the leaves (the watertight triangle test, the
//! analytic sphere and cone).

use crate::geometry::{Cross, Geometry, Primitive, Ray, SurfaceHit, TriangleHit, WoopRay, gamma};
use crate::stats::RayCounts;
use glam::{UVec2, Vec3A};
use obvhs::aabb::Aabb;
use obvhs::cwbvh::CwBvh;
use obvhs::cwbvh::builder::build_cwbvh;
use obvhs::{Boundable, BvhBuildParams};
use std::time::Duration;

mod node;

use node::NodeRay;

/// Padding of each primitive's box, relative to its own coordinates: bounds such as a
/// sphere's centre ± radius are rounded, and this covers that rounding many times.
const BOX_PADDING: f32 = gamma(16);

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
    /// Build the BVH over `geometry`.
    pub fn build(geometry: Geometry) -> Accel {
        let Geometry { prims, normals } = geometry;
        if prims.is_empty() {
            return Accel {
                bvh: None,
                prims,
                normals,
            };
        }
        let boxes: Vec<PaddedBox> = prims
            .iter()
            .map(|p| {
                let (lo, hi) = p.bounds();
                let pad = lo.abs().max(hi.abs()) * BOX_PADDING + Vec3A::splat(f32::MIN_POSITIVE);
                PaddedBox(Aabb::new(lo - pad, hi + pad))
            })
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
        let nray = NodeRay::new(ray.o, ray.d);
        let mut tmax = tmax;
        let mut state = bvh.new_traversal(octant_direction(ray));
        let (mut nodes, mut tests) = (0u64, 0u64);
        let mut node;
        obvhs::traverse!(
            bvh,
            node,
            state,
            {
                nodes += 1;
                node::intersect(node, &nray, tmax, state.oct_inv4)
            },
            {
                let id = state.primitive_id as usize;
                tests += 1;
                let found = match &self.prims[id] {
                    Primitive::Triangle(tri) => tri.intersect(&woop, tmax).map(|h| (h.t, h.b)),
                    Primitive::Sphere(s) => s.intersect(ray, tmax).map(|t| (t, [0.0; 3])),
                    Primitive::Cone(c) => c.intersect(ray, tmax).map(|t| (t, [0.0; 3])),
                };
                if let Some((t, b)) = found {
                    best = Some((id, t, b));
                    tmax = t;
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
        let nray = NodeRay::new(ray.o, ray.d);
        let mut state = bvh.new_traversal(octant_direction(ray));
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
                    node::intersect(node, &nray, tmax, state.oct_inv4)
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

/// The direction obvhs picks the traversal octant from, with −0.0 made +0.0 so that
/// the octant agrees with [`NodeRay`], which treats −0.0 as positive too.
#[inline]
fn octant_direction(ray: &Ray) -> Vec3A {
    ray.d + Vec3A::ZERO
}

//! Boxes, capped cylinders and cones, tori and CSG: hits at the analytic distance with
//! the analytic normal and uv, grazing rays, rays from inside, under transforms;
//! random rays against an independent f64 reference (bisection on each solid's own
//! inside test, in world space); the torus along grazing and tangent rays; spawned
//! rays never hit their own origin.

use glam::{DAffine3, DMat3, DQuat, DVec3, Vec3A};
use snell::accel::Accel;
use snell::geometry::{
    Block, Csg, CsgChild, CsgOp, Frustum, Geometry, ObjectSpace, Primitive, Ray, Solid, SolidShape, Sphere, Torus,
    Transform, spawn_origin,
};
use snell::sampler::SampleRng;

fn accel_of(prims: Vec<Primitive>) -> Accel {
    Accel::build(Geometry {
        prims,
        ..Default::default()
    })
}

fn solid(shape: SolidShape, m: DAffine3) -> Solid {
    Solid::new(shape, ObjectSpace::new(m).unwrap(), 0)
}

fn one(s: &Solid) -> Accel {
    accel_of(vec![Primitive::Solid(Box::new(s.clone()))])
}

fn ray(o: [f64; 3], d: [f64; 3]) -> Ray {
    Ray::new(DVec3::from(o).as_vec3a(), DVec3::from(d).normalize().as_vec3a())
}

fn close(a: Vec3A, b: DVec3, tol: f64) -> bool {
    (a.as_dvec3() - b).length() <= tol
}

/// One solid of each kind, about the size of a unit sphere.
fn four_solids() -> [SolidShape; 4] {
    [
        SolidShape::Block(Block {
            half: DVec3::new(1.0, 0.5, 0.75),
        }),
        SolidShape::Frustum(Frustum::cylinder(0.8, 1.5)),
        SolidShape::Frustum(Frustum::cone(0.9, 1.6)),
        SolidShape::Torus(Torus { ring: 1.0, tube: 0.3 }),
    ]
}

/// A transform with rotation, non-uniform scale and translation.
fn skewed() -> DAffine3 {
    DAffine3::from_scale_rotation_translation(
        DVec3::new(2.0, 0.5, 1.5),
        DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 0.7),
        DVec3::new(3.0, -1.0, 2.0),
    )
}

#[test]
fn box_hits_each_face_at_its_distance_normal_and_uv() {
    let b = solid(
        SolidShape::Block(Block {
            half: DVec3::new(1.0, 2.0, 3.0),
        }),
        DAffine3::IDENTITY,
    );
    let a = one(&b);
    // Straight at each face from outside.
    for (o, d, t, n) in [
        ([5.0, 0.5, 0.5], [-1.0, 0.0, 0.0], 4.0, [1.0, 0.0, 0.0]),
        ([0.5, -7.0, 0.5], [0.0, 1.0, 0.0], 5.0, [0.0, -1.0, 0.0]),
        ([0.5, 0.5, 10.0], [0.0, 0.0, -1.0], 7.0, [0.0, 0.0, 1.0]),
    ] {
        let h = a.closest_hit(&ray(o, d), f32::INFINITY).unwrap();
        assert!((h.t as f64 - t).abs() < 1e-6, "{o:?}: t {}", h.t);
        assert!(close(h.ng, DVec3::from(n), 1e-6), "{o:?}: n {:?}", h.ng);
    }
    // uv on the +z face: u along x, v along y, each over [0, 1].
    let h = a
        .closest_hit(&ray([0.5, 1.0, 10.0], [0.0, 0.0, -1.0]), f32::INFINITY)
        .unwrap();
    assert!(
        (h.uv.x - 0.75).abs() < 1e-6 && (h.uv.y - 0.75).abs() < 1e-6,
        "{:?}",
        h.uv
    );
    // From inside: the far face, its outward normal.
    let h = a
        .closest_hit(&ray([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]), f32::INFINITY)
        .unwrap();
    assert!((h.t - 1.0).abs() < 1e-6 && close(h.ng, DVec3::X, 1e-6));
    // Grazing a face in its plane from outside: along the top face's edge line.
    let h = a.closest_hit(&ray([-5.0, 2.0, 0.0], [1.0, 0.0, 0.0]), f32::INFINITY);
    if let Some(h) = h {
        assert!((h.t - 4.0).abs() < 1e-5, "grazing: {}", h.t);
    }
    // Just above it, a miss; just below, a hit on the side.
    assert!(
        a.closest_hit(&ray([-5.0, 2.0001, 0.0], [1.0, 0.0, 0.0]), f32::INFINITY)
            .is_none()
    );
    let h = a
        .closest_hit(&ray([-5.0, 1.9999, 0.0], [1.0, 0.0, 0.0]), f32::INFINITY)
        .unwrap();
    assert!((h.t - 4.0).abs() < 1e-5 && close(h.ng, -DVec3::X, 1e-6));
}

#[test]
fn cylinder_and_cone_hit_side_and_caps_at_their_distances() {
    let cyl = one(&solid(
        SolidShape::Frustum(Frustum::cylinder(1.0, 2.0)),
        DAffine3::IDENTITY,
    ));
    // The side, straight on, and its uv (angle and height).
    let h = cyl
        .closest_hit(&ray([5.0, 0.5, 0.0], [-1.0, 0.0, 0.0]), f32::INFINITY)
        .unwrap();
    assert!((h.t - 4.0).abs() < 1e-6 && close(h.ng, DVec3::X, 1e-6));
    assert!(h.uv.x.abs() < 1e-6 && (h.uv.y - 0.75).abs() < 1e-6, "{:?}", h.uv);
    // A chord off the axis: x² + z² = 1 at z = 0.6 gives x = ±0.8.
    let h = cyl
        .closest_hit(&ray([5.0, 0.0, 0.6], [-1.0, 0.0, 0.0]), f32::INFINITY)
        .unwrap();
    assert!((h.t - 4.2).abs() < 1e-6 && close(h.ng, DVec3::new(0.8, 0.0, 0.6), 1e-6));
    // The top cap from above, the bottom from inside.
    let h = cyl
        .closest_hit(&ray([0.3, 5.0, 0.2], [0.0, -1.0, 0.0]), f32::INFINITY)
        .unwrap();
    assert!((h.t - 4.0).abs() < 1e-6 && close(h.ng, DVec3::Y, 1e-6));
    let h = cyl
        .closest_hit(&ray([0.3, 0.0, 0.2], [0.0, -1.0, 0.0]), f32::INFINITY)
        .unwrap();
    assert!((h.t - 1.0).abs() < 1e-6 && close(h.ng, -DVec3::Y, 1e-6));
    // A ray along the axis, outside the radius: a miss.
    assert!(
        cyl.closest_hit(&ray([1.0001, 5.0, 0.0], [0.0, -1.0, 0.0]), f32::INFINITY)
            .is_none()
    );

    // The cone: base radius 1 at y = −1, apex at y = +1. At height y its radius is
    // (1 − y)/2, and its side's outward normal is (2, 1, 0)/√5 in the xy plane.
    let cone = one(&solid(SolidShape::Frustum(Frustum::cone(1.0, 2.0)), DAffine3::IDENTITY));
    let h = cone
        .closest_hit(&ray([5.0, 0.0, 0.0], [-1.0, 0.0, 0.0]), f32::INFINITY)
        .unwrap();
    assert!((h.t - 4.5).abs() < 1e-6, "{}", h.t);
    assert!(close(h.ng, DVec3::new(2.0, 1.0, 0.0) / 5f64.sqrt(), 1e-6), "{:?}", h.ng);
    let h = cone
        .closest_hit(&ray([0.2, -5.0, 0.1], [0.0, 1.0, 0.0]), f32::INFINITY)
        .unwrap();
    assert!((h.t - 4.0).abs() < 1e-6 && close(h.ng, -DVec3::Y, 1e-6));
    // Through the apex region: a ray down the axis meets the apex at y = 1.
    let h = cone
        .closest_hit(&ray([0.0, 5.0, 0.0], [0.0, -1.0, 0.0]), f32::INFINITY)
        .unwrap();
    assert!((h.t - 4.0).abs() < 1e-5, "apex {}", h.t);
    // A line steeper than the side that crosses both nappes of the infinite cone
    // meets only the solid one.
    let h = cone
        .closest_hit(&ray([0.0, 3.0, 0.1], [0.0, -1.0, 0.0]), f32::INFINITY)
        .unwrap();
    assert!((h.t - (3.0 - 0.8)).abs() < 1e-5, "{}", h.t);
}

#[test]
fn torus_hits_at_its_analytic_distances() {
    let t = one(&solid(
        SolidShape::Torus(Torus { ring: 2.0, tube: 0.5 }),
        DAffine3::IDENTITY,
    ));
    // Along x through the centre: the tube spans |x| in [1.5, 2.5].
    let h = t
        .closest_hit(&ray([5.0, 0.0, 0.0], [-1.0, 0.0, 0.0]), f32::INFINITY)
        .unwrap();
    assert!((h.t - 2.5).abs() < 1e-6 && close(h.ng, DVec3::X, 1e-6));
    // From the hole, the inner wall, its normal toward the axis.
    let h = t
        .closest_hit(&ray([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]), f32::INFINITY)
        .unwrap();
    assert!((h.t - 1.5).abs() < 1e-6 && close(h.ng, -DVec3::X, 1e-6));
    // Down onto the top of the tube.
    let h = t
        .closest_hit(&ray([0.0, 3.0, 2.0], [0.0, -1.0, 0.0]), f32::INFINITY)
        .unwrap();
    assert!((h.t - 2.5).abs() < 1e-6 && close(h.ng, DVec3::Y, 1e-6));
    // uv: u the angle about y (0 on +x), v the angle about the tube (¼ on top).
    assert!(
        (h.uv.x - 0.25).abs() < 1e-6 && (h.uv.y - 0.25).abs() < 1e-6,
        "{:?}",
        h.uv
    );
    // Down the axis: through the hole.
    assert!(
        t.closest_hit(&ray([0.0, 3.0, 0.0], [0.0, -1.0, 0.0]), f32::INFINITY)
            .is_none()
    );
}

/// The world distances where the ray goes into or out of a solid, by an
/// independent route: the solid's own inside test at points along the world ray,
/// sampled densely, each sign change bisected in f64 to 1e-12.
fn reference_crossings(inside: &dyn Fn(DVec3) -> bool, o: DVec3, d: DVec3, tmax: f64) -> Vec<f64> {
    let n = 20_000;
    let mut out = Vec::new();
    let mut prev = inside(o);
    let mut t0 = 0.0;
    for i in 1..=n {
        let t1 = tmax * i as f64 / n as f64;
        let now = inside(o + d * t1);
        if now != prev {
            let (mut a, mut b) = (t0, t1);
            while b - a > 1e-12 {
                let m = 0.5 * (a + b);
                if inside(o + d * m) == prev { a = m } else { b = m }
            }
            out.push(0.5 * (a + b));
            prev = now;
        }
        t0 = t1;
    }
    out
}

/// Each solid's inside test in world space, in f64, written from its definition.
fn world_inside(shape: &SolidShape, m: DAffine3) -> impl Fn(DVec3) -> bool + '_ {
    let inv = m.inverse();
    move |p: DVec3| {
        let q = inv.transform_point3(p);
        match shape {
            SolidShape::Block(b) => q.abs().cmple(b.half).all(),
            SolidShape::Frustum(f) => {
                let r = f.r0 + (f.r1 - f.r0) * (q.y + f.half_height) / (2.0 * f.half_height);
                q.y.abs() <= f.half_height && (q.x * q.x + q.z * q.z).sqrt() <= r
            }
            SolidShape::Torus(t) => {
                let rho = (q.x * q.x + q.z * q.z).sqrt();
                (rho - t.ring).hypot(q.y) <= t.tube
            }
        }
    }
}

#[test]
fn random_rays_match_an_f64_reference_under_transforms() {
    let shapes = four_solids();
    let mut rng = SampleRng::new(7, 0, 0);
    let mut u = || rng.uniform() as f64;
    for shape in &shapes {
        for m in [DAffine3::IDENTITY, skewed()] {
            let s = solid(shape.clone(), m);
            let a = one(&s);
            let inside = world_inside(shape, m);
            let centre = m.transform_point3(DVec3::ZERO);
            let (mut hits, mut checked) = (0, 0);
            for _ in 0..300 {
                // From a point around the solid toward a point near its centre.
                let o = centre + DVec3::new(u() - 0.5, u() - 0.5, u() - 0.5) * 12.0;
                let target = centre + DVec3::new(u() - 0.5, u() - 0.5, u() - 0.5) * 2.5;
                let d = (target - o).normalize();
                let r = Ray::new(o.as_vec3a(), d.as_vec3a());
                // The reference on the ray as snell holds it (f32 origin and direction).
                let (o64, d64) = (r.o.as_dvec3(), r.d.as_dvec3());
                let want = reference_crossings(&inside, o64, d64, 30.0);
                let got = a.closest_hit(&r, f32::INFINITY);
                // Skip rays whose first crossings lie within the reference's sampling
                // step (a grazing pair the dense sampling cannot tell apart).
                if want.len() >= 2 && want[1] - want[0] < 3e-3 {
                    continue;
                }
                checked += 1;
                match (want.first(), got) {
                    (None, None) => {}
                    (Some(w), Some(h)) => {
                        hits += 1;
                        let err = (h.t as f64 - w).abs();
                        assert!(err < 1e-5 * (1.0 + w), "{}: t {} vs reference {w}", shape.name(), h.t);
                        // The hit point lies on the surface: the inside test flips
                        // within its error bound, along the normal.
                        let p = h.p.as_dvec3();
                        let e = h.p_error.as_dvec3().length() + 1e-9;
                        let n = h.ng.as_dvec3();
                        assert!(
                            !inside(p + n * (e * 4.0 + 1e-6)) && inside(p - n * (e * 4.0 + 1e-6)),
                            "{}: the normal at {p} does not point out",
                            shape.name()
                        );
                    }
                    (w, g) => panic!("{}: reference {w:?}, snell {:?}", shape.name(), g.map(|h| h.t)),
                }
            }
            assert!(
                hits > 50 && checked > 250,
                "{}: {hits} hits in {checked} rays",
                shape.name()
            );
        }
    }
}

#[test]
fn torus_matches_the_reference_along_grazing_and_tangent_rays() {
    // A thin ring: tube radius 1e-3 of the ring's, where the quartic's constant term
    // loses six digits.
    for (ring, tube) in [(1.0, 0.25), (1.0, 1e-3), (1000.0, 0.01)] {
        let shape = SolidShape::Torus(Torus { ring, tube });
        let s = solid(shape.clone(), DAffine3::IDENTITY);
        let a = one(&s);
        let inside = world_inside(&shape, DAffine3::IDENTITY);
        // Horizontal rays at heights y = tube·(1 − ε): each crosses the tube near
        // its top, twice on each side, the two crossings 2·√(2ε)·tube·… apart.
        for eps in [1e-1, 1e-2, 1e-3, 1e-4] {
            let y = tube * (1.0 - eps);
            let o = DVec3::new(-(ring + tube) * 3.0, y, 0.0);
            let d = DVec3::X;
            let r = Ray::new(o.as_vec3a(), d.as_vec3a());
            let (o64, d64) = (r.o.as_dvec3(), r.d.as_dvec3());
            // The exact crossings: (|x| − R)² + y² = r² ⇒ |x| = R ± √(r² − y²).
            let yy = o64.y;
            let half = (tube * tube - yy * yy).sqrt();
            let xs = [-(ring + half), -(ring - half), ring - half, ring + half];
            let want: Vec<f64> = xs.iter().map(|x| x - o64.x).collect();
            // snell's crossings, in order, through the shadow walk.
            let mut got: Vec<f64> = Vec::new();
            a.shadow(&r, f32::INFINITY, &mut Default::default(), |_, c| {
                got.push(c.t as f64);
                snell::accel::Crossing::Continue
            });
            got.sort_by(f64::total_cmp);
            assert_eq!(got.len(), 4, "ring {ring} tube {tube} ε {eps}: {got:?}");
            for (g, w) in got.iter().zip(&want) {
                // Each crossing to within a few f32 ulps of its distance.
                assert!(
                    (g - w).abs() <= 4.0 * f32::EPSILON as f64 * w.abs() + 1e-7 * tube,
                    "ring {ring} tube {tube} ε {eps}: {g} vs {w}"
                );
            }
            // The reference by bisection (where its sampling step resolves the tube)
            // agrees with the exact formula too.
            if eps >= 1e-2 && tube / ring > 0.1 {
                let rf = reference_crossings(&inside, o64, d64, (ring + tube) * 6.0);
                assert_eq!(rf.len(), 4);
                for (r, w) in rf.iter().zip(&want) {
                    assert!((r - w).abs() < 1e-9, "{r} vs {w}");
                }
            }
        }
        // Tangent to the top of the tube, and just above it: no crossing.
        let o = Vec3A::new(-(ring + tube) as f32 * 3.0, (tube * (1.0 + 1e-4)) as f32, 0.0);
        assert!(
            a.closest_hit(&Ray::new(o, Vec3A::X), f32::INFINITY).is_none(),
            "above the tube"
        );
        // Grazing the outer equator (z = ring + tube), tangent in the ring's plane.
        let o = Vec3A::new(-3.0 * ring as f32, 0.0, ((ring + tube) * (1.0 - 1e-5)) as f32);
        let h = a.closest_hit(&Ray::new(o, Vec3A::X), f32::INFINITY);
        let h = h.expect("just inside the outer equator");
        assert!((h.t as f64 - 3.0 * ring).abs() < (ring + tube) * 1e-2, "{}", h.t);
    }
}

#[test]
fn spawned_rays_never_hit_their_own_origin() {
    let shapes = four_solids();
    let mut rng = SampleRng::new(3, 1, 0);
    for shape in &shapes {
        for scale in [1e-4, 1.0, 1e4] {
            let m = DAffine3::from_scale(DVec3::splat(scale)) * skewed();
            let a = one(&solid(shape.clone(), m));
            let centre = m.transform_point3(DVec3::ZERO);
            let mut fails = 0;
            for _ in 0..2000 {
                let dir =
                    (DVec3::new(rng.uniform() as f64, rng.uniform() as f64, rng.uniform() as f64) - 0.5).normalize();
                let o = centre - dir * 20.0 * scale;
                let Some(h) = a.closest_hit(&Ray::new(o.as_vec3a(), dir.as_vec3a()), f32::INFINITY) else {
                    continue;
                };
                // Leave the surface to both sides, in random directions.
                for _ in 0..4 {
                    let w = (DVec3::new(rng.uniform() as f64, rng.uniform() as f64, rng.uniform() as f64) - 0.5)
                        .normalize()
                        .as_vec3a();
                    let origin = spawn_origin(h.p, h.p_error, h.ng, w);
                    if let Some(again) = a.closest_hit(&Ray::new(origin, w), f32::INFINITY)
                        && (again.p - h.p).length() <= (h.p_error.length() * 8.0)
                    {
                        fails += 1;
                    }
                }
            }
            assert_eq!(fails, 0, "{} at scale {scale}", shape.name());
        }
    }
}

#[test]
fn csg_lens_and_ring_cross_where_their_booleans_change() {
    // The lens of the course's _lens.ray: two spheres of radius 1.5 at y = ±0.95
    // and a cylinder; their intersection spans |y| ≤ 0.55 on the axis.
    let sph = |y: f32| CsgChild::Sphere(Sphere::new(Vec3A::new(0.0, y, 0.0), 1.5, 0, &Transform::IDENTITY));
    let cyl = |r: f64, h: f64| {
        CsgChild::Solid(Box::new(solid(
            SolidShape::Frustum(Frustum::cylinder(r, h)),
            DAffine3::IDENTITY,
        )))
    };
    let lens = Csg::new(CsgOp::Intersection, vec![sph(-0.95), sph(0.95), cyl(1.0, 2.0)]).unwrap();
    let a = accel_of(vec![Primitive::Csg(Box::new(lens))]);
    let h = a
        .closest_hit(&ray([0.0, 5.0, 0.0], [0.0, -1.0, 0.0]), f32::INFINITY)
        .unwrap();
    assert!(
        (h.t - (5.0 - 0.55)).abs() < 1e-5 && close(h.ng, DVec3::Y, 1e-5),
        "{} {:?}",
        h.t,
        h.ng
    );
    // From the side at y = 0: the cylinder wall, r = 1 (the spheres reach √(1.5² − 0.95²) = 1.16).
    let h = a
        .closest_hit(&ray([5.0, 0.0, 0.0], [-1.0, 0.0, 0.0]), f32::INFINITY)
        .unwrap();
    assert!((h.t - 4.0).abs() < 1e-5 && close(h.ng, DVec3::X, 1e-5));
    // The ring: a cylinder of radius 1.1 minus one of radius 1. From outside, the
    // outer wall; from the hole, the inner wall with its normal turned to the hole.
    let ring = Csg::new(CsgOp::Difference, vec![cyl(1.1, 0.3), cyl(1.0, 1.0)]).unwrap();
    let a = accel_of(vec![Primitive::Csg(Box::new(ring))]);
    let h = a
        .closest_hit(&ray([5.0, 0.0, 0.0], [-1.0, 0.0, 0.0]), f32::INFINITY)
        .unwrap();
    assert!((h.t - 3.9).abs() < 1e-5 && close(h.ng, DVec3::X, 1e-5));
    let h = a
        .closest_hit(&ray([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]), f32::INFINITY)
        .unwrap();
    assert!(
        (h.t - 1.0).abs() < 1e-5 && close(h.ng, -DVec3::X, 1e-5),
        "{} {:?}",
        h.t,
        h.ng
    );
    // Down the axis through the hole: nothing.
    assert!(
        a.closest_hit(&ray([0.0, 5.0, 0.0], [0.0, -1.0, 0.0]), f32::INFINITY)
            .is_none()
    );
    // Shadow crossings: in and out of the wall on each side.
    let mut crossings = Vec::new();
    a.shadow(
        &ray([-5.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        f32::INFINITY,
        &mut Default::default(),
        |_, c| {
            crossings.push((c.t, c.entering));
            snell::accel::Crossing::Continue
        },
    );
    crossings.sort_by(|a, b| a.0.total_cmp(&b.0));
    let want = [(3.9, true), (4.0, false), (6.0, true), (6.1, false)];
    assert_eq!(crossings.len(), 4, "{crossings:?}");
    for ((t, e), (wt, we)) in crossings.iter().zip(want) {
        assert!((*t as f64 - wt).abs() < 1e-5 && *e == we, "{crossings:?}");
    }
}

#[test]
fn a_box_under_a_mirror_transform_keeps_its_normals_outward() {
    // A reflection (determinant < 0) with scale: normals by the inverse transpose.
    let m = DAffine3::from_mat3_translation(
        DMat3::from_diagonal(DVec3::new(-2.0, 1.0, 1.0)),
        DVec3::new(1.0, 0.0, 0.0),
    );
    let a = one(&solid(SolidShape::Block(Block { half: DVec3::ONE }), m));
    // The box spans x in [−1, 3] in the world.
    let h = a
        .closest_hit(&ray([10.0, 0.2, 0.3], [-1.0, 0.0, 0.0]), f32::INFINITY)
        .unwrap();
    assert!(
        (h.t - 7.0).abs() < 1e-5 && close(h.ng, DVec3::X, 1e-6),
        "{} {:?}",
        h.t,
        h.ng
    );
    let h = a
        .closest_hit(&ray([-10.0, 0.2, 0.3], [1.0, 0.0, 0.0]), f32::INFINITY)
        .unwrap();
    assert!((h.t - 9.0).abs() < 1e-5 && close(h.ng, -DVec3::X, 1e-6));
}

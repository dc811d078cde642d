//! Each shape's intersections against analytic answers, and seeded re-intersection:
//! rays spawned from a hit, to either side, never hit the surface at their origin.

use glam::{Affine3A, Vec3, Vec3A};
use snell::accel::Accel;
use snell::geometry::{Geometry, MeshData, Primitive, Ray, Sphere, SurfaceHit, Transform, spawn_origin};
use snell::sampler::SampleRng;

fn accel_of(prims: Vec<Primitive>) -> Accel {
    Accel::build(Geometry {
        prims,
        ..Default::default()
    })
}

fn sphere(center: Vec3A, radius: f32, tf: &Transform) -> Primitive {
    Primitive::Sphere(Sphere::new(center, radius, 0, tf))
}

fn tri(p: [Vec3A; 3]) -> Accel {
    let mut g = Geometry::default();
    g.add_triangle(p, 0, None).unwrap();
    Accel::build(g)
}

fn unit_dir(rng: &mut SampleRng) -> Vec3A {
    loop {
        let v = Vec3A::new(
            rng.uniform() * 2.0 - 1.0,
            rng.uniform() * 2.0 - 1.0,
            rng.uniform() * 2.0 - 1.0,
        );
        let l = v.length();
        if l > 0.1 && l <= 1.0 {
            return v / l;
        }
    }
}

#[test]
fn sphere_hits_at_the_analytic_distance() {
    let a = accel_of(vec![sphere(Vec3A::new(1.0, 2.0, 3.0), 0.5, &Transform::IDENTITY)]);
    let hit = a
        .closest_hit(&Ray::new(Vec3A::new(1.0, 2.0, 10.0), -Vec3A::Z), f32::INFINITY)
        .unwrap();
    assert!((hit.t - 6.5).abs() < 1e-5);
    assert!((hit.ng - Vec3A::Z).length() < 1e-6);
    // From inside, the far wall.
    let hit = a
        .closest_hit(&Ray::new(Vec3A::new(1.0, 2.0, 3.0), Vec3A::X), f32::INFINITY)
        .unwrap();
    assert!((hit.t - 0.5).abs() < 1e-6);
    // A miss just outside the silhouette, and tmax respected.
    assert!(
        a.closest_hit(&Ray::new(Vec3A::new(1.0, 2.501, 10.0), -Vec3A::Z), f32::INFINITY)
            .is_none()
    );
    assert!(
        a.closest_hit(&Ray::new(Vec3A::new(1.0, 2.0, 10.0), -Vec3A::Z), 6.0)
            .is_none()
    );
}

#[test]
fn non_uniformly_scaled_sphere_is_an_ellipsoid() {
    let tf = Transform::new(Affine3A::from_scale(Vec3::new(3.0, 1.0, 1.0))).unwrap();
    let a = accel_of(vec![sphere(Vec3A::ZERO, 1.0, &tf)]);
    let hit = a
        .closest_hit(&Ray::new(Vec3A::new(10.0, 0.0, 0.0), -Vec3A::X), f32::INFINITY)
        .unwrap();
    assert!((hit.t - 7.0).abs() < 1e-5, "{}", hit.t);
    let hit = a
        .closest_hit(&Ray::new(Vec3A::new(0.0, 10.0, 0.0), -Vec3A::Y), f32::INFINITY)
        .unwrap();
    assert!((hit.t - 9.0).abs() < 1e-5);
    // The normal of x²/9 + y² = 1 at (3/√2, 1/√2)... is ∝ (x/9, y).
    let p = Vec3A::new(3.0 / 2f32.sqrt(), 1.0 / 2f32.sqrt(), 0.0);
    let hit = a
        .closest_hit(&Ray::new(p * 2.0, -p.normalize()), f32::INFINITY)
        .unwrap();
    let expected = Vec3A::new(p.x / 9.0, p.y, 0.0).normalize();
    assert!((hit.ng - expected).length() < 1e-5, "{} vs {expected}", hit.ng);
}

#[test]
fn triangle_hits_inside_and_misses_outside() {
    let a = tri([Vec3A::ZERO, Vec3A::X, Vec3A::Y]);
    let hit = a
        .closest_hit(&Ray::new(Vec3A::new(0.25, 0.25, 2.0), -Vec3A::Z), f32::INFINITY)
        .unwrap();
    assert!((hit.t - 2.0).abs() < 1e-6);
    assert!((hit.p - Vec3A::new(0.25, 0.25, 0.0)).length() < 1e-6);
    assert_eq!(hit.ng, Vec3A::Z);
    // Either side, since a lone triangle is two-sided for hits.
    assert!(
        a.closest_hit(&Ray::new(Vec3A::new(0.25, 0.25, -2.0), Vec3A::Z), f32::INFINITY)
            .is_some()
    );
    assert!(
        a.closest_hit(&Ray::new(Vec3A::new(0.6, 0.6, 2.0), -Vec3A::Z), f32::INFINITY)
            .is_none()
    );
    // Parallel to the plane: no hit.
    assert!(
        a.closest_hit(&Ray::new(Vec3A::new(-1.0, 0.2, 0.0), Vec3A::X), f32::INFINITY)
            .is_none()
    );
}

#[test]
fn quad_in_a_scene_is_hit_across_its_diagonal() {
    let s = crate::common::scene(
        r#"
        [camera]
        position = [0, 0, 5]
        look_at = [0, 0, 0]
        [materials.m]
        diffuse = 1
        [[shapes]]
        type = "quad"
        vertices = [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]
        material = "m"
        "#,
    );
    assert_eq!(s.accel.primitive_count(), 2);
    // Points exactly on the shared diagonal y = x.
    for i in 0..=100 {
        let v = -0.99 + 1.98 * i as f32 / 100.0;
        let hit = s
            .accel
            .closest_hit(&Ray::new(Vec3A::new(v, v, 5.0), -Vec3A::Z), f32::INFINITY);
        assert!(hit.is_some(), "ray through the diagonal at {v} leaked");
    }
}

#[test]
fn obj_mesh_loads_with_smooth_normals() {
    let mesh = snell::geometry::load_obj(&crate::common::data_dir().join("meshes/trefoil.obj")).unwrap();
    assert_eq!(mesh.triangles.len(), 17_280);
    assert!(mesh.normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-4));
    let mut g = Geometry::default();
    assert_eq!(g.add_mesh(&mesh, &Transform::IDENTITY, 0, true), 17_280);
    assert_eq!(g.attributes.corners.len(), 17_280);
}

/// Spawn rays from `hit` to both sides and check they do not hit at their origin.
fn check_respawn(a: &Accel, hit: &SurfaceHit, rng: &mut SampleRng, scale: f32, convex: bool, what: &str) {
    for _ in 0..4 {
        let mut w = unit_dir(rng);
        // Outward: a convex shape or a plane is never hit again.
        if w.dot(hit.ng) < 0.0 {
            w = -w;
        }
        let r = Ray::new(spawn_origin(hit.p, hit.p_error, hit.ng, w), w);
        if let Some(h) = a.closest_hit(&r, f32::INFINITY) {
            panic!("{what}: outward ray re-hit at t = {} (scale {scale})", h.t);
        }
        // Inward: a plane is not hit again; a sphere only at its far side.
        let r = Ray::new(spawn_origin(hit.p, hit.p_error, hit.ng, -w), -w);
        match a.closest_hit(&r, f32::INFINITY) {
            None => {}
            Some(h) if convex => {
                let chord = 2.0 * (-w).dot(-hit.ng).max(0.0);
                assert!(
                    h.t > 1e-3 * scale * chord.max(1e-3),
                    "{what}: inward ray re-hit at t = {}",
                    h.t
                );
            }
            Some(h) => panic!("{what}: inward ray re-hit the plane at t = {}", h.t),
        }
    }
}

#[test]
fn spawned_rays_never_rehit_their_origin_at_any_scale() {
    let mut rng = SampleRng::new(7, 0, 0);
    for &(scale, offset) in &[(1.0f32, 0.0f32), (1e-3, 0.0), (1e4, 0.0), (1.0, 1e4), (1e3, 1e5)] {
        let c = Vec3A::splat(offset);
        let shapes: Vec<(&str, Accel, bool)> = vec![
            ("sphere", accel_of(vec![sphere(c, scale, &Transform::IDENTITY)]), true),
            (
                "ellipsoid",
                accel_of(vec![sphere(
                    Vec3A::ZERO,
                    1.0,
                    &Transform::new(Affine3A::from_scale_rotation_translation(
                        Vec3::new(scale, 0.5 * scale, 2.0 * scale),
                        glam::Quat::from_rotation_y(0.3),
                        c.into(),
                    ))
                    .unwrap(),
                )]),
                true,
            ),
            (
                "triangle",
                tri([
                    c,
                    c + Vec3A::new(scale, 0.1 * scale, 0.0),
                    c + Vec3A::new(0.2, 1.0, 0.3) * scale,
                ]),
                false,
            ),
        ];
        for (what, a, convex) in &shapes {
            let mut hits = 0;
            for _ in 0..2000 {
                // Aim at a random point near the shape from a random direction.
                let target = c + Vec3A::new(rng.uniform(), rng.uniform(), rng.uniform()) * 0.5 * scale;
                let o = target + unit_dir(&mut rng) * 5.0 * scale;
                let Some(hit) = a.closest_hit(&Ray::new(o, (target - o).normalize()), f32::INFINITY) else {
                    continue;
                };
                hits += 1;
                check_respawn(a, &hit, &mut rng, scale, *convex, what);
            }
            assert!(hits > 200, "{what} at scale {scale}: only {hits} hits to test from");
        }
    }
}

#[test]
fn meshes_from_triangles_get_outward_normals() {
    // A tetrahedron wound counter-clockwise seen from outside.
    let p = vec![Vec3A::ZERO, Vec3A::X, Vec3A::Y, Vec3A::Z];
    let mesh = MeshData::from_triangles(p, vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]);
    let centroid = Vec3A::splat(0.25);
    for (v, n) in mesh.positions.iter().zip(&mesh.normals) {
        assert!(n.dot(*v - centroid) > 0.0);
    }
}

#[test]
fn axis_aligned_rays_with_negative_zero_components_hit() {
    // Regression: obvhs took −0.0 as a positive direction but inverted it to −∞, so a
    // ray along −z (direction (−0, −0, −1)) missed everything.
    let a = accel_of(vec![sphere(Vec3A::ZERO, 1.0, &Transform::IDENTITY)]);
    for d in [-Vec3A::Z, -Vec3A::X, -Vec3A::Y, Vec3A::new(-0.0, -0.0, 1.0)] {
        let o = -d * 5.0;
        let hit = a.closest_hit(&Ray::new(o, d), f32::INFINITY);
        assert!(hit.is_some_and(|h| (h.t - 4.0).abs() < 1e-5), "direction {d}");
    }
}

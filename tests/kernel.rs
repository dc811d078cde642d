//! The BVH kernel (src/accel/wide.rs) against a brute-force f64 reference: the same
//! closest hits on random rays through random triangle soups and spheres at scales
//! from 1e-6 to 1e9, any hits that agree with the closest ones, leaves of one to
//! four triangles, and rays that must end (infinite and NaN origins). `Accel::nearest`,
//! the kernel's hit without its surface point, is checked to give the same hits.

use glam::{DVec3, Vec3A};
use snell::accel::{Accel, Crossing};
use snell::geometry::{Geometry, Primitive, Ray, Sphere, SurfaceHit, Transform, Triangle, VertexAttributes, WoopRay};
use snell::sampler::SampleRng;

/// What the reference knows of a primitive, in f64.
enum Shape {
    Triangle([DVec3; 3]),
    Sphere(DVec3, f64),
}

/// The nearest crossing in (0, ∞) of each shape, exactly enough in f64, and how
/// close the ray passes to deciding otherwise (a barycentric near 0, a grazing
/// sphere), as a fraction of the shape's size.
fn reference(o: DVec3, d: DVec3, shape: &Shape) -> Option<(f64, f64)> {
    match shape {
        Shape::Triangle([a, b, c]) => {
            let (e1, e2) = (*b - *a, *c - *a);
            let p = d.cross(e2);
            let det = e1.dot(p);
            if det == 0.0 {
                return None;
            }
            let s = o - *a;
            let u = s.dot(p) / det;
            let q = s.cross(e1);
            let v = d.dot(q) / det;
            let t = e2.dot(q) / det;
            let margin = u.min(v).min(1.0 - u - v);
            (margin >= 0.0 && t > 0.0).then_some((t, margin))
        }
        Shape::Sphere(c, r) => {
            let oc = o - *c;
            let b = oc.dot(d);
            let disc = b * b - (oc.length_squared() - r * r);
            if disc < 0.0 {
                return None;
            }
            let root = disc.sqrt();
            let (t0, t1) = (-b - root, -b + root);
            let t = if t0 > 0.0 { t0 } else { t1 };
            (t > 0.0).then_some((t, root / r))
        }
    }
}

fn point(rng: &mut SampleRng, scale: f64, at: DVec3) -> DVec3 {
    at + DVec3::new(rng.uniform() as f64, rng.uniform() as f64, rng.uniform() as f64) * scale
}

fn direction(rng: &mut SampleRng) -> DVec3 {
    let z = 2.0 * rng.uniform() as f64 - 1.0;
    let phi = std::f64::consts::TAU * rng.uniform() as f64;
    let r = (1.0 - z * z).max(0.0).sqrt();
    DVec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// A soup of `n` triangles and `n / 8` spheres in a cube of side `scale` at `at`,
/// each primitive's material its own index, and the reference's copy of it.
fn soup(rng: &mut SampleRng, n: usize, scale: f64, at: DVec3) -> (Accel, Vec<Shape>) {
    let (accel, shapes, _) = soup_of_objects(rng, n, scale, at);
    (accel, shapes)
}

/// [`soup`], its primitives in objects of seven, with each shape's object.
fn soup_of_objects(rng: &mut SampleRng, n: usize, scale: f64, at: DVec3) -> (Accel, Vec<Shape>, Vec<u32>) {
    let mut g = Geometry::default();
    let mut shapes = Vec::new();
    let mut objects = Vec::new();
    let mut object = 0;
    let size = scale * 0.15;
    for _ in 0..n {
        if shapes.len() % 7 == 0 {
            object = g.begin_object();
        }
        let c = point(rng, scale, at);
        let v = [0, 1, 2].map(|_| c + (point(rng, size, DVec3::ZERO) - DVec3::splat(size * 0.5)));
        let f = v.map(|p| p.as_vec3a());
        if g.add_triangle(f, shapes.len() as u32, None).is_ok() {
            // The reference sees the f32 vertices the BVH holds.
            shapes.push(Shape::Triangle(f.map(|p| p.as_dvec3())));
            objects.push(object);
        }
    }
    for _ in 0..n / 8 {
        let c = point(rng, scale, at).as_vec3a();
        let r = (size * (0.1 + 0.3 * rng.uniform() as f64)) as f32;
        g.prims.push(Primitive::Sphere(Sphere::new(
            c,
            r,
            shapes.len() as u32,
            &Transform::IDENTITY,
        )));
        shapes.push(Shape::Sphere(c.as_dvec3(), r as f64));
        objects.push(object);
    }
    (Accel::build(g), shapes, objects)
}

/// 20,000 random rays per scale, from points in and around the soup: the kernel's
/// closest hit is the reference's, in which primitive and at what distance (to 1e-5
/// of it, plus 1e-6 of the scene's size), except where the reference itself is
/// within 1e-5 of deciding otherwise (a ray through an edge, a sphere it grazes, two
/// crossings at nearly one distance, a hit at the origin).
#[test]
fn closest_hits_match_a_brute_force_f64_reference_at_every_scale() {
    let mut rng = SampleRng::new(7, 0, 0);
    for scale in [1e-6, 1e-3, 1.0, 1e3, 1e6, 1e9] {
        for n in [1, 3, 4, 5, 40, 2000] {
            let at = DVec3::new(0.3, -0.2, 0.1) * scale;
            let (accel, shapes) = soup(&mut rng, n, scale, at);
            let (mut checked, mut ambiguous) = (0, 0);
            let rays = if n < 100 { 2000 } else { 20_000 };
            for _ in 0..rays {
                let o = point(&mut rng, scale * 1.6, at - DVec3::splat(scale * 0.3));
                let d = direction(&mut rng);
                let ray = Ray::new(o.as_vec3a(), d.as_vec3a());
                // The reference traces the f32 ray the kernel gets, in f64.
                let (o, d) = (ray.o.as_dvec3(), ray.d.as_dvec3());
                let mut hits: Vec<(f64, f64, usize)> = shapes
                    .iter()
                    .enumerate()
                    .filter_map(|(i, s)| reference(o, d, s).map(|(t, m)| (t, m, i)))
                    .collect();
                hits.sort_by(|a, b| a.0.total_cmp(&b.0));
                let got = accel.closest_hit(&ray, f32::INFINITY);
                // The kernel's hit alone is the same hit, to the bit.
                let nearest = accel.nearest(&ray, f32::INFINITY, &mut Default::default());
                assert_eq!(
                    nearest.map(|n| (n.prim(), n.t().to_bits())),
                    got.map(|h| (h.prim, h.t.to_bits())),
                    "scale {scale}, n {n}: Accel::nearest against Accel::closest_hit"
                );
                let near_tie = hits.len() > 1 && (hits[1].0 - hits[0].0) <= 1e-5 * hits[0].0;
                let near_edge = hits.first().is_some_and(|h| h.1 < 1e-5);
                let grazing_miss = shapes.iter().any(|s| match s {
                    Shape::Triangle([a, b, c]) => {
                        // A miss by less than 1e-5 of the triangle's size.
                        let (e1, e2) = (*b - *a, *c - *a);
                        let p = d.cross(e2);
                        let det = e1.dot(p);
                        let s = o - *a;
                        let u = s.dot(p) / det;
                        let v = d.dot(s.cross(e1)) / det;
                        let m = u.min(v).min(1.0 - u - v);
                        m < 0.0 && m > -1e-5
                    }
                    Shape::Sphere(c, r) => {
                        let oc = o - *c;
                        let b = oc.dot(d);
                        let disc = b * b - (oc.length_squared() - r * r);
                        disc < 0.0 && disc > -1e-4 * r * r
                    }
                });
                if near_tie || near_edge || grazing_miss || hits.first().is_some_and(|h| h.0 < 1e-5 * scale) {
                    ambiguous += 1;
                    continue;
                }
                checked += 1;
                match (hits.first(), got) {
                    (None, None) => {}
                    (Some(&(t, _, i)), Some(h)) => {
                        assert_eq!(h.material as usize, i, "scale {scale}, n {n}: another primitive");
                        // Relative to the distance, and to the coordinates' own
                        // rounding (1e-6 of the scene's size) for a hit near the origin.
                        assert!(
                            ((h.t as f64) - t).abs() <= 1e-5 * t + 1e-6 * scale,
                            "scale {scale}, n {n}: t {} against {t}",
                            h.t
                        );
                    }
                    (want, got) => panic!(
                        "scale {scale}, n {n}: reference {:?}, kernel {:?}",
                        want.map(|h| h.0),
                        got.map(|h| h.t)
                    ),
                }
            }
            assert!(
                ambiguous * 20 < checked,
                "scale {scale}, n {n}: {ambiguous} ambiguous rays of {checked}"
            );
        }
    }
}

/// The bits of what a closest hit tells the shading code.
fn surface_bits(h: &SurfaceHit) -> Vec<u32> {
    let mut bits = vec![h.t.to_bits(), h.material];
    for v in [h.p, h.p_error, h.ng, h.ns] {
        bits.extend(v.to_array().map(f32::to_bits));
    }
    bits.extend(h.uv.to_array().map(f32::to_bits));
    bits
}

/// The surface point of a closest hit on a flat triangle, which `Accel::closest_hit`
/// builds from the vertices its leaf test has just read, is the one the triangle
/// builds from its own scalar test: the same bits, at every scale; and the hit names
/// the triangle's object, which the leaf holds too.
#[test]
fn surface_points_are_the_triangles_own() {
    let mut rng = SampleRng::new(13, 0, 0);
    for scale in [1e-4, 1.0, 1e6] {
        let (accel, shapes, objects) = soup_of_objects(&mut rng, 2000, scale, DVec3::ZERO);
        let mut checked = 0;
        for _ in 0..5000 {
            let o = point(&mut rng, scale * 1.6, DVec3::splat(-scale * 0.3)).as_vec3a();
            let ray = Ray::new(o, direction(&mut rng).as_vec3a());
            let Some(hit) = accel.closest_hit(&ray, f32::INFINITY) else {
                continue;
            };
            let Shape::Triangle(v) = &shapes[hit.material as usize] else {
                continue;
            };
            let triangle = Triangle {
                p: v.map(|p| p.as_vec3a()),
                attrs: None,
                material: hit.material,
            };
            let own = triangle
                .intersect(&WoopRay::new(&ray), f32::INFINITY)
                .map(|t| triangle.surface(&t, &VertexAttributes::default()));
            let own = own.unwrap_or_else(|| panic!("scale {scale}: the triangle's own test misses"));
            assert_eq!(surface_bits(&hit), surface_bits(&own), "scale {scale}");
            assert_eq!(hit.object, objects[hit.material as usize], "scale {scale}: the object");
            checked += 1;
        }
        assert!(checked > 1000, "scale {scale}: {checked} triangle hits");
    }
}

/// The any-hit walk agrees with the closest hit: a segment is blocked exactly when
/// the closest hit lies inside it (away from its end, where rounding may decide).
#[test]
fn any_hits_agree_with_closest_hits() {
    let mut rng = SampleRng::new(11, 0, 0);
    for scale in [1e-4, 1.0, 1e5] {
        let (accel, _) = soup(&mut rng, 3000, scale, DVec3::ZERO);
        let mut blocked = 0;
        for _ in 0..20_000 {
            let o = point(&mut rng, scale, DVec3::ZERO).as_vec3a();
            let d = direction(&mut rng).as_vec3a();
            let tmax = (scale * 0.3 * rng.uniform() as f64) as f32;
            let ray = Ray::new(o, d);
            let closest = accel.closest_hit(&ray, f32::INFINITY).map(|h| h.t);
            if closest.is_some_and(|t| (t - tmax).abs() < 1e-4 * tmax) {
                continue;
            }
            let reached = accel.shadow(&ray, tmax, &mut Default::default(), |_, _| Crossing::Stop);
            let inside = closest.is_some_and(|t| t < tmax);
            assert_eq!(!reached, inside, "scale {scale}: closest {closest:?}, tmax {tmax}");
            blocked += inside as usize;
        }
        assert!(blocked > 2000, "{blocked} blocked segments");
    }
}

/// Rays whose slabs come out NaN (an infinite origin) or whose every value is NaN
/// end, and hit nothing; axis-parallel rays find what they point at.
#[test]
fn degenerate_rays_end() {
    let mut rng = SampleRng::new(3, 0, 0);
    let (accel, _) = soup(&mut rng, 500, 1.0, DVec3::ZERO);
    for o in [
        Vec3A::new(f32::INFINITY, 0.5, 0.5),
        Vec3A::new(f32::NEG_INFINITY, f32::INFINITY, 0.0),
        Vec3A::splat(f32::NAN),
    ] {
        for d in [Vec3A::X, -Vec3A::Y, Vec3A::new(0.6, 0.0, 0.8), Vec3A::splat(f32::NAN)] {
            let ray = Ray::new(o, d);
            assert!(accel.closest_hit(&ray, f32::INFINITY).is_none(), "{o} {d}");
            assert!(accel.shadow(&ray, f32::INFINITY, &mut Default::default(), |_, _| Crossing::Stop));
        }
    }
    // Along each axis, from outside the soup's box, through its middle.
    let mut g = Geometry::default();
    g.add_triangle(
        [
            Vec3A::new(-1.0, -1.0, 0.0),
            Vec3A::new(1.0, -1.0, 0.0),
            Vec3A::new(0.0, 1.0, 0.0),
        ],
        0,
        None,
    )
    .unwrap();
    let accel = Accel::build(g);
    let hit = accel
        .closest_hit(&Ray::new(Vec3A::new(0.0, 0.0, -5.0), Vec3A::Z), f32::INFINITY)
        .unwrap();
    assert_eq!(hit.t, 5.0);
    let hit = accel
        .closest_hit(&Ray::new(Vec3A::new(0.0, 0.0, 5.0), -Vec3A::Z), f32::INFINITY)
        .unwrap();
    assert_eq!(hit.t, 5.0);
}

/// Whether a shadow walk skipping `from` reaches `tmax`, and how many crossings it
/// visits on the way.
fn crossings(accel: &Accel, ray: &Ray, tmax: f32, from: u32) -> (bool, usize) {
    let mut n = 0;
    let reached = accel.shadow_from(ray, tmax, from, &mut Default::default(), |_, _| {
        n += 1;
        Crossing::Continue
    });
    (reached, n)
}

/// A ray spawned from a triangle never meets that triangle again, nor a ray leaving
/// a sphere outward that sphere, so skipping it (`SurfaceHit::leaving`,
/// `closest_hit_from`, `shadow_from`) changes no hit: from 20,000 hits per scale on
/// a soup of triangles and spheres, rays leave each hit point in random directions
/// to both sides (reflected and transmitted, as the integrator spawns them), and the
/// walks with and without the skip agree bit for bit. A ray leaving a sphere inward
/// skips nothing and still finds its far side. The skip is real: skipping the
/// primitive a ray does hit loses that hit.
#[test]
fn rays_leaving_a_primitive_find_the_same_hits_without_testing_it() {
    use snell::geometry::{NO_PRIM, SurfaceHit, spawn_origin};
    let mut rng = SampleRng::new(13, 0, 0);
    let key = |h: Option<SurfaceHit>| h.map(|h| (h.t.to_bits(), h.prim, h.material));
    for scale in [1e-6, 1.0, 1e3, 1e9] {
        let at = DVec3::new(-0.1, 0.4, 0.2) * scale;
        let (accel, _) = soup(&mut rng, 2000, scale, at);
        let (mut hits, mut spheres, mut inward, mut lost) = (0, 0, 0, 0);
        for _ in 0..20_000 {
            let o = point(&mut rng, scale * 1.6, at - DVec3::splat(scale * 0.3)).as_vec3a();
            let ray = Ray::new(o, direction(&mut rng).as_vec3a());
            let Some(hit) = accel.closest_hit(&ray, f32::INFINITY) else {
                continue;
            };
            assert_ne!(hit.prim, NO_PRIM, "scale {scale}: no primitive on a hit");
            hits += 1;
            spheres += hit.convex as usize;
            // The skip removes the primitive the ray hit.
            let skipped = accel.closest_hit_from(&ray, f32::INFINITY, hit.prim, &mut Default::default());
            assert!(
                skipped.is_none_or(|h| h.prim != hit.prim),
                "scale {scale}: the skipped primitive was hit"
            );
            lost += skipped.is_none_or(|h| h.t != hit.t) as usize;
            for _ in 0..2 {
                let d = direction(&mut rng).as_vec3a();
                let ng = if d.dot(hit.ng) > 0.0 { hit.ng } else { -hit.ng };
                let child = Ray::new(spawn_origin(hit.p, hit.p_error, ng, d), d);
                let skip = hit.leaving(d);
                let plain = accel.closest_hit(&child, f32::INFINITY);
                let from = accel.closest_hit_from(&child, f32::INFINITY, skip, &mut Default::default());
                assert_eq!(key(plain), key(from), "scale {scale}: a spawned ray's hit changed");
                if hit.convex && d.dot(hit.ng) < 0.0 {
                    // Into the sphere: nothing skipped, and the far side found.
                    assert_eq!(skip, NO_PRIM);
                    let mut far_side = false;
                    accel.shadow_from(&child, f32::INFINITY, skip, &mut Default::default(), |m, _| {
                        far_side |= m == hit.material;
                        Crossing::Continue
                    });
                    assert!(far_side, "scale {scale}: a ray into a sphere missed its far side");
                    inward += 1;
                } else {
                    assert_eq!(skip, hit.prim);
                    assert!(
                        plain.is_none_or(|h| h.prim != hit.prim),
                        "scale {scale}: a spawned ray met what it left"
                    );
                }
                let tmax = (scale * 0.5) as f32;
                assert_eq!(
                    crossings(&accel, &child, tmax, NO_PRIM),
                    crossings(&accel, &child, tmax, skip),
                    "scale {scale}: a spawned shadow ray's crossings changed"
                );
            }
        }
        assert!(
            hits > 2000 && spheres > 200 && inward > 100,
            "scale {scale}: {hits} hits, {spheres} on spheres, {inward} rays into them"
        );
        assert!(lost * 2 > hits, "scale {scale}: the skip lost only {lost} hits");
    }
}

/// The same for open cones and cylinders (NFF's `c`): a ray leaving one outward
/// skips it and finds the same hits; a ray leaving into the tube skips nothing and
/// may meet its other side.
#[test]
fn rays_leaving_a_cone_find_the_same_hits_without_testing_it() {
    use snell::geometry::{Cone, NO_PRIM, SurfaceHit, spawn_origin};
    let mut rng = SampleRng::new(17, 0, 0);
    let key = |h: Option<SurfaceHit>| h.map(|h| (h.t.to_bits(), h.prim, h.material));
    for scale in [1e-4, 1.0, 1e5] {
        let mut g = Geometry::default();
        for i in 0..400 {
            let base = point(&mut rng, scale, DVec3::ZERO).as_vec3a();
            let apex = base + (direction(&mut rng) * scale * 0.2).as_vec3a();
            let (rb, ra) = (rng.uniform() * 0.05, rng.uniform() * 0.05);
            let (rb, ra) = (
                (rb as f64 * scale) as f32,
                if i % 2 == 0 { (ra as f64 * scale) as f32 } else { 0.0 },
            );
            if let Some(c) = Cone::new(base, rb, apex, ra.max(rb * 0.1), false, i) {
                g.prims.push(Primitive::Cone(Box::new(c)));
            }
        }
        let accel = Accel::build(g);
        let (mut hits, mut inward) = (0, 0);
        for _ in 0..20_000 {
            let o = point(&mut rng, scale * 1.4, DVec3::splat(-0.2 * scale)).as_vec3a();
            let ray = Ray::new(o, direction(&mut rng).as_vec3a());
            let Some(hit) = accel.closest_hit(&ray, f32::INFINITY) else {
                continue;
            };
            assert!(hit.convex && hit.prim != NO_PRIM);
            hits += 1;
            for _ in 0..2 {
                let d = direction(&mut rng).as_vec3a();
                let ng = if d.dot(hit.ng) > 0.0 { hit.ng } else { -hit.ng };
                let child = Ray::new(spawn_origin(hit.p, hit.p_error, ng, d), d);
                let skip = hit.leaving(d);
                assert_eq!(skip == NO_PRIM, d.dot(hit.ng) <= 0.0);
                inward += (skip == NO_PRIM) as usize;
                let plain = accel.closest_hit(&child, f32::INFINITY);
                let from = accel.closest_hit_from(&child, f32::INFINITY, skip, &mut Default::default());
                assert_eq!(key(plain), key(from), "scale {scale}: a spawned ray's hit changed");
                let tmax = scale as f32;
                assert_eq!(
                    crossings(&accel, &child, tmax, NO_PRIM),
                    crossings(&accel, &child, tmax, skip),
                    "scale {scale}: a spawned shadow ray's crossings changed"
                );
            }
        }
        assert!(
            hits > 1000 && inward > 300,
            "scale {scale}: {hits} hits, {inward} rays into the tubes"
        );
    }
}

/// A point on an axis-aligned plane through 0 (tree's ground, z = 0) is exact: its
/// error bound along the normal is 0. The ray spawned from it must still start off
/// the surface, past the plane's own box (padded by the smallest normal float), so
/// that shadow and reflected rays leave the ground's leaf untested rather than test
/// its triangles for a hit at t = 0. On each axis and to both sides: the origin lies
/// strictly on the ray's side, no primitive is tested, nothing is hit.
#[test]
fn rays_leaving_an_exact_plane_through_zero_test_nothing() {
    use snell::geometry::spawn_origin;
    let mut rng = SampleRng::new(21, 0, 0);
    for axis in 0..3 {
        // A 100 × 100 square in the plane x_axis = 0, as two triangles.
        let corner = |u: f32, v: f32| {
            let mut p = [0.0f32; 3];
            p[(axis + 1) % 3] = u;
            p[(axis + 2) % 3] = v;
            Vec3A::from_array(p)
        };
        let quad = [
            corner(-50.0, -50.0),
            corner(50.0, -50.0),
            corner(50.0, 50.0),
            corner(-50.0, 50.0),
        ];
        let mut g = Geometry::default();
        g.begin_object();
        g.add_triangle([quad[0], quad[1], quad[2]], 0, None).unwrap();
        g.add_triangle([quad[0], quad[2], quad[3]], 0, None).unwrap();
        let accel = Accel::build(g);
        let n = Vec3A::from_array(std::array::from_fn(|i| f32::from(i == axis)));
        let mut tested = 0;
        for _ in 0..2000 {
            // A ray from 10 above the plane down to a point of it.
            let target = corner((rng.uniform() - 0.5) * 90.0, (rng.uniform() - 0.5) * 90.0);
            let ray = Ray::new(target + n * 10.0, -n);
            let hit = accel.closest_hit(&ray, f32::INFINITY).expect("the plane is hit");
            assert_eq!(hit.p[axis], 0.0, "axis {axis}: the hit lies exactly on the plane");
            for side in [1.0f32, -1.0] {
                let d = (direction(&mut rng).as_vec3a().reject_from(n) * 0.5 + n * side).normalize();
                let ng = hit.ng * hit.ng.dot(d).signum();
                let o = spawn_origin(hit.p, hit.p_error, ng, d);
                assert!(o[axis] * side > 0.0, "axis {axis}: origin {o} is not off the plane");
                let child = Ray::new(o, d);
                let mut counts = Default::default();
                let reached = accel.shadow_from(&child, 100.0, hit.leaving(d), &mut counts, |_, _| Crossing::Stop);
                assert!(reached, "axis {axis}: a shadow ray leaving the plane was blocked");
                tested += counts.prim_tests;
                assert!(accel.closest_hit(&child, f32::INFINITY).is_none());
            }
        }
        assert_eq!(tested, 0, "axis {axis}: rays leaving the plane tested its triangles");
    }
}

/// Leaves of two to four plain spheres are tested four lanes at a time
/// (`SphereLeaf` in src/accel/wide.rs) with the operations of the sphere's own test,
/// so they must give its very numbers. On clouds of 2,000 overlapping spheres (a
/// seventh of them seen only from inside), at scales from 1e-6 to 1e9: every closest hit is the
/// nearest of the spheres' own tests, to the bit, and every shadow walk finds the
/// bits of all their crossings before tmax, no more and no fewer.
#[test]
fn sphere_leaves_give_the_spheres_own_hits_to_the_bit() {
    let mut rng = SampleRng::new(29, 0, 0);
    for scale in [1e-6, 1e-3, 1.0, 1e4, 1e9] {
        let mut g = Geometry::default();
        let mut spheres = Vec::new();
        for i in 0..2000u32 {
            let c = point(&mut rng, scale, DVec3::ZERO).as_vec3a();
            let r = (scale * 0.03 * (0.5 + rng.uniform() as f64)) as f32;
            let mut s = Sphere::new(c, r, i, &Transform::IDENTITY);
            if i % 7 == 0 {
                s = s.inside_only();
            }
            spheres.push(s.clone());
            g.prims.push(Primitive::Sphere(s));
        }
        let accel = Accel::build(g);
        let (mut hits, mut crossed) = (0, 0);
        for _ in 0..5000 {
            let o = point(&mut rng, scale * 1.4, DVec3::splat(-0.2 * scale)).as_vec3a();
            let d = direction(&mut rng).as_vec3a();
            let ray = Ray::new(o, d);
            let nearest = spheres
                .iter()
                .filter_map(|s| s.intersect(&ray, f32::INFINITY))
                .min_by(f32::total_cmp);
            let hit = accel.closest_hit(&ray, f32::INFINITY);
            assert_eq!(
                hit.as_ref().map(|h| h.t.to_bits()),
                nearest.map(f32::to_bits),
                "scale {scale}: {ray:?}"
            );
            hits += usize::from(hit.is_some());
            let tmax = (scale * rng.uniform() as f64) as f32;
            let mut expected: Vec<(u32, bool)> = spheres
                .iter()
                .flat_map(|s| s.crossings(&ray, tmax))
                .flatten()
                .map(|c| (c.t.to_bits(), c.entering))
                .collect();
            let mut found = Vec::new();
            accel.shadow(&ray, tmax, &mut Default::default(), |_, c| {
                found.push((c.t.to_bits(), c.entering));
                Crossing::Continue
            });
            expected.sort_unstable();
            found.sort_unstable();
            assert_eq!(found, expected, "scale {scale}: {ray:?}, tmax {tmax}");
            crossed += found.len();
        }
        assert!(
            hits > 1500 && crossed > 5000,
            "scale {scale}: {hits} hits, {crossed} crossings"
        );
    }
}

/// The shadow cache (`Accel::shadow_hinted`, `Occluders` in src/integrator): a walk
/// that tests a hinted primitive first must answer as the walk alone does, for any
/// hint, since the image may not depend on what a row traced before. On a rough
/// heightfield of triangles that share every edge, with spheres and open cones
/// above it, at scales from 1e-6 to 1e9: shadow rays aimed at the mesh's own
/// vertices (where the watertight test picks one of six triangles), at random
/// points and from spawned hit points, each walked with no hint, with the blocker
/// its own walk reported, with the previous ray's blocker (a neighbour, as in a
/// render), with a random primitive and with the primitive it leaves. Every answer
/// is the plain walk's; a blocked ray always names a blocker, a clear one none; and
/// a ray hinted with its own blocker is settled by that one test, with no node
/// visited.
#[test]
fn hinted_shadow_walks_answer_as_the_walk_alone() {
    use snell::geometry::{Cone, NO_PRIM, spawn_origin};
    let mut rng = SampleRng::new(31, 0, 0);
    let stop = |_: u32, _: snell::geometry::Cross| Crossing::Stop;
    for scale in [1e-6, 1e-2, 1.0, 1e4, 1e9] {
        let mut g = Geometry::default();
        let n = 24;
        let h: Vec<f64> = (0..n * n).map(|_| rng.uniform() as f64 * 0.3).collect();
        let vertex = |i: usize, j: usize| {
            (DVec3::new(i as f64 / (n - 1) as f64, j as f64 / (n - 1) as f64, h[j * n + i]) * scale).as_vec3a()
        };
        for j in 0..n - 1 {
            for i in 0..n - 1 {
                let (a, b, c, d) = (vertex(i, j), vertex(i + 1, j), vertex(i + 1, j + 1), vertex(i, j + 1));
                let m = g.prims.len() as u32;
                g.add_triangle([a, b, c], m, None).unwrap();
                g.add_triangle([a, c, d], m + 1, None).unwrap();
            }
        }
        let triangles = g.prims.len();
        for k in 0..60u32 {
            let c = point(&mut rng, scale, DVec3::new(0.0, 0.0, 0.4 * scale)).as_vec3a();
            let r = (scale * 0.04 * (0.5 + rng.uniform() as f64)) as f32;
            let m = g.prims.len() as u32;
            if k % 2 == 0 {
                g.prims
                    .push(Primitive::Sphere(Sphere::new(c, r, m, &Transform::IDENTITY)));
            } else {
                let apex = c + (direction(&mut rng) * scale * 0.3).as_vec3a();
                if let Some(cone) = Cone::new(c, r, apex, r * 0.5, false, m) {
                    g.prims.push(Primitive::Cone(Box::new(cone)));
                }
            }
        }
        let count = g.prims.len() as u32;
        let accel = Accel::build(g);
        let (mut blocked, mut clear, mut previous) = (0, 0, NO_PRIM);
        for k in 0..6000 {
            let light = point(&mut rng, scale * 1.6, DVec3::new(-0.3, -0.3, 0.5) * scale).as_vec3a();
            // The target: a vertex of the mesh, a random point, or a spawned ray's
            // origin on whatever the ray from the light hits first.
            let (o, from) = match k % 3 {
                0 => (vertex(k % n, (k / n) % n), NO_PRIM),
                1 => (point(&mut rng, scale, DVec3::ZERO).as_vec3a(), NO_PRIM),
                _ => {
                    let down = Ray::new(
                        light,
                        (point(&mut rng, scale, DVec3::ZERO).as_vec3a() - light).normalize(),
                    );
                    let Some(hit) = accel.closest_hit(&down, f32::INFINITY) else {
                        continue;
                    };
                    let ng = if down.d.dot(hit.ng) < 0.0 { hit.ng } else { -hit.ng };
                    (spawn_origin(hit.p, hit.p_error, ng, -down.d), hit.leaving(-down.d))
                }
            };
            // From the light towards the target, or from the target to the light
            // (always, for a spawned ray).
            let (start, end) = if from == NO_PRIM && k % 2 == 0 {
                (light, o)
            } else {
                (o, light)
            };
            let (dir, length) = ((end - start).normalize(), (end - start).length());
            if length <= 0.0 {
                continue;
            }
            let ray = Ray::new(start, dir);
            let tmax = length * 1.000_001;
            let plain = accel.shadow_from(&ray, tmax, from, &mut Default::default(), stop);
            let mut own = NO_PRIM;
            let walked = accel.shadow_hinted(&ray, tmax, from, &mut own, &mut Default::default(), stop);
            assert_eq!(walked, plain, "scale {scale}, ray {k}: no hint");
            assert_eq!(own == NO_PRIM, plain, "scale {scale}, ray {k}: blocker {own}");
            let random = rng.uniform() as f64 * count as f64;
            for hint in [own, previous, random as u32, from] {
                let (mut got, mut counts) = (hint, snell::integrator::RayCounts::default());
                let answer = accel.shadow_hinted(&ray, tmax, from, &mut got, &mut counts, stop);
                assert_eq!(
                    answer, plain,
                    "scale {scale}, ray {k}: hint {hint} ({triangles} triangles)"
                );
                assert_eq!(got == NO_PRIM, plain, "scale {scale}, ray {k}: hint {hint} gave {got}");
                if hint == own && own != NO_PRIM && hint != from {
                    assert_eq!((counts.node_visits, got), (0, own), "scale {scale}, ray {k}: walked");
                }
                // The opaque scene's walk (Accel::occluded_hinted): the same answer,
                // blocker and counts.
                let (mut opaque, mut opaque_counts) = (hint, snell::integrator::RayCounts::default());
                let occluded = accel.occluded_hinted(&ray, tmax, from, &mut opaque, &mut opaque_counts);
                assert_eq!(
                    (!occluded, opaque, opaque_counts.node_visits, opaque_counts.prim_tests),
                    (answer, got, counts.node_visits, counts.prim_tests),
                    "scale {scale}, ray {k}: hint {hint}, opaque walk"
                );
            }
            if plain {
                clear += 1;
            } else {
                blocked += 1;
                previous = own;
            }
        }
        assert!(
            blocked > 1000 && clear > 1000,
            "scale {scale}: {blocked} blocked, {clear} clear"
        );
    }
}

/// The two node tests ([`snell::accel::Kernel`]): the 8-lane AVX one this machine
/// picks, when it can, and the baseline's two 4-lane halves give every walk the
/// same answer to the bit, and the same node visits and primitive tests. Soups of
/// triangles and spheres at scales from 1e-6 to 1e9; rays from random points, rays
/// from the primitives' own vertices and centres (origins on box planes), rays with
/// zero, tiny (1e-30) and negative-zero direction components, infinite and NaN
/// origins, and tmax from 0 to infinity. Closest hits are compared by their whole
/// surface point, nearest hits by primitive and distance, shadow walks by every
/// crossing they visit, in order.
#[test]
fn both_node_tests_give_the_same_bits() {
    use snell::accel::Kernel;
    use snell::stats::RayCounts;
    let best = Kernel::detect();
    if matches!(best, Kernel::Baseline) {
        eprintln!("skipped: this CPU (or SNELL_KERNEL) gives only the baseline node test");
        return;
    }
    let mut rng = SampleRng::new(29, 0, 0);
    let mut compared = 0;
    for scale in [1e-6, 1.0, 1e4, 1e9] {
        let at = DVec3::new(0.3, -0.2, 0.1) * scale;
        let (mut accel, shapes) = soup(&mut rng, 2000, scale, at);
        let mut origins: Vec<Vec3A> = (0..3000)
            .map(|_| point(&mut rng, scale * 1.4, at - DVec3::splat(scale * 0.2)).as_vec3a())
            .collect();
        for s in &shapes {
            match s {
                Shape::Triangle(v) => origins.extend(v.iter().map(|p| p.as_vec3a())),
                Shape::Sphere(c, r) => origins.extend([c.as_vec3a(), (*c + DVec3::X * *r).as_vec3a()]),
            }
        }
        origins.extend([
            Vec3A::new(f32::INFINITY, 0.5, 0.5),
            Vec3A::new(f32::NEG_INFINITY, f32::INFINITY, 0.0),
            Vec3A::splat(f32::NAN),
        ]);
        let special = [
            Vec3A::X,
            -Vec3A::Y,
            Vec3A::new(-0.0, 0.6, 0.8),
            Vec3A::new(1e-30, -1e-30, 1.0),
            Vec3A::new(0.6, 0.0, -0.8),
        ];
        // Rays grazing the scene's box: from random points at its corners and at
        // points on its edges, where a ray enters and leaves at one distance.
        let (lo, hi) = accel.bounds().unwrap();
        let mut grazing = Vec::new();
        for c in 0..8 {
            let pick = |bit: u32, a: f32, b: f32| if c & bit == 0 { a } else { b };
            let corner = Vec3A::new(pick(1, lo.x, hi.x), pick(2, lo.y, hi.y), pick(4, lo.z, hi.z));
            for _ in 0..40 {
                let o = point(&mut rng, scale * 3.0, at - DVec3::splat(scale)).as_vec3a();
                let f = rng.uniform();
                let on_edge = Vec3A::new(lo.x + (hi.x - lo.x) * f, corner.y, corner.z);
                grazing.push((o, (corner - o).normalize()));
                grazing.push((o, (on_edge - o).normalize()));
            }
        }
        for (i, &o) in origins.iter().enumerate() {
            let d = if i % 5 == 0 {
                special[(i / 5) % special.len()]
            } else {
                direction(&mut rng).as_vec3a()
            };
            let (o, d) = grazing.get(i).copied().unwrap_or((o, d));
            let ray = Ray::new(o, d);
            let tmax = match i % 4 {
                0 => f32::INFINITY,
                1 => (scale * 0.3 * rng.uniform() as f64) as f32,
                2 => 0.0,
                _ => (scale * 2.0) as f32,
            };
            let mut run = |kernel: Kernel| {
                accel.set_kernel(kernel);
                let mut counts = RayCounts::default();
                let closest = accel
                    .closest_hit_counted(&ray, tmax, &mut counts)
                    .map(|h| surface_bits(&h));
                let nearest = accel
                    .nearest(&ray, tmax, &mut counts)
                    .map(|n| (n.prim(), n.t().to_bits()));
                let mut seen = Vec::new();
                let reached = accel.shadow(&ray, tmax, &mut counts, |m, c| {
                    seen.push((m, c.t.to_bits(), c.entering));
                    Crossing::Continue
                });
                (closest, nearest, seen, reached, counts.node_visits, counts.prim_tests)
            };
            let baseline = run(Kernel::Baseline);
            let picked = run(best);
            assert_eq!(baseline, picked, "scale {scale}: ray {o} {d}, tmax {tmax}");
            compared += usize::from(baseline.0.is_some());
        }
    }
    assert!(compared > 2000, "{compared} closest hits compared");
}

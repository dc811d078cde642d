//! Watertightness: rays from inside a closed mesh, aimed exactly at its vertices and at
//! points on its edges, must all hit it.

use crate::common::icosphere;
use glam::Vec3A;
use snell::accel::Accel;
use snell::geometry::{Geometry, Ray, Transform};
use snell::sampler::SampleRng;

#[test]
fn rays_at_vertices_and_edges_of_a_closed_mesh_never_leak() {
    let mesh = icosphere(3); // 1280 triangles, 642 vertices, 1920 edges
    for (centre, scale) in [(Vec3A::ZERO, 1.0f32), (Vec3A::new(300.0, -20.0, 7.0), 50.0)] {
        let tf = Transform::new(glam::Affine3A::from_scale_rotation_translation(
            glam::Vec3::splat(scale),
            glam::Quat::from_rotation_x(0.4),
            centre.into(),
        ))
        .unwrap();
        let mut g = Geometry::default();
        g.add_mesh(&mesh, &tf, 0, false);
        let accel = Accel::build(g);
        let world: Vec<Vec3A> = mesh.positions.iter().map(|p| tf.point(*p)).collect();
        let mut edges: Vec<(u32, u32)> = mesh
            .triangles
            .iter()
            .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
            .map(|(a, b)| (a.min(b), a.max(b)))
            .collect();
        edges.sort();
        edges.dedup();
        let mut rng = SampleRng::new(42, 0, 0);
        let mut leaks = 0;
        let rays = 50_000;
        for i in 0..rays {
            let target = if i % 5 == 0 {
                world[i % world.len()]
            } else {
                let (a, b) = edges[rng_index(&mut rng, edges.len())];
                let s = rng.uniform();
                world[a as usize] * (1.0 - s) + world[b as usize] * s
            };
            // From a random point well inside.
            let o = centre + Vec3A::new(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5) * scale;
            let d = (target - o).normalize();
            if accel.closest_hit(&Ray::new(o, d), f32::INFINITY).is_none() {
                leaks += 1;
            }
        }
        assert_eq!(leaks, 0, "{leaks} of {rays} rays leaked (scale {scale})");
    }
}

fn rng_index(rng: &mut SampleRng, n: usize) -> usize {
    ((rng.uniform() * n as f32) as usize).min(n - 1)
}

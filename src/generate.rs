//! Procedural NFF scenes of any size, in the spirit of Haines' SPD generators
//! (written for snell, not ported): a sphereflake and a Sierpinski tetrahedron. The
//! scaling benchmark (docs/spd.md) renders them from about 10³ to 10⁶ primitives.

use glam::DVec3;
use std::fmt::Write;

/// Which procedural scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Generator {
    /// A mirror sphere carrying 9 spheres a third its size, recursively, over a
    /// floor: (9^(depth+1) − 1)/8 spheres.
    Sphereflake,
    /// A Sierpinski tetrahedron: 4^depth tetrahedra, 4^(depth+1) triangles.
    Tetra,
}

impl Generator {
    /// How many primitives snell builds from the scene at `depth`.
    pub fn primitives(self, depth: u32) -> u64 {
        match self {
            Generator::Sphereflake => (9u64.pow(depth + 1) - 1) / 8 + 2,
            Generator::Tetra => 4u64.pow(depth + 1),
        }
    }

    /// The scene as NFF text.
    pub fn nff(self, depth: u32) -> String {
        match self {
            Generator::Sphereflake => sphereflake(depth),
            Generator::Tetra => tetra(depth),
        }
    }
}

const HEADER_BACKGROUND: &str = "b 0.078 0.361 0.753\n";

fn view(s: &mut String, from: DVec3, at: DVec3, up: DVec3) {
    let _ = writeln!(
        s,
        "v\nfrom {} {} {}\nat {} {} {}\nup {} {} {}\nangle 45\nhither 0.01\nresolution 512 512",
        from.x, from.y, from.z, at.x, at.y, at.z, up.x, up.y, up.z
    );
}

/// Two unit vectors perpendicular to `a` and to each other.
fn frame(a: DVec3) -> (DVec3, DVec3) {
    let u = a.any_orthonormal_vector();
    (u, a.cross(u))
}

fn sphereflake(depth: u32) -> String {
    let mut s = String::from(HEADER_BACKGROUND);
    view(&mut s, DVec3::new(2.1, 1.3, 1.7), DVec3::ZERO, DVec3::Z);
    s.push_str("l 4 3 2\nl 1 -4 4\nl -3 1 5\n");
    s.push_str("f 1 0.75 0.33 0.8 0 100000 0 1\np 4\n12 12 -0.5\n-12 12 -0.5\n-12 -12 -0.5\n12 -12 -0.5\n");
    s.push_str("f 1 0.9 0.7 0.5 0.5 3.0827 0 1\n");
    flake(&mut s, DVec3::ZERO, 0.5, DVec3::Z, depth);
    s
}

/// One sphere and, below `depth` 0, its nine children: six around its equator
/// (seen along `axis`, the direction from its parent) and three around its pole.
fn flake(s: &mut String, c: DVec3, r: f64, axis: DVec3, depth: u32) {
    let _ = writeln!(s, "s {} {} {} {}", c.x as f32, c.y as f32, c.z as f32, r as f32);
    if depth == 0 {
        return;
    }
    let (u, w) = frame(axis);
    let child_r = r / 3.0;
    let ring = |elevation: f64, azimuth: f64| {
        let (se, ce) = elevation.to_radians().sin_cos();
        let (sa, ca) = azimuth.to_radians().sin_cos();
        (u * ca + w * sa) * ce + axis * se
    };
    let dirs = (0..6)
        .map(|k| ring(0.0, 60.0 * k as f64))
        .chain((0..3).map(|k| ring(60.0, 30.0 + 120.0 * k as f64)));
    for d in dirs {
        flake(s, c + d * (r + child_r), child_r, d, depth - 1);
    }
}

fn tetra(depth: u32) -> String {
    let mut s = String::from(HEADER_BACKGROUND);
    view(
        &mut s,
        DVec3::new(1.02285, -3.17715, -2.17451),
        DVec3::new(-0.004103, -0.004103, 0.216539),
        DVec3::new(-0.816497, -0.816497, 0.816497),
    );
    s.push_str("l 2 -18 -5\nf 1 0.2 0.2 1 0 100000 0 0\n");
    let corners = [
        DVec3::new(1.0, 1.0, 1.0),
        DVec3::new(-1.0, -1.0, 1.0),
        DVec3::new(-1.0, 1.0, -1.0),
        DVec3::new(1.0, -1.0, -1.0),
    ];
    sierpinski(&mut s, corners, depth);
    s
}

fn sierpinski(s: &mut String, v: [DVec3; 4], depth: u32) {
    if depth == 0 {
        // The four faces, each wound counter-clockwise seen from outside.
        let centre = (v[0] + v[1] + v[2] + v[3]) / 4.0;
        for [a, b, c] in [[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]] {
            let (a, mut b, mut c) = (v[a], v[b], v[c]);
            if (b - a).cross(c - a).dot(a - centre) < 0.0 {
                std::mem::swap(&mut b, &mut c);
            }
            let _ = writeln!(
                s,
                "p 3\n{} {} {}\n{} {} {}\n{} {} {}",
                a.x, a.y, a.z, b.x, b.y, b.z, c.x, c.y, c.z
            );
        }
        return;
    }
    for i in 0..4 {
        let sub = std::array::from_fn(|j| (v[i] + v[j]) * 0.5);
        sierpinski(s, sub, depth - 1);
    }
}

//! Procedural NFF scenes of any size, in the spirit of Haines' SPD generators
//! (written for snell, not ported): a sphereflake and a Sierpinski tetrahedron, which
//! the scaling benchmark (docs/spd.md) renders from about 10³ to 10⁶ primitives; and
//! the six SPD databases that ../shared does not carry (rings, gears, lattice,
//! shells, jacks and sombrero), built to the scene descriptions of the SPD's
//! `rings.c`, `gears.c`, `lattice.c`, `shells.c`, `jacks.c` and `sombrero.c` (the
//! view, lights, materials and geometry those programs define, written as their NFF
//! output writes them; data/README.md names the source).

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
    /// SPD rings: a pyramid of objects, each six pentagonal rings of cylinders and
    /// spheres through the edge midpoints of a dodecahedron, before a wall; size
    /// factor n gives 5n(n+1)(2n+1) cylinders and as many spheres (n = 7: 4,200).
    Rings,
    /// SPD gears: n³ gears of 36 teeth, each two concave 144-sided faces and 144
    /// rectangles, some of them glass, on a reflective floor (n = 4: 64 gears).
    Gears,
    /// SPD lattice: a cube of (n+1)³ shiny spheres, each joined to its neighbours
    /// along the axes by matte cylinders, 3n(n+1)² of them; six lights (n = 12:
    /// 2,197 spheres and 6,084 cylinders).
    Lattice,
    /// SPD shells: Pickover's sea shell, about 180·2ⁿ overlapping spheres along a
    /// logarithmic spiral, from 16.9 down to 0.0035 in radius (n = 5: 5,761).
    Shells,
    /// SPD jacks: a jack (three cylinders and six spheres) with a half-size jack in
    /// each of its octants, recursively: (8ⁿ − 1)/7 jacks (n = 1: one).
    Jacks,
    /// SPD sombrero: the height field cos(2πr)·e^(−r) on a w × w grid, w = 32·2ⁿ⁻¹,
    /// as 2(w − 1)² triangles (n = 1: 1,922).
    Sombrero,
}

impl Generator {
    /// How many primitives snell builds from the scene at `depth`.
    pub fn primitives(self, depth: u32) -> u64 {
        let n = u64::from(depth);
        match self {
            Generator::Sphereflake => (9u64.pow(depth + 1) - 1) / 8 + 2,
            Generator::Tetra => 4u64.pow(depth + 1),
            // Cylinders and spheres, and the wall's two triangles.
            Generator::Rings => 2 * 5 * n * (n + 1) * (2 * n + 1) + 2,
            // Per gear: 144 rectangles of two triangles and two 144-gons of 142; the
            // floor's two.
            Generator::Gears => n.pow(3) * (2 * 144 + 2 * 142) + 2,
            Generator::Lattice => (n + 1).pow(3) + 3 * n * (n + 1).pow(2),
            Generator::Shells => {
                let (_, first, last) = shell_steps(depth);
                (last - first + 1) as u64
            }
            Generator::Jacks => 9 * (8u64.pow(depth) - 1) / 7,
            Generator::Sombrero => {
                let w = sombrero_width(depth);
                2 * (w - 1) * (w - 1)
            }
        }
    }

    /// The depth (the SPD's size factor for rings and gears) of the database as
    /// Haines published it.
    pub fn default_depth(self) -> u32 {
        match self {
            Generator::Sphereflake => 4,
            Generator::Tetra => 6,
            Generator::Rings => 7,
            Generator::Gears => 4,
            Generator::Lattice => 12,
            Generator::Shells => 5,
            Generator::Jacks => 1,
            Generator::Sombrero => 1,
        }
    }

    /// The least depth that makes a scene: the SPD's size factors start at 1.
    pub fn min_depth(self) -> u32 {
        match self {
            Generator::Sphereflake | Generator::Tetra => 0,
            _ => 1,
        }
    }

    /// The deepest `snell generate` writes: about a million primitives or more.
    pub fn max_depth(self) -> u32 {
        match self {
            Generator::Sphereflake => 7,
            Generator::Tetra => 10,
            Generator::Rings => 40,
            Generator::Gears => 16,
            Generator::Lattice => 60,
            Generator::Shells => 12,
            Generator::Jacks => 7,
            Generator::Sombrero => 6,
        }
    }

    /// The scene as NFF text.
    pub fn nff(self, depth: u32) -> String {
        match self {
            Generator::Sphereflake => sphereflake(depth),
            Generator::Tetra => tetra(depth),
            Generator::Rings => rings(depth),
            Generator::Gears => gears(depth),
            Generator::Lattice => lattice(depth),
            Generator::Shells => shells(depth),
            Generator::Jacks => jacks(depth),
            Generator::Sombrero => sombrero(depth),
        }
    }
}

const HEADER_BACKGROUND: &str = "b 0.078 0.361 0.753\n";

fn view(s: &mut String, from: DVec3, at: DVec3, up: DVec3) {
    view_hither(s, from, at, up, 0.01);
}

fn view_hither(s: &mut String, from: DVec3, at: DVec3, up: DVec3, hither: f64) {
    view_as(s, [from, at, up], 45.0, hither, 512);
}

/// The view as `lib_output_viewpoint` writes it in NFF: from, at and up, the field of
/// view in degrees, hither, and a square resolution.
fn view_as(s: &mut String, [from, at, up]: [DVec3; 3], angle: f64, hither: f64, resolution: u32) {
    let _ = writeln!(
        s,
        "v\nfrom {} {} {}\nat {} {} {}\nup {} {} {}\nangle {angle}\nhither {hither}\nresolution {resolution} {resolution}",
        from.x, from.y, from.z, at.x, at.y, at.z, up.x, up.y, up.z
    );
}

/// The Phong exponent of the SPD's materials, whose highlights fall to half at 37°
/// from the mirror direction: ln ½ / ln cos 37°.
fn spd_phong() -> f64 {
    phong_at(37.0)
}

/// The Phong exponent whose highlight falls to half at `degrees` from the mirror
/// direction, as the SPD's `lib_output_color` computes it (100000 for 0°).
fn phong_at(degrees: f64) -> f64 {
    if degrees <= 0.0 {
        100000.0
    } else {
        0.5f64.ln() / degrees.to_radians().cos().ln()
    }
}

/// An NFF fill line: colour, K_D, K_S, Phong exponent, T, index of refraction.
fn fill(s: &mut String, rgb: [f64; 3], kd: f64, ks: f64, phong: f64, t: f64, ior: f64) {
    let _ = writeln!(s, "f {} {} {} {kd} {ks} {phong} {t} {ior}", rgb[0], rgb[1], rgb[2]);
}

fn polygon(s: &mut String, points: &[DVec3]) {
    let _ = writeln!(s, "p {}", points.len());
    for p in points {
        let _ = writeln!(s, "{} {} {}", p.x, p.y, p.z);
    }
}

/// `p` turned by `angle` about the z axis, counter-clockwise seen from +z.
fn about_z(p: DVec3, angle: f64) -> DVec3 {
    let (sin, cos) = angle.sin_cos();
    DVec3::new(p.x * cos - p.y * sin, p.x * sin + p.y * cos, p.z)
}

/// `p` turned by `angle` about the x axis, counter-clockwise seen from +x.
fn about_x(p: DVec3, angle: f64) -> DVec3 {
    let (sin, cos) = angle.sin_cos();
    DVec3::new(p.x, p.y * cos - p.z * sin, p.y * sin + p.z * cos)
}

/// Rings' object: the 30 points, five per ring, where its six pentagonal rings
/// meet; the first ring lies in the xy plane, and each other is it tipped about x by
/// the dihedral angle of a dodecahedron's faces, then turned about z by an odd
/// tenth of a turn. Scaled so that rings of tubes of radius `tube` fit in the unit
/// sphere.
fn ring_points(tube: f64) -> [DVec3; 30] {
    use std::f64::consts::PI;
    let scale = 1.0 / (1.0 + tube);
    let first: [DVec3; 5] = std::array::from_fn(|k| {
        let a = k as f64 * 2.0 * PI / 5.0;
        DVec3::new(a.cos(), a.sin(), 0.0) * scale
    });
    let dihedral = 2.0 * ((PI / 3.0).cos() / (PI / 5.0).sin()).acos();
    std::array::from_fn(|i| {
        let (ring, k) = (i / 5, i % 5);
        if ring == 0 {
            first[k]
        } else {
            let turn = PI * (2.0 * (ring - 1) as f64 + 1.0) / 5.0;
            about_z(about_x(first[k], dihedral), turn)
        }
    })
}

fn rings(size: u32) -> String {
    use std::f64::consts::PI;
    let tube = 0.07412;
    let spread = 1.0 / (PI / 8.0).sin();
    let mut s = String::from(HEADER_BACKGROUND);
    let from = DVec3::new(-1.0, -spread, 0.5);
    view_hither(&mut s, from, from + DVec3::Y, DVec3::Z, 1.0);
    for l in [[3.0, -spread, 3.0], [-4.0, -spread, 1.0], [2.0, -spread, -4.0]] {
        let _ = writeln!(s, "l {} {} {}", l[0], l[1], l[2]);
    }
    // The white wall behind the pyramid, spanning the 45° view and 1% more.
    fill(&mut s, [1.0; 3], 1.0, 0.0, 100000.0, 0.0, 0.0);
    let wall_y = spread * (size as f64 + 1.0);
    let half = 1.01 * (wall_y - from.y) * (PI / 8.0).tan();
    let corner = |x: f64, z: f64| DVec3::new(from.x + x * half, wall_y, from.z + z * half);
    polygon(
        &mut s,
        &[
            corner(1.0, 1.0),
            corner(-1.0, 1.0),
            corner(-1.0, -1.0),
            corner(1.0, -1.0),
        ],
    );
    let colours = [
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 1.0, 1.0],
        [1.0, 0.0, 1.0],
        [1.0, 1.0, 0.0],
    ];
    let points = ring_points(tube);
    for layer in 0..size {
        for iz in 0..=layer {
            for ix in 0..=layer {
                let offset = DVec3::new(
                    (2 * ix) as f64 - layer as f64,
                    spread * (layer + 1) as f64,
                    (2 * iz) as f64 - layer as f64,
                );
                for (i, p) in points.iter().enumerate() {
                    let previous = if i % 5 == 0 {
                        fill(&mut s, colours[i / 5], 0.5, 0.2, spd_phong(), 0.0, 0.0);
                        i + 4
                    } else {
                        i - 1
                    };
                    let (a, b) = (*p + offset, points[previous] + offset);
                    cylinder(&mut s, a, b, tube);
                    sphere(&mut s, a, tube);
                }
            }
        }
    }
    s
}

/// One gear face's 144 points: four per tooth, two on the rim and two at the root.
/// `tooth` is the angle per tooth, negative for the bottom face (wound the other way).
fn gear_face(centre: DVec3, start: f64, tooth: f64, rim: DVec3, root: DVec3) -> Vec<DVec3> {
    (0..GEAR_TEETH)
        .flat_map(|k| {
            let a = start + k as f64 * tooth;
            [
                about_z(rim, a - 0.19 * tooth),
                about_z(rim, a + 0.19 * tooth),
                about_z(root, a + 0.3 * tooth),
                about_z(root, a + 0.7 * tooth),
            ]
        })
        .map(|p| p + centre)
        .collect()
}

const GEAR_TEETH: usize = 36;

fn gears(size: u32) -> String {
    use std::f64::consts::PI;
    let n = size.max(1) as f64;
    let mut s = String::from(HEADER_BACKGROUND);
    view_hither(&mut s, DVec3::new(-1.1, -2.1, 2.6), DVec3::ZERO, DVec3::Z, 1.0);
    for l in [
        [2.0, 4.0, 4.0],
        [-2.0, 4.0, 3.0],
        [2.0, -2.5, 2.5],
        [-1.0, -4.0, 2.0],
        [-1.111, -2.121, 2.626],
    ] {
        let _ = writeln!(s, "l {} {} {}", l[0], l[1], l[2]);
    }
    // The floor, off-white and reflective.
    fill(&mut s, [1.0, 0.85, 0.7], 0.3, 0.6, spd_phong(), 0.0, 0.0);
    polygon(
        &mut s,
        &[
            DVec3::new(2.0, 2.0, 0.0),
            DVec3::new(-2.0, 2.0, 0.0),
            DVec3::new(-2.0, -2.0, 0.0),
            DVec3::new(2.0, -2.0, 0.0),
        ],
    );
    // Gears meshing edge to edge: the teeth take the outer tenth of the radius.
    let edge = 0.1;
    let radius = 1.0 / (n - (n - 1.0) * edge / 2.0);
    let first = DVec3::new(-1.0 + radius, -1.0 + radius, 1.0);
    let step = DVec3::new(radius * (2.0 - edge), radius * (2.0 - edge), -1.0 / n);
    let thickness = (0.1f64).min(1.0 / (2.0 * n));
    let frac = |x: f64| x - x.trunc();
    for iz in 0..size {
        for iy in 0..size {
            for ix in 0..size {
                let centre = first + step * DVec3::new(ix as f64, iy as f64, iz as f64);
                let c = [
                    0.01 + frac((ix * 3 + iy * 2 + iz + 1) as f64 * 5.0 / 7.0),
                    0.01 + frac((iy * 3 + iz * 2 + ix + 1) as f64 * 3.0 / 7.0),
                    0.01 + frac((iz * 3 + ix * 2 + iy + 1) as f64 * 2.0 / 7.0),
                ];
                let m = c[0].max(c[1]).max(c[2]);
                let c = c.map(|v| v / m);
                if (ix * 4 + iy * 2 + iz) % 5 == 0 {
                    fill(&mut s, c, 0.2, 0.0, 100000.0, 0.8, 1.1);
                } else {
                    fill(&mut s, c, 1.0, 0.0, 100000.0, 0.0, 0.0);
                }
                let start = PI * ((ix + iy + iz) % 2) as f64 / GEAR_TEETH as f64;
                let tooth = 2.0 * PI / GEAR_TEETH as f64;
                let (rim, root) = (0.995 * radius, (1.0 - edge) * radius);
                let top = gear_face(centre, start, tooth, DVec3::X * rim, DVec3::X * root);
                polygon(&mut s, &top);
                let down = DVec3::Z * thickness;
                for i in 0..top.len() {
                    let next = top[(i + 1) % top.len()];
                    polygon(&mut s, &[top[i], top[i] - down, next - down, next]);
                }
                let bottom = gear_face(
                    centre,
                    start,
                    -tooth,
                    DVec3::new(rim, 0.0, -thickness),
                    DVec3::new(root, 0.0, -thickness),
                );
                polygon(&mut s, &bottom);
            }
        }
    }
    s
}

fn cylinder(s: &mut String, a: DVec3, b: DVec3, r: f64) {
    let _ = writeln!(s, "c\n{} {} {} {r}\n{} {} {} {r}", a.x, a.y, a.z, b.x, b.y, b.z);
}

fn sphere(s: &mut String, c: DVec3, r: f64) {
    let _ = writeln!(s, "s {} {} {} {r}", c.x, c.y, c.z);
}

fn lattice(size: u32) -> String {
    let n = size.max(1) as f64;
    let step = 1.0 / n;
    // Sphere and tube radii, and how far inside each sphere a tube starts.
    let (ball, tube) = (0.25 / n, 0.0625 / n);
    let inset = ball * (1.0 - (0.0625f64 / 0.25).sqrt()) * 0.99;
    let mut s = String::from(HEADER_BACKGROUND);
    let mid = ((size >> 1) as f64 + 0.5) * step;
    let from = DVec3::new(mid, 1.0, 1.0 - 1.0 / (2.0 * n));
    let at = DVec3::new(mid, -1.0, -1.0 - 1.0 / (2.0 * n));
    view_as(&mut s, [from, at, DVec3::new(0.2, 1.0, 0.0)], 60.0, 0.0, 512);
    for l in [
        [2.0, 0.5, 0.5],
        [-1.0, 0.5, 0.5],
        [0.5, 2.0, 0.5],
        [0.5, -1.0, 0.5],
        [0.5, 0.5, 2.0],
        [0.5, 0.5, -1.0],
    ] {
        let _ = writeln!(s, "l {} {} {}", l[0], l[1], l[2]);
    }
    // The spheres white and shiny, the tubes along x, y and z red, green and blue.
    let mut last = None;
    let mut material = |s: &mut String, which: usize| {
        if last != Some(which) {
            last = Some(which);
            match which {
                0 => fill(s, [0.9; 3], 0.5, 0.5, phong_at(37.0), 0.0, 0.0),
                axis => {
                    let mut rgb = [0.1; 3];
                    rgb[axis - 1] = 0.9;
                    fill(s, rgb, 0.99, 0.0, phong_at(0.0), 0.0, 0.0);
                }
            }
        }
    };
    for x in 0..=size {
        for y in 0..=size {
            for z in 0..=size {
                let c = DVec3::new(x as f64, y as f64, z as f64) * step;
                material(&mut s, 0);
                sphere(&mut s, c, ball);
                for (axis, k) in [x, y, z].into_iter().enumerate() {
                    if k != size {
                        let d = DVec3::AXES[axis];
                        material(&mut s, axis + 1);
                        cylinder(&mut s, c + d * inset, c + d * (step - inset), tube);
                    }
                }
            }
        }
    }
    s
}

/// The steps of the shell's spiral at size `n`, s = ⌊180·2ⁿ⌋, and its first and last
/// step: the SPD's −⌊2s/3⌋ to ⌊s/3⌋.
fn shell_steps(n: u32) -> (i64, i64, i64) {
    let steps = (180.0 * 2f64.powi(n as i32)) as i64;
    (steps, -steps * 2 / 3, steps / 3)
}

fn shells(size: u32) -> String {
    use std::f64::consts::PI;
    let mut s = String::from(HEADER_BACKGROUND);
    let view = [DVec3::new(-6.0, -60.0, 35.0), DVec3::new(0.0, 8.0, -15.0), DVec3::Z];
    view_as(&mut s, view, 45.0, 0.5, 512);
    s.push_str("l -100 -100 100\n");
    fill(&mut s, [1.0, 0.8, 0.4], 0.8, 0.2, phong_at(10.0), 0.0, 1.0);
    // Pickover's shell with the SPD's constants: r = k·e^(a·θ), z = β·r, and the
    // sphere's radius r/γ, for k = 1, a = 0.15, β = −2, γ = 1.
    let (steps, first, last) = shell_steps(size);
    for i in first..=last {
        let angle = 3.0 * 6.0 * PI * i as f64 / steps as f64;
        let r = (0.15 * angle).exp();
        let (sin, cos) = angle.sin_cos();
        sphere(&mut s, DVec3::new(r * sin, r * cos, -2.0 * r), r);
    }
    s
}

/// The jacks, turned as `jacks.c` turns them: 20° about y and then 30° about x,
/// both clockwise seen from the axis.
fn jacks(size: u32) -> String {
    let mut s = String::from("b 0.2 0.05 0.2\n");
    view_as(
        &mut s,
        [DVec3::new(0.0, 0.0, -8.0), DVec3::ZERO, DVec3::Y],
        25.0,
        0.001,
        256,
    );
    s.push_str("l -10 3 -20\n");
    fill(&mut s, [0.737, 0.561, 0.561], 0.7, 0.7, phong_at(20.0), 0.0, 1.0);
    let turn = glam::DMat3::from_rotation_x(-30f64.to_radians()) * glam::DMat3::from_rotation_y(-20f64.to_radians());
    jack(&mut s, &turn, DVec3::ZERO, 1.0, 1, size.max(1));
    s
}

/// One jack at `offset`, `scale` times the first's size, and below `max` a jack
/// half its size in each octant: cylinders along the axes from −1 to 1 of radius
/// 0.1 and spheres of radius 0.2 at their ends, all scaled by 0.75 so that no two
/// jacks touch.
fn jack(s: &mut String, turn: &glam::DMat3, offset: DVec3, scale: f64, depth: u32, max: u32) {
    let place = |p: DVec3| *turn * (offset + p * scale * 0.75);
    let size = scale * 0.75;
    for d in DVec3::AXES {
        cylinder(s, place(-d), place(d), 0.1 * size);
    }
    for d in DVec3::AXES.into_iter().chain(DVec3::AXES.map(|d| -d)) {
        sphere(s, place(d), 0.2 * size);
    }
    if depth < max {
        for i in [-0.5, 0.5] {
            for j in [-0.5, 0.5] {
                for k in [-0.5, 0.5] {
                    let child = offset + DVec3::new(i, j, k) * scale;
                    jack(s, turn, child, scale * 0.5, depth + 1, max);
                }
            }
        }
    }
}

/// The sombrero's grid: 32·2ⁿ⁻¹ points a side.
fn sombrero_width(n: u32) -> u64 {
    32 << (n.max(1) - 1)
}

fn sombrero(size: u32) -> String {
    let w = sombrero_width(size) as usize;
    let mut s = String::from(HEADER_BACKGROUND);
    view_as(
        &mut s,
        [DVec3::new(0.0, 5.0, -8.0), DVec3::ZERO, DVec3::Z],
        40.0,
        0.01,
        512,
    );
    s.push_str("l 10 10 -10\n");
    fill(&mut s, [1.0, 0.1, 0.1], 0.8, 0.0, phong_at(40.0), 0.0, 1.0);
    // The SPD samples the function at steps of 8/w over [−4, 4), keeps each height
    // in f32, and places the samples at steps of 8/(w − 1) over [−4, 4] in x and z,
    // at y = −3 + height.
    let mut height = vec![vec![0.0f32; w]; w];
    let step = 8.0 / w as f64;
    let mut y = -4.0f64;
    for row in height.iter_mut() {
        let mut x = -4.0f64;
        for h in row.iter_mut() {
            let r = (x * x + y * y).sqrt();
            // sombrero.c's own π, 3.14159265358: near the zeros of the cosine the
            // heights differ from those of the true π by about 10⁻¹².
            #[allow(clippy::approx_constant)]
            let two_pi = 2.0 * 3.14159265358;
            *h = (3.0 * (two_pi * r).cos() * (-r).exp() / 3.0) as f32;
            x += step;
        }
        y += step;
    }
    let spacing = 8.0 / (w - 1) as f64;
    let point = |i: usize, j: usize| {
        DVec3::new(
            -4.0 + j as f64 * spacing,
            -3.0 + f64::from(height[i][j]),
            -4.0 + i as f64 * spacing,
        )
    };
    for i in 0..w - 1 {
        for j in 0..w - 1 {
            let (a, b, c, d) = (point(i, j), point(i + 1, j + 1), point(i, j + 1), point(i + 1, j));
            polygon(&mut s, &[a, b, c]);
            polygon(&mut s, &[a, d, b]);
        }
    }
    s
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

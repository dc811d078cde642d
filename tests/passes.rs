//! The EXR's data passes against analytic scenes, Cryptomatte coverage against the
//! analytic silhouettes, crops that merge bit-identical to the whole render, and bad
//! merges refused.

use crate::common::{scene, settings, snell_bin};
use snell::film::{Aov, Film, Filter, Layers, Pass};
use snell::options::RenderOptions;
use snell::render::{FilmOptions, render_film};
use std::path::Path;
use std::process::Command;

/// Two diffuse spheres whose silhouettes do not overlap, a point light, black
/// background. Camera at +z looking down −z: right is +x, up is +y.
const TWO_SPHERES: &str = include_str!("data/passes/two_spheres.toml");

const SPHERES: [([f64; 3], f64); 2] = [([-0.8, 0.0, 0.0], 0.6), ([0.9, 0.2, -0.5], 0.5)];
const W: u32 = 48;
const H: u32 = 36;

/// The camera's ray through image point (x, y), in f64 (the model of
/// src/scene/camera.rs: unit direction forward + sx·right + sy·up).
fn ray(x: f64, y: f64) -> [f64; 3] {
    let tan_half = (20f64).to_radians().tan();
    let aspect = W as f64 / H as f64;
    let sx = (2.0 * x / W as f64 - 1.0) * tan_half * aspect;
    let sy = (1.0 - 2.0 * y / H as f64) * tan_half;
    let n = (sx * sx + sy * sy + 1.0).sqrt();
    [sx / n, sy / n, -1.0 / n]
}

/// The nearest sphere along the camera ray through (x, y) and its distance.
fn first_hit(x: f64, y: f64) -> Option<(usize, f64)> {
    let d = ray(x, y);
    let o = [0.0, 0.0, 5.0];
    let mut best: Option<(usize, f64)> = None;
    for (k, (c, r)) in SPHERES.iter().enumerate() {
        let oc = [o[0] - c[0], o[1] - c[1], o[2] - c[2]];
        let b = oc[0] * d[0] + oc[1] * d[1] + oc[2] * d[2];
        let cc = oc[0] * oc[0] + oc[1] * oc[1] + oc[2] * oc[2] - r * r;
        let disc = b * b - cc;
        if disc >= 0.0 {
            let t = -b - disc.sqrt();
            if t > 0.0 && best.is_none_or(|(_, bt)| t < bt) {
                best = Some((k, t));
            }
        }
    }
    best
}

fn render_passes(scene_text: &str, spp: u32, layers: Layers, filter: Filter) -> Film {
    let s = scene(scene_text);
    let set = settings(
        &s,
        RenderOptions {
            spp: Some(spp),
            filter: Some(filter),
            ..Default::default()
        },
    );
    let options = FilmOptions {
        layers,
        ..Default::default()
    };
    render_film(&s, &set, &options, &|| {}, &|| false).unwrap().film
}

fn pass(film: &Film, p: Pass) -> &[f32] {
    &film.passes.iter().find(|(q, _)| *q == p).expect("pass present").1
}

/// Depth, position, both normals, ids, coverage and albedo, pixel by pixel, against
/// the two analytic spheres: in a pixel whose corners all see one sphere (so does the
/// whole pixel: a sphere's silhouette is convex) each pass lies within the range the
/// analytic value takes over the pixel; in a pixel no point of a 17×17 grid sees,
/// the passes are empty.
#[test]
fn surface_passes_match_the_analytic_spheres() {
    let layers = Layers {
        aovs: Aov::ALL.to_vec(),
        ..Default::default()
    };
    let film = render_passes(TWO_SPHERES, 16, layers, Filter::Box);
    let (z, p, n, ng) = (
        pass(&film, Pass::Z),
        pass(&film, Pass::P),
        pass(&film, Pass::N),
        pass(&film, Pass::Ng),
    );
    let (oid, mid, cov, albedo) = (
        pass(&film, Pass::ObjectId),
        pass(&film, Pass::MaterialId),
        pass(&film, Pass::Coverage),
        pass(&film, Pass::AlbedoXyz),
    );
    let (mut inside, mut outside) = (0, 0);
    for py in 0..H {
        for px in 0..W {
            let i = (py * W + px) as usize;
            let grid = |k: usize| -> Vec<(f64, f64)> {
                (0..k * k)
                    .map(|j| {
                        let (a, b) = ((j % k) as f64 / (k - 1) as f64, (j / k) as f64 / (k - 1) as f64);
                        (px as f64 + a, py as f64 + b)
                    })
                    .collect()
            };
            let corners: Vec<_> = grid(2).iter().map(|&(x, y)| first_hit(x, y)).collect();
            if let Some(Some((k, _))) = corners.first()
                && corners.iter().all(|c| c.is_some_and(|(j, _)| j == *k))
            {
                inside += 1;
                let (c, r) = SPHERES[*k];
                let pts: Vec<[f64; 10]> = grid(9)
                    .iter()
                    .map(|&(x, y)| {
                        let (_, t) = first_hit(x, y).unwrap();
                        let d = ray(x, y);
                        let q = [d[0] * t, d[1] * t, 5.0 + d[2] * t];
                        let nn = [(q[0] - c[0]) / r, (q[1] - c[1]) / r, (q[2] - c[2]) / r];
                        [t, q[0], q[1], q[2], nn[0], nn[1], nn[2], 0.0, 0.0, 0.0]
                    })
                    .collect();
                let within = |v: f32, j: usize, what: &str| {
                    let lo = pts.iter().map(|q| q[j]).fold(f64::INFINITY, f64::min);
                    let hi = pts.iter().map(|q| q[j]).fold(f64::NEG_INFINITY, f64::max);
                    let tol = 1e-5 * (1.0 + lo.abs().max(hi.abs())) + (hi - lo) * 0.05;
                    assert!(
                        (v as f64) >= lo - tol && (v as f64) <= hi + tol,
                        "pixel ({px}, {py}) {what} = {v}, analytic range [{lo}, {hi}]"
                    );
                };
                within(z[i], 0, "Z");
                for a in 0..3 {
                    within(p[3 * i + a], 1 + a, "P");
                    within(n[3 * i + a], 4 + a, "N");
                    within(ng[3 * i + a], 4 + a, "Ng");
                }
                assert_eq!(oid[i], *k as f32 + 1.0, "pixel ({px}, {py}) objectId");
                assert_eq!(mid[i], *k as f32 + 1.0, "pixel ({px}, {py}) materialId");
                assert_eq!(cov[i], 1.0);
                assert_eq!(film.coverage[i], 1.0);
                // Albedo under D65, as XYZ: the grey's is 0.5 × D65's white, the
                // red's the XYZ of linear sRGB (0.8, 0.1, 0.1).
                let want = if *k == 0 {
                    [0.5 * 0.95047, 0.5, 0.5 * 1.08883]
                } else {
                    let m = [
                        [0.4124, 0.3576, 0.1805],
                        [0.2126, 0.7152, 0.0722],
                        [0.0193, 0.1192, 0.9505],
                    ];
                    let rgb = [0.8, 0.1, 0.1];
                    std::array::from_fn(|row| (0..3).map(|c| m[row][c] * rgb[c]).sum())
                };
                for a in 0..3 {
                    assert!(
                        (albedo[3 * i + a] as f64 - want[a]).abs() < 3e-3,
                        "pixel ({px}, {py}) albedo {:?} against {want:?}",
                        &albedo[3 * i..3 * i + 3]
                    );
                }
            } else if grid(17).iter().all(|&(x, y)| first_hit(x, y).is_none()) {
                outside += 1;
                assert_eq!(z[i], f32::INFINITY, "pixel ({px}, {py})");
                assert_eq!(&p[3 * i..3 * i + 3], &[0.0; 3]);
                assert_eq!(oid[i], 0.0);
                assert_eq!(mid[i], 0.0);
                assert_eq!(cov[i], 0.0);
            }
        }
    }
    assert!(inside > 100 && outside > 800, "{inside} inside, {outside} outside");
}

/// The projected area of a sphere, as a fraction of the image: the cone of half
/// angle α = asin(r/d) around a direction θ off the axis meets the image plane
/// (z = 1 in camera space) in an ellipse of semi-axes sin α cos α / (cos²θ − sin²α)
/// and sin α / √(cos²θ − sin²α).
fn silhouette_fraction(c: [f64; 3], r: f64) -> f64 {
    let v = [c[0], c[1], c[2] - 5.0];
    let d = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let (sa, ca) = ((r / d).asin().sin(), (r / d).asin().cos());
    let cos_t = -v[2] / d;
    let q = cos_t * cos_t - sa * sa;
    let area = std::f64::consts::PI * (sa * ca / q) * (sa / q.sqrt());
    let tan_half = (20f64).to_radians().tan();
    let image = (2.0 * tan_half * W as f64 / H as f64) * (2.0 * tan_half);
    area / image
}

/// Cryptomatte: each object's matte, summed over the image, is its analytic
/// silhouette's share of the image to 1e-3; in every pixel the ranks' coverages add
/// up to the coverage pass; the manifest holds the names (one given, one default).
#[test]
fn cryptomatte_coverage_matches_the_silhouettes() {
    let layers = Layers {
        aovs: vec![Aov::Coverage],
        cryptomatte: true,
        ..Default::default()
    };
    let film = render_passes(TWO_SPHERES, 64, layers, Filter::Box);
    let cov = pass(&film, Pass::Coverage);
    let mut totals = [0.0f64; 2];
    for (i, ranks) in film.ids[0].iter().enumerate() {
        let sum: f32 = ranks.iter().map(|(_, c)| c).sum();
        assert!(
            (sum - cov[i]).abs() < 1e-6,
            "pixel {i}: ranks {ranks:?}, coverage {}",
            cov[i]
        );
        for (id, c) in ranks {
            totals[*id as usize] += *c as f64;
        }
    }
    for (k, (c, r)) in SPHERES.iter().enumerate() {
        let share = totals[k] / (W * H) as f64;
        let want = silhouette_fraction(*c, *r);
        assert!((share - want).abs() < 1e-3, "object {k}: {share} against {want}");
    }
    let s = scene(TWO_SPHERES);
    assert_eq!(s.objects, ["left ball", "sphere1"]);
    let manifest = snell::output::cryptomatte::manifest(&s.objects);
    let parsed: serde_json::Value = serde_json::from_str(&manifest).unwrap();
    assert_eq!(
        parsed["left ball"],
        format!("{:08x}", snell::output::cryptomatte::hash("left ball"))
    );
    assert_eq!(parsed.as_object().unwrap().len(), 2);
}

/// A mirror and a clear glass ball under a bright sky, no lights and no ambient: the
/// local terms are zero, so the beauty is exactly K_S I_R on the mirror and K_T I_T
/// on the glass, and the reflect and refract passes must say so pixel by pixel.
#[test]
fn reflect_and_refract_passes_are_the_recursion_terms() {
    let text = r#"
background = { rgb = [0.3, 0.5, 0.9] }
[camera]
position = [0, 0, 5]
look_at = [0, 0, 0]
fov = 40
resolution = [48, 36]
[materials.mirror]
specular = 0.9
exponent = 1000
[materials.glass]
transmission = 1
ior = 1.5
[materials.floor]
diffuse = 0.5
emission = { rgb = [0.2, 0.2, 0.1] }
[[shapes]]
type = "sphere"
center = [-0.8, 0, 0]
radius = 0.6
material = "mirror"
[[shapes]]
type = "sphere"
center = [0.9, 0.2, -0.5]
radius = 0.5
material = "glass"
[[shapes]]
type = "quad"
vertices = [[-20, -1, 20], [20, -1, 20], [20, -1, -20], [-20, -1, -20]]
material = "floor"
"#;
    let layers = Layers {
        aovs: vec![Aov::Reflect, Aov::Refract, Aov::ObjectId],
        cryptomatte: true,
        ..Default::default()
    };
    let film = render_passes(text, 4, layers, Filter::Box);
    let (refl, refr, oid) = (
        pass(&film, Pass::ReflectXyz),
        pass(&film, Pass::RefractXyz),
        pass(&film, Pass::ObjectId),
    );
    let mut checked = [0, 0];
    for i in 0..film.xyz.len() {
        let beauty = film.xyz[i];
        // Only pixels wholly on one ball (its Cryptomatte share is 1)
        let whole = film.ids[0][i].first().is_some_and(|(_, c)| *c == 1.0);
        let (want, other) = match oid[i] as u32 {
            1 if whole => (refl, refr),
            2 if whole => (refr, refl),
            _ => continue,
        };
        checked[oid[i] as usize - 1] += 1;
        for a in 0..3 {
            let tol = 1e-5 * beauty[a].abs().max(1e-3);
            assert!(
                (want[3 * i + a] as f64 - beauty[a]).abs() <= tol,
                "pixel {i}: pass {} against beauty {}",
                want[3 * i + a],
                beauty[a]
            );
            assert_eq!(other[3 * i + a], 0.0);
        }
    }
    assert!(checked[0] > 80 && checked[1] > 40, "{checked:?}");
}

/// The filters' weights reach every pixel within the radius: an isolated bright
/// sample spreads over 1, 3×3 and 5×5 pixels, and the passes are no longer
/// quantised to 1/spp at edges.
#[test]
fn filters_are_not_quantised_to_one_over_spp() {
    for (filter, levels_at_least) in [(Filter::Box, 1), (Filter::Gaussian, 6), (Filter::Mitchell, 6)] {
        let film = render_passes(TWO_SPHERES, 4, Layers::default(), filter);
        let mut edge: Vec<u32> = film
            .coverage
            .iter()
            .filter(|c| **c > 0.0 && **c < 1.0)
            .map(|c| (c * 1e4).round() as u32)
            .collect();
        edge.sort();
        edge.dedup();
        let off_grid = edge.iter().filter(|c| *c % 2500 != 0).count();
        if filter == Filter::Box {
            assert_eq!(off_grid, 0, "box coverage is k/4: {edge:?}");
        } else {
            assert!(off_grid >= levels_at_least, "{filter:?}: {edge:?}");
        }
    }
}

fn run_snell(args: &[&str], cwd: &Path) -> std::process::Output {
    Command::new(snell_bin())
        .args(args)
        .env("SOURCE_DATE_EPOCH", "1700000000")
        .current_dir(cwd)
        .output()
        .expect("snell runs")
}

/// A pseudo-random split of 0..n into 1 to 4 pieces, some a pixel wide.
fn cuts(n: u32, seed: u64) -> Vec<u32> {
    let mut v = vec![0, n];
    let mut s = seed;
    for _ in 0..(seed % 4) {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        v.push(1 + ((s >> 33) as u32) % (n - 1));
    }
    if seed.is_multiple_of(5) {
        v.push(n - 1);
    }
    v.sort();
    v.dedup();
    v
}

/// Crops of a render, for several tilings (one-pixel strips among them) and every
/// filter, with every pass, Cryptomatte and spectra, merge into a file byte for byte
/// identical to the whole render.
#[test]
fn crops_merge_bit_identical_for_any_tiling() {
    let dir = tempfile::tempdir().unwrap();
    let scene_path = dir.path().join("two.toml");
    std::fs::write(&scene_path, TWO_SPHERES).unwrap();
    let scene_arg = scene_path.to_str().unwrap();
    for (f, filter) in ["box", "gaussian", "mitchell"].iter().enumerate() {
        let common = [
            "--spp",
            "4",
            "--width",
            "30",
            "--height",
            "20",
            "--filter",
            filter,
            "--aov",
            "all",
            "--cryptomatte",
            "--spectral",
            "-q",
        ];
        let whole = dir.path().join(format!("whole-{filter}.exr"));
        let mut args = vec!["render", scene_arg, "-o", whole.to_str().unwrap()];
        args.extend(common);
        let o = run_snell(&args, dir.path());
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let whole_bytes = std::fs::read(&whole).unwrap();
        for tiling in 0..3u64 {
            let seed = f as u64 * 7 + tiling * 3 + 1;
            let (xs, ys) = (cuts(30, seed), cuts(20, seed + 11));
            let mut crops = Vec::new();
            for wy in ys.windows(2) {
                for wx in xs.windows(2) {
                    let crop = format!("{},{},{},{}", wx[0], wy[0], wx[1], wy[1]);
                    let out = dir.path().join(format!("crop-{filter}-{tiling}-{}.exr", crops.len()));
                    let mut args = vec!["render", scene_arg, "-o", out.to_str().unwrap(), "--crop", &crop];
                    args.extend(common);
                    let o = run_snell(&args, dir.path());
                    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
                    crops.push(out.to_str().unwrap().to_owned());
                }
            }
            crops.reverse(); // any order
            let merged = dir.path().join(format!("merged-{filter}-{tiling}.exr"));
            let mut args = vec!["merge", "-o", merged.to_str().unwrap()];
            args.extend(crops.iter().map(|s| s.as_str()));
            let o = run_snell(&args, dir.path());
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            assert!(
                std::fs::read(&merged).unwrap() == whole_bytes,
                "{filter}, tiling x {xs:?} y {ys:?}: the merge differs from the whole render"
            );
        }
    }
}

/// Merges that cannot be right are refused, each with a message naming the problem,
/// and leave no output behind.
#[test]
fn bad_merges_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let scene_path = dir.path().join("two.toml");
    std::fs::write(&scene_path, TWO_SPHERES).unwrap();
    let s = scene_path.to_str().unwrap();
    let render = |name: &str, extra: &[&str]| -> String {
        let out = dir.path().join(name);
        let mut args = vec![
            "render",
            s,
            "-o",
            out.to_str().unwrap(),
            "--width",
            "20",
            "--height",
            "10",
            "-q",
        ];
        args.extend(extra);
        let o = run_snell(&args, dir.path());
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out.to_str().unwrap().to_owned()
    };
    let top = render("top.exr", &["--crop", "0,0,20,5"]);
    let bottom = render("bottom.exr", &["--crop", "0,5,20,10"]);
    let low = render("low.exr", &["--crop", "0,4,20,10"]);
    let seeded = render("seeded.exr", &["--crop", "0,5,20,10", "--seed", "3"]);
    let passes = render("passes.exr", &["--crop", "0,5,20,10", "--aov", "Z"]);
    std::fs::write(dir.path().join("text.exr"), "not an image").unwrap();
    let out = dir.path().join("out.exr");
    let o = out.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec![&top], "uncovered, the first at (0, 5)"),
        (vec![&top, &low], "overlap: both hold pixel (0, 4)"),
        (vec![&top, &seeded], "snell:seed differs"),
        (vec![&top, &passes], "channels differs"),
        (vec![&top, "text.exr"], "cannot read text.exr"),
        (vec![&top, "missing.exr"], "cannot read missing.exr"),
    ];
    for (inputs, want) in cases {
        let mut args = vec!["merge", "-o", o];
        args.extend(inputs.iter().copied());
        let r = run_snell(&args, dir.path());
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{inputs:?}: {err}");
        assert!(err.contains(want), "{inputs:?}: expected `{want}` in: {err}");
        assert!(!err.contains("panicked"));
        assert!(!out.exists(), "{inputs:?} left {o}");
    }
    // The output may not be one of the crops.
    let r = run_snell(&["merge", "-o", &top, &top, &bottom], dir.path());
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("this is the input"));
    // And the good merge works.
    let r = run_snell(&["merge", "-o", o, &bottom, &top], dir.path());
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
}

/// Checkpoints: the film so far is handed out between bands, its finished rows
/// already final; a checkpoint file is refused by merge; and the final image does not
/// depend on whether checkpoints were taken.
#[test]
fn checkpoints_hold_the_rows_so_far() {
    let s = scene(TWO_SPHERES);
    let set = settings(
        &s,
        RenderOptions {
            spp: Some(2),
            ..Default::default()
        },
    );
    let plain = render_film(&s, &set, &FilmOptions::default(), &|| {}, &|| false)
        .unwrap()
        .film;
    let seen = std::sync::Mutex::new(Vec::new());
    let keep = |f: &Film| seen.lock().unwrap().push(f.clone());
    let options = FilmOptions {
        checkpoint: Some((std::time::Duration::ZERO, &keep)),
        ..Default::default()
    };
    let with = snell::render::render_film_in_bands(&s, &set, &options, 4).unwrap().film;
    assert_eq!(with.xyz, plain.xyz);
    let seen = seen.into_inner().unwrap();
    assert!(seen.len() >= 5, "{} checkpoints", seen.len());
    for (k, f) in seen.iter().enumerate() {
        let rows = 4 * (k + 1);
        let w = W as usize;
        assert_eq!(&f.xyz[..rows * w], &plain.xyz[..rows * w], "checkpoint {k}");
        assert!(f.xyz[rows * w..].iter().all(|v| *v == [0.0; 3]));
    }
    // A checkpoint written as a file is not a crop.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cp.exr");
    let mut info = snell::output::ImageInfo::new(&s, &set);
    info.checkpoint = Some("8 of 36 rows".into());
    snell::output::ImageWriter::write(&snell::output::ExrWriter, &seen[1], &info, &path).unwrap();
    let out = dir.path().join("m.exr");
    let r = run_snell(
        &["merge", "-o", out.to_str().unwrap(), path.to_str().unwrap()],
        dir.path(),
    );
    assert!(String::from_utf8_lossy(&r.stderr).contains("is a checkpoint (8 of 36 rows)"));
}

/// Without a terminal, progress goes to stderr as plain lines (at most one per
/// interval), and `--checkpoint` leaves a readable image at the output path while
/// the render runs; the finished file is no checkpoint.
#[test]
fn logs_and_checkpoints_from_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let scene_path = dir.path().join("two.toml");
    std::fs::write(&scene_path, TWO_SPHERES).unwrap();
    // A grey sky, so that every finished row has colour and an unfinished one none.
    std::fs::write(&scene_path, TWO_SPHERES.replace("background = 0", "background = 0.2")).unwrap();
    let out = dir.path().join("cp.exr");
    let child = Command::new(snell_bin())
        .args(["render", scene_path.to_str().unwrap(), "-o", out.to_str().unwrap()])
        .args([
            "--width",
            "320",
            "--height",
            "240",
            "--spp",
            "256",
            "--threads",
            "1",
            "--checkpoint",
            "0.2",
        ])
        .env("SNELL_PROGRESS_SECONDS", "0.2")
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait for the first checkpoint and read it while the render goes on.
    let start = std::time::Instant::now();
    let mut checkpoint = None;
    while start.elapsed() < std::time::Duration::from_secs(60) {
        if let Ok(bytes) = std::fs::read(&out) {
            checkpoint = Some(bytes);
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let o = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    let checkpoint = checkpoint.expect("a checkpoint appeared during the render");
    let text = String::from_utf8_lossy(&checkpoint);
    assert!(text.contains("snell:checkpoint"), "the first file seen is a checkpoint");
    let cp = dir.path().join("seen.exr");
    std::fs::write(&cp, &checkpoint).unwrap();
    let (w, h, px) = snell::output::read_exr_rgba(&cp).expect("the checkpoint is a whole EXR");
    assert_eq!((w, h), (320, 240));
    assert!(px[0][0] > 0.0 && px.last().unwrap()[..3] == [0.0; 3], "part done");
    assert!(!String::from_utf8_lossy(&std::fs::read(&out).unwrap()).contains("snell:checkpoint"));
    let lines: Vec<&str> = stderr
        .lines()
        .filter(|l| l.starts_with("snell: ") && l.contains(" rows ("))
        .collect();
    assert!(lines.len() >= 2, "progress lines: {stderr}");
    assert!(
        lines[0].contains("of 240 rows") && lines[0].contains("s left"),
        "{}",
        lines[0]
    );
    assert!(stderr.contains("checkpoint written to"));
}

/// `--alpha coverage` under a bright sky: alpha is the coverage pass, a pixel that
/// sees only sky is (0, 0, 0, 0), and the sky still shows in the mirror ball; with
/// the default `auto` the same sky gives alpha 1 everywhere.
#[test]
fn alpha_coverage_whatever_the_background() {
    let dir = tempfile::tempdir().unwrap();
    let scene_path = dir.path().join("sky.toml");
    let text = TWO_SPHERES
        .replace("background = 0", "background = { rgb = [0.3, 0.5, 0.9] }")
        .replace("diffuse = 0.5", "specular = 0.9\nexponent = 1000");
    std::fs::write(&scene_path, text).unwrap();
    let s = scene_path.to_str().unwrap();
    let read = |name: &str, extra: &[&str]| {
        let out = dir.path().join(name);
        let mut args = vec!["render", s, "-o", out.to_str().unwrap(), "--spp", "4", "-q"];
        args.extend(extra);
        let o = run_snell(&args, dir.path());
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        snell::output::read_exr_rgba(&out).unwrap().2
    };
    let auto = read("auto.exr", &[]);
    assert!(auto.iter().all(|p| p[3] == 1.0));
    let cov = read("cov.exr", &["--alpha", "coverage"]);
    // The film's own coverage, from the library, is the reference.
    let sc = scene(&std::fs::read_to_string(&scene_path).unwrap());
    let set = settings(
        &sc,
        RenderOptions {
            spp: Some(4),
            ..Default::default()
        },
    );
    let film = render_film(&sc, &set, &FilmOptions::default(), &|| {}, &|| false)
        .unwrap()
        .film;
    let (mut sky, mut mirror_sky) = (0, 0);
    for (i, p) in cov.iter().enumerate() {
        assert_eq!(p[3], film.coverage[i], "pixel {i}");
        if film.coverage[i] == 0.0 {
            sky += 1;
            assert_eq!(p[..3], [0.0; 3], "pixel {i} sees only sky");
        }
        // On the mirror ball the sky's blue is reflected: blue above red.
        if film.coverage[i] == 1.0 && auto[i][2] > auto[i][0] * 1.5 {
            mirror_sky += 1;
            assert_eq!(
                p[..3],
                auto[i][..3],
                "pixel {i}: a wholly covered pixel keeps its colour"
            );
        }
    }
    assert!(
        sky > 500 && mirror_sky > 20,
        "{sky} sky pixels, {mirror_sky} mirror pixels seeing sky"
    );
}

/// Crops in half floats, PIZ-compressed and tiled merge into the whole render's
/// bytes too.
#[test]
fn half_tiled_piz_crops_merge_bit_identical() {
    let dir = tempfile::tempdir().unwrap();
    let scene_path = dir.path().join("two.toml");
    std::fs::write(&scene_path, TWO_SPHERES).unwrap();
    let s = scene_path.to_str().unwrap();
    let common = [
        "--spp",
        "2",
        "--width",
        "40",
        "--height",
        "24",
        "--half",
        "--compression",
        "piz",
        "--tile",
        "16",
        "--aov",
        "Z,N,objectId",
        "--cryptomatte",
        "--filter",
        "mitchell",
        "-q",
    ];
    let render = |name: &str, crop: Option<&str>| {
        let out = dir.path().join(name);
        let mut args = vec!["render", s, "-o", out.to_str().unwrap()];
        args.extend(common);
        if let Some(c) = crop {
            args.extend(["--crop", c]);
        }
        let o = run_snell(&args, dir.path());
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out.to_str().unwrap().to_owned()
    };
    let whole = render("whole.exr", None);
    let a = render("a.exr", Some("0,0,23,24"));
    let b = render("b.exr", Some("23,0,40,7"));
    let c = render("c.exr", Some("23,7,40,24"));
    let merged = dir.path().join("m.exr");
    let o = run_snell(&["merge", &c, &a, &b, "-o", merged.to_str().unwrap()], dir.path());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(std::fs::read(&merged).unwrap() == std::fs::read(&whole).unwrap());
}

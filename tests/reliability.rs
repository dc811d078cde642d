//! Faults and limits (docs/reliability.md): signals during a render and during a
//! write, the depth limit, a thousand nested media, the ray-tree warning, a reader
//! that goes away, and what `snell --help` says. The bad-input corpus is
//! tests/bad_input.rs; the fuzz corpus replay is tests/fuzz_replay.rs.

use crate::common::{data_dir, render_with, scene, snell_bin};
use snell::options::RenderOptions;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn reliability_scene(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/reliability")
        .join(name)
}

fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// Send `signal` (a `kill` name) to a child once `ready` holds, or fail after 60 s.
#[cfg(unix)]
fn signal_when(child: &std::process::Child, signal: &str, ready: impl Fn() -> bool) {
    let start = Instant::now();
    while !ready() {
        assert!(start.elapsed() < Duration::from_secs(60), "the child never got ready");
        std::thread::sleep(Duration::from_millis(10));
    }
    let status = Command::new("kill")
        .args([format!("-{signal}"), child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
}

/// Wait for a child that was told to stop; kill it and fail if it has not exited
/// within `limit` ("promptly" is a pixel's work, not the minutes the render would
/// take; the bound is loose on purpose and only catches a signal that is ignored).
fn exits_within(mut child: std::process::Child, limit: Duration) -> std::process::Output {
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("the child did not stop within {limit:?} of the signal");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

#[cfg(unix)]
#[test]
fn a_signal_during_the_write_keeps_the_old_file_and_leaves_no_temporary() {
    for signal in ["INT", "TERM"] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out.exr");
        std::fs::write(&out, b"the previous render").unwrap();
        let child = Command::new(snell_bin())
            .args(["render", data_dir().join("scenes/room.toml").to_str().unwrap()])
            .args([
                "-o",
                out.to_str().unwrap(),
                "--width",
                "32",
                "--height",
                "24",
                "--spp",
                "1",
            ])
            .env("SNELL_TEST_PAUSE_BEFORE_RENAME_MS", "30000")
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // The temporary file exists once the EXR is encoded and flushed.
        signal_when(&child, signal, || {
            listing(dir.path()).iter().any(|n| n.ends_with(".partial"))
        });
        let o = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(130), "SIG{signal}: {stderr}");
        assert!(
            stderr.contains("interrupted: ") && stderr.contains("was not written; any file there before is as it was"),
            "SIG{signal}: {stderr}"
        );
        assert_eq!(std::fs::read(&out).unwrap(), b"the previous render", "SIG{signal}");
        assert_eq!(
            listing(dir.path()),
            ["out.exr"],
            "SIG{signal}: a temporary file is left"
        );
    }
}

#[cfg(unix)]
#[test]
fn ctrl_c_during_a_render_stops_it_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.exr");
    std::fs::write(&out, b"the previous render").unwrap();
    // Far more work than the test waits for: 640×480 at 4096 spp.
    let child = Command::new(snell_bin())
        .args(["render", data_dir().join("scenes/room.toml").to_str().unwrap()])
        .args(["-o", out.to_str().unwrap(), "--spp", "4096", "--preview"])
        .arg(dir.path().join("p.png"))
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(500));
    signal_when(&child, "INT", || true);
    let o = exits_within(child, Duration::from_secs(20));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{stderr}");
    assert!(
        stderr.contains("interrupted: the render was stopped and nothing was written;")
            && stderr.contains("out.exr is as it was"),
        "{stderr}"
    );
    assert_eq!(std::fs::read(&out).unwrap(), b"the previous render");
    assert_eq!(listing(dir.path()), ["out.exr"]);
}

/// One pixel whose ray tree grows exponentially (depth 600, cutoff 0): Ctrl-C must
/// stop it inside the pixel, not after the hours its tree would take.
#[cfg(unix)]
#[test]
fn ctrl_c_stops_inside_one_exponential_pixel() {
    let dir = tempfile::tempdir().unwrap();
    let child = Command::new(snell_bin())
        .args(["render", reliability_scene("exponential_tree.toml").to_str().unwrap()])
        .args([
            "-o",
            dir.path().join("tree.exr").to_str().unwrap(),
            "--max-depth",
            "600",
            "-q",
        ])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1000));
    signal_when(&child, "INT", || true);
    let o = exits_within(child, Duration::from_secs(20));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("interrupted: the render was stopped"), "{stderr}");
    assert_eq!(listing(dir.path()), Vec::<String>::new());
}

#[test]
fn a_mirror_box_renders_at_the_depth_limit() {
    let dir = tempfile::tempdir().unwrap();
    let stats = dir.path().join("stats.json");
    let o = Command::new(snell_bin())
        .args(["render", reliability_scene("mirror_box.toml").to_str().unwrap()])
        .args(["-o", dir.path().join("box.exr").to_str().unwrap(), "--max-depth"])
        .arg(snell::options::MAX_DEPTH.to_string())
        .args(["--stats-json", stats.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    // Every one of the 16 camera rays is reflected until the limit: 999 times each.
    assert_eq!(report["camera"], 16);
    assert_eq!(report["reflection"], 16 * (snell::options::MAX_DEPTH as u64 - 1));
    // One past the limit is refused before any work.
    let o = Command::new(snell_bin())
        .args(["render", reliability_scene("mirror_box.toml").to_str().unwrap()])
        .args(["-o", dir.path().join("no.exr").to_str().unwrap(), "--max-depth", "1001"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("1001 is not in 1..=1000"));
    assert!(!dir.path().join("no.exr").exists());
}

#[test]
fn total_internal_reflection_renders_at_the_depth_limit_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(snell_bin())
        .args(["render", reliability_scene("glass_trap.toml").to_str().unwrap()])
        .args([
            "-o",
            dir.path().join("trap.exr").to_str().unwrap(),
            "--max-depth",
            "1000",
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(
        stderr.contains("warning: this render may trace up to 2.2e304 rays (3.4e302 per camera sample")
            && stderr.contains("2 children per hit, to depth 1000")
            && stderr.contains("bound it with a smaller --max-depth or a larger --cutoff"),
        "{stderr}"
    );
}

/// 1000 bubbles in a row inside a glass shell of higher priority, every camera ray
/// through all of them: their 2000 surfaces are no optical interface (nested media),
/// so at the default depth 5 the image must be the shell's alone. Before, each
/// crossing recursed without counting depth, and this overflowed the stack.
#[test]
fn a_thousand_nested_bubbles_are_crossed_without_recursion() {
    let head = r#"
        background = 1
        [camera]
        position = [0, 0, 3000]
        look_at = [0, 0, 0]
        fov = 0.01
        resolution = [8, 8]
        [materials.shell]
        transmission = 1
        ior = 1.3
        priority = 1
        [materials.bubble]
        transmission = 1
        ior = 1.5
        [[shapes]]
        type = "sphere"
        center = [0, 0, 0]
        radius = 1001
        material = "shell"
    "#;
    let mut nested = head.to_string();
    for i in 0..1000 {
        let z = -999.0 + 2.0 * i as f64;
        nested +=
            &format!("[[shapes]]\ntype = \"sphere\"\ncenter = [0, 0, {z}]\nradius = 0.4\nmaterial = \"bubble\"\n");
    }
    let with = render_with(&scene(&nested), RenderOptions::default());
    let without = render_with(&scene(head), RenderOptions::default());
    // 64 camera rays, each crossing 2000 bubble surfaces and the shell twice.
    assert_eq!(with.counts.refraction, 64 * 2002, "{:?}", with.counts);
    for (i, (a, b)) in with.film.xyz.iter().zip(&without.film.xyz).enumerate() {
        for c in 0..3 {
            assert!(
                (a[c] - b[c]).abs() <= 1e-4 * b[c].abs().max(1e-3),
                "pixel {i}: {a:?} against {b:?}"
            );
        }
    }
}

#[test]
fn a_reader_that_goes_away_is_not_an_error() {
    let mut child = Command::new(snell_bin())
        .args(["colour", "--spaces"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take()); // as `| head` does, before snell writes
    let o = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

#[test]
fn the_help_says_what_a_bare_snell_does_and_names_no_missing_file() {
    let o = Command::new(snell_bin()).arg("--help").output().unwrap();
    let help = String::from_utf8_lossy(&o.stdout);
    assert!(
        help.contains("With no command, renders the built-in room scene to ./snell.exr"),
        "{help}"
    );
    let mut all = help.into_owned();
    for cmd in ["render", "colour", "pov", "generate"] {
        let o = Command::new(snell_bin()).args([cmd, "--help"]).output().unwrap();
        all += &String::from_utf8_lossy(&o.stdout);
    }
    // Every repository path the help names exists.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for word in all.split(|c: char| c.is_whitespace() || "(),;".contains(c)) {
        let word = word.trim_end_matches(['.', ':']);
        if (word.starts_with("docs/") || word.starts_with("tests/") || word.starts_with("data/")) && word.contains('.')
        {
            assert!(root.join(word).exists(), "the help names {word}, which does not exist");
        }
    }
    for in_house in ["seed formula", "the seed's", "course's", "[`"] {
        assert!(!all.contains(in_house), "the help says `{in_house}`");
    }
}

/// The obj fuzzer's input of 111 lines: faces repeated over and over on one vertex
/// 7e16 from the rest. obvhs's PLOC made a BVH too deep for its 32-entry traversal
/// stack (which then drops nodes without a word); snell splits such a part until
/// every BVH is shallow enough, and every triangle is still found.
#[test]
fn a_bvh_too_deep_for_the_traversal_stack_is_split() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz/crashes/obj/deep-bvh-coincident-faces.obj");
    let mesh = snell::geometry::read_obj(&std::fs::read(&path).unwrap(), &path).unwrap();
    let mut geometry = snell::geometry::Geometry::default();
    let n = geometry.add_mesh(&mesh, &snell::geometry::Transform::IDENTITY, 0, false);
    assert!(n > 100, "{n} triangles");
    let accel = snell::accel::Accel::build(geometry);
    assert_eq!(accel.primitive_count(), n);
    eprintln!("BVH depths {:?}", accel.depths());
    for depth in accel.depths() {
        assert!(depth < snell::accel::TRAVERSAL_STACK, "a BVH of depth {depth}");
    }
}

/// 1000 concentric spheres, an onion: each box holds the one before, so PLOC can only
/// merge from the inside out, one pair a pass, and builds a chain 1000 deep. Split
/// into parts shallow enough for the traversal stack, every shell is still hit: a
/// ray from the centre crosses all 1000.
#[test]
fn an_onion_of_a_thousand_shells_is_found_whole() {
    let mut g = snell::geometry::Geometry::default();
    for r in 1..=1000 {
        g.prims
            .push(snell::geometry::Primitive::Sphere(snell::geometry::Sphere::new(
                glam::Vec3A::ZERO,
                r as f32,
                0,
                &snell::geometry::Transform::IDENTITY,
            )));
    }
    let accel = snell::accel::Accel::build(g);
    eprintln!("BVH depths {:?}", accel.depths());
    assert!(accel.depths().iter().all(|d| *d < snell::accel::TRAVERSAL_STACK));
    let ray = snell::geometry::Ray::new(glam::Vec3A::ZERO, glam::Vec3A::new(0.3, 0.4, 0.866_025_4).normalize());
    let mut crossings = 0;
    let reached = accel.shadow(&ray, 2000.0, &mut Default::default(), |_, _| {
        crossings += 1;
        snell::accel::Crossing::Continue
    });
    assert!(reached);
    assert_eq!(crossings, 1000);
}

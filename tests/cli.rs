//! The command line end to end: example scenes render, bad scenes are refused with a
//! located message and no output file, and renders repeat bit for bit.

use crate::common::{data_dir, snell_bin};
use snell::output::read_exr_rgba;
use std::path::Path;
use std::process::{Command, Output};

fn run(args: &[&str], cwd: &Path) -> Output {
    // SOURCE_DATE_EPOCH fixes the header's date and leaves out the render time, so
    // that whole files can be compared byte for byte.
    Command::new(snell_bin())
        .args(args)
        .env("SOURCE_DATE_EPOCH", "1700000000")
        .current_dir(cwd)
        .output()
        .expect("snell runs")
}

/// `snell render SCENE -o OUT FLAGS...`, run in `cwd`.
fn render_to(scene: &Path, out: &Path, flags: &[&str], cwd: &Path) -> Output {
    let mut args = vec!["render", scene.to_str().unwrap(), "-o", out.to_str().unwrap()];
    args.extend_from_slice(flags);
    run(&args, cwd)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn every_example_scene_renders() {
    let dir = tempfile::tempdir().unwrap();
    let scenes: Vec<_> = std::fs::read_dir(data_dir().join("scenes"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    assert!(scenes.len() >= 3);
    for scene in scenes {
        let out = dir.path().join("out.exr");
        let o = render_to(
            &scene,
            &out,
            &["--width", "80", "--height", "60", "--spp", "1"],
            dir.path(),
        );
        assert!(o.status.success(), "{}: {}", scene.display(), stderr(&o));
        let (w, h, px) = read_exr_rgba(&out).unwrap();
        assert_eq!((w, h), (80, 60));
        assert!(px.iter().flatten().all(|v| v.is_finite()));
        assert!(px.iter().any(|p| p[0] > 0.01), "{} renders black", scene.display());
        // The last line reports times and ray rates.
        let err = stderr(&o);
        let last = err.lines().last().unwrap_or_default();
        assert!(
            last.contains("preprocess") && last.contains("trace") && last.contains("rays/s"),
            "{last}"
        );
    }
}

#[test]
fn no_arguments_renders_the_built_in_scene_to_snell_exr() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(&[], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let (w, h, _) = read_exr_rgba(&dir.path().join("snell.exr")).unwrap();
    assert_eq!((w, h), (640, 480));
}

#[test]
fn thread_count_does_not_change_a_single_bit() {
    let dir = tempfile::tempdir().unwrap();
    let scene = data_dir().join("scenes/prism.toml");
    let mut files = Vec::new();
    for threads in ["1", "2"] {
        let out = dir.path().join(format!("t{threads}.exr"));
        let o = render_to(
            &scene,
            &out,
            &["--width", "96", "--height", "72", "--threads", threads],
            dir.path(),
        );
        assert!(o.status.success(), "{}", stderr(&o));
        files.push(std::fs::read(out).unwrap());
    }
    assert_eq!(files[0], files[1]);
    // One thread per usable CPU (the default): pinned, each to its own
    // (src/workers.rs), or left to the scheduler with --no-pin; the same bits.
    let usable = snell::workers::usable_cpus();
    for (flag, pinned) in [(None, usable.clone()), (Some("--no-pin"), Vec::new())] {
        let (out, stats) = (dir.path().join("all.exr"), dir.path().join("stats.json"));
        let mut args = vec![
            "--width",
            "96",
            "--height",
            "72",
            "--stats-json",
            stats.to_str().unwrap(),
        ];
        args.extend(flag);
        let o = render_to(&scene, &out, &args, dir.path());
        assert!(o.status.success(), "{}", stderr(&o));
        assert_eq!(std::fs::read(&out).unwrap(), files[0], "{flag:?}");
        let stats: serde_json::Value = serde_json::from_slice(&std::fs::read(&stats).unwrap()).unwrap();
        let cpus: Vec<usize> = serde_json::from_value(stats["pinned_cpus"].clone()).unwrap();
        assert_eq!(cpus, pinned, "{flag:?}");
    }
    if usable.is_empty() {
        eprintln!("(this system does not say which CPUs a process may use: nothing is pinned)");
    }
    // And a different seed does change it: the check can fail.
    let out = dir.path().join("seed.exr");
    let o = render_to(
        &scene,
        &out,
        &["--width", "96", "--height", "72", "--seed", "5"],
        dir.path(),
    );
    assert!(o.status.success());
    assert_ne!(std::fs::read(out).unwrap(), files[0]);
}

const GOOD: &str = r#"
[camera]
position = [0, 0, 5]
look_at = [0, 0, 0]

[materials.m]
diffuse = 0.5

[[lights]]
type = "point"
position = [0, 5, 5]
intensity = 10

[[shapes]]
type = "sphere"
center = [0, 0, 0]
radius = 1
material = "m"
"#;

/// Each case: what to replace in GOOD, the line:column and words the error must show.
#[test]
fn bad_scene_files_are_refused_with_their_location_and_no_output() {
    let cases: &[(&str, &str, &str, &str, &str)] = &[
        (
            "missing key",
            "position = [0, 0, 5]\n",
            "",
            "2:1",
            "missing field `position`",
        ),
        ("wrong type", "radius = 1", "radius = \"big\"", "17:10", "finite number"),
        (
            "unknown shape",
            "type = \"sphere\"",
            "type = \"cube\"",
            "15:8",
            "unknown variant `cube`",
        ),
        (
            "negative radius",
            "radius = 1",
            "radius = -1",
            "17:10",
            "greater than 0",
        ),
        ("NaN", "radius = 1", "radius = nan", "17:10", "finite number"),
        (
            "NaN vector",
            "center = [0, 0, 0]",
            "center = [0, nan, 0]",
            "16:14",
            "finite number",
        ),
        (
            "unknown material",
            "material = \"m\"",
            "material = \"steel\"",
            "18:12",
            "unknown material `steel`",
        ),
        (
            "missing OBJ",
            "type = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1",
            "type = \"mesh\"\nfile = \"no-such.obj\"",
            "16:8",
            "cannot load mesh",
        ),
        (
            "unknown key",
            "diffuse = 0.5",
            "difuse = 0.5",
            "7:1",
            "unknown field `difuse`",
        ),
        ("bad TOML", "diffuse = 0.5", "diffuse = ", "7:11", ""),
        (
            "negative spectrum",
            "intensity = 10",
            "intensity = -10",
            "12:13",
            "at least 0",
        ),
        (
            "unknown glass",
            "diffuse = 0.5",
            "ior = \"unobtainium\"",
            "7:7",
            "unknown glass `unobtainium`",
        ),
        (
            "sphere without radius",
            "radius = 1\n",
            "",
            "14:1",
            "a sphere needs `radius`",
        ),
    ];
    let dir = tempfile::tempdir().unwrap();
    for (what, from, to, at, words) in cases {
        assert!(GOOD.contains(from), "{what}: test case does not apply");
        let text = GOOD.replacen(from, to, 1);
        let scene = dir.path().join("bad.toml");
        std::fs::write(&scene, text).unwrap();
        let out = dir.path().join("bad.exr");
        let o = run(
            &["render", scene.to_str().unwrap(), "-o", out.to_str().unwrap()],
            dir.path(),
        );
        let err = stderr(&o);
        assert!(!o.status.success(), "{what}: accepted");
        assert!(
            err.contains(&format!("bad.toml:{at}:")),
            "{what}: expected location {at} in: {err}"
        );
        assert!(err.contains(words), "{what}: expected `{words}` in: {err}");
        assert!(!err.contains("panicked"), "{what}: {err}");
        assert!(!out.exists(), "{what}: left an output file");
        // Nothing partial either.
        let leftovers: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(leftovers.len(), 1, "{what}: {leftovers:?}");
    }
    // The good file itself renders, so each failure above is due to its one change.
    let scene = dir.path().join("bad.toml");
    std::fs::write(&scene, GOOD).unwrap();
    let out = dir.path().join("good.exr");
    let o = render_to(&scene, &out, &["--width", "8", "--height", "8"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn bad_flags_are_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let scene = data_dir().join("scenes/room.toml");
    for (flags, words) in [
        (vec!["--spp", "0"], "0 is not in 1..=1048576"),
        (vec!["--wavelengths", "33"], "33 is not in 1..=32"),
        (vec!["--cutoff", "nan"], "--cutoff"),
        (vec!["--threads", "0"], "--threads"),
        (vec!["-o", "x.tif"], "must end in .exr"),
    ] {
        let mut args = vec!["render", scene.to_str().unwrap()];
        args.extend(flags.iter());
        let o = run(&args, dir.path());
        assert!(!o.status.success());
        assert!(stderr(&o).contains(words), "{flags:?}: {}", stderr(&o));
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn a_missing_scene_file_names_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(&["render", "nowhere.toml"], dir.path());
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("nowhere.toml") && stderr(&o).contains("No such file"),
        "{}",
        stderr(&o)
    );
}

/// The node test is picked at run time, and `SNELL_KERNEL` picks it by hand: the
/// baseline and the default (AVX2 on a CPU that has it) write the same file byte
/// for byte, on one thread and on two, a transmissive scene (the gem: refraction,
/// dispersion, transmissive shadows) at 2 spp; an unknown value is named on stderr
/// and changes nothing else.
#[test]
fn the_node_tests_write_the_same_file() {
    let dir = tempfile::tempdir().unwrap();
    let scene = data_dir().join("scenes/gem.toml");
    let render = |kernel: Option<&str>, threads: &str, name: &str| {
        let out = dir.path().join(name);
        let mut cmd = Command::new(snell_bin());
        cmd.args(["render", scene.to_str().unwrap(), "-o", out.to_str().unwrap()])
            .args(["--spp", "2", "--width", "96", "--height", "72", "--threads", threads])
            .env("SOURCE_DATE_EPOCH", "1700000000")
            .env_remove("SNELL_KERNEL")
            .current_dir(dir.path());
        if let Some(k) = kernel {
            cmd.env("SNELL_KERNEL", k);
        }
        let o = cmd.output().expect("snell runs");
        assert!(o.status.success(), "{}", stderr(&o));
        (std::fs::read(&out).unwrap(), stderr(&o))
    };
    let (default, _) = render(None, "1", "default.exr");
    for (kernel, threads) in [("baseline", "1"), ("baseline", "2"), ("avx2", "2")] {
        let (file, _) = render(Some(kernel), threads, &format!("{kernel}{threads}.exr"));
        assert!(
            file == default,
            "SNELL_KERNEL={kernel} on {threads} threads wrote another file"
        );
    }
    let (file, err) = render(Some("avx512"), "1", "unknown.exr");
    assert!(file == default);
    assert!(
        err.contains("SNELL_KERNEL=\"avx512\" is not a node test (expected baseline or avx2)"),
        "{err}"
    );
}

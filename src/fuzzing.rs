//! Entry points for the fuzzers (tests/fuzz, docs/reliability.md): one per parser,
//! each taking arbitrary bytes. A bad input must come back as an error; only a panic,
//! an abort or a hang is a failure. The same functions replay the committed corpus
//! and every crash found, as ordinary tests (tests/fuzz_replay.rs).
//!
//! A scene that parses is also rendered, at 3×2 pixels, four wavelengths and depth 3,
//! so the fuzzers reach the integrator and the BVH with what the parsers let through:
//! once plainly, once the SPD's way (a ray per pixel corner), once with every pass,
//! Cryptomatte and spectral bins, through the scene's own filter (box unless it says
//! otherwise) into a crop of the middle column.

use crate::geometry::{Geometry, Transform, read_obj};
use crate::options::RenderOptions;
use crate::render::render;
use crate::scene::{Format, Scene, parse_spectrum_csv};
use crate::settings::RenderSettings;
use crate::spectrum::Spectrum;
use std::path::Path;
use std::sync::OnceLock;

/// Relative files named by a fuzzed scene are looked for here, where there are none.
const NOWHERE: &str = "/nonexistent/snell-fuzz";

/// Scenes with more primitives than this are parsed but not rendered, to keep each
/// execution short.
const RENDER_LIMIT: usize = 4096;

fn render_small(scene: &Scene) {
    if scene.accel.primitive_count() > RENDER_LIMIT {
        return;
    }
    let options = RenderOptions {
        width: Some(3),
        height: Some(2),
        wavelengths: Some(4),
        max_depth: Some(3),
        ..Default::default()
    };
    // And the SPD's way: one ray per pixel corner, each pixel row averaged as soon as
    // its two corner rows are done.
    let spd = RenderOptions {
        spd: true,
        wavelengths: Some(4),
        ..options.clone()
    };
    if let Ok(settings) = RenderSettings::for_scene(&spd, scene) {
        let _ = render(scene, &settings, &|| {});
    }
    if let Ok(settings) = RenderSettings::for_scene(&options, scene) {
        let _ = render(scene, &settings, &|| {});
        let layers = crate::film::Layers {
            aovs: crate::film::Aov::ALL.to_vec(),
            cryptomatte: true,
            spectral: Some(crate::film::Bins::new(47.0)),
        };
        let options = crate::render::FilmOptions {
            window: Some(crate::film::Window {
                x0: 1,
                y0: 0,
                x1: 2,
                y1: 2,
            }),
            layers,
            transparent_background: true,
            checkpoint: None,
        };
        if let Some(r) = crate::render::render_film(scene, &settings, &options, &|| {}, &|| false) {
            let info = crate::output::ImageInfo::new(scene, &settings);
            let _ = crate::output::exr_bytes(&r.film, &info);
        }
    }
}

fn scene(data: &[u8], format: Format, name: &str) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(scene) = Scene::parse_format(text, format, Path::new(name), Path::new(NOWHERE)) {
        render_small(&scene);
    }
}

/// A TOML scene.
pub fn toml_scene(data: &[u8]) {
    scene(data, Format::Toml, "fuzz.toml");
}

/// An NFF scene.
pub fn nff(data: &[u8]) {
    scene(data, Format::Nff, "fuzz.nff");
}

/// A `.ray` scene (without sub-files or textures: those paths do not exist, so
/// they are refused, which the fuzzer checks too).
pub fn ray(data: &[u8]) {
    scene(data, Format::Ray, "fuzz.ray");
}

/// An OBJ mesh: parsed, placed, and built into a BVH.
pub fn obj(data: &[u8]) {
    if let Ok(mesh) = read_obj(data, Path::new("fuzz.obj")) {
        let mut geometry = Geometry::default();
        if geometry.add_mesh(&mesh, &Transform::IDENTITY, 0, true) > 0 && geometry.check_extent().is_ok() {
            let _ = crate::accel::Accel::build(geometry);
        }
    }
}

/// A spectrum CSV table, and the spectrum made from it.
pub fn csv(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(samples) = parse_spectrum_csv(text, Path::new("fuzz.csv")) {
        let s = Spectrum::from_samples(&samples);
        let _ = (s.eval(550.0), s.max_value());
    }
}

/// Command-line arguments, one per line: parsed by clap and, for `render`, validated
/// against the built-in scene. Nothing is run (no file is read or written).
pub fn cli(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let args = std::iter::once("snell").chain(text.lines());
    let Ok(cli) = <crate::cli::Cli as clap::Parser>::try_parse_from(args) else {
        return;
    };
    if let Some(crate::cli::Command::Render(args)) = cli.command {
        static ROOM: OnceLock<Option<Scene>> = OnceLock::new();
        let room =
            ROOM.get_or_init(|| Scene::parse(crate::scene::DEFAULT_SCENE, Path::new("room.toml"), Path::new(".")).ok());
        if let Some(room) = room
            && let Ok(settings) = RenderSettings::for_scene(&args.options, room)
        {
            let _ = crate::budget::image_bytes(&settings, args.film_json.is_some());
            let _ = crate::budget::RayTree::bound(room, &settings);
            if let Ok(film) = crate::cli::film_options(&args.exr, &settings) {
                let _ = crate::budget::image_bytes_with(&settings, false, &film.layers, film.window);
            }
        }
    }
}

/// A fuzz target: arbitrary bytes in, nothing out.
pub type Target = fn(&[u8]);

/// Every target by name, for the replay test.
pub const TARGETS: [(&str, Target); 6] = [
    ("toml_scene", toml_scene),
    ("nff", nff),
    ("ray", ray),
    ("obj", obj),
    ("csv", csv),
    ("cli", cli),
];

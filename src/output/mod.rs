//! Image files: one module per format, behind one small trait. Every writer goes
//! through [`write_atomically`], so a failed or interrupted write never leaves a
//! partial file, and [`check_outputs`] refuses a bad path before any work.

pub mod cryptomatte;
mod exr;
mod json;
pub mod merge;
mod png;

pub use self::exr::{Codec, ExrWriter, exr_bytes, read_exr_rgba};
pub use self::json::FilmJsonWriter;
pub use self::png::{EightBitWriter, PngWriter};

use crate::film::Film;
use crate::settings::RenderSettings;
use std::io;
use std::path::{Path, PathBuf};

/// What an image file records about how it was made.
#[derive(Clone, Debug)]
pub struct ImageInfo {
    pub scene: String,
    pub settings: RenderSettings,
    /// When true, alpha records coverage; otherwise every pixel is opaque.
    pub alpha_is_coverage: bool,
    /// The RGB space of the pixels.
    pub colour_space: crate::colour::ColourSpace,
    /// How the white is carried from D65 to the space's white.
    pub adapt: crate::colour::Adaptation,
    /// Half floats for colour channels (ids, depth and position stay float32).
    pub half: bool,
    pub codec: Codec,
    /// Tiles of this size instead of scan lines.
    pub tile: Option<u32>,
    /// Object and material names, by index (Cryptomatte).
    pub objects: Vec<String>,
    pub materials: Vec<String>,
    pub camera: CameraInfo,
    /// Trace time, when it is recorded.
    pub render_seconds: Option<f64>,
    /// The render's date as EXR `capDate` (`YYYY:MM:DD HH:MM:SS`, UTC).
    pub date: Option<String>,
    /// For a checkpoint: how far the render had got.
    pub checkpoint: Option<String>,
    /// Scene wavelength sampling: the weight of the scene's emitters in the density.
    pub scene_weight: Option<f64>,
    /// The worker threads asked for (`--threads`); None for all cores.
    pub threads: Option<usize>,
}

/// The camera as the EXR standard attributes record it.
#[derive(Clone, Debug)]
pub struct CameraInfo {
    /// Vertical field of view.
    pub fov_degrees: f32,
    /// Imath layout (row vectors, translation in the last row); the camera looks
    /// down −z.
    pub world_to_camera: [f32; 16],
    pub world_to_ndc: [f32; 16],
}

impl ImageInfo {
    /// What snell records for a render of `scene` with `settings`, with the output
    /// choices at their defaults.
    pub fn new(scene: &crate::scene::Scene, settings: &RenderSettings) -> ImageInfo {
        let camera = scene.camera.with_resolution(settings.width, settings.height);
        ImageInfo {
            scene: scene.name.clone(),
            settings: settings.clone(),
            alpha_is_coverage: scene.background.is_zero(),
            colour_space: Default::default(),
            adapt: Default::default(),
            half: false,
            codec: Codec::default(),
            tile: None,
            objects: scene.objects.clone(),
            materials: scene.materials.iter().map(|m| m.name.clone()).collect(),
            camera: CameraInfo {
                fov_degrees: camera.fov_degrees(),
                world_to_camera: camera.world_to_camera().to_cols_array(),
                world_to_ndc: camera.world_to_ndc().to_cols_array(),
            },
            scene_weight: None,
            threads: None,
            render_seconds: None,
            date: None,
            checkpoint: None,
        }
    }
}

/// A file format the film can be written in.
pub trait ImageWriter {
    /// Write the whole file to `out`.
    fn write(&self, film: &Film, info: &ImageInfo, out: &Path) -> Result<(), OutputError>;
}

#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("cannot write {}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: io::Error,
    },
    #[error("cannot encode {}: {message}", path.display())]
    Encode { path: PathBuf, message: String },
    /// An output path refused before any work: see [`check_outputs`].
    #[error("{flag} {}: {why}", path.display())]
    Refused {
        flag: &'static str,
        path: PathBuf,
        why: String,
    },
    #[error(transparent)]
    Interrupted(#[from] crate::interrupt::Interrupted),
}

/// One file a command will write, and the flag that named it (for messages).
#[derive(Clone, Debug)]
pub struct Target<'a> {
    pub flag: &'static str,
    pub path: &'a Path,
}

/// Check, before any work, that every target can be written: its folder exists and
/// takes a new file (tried by creating and removing one), the path is not a folder,
/// and it is not one of `inputs` or another target (compared as files, so a link or
/// a second spelling of the same path is caught).
pub fn check_outputs(targets: &[Target], inputs: &[PathBuf]) -> Result<(), OutputError> {
    let mut seen: Vec<(PathBuf, &Target)> = Vec::new();
    for t in targets {
        let refuse = |why: String| OutputError::Refused {
            flag: t.flag,
            path: t.path.to_owned(),
            why,
        };
        let (dir, name) = split(t.path).ok_or_else(|| refuse("this is not a file name".into()))?;
        match std::fs::metadata(t.path) {
            Ok(m) if m.is_dir() => return Err(refuse("this is a folder; give a file name in it".into())),
            Ok(m) if !m.is_file() => return Err(refuse("this is not a regular file; snell writes only files".into())),
            _ => {}
        }
        for input in inputs {
            if same_file::is_same_file(t.path, input).unwrap_or(false) {
                return Err(refuse(format!(
                    "this is the input {}; writing it would replace it, so give another path",
                    input.display()
                )));
            }
        }
        let folder = std::fs::canonicalize(&dir).map_err(|e| {
            refuse(format!(
                "the folder {} cannot be used ({e}); create it first",
                dir.display()
            ))
        })?;
        if !folder.is_dir() {
            return Err(refuse(format!("{} is a file, not a folder", dir.display())));
        }
        let full = folder.join(&name);
        for (other, o) in &seen {
            let same = *other == full || same_file::is_same_file(t.path, o.path).unwrap_or(false);
            if same {
                return Err(refuse(format!(
                    "{} writes this file too; give each output its own path",
                    o.flag
                )));
            }
        }
        let probe = temporary_path(&dir, &name.to_string_lossy(), "probe");
        match std::fs::OpenOptions::new().write(true).create_new(true).open(&probe) {
            Ok(_) => {
                let _ = std::fs::remove_file(&probe);
            }
            Err(e) => return Err(refuse(format!("cannot create a file in {} ({e})", dir.display()))),
        }
        seen.push((full, t));
    }
    Ok(())
}

/// The folder and file name of `out`; None if it names no file (`..`, `/`).
fn split(out: &Path) -> Option<(PathBuf, std::ffi::OsString)> {
    let name = out.file_name()?.to_owned();
    let dir = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
        .to_owned();
    Some((dir, name))
}

fn temporary_path(dir: &Path, name: &str, what: &str) -> PathBuf {
    dir.join(format!(".{name}.{}.{what}", std::process::id()))
}

/// Write `text` to `out` atomically (through [`write_atomically`]).
pub fn write_text_atomically(out: &Path, text: &str) -> Result<(), OutputError> {
    write_atomically(out, text.as_bytes())
}

/// Write `bytes` to `out` atomically and durably: into a new temporary file beside
/// it, flushed to disk, then renamed over `out`, and the folder flushed, so that
/// `out` is always either the old file or the whole new one. A signal before the
/// rename (see [`crate::interrupt`]) abandons the write and leaves `out` as it was.
pub fn write_atomically(out: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    use std::io::Write;
    let io = |source| OutputError::Io {
        path: out.to_owned(),
        source,
    };
    let (dir, name) = split(out).ok_or_else(|| io(io::Error::other("not a file name")))?;
    let tmp = crate::interrupt::Temporary::new(temporary_path(&dir, &name.to_string_lossy(), "partial"));
    let mut file = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&tmp.0)
        .map_err(io)?;
    file.write_all(bytes).map_err(io)?;
    file.sync_all().map_err(io)?;
    drop(file);
    test_pause();
    if crate::interrupt::requested() {
        return Err(crate::interrupt::Interrupted {
            kept: format!("{} was not written; any file there before is as it was", out.display()),
        }
        .into());
    }
    std::fs::rename(&tmp.0, out).map_err(io)?;
    tmp.persisted();
    sync_folder(&dir).map_err(io)
}

/// Flush a folder's entries (the rename) to disk. Not possible on every platform;
/// there the rename alone is what is promised.
fn sync_folder(dir: &Path) -> io::Result<()> {
    #[cfg(unix)]
    {
        std::fs::File::open(dir)?.sync_all()
    }
    #[cfg(not(unix))]
    {
        let _ = dir;
        Ok(())
    }
}

/// For the interruption tests only: `SNELL_TEST_PAUSE_BEFORE_RENAME_MS` holds a
/// finished temporary file open that long, so a test can send its signal then.
fn test_pause() {
    if let Some(ms) = std::env::var("SNELL_TEST_PAUSE_BEFORE_RENAME_MS")
        .ok()
        .and_then(|v| v.parse::<u64>().ok())
    {
        let until = std::time::Instant::now() + std::time::Duration::from_millis(ms.min(60_000));
        while std::time::Instant::now() < until && !crate::interrupt::requested() {
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
    }
}

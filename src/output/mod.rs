//! Image files: one module per format, behind one small trait. Every writer goes
//! through [`write_atomically`], so a failed write never leaves a partial file.

mod exr;
mod json;
mod png;

pub use self::exr::{ExrWriter, read_exr_rgba};
pub use self::json::FilmJsonWriter;
pub use self::png::PngWriter;

use crate::film::Film;
use crate::settings::RenderSettings;
use std::io;
use std::path::Path;

/// What an image file records about how it was made.
#[derive(Clone, Debug)]
pub struct ImageInfo {
    pub scene: String,
    pub settings: RenderSettings,
    /// When true, alpha records coverage; otherwise every pixel is opaque.
    pub background_is_black: bool,
    /// The RGB space of the pixels.
    pub colour_space: crate::colour::ColourSpace,
    /// Scene wavelength sampling: the weight of the scene's emitters in the density.
    pub scene_weight: Option<f64>,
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
        path: std::path::PathBuf,
        #[source]
        source: io::Error,
    },
    #[error("cannot encode {}: {message}", path.display())]
    Encode { path: std::path::PathBuf, message: String },
}

/// Write `text` to `out` atomically (through [`write_atomically`]).
pub fn write_text_atomically(out: &Path, text: &str) -> Result<(), OutputError> {
    write_atomically(out, |tmp| {
        std::fs::write(tmp, text).map_err(|source| OutputError::Io {
            path: out.to_owned(),
            source,
        })
    })
}

/// Write through a temporary file beside `out`, then rename it into place.
pub fn write_atomically(out: &Path, write: impl FnOnce(&Path) -> Result<(), OutputError>) -> Result<(), OutputError> {
    let dir = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let tmp = dir.join(format!(".{name}.{}.partial", std::process::id()));
    let result = write(&tmp).and_then(|()| {
        std::fs::rename(&tmp, out).map_err(|source| OutputError::Io {
            path: out.to_owned(),
            source,
        })
    });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

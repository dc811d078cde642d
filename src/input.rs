//! Reading input files with limits: only regular files are read (not a folder, a
//! device such as /dev/zero, or a pipe that never ends), and none larger than its
//! kind's limit, checked before reading and again while reading (docs/reliability.md).

use std::io::Read;
use std::path::{Path, PathBuf};

/// The largest scene file (TOML or NFF).
pub const MAX_SCENE_BYTES: u64 = 1 << 30;
/// The largest OBJ mesh.
pub const MAX_MESH_BYTES: u64 = 2 << 30;
/// The largest EXR crop `snell merge` reads.
pub const MAX_EXR_BYTES: u64 = 8 << 30;
/// The largest spectrum CSV.
pub const MAX_TABLE_BYTES: u64 = 64 << 20;

#[derive(Debug, thiserror::Error)]
pub enum InputError {
    #[error("{} is {kind}, not a regular file; give the path of a file", path.display())]
    NotAFile { path: PathBuf, kind: &'static str },
    #[error("{} is larger than {limit} bytes, the most snell reads for {what}", path.display())]
    TooLarge {
        path: PathBuf,
        what: &'static str,
        limit: u64,
    },
    #[error("{} is not UTF-8 text (the first bad byte is at offset {offset})", path.display())]
    NotText { path: PathBuf, offset: usize },
    /// (The cause is part of the message, not a source, so a message that is turned
    /// into text keeps it, and a chain does not print it twice.)
    #[error("cannot read {}: {error}", path.display())]
    Io { path: PathBuf, error: std::io::Error },
}

/// The bytes of `path`, a regular file of at most `limit` bytes (`what` names the
/// kind of file in the message).
pub fn read_bytes(path: &Path, limit: u64, what: &'static str) -> Result<Vec<u8>, InputError> {
    let io = |error| InputError::Io {
        path: path.to_owned(),
        error,
    };
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.is_file() {
        return Err(InputError::NotAFile {
            path: path.to_owned(),
            kind: kind_of(&meta),
        });
    }
    let too_large = || InputError::TooLarge {
        path: path.to_owned(),
        what,
        limit,
    };
    if meta.len() > limit {
        return Err(too_large());
    }
    let file = std::fs::File::open(path).map_err(io)?;
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    // One byte past the limit tells a file that grew while it was read.
    file.take(limit + 1).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 > limit {
        return Err(too_large());
    }
    Ok(bytes)
}

/// The text of `path`, as [`read_bytes`], which must be UTF-8.
pub fn read_text(path: &Path, limit: u64, what: &'static str) -> Result<String, InputError> {
    String::from_utf8(read_bytes(path, limit, what)?).map_err(|e| InputError::NotText {
        path: path.to_owned(),
        offset: e.utf8_error().valid_up_to(),
    })
}

fn kind_of(meta: &std::fs::Metadata) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let t = meta.file_type();
        if t.is_char_device() || t.is_block_device() {
            return "a device";
        }
        if t.is_fifo() {
            return "a pipe";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    if meta.is_dir() { "a folder" } else { "not a file" }
}

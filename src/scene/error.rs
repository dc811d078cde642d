//! Errors from reading a scene, each naming the file and, where there is one, the
//! line and column of what was wrong.

use std::path::PathBuf;

/// A position in a scene file (1-based).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Location {
    pub line: usize,
    pub column: usize,
}

impl Location {
    /// The line and column of byte `offset` in `text`.
    pub fn of_offset(text: &str, offset: usize) -> Location {
        let before = &text[..offset.min(text.len())];
        let line = before.matches('\n').count() + 1;
        let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        Location { line, column }
    }
}

impl std::fmt::Display for Location {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(f, "{}:{}", self.line, self.column)
    }
}

#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The scene file could not be read.
    #[error(transparent)]
    Read(#[from] crate::input::InputError),
    /// A file that is not in a format snell reads.
    #[error("{}: {why}; snell reads TOML scenes (.toml, docs/scene-format.md), NFF scenes (.nff) and the course's .ray scenes (.ray)", path.display())]
    Unsupported { path: PathBuf, why: String },
    /// The file is not valid TOML, or a value has the wrong type or range.
    #[error("{}:{at}: {message}", path.display())]
    Syntax {
        path: PathBuf,
        at: Location,
        message: String,
    },
    /// A value that parsed but does not make a valid scene.
    #[error("{}:{at}: {message}", path.display())]
    Invalid {
        path: PathBuf,
        at: Location,
        message: String,
    },
    /// A value with no position (for example the camera as a whole).
    #[error("{}: {message}", path.display())]
    Scene { path: PathBuf, message: String },
    /// A referenced OBJ mesh could not be loaded.
    #[error("{}:{at}: cannot load mesh {}", path.display(), mesh.display())]
    Mesh {
        path: PathBuf,
        at: Location,
        mesh: PathBuf,
        #[source]
        source: Box<crate::geometry::MeshError>,
    },
}

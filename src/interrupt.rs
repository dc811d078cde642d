//! Ctrl-C and termination: SIGINT and SIGTERM (SIGHUP too, on Unix) set a flag that
//! the render loop and the file writers read. A render stops within a pixel's work;
//! a write in progress is abandoned before its rename, so the file it would have
//! replaced is left as it was. A second signal removes any temporary file now being
//! written and exits at once.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, Once};

/// The exit code after a signal: 128 + SIGINT, as shells report it.
pub const EXIT_CODE: i32 = 130;

static REQUESTED: AtomicBool = AtomicBool::new(false);
static TEMPORARY: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
static INSTALL: Once = Once::new();

/// Catch the signals from now on (once per process; later calls do nothing). If the
/// handler cannot be installed (another library holds it), signals keep their
/// default action, which leaves at worst a temporary file.
pub fn install() {
    INSTALL.call_once(|| {
        let _ = ctrlc::set_handler(|| {
            if REQUESTED.swap(true, Ordering::SeqCst) {
                // The second signal: the user does not want to wait.
                if let Ok(files) = TEMPORARY.lock() {
                    for f in files.iter() {
                        let _ = std::fs::remove_file(f);
                    }
                }
                std::process::exit(EXIT_CODE);
            }
        });
    });
}

/// Whether a signal has asked snell to stop.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}

/// The error that a stopped render or write returns.
#[derive(Debug, thiserror::Error)]
#[error("interrupted: {kept}")]
pub struct Interrupted {
    /// What was kept: which files are as they were, which were written.
    pub kept: String,
}

/// A temporary file being written: removed by a second signal, and by `drop`.
pub(crate) struct Temporary(pub PathBuf);

impl Temporary {
    pub(crate) fn new(path: PathBuf) -> Temporary {
        if let Ok(mut files) = TEMPORARY.lock() {
            files.push(path.clone());
        }
        Temporary(path)
    }

    /// The file was renamed into place: there is nothing left to remove.
    pub(crate) fn persisted(mut self) {
        self.forget();
        self.0 = PathBuf::new();
    }

    fn forget(&self) {
        if let Ok(mut files) = TEMPORARY.lock() {
            files.retain(|f| *f != self.0);
        }
    }
}

impl Drop for Temporary {
    fn drop(&mut self) {
        if !self.0.as_os_str().is_empty() {
            let _ = std::fs::remove_file(&self.0);
            self.forget();
        }
    }
}

//! Logging with `tracing` to a file, never to the terminal (the console owns it).
//! The filter comes from `RUST_LOG` (e.g. `RUST_LOG=scribe=debug`), default `info`.

use std::path::Path;

use tracing_appender::non_blocking::WorkerGuard;
use tracing_subscriber::EnvFilter;

/// Errors setting up the log file.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// The log file or its folder cannot be created.
    #[error("cannot open log file {path}: {source}")]
    Open {
        /// The log file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
}

/// Starts logging to `path` (appending); keep the guard alive until exit so lines are flushed.
pub fn init_file(path: &Path) -> Result<WorkerGuard, LogError> {
    let open_err = |source| LogError::Open { path: path.display().to_string(), source };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(open_err)?;
    }
    let file = std::fs::OpenOptions::new().create(true).append(true).open(path).map_err(open_err)?;
    let (writer, guard) = tracing_appender::non_blocking(file);
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("info"));
    // A second init (tests) keeps the first subscriber; that is fine.
    let _ = tracing_subscriber::fmt().with_env_filter(filter).with_ansi(false).with_writer(writer).try_init();
    Ok(guard)
}

//! The JSON report (schema_version 1): pretty-printed, to standard output at the end,
//! or to a file that is valid from the start.
//!
//! A report file is created (a valid report with no files yet) before any work and
//! rewritten atomically at most every [`PARTIAL_EVERY`] as files finish, so a long
//! batch can be watched and an interrupted one leaves a valid partial report
//! (hyperfine's intermediate exports).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use super::Exporter;
use crate::error::{Error, Result};
use crate::io::write_atomic;
use crate::report::{FileReport, Report};

/// Interval between partial rewrites of a report file.
pub const PARTIAL_EVERY: Duration = Duration::from_secs(2);

/// The JSON report, to standard output or a file.
pub struct JsonExporter {
    /// `None`: standard output.
    path: Option<PathBuf>,
    last_write: Instant,
}

impl JsonExporter {
    /// The report on standard output, written once at the end.
    pub fn stdout() -> Self {
        JsonExporter { path: None, last_write: Instant::now() }
    }

    /// The report in `path`, written at once as `empty`, then rewritten as files
    /// finish and at the end.
    pub fn create(path: &Path, empty: &Report) -> Result<Self> {
        write_file(path, empty)?;
        Ok(JsonExporter { path: Some(path.to_path_buf()), last_write: Instant::now() })
    }
}

impl Exporter for JsonExporter {
    fn file_done(&mut self, _: &FileReport, partial: &dyn Fn() -> Report) -> Result<()> {
        match &self.path {
            Some(p) if self.last_write.elapsed() >= PARTIAL_EVERY => {
                self.last_write = Instant::now();
                write_file(p, &partial())
            }
            _ => Ok(()),
        }
    }

    fn finish(&mut self, report: &Report) -> Result<()> {
        match &self.path {
            Some(p) => write_file(p, report),
            None => {
                let stdout = std::io::stdout();
                let mut lock = stdout.lock();
                serde_json::to_writer_pretty(&mut lock, report)
                    .map_err(std::io::Error::from)
                    .and_then(|_| lock.write_all(b"\n"))
                    .and_then(|_| lock.flush())
                    .map_err(|e| Error::io(Path::new("<stdout>"), e))
            }
        }
    }
}

/// Writes `report` to `path`, atomically.
fn write_file(path: &Path, report: &Report) -> Result<()> {
    write_atomic(path, |w| {
        serde_json::to_writer_pretty(&mut *w, report)?;
        w.write_all(b"\n")
    })
}

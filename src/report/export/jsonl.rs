//! JSON Lines: one [`FileReport`] per line, written and flushed as each file finishes,
//! so lines are in completion order (not sorted) and no summary object is written.
//! The outputs of `--shard` runs concatenate to the whole batch.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::Exporter;
use crate::error::{Error, Result};
use crate::report::{FileReport, Report};

/// One JSON object per file, to any writer.
pub struct JsonlExporter {
    out: Box<dyn Write + Send>,
    /// The name errors are reported on (`<stdout>` or the file).
    name: PathBuf,
}

impl JsonlExporter {
    /// Lines on standard output.
    pub fn stdout() -> Self {
        JsonlExporter::new(Box::new(std::io::stdout()), Path::new("<stdout>"))
    }

    /// Lines in a new (truncated) file at `path`.
    pub fn create(path: &Path) -> Result<Self> {
        let f = std::fs::File::create(path).map_err(|e| Error::io(path, e))?;
        Ok(JsonlExporter::new(Box::new(std::io::BufWriter::new(f)), path))
    }

    /// Lines on `out`; errors name `name`.
    pub fn new(out: Box<dyn Write + Send>, name: &Path) -> Self {
        JsonlExporter { out, name: name.to_path_buf() }
    }
}

impl Exporter for JsonlExporter {
    fn file_done(&mut self, file: &FileReport, _: &dyn Fn() -> Report) -> Result<()> {
        let out = &mut self.out;
        serde_json::to_writer(&mut *out, file)
            .map_err(std::io::Error::from)
            .and_then(|_| out.write_all(b"\n"))
            .and_then(|_| out.flush())
            .map_err(|e| Error::io(&self.name, e))
    }

    fn finish(&mut self, _: &Report) -> Result<()> {
        self.out.flush().map_err(|e| Error::io(&self.name, e))
    }
}

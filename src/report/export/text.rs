//! Linter-style lines (the default on a terminal, `--message-format human`): one line
//! per finding, `PATH: severity[CODE] message`, as each file finishes (completion
//! order); files without findings print nothing. Info findings are shown too.

use std::io::Write;
use std::path::Path;

use super::Exporter;
use crate::error::{Error, Result};
use crate::report::{FileReport, Report};

/// Lines to any writer (standard output in the binary).
pub struct TextExporter {
    out: Box<dyn Write + Send>,
}

impl TextExporter {
    /// Lines on standard output.
    pub fn stdout() -> Self {
        TextExporter { out: Box::new(std::io::stdout()) }
    }
}

impl Exporter for TextExporter {
    fn file_done(&mut self, file: &FileReport, _: &dyn Fn() -> Report) -> Result<()> {
        self.out
            .write_all(render(file).as_bytes())
            .and_then(|_| self.out.flush())
            .map_err(|e| Error::io(Path::new("<stdout>"), e))
    }

    fn finish(&mut self, _: &Report) -> Result<()> {
        Ok(())
    }
}

/// The lines of `file`.
pub fn render(file: &FileReport) -> String {
    let mut s = String::new();
    for f in &file.findings {
        let message = f.message.replace('\n', " ");
        s.push_str(&format!(
            "{}: {}[{}] {message}\n",
            file.path,
            f.severity.as_str(),
            f.code.as_str()
        ));
    }
    s
}

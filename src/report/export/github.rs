//! GitHub Actions annotations on standard error (`--annotations github`, or by
//! default when `GITHUB_ACTIONS=true`): a workflow command per finding,
//! `::error file=PATH,title=meshfix CODE::MESSAGE`, which the Actions runner turns into
//! an annotation on the file in the run's summary and the pull request.
//!
//! Errors become `::error`, warnings `::warning`; info findings (welded duplicate
//! vertices in every STL) are left out, since GitHub shows only the first few
//! annotations of each kind per step. A failed file's line is given where known.
//! Written as each file finishes, in completion order.

use std::io::Write;
use std::path::Path;

use super::Exporter;
use crate::error::{Error, Result};
use crate::report::{FileReport, Report, Severity};

/// Annotations to any writer (standard error in the binary).
pub struct GithubExporter {
    out: Box<dyn Write + Send>,
}

impl GithubExporter {
    /// Annotations on standard error.
    pub fn stderr() -> Self {
        GithubExporter { out: Box::new(std::io::stderr()) }
    }

    /// Annotations on `out`.
    pub fn new(out: Box<dyn Write + Send>) -> Self {
        GithubExporter { out }
    }
}

impl Exporter for GithubExporter {
    fn file_done(&mut self, file: &FileReport, _: &dyn Fn() -> Report) -> Result<()> {
        let text = render(file);
        self.out
            .write_all(text.as_bytes())
            .and_then(|_| self.out.flush())
            .map_err(|e| Error::io(Path::new("<stderr>"), e))
    }

    fn finish(&mut self, _: &Report) -> Result<()> {
        Ok(())
    }
}

/// The workflow commands of `file`'s findings.
pub fn render(file: &FileReport) -> String {
    let (path, object) = file.file_and_object();
    let mut s = String::new();
    for f in &file.findings {
        let command = match f.severity {
            Severity::Error => "error",
            Severity::Warning => "warning",
            Severity::Info => continue,
        };
        let mut props = format!("file={}", property(path));
        if let Some(line) = file.error.as_ref().and_then(|e| e.line) {
            if f.code.info().is_file_error() {
                props.push_str(&format!(",line={line}"));
            }
        }
        let title = match object {
            Some(o) => format!("meshfix {} ({o})", f.code.as_str()),
            None => format!("meshfix {}", f.code.as_str()),
        };
        props.push_str(&format!(",title={}", property(&title)));
        s.push_str(&format!("::{command} {props}::{}\n", data(&f.message)));
    }
    s
}

/// A workflow command's message: `%`, CR and LF escaped.
fn data(text: &str) -> String {
    text.replace('%', "%25").replace('\r', "%0D").replace('\n', "%0A")
}

/// A workflow command's property value: as [`data`], and `:` and `,` too.
fn property(text: &str) -> String {
    data(text).replace(':', "%3A").replace(',', "%2C")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_as_the_runner_expects() {
        assert_eq!(data("50% a\nb"), "50%25 a%0Ab");
        assert_eq!(property("a:b,c"), "a%3Ab%2Cc");
    }
}

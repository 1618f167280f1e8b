//! Linter-style lines (the default on a terminal, `--message-format human`): one line
//! per finding, `PATH: severity[CODE] message`, as each file finishes (completion
//! order); files without findings print nothing. Info findings are shown too.
//! Coloured (the severity, and the path in bold) when standard output is a terminal
//! and `NO_COLOR` is unset or empty (<https://no-color.org>).

use std::io::{IsTerminal, Write};
use std::path::Path;

use super::Exporter;
use crate::error::{Error, Result};
use crate::report::findings::Severity;
use crate::report::{FileReport, Report};

/// Lines to any writer (standard output in the binary).
pub struct TextExporter {
    out: Box<dyn Write + Send>,
    color: bool,
}

impl TextExporter {
    /// Lines on standard output, coloured on a terminal unless `NO_COLOR` is set.
    pub fn stdout() -> Self {
        let no_color = std::env::var_os("NO_COLOR").is_some_and(|v| !v.is_empty());
        let color = !no_color && std::io::stdout().is_terminal();
        TextExporter { out: Box::new(std::io::stdout()), color }
    }
}

impl Exporter for TextExporter {
    fn file_done(&mut self, file: &FileReport, _: &dyn Fn() -> Report) -> Result<()> {
        self.out
            .write_all(render(file, self.color).as_bytes())
            .and_then(|_| self.out.flush())
            .map_err(|e| Error::io(Path::new("<stdout>"), e))
    }

    fn finish(&mut self, _: &Report) -> Result<()> {
        Ok(())
    }
}

/// The lines of `file`, with ANSI colours when `color`.
pub fn render(file: &FileReport, color: bool) -> String {
    let mut s = String::new();
    for f in &file.findings {
        let (path, severity) = (file.path.as_str(), f.severity.as_str());
        // A file's error names the file first (the JSON message stands alone); the
        // line names it already.
        let file_name = path.split_once('#').map_or(path, |(file, _)| file);
        let message = f.message.replace('\n', " ");
        let message = message
            .strip_prefix(file_name)
            .and_then(|m| m.strip_prefix(": "))
            .unwrap_or(&message);
        let code = f.code.as_str();
        if color {
            // Bold path; red, yellow, cyan severities as compilers and linters use.
            let hue = match f.severity {
                Severity::Error => "31",
                Severity::Warning => "33",
                Severity::Info => "36",
            };
            s.push_str(&format!(
                "\x1b[1m{path}\x1b[0m: \x1b[1;{hue}m{severity}[{code}]\x1b[0m {message}\n"
            ));
        } else {
            s.push_str(&format!("{path}: {severity}[{code}] {message}\n"));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::findings::{Code, Finding};

    #[test]
    fn colours_only_on_request() {
        let mut file = FileReport::new("a.obj".into(), None);
        file.findings = vec![Finding {
            code: Code::OpenBoundary,
            severity: Severity::Warning,
            count: 3,
            message: "3 boundary edges\nin 1 loop".into(),
        }];
        assert_eq!(
            render(&file, false),
            "a.obj: warning[OPEN_BOUNDARY] 3 boundary edges in 1 loop\n"
        );
        let coloured = render(&file, true);
        assert!(
            coloured.contains("\x1b[1;33mwarning[OPEN_BOUNDARY]\x1b[0m"),
            "{coloured}"
        );
        assert!(coloured.starts_with("\x1b[1ma.obj\x1b[0m: "), "{coloured}");
    }
}

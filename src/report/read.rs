//! Reading reports back (`meshfix render`): JSON reports and JSONL streams, such as
//! the outputs of `--shard` jobs run on many machines, merged into one [`Report`].

use std::path::{Path, PathBuf};

use super::{summarize, FileReport, Report, Tool, SCHEMA_VERSION};
use crate::error::{Error, FormatError, Result};

/// The largest report file read (a JSON report of a million files is about 2 GB; a
/// larger one is refused instead of filling the memory).
pub const MAX_REPORT_BYTES: u64 = 4 << 30;

/// The reports in `paths`, merged: every file entry of each (a JSON report's `files`,
/// or one FileReport per non-empty line of a JSONL file), sorted by path, and the
/// summary recomputed (without `elapsed_s`: the runs were separate). The reports must
/// come from the same command; the first JSON report's `settings` are kept.
pub fn read_reports(paths: &[PathBuf]) -> Result<Report> {
    let mut command: Option<(String, &Path)> = None;
    let mut settings = None;
    let mut files: Vec<FileReport> = Vec::new();
    for path in paths {
        let (cmd, s, mut f) = read_one(path)?;
        if let Some(cmd) = cmd {
            match &command {
                Some((c, first)) if *c != cmd => {
                    return Err(Error::format(
                        path,
                        FormatError::invalid(format!(
                            "a `{cmd}` report cannot be merged with the `{c}` report {}",
                            first.display()
                        )),
                    ))
                }
                Some(_) => {}
                None => command = Some((cmd, path)),
            }
        }
        if settings.is_none() {
            settings = s;
        }
        files.append(&mut f);
    }
    // A JSONL stream carries no command: a flow entry has `flow`.
    let command = command.map(|(c, _)| c).unwrap_or_else(|| {
        if files.iter().any(|f| f.flow.is_some()) { "flow" } else { "check" }.to_string()
    });
    files.sort_by(|a, b| a.path.cmp(&b.path));
    let summary = summarize(&files);
    Ok(Report {
        schema_version: SCHEMA_VERSION,
        tool: Tool::default(),
        command,
        settings: settings.unwrap_or_default(),
        files,
        summary,
    })
}

type One = (
    Option<String>,
    Option<std::collections::BTreeMap<String, serde_json::Value>>,
    Vec<FileReport>,
);

fn read_one(path: &Path) -> Result<One> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if meta.len() > MAX_REPORT_BYTES {
        return Err(Error::format(
            path,
            FormatError::invalid(format!("larger than {MAX_REPORT_BYTES} bytes")),
        ));
    }
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let first = text.trim_start();
    if first.is_empty() {
        return Ok((None, None, Vec::new()));
    }
    // A JSON report (compact or pretty) parses whole; otherwise a file whose first
    // line is a complete JSON value is a JSONL stream, one FileReport per line.
    let whole: std::result::Result<Report, _> = serde_json::from_str(&text);
    let first_line = first.lines().next().unwrap_or("");
    match whole {
        Ok(r) => Ok((Some(r.command), Some(r.settings), r.files)),
        Err(_) if serde_json::from_str::<serde_json::Value>(first_line).is_ok() => {
            let mut files = Vec::new();
            for (i, line) in text.lines().enumerate() {
                if line.trim().is_empty() {
                    continue;
                }
                let f: FileReport = serde_json::from_str(line).map_err(|e| {
                    Error::format(
                        path,
                        FormatError::parse(format!("not a meshfix FileReport: {e}"))
                            .at_line(i as u64 + 1),
                    )
                })?;
                files.push(f);
            }
            Ok((None, None, files))
        }
        Err(e) => Err(Error::format(
            path,
            FormatError::parse(format!("not a meshfix report: {e}"))
                .at_line(e.line() as u64),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jsonl_and_json_merge_and_bad_lines_are_named() {
        let dir = tempfile::tempdir().unwrap();
        let line = |p: &str, st: &str| {
            format!("{{\"path\":\"{p}\",\"status\":\"{st}\",\"findings\":[]}}\n")
        };
        let a = dir.path().join("a.jsonl");
        std::fs::write(&a, line("z.obj", "ok") + &line("b.obj", "failed")).unwrap();
        let b = dir.path().join("b.jsonl");
        std::fs::write(&b, line("m.obj", "ok")).unwrap();
        let r = read_reports(&[a.clone(), b]).unwrap();
        let paths: Vec<&str> = r.files.iter().map(|f| f.path.as_str()).collect();
        assert_eq!(paths, ["b.obj", "m.obj", "z.obj"]);
        assert_eq!((r.summary.files, r.summary.ok, r.summary.failed), (3, 2, 1));
        let bad = dir.path().join("bad.jsonl");
        std::fs::write(&bad, line("a.obj", "ok") + "{\"path\": 3}\n").unwrap();
        let e = read_reports(&[bad]).unwrap_err();
        assert_eq!(e.line(), Some(2), "{e}");
        assert!(e.message().contains("bad.jsonl"), "{}", e.message());
    }
}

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
/// summary recomputed (without `elapsed_s`: the runs were separate). The first JSON
/// report's `settings` are kept (each JSON report's own `MOVED_FAR` threshold stays
/// with its entries, [`FileReport::moved_far`]); the merge is complete only when
/// every JSON report in it is.
///
/// Refused, naming the files: a report given twice (the same file under two names
/// too), two reports that hold the same file entry (a shard merged twice), and
/// reports of different commands — a JSONL stream carries no command, so its command
/// is read from its entries: a successful `flow` entry always has `flow`, a
/// successful `check` entry never has.
pub fn read_reports(paths: &[PathBuf]) -> Result<Report> {
    let mut command: Option<(String, &Path)> = None;
    let mut settings = None;
    let mut complete = true;
    let mut interrupted = None;
    let mut files: Vec<FileReport> = Vec::new();
    // Where each entry came from, by path, to name both reports of a repeated entry.
    let mut origin: std::collections::HashMap<String, &Path> =
        std::collections::HashMap::new();
    let mut seen: Vec<(PathBuf, &Path)> = Vec::new();
    for path in paths {
        let same = path.canonicalize().unwrap_or_else(|_| path.clone());
        if let Some((_, first)) = seen.iter().find(|(c, _)| *c == same) {
            return Err(invalid(
                path,
                format!(
                    "given twice (also as {}): each report is merged once",
                    first.display()
                ),
            ));
        }
        seen.push((same, path));
        let one = read_one(path)?;
        let cmd = one.command.clone().or_else(|| command_of_entries(&one.files));
        if let Some(cmd) = cmd {
            match &command {
                Some((c, first)) if *c != cmd => {
                    return Err(invalid(
                        path,
                        format!(
                            "a `{cmd}` report cannot be merged with the `{c}` report {}",
                            first.display()
                        ),
                    ))
                }
                Some(_) => {}
                None => command = Some((cmd, path)),
            }
        }
        // The threshold the report's findings were made with (an older report's
        // default): the page's red marking follows it, file by file.
        let moved_far = one
            .settings
            .as_ref()
            .map(|s| super::findings::Thresholds::of_settings(s).moved_far);
        if settings.is_none() {
            settings = one.settings;
        }
        complete &= one.complete;
        interrupted = interrupted.or(one.interrupted);
        for mut f in one.files {
            f.moved_far = moved_far;
            if let Some(first) = origin.insert(f.path.clone(), path) {
                let also = if first == path.as_path() {
                    "twice in it".to_string()
                } else {
                    format!("also in {}", first.display())
                };
                return Err(invalid(
                    path,
                    format!(
                        "the entry {} is {also}: a report or shard is merged once",
                        f.path
                    ),
                ));
            }
            files.push(f);
        }
    }
    let command = command.map_or_else(|| "check".to_string(), |(c, _)| c);
    files.sort_by(|a, b| a.path.cmp(&b.path));
    let summary = summarize(&files);
    Ok(Report {
        schema_version: SCHEMA_VERSION,
        tool: Tool::default(),
        command,
        settings: settings.unwrap_or_default(),
        complete,
        interrupted,
        files,
        summary,
    })
}

fn invalid(path: &Path, message: String) -> Error {
    Error::format(path, FormatError::invalid(message))
}

/// The command of a JSONL stream's entries: `flow` when one has flow statistics or an
/// output, `check` when a successful one has neither, unknown when every entry failed
/// before either command did anything of its own.
fn command_of_entries(files: &[FileReport]) -> Option<String> {
    if files.iter().any(|f| f.flow.is_some() || f.output.is_some()) {
        Some("flow".into())
    } else if files.iter().any(|f| f.status == super::Status::Ok) {
        Some("check".into())
    } else {
        None
    }
}

/// One report file's contents.
struct One {
    command: Option<String>,
    settings: Option<std::collections::BTreeMap<String, serde_json::Value>>,
    complete: bool,
    interrupted: Option<String>,
    files: Vec<FileReport>,
}

impl One {
    /// A JSONL stream's entries (no command, no settings; taken as complete).
    fn lines(files: Vec<FileReport>) -> One {
        One { command: None, settings: None, complete: true, interrupted: None, files }
    }
}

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
        return Ok(One::lines(Vec::new()));
    }
    // A JSON report (compact or pretty) parses whole; otherwise a file whose first
    // line is a complete JSON value is a JSONL stream, one FileReport per line.
    let whole: std::result::Result<Report, _> = serde_json::from_str(&text);
    let first_line = first.lines().next().unwrap_or("");
    match whole {
        Ok(r) => Ok(One {
            command: Some(r.command),
            settings: Some(r.settings),
            complete: r.complete,
            interrupted: r.interrupted,
            files: r.files,
        }),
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
            Ok(One::lines(files))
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

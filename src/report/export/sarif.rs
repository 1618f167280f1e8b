//! SARIF 2.1.0 (`--sarif FILE`), the format GitHub code scanning and other static
//! analysis viewers read (OASIS SARIF 2.1.0, §3).
//!
//! One run; the driver lists one rule per finding code ([`CODES`], with its default
//! severity as `defaultConfiguration.level`); every finding of every file is one
//! result with the rule, its level (`error`, `warning`, `note` for info), its message
//! and the file as `physicalLocation.artifactLocation.uri` (relative paths stay
//! relative, resolved against `%SRCROOT%`; a failed file's line or byte offset becomes
//! its `region`). A scene object is a `logicalLocation` of its file. The finding's
//! count is in `properties.count`. Written once, atomically, when the batch ends.

use std::path::{Path, PathBuf};

use serde_json::{json, Value};

use super::Exporter;
use crate::error::Result;
use crate::io::write_atomic;
use crate::report::findings::CODES;
use crate::report::{FileReport, Report, Severity};

/// The SARIF file of a run.
pub struct SarifExporter {
    path: PathBuf,
}

impl SarifExporter {
    /// The SARIF log in `path`.
    pub fn new(path: &Path) -> Self {
        SarifExporter { path: path.to_path_buf() }
    }
}

impl Exporter for SarifExporter {
    fn file_done(&mut self, _: &FileReport, _: &dyn Fn() -> Report) -> Result<()> {
        Ok(())
    }

    fn finish(&mut self, report: &Report) -> Result<()> {
        let log = render(report);
        write_atomic(&self.path, |w| {
            serde_json::to_writer_pretty(&mut *w, &log)?;
            w.write_all(b"\n")
        })
    }
}

/// SARIF's level of a severity.
fn level(s: Severity) -> &'static str {
    match s {
        Severity::Error => "error",
        Severity::Warning => "warning",
        Severity::Info => "note",
    }
}

/// The SARIF log of `report`.
pub fn render(report: &Report) -> Value {
    let rules: Vec<Value> = CODES
        .iter()
        .map(|c| {
            json!({
                "id": c.code.as_str(),
                "name": pascal(c.code.as_str()),
                "shortDescription": {"text": c.meaning},
                "help": {"text": c.fix},
                "defaultConfiguration": {"level": level(c.severity)},
            })
        })
        .collect();
    let mut results = Vec::new();
    for f in &report.files {
        let (file, object) = f.file_and_object();
        for finding in &f.findings {
            let index = CODES.iter().position(|c| c.code == finding.code).unwrap_or(0);
            let mut physical = json!({
                "artifactLocation": {"uri": uri(file), "uriBaseId": "%SRCROOT%"},
            });
            if let Some(e) =
                f.error.as_ref().filter(|_| finding.code.info().is_file_error())
            {
                if let Some(line) = e.line.filter(|&l| l >= 1) {
                    physical["region"] = json!({"startLine": line});
                } else if let Some(offset) = e.offset {
                    physical["region"] = json!({"byteOffset": offset});
                }
            }
            let mut location = json!({"physicalLocation": physical});
            if let Some(o) = object {
                location["logicalLocations"] = json!([{"name": o, "kind": "object"}]);
            }
            results.push(json!({
                "ruleId": finding.code.as_str(),
                "ruleIndex": index,
                "level": level(finding.severity),
                "message": {"text": finding.message},
                "locations": [location],
                "properties": {"count": finding.count},
            }));
        }
    }
    json!({
        "$schema": "https://json.schemastore.org/sarif-2.1.0.json",
        "version": "2.1.0",
        "runs": [{
            "tool": {"driver": {
                "name": "meshfix",
                "version": report.tool.version,
                "semanticVersion": report.tool.version,
                "rules": rules,
            }},
            "automationDetails": {"id": format!("meshfix/{}/", report.command)},
            "columnKind": "unicodeCodePoints",
            "results": results,
        }],
    })
}

/// `SELF_INTERSECTION` → `SelfIntersection` (a rule's readable `name`).
fn pascal(code: &str) -> String {
    code.split('_')
        .map(|w| {
            let mut c = w.chars();
            c.next().map_or(String::new(), |f| {
                f.to_string() + &c.as_str().to_ascii_lowercase()
            })
        })
        .collect()
}

/// `path` (with `/` separators) as a URI reference: every byte outside RFC 3986's
/// unreserved characters and `/` percent-encoded, so spaces, `#`, `%` and non-ASCII
/// names stay one path.
pub fn uri(path: &str) -> String {
    let mut s = String::with_capacity(path.len());
    for b in path.bytes() {
        if b.is_ascii_alphanumeric() || matches!(b, b'-' | b'.' | b'_' | b'~' | b'/') {
            s.push(b as char);
        } else {
            s.push_str(&format!("%{b:02X}"));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uris_and_names() {
        assert_eq!(uri("a b/c#d%.obj"), "a%20b/c%23d%25.obj");
        assert_eq!(uri("é.stl"), "%C3%A9.stl");
        assert_eq!(pascal("SELF_INTERSECTION"), "SelfIntersection");
    }
}

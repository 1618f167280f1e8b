//! JUnit XML (`--junit FILE`): one `<testcase>` per file (per object of a scene), as
//! GitLab, Jenkins, Azure Pipelines and CircleCI show test results.
//!
//! There is no single JUnit standard; this follows the common subset those consumers
//! read (the Ant/Jenkins `junit-10.xsd` shape): `<testsuites>` → one `<testsuite>`
//! named after the command → `<testcase name="PATH" classname="meshfix.COMMAND">`. A
//! file fails when a finding trips `--fail-on`: one `<failure type="CODE"
//! message="…">` whose text lists those findings; every finding is also listed in
//! `<system-out>`. `time` attributes are left out under `--no-timings`. Written once,
//! atomically, when the batch ends.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::Exporter;
use crate::config::FailOn;
use crate::error::Result;
use crate::io::write_atomic;
use crate::report::{FileReport, Finding, Report};

/// The JUnit file of a run.
pub struct JunitExporter {
    path: PathBuf,
    fail_on: FailOn,
}

impl JunitExporter {
    /// The JUnit XML in `path`, judged by `fail_on`.
    pub fn new(path: &Path, fail_on: FailOn) -> Self {
        JunitExporter { path: path.to_path_buf(), fail_on }
    }
}

impl Exporter for JunitExporter {
    fn file_done(&mut self, _: &FileReport, _: &dyn Fn() -> Report) -> Result<()> {
        Ok(())
    }

    fn finish(&mut self, report: &Report) -> Result<()> {
        let xml = render(report, &self.fail_on);
        write_atomic(&self.path, |w| w.write_all(xml.as_bytes()))
    }
}

/// The JUnit XML of `report`.
pub fn render(report: &Report, fail_on: &FailOn) -> String {
    fn tripping<'a>(f: &'a FileReport, fail_on: &FailOn) -> Vec<&'a Finding> {
        f.findings.iter().filter(|x| fail_on.selects(x)).collect()
    }
    let failures =
        report.files.iter().filter(|f| !tripping(f, fail_on).is_empty()).count();
    let time = |t: Option<f64>| t.map_or(String::new(), |t| format!(" time=\"{t:.3}\""));
    let mut s = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let suite = format!("meshfix {}", report.command);
    let counts =
        format!("tests=\"{}\" failures=\"{failures}\" errors=\"0\"", report.files.len());
    let elapsed = time(report.summary.elapsed_s);
    let _ = writeln!(s, "<testsuites name=\"meshfix\" {counts}{elapsed}>");
    let _ = writeln!(
        s,
        "  <testsuite name=\"{}\" {counts} skipped=\"0\"{elapsed}>",
        escape(&suite)
    );
    let _ = writeln!(
        s,
        "    <properties>\n      <property name=\"fail_on\" value=\"{}\"/>\n      \
         <property name=\"version\" value=\"{}\"/>\n    </properties>",
        escape(&fail_on.names().join(",")),
        escape(&report.tool.version)
    );
    let classname = format!("meshfix.{}", report.command);
    for f in &report.files {
        let _ = write!(
            s,
            "    <testcase name=\"{}\" classname=\"{}\"{}",
            escape(&f.path),
            escape(&classname),
            time(f.elapsed_s)
        );
        if f.findings.is_empty() {
            s.push_str("/>\n");
            continue;
        }
        s.push_str(">\n");
        let trip = tripping(f, fail_on);
        if let Some(first) = trip.first() {
            let message = if trip.len() == 1 {
                first.message.clone()
            } else {
                format!("{} (and {} more findings)", first.message, trip.len() - 1)
            };
            let _ = writeln!(
                s,
                "      <failure type=\"{}\" message=\"{}\">{}</failure>",
                first.code.as_str(),
                escape(&message),
                escape(&lines(&trip))
            );
        }
        let all: Vec<&Finding> = f.findings.iter().collect();
        let _ = writeln!(s, "      <system-out>{}</system-out>", escape(&lines(&all)));
        s.push_str("    </testcase>\n");
    }
    s.push_str("  </testsuite>\n</testsuites>\n");
    s
}

/// One line per finding: `severity CODE (count): message`.
fn lines(findings: &[&Finding]) -> String {
    let mut s = String::new();
    for f in findings {
        let _ = writeln!(
            s,
            "{} {} ({}): {}",
            f.severity.as_str(),
            f.code.as_str(),
            f.count,
            f.message
        );
    }
    s
}

/// `text` as XML 1.0 character data or attribute value: the five special characters
/// escaped, characters XML 1.0 cannot hold (most controls) replaced by U+FFFD.
pub fn escape(text: &str) -> String {
    let mut s = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => s.push_str("&amp;"),
            '<' => s.push_str("&lt;"),
            '>' => s.push_str("&gt;"),
            '"' => s.push_str("&quot;"),
            '\'' => s.push_str("&apos;"),
            '\n' => s.push_str("&#10;"),
            '\r' => s.push_str("&#13;"),
            '\t' => s.push_str("&#9;"),
            c if (c as u32) < 0x20 || c == '\u{FFFE}' || c == '\u{FFFF}' => {
                s.push('\u{FFFD}')
            }
            c => s.push(c),
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_what_xml_cannot_hold() {
        assert_eq!(escape("a<b>&\"c'\u{1}"), "a&lt;b&gt;&amp;&quot;c&apos;\u{FFFD}");
        assert_eq!(escape("x\ny"), "x&#10;y");
    }
}

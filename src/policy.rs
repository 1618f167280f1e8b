//! `meshfix.toml`: per-path severities and ignores of finding codes, as linters
//! configure their rules (ruff's `per-file-ignores`, eslint's `overrides`).
//!
//! ```toml
//! # Optional: what --fail-on says when the flag is not given.
//! fail-on = "error,intersecting"
//!
//! # Every path.
//! [severity]
//! DUPLICATE_VERTEX = "ignore"
//!
//! # Paths matching any glob; a later table wins over an earlier one and over
//! # [severity].
//! [[override]]
//! paths = ["legacy/**", "*.stl"]
//! severity = { OPEN_BOUNDARY = "ignore", NON_MANIFOLD_EDGE = "info" }
//! ```
//!
//! A level is `"error"`, `"warning"`, `"info"` or `"ignore"` (the finding is left out
//! of the report and trips nothing). Globs (globset's syntax) match a file's path
//! relative to the folder of the `meshfix.toml`, with `/` separators: `*` stays within
//! one folder, `**` crosses folders, and a glob without a `/` matches the file name
//! at any depth (as in `.gitignore`). A scene's objects (`scene.glb#Body`) share the
//! scene file's path. Unknown keys, codes and levels are errors naming the file and
//! line: a misspelt rule must not pass silently.
//!
//! The binary finds `meshfix.toml` in the working directory or the nearest folder
//! above it ([`find`]), or takes `--config FILE`; `--no-config` uses none.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use globset::{Glob, GlobBuilder, GlobSet, GlobSetBuilder};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::io::display_path;
use crate::report::{Code, Finding, Severity};

/// The name the binary looks for.
pub const FILE_NAME: &str = "meshfix.toml";

/// Largest `meshfix.toml` read (a configuration, not a data file).
const MAX_BYTES: u64 = 1 << 20;

/// What a finding's code becomes under a rule.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Level {
    /// Left out of the report.
    Ignore,
    /// [`Severity::Info`].
    Info,
    /// [`Severity::Warning`].
    Warning,
    /// [`Severity::Error`].
    Error,
}

impl Level {
    fn severity(self) -> Option<Severity> {
        match self {
            Level::Ignore => None,
            Level::Info => Some(Severity::Info),
            Level::Warning => Some(Severity::Warning),
            Level::Error => Some(Severity::Error),
        }
    }
}

/// One table of levels and the paths it applies to (all paths when `paths` is empty).
#[derive(Clone, Debug)]
pub struct Rule {
    /// The globs as written.
    pub paths: Vec<String>,
    /// The level of each code it names.
    pub levels: BTreeMap<Code, Level>,
    matcher: GlobSet,
}

/// Severity changes and ignores by path; the default is none (every code at its
/// default severity, [`crate::report::findings::CODES`]).
#[derive(Clone, Debug, Default)]
pub struct Policy {
    /// The file it was read from.
    pub source: Option<PathBuf>,
    /// The folder paths are matched from (the file's folder, made absolute).
    pub root: PathBuf,
    /// `[severity]` first, then every `[[override]]` in file order; later ones win.
    pub rules: Vec<Rule>,
    /// The file's `fail-on`, for when `--fail-on` is not given.
    pub fail_on: Option<String>,
}

impl PartialEq for Policy {
    fn eq(&self, other: &Self) -> bool {
        self.source == other.source
            && self.root == other.root
            && self.fail_on == other.fail_on
            && self.rules.len() == other.rules.len()
            && self
                .rules
                .iter()
                .zip(&other.rules)
                .all(|(a, b)| a.paths == b.paths && a.levels == b.levels)
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
struct FileShape {
    fail_on: Option<String>,
    #[serde(default)]
    severity: BTreeMap<String, Level>,
    #[serde(default, rename = "override")]
    overrides: Vec<OverrideShape>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct OverrideShape {
    paths: Vec<String>,
    #[serde(default)]
    severity: BTreeMap<String, Level>,
}

/// The `meshfix.toml` in `dir` or the nearest folder above it.
pub fn find(dir: &Path) -> Option<PathBuf> {
    dir.ancestors().map(|d| d.join(FILE_NAME)).find(|p| p.is_file())
}

impl Policy {
    /// Reads the policy in `path` ([`Error::InvalidConfig`] naming the file and the
    /// line for anything it does not understand).
    pub fn load(path: &Path) -> Result<Policy> {
        let bad = |msg: String| {
            Error::InvalidConfig(crate::config::ConfigError::Policy {
                path: display_path(path),
                message: msg,
            })
        };
        let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
        if !meta.is_file() {
            return Err(bad("not a regular file".into()));
        }
        if meta.len() > MAX_BYTES {
            return Err(bad(format!("larger than {MAX_BYTES} bytes")));
        }
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let root = std::path::absolute(path)
            .ok()
            .and_then(|p| p.parent().map(Path::to_path_buf))
            .unwrap_or_default();
        let mut policy = Policy::parse(&text, root).map_err(bad)?;
        policy.source = Some(path.to_path_buf());
        Ok(policy)
    }

    /// Parses the text of a `meshfix.toml` whose globs match from `root`.
    pub fn parse(text: &str, root: PathBuf) -> std::result::Result<Policy, String> {
        let shape: FileShape = toml::from_str(text).map_err(|e| {
            // toml's message names the line and column and quotes the line.
            e.to_string().trim_end().to_string()
        })?;
        if let Some(f) = &shape.fail_on {
            crate::config::FailOn::parse(f).map_err(|e| format!("fail-on: {e}"))?;
        }
        let mut rules = vec![rule(Vec::new(), &shape.severity, "[severity]")?];
        for (k, o) in shape.overrides.iter().enumerate() {
            if o.paths.is_empty() {
                return Err(format!("[[override]] {}: paths is empty", k + 1));
            }
            let at = format!("[[override]] {}", k + 1);
            rules.push(rule(o.paths.clone(), &o.severity, &at)?);
        }
        rules.retain(|r| !r.levels.is_empty());
        Ok(Policy { source: None, root, rules, fail_on: shape.fail_on })
    }

    /// `findings` of the file at `path` (as found: relative to the working directory,
    /// or absolute) under this policy: severities changed, ignored ones removed.
    pub fn apply(&self, path: &Path, mut findings: Vec<Finding>) -> Vec<Finding> {
        if self.rules.is_empty() {
            return findings;
        }
        let relative = self.relative(path);
        let name = relative.rsplit('/').next().unwrap_or(&relative).to_string();
        let applies: Vec<&Rule> = self
            .rules
            .iter()
            .filter(|r| {
                r.paths.is_empty()
                    || r.matcher.is_match(&relative)
                    || r.matcher.is_match(&name)
            })
            .collect();
        findings.retain_mut(|f| {
            let level = applies.iter().rev().find_map(|r| r.levels.get(&f.code));
            match level.map(|l| l.severity()) {
                None => true,
                Some(None) => false,
                Some(Some(s)) => {
                    f.severity = s;
                    true
                }
            }
        });
        findings
    }

    /// `path` relative to [`Policy::root`] with `/` separators (as given when it lies
    /// outside).
    fn relative(&self, path: &Path) -> String {
        let abs = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
        let rel = abs.strip_prefix(&self.root).unwrap_or(path);
        display_path(rel)
    }

    /// The rules for the report's `settings`.
    pub fn settings(&self) -> Vec<RuleSettings> {
        self.rules
            .iter()
            .map(|r| RuleSettings {
                paths: r.paths.clone(),
                severity: r
                    .levels
                    .iter()
                    .map(|(c, l)| (c.as_str().to_string(), *l))
                    .collect(),
            })
            .collect()
    }
}

/// A rule as `settings.severity_rules` shows it.
#[derive(Clone, Debug, Serialize)]
pub struct RuleSettings {
    /// Its globs (empty: every path).
    pub paths: Vec<String>,
    /// Code → level.
    pub severity: BTreeMap<String, Level>,
}

fn rule(
    paths: Vec<String>,
    levels: &BTreeMap<String, Level>,
    at: &str,
) -> std::result::Result<Rule, String> {
    let mut out = BTreeMap::new();
    for (name, level) in levels {
        let code = Code::from_name(name).ok_or_else(|| {
            format!("{at}: unknown finding code '{name}' (meshfix codes lists them)")
        })?;
        out.insert(code, *level);
    }
    let mut set = GlobSetBuilder::new();
    for p in &paths {
        set.add(glob(p).map_err(|e| format!("{at}: bad glob '{p}': {e}"))?);
    }
    let matcher = set.build().map_err(|e| format!("{at}: {e}"))?;
    Ok(Rule { paths, levels: out, matcher })
}

fn glob(p: &str) -> std::result::Result<Glob, globset::Error> {
    GlobBuilder::new(p).literal_separator(true).backslash_escape(true).build()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn finding(code: Code) -> Finding {
        Finding { code, severity: code.info().severity, count: 1, message: String::new() }
    }

    fn codes(f: &[Finding]) -> Vec<(Code, Severity)> {
        f.iter().map(|f| (f.code, f.severity)).collect()
    }

    #[test]
    fn later_rules_win_and_ignore_removes() {
        let root = PathBuf::from("/work/assets");
        let p = Policy::parse(
            r#"
            [severity]
            DUPLICATE_VERTEX = "ignore"
            OPEN_BOUNDARY = "error"

            [[override]]
            paths = ["legacy/**"]
            severity = { OPEN_BOUNDARY = "ignore", NON_MANIFOLD_EDGE = "info" }

            [[override]]
            paths = ["*.stl"]
            severity = { OPEN_BOUNDARY = "warning" }
            "#,
            root,
        )
        .unwrap();
        let all = || {
            vec![
                finding(Code::OpenBoundary),
                finding(Code::NonManifoldEdge),
                finding(Code::DuplicateVertex),
            ]
        };
        let top = p.apply(Path::new("/work/assets/a.obj"), all());
        assert_eq!(
            codes(&top),
            [
                (Code::OpenBoundary, Severity::Error),
                (Code::NonManifoldEdge, Severity::Warning)
            ]
        );
        let legacy = p.apply(Path::new("/work/assets/legacy/x/b.obj"), all());
        assert_eq!(codes(&legacy), [(Code::NonManifoldEdge, Severity::Info)]);
        // A glob without a slash matches the name at any depth; the later rule wins.
        let stl = p.apply(Path::new("/work/assets/legacy/c.stl"), all());
        assert_eq!(
            codes(&stl),
            [
                (Code::OpenBoundary, Severity::Warning),
                (Code::NonManifoldEdge, Severity::Info)
            ]
        );
        // Outside the root: matched as given.
        let out = p.apply(Path::new("/elsewhere/legacy/d.obj"), all());
        assert_eq!(codes(&out)[0], (Code::OpenBoundary, Severity::Error));
    }

    #[test]
    fn mistakes_are_errors_naming_where() {
        let root = PathBuf::from("/r");
        let e = Policy::parse("[severity]\nOPEN_BOUNDRY = \"ignore\"\n", root.clone())
            .unwrap_err();
        assert!(e.contains("OPEN_BOUNDRY"), "{e}");
        let e = Policy::parse("[severity]\nOPEN_BOUNDARY = \"loud\"\n", root.clone())
            .unwrap_err();
        assert!(e.contains("line 2"), "{e}");
        let e = Policy::parse("colour = 1\n", root.clone()).unwrap_err();
        assert!(e.contains("colour"), "{e}");
        let e =
            Policy::parse("[[override]]\npaths = [\"a/[\"]\n", root.clone()).unwrap_err();
        assert!(e.contains("bad glob"), "{e}");
        let e = Policy::parse("fail-on = \"sometimes\"\n", root).unwrap_err();
        assert!(e.contains("sometimes"), "{e}");
    }
}

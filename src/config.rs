//! What a run does, checked in one place (ripgrep's low args → high args).
//!
//! The binary turns its flags into a [`Config`]; a library user builds one with
//! [`Config::new`] (or [`Config::check`]) and sets the public fields. Either way
//! [`Config::validate`] is the one place where a configuration is accepted or
//! rejected with a [`ConfigError`], and [`crate::pipeline::run_batch`] calls it before
//! doing anything, so no configuration can make the batch panic.
//!
//! A configuration has a common part (inputs, threads, report, exit-code policy,
//! limits) and a per-command part, [`CommandConfig`]: adding a command is adding one
//! variant here, one step in [`crate::commands`] and one set of flags in the binary.
//! The report's `settings` are serialized from [`Settings`], built from the config.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

use serde::Serialize;

use crate::flow::FlowParams;
use crate::io::{display_path, Format};
use crate::report::{Code, FileReport, Finding, Severity};

/// Findings that can make the exit code 1 (`--fail-on`): codes, severities and the
/// group names that came before codes (each a set of codes).
///
/// | item | selects |
/// |---|---|
/// | `error` | a failed file or export: `IO_ERROR`, `PARSE_ERROR`, `INVALID_MESH`, `TIMEOUT`, `NUMERICAL_FAILURE`, `INTERNAL_ERROR`, `EXPORT_FAILED` |
/// | `intersecting` | `SELF_INTERSECTION`, `COMPONENTS_INTERSECT` |
/// | `open` | `OPEN_BOUNDARY` |
/// | `non-manifold` | `NON_MANIFOLD_EDGE`, `NON_MANIFOLD_VERTEX` |
/// | `degenerate` | `DEGENERATE_FACE` |
/// | a code (`DUPLICATE_FACE`) | that code |
/// | `severity:error`, `severity:warning`, `severity:info` | every finding at or above that severity (after `meshfix.toml`) |
/// | `none` | nothing |
///
/// A finding that `meshfix.toml` ignores is not in the report and trips nothing.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FailOn {
    /// The codes selected by name or group.
    pub codes: std::collections::BTreeSet<Code>,
    /// Every finding at or above this severity is selected.
    pub severity: Option<Severity>,
    /// The items as given (normalized, in order, without repeats), for `settings`.
    items: Vec<String>,
}

/// The `--fail-on` groups and the codes each stands for.
const FAIL_ON_GROUPS: &[(&str, &[Code])] = &[
    (
        "error",
        &[
            Code::IoError,
            Code::ParseError,
            Code::InvalidMesh,
            Code::Timeout,
            Code::NumericalFailure,
            Code::InternalError,
            Code::ExportFailed,
            Code::Interrupted,
        ],
    ),
    ("intersecting", &[Code::SelfIntersection, Code::ComponentsIntersect]),
    ("open", &[Code::OpenBoundary]),
    ("non-manifold", &[Code::NonManifoldEdge, Code::NonManifoldVertex]),
    ("degenerate", &[Code::DegenerateFace]),
];

impl Default for FailOn {
    /// `error,intersecting`.
    fn default() -> Self {
        FailOn::parse("error,intersecting").expect("valid")
    }
}

impl FailOn {
    /// Nothing selected (`--fail-on none`).
    pub fn none() -> Self {
        FailOn { codes: Default::default(), severity: None, items: Vec::new() }
    }

    /// Parses a comma-separated list (`"error,open"`, `"DUPLICATE_FACE"`,
    /// `"severity:warning"`); `"none"` or an empty list selects nothing.
    pub fn parse(list: &str) -> Result<FailOn, ConfigError> {
        let mut f = FailOn::none();
        for item in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            if item == "none" {
                continue;
            }
            if let Some((_, codes)) = FAIL_ON_GROUPS.iter().find(|(n, _)| *n == item) {
                f.codes.extend(codes.iter().copied());
            } else if let Some(code) = Code::from_name(item) {
                f.codes.insert(code);
            } else if let Some(level) =
                item.strip_prefix("severity:").and_then(Severity::from_name)
            {
                f.severity = Some(f.severity.map_or(level, |s| s.min(level)));
            } else {
                return Err(ConfigError::UnknownFailOn(item.to_string()));
            }
            if !f.items.iter().any(|i| i == item) {
                f.items.push(item.to_string());
            }
        }
        Ok(f)
    }

    /// The selected items as given, in order.
    pub fn names(&self) -> Vec<String> {
        self.items.clone()
    }

    /// Whether `finding` is selected.
    pub fn selects(&self, finding: &Finding) -> bool {
        self.codes.contains(&finding.code)
            || self.severity.is_some_and(|s| finding.severity >= s)
    }

    /// Whether `file` has a selected finding (its `findings`: of the mesh the command
    /// leaves behind, the output when there is one, or its error).
    pub fn triggered_by(&self, file: &FileReport) -> bool {
        file.findings.iter().any(|f| self.selects(f))
    }
}

/// How the report on standard output is written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MessageFormat {
    /// The JSON report (JSON Lines with `--jsonl`).
    Json,
    /// Linter-style lines, one per finding ([`crate::report::export::text`]); the
    /// binary's default when standard output is a terminal.
    Human,
}

impl MessageFormat {
    /// `"json"` or `"human"`.
    pub fn as_str(self) -> &'static str {
        match self {
            MessageFormat::Json => "json",
            MessageFormat::Human => "human",
        }
    }
}

/// Where the report goes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ReportTarget {
    /// Standard output.
    Stdout,
    /// A file, written atomically (JSON) or line by line (`--jsonl`).
    File(PathBuf),
}

/// The per-command part of a [`Config`].
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum CommandConfig {
    /// `meshfix check`: diagnose only.
    Check(CheckConfig),
    /// `meshfix flow`: cMCF, writing the flowed meshes.
    Flow(FlowConfig),
}

impl CommandConfig {
    /// The command's name, as the report's `command` shows it.
    pub fn name(&self) -> &'static str {
        match self {
            CommandConfig::Check(_) => "check",
            CommandConfig::Flow(_) => "flow",
        }
    }
}

/// Options of `meshfix check`.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckConfig {
    /// Run the exact self-intersection test {true}.
    pub self_intersections: bool,
    /// Write the intersecting faces of every self-intersecting mesh under this folder
    /// (needs `self_intersections`) {none}.
    pub export_intersections: Option<PathBuf>,
    /// Write the boundary of every closed mesh's solid (the region of positive winding
    /// number) under this folder (needs `self_intersections`) {none}.
    pub export_solid: Option<PathBuf>,
}

impl Default for CheckConfig {
    fn default() -> Self {
        CheckConfig {
            self_intersections: true,
            export_intersections: None,
            export_solid: None,
        }
    }
}

/// The format `flow` writes (`--format`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum OutputFormat {
    /// The input's own format {default}.
    #[default]
    Same,
    /// This format.
    Format(Format),
}

impl OutputFormat {
    /// The `--format` value named `name` (`same`, `obj`, `ply`, `stl`, `off`).
    pub fn from_name(name: &str) -> Option<OutputFormat> {
        match name {
            "same" => Some(OutputFormat::Same),
            other => Format::from_name(other)
                .filter(|_| other == other.to_ascii_lowercase())
                .map(OutputFormat::Format),
        }
    }

    /// The `--format` name.
    pub fn as_str(self) -> &'static str {
        match self {
            OutputFormat::Same => "same",
            OutputFormat::Format(f) => f.extension(),
        }
    }
}

/// What `flow` writes for an assembly: an input whose flow stopped
/// `between_components` (interpenetrating parts, none intersecting itself).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Assemblies {
    /// The parts as they are (still interpenetrating) {default}.
    #[default]
    Keep,
    /// Their union: the boundary of the solid (`check --export-solid`'s mesh), when
    /// it can be built; else the parts, with a note.
    Union,
}

impl Assemblies {
    /// The `--assemblies` value named `name` (`keep`, `union`).
    pub fn from_name(name: &str) -> Option<Assemblies> {
        match name {
            "keep" => Some(Assemblies::Keep),
            "union" => Some(Assemblies::Union),
            _ => None,
        }
    }

    /// The `--assemblies` name.
    pub fn as_str(self) -> &'static str {
        match self {
            Assemblies::Keep => "keep",
            Assemblies::Union => "union",
        }
    }
}

/// Options of `meshfix flow` (DESIGN.md "cMCF").
#[derive(Clone, Debug, PartialEq)]
pub struct FlowConfig {
    /// The flow's parameters ([`FlowParams::default`] documents the defaults; the
    /// command's `--until-embedded` is off unless asked for).
    pub params: FlowParams,
    /// Where the flowed meshes go, mirroring the inputs' relative paths
    /// {`meshfix-out`}.
    pub out: PathBuf,
    /// The format written {same as the input}.
    pub format: OutputFormat,
    /// Also write every iterate, `<out>/<relative dir>/<stem>.steps/<stem>.NNNN.<ext>`.
    pub save_steps: bool,
    /// The distance moved, over the input's bounding-box diagonal, above which an
    /// output gets `MOVED_FAR` (`--moved-far`; finite and > 0)
    /// {[`crate::report::findings::MOVED_FAR`]}.
    pub moved_far: f64,
    /// What is written for an assembly {keep}.
    pub assemblies: Assemblies,
}

impl Default for FlowConfig {
    fn default() -> Self {
        FlowConfig {
            params: FlowParams { until_embedded: false, ..FlowParams::default() },
            out: PathBuf::from(DEFAULT_OUT),
            format: OutputFormat::Same,
            save_steps: false,
            moved_far: crate::report::findings::MOVED_FAR,
            assemblies: Assemblies::Keep,
        }
    }
}

/// The folder `flow` writes into when `--out` is not given.
pub const DEFAULT_OUT: &str = "meshfix-out";

/// Everything a run needs (ripgrep's `HiArgs`). Build it with [`Config::new`], set the
/// fields, and let [`Config::validate`] (which `run_batch` calls) accept it.
#[derive(Clone, Debug, PartialEq)]
pub struct Config {
    /// Files and directories as given (at least one).
    pub inputs: Vec<PathBuf>,
    /// Worker threads (≥ 1) {all cores}.
    pub jobs: usize,
    /// Where the report goes {standard output}.
    pub report: ReportTarget,
    /// One JSON object per file, written as each finishes, instead of one report.
    pub jsonl: bool,
    /// How a report on standard output is written {json}.
    pub message_format: MessageFormat,
    /// Also write JUnit XML here (`--junit`) {none}.
    pub junit: Option<PathBuf>,
    /// Also write a SARIF 2.1.0 log here (`--sarif`) {none}.
    pub sarif: Option<PathBuf>,
    /// Also write a self-contained HTML page of the batch here, with thumbnails and
    /// the flow's plots (`--html`) {none}.
    pub html: Option<PathBuf>,
    /// GitHub Actions annotations on standard error (`--annotations github`) {off}.
    pub annotations: bool,
    /// What makes the exit code 1 {`error,intersecting`}.
    pub fail_on: FailOn,
    /// Severity changes and ignores per path (`meshfix.toml`) {none}.
    pub policy: crate::policy::Policy,
    /// Per-file time limit in seconds (finite and > 0) {none}.
    pub timeout_s: Option<f64>,
    /// Process only slice `k` (1-based) of `n` (`1 ≤ k ≤ n`) {none}.
    pub shard: Option<(usize, usize)>,
    /// Leave every timing field out of the report.
    pub no_timings: bool,
    /// The command and its own options.
    pub command: CommandConfig,
}

impl Config {
    /// The defaults for `command` on `inputs`.
    pub fn new(inputs: Vec<PathBuf>, command: CommandConfig) -> Self {
        Config {
            inputs,
            jobs: std::thread::available_parallelism().map_or(1, |n| n.get()),
            report: ReportTarget::Stdout,
            jsonl: false,
            message_format: MessageFormat::Json,
            junit: None,
            sarif: None,
            html: None,
            annotations: false,
            fail_on: FailOn::default(),
            policy: Default::default(),
            timeout_s: None,
            shard: None,
            no_timings: false,
            command,
        }
    }

    /// The defaults for `meshfix check` on `inputs`.
    pub fn check(inputs: Vec<PathBuf>) -> Self {
        Config::new(inputs, CommandConfig::Check(CheckConfig::default()))
    }

    /// Accepts the configuration or says what is wrong with it.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.inputs.is_empty() {
            return Err(ConfigError::NoInputs);
        }
        if self.jobs == 0 {
            return Err(ConfigError::ZeroJobs);
        }
        if let Some(t) = self.timeout_s {
            if !(t.is_finite() && t > 0.0) {
                return Err(ConfigError::BadTimeout(t));
            }
        }
        if let Some((k, n)) = self.shard {
            if n == 0 || k == 0 || k > n {
                return Err(ConfigError::BadShard { k, n });
            }
        }
        let mut outputs: Vec<(&str, &Path)> = Vec::new();
        if let ReportTarget::File(p) = &self.report {
            outputs.push(("--report", p));
        }
        outputs.extend(self.junit.as_deref().map(|p| ("--junit", p)));
        outputs.extend(self.sarif.as_deref().map(|p| ("--sarif", p)));
        outputs.extend(self.html.as_deref().map(|p| ("--html", p)));
        for (i, (a, p)) in outputs.iter().enumerate() {
            if let Some((b, _)) = outputs[..i].iter().find(|(_, q)| q == p) {
                return Err(ConfigError::SameOutput {
                    first: b.to_string(),
                    second: a.to_string(),
                    path: display_path(p),
                });
            }
        }
        match &self.command {
            CommandConfig::Check(c) => {
                if (c.export_intersections.is_some() || c.export_solid.is_some())
                    && !c.self_intersections
                {
                    return Err(ConfigError::ExportWithoutSelfIntersections);
                }
            }
            CommandConfig::Flow(c) => {
                let h = c.params.time_step;
                if !(h.is_finite() && h > 0.0) {
                    return Err(ConfigError::BadTimeStep(h));
                }
                if c.params.max_iters == 0 {
                    return Err(ConfigError::ZeroMaxIters);
                }
                if c.params.refine > MAX_REFINE {
                    return Err(ConfigError::BadRefine(c.params.refine));
                }
                if c.params.refine > 0 && !c.params.until_embedded {
                    return Err(ConfigError::RefineWithoutUntilEmbedded);
                }
                if c.params.reinflate && !c.params.until_embedded {
                    return Err(ConfigError::ReinflateWithoutUntilEmbedded);
                }
                if c.out.as_os_str().is_empty() {
                    return Err(ConfigError::EmptyOut);
                }
                if !(c.moved_far.is_finite() && c.moved_far > 0.0) {
                    return Err(ConfigError::BadMovedFar(c.moved_far));
                }
            }
        }
        Ok(())
    }

    /// The per-file time limit (a limit too long for a [`Duration`] is no limit).
    pub fn timeout(&self) -> Option<Duration> {
        self.timeout_s.and_then(|t| Duration::try_from_secs_f64(t).ok())
    }

    /// Folders meshfix writes into besides the report, with the flag that names each
    /// (`--out`, `--export-intersections`, `--export-solid`).
    pub fn output_dirs_named(&self) -> Vec<(&'static str, &Path)> {
        match &self.command {
            CommandConfig::Check(c) => c
                .export_intersections
                .iter()
                .map(|p| ("--export-intersections", p.as_path()))
                .chain(c.export_solid.iter().map(|p| ("--export-solid", p.as_path())))
                .collect(),
            CommandConfig::Flow(c) => vec![("--out", c.out.as_path())],
        }
    }

    /// Folders meshfix writes into besides the report (`--export-intersections`); the
    /// directory walk does not enter them, so outputs never become inputs.
    pub fn output_dirs(&self) -> Vec<&Path> {
        match &self.command {
            CommandConfig::Check(c) => c
                .export_intersections
                .iter()
                .chain(&c.export_solid)
                .map(|p| p.as_path())
                .collect(),
            CommandConfig::Flow(c) => vec![c.out.as_path()],
        }
    }

    /// The thresholds of the findings (`flow`'s `--moved-far`; the defaults for
    /// `check`).
    pub fn thresholds(&self) -> crate::report::findings::Thresholds {
        match &self.command {
            CommandConfig::Flow(c) => {
                crate::report::findings::Thresholds { moved_far: c.moved_far }
            }
            CommandConfig::Check(_) => Default::default(),
        }
    }

    /// The report's `settings`: every effective option. `jobs` changes only speed, so
    /// it is left out under `--no-timings`, which promises identical bytes for any
    /// `--jobs`.
    pub fn settings(&self) -> Settings {
        let command = match &self.command {
            CommandConfig::Check(c) => CommandSettings::Check(CheckSettings {
                self_intersections: c.self_intersections,
                export_intersections: c.export_intersections.as_deref().map(display_path),
                export_solid: c.export_solid.as_deref().map(display_path),
            }),
            CommandConfig::Flow(c) => CommandSettings::Flow(FlowSettings {
                until_embedded: c.params.until_embedded,
                reinflate: c.params.reinflate,
                time_step: c.params.time_step,
                max_iters: c.params.max_iters,
                refine: c.params.refine,
                laplacian: c.params.laplacian.as_str(),
                mass: c.params.mass.as_str(),
                method: c.params.method.as_str(),
                solver: c.params.solver.as_str(),
                tolerance: c.params.tolerance,
                out: display_path(&c.out),
                format: c.format.as_str(),
                save_steps: c.save_steps,
                moved_far: c.moved_far,
                assemblies: c.assemblies.as_str(),
            }),
        };
        Settings {
            inputs: self.inputs.iter().map(|p| display_path(p)).collect(),
            jobs: (!self.no_timings).then_some(self.jobs),
            report: match &self.report {
                ReportTarget::Stdout => "-".to_string(),
                ReportTarget::File(p) => display_path(p),
            },
            jsonl: self.jsonl,
            message_format: self.message_format.as_str(),
            junit: self.junit.as_deref().map(display_path),
            sarif: self.sarif.as_deref().map(display_path),
            html: self.html.as_deref().map(display_path),
            annotations: if self.annotations { "github" } else { "none" },
            fail_on: self.fail_on.names(),
            config: self.policy.source.as_deref().map(display_path),
            severity_rules: self.policy.settings(),
            timeout_s: self.timeout_s,
            shard: self.shard.map(|(k, n)| format!("{k}/{n}")),
            no_timings: self.no_timings,
            command,
        }
    }
}

/// The report's `settings` object. Serialized through [`Settings::to_sorted`], so its
/// keys are in alphabetical order whatever the command (as in every report so far).
#[derive(Clone, Debug, Serialize)]
pub struct Settings {
    /// Inputs as given, with `/` separators.
    pub inputs: Vec<String>,
    /// Worker threads; left out under `--no-timings`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub jobs: Option<usize>,
    /// The report file, or `-` for standard output.
    pub report: String,
    /// `--jsonl`.
    pub jsonl: bool,
    /// `--message-format`: `"json"` or `"human"`.
    pub message_format: &'static str,
    /// `--junit`.
    pub junit: Option<String>,
    /// `--sarif`.
    pub sarif: Option<String>,
    /// `--html`.
    pub html: Option<String>,
    /// `--annotations`: `"github"` or `"none"`.
    pub annotations: &'static str,
    /// `--fail-on`, as a list.
    pub fail_on: Vec<String>,
    /// The `meshfix.toml` in effect (`null`: none).
    pub config: Option<String>,
    /// Its rules, `[severity]` first (empty without one).
    pub severity_rules: Vec<crate::policy::RuleSettings>,
    /// `--timeout`, in seconds.
    pub timeout_s: Option<f64>,
    /// `--shard`, as `"K/N"`.
    pub shard: Option<String>,
    /// `--no-timings`.
    pub no_timings: bool,
    /// The command's own options.
    #[serde(flatten)]
    pub command: CommandSettings,
}

impl Settings {
    /// The settings as a map with sorted keys (the report's `settings`).
    pub fn to_sorted(&self) -> BTreeMap<String, serde_json::Value> {
        match serde_json::to_value(self) {
            Ok(serde_json::Value::Object(map)) => map.into_iter().collect(),
            // A struct of strings, numbers and lists always serializes to an object.
            _ => BTreeMap::new(),
        }
    }
}

/// The per-command part of [`Settings`].
#[derive(Clone, Debug, Serialize)]
#[serde(untagged)]
#[non_exhaustive]
pub enum CommandSettings {
    /// `check`.
    Check(CheckSettings),
    /// `flow`.
    Flow(FlowSettings),
}

/// Settings of `flow` (the flow's parameters, as [`FlowParams`] documents them).
#[derive(Clone, Debug, Serialize)]
pub struct FlowSettings {
    /// `--until-embedded`.
    pub until_embedded: bool,
    /// `--reinflate`.
    pub reinflate: bool,
    /// `--time-step`, unit-area units.
    pub time_step: f64,
    /// `--max-iters`.
    pub max_iters: u32,
    /// `--refine`.
    pub refine: u32,
    /// `--laplacian`.
    pub laplacian: &'static str,
    /// `--mass`.
    pub mass: &'static str,
    /// `--method`.
    pub method: &'static str,
    /// How each step's system is solved.
    pub solver: &'static str,
    /// The convergence tolerance (see `FlowParams::tolerance`).
    pub tolerance: f64,
    /// `--out`.
    pub out: String,
    /// `--format`.
    pub format: &'static str,
    /// `--save-steps`.
    pub save_steps: bool,
    /// `--moved-far`: the fraction of the input's diagonal above which an output gets
    /// `MOVED_FAR`.
    pub moved_far: f64,
    /// `--assemblies`.
    pub assemblies: &'static str,
}

/// Settings of `check`.
#[derive(Clone, Debug, Serialize)]
pub struct CheckSettings {
    /// Whether the exact self-intersection test ran.
    pub self_intersections: bool,
    /// `--export-intersections`.
    pub export_intersections: Option<String>,
    /// `--export-solid`.
    pub export_solid: Option<String>,
}

/// A configuration that [`Config::validate`] rejects (a usage error: exit code 2).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// No input path. Name at least one file or folder.
    #[error("no input paths: name at least one mesh file or folder")]
    NoInputs,
    /// `jobs` is 0. Pass a number of worker threads of at least 1 (or leave `-j` out
    /// to use all cores).
    #[error("the number of worker threads (-j/--jobs) must be at least 1")]
    ZeroJobs,
    /// The per-file time limit is zero, negative or not a number. Pass a positive
    /// number of seconds, or leave `--timeout` out for no limit.
    #[error("the time limit (--timeout) must be a positive number of seconds, got {0}")]
    BadTimeout(f64),
    /// The shard is not `K/N` with `1 ≤ K ≤ N`. Shards are 1-based: `--shard 1/4` to
    /// `--shard 4/4`.
    #[error("the shard (--shard) must be K/N with 1 <= K <= N, got {k}/{n}")]
    BadShard {
        /// The 1-based slice asked for.
        k: usize,
        /// The number of slices.
        n: usize,
    },
    /// `--shard` is not of the form `K/N`. Write it as two whole numbers, e.g. `1/4`.
    #[error(
        "the shard (--shard) must be K/N with two whole numbers, e.g. 1/4, got '{0}'"
    )]
    ShardSyntax(String),
    /// An unknown `--fail-on` item. Use a comma-separated list of the items named.
    #[error(
        "unknown --fail-on item '{0}' (expected error, intersecting, open, \
         non-manifold, degenerate, a finding code such as OPEN_BOUNDARY (meshfix \
         codes lists them), severity:error, severity:warning, severity:info or none)"
    )]
    UnknownFailOn(String),
    /// Two outputs name the same file. Give each its own path.
    #[error("{first} and {second} both name {path}")]
    SameOutput {
        /// The first flag.
        first: String,
        /// The second flag.
        second: String,
        /// The path.
        path: String,
    },
    /// A `meshfix.toml` that cannot be used. Fix the file at the line named.
    #[error("{path}: {message}")]
    Policy {
        /// The file.
        path: String,
        /// What is wrong, with the line where known.
        message: String,
    },
    /// Intersections and solids cannot be exported without the self-intersection
    /// test. Drop `--no-self-intersections`, or `--export-intersections` and
    /// `--export-solid`.
    #[error(
        "--export-intersections and --export-solid need the self-intersection test \
         (drop --no-self-intersections)"
    )]
    ExportWithoutSelfIntersections,
    /// The flow's time step is zero, negative or not finite. Pass a positive number
    /// (in unit-area units; the default is 1e-3).
    #[error("the time step (--time-step) must be a positive number, got {0}")]
    BadTimeStep(f64),
    /// `--max-iters 0` would never step. Pass at least 1.
    #[error("--max-iters must be at least 1")]
    ZeroMaxIters,
    /// `--refine` above [`MAX_REFINE`] bisects below an f64's precision. Pass at most
    /// 52.
    #[error("--refine must be at most 52, got {0}")]
    BadRefine(u32),
    /// `--refine` bisects the step that embedded, so it needs `--until-embedded`.
    #[error("--refine needs --until-embedded (it bisects the step that embeds)")]
    RefineWithoutUntilEmbedded,
    /// `--reinflate` starts from the first embedded iterate, so it needs
    /// `--until-embedded`.
    #[error(
        "--reinflate needs --until-embedded (it starts from the first embedded iterate)"
    )]
    ReinflateWithoutUntilEmbedded,
    /// `--out` is empty. Name a folder.
    #[error("--out must name a folder")]
    EmptyOut,
    /// `--moved-far` is zero, negative or not finite. Pass a positive fraction of the
    /// input's bounding-box diagonal (the default 0.02 is 2 %).
    #[error(
        "--moved-far must be a positive finite fraction of the input's bounding-box \
         diagonal (0.02 = 2 %), got {0}"
    )]
    BadMovedFar(f64),
    /// Two inputs of one run would write the same output file (two folders that both
    /// hold `m.off`, or two files of the same name given as arguments, mirrored into
    /// one `--out`). Nothing is written: run them separately, with separate output
    /// folders, or rename one.
    #[error(
        "{first} and {second} would both write {output}: run them separately or with \
         separate output folders, or rename one"
    )]
    OutputClash {
        /// The output both would write.
        output: String,
        /// The first input (in the sorted file list).
        first: String,
        /// The second input.
        second: String,
    },
    /// A directory given as an input holds no mesh file meshfix reads. Name a folder
    /// with .obj .ply .stl .off .gltf .glb or .3mf files (meshfix's own outputs,
    /// `*.intersections.*` and `*.solid.ply`, are skipped by the walk; name such a
    /// file explicitly to read it).
    #[error(
        "{path}: no mesh files in this folder (meshfix reads .obj .ply .stl .off .gltf \
         .glb .3mf; its own *.intersections.* and *.solid.ply outputs and the output \
         folders are skipped)"
    )]
    NoMeshFiles {
        /// The folder.
        path: String,
    },
    /// An output folder cannot be created or written. Name a writable folder.
    #[error("cannot create or write the output folder {path} ({flag}): {reason}")]
    OutputFolder {
        /// The flag that names it (`--out`, `--export-intersections`, …).
        flag: &'static str,
        /// The folder.
        path: String,
        /// The operating system's reason.
        reason: String,
    },
    /// An unknown `--laplacian`, `--mass`, `--method` or `--format` value. Use one of
    /// the values listed.
    #[error("unknown {option} '{value}' (expected {expected})")]
    UnknownValue {
        /// The option.
        option: &'static str,
        /// The value given.
        value: String,
        /// The values it takes.
        expected: &'static str,
    },
}

/// The most bisections `--refine` takes: each halves the last step, and 52 halvings
/// reach the precision of an f64 time step.
pub const MAX_REFINE: u32 = 52;

/// Parses `--shard K/N` (the numbers are checked by [`Config::validate`]).
pub fn parse_shard(s: &str) -> Result<(usize, usize), ConfigError> {
    let bad = || ConfigError::ShardSyntax(s.to_string());
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let k = k.trim().parse().map_err(|_| bad())?;
    let n = n.trim().parse().map_err(|_| bad())?;
    Ok((k, n))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fail_on_parses_and_names() {
        let f = FailOn::parse("open, degenerate").unwrap();
        assert_eq!(f.names(), ["open", "degenerate"]);
        assert_eq!(FailOn::parse("none").unwrap().names(), Vec::<&str>::new());
        assert!(matches!(FailOn::parse("bogus"), Err(ConfigError::UnknownFailOn(_))));
        assert_eq!(FailOn::default().names(), ["error", "intersecting"]);
    }

    #[test]
    fn validation_rejects_every_bad_value() {
        let ok = Config::check(vec![PathBuf::from("fixtures")]);
        assert_eq!(ok.validate(), Ok(()));
        let with = |f: &dyn Fn(&mut Config)| {
            let mut c = ok.clone();
            f(&mut c);
            c.validate()
        };
        assert_eq!(with(&|c| c.inputs.clear()), Err(ConfigError::NoInputs));
        assert_eq!(with(&|c| c.jobs = 0), Err(ConfigError::ZeroJobs));
        for t in [0.0, -1.0, -0.0, f64::INFINITY] {
            assert_eq!(with(&|c| c.timeout_s = Some(t)), Err(ConfigError::BadTimeout(t)));
        }
        assert!(matches!(
            with(&|c| c.timeout_s = Some(f64::NAN)),
            Err(ConfigError::BadTimeout(t)) if t.is_nan()
        ));
        for (k, n) in [(1, 0), (0, 0), (0, 2), (3, 2)] {
            assert_eq!(
                with(&|c| c.shard = Some((k, n))),
                Err(ConfigError::BadShard { k, n })
            );
        }
        assert_eq!(
            with(&|c| {
                c.command = CommandConfig::Check(CheckConfig {
                    self_intersections: false,
                    export_intersections: Some(PathBuf::from("out")),
                    export_solid: None,
                })
            }),
            Err(ConfigError::ExportWithoutSelfIntersections)
        );
        assert_eq!(
            with(&|c| {
                c.command = CommandConfig::Check(CheckConfig {
                    self_intersections: false,
                    export_intersections: None,
                    export_solid: Some(PathBuf::from("out")),
                })
            }),
            Err(ConfigError::ExportWithoutSelfIntersections)
        );
        assert_eq!(with(&|c| c.shard = Some((2, 2))), Ok(()));
        assert_eq!(with(&|c| c.timeout_s = Some(1e-9)), Ok(()));
        // A limit longer than a Duration holds is no limit, not a panic.
        let mut long = ok.clone();
        long.timeout_s = Some(1e300);
        assert_eq!(long.validate(), Ok(()));
        assert_eq!(long.timeout(), None);
    }

    #[test]
    fn shard_syntax() {
        assert_eq!(parse_shard("2/5"), Ok((2, 5)));
        assert_eq!(parse_shard(" 2 / 5 "), Ok((2, 5)));
        for s in ["2", "a/5", "2/", "-1/3", "1/2/3"] {
            assert!(matches!(parse_shard(s), Err(ConfigError::ShardSyntax(_))), "{s}");
        }
    }

    #[test]
    fn settings_keys_are_sorted_and_jobs_only_with_timings() {
        let mut c = Config::check(vec![PathBuf::from("a")]);
        c.no_timings = true;
        let keys: Vec<String> = c.settings().to_sorted().into_keys().collect();
        assert_eq!(
            keys,
            [
                "annotations",
                "config",
                "export_intersections",
                "export_solid",
                "fail_on",
                "html",
                "inputs",
                "jsonl",
                "junit",
                "message_format",
                "no_timings",
                "report",
                "sarif",
                "self_intersections",
                "severity_rules",
                "shard",
                "timeout_s"
            ]
        );
        c.no_timings = false;
        c.jobs = 3;
        assert_eq!(c.settings().to_sorted()["jobs"], 3);
    }

    /// `--moved-far` must be a positive finite fraction; it reaches the settings and
    /// the findings' thresholds.
    #[test]
    fn moved_far_is_validated_and_recorded() {
        let flow = |moved_far: f64| {
            let command =
                CommandConfig::Flow(FlowConfig { moved_far, ..FlowConfig::default() });
            Config::new(vec![PathBuf::from("a")], command)
        };
        for bad in [0.0, -0.01, f64::NAN, f64::INFINITY] {
            assert!(
                matches!(flow(bad).validate(), Err(ConfigError::BadMovedFar(_))),
                "{bad}"
            );
        }
        let c = flow(0.05);
        assert_eq!(c.validate(), Ok(()));
        assert_eq!(c.settings().to_sorted()["moved_far"], 0.05);
        assert_eq!(c.thresholds().moved_far, 0.05);
        let default = Config::new(
            vec![PathBuf::from("a")],
            CommandConfig::Flow(FlowConfig::default()),
        );
        assert_eq!(default.settings().to_sorted()["moved_far"], 0.02);
        assert_eq!(Config::check(vec![PathBuf::from("a")]).thresholds().moved_far, 0.02);
        assert!(!Config::check(vec![PathBuf::from("a")])
            .settings()
            .to_sorted()
            .contains_key("moved_far"));
    }
}

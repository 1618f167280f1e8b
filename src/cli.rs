//! Command-line flags (clap) and the progress bar (indicatif): binary only.
//!
//! `Args` mirrors the flags and is only validated; [`Args::into_config`] resolves them
//! into the library's [`Config`] (ripgrep's low-level/high-level args split).

use std::collections::HashMap;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::Mutex;

use clap::{Parser, Subcommand};
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use meshfix::config::{
    parse_shard, Assemblies, CheckConfig, CommandConfig, ConfigError, FlowConfig,
    MessageFormat, OutputFormat, ReportTarget,
};
use meshfix::flow::{FlowParams, Laplacian, Mass, Method};
use meshfix::io::display_path;
use meshfix::pipeline::{InputFile, Progress};
use meshfix::policy::{find, Policy};
use meshfix::report::{FileReport, Status};
use meshfix::{Config, FailOn};

const EXIT_CODES: &str = "\
Exit codes:
  0  nothing listed in --fail-on was found
  1  something listed in --fail-on was found (by default: a file failed to load or
     an export could not be written, or a mesh self-intersects; for flow, the mesh
     as written)
  2  usage or fatal error (bad flags, unwritable report or output folder, two inputs
     that would write the same output, a folder with no mesh files)
  130, 143, 129  stopped by SIGINT (Ctrl-C), SIGTERM or SIGHUP: the report and the
     other outputs are written from the files finished so far, with
     complete: false; a second signal ends the process at once";

/// Diagnose triangle meshes (OBJ, PLY, STL, OFF; the objects of glTF, GLB and 3MF
/// scenes) in batch — topology, exact self-intersections, area, signed and solid volume
/// — and repair self-intersections with conformalized mean curvature flow; one JSON
/// report.
#[derive(Parser, Debug)]
#[command(name = "meshfix", version, after_help = EXIT_CODES)]
pub struct Args {
    #[command(subcommand)]
    pub command: Command,
}

/// One variant per command; each has its own args struct that flattens
/// [`CommonArgs`].
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Diagnose meshes: topology, exact self-intersections, area, signed volume and the
    /// solid volume (of the region of positive winding number, right also when the mesh
    /// intersects itself). Writes a JSON report; writes no meshes.
    #[command(after_help = EXIT_CODES)]
    Check(CheckArgs),
    /// Flow meshes with conformalized mean curvature flow (Kazhdan, Solomon, Ben-Chen
    /// 2012); with --until-embedded, until the exact test finds no
    /// self-intersection. Writes the flowed meshes under --out and a JSON report.
    #[command(after_help = EXIT_CODES)]
    Flow(FlowArgs),
    /// List the finding codes with their default severity and meaning.
    Codes(CodesArgs),
    /// Merge reports (JSON reports or JSONL, such as the outputs of --shard jobs run
    /// on many machines) and write their HTML page, JUnit, SARIF and merged JSON
    /// report; prints the merged summary. Exit code 1 when --fail-on is triggered.
    Render(RenderArgs),
}

/// `meshfix render`.
#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// JSON reports or JSONL files written by meshfix check or flow.
    #[arg(required = true, value_name = "REPORT")]
    pub reports: Vec<PathBuf>,
    /// Write the HTML page here (without thumbnails: reports do not hold them).
    #[arg(long, value_name = "FILE")]
    pub html: Option<PathBuf>,
    /// Write JUnit XML here.
    #[arg(long, value_name = "FILE")]
    pub junit: Option<PathBuf>,
    /// Write a SARIF 2.1.0 log here.
    #[arg(long, value_name = "FILE")]
    pub sarif: Option<PathBuf>,
    /// Write the merged JSON report here.
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
    /// What sets exit code 1 (as for check) [default: error,intersecting].
    #[arg(long, value_name = "LIST")]
    pub fail_on: Option<String>,
    /// Read fail-on from this meshfix.toml [default: meshfix.toml in the working
    /// directory or the nearest folder above].
    #[arg(long, value_name = "FILE", conflicts_with = "no_config")]
    pub config: Option<PathBuf>,
    /// Use no meshfix.toml.
    #[arg(long)]
    pub no_config: bool,
    /// No summary on standard error.
    #[arg(short, long)]
    pub quiet: bool,
}

/// The meshfix.toml a command uses: `--config`, none with `--no-config`, else the one
/// in the working directory or the nearest folder above.
fn policy_of(
    config: Option<&std::path::Path>,
    no_config: bool,
) -> anyhow::Result<Policy> {
    Ok(match (config, no_config) {
        (_, true) => Policy::default(),
        (Some(p), false) => Policy::load(p)?,
        (None, false) => match std::env::current_dir().ok().and_then(|d| find(&d)) {
            Some(p) => Policy::load(&p)?,
            None => Policy::default(),
        },
    })
}

impl RenderArgs {
    /// Reads and merges the reports, writes the outputs; the merged report and the
    /// exit code.
    pub fn run(self) -> anyhow::Result<(meshfix::report::Report, u8)> {
        use meshfix::report::export::{html, json, junit, sarif, ExportManager};
        // The same discovery as check and flow: --fail-on, else meshfix.toml's.
        let policy = policy_of(self.config.as_deref(), self.no_config)?;
        let fail_on = self.fail_on.as_deref().or(policy.fail_on.as_deref());
        let fail_on =
            fail_on.map(meshfix::FailOn::parse).transpose()?.unwrap_or_default();
        let report = meshfix::report::read::read_reports(&self.reports)?;
        let outputs: Vec<&PathBuf> = [&self.html, &self.junit, &self.sarif, &self.report]
            .into_iter()
            .flatten()
            .collect();
        for (i, p) in outputs.iter().enumerate() {
            meshfix::io::refuse_input(p, &self.reports)?;
            if outputs[..i].contains(p) {
                anyhow::bail!("{}: named by two outputs", p.display());
            }
        }
        let mut manager = ExportManager::new();
        if let Some(p) = &self.report {
            manager.add(Box::new(json::JsonExporter::create(p, &report)?));
        }
        if let Some(p) = &self.html {
            manager.add(Box::new(html::HtmlExporter::new(p)));
        }
        if let Some(p) = &self.junit {
            manager.add(Box::new(junit::JunitExporter::new(p, fail_on.clone())));
        }
        if let Some(p) = &self.sarif {
            manager.add(Box::new(sarif::SarifExporter::new(p)));
        }
        manager.finish(&report)?;
        let code = u8::from(report.files.iter().any(|f| fail_on.triggered_by(f)));
        Ok((report, code))
    }
}

/// `meshfix codes`.
#[derive(clap::Args, Debug)]
pub struct CodesArgs {
    /// As a JSON array of {code, severity, meaning, fix}.
    #[arg(long)]
    pub json: bool,
}

impl CodesArgs {
    /// The list, as text or JSON.
    pub fn render(&self) -> String {
        use meshfix::report::findings::CODES;
        if self.json {
            let list: Vec<serde_json::Value> = CODES
                .iter()
                .map(|c| {
                    serde_json::json!({
                        "code": c.code.as_str(),
                        "severity": c.severity.as_str(),
                        "meaning": c.meaning,
                        "fix": c.fix,
                    })
                })
                .collect();
            return serde_json::to_string_pretty(&list).unwrap_or_default() + "\n";
        }
        let mut s = String::new();
        for c in CODES {
            s.push_str(&format!(
                "{:<26} {:<8} {}\n{:<35} fix: {}\n",
                c.code.as_str(),
                c.severity.as_str(),
                c.meaning,
                "",
                c.fix
            ));
        }
        s
    }
}

impl Command {
    /// Resolves the flags into a [`Config`] (validated) and `--quiet`.
    pub fn into_config(self) -> anyhow::Result<(Config, bool)> {
        let (common, command) = match self {
            Command::Check(a) => (
                a.common,
                CommandConfig::Check(CheckConfig {
                    self_intersections: !a.no_self_intersections,
                    export_intersections: a.export_intersections,
                    export_solid: a.export_solid,
                }),
            ),
            Command::Flow(a) => {
                let common = a.common;
                (common, CommandConfig::Flow(a.flow.into_config()?))
            }
            Command::Codes(_) => anyhow::bail!("meshfix codes takes no mesh inputs"),
            Command::Render(_) => {
                anyhow::bail!("meshfix render takes reports, not meshes")
            }
        };
        common.into_config(command)
    }
}

/// The options every command takes.
#[derive(clap::Args, Debug)]
pub struct CommonArgs {
    /// Mesh files or directories (walked recursively; .obj .ply .stl .off .gltf .glb
    /// .3mf).
    #[arg(required = true, value_name = "PATH")]
    pub paths: Vec<PathBuf>,
    /// Worker threads [default: all cores].
    #[arg(short = 'j', long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Write the JSON report here ('-' = standard output).
    #[arg(long, value_name = "FILE", default_value = "-")]
    pub report: String,
    /// Write one JSON object per file, as each finishes, instead of one report.
    #[arg(long)]
    pub jsonl: bool,
    /// Findings that make the exit code 1, comma-separated: finding codes
    /// (SELF_INTERSECTION; `meshfix codes` lists them), severity:error|warning|info
    /// (that severity or above), the groups error (a file or export failed),
    /// intersecting, open, non-manifold, degenerate; or none [default: meshfix.toml's
    /// fail-on, else error,intersecting].
    #[arg(long, value_name = "LIST")]
    pub fail_on: Option<String>,
    /// Also write JUnit XML here: one testcase per file, failing on --fail-on.
    #[arg(long, value_name = "FILE")]
    pub junit: Option<PathBuf>,
    /// Also write a SARIF 2.1.0 log here: one result per finding (GitHub code
    /// scanning).
    #[arg(long, value_name = "FILE")]
    pub sarif: Option<PathBuf>,
    /// Also write a self-contained HTML page of the batch here: summary, a sortable
    /// and filterable table, thumbnails with intersecting faces in red, flow plots.
    #[arg(long, value_name = "FILE")]
    pub html: Option<PathBuf>,
    /// Annotations on standard error: github (workflow commands) or none [default:
    /// github when GITHUB_ACTIONS=true].
    #[arg(long, value_name = "KIND", value_parser = ["github", "none"])]
    pub annotations: Option<String>,
    /// The report on standard output: json, or human (one line per finding)
    /// [default: human on a terminal, else json].
    #[arg(long, value_name = "FORMAT", value_parser = ["json", "human"])]
    pub message_format: Option<String>,
    /// Read severities and ignores from this meshfix.toml [default: meshfix.toml in
    /// the working directory or the nearest folder above].
    #[arg(long, value_name = "FILE", conflicts_with = "no_config")]
    pub config: Option<PathBuf>,
    /// Use no meshfix.toml.
    #[arg(long)]
    pub no_config: bool,
    /// Per-file time limit in seconds; a file over it fails with kind "timeout".
    #[arg(long, value_name = "SECS")]
    pub timeout: Option<f64>,
    /// Process only the K-th (1-based) of N deterministic slices of the sorted file list.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// No progress bar and no summary on standard error.
    #[arg(short, long)]
    pub quiet: bool,
    /// Leave every timing field out of the report (byte-identical reports run to run).
    #[arg(long)]
    pub no_timings: bool,
}

impl CommonArgs {
    /// Resolves the flags into a [`Config`] for `command`, validated by the library
    /// ([`Config::validate`]), and `--quiet` (which only the binary knows).
    pub fn into_config(self, command: CommandConfig) -> anyhow::Result<(Config, bool)> {
        let mut config = Config::new(self.paths, command);
        if let Some(j) = self.jobs {
            config.jobs = j;
        }
        config.report = match self.report.as_str() {
            "-" => ReportTarget::Stdout,
            p => ReportTarget::File(PathBuf::from(p)),
        };
        config.jsonl = self.jsonl;
        config.policy = policy_of(self.config.as_deref(), self.no_config)?;
        let fail_on = self.fail_on.as_deref().or(config.policy.fail_on.as_deref());
        config.fail_on = fail_on.map(FailOn::parse).transpose()?.unwrap_or_default();
        config.junit = self.junit;
        config.sarif = self.sarif;
        config.html = self.html;
        config.annotations = match self.annotations.as_deref() {
            Some(a) => a == "github",
            None => std::env::var("GITHUB_ACTIONS").is_ok_and(|v| v == "true"),
        };
        config.message_format = match self.message_format.as_deref() {
            Some("human") => MessageFormat::Human,
            Some(_) => MessageFormat::Json,
            None if config.report == ReportTarget::Stdout
                && !config.jsonl
                && std::io::stdout().is_terminal() =>
            {
                MessageFormat::Human
            }
            None => MessageFormat::Json,
        };
        config.timeout_s = self.timeout;
        config.shard = self.shard.as_deref().map(parse_shard).transpose()?;
        config.no_timings = self.no_timings;
        config.validate()?;
        Ok((config, self.quiet))
    }
}

/// `meshfix check`.
#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    #[command(flatten)]
    pub common: CommonArgs,
    /// Skip the exact self-intersection test (self_intersections and solid_volume are
    /// then null).
    #[arg(long)]
    pub no_self_intersections: bool,
    /// For every self-intersecting mesh, write a PLY with intersecting faces red and a
    /// JSON list of the intersecting face pairs into this folder.
    #[arg(long, value_name = "DIR")]
    pub export_intersections: Option<PathBuf>,
    /// For every closed mesh with a solid volume, write the boundary of its solid (the
    /// region of positive winding number: the union of interpenetrating parts) as
    /// <name>.solid.ply into this folder, once meshfix's own check of it finds it
    /// closed, free of intersections and of the same solid volume.
    #[arg(long, value_name = "DIR")]
    pub export_solid: Option<PathBuf>,
}

/// `meshfix flow`.
#[derive(clap::Args, Debug)]
pub struct FlowArgs {
    #[command(flatten)]
    pub common: CommonArgs,
    #[command(flatten)]
    pub flow: FlowOnlyArgs,
}

/// The options only `flow` takes.
#[derive(clap::Args, Debug)]
pub struct FlowOnlyArgs {
    /// Test the input first and stop at the first iterate free of self-intersections
    /// (exact test).
    #[arg(long)]
    pub until_embedded: bool,
    /// Then move the embedded mesh back toward the input: conflict regions flowed
    /// locally, every vertex back to its input position where the exact test allows
    /// (needs --until-embedded).
    #[arg(long)]
    pub reinflate: bool,
    /// Time step in unit-area units (the mesh is scaled to unit area first)
    /// [default: 1e-3].
    #[arg(long, visible_alias = "delta", value_name = "H")]
    pub time_step: Option<f64>,
    /// Most steps (per stiffness tried) [default: 300].
    #[arg(long, value_name = "N")]
    pub max_iters: Option<u32>,
    /// Bisect the step that embeds K times, for the least flow that embeds (needs
    /// --until-embedded).
    #[arg(long, value_name = "K", default_value_t = 0)]
    pub refine: u32,
    /// The fixed stiffness L0: auto, cotan (gptoolbox's exactly), mollified, clipped,
    /// mollified-clipped.
    #[arg(long, value_name = "L", default_value = "auto")]
    pub laplacian: String,
    /// The lumped mass, rebuilt every step: barycentric, voronoi, mixed.
    #[arg(long, value_name = "M", default_value = "barycentric")]
    pub mass: String,
    /// cmcf (conformalized, L fixed) or mcf (classic, L rebuilt every step).
    #[arg(long, value_name = "METHOD", default_value = "cmcf")]
    pub method: String,
    /// Folder for the flowed meshes, mirroring the inputs' relative paths.
    #[arg(long, value_name = "DIR", default_value = meshfix::config::DEFAULT_OUT)]
    pub out: PathBuf,
    /// Output format: same (as the input), obj, ply, stl, off.
    #[arg(long, value_name = "FORMAT", default_value = "same")]
    pub format: String,
    /// Also write every iterate into <out>/<path>/<name>.steps/ (to animate the flow).
    #[arg(long)]
    pub save_steps: bool,
    /// Warn (MOVED_FAR) when an output lies farther than this fraction of the input's
    /// bounding-box diagonal from the input (Hausdorff distance; 0.02 = 2 %)
    /// [default: 0.02].
    #[arg(long, value_name = "FRACTION", allow_negative_numbers = true)]
    pub moved_far: Option<f64>,
    /// What to write for an assembly (interpenetrating parts, none intersecting
    /// itself: the flow stops `between_components`): keep (the parts as they are) or
    /// union (the boundary of their solid, the mesh check exports as the solid).
    #[arg(long, value_name = "MODE", default_value = "keep")]
    pub assemblies: String,
}

impl FlowOnlyArgs {
    fn into_config(self) -> Result<FlowConfig, ConfigError> {
        let unknown = |option, value: &str, expected| ConfigError::UnknownValue {
            option,
            value: value.to_string(),
            expected,
        };
        let defaults = FlowParams::default();
        let params = FlowParams {
            until_embedded: self.until_embedded,
            reinflate: self.reinflate,
            time_step: self.time_step.unwrap_or(defaults.time_step),
            max_iters: self.max_iters.unwrap_or(defaults.max_iters),
            refine: self.refine,
            laplacian: Laplacian::from_name(&self.laplacian).ok_or_else(|| {
                unknown(
                    "--laplacian",
                    &self.laplacian,
                    "auto, cotan, mollified, clipped or mollified-clipped",
                )
            })?,
            mass: Mass::from_name(&self.mass).ok_or_else(|| {
                unknown("--mass", &self.mass, "barycentric, voronoi or mixed")
            })?,
            method: match self.method.as_str() {
                "cmcf" => Method::Cmcf,
                "mcf" => Method::Mcf,
                other => return Err(unknown("--method", other, "cmcf or mcf")),
            },
            ..defaults
        };
        let format = OutputFormat::from_name(&self.format).ok_or_else(|| {
            unknown("--format", &self.format, "same, obj, ply, stl or off")
        })?;
        let assemblies = Assemblies::from_name(&self.assemblies)
            .ok_or_else(|| unknown("--assemblies", &self.assemblies, "keep or union"))?;
        Ok(FlowConfig {
            params,
            out: self.out,
            format,
            save_steps: self.save_steps,
            moved_far: self.moved_far.unwrap_or(meshfix::report::findings::MOVED_FAR),
            assemblies,
        })
    }
}

/// One line on standard error. A closed standard error (`meshfix … 2>&1 >/dev/null |
/// true`) is not an error: the line is dropped (`eprintln!` would panic).
pub fn say(line: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr().lock(), "{line}");
}

/// `n` and the noun, singular for 1: `1 file`, `3 files`.
pub fn count(n: usize, singular: &str, plural: &str) -> String {
    format!("{n} {}", if n == 1 { singular } else { plural })
}

/// The progress bar and the summary on standard error (hyperfine's one place for bars).
pub struct StderrProgress {
    bar: Option<ProgressBar>,
    /// The files bar and one bar per file whose work reports progress (`flow`).
    multi: Option<MultiProgress>,
    file_bars: Mutex<HashMap<String, ProgressBar>>,
    quiet: bool,
    /// Whether a failed file's error is printed here: not when the report's lines
    /// on standard output (`--message-format human`) already show it.
    errors: bool,
}

impl StderrProgress {
    /// A bar only when standard error is a terminal and not `--quiet`; failed files
    /// named here unless `errors_elsewhere` (the human lines on standard output name
    /// them).
    pub fn new(quiet: bool, errors_elsewhere: bool) -> Self {
        let show = !quiet && std::io::stderr().is_terminal();
        let multi =
            show.then(|| MultiProgress::with_draw_target(ProgressDrawTarget::stderr()));
        let bar = multi.as_ref().map(|multi| {
            let bar = multi.add(ProgressBar::new(0));
            if let Ok(style) = ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} files  {wide_msg}",
            ) {
                bar.set_style(style);
            }
            // The clock and spinner move while the first files are still running.
            bar.enable_steady_tick(std::time::Duration::from_millis(250));
            bar
        });
        StderrProgress {
            bar,
            multi,
            file_bars: Mutex::new(HashMap::new()),
            quiet,
            errors: !errors_elsewhere,
        }
    }

    /// One line above the bars (or plain on standard error when there are none).
    fn line(&self, line: String) {
        match &self.multi {
            Some(multi) => {
                if multi.println(&line).is_err() {
                    say(&line);
                }
            }
            None => say(&line),
        }
    }

    /// Removes every bar from the terminal (the end of a batch, or a signal).
    pub fn clear(&self) {
        if let Ok(mut bars) = self.file_bars.lock() {
            for (_, bar) in bars.drain() {
                bar.finish_and_clear();
            }
        }
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
        if let Some(multi) = &self.multi {
            let _ = multi.clear();
        }
    }

    /// One line of totals, unless `--quiet`; then, for the meshes whose solid volume
    /// differs from the signed volume by more than 1e-9 relative (overlaps counted
    /// twice, inverted pockets subtracted), both side by side: the output's (as
    /// written) for `flow`, the input's for `check`.
    pub fn summary(&self, report: &meshfix::report::Report) {
        if self.quiet {
            return;
        }
        let s = &report.summary;
        let time = s.elapsed_s.map(|t| format!(" in {t:.2} s")).unwrap_or_default();
        let cut = match (&report.interrupted, report.complete) {
            (Some(signal), _) => format!(" (interrupted by {signal}: incomplete)"),
            _ => String::new(),
        };
        say(&format!(
            "meshfix: {}: {} ok, {} failed; {} self-intersecting, {} free of \
             self-intersections{time}{cut}",
            count(s.files, "file", "files"),
            s.ok,
            s.failed,
            s.intersecting,
            s.embedded
        ));
        // How far the flow moved the meshes it wrote (changed ones only), and how
        // much of them is back at the input exactly.
        let mut moved: Vec<(f64, &str, Option<f64>)> = report
            .files
            .iter()
            .filter_map(|f| {
                let m = f.output.as_ref()?.moved?;
                let r = m.relative?;
                (r > 0.0).then_some((r, f.path.as_str(), m.returned))
            })
            .collect();
        if !moved.is_empty() {
            moved.sort_by(|a, b| a.0.total_cmp(&b.0));
            let median = moved[(moved.len() - 1) / 2].0;
            let (max, far, _) = moved[moved.len() - 1];
            let mut back: Vec<f64> = moved.iter().filter_map(|m| m.2).collect();
            back.sort_by(f64::total_cmp);
            let back = match back.get((back.len().max(1) - 1) / 2) {
                Some(b) => format!(
                    "; a median {:.1} % of their vertices are back at their input \
                     coordinates exactly",
                    100.0 * b
                ),
                None => String::new(),
            };
            say(&format!(
                "meshfix: {} moved from their inputs by a median {:.2} % of their bounding-box \
                 diagonals, at most {:.2} % ({far}){back}",
                count(moved.len(), "output", "outputs"),
                100.0 * median,
                100.0 * max,
            ));
        }
        const SHOWN: usize = 20;
        let differ: Vec<(&str, &str, f64, f64)> = report
            .files
            .iter()
            .filter_map(|f| {
                let (which, stats) = match &f.output {
                    Some(o) => ("output", &o.stats),
                    None => ("", f.input.as_ref()?),
                };
                let (signed, solid) = (stats.signed_volume?, stats.solid_volume?);
                let scale = signed.abs().max(solid.abs());
                ((signed - solid).abs() > 1e-9 * scale).then_some((
                    f.path.as_str(),
                    which,
                    signed,
                    solid,
                ))
            })
            .collect();
        for (path, which, signed, solid) in differ.iter().take(SHOWN) {
            let which =
                if which.is_empty() { String::new() } else { format!(" {which}") };
            say(&format!(
                "meshfix: {path}:{which} signed volume {signed}, solid volume {solid}"
            ));
        }
        if differ.len() > SHOWN {
            say(&format!(
                "meshfix: … and {} more whose solid and signed volumes differ",
                differ.len() - SHOWN
            ));
        }
    }
}

impl Progress for StderrProgress {
    fn begin(&self, files: usize) {
        if let Some(bar) = &self.bar {
            bar.set_length(files as u64);
        }
    }

    fn file_progress(&self, file: &InputFile, done: u64, total: u64, status: &str) {
        let Some(multi) = &self.multi else { return };
        let Ok(mut bars) = self.file_bars.lock() else { return };
        let name = display_path(&file.path);
        let bar = bars.entry(name.clone()).or_insert_with(|| {
            let bar = multi.add(ProgressBar::new(total));
            if let Ok(style) = ProgressStyle::with_template(
                "  {spinner} {prefix} step {pos} (at most {len})  {wide_msg}",
            ) {
                bar.set_style(style);
            }
            bar.set_prefix(name);
            bar
        });
        bar.set_position(done);
        bar.set_message(status.to_string());
    }

    fn suspend(&self, work: &mut dyn FnMut()) {
        match &self.multi {
            Some(multi) => multi.suspend(work),
            None => work(),
        }
    }

    fn file_done(&self, r: &FileReport) {
        // A scene's objects report as `FILE#OBJECT`; its bar is the file's.
        let file = r.path.split_once('#').map_or(r.path.as_str(), |(f, _)| f);
        if let Some(bar) = self.file_bars.lock().ok().and_then(|mut b| b.remove(file)) {
            bar.finish_and_clear();
            if let Some(multi) = &self.multi {
                multi.remove(&bar);
            }
        }
        if let Some(bar) = &self.bar {
            bar.set_message(r.path.clone());
            bar.inc(1);
        }
        if r.status == Status::Failed && !self.quiet && self.errors {
            let msg = r.error.as_ref().map_or("failed", |e| e.message.as_str());
            self.line(format!("meshfix: error: {msg}"));
        }
    }

    fn end(&self) {
        self.clear();
    }
}

//! Command-line flags (clap) and the progress bar (indicatif): binary only.
//!
//! `Args` mirrors the flags and is only validated; [`Args::into_config`] resolves them
//! into the library's [`Config`] (ripgrep's low-level/high-level args split).

use std::io::IsTerminal;
use std::path::PathBuf;

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use meshfix::config::{parse_shard, CheckConfig, CommandConfig, ReportTarget};
use meshfix::pipeline::Progress;
use meshfix::report::{FileReport, Status};
use meshfix::{Config, FailOn};

const EXIT_CODES: &str = "\
Exit codes:
  0  nothing listed in --fail-on was found
  1  something listed in --fail-on was found (by default: a file failed to load or
     an export could not be written, or a mesh self-intersects)
  2  usage or fatal error (bad flags, unwritable report)";

/// Diagnose triangle meshes (OBJ, PLY, STL, OFF) in batch: topology, exact
/// self-intersections, area and volume, as one JSON report.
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
    /// Diagnose meshes: topology, exact self-intersections, area, volume. Writes a JSON
    /// report; writes no meshes.
    #[command(after_help = EXIT_CODES)]
    Check(CheckArgs),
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
                }),
            ),
        };
        common.into_config(command)
    }
}

/// The options every command takes.
#[derive(clap::Args, Debug)]
pub struct CommonArgs {
    /// Mesh files or directories (walked recursively; .obj .ply .stl .off).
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
    /// Findings that make the exit code 1: comma-separated from error, intersecting,
    /// open, non-manifold, degenerate; or none.
    #[arg(long, value_name = "LIST", default_value = "error,intersecting")]
    pub fail_on: String,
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
        config.fail_on = FailOn::parse(&self.fail_on)?;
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
    /// Skip the exact self-intersection test (self_intersections is then null).
    #[arg(long)]
    pub no_self_intersections: bool,
    /// For every self-intersecting mesh, write a PLY with intersecting faces red and a
    /// JSON list of the intersecting face pairs into this folder.
    #[arg(long, value_name = "DIR")]
    pub export_intersections: Option<PathBuf>,
}

/// The progress bar and the summary on standard error (hyperfine's one place for bars).
pub struct StderrProgress {
    bar: Option<ProgressBar>,
    quiet: bool,
}

impl StderrProgress {
    /// A bar only when standard error is a terminal and not `--quiet`.
    pub fn new(quiet: bool) -> Self {
        let show = !quiet && std::io::stderr().is_terminal();
        let bar = show.then(|| {
            let bar =
                ProgressBar::with_draw_target(Some(0), ProgressDrawTarget::stderr());
            if let Ok(style) = ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} files  {wide_msg}",
            ) {
                bar.set_style(style);
            }
            bar
        });
        StderrProgress { bar, quiet }
    }

    /// One line of totals, unless `--quiet`.
    pub fn summary(&self, report: &meshfix::report::Report) {
        if self.quiet {
            return;
        }
        let s = &report.summary;
        let time = s.elapsed_s.map(|t| format!(" in {t:.2} s")).unwrap_or_default();
        eprintln!(
            "meshfix: {} files: {} ok, {} failed; {} self-intersecting, {} free of \
             self-intersections{time}",
            s.files, s.ok, s.failed, s.intersecting, s.embedded
        );
    }
}

impl Progress for StderrProgress {
    fn begin(&self, files: usize) {
        if let Some(bar) = &self.bar {
            bar.set_length(files as u64);
        }
    }

    fn file_done(&self, r: &FileReport) {
        if let Some(bar) = &self.bar {
            bar.set_message(r.path.clone());
            bar.inc(1);
        }
        if r.status == Status::Failed && !self.quiet {
            let msg = r.error.as_ref().map_or("failed", |e| e.message.as_str());
            let line = format!("meshfix: error: {msg}");
            match &self.bar {
                Some(bar) => bar.println(line),
                None => eprintln!("{line}"),
            }
        }
    }

    fn end(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

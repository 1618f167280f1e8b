//! Command-line flags (clap) and the progress bar (indicatif): binary only.
//!
//! `Args` mirrors the flags and is only validated; [`Args::into_config`] resolves them
//! into the library's [`Config`] (ripgrep's low-level/high-level args split).

use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::{bail, Context};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use meshfix::pipeline::{Progress, ReportTarget};
use meshfix::report::{FileReport, Status};
use meshfix::{Config, FailOn};

const EXIT_CODES: &str = "\
Exit codes:
  0  nothing listed in --fail-on was found
  1  something listed in --fail-on was found (by default: a file failed to load, or
     a mesh self-intersects)
  2  usage or fatal error (bad flags, unwritable report)";

/// Diagnose and repair triangle meshes (OBJ, PLY, STL, OFF) in batch.
#[derive(Parser, Debug)]
#[command(name = "meshfix", version, about, after_help = EXIT_CODES)]
pub struct Args {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Diagnose meshes: topology, exact self-intersections, area, volume. Writes a JSON
    /// report; writes no meshes.
    #[command(after_help = EXIT_CODES)]
    Check(CheckArgs),
}

#[derive(clap::Args, Debug)]
pub struct CheckArgs {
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
    /// Skip the exact self-intersection test (self_intersections is then null).
    #[arg(long)]
    pub no_self_intersections: bool,
    /// For every self-intersecting mesh, write a PLY with intersecting faces red and a
    /// JSON list of the intersecting face pairs into this folder.
    #[arg(long, value_name = "DIR")]
    pub export_intersections: Option<PathBuf>,
}

impl CheckArgs {
    /// Resolves the flags into a [`Config`].
    pub fn into_config(self) -> anyhow::Result<(Config, bool)> {
        let mut config = Config::check(self.paths);
        if let Some(j) = self.jobs {
            if j == 0 {
                bail!("--jobs must be at least 1");
            }
            config.jobs = j;
        }
        config.report = match self.report.as_str() {
            "-" => ReportTarget::Stdout,
            p => ReportTarget::File(PathBuf::from(p)),
        };
        config.jsonl = self.jsonl;
        config.fail_on = FailOn::parse(&self.fail_on).map_err(anyhow::Error::msg)?;
        if let Some(t) = self.timeout {
            if !(t.is_finite() && t > 0.0) {
                bail!("--timeout must be a positive number of seconds, got {t}");
            }
            config.timeout = Some(Duration::from_secs_f64(t));
        }
        if let Some(s) = &self.shard {
            config.shard = Some(parse_shard(s).with_context(|| format!("--shard {s}"))?);
        }
        config.no_timings = self.no_timings;
        config.self_intersections = !self.no_self_intersections;
        if self.no_self_intersections && self.export_intersections.is_some() {
            bail!("--export-intersections needs the self-intersection test (drop --no-self-intersections)");
        }
        config.export_intersections = self.export_intersections;
        Ok((config, self.quiet))
    }
}

fn parse_shard(s: &str) -> anyhow::Result<(usize, usize)> {
    let (k, n) = s.split_once('/').context("expected K/N, e.g. 1/4")?;
    let k: usize = k.trim().parse().context("K is not a whole number")?;
    let n: usize = n.trim().parse().context("N is not a whole number")?;
    if n == 0 || k == 0 || k > n {
        bail!("expected 1 <= K <= N");
    }
    Ok((k, n))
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

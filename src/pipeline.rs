//! The batch pipeline: inputs → files → rayon → [`process_file`] → [`Report`].
//!
//! A file that fails (or panics) becomes a `failed` entry and the batch goes on
//! (oxipng's `process_file`); the exit code is decided here from the report and
//! `--fail-on`, deliberately: 0 only when nothing listed in `--fail-on` was found.

use std::io::Write;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use rayon::prelude::*;
use serde_json::json;

use crate::deadline::{Deadline, TimedOut};
use crate::error::{Error, Result};
use crate::intersect;
use crate::io::{self, display_path, refuse_input, Format};
use crate::mesh::{mesh_stats, weld, Connectivity};
use crate::report::{
    ErrorReport, FileReport, MeshStats, Report, SelfIntersections, Status, Summary,
    Timings, Tool,
};

/// Findings that can make the exit code 1 (`--fail-on`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FailOn {
    /// A file failed (`error`).
    pub error: bool,
    /// A mesh self-intersects (`intersecting`).
    pub intersecting: bool,
    /// A mesh has boundary edges (`open`).
    pub open: bool,
    /// A mesh is not manifold (`non-manifold`).
    pub non_manifold: bool,
    /// A mesh has zero-area faces (`degenerate`).
    pub degenerate: bool,
}

impl Default for FailOn {
    /// `error,intersecting`.
    fn default() -> Self {
        FailOn {
            error: true,
            intersecting: true,
            open: false,
            non_manifold: false,
            degenerate: false,
        }
    }
}

impl FailOn {
    /// Parses a comma-separated list (`"error,open"`); `"none"` or an empty list selects
    /// nothing.
    pub fn parse(list: &str) -> std::result::Result<FailOn, String> {
        let mut f = FailOn {
            error: false,
            intersecting: false,
            open: false,
            non_manifold: false,
            degenerate: false,
        };
        for item in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            match item {
                "error" => f.error = true,
                "intersecting" => f.intersecting = true,
                "open" => f.open = true,
                "non-manifold" => f.non_manifold = true,
                "degenerate" => f.degenerate = true,
                "none" => {}
                other => {
                    return Err(format!(
                        "unknown --fail-on item '{other}' (expected error, intersecting, \
                         open, non-manifold, degenerate or none)"
                    ))
                }
            }
        }
        Ok(f)
    }

    /// The selected items, in a fixed order.
    pub fn names(&self) -> Vec<&'static str> {
        let all = [
            (self.error, "error"),
            (self.intersecting, "intersecting"),
            (self.open, "open"),
            (self.non_manifold, "non-manifold"),
            (self.degenerate, "degenerate"),
        ];
        all.iter().filter(|(on, _)| *on).map(|(_, n)| *n).collect()
    }

    /// Whether `file` shows something selected.
    pub fn triggered_by(&self, file: &FileReport) -> bool {
        if file.status == Status::Failed {
            return self.error;
        }
        let Some(s) = &file.input else { return false };
        (self.intersecting && s.self_intersections.is_some_and(|x| x.pairs > 0))
            || (self.open && !s.closed)
            || (self.non_manifold && !s.manifold)
            || (self.degenerate && s.degenerate_faces > 0)
    }
}

/// Where the report goes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ReportTarget {
    /// Standard output.
    Stdout,
    /// A file, written atomically (JSON) or appended line by line (`--jsonl`).
    File(PathBuf),
}

/// Everything a run needs, resolved and validated (ripgrep's `HiArgs`): the binary
/// builds it from its flags, tests build it directly.
#[derive(Clone, Debug)]
pub struct Config {
    /// `"check"` (the only command so far).
    pub command: String,
    /// Files and directories as given.
    pub inputs: Vec<PathBuf>,
    /// Worker threads (≥ 1).
    pub jobs: usize,
    /// Where the report goes.
    pub report: ReportTarget,
    /// One JSON object per file, written as each finishes, instead of one report.
    pub jsonl: bool,
    /// What makes the exit code 1.
    pub fail_on: FailOn,
    /// Per-file time limit.
    pub timeout: Option<Duration>,
    /// Process only slice `k` (1-based) of `n`.
    pub shard: Option<(usize, usize)>,
    /// Leave every timing field out of the report.
    pub no_timings: bool,
    /// Run the exact self-intersection test.
    pub self_intersections: bool,
    /// Write a coloured PLY and a pair list for every intersecting mesh into this folder.
    pub export_intersections: Option<PathBuf>,
}

impl Config {
    /// A `check` of `inputs` with the default options.
    pub fn check(inputs: Vec<PathBuf>) -> Self {
        Config {
            command: "check".into(),
            inputs,
            jobs: std::thread::available_parallelism().map_or(1, |n| n.get()),
            report: ReportTarget::Stdout,
            jsonl: false,
            fail_on: FailOn::default(),
            timeout: None,
            shard: None,
            no_timings: false,
            self_intersections: true,
            export_intersections: None,
        }
    }

    /// The report's `settings`: every effective option. `jobs` changes only speed, so
    /// it is left out under `--no-timings`, which promises identical bytes for any
    /// `--jobs`.
    pub fn settings(&self) -> serde_json::Value {
        let mut s = json!({
            "inputs": self.inputs.iter().map(|p| display_path(p)).collect::<Vec<_>>(),
            "report": match &self.report {
                ReportTarget::Stdout => "-".to_string(),
                ReportTarget::File(p) => display_path(p),
            },
            "jsonl": self.jsonl,
            "fail_on": self.fail_on.names(),
            "timeout_s": self.timeout.map(|d| d.as_secs_f64()),
            "shard": self.shard.map(|(k, n)| format!("{k}/{n}")),
            "no_timings": self.no_timings,
            "self_intersections": self.self_intersections,
            "export_intersections": self.export_intersections.as_deref().map(display_path),
        });
        if !self.no_timings {
            s["jobs"] = json!(self.jobs);
        }
        s
    }
}

/// Observes a batch as it runs (the binary draws a progress bar with it).
pub trait Progress: Sync {
    /// The batch will process `files` files.
    fn begin(&self, files: usize) {
        let _ = files;
    }
    /// One file finished.
    fn file_done(&self, report: &FileReport) {
        let _ = report;
    }
    /// The batch finished.
    fn end(&self) {}
}

/// A [`Progress`] that shows nothing.
pub struct NoProgress;
impl Progress for NoProgress {}

/// The result of a batch.
#[derive(Debug)]
pub struct Outcome {
    /// The report as written.
    pub report: Report,
    /// 0 when nothing in `--fail-on` was found, else 1.
    pub exit_code: u8,
}

/// A file to process: its path and its path relative to the input it was found under
/// (for mirroring into output folders).
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct InputFile {
    /// The path to open.
    pub path: PathBuf,
    /// `path` relative to the input argument it came from (the file name for a file
    /// argument).
    pub relative: PathBuf,
}

/// Expands `inputs` into the sorted, de-duplicated list of mesh files: directories are
/// walked recursively with entries sorted and symbolic links not followed; files are
/// picked by extension (.obj .ply .stl .off, any case). A file named explicitly is kept
/// whatever its extension (it then fails as unsupported), and so is a path that does not
/// exist (it fails as an I/O error), so that no input silently disappears.
pub fn collect_files(inputs: &[PathBuf]) -> Vec<InputFile> {
    let mut files = Vec::new();
    for input in inputs {
        if input.is_dir() {
            walk(input, input, &mut files);
        } else {
            let relative = input.file_name().map_or_else(|| input.clone(), PathBuf::from);
            files.push(InputFile { path: input.clone(), relative });
        }
    }
    files.sort_by_cached_key(|f| display_path(&f.path));
    files.dedup_by(|a, b| a.path == b.path);
    files
}

fn walk(root: &Path, dir: &Path, out: &mut Vec<InputFile>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        // An unreadable folder is reported as a failed entry, not skipped silently.
        out.push(InputFile { path: dir.to_path_buf(), relative: relative_to(root, dir) });
        return;
    };
    let mut paths: Vec<_> = entries.filter_map(|e| e.ok()).collect();
    paths.sort_by_key(|e| e.file_name());
    for entry in paths {
        let Ok(kind) = entry.file_type() else { continue };
        let path = entry.path();
        if kind.is_symlink() {
            continue;
        } else if kind.is_dir() {
            walk(root, &path, out);
        } else if kind.is_file() && Format::from_path(&path).is_some() {
            out.push(InputFile { relative: relative_to(root, &path), path });
        }
    }
}

fn relative_to(root: &Path, path: &Path) -> PathBuf {
    path.strip_prefix(root).map_or_else(|_| path.to_path_buf(), Path::to_path_buf)
}

/// Keeps slice `k` (1-based) of `n` of the sorted list: files `k-1, k-1+n, …`.
/// Round-robin slices balance sizes better than contiguous ones when names cluster.
pub fn shard(files: Vec<InputFile>, shard: Option<(usize, usize)>) -> Vec<InputFile> {
    match shard {
        None => files,
        Some((k, n)) => files
            .into_iter()
            .enumerate()
            .filter(|(i, _)| i % n == k - 1)
            .map(|(_, f)| f)
            .collect(),
    }
}

fn seconds(t: Instant) -> f64 {
    t.elapsed().as_secs_f64()
}

/// Runs `work`, turning a panic inside it into [`Error::Internal`] on `path`, so that a
/// bug on one file cannot take the batch down.
fn catch_internal<T>(path: &Path, work: impl FnOnce() -> Result<T>) -> Result<T> {
    catch_unwind(AssertUnwindSafe(work)).unwrap_or_else(|panic| {
        let message = panic
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "panic".into());
        Err(Error::Internal { path: path.to_path_buf(), message })
    })
}

/// Processes one file: load, weld, stats, exact self-intersections, exports. Never
/// panics: a panic inside becomes a `failed` entry of kind `internal`.
pub fn process_file(file: &InputFile, config: &Config) -> FileReport {
    let start = Instant::now();
    let mut timings = Timings::default();
    let result = catch_internal(&file.path, || process_inner(file, config, &mut timings));
    let (status, error, input, exports) = match result {
        Ok((stats, exports)) => (Status::Ok, None, Some(stats), exports),
        Err(e) => (Status::Failed, Some(ErrorReport::from(&e)), None, Vec::new()),
    };
    FileReport {
        path: display_path(&file.path),
        status,
        error,
        input,
        exports,
        elapsed_s: (!config.no_timings).then(|| seconds(start)),
        timings_s: (!config.no_timings).then_some(timings),
    }
}

fn process_inner(
    file: &InputFile,
    config: &Config,
    timings: &mut Timings,
) -> Result<(MeshStats, Vec<String>)> {
    let deadline = Deadline::after(config.timeout);
    let timed_out = |_: TimedOut| Error::Timeout {
        path: file.path.clone(),
        secs: config.timeout.map_or(0.0, |d| d.as_secs_f64()),
    };
    let t = Instant::now();
    let raw = io::read(&file.path)?;
    timings.load = Some(seconds(t));
    deadline.check().map_err(timed_out)?;

    let t = Instant::now();
    let welded = weld(&raw);
    drop(raw);
    let connectivity = Connectivity::new(&welded.mesh);
    let mut stats = MeshStats::from(mesh_stats(&welded, &connectivity));
    timings.stats = Some(seconds(t));
    deadline.check().map_err(timed_out)?;

    let mut exports = Vec::new();
    if config.self_intersections {
        let t = Instant::now();
        let si =
            intersect::SelfIntersector::with_connectivity(&welded.mesh, &connectivity);
        let counts = si.count(&welded.mesh, &deadline).map_err(timed_out)?;
        stats.self_intersections = Some(SelfIntersections {
            pairs: counts.pairs as usize,
            faces: counts.faces(),
            between_components: counts.between_components as usize,
        });
        timings.self_intersections = Some(seconds(t));
        if let (Some(dir), true) = (&config.export_intersections, counts.pairs > 0) {
            let t = Instant::now();
            let pairs = if counts.pairs <= intersect::EXPORT_MAX_PAIRS {
                Some(si.all_pairs(&welded.mesh, &deadline).map_err(timed_out)?)
            } else {
                None
            };
            exports = intersect::export(
                &welded.mesh,
                &counts,
                pairs.as_deref(),
                dir,
                &file.relative,
                &config.inputs,
            )?;
            timings.write = Some(seconds(t));
        }
    }
    Ok((stats, exports))
}

/// Runs a whole batch as `config` says, writing the report, and returns it with the
/// exit code. `Err` only for fatal errors (the report cannot be written): exit code 2.
pub fn run_batch(config: &Config, progress: &dyn Progress) -> Result<Outcome> {
    let start = Instant::now();
    let files = shard(collect_files(&config.inputs), config.shard);
    let mut sink = ReportSink::open(config)?;
    progress.begin(files.len());
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(config.jobs.max(1))
        .build()
        .map_err(|e| Error::Internal {
            path: PathBuf::from("<thread pool>"),
            message: e.to_string(),
        })?;
    let sink_lock = Mutex::new(&mut sink);
    let reports: Vec<FileReport> = pool.install(|| {
        files
            .par_iter()
            .map(|f| {
                let r = process_file(f, config);
                if let Ok(mut s) = sink_lock.lock() {
                    s.file_done(&r);
                }
                progress.file_done(&r);
                r
            })
            .collect()
    });
    progress.end();
    let report = assemble(config, reports, (!config.no_timings).then(|| seconds(start)));
    let exit_code = u8::from(report.files.iter().any(|f| config.fail_on.triggered_by(f)));
    sink.finish(&report)?;
    Ok(Outcome { report, exit_code })
}

/// The report of `files` (sorted here by path) under `config`.
fn assemble(
    config: &Config,
    mut files: Vec<FileReport>,
    elapsed_s: Option<f64>,
) -> Report {
    files.sort_by(|a, b| a.path.cmp(&b.path));
    let mut summary = summarize(&files);
    summary.elapsed_s = elapsed_s;
    Report {
        schema_version: crate::report::SCHEMA_VERSION,
        tool: Tool::default(),
        command: config.command.clone(),
        settings: config.settings(),
        summary,
        files,
    }
}

fn summarize(files: &[FileReport]) -> Summary {
    let mut s = Summary { files: files.len(), ..Summary::default() };
    for f in files {
        match f.status {
            Status::Ok => s.ok += 1,
            Status::Failed => s.failed += 1,
        }
        if let Some(x) = f.input.as_ref().and_then(|i| i.self_intersections) {
            if x.pairs > 0 {
                s.intersecting += 1;
            } else {
                s.embedded += 1;
            }
        }
    }
    s
}

/// Writes the report: JSONL lines as files finish, or the whole JSON at the end; a
/// report file is created (valid, with no files yet) before any work and rewritten
/// atomically at most every [`PARTIAL_EVERY`] as files finish, so a long batch can be
/// watched and an interrupted one leaves a valid partial report (hyperfine's
/// intermediate exports).
struct ReportSink {
    config: Config,
    line_out: Option<Box<dyn Write + Send>>,
    failed: Option<Error>,
    /// Reports finished so far, for the partial rewrites of a report file.
    done: Vec<FileReport>,
    last_write: Instant,
}

/// Interval between partial rewrites of a report file.
const PARTIAL_EVERY: Duration = Duration::from_secs(2);

impl ReportSink {
    /// Opens the target before any work, so an unwritable report fails at once (exit 2)
    /// instead of after an hour of processing.
    fn open(config: &Config) -> Result<Self> {
        let mut sink = ReportSink {
            config: config.clone(),
            line_out: None,
            failed: None,
            done: Vec::new(),
            last_write: Instant::now(),
        };
        if let ReportTarget::File(p) = &config.report {
            refuse_input(p, &config.inputs)?;
        }
        match (&config.report, config.jsonl) {
            (ReportTarget::Stdout, true) => {
                sink.line_out = Some(Box::new(std::io::stdout()))
            }
            (ReportTarget::File(p), true) => {
                let f = std::fs::File::create(p).map_err(|e| Error::io(p, e))?;
                sink.line_out = Some(Box::new(std::io::BufWriter::new(f)));
            }
            (ReportTarget::File(_), false) => {
                sink.write_file(&assemble(config, Vec::new(), None))?
            }
            (ReportTarget::Stdout, false) => {}
        }
        Ok(sink)
    }

    fn file_done(&mut self, r: &FileReport) {
        let res = match (&self.config.report, self.config.jsonl) {
            (_, true) => match self.line_out.as_mut() {
                Some(out) => serde_json::to_writer(&mut *out, r)
                    .map_err(std::io::Error::from)
                    .and_then(|_| out.write_all(b"\n"))
                    .and_then(|_| out.flush())
                    .map_err(|e| Error::io(&self.path(), e)),
                None => Ok(()),
            },
            (ReportTarget::File(_), false) => {
                self.done.push(r.clone());
                if self.last_write.elapsed() >= PARTIAL_EVERY {
                    self.last_write = Instant::now();
                    let partial = assemble(&self.config, self.done.clone(), None);
                    self.write_file(&partial)
                } else {
                    Ok(())
                }
            }
            (ReportTarget::Stdout, false) => Ok(()),
        };
        if let (Err(e), None) = (res, &self.failed) {
            self.failed = Some(e);
        }
    }

    /// Writes `report` to the report file, atomically.
    fn write_file(&self, report: &Report) -> Result<()> {
        match &self.config.report {
            ReportTarget::File(p) => io::write_atomic(p, |w| {
                serde_json::to_writer_pretty(&mut *w, report)?;
                w.write_all(b"\n")
            }),
            ReportTarget::Stdout => Ok(()),
        }
    }

    fn path(&self) -> PathBuf {
        match &self.config.report {
            ReportTarget::Stdout => PathBuf::from("<stdout>"),
            ReportTarget::File(p) => p.clone(),
        }
    }

    fn finish(mut self, report: &Report) -> Result<()> {
        if let Some(e) = self.failed.take() {
            return Err(e);
        }
        if self.config.jsonl {
            return Ok(());
        }
        match &self.config.report {
            ReportTarget::Stdout => {
                let stdout = std::io::stdout();
                let mut lock = stdout.lock();
                serde_json::to_writer_pretty(&mut lock, report)
                    .map_err(std::io::Error::from)
                    .and_then(|_| lock.write_all(b"\n"))
                    .and_then(|_| lock.flush())
                    .map_err(|e| Error::io(Path::new("<stdout>"), e))
            }
            ReportTarget::File(_) => self.write_file(report),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_becomes_an_internal_error_naming_the_file() {
        let path = Path::new("some/mesh.obj");
        let r: Result<()> = catch_internal(path, || panic!("index out of bounds: boom"));
        let e = r.expect_err("the panic is caught");
        assert_eq!(e.kind(), crate::error::ErrorKind::Internal);
        let msg = e.to_string();
        assert!(msg.contains("some/mesh.obj") && msg.contains("boom"), "{msg}");
        let fine: Result<u8> = catch_internal(path, || Ok(3));
        assert_eq!(fine.ok(), Some(3));
    }

    #[test]
    fn shards_are_round_robin_and_one_based() {
        let files: Vec<InputFile> = (0..7)
            .map(|i| InputFile {
                path: PathBuf::from(format!("{i}.obj")),
                relative: PathBuf::new(),
            })
            .collect();
        let names = |k| {
            shard(files.clone(), Some((k, 3)))
                .iter()
                .map(|f| display_path(&f.path))
                .collect::<Vec<_>>()
        };
        assert_eq!(names(1), ["0.obj", "3.obj", "6.obj"]);
        assert_eq!(names(2), ["1.obj", "4.obj"]);
        assert_eq!(names(3), ["2.obj", "5.obj"]);
    }

    #[test]
    fn fail_on_parses_and_names() {
        let f = FailOn::parse("open, degenerate").unwrap();
        assert_eq!(f.names(), ["open", "degenerate"]);
        assert_eq!(FailOn::parse("none").unwrap().names(), Vec::<&str>::new());
        assert!(FailOn::parse("bogus").is_err());
        assert_eq!(FailOn::default().names(), ["error", "intersecting"]);
    }
}

//! The batch runner: inputs → files → shard → rayon → the command's
//! [`Step`](crate::commands::Step) → [`FileReport`] → exporters, summary, exit code.
//!
//! It knows nothing of geometry. It validates the [`Config`] before anything else,
//! collects the files, opens the exporters (so an unwritable report fails at once),
//! runs every file on a rayon pool of `jobs` threads, catches a panic on one file as
//! a `failed` entry of kind `internal` (oxipng's `process_file`) and goes on, and
//! decides the exit code from the report and `--fail-on`: 0 only when nothing listed
//! in `--fail-on` was found. When standard output is closed (`meshfix … | head`), no
//! new file is started and the run ends with the broken pipe error, which the binary
//! treats as success (ripgrep).

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use rayon::prelude::*;

use crate::commands::{step_for, FileContext, Step};
use crate::deadline::Deadline;
use crate::error::{Error, Result};
use crate::io::{display_path, export::is_own_output, Format};
use crate::report::export::ExportManager;
use crate::report::{ErrorReport, FileReport, Report, Status, Summary, Timings, Tool};

pub use crate::config::{Config, FailOn, ReportTarget};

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
/// picked by extension (.obj .ply .stl .off, any case). The walk skips meshfix's own
/// outputs (files named `*.intersections.ply` / `*.intersections.json`, see
/// [`is_own_output`]) and does not enter the folders in `skip_dirs` (the output
/// folders, compared after resolving links). A file named explicitly is kept whatever
/// its name or extension (it then fails as unsupported), and so is a path that does
/// not exist (it fails as an I/O error) and a folder that cannot be listed, so that no
/// input silently disappears.
pub fn collect_files(inputs: &[PathBuf], skip_dirs: &[&Path]) -> Vec<InputFile> {
    let skip: Vec<PathBuf> =
        skip_dirs.iter().filter_map(|d| d.canonicalize().ok()).collect();
    let mut files = Vec::new();
    for input in inputs {
        if input.is_dir() {
            walk(input, input, &skip, &mut files);
        } else {
            let relative = input.file_name().map_or_else(|| input.clone(), PathBuf::from);
            files.push(InputFile { path: input.clone(), relative });
        }
    }
    files.sort_by_cached_key(|f| display_path(&f.path));
    files.dedup_by(|a, b| a.path == b.path);
    files
}

fn walk(root: &Path, dir: &Path, skip: &[PathBuf], out: &mut Vec<InputFile>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        // An unreadable folder is reported as a failed entry (kind `io`, with the
        // reason: see `io::read`), not skipped silently.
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
            let is_output =
                !skip.is_empty() && path.canonicalize().is_ok_and(|c| skip.contains(&c));
            if !is_output {
                walk(root, &path, skip, out);
            }
        } else if kind.is_file()
            && Format::from_path(&path).is_some()
            && !is_own_output(&path)
        {
            out.push(InputFile { relative: relative_to(root, &path), path });
        }
    }
}

fn relative_to(root: &Path, path: &Path) -> PathBuf {
    path.strip_prefix(root).map_or_else(|_| path.to_path_buf(), Path::to_path_buf)
}

/// Keeps slice `k` (1-based) of `n` of the sorted list: files `k-1, k-1+n, …`.
/// Round-robin slices balance sizes better than contiguous ones when names cluster.
/// A slice [`Config::validate`] rejects (`n = 0`, `k = 0`, `k > n`) keeps nothing.
pub fn shard(files: Vec<InputFile>, shard: Option<(usize, usize)>) -> Vec<InputFile> {
    match shard {
        None => files,
        Some((_, 0)) => Vec::new(),
        Some((k, n)) => files
            .into_iter()
            .enumerate()
            .filter(|(i, _)| i % n + 1 == k)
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

/// Processes one file with the step of `config`'s command. Never panics: a panic
/// inside becomes a `failed` entry of kind `internal`.
pub fn process_file(file: &InputFile, config: &Config) -> FileReport {
    run_step(step_for(config).as_ref(), file, config)
}

/// Processes one file with `step`: the per-file deadline, timings, the caught panic.
fn run_step(step: &dyn Step, file: &InputFile, config: &Config) -> FileReport {
    let start = Instant::now();
    let mut timings = Timings::default();
    let ctx = FileContext {
        file,
        deadline: Deadline::after(config.timeout()),
        timeout_s: config.timeout_s,
    };
    let result = catch_internal(&file.path, || step.process(&ctx, &mut timings));
    let mut report = FileReport {
        path: display_path(&file.path),
        status: Status::Ok,
        error: None,
        input: None,
        output: None,
        exports: Vec::new(),
        export_error: None,
        elapsed_s: (!config.no_timings).then(|| seconds(start)),
        timings_s: (!config.no_timings).then_some(timings),
    };
    match result {
        Ok(outcome) => {
            report.input = outcome.input;
            report.output = outcome.output;
            report.exports = outcome.exports;
            report.export_error = outcome.export_error;
        }
        Err(e) => {
            report.status = Status::Failed;
            report.error = Some(ErrorReport::from(&e));
        }
    }
    report
}

/// Runs a whole batch as `config` says, writing the report, and returns it with the
/// exit code. `Err` only for fatal errors (an invalid configuration, a report that
/// cannot be written, a closed standard output): exit code 2, except that the binary
/// treats a closed standard output as success.
pub fn run_batch(config: &Config, progress: &dyn Progress) -> Result<Outcome> {
    config.validate()?;
    let files = collect_files(&config.inputs, &config.output_dirs());
    let exporters =
        ExportManager::for_config(config, &assemble(config, Vec::new(), None))?;
    run_files(config, files, progress, exporters)
}

/// [`run_batch`] with the exporters given (for a library user's own formats, or a
/// test's failing writer) instead of those `config.report` asks for.
pub fn run_batch_with(
    config: &Config,
    progress: &dyn Progress,
    exporters: ExportManager,
) -> Result<Outcome> {
    config.validate()?;
    let files = collect_files(&config.inputs, &config.output_dirs());
    run_files(config, files, progress, exporters)
}

fn run_files(
    config: &Config,
    files: Vec<InputFile>,
    progress: &dyn Progress,
    exporters: ExportManager,
) -> Result<Outcome> {
    let start = Instant::now();
    let files = shard(files, config.shard);
    let step = step_for(config);
    progress.begin(files.len());
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(config.jobs.max(1))
        .build()
        .map_err(|e| Error::Internal {
            path: PathBuf::from("<thread pool>"),
            message: e.to_string(),
        })?;
    // The exporters and the reports finished so far (for partial rewrites).
    let sink = Mutex::new((exporters, Vec::<FileReport>::new()));
    let stop = AtomicBool::new(false);
    let reports: Vec<FileReport> = pool.install(|| {
        files
            .par_iter()
            .filter_map(|f| {
                if stop.load(Ordering::Relaxed) {
                    return None;
                }
                let r = run_step(step.as_ref(), f, config);
                if let Ok(mut guard) = sink.lock() {
                    let (exporters, done) = &mut *guard;
                    done.push(r.clone());
                    exporters.file_done(&r, &|| assemble(config, done.clone(), None));
                    if exporters.closed() {
                        stop.store(true, Ordering::Relaxed);
                    }
                }
                progress.file_done(&r);
                Some(r)
            })
            .collect()
    });
    progress.end();
    let report = assemble(config, reports, (!config.no_timings).then(|| seconds(start)));
    let exit_code = u8::from(report.files.iter().any(|f| config.fail_on.triggered_by(f)));
    let (exporters, _) = sink.into_inner().unwrap_or_else(|p| p.into_inner());
    exporters.finish(&report)?;
    Ok(Outcome { report, exit_code })
}

/// The report of `files` (sorted here by path) under `config`.
pub(crate) fn assemble(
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
        command: config.command.name().to_string(),
        settings: config.settings().to_sorted(),
        summary,
        files,
    }
}

/// Totals; `intersecting` and `embedded` look at the output mesh where there is one,
/// else the input ([`FileReport::result_stats`]).
fn summarize(files: &[FileReport]) -> Summary {
    let mut s = Summary { files: files.len(), ..Summary::default() };
    for f in files {
        match f.status {
            Status::Ok => s.ok += 1,
            Status::Failed => s.failed += 1,
        }
        if let Some(x) = f.result_stats().and_then(|i| i.self_intersections) {
            if x.pairs > 0 {
                s.intersecting += 1;
            } else {
                s.embedded += 1;
            }
        }
    }
    s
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
}

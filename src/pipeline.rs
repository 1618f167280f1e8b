//! The batch runner: inputs → files → shard → rayon → the command's
//! [`Step`] → [`FileReport`] → exporters, summary, exit code.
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
use crate::io::scene::SceneObject;
use crate::io::{display_path, export::is_own_output};
use crate::report::export::ExportManager;
use crate::report::findings::findings_with;
use crate::report::summarize;
use crate::report::{ErrorReport, FileReport, Report, Status, Timings, Tool};

use crate::config::ConfigError;
pub use crate::config::{Config, FailOn, ReportTarget};

/// Observes a batch as it runs (the binary draws a progress bar with it).
pub trait Progress: Sync {
    /// The batch will process `files` files.
    fn begin(&self, files: usize) {
        let _ = files;
    }
    /// A long piece of work on one file moved on: `done` of at most `total` units
    /// (`flow`: steps of `--max-iters`), with a short status (`"intersecting"`).
    fn file_progress(&self, file: &InputFile, done: u64, total: u64, status: &str) {
        let _ = (file, done, total, status);
    }
    /// One file finished.
    fn file_done(&self, report: &FileReport) {
        let _ = report;
    }
    /// Runs `work`, which prints lines to standard output, with the progress display
    /// out of the way (indicatif's `suspend`), so that a bar drawn on the same terminal
    /// neither overwrites those lines nor is left broken by them.
    fn suspend(&self, work: &mut dyn FnMut()) {
        work();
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
        } else if kind.is_file() && crate::io::is_input(&path) && !is_own_output(&path) {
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

/// Processes one file with the step of `config`'s command: one report, or one per
/// object of a scene file. Never panics: a panic inside becomes a `failed` entry of
/// kind `internal`.
pub fn process_file(file: &InputFile, config: &Config) -> Vec<FileReport> {
    process_input(step_for(config).as_ref(), file, 0, config, &NoProgress, &|_| {})
}

/// One file's reports: a mesh file's one, or a scene file's one per object (each
/// `FILE#OBJECT`, processed in parallel, sorted later with the rest), or a scene that
/// could not be read as one `failed` entry.
fn process_input(
    step: &dyn Step,
    file: &InputFile,
    index: usize,
    config: &Config,
    progress: &dyn Progress,
    written: &(dyn Fn(&Path) + Sync),
) -> Vec<FileReport> {
    let ctx = Shared { config, progress, written };
    let Some(format) = crate::io::SceneFormat::from_path(&file.path) else {
        return vec![run_step(step, file, index, None, None, &ctx)];
    };
    let start = Instant::now();
    let objects =
        catch_internal(&file.path, || crate::io::read_scene(&file.path, format));
    let load = seconds(start);
    match objects {
        Ok(objects) => objects
            .par_iter()
            .map(|o| run_step(step, file, index, Some(o), Some(load), &ctx))
            .collect(),
        Err(e) => {
            let mut r = empty_report(file, None, config);
            r.status = Status::Failed;
            r.error = Some(ErrorReport::from(&e));
            r.elapsed_s = (!config.no_timings).then_some(load);
            if let Some(t) = &mut r.timings_s {
                t.load = Some(load);
            }
            r.findings =
                config.policy.apply(&file.path, findings_with(&r, &config.thresholds()));
            vec![r]
        }
    }
}

/// What every file of a batch is processed with.
struct Shared<'a> {
    config: &'a Config,
    progress: &'a dyn Progress,
    /// Told of every output a step wrote (for [`interrupt`]).
    written: &'a (dyn Fn(&Path) + Sync),
}

/// The report of `file` (or of its `object`) before any result.
fn empty_report(
    file: &InputFile,
    object: Option<&SceneObject>,
    config: &Config,
) -> FileReport {
    let path = display_path(&file.path);
    let path = match object {
        Some(o) => format!("{path}#{}", o.name),
        None => path,
    };
    let mut report = FileReport::new(path, object.map(|o| o.name.clone()));
    report.timings_s = (!config.no_timings).then(Timings::default);
    report
}

/// Processes one file (the `index`-th of the sorted list; or one `object` of a scene
/// file, read in `load` seconds) with `step`: the per-file deadline, timings, the caught panic.
fn run_step(
    step: &dyn Step,
    file: &InputFile,
    index: usize,
    object: Option<&SceneObject>,
    load: Option<f64>,
    shared: &Shared<'_>,
) -> FileReport {
    let (config, progress) = (shared.config, shared.progress);
    let start = Instant::now();
    let mut timings = Timings { load, ..Timings::default() };
    let ctx = FileContext {
        file,
        deadline: Deadline::after(config.timeout()),
        timeout_s: config.timeout_s,
        progress,
        object,
        thumbnail: config.html.is_some() && index < crate::render::MAX_THUMBNAIL_FILES,
        written: shared.written,
    };
    let result = catch_internal(&file.path, || step.process(&ctx, &mut timings));
    let mut report = empty_report(file, object, config);
    report.elapsed_s = (!config.no_timings).then(|| seconds(start));
    report.timings_s = (!config.no_timings).then_some(timings);
    match result {
        Ok(outcome) => {
            report.input = outcome.input;
            report.flow = outcome.flow;
            report.output = outcome.output;
            report.exports = outcome.exports;
            report.export_error = outcome.export_error;
            report.solid_mesh = outcome.solid_mesh;
            report.thumbnails = outcome.thumbnails;
        }
        Err(e) => {
            report.status = Status::Failed;
            report.error = Some(ErrorReport::from(&e));
        }
    }
    report.findings =
        config.policy.apply(&file.path, findings_with(&report, &config.thresholds()));
    report
}

/// Runs a whole batch as `config` says, writing the report, and returns it with the
/// exit code. `Err` only for fatal errors (an invalid configuration, a report that
/// cannot be written, a closed standard output): exit code 2, except that the binary
/// treats a closed standard output as success.
pub fn run_batch(config: &Config, progress: &dyn Progress) -> Result<Outcome> {
    let (step, files) = plan(config)?;
    let exporters =
        ExportManager::for_config(config, &assemble(config, Vec::new(), None))?;
    run_files(config, step, files, progress, exporters)
}

/// Everything a run checks before it writes anything: the configuration, the file
/// list (a folder that yields no mesh is a usage error), outputs that two inputs
/// would share, and output folders that cannot be created or written.
fn plan(config: &Config) -> Result<(Box<dyn Step>, Vec<InputFile>)> {
    config.validate()?;
    let files = collect_files(&config.inputs, &config.output_dirs());
    if let Some(dir) = config
        .inputs
        .iter()
        .find(|i| i.is_dir() && !files.iter().any(|f| f.path.starts_with(i)))
    {
        return Err(ConfigError::NoMeshFiles { path: display_path(dir) }.into());
    }
    let step = step_for(config);
    refuse_shared_outputs(step.as_ref(), &files)?;
    if !files.is_empty() {
        for (flag, dir) in config.output_dirs_named() {
            prove_writable(flag, dir)?;
        }
    }
    Ok((step, files))
}

/// `Err(OutputClash)` naming both inputs when two of `files` would write one path
/// (all files, before sharding: the shards of one run share their output folder).
fn refuse_shared_outputs(step: &dyn Step, files: &[InputFile]) -> Result<()> {
    let mut seen: std::collections::HashMap<PathBuf, &InputFile> =
        std::collections::HashMap::new();
    for file in files {
        for out in step.outputs(file) {
            if let Some(first) = seen.get(&out) {
                return Err(ConfigError::OutputClash {
                    output: display_path(&out),
                    first: display_path(&first.path),
                    second: display_path(&file.path),
                }
                .into());
            }
            seen.insert(out, file);
        }
    }
    Ok(())
}

/// Creates `dir` and proves that a file can be created in it (a probe, created
/// exclusively and removed), so that a read-only mount fails the run at once with the
/// folder named instead of failing every file after all the work.
fn prove_writable(flag: &'static str, dir: &Path) -> Result<()> {
    let fail = |e: std::io::Error| ConfigError::OutputFolder {
        flag,
        path: display_path(dir),
        reason: e.to_string(),
    };
    std::fs::create_dir_all(dir).map_err(fail)?;
    let probe = dir.join(format!(".meshfix-probe-{}", std::process::id()));
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
        .map_err(fail)?;
    std::fs::remove_file(&probe).map_err(fail)?;
    Ok(())
}

/// [`run_batch`] with the exporters given (for a library user's own formats, or a
/// test's failing writer) instead of those `config.report` asks for.
pub fn run_batch_with(
    config: &Config,
    progress: &dyn Progress,
    exporters: ExportManager,
) -> Result<Outcome> {
    let (step, files) = plan(config)?;
    run_files(config, step, files, progress, exporters)
}

fn run_files(
    config: &Config,
    step: Box<dyn Step>,
    files: Vec<InputFile>,
    progress: &dyn Progress,
    exporters: ExportManager,
) -> Result<Outcome> {
    let start = Instant::now();
    let files = shard(files, config.shard);
    progress.begin(files.len());
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(config.jobs.max(1))
        .build()
        .map_err(|e| Error::Internal {
            path: PathBuf::from("<thread pool>"),
            message: e.to_string(),
        })?;
    let sink = std::sync::Arc::new(Mutex::new(Sink {
        exporters,
        done: Vec::new(),
        in_flight: std::collections::BTreeMap::new(),
        ended: false,
    }));
    let running =
        Running { sink: sink.clone(), config: config.clone(), files: files.len() };
    if let Ok(mut slot) = RUNNING.lock() {
        *slot = Some(running);
    }
    let stop = AtomicBool::new(false);
    let reports: Vec<FileReport> = pool.install(|| {
        files
            .par_iter()
            .enumerate()
            .flat_map_iter(|(index, f)| {
                if stop.load(Ordering::Relaxed) {
                    return Vec::new();
                }
                if let Ok(mut s) = sink.lock() {
                    if s.ended {
                        return Vec::new();
                    }
                    s.in_flight.insert(index, (f.clone(), Vec::new()));
                }
                let written = |p: &Path| {
                    if let Ok(mut s) = sink.lock() {
                        if let Some((_, outputs)) = s.in_flight.get_mut(&index) {
                            outputs.push(display_path(p));
                        }
                    }
                };
                let mut reports =
                    process_input(step.as_ref(), f, index, config, progress, &written);
                if let Ok(mut guard) = sink.lock() {
                    let s = &mut *guard;
                    s.in_flight.remove(&index);
                    for r in &mut reports {
                        if s.ended {
                            break;
                        }
                        // The partial reports never show pictures: keep one copy of
                        // the thumbnails, in `reports`.
                        let pictures = std::mem::take(&mut r.thumbnails);
                        s.done.push(r.clone());
                        r.thumbnails = pictures;
                        let (exporters, done) = (&mut s.exporters, &s.done);
                        // Lines printed through the progress bars, not under them.
                        progress.suspend(&mut || {
                            exporters
                                .file_done(r, &|| assemble(config, done.clone(), None))
                        });
                        if s.exporters.closed() {
                            stop.store(true, Ordering::Relaxed);
                        }
                    }
                }
                for r in &reports {
                    progress.file_done(r);
                }
                reports
            })
            .collect()
    });
    progress.end();
    let mut report =
        assemble(config, reports, (!config.no_timings).then(|| seconds(start)));
    report.complete = true;
    let exit_code = u8::from(report.files.iter().any(|f| config.fail_on.triggered_by(f)));
    if let Ok(mut slot) = RUNNING.lock() {
        *slot = None;
    }
    let mut guard = sink.lock().unwrap_or_else(|p| p.into_inner());
    if guard.ended {
        // A signal ended the batch and wrote its outputs: the process is exiting.
        return Err(Error::Interrupted);
    }
    guard.ended = true;
    guard.exporters.finish(&report)?;
    Ok(Outcome { report, exit_code })
}

/// What the workers of a batch share: the exporters, the reports finished so far
/// (for partial rewrites and for [`interrupt`]) and the files being processed.
struct Sink {
    exporters: ExportManager,
    done: Vec<FileReport>,
    /// The files started and not finished, by their index in the list, with the
    /// outputs each has written so far.
    in_flight: std::collections::BTreeMap<usize, (InputFile, Vec<String>)>,
    /// Whether the batch's outputs were written for the last time (at its end or by
    /// [`interrupt`]): nothing is written after that.
    ended: bool,
}

/// The batch running now, for [`interrupt`].
struct Running {
    sink: std::sync::Arc<Mutex<Sink>>,
    config: Config,
    files: usize,
}

static RUNNING: Mutex<Option<Running>> = Mutex::new(None);

/// What [`interrupt`] wrote.
#[derive(Debug)]
pub struct Interrupted {
    /// The report as written, `complete: false`.
    pub report: Report,
    /// How many files the batch had.
    pub files: usize,
}

/// Ends the running batch's outputs after a `signal` (`"SIGINT"`, `"SIGTERM"`): the
/// report (and JSONL, HTML, JUnit, SARIF) is written from what is known now, with
/// `complete: false` and `interrupted: signal`; every file finished is in it, and
/// every file being processed is a `failed` entry of kind `interrupted` that lists
/// the outputs it had written. Nothing is written by the batch after this. Call it
/// from a signal-handling thread, then end the process. `None` when no batch runs
/// (or it has ended). An error of an exporter is returned with the report.
pub fn interrupt(signal: &str) -> Option<(Interrupted, Result<()>)> {
    let (sink, config, files) = {
        let slot = RUNNING.lock().ok()?;
        let r = slot.as_ref()?;
        (r.sink.clone(), r.config.clone(), r.files)
    };
    let mut guard = sink.lock().unwrap_or_else(|p| p.into_inner());
    let s = &mut *guard;
    if s.ended {
        return None;
    }
    s.ended = true;
    let cut: Vec<FileReport> = s
        .in_flight
        .values()
        .map(|(file, outputs)| {
            let mut r = empty_report(file, None, &config);
            r.status = Status::Failed;
            // Outputs are announced before their rename: one may still be on its way.
            let (done, going): (Vec<&String>, Vec<&String>) =
                outputs.iter().partition(|p| Path::new(p.as_str()).exists());
            let list = |v: &[&String]| {
                v.iter().map(|p| p.as_str()).collect::<Vec<_>>().join(", ")
            };
            let mut written = String::new();
            if !done.is_empty() {
                written += &format!(" (written, not re-checked: {})", list(&done));
            }
            if !going.is_empty() {
                written += &format!(" (being written: {})", list(&going));
            }
            r.error = Some(ErrorReport {
                kind: crate::error::ErrorKind::Interrupted,
                message: format!(
                    "{}: interrupted by {signal} before it finished{written}",
                    display_path(&file.path)
                ),
                line: None,
                offset: None,
            });
            r.exports = outputs.clone();
            r.timings_s = None;
            r.findings =
                config.policy.apply(&file.path, findings_with(&r, &config.thresholds()));
            r
        })
        .collect();
    for r in &cut {
        s.done.push(r.clone());
        let (exporters, done) = (&mut s.exporters, &s.done);
        exporters.file_done(r, &|| assemble(&config, done.clone(), None));
    }
    let mut report = assemble(&config, s.done.clone(), None);
    report.interrupted = Some(signal.to_string());
    let result = s.exporters.finish(&report);
    Some((Interrupted { report, files }, result))
}

/// The report of `files` (sorted here by path) under `config`; with no files, the
/// empty report a JSON report file starts as ([`ExportManager::for_config`]).
pub fn assemble(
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
        complete: false,
        interrupted: None,
        summary,
        files,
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

    /// A writer whose `n`-th write (0-based) and every later one fails.
    struct FailingWriter {
        writes: usize,
        fail_at: usize,
    }

    impl std::io::Write for FailingWriter {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            self.writes += 1;
            if self.writes > self.fail_at {
                Err(std::io::Error::other("disk full"))
            } else {
                Ok(buf.len())
            }
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    /// Counts what it is told, to see that the batch ran to the end.
    struct Counting(std::sync::Arc<Mutex<(usize, usize)>>);

    impl crate::report::export::Exporter for Counting {
        fn file_done(&mut self, _: &FileReport, _: &dyn Fn() -> Report) -> Result<()> {
            self.0.lock().unwrap().0 += 1;
            Ok(())
        }
        fn finish(&mut self, _: &Report) -> Result<()> {
            self.0.lock().unwrap().1 += 1;
            Ok(())
        }
    }

    fn fixtures(rel: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures").join(rel)
    }

    /// A report that stops being writable mid-run is a fatal error (exit code 2), but
    /// only after the batch has finished, and the other exporters still finish.
    #[test]
    fn a_report_write_failing_mid_run_is_fatal_after_the_batch() {
        use crate::report::export::jsonl::JsonlExporter;
        let config = Config::check(vec![fixtures("meshes")]);
        let n = collect_files(&config.inputs, &[]).len();
        assert!(n > 3);
        let seen = std::sync::Arc::new(Mutex::new((0, 0)));
        let mut exporters = ExportManager::new();
        let failing = FailingWriter { writes: 0, fail_at: 3 };
        exporters
            .add(Box::new(JsonlExporter::new(Box::new(failing), Path::new("<test>"))));
        exporters.add(Box::new(Counting(seen.clone())));
        let err = run_batch_with(&config, &NoProgress, exporters).expect_err("fatal");
        assert!(matches!(&err, Error::Io { path, .. } if path == Path::new("<test>")));
        assert!(err.message().contains("disk full"), "{}", err.message());
        assert!(!err.is_broken_pipe());
        assert_eq!(
            *seen.lock().unwrap(),
            (n, 1),
            "every file ran, and finish was called"
        );
    }

    /// A closed pipe stops the batch: files not started are not processed.
    #[test]
    fn a_broken_pipe_stops_scheduling_files() {
        use crate::report::export::jsonl::JsonlExporter;
        struct Closed;
        impl std::io::Write for Closed {
            fn write(&mut self, _: &[u8]) -> std::io::Result<usize> {
                Err(std::io::ErrorKind::BrokenPipe.into())
            }
            fn flush(&mut self) -> std::io::Result<()> {
                Ok(())
            }
        }
        let mut config = Config::check(vec![fixtures("meshes")]);
        config.jobs = 1;
        let seen = std::sync::Arc::new(Mutex::new((0, 0)));
        let mut exporters = ExportManager::new();
        exporters
            .add(Box::new(JsonlExporter::new(Box::new(Closed), Path::new("<stdout>"))));
        exporters.add(Box::new(Counting(seen.clone())));
        let err = run_batch_with(&config, &NoProgress, exporters).expect_err("closed");
        assert!(err.is_broken_pipe(), "{err:?}");
        assert_eq!(seen.lock().unwrap().0, 1, "no file after the first");
    }

    /// `run_batch` rejects an invalid configuration before touching anything (the
    /// report file is not created), instead of panicking in `shard`.
    #[test]
    fn run_batch_validates_first() {
        let dir = tempfile::tempdir().unwrap();
        let report = dir.path().join("r.json");
        let mut config = Config::check(vec![fixtures("meshes")]);
        config.report = ReportTarget::File(report.clone());
        for bad in [
            |c: &mut Config| c.shard = Some((1, 0)),
            |c: &mut Config| c.shard = Some((0, 3)),
            |c: &mut Config| c.jobs = 0,
            |c: &mut Config| c.timeout_s = Some(f64::NAN),
            |c: &mut Config| c.inputs.clear(),
        ] {
            let mut c = config.clone();
            bad(&mut c);
            let err = run_batch(&c, &NoProgress).expect_err("rejected");
            assert!(matches!(err, Error::InvalidConfig(_)), "{err:?}");
            assert_eq!(err.kind(), crate::error::ErrorKind::Usage);
            assert!(!report.exists());
        }
        let one =
            InputFile { path: PathBuf::from("a.obj"), relative: PathBuf::from("a.obj") };
        assert!(shard(vec![one.clone()], Some((1, 0))).is_empty());
        assert!(shard(vec![one], Some((0, 1))).is_empty());
    }

    /// Summary and `--fail-on` read the output mesh where there is one.
    #[test]
    fn summary_and_fail_on_read_the_output_when_there_is_one() {
        let config = Config::check(vec![fixtures("meshes/interpenetrating_cubes.obj")]);
        let r = process_file(&collect_files(&config.inputs, &[])[0], &config).remove(0);
        let input = r.input.clone().expect("stats");
        assert!(input.self_intersections.unwrap().pairs > 0);
        assert!(config.fail_on.triggered_by(&r));
        let mut repaired = r.clone();
        let mut out = input.clone();
        out.self_intersections = Some(crate::report::SelfIntersections {
            pairs: 0,
            faces: 0,
            between_components: 0,
        });
        repaired.output = Some(crate::report::OutputStats {
            path: "out.ply".into(),
            format: "ply".into(),
            stats: out,
            moved: None,
        });
        repaired.findings = crate::report::findings::findings_of(&repaired);
        assert!(!config.fail_on.triggered_by(&repaired));
        let s = summarize(&[r, repaired]);
        assert_eq!((s.intersecting, s.embedded), (1, 1));
    }

    /// Every exporter write runs inside `Progress::suspend`, so that lines printed on
    /// standard output are not drawn over by the bars on the same terminal.
    #[test]
    fn exporters_write_with_the_progress_suspended() {
        use std::sync::atomic::AtomicUsize;
        use std::sync::Arc;
        struct Suspending(Arc<AtomicBool>);
        impl Progress for Suspending {
            fn suspend(&self, work: &mut dyn FnMut()) {
                self.0.store(true, Ordering::SeqCst);
                work();
                self.0.store(false, Ordering::SeqCst);
            }
        }
        struct Checking(Arc<AtomicBool>, Arc<AtomicUsize>);
        impl crate::report::export::Exporter for Checking {
            fn file_done(
                &mut self,
                _: &FileReport,
                _: &dyn Fn() -> Report,
            ) -> Result<()> {
                assert!(self.0.load(Ordering::SeqCst), "written while the bars are up");
                self.1.fetch_add(1, Ordering::SeqCst);
                Ok(())
            }
            fn finish(&mut self, _: &Report) -> Result<()> {
                Ok(())
            }
        }
        let config = Config::check(vec![fixtures("meshes")]);
        let flag = Arc::new(AtomicBool::new(false));
        let calls = Arc::new(AtomicUsize::new(0));
        let mut exporters = ExportManager::new();
        exporters.add(Box::new(Checking(flag.clone(), calls.clone())));
        let outcome = run_batch_with(&config, &Suspending(flag), exporters).unwrap();
        assert_eq!(calls.load(Ordering::SeqCst), outcome.report.files.len());
        assert!(outcome.report.complete, "a batch that ran to its end is complete");
        assert!(outcome.report.interrupted.is_none());
        // With no batch running there is nothing to interrupt.
        assert!(interrupt("SIGINT").is_none());
        // The report a file starts as is not complete.
        assert!(!assemble(&config, Vec::new(), None).complete);
    }

    /// Two inputs whose outputs would coincide are refused before anything runs, and
    /// the message names both.
    #[test]
    fn shared_outputs_are_refused_naming_both_inputs() {
        let dir = tempfile::tempdir().unwrap();
        for sub in ["a", "b"] {
            std::fs::create_dir(dir.path().join(sub)).unwrap();
            std::fs::write(dir.path().join(sub).join("m.off"), "OFF\n").unwrap();
        }
        let mut config = Config::new(
            vec![dir.path().join("a"), dir.path().join("b")],
            crate::config::CommandConfig::Flow(crate::config::FlowConfig {
                out: dir.path().join("out"),
                ..Default::default()
            }),
        );
        config.jobs = 1;
        let err = run_batch(&config, &NoProgress).expect_err("refused");
        assert_eq!(err.kind(), crate::error::ErrorKind::Usage);
        let msg = err.message();
        assert!(msg.contains("a/m.off") && msg.contains("b/m.off"), "{msg}");
        assert!(!dir.path().join("out").exists());
        // Each into its own folder is fine: only the refusal differs.
        config.inputs.pop();
        assert!(run_batch(&config, &NoProgress).is_ok());
    }
}

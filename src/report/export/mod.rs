//! Report exporters: one per output format, driven by one [`ExportManager`]
//! (hyperfine's `ExportManager`).
//!
//! The runner tells the manager about every file as it finishes and hands it the final
//! report at the end; the manager forwards both to each [`Exporter`]. A machine
//! format (JUnit, SARIF, HTML, …) is one new file here implementing [`Exporter`] and
//! one line in [`ExportManager::for_config`].
//!
//! An exporter that fails is not called again, and the first failure is returned by
//! [`ExportManager::finish`] (exit code 2) after the batch has run; the other
//! exporters still finish. A write to a closed standard output (`| head`) is
//! reported at once through [`ExportManager::closed`], so the runner can stop
//! scheduling files.

pub mod github;
pub mod html;
pub mod json;
pub mod jsonl;
pub mod junit;
pub mod sarif;
pub mod text;

use crate::config::{Config, MessageFormat, ReportTarget};
use crate::error::{Error, Result};
use crate::io::refuse_input;
use crate::report::{FileReport, Report};

/// One output format of the report.
pub trait Exporter: Send {
    /// One file finished. `partial` builds the report of the files finished so far
    /// (sorted, without totals of time), for formats that rewrite a file as they go.
    fn file_done(
        &mut self,
        file: &FileReport,
        partial: &dyn Fn() -> Report,
    ) -> Result<()>;

    /// The batch finished; `report` is the whole report.
    fn finish(&mut self, report: &Report) -> Result<()>;
}

/// The exporters of a run.
#[derive(Default)]
pub struct ExportManager {
    exporters: Vec<Slot>,
    first_error: Option<Error>,
    closed: bool,
}

struct Slot {
    exporter: Box<dyn Exporter>,
    failed: bool,
}

impl ExportManager {
    /// No exporters.
    pub fn new() -> Self {
        ExportManager::default()
    }

    /// The exporters `config` asks for, opened before any work so that an unwritable
    /// report fails at once (exit code 2) instead of after an hour of processing. A
    /// report file is refused when it would overwrite an input; a JSON report file is
    /// created at once as `empty` (a valid report with no files yet).
    pub fn for_config(config: &Config, empty: &Report) -> Result<Self> {
        let mut manager = ExportManager::new();
        if let ReportTarget::File(p) = &config.report {
            refuse_input(p, &config.inputs)?;
        }
        for p in config.junit.iter().chain(&config.sarif).chain(&config.html) {
            refuse_input(p, &config.inputs)?;
        }
        let human = config.message_format == MessageFormat::Human;
        let exporter: Box<dyn Exporter> = match (&config.report, config.jsonl) {
            (ReportTarget::Stdout, false) if human => {
                Box::new(text::TextExporter::stdout())
            }
            (ReportTarget::Stdout, true) => Box::new(jsonl::JsonlExporter::stdout()),
            (ReportTarget::File(p), true) => Box::new(jsonl::JsonlExporter::create(p)?),
            (ReportTarget::Stdout, false) => Box::new(json::JsonExporter::stdout()),
            (ReportTarget::File(p), false) => {
                Box::new(json::JsonExporter::create(p, empty)?)
            }
        };
        manager.add(exporter);
        if let Some(p) = &config.junit {
            manager.add(Box::new(junit::JunitExporter::new(p, config.fail_on.clone())));
        }
        if let Some(p) = &config.sarif {
            manager.add(Box::new(sarif::SarifExporter::new(p)));
        }
        if let Some(p) = &config.html {
            manager.add(Box::new(html::HtmlExporter::new(p)));
        }
        if config.annotations {
            manager.add(Box::new(github::GithubExporter::stderr()));
        }
        Ok(manager)
    }

    /// Adds an exporter.
    pub fn add(&mut self, exporter: Box<dyn Exporter>) {
        self.exporters.push(Slot { exporter, failed: false });
    }

    /// Tells every exporter that `file` finished. Errors are kept for
    /// [`ExportManager::finish`].
    pub fn file_done(&mut self, file: &FileReport, partial: &dyn Fn() -> Report) {
        for i in 0..self.exporters.len() {
            let slot = &mut self.exporters[i];
            if slot.failed {
                continue;
            }
            if let Err(e) = slot.exporter.file_done(file, partial) {
                slot.failed = true;
                self.record(e);
            }
        }
    }

    /// Whether an exporter found its standard output closed (the reader of a pipe went
    /// away): nothing more will be read, so the batch can stop.
    pub fn closed(&self) -> bool {
        self.closed
    }

    /// Hands the whole report to every exporter that has not failed, and returns the
    /// first error of the run, if any.
    pub fn finish(&mut self, report: &Report) -> Result<()> {
        for i in 0..self.exporters.len() {
            let slot = &mut self.exporters[i];
            if slot.failed {
                continue;
            }
            if let Err(e) = slot.exporter.finish(report) {
                slot.failed = true;
                self.record(e);
            }
        }
        self.first_error.take().map_or(Ok(()), Err)
    }

    fn record(&mut self, e: Error) {
        self.closed |= e.is_broken_pipe();
        if self.first_error.is_none() {
            self.first_error = Some(e);
        }
    }
}

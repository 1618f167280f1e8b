//! The per-command work on one file: one [`Step`] per command.
//!
//! The batch runner ([`crate::pipeline`]) knows nothing of geometry: it hands every
//! file to the command's step and turns what comes back ([`FileOutcome`], or an
//! [`Error`]) into a [`crate::report::FileReport`]. Adding a command is adding one
//! variant to [`CommandConfig`], one step file here and one arm in [`step_for`].

pub mod check;
pub mod diagnose;
pub mod flow;

use crate::config::{CommandConfig, Config};
use crate::deadline::{Deadline, TimedOut};
use std::path::PathBuf;

use crate::error::{Error, Result};
use crate::io::scene::SceneObject;
use crate::mesh::TriMesh;
use crate::pipeline::{InputFile, Progress};
use crate::render::Thumbnail;
use crate::report::{
    ErrorReport, FlowStats, MeshStats, OutputStats, SolidMeshStats, Timings,
};

/// One file's context: the file and its time limit.
#[derive(Clone)]
pub struct FileContext<'a> {
    /// The file to process.
    pub file: &'a InputFile,
    /// When work on it must stop (`--timeout`), started when the file was picked up.
    pub deadline: Deadline,
    /// The limit in seconds, for the error message.
    pub timeout_s: Option<f64>,
    /// Where a long step reports how far it got (a progress bar per big mesh).
    pub progress: &'a dyn Progress,
    /// The object of a scene file this context is about, read already (`None`: the
    /// file is one mesh, read by the step).
    pub object: Option<&'a SceneObject>,
    /// Whether to render thumbnails (`--html`, and the file among the first
    /// [`crate::render::MAX_THUMBNAIL_FILES`] of the sorted list).
    pub thumbnail: bool,
    /// Told of every file the step writes (an output, an export) before its final
    /// rename, so that a batch cut short by a signal lists every file it wrote.
    pub written: &'a (dyn Fn(&std::path::Path) + Sync),
}

impl FileContext<'_> {
    /// The mesh as the file has it: the scene object's, or the file read now.
    pub fn load(&self) -> Result<std::borrow::Cow<'_, TriMesh>> {
        match self.object {
            Some(o) => Ok(std::borrow::Cow::Borrowed(&o.mesh)),
            None => crate::io::read(&self.file.path).map(std::borrow::Cow::Owned),
        }
    }

    /// [`FileContext::load`] with the file's attributes (none for a scene object).
    pub fn load_attributed(
        &self,
    ) -> Result<(std::borrow::Cow<'_, TriMesh>, crate::mesh::Attributes)> {
        match self.object {
            Some(o) => Ok((std::borrow::Cow::Borrowed(&o.mesh), Default::default())),
            None => crate::io::read_attributed(&self.file.path)
                .map(|(m, a)| (std::borrow::Cow::Owned(m), a)),
        }
    }

    /// Where this input's outputs go, relative to an output folder and without an
    /// extension: `sub/car` for `sub/car.obj`, `sub/car.glb.Body` for the object
    /// `Body` of `sub/car.glb` (the source extension is kept so that `car.glb` and
    /// `car.3mf` do not collide).
    pub fn output_stem(&self) -> PathBuf {
        let rel = &self.file.relative;
        match self.object {
            Some(o) => {
                let name = rel.file_name().map(|n| n.to_string_lossy().into_owned());
                rel.with_file_name(format!("{}.{}", name.unwrap_or_default(), o.name))
            }
            None => rel.with_extension(""),
        }
    }

    /// The [`Error::Timeout`] of this file (map a [`TimedOut`] with it).
    pub fn timed_out(&self, _: TimedOut) -> Error {
        Error::Timeout {
            path: self.file.path.clone(),
            secs: self.timeout_s.unwrap_or(0.0),
        }
    }

    /// `Err(Error::Timeout)` when the deadline has passed.
    pub fn check(&self) -> Result<()> {
        self.deadline.check().map_err(|t| self.timed_out(t))
    }
}

/// What a step found on one file that it could process.
#[derive(Clone, Debug, Default)]
pub struct FileOutcome {
    /// Statistics of the input mesh (after welding).
    pub input: Option<MeshStats>,
    /// What the flow did (`flow`).
    pub flow: Option<FlowStats>,
    /// The mesh as written, re-checked (`flow`).
    pub output: Option<OutputStats>,
    /// Files written besides the report.
    pub exports: Vec<String>,
    /// An export that could not be written; the file's results are kept.
    pub export_error: Option<ErrorReport>,
    /// The solid mesh written (`--export-solid`).
    pub solid_mesh: Option<SolidMeshStats>,
    /// Pictures of the input (and the output) for `--html`.
    pub thumbnails: Vec<Thumbnail>,
}

/// The work of one command on one file.
pub trait Step: Sync {
    /// Processes `ctx.file`, filling `timings` as phases finish (they are reported
    /// even when a later phase fails). `Err` makes the file a `failed` entry; a panic
    /// is caught by the runner and becomes kind `internal`.
    fn process(
        &self,
        ctx: &FileContext<'_>,
        timings: &mut Timings,
    ) -> Result<FileOutcome>;

    /// The files this step writes for `file` besides the report, as paths that two
    /// files of one run must never share: the runner refuses a run in which two
    /// inputs would write the same one, before anything is written. A scene file's
    /// objects are written under its whole file name (`car.glb.<object>`), so its
    /// entry ends in `.*`, a name no mesh output has.
    fn outputs(&self, file: &InputFile) -> Vec<PathBuf> {
        let _ = file;
        Vec::new()
    }
}

/// The stem of `file`'s outputs before its objects are known: its relative path
/// without extension for a mesh file ([`FileContext::output_stem`]), its relative
/// path with extension and `.*` for a scene file (see [`Step::outputs`]).
pub(crate) fn planned_stem(file: &InputFile) -> PathBuf {
    if crate::io::SceneFormat::from_path(&file.path).is_some() {
        let mut name = file.relative.as_os_str().to_os_string();
        name.push(".*");
        PathBuf::from(name)
    } else {
        file.relative.with_extension("")
    }
}

/// The step of `config`'s command.
pub fn step_for(config: &Config) -> Box<dyn Step> {
    match &config.command {
        CommandConfig::Check(c) => {
            Box::new(check::Check { config: c.clone(), inputs: config.inputs.clone() })
        }
        CommandConfig::Flow(c) => Box::new(flow::Flow {
            config: c.clone(),
            inputs: config.inputs.clone(),
            timings: !config.no_timings,
        }),
    }
}

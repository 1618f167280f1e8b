//! The JSON report (DESIGN.md "Report", schema_version 1): serialize-only types.
//!
//! Keys are fixed by the contract; fields are emitted in declaration order and files are
//! sorted by path, so two reports of the same inputs diff cleanly. Floats are finite or
//! `null` (never NaN): every float field is an `Option<f64>` filled through [`finite`].
//! Timing fields are `None` under `--no-timings` and then left out, which makes reports
//! byte-identical from run to run and for any `--jobs`.

pub mod export;
pub mod findings;
pub mod flow;
mod mesh_stats;
pub mod read;

use crate::render::Thumbnail;
use std::borrow::Cow;
use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::error::{Error, ErrorKind};
pub use findings::{Code, Finding, Severity};
pub use flow::FlowStats;

/// The report's schema version.
pub const SCHEMA_VERSION: u32 = 1;

/// `Some(x)` when `x` is finite, else `None` (serialized as `null`).
pub fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// The whole report of one run.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Report {
    /// Always [`SCHEMA_VERSION`].
    pub schema_version: u32,
    /// Which program wrote this.
    pub tool: Tool,
    /// `"check"` or `"flow"`.
    pub command: String,
    /// Every effective option, keys sorted (see [`crate::config::Config::settings`]).
    pub settings: BTreeMap<String, serde_json::Value>,
    /// Whether the batch ran to its end. `false` in the report file while the batch
    /// runs (so a run killed outright leaves a report that says it is partial) and in
    /// the report written when a signal stopped it; a report without the key (older
    /// meshfix) is taken as complete.
    #[serde(default = "complete_by_default")]
    pub complete: bool,
    /// The signal that stopped the batch (`"SIGINT"`, `"SIGTERM"`), when one did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interrupted: Option<String>,
    /// One entry per input file, sorted by path.
    pub files: Vec<FileReport>,
    /// Totals over `files`.
    pub summary: Summary,
}

fn complete_by_default() -> bool {
    true
}

/// The program's name and version.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Tool {
    /// `"meshfix"`.
    pub name: Cow<'static, str>,
    /// The crate version.
    pub version: Cow<'static, str>,
}

impl Default for Tool {
    fn default() -> Self {
        Tool { name: "meshfix".into(), version: env!("CARGO_PKG_VERSION").into() }
    }
}

/// Totals of a run.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Summary {
    /// Files processed.
    pub files: usize,
    /// Files with `status: "ok"`.
    pub ok: usize,
    /// Files with `status: "failed"`.
    pub failed: usize,
    /// Ok files whose result self-intersects (counted only where the test ran). The
    /// result is the `output` mesh when the file has one (`flow`), else the `input`
    /// (`check`): see [`FileReport::result_stats`].
    pub intersecting: usize,
    /// Ok files whose result was found free of self-intersections (the output when
    /// there is one, else the input).
    pub embedded: usize,
    /// Wall-clock seconds of the whole run; left out under `--no-timings`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub elapsed_s: Option<f64>,
}

/// `"ok"` or `"failed"`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// The file was processed.
    Ok,
    /// The file could not be processed; see `error`.
    Failed,
}

/// The report of one input file.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct FileReport {
    /// The path as found (relative paths stay relative), with `/` separators; for an
    /// object of a scene file, `FILE#OBJECT`.
    pub path: String,
    /// The object's name, for an object of a scene file (glTF, 3MF).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub object: Option<String>,
    /// Whether the file was processed.
    pub status: Status,
    /// What went wrong; only when `status` is `"failed"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<ErrorReport>,
    /// What the report shows, as stable codes with a severity ([`findings`]): of the
    /// mesh the command leaves behind, or the failed file's error.
    pub findings: Vec<Finding>,
    /// Statistics of the input mesh (after welding); absent when loading failed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub input: Option<MeshStats>,
    /// What `flow` did (`flow` only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub flow: Option<FlowStats>,
    /// The mesh as written (`flow`); absent for `check`, which writes no meshes.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub output: Option<OutputStats>,
    /// Files written besides the report (`--export-intersections`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub exports: Vec<String>,
    /// Why an export (`--export-intersections`) could not be written. The file keeps
    /// `status: "ok"` and its statistics; under `--fail-on error` this counts as an
    /// error for the exit code.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub export_error: Option<ErrorReport>,
    /// The solid mesh written (`--export-solid`; its path is also in `exports`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub solid_mesh: Option<SolidMeshStats>,
    /// Wall-clock seconds for this file; left out under `--no-timings`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub elapsed_s: Option<f64>,
    /// Seconds per phase; left out under `--no-timings`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub timings_s: Option<Timings>,
    /// Pictures for `--html` (not in the JSON report).
    #[serde(skip, default)]
    pub thumbnails: Vec<Thumbnail>,
    /// The `MOVED_FAR` threshold of the report this entry was read from
    /// (`settings.moved_far`; 0.02 for a report without it), when `meshfix render`
    /// merged it; `None` in a run (the run's own settings hold it) and for a JSONL
    /// entry (which carries no settings). Not in the JSON report.
    #[serde(skip, default)]
    pub moved_far: Option<f64>,
}

impl FileReport {
    /// The entry of `path` (and `object`, a scene file's) before any result: `ok`,
    /// nothing found yet, no timings.
    pub fn new(path: String, object: Option<String>) -> FileReport {
        FileReport {
            path,
            object,
            status: Status::Ok,
            error: None,
            findings: Vec::new(),
            input: None,
            flow: None,
            output: None,
            exports: Vec::new(),
            export_error: None,
            solid_mesh: None,
            elapsed_s: None,
            timings_s: None,
            thumbnails: Vec::new(),
            moved_far: None,
        }
    }

    /// The file's path and, for an object of a scene file, the object's name.
    pub fn file_and_object(&self) -> (&str, Option<&str>) {
        match &self.object {
            Some(o) => {
                let file = self
                    .path
                    .strip_suffix(o.as_str())
                    .and_then(|p| p.strip_suffix('#'))
                    .unwrap_or(&self.path);
                (file, Some(o))
            }
            None => (&self.path, None),
        }
    }

    /// The statistics of the mesh the command leaves behind: the `output` when there is
    /// one, else the `input`. The summary's `intersecting`/`embedded` and `--fail-on`
    /// read these.
    pub fn result_stats(&self) -> Option<&MeshStats> {
        self.output.as_ref().map(|o| &o.stats).or(self.input.as_ref())
    }
}

/// DESIGN.md `OutputStats`: a mesh meshfix wrote, re-checked exactly as written.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OutputStats {
    /// The path written, with `/` separators.
    pub path: String,
    /// The format written (`"obj"`, `"ply"`, `"stl"`, `"off"`).
    pub format: String,
    /// Statistics of the mesh as read back from `path`.
    #[serde(flatten)]
    pub stats: MeshStats,
    /// How far the mesh as written lies from the input (`flow`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub moved: Option<Moved>,
}

/// How far an output lies from its input: the symmetric Hausdorff distance between
/// the two surfaces, measured at the vertices and face centroids of each to the other
/// ([`crate::mesh::distance::hausdorff`]: a lower bound of the continuous distance,
/// equal to it when the farthest point is a vertex or centroid).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Moved {
    /// The distance, in the input's units.
    pub hausdorff: Option<f64>,
    /// The distance over the input's bounding-box diagonal (`null` for an input
    /// whose box is a point).
    pub relative: Option<f64>,
    /// The share of the output's vertices at their input coordinates exactly (as
    /// written: after the format's rounding), 0 … 1.
    #[serde(default)]
    pub returned: Option<f64>,
}

/// The solid mesh written by `--export-solid`, as meshfix's own check found it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SolidMeshStats {
    /// The path written, with `/` separators.
    pub path: String,
    /// Its vertices (welded).
    pub vertices: usize,
    /// Its faces.
    pub faces: usize,
    /// Its solid volume (= its signed volume: it is closed and embedded), equal to the
    /// input's `solid_volume` to 1e-9 relative.
    pub solid_volume: f64,
    /// 0 when the mesh is the exact arrangement of the input (with `f64` constructed
    /// points); else the most any coordinate of a vertex of an intersecting face was
    /// moved to make every contact transversal (a contact lying exactly in a plane:
    /// touching or coplanar faces): 2⁻³⁶ of the bounding box's largest extent, or 2⁻³⁴ or
    /// 2⁻³² when a smaller move (or a move from another seed) left a contact within
    /// rounding.
    pub moved_by: f64,
}

/// A failed file's error.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ErrorReport {
    /// The kind of failure.
    pub kind: ErrorKind,
    /// The whole message, naming the file and, where known, the line or byte offset.
    pub message: String,
    /// 1-based line of the problem, where known.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub line: Option<u64>,
    /// Byte offset of the problem, where known.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub offset: Option<u64>,
}

impl From<&Error> for ErrorReport {
    fn from(e: &Error) -> Self {
        ErrorReport {
            kind: e.kind(),
            message: e.message(),
            line: e.line(),
            offset: e.offset(),
        }
    }
}

/// Seconds per phase of one file; a phase that did not run is left out.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Timings {
    /// Reading and parsing.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub load: Option<f64>,
    /// Welding and [`MeshStats`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stats: Option<f64>,
    /// The exact self-intersection test.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub self_intersections: Option<f64>,
    /// The solid volume.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub solid_volume: Option<f64>,
    /// Building, checking and writing the solid mesh (`--export-solid`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub solid_export: Option<f64>,
    /// The flow.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub flow: Option<f64>,
    /// Writing outputs.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub write: Option<f64>,
    /// How far the output moved from the input ([`OutputStats::moved`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub distance: Option<f64>,
    /// Rendering and encoding the thumbnails (`--html` only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub thumbnails: Option<f64>,
}

/// Axis-aligned bounding box of the welded, referenced vertices.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Bbox {
    /// Smallest x, y, z.
    pub min: [f64; 3],
    /// Largest x, y, z.
    pub max: [f64; 3],
}

/// Self-intersections found by the exact test.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct SelfIntersections {
    /// Unordered pairs of intersecting faces.
    pub pairs: usize,
    /// Distinct faces in some intersecting pair.
    pub faces: usize,
    /// Intersecting pairs whose faces lie in different connected components.
    pub between_components: usize,
}

/// DESIGN.md `MeshStats`: everything is computed on the exactly welded mesh whose
/// vertices are those some face uses.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MeshStats {
    /// Welded vertices that some face uses.
    pub vertices: usize,
    /// Triangles (polygons fan-triangulated).
    pub faces: usize,
    /// File vertices merged into another with a bit-identical position.
    pub duplicate_vertices: usize,
    /// Welded vertices no face uses (dropped).
    pub unreferenced_vertices: usize,
    /// Faces of exactly zero area (collinear or repeated corners).
    pub degenerate_faces: usize,
    /// Faces with the same vertex set as an earlier face (later copies counted).
    pub duplicate_faces: usize,
    /// Distinct undirected edges.
    pub edges: usize,
    /// Edges used by exactly one face.
    pub boundary_edges: usize,
    /// Connected components of the boundary edges.
    pub boundary_loops: usize,
    /// Edges used by more than two faces.
    pub non_manifold_edges: usize,
    /// Vertices on a non-manifold edge or whose faces form more than one fan.
    pub non_manifold_vertices: usize,
    /// Edges used by exactly two faces that traverse it in the same direction.
    pub inconsistent_edges: usize,
    /// Connected components, connected through shared edges.
    pub components: usize,
    /// V − E + F.
    pub euler_characteristic: i64,
    /// Sum over components of (2 − χ)/2; `null` unless closed and manifold (or when a
    /// component's χ is odd, i.e. it is not orientable).
    pub genus: Option<i64>,
    /// No boundary edges.
    pub closed: bool,
    /// No non-manifold edges or vertices.
    pub manifold: bool,
    /// No inconsistent edges.
    pub oriented: bool,
    /// Total area (compensated sum).
    pub area: Option<f64>,
    /// Divergence-theorem volume Σ a·(b×c)/6 (compensated sum); positive for a closed
    /// mesh with outward (counter-clockwise seen from outside) faces.
    pub signed_volume: Option<f64>,
    /// Volume of the region of positive winding number (DESIGN.md "Volumes"); `null`
    /// where it is not defined or not computed, with the reason in
    /// `solid_volume_note`.
    pub solid_volume: Option<f64>,
    /// Bounding box.
    pub bbox: Bbox,
    /// Exact self-intersections; `null` when the test was not run.
    pub self_intersections: Option<SelfIntersections>,
    /// Why `solid_volume` is `null` (left out when it is not).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub solid_volume_note: Option<String>,
}

/// Totals; `intersecting` and `embedded` look at the output mesh where there is one,
/// else the input ([`FileReport::result_stats`]).
pub fn summarize(files: &[FileReport]) -> Summary {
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

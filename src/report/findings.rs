//! Findings: what a file's report shows, as stable codes with a severity (the
//! Khronos glTF-Validator's issue codes, ruff's and eslint's rule codes).
//!
//! Every [`FileReport`] carries `findings: [{code, severity, count, message}]`, made
//! from the rest of its report by [`findings_of`]: a failed file from its error, an
//! ok file from the statistics of the mesh the command leaves behind (the output when
//! `flow` wrote one, else the input: [`FileReport::result_stats`]). The codes are a
//! contract: a code keeps its name and meaning once released; new ones may be added.
//! `meshfix codes` and the README list them ([`CODES`]).
//!
//! `--fail-on` selects findings by code, by severity or by the older group names
//! ([`crate::config::FailOn`]); `meshfix.toml` changes a code's severity or ignores it
//! per path ([`crate::policy::Policy`]), which is why the severity is stored with
//! each finding rather than looked up from the code.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::{FileReport, Status};
use crate::error::ErrorKind;

/// How serious a finding is; ordered `Info < Warning < Error`.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    /// Worth knowing; not a defect for most uses.
    Info,
    /// A defect for some uses (printing, booleans, volume).
    Warning,
    /// The file could not be processed, or the mesh self-intersects.
    Error,
}

impl Severity {
    /// `"error"`, `"warning"` or `"info"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Severity::Info => "info",
            Severity::Warning => "warning",
            Severity::Error => "error",
        }
    }

    /// The severity named `name` (lower case).
    pub fn from_name(name: &str) -> Option<Severity> {
        match name {
            "info" => Some(Severity::Info),
            "warning" => Some(Severity::Warning),
            "error" => Some(Severity::Error),
            _ => None,
        }
    }
}

/// A finding's code. Serialized as its upper-case name (`"SELF_INTERSECTION"`).
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize,
)]
#[serde(rename_all = "SCREAMING_SNAKE_CASE")]
pub enum Code {
    /// The file could not be read (missing, unreadable, a folder), or its output not
    /// written.
    IoError,
    /// The file is malformed.
    ParseError,
    /// The file is well-formed but describes no usable mesh.
    InvalidMesh,
    /// The per-file time limit (`--timeout`) was reached.
    Timeout,
    /// The computation failed numerically.
    NumericalFailure,
    /// A bug in meshfix (a caught panic); please report it.
    InternalError,
    /// An export beside the report could not be written.
    ExportFailed,
    /// The batch was interrupted (a signal) while the file was being processed.
    Interrupted,
    /// Faces of the same connected component intersect.
    SelfIntersection,
    /// Faces of different connected components intersect (interpenetrating parts).
    ComponentsIntersect,
    /// `flow` found an iterate free of self-intersections in double precision, and
    /// the output format's coordinates (STL's single precision) round it into
    /// intersections.
    PrecisionLoss,
    /// `flow` wrote a mesh farther from its input than `--moved-far` (default
    /// [`MOVED_FAR`]) of the input's bounding-box diagonal (Hausdorff distance): the
    /// repair changed the shape.
    MovedFar,
    /// Edges used by one face only: the surface has holes.
    OpenBoundary,
    /// Edges used by more than two faces.
    NonManifoldEdge,
    /// Vertices whose faces form more than one fan, or on a non-manifold edge.
    NonManifoldVertex,
    /// Faces of exactly zero area.
    DegenerateFace,
    /// Faces on the same three vertices as an earlier face.
    DuplicateFace,
    /// Edges traversed in the same direction by their two faces.
    InconsistentOrientation,
    /// A closed, oriented mesh whose faces point inwards (negative signed volume).
    Inverted,
    /// Vertices of the file that no face uses.
    UnreferencedVertex,
    /// Vertices of the file at bit-identical positions, merged by welding.
    DuplicateVertex,
}

/// What [`CODES`] says about a code.
#[derive(Clone, Copy, Debug)]
pub struct CodeInfo {
    /// The code.
    pub code: Code,
    /// Its severity unless configured otherwise.
    pub severity: Severity,
    /// One line: what it means.
    pub meaning: &'static str,
    /// What to do about it.
    pub fix: &'static str,
}

/// Every code with its default severity, meaning and remedy, in a fixed order.
pub const CODES: &[CodeInfo] = &[
    CodeInfo {
        code: Code::IoError,
        severity: Severity::Error,
        meaning: "the file could not be read (missing, unreadable, a folder), or its \
                  output not written (flow: also a coordinate the output format cannot \
                  store, as STL's single precision)",
        fix: "check the path and its permissions; for a coordinate out of range, write \
              PLY, OBJ or OFF (--format ply)",
    },
    CodeInfo {
        code: Code::ParseError,
        severity: Severity::Error,
        meaning: "the file is malformed (the message gives the line or byte offset)",
        fix: "re-export the mesh from its source",
    },
    CodeInfo {
        code: Code::InvalidMesh,
        severity: Severity::Error,
        meaning: "the file is well-formed but holds no usable mesh (no faces, \
                  non-finite coordinates, indices out of range)",
        fix: "re-export the mesh from its source",
    },
    CodeInfo {
        code: Code::Timeout,
        severity: Severity::Error,
        meaning: "the per-file time limit (--timeout) was reached",
        fix: "raise --timeout",
    },
    CodeInfo {
        code: Code::NumericalFailure,
        severity: Severity::Error,
        meaning: "the computation failed numerically",
        fix: "see the message; for flow, try --laplacian mollified",
    },
    CodeInfo {
        code: Code::InternalError,
        severity: Severity::Error,
        meaning: "a bug in meshfix (a caught panic)",
        fix: "please report it with the file",
    },
    CodeInfo {
        code: Code::ExportFailed,
        severity: Severity::Error,
        meaning: "an export beside the report could not be written",
        fix: "check the export folder",
    },
    CodeInfo {
        code: Code::Interrupted,
        severity: Severity::Error,
        meaning: "the batch was interrupted (Ctrl-C, SIGTERM) while this file was \
                  being processed; an output it wrote is listed but was not re-checked",
        fix: "run the file again",
    },
    CodeInfo {
        code: Code::SelfIntersection,
        severity: Severity::Error,
        meaning: "faces of the same connected component intersect (exact test)",
        fix: "meshfix flow --until-embedded, or --export-intersections to see where",
    },
    CodeInfo {
        code: Code::ComponentsIntersect,
        severity: Severity::Warning,
        meaning: "faces of different connected components intersect \
                  (interpenetrating parts of an assembly)",
        fix: "separate or unite the parts; solid_volume gives the union's volume",
    },
    CodeInfo {
        code: Code::PrecisionLoss,
        severity: Severity::Error,
        meaning: "the flowed mesh is free of self-intersections in double precision, \
                  but the output format's coordinates (STL: single precision) round it \
                  into intersecting pairs",
        fix: "write a double-precision format: --format ply, obj or off",
    },
    CodeInfo {
        code: Code::MovedFar,
        severity: Severity::Warning,
        meaning: "flow: the mesh as written lies more than --moved-far (default 2 %) \
                  of the input's bounding-box diagonal from the input (Hausdorff \
                  distance): the repair changed the shape",
        fix: "compare the output with the input (output.moved); a smaller \
              --time-step or --refine flows less",
    },
    CodeInfo {
        code: Code::OpenBoundary,
        severity: Severity::Warning,
        meaning: "edges used by one face only: the surface has holes",
        fix: "close the holes if the mesh must bound a solid",
    },
    CodeInfo {
        code: Code::NonManifoldEdge,
        severity: Severity::Warning,
        meaning: "edges used by more than two faces",
        fix: "split the edges or remove the extra faces",
    },
    CodeInfo {
        code: Code::NonManifoldVertex,
        severity: Severity::Warning,
        meaning: "vertices whose faces form more than one fan (or on a non-manifold \
                  edge)",
        fix: "split the vertices",
    },
    CodeInfo {
        code: Code::DegenerateFace,
        severity: Severity::Warning,
        meaning: "faces of exactly zero area (collinear or repeated corners)",
        fix: "remove or collapse them",
    },
    CodeInfo {
        code: Code::DuplicateFace,
        severity: Severity::Warning,
        meaning: "faces on the same three vertices as an earlier face",
        fix: "remove the copies",
    },
    CodeInfo {
        code: Code::InconsistentOrientation,
        severity: Severity::Warning,
        meaning: "edges traversed in the same direction by both their faces",
        fix: "reorient the faces consistently",
    },
    CodeInfo {
        code: Code::Inverted,
        severity: Severity::Warning,
        meaning: "a closed, oriented mesh whose faces point inwards \
                  (negative signed volume)",
        fix: "flip every face",
    },
    CodeInfo {
        code: Code::UnreferencedVertex,
        severity: Severity::Info,
        meaning: "vertices of the file that no face uses (dropped)",
        fix: "none needed",
    },
    CodeInfo {
        code: Code::DuplicateVertex,
        severity: Severity::Info,
        meaning: "vertices of the file at bit-identical positions (merged by welding; \
                  usual in STL)",
        fix: "none needed",
    },
];

impl CodeInfo {
    /// Whether the code is a failed file's error (located by the error's line or
    /// offset, not by the mesh).
    pub fn is_file_error(&self) -> bool {
        matches!(
            self.code,
            Code::IoError
                | Code::ParseError
                | Code::InvalidMesh
                | Code::Timeout
                | Code::NumericalFailure
                | Code::InternalError
                | Code::Interrupted
        )
    }
}

impl Code {
    /// The code's name, as serialized (`"SELF_INTERSECTION"`).
    pub fn as_str(self) -> &'static str {
        match self {
            Code::IoError => "IO_ERROR",
            Code::ParseError => "PARSE_ERROR",
            Code::InvalidMesh => "INVALID_MESH",
            Code::Timeout => "TIMEOUT",
            Code::NumericalFailure => "NUMERICAL_FAILURE",
            Code::InternalError => "INTERNAL_ERROR",
            Code::ExportFailed => "EXPORT_FAILED",
            Code::Interrupted => "INTERRUPTED",
            Code::SelfIntersection => "SELF_INTERSECTION",
            Code::ComponentsIntersect => "COMPONENTS_INTERSECT",
            Code::PrecisionLoss => "PRECISION_LOSS",
            Code::MovedFar => "MOVED_FAR",
            Code::OpenBoundary => "OPEN_BOUNDARY",
            Code::NonManifoldEdge => "NON_MANIFOLD_EDGE",
            Code::NonManifoldVertex => "NON_MANIFOLD_VERTEX",
            Code::DegenerateFace => "DEGENERATE_FACE",
            Code::DuplicateFace => "DUPLICATE_FACE",
            Code::InconsistentOrientation => "INCONSISTENT_ORIENTATION",
            Code::Inverted => "INVERTED",
            Code::UnreferencedVertex => "UNREFERENCED_VERTEX",
            Code::DuplicateVertex => "DUPLICATE_VERTEX",
        }
    }

    /// The code named `name` (exactly as [`Code::as_str`] spells it).
    pub fn from_name(name: &str) -> Option<Code> {
        CODES.iter().map(|c| c.code).find(|c| c.as_str() == name)
    }

    /// What [`CODES`] says about this code.
    pub fn info(self) -> &'static CodeInfo {
        CODES.iter().find(|c| c.code == self).expect("every code is listed in CODES")
    }

    /// The code of a failed file's error kind.
    pub fn of_error(kind: ErrorKind) -> Code {
        match kind {
            ErrorKind::Io => Code::IoError,
            ErrorKind::Parse => Code::ParseError,
            ErrorKind::InvalidMesh => Code::InvalidMesh,
            ErrorKind::Numerical => Code::NumericalFailure,
            ErrorKind::Timeout => Code::Timeout,
            ErrorKind::Interrupted => Code::Interrupted,
            // Usage errors are fatal for the run and never a file's error.
            ErrorKind::Internal | ErrorKind::Usage => Code::InternalError,
        }
    }
}

/// One finding of a file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Finding {
    /// Its stable code.
    pub code: Code,
    /// Its severity (the code's default unless `meshfix.toml` changes it).
    pub severity: Severity,
    /// How many: faces, edges, vertices or pairs, as the message says (1 for a
    /// failed file).
    pub count: u64,
    /// What was found, in words (a failed file: its error message).
    pub message: String,
}

impl Finding {
    fn new(code: Code, count: u64, message: String) -> Finding {
        Finding { code, severity: code.info().severity, count, message }
    }
}

/// The limits above which a statistic of a file becomes a finding.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Thresholds {
    /// The distance moved, over the input's bounding-box diagonal, above which a
    /// flowed output gets [`Code::MovedFar`] (`--moved-far`, finite and > 0)
    /// {[`MOVED_FAR`]}.
    pub moved_far: f64,
}

impl Default for Thresholds {
    fn default() -> Self {
        Thresholds { moved_far: MOVED_FAR }
    }
}

impl Thresholds {
    /// The thresholds a report was written with, from its `settings` (`moved_far`);
    /// the defaults for a key that is missing (a report of an older meshfix, or of
    /// `check`) or not a positive finite number.
    pub fn of_settings(settings: &BTreeMap<String, serde_json::Value>) -> Thresholds {
        let moved_far = settings
            .get("moved_far")
            .and_then(serde_json::Value::as_f64)
            .filter(|x| x.is_finite() && *x > 0.0)
            .unwrap_or(MOVED_FAR);
        Thresholds { moved_far }
    }
}

/// The findings of `file` at their default severities and thresholds
/// ([`findings_with`] of [`Thresholds::default`]).
pub fn findings_of(file: &FileReport) -> Vec<Finding> {
    findings_with(file, &Thresholds::default())
}

/// The findings of `file` at their default severities under `limits`, in [`CODES`]
/// order: a failed file's error, an export's failure, and what the statistics of the
/// mesh left behind show ([`FileReport::result_stats`]).
pub fn findings_with(file: &FileReport, limits: &Thresholds) -> Vec<Finding> {
    let mut out = Vec::new();
    if file.status == Status::Failed {
        if let Some(e) = &file.error {
            out.push(Finding::new(Code::of_error(e.kind), 1, e.message.clone()));
        }
        return out;
    }
    if let Some(e) = &file.export_error {
        out.push(Finding::new(Code::ExportFailed, 1, e.message.clone()));
    }
    let Some(s) = file.result_stats() else { return out };
    let which = if file.output.is_some() { "the mesh as written" } else { "the mesh" };
    if let Some(x) = s.self_intersections {
        let within = x.pairs.saturating_sub(x.between_components);
        if within > 0 {
            out.push(Finding::new(
                Code::SelfIntersection,
                within as u64,
                format!(
                    "{} of faces of {which} {} within a connected component ({} in \
                     some intersecting pair)",
                    n(within, "pair", "pairs"),
                    verb(within, "intersects", "intersect"),
                    n(x.faces, "face", "faces"),
                ),
            ));
        }
        if x.between_components > 0 {
            out.push(Finding::new(
                Code::ComponentsIntersect,
                x.between_components as u64,
                format!(
                    "{} of faces in different connected components of {which} {} \
                     ({})",
                    n(x.between_components, "pair", "pairs"),
                    verb(x.between_components, "intersects", "intersect"),
                    n(s.components, "component", "components"),
                ),
            ));
        }
    }
    // The flow's own test passed on the double-precision iterate, yet the file as
    // written (read back and re-checked) intersects: only the format's rounding is
    // left to explain it (meshfix writes PLY, OBJ and OFF coordinates exactly).
    let embedded_flow = file
        .flow
        .as_ref()
        .filter(|f| f.embedded == Some(true) || f.embedded_in_double == Some(true));
    if let (Some(fl), Some(o), Some(x)) =
        (embedded_flow, &file.output, s.self_intersections)
    {
        if x.pairs > 0 {
            // Vertices the rounding merged: the flowed mesh's (the welded input's,
            // less those its cleaning left unused) against the output's, welded.
            let flowed = file
                .input
                .as_ref()
                .map(|i| i.vertices.saturating_sub(fl.repairs.unreferenced_vertices));
            let merged = flowed.map_or(0, |v| v.saturating_sub(s.vertices));
            let merged = match merged {
                0 => String::new(),
                1 => " (2 of its vertices coincide)".to_string(),
                m => format!(" ({m} of its vertices coincide with others)"),
            };
            out.push(Finding::new(
                Code::PrecisionLoss,
                x.pairs as u64,
                format!(
                    "the flowed mesh is free of self-intersections in double precision, \
                     but written as {} its rounded coordinates make {} of faces \
                     intersect{merged}; write it with --format ply, obj or off",
                    o.format.to_uppercase(),
                    n(x.pairs, "pair", "pairs"),
                ),
            ));
        }
    }
    // Judged by the file as written against the input: a repair that embeds by
    // crushing or reshaping the mesh must not pass silently. The union of an assembly
    // (`--assemblies union`) drops the parts' surfaces inside the solid on purpose:
    // its distance from the input is theirs to the solid's boundary, not a move.
    let union = file.flow.as_ref().and_then(|f| f.assembly.as_deref()) == Some("union");
    if let (Some(r), false) =
        (file.output.as_ref().and_then(|o| o.moved?.relative), union)
    {
        if r > limits.moved_far {
            out.push(Finding::new(
                Code::MovedFar,
                1,
                format!(
                    "the mesh as written lies {:.2} % of the input's bounding-box diagonal \
                     from the input (Hausdorff distance; more than {} %)",
                    100.0 * r,
                    percent(limits.moved_far)
                ),
            ));
        }
    }
    let mut push = |code, count: usize, message: String| {
        if count > 0 {
            out.push(Finding::new(code, count as u64, message));
        }
    };
    push(
        Code::OpenBoundary,
        s.boundary_edges,
        format!(
            "{} in {}",
            n(s.boundary_edges, "boundary edge", "boundary edges"),
            n(s.boundary_loops, "loop", "loops")
        ),
    );
    push(
        Code::NonManifoldEdge,
        s.non_manifold_edges,
        format!(
            "{} used by more than two faces",
            n(s.non_manifold_edges, "edge is", "edges are")
        ),
    );
    push(
        Code::NonManifoldVertex,
        s.non_manifold_vertices,
        format!(
            "{} not manifold",
            n(s.non_manifold_vertices, "vertex is", "vertices are")
        ),
    );
    push(
        Code::DegenerateFace,
        s.degenerate_faces,
        format!("{} zero area", n(s.degenerate_faces, "face has", "faces have")),
    );
    push(
        Code::DuplicateFace,
        s.duplicate_faces,
        format!(
            "{} an earlier face's vertices",
            n(s.duplicate_faces, "face repeats", "faces repeat")
        ),
    );
    push(
        Code::InconsistentOrientation,
        s.inconsistent_edges,
        format!(
            "{} traversed in the same direction by both {} faces",
            n(s.inconsistent_edges, "edge is", "edges are"),
            if s.inconsistent_edges == 1 { "its" } else { "their" }
        ),
    );
    let inverted = s.closed
        && s.oriented
        && s.manifold
        && s.signed_volume.is_some_and(|v| v < 0.0)
        // A self-intersecting mesh's signed volume mixes regions: only call it
        // inverted when nothing of it lies outside (solid volume 0).
        && s.solid_volume.is_none_or(|v| v == 0.0);
    push(
        Code::Inverted,
        usize::from(inverted),
        format!(
            "the faces point inwards: signed volume {}",
            s.signed_volume.map_or("null".into(), |v| format!("{v}"))
        ),
    );
    push(
        Code::UnreferencedVertex,
        s.unreferenced_vertices,
        format!(
            "{} used by no face",
            n(s.unreferenced_vertices, "vertex is", "vertices are")
        ),
    );
    push(
        Code::DuplicateVertex,
        s.duplicate_vertices,
        format!(
            "{} an earlier vertex's position (merged)",
            n(s.duplicate_vertices, "vertex repeats", "vertices repeat")
        ),
    );
    out
}

/// The distance moved, over the input's bounding-box diagonal, above which a flowed
/// output gets [`Code::MovedFar`] unless `--moved-far` says otherwise
/// ([`Thresholds`]).
pub const MOVED_FAR: f64 = 0.02;

/// `fraction` in percent, to at most 4 decimals without trailing zeros: `2` for
/// 0.02, `0.5` for 0.005, `7` for 0.07 (not `7.000000000000001`).
pub fn percent(fraction: f64) -> String {
    let s = format!("{:.4}", 100.0 * fraction);
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s.is_empty() || s == "-" {
        "0".into()
    } else {
        s.to_string()
    }
}

/// `count` and the words that follow it, in the singular for 1: `1 edge is`,
/// `3 edges are`.
fn n(count: usize, singular: &str, plural: &str) -> String {
    format!("{count} {}", if count == 1 { singular } else { plural })
}

/// The verb of a count: `intersects` for 1, `intersect` otherwise.
fn verb(count: usize, singular: &'static str, plural: &'static str) -> &'static str {
    if count == 1 {
        singular
    } else {
        plural
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_code_is_listed_once_and_round_trips() {
        let mut seen = std::collections::HashSet::new();
        for c in CODES {
            assert!(seen.insert(c.code), "{:?} twice", c.code);
            assert_eq!(Code::from_name(c.code.as_str()), Some(c.code));
            let json = serde_json::to_string(&c.code).unwrap();
            assert_eq!(json, format!("\"{}\"", c.code.as_str()));
        }
        assert_eq!(seen.len(), 21);
        assert!(
            Severity::Info < Severity::Warning && Severity::Warning < Severity::Error
        );
    }

    #[test]
    fn counts_of_one_are_singular() {
        assert_eq!(n(1, "edge is", "edges are"), "1 edge is");
        assert_eq!(n(0, "edge is", "edges are"), "0 edges are");
        assert_eq!(n(3, "vertex repeats", "vertices repeat"), "3 vertices repeat");
        let dir =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/meshes");
        let config = crate::Config::check(vec![dir.join("dented_box.off")]);
        let files = crate::pipeline::collect_files(&config.inputs, &[]);
        let mut file = crate::pipeline::process_file(&files[0], &config).remove(0);
        let s = file.input.as_mut().expect("stats");
        (s.boundary_edges, s.boundary_loops) = (1, 1);
        (s.non_manifold_edges, s.duplicate_vertices) = (1, 1);
        let text: Vec<String> =
            findings_of(&file).into_iter().map(|f| f.message).collect();
        let all = text.join("\n");
        assert!(all.contains("1 boundary edge in 1 loop"), "{all}");
        assert!(all.contains("1 edge is used"), "{all}");
        assert!(all.contains("1 vertex repeats"), "{all}");
        assert!(!all.contains("1 edges") && !all.contains("1 vertices"), "{all}");
    }

    /// A flowed output farther than 2 % of the diagonal from its input is a warning;
    /// one nearer is not.
    #[test]
    fn an_output_that_moved_far_is_a_warning() {
        let dir =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/meshes");
        let config = crate::Config::check(vec![dir.join("cube.obj")]);
        let files = crate::pipeline::collect_files(&config.inputs, &[]);
        let mut file = crate::pipeline::process_file(&files[0], &config).remove(0);
        let stats = file.input.clone().expect("stats");
        for (relative, warned) in [(0.05, true), (0.02, false), (0.001, false)] {
            file.output = Some(crate::report::OutputStats {
                path: "out/cube.obj".into(),
                format: "obj".into(),
                stats: stats.clone(),
                moved: Some(crate::report::Moved {
                    hausdorff: Some(relative),
                    relative: Some(relative),
                    returned: None,
                }),
            });
            let found = findings_of(&file).into_iter().find(|f| f.code == Code::MovedFar);
            assert_eq!(found.is_some(), warned, "{relative}");
            if let Some(f) = found {
                assert_eq!(f.severity, Severity::Warning);
                assert!(f.message.contains("5.00 %"), "{}", f.message);
                assert!(f.message.contains("more than 2 %)"), "{}", f.message);
            }
        }
    }

    /// `--moved-far` moves the line: the same output is far under a lower threshold
    /// and near under a higher one, and the message names the threshold used.
    #[test]
    fn the_moved_far_threshold_is_configurable() {
        let dir =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/meshes");
        let config = crate::Config::check(vec![dir.join("cube.obj")]);
        let files = crate::pipeline::collect_files(&config.inputs, &[]);
        let mut file = crate::pipeline::process_file(&files[0], &config).remove(0);
        let stats = file.input.clone().expect("stats");
        file.output = Some(crate::report::OutputStats {
            path: "out/cube.obj".into(),
            format: "obj".into(),
            stats,
            moved: Some(crate::report::Moved {
                hausdorff: Some(0.03),
                relative: Some(0.03),
                returned: Some(0.5),
            }),
        });
        let far = |moved_far: f64| {
            findings_with(&file, &Thresholds { moved_far })
                .into_iter()
                .find(|f| f.code == Code::MovedFar)
        };
        // The default (2 %) warns of 3 %; 5 % does not; exactly 3 % does not (strictly
        // more than the threshold); 0.5 % does and says so.
        assert!(findings_of(&file).iter().any(|f| f.code == Code::MovedFar));
        assert!(far(0.05).is_none());
        assert!(far(0.03).is_none());
        let f = far(0.005).expect("far under 0.5 %");
        assert_eq!(f.severity, Severity::Warning);
        assert!(f.message.contains("3.00 %") && f.message.contains("more than 0.5 %)"));
        let f = far(0.07 / 3.0).expect("far under 2.3333 %");
        assert!(f.message.contains("more than 2.3333 %)"), "{}", f.message);
    }

    #[test]
    fn thresholds_are_read_from_a_reports_settings() {
        let mut settings = BTreeMap::new();
        assert_eq!(Thresholds::of_settings(&settings), Thresholds::default());
        assert_eq!(Thresholds::default().moved_far, MOVED_FAR);
        settings.insert("moved_far".to_string(), serde_json::json!(0.1));
        assert_eq!(Thresholds::of_settings(&settings).moved_far, 0.1);
        for bad in
            [serde_json::json!(null), serde_json::json!("x"), serde_json::json!(-1)]
        {
            settings.insert("moved_far".to_string(), bad);
            assert_eq!(Thresholds::of_settings(&settings).moved_far, MOVED_FAR);
        }
        assert_eq!(percent(0.02), "2");
        assert_eq!(percent(0.07), "7");
        assert_eq!(percent(0.005), "0.5");
        assert_eq!(percent(0.125), "12.5");
    }
}

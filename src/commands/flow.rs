//! `meshfix flow`: load and diagnose like `check`, flow with cMCF
//! ([`crate::flow::cmcf()`]), write the flowed mesh under `--out` (mirroring the
//! input's relative path, never over an input, atomically) and re-check it as written.
//!
//! What the output keeps of the input's attributes (issue #27): an input that was
//! embedded already and that cleaning left as it was is copied byte for byte when
//! it is written in its own format (a single-mesh file, not a scene object): nothing
//! the format carries is lost, not even what meshfix does not read. Otherwise the
//! cleaned mesh is written with the attributes the output format holds
//! ([`io::write_attributed`]), taken through cleaning by its face map; once the flow
//! has moved a vertex the normals are dropped, not recomputed: they described the
//! input's surface, and a smooth normal made up from the flowed one would claim
//! shading (and hard edges lost) the file never had; any viewer recomputes missing
//! normals. Texture coordinates and colours stay: the connectivity is the input's.
//!
//! The output statistics are those of the file read back from disk: STL stores f32,
//! so an output that rounding makes intersect again is reported as intersecting
//! (and makes the exit code 1 under `--fail-on intersecting`), whatever the flow saw.

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::diagnose::{diagnose, diagnose_attributed, Diagnosis};
use super::{FileContext, FileOutcome, Step};
use crate::config::{Assemblies, FlowConfig, OutputFormat};
use crate::error::{Error, Result};
use crate::flow::{self, FlowObserver, StopReason};
use crate::io::{self, display_path, refuse_input, Format};
use crate::mesh::{Attributes, TriMesh};
use crate::report::{ErrorReport, FlowStats, Moved, OutputStats, Timings};

/// The `flow` step.
#[derive(Clone, Debug)]
pub struct Flow {
    /// The command's options.
    pub config: FlowConfig,
    /// The inputs as given: outputs never overwrite them.
    pub inputs: Vec<PathBuf>,
    /// Whether the report keeps timings (`--no-timings` drops them).
    pub timings: bool,
}

impl Step for Flow {
    fn outputs(&self, file: &crate::pipeline::InputFile) -> Vec<PathBuf> {
        let stem = super::planned_stem(file);
        let scene = crate::io::SceneFormat::from_path(&file.path).is_some();
        let format = match self.config.format {
            OutputFormat::Same if scene => Format::Ply,
            OutputFormat::Same => match Format::from_path(&file.path) {
                Some(f) => f,
                // It fails as unsupported and writes nothing.
                None => return Vec::new(),
            },
            OutputFormat::Format(f) => f,
        };
        let out = output_path(&self.config.out, &stem, format);
        let mut paths = vec![out.clone()];
        if self.config.save_steps {
            paths.push(steps_folder(&out).join(format!("*.{}", format.extension())));
        }
        paths
    }

    fn process(
        &self,
        ctx: &FileContext<'_>,
        timings: &mut Timings,
    ) -> Result<FileOutcome> {
        let file = ctx.file;
        // `--assemblies union` builds the input's solid mesh from its diagnosis.
        let union = self.config.assemblies == Assemblies::Union
            && self.config.params.until_embedded;
        let mut input = diagnose_attributed(ctx, timings, true, union)?;
        let attributes = std::mem::take(&mut input.attributes);
        let mut thumbnails = Vec::new();
        let mut thumbnail_s = 0.0;
        if ctx.thumbnail {
            let t = Instant::now();
            thumbnails.push(input.thumbnail("input"));
            thumbnail_s += t.elapsed().as_secs_f64();
        }
        let format = match self.config.format {
            // A scene object is written as binary PLY (double coordinates: lossless).
            OutputFormat::Same if ctx.object.is_some() => Format::Ply,
            OutputFormat::Same => Format::from_path(&file.path)
                .ok_or_else(|| Error::UnsupportedFormat { path: file.path.clone() })?,
            OutputFormat::Format(f) => f,
        };
        let out_path = output_path(&self.config.out, &ctx.output_stem(), format);
        // Refuse before flowing: an hour of flow must not end in "would overwrite".
        refuse_input(&out_path, &self.inputs)?;

        let t = Instant::now();
        let mut observer = Observer {
            ctx,
            max_iters: self.config.params.max_iters,
            steps: self.config.save_steps.then(|| Steps {
                faces: Vec::new(),
                attributes: Attributes::default(),
                folder: steps_folder(&out_path),
                format,
                error: None,
                written: Vec::new(),
                last: 0,
            }),
        };
        if let Some(steps) = &mut observer.steps {
            // The faces of every iterate are the cleaned input's, as cmcf cleans; so are
            // its attributes, but the normals (the iterates have moved).
            let cleaned =
                flow::clean(&input.welded.mesh).map_err(|e| flow_error(&file.path, e))?;
            steps.attributes = attributes.clone().select(&cleaned.face_map);
            steps.attributes.normals = None;
            steps.faces = cleaned.mesh.faces;
        }
        // The input's exact test, done above, is the flow's first (`--until-embedded`).
        let tested = match (input.intersector.take(), &input.counts) {
            (Some(intersector), Some(c)) if self.config.params.until_embedded => {
                Some(flow::cmcf::InputTest { intersector, intersects: c.pairs > 0 })
            }
            _ => None,
        };
        // Every exact test that accepts an iterate runs on the coordinates as the
        // output format will store them.
        let params =
            flow::FlowParams { rounding: rounding_of(format), ..self.config.params };
        let outcome = flow::cmcf::cmcf_tested(
            &input.welded.mesh,
            &params,
            &ctx.deadline,
            &mut observer,
            tested,
        )
        .map_err(|e| flow_error(&file.path, e))?;
        timings.flow = Some(t.elapsed().as_secs_f64());
        if outcome.stop_reason == StopReason::Timeout {
            // `--timeout` makes the file a `failed` entry, as for `check`.
            return Err(ctx.timed_out(crate::deadline::TimedOut));
        }
        let mut flow_stats = FlowStats::new(&params, &outcome, self.timings);
        // An assembly under `--assemblies union`: the union of the input's parts (the
        // flow's iterate, if it moved, is of no use: the parts only shrink), or the
        // parts with a note when the solid mesh cannot be built.
        let solid = if union && outcome.stop_reason == StopReason::BetweenComponents {
            match super::check::solid_mesh_of(ctx, &input) {
                Ok(c) => {
                    flow_stats.assembly = Some("union".into());
                    Some(c.mesh)
                }
                Err(e @ Error::Timeout { .. }) => return Err(e),
                Err(e) => {
                    let why = match e {
                        Error::NoSolid { message, .. } => message,
                        e => e.to_string(),
                    };
                    flow_stats.assembly_note =
                        Some(format!("no union written, the parts kept: {why}"));
                    None
                }
            }
        } else {
            None
        };

        let t = Instant::now();
        let welded = &input.welded.mesh;
        let any_moved = outcome
            .vertex_map
            .iter()
            .zip(&outcome.positions)
            .any(|(&v, p)| welded.positions.get(v as usize) != Some(p));
        let copy = solid.is_none()
            && outcome.stop_reason == StopReason::AlreadyEmbedded
            && !any_moved
            && outcome.repairs == flow::Repairs::default()
            && ctx.object.is_none()
            && Format::from_path(&file.path) == Some(format);
        let returned = {
            let rounding = rounding_of(format);
            let back = outcome
                .vertex_map
                .iter()
                .zip(&outcome.positions)
                .filter(|&(&v, &p)| {
                    welded.positions.get(v as usize) == Some(&rounding.apply(p))
                })
                .count();
            // A union's vertices are not the input's one for one.
            (!outcome.positions.is_empty() && solid.is_none())
                .then(|| back as f64 / outcome.positions.len() as f64)
        };
        // Announced before the rename, so that a signal in between still lists it.
        (ctx.written)(&out_path);
        if let Some(solid) = &solid {
            // New faces and vertices where the parts cross: no attribute carries over.
            drop(attributes);
            write_mesh(&out_path, solid, &Attributes::default(), format)?;
        } else if copy {
            drop(attributes);
            copy_file(&file.path, &out_path)?;
        } else {
            let mut kept = attributes.select(&outcome.face_map);
            if any_moved {
                kept.normals = None;
            }
            let flowed = TriMesh::new(outcome.positions, outcome.faces);
            write_mesh(&out_path, &flowed, &kept, format)?;
        }
        // Re-checked as written: read back from disk, welded, diagnosed.
        let written = diagnose_file(ctx, &out_path)?;
        timings.write = Some(t.elapsed().as_secs_f64());
        let t = Instant::now();
        let moved = distance_moved(
            &input.welded.mesh,
            &written.welded.mesh,
            &input.stats,
            returned,
        );
        drop(input.welded);
        timings.distance = Some(t.elapsed().as_secs_f64());
        if ctx.thumbnail {
            let t = Instant::now();
            thumbnails.push(written.thumbnail("output"));
            thumbnail_s += t.elapsed().as_secs_f64();
            timings.thumbnails = Some(thumbnail_s);
        }
        let written = written.stats;

        let steps = observer.steps.take();
        Ok(FileOutcome {
            input: Some(input.stats),
            flow: Some(flow_stats),
            output: Some(OutputStats {
                path: display_path(&out_path),
                format: format.extension().to_string(),
                stats: written,
                moved: Some(moved),
            }),
            exports: steps.as_ref().map_or_else(Vec::new, |s| s.written.clone()),
            export_error: steps.and_then(|s| s.error),
            solid_mesh: None,
            thumbnails,
        })
    }
}

/// `out/<stem>.<ext>`, `stem` the input's path relative to its input argument without
/// extension ([`FileContext::output_stem`]), `ext` `format`'s (lower case).
fn output_path(out: &Path, stem: &Path, format: Format) -> PathBuf {
    let mut name = stem.as_os_str().to_os_string();
    name.push(".");
    name.push(format.extension());
    out.join(PathBuf::from(name))
}

/// `<out folder>/<stem>.steps/` for `--save-steps`.
fn steps_folder(out_path: &Path) -> PathBuf {
    let stem = out_path.file_stem().map(|s| s.to_string_lossy().into_owned());
    out_path.with_file_name(format!("{}.steps", stem.unwrap_or_default()))
}

/// Writes `mesh` with `attributes` to `path` as `format`, atomically, creating the
/// folder.
fn write_mesh(
    path: &Path,
    mesh: &TriMesh,
    attributes: &Attributes,
    format: Format,
) -> Result<()> {
    create_folder(path)?;
    io::write_attributed(path, mesh, attributes, format)
}

/// Copies the bytes of the input file `from` to `to`, atomically, creating the folder.
fn copy_file(from: &Path, to: &Path) -> Result<()> {
    let bytes = std::fs::read(from).map_err(|e| Error::io(from, e))?;
    create_folder(to)?;
    io::write_atomic(to, |w| w.write_all(&bytes))
}

/// Creates the folder `path` goes in.
fn create_folder(path: &Path) -> Result<()> {
    if let Some(folder) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(folder).map_err(|e| Error::io(folder, e))?;
    }
    Ok(())
}

/// The statistics of the mesh file at `path` (an output), with the exact
/// self-intersection test, under `ctx`'s deadline.
fn diagnose_file(ctx: &FileContext<'_>, path: &Path) -> Result<Diagnosis> {
    let file = crate::pipeline::InputFile {
        path: path.to_path_buf(),
        relative: PathBuf::from(path.file_name().unwrap_or_default()),
    };
    // The written file itself, not the scene object the flow started from.
    let out_ctx = FileContext { file: &file, object: None, ..ctx.clone() };
    let mut scratch = Timings::default();
    diagnose(&out_ctx, &mut scratch, true, false)
}

fn flow_error(path: &Path, e: flow::FlowError) -> Error {
    Error::Flow { path: path.to_path_buf(), source: e }
}

/// How far `output` (the mesh as written, read back) lies from `input` (the welded
/// input), absolute and over the input's bounding-box diagonal.
fn distance_moved(
    input: &TriMesh,
    output: &TriMesh,
    stats: &crate::report::MeshStats,
    returned: Option<f64>,
) -> Moved {
    let h = crate::mesh::distance::hausdorff(input, output);
    let diagonal =
        crate::geometry::norm(&crate::geometry::sub(&stats.bbox.max, &stats.bbox.min));
    let finite = |x: f64| x.is_finite().then_some(x);
    Moved {
        hausdorff: finite(h),
        relative: (diagonal > 0.0).then(|| h / diagonal).and_then(finite),
        returned,
    }
}

/// How `format`'s writer stores an `f64` coordinate.
fn rounding_of(format: Format) -> flow::Rounding {
    match format {
        Format::Stl => flow::Rounding::Single,
        _ => flow::Rounding::Exact,
    }
}

/// `--save-steps`: every iterate written beside the output.
struct Steps {
    faces: Vec<[u32; 3]>,
    /// What every iterate keeps of the input's attributes.
    attributes: Attributes,
    folder: PathBuf,
    format: Format,
    /// The first write that failed (the flow goes on; the file reports it).
    error: Option<ErrorReport>,
    written: Vec<String>,
    /// The last iteration written (a smaller one starts a new attempt).
    last: u32,
}

/// Passes the flow's progress to the batch's progress and, with `--save-steps`,
/// writes every iterate.
struct Observer<'a, 'c> {
    ctx: &'a FileContext<'c>,
    max_iters: u32,
    steps: Option<Steps>,
}

impl FlowObserver for Observer<'_, '_> {
    fn step(&mut self, iteration: u32, intersecting: Option<bool>) {
        let status = match intersecting {
            Some(true) => "intersecting",
            Some(false) => "embedded",
            None => "",
        };
        self.ctx.progress.file_progress(
            self.ctx.file,
            u64::from(iteration),
            u64::from(self.max_iters),
            status,
        );
    }

    fn wants_iterates(&self) -> bool {
        self.steps.is_some()
    }

    fn iterate(&mut self, iteration: u32, positions: &[[f64; 3]]) {
        let Some(steps) = &mut self.steps else { return };
        if iteration <= steps.last {
            // `--laplacian auto` restarted from the input with another stiffness: keep
            // only the steps of the flow that produces the output.
            for old in steps.written.drain(..) {
                let _ = std::fs::remove_file(old);
            }
            steps.error = None;
        }
        steps.last = iteration;
        if steps.error.is_some() {
            return;
        }
        let stem = steps.folder.file_stem().map(|s| s.to_string_lossy().into_owned());
        let path = steps.folder.join(format!(
            "{}.{iteration:04}.{}",
            stem.unwrap_or_default(),
            steps.format.extension()
        ));
        let mesh = TriMesh::new(positions.to_vec(), steps.faces.clone());
        (self.ctx.written)(&path);
        match write_mesh(&path, &mesh, &steps.attributes, steps.format) {
            Ok(()) => steps.written.push(display_path(&path)),
            Err(e) => steps.error = Some(ErrorReport::from(&e)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outputs_mirror_the_relative_path_with_the_format_extension() {
        let p = output_path(Path::new("out"), Path::new("a/b/mesh"), Format::Ply);
        assert_eq!(p, Path::new("out/a/b/mesh.ply"));
        // A scene object's stem keeps its dots.
        let o = output_path(Path::new("out"), Path::new("car.glb.Body"), Format::Obj);
        assert_eq!(o, Path::new("out/car.glb.Body.obj"));
        let s = steps_folder(&p);
        assert_eq!(s, Path::new("out/a/b/mesh.steps"));
    }
}

//! `meshfix check`: load, weld, statistics, exact self-intersections and, with
//! `--export-intersections`, the coloured exports; with `--export-solid`, the boundary
//! of each mesh's solid, written only once its own exact check passes.

use std::path::PathBuf;
use std::time::Instant;

use super::diagnose::{diagnose, Diagnosis};
use super::{FileContext, FileOutcome, Step};
use crate::config::CheckConfig;
use crate::error::{Error, Result};
use crate::io::export;
use crate::report::{ErrorReport, SolidMeshStats, Timings};
use crate::volume::solid_mesh;

/// The `check` step.
#[derive(Clone, Debug)]
pub struct Check {
    /// The command's options.
    pub config: CheckConfig,
    /// The inputs as given: exports never overwrite them.
    pub inputs: Vec<PathBuf>,
}

impl Step for Check {
    fn outputs(&self, file: &crate::pipeline::InputFile) -> Vec<PathBuf> {
        let stem = super::planned_stem(file);
        let named = |dir: &std::path::Path, suffix: &str| export_path(dir, &stem, suffix);
        let mut paths = Vec::new();
        if let Some(dir) = &self.config.export_intersections {
            paths.push(named(dir, ".intersections.ply"));
            paths.push(named(dir, ".intersections.json"));
        }
        if let Some(dir) = &self.config.export_solid {
            paths.push(named(dir, ".solid.ply"));
        }
        paths
    }

    fn process(
        &self,
        ctx: &FileContext<'_>,
        timings: &mut Timings,
    ) -> Result<FileOutcome> {
        let d = diagnose(
            ctx,
            timings,
            self.config.self_intersections,
            self.config.export_solid.is_some(),
        )?;
        let mut outcome = FileOutcome::default();
        if let (Some(si), Some(counts)) = (&d.intersector, &d.counts) {
            let welded = &d.welded;
            if let (Some(dir), true) =
                (&self.config.export_intersections, counts.pairs > 0)
            {
                let t = Instant::now();
                let pairs = if counts.pairs > export::EXPORT_MAX_PAIRS {
                    None
                } else if let Some(p) = &d.pairs {
                    Some(p.clone())
                } else {
                    Some(
                        si.all_pairs(&welded.mesh, &ctx.deadline)
                            .map_err(|e| ctx.timed_out(e))?,
                    )
                };
                let found = export::Intersections {
                    intersecting: &counts.intersecting,
                    pair_count: counts.pairs,
                    pairs: pairs.as_deref(),
                };
                // Announced before the writes (a signal in between still lists them).
                for suffix in [".intersections.ply", ".intersections.json"] {
                    (ctx.written)(&export_path(dir, &ctx.output_stem(), suffix));
                }
                // A failed export keeps the file's results: it is reported beside them.
                match export::write_intersections(
                    &welded.mesh,
                    found,
                    dir,
                    &ctx.output_stem(),
                    &self.inputs,
                ) {
                    Ok(paths) => outcome.exports = paths,
                    Err(e) => outcome.export_error = Some(ErrorReport::from(&e)),
                }
                timings.write = Some(t.elapsed().as_secs_f64());
            }
        }
        if let Some(dir) = &self.config.export_solid {
            let t = Instant::now();
            let written = solid_mesh_of(ctx, &d).and_then(|c| {
                (ctx.written)(&export_path(dir, &ctx.output_stem(), ".solid.ply"));
                let path =
                    export::write_solid(&c.mesh, dir, &ctx.output_stem(), &self.inputs)?;
                Ok(SolidMeshStats {
                    path,
                    vertices: c.mesh.positions.len(),
                    faces: c.mesh.faces.len(),
                    solid_volume: c.solid_volume,
                    moved_by: c.moved_by,
                })
            });
            match written {
                Ok(stats) => {
                    outcome.exports.push(stats.path.clone());
                    outcome.solid_mesh = Some(stats);
                }
                Err(e @ Error::Timeout { .. }) => return Err(e),
                Err(e) => outcome.export_error = Some(ErrorReport::from(&e)),
            }
            timings.solid_export = Some(t.elapsed().as_secs_f64());
        }
        if ctx.thumbnail {
            let t = Instant::now();
            outcome.thumbnails.push(d.thumbnail("input"));
            timings.thumbnails = Some(t.elapsed().as_secs_f64());
        }
        outcome.input = Some(d.stats);
        Ok(outcome)
    }
}

/// `dir/<stem><suffix>`: where [`export`] writes an export of the file whose output
/// stem is `stem`.
fn export_path(dir: &std::path::Path, stem: &std::path::Path, suffix: &str) -> PathBuf {
    let mut name = dir.join(stem).into_os_string();
    name.push(suffix);
    PathBuf::from(name)
}

/// The checked solid mesh of the diagnosed mesh ([`solid_mesh::checked`]), or why
/// there is none.
pub(super) fn solid_mesh_of(
    ctx: &FileContext<'_>,
    d: &Diagnosis,
) -> Result<solid_mesh::Checked> {
    let no = |message: String| Error::NoSolid { path: ctx.file.path.clone(), message };
    let (Some((labels, connectivity)), Some(pairs), Some(want)) =
        (&d.labels, &d.pairs, d.stats.solid_volume)
    else {
        let why = d.stats.solid_volume_note.as_deref().unwrap_or("no solid volume");
        return Err(no(why.to_string()));
    };
    // A panic in the construction (a bug) costs the export, not the file's results.
    let built = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        solid_mesh::checked(
            &d.welded.mesh,
            connectivity,
            pairs,
            labels,
            want,
            &ctx.deadline,
        )
    }))
    .map_err(|_| {
        no("internal error in the construction (please report it)".to_string())
    })?;
    built.map_err(|e| ctx.timed_out(e))?.map_err(|e| no(e.0))
}

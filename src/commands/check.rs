//! `meshfix check`: load, weld, statistics, exact self-intersections and, with
//! `--export-intersections`, the coloured exports; with `--export-solid`, the boundary
//! of each mesh's solid, written only once its own exact check passes.

use std::path::PathBuf;
use std::time::Instant;

use super::diagnose::{diagnose, Diagnosis};
use super::{FileContext, FileOutcome, Step};
use crate::config::CheckConfig;
use crate::error::{Error, Result};
use crate::intersect::SelfIntersector;
use crate::io::export;
use crate::mesh::{weld, Connectivity, TriMesh};
use crate::report::{ErrorReport, Timings};
use crate::volume::{self, solid_mesh, SolidVolume};

/// How far the solid mesh's own solid volume may be from the input's, relative: the
/// constructed points are `f64`, so the two differ by rounding only (1e-14 or so);
/// a difference beyond this means a piece is missing or doubled.
const SOLID_TOLERANCE: f64 = 1e-9;

/// The `check` step.
#[derive(Clone, Debug)]
pub struct Check {
    /// The command's options.
    pub config: CheckConfig,
    /// The inputs as given: exports never overwrite them.
    pub inputs: Vec<PathBuf>,
}

impl Step for Check {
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
            let written = solid_mesh_of(ctx, &d).and_then(|m| {
                export::write_solid(&m, dir, &ctx.output_stem(), &self.inputs)
            });
            match written {
                Ok(path) => outcome.exports.push(path),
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

/// The boundary of the solid of the diagnosed mesh ([`solid_mesh::solid_mesh`]),
/// welded, once meshfix's own exact check finds it closed and consistently oriented,
/// without an intersecting pair, and of the input's solid volume; else why not.
fn solid_mesh_of(ctx: &FileContext<'_>, d: &Diagnosis) -> Result<TriMesh> {
    let no = |message: String| Error::NoSolid { path: ctx.file.path.clone(), message };
    let (Some((labels, connectivity)), Some(pairs), Some(want)) =
        (&d.labels, &d.pairs, d.stats.solid_volume)
    else {
        let why = d.stats.solid_volume_note.as_deref().unwrap_or("no solid volume");
        return Err(no(why.to_string()));
    };
    let mesh = &d.welded.mesh;
    let built = solid_mesh::solid_mesh(mesh, connectivity, pairs, labels, &ctx.deadline)
        .map_err(|e| ctx.timed_out(e))?
        .map_err(|e| no(e.0))?;
    // Constructed points that round onto one another become one vertex.
    let out = weld(&built).mesh;
    let c = Connectivity::new(&out);
    let topo = &c.topology;
    if topo.boundary_edges > 0 || !topo.balanced || topo.non_manifold_edges > 0 {
        return Err(no(format!(
            "the construction is not a closed manifold ({} boundary, {} non-manifold \
             edges): rounding of the constructed points",
            topo.boundary_edges, topo.non_manifold_edges
        )));
    }
    let si = SelfIntersector::with_connectivity(&out, &c);
    let found = si.all_pairs(&out, &ctx.deadline).map_err(|e| ctx.timed_out(e))?;
    if !found.is_empty() {
        return Err(no(format!(
            "{} pairs of its faces intersect (rounding of the constructed points)",
            found.len()
        )));
    }
    let got = volume::solid_volume(&out, &c, si.bvh(), &found, &ctx.deadline)
        .map_err(|e| ctx.timed_out(e))?;
    match got {
        SolidVolume::Value(v) if (v - want).abs() <= SOLID_TOLERANCE * want.abs() => {
            Ok(out)
        }
        SolidVolume::Value(v) => Err(no(format!(
            "its solid volume {v} is not the input's {want} (a piece is missing or \
             doubled)"
        ))),
        SolidVolume::Undefined(n) => Err(no(format!("its own solid volume: {n}"))),
    }
}

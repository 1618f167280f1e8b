//! `meshfix check`: load, weld, statistics, exact self-intersections and, with
//! `--export-intersections`, the coloured exports. Writes no meshes.

use std::path::PathBuf;
use std::time::Instant;

use super::{FileContext, FileOutcome, Step};
use crate::config::CheckConfig;
use crate::error::Result;
use crate::intersect;
use crate::io::{self, export};
use crate::mesh::{mesh_stats, weld, Connectivity};
use crate::report::{ErrorReport, MeshStats, SelfIntersections, Timings};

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
        let file = ctx.file;
        let t = Instant::now();
        let raw = io::read(&file.path)?;
        timings.load = Some(t.elapsed().as_secs_f64());
        ctx.check()?;

        let t = Instant::now();
        let welded = weld(&raw);
        drop(raw);
        let connectivity = Connectivity::new(&welded.mesh);
        let mut stats = MeshStats::from(mesh_stats(&welded, &connectivity));
        timings.stats = Some(t.elapsed().as_secs_f64());
        ctx.check()?;

        let mut outcome = FileOutcome::default();
        if self.config.self_intersections {
            let t = Instant::now();
            let si = intersect::SelfIntersector::with_connectivity(
                &welded.mesh,
                &connectivity,
            );
            let counts =
                si.count(&welded.mesh, &ctx.deadline).map_err(|e| ctx.timed_out(e))?;
            stats.self_intersections = Some(SelfIntersections {
                pairs: counts.pairs as usize,
                faces: counts.faces(),
                between_components: counts.between_components as usize,
            });
            timings.self_intersections = Some(t.elapsed().as_secs_f64());
            if let (Some(dir), true) =
                (&self.config.export_intersections, counts.pairs > 0)
            {
                let t = Instant::now();
                let pairs = if counts.pairs <= export::EXPORT_MAX_PAIRS {
                    Some(
                        si.all_pairs(&welded.mesh, &ctx.deadline)
                            .map_err(|e| ctx.timed_out(e))?,
                    )
                } else {
                    None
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
                    &file.relative,
                    &self.inputs,
                ) {
                    Ok(paths) => outcome.exports = paths,
                    Err(e) => outcome.export_error = Some(ErrorReport::from(&e)),
                }
                timings.write = Some(t.elapsed().as_secs_f64());
            }
        }
        outcome.input = Some(stats);
        Ok(outcome)
    }
}

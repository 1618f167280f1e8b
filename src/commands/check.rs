//! `meshfix check`: load, weld, statistics, exact self-intersections and, with
//! `--export-intersections`, the coloured exports. Writes no meshes.

use std::path::PathBuf;
use std::time::Instant;

use super::diagnose::diagnose;
use super::{FileContext, FileOutcome, Step};
use crate::config::CheckConfig;
use crate::error::Result;
use crate::io::export;
use crate::report::{ErrorReport, Timings};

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
        let d = diagnose(ctx, timings, self.config.self_intersections)?;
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
        if ctx.thumbnail {
            let t = Instant::now();
            outcome.thumbnails.push(d.thumbnail("input"));
            timings.thumbnails = Some(t.elapsed().as_secs_f64());
        }
        outcome.input = Some(d.stats);
        Ok(outcome)
    }
}

//! What every command does first: load, weld, statistics and the exact
//! self-intersection count of one file (DESIGN.md "Semantics").

use std::time::Instant;

use super::FileContext;
use crate::error::Result;
use crate::intersect::{SelfIntersectionCounts, SelfIntersector};
use crate::io;
use crate::mesh::{mesh_stats, weld, Connectivity, Welded};
use crate::report::{MeshStats, SelfIntersections, Timings};

/// A loaded and diagnosed mesh.
pub struct Diagnosis {
    /// The welded mesh every statistic describes.
    pub welded: Welded,
    /// Its statistics (`self_intersections` filled when the test ran).
    pub stats: MeshStats,
    /// The intersection test, built, when it ran (for exports of the pairs).
    pub intersector: Option<SelfIntersector>,
    /// What the test found, when it ran.
    pub counts: Option<SelfIntersectionCounts>,
}

/// Loads `ctx.file`, welds it, computes its statistics and, when
/// `self_intersections`, counts its intersecting pairs; fills `timings.load`,
/// `.stats` and `.self_intersections` as each phase finishes.
pub fn diagnose(
    ctx: &FileContext<'_>,
    timings: &mut Timings,
    self_intersections: bool,
) -> Result<Diagnosis> {
    let t = Instant::now();
    let raw = io::read(&ctx.file.path)?;
    timings.load = Some(t.elapsed().as_secs_f64());
    ctx.check()?;

    let t = Instant::now();
    let welded = weld(&raw);
    drop(raw);
    let connectivity = Connectivity::new(&welded.mesh);
    let mut stats = MeshStats::from(mesh_stats(&welded, &connectivity));
    timings.stats = Some(t.elapsed().as_secs_f64());
    ctx.check()?;

    let (mut intersector, mut counts) = (None, None);
    if self_intersections {
        let t = Instant::now();
        let si = SelfIntersector::with_connectivity(&welded.mesh, &connectivity);
        let c = si.count(&welded.mesh, &ctx.deadline).map_err(|e| ctx.timed_out(e))?;
        stats.self_intersections = Some(SelfIntersections {
            pairs: c.pairs as usize,
            faces: c.faces(),
            between_components: c.between_components as usize,
        });
        timings.self_intersections = Some(t.elapsed().as_secs_f64());
        intersector = Some(si);
        counts = Some(c);
    }
    Ok(Diagnosis { welded, stats, intersector, counts })
}

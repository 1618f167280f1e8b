//! What every command does first: load, weld, statistics and the exact
//! self-intersection count of one file (DESIGN.md "Semantics").

use std::time::Instant;

use super::FileContext;
use crate::error::Result;
use crate::intersect::{SelfIntersectionCounts, SelfIntersector};
use crate::mesh::{mesh_stats, weld, Attributes, Connectivity, Welded};
use crate::render::{self, Thumbnail, THUMBNAIL_SIZE};
use crate::report::{MeshStats, SelfIntersections, Timings};
use crate::volume;

/// The most intersecting pairs kept in memory for the solid volume (about 100 bytes
/// each with their cuts: 200 MB at most); a mesh with more (thousands of coincident
/// faces, say) gets its counts, and no solid volume.
pub const PAIRS_FOR_VOLUME: usize = 2_000_000;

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
    /// Every intersecting pair, when the test ran on a closed mesh (the solid volume
    /// needs them; exports reuse them).
    pub pairs: Option<Vec<[u32; 2]>>,
    /// The boundary edges (each an edge's two vertices), for the thumbnail; empty
    /// unless `ctx.thumbnail`.
    pub boundary: Vec<[u32; 2]>,
    /// What the solid volume settled (when asked for and it has a value), with the
    /// connectivity it used: what the solid mesh is built from.
    pub labels: Option<(volume::Labels, Connectivity)>,
    /// What the file carries beside the geometry, indexed by its faces (which welding
    /// keeps): empty unless asked for ([`diagnose_attributed`]).
    pub attributes: Attributes,
}

impl Diagnosis {
    /// The mesh's picture ([`crate::render::thumbnail()`]): intersecting faces red,
    /// boundary edges drawn.
    pub fn thumbnail(&self, label: &'static str) -> Thumbnail {
        let intersecting = self.counts.as_ref().map_or(&[][..], |c| &c.intersecting[..]);
        let image = render::thumbnail(
            &self.welded.mesh,
            intersecting,
            &self.boundary,
            THUMBNAIL_SIZE,
        );
        Thumbnail { label, png: render::encode_png(&image) }
    }
}

/// Loads `ctx.file`, welds it, computes its statistics and, when
/// `self_intersections`, counts its intersecting pairs and computes its solid volume
/// (from the pairs, found once), keeping its [`volume::Labels`] when `want_labels`;
/// fills `timings.load`, `.stats`, `.self_intersections` and `.solid_volume` as each
/// phase finishes.
pub fn diagnose(
    ctx: &FileContext<'_>,
    timings: &mut Timings,
    self_intersections: bool,
    want_labels: bool,
) -> Result<Diagnosis> {
    diagnose_inner(ctx, timings, self_intersections, want_labels, false)
}

/// [`diagnose`], keeping the file's [`Attributes`] (what `flow` writes back).
pub fn diagnose_attributed(
    ctx: &FileContext<'_>,
    timings: &mut Timings,
    self_intersections: bool,
    want_labels: bool,
) -> Result<Diagnosis> {
    diagnose_inner(ctx, timings, self_intersections, want_labels, true)
}

fn diagnose_inner(
    ctx: &FileContext<'_>,
    timings: &mut Timings,
    self_intersections: bool,
    want_labels: bool,
    keep_attributes: bool,
) -> Result<Diagnosis> {
    let t = Instant::now();
    let (raw, attributes) = if keep_attributes {
        ctx.load_attributed()?
    } else {
        (ctx.load()?, Attributes::default())
    };
    if ctx.object.is_none() {
        // A scene object's load time is its scene's, set by the runner.
        timings.load = Some(t.elapsed().as_secs_f64());
    }
    ctx.check()?;

    let t = Instant::now();
    let welded = weld(&raw);
    drop(raw);
    let connectivity = Connectivity::new(&welded.mesh);
    let mut stats = MeshStats::from(mesh_stats(&welded, &connectivity));
    timings.stats = Some(t.elapsed().as_secs_f64());
    ctx.check()?;

    let (mut intersector, mut counts, mut pairs, mut labels) = (None, None, None, None);
    if self_intersections {
        let t = Instant::now();
        let mesh = &welded.mesh;
        let si = SelfIntersector::with_connectivity(mesh, &connectivity);
        let topo = &connectivity.topology;
        // A closed mesh has a winding number, and its solid volume needs every pair:
        // find them once and count them (up to PAIRS_FOR_VOLUME; beyond, as for other
        // meshes, count without storing them).
        let closed = topo.boundary_edges == 0 && topo.balanced;
        let found = if closed {
            si.all_pairs_capped(mesh, &ctx.deadline, PAIRS_FOR_VOLUME)
                .map_err(|e| ctx.timed_out(e))?
        } else {
            None
        };
        let c = match &found {
            Some(p) => SelfIntersectionCounts::from_pairs(
                p,
                &connectivity.face_components,
                mesh.faces.len(),
            ),
            None => si.count(mesh, &ctx.deadline).map_err(|e| ctx.timed_out(e))?,
        };
        let too_many = closed && found.is_none();
        pairs = found;
        stats.self_intersections = Some(SelfIntersections {
            pairs: c.pairs as usize,
            faces: c.faces(),
            between_components: c.between_components as usize,
        });
        timings.self_intersections = Some(t.elapsed().as_secs_f64());
        ctx.check()?;

        let t = Instant::now();
        let solid = if too_many {
            volume::SolidVolume::Undefined(format!(
                "not computed: more than {PAIRS_FOR_VOLUME} intersecting pairs"
            ))
        } else {
            let (solid, l) = volume::solid_volume_with_labels(
                mesh,
                &connectivity,
                si.bvh(),
                pairs.as_deref().unwrap_or(&[]),
                want_labels,
                &ctx.deadline,
            )
            .map_err(|e| ctx.timed_out(e))?;
            labels = l;
            solid
        };
        stats.solid_volume = solid.value().filter(|v| v.is_finite());
        stats.solid_volume_note = solid.note().map(str::to_string);
        timings.solid_volume = Some(t.elapsed().as_secs_f64());
        intersector = Some(si);
        counts = Some(c);
    } else {
        stats.solid_volume_note =
            Some("not computed: it needs the self-intersection test".to_string());
    }
    // Only the thumbnail draws them; a plain check does not pay for the list.
    let boundary = if ctx.thumbnail {
        connectivity
            .boundary_edges
            .iter()
            .map(|&e| connectivity.edges[e as usize])
            .collect()
    } else {
        Vec::new()
    };
    let labels = labels.map(|l| (l, connectivity));
    Ok(Diagnosis {
        welded,
        stats,
        intersector,
        counts,
        pairs,
        boundary,
        labels,
        attributes,
    })
}

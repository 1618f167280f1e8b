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
use crate::report::{ErrorReport, SolidMeshStats, Timings};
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
            let written = solid_mesh_of(ctx, &d).and_then(|(m, v, moved_by)| {
                let path =
                    export::write_solid(&m, dir, &ctx.output_stem(), &self.inputs)?;
                Ok(SolidMeshStats {
                    path,
                    vertices: m.positions.len(),
                    faces: m.faces.len(),
                    solid_volume: v,
                    moved_by,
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

/// The boundary of the solid of the diagnosed mesh ([`solid_mesh::solid_mesh`]),
/// welded, once meshfix's own exact check finds it closed and consistently oriented,
/// without an intersecting pair, and of the input's solid volume; with the solid
/// volume it found and how far vertices were moved (0, or the bound of
/// [`perturbed`]); else why not.
///
/// The exact construction handles transversal contacts only. Where a contact lies
/// exactly in a plane (a vertex or an edge on another face, coplanar overlapping
/// faces: CAD parts, symmetric models) or within rounding of one, the vertices of the
/// intersecting faces are moved by at most 2⁻³⁶ of the mesh's size, which makes every
/// contact transversal, and the solid of that mesh is built instead: its volume
/// differs from the input's by far less than the check's 1e-9 tolerance, and it is
/// checked exactly like the first.
fn solid_mesh_of(ctx: &FileContext<'_>, d: &Diagnosis) -> Result<(TriMesh, f64, f64)> {
    let no = |message: String| Error::NoSolid { path: ctx.file.path.clone(), message };
    let (Some((labels, connectivity)), Some(pairs), Some(want)) =
        (&d.labels, &d.pairs, d.stats.solid_volume)
    else {
        let why = d.stats.solid_volume_note.as_deref().unwrap_or("no solid volume");
        return Err(no(why.to_string()));
    };
    let mesh = &d.welded.mesh;
    let exact = solid_mesh::solid_mesh(mesh, connectivity, pairs, labels, &ctx.deadline)
        .map_err(|e| ctx.timed_out(e))?;
    let first = match exact {
        Ok(built) => match verified(ctx, &built, want)? {
            Ok((out, v)) => return Ok((out, v, 0.0)),
            Err(why) => why,
        },
        Err(why) => why.0,
    };
    let (moved, moved_by) = perturbed(mesh, pairs);
    let si = SelfIntersector::with_connectivity(&moved, connectivity);
    let p = si
        .all_pairs_capped(&moved, &ctx.deadline, super::diagnose::PAIRS_FOR_VOLUME)
        .map_err(|e| ctx.timed_out(e))?
        .ok_or_else(|| no(first.clone()))?;
    let (_, labels) = volume::solid_volume_with_labels(
        &moved,
        connectivity,
        si.bvh(),
        &p,
        true,
        &ctx.deadline,
    )
    .map_err(|e| ctx.timed_out(e))?;
    let Some(labels) = labels else { return Err(no(first)) };
    let built = solid_mesh::solid_mesh(&moved, connectivity, &p, &labels, &ctx.deadline)
        .map_err(|e| ctx.timed_out(e))?
        .map_err(|e| no(format!("{first}; with the vertices moved: {}", e.0)))?;
    match verified(ctx, &built, want)? {
        Ok((out, v)) => Ok((out, v, moved_by)),
        Err(why) => Err(no(format!("{first}; with the vertices moved: {why}"))),
    }
}

/// `built` welded and its solid volume, when meshfix's own exact check finds it
/// closed, manifold and consistently oriented, free of intersecting pairs, and of solid
/// volume `want` (to [`SOLID_TOLERANCE`]); else why not.
fn verified(
    ctx: &FileContext<'_>,
    built: &TriMesh,
    want: f64,
) -> Result<std::result::Result<(TriMesh, f64), String>> {
    // Constructed points that round onto one another become one vertex.
    let out = weld(built).mesh;
    let c = Connectivity::new(&out);
    let topo = &c.topology;
    if topo.boundary_edges > 0 || !topo.balanced || topo.non_manifold_edges > 0 {
        return Ok(Err(format!(
            "the construction is not a closed manifold ({} boundary, {} non-manifold \
             edges): rounding of the constructed points",
            topo.boundary_edges, topo.non_manifold_edges
        )));
    }
    let si = SelfIntersector::with_connectivity(&out, &c);
    let found = si.all_pairs(&out, &ctx.deadline).map_err(|e| ctx.timed_out(e))?;
    if !found.is_empty() {
        return Ok(Err(format!(
            "{} pairs of its faces intersect (rounding of the constructed points)",
            found.len()
        )));
    }
    let got = volume::solid_volume(&out, &c, si.bvh(), &found, &ctx.deadline)
        .map_err(|e| ctx.timed_out(e))?;
    Ok(match got {
        SolidVolume::Value(v) if (v - want).abs() <= SOLID_TOLERANCE * want.abs() => {
            Ok((out, v))
        }
        SolidVolume::Value(v) => Err(format!(
            "its solid volume {v} is not the input's {want} (a piece is missing or \
             doubled)"
        )),
        SolidVolume::Undefined(n) => Err(format!("its own solid volume: {n}")),
    })
}

/// `mesh` with every vertex of a face in `pairs` moved by a pseudo-random displacement
/// (deterministic: a hash of the vertex index) of at most 2⁻³⁶ of the bounding box's
/// largest extent per coordinate, and that bound. Contacts that lay exactly in a plane
/// become transversal; the rest of the mesh keeps its coordinates.
fn perturbed(mesh: &TriMesh, pairs: &[[u32; 2]]) -> (TriMesh, f64) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in &mesh.positions {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let size = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
    let step = size * (-36f64).exp2();
    let mut touched = vec![false; mesh.positions.len()];
    for &[f, g] in pairs {
        for v in mesh.faces[f as usize].iter().chain(&mesh.faces[g as usize]) {
            touched[*v as usize] = true;
        }
    }
    let mut m = mesh.clone();
    for (v, p) in m.positions.iter_mut().enumerate().filter(|(v, _)| touched[*v]) {
        let mut s =
            (v as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0xD1B5_4A32_D192_ED03;
        for x in p.iter_mut() {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let u = (s >> 11) as f64 / (1u64 << 53) as f64;
            *x += step * (2.0 * u - 1.0);
        }
    }
    (m, step)
}

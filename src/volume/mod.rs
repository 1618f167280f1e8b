//! The solid volume of a closed mesh: the volume of the region whose winding number is
//! positive (DESIGN.md "Volumes"), which stays right when the mesh intersects itself.
//!
//! The definition is that of Zhou, Grinspun, Zorin and Jacobson, "Mesh Arrangements for
//! Solid Geometry" (SIGGRAPH 2016), libigl's self-union: split the surface along its
//! intersection curves, give every piece the winding numbers on its two sides, keep
//! the pieces that separate `w ≤ 0` from `w > 0`, and sum their signed volumes. We do
//! not re-mesh. Crossing a face of non-zero area from its front (where its normal
//! points) to its back raises `w` by exactly one where no other face passes, so a piece
//! of face `f` bounds the region exactly when the winding number just in front of it
//! is 0, and then contributes `V_f · area(piece) / area(f)`, where
//! `V_f = a·(b×c)/6` is the face's signed-volume term (the piece lies in `f`'s plane).
//! Hence
//!
//! `solid_volume = Σ_f V_f · (fraction of f whose front has w = 0)`.
//!
//! * A face that no other face crosses (nearly all of them) is one piece. Across an
//!   edge shared by two such faces, consistently oriented, the front winding number is
//!   the same, so union–find over those edges groups them, and one exact winding
//!   number per group ([`winding::Winding::in_front_of`], a ray cast decided by
//!   orientation signs) labels the whole group. An embedded mesh needs nothing else.
//! * A face that others cross is cut into pieces ([`cut`], [`sweep`]); the winding
//!   number in front of each piece is the face's label plus exact ±1 steps, and the
//!   label comes from one exact winding number at the face's largest piece.
//!
//! Decisions are exact (orientation signs). Degenerate contacts — a vertex exactly in
//! another face's plane, an edge lying in it, coplanar overlapping faces — are decided
//! under one symbolic perturbation of the vertices
//! ([`crate::predicates::orient3d_perturbed`], Simulation of Simplicity), and the
//! segments are constructed at the perturbation's limit; the solid volume is continuous
//! in the vertex positions, so that limit is the volume of the mesh as given (a stack of
//! coplanar faces counts once). Constructed points (the ends of the intersection
//! segments) are `f64`, so the pieces' areas, and through them the volume, carry
//! rounding errors (relative 4e-14 or better on the shared meshes, against libigl's
//! exact arrangement). Faces on the same three vertices are kept as one face of their
//! net orientation, crossed `|net|` times (a doubled layer: the winding number jumps
//! by 2, and the face bounds the region where the winding number in front is −1 or 0).
//! Not handled, and reported as such with `solid_volume: null`: a winding number that
//! no sample point certifies; open meshes and meshes whose edges are not balanced have
//! no winding number at all.

pub mod cut;
pub mod solid_mesh;
pub mod sweep;
pub mod winding;

use rayon::prelude::*;

use crate::deadline::{Deadline, TimedOut};
use crate::geometry::{cross, dot, sub};
use crate::intersect::Bvh;
use crate::mesh::{Connectivity, TriMesh, NONE};
use crate::predicates::{projected_orientations, Orientation};
use crate::sum::Sum;

use cut::{Cut, NotTransversal};
use sweep::Pieces;
use winding::Winding;

/// The solid volume, or why there is none.
#[derive(Clone, Debug, PartialEq)]
pub enum SolidVolume {
    /// The volume of the region with positive winding number.
    Value(f64),
    /// Not computed: the reason, for the report's `solid_volume_note`.
    Undefined(String),
}

impl SolidVolume {
    /// The value, if there is one.
    pub fn value(&self) -> Option<f64> {
        match self {
            SolidVolume::Value(v) => Some(*v),
            SolidVolume::Undefined(_) => None,
        }
    }

    /// The reason there is no value.
    pub fn note(&self) -> Option<&str> {
        match self {
            SolidVolume::Value(_) => None,
            SolidVolume::Undefined(n) => Some(n),
        }
    }
}

/// Barycentric weights of the points of an uncut face tried in turn for its group's
/// label.
const SAMPLES: [[f64; 3]; 4] = [
    [1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0],
    [0.5, 0.3125, 0.1875],
    [0.1875, 0.5, 0.3125],
    [0.3125, 0.1875, 0.5],
];

/// The most cuts one face may have: its sweep costs O(cuts²) crossings and
/// O(cuts) per wedge, so a face crossed by many thousands of others (a ground plane
/// under a dense scan, say) would take minutes.
const MAX_CUTS: usize = 4000;

/// How many faces of a group, or pieces of a face, are tried before a label is given
/// up as uncertifiable.
const TRIES: usize = 16;

/// The solid volume of the welded `mesh` (with its `connectivity`, the `bvh` over its
/// faces and every intersecting pair of faces `pairs`, as
/// [`crate::intersect::SelfIntersector::all_pairs`] returns them).
pub fn solid_volume(
    mesh: &TriMesh,
    connectivity: &Connectivity,
    bvh: &Bvh,
    pairs: &[[u32; 2]],
    deadline: &Deadline,
) -> Result<SolidVolume, TimedOut> {
    Ok(solid_volume_with_labels(mesh, connectivity, bvh, pairs, false, deadline)?.0)
}

/// What the solid volume settles on the way, for [`solid_mesh`]: which faces count and
/// the winding number in front of each.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Labels {
    /// Whether the face counts: non-zero area, and not cancelled by a copy of
    /// itself in the opposite orientation.
    pub solid: Vec<bool>,
    /// For a face that counts: the winding number just in front of it — for a face
    /// that others cross, in front of its piece at corner `f0` beside the edge
    /// `f0 f1` (the sweep's first wedge, [`sweep`]); 0 for the others.
    pub label: Vec<i64>,
    /// Whether another face crosses it.
    pub cut: Vec<bool>,
    /// How many times crossing the face changes the winding number: 1, or the net
    /// count of a set of faces on the same three vertices kept as this one (2 for a
    /// doubled layer), 0 for a face that does not count.
    pub weight: Vec<i64>,
}

/// [`solid_volume`], and with `want_labels` (when it has a value) the [`Labels`].
pub fn solid_volume_with_labels(
    mesh: &TriMesh,
    connectivity: &Connectivity,
    bvh: &Bvh,
    pairs: &[[u32; 2]],
    want_labels: bool,
    deadline: &Deadline,
) -> Result<(SolidVolume, Option<Labels>), TimedOut> {
    let topo = &connectivity.topology;
    if topo.boundary_edges > 0 {
        return Ok(undefined(format!(
            "open mesh ({} boundary edges): the winding number is not defined",
            topo.boundary_edges
        )));
    }
    if !topo.balanced {
        return Ok(undefined(
            "some edge is traversed more often in one direction than in the other \
             (inconsistent orientation): the winding number is not defined"
                .to_string(),
        ));
    }
    let nf = mesh.faces.len();
    let mut solid: Vec<bool> = (0..nf)
        .into_par_iter()
        .map(|f| {
            let [a, b, c] = mesh.triangle(f);
            projected_orientations(&a, &b, &c).iter().any(|&o| o != Orientation::Zero)
        })
        .collect();
    // Faces on the same three vertices coincide in every perturbation too: a copy in
    // the opposite orientation cancels one (crossing both changes nothing), so of each
    // set only the net orientation is kept, as one face of weight |net| (a doubled
    // layer, across which the winding number jumps by 2, has weight 2).
    let mut weight = vec![1i64; nf];
    keep_net_orientation(mesh, connectivity, &mut solid, &mut weight);
    for (w, &s) in weight.iter_mut().zip(&solid) {
        if !s {
            *w = 0;
        }
    }

    // Every pair between faces of non-zero area cuts both faces.
    let cuts: Vec<Result<[Option<Cut>; 2], NotTransversal>> = pairs
        .par_iter()
        .map(|&[f, g]| {
            if !solid[f as usize] || !solid[g as usize] {
                return Ok([None, None]);
            }
            Ok([cut::cut(mesh, f, g)?, cut::cut(mesh, g, f)?])
        })
        .collect();
    deadline.check()?;
    let (mut coplanar, mut touching) = (0usize, 0usize);
    for c in &cuts {
        match c {
            Err(NotTransversal::Coplanar) => coplanar += 1,
            Err(NotTransversal::Touching) => touching += 1,
            Ok(_) => {}
        }
    }
    if coplanar + touching > 0 {
        return Ok(undefined(if touching == 0 {
            format!("not yet supported: {coplanar} intersecting pairs of coplanar faces")
        } else {
            format!(
                "not yet supported: {coplanar} intersecting pairs of coplanar faces, \
                 {touching} pairs without a transversal segment"
            )
        }));
    }
    // The cuts of every face, grouped (CSR).
    let mut start = vec![0u32; nf + 1];
    for (c, &[f, g]) in cuts.iter().zip(pairs) {
        let c = c.as_ref().expect("errors returned above");
        start[f as usize + 1] += c[0].is_some() as u32;
        start[g as usize + 1] += c[1].is_some() as u32;
    }
    for i in 0..nf {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut by_face = vec![Cut::Spoke { lambda: 0.0, sigma: 0 }; start[nf] as usize];
    // The weight of the face that makes each cut: its steps count that many times.
    let mut by_face_weight = vec![0i64; start[nf] as usize];
    for (c, &[f, g]) in cuts.iter().zip(pairs) {
        let c = c.as_ref().expect("errors returned above");
        for (face, other, cut) in [(f, g, c[0]), (g, f, c[1])] {
            if let Some(cut) = cut {
                by_face[fill[face as usize] as usize] = cut;
                by_face_weight[fill[face as usize] as usize] = weight[other as usize];
                fill[face as usize] += 1;
            }
        }
    }
    drop((cuts, fill));
    let most = (0..nf).map(|f| start[f + 1] - start[f]).max().unwrap_or(0);
    if most as usize > MAX_CUTS {
        return Ok(undefined(format!(
            "not computed: a face is crossed {most} times (more than {MAX_CUTS})"
        )));
    }
    let cut_faces: Vec<u32> =
        (0..nf as u32).filter(|&f| start[f as usize + 1] > start[f as usize]).collect();

    let bounds = bounding_box(&mesh.positions);
    let winding = Winding::new(mesh, bvh, &weight, bounds);
    let unsettled = || {
        SolidVolume::Undefined(
            "a winding number could not be certified (every ray and sample point met \
             an edge, a vertex or another face within rounding)"
                .to_string(),
        )
    };

    // Faces that others cross: pieces, and a label from the largest pieces.
    let cut_results: Vec<Option<(Pieces, i64)>> = cut_faces
        .par_iter()
        .map(|&f| {
            if deadline.expired() {
                return None;
            }
            let range = start[f as usize] as usize..start[f as usize + 1] as usize;
            let pieces =
                sweep::sweep(&by_face[range.clone()], &by_face_weight[range], deadline)?;
            let t = mesh.triangle(f as usize);
            let label = pieces.largest.iter().take(TRIES).find_map(|piece| {
                let p = cut::point(&t, &piece.inside);
                winding.in_front_of(f, &p).map(|w| w - piece.offset)
            })?;
            Some((pieces, label))
        })
        .collect();
    deadline.check()?;
    if cut_results.iter().any(|r| r.is_none()) {
        return Ok((unsettled(), None));
    }

    // Faces no other face crosses: groups joined across their shared oriented edges.
    // When every edge has two consistently oriented sides and no face is cut or of
    // zero area, those groups are the connected components, already known.
    let mut is_cut = vec![false; nf];
    for &f in &cut_faces {
        is_cut[f as usize] = true;
    }
    let whole = |f: usize| solid[f] && !is_cut[f];
    let all_whole = cut_faces.is_empty() && solid.iter().all(|&s| s);
    let group: Vec<u32> = if all_whole
        && topo.non_manifold_edges == 0
        && topo.inconsistent_edges == 0
        && connectivity.face_components.len() == nf
    {
        connectivity.face_components.clone()
    } else {
        whole_groups(connectivity, nf, &whole)
    };
    // The first faces of every group: the places to settle its label.
    let groups = group.iter().filter(|&&g| g != NONE).map(|&g| g as usize + 1).max();
    let mut tries: Vec<Vec<u32>> = vec![Vec::with_capacity(1); groups.unwrap_or(0)];
    for (f, &g) in group.iter().enumerate() {
        if g != NONE && tries[g as usize].len() < TRIES {
            tries[g as usize].push(f as u32);
        }
    }
    let labels: Vec<Option<i64>> = tries
        .par_iter()
        .map(|faces| {
            if deadline.expired() {
                return None;
            }
            faces.iter().find_map(|&f| {
                let [a, b, c] = mesh.triangle(f as usize);
                // The centroid, then points off the medians (a centroid can lie exactly
                // on another face's edge: a diagonal of a coplanar quad, say).
                SAMPLES.iter().find_map(|w| {
                    let p: [f64; 3] =
                        std::array::from_fn(|k| w[0] * a[k] + w[1] * b[k] + w[2] * c[k]);
                    winding.in_front_of(f, &p)
                })
            })
        })
        .collect();
    deadline.check()?;
    let Some(labels) = labels.into_iter().collect::<Option<Vec<i64>>>() else {
        return Ok((unsettled(), None));
    };
    let mut cut_slot = vec![NONE; nf];
    for (i, &f) in cut_faces.iter().enumerate() {
        cut_slot[f as usize] = i as u32;
    }
    // The fraction of face `f` that bounds the region: where the winding number in
    // front is in `1 − weight ..= 0` (the back is `weight` higher), 0 for a face of
    // weight 1.
    let fraction = |f: usize| -> f64 {
        if cut_slot[f] != NONE {
            let (pieces, l) =
                cut_results[cut_slot[f] as usize].as_ref().expect("checked");
            pieces.fraction_outside(*l, weight[f])
        } else if group[f] != NONE && counts(labels[group[f] as usize], weight[f]) {
            1.0
        } else {
            0.0
        }
    };

    // Σ V_f · fraction, about the bounding box's centre as the signed volume is
    // (the same value exactly, since the kept pieces form a closed surface), in fixed
    // chunks merged in order: the same for any thread count.
    let o: [f64; 3] = std::array::from_fn(|k| 0.5 * bounds.min[k] + 0.5 * bounds.max[k]);
    let volume = (0..nf.div_ceil(4096))
        .into_par_iter()
        .map(|chunk| {
            let mut s = Sum::new();
            for f in chunk * 4096..((chunk + 1) * 4096).min(nf) {
                let x = fraction(f);
                if x != 0.0 {
                    let [a, b, c] = mesh.triangle(f);
                    let (a, b, c) = (sub(&a, &o), sub(&b, &o), sub(&c, &o));
                    let v = dot(&a, &cross(&b, &c));
                    s.add(if x == 1.0 { v } else { v * x });
                }
            }
            s
        })
        .collect::<Vec<_>>()
        .into_iter()
        .fold(Sum::new(), |mut a, b| {
            a.merge(b);
            a
        });
    let v = volume.value() / 6.0;
    if !v.is_finite() {
        return Ok(undefined(
            "not computed: the volume overflowed or a piece's area was not finite"
                .to_string(),
        ));
    }
    let labels = want_labels.then(|| Labels {
        label: (0..nf)
            .map(|f| {
                if cut_slot[f] != NONE {
                    cut_results[cut_slot[f] as usize].as_ref().expect("checked").1
                } else if group[f] != NONE {
                    labels[group[f] as usize]
                } else {
                    0
                }
            })
            .collect(),
        cut: is_cut,
        solid,
        weight,
    });
    Ok((SolidVolume::Value(v), labels))
}

/// Whether a face of `weight` with winding number `label` in front bounds the region
/// of positive winding number (`label ≤ 0 < label + weight`).
fn counts(label: i64, weight: i64) -> bool {
    label <= 0 && label + weight > 0
}

/// An undefined volume with `note`, and no labels.
fn undefined(note: String) -> (SolidVolume, Option<Labels>) {
    (SolidVolume::Undefined(note), None)
}

/// For every face, its group (`NONE` for faces that are not `whole`): whole faces
/// joined across the edges where the connectivity makes them adjacent (two sides in
/// opposite directions), numbered `0 ..` in order of each group's first face.
fn whole_groups(
    connectivity: &Connectivity,
    nf: usize,
    whole: &dyn Fn(usize) -> bool,
) -> Vec<u32> {
    let mut parent: Vec<u32> = (0..nf as u32).collect();
    fn root(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            let grand = parent[parent[x as usize] as usize];
            parent[x as usize] = grand;
            x = grand;
        }
        x
    }
    for f in 0..nf {
        if !whole(f) {
            continue;
        }
        for &g in &connectivity.face_adjacency[f] {
            if g != NONE && (g as usize) > f && whole(g as usize) {
                let (a, b) = (root(&mut parent, f as u32), root(&mut parent, g));
                if a != b {
                    parent[a.max(b) as usize] = a.min(b);
                }
            }
        }
    }
    let mut id = vec![NONE; nf];
    let mut groups = 0u32;
    (0..nf)
        .map(|f| {
            if !whole(f) {
                return NONE;
            }
            let r = root(&mut parent, f as u32) as usize;
            if id[r] == NONE {
                id[r] = groups;
                groups += 1;
            }
            id[r]
        })
        .collect()
}

/// Clears `solid` for the faces of every set of faces on the same three vertices
/// except one face of the net orientation (none when the orientations cancel), and
/// gives that face the net count as its `weight` (2 for a doubled layer).
fn keep_net_orientation(
    mesh: &TriMesh,
    connectivity: &Connectivity,
    solid: &mut [bool],
    weight: &mut [i64],
) {
    if connectivity.duplicate_faces.is_empty() {
        return;
    }
    let key = |f: u32| {
        let mut k = mesh.faces[f as usize];
        k.sort_unstable();
        k
    };
    let mut sets: std::collections::HashMap<[u32; 3], Vec<u32>> =
        connectivity.duplicate_faces.iter().map(|&f| (key(f), Vec::new())).collect();
    for f in 0..mesh.faces.len() as u32 {
        if let Some(members) = sets.get_mut(&key(f)) {
            members.push(f);
        }
    }
    let mut sets: Vec<Vec<u32>> = sets.into_values().collect();
    sets.sort_unstable();
    for members in sets {
        let first = mesh.faces[members[0] as usize];
        // Same orientation: a rotation of the first face's corners.
        let same = |f: u32| {
            let t = mesh.faces[f as usize];
            (0..3).any(|r| (0..3).all(|i| t[(i + r) % 3] == first[i]))
        };
        let net: i64 = members.iter().map(|&f| if same(f) { 1 } else { -1 }).sum();
        let keep = members.iter().copied().find(|&f| (net > 0) == same(f) && net != 0);
        for &f in &members {
            if Some(f) == keep {
                weight[f as usize] = net.abs();
            } else {
                solid[f as usize] = false;
            }
        }
    }
}

/// The bounding box of `points`.
fn bounding_box(points: &[[f64; 3]]) -> crate::geometry::Aabb {
    points
        .par_chunks(8192)
        .map(|c| {
            let mut b = crate::geometry::Aabb::EMPTY;
            for p in c {
                b.grow(p);
            }
            b
        })
        .reduce(|| crate::geometry::Aabb::EMPTY, |a, b| a.merge(&b))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::intersect::SelfIntersector;
    use crate::mesh::{families, mesh_stats, weld};

    /// The solid volume and the signed volume of `mesh` (welded first).
    fn volumes(mesh: &TriMesh) -> (SolidVolume, f64) {
        let welded = weld(mesh);
        let m = &welded.mesh;
        let c = Connectivity::new(m);
        let si = SelfIntersector::with_connectivity(m, &c);
        let none = Deadline::none();
        let pairs = si.all_pairs(m, &none).unwrap();
        let solid = solid_volume(m, &c, si.bvh(), &pairs, &none).unwrap();
        (solid, mesh_stats(&welded, &c).signed_volume)
    }

    /// `mesh` with every face's orientation reversed.
    fn flipped(mesh: &TriMesh) -> TriMesh {
        let mut m = mesh.clone();
        for f in &mut m.faces {
            f.swap(1, 2);
        }
        m
    }

    fn solid(mesh: &TriMesh) -> f64 {
        match volumes(mesh).0 {
            SolidVolume::Value(v) => v,
            SolidVolume::Undefined(n) => panic!("no solid volume: {n}"),
        }
    }

    fn intersecting_families() -> Vec<(&'static str, TriMesh)> {
        vec![
            ("interpenetrating_cubes", families::interpenetrating_cubes()),
            ("two_overlapping_spheres", families::two_overlapping_spheres()),
            ("concentric_spheres", families::concentric_spheres()),
            ("poked_sphere", families::poked_sphere()),
        ]
    }

    #[test]
    fn union_of_two_unit_cubes_offset_by_a_half() {
        // Overlap [0.5, 1]^3 = 1/8; the second cube's edges meet the first one's face
        // diagonals exactly (touching contacts, settled by the perturbation).
        let v = solid(&families::interpenetrating_cubes());
        assert!((v - 1.875).abs() <= 1e-12 * 1.875, "{v}");
    }

    #[test]
    fn embedded_outward_meshes_have_solid_equal_to_signed() {
        for (name, mesh) in families::closed_manifold() {
            let (s, signed) = volumes(&mesh);
            let s = s.value().unwrap_or_else(|| panic!("{name}: {s:?}"));
            assert!(
                (s - signed).abs() <= 1e-12 * signed.abs(),
                "{name}: {s} vs {signed}"
            );
        }
        for (name, mesh) in [
            ("zero_area_face", families::zero_area_face()),
            ("needle_face", families::needle_face()),
        ] {
            let (s, signed) = volumes(&mesh);
            assert_eq!(s.value(), Some(signed), "{name}");
        }
    }

    #[test]
    fn inside_out_meshes_enclose_what_was_negative() {
        // Without inverted pockets (w ≥ 0 everywhere) the flipped mesh has w ≤ 0.
        for (name, mesh) in families::closed_manifold().into_iter().chain([
            ("interpenetrating_cubes", families::interpenetrating_cubes()),
            ("two_overlapping_spheres", families::two_overlapping_spheres()),
            ("concentric_spheres", families::concentric_spheres()),
        ]) {
            let v = solid(&flipped(&mesh));
            assert!(v.abs() <= 1e-12 * solid(&mesh).abs(), "{name}: {v}");
        }
        // The poked sphere's cap, pushed through, leaves a pocket of w = −1 (and no
        // w = 2): signed = vol{w = 1} − vol{w = −1} = solid − solid of the flipped mesh.
        let poked = families::poked_sphere();
        let (s, signed) = volumes(&poked);
        let (s, pocket) = (s.value().unwrap(), solid(&flipped(&poked)));
        assert!(pocket > 0.0 && s > signed, "{s} {pocket} {signed}");
        assert!(
            (s - pocket - signed).abs() <= 1e-12 * signed,
            "{s} − {pocket} vs {signed}"
        );
    }

    #[test]
    fn overlaps_count_once() {
        for (name, mesh) in [
            ("interpenetrating_cubes", families::interpenetrating_cubes()),
            ("two_overlapping_spheres", families::two_overlapping_spheres()),
            ("concentric_spheres", families::concentric_spheres()),
        ] {
            let (s, signed) = volumes(&mesh);
            let s = s.value().unwrap_or_else(|| panic!("{name}: {s:?}"));
            assert!(s > 0.0 && s < signed, "{name}: solid {s}, signed {signed}");
        }
        let one = solid(&families::icosphere(2));
        let two = solid(&families::two_overlapping_spheres());
        assert!(two > one && two < 2.0 * one, "{one} {two}");
        // Two copies about one centre: the union is a little more than one sphere.
        let both = solid(&families::concentric_spheres());
        assert!(both > one && both < 1.1 * one, "{one} {both}");
    }

    #[test]
    fn invariant_under_face_order_vertex_rotation_and_power_of_two_scaling() {
        for (name, mesh) in intersecting_families() {
            let v = solid(&mesh);
            let mut reversed = mesh.clone();
            reversed.faces.reverse();
            let r = solid(&reversed);
            assert!((r - v).abs() <= 1e-12 * v.abs(), "{name}: face order {v} vs {r}");
            let mut rotated = mesh.clone();
            for f in &mut rotated.faces {
                f.rotate_left(1);
            }
            let r = solid(&rotated);
            assert!((r - v).abs() <= 1e-12 * v.abs(), "{name}: rotation {v} vs {r}");
            let mut scaled = mesh.clone();
            for p in &mut scaled.positions {
                for x in p.iter_mut() {
                    *x *= 2.0;
                }
            }
            assert_eq!(solid(&scaled), 8.0 * v, "{name}: scaled by 2");
        }
    }

    /// An axis-aligned box `[lo, hi]`, outward, each side split along one diagonal or
    /// the other.
    fn aabox(lo: [f64; 3], hi: [f64; 3], other_diagonal: bool) -> TriMesh {
        let c = families::cube();
        let positions = c
            .positions
            .iter()
            .map(|p| std::array::from_fn(|k| lo[k] + (hi[k] - lo[k]) * p[k]))
            .collect();
        let mut m = TriMesh::new(positions, c.faces.clone());
        if other_diagonal {
            // Re-split every side quad (a, b, c), (a, c, d) as (a, b, d), (b, c, d).
            m.faces = c
                .faces
                .chunks(2)
                .flat_map(|q| {
                    let ([a, b, cc], d) = (q[0], q[1][2]);
                    [[a, b, d], [b, cc, d]]
                })
                .collect();
        }
        m
    }

    #[test]
    fn boxes_in_coplanar_and_touching_contact() {
        // Unions of two boxes whose faces overlap in common planes, share a corner
        // vertex, touch along edges or meet face to face: the perturbation's limit
        // must give the union exactly.
        let o = [0.0, 0.0, 0.0];
        type Case = (&'static str, [f64; 3], [f64; 3], bool, f64);
        let cases: [Case; 9] = [
            ("shared corner", [0.0, 0.0, 0.0], [1.0, 1.0, 3.0], false, 9.0),
            (
                "shared corner, other diagonals",
                [0.0, 0.0, 0.0],
                [1.0, 1.0, 3.0],
                true,
                9.0,
            ),
            (
                "slab through the top and bottom",
                [0.5, 0.5, 0.0],
                [1.5, 1.5, 3.0],
                false,
                9.0,
            ),
            ("bar along an edge", [0.0, 0.0, 0.0], [3.0, 1.0, 1.0], false, 9.0),
            ("inner box in a corner", [0.0, 0.0, 0.0], [1.0, 1.0, 1.0], false, 8.0),
            ("inner box, other diagonals", [0.0, 0.0, 0.0], [1.0, 1.0, 1.0], true, 8.0),
            ("face contact", [2.0, 0.0, 0.0], [3.0, 1.0, 1.0], false, 9.0),
            ("full face contact", [2.0, 0.0, 0.0], [3.0, 2.0, 2.0], false, 12.0),
            (
                "overlap with coplanar sides",
                [1.0, 0.0, 0.0],
                [3.0, 2.0, 2.0],
                false,
                12.0,
            ),
        ];
        let mut settled = 0;
        for (name, lo, hi, diagonals, want) in cases {
            let a = aabox(o, [2.0, 2.0, 2.0], false);
            let mesh =
                families::translated_union(&a, &aabox(lo, hi, diagonals), [0.0; 3]);
            match volumes(&mesh).0 {
                SolidVolume::Value(v) => {
                    assert!((v - want).abs() <= 1e-12 * want, "{name}: {v} vs {want}");
                    settled += 1;
                }
                SolidVolume::Undefined(n) => panic!("{name}: {n}"),
            }
        }
        assert_eq!(settled, 9);
        // A box with an inverted box in its corner: a cavity touching the outside.
        let a = aabox(o, [2.0, 2.0, 2.0], false);
        let inner = flipped(&aabox(o, [1.0, 1.0, 1.0], false));
        let v = solid(&families::translated_union(&a, &inner, [0.0; 3]));
        assert!((v - 7.0).abs() <= 1e-12 * 7.0, "cavity in a corner: {v}");
    }

    #[test]
    fn assemblies_of_boxes_on_a_grid() {
        // Six parts with round coordinates touching face to face and along edges (a
        // CAD assembly, union 27): the mean of a piece's corners fell on other faces'
        // edges for every piece of a face, and no winding number could be certified.
        let mut mesh = TriMesh::default();
        for (lo, hi) in [
            ([4.0, 4.0, 2.0], [7.0, 5.0, 5.0]),
            ([1.0, 1.0, 3.0], [4.0, 2.0, 4.0]),
            ([4.0, 3.0, 2.0], [7.0, 4.0, 3.0]),
            ([2.0, 3.0, 2.0], [3.0, 6.0, 5.0]),
            ([2.0, 3.0, 2.0], [4.0, 4.0, 3.0]),
            ([0.0, 1.0, 3.0], [1.0, 3.0, 4.0]),
        ] {
            mesh = families::translated_union(
                &mesh,
                &families::grid_box(lo, hi, 0b010101),
                [0.0; 3],
            );
        }
        let v = solid(&mesh);
        assert!((v - 27.0).abs() <= 1e-12 * 27.0, "{v}");
    }

    #[test]
    fn a_stack_of_two_faces_on_one_edge_counts_once() {
        // A box in a box, sharing four side planes; welded, coplanar faces of the same
        // orientation share an edge and overlap, and the inner top's diagonal runs
        // inside the outer top: a crossing in a strip of no width along it, which
        // the next vertex's lift decides. Counted twice it gave 12⅓; refused, null.
        // Every numbering of the vertices (another perturbation) gives the outer box.
        let mesh = families::translated_union(
            &families::grid_box([0.0, 4.0, 3.0], [1.0, 6.0, 4.0], 0b000011),
            &families::grid_box([0.0, 4.0, 2.0], [3.0, 6.0, 4.0], 0b000011),
            [0.0; 3],
        );
        for seed in 0..24 {
            let v = solid(&families::shuffled(&mesh, seed));
            assert!((v - 12.0).abs() <= 1e-12 * 12.0, "seed {seed}: {v}");
        }
    }

    #[test]
    fn generated_grid_assemblies_match_their_voxel_count() {
        // Two to five boxes with corners on a grid of 2–4 cells per side, random
        // diagonals and numbering: coplanar overlaps, shared planes, edges on faces
        // and vertices on edges everywhere, and doubled layers (two boxes sharing a
        // whole side the same way round). The union's volume is its voxel count.
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move |n: u64| {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 33) % n
        };
        for case in 0..1500 {
            let grid = 2 + next(3);
            let mut mesh = TriMesh::default();
            let mut cells = std::collections::HashSet::new();
            for _ in 0..2 + next(4) {
                let lo: [u64; 3] = std::array::from_fn(|_| next(grid));
                let hi: [u64; 3] =
                    std::array::from_fn(|k| lo[k] + 1 + next(grid - lo[k]));
                for x in lo[0]..hi[0] {
                    for y in lo[1]..hi[1] {
                        for z in lo[2]..hi[2] {
                            cells.insert((x, y, z));
                        }
                    }
                }
                let part = families::grid_box(
                    lo.map(|c| c as f64),
                    hi.map(|c| c as f64),
                    next(64) as u32,
                );
                mesh = families::translated_union(&mesh, &part, [0.0; 3]);
            }
            let mesh = families::shuffled(&mesh, case);
            let v = match volumes(&mesh).0 {
                SolidVolume::Value(v) => v,
                SolidVolume::Undefined(n) => panic!("case {case}: {n}"),
            };
            let want = cells.len() as f64;
            assert!((v - want).abs() <= 1e-12 * want, "case {case}: {v} against {want}");
        }
    }

    #[test]
    fn doubled_layers_count_once() {
        // A part exported twice: every face doubled, the winding number 2 inside.
        let cube = families::cube();
        let twice = families::translated_union(&cube, &cube, [0.0; 3]);
        let (s, signed) = volumes(&twice);
        assert_eq!((s.value(), signed), (Some(1.0), 2.0));
        // Three copies, one facing the other way: net one.
        let thrice = families::translated_union(&twice, &flipped(&cube), [0.0; 3]);
        assert_eq!(volumes(&thrice).0.value(), Some(1.0));
        // A doubled cube crossed by another cube (the crossings step by 2 on it).
        let other = families::translated_union(&cube, &cube, [0.0; 3]);
        let shifted =
            families::translated_union(&TriMesh::default(), &cube, [0.5, 0.5, 0.5]);
        for mesh in [
            families::translated_union(&other, &shifted, [0.0; 3]),
            families::translated_union(&shifted, &other, [0.0; 3]),
        ] {
            for seed in 0..8 {
                let v = solid(&families::shuffled(&mesh, seed));
                assert!((v - 1.875).abs() <= 1e-12 * 1.875, "seed {seed}: {v}");
            }
        }
        // Doubled and inverted: a cavity twice over inside a box still leaves the
        // box's volume minus nothing more than the cavity once.
        let big = families::grid_box([-1.0, -1.0, -1.0], [2.0, 2.0, 2.0], 0);
        let hole = flipped(&twice);
        let v = solid(&families::translated_union(&big, &hole, [0.0; 3]));
        assert!((v - 26.0).abs() <= 1e-12 * 26.0, "{v}");
    }

    #[test]
    fn open_and_unbalanced_meshes_have_no_solid_volume() {
        for (name, mesh) in families::with_boundary() {
            let (s, _) = volumes(&mesh);
            assert!(s.note().is_some_and(|n| n.contains("open mesh")), "{name}: {s:?}");
        }
        let mut flipped = families::cube();
        flipped.faces[0].swap(1, 2);
        let (s, _) = volumes(&flipped);
        assert!(s.note().is_some_and(|n| n.contains("not defined")), "{s:?}");
    }
}

//! The boundary of the solid as a mesh (`--export-solid`): the surface that separates
//! winding number `w ≤ 0` from `w > 0`, closed and free of self-intersections — the
//! self-union of Zhou, Grinspun, Zorin and Jacobson, "Mesh Arrangements for Solid
//! Geometry" (SIGGRAPH 2016), libigl's `mesh_boolean(V, F, ∅, ∅, UNION)`.
//!
//! [`super::solid_volume`] needs only the area of each face's pieces; a mesh needs the
//! pieces themselves, with the same points where two pieces meet. So the arrangement
//! is built from points named by what makes them (`Key`): a vertex of the mesh, the
//! crossing of an edge with a face, or the crossing of three faces. Every face that
//! computes a point computes it from its name, so the faces on the two sides of an
//! intersection curve, or of a mesh edge cut by one, split it at the same points.
//!
//! 1. Every intersecting pair `(f, g)` of faces that count gives the segment `f ∩ g`.
//!    Its ends are decided exactly: an edge of one face crosses the other triangle
//!    ([`crate::predicates::orient3d`] signs only), or the faces share a vertex.
//! 2. Two segments on a face `f` that cross meet at a point of three faces; whether
//!    they cross is decided once, on the face of least index of the three, by exact
//!    orientations of the segments' (constructed) ends in that face's projection, and
//!    then splits all three segments.
//! 3. Each face that others cross is triangulated with its edges and segments as
//!    constraints (spade's constrained Delaunay triangulation, exact `robust`
//!    predicates on the projected points). The winding number in front of each
//!    triangle is the face's label ([`super::Labels`]) plus one for every segment
//!    crossed from the front of its other face to the back (as in [`super::sweep`]);
//!    triangles with `w = 0` in front (and so `w = 1` behind) are kept.
//! 4. Faces no other face crosses are kept whole when their label is 0.
//!
//! What [`solid_mesh`] does not handle, and reports as such instead of guessing:
//! contacts that are not transversal — a vertex, an edge or a face lying exactly on
//! another face, which the volume settles by a symbolic perturbation ([`super::cut`])
//! but a mesh cannot contain (the perturbation's limit puts pieces of zero width in
//! it) — and segments that cross within rounding of their ends. Constructed points are
//! `f64`, so [`checked`] re-checks the result exactly (closed, oriented, no
//! intersecting pair, the same solid volume) and, where the exact construction was
//! refused or failed that check, builds the solid of the mesh with the vertices of its
//! intersecting faces moved by at most 2⁻³⁶ of its size ([`perturbed`]; then 2⁻³⁴, 2⁻³², in three rounds of seeds: every contact
//! becomes transversal, the volume moves by far less than the check's tolerance),
//! checked the same way.

use std::collections::HashMap;

use rayon::prelude::*;
use spade::handles::FixedVertexHandle;
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

use super::{solid_volume, solid_volume_with_labels, Labels, SolidVolume};
use crate::deadline::{Deadline, TimedOut};
use crate::geometry::{cross, dot, normal_and_axis, sub};
use crate::intersect::SelfIntersector;
use crate::mesh::{weld, Connectivity, TriMesh, NONE};
use crate::predicates::{is_degenerate_triangle, orient2d, orient3d, Orientation};

/// Why no solid mesh was built.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NotBuilt(pub String);

/// The name of a point of the arrangement.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
enum Key {
    /// A vertex of the mesh.
    Vertex(u32),
    /// Where the edge `(u, v)`, `u < v`, crosses face `f`.
    EdgeFace(u32, u32, u32),
    /// Where three faces, in increasing order, cross.
    Triple(u32, u32, u32),
}

/// The intersection segment of two faces.
#[derive(Clone, Debug)]
struct Segment {
    faces: [u32; 2],
    ends: [(Key, [f64; 3]); 2],
}

/// The boundary of the region of positive winding number of `mesh` (welded, closed,
/// balanced; with its `connectivity`, every intersecting pair `pairs`, sorted, and the
/// `labels` that [`super::solid_volume_with_labels`] settled), or why it was not
/// built. The result has the mesh's vertices that it uses, then the constructed
/// points; it is not yet checked.
pub fn solid_mesh(
    mesh: &TriMesh,
    connectivity: &Connectivity,
    pairs: &[[u32; 2]],
    labels: &Labels,
    deadline: &Deadline,
) -> Result<Result<TriMesh, NotBuilt>, TimedOut> {
    let nf = mesh.faces.len();
    let degenerate = |what: &str| {
        Ok(Err(NotBuilt(format!(
            "not yet supported: {what} (the solid volume settles it by a symbolic \
             perturbation; a mesh of the limit would have pieces of zero width)"
        ))))
    };

    // 1. Segments, one per crossing pair.
    let segments: Vec<Result<Option<Segment>, ()>> = pairs
        .par_iter()
        .map(|&[f, g]| {
            if !labels.solid[f as usize] || !labels.solid[g as usize] {
                return Ok(None);
            }
            segment(mesh, f, g)
        })
        .collect();
    deadline.check()?;
    if segments.iter().any(|s| s.is_err()) {
        return degenerate("a vertex or an edge lying exactly on another face");
    }
    let segments: Vec<Option<Segment>> =
        segments.into_iter().map(|s| s.expect("errors returned above")).collect();
    // Per face, its segments (CSR over pair indices).
    let mut start = vec![0u32; nf + 1];
    for s in segments.iter().flatten() {
        start[s.faces[0] as usize + 1] += 1;
        start[s.faces[1] as usize + 1] += 1;
    }
    for i in 0..nf {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut on_face = vec![0u32; start[nf] as usize];
    for (i, s) in segments.iter().enumerate() {
        if let Some(s) = s {
            for f in s.faces {
                on_face[fill[f as usize] as usize] = i as u32;
                fill[f as usize] += 1;
            }
        }
    }
    drop(fill);
    let segs_of = |f: usize| &on_face[start[f] as usize..start[f + 1] as usize];
    // A cut face without a segment (all its crossings touching) or a segment on an
    // uncut face: the volume and the mesh disagree on what crosses.
    if (0..nf).any(|f| labels.solid[f] && labels.cut[f] == segs_of(f).is_empty()) {
        return degenerate("a crossing that is not transversal");
    }

    // 2. Points of three faces, decided on the face of least index.
    let crossed: Vec<u32> =
        (0..nf as u32).filter(|&f| !segs_of(f as usize).is_empty()).collect();
    let triples: Vec<Result<Vec<[u32; 3]>, ()>> = crossed
        .par_iter()
        .map(|&f| {
            if deadline.expired() {
                return Ok(Vec::new());
            }
            triples_on(mesh, f, segs_of(f as usize), &segments)
        })
        .collect();
    deadline.check()?;
    let mut splits: Vec<Vec<(Key, [f64; 3])>> = vec![Vec::new(); segments.len()];
    let pair_index = |a: u32, b: u32| pairs.binary_search(&[a.min(b), a.max(b)]).ok();
    for t in triples {
        let Ok(t) = t else {
            return degenerate("segments crossing within rounding of their ends");
        };
        for [f, g, h] in t {
            let at = triple_point(mesh, f, g, h);
            let key = Key::Triple(f, g, h);
            for (a, b) in [(f, g), (f, h), (g, h)] {
                match pair_index(a, b).filter(|&i| segments[i].is_some()) {
                    Some(i) => splits[i].push((key, at)),
                    None => {
                        return Ok(Err(NotBuilt(
                            "three faces cross at a point where two of them, by the \
                             exact test, do not (rounding of the constructed ends)"
                                .to_string(),
                        )))
                    }
                }
            }
        }
    }

    // 3. The kept triangles of every crossed face, as keys.
    let pieces: Vec<Result<Vec<[Key; 3]>, String>> = crossed
        .par_iter()
        .map(|&f| {
            if deadline.expired() {
                return Ok(Vec::new());
            }
            face_pieces(
                mesh,
                f,
                labels.label[f as usize],
                &labels.weight,
                segs_of(f as usize),
                &segments,
                &splits,
            )
        })
        .collect();
    deadline.check()?;

    // 4. Whole faces; zero-area faces where the surface around them is kept.
    let keep_whole = |f: usize| {
        labels.solid[f]
            && !labels.cut[f]
            && super::counts(labels.label[f], labels.weight[f])
    };
    let repeated = |f: usize| {
        let t = mesh.faces[f];
        t[0] == t[1] || t[1] == t[2] || t[2] == t[0]
    };
    let keep_flat = |f: usize| {
        if labels.solid[f] || repeated(f) {
            return false;
        }
        let [a, b, c] = mesh.triangle(f);
        if !is_degenerate_triangle(&a, &b, &c) {
            // A copy cancelled by, or repeating, another face.
            return false;
        }
        connectivity.face_edges[f].iter().any(|&e| {
            e != NONE
                && connectivity.edge_sides[connectivity.edge_sides_start[e as usize]
                    as usize
                    ..connectivity.edge_sides_start[e as usize + 1] as usize]
                    .iter()
                    .any(|&side| {
                        let g = (side / 3) as usize;
                        g != f && keep_whole(g)
                    })
        })
    };

    let mut faces: Vec<[Key; 3]> = Vec::new();
    let mut piece_iter = crossed.iter().zip(pieces);
    let mut next_piece = piece_iter.next();
    for f in 0..nf {
        if let Some((&g, _)) = &next_piece {
            if g as usize == f {
                let (_, p) = next_piece.take().expect("matched");
                match p {
                    Ok(p) => faces.extend(p),
                    Err(why) => return Ok(Err(NotBuilt(why))),
                }
                next_piece = piece_iter.next();
                continue;
            }
        }
        if keep_whole(f) || keep_flat(f) {
            faces.push(mesh.faces[f].map(Key::Vertex));
        }
    }

    // Number the points: the mesh's vertices in their order, then the constructed
    // points in the order of their names (the same for any thread count).
    let mut vertex_index = vec![NONE; mesh.positions.len()];
    let mut needed: Vec<Key> = Vec::new();
    for k in faces.iter().flatten() {
        match *k {
            Key::Vertex(v) => vertex_index[v as usize] = 0,
            other => needed.push(other),
        }
    }
    let mut positions = Vec::new();
    for (v, slot) in vertex_index.iter_mut().enumerate() {
        if *slot != NONE {
            *slot = positions.len() as u32;
            positions.push(mesh.positions[v]);
        }
    }
    needed.sort_unstable();
    needed.dedup();
    let mut at: HashMap<Key, [f64; 3]> = HashMap::with_capacity(needed.len());
    for s in segments.iter().flatten() {
        at.extend(s.ends.iter().copied());
    }
    for s in &splits {
        at.extend(s.iter().copied());
    }
    let mut index: HashMap<Key, u32> = HashMap::with_capacity(needed.len());
    for k in needed {
        index.insert(k, positions.len() as u32);
        positions.push(at[&k]);
    }
    let faces = faces
        .iter()
        .map(|t| {
            t.map(|k| match k {
                Key::Vertex(v) => vertex_index[v as usize],
                other => index[&other],
            })
        })
        .collect();
    Ok(Ok(TriMesh::new(positions, faces)))
}

/// The segment `f ∩ g` of two faces of non-zero area, `None` when they do not cross
/// (they meet only at shared vertices or a shared edge); `Err` for a contact that is
/// not transversal (some orientation sign is zero where it decides).
fn segment(mesh: &TriMesh, f: u32, g: u32) -> Result<Option<Segment>, ()> {
    let (tf, tg) = (mesh.faces[f as usize], mesh.faces[g as usize]);
    let shared: Vec<u32> = tf.iter().copied().filter(|v| tg.contains(v)).collect();
    if shared.len() >= 2 {
        // Two faces on one edge meet along it, unless they are coplanar and folded
        // onto each other (a contact of zero width).
        let pg = mesh.triangle(g as usize);
        let other = tf.iter().find(|v| !tg.contains(v)).copied();
        return match other {
            Some(v) => {
                let x = mesh.positions[v as usize];
                if orient3d(&pg[0], &pg[1], &pg[2], &x) == Orientation::Zero {
                    Err(())
                } else {
                    Ok(None)
                }
            }
            None => Ok(None),
        };
    }
    let mut ends: Vec<(Key, [f64; 3])> = Vec::with_capacity(2);
    if let Some(&v) = shared.first() {
        ends.push((Key::Vertex(v), mesh.positions[v as usize]));
    }
    for (a, b) in [(f, g), (g, f)] {
        let (ta, pb) = (mesh.faces[a as usize], mesh.triangle(b as usize));
        let tb = mesh.faces[b as usize];
        for i in 0..3 {
            let (u, v) = (ta[i], ta[(i + 1) % 3]);
            if shared.contains(&u) || shared.contains(&v) {
                // An edge from the shared vertex meets the other face's plane there
                // only (else it lies in it: a zero sign below, or no crossing).
                if tb.contains(&u) && tb.contains(&v) {
                    continue;
                }
                let w = if shared.contains(&u) { v } else { u };
                if orient3d(&pb[0], &pb[1], &pb[2], &mesh.positions[w as usize])
                    == Orientation::Zero
                {
                    return Err(());
                }
                continue;
            }
            if edge_crosses(mesh, u, v, &pb)? {
                let (u, v) = (u.min(v), u.max(v));
                ends.push((Key::EdgeFace(u, v, b), edge_face_point(mesh, u, v, &pb)));
            }
        }
    }
    match ends.len() {
        0 => Ok(None),
        2 => {
            let mut faces = [f, g];
            faces.sort_unstable();
            Ok(Some(Segment { faces, ends: [ends[0], ends[1]] }))
        }
        _ => Err(()),
    }
}

/// Whether the edge `(u, v)` crosses the triangle `t` through its interior, exactly;
/// `Err` when a sign that decides it is zero.
fn edge_crosses(mesh: &TriMesh, u: u32, v: u32, t: &[[f64; 3]; 3]) -> Result<bool, ()> {
    let (a, b) = (&mesh.positions[u as usize], &mesh.positions[v as usize]);
    let (da, db) = (orient3d(&t[0], &t[1], &t[2], a), orient3d(&t[0], &t[1], &t[2], b));
    if da == Orientation::Zero || db == Orientation::Zero {
        return Err(());
    }
    if da == db {
        return Ok(false);
    }
    let s = [
        orient3d(a, b, &t[0], &t[1]),
        orient3d(a, b, &t[1], &t[2]),
        orient3d(a, b, &t[2], &t[0]),
    ];
    if s.contains(&Orientation::Zero) {
        // The edge's line meets the triangle's boundary line: on the boundary itself
        // when the other signs agree (a contact of zero width), else outside.
        let mut nonzero = s.iter().filter(|&&x| x != Orientation::Zero);
        let first = nonzero.next();
        return if nonzero.all(|x| Some(x) == first) { Err(()) } else { Ok(false) };
    }
    Ok(s[0] == s[1] && s[1] == s[2])
}

/// Where the edge `(u, v)`, `u < v`, crosses the plane of triangle `t`: from its name
/// alone, so every face that needs it builds the same point.
fn edge_face_point(mesh: &TriMesh, u: u32, v: u32, t: &[[f64; 3]; 3]) -> [f64; 3] {
    let (a, b) = (mesh.positions[u as usize], mesh.positions[v as usize]);
    let n = cross(&sub(&t[1], &t[0]), &sub(&t[2], &t[0]));
    let (da, db) = (dot(&sub(&a, &t[0]), &n), dot(&sub(&b, &t[0]), &n));
    let r = da / (da - db);
    let r = if r.is_finite() { r.clamp(0.0, 1.0) } else { 0.5 };
    std::array::from_fn(|k| a[k] + r * (b[k] - a[k]))
}

/// The point common to the planes of faces `f < g < h`, relative to `f`'s first
/// corner (Cramer's rule), from the names alone.
fn triple_point(mesh: &TriMesh, f: u32, g: u32, h: u32) -> [f64; 3] {
    let o = mesh.triangle(f as usize)[0];
    let plane = |x: u32| {
        let t = mesh.triangle(x as usize);
        let n = cross(&sub(&t[1], &t[0]), &sub(&t[2], &t[0]));
        (n, dot(&n, &sub(&t[0], &o)))
    };
    let ((n1, d1), (n2, d2), (n3, d3)) = (plane(f), plane(g), plane(h));
    let (c23, c31, c12) = (cross(&n2, &n3), cross(&n3, &n1), cross(&n1, &n2));
    let det = dot(&n1, &c23);
    std::array::from_fn(|k| o[k] + (d1 * c23[k] + d2 * c31[k] + d3 * c12[k]) / det)
}

/// The projection of a face's plane onto the coordinate plane its normal is closest
/// to, scaled by a power of two so that the face's coordinates are about 1 (spade takes
/// magnitudes between 2⁻¹⁴² and 2²⁰¹; a power of two changes no orientation sign), and
/// whether that keeps the face's corners counter-clockwise.
#[derive(Clone, Copy)]
struct Projection {
    drop: usize,
    scale: f64,
    ccw: bool,
}

impl Projection {
    fn of(t: &[[f64; 3]; 3]) -> Projection {
        let drop = normal_and_axis(t).1;
        let big = t.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
        let scale = if big > 0.0 && big.is_finite() {
            let e = (big.log2().floor() as i32).clamp(-1000, 1000);
            f64::from_bits(((1023 - e) as u64) << 52)
        } else {
            1.0
        };
        let mut p = Projection { drop, scale, ccw: true };
        let (a, b, c) = (p.at(&t[0]), p.at(&t[1]), p.at(&t[2]));
        p.ccw = orient2d(&a, &b, &c) == Orientation::Positive;
        p
    }

    #[inline]
    fn at(&self, x: &[f64; 3]) -> [f64; 2] {
        let s = self.scale;
        match self.drop {
            0 => [s * x[1], s * x[2]],
            1 => [s * x[2], s * x[0]],
            _ => [s * x[0], s * x[1]],
        }
    }
}

/// The triples `[f, g, h]`, `f < g < h`, of face `f` (the least index) and two of its
/// segments, to faces `g` and `h`, that cross in `f`; `Err` when two of them touch
/// without sharing an end.
fn triples_on(
    mesh: &TriMesh,
    f: u32,
    segs: &[u32],
    segments: &[Option<Segment>],
) -> Result<Vec<[u32; 3]>, ()> {
    let proj = Projection::of(&mesh.triangle(f as usize));
    let other = |s: &Segment| if s.faces[0] == f { s.faces[1] } else { s.faces[0] };
    let seg = |i: u32| segments[i as usize].as_ref().expect("listed segments exist");
    let later: Vec<&Segment> =
        segs.iter().map(|&i| seg(i)).filter(|s| other(s) > f).collect();
    let mut out = Vec::new();
    for (i, s) in later.iter().enumerate() {
        let (p, q) = (proj.at(&s.ends[0].1), proj.at(&s.ends[1].1));
        for t in &later[i + 1..] {
            if s.ends.iter().any(|e| t.ends.iter().any(|x| x.0 == e.0)) {
                continue;
            }
            let (r, w) = (proj.at(&t.ends[0].1), proj.at(&t.ends[1].1));
            let o = [
                orient2d(&p, &q, &r),
                orient2d(&p, &q, &w),
                orient2d(&r, &w, &p),
                orient2d(&r, &w, &q),
            ];
            if o.contains(&Orientation::Zero) {
                // Touching in the projection: only an error when the segments could
                // meet (each pair of signs not strictly on one side).
                let apart =
                    |x: Orientation, y: Orientation| x == y && x != Orientation::Zero;
                if apart(o[0], o[1]) || apart(o[2], o[3]) {
                    continue;
                }
                return Err(());
            }
            if o[0] != o[1] && o[2] != o[3] {
                let mut k = [f, other(s), other(t)];
                k.sort_unstable();
                out.push(k);
            }
        }
    }
    Ok(out)
}

/// What a constraint edge of a face's triangulation is.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Edge {
    /// A piece of the face's own boundary.
    Boundary,
    /// A piece of the segment with this index into the face's segment list.
    Segment(usize),
}

/// The triangles of face `f` (label `label`) in front of which the winding number is
/// 0, in `f`'s orientation, or why they could not be found.
fn face_pieces(
    mesh: &TriMesh,
    f: u32,
    label: i64,
    weight: &[i64],
    segs: &[u32],
    segments: &[Option<Segment>],
    splits: &[Vec<(Key, [f64; 3])>],
) -> Result<Vec<[Key; 3]>, String> {
    let rounding = || {
        "points constructed within rounding of each other or of a segment (a contact \
         too close to call in f64)"
            .to_string()
    };
    let tf = mesh.faces[f as usize];
    let pf = mesh.triangle(f as usize);
    let proj = Projection::of(&pf);
    let mut cdt: ConstrainedDelaunayTriangulation<Point2<f64>> =
        ConstrainedDelaunayTriangulation::new();
    let mut keys: Vec<Key> = Vec::new();
    let mut handle: HashMap<Key, FixedVertexHandle> = HashMap::new();
    let mut add = |cdt: &mut ConstrainedDelaunayTriangulation<Point2<f64>>,
                   k: Key,
                   x: &[f64; 3]|
     -> Result<FixedVertexHandle, String> {
        if let Some(&h) = handle.get(&k) {
            return Ok(h);
        }
        let p = proj.at(x);
        let before = cdt.num_vertices();
        let h = cdt.insert(Point2::new(p[0], p[1])).map_err(|_| rounding())?;
        if cdt.num_vertices() != before + 1 {
            return Err(rounding());
        }
        handle.insert(k, h);
        keys.push(k);
        Ok(h)
    };
    let corners: Vec<FixedVertexHandle> = (0..3)
        .map(|i| add(&mut cdt, Key::Vertex(tf[i]), &pf[i]))
        .collect::<Result<_, _>>()?;
    // Points on each of f's edges, and the chains of every segment.
    let mut on_edge: [Vec<(f64, FixedVertexHandle)>; 3] = Default::default();
    let mut chains: Vec<Vec<FixedVertexHandle>> = Vec::with_capacity(segs.len());
    for &i in segs {
        let s = segments[i as usize].as_ref().expect("listed segments exist");
        let (a, b) = (s.ends[0].1, s.ends[1].1);
        let d = sub(&b, &a);
        let mut chain: Vec<(f64, Key, [f64; 3])> =
            vec![(0.0, s.ends[0].0, a), (1.0, s.ends[1].0, b)];
        for &(k, x) in &splits[i as usize] {
            chain.push((dot(&sub(&x, &a), &d) / dot(&d, &d), k, x));
        }
        chain.sort_by(|x, y| x.0.total_cmp(&y.0));
        let mut handles = Vec::with_capacity(chain.len());
        for &(_, k, x) in &chain {
            let h = add(&mut cdt, k, &x)?;
            if let Key::EdgeFace(u, v, _) = k {
                for e in 0..3 {
                    let (p, q) = (tf[e], tf[(e + 1) % 3]);
                    if (p.min(q), p.max(q)) == (u, v) {
                        let t = dot(&sub(&x, &pf[e]), &sub(&pf[(e + 1) % 3], &pf[e]));
                        if !on_edge[e].iter().any(|&(_, g)| g == h) {
                            on_edge[e].push((t, h));
                        }
                    }
                }
            }
            handles.push(h);
        }
        chains.push(handles);
    }
    let mut kind: HashMap<(usize, usize), Edge> = HashMap::new();
    let mut constrain = |cdt: &mut ConstrainedDelaunayTriangulation<Point2<f64>>,
                         a: FixedVertexHandle,
                         b: FixedVertexHandle,
                         what: Edge|
     -> Result<(), String> {
        if a == b {
            return Err(rounding());
        }
        let key = (a.index().min(b.index()), a.index().max(b.index()));
        if kind.contains_key(&key) {
            return Err(rounding());
        }
        let made = cdt.try_add_constraint(a, b);
        if made.len() != 1 {
            return Err(rounding());
        }
        kind.insert(key, what);
        Ok(())
    };
    for e in 0..3 {
        on_edge[e].sort_by(|x, y| x.0.total_cmp(&y.0));
        let mut chain = vec![corners[e]];
        chain.extend(on_edge[e].iter().map(|&(_, h)| h));
        chain.push(corners[(e + 1) % 3]);
        for w in chain.windows(2) {
            constrain(&mut cdt, w[0], w[1], Edge::Boundary)?;
        }
    }
    // Which side of each segment is its other face's front: the corner of f farthest
    // from that face's plane has an exact side, and the segment's line a side of it.
    let mut left_is_front = Vec::with_capacity(segs.len());
    let mut steps = Vec::with_capacity(segs.len());
    for (j, &i) in segs.iter().enumerate() {
        let s = segments[i as usize].as_ref().expect("listed segments exist");
        let g = if s.faces[0] == f { s.faces[1] } else { s.faces[0] };
        steps.push(weight[g as usize]);
        let pg = mesh.triangle(g as usize);
        let ng = cross(&sub(&pg[1], &pg[0]), &sub(&pg[2], &pg[0]));
        let far = (0..3)
            .max_by(|&a, &b| {
                let d = |c: usize| dot(&sub(&pf[c], &pg[0]), &ng).abs();
                d(a).total_cmp(&d(b))
            })
            .expect("three corners");
        let front = orient3d(&pg[0], &pg[1], &pg[2], &pf[far]);
        let (p, q) = (proj.at(&s.ends[0].1), proj.at(&s.ends[1].1));
        let left = orient2d(&p, &q, &proj.at(&pf[far]));
        if front == Orientation::Zero || left == Orientation::Zero {
            return Err(rounding());
        }
        left_is_front
            .push((left == Orientation::Positive) == (front == Orientation::Positive));
        for w in chains[j].windows(2) {
            constrain(&mut cdt, w[0], w[1], Edge::Segment(j))?;
        }
    }

    // Flood the face from the triangle at corner f0 beside the edge f0 f1, where the
    // winding number in front is the label.
    let first = on_edge[0].first().map_or(corners[1], |&(_, h)| h);
    let edge = cdt.get_edge_from_neighbors(corners[0], first).ok_or_else(rounding)?;
    let inside = if proj.ccw { edge.face() } else { edge.rev().face() };
    let Some(start) = inside.as_inner() else {
        return Err(rounding());
    };
    let mut w: Vec<Option<i64>> = vec![None; cdt.num_all_faces()];
    w[start.fix().index()] = Some(label);
    let mut stack = vec![start.fix()];
    let seg_ends: Vec<([f64; 2], [f64; 2])> = segs
        .iter()
        .map(|&i| {
            let s = segments[i as usize].as_ref().expect("listed segments exist");
            (proj.at(&s.ends[0].1), proj.at(&s.ends[1].1))
        })
        .collect();
    while let Some(t) = stack.pop() {
        let here = w[t.index()].expect("set before pushed");
        for e in cdt.face(t).adjacent_edges() {
            let Some(across) = e.rev().face().as_inner() else {
                continue;
            };
            let (a, b) = (e.from().fix().index(), e.to().fix().index());
            let step = match kind.get(&(a.min(b), a.max(b))) {
                Some(Edge::Boundary) => continue,
                None => 0,
                Some(&Edge::Segment(j)) => {
                    // `t` is left of a → b; a → b runs along the segment or against it.
                    let (p, q) = seg_ends[j];
                    let (pa, pb) = (e.from().position(), e.to().position());
                    let along = (pb.x - pa.x) * (q[0] - p[0])
                        + (pb.y - pa.y) * (q[1] - p[1])
                        > 0.0;
                    // Crossing from the other face's front to its back raises w by one
                    // (by two across a doubled layer).
                    if along == left_is_front[j] {
                        steps[j]
                    } else {
                        -steps[j]
                    }
                }
            };
            let there = here + step;
            match w[across.fix().index()] {
                None => {
                    w[across.fix().index()] = Some(there);
                    stack.push(across.fix());
                }
                Some(x) if x != there => {
                    return Err(
                        "the winding numbers of a face's pieces disagree (rounding \
                                of the constructed points)"
                            .to_string(),
                    );
                }
                Some(_) => {}
            }
        }
    }
    let mut out = Vec::new();
    for t in cdt.inner_faces() {
        if !w[t.fix().index()].is_some_and(|w| super::counts(w, weight[f as usize])) {
            continue;
        }
        let [a, b, c] = t.vertices().map(|v| keys[v.fix().index()]);
        out.push(if proj.ccw { [a, b, c] } else { [a, c, b] });
    }
    Ok(out)
}

/// A solid mesh that meshfix's own exact check accepted.
#[derive(Clone, Debug)]
pub struct Checked {
    /// The mesh, welded.
    pub mesh: TriMesh,
    /// Its solid volume (its signed volume: it is closed and embedded).
    pub solid_volume: f64,
    /// 0, or how far (at most, per coordinate) vertices were moved ([`perturbed`]).
    pub moved_by: f64,
}

/// How far the solid mesh's own solid volume may be from the input's, relative: the
/// constructed points are `f64`, so the two differ by rounding (1e-14 or so), or by
/// the effect of [`perturbed`] (1e-11 or so); a difference beyond this means a piece
/// is missing or doubled.
pub const SOLID_TOLERANCE: f64 = 1e-9;

/// [`solid_mesh`] of `mesh` (welded, closed, balanced; its `connectivity`, every
/// intersecting pair `pairs`, the `labels` settled with its solid volume `want`),
/// welded, once meshfix's own exact check finds it closed and balanced (every edge
/// traversed as often each way), without an intersecting pair, and of solid volume `want` to
/// [`SOLID_TOLERANCE`]; else why not.
///
/// The exact construction handles transversal contacts only. Where a contact lies
/// exactly in a plane (a vertex or an edge on another face, coplanar overlapping
/// faces: CAD parts, symmetric models) or within rounding of one, the vertices of the
/// intersecting faces are moved by at most 2⁻³⁶ of the mesh's size (failing that,
/// 2⁻³⁴, then 2⁻³², then twice more from other seeds: [`MOVES`]), which makes every
/// contact transversal, and the solid of that mesh is built instead: its volume
/// differs from the input's by far less than the check's 1e-9 tolerance, and it is
/// checked exactly like the first.
pub fn checked(
    mesh: &TriMesh,
    connectivity: &Connectivity,
    pairs: &[[u32; 2]],
    labels: &Labels,
    want: f64,
    deadline: &Deadline,
) -> Result<Result<Checked, NotBuilt>, TimedOut> {
    let first = match solid_mesh(mesh, connectivity, pairs, labels, deadline)? {
        Ok(built) => match verified(&built, want, deadline)? {
            Ok((mesh, solid_volume)) => {
                return Ok(Ok(Checked { mesh, solid_volume, moved_by: 0.0 }))
            }
            Err(why) => why,
        },
        Err(why) => why.0,
    };
    // Moves of growing size, each from another seed: a move can itself leave two
    // constructed points within rounding (nearly coplanar faces cross at tiny angles).
    let mut last = String::new();
    for (attempt, exponent) in MOVES.into_iter().enumerate() {
        let (moved, moved_by) = perturbed(mesh, pairs, exponent, attempt as u64);
        match moved_solid(&moved, connectivity, want, deadline)? {
            Ok((mesh, solid_volume)) => {
                return Ok(Ok(Checked { mesh, solid_volume, moved_by }));
            }
            Err(why) => last = why,
        }
    }
    Ok(Err(NotBuilt(format!("{first}; with the vertices moved: {last}"))))
}

/// The checked solid mesh of `moved` (the mesh with moved vertices, so its own pairs
/// and labels), against the input's solid volume `want`; else why not.
fn moved_solid(
    moved: &TriMesh,
    connectivity: &Connectivity,
    want: f64,
    deadline: &Deadline,
) -> Result<Result<(TriMesh, f64), String>, TimedOut> {
    let si = SelfIntersector::with_connectivity(moved, connectivity);
    let Some(p) = si.all_pairs_capped(moved, deadline, MOVED_PAIRS)? else {
        return Ok(Err(format!("more than {MOVED_PAIRS} intersecting pairs")));
    };
    let (_, labels) =
        solid_volume_with_labels(moved, connectivity, si.bvh(), &p, true, deadline)?;
    let Some(labels) = labels else {
        return Ok(Err("no solid volume".to_string()));
    };
    let built = match solid_mesh(moved, connectivity, &p, &labels, deadline)? {
        Ok(b) => b,
        Err(why) => return Ok(Err(why.0)),
    };
    verified(&built, want, deadline)
}

/// The sizes of the moves [`checked`] tries, as powers of two of the mesh's size, in
/// order, each from a seed of its own: three rounds of 2⁻³⁶, 2⁻³⁴, 2⁻³². Where a move
/// leaves a contact within rounding it is mostly the luck of its directions, which
/// another seed changes: of 300 generated assemblies of 2–4 integer boxes with exact
/// contacts, 291 were written with one round and 297 with three (of 300 more, of 2–5
/// boxes at four scales, 295 and 297). Each of the 6 still refused has a vertex that
/// two parts share (so does half of the written ones): a move of that vertex moves
/// both parts.
pub const MOVES: [i32; 9] = [-36, -34, -32, -36, -34, -32, -36, -34, -32];

/// The most intersecting pairs of the moved mesh ([`perturbed`]) kept in memory.
const MOVED_PAIRS: usize = 2_000_000;

/// `built` welded and its solid volume, when meshfix's own exact check finds it
/// closed and balanced (non-manifold edges allowed), free of intersecting pairs, and of solid
/// volume `want` (to [`SOLID_TOLERANCE`]); else why not.
fn verified(
    built: &TriMesh,
    want: f64,
    deadline: &Deadline,
) -> Result<Result<(TriMesh, f64), String>, TimedOut> {
    // Constructed points that round onto one another become one vertex.
    let out = weld(built).mesh;
    let c = Connectivity::new(&out);
    let topo = &c.topology;
    // Non-manifold edges are allowed: parts that touch along an edge keep it in their
    // union (four faces, two each way), as in libigl's self-union.
    if topo.boundary_edges > 0 || !topo.balanced {
        return Ok(Err(format!(
            "the construction is not closed ({} boundary edges{}): rounding of the \
             constructed points",
            topo.boundary_edges,
            if topo.balanced { "" } else { ", unbalanced edges" }
        )));
    }
    let si = SelfIntersector::with_connectivity(&out, &c);
    let found = si.all_pairs(&out, deadline)?;
    if !found.is_empty() {
        return Ok(Err(format!(
            "{} pairs of its faces intersect (rounding of the constructed points)",
            found.len()
        )));
    }
    let got = solid_volume(&out, &c, si.bvh(), &found, deadline)?;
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
/// (deterministic: a hash of the vertex index and `seed`) of at most `2^exponent` of
/// the bounding box's largest extent per coordinate, and that bound ([`checked`] tries
/// 2⁻³⁶, 2⁻³⁴ and 2⁻³², three times: [`MOVES`]). Contacts that lay exactly in a plane
/// become transversal; the rest of the mesh keeps its coordinates.
pub fn perturbed(
    mesh: &TriMesh,
    pairs: &[[u32; 2]],
    exponent: i32,
    seed: u64,
) -> (TriMesh, f64) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in &mesh.positions {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let size = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
    let step = size * f64::from(exponent).exp2();
    let mut touched = vec![false; mesh.positions.len()];
    for &[f, g] in pairs {
        for v in mesh.faces[f as usize].iter().chain(&mesh.faces[g as usize]) {
            touched[*v as usize] = true;
        }
    }
    let mut m = mesh.clone();
    for (v, p) in m.positions.iter_mut().enumerate().filter(|(v, _)| touched[*v]) {
        let mut s = (v as u64 ^ seed << 40).wrapping_mul(0x9E37_79B9_7F4A_7C15)
            ^ 0xD1B5_4A32_D192_ED03;
        for x in p.iter_mut() {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let u = (s >> 11) as f64 / (1u64 << 53) as f64;
            *x += step * (2.0 * u - 1.0);
        }
    }
    (m, step)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::families;

    /// `mesh` welded, its connectivity, pairs, labels and solid volume.
    fn prepared(mesh: &TriMesh) -> (TriMesh, Connectivity, Vec<[u32; 2]>, Labels, f64) {
        let m = weld(mesh).mesh;
        let c = Connectivity::new(&m);
        let si = SelfIntersector::with_connectivity(&m, &c);
        let none = Deadline::none();
        let pairs = si.all_pairs(&m, &none).unwrap();
        let (v, labels) =
            solid_volume_with_labels(&m, &c, si.bvh(), &pairs, true, &none).unwrap();
        let v = v.value().expect("a solid volume");
        (m, c, pairs, labels.unwrap(), v)
    }

    /// The solid mesh of `mesh` (welded first) and the input's solid volume.
    fn build(mesh: &TriMesh) -> (Result<TriMesh, NotBuilt>, f64) {
        let (m, c, pairs, labels, v) = prepared(mesh);
        (solid_mesh(&m, &c, &pairs, &labels, &Deadline::none()).unwrap(), v)
    }

    /// [`checked`] of `mesh` (welded first).
    fn check_built(mesh: &TriMesh) -> (Checked, f64) {
        let (m, c, pairs, labels, v) = prepared(mesh);
        let out = checked(&m, &c, &pairs, &labels, v, &Deadline::none()).unwrap();
        (out.unwrap_or_else(|e| panic!("{e:?}")), v)
    }

    /// Pairs, boundary edges, balance and solid volume of `mesh`.
    fn recheck(mesh: &TriMesh) -> (usize, usize, bool, f64) {
        let m = weld(mesh).mesh;
        let c = Connectivity::new(&m);
        let si = SelfIntersector::with_connectivity(&m, &c);
        let none = Deadline::none();
        let pairs = si.all_pairs(&m, &none).unwrap();
        let v = match solid_volume(&m, &c, si.bvh(), &pairs, &none).unwrap() {
            SolidVolume::Value(v) => v,
            SolidVolume::Undefined(_) => f64::NAN,
        };
        (pairs.len(), c.topology.boundary_edges, c.topology.balanced, v)
    }

    /// `mesh` rotated about a generic axis and moved by `t`: no vertex, edge or face
    /// of it lies exactly on one of another copy (the symmetric families do).
    fn moved(mesh: &TriMesh, scale: f64, t: [f64; 3]) -> TriMesh {
        let (a, b) = (0.7f64, 0.3f64);
        let (ca, sa, cb, sb) = (a.cos(), a.sin(), b.cos(), b.sin());
        let positions = mesh
            .positions
            .iter()
            .map(|p| {
                let q = [ca * p[0] - sa * p[1], sa * p[0] + ca * p[1], p[2]];
                let r = [q[0], cb * q[1] - sb * q[2], sb * q[1] + cb * q[2]];
                std::array::from_fn(|k| scale * r[k] + t[k])
            })
            .collect();
        TriMesh::new(positions, mesh.faces.clone())
    }

    fn flipped(mesh: &TriMesh) -> TriMesh {
        let mut m = mesh.clone();
        for f in &mut m.faces {
            f.swap(1, 2);
        }
        m
    }

    /// Builds the solid mesh of `mesh` and requires it closed, embedded and of the
    /// input's solid volume; returns it.
    fn built(name: &str, mesh: &TriMesh) -> TriMesh {
        let (out, v) = build(mesh);
        let out = out.unwrap_or_else(|e| panic!("{name}: {e:?}"));
        let (pairs, boundary, balanced, w) = recheck(&out);
        assert_eq!((pairs, boundary, balanced), (0, 0, true), "{name}");
        assert!((w - v).abs() <= 1e-12 * v.abs(), "{name}: {w} vs {v}");
        out
    }

    #[test]
    fn doubled_layers_are_built_once() {
        // A sphere exported twice (every face doubled) and crossed by a third sphere:
        // the crossings step by 2 on the doubled faces, and each is written once.
        let a = families::icosphere(2);
        let twice = families::translated_union(&a, &a, [0.0; 3]);
        let out = built("a doubled sphere", &twice);
        assert_eq!(out.faces.len(), a.faces.len());
        let crossed = families::translated_union(
            &twice,
            &moved(&a, 0.9, [0.71, 0.13, 0.29]),
            [0.0; 3],
        );
        built("a doubled sphere crossed", &crossed);
    }

    #[test]
    fn unions_of_crossing_spheres_are_closed_and_embedded() {
        let a = families::icosphere(2);
        let b = families::icosphere(3);
        // Overlapping: a lens-shaped overlap and one intersection loop.
        let two =
            families::translated_union(&a, &moved(&a, 1.0, [0.61, 0.23, 0.17]), [0.0; 3]);
        let out = built("two spheres", &two);
        assert!(out.faces.len() < two.faces.len() + 200, "{}", out.faces.len());
        // About one centre: many small loops, and triple points.
        let both = families::translated_union(
            &b,
            &moved(&b, 1.0, [0.013, -0.007, 0.011]),
            [0.0; 3],
        );
        built("concentric spheres", &both);
        // Three spheres: curves of three surfaces meet.
        let three =
            families::translated_union(&two, &moved(&a, 0.8, [0.3, 0.7, -0.2]), [0.0; 3]);
        built("three spheres", &three);
        // A sphere poked through itself (one component, a pocket of w = −1).
        let mut poked = families::icosphere(3);
        for p in &mut poked.positions {
            if p[1] > 0.97 {
                p[1] = -1.3 - (p[1] - 0.97) * 5.0;
            }
        }
        let poked = moved(&poked, 1.0, [0.0; 3]);
        // Two of its edges cross within rounding: the exact construction refuses,
        // and the moved mesh's is checked.
        let (exact, _) = build(&poked);
        assert!(exact.is_err(), "the poked sphere's near contact");
        let (c, v) = check_built(&poked);
        assert!(c.moved_by > 0.0 && c.moved_by < 1e-10, "{}", c.moved_by);
        let (pairs, boundary, balanced, w) = recheck(&c.mesh);
        assert_eq!((pairs, boundary, balanced), (0, 0, true));
        assert!((w - v).abs() <= SOLID_TOLERANCE * v, "{w} vs {v}");
    }

    #[test]
    fn contacts_in_a_plane_are_built_from_the_moved_mesh() {
        // Boxes whose edges meet face diagonals, share a corner, overlap in common
        // planes: the union volumes are exact numbers.
        let unit = families::cube();
        let boxed = |lo: [f64; 3], size: f64| moved_box(&unit, lo, size);
        for (name, mesh, want) in [
            ("interpenetrating cubes", families::interpenetrating_cubes(), 1.875),
            (
                "coplanar overlap",
                families::translated_union(
                    &boxed([0.0; 3], 2.0),
                    &boxed([1.0, 0.0, 0.0], 2.0),
                    [0.0; 3],
                ),
                12.0,
            ),
            (
                "shared corner",
                families::translated_union(
                    &boxed([0.0; 3], 2.0),
                    &boxed([0.0; 3], 1.0),
                    [0.0; 3],
                ),
                8.0,
            ),
        ] {
            let (c, v) = check_built(&mesh);
            assert!((v - want).abs() <= 1e-12 * want, "{name}: input {v}");
            assert!(c.moved_by > 0.0, "{name}: exact contacts need the move");
            let (pairs, boundary, balanced, w) = recheck(&c.mesh);
            assert_eq!((pairs, boundary, balanced), (0, 0, true), "{name}");
            assert!((w - want).abs() <= SOLID_TOLERANCE * want, "{name}: {w}");
            assert_eq!(w, c.solid_volume, "{name}");
        }
    }

    /// The unit cube scaled by `size` and moved to `lo`.
    fn moved_box(unit: &TriMesh, lo: [f64; 3], size: f64) -> TriMesh {
        let positions = unit
            .positions
            .iter()
            .map(|p| std::array::from_fn(|k| lo[k] + size * p[k]))
            .collect();
        TriMesh::new(positions, unit.faces.clone())
    }

    #[test]
    fn nesting_keeps_the_outer_surface_and_a_cavity_both() {
        let inner = families::icosphere(2);
        let outer = moved(&families::icosphere(2), 2.0, [0.1, 0.05, 0.02]);
        let nested = families::translated_union(&outer, &inner, [0.0; 3]);
        let out = built("nested", &nested);
        assert_eq!(out.faces.len(), outer.faces.len(), "only the outer surface");
        let cavity = families::translated_union(&outer, &flipped(&inner), [0.0; 3]);
        let out = built("cavity", &cavity);
        assert_eq!(out.faces.len(), cavity.faces.len(), "both surfaces");
    }

    #[test]
    fn dirty_input_a_zero_area_face_and_its_t_junction() {
        // A cube whose bottom edge has a vertex on it on one side only, closed by a
        // zero-area face (a T-junction: the vertex touches the other side's face),
        // crossed by a sphere elsewhere.
        let mut cube = families::zero_area_face();
        for p in &mut cube.positions {
            *p = [4.0 * p[0] - 2.0, 4.0 * p[1] - 2.0, 4.0 * p[2] - 2.0];
        }
        let sphere = moved(&families::icosphere(2), 1.0, [1.7, 1.6, 1.5]);
        let mesh = families::translated_union(&cube, &sphere, [0.0; 3]);
        let (exact, _) = build(&mesh);
        assert!(exact.is_err(), "the T-junction is a contact in a plane");
        let (c, v) = check_built(&mesh);
        let (pairs, boundary, balanced, w) = recheck(&c.mesh);
        assert_eq!((pairs, boundary, balanced), (0, 0, true));
        assert!((w - v).abs() <= SOLID_TOLERANCE * v, "{w} vs {v}");
        assert!(v > 64.0 && v < 64.0 + 4.2, "{v}");
    }

    #[test]
    fn an_embedded_mesh_is_its_own_solid_mesh() {
        for (name, mesh) in families::closed_manifold() {
            let m = weld(&mesh).mesh;
            let (out, _) = build(&mesh);
            let out = out.unwrap_or_else(|e| panic!("{name}: {e:?}"));
            assert_eq!(out.faces.len(), m.faces.len(), "{name}");
            assert_eq!(out.positions.len(), m.positions.len(), "{name}");
        }
    }

    #[test]
    fn touching_contacts_are_refused_not_guessed() {
        let (out, _) = build(&families::interpenetrating_cubes());
        let why = out.expect_err("the cubes' edges meet face diagonals exactly");
        assert!(why.0.contains("not yet supported"), "{why:?}");
    }

    #[test]
    fn a_move_that_fails_is_tried_from_other_seeds() {
        // Three integer boxes (generated, random diagonals and face order) touching
        // face to face: no exact arrangement, and the first round of moves (2⁻³⁶,
        // 2⁻³⁴, 2⁻³² from seeds 0–2) leaves contacts within rounding; a later seed's
        // move is built and checked.
        let v: [[u32; 3]; 24] = [
            [3, 3, 1],
            [3, 3, 4],
            [3, 5, 1],
            [3, 5, 4],
            [4, 3, 1],
            [4, 3, 4],
            [4, 5, 1],
            [4, 5, 4],
            [3, 2, 1],
            [3, 2, 4],
            [3, 3, 1],
            [3, 3, 4],
            [6, 2, 1],
            [6, 2, 4],
            [6, 3, 1],
            [6, 3, 4],
            [1, 3, 1],
            [1, 3, 2],
            [1, 5, 1],
            [1, 5, 2],
            [4, 3, 1],
            [4, 3, 2],
            [4, 5, 1],
            [4, 5, 2],
        ];
        let f: [[u32; 3]; 36] = [
            [8, 10, 12],
            [23, 19, 21],
            [16, 19, 18],
            [10, 15, 14],
            [17, 19, 16],
            [10, 14, 12],
            [0, 2, 6],
            [9, 13, 11],
            [11, 10, 9],
            [8, 13, 9],
            [16, 20, 21],
            [4, 7, 5],
            [7, 6, 2],
            [14, 15, 13],
            [12, 13, 8],
            [18, 23, 22],
            [0, 1, 3],
            [9, 10, 8],
            [6, 7, 4],
            [13, 15, 11],
            [10, 11, 15],
            [1, 5, 3],
            [22, 21, 20],
            [16, 18, 20],
            [0, 4, 1],
            [19, 23, 18],
            [6, 4, 0],
            [22, 20, 18],
            [22, 23, 21],
            [2, 3, 7],
            [17, 21, 19],
            [5, 1, 4],
            [16, 21, 17],
            [0, 3, 2],
            [14, 13, 12],
            [7, 3, 5],
        ];
        let positions = v.iter().map(|p| p.map(f64::from)).collect();
        let mesh = TriMesh::new(positions, f.to_vec());
        let (c, v) = check_built(&mesh);
        // Boxes of 6, 9 and 6, the first and last overlapping in 2, the middle one
        // touching both.
        assert_eq!(v, 19.0);
        assert!((c.solid_volume - v).abs() <= SOLID_TOLERANCE * v);
        assert!(c.moved_by > 0.0 && c.moved_by < 1e-9, "{}", c.moved_by);
    }
}

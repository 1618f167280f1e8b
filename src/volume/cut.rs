//! Where one face of an intersecting pair crosses the other: the segment of face `f`
//! along which face `g` passes through it, in `f`'s own coordinates.
//!
//! Coordinates on `f = (f0, f1, f2)` are barycentric `β = (β1, β2)`:
//! `x = f0 + β1 (f1 − f0) + β2 (f2 − f0)`, so `f0` is the origin, `f1 = (1, 0)`,
//! `f2 = (0, 1)`, and area fractions of `f` are twice areas in β. The sweep
//! ([`super::sweep`]) looks at `f` from corner `f0`; what it needs of a crossing face is
//! the segment and how the winding number in front of `f` changes across it.
//!
//! Decisions are exact signs ([`orient3d`]): which vertices lie on which side of the
//! other face's plane, and so which edges the segment's end points lie on. The end
//! points themselves are constructed in `f64` (an edge's crossing with a plane, at the
//! ratio of the two signed distances), which moves the pieces' areas by rounding only.
//! A vertex lying exactly in the other face's plane (a touching contact, common in CAD
//! parts) is put on one side by a symbolic perturbation; a pair of coplanar faces is
//! reported as such (not yet handled).

use crate::geometry::{cross, dot, normal_and_axis, sub};
use crate::mesh::TriMesh;
use crate::predicates::{
    orient2d, orient2d_projected, orient3d, orient3d_perturbed, project, Axis,
    Orientation,
};

/// How face `g` crosses face `f`, seen from `f`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Cut {
    /// The segment `p q` (β coordinates) not through corner `f0`; crossing it away from
    /// `f0` changes the winding number in front of `f` by `sigma` (±1).
    Chord {
        /// One end.
        p: [f64; 2],
        /// The other end.
        q: [f64; 2],
        /// `λ` of `p` (see [`Cut::Spoke`]; given, since an end at `f0` itself, the
        /// limit of a touching contact, has it from the edge it lies on).
        lp: f64,
        /// `λ` of `q`.
        lq: f64,
        /// +1 when `f0` is in front of `g` (crossing goes from `g`'s front to its back).
        sigma: i8,
    },
    /// A segment from corner `f0` (which `g` shares) in the direction
    /// `λ = β2 / (β1 + β2)` (0 along `f0 f1`, 1 along `f0 f2`); turning around `f0`
    /// from `f1`'s side to `f2`'s changes the winding number in front of `f` near `f0`
    /// by `sigma`.
    Spoke {
        /// The direction.
        lambda: f64,
        /// +1 when `f1` is in front of `g`.
        sigma: i8,
    },
    /// `g` crosses `f` only along one of `f`'s own edges (a coplanar pair, in the
    /// perturbed limit): no piece of `f` has positive area on the other side, but the
    /// winding number in front of `f` differs in a strip along that edge, so `f`'s label
    /// must not be carried across its edges.
    Boundary,
}

/// Why a pair cannot be cut.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NotTransversal {
    /// The two faces are coplanar and cannot be cut yet: two faces on one edge,
    /// overlapping in the same orientation (folded onto the same side of it).
    Coplanar,
    /// A vertex of one lies in the other's plane without being shared.
    Touching,
}

/// `g`'s cut of `f` (an intersecting pair of faces with non-zero area), or `None` when
/// the faces do not cross (they touch only, in the perturbed mesh) or rounding leaves
/// no segment of positive length.
///
/// Which side of a plane a vertex lies on is decided under the mesh's symbolic
/// perturbation ([`orient3d_perturbed`]), so a vertex lying exactly in the other
/// face's plane (a touching contact) is consistently on one side; the end points are
/// constructed from the unperturbed coordinates (the perturbation's limit), so such a
/// vertex gives an end point at the vertex itself. The volume is continuous in the
/// vertex positions, so this limit is the volume of the mesh as given.
pub fn cut(mesh: &TriMesh, f: u32, g: u32) -> Result<Option<Cut>, NotTransversal> {
    let (tf, tg) = (mesh.faces[f as usize], mesh.faces[g as usize]);
    let (pf, pg) = (mesh.triangle(f as usize), mesh.triangle(g as usize));
    let shared_f: [bool; 3] = std::array::from_fn(|i| tg.contains(&tf[i]));
    let shared_g: [bool; 3] = std::array::from_fn(|j| tf.contains(&tg[j]));
    let coplanar =
        (0..3).all(|j| orient3d(&pf[0], &pf[1], &pf[2], &pg[j]) == Orientation::Zero);
    let side = |plane: &[[f64; 3]; 3], ids: &[u32; 3], p: &[f64; 3], id: u32| {
        orient3d_perturbed(
            [&plane[0], &plane[1], &plane[2], p],
            [ids[0], ids[1], ids[2], id],
        )
    };
    let sf: [Orientation; 3] = std::array::from_fn(|i| side(&pg, &tg, &pf[i], tf[i]));
    if coplanar {
        return coplanar_cut(mesh, f, g, &sf, &shared_f);
    }
    let sg: [Orientation; 3] = std::array::from_fn(|j| side(&pf, &tf, &pg[j], tg[j]));
    let corner = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
    // λ of the corners (f0's is taken from the edge the point lies on).
    let corner_lambda = [f64::NAN, 0.0, 1.0];
    let nf = cross(&sub(&pf[1], &pf[0]), &sub(&pf[2], &pf[0]));
    let ng = cross(&sub(&pg[1], &pg[0]), &sub(&pg[2], &pg[0]));
    // f ∩ plane(g): shared corners and edges whose ends are on opposite sides. Each
    // point: its position, β and λ.
    let mut on_f: Vec<([f64; 3], [f64; 2], f64)> = Vec::with_capacity(2);
    for i in 0..3 {
        let j = (i + 1) % 3;
        if shared_f[i] {
            on_f.push((pf[i], corner[i], corner_lambda[i]));
        } else if !shared_f[j] && sf[i] != sf[j] {
            let t = edge_ratio(&pg, &tg, &ng, (&pf[i], tf[i]), (&pf[j], tf[j]));
            let beta = lerp2(&corner[i], &corner[j], t);
            let lambda = match i {
                0 => 0.0,
                2 => 1.0,
                _ => lambda_of(&beta),
            };
            on_f.push((lerp3(&pf[i], &pf[j], t), beta, lambda));
        }
    }
    // g ∩ plane(f), mapped to β. An edge's point is computed from its ends in index
    // order, so the two faces on the edge construct the same point.
    let to_beta = Beta::new(&pf);
    let mut on_g: Vec<([f64; 3], [f64; 2], f64)> = Vec::with_capacity(2);
    for i in 0..3 {
        let j = (i + 1) % 3;
        if shared_g[i] {
            let k = tf.iter().position(|&v| v == tg[i]).unwrap_or(0);
            on_g.push((pg[i], corner[k], corner_lambda[k]));
        } else if !shared_g[j] && sg[i] != sg[j] {
            let (i, j) = if tg[i] < tg[j] { (i, j) } else { (j, i) };
            let t = edge_ratio(&pf, &tf, &nf, (&pg[i], tg[i]), (&pg[j], tg[j]));
            let x = lerp3(&pg[i], &pg[j], t);
            let beta = to_beta.of(&x);
            on_g.push((x, beta, lambda_of(&beta)));
        }
    }
    if on_f.len() < 2 || on_g.len() < 2 {
        // One face lies on one side of the other's plane, touching it at most at a
        // shared vertex: no crossing.
        return Ok(None);
    }
    if on_f.len() > 2 || on_g.len() > 2 {
        // Cannot happen with the perturbed signs; refuse rather than guess.
        return Err(NotTransversal::Touching);
    }
    // The segment is the overlap of the two intervals on the planes' common line.
    let d = cross(&nf, &ng);
    let t = |x: &[f64; 3]| dot(&d, x);
    let sort = |mut v: Vec<([f64; 3], [f64; 2], f64)>| {
        if t(&v[0].0) > t(&v[1].0) {
            v.swap(0, 1);
        }
        v
    };
    let (a, b) = (sort(on_f), sort(on_g));
    // Ties go to f's own points, whose β is exact (corners, points on f's edges).
    let lo = if t(&b[0].0) > t(&a[0].0) { b[0] } else { a[0] };
    let hi = if t(&b[1].0) < t(&a[1].0) { b[1] } else { a[1] };
    if t(&lo.0) >= t(&hi.0) {
        return Ok(None);
    }
    if shared_f[0] {
        // The segment runs from f0: a spoke, in the direction of its other end.
        let other = if lo.1 == corner[0] { hi } else { lo };
        if other.1 == corner[0] {
            return Ok(None);
        }
        let sigma = if sf[1] == Orientation::Positive { 1 } else { -1 };
        return Ok(Some(Cut::Spoke { lambda: other.2, sigma }));
    }
    let sigma = if sf[0] == Orientation::Positive { 1 } else { -1 };
    Ok(Some(Cut::Chord { p: lo.1, q: hi.1, lp: lo.2, lq: hi.2, sigma }))
}

/// [`cut`] for coplanar faces `f` and `g` (`sf`: the perturbed sides of `f`'s
/// vertices of `g`'s plane; `shared_f`: which of them `g` has).
///
/// In the perturbed mesh every vertex of the common plane `Π` is lifted off it by an
/// infinitesimal height, the vertex of least index by far the most
/// ([`orient3d_perturbed`]'s order: one leading axis for all of `Π`'s vertices). Let
/// `u1` be the least-index vertex of the two faces, `A` its face and `B` the other.
/// Over their overlap the height of `B` above `A` has the sign of `u1`'s lift (`u1`'s
/// barycentric coordinate is positive inside both faces), except along `A`'s edge `E`
/// opposite `u1`, where that coordinate vanishes and the next vertex `u2` decides. So
/// the faces cross only in a strip along `E`, and do so exactly when `u2`'s lift
/// pulls the other way, that is when `u2` belongs to `B` (unless `E` lies on `B`'s
/// edge opposite `u2`, where `u2`'s coordinate vanishes too and the next one decides).
/// In the limit the crossing is `E ∩ B`: a chord of `B`, and for `A` an edge of its own
/// ([`Cut::Boundary`]). Faces sharing `u1` go to [`shared_leading_cut`]; faces
/// sharing an edge lift it alike and meet only along it (no crossing).
fn coplanar_cut(
    mesh: &TriMesh,
    f: u32,
    g: u32,
    sf: &[Orientation; 3],
    shared_f: &[bool; 3],
) -> Result<Option<Cut>, NotTransversal> {
    let (tf, tg) = (mesh.faces[f as usize], mesh.faces[g as usize]);
    let shared = shared_f.iter().filter(|&&s| s).count();
    if shared == 3 {
        // Duplicates, which the caller settles first.
        return Ok(None);
    }
    if shared == 2 {
        // Coplanar faces on one edge `ab`, with third vertices `c_f`, `c_g`. In the
        // height of `g` above `f` (see below), every vertex's coefficient
        // `φ_g,v − φ_f,v` is an affine function that vanishes all along the line
        // `ab`: for `a` and `b` it vanishes at both ends, for `c_f` and `c_g` it is
        // their own coordinate. So over the half-plane on either side of `ab` the
        // leading coefficient keeps one sign: the faces never cross, not even in a
        // strip along `ab`. Folded onto one side they are a stack of two (one above
        // the other everywhere, [`super::winding`] tells which); on opposite sides they
        // meet only along `ab`.
        return Ok(None);
    }
    let mut ids: Vec<u32> = tf.iter().chain(tg.iter()).copied().collect();
    ids.sort_unstable();
    ids.dedup();
    let (in_f, in_g) = (|v: u32| tf.contains(&v), |v: u32| tg.contains(&v));
    let u1 = ids[0];
    if in_f(u1) && in_g(u1) {
        return shared_leading_cut(mesh, f, g, sf, shared_f, u1);
    }
    let (a, b) = if in_f(u1) { (tf, tg) } else { (tg, tf) };
    let k = a.iter().position(|&v| v == u1).expect("u1 is in its face");
    let e = [a[(k + 1) % 3], a[(k + 2) % 3]];
    let pos = |v: u32| mesh.positions[v as usize];
    let axis = Axis::ALL[normal_and_axis(&mesh.triangle(f as usize)).1];
    let p2 = |v: u32| project(&pos(v), axis);
    let mut crossing = None;
    for &v in &ids[1..] {
        match (a.contains(&v), b.contains(&v)) {
            (true, true) => {
                // The shared vertex w (an end of E): its term φ_B(w) − φ_A(w) is 0 at w
                // and linear along E, with slope φ_B(w) at E's other end a' (a vertex
                // of A): positive when a' is on w's side of B's edge opposite w.
                let j = b.iter().position(|&x| x == v).expect("v is in B");
                let (b1, b2) = (p2(b[(j + 1) % 3]), p2(b[(j + 2) % 3]));
                let far = if e[0] == v { e[1] } else { e[0] };
                let s_far = orient2d(&b1, &b2, &p2(far));
                if s_far != Orientation::Zero {
                    crossing = Some(s_far == orient2d(&b1, &b2, &p2(v)));
                    break;
                }
            }
            (true, false) => {
                crossing = Some(false);
                break;
            }
            (false, true) => {
                let j = b.iter().position(|&w| w == v).expect("v is in B");
                let (b1, b2) = (p2(b[(j + 1) % 3]), p2(b[(j + 2) % 3]));
                let on_edge = orient2d(&b1, &b2, &p2(e[0])) == Orientation::Zero
                    && orient2d(&b1, &b2, &p2(e[1])) == Orientation::Zero;
                if !on_edge {
                    crossing = Some(true);
                    break;
                }
            }
            (false, false) => unreachable!("ids are the two faces' vertices"),
        }
    }
    if crossing != Some(true) {
        return Ok(None);
    }
    if a == tf {
        return Ok(Some(Cut::Boundary));
    }
    // f is B: clip E to f in the projection (float: the ends only move by rounding).
    let (e0, e1) = (p2(e[0]), p2(e[1]));
    let t = [p2(tf[0]), p2(tf[1]), p2(tf[2])];
    let orientation = orient2d(&t[0], &t[1], &t[2]);
    let sign = if orientation == Orientation::Positive { 1.0 } else { -1.0 };
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for i in 0..3 {
        let (p, q) = (t[i], t[(i + 1) % 3]);
        // Inside is left of p→q (for a counter-clockwise projection).
        let side = |x: &[f64; 2]| {
            sign * ((q[0] - p[0]) * (x[1] - p[1]) - (q[1] - p[1]) * (x[0] - p[0]))
        };
        let (s0, s1) = (side(&e0), side(&e1));
        if s0 < 0.0 && s1 < 0.0 {
            return Ok(None);
        }
        if s0 < 0.0 || s1 < 0.0 {
            let at = s0 / (s0 - s1);
            if s0 < 0.0 {
                lo = lo.max(at);
            } else {
                hi = hi.min(at);
            }
        }
    }
    if lo >= hi || lo.is_nan() || hi.is_nan() {
        return Ok(None);
    }
    let corner = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
    let corner_lambda = [f64::NAN, 0.0, 1.0];
    let to_beta = Beta::new(&mesh.triangle(f as usize));
    let end = |t: f64, at: u32| -> ([f64; 2], f64) {
        if let Some(c) = tf.iter().position(|&v| v == at).filter(|_| t == 0.0 || t == 1.0)
        {
            return (corner[c], corner_lambda[c]);
        }
        let (x0, x1) = (pos(e[0]), pos(e[1]));
        let x: [f64; 3] = std::array::from_fn(|k| x0[k] + t * (x1[k] - x0[k]));
        let beta = to_beta.of(&x);
        (beta, lambda_of(&beta))
    };
    let (p, lp) = end(lo, if lo == 0.0 { e[0] } else { u32::MAX });
    let (q, lq) = end(hi, if hi == 1.0 { e[1] } else { u32::MAX });
    let zero = Orientation::Zero;
    if !shared_f[0] && orient2d(&e0, &e1, &t[0]) == zero {
        // E on a line through f0 (f's vertex lies on A's edge without being shared):
        // the crossing is seen edge-on from f0, and which side of it f0 itself is on
        // has no area. Along an edge of f it is the boundary; reaching f0, a spoke (a
        // chord ending at f0 would need that side to give its λ); not reaching f0, it
        // covers no wedge (the chords at its ends carry the change): a chord of one λ,
        // which the sweep leaves out, but which marks the face as cut.
        if orient2d(&e0, &e1, &t[1]) == zero || orient2d(&e0, &e1, &t[2]) == zero {
            return Ok(Some(Cut::Boundary));
        }
        let k = if e0[0] != e1[0] { 0 } else { 1 };
        let reaches = e0[k].min(e1[k]) <= t[0][k] && t[0][k] <= e0[k].max(e1[k]);
        let far = if p[0] + p[1] >= q[0] + q[1] { p } else { q };
        let l = lambda_of(&far);
        if reaches {
            let sigma = if sf[1] == Orientation::Positive { 1 } else { -1 };
            return Ok(Some(Cut::Spoke { lambda: l, sigma }));
        }
        return Ok(Some(Cut::Chord { p, q, lp: l, lq: l, sigma: 0 }));
    }
    if shared_f[0] {
        // E runs from f0 (the vertex f shares with A): a spoke.
        let (other, l) = if p == corner[0] { (q, lq) } else { (p, lp) };
        if other == corner[0] {
            return Ok(None);
        }
        let sigma = if sf[1] == Orientation::Positive { 1 } else { -1 };
        return Ok(Some(Cut::Spoke { lambda: l, sigma }));
    }
    let sigma = if sf[0] == Orientation::Positive { 1 } else { -1 };
    Ok(Some(Cut::Chord { p, q, lp, lq, sigma }))
}

/// [`coplanar_cut`] when the least-index vertex `u1` is the one vertex the coplanar
/// faces `f = (u1, a1, a2)` and `g = (u1, b1, b2)` share. Both lift `u1` alike, so the
/// leading term of `g`'s height above `f` is `(φ_g − φ_f)(x)`, the difference of
/// `u1`'s barycentric coordinates in the two faces: zero on the line through `u1` and
/// `X = line(a1 a2) ∩ line(b1 b2)` (where both coordinates vanish). When `X` lies
/// strictly inside both opposite edges (decided by exact orientations), that line
/// enters the overlap at `u1` and leaves it at `X`, the height changes sign across it,
/// and the faces cross along `u1 X`; otherwise the sign is the same over the whole
/// overlap and they do not cross.
fn shared_leading_cut(
    mesh: &TriMesh,
    f: u32,
    g: u32,
    sf: &[Orientation; 3],
    shared_f: &[bool; 3],
    u1: u32,
) -> Result<Option<Cut>, NotTransversal> {
    let (tf, tg) = (mesh.faces[f as usize], mesh.faces[g as usize]);
    let opposite = |t: [u32; 3]| {
        let k = t.iter().position(|&v| v == u1).expect("u1 is shared");
        (k, [t[(k + 1) % 3], t[(k + 2) % 3]])
    };
    let ((kf, ef), (_, eg)) = (opposite(tf), opposite(tg));
    let axis = Axis::ALL[normal_and_axis(&mesh.triangle(f as usize)).1];
    let p2 = |v: u32| project(&mesh.positions[v as usize], axis);
    let strictly_apart = |line: [u32; 2], pts: [u32; 2]| {
        let s0 = orient2d(&p2(line[0]), &p2(line[1]), &p2(pts[0]));
        let s1 = orient2d(&p2(line[0]), &p2(line[1]), &p2(pts[1]));
        s0 != Orientation::Zero && s1 != Orientation::Zero && s0 != s1
    };
    let o2 = |a: u32, b: u32, c: u32| orient2d(&p2(a), &p2(b), &p2(c));
    // The line whose points the chord's end X satisfies: g's opposite edge, or the
    // zero line `u1 X` of a strip crossing (below).
    let mut line = eg;
    if !(strictly_apart(eg, ef) && strictly_apart(ef, eg)) {
        match strip_crossing(&tf, &tg, u1, ef, eg, &o2) {
            StripCrossing::None => return Ok(None),
            StripCrossing::Along { in_f: true, .. } => return Ok(Some(Cut::Boundary)),
            StripCrossing::Along { in_f: false, x } => line = [u1, x],
        }
    }
    // X on f's opposite edge, at the ratio of the signed distances of its ends from
    // `line` (2-D, float: the end point moves by rounding only).
    let (x0, x1) = (p2(ef[0]), p2(ef[1]));
    let (l0, l1) = (p2(line[0]), p2(line[1]));
    let dist = |p: &[f64; 2]| {
        (l1[0] - l0[0]) * (p[1] - l0[1]) - (l1[1] - l0[1]) * (p[0] - l0[0])
    };
    let (d0, d1) = (dist(&x0), dist(&x1));
    let t = crossing_ratio(d0, d1);
    // In β: f's corners; the edge opposite u1 runs from corner kf+1 to corner kf+2.
    let corner = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
    let (c0, c1) = ((kf + 1) % 3, (kf + 2) % 3);
    let x = lerp2(&corner[c0], &corner[c1], t);
    if kf == 0 {
        // From f0: a spoke towards X on the far edge.
        let sigma = if sf[1] == Orientation::Positive { 1 } else { -1 };
        return Ok(Some(Cut::Spoke { lambda: lambda_of(&x), sigma }));
    }
    debug_assert!(!shared_f[0], "only u1 is shared");
    let lx = match (c0, c1) {
        (0, 1) | (1, 0) => 0.0,
        (2, 0) | (0, 2) => 1.0,
        _ => lambda_of(&x),
    };
    let lu = if kf == 1 { 0.0 } else { 1.0 };
    let sigma = if sf[0] == Orientation::Positive { 1 } else { -1 };
    Ok(Some(Cut::Chord { p: corner[kf], q: x, lp: lu, lq: lx, sigma }))
}

/// How coplanar faces sharing only their least-index vertex `u1` cross when the line
/// where `u1`'s two barycentric coordinates agree does not run through their overlap.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum StripCrossing {
    /// They do not cross.
    None,
    /// They cross along the edge `u1 x` of one face (of `f` when `in_f`) where it runs
    /// inside the other, from `u1` to the other's edge opposite `u1`.
    Along { in_f: bool, x: u32 },
}

/// [`shared_leading_cut`] when `X` (where the lines of the edges `ef` and `eg` opposite
/// `u1` meet) is not strictly inside both edges (`o2`: exact orientation of three
/// vertices in the faces' common projection).
///
/// The height of `g` above `f` is `Σ_v c_v h_v` over the vertices in index order,
/// `c_v = φ_g,v − φ_f,v` ([`coplanar_cut`]). If `X` lies outside one edge, `c_u1`
/// keeps its sign over the overlap: no crossing. Otherwise the zero line of the
/// leading coefficient runs along an edge `E = u1 x` of one face `A` (its vertex `x`
/// lies on the line of the other face `B`'s opposite edge), with the overlap on one
/// side of it:
///
/// * `X` at an end of an edge: `x = X`, and the leading coefficient is `c_u1`, whose
///   sign over the overlap is its sign at `A`'s third vertex;
/// * the two edges on one line: `c_u1 ≡ 0`; the next vertex `v2` belongs to one face,
///   `A`, and `c_v2 = ±φ_A,v2` vanishes on `A`'s edge through `u1` and its other
///   vertex `x`, with the sign of its face over the overlap.
///
/// In a strip of infinitesimal width along `E` the leading coefficient is smaller than
/// the next ones, and there the sign is that of the first `c_v` that is not zero on
/// `E`; every `c_v` vanishes at `u1`, so that is its sign at `x`, exact: for `A`'s
/// vertices `φ_A,v(x)` is 1 at `x` and 0 otherwise, for `B`'s it is the sign of two
/// orientations. When it differs from the overlap's, the faces cross along `E`
/// where it runs inside `B` (if it does: `x` strictly inside `B`'s angle at `u1`).
fn strip_crossing(
    tf: &[u32; 3],
    tg: &[u32; 3],
    u1: u32,
    ef: [u32; 2],
    eg: [u32; 2],
    o2: &dyn Fn(u32, u32, u32) -> Orientation,
) -> StripCrossing {
    let zero = Orientation::Zero;
    let on = |line: [u32; 2], x: u32| o2(line[0], line[1], x) == zero;
    // The sign of φ at `x` of the vertex `v` of the face with `v`'s opposite edge `e`.
    let phi = |v: u32, e: [u32; 2], x: u32| -> i64 {
        let (sx, sv) = (o2(x, e[0], e[1]), o2(v, e[0], e[1]));
        if sx == zero || sv == zero {
            0
        } else if sx == sv {
            1
        } else {
            -1
        }
    };
    let other = |e: [u32; 2], x: u32| if e[0] == x { e[1] } else { e[0] };
    // (whether A is f, x, the sign of the height of g above f over the overlap).
    let (in_f, x, s_o) = if on(ef, eg[0]) && on(ef, eg[1]) {
        let v2 = ef[0].min(ef[1]).min(eg[0]).min(eg[1]);
        let in_f = ef.contains(&v2);
        let x = other(if in_f { ef } else { eg }, v2);
        (in_f, x, if in_f { -1 } else { 1 })
    } else if let Some(&x) = ef.iter().find(|&&x| on(eg, x)) {
        // c_u1 = φ_g,u1 at f's third vertex (where φ_f,u1 = 0).
        (true, x, phi(u1, eg, other(ef, x)))
    } else if let Some(&x) = eg.iter().find(|&&x| on(ef, x)) {
        (false, x, -phi(u1, ef, other(eg, x)))
    } else {
        return StripCrossing::None;
    };
    let (b_face, b_edge, b_sign) = if in_f { (tg, eg, 1) } else { (tf, ef, -1) };
    let (s1, s2) = (o2(u1, x, b_edge[0]), o2(u1, x, b_edge[1]));
    if s_o == 0 || s1 == zero || s2 == zero || s1 == s2 {
        return StripCrossing::None;
    }
    let mut ids: Vec<u32> = tf.iter().chain(tg.iter()).copied().collect();
    ids.sort_unstable();
    ids.dedup();
    let s_e = ids
        .iter()
        .filter(|&&v| v != u1)
        .map(|&v| {
            if v == x {
                -b_sign
            } else if let Some(k) = b_face.iter().position(|&w| w == v) {
                b_sign * phi(v, [b_face[(k + 1) % 3], b_face[(k + 2) % 3]], x)
            } else {
                0
            }
        })
        .find(|&c| c != 0)
        .unwrap_or(0);
    if s_e != 0 && s_e != s_o {
        StripCrossing::Along { in_f, x }
    } else {
        StripCrossing::None
    }
}

/// `λ = β2 / (β1 + β2)` of a β point other than `f0` (0 at `f0`).
#[inline]
pub fn lambda_of(p: &[f64; 2]) -> f64 {
    let s = p[0] + p[1];
    if s > 0.0 {
        (p[1] / s).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// Where the edge from vertex `xi` to vertex `xj` (ids given), whose ends the
/// perturbation puts on opposite sides of the plane of `plane` (ids `ids`, normal `n`),
/// crosses that plane, as a fraction of the way from `xi`, in the limit of the
/// perturbation ([`orient3d_perturbed`]).
///
/// An end lying exactly in the plane is the crossing itself (its distance is
/// infinitesimal, the other's finite). When both lie in it, each distance is a sum of
/// infinitesimals with coefficients that are derivatives of the orientation
/// determinant (see [`orient3d_perturbed`]), and the crossing is at the ratio of the
/// first pair of coefficients, in the perturbation's order, that is not zero: a
/// fixed point of the edge (not, as a float ratio of two zeros would give, its middle).
fn edge_ratio(
    plane: &[[f64; 3]; 3],
    ids: &[u32; 3],
    n: &[f64; 3],
    (xi, idi): (&[f64; 3], u32),
    (xj, idj): (&[f64; 3], u32),
) -> f64 {
    let on =
        |x: &[f64; 3]| orient3d(&plane[0], &plane[1], &plane[2], x) == Orientation::Zero;
    match (on(xi), on(xj)) {
        (true, false) => return 0.0,
        (false, true) => return 1.0,
        (false, false) => {
            let (di, dj) = (dot(&sub(xi, &plane[0]), n), dot(&sub(xj, &plane[0]), n));
            return crossing_ratio(di, dj);
        }
        (true, true) => {}
    }
    // Coefficient of the infinitesimal of vertex `v` on `axis` in the distance of `x`
    // (which is vertex `id`): moving x itself changes it by n[axis]; moving plane
    // vertex m, by minus the normal of the triangle with x in m's place.
    // Which coefficients vanish is decided exactly (a projected orientation); their
    // values, used only for the ratio, in float.
    let component = |t: &[[f64; 3]; 3], axis: usize| -> f64 {
        if orient2d_projected(&t[0], &t[1], &t[2], Axis::ALL[axis]) == Orientation::Zero {
            0.0
        } else {
            cross(&sub(&t[1], &t[0]), &sub(&t[2], &t[0]))[axis]
        }
    };
    let coefficient = |v: u32, axis: usize, x: &[f64; 3], id: u32| -> f64 {
        if v == id {
            return component(plane, axis);
        }
        match ids.iter().position(|&w| w == v) {
            Some(m) => {
                let mut t = *plane;
                t[m] = *x;
                -component(&t, axis)
            }
            None => 0.0,
        }
    };
    let mut order = vec![ids[0], ids[1], ids[2], idi, idj];
    order.sort_unstable();
    order.dedup();
    for axis in [2, 1, 0] {
        for &v in &order {
            let (ci, cj) = (coefficient(v, axis, xi, idi), coefficient(v, axis, xj, idj));
            if ci != cj {
                return (ci / (ci - cj)).clamp(0.0, 1.0);
            }
        }
    }
    0.5
}

/// Where the segment from a point at signed distance `di` to one at `dj` (opposite
/// signs) crosses the plane, as a fraction of the way.
#[inline]
fn crossing_ratio(di: f64, dj: f64) -> f64 {
    let t = di / (di - dj);
    if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.5
    }
}

#[inline]
fn lerp3(a: &[f64; 3], b: &[f64; 3], t: f64) -> [f64; 3] {
    std::array::from_fn(|k| a[k] + t * (b[k] - a[k]))
}

#[inline]
fn lerp2(a: &[f64; 2], b: &[f64; 2], t: f64) -> [f64; 2] {
    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
}

/// Barycentric coordinates on a triangle's plane, by projection onto the coordinate
/// plane its normal is closest to (where the triangle's projection is largest).
pub struct Beta {
    o: [f64; 2],
    u: [f64; 2],
    v: [f64; 2],
    det: f64,
    drop: usize,
}

impl Beta {
    /// The coordinates of triangle `t` (non-zero area).
    pub fn new(t: &[[f64; 3]; 3]) -> Beta {
        let drop = normal_and_axis(t).1;
        let proj = |p: &[f64; 3]| -> [f64; 2] {
            match drop {
                0 => [p[1], p[2]],
                1 => [p[2], p[0]],
                _ => [p[0], p[1]],
            }
        };
        let o = proj(&t[0]);
        let (a, b) = (proj(&t[1]), proj(&t[2]));
        let u = [a[0] - o[0], a[1] - o[1]];
        let v = [b[0] - o[0], b[1] - o[1]];
        Beta { o, u, v, det: u[0] * v[1] - u[1] * v[0], drop }
    }

    /// `β` of point `x` of the plane.
    pub fn of(&self, x: &[f64; 3]) -> [f64; 2] {
        let p = match self.drop {
            0 => [x[1], x[2]],
            1 => [x[2], x[0]],
            _ => [x[0], x[1]],
        };
        let w = [p[0] - self.o[0], p[1] - self.o[1]];
        [
            (w[0] * self.v[1] - w[1] * self.v[0]) / self.det,
            (self.u[0] * w[1] - self.u[1] * w[0]) / self.det,
        ]
    }
}

/// The point with coordinates `beta` on triangle `t`.
pub fn point(t: &[[f64; 3]; 3], beta: &[f64; 2]) -> [f64; 3] {
    std::array::from_fn(|k| {
        t[0][k] + beta[0] * (t[1][k] - t[0][k]) + beta[1] * (t[2][k] - t[0][k])
    })
}

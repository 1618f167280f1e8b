//! Exact triangle–triangle intersection: the narrow phase of self-intersection
//! detection.
//!
//! [`triangles_intersect`] decides whether two closed triangles (each possibly
//! degenerate: a segment or a point) share a point; [`faces_intersect`] applies the
//! mesh semantics of `DESIGN.md` ("Self-intersection") to two faces of a welded mesh:
//! they intersect when their closed triangles share a point that is not a vertex or an
//! edge they share by index. Every decision is the sign of an exact orientation
//! predicate from [`crate::predicates`]: no epsilon, so the answer does not depend on
//! face order, vertex rotation, which face comes first, or power-of-two scaling.
//!
//! Sources:
//! * P. Guigue, O. Devillers, "Fast and robust triangle-triangle overlap test using
//!   orientation predicates", Journal of Graphics Tools 8(1), 2003 — the non-coplanar
//!   test ([`triangles_intersect`]), whose permutation table is reproduced below.
//! * libigl `include/igl/predicates/triangle_triangle_intersect.h` (the same test on
//!   exact predicates) and `include/igl/predicates/find_intersections.cpp` (explicit
//!   handling of faces sharing a vertex or an edge). Unlike libigl we also test
//!   coplanar faces folded onto each other across a shared edge, and zero-area faces
//!   (as the segment or point they are).
//!
//! The pair analysis is split into [`classify_pair`] (by indices) and one function per
//! [`PairTopology`] case, so that a later exact intersection-segment construction can
//! follow the same case split.

use crate::geometry::intersection_test_segment_segment_2d;
use crate::predicates::{
    is_degenerate_triangle, needs_rescale, orient2d, orient2d_projected,
    orient3d_in_range, project, rescaled, Axis, Orientation, PlaneSide,
};

type Point = [f64; 3];

use Orientation::{Negative, Positive, Zero};

/// How two faces are related by their corner indices.
///
/// Indices are compared as *distinct* values: `[a, a, b]` has the vertex set `{a, b}`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PairTopology {
    /// No index in common.
    Disjoint,
    /// Exactly one distinct index in common. Both faces are rotated so that corner 0
    /// is the shared vertex (`f[0] == g[0]`); the other corners may repeat it when a
    /// face is degenerate by index (`[a, a, b]`).
    SharedVertex {
        /// `f` rotated, `f[0]` shared.
        f: [u32; 3],
        /// `g` rotated, `g[0] == f[0]`.
        g: [u32; 3],
    },
    /// Exactly two distinct indices in common: `f[0] == g[0]`, `f[1] == g[1]` is the
    /// shared edge; `f[2]`, `g[2]` are the remaining corners, or a repeat of `f[0]` when
    /// the face has no third distinct index (then it *is* the shared edge).
    SharedEdge {
        /// `f` reordered (orientation not preserved).
        f: [u32; 3],
        /// `g` reordered (orientation not preserved).
        g: [u32; 3],
    },
    /// The same multiset of three indices (any order or orientation).
    Duplicate,
}

/// Classifies the faces `f`, `g` by their shared indices (see [`PairTopology`]).
#[inline]
pub fn classify_pair(f: [u32; 3], g: [u32; 3]) -> PairTopology {
    // bit 3i+j: f[i] == g[j]
    let mut m = 0u32;
    for (i, x) in f.iter().enumerate() {
        for (j, y) in g.iter().enumerate() {
            m |= u32::from(x == y) << (3 * i + j);
        }
    }
    if m == 0 {
        return PairTopology::Disjoint;
    }
    let proper = |h: [u32; 3]| h[0] != h[1] && h[1] != h[2] && h[0] != h[2];
    if !(proper(f) && proper(g)) {
        return classify_repeated(f, g);
    }
    // Both faces have three distinct indices: each bit is one shared vertex.
    match m.count_ones() {
        1 => {
            let t = m.trailing_zeros() as usize;
            let (i, j) = (t / 3, t % 3);
            let rot = |h: [u32; 3], k: usize| [h[k], h[(k + 1) % 3], h[(k + 2) % 3]];
            PairTopology::SharedVertex { f: rot(f, i), g: rot(g, j) }
        }
        2 => {
            let t1 = m.trailing_zeros() as usize;
            let t2 = (m & (m - 1)).trailing_zeros() as usize;
            let (i1, j1, i2, j2) = (t1 / 3, t1 % 3, t2 / 3, t2 % 3);
            PairTopology::SharedEdge {
                f: [f[i1], f[i2], f[3 - i1 - i2]],
                g: [g[j1], g[j2], g[3 - j1 - j2]],
            }
        }
        _ => PairTopology::Duplicate,
    }
}

/// [`classify_pair`] when a face repeats an index (`[a, a, b]`): counts distinct shared
/// indices.
#[cold]
fn classify_repeated(f: [u32; 3], g: [u32; 3]) -> PairTopology {
    let in_g = |x: u32| x == g[0] || x == g[1] || x == g[2];
    // distinct shared indices, in f's corner order
    let mut shared = [0u32; 3];
    let mut n = 0;
    for (i, &x) in f.iter().enumerate() {
        if in_g(x) && !f[..i].contains(&x) {
            shared[n] = x;
            n += 1;
        }
    }
    match n {
        0 => PairTopology::Disjoint,
        // one distinct shared index and f == g: both are the point face [a, a, a]
        1 if f == g => PairTopology::Duplicate,
        1 => PairTopology::SharedVertex {
            f: rotate_to(f, shared[0]),
            g: rotate_to(g, shared[0]),
        },
        2 => {
            let (x, y) = (shared[0], shared[1]);
            if same_multiset(f, g) {
                return PairTopology::Duplicate;
            }
            let other =
                |h: [u32; 3]| h.into_iter().find(|&z| z != x && z != y).unwrap_or(x);
            PairTopology::SharedEdge { f: [x, y, other(f)], g: [x, y, other(g)] }
        }
        // three distinct shared indices: both faces are {x, y, z}
        _ => PairTopology::Duplicate,
    }
}

fn rotate_to(h: [u32; 3], x: u32) -> [u32; 3] {
    if h[0] == x {
        h
    } else if h[1] == x {
        [h[1], h[2], h[0]]
    } else {
        [h[2], h[0], h[1]]
    }
}

fn same_multiset(mut f: [u32; 3], mut g: [u32; 3]) -> bool {
    f.sort_unstable();
    g.sort_unstable();
    f == g
}

/// Do faces `f` and `g` of a welded mesh intersect, in the sense of `DESIGN.md`?
///
/// `positions` is `#V×3`; `f`, `g` index into it. Two faces intersect when their closed
/// triangles share a point that is not a vertex or an edge they share by index; a
/// zero-area face is tested as the segment or point it is; duplicate faces (same three
/// indices in any order) intersect. Assumes the mesh is welded exactly (different
/// indices have different positions). Exact; see [`crate::predicates`] for the
/// coordinate range.
///
/// # Panics
///
/// If an index is out of bounds for `positions` (mesh construction validates them).
pub fn faces_intersect(positions: &[[f64; 3]], f: [u32; 3], g: [u32; 3]) -> bool {
    let p = |i: u32| &positions[i as usize];
    match classify_pair(f, g) {
        PairTopology::Disjoint => triangles_intersect_refs([
            p(f[0]),
            p(f[1]),
            p(f[2]),
            p(g[0]),
            p(g[1]),
            p(g[2]),
        ]),
        PairTopology::SharedVertex { f, g } => {
            let pts = [p(f[0]), p(f[1]), p(f[2]), p(g[1]), p(g[2])];
            if needs_rescale(&pts) {
                shared_vertex_intersect(rescaled(pts).each_ref())
            } else {
                shared_vertex_intersect(pts)
            }
        }
        PairTopology::SharedEdge { f, g } => {
            // Why: a face without a third distinct index is the shared edge itself, so
            // everything it shares with the other face is on that edge.
            if f[2] == f[0] || g[2] == g[0] {
                return false;
            }
            let pts = [p(f[0]), p(f[1]), p(f[2]), p(g[2])];
            if needs_rescale(&pts) {
                shared_edge_intersect(rescaled(pts).each_ref())
            } else {
                shared_edge_intersect(pts)
            }
        }
        // Why: two faces on the same corners overlap everywhere (DESIGN.md counts them).
        PairTopology::Duplicate => true,
    }
}

/// Faces `(a, b, c)` and `(a, d, e)` sharing exactly the vertex `a`: do they meet at a
/// point other than `a`? `pts = [a, b, c, d, e]`, already range-normalized.
///
/// Why this suffices: near `a` each closed triangle coincides with its tangent cone at
/// `a`, so by convexity they meet elsewhere iff the cones `cone(b−a, c−a)` and
/// `cone(d−a, e−a)` share a non-zero vector. For two proper triangles this is
/// equivalent to "edge `bc` meets triangle `ade` or edge `de` meets triangle `abc`":
/// a far end `y ≠ a` of the convex set `f ∩ g` lies on the boundary of a face, so on
/// `bc`, on `de`, or on an edge through `a`; in the last case the two faces run along
/// that edge together and `y` is its far corner `b`, `c`, `d` or `e` — on `bc` or `de`
/// again. The common straddling case needs no more than the four plane-side signs
/// (see the comment in the body); zero-area faces are compared as cones of rays.
#[inline]
fn shared_vertex_intersect(pts: [&Point; 5]) -> bool {
    let [a, b, c, d, e] = pts;
    // Fast rejection: d, e strictly on one side of plane abc leave only `a` of face
    // ade in that plane (and symmetrically). A degenerate face gives Zero signs here.
    let pf = PlaneSide::new(a, b, c);
    let od = pf.side(d);
    let oe = pf.side(e);
    if od == oe && od != Zero {
        return false;
    }
    let pg = PlaneSide::new(a, d, e);
    let ob = pg.side(b);
    let oc = pg.side(c);
    if ob == oc && ob != Zero {
        return false;
    }
    // Generic straddling case, decided by the four signs alone. Here od = −oe and
    // ob = −oc, so the planes meet in a line L through a; f ∩ L = [a, x_f] with x_f
    // inside bc and g ∩ L = [a, x_g] with x_g inside de. They overlap beyond a iff x_g
    // lies in f's angle at a, i.e. on c's side of line ab and on b's side of line ac.
    // Within plane f those sides are the sides of the planes abd and acd, and since
    // x_g = d + t(e−d), t ∈ (0,1): side_abd(x_g) = sign orient3d(a,b,d,e) = ob,
    // side_abd(c) = orient3d(a,b,d,c) = −od, side_acd(x_g) = oc, side_acd(b) = od.
    // Both conditions (ob = −od, oc = od) are the same one because ob = −oc.
    if od != Zero && oe != Zero && ob != Zero && oc != Zero {
        return oc == od;
    }
    let f_flat = od == Zero && oe == Zero && is_degenerate_triangle(a, b, c);
    let g_flat = ob == Zero && oc == Zero && is_degenerate_triangle(a, d, e);
    match (f_flat, g_flat) {
        (false, false) => {
            segment_meets_triangle(b, c, [a, d, e], ob, oc)
                || segment_meets_triangle(d, e, [a, b, c], od, oe)
        }
        // Why: a zero-area face's cone at `a` is the union of the rays towards its
        // other corners (a ray, or a line when `a` is inside the segment).
        (true, false) => rays_from(a, [b, c]).any(|r| ray_in_wedge(a, r, d, e)),
        (false, true) => rays_from(a, [d, e]).any(|r| ray_in_wedge(a, r, b, c)),
        (true, true) => {
            rays_from(a, [b, c]).any(|r| rays_from(a, [d, e]).any(|s| same_ray(a, r, s)))
        }
    }
}

/// Faces `(a, b, c)` and `(a, b, d)` sharing exactly the edge `ab`, each with a third
/// distinct corner: do they share a point off the segment `ab`? `pts = [a, b, c, d]`,
/// range-normalized.
#[inline]
fn shared_edge_intersect(pts: [&Point; 4]) -> bool {
    let [a, b, c, d] = pts;
    // Why: not coplanar means both faces are proper triangles in different planes,
    // which meet exactly in the line ab, and each meets that line in the edge ab.
    if orient3d_in_range(a, b, c, d) != Zero {
        return false;
    }
    // the sides of c and d from line ab in the three coordinate projections
    let sc = Axis::ALL.map(|k| orient2d_projected(a, b, c, k));
    let sd = Axis::ALL.map(|k| orient2d_projected(a, b, d, k));
    let f_flat = sc == [Zero; 3];
    let g_flat = sd == [Zero; 3];
    match (f_flat, g_flat) {
        (false, false) => {
            // Why: coplanar proper triangles on the same side of line ab overlap near
            // the edge's interior; on opposite sides they meet only in ab. A projection
            // where abc keeps its area is injective on the common plane, so there d is
            // off line ab too and the two signs compare the sides.
            let k = (0..3).find(|&k| sc[k] != Zero).unwrap_or(0);
            sc[k] == sd[k]
        }
        // Why: a proper triangle meets the line ab only in its edge ab, so a segment
        // on that line shares nothing else with it.
        (true, false) | (false, true) => false,
        (true, true) => {
            // Both are segments on line ab: they overlap beyond ab iff c and d stick out
            // past the same end. Compared along an axis the line is not perpendicular
            // to (coordinate comparisons are exact).
            let k = (0..3).find(|&k| a[k] != b[k]).unwrap_or(0);
            let (lo, hi) = if a[k] < b[k] { (a[k], b[k]) } else { (b[k], a[k]) };
            (c[k] > hi && d[k] > hi) || (c[k] < lo && d[k] < lo)
        }
    }
}

/// Do the closed triangles `p` and `q` share a point?
///
/// `p`, `q` are `3×3` (rows are corners). A zero-area triangle is the segment or point
/// it is. Exact (see [`crate::predicates`] for the coordinate range); the answer is
/// symmetric and independent of corner order.
///
/// Non-coplanar proper triangles follow Guigue–Devillers: reject when one triangle is
/// strictly on one side of the other's plane, otherwise permute so that the lone
/// vertex of each triangle is on the positive side and compare the two intervals on
/// the planes' common line with two more orientations. Coplanar or degenerate pairs
/// go to a dispatch on what each triangle is (triangle, segment or point).
pub fn triangles_intersect(p: &[[f64; 3]; 3], q: &[[f64; 3]; 3]) -> bool {
    triangles_intersect_refs([&p[0], &p[1], &p[2], &q[0], &q[1], &q[2]])
}

/// [`triangles_intersect`] on the six corners `p1 q1 r1 p2 q2 r2`.
#[inline]
fn triangles_intersect_refs(pts: [&Point; 6]) -> bool {
    if needs_rescale(&pts) {
        let q = rescaled(pts);
        return triangles_intersect_in_range(q.each_ref());
    }
    triangles_intersect_in_range(pts)
}

fn triangles_intersect_in_range(pts: [&Point; 6]) -> bool {
    let [p1, q1, r1, p2, q2, r2] = pts;
    let plane1 = PlaneSide::new(p1, q1, r1);
    let d2 = [plane1.side(p2), plane1.side(q2), plane1.side(r2)];
    if strictly_one_side(d2) {
        return false;
    }
    let plane2 = PlaneSide::new(p2, q2, r2);
    let d1 = [plane2.side(p1), plane2.side(q1), plane2.side(r1)];
    if strictly_one_side(d1) {
        return false;
    }
    // Why: all-zero signs mean the other triangle lies in this one's plane, or this one
    // is degenerate (no plane): Guigue–Devillers assumes neither.
    if d1 == [Zero; 3] || d2 == [Zero; 3] {
        return hulls_intersect(&[*p1, *q1, *r1], &[*p2, *q2, *r2]);
    }
    guigue_devillers([p1, q1, r1], [p2, q2, r2], d1, d2)
}

fn strictly_one_side(d: [Orientation; 3]) -> bool {
    d[0] != Zero && d[0] == d[1] && d[0] == d[2]
}

/// Guigue–Devillers `tri_tri_overlap_test_3d` for proper, non-coplanar triangles that
/// straddle each other's plane. `d1` are the sides of triangle 1's corners w.r.t.
/// plane 2, `d2` those of triangle 2's corners w.r.t. plane 1 (our sign convention:
/// `dp1 = orient3d(p2, q2, r2, p1)`, which equals the paper's `(p1−r2)·N2`).
fn guigue_devillers(
    t1: [&Point; 3],
    t2: [&Point; 3],
    d1: [Orientation; 3],
    d2: [Orientation; 3],
) -> bool {
    let [p1, q1, r1] = t1;
    let [p2, q2, r2] = t2;
    let [dp1, dq1, dr1] = d1;
    let [dp2, dq2, dr2] = d2;
    // Permute triangle 1 so that its first corner is alone on its side of plane 2
    // (positive after possibly swapping q2, r2, which flips plane 2's orientation).
    match (dp1, dq1, dr1) {
        (Positive, Positive, _) => {
            tri_tri_3d([r1, p1, q1], [p2, r2, q2], [dp2, dr2, dq2])
        }
        (Positive, _, Positive) => {
            tri_tri_3d([q1, r1, p1], [p2, r2, q2], [dp2, dr2, dq2])
        }
        (Positive, _, _) => tri_tri_3d([p1, q1, r1], [p2, q2, r2], [dp2, dq2, dr2]),
        (Negative, Negative, _) => {
            tri_tri_3d([r1, p1, q1], [p2, q2, r2], [dp2, dq2, dr2])
        }
        (Negative, _, Negative) => {
            tri_tri_3d([q1, r1, p1], [p2, q2, r2], [dp2, dq2, dr2])
        }
        (Negative, _, _) => tri_tri_3d([p1, q1, r1], [p2, r2, q2], [dp2, dr2, dq2]),
        (Zero, Negative, Zero | Positive) => {
            tri_tri_3d([q1, r1, p1], [p2, r2, q2], [dp2, dr2, dq2])
        }
        (Zero, Negative, Negative) => {
            tri_tri_3d([p1, q1, r1], [p2, q2, r2], [dp2, dq2, dr2])
        }
        (Zero, Positive, Positive) => {
            tri_tri_3d([p1, q1, r1], [p2, r2, q2], [dp2, dr2, dq2])
        }
        (Zero, Positive, Zero | Negative) => {
            tri_tri_3d([q1, r1, p1], [p2, q2, r2], [dp2, dq2, dr2])
        }
        (Zero, Zero, Positive) => tri_tri_3d([r1, p1, q1], [p2, q2, r2], [dp2, dq2, dr2]),
        (Zero, Zero, Negative) => tri_tri_3d([r1, p1, q1], [p2, r2, q2], [dp2, dr2, dq2]),
        // excluded by the caller (triangle 1 in plane 2)
        (Zero, Zero, Zero) => false,
    }
}

/// The paper's `TRI_TRI_3D`: permute triangle 2 so that its first corner is alone on
/// its side of plane 1, then compare the intervals.
fn tri_tri_3d(t1: [&Point; 3], t2: [&Point; 3], d2: [Orientation; 3]) -> bool {
    let [p1, q1, r1] = t1;
    let [p2, q2, r2] = t2;
    match (d2[0], d2[1], d2[2]) {
        (Positive, Positive, _) => check_min_max([p1, r1, q1], [r2, p2, q2]),
        (Positive, _, Positive) => check_min_max([p1, r1, q1], [q2, r2, p2]),
        (Positive, _, _) => check_min_max([p1, q1, r1], [p2, q2, r2]),
        (Negative, Negative, _) => check_min_max([p1, q1, r1], [r2, p2, q2]),
        (Negative, _, Negative) => check_min_max([p1, q1, r1], [q2, r2, p2]),
        (Negative, _, _) => check_min_max([p1, r1, q1], [p2, q2, r2]),
        (Zero, Negative, Zero | Positive) => check_min_max([p1, r1, q1], [q2, r2, p2]),
        (Zero, Negative, Negative) => check_min_max([p1, q1, r1], [p2, q2, r2]),
        (Zero, Positive, Positive) => check_min_max([p1, r1, q1], [p2, q2, r2]),
        (Zero, Positive, Zero | Negative) => check_min_max([p1, q1, r1], [q2, r2, p2]),
        (Zero, Zero, Positive) => check_min_max([p1, q1, r1], [r2, p2, q2]),
        (Zero, Zero, Negative) => check_min_max([p1, r1, q1], [r2, p2, q2]),
        // excluded by the caller (triangle 2 in plane 1)
        (Zero, Zero, Zero) => false,
    }
}

/// The paper's `CHECK_MIN_MAX`: with `p1`, `p2` alone on the positive sides, the two
/// intervals on the common line overlap iff neither of these orientations is positive.
fn check_min_max(t1: [&Point; 3], t2: [&Point; 3]) -> bool {
    let [p1, q1, r1] = t1;
    let [p2, q2, r2] = t2;
    orient3d_in_range(q1, p2, p1, q2) != Positive
        && orient3d_in_range(p1, p2, r1, r2) != Positive
}

/// A closed triangle reduced to what it is geometrically.
#[derive(Clone, Copy, Debug)]
enum Shape {
    /// Non-collinear corners.
    Triangle([Point; 3]),
    /// Collinear, not all equal: the two extreme corners.
    Segment(Point, Point),
    /// All three corners equal.
    Point(Point),
}

fn shape_of(t: &[Point; 3]) -> Shape {
    if !is_degenerate_triangle(&t[0], &t[1], &t[2]) {
        return Shape::Triangle(*t);
    }
    // Along an axis where the corners are not all equal the (common) line is not
    // perpendicular to it, so that coordinate orders the collinear corners.
    match (0..3).find(|&k| t[0][k] != t[1][k] || t[0][k] != t[2][k]) {
        None => Shape::Point(t[0]),
        Some(k) => {
            let lo = (0..3).fold(0, |m, i| if t[i][k] < t[m][k] { i } else { m });
            let hi = (0..3).fold(0, |m, i| if t[i][k] > t[m][k] { i } else { m });
            Shape::Segment(t[lo], t[hi])
        }
    }
}

/// Closed triangles that are coplanar, or at least one of them degenerate: dispatch
/// on what they are (triangle, segment, point). Inputs range-normalized.
fn hulls_intersect(p: &[Point; 3], q: &[Point; 3]) -> bool {
    match (shape_of(p), shape_of(q)) {
        (Shape::Triangle(t), Shape::Triangle(u)) => coplanar_triangles_intersect(&t, &u),
        (Shape::Triangle(t), Shape::Segment(s0, s1))
        | (Shape::Segment(s0, s1), Shape::Triangle(t)) => {
            let plane = PlaneSide::new(&t[0], &t[1], &t[2]);
            segment_meets_triangle(
                &s0,
                &s1,
                [&t[0], &t[1], &t[2]],
                plane.side(&s0),
                plane.side(&s1),
            )
        }
        (Shape::Triangle(t), Shape::Point(x)) | (Shape::Point(x), Shape::Triangle(t)) => {
            orient3d_in_range(&t[0], &t[1], &t[2], &x) == Zero && {
                let axis = nonzero_projection(&t[0], &t[1], &t[2]);
                point_in_triangle_2d(&x, &t, axis)
            }
        }
        (Shape::Segment(s0, s1), Shape::Segment(t0, t1)) => {
            segments_intersect(&s0, &s1, &t0, &t1)
        }
        (Shape::Segment(s0, s1), Shape::Point(x))
        | (Shape::Point(x), Shape::Segment(s0, s1)) => {
            is_degenerate_triangle(&s0, &s1, &x) && in_box(&x, &s0, &s1)
        }
        (Shape::Point(x), Shape::Point(y)) => x == y,
    }
}

/// Two proper coplanar triangles, in the projection where `t` has non-zero area
/// (injective on the common plane): the closed triangles meet iff an edge of one
/// crosses an edge of the other or one contains a corner of the other.
fn coplanar_triangles_intersect(t: &[Point; 3], u: &[Point; 3]) -> bool {
    let axis = nonzero_projection(&t[0], &t[1], &t[2]);
    let t2 = t.map(|x| project(&x, axis));
    let u2 = u.map(|x| project(&x, axis));
    for i in 0..3 {
        for j in 0..3 {
            if intersection_test_segment_segment_2d(
                &t2[i],
                &t2[(i + 1) % 3],
                &u2[j],
                &u2[(j + 1) % 3],
            ) {
                return true;
            }
        }
    }
    point_in_triangle(&t2[0], &u2) || point_in_triangle(&u2[0], &t2)
}

/// Does the closed segment `st` meet the proper triangle `t`? `os`, `ot` are
/// `orient3d(t, s)`, `orient3d(t, t_end)` (already computed by the callers).
fn segment_meets_triangle(
    s: &Point,
    e: &Point,
    t: [&Point; 3],
    os: Orientation,
    oe: Orientation,
) -> bool {
    if os == oe && os != Zero {
        return false;
    }
    let [a, b, c] = t;
    if os == Zero && oe == Zero {
        // Why: the segment lies in the triangle's plane; decide in 2-D.
        let axis = nonzero_projection(a, b, c);
        let tri = [project(a, axis), project(b, axis), project(c, axis)];
        let (s2, e2) = (project(s, axis), project(e, axis));
        return point_in_triangle(&s2, &tri)
            || point_in_triangle(&e2, &tri)
            || (0..3).any(|i| {
                intersection_test_segment_segment_2d(&s2, &e2, &tri[i], &tri[(i + 1) % 3])
            });
    }
    // The line se crosses the plane at one point of the segment; it lies in the closed
    // triangle iff the line passes on the same side of (or through) all three edges.
    let x = orient3d_in_range(s, e, a, b);
    let y = orient3d_in_range(s, e, b, c);
    if x != Zero && y != Zero && x != y {
        return false;
    }
    let z = orient3d_in_range(s, e, c, a);
    !((x == Positive || y == Positive) && z == Negative
        || (x == Negative || y == Negative) && z == Positive)
}

/// Closed segments `st`, `uv` in 3-D (each possibly a single point).
fn segments_intersect(s: &Point, t: &Point, u: &Point, v: &Point) -> bool {
    if orient3d_in_range(s, t, u, v) != Zero {
        return false;
    }
    // Coplanar: project where some triple of the four points has non-zero area (the
    // projection is then injective on their plane); if none has, they are collinear.
    for axis in Axis::ALL {
        let nonflat = orient2d_projected(s, t, u, axis) != Zero
            || orient2d_projected(s, t, v, axis) != Zero
            || orient2d_projected(u, v, s, axis) != Zero
            || orient2d_projected(u, v, t, axis) != Zero;
        if nonflat {
            return intersection_test_segment_segment_2d(
                &project(s, axis),
                &project(t, axis),
                &project(u, axis),
                &project(v, axis),
            );
        }
    }
    boxes_overlap(s, t, u, v)
}

/// Is 2-D point `x` in the closed proper triangle `t`?
fn point_in_triangle(x: &[f64; 2], t: &[[f64; 2]; 3]) -> bool {
    let s = orient2d(&t[0], &t[1], &t[2]);
    (0..3).all(|i| {
        let o = orient2d(&t[i], &t[(i + 1) % 3], x);
        o == s || o == Zero
    })
}

fn point_in_triangle_2d(x: &Point, t: &[Point; 3], axis: Axis) -> bool {
    point_in_triangle(&project(x, axis), &t.map(|p| project(&p, axis)))
}

/// A projection along which the proper triangle `abc` keeps non-zero area. Tries the
/// float normal's dominant axis first (a speed hint only: the choice is confirmed by
/// the exact sign, and any injective projection gives the same answers).
fn nonzero_projection(a: &Point, b: &Point, c: &Point) -> Axis {
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let n = [
        (u[1] * v[2] - u[2] * v[1]).abs(),
        (u[2] * v[0] - u[0] * v[2]).abs(),
        (u[0] * v[1] - u[1] * v[0]).abs(),
    ];
    let mut order = Axis::ALL;
    order.sort_by(|x, y| n[*y as usize].total_cmp(&n[*x as usize]));
    order.into_iter().find(|&k| orient2d_projected(a, b, c, k) != Zero).unwrap_or(Axis::Z)
}

/// Is `x` in the box spanned by `s`, `t`?
fn in_box(x: &Point, s: &Point, t: &Point) -> bool {
    (0..3).all(|k| s[k].min(t[k]) <= x[k] && x[k] <= s[k].max(t[k]))
}

/// Do the boxes spanned by `st` and `uv` overlap (closed)?
fn boxes_overlap(s: &Point, t: &Point, u: &Point, v: &Point) -> bool {
    (0..3).all(|k| s[k].min(t[k]) <= u[k].max(v[k]) && u[k].min(v[k]) <= s[k].max(t[k]))
}

/// The far ends of the rays from `a` towards `ends` (skipping ends equal to `a`).
fn rays_from<'p>(
    a: &'p Point,
    ends: [&'p Point; 2],
) -> impl Iterator<Item = &'p Point> + 'p {
    ends.into_iter().filter(move |r| *r != a)
}

/// Is the ray `a→r` in the closed wedge `cone(d−a, e−a)` of the proper triangle `ade`?
fn ray_in_wedge(a: &Point, r: &Point, d: &Point, e: &Point) -> bool {
    if orient3d_in_range(a, d, e, r) != Zero {
        return false;
    }
    let axis = nonzero_projection(a, d, e);
    let s = orient2d_projected(a, d, e, axis);
    let o1 = orient2d_projected(a, d, r, axis);
    let o2 = orient2d_projected(a, r, e, axis);
    (o1 == s || o1 == Zero) && (o2 == s || o2 == Zero)
}

/// Are the rays `a→r` and `a→s` (`r, s ≠ a`) the same ray?
fn same_ray(a: &Point, r: &Point, s: &Point) -> bool {
    if !is_degenerate_triangle(a, r, s) {
        return false;
    }
    // Collinear: compare directions on an axis where r differs from a (then s does too).
    match (0..3).find(|&k| r[k] != a[k]) {
        Some(k) => (r[k] > a[k]) == (s[k] > a[k]),
        None => false,
    }
}

#[cfg(test)]
mod tests {
    //! Oracles, fixtures, property tests and real-mesh counts.
    //!
    //! Two oracles, both independent of the production case split:
    //! * [`oracle`]: closed hulls meet iff an edge of one meets the other (non-coplanar),
    //!   or no separating edge line exists (coplanar, separating-axis theorem); built
    //!   from orientation signs, for arbitrary floats, without shared-index semantics.
    //! * [`lp`]: exact rational linear programming on integer coordinates. The closed
    //!   triangles' intersection is `{x = Σλᵢfᵢ = Σμⱼgⱼ, λ, μ ≥ 0, Σλ = Σμ = 1}`; a linear
    //!   objective attains its maximum at a basic feasible solution, so enumerating the
    //!   bases decides feasibility and "is there a common point off the shared vertex /
    //!   edge" (by maximizing finitely many linear functionals) exactly.

    use super::*;
    use crate::predicates::orient3d;
    use proptest::prelude::*;

    /// The orientation-sign oracle on closed (possibly degenerate) triangles.
    mod oracle {
        use super::*;

        fn flat(t: &[Point; 3]) -> bool {
            Axis::ALL.iter().all(|&k| orient2d_projected(&t[0], &t[1], &t[2], k) == Zero)
        }

        fn edges(t: &[Point; 3]) -> [(Point, Point); 3] {
            [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])]
        }

        pub fn hulls(p: &[Point; 3], q: &[Point; 3]) -> bool {
            match (flat(p), flat(q)) {
                (false, false) => {
                    let coplanar =
                        q.iter().all(|x| orient3d(&p[0], &p[1], &p[2], x) == Zero);
                    if coplanar {
                        coplanar_sat(p, q)
                    } else {
                        edges(p).iter().any(|(s, e)| seg_tri(s, e, q))
                            || edges(q).iter().any(|(s, e)| seg_tri(s, e, p))
                    }
                }
                (true, false) => edges(p).iter().any(|(s, e)| seg_tri(s, e, q)),
                (false, true) => edges(q).iter().any(|(s, e)| seg_tri(s, e, p)),
                (true, true) => edges(p)
                    .iter()
                    .any(|(s, e)| edges(q).iter().any(|(u, v)| seg_seg(s, e, u, v))),
            }
        }

        fn axis_of(t: &[Point; 3]) -> Axis {
            let k = Axis::ALL
                .iter()
                .find(|&&k| orient2d_projected(&t[0], &t[1], &t[2], k) != Zero);
            *k.unwrap_or(&Axis::Z)
        }

        /// Coplanar proper triangles are disjoint iff one has an edge whose line has
        /// the other triangle strictly outside.
        fn coplanar_sat(p: &[Point; 3], q: &[Point; 3]) -> bool {
            let axis = axis_of(p);
            let p2 = p.map(|x| project(&x, axis));
            let q2 = q.map(|x| project(&x, axis));
            let separates = |t: &[[f64; 2]; 3], u: &[[f64; 2]; 3]| {
                (0..3).any(|i| {
                    let (a, b, c) = (&t[i], &t[(i + 1) % 3], &t[(i + 2) % 3]);
                    let inside = orient2d(a, b, c);
                    u.iter().all(|x| orient2d(a, b, x) == inside.reversed())
                })
            };
            !(separates(&p2, &q2) || separates(&q2, &p2))
        }

        /// Closed segment `se` (maybe a point) against proper triangle `t`.
        pub fn seg_tri(s: &Point, e: &Point, t: &[Point; 3]) -> bool {
            let os = orient3d(&t[0], &t[1], &t[2], s);
            let oe = orient3d(&t[0], &t[1], &t[2], e);
            if os == oe && os != Zero {
                return false;
            }
            if os == Zero && oe == Zero {
                // separating-axis test in the plane: triangle edges, and the segment's line
                let axis = axis_of(t);
                let t2 = t.map(|x| project(&x, axis));
                let (s2, e2) = (project(s, axis), project(e, axis));
                let by_edge = (0..3).any(|i| {
                    let (a, b, c) = (&t2[i], &t2[(i + 1) % 3], &t2[(i + 2) % 3]);
                    let out = orient2d(a, b, c).reversed();
                    orient2d(a, b, &s2) == out && orient2d(a, b, &e2) == out
                });
                let by_line = s2 != e2 && {
                    let o: Vec<_> = t2.iter().map(|x| orient2d(&s2, &e2, x)).collect();
                    o[0] != Zero && o.iter().all(|&x| x == o[0])
                };
                return !(by_edge || by_line);
            }
            let o = [
                orient3d(s, e, &t[0], &t[1]),
                orient3d(s, e, &t[1], &t[2]),
                orient3d(s, e, &t[2], &t[0]),
            ];
            !(o.contains(&Positive) && o.contains(&Negative))
        }

        fn on_segment(x: &Point, s: &Point, e: &Point) -> bool {
            flat(&[*s, *e, *x])
                && (0..3).all(|k| s[k].min(e[k]) <= x[k] && x[k] <= s[k].max(e[k]))
        }

        /// Closed segments meet iff an endpoint lies on the other, or they cross
        /// properly (seen in a projection where all four orientations are non-zero).
        pub fn seg_seg(s: &Point, e: &Point, u: &Point, v: &Point) -> bool {
            if on_segment(s, u, v)
                || on_segment(e, u, v)
                || on_segment(u, s, e)
                || on_segment(v, s, e)
            {
                return true;
            }
            if orient3d(s, e, u, v) != Zero {
                return false;
            }
            Axis::ALL.iter().any(|&k| {
                let o = [
                    orient2d_projected(s, e, u, k),
                    orient2d_projected(s, e, v, k),
                    orient2d_projected(u, v, s, k),
                    orient2d_projected(u, v, e, k),
                ];
                !o.contains(&Zero) && o[0] != o[1] && o[2] != o[3]
            })
        }
    }

    /// Exact rational LP oracle for integer coordinates (`|c| ≤ 2^12`).
    mod lp {
        use super::*;

        #[derive(Clone, Copy, Debug, PartialEq)]
        struct Q(i128, i128); // numerator, positive denominator

        fn gcd(a: i128, b: i128) -> i128 {
            if b == 0 {
                a.abs()
            } else {
                gcd(b, a % b)
            }
        }

        impl Q {
            fn new(n: i128, d: i128) -> Q {
                let g = gcd(n, d).max(1);
                let s = if d < 0 { -1 } else { 1 };
                Q(s * n / g, s * d / g)
            }
            fn int(n: i128) -> Q {
                Q(n, 1)
            }
            fn sub(self, o: Q) -> Q {
                let n = self.0.checked_mul(o.1).and_then(|x| x.checked_sub(o.0 * self.1));
                Q::new(
                    n.expect("LP oracle overflow"),
                    self.1.checked_mul(o.1).expect("overflow"),
                )
            }
            fn add(self, o: Q) -> Q {
                self.sub(Q(-o.0, o.1))
            }
            fn mul(self, o: Q) -> Q {
                let n = self.0.checked_mul(o.0).expect("LP oracle overflow");
                Q::new(n, self.1.checked_mul(o.1).expect("LP oracle overflow"))
            }
            fn div(self, o: Q) -> Q {
                self.mul(Q::new(o.1, o.0))
            }
            fn is_zero(self) -> bool {
                self.0 == 0
            }
        }

        fn to_int(p: &Point) -> [i128; 3] {
            p.map(|c| {
                assert!(
                    c == c.trunc() && c.abs() <= 4096.0,
                    "LP oracle needs small integers"
                );
                c as i128
            })
        }

        /// All basic feasible solutions `(λ, μ)` of the intersection LP.
        fn vertices(f: &[Point; 3], g: &[Point; 3]) -> Vec<[Q; 6]> {
            let (fi, gi) = (f.map(|p| to_int(&p)), g.map(|p| to_int(&p)));
            // columns: λ0..2 then μ0..2; rows: Σλ=1, Σμ=1, coordinates k: Σλf - Σμg = 0
            let mut a = [[0i128; 6]; 5];
            for j in 0..3 {
                a[0][j] = 1;
                a[1][3 + j] = 1;
                for k in 0..3 {
                    a[2 + k][j] = fi[j][k];
                    a[2 + k][3 + j] = -gi[j][k];
                }
            }
            let b = [1i128, 1, 0, 0, 0];
            let mut out = Vec::new();
            for mask in 1u32..64 {
                let cols: Vec<usize> = (0..6).filter(|&j| mask >> j & 1 == 1).collect();
                if cols.len() > 5 {
                    continue;
                }
                // augmented matrix, Gauss–Jordan over Q
                let mut m: Vec<Vec<Q>> = (0..5)
                    .map(|r| {
                        let mut row: Vec<Q> =
                            cols.iter().map(|&c| Q::int(a[r][c])).collect();
                        row.push(Q::int(b[r]));
                        row
                    })
                    .collect();
                let n = cols.len();
                let mut rank = 0;
                let mut ok = true;
                for c in 0..n {
                    let Some(piv) = (rank..5).find(|&r| !m[r][c].is_zero()) else {
                        ok = false; // dependent columns
                        break;
                    };
                    m.swap(rank, piv);
                    let pv = m[rank][c];
                    for x in m[rank].iter_mut() {
                        *x = x.div(pv);
                    }
                    let pivot_row = m[rank].clone();
                    for (r, row) in m.iter_mut().enumerate() {
                        if r != rank && !row[c].is_zero() {
                            let fct = row[c];
                            for (x, p) in row.iter_mut().zip(&pivot_row) {
                                *x = x.sub(fct.mul(*p));
                            }
                        }
                    }
                    rank += 1;
                }
                if !ok || (rank..5).any(|r| !m[r][n].is_zero()) {
                    continue;
                }
                let mut x = [Q::int(0); 6];
                for (i, &c) in cols.iter().enumerate() {
                    x[c] = m[i][n];
                }
                if x.iter().all(|q| q.0 >= 0) {
                    out.push(x);
                }
            }
            out
        }

        /// Maximum of `w·(x − o)` over the intersection, if non-empty (`x = Σλᵢfᵢ`).
        fn max_of(
            vs: &[[Q; 6]],
            f: &[Point; 3],
            w: [i128; 3],
            o: [i128; 3],
        ) -> Option<Q> {
            let fi = f.map(|p| to_int(&p));
            vs.iter()
                .map(|x| {
                    let mut s = Q::int(0);
                    for k in 0..3 {
                        let xk = (0..3).fold(Q::int(0), |acc, j| {
                            acc.add(x[j].mul(Q::int(fi[j][k])))
                        });
                        s = s.add(Q::int(w[k]).mul(xk.sub(Q::int(o[k]))));
                    }
                    s
                })
                .reduce(|a, b| if a.sub(b).0 >= 0 { a } else { b })
        }

        /// Do the closed triangles share a point?
        pub fn triangles(f: &[Point; 3], g: &[Point; 3]) -> bool {
            !vertices(f, g).is_empty()
        }

        /// The mesh semantics, from indices: shared distinct vertices decide which
        /// points are excluded (none, one point, one segment), duplicates count.
        pub fn faces(pos: &[Point], f: [u32; 3], g: [u32; 3]) -> bool {
            let (mut fs, mut gs) = (f, g);
            fs.sort();
            gs.sort();
            if fs == gs {
                return true;
            }
            let mut shared: Vec<u32> =
                f.iter().copied().filter(|x| g.contains(x)).collect();
            shared.sort();
            shared.dedup();
            let tri = |h: [u32; 3]| h.map(|i| pos[i as usize]);
            let (ft, gt) = (tri(f), tri(g));
            let vs = vertices(&ft, &gt);
            if vs.is_empty() {
                return false;
            }
            let gt0 = |w: [i128; 3], o: [i128; 3]| {
                max_of(&vs, &ft, w, o).is_some_and(|m| m.0 > 0)
            };
            match shared.len() {
                0 => true,
                1 => {
                    // a common point ≠ a ⇔ some ±coordinate exceeds a's
                    let a = to_int(&pos[shared[0] as usize]);
                    (0..3).any(|k| {
                        let mut e = [0; 3];
                        e[k] = 1;
                        gt0(e, a) || gt0(e.map(|x| -x), a)
                    })
                }
                _ => {
                    let a = to_int(&pos[shared[0] as usize]);
                    let b = to_int(&pos[shared[1] as usize]);
                    let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
                    // off the line: (b−a)×(x−a) ≠ 0, i.e. some (e_k×d)·(x−a) ≠ 0
                    let off = (0..3).any(|k| {
                        let mut e = [0; 3];
                        e[k] = 1;
                        let n = [
                            e[1] * d[2] - e[2] * d[1],
                            e[2] * d[0] - e[0] * d[2],
                            e[0] * d[1] - e[1] * d[0],
                        ];
                        gt0(n, a) || gt0(n.map(|x| -x), a)
                    });
                    // on the line but past b or past a
                    off || gt0(d, b) || gt0(d.map(|x| -x), a)
                }
            }
        }
    }

    fn pt(v: [i32; 3]) -> Point {
        v.map(f64::from)
    }

    /// Positions from a pool of points, welded (equal points share the first index),
    /// and the two faces remapped accordingly.
    fn weld_pool(
        pool: &[[i32; 3]],
        f: [u32; 3],
        g: [u32; 3],
    ) -> (Vec<Point>, [u32; 3], [u32; 3]) {
        let pos: Vec<Point> = pool.iter().map(|&v| pt(v)).collect();
        let first =
            |i: u32| pos.iter().position(|p| *p == pos[i as usize]).unwrap_or(0) as u32;
        (pos.clone(), f.map(first), g.map(first))
    }

    fn ipoint(r: i32) -> impl Strategy<Value = [i32; 3]> {
        [-r..=r, -r..=r, -r..=r]
    }

    fn rot(h: [u32; 3], k: usize) -> [u32; 3] {
        [h[k % 3], h[(k + 1) % 3], h[(k + 2) % 3]]
    }

    /// Applies `x ↦ s·M x + t` to every position.
    fn transform(pos: &[Point], m: [[i32; 3]; 3], s: f64, t: [i32; 3]) -> Vec<Point> {
        pos.iter()
            .map(|p| {
                let mut q = [0.0; 3];
                for (r, qr) in q.iter_mut().enumerate() {
                    let mp = (0..3).map(|c| f64::from(m[r][c]) * p[c]).sum::<f64>();
                    *qr = mp * s + f64::from(t[r]);
                }
                q
            })
            .collect()
    }

    const ID: [[i32; 3]; 3] = [[1, 0, 0], [0, 1, 0], [0, 0, 1]];

    fn check_invariance(pos: &[Point], f: [u32; 3], g: [u32; 3]) -> bool {
        let r = faces_intersect(pos, f, g);
        for k in 0..3 {
            assert_eq!(faces_intersect(pos, rot(f, k), g), r, "rotate f {k}");
            assert_eq!(faces_intersect(pos, f, rot(g, k)), r, "rotate g {k}");
        }
        assert_eq!(faces_intersect(pos, g, f), r, "swap");
        assert_eq!(faces_intersect(pos, [f[0], f[2], f[1]], g), r, "flip f");
        assert_eq!(faces_intersect(pos, f, [g[2], g[1], g[0]]), r, "flip g");
        r
    }

    proptest! {
        #![proptest_config(ProptestConfig {
            // PROPTEST_CASES=… raises it for a long run
            cases: std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(3000),
            failure_persistence: None,
            ..ProptestConfig::default()
        })]

        /// Small integer triangles: lots of touching, coplanar and degenerate pairs.
        #[test]
        fn small_integer_pairs_agree(
            p in [ipoint(2), ipoint(2), ipoint(2)],
            q in [ipoint(2), ipoint(2), ipoint(2)],
        ) {
            let (p, q) = (p.map(pt), q.map(pt));
            let got = triangles_intersect(&p, &q);
            prop_assert_eq!(got, oracle::hulls(&p, &q), "oracle {:?} {:?}", p, q);
            prop_assert_eq!(got, lp::triangles(&p, &q), "lp {:?} {:?}", p, q);
            prop_assert_eq!(triangles_intersect(&q, &p), got);
        }

        /// Coplanar pairs in a generic plane: z = 0 mapped by an integer matrix.
        #[test]
        fn coplanar_pairs_agree(
            p in [[-4..=4i32, -4..=4], [-4..=4, -4..=4], [-4..=4, -4..=4]],
            q in [[-4..=4i32, -4..=4], [-4..=4, -4..=4], [-4..=4, -4..=4]],
            m in [[-3..=3i32, -3..=3, -3..=3], [-3..=3, -3..=3, -3..=3], [-3..=3, -3..=3, -3..=3]],
        ) {
            let lift = |v: [i32; 2]| {
                let mut r = [0.0; 3];
                for (k, rk) in r.iter_mut().enumerate() {
                    *rk = f64::from(m[k][0] * v[0] + m[k][1] * v[1]);
                }
                r
            };
            let (p, q) = (p.map(lift), q.map(lift));
            let got = triangles_intersect(&p, &q);
            prop_assert_eq!(got, oracle::hulls(&p, &q), "oracle {:?} {:?}", p, q);
            prop_assert_eq!(got, lp::triangles(&p, &q), "lp {:?} {:?}", p, q);
        }

        /// Faces from a small welded pool: shared vertices and edges, repeated
        /// indices, duplicates; checked against the LP semantics and for invariance.
        #[test]
        fn pool_faces_agree(
            pool in proptest::collection::vec(ipoint(2), 6),
            f in [0..6u32, 0..6, 0..6],
            g in [0..6u32, 0..6, 0..6],
        ) {
            let (pos, f, g) = weld_pool(&pool, f, g);
            let got = check_invariance(&pos, f, g);
            prop_assert_eq!(got, lp::faces(&pos, f, g), "{:?} {:?} {:?}", pos, f, g);
        }

        /// Forced sharing patterns (vertex / edge) with coplanar lifts.
        #[test]
        fn shared_patterns_agree(
            pts in proptest::collection::vec([-3..=3i32, -3..=3], 5),
            m in [[-2..=2i32, -2..=2, -2..=2], [-2..=2, -2..=2, -2..=2], [-2..=2, -2..=2, -2..=2]],
            lift_z in proptest::collection::vec(-1..=1i32, 5),
            edge in any::<bool>(),
        ) {
            // coplanar when lift_z is all zero; otherwise near-coplanar integer offsets
            let pool: Vec<[i32; 3]> = pts.iter().zip(&lift_z).map(|(v, &z)| {
                let mut r = [0; 3];
                for k in 0..3 {
                    r[k] = m[k][0] * v[0] + m[k][1] * v[1] + m[k][2] * z;
                }
                r
            }).collect();
            let (f, g) = if edge { ([0, 1, 2], [1, 0, 3]) } else { ([0, 1, 2], [0, 3, 4]) };
            let (pos, f, g) = weld_pool(&pool, f, g);
            let got = check_invariance(&pos, f, g);
            prop_assert_eq!(got, lp::faces(&pos, f, g), "{:?} {:?} {:?}", pos, f, g);
        }

        /// Power-of-two scaling (×2^k, k in −40..40) and integer translation keep the
        /// answer (both are exact on these small-integer positions).
        #[test]
        fn scaling_and_translation_invariant(
            pool in proptest::collection::vec(ipoint(3), 6),
            f in [0..6u32, 0..6, 0..6],
            g in [0..6u32, 0..6, 0..6],
            k in -40..40i32,
            t in ipoint(1000),
        ) {
            let (pos, f, g) = weld_pool(&pool, f, g);
            let r = faces_intersect(&pos, f, g);
            let scaled = transform(&pos, ID, 2f64.powi(k), [0; 3]);
            prop_assert_eq!(faces_intersect(&scaled, f, g), r);
            let moved = transform(&pos, ID, 1.0, t);
            prop_assert_eq!(faces_intersect(&moved, f, g), r);
            let huge = transform(&pos, ID, 2f64.powi(900 + k), [0; 3]);
            prop_assert_eq!(faces_intersect(&huge, f, g), r);
            let tiny = transform(&pos, ID, 2f64.powi(-900 + k), [0; 3]);
            prop_assert_eq!(faces_intersect(&tiny, f, g), r);
        }

        /// Dyadic "floats" (12-bit mantissas at a random binary exponent): the LP oracle
        /// runs on the integer mantissas.
        #[test]
        fn dyadic_float_faces_agree(
            pool in proptest::collection::vec(ipoint(2048), 6),
            f in [0..6u32, 0..6, 0..6],
            g in [0..6u32, 0..6, 0..6],
            e in -60..60i32,
        ) {
            let (pos, f, g) = weld_pool(&pool, f, g);
            let expect = lp::faces(&pos, f, g);
            let scaled = transform(&pos, ID, 2f64.powi(e), [0; 3]);
            prop_assert_eq!(check_invariance(&scaled, f, g), expect);
        }

        /// Full-precision random floats, and the same pairs with one corner nudged by
        /// one ulp towards the other triangle's plane.
        #[test]
        fn random_float_pairs_agree(
            p in [[-1.0..1.0f64, -1.0..1.0, -1.0..1.0], [-1.0..1.0, -1.0..1.0, -1.0..1.0], [-1.0..1.0, -1.0..1.0, -1.0..1.0]],
            q in [[-1.0..1.0f64, -1.0..1.0, -1.0..1.0], [-1.0..1.0, -1.0..1.0, -1.0..1.0], [-1.0..1.0, -1.0..1.0, -1.0..1.0]],
        ) {
            let got = triangles_intersect(&p, &q);
            prop_assert_eq!(got, oracle::hulls(&p, &q));
            prop_assert_eq!(triangles_intersect(&q, &p), got);
        }

        /// Near-coplanar floats: an integer coplanar pair, one coordinate moved by ±1 ulp.
        #[test]
        fn near_coplanar_ulp_pairs_agree(
            p in [[-4..=4i32, -4..=4], [-4..=4, -4..=4], [-4..=4, -4..=4]],
            q in [[-4..=4i32, -4..=4], [-4..=4, -4..=4], [-4..=4, -4..=4]],
            m in [[-3..=3i32, -3..=3], [-3..=3, -3..=3], [-3..=3, -3..=3]],
            which in 0..6usize,
            coord in 0..3usize,
            up in any::<bool>(),
        ) {
            let lift = |v: [i32; 2]| {
                let mut r = [0.0; 3];
                for (k, rk) in r.iter_mut().enumerate() {
                    *rk = f64::from(m[k][0] * v[0] + m[k][1] * v[1]) + 0.5;
                }
                r
            };
            let mut all = [p[0], p[1], p[2], q[0], q[1], q[2]].map(lift);
            let c = &mut all[which][coord];
            *c = if up { c.next_up() } else { c.next_down() };
            let p = [all[0], all[1], all[2]];
            let q = [all[3], all[4], all[5]];
            prop_assert_eq!(triangles_intersect(&p, &q), oracle::hulls(&p, &q), "{:?} {:?}", p, q);
        }
    }

    /// One hand-made case of `fixtures/predicates/*.txt` (format in its README.md).
    #[derive(Debug)]
    struct Case {
        name: String,
        pos: Vec<Point>,
        f: [u32; 3],
        g: [u32; 3],
        expect: bool,
    }

    /// Decimal (`f64::from_str`) or C99 hex-float `[-]0x<hex>[.<hex>]p<exp>`, exactly.
    fn parse_number(s: &str) -> Option<f64> {
        let (neg, body) = match s.strip_prefix('-') {
            Some(rest) => (true, rest),
            None => (false, s.strip_prefix('+').unwrap_or(s)),
        };
        let v = if let Some(hex) = body.strip_prefix("0x") {
            let (mant, exp) = hex.split_once('p')?;
            let (int, frac) = mant.split_once('.').unwrap_or((mant, ""));
            let m = u64::from_str_radix(&format!("{int}{frac}"), 16).ok()?;
            if m >> 53 != 0 {
                return None;
            }
            let mut k = exp.parse::<i32>().ok()? - 4 * frac.len() as i32;
            // scale in exact steps; only the last multiplication may land in subnormals
            let mut v = m as f64;
            while k < -500 {
                v *= 2f64.powi(-500);
                k += 500;
            }
            while k > 500 {
                v *= 2f64.powi(500);
                k -= 500;
            }
            v * 2f64.powi(k)
        } else {
            body.parse::<f64>().ok()?
        };
        Some(if neg { -v } else { v })
    }

    fn load_fixture(file: &str) -> Vec<Case> {
        let path = format!("{}/fixtures/predicates/{file}", env!("CARGO_MANIFEST_DIR"));
        let text =
            std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
        let mut cases: Vec<Case> = Vec::new();
        for (n, line) in text.lines().enumerate() {
            let line = line.split('#').next().unwrap_or("").trim();
            let mut w = line.split_whitespace();
            let Some(key) = w.next() else { continue };
            let rest: Vec<&str> = w.collect();
            macro_rules! bad {
                () => {
                    panic!("{path}:{}: cannot read {line:?}", n + 1)
                };
            }
            if key == "case" {
                let name = rest.first().map_or_else(|| bad!(), |s| s.to_string());
                cases.push(Case {
                    name,
                    pos: vec![],
                    f: [0; 3],
                    g: [0; 3],
                    expect: false,
                });
                continue;
            }
            let Some(c) = cases.last_mut() else { bad!() };
            match (key, rest.as_slice()) {
                ("v", [x, y, z]) => {
                    let p = [x, y, z].map(|s| parse_number(s).unwrap_or_else(|| bad!()));
                    c.pos.push(p);
                }
                ("f" | "g", [i, j, k]) => {
                    let h =
                        [i, j, k].map(|s| s.parse::<u32>().unwrap_or_else(|_| bad!()));
                    if key == "f" {
                        c.f = h;
                    } else {
                        c.g = h;
                    }
                }
                ("expect", ["true"]) => c.expect = true,
                ("expect", ["false"]) => c.expect = false,
                _ => bad!(),
            }
        }
        cases
    }

    const FIXTURES: [&str; 8] = [
        "touching.txt",
        "coplanar.txt",
        "shared_vertex.txt",
        "shared_edge.txt",
        "degenerate.txt",
        "duplicate.txt",
        "extreme.txt",
        "near_coplanar.txt",
    ];

    #[test]
    fn fixtures_hand_made_cases() {
        let mut n = 0;
        for file in FIXTURES {
            for c in load_fixture(file) {
                let ctx = format!("{file}: {}", c.name);
                for (i, p) in c.pos.iter().enumerate() {
                    assert!(!c.pos[..i].contains(p), "{ctx}: not welded");
                }
                let got = check_invariance(&c.pos, c.f, c.g);
                assert_eq!(got, c.expect, "{ctx}");
                if classify_pair(c.f, c.g) == PairTopology::Disjoint {
                    let tri = |h: [u32; 3]| h.map(|i| c.pos[i as usize]);
                    assert_eq!(
                        triangles_intersect(&tri(c.f), &tri(c.g)),
                        c.expect,
                        "{ctx}"
                    );
                    assert_eq!(
                        oracle::hulls(&tri(c.f), &tri(c.g)),
                        c.expect,
                        "{ctx}: oracle"
                    );
                }
                if c.pos.iter().flatten().all(|x| x.trunc() == *x && x.abs() <= 4096.0) {
                    assert_eq!(lp::faces(&c.pos, c.f, c.g), c.expect, "{ctx}: LP oracle");
                }
                n += 1;
            }
        }
        assert!(n >= 80, "only {n} fixture cases");
    }

    #[test]
    fn hex_floats_parse_exactly() {
        assert_eq!(parse_number("0x1p-1050"), Some(2f64.powi(-1000) * 2f64.powi(-50)));
        assert_eq!(parse_number("-0x1.8p1"), Some(-3.0));
        assert_eq!(parse_number("0x1.3ffffffffffffp-1"), Some(0.625f64.next_down()));
        assert_eq!(parse_number("1e-300"), Some(1e-300));
    }

    /// Test-only mesh input for the real-data counts: STL (ASCII or binary) and OFF,
    /// welded exactly (bit-identical positions, `-0.0 == 0.0`).
    mod real {
        use super::*;
        use std::collections::HashMap;

        /// `../shared/meshes`, or `None` after a loud note naming the missing folder
        /// and `test`; panics instead when `CI=true` (CI has the folder, so a test
        /// that would pass by skipping must fail there).
        pub fn meshes_dir(test: &str) -> Option<std::path::PathBuf> {
            let d = std::path::PathBuf::from(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../shared/meshes"
            ));
            if d.is_dir() {
                return Some(d);
            }
            let note = format!("{test}: SKIPPED, the folder {} is missing", d.display());
            assert!(std::env::var("CI").as_deref() != Ok("true"), "{note} (CI=true)");
            eprintln!("note: {note}");
            None
        }

        /// Corner positions of every triangle, as stored: binary STL as its f32 values,
        /// ASCII STL parsed as f64 (as SOURCES.md's counts were made). Parsing the ASCII
        /// text as f32 instead changes `thingi10k_37863.stl` from 5 pairs (6 faces) to 9
        /// (10): rounding flips the sliver face 10 = [17, 14, 18] (corner 14 is 3.4e-7 off
        /// line 17–18 in f64) onto the same side as face 37's corner 35 in their common
        /// plane y = −15.902, folding 10/37, 10/38, 9/37, 9/38 flat onto each other.
        pub fn read_stl(bytes: &[u8]) -> Vec<[Point; 3]> {
            let binary_len = bytes
                .get(80..84)
                .map(|b| 84 + 50 * u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize);
            if binary_len == Some(bytes.len()) {
                let f32_at = |o: usize| {
                    f64::from(f32::from_le_bytes([
                        bytes[o],
                        bytes[o + 1],
                        bytes[o + 2],
                        bytes[o + 3],
                    ]))
                };
                return (84..bytes.len())
                    .step_by(50)
                    .map(|o| {
                        let v = |k: usize| {
                            let b = o + 12 + 12 * k;
                            [f32_at(b), f32_at(b + 4), f32_at(b + 8)]
                        };
                        [v(0), v(1), v(2)]
                    })
                    .collect();
            }
            let text = String::from_utf8_lossy(bytes);
            let mut corners = Vec::new();
            let mut w = text.split_whitespace();
            while let Some(t) = w.next() {
                if t == "vertex" {
                    let mut c = [0.0; 3];
                    for x in &mut c {
                        let s = w.next().unwrap_or("nan");
                        *x = s.parse::<f64>().unwrap_or(f64::NAN);
                    }
                    corners.push(c);
                }
            }
            corners.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
        }

        /// `(positions, triangles)` of an OFF file, polygons fan-triangulated.
        pub fn read_off(text: &str) -> (Vec<Point>, Vec<[u32; 3]>) {
            let mut w = text
                .lines()
                .map(|l| l.split('#').next().unwrap_or(""))
                .flat_map(str::split_whitespace)
                .skip_while(|t| *t == "OFF");
            let mut num =
                || w.next().and_then(|t| t.parse::<f64>().ok()).unwrap_or(f64::NAN);
            let (nv, nf) = (num() as usize, num() as usize);
            num();
            let pos = (0..nv).map(|_| [num(), num(), num()]).collect();
            let mut faces = Vec::new();
            for _ in 0..nf {
                let k = num() as usize;
                let idx: Vec<u32> = (0..k).map(|_| num() as u32).collect();
                for i in 1..k.saturating_sub(1) {
                    faces.push([idx[0], idx[i], idx[i + 1]]);
                }
            }
            (pos, faces)
        }

        /// Merges bit-identical positions (`-0.0` as `0.0`).
        pub fn weld(pos: &[Point], faces: &[[u32; 3]]) -> (Vec<Point>, Vec<[u32; 3]>) {
            let mut map: HashMap<[u64; 3], u32> = HashMap::new();
            let mut out = Vec::new();
            let remap: Vec<u32> = pos
                .iter()
                .map(|p| {
                    let key = p.map(|x| (x + 0.0).to_bits());
                    *map.entry(key).or_insert_with(|| {
                        out.push(p.map(|x| x + 0.0));
                        out.len() as u32 - 1
                    })
                })
                .collect();
            (out, faces.iter().map(|f| f.map(|i| remap[i as usize])).collect())
        }

        pub fn soup(tris: &[[Point; 3]]) -> (Vec<Point>, Vec<[u32; 3]>) {
            let pos: Vec<Point> = tris.iter().flatten().copied().collect();
            let faces: Vec<[u32; 3]> =
                (0..tris.len() as u32).map(|i| [3 * i, 3 * i + 1, 3 * i + 2]).collect();
            weld(&pos, &faces)
        }

        /// All intersecting pairs `(i, j)`, `i < j`, by brute force with a box sweep.
        pub fn intersecting_pairs(
            pos: &[Point],
            faces: &[[u32; 3]],
        ) -> Vec<(usize, usize)> {
            let boxes: Vec<([f64; 3], [f64; 3])> = faces
                .iter()
                .map(|f| {
                    let mut lo = [f64::INFINITY; 3];
                    let mut hi = [f64::NEG_INFINITY; 3];
                    for &i in f {
                        for k in 0..3 {
                            lo[k] = lo[k].min(pos[i as usize][k]);
                            hi[k] = hi[k].max(pos[i as usize][k]);
                        }
                    }
                    (lo, hi)
                })
                .collect();
            let mut order: Vec<usize> = (0..faces.len()).collect();
            order.sort_by(|&a, &b| boxes[a].0[0].total_cmp(&boxes[b].0[0]));
            let mut pairs = Vec::new();
            for (n, &i) in order.iter().enumerate() {
                for &j in &order[n + 1..] {
                    if boxes[j].0[0] > boxes[i].1[0] {
                        break;
                    }
                    let overlap = (1..3).all(|k| {
                        boxes[i].0[k] <= boxes[j].1[k] && boxes[j].0[k] <= boxes[i].1[k]
                    });
                    if overlap && faces_intersect(pos, faces[i], faces[j]) {
                        pairs.push((i.min(j), i.max(j)));
                    }
                }
            }
            pairs.sort_unstable();
            pairs
        }

        pub fn counts(pos: &[Point], faces: &[[u32; 3]]) -> (usize, usize) {
            let pairs = intersecting_pairs(pos, faces);
            let mut fs: Vec<usize> = pairs.iter().flat_map(|&(i, j)| [i, j]).collect();
            fs.sort_unstable();
            fs.dedup();
            (pairs.len(), fs.len())
        }
    }

    /// SOURCES.md: self-intersecting pairs (faces) of the small Thingi10K STL meshes.
    #[test]
    #[cfg_attr(not(shared_meshes), ignore = "needs ../shared/meshes (absent)")]
    fn real_stl_meshes_match_sources() {
        let Some(dir) = real::meshes_dir("real_stl_meshes_match_sources") else {
            return;
        };
        let expected = [
            ("thingi10k_37621.stl", 4, 5),
            ("thingi10k_37863.stl", 5, 6),
            ("thingi10k_679615.stl", 161, 41),
            ("thingi10k_68246.stl", 7, 8),
            ("thingi10k_93068.stl", 6, 8),
        ];
        for (name, pairs, faces) in expected {
            let bytes =
                std::fs::read(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
            let (pos, tris) = real::soup(&real::read_stl(&bytes));
            assert_eq!(real::counts(&pos, &tris), (pairs, faces), "{name}");
        }
    }

    /// SOURCES.md: `vhacd_drum.off` 160 pairs (88 faces), `igltut_cow.off` 83 (81).
    /// Runs in `cargo test` (the dev profile is optimized), on both meshes.
    #[test]
    #[cfg_attr(not(shared_meshes), ignore = "needs ../shared/meshes (absent)")]
    fn real_off_meshes_match_sources() {
        let Some(dir) = real::meshes_dir("real_off_meshes_match_sources") else {
            return;
        };
        for (name, pairs, faces) in
            [("vhacd_drum.off", 160, 88), ("igltut_cow.off", 83, 81)]
        {
            let text = std::fs::read_to_string(dir.join(name))
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            let (pos, tris) = real::read_off(&text);
            let (pos, tris) = real::weld(&pos, &tris);
            assert_eq!(real::counts(&pos, &tris), (pairs, faces), "{name}");
        }
    }

    /// Micro benchmark (no criterion): ns per candidate pair and class on `c3d_igea.ply`
    /// (box-overlapping pairs from a sweep). Run:
    /// `cargo test --release --lib bench_igea -- --ignored --nocapture`.
    #[test]
    #[ignore = "benchmark"]
    fn bench_igea_narrow_phase() {
        let Some(dir) = real::meshes_dir("bench_igea_narrow_phase") else {
            return;
        };
        let bytes = std::fs::read(dir.join("c3d_igea.ply")).unwrap_or_default();
        let Some(end) = bytes.windows(11).position(|w| w == b"end_header\n") else {
            return;
        };
        let body = &bytes[end + 11..];
        let rd = |o: usize| [body[o], body[o + 1], body[o + 2], body[o + 3]];
        let nv = 134_345;
        let pos: Vec<Point> = (0..nv)
            .map(|i| [0, 1, 2].map(|k| f64::from(f32::from_le_bytes(rd(12 * i + 4 * k)))))
            .collect();
        let mut o = 12 * nv + 4; // one tristrip element: int count, then ints
        let n = i32::from_le_bytes(rd(12 * nv)) as usize;
        let strip: Vec<i32> = (0..n)
            .map(|_| {
                let v = i32::from_le_bytes(rd(o));
                o += 4;
                v
            })
            .collect();
        let mut faces = Vec::new();
        for s in strip.split(|&v| v < 0) {
            for i in 2..s.len() {
                let t = [s[i - 2] as u32, s[i - 1] as u32, s[i] as u32];
                let t = if i % 2 == 1 { [t[0], t[2], t[1]] } else { t };
                if t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
                    faces.push(t);
                }
            }
        }
        // candidate pairs: boxes overlap (closed)
        let bx: Vec<(Point, Point)> = faces
            .iter()
            .map(|f| {
                let p = f.map(|i| pos[i as usize]);
                let lo = [0, 1, 2].map(|k| p[0][k].min(p[1][k]).min(p[2][k]));
                let hi = [0, 1, 2].map(|k| p[0][k].max(p[1][k]).max(p[2][k]));
                (lo, hi)
            })
            .collect();
        let mut order: Vec<usize> = (0..faces.len()).collect();
        order.sort_by(|&a, &b| bx[a].0[0].total_cmp(&bx[b].0[0]));
        let mut classes: [Vec<(usize, usize)>; 3] = Default::default();
        for (n, &i) in order.iter().enumerate() {
            for &j in &order[n + 1..] {
                if bx[j].0[0] > bx[i].1[0] {
                    break;
                }
                if (1..3).all(|k| bx[i].0[k] <= bx[j].1[k] && bx[j].0[k] <= bx[i].1[k]) {
                    let c = match classify_pair(faces[i], faces[j]) {
                        PairTopology::Disjoint => 0,
                        PairTopology::SharedVertex { .. } => 1,
                        _ => 2,
                    };
                    classes[c].push((i, j));
                }
            }
        }
        println!("igea: {} faces", faces.len());
        let mut total = 0.0;
        for (name, pairs) in
            ["no shared index", "shared vertex", "shared edge"].iter().zip(&classes)
        {
            let run = |pairs: &[(usize, usize)], reps: usize| {
                let mut best = f64::INFINITY;
                let mut hits = 0;
                for _ in 0..reps {
                    let t = std::time::Instant::now();
                    hits = pairs
                        .iter()
                        .filter(|&&(i, j)| {
                            faces_intersect(
                                &pos,
                                std::hint::black_box(faces[i]),
                                faces[j],
                            )
                        })
                        .count();
                    best = best.min(t.elapsed().as_secs_f64());
                }
                (best, hits)
            };
            let (best, hits) = run(pairs, 5);
            total += best;
            // the first 20 000 pairs again and again: their data stays in cache
            let sub = &pairs[..pairs.len().min(20_000)];
            let (hot, _) = run(sub, 50);
            println!(
                "{name:>16}: {:>8} pairs, {hits} intersecting, {:.1} ns/pair ({:.1} ms), in cache {:.1} ns/pair",
                pairs.len(),
                best * 1e9 / pairs.len().max(1) as f64,
                best * 1e3,
                hot * 1e9 / sub.len().max(1) as f64,
            );
        }
        println!("all classes: {:.1} ms single-threaded", total * 1e3);
    }
}

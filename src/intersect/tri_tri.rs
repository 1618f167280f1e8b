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

use crate::predicates::{
    normalize_scale, orient2d, orient2d_projected, orient3d_in_range, project, Axis,
    Orientation, PlaneSide,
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
pub fn classify_pair(f: [u32; 3], g: [u32; 3]) -> PairTopology {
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
    let p = |i: u32| positions[i as usize];
    match classify_pair(f, g) {
        PairTopology::Disjoint => triangles_intersect(
            &[p(f[0]), p(f[1]), p(f[2])],
            &[p(g[0]), p(g[1]), p(g[2])],
        ),
        PairTopology::SharedVertex { f, g } => {
            let mut pts = [p(f[0]), p(f[1]), p(f[2]), p(g[1]), p(g[2])];
            normalize_scale(&mut pts);
            shared_vertex_intersect(&pts)
        }
        PairTopology::SharedEdge { f, g } => {
            // Why: a face without a third distinct index is the shared edge itself, so
            // everything it shares with the other face is on that edge.
            if f[2] == f[0] || g[2] == g[0] {
                return false;
            }
            let mut pts = [p(f[0]), p(f[1]), p(f[2]), p(g[2])];
            normalize_scale(&mut pts);
            shared_edge_intersect(&pts)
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
/// `cone(d−a, e−a)` share a non-zero vector. For two proper triangles that is
/// equivalent to "edge `bc` meets triangle `ade` or edge `de` meets triangle `abc`"
/// (an endpoint `≠ a` of the convex set `f ∩ g` lies on an edge of one face not
/// through `a` … or on a ray shared by both, whose far end is `b`, `c`, `d` or `e`).
fn shared_vertex_intersect(pts: &[Point; 5]) -> bool {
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
    let f_flat = od == Zero && oe == Zero && collinear(a, b, c);
    let g_flat = ob == Zero && oc == Zero && collinear(a, d, e);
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
fn shared_edge_intersect(pts: &[Point; 4]) -> bool {
    let [a, b, c, d] = pts;
    // Why: not coplanar means both faces are proper triangles in different planes,
    // which meet exactly in the line ab, and each meets that line in the edge ab.
    if orient3d_in_range(a, b, c, d) != Zero {
        return false;
    }
    let f_flat = collinear(a, b, c);
    let g_flat = collinear(a, b, d);
    match (f_flat, g_flat) {
        (false, false) => {
            // Why: coplanar proper triangles on the same side of line ab overlap near
            // the edge's interior; on opposite sides they meet only in ab.
            let axis = nonzero_projection(a, b, c);
            orient2d_projected(a, b, c, axis) == orient2d_projected(a, b, d, axis)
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
/// go to [`hulls_intersect`].
pub fn triangles_intersect(p: &[[f64; 3]; 3], q: &[[f64; 3]; 3]) -> bool {
    let mut pts = [p[0], p[1], p[2], q[0], q[1], q[2]];
    normalize_scale(&mut pts);
    let [p1, q1, r1, p2, q2, r2] = pts;
    let plane1 = PlaneSide::new(&p1, &q1, &r1);
    let d2 = [plane1.side(&p2), plane1.side(&q2), plane1.side(&r2)];
    if strictly_one_side(d2) {
        return false;
    }
    let plane2 = PlaneSide::new(&p2, &q2, &r2);
    let d1 = [plane2.side(&p1), plane2.side(&q1), plane2.side(&r1)];
    if strictly_one_side(d1) {
        return false;
    }
    // Why: all-zero signs mean the other triangle lies in this one's plane, or this one
    // is degenerate (no plane): Guigue–Devillers assumes neither.
    if d1 == [Zero; 3] || d2 == [Zero; 3] {
        return hulls_intersect(&[p1, q1, r1], &[p2, q2, r2]);
    }
    guigue_devillers([&p1, &q1, &r1], [&p2, &q2, &r2], d1, d2)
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
    if !collinear(&t[0], &t[1], &t[2]) {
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
            collinear(&s0, &s1, &x) && in_box(&x, &s0, &s1)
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
            if segments_intersect_2d(&t2[i], &t2[(i + 1) % 3], &u2[j], &u2[(j + 1) % 3]) {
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
            || (0..3)
                .any(|i| segments_intersect_2d(&s2, &e2, &tri[i], &tri[(i + 1) % 3]));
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
            return segments_intersect_2d(
                &project(s, axis),
                &project(t, axis),
                &project(u, axis),
                &project(v, axis),
            );
        }
    }
    boxes_overlap(s, t, u, v)
}

/// Closed 2-D segments `ab`, `cd`, each possibly a single point.
fn segments_intersect_2d(a: &[f64; 2], b: &[f64; 2], c: &[f64; 2], d: &[f64; 2]) -> bool {
    let d1 = orient2d(a, b, c);
    let d2 = orient2d(a, b, d);
    let d3 = orient2d(c, d, a);
    let d4 = orient2d(c, d, b);
    if d1 == Zero && d2 == Zero && d3 == Zero && d4 == Zero {
        // collinear (or points): the segments meet iff their boxes do
        let ov = |k: usize| {
            a[k].min(b[k]) <= c[k].max(d[k]) && c[k].min(d[k]) <= a[k].max(b[k])
        };
        return ov(0) && ov(1);
    }
    d1.as_i8() * d2.as_i8() <= 0 && d3.as_i8() * d4.as_i8() <= 0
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

/// Exactly collinear (or coincident) 3-D points: all three projected areas are zero.
fn collinear(a: &Point, b: &Point, c: &Point) -> bool {
    Axis::ALL.iter().all(|&k| orient2d_projected(a, b, c, k) == Zero)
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
    if !collinear(a, r, s) {
        return false;
    }
    // Collinear: compare directions on an axis where r differs from a (then s does too).
    match (0..3).find(|&k| r[k] != a[k]) {
        Some(k) => (r[k] > a[k]) == (s[k] > a[k]),
        None => false,
    }
}

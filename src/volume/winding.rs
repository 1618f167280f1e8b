//! The winding number of a closed mesh at a point off its surface, decided exactly.
//!
//! For a closed triangle mesh (every edge traversed as often in one direction as in
//! the other) the winding number `w(p)` is an integer: 0 far away, and it changes by
//! exactly ±1 across a face at a point no other face passes through (+1 from the side
//! the normal `(b−a)×(c−a)` points to, the *front*, to the *back*). So a ray from `p`
//! to a point `q` outside the mesh's bounding box gives `w(p)` as a signed count of
//! the faces it crosses: +1 for each face whose back `p` is on, −1 for each whose
//! front (Jordan's ray-crossing parity with signs; Jacobson et al. 2013 note that the
//! generalized winding number equals it on closed meshes).
//!
//! Every decision is an exact [`orient3d`] sign. The segment `pq` crosses triangle
//! `abc` properly when `p` and `q` lie strictly on opposite sides of its plane and
//! `pq` passes strictly inside its three edges (`orient3d(p, q, a, b)`, … all of one
//! sign). When the line touches an edge or a vertex, or `p` lies on a face's plane
//! inside it, the count would need a tie-break: we take another direction instead
//! (six axis-parallel rays, which keep the broad phase's query box thin). Zero-area
//! faces are skipped: their solid angle is zero everywhere, so they never change `w`.

use crate::geometry::{normal_and_axis, Aabb};
use crate::intersect::Bvh;
use crate::mesh::TriMesh;
use crate::predicates::{orient2d_projected, orient3d, Axis, Orientation};

/// Exact winding numbers of one closed mesh.
pub struct Winding<'a> {
    mesh: &'a TriMesh,
    bvh: &'a Bvh,
    /// `#F`: how many times crossing the face changes `w` (0: skipped, a face of zero
    /// area or a cancelled copy; 2 for a doubled layer kept as one face).
    weight: &'a [i64],
    /// A box strictly containing every vertex.
    outside: Aabb,
}

/// How a segment meets a triangle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Crossing {
    /// No common point.
    None,
    /// Through the interior, with `p` on the back (`+1`) or the front (`−1`).
    Proper(i64),
    /// Through an edge or a vertex, or with an end point in the triangle's plane
    /// inside it: not counted, the caller tries another segment.
    Degenerate,
}

/// How segment `pq` meets triangle `abc` (see the module docs), given that `q` is not
/// in the triangle when it lies in its plane (true for a point outside the mesh's box).
pub fn crossing(
    a: &[f64; 3],
    b: &[f64; 3],
    c: &[f64; 3],
    p: &[f64; 3],
    q: &[f64; 3],
) -> Crossing {
    let sp = orient3d(a, b, c, p);
    let sq = orient3d(a, b, c, q);
    if sp != Orientation::Zero && sp == sq {
        return Crossing::None;
    }
    if sp != Orientation::Zero && sq == Orientation::Zero {
        // The line meets the plane only at `q`, which is not in the triangle.
        return Crossing::None;
    }
    let e = [orient3d(p, q, a, b), orient3d(p, q, b, c), orient3d(p, q, c, a)];
    let positive = e.iter().filter(|&&s| s == Orientation::Positive).count();
    let negative = e.iter().filter(|&&s| s == Orientation::Negative).count();
    if positive > 0 && negative > 0 {
        return Crossing::None;
    }
    if sp == Orientation::Zero || positive + negative < 3 {
        // `p` in the plane with the line through the triangle, or the line through an
        // edge or a vertex (or `pq` in the plane itself: all zero).
        return Crossing::Degenerate;
    }
    Crossing::Proper(if sp == Orientation::Negative { 1 } else { -1 })
}

impl<'a> Winding<'a> {
    /// The winding numbers of `mesh` (closed; `bvh` built over its faces; `bounds`
    /// its vertices' bounding box), counting each face `weight` times (0: skipped,
    /// as faces of zero area are).
    pub fn new(
        mesh: &'a TriMesh,
        bvh: &'a Bvh,
        weight: &'a [i64],
        bounds: Aabb,
    ) -> Winding<'a> {
        let mut outside = bounds;
        for k in 0..3 {
            outside.min[k] = beyond(outside.min[k], -1.0);
            outside.max[k] = beyond(outside.max[k], 1.0);
        }
        Winding { mesh, bvh, weight, outside }
    }

    /// `w(p)`, or `None` when every one of the six axis-parallel rays from `p` and the
    /// `FAR` segments towards generic points outside the box meets an edge or a
    /// vertex, or `p` lies on the surface.
    ///
    /// Axis-parallel rays keep the broad phase's query box thin; on CAD models made of
    /// axis-aligned parts (sample points with round coordinates, edges on a grid) all
    /// six can graze an edge, and a direction that no grid shares settles it.
    pub fn at(&self, p: &[f64; 3]) -> Option<i64> {
        (0..6)
            .find_map(|ray| self.along(p, ray / 2, ray % 2 == 1))
            .or_else(|| (0..FAR.len()).find_map(|i| self.towards(p, i)))
    }

    /// The signed crossing count of the segment from `p` to the `i`-th of the `FAR`
    /// points, or `None` if it is degenerate.
    fn towards(&self, p: &[f64; 3], i: usize) -> Option<i64> {
        if !p.iter().all(|x| x.is_finite()) {
            return None;
        }
        let (lo, hi) = (self.outside.min, self.outside.max);
        let (axis, w) = FAR[i];
        // Past the box on `axis` (so in no triangle), at generic fractions elsewhere.
        let q: [f64; 3] = std::array::from_fn(|k| {
            let span = hi[k] - lo[k];
            if k == axis {
                if w[k] > 0.0 {
                    hi[k] + span
                } else {
                    lo[k] - span
                }
            } else {
                lo[k] + w[k] * span
            }
        });
        if !q.iter().all(|x| x.is_finite()) {
            return None;
        }
        let mut query = Aabb { min: *p, max: *p };
        query.grow(&q);
        self.count(p, &q, &query, None)
    }

    /// The signed crossing count of the ray from `p` along axis `k` (towards `−∞`
    /// when `negative`), or `None` if it is degenerate.
    fn along(&self, p: &[f64; 3], k: usize, negative: bool) -> Option<i64> {
        if !p.iter().all(|x| x.is_finite()) {
            return None;
        }
        let mut q = *p;
        q[k] = if negative { self.outside.min[k] } else { self.outside.max[k] };
        let mut query = Aabb { min: *p, max: *p };
        query.grow(&q);
        self.count(p, &q, &query, None)
    }

    /// The signed count of the faces that segment `pq` crosses (boxes overlapping
    /// `query`), leaving out face `except`; `None` if any contact is degenerate.
    fn count(
        &self,
        p: &[f64; 3],
        q: &[f64; 3],
        query: &Aabb,
        except: Option<u32>,
    ) -> Option<i64> {
        let mut w = 0i64;
        let mut degenerate = false;
        self.bvh.for_each_overlapping(query, |f| {
            let weight = self.weight[f as usize];
            if degenerate || weight == 0 || Some(f) == except {
                return;
            }
            let [a, b, c] = self.mesh.triangle(f as usize);
            match crossing(&a, &b, &c, p, q) {
                Crossing::None => {}
                Crossing::Proper(s) => w += s * weight,
                Crossing::Degenerate => degenerate = true,
            }
        });
        (!degenerate).then_some(w)
    }

    /// The winding number just in front of face `f` at the point of `f` nearest to
    /// `p`, where `p` is a point within rounding of `f`'s plane that projects into
    /// `f`'s interior; `None` when that cannot be certified (another face passes
    /// within rounding of `p`, or every ray is degenerate).
    ///
    /// `p` is nudged along the coordinate axis closest to `f`'s normal, one ulp at a
    /// time and doubling, until two points `p⁻`, `p⁺` lie strictly on the back and
    /// the front of `f`. If the tiny segment `p⁻p⁺` crosses `f` properly and no other
    /// face touches it, then `w` just in front of `f` there is `w(p⁺)`: exact,
    /// although the point of `f` itself is not representable.
    pub fn in_front_of(&self, f: u32, p: &[f64; 3]) -> Option<i64> {
        let [a, b, c] = self.mesh.triangle(f as usize);
        let (n, k) = normal_and_axis(&[a, b, c]);
        let toward_front = if n[k] > 0.0 { 1.0 } else { -1.0 };
        let side = orient3d(&a, &b, &c, p);
        let nudge = |dir: f64| -> Option<[f64; 3]> {
            let want = if dir * toward_front > 0.0 {
                Orientation::Positive
            } else {
                Orientation::Negative
            };
            let mut step = ulp(p[k]);
            for _ in 0..64 {
                let mut x = *p;
                x[k] = p[k] + dir * step;
                if orient3d(&a, &b, &c, &x) == want {
                    return Some(x);
                }
                step *= 2.0;
            }
            None
        };
        let (back, front) = match side {
            Orientation::Positive => (nudge(-toward_front)?, *p),
            Orientation::Negative => (*p, nudge(toward_front)?),
            Orientation::Zero => (nudge(-toward_front)?, nudge(toward_front)?),
        };
        if crossing(&a, &b, &c, &back, &front) != Crossing::Proper(1) {
            return None;
        }
        let mut query = Aabb { min: back, max: back };
        query.grow(&front);
        // Another face touching the tiny segment makes the point ambiguous, unless it is
        // coplanar with f and the segment passes strictly inside it: then the mesh's
        // perturbation puts it above or below f there, and if above, the way down
        // from p⁺ to f's front crosses it.
        let mut clear = true;
        let mut above = 0i64;
        self.bvh.for_each_overlapping(&query, |g| {
            if !clear || g == f || self.weight[g as usize] == 0 {
                return;
            }
            let [ga, gb, gc] = self.mesh.triangle(g as usize);
            if !touches(&ga, &gb, &gc, &back, &front) {
                return;
            }
            let coplanar =
                [ga, gb, gc].iter().all(|x| orient3d(&a, &b, &c, x) == Orientation::Zero);
            match (coplanar, crossing(&ga, &gb, &gc, &back, &front)) {
                (true, Crossing::Proper(s)) => match self.above(f, g, p) {
                    Some(true) => above += s * self.weight[g as usize],
                    Some(false) => {}
                    None => clear = false,
                },
                _ => clear = false,
            }
        });
        if !clear {
            return None;
        }
        self.at(&front).map(|w| w + above)
    }

    /// Whether the coplanar face `g` lies above `f` (towards `f`'s front) where they
    /// overlap at the sample point `at`, in the mesh's symbolic perturbation
    /// ([`orient3d_perturbed`]), or `None` when that cannot be decided at `at`: it lies
    /// on (or, beyond what the float filter certifies, near) the line where the two
    /// faces cross, or the faces coincide (same vertices: they move together).
    ///
    /// Every vertex `v` of the common plane is lifted along the plane's normal by an
    /// infinitesimal `h_v`, larger the smaller its index (by more than any finite
    /// factor). The height of `g` above `f` at `x` is `Σ_v c_v(x) h_v` with
    /// `c_v = φ_g,v − φ_f,v`, the difference of `v`'s barycentric coordinates in the
    /// two faces (0 in a face `v` is not a vertex of), so its sign is that of the first
    /// `c_v(at)` in index order that is not identically zero. For a vertex of one face
    /// only, `c_v` is `±φ`, whose sign is exact; for a shared vertex it is zero
    /// everywhere exactly when the two edges opposite `v` lie on one line (then the
    /// next vertex decides), and its sign at `at` comes from a certified float filter.
    /// A zero at `at` itself leaves the point undecided. The lift's direction is the
    /// sign of `f`'s normal on the first axis in the perturbation's order (z, y, x)
    /// along which it is non-zero.
    fn above(&self, f: u32, g: u32, at: &[f64; 3]) -> Option<bool> {
        let (tf, tg) = (self.mesh.faces[f as usize], self.mesh.faces[g as usize]);
        let mut ids: Vec<u32> = tf.iter().chain(tg.iter()).copied().collect();
        ids.sort_unstable();
        ids.dedup();
        if ids.len() == 3 {
            return None;
        }
        let [a, b, c] = self.mesh.triangle(f as usize);
        let lift = [Axis::Z, Axis::Y, Axis::X]
            .into_iter()
            .map(|axis| orient2d_projected(&a, &b, &c, axis))
            .find(|&o| o != Orientation::Zero)?;
        let axis = Axis::ALL[normal_and_axis(&[a, b, c]).1];
        let p =
            |x: u32| crate::predicates::project(&self.mesh.positions[x as usize], axis);
        let x = crate::predicates::project(at, axis);
        let o2 = crate::predicates::orient2d;
        // The edge opposite `v` in `t`, in `t`'s order after `v`.
        let opposite = |t: [u32; 3], v: u32| -> Option<[u32; 2]> {
            let k = t.iter().position(|&w| w == v)?;
            Some([t[(k + 1) % 3], t[(k + 2) % 3]])
        };
        // The sign of φ_t,v at `x`: det(x, e) · det(v, e).
        let phi = |t: [u32; 3], v: u32| -> Option<i64> {
            let e = opposite(t, v)?;
            let sx = o2(&x, &p(e[0]), &p(e[1]));
            let sv = o2(&p(v), &p(e[0]), &p(e[1]));
            match (sx, sv) {
                (Orientation::Zero, _) | (_, Orientation::Zero) => None,
                (s, t) if s == t => Some(1),
                _ => Some(-1),
            }
        };
        for &v in &ids {
            let sign = match (tf.contains(&v), tg.contains(&v)) {
                (true, false) => -phi(tf, v)?,
                (false, true) => phi(tg, v)?,
                _ => {
                    let (ef, eg) = (opposite(tf, v)?, opposite(tg, v)?);
                    let on_line =
                        |w: u32| o2(&p(ef[0]), &p(ef[1]), &p(w)) == Orientation::Zero;
                    if on_line(eg[0]) && on_line(eg[1]) {
                        continue;
                    }
                    crossing_difference(
                        &p(v),
                        [&p(ef[0]), &p(ef[1])],
                        [&p(eg[0]), &p(eg[1])],
                        &x,
                    )?
                }
            };
            return Some((sign > 0) == (lift == Orientation::Positive));
        }
        None
    }
}

/// The sign (±1) of `D(x) = φ_g(x) − φ_f(x)`, the difference of vertex `u`'s
/// barycentric coordinates at 2-D point `x` in the triangles `(u, f0, f1)` and
/// `(u, g0, g1)`, when a floating-point filter certifies it; `None` otherwise.
///
/// `D = (A_g T_f − A_f T_g) / (T_f T_g)` with `A_t = det(x, t0, t1)` and
/// `T_t = det(u, t0, t1)`; each 2×2 determinant is within `(3 + 16ε)ε` of its
/// permanent (Shewchuk's `ccwerrboundA`), and the bound is carried through the two
/// products and the difference, doubled. A sign is returned only when the computed
/// value exceeds it, so it is exact whenever there is one.
fn crossing_difference(
    u: &[f64; 2],
    f: [&[f64; 2]; 2],
    g: [&[f64; 2]; 2],
    x: &[f64; 2],
) -> Option<i64> {
    const EPS: f64 = f64::EPSILON * 0.5;
    let bound2 = (3.0 + 16.0 * EPS) * EPS;
    let det = |a: &[f64; 2], b: &[f64; 2], c: &[f64; 2]| {
        let (l, r) = ((b[0] - a[0]) * (c[1] - a[1]), (b[1] - a[1]) * (c[0] - a[0]));
        (l - r, bound2 * (l.abs() + r.abs()))
    };
    let (af, daf) = det(x, f[0], f[1]);
    let (ag, dag) = det(x, g[0], g[1]);
    let (tf, dtf) = det(u, f[0], f[1]);
    let (tg, dtg) = det(u, g[0], g[1]);
    let sign_tf = crate::predicates::orient2d(u, f[0], f[1]);
    let sign_tg = crate::predicates::orient2d(u, g[0], g[1]);
    if sign_tf == Orientation::Zero || sign_tg == Orientation::Zero {
        return None;
    }
    let e = ag * tf - af * tg;
    let err = dag * (tf.abs() + dtf)
        + dtf * ag.abs()
        + daf * (tg.abs() + dtg)
        + dtg * af.abs()
        + 4.0 * EPS * ((ag * tf).abs() + (af * tg).abs());
    if !e.is_finite() || e.abs() <= 2.0 * err {
        return None;
    }
    let s = if e > 0.0 { 1 } else { -1 };
    Some(if sign_tf == sign_tg { s } else { -s })
}

/// Whether segment `pq` and triangle `abc` may share a point (exact; `true` also for
/// every contact [`crossing`] calls degenerate).
fn touches(a: &[f64; 3], b: &[f64; 3], c: &[f64; 3], p: &[f64; 3], q: &[f64; 3]) -> bool {
    let (sp, sq) = (orient3d(a, b, c, p), orient3d(a, b, c, q));
    if sp != Orientation::Zero && sp == sq {
        return false;
    }
    let e = [orient3d(p, q, a, b), orient3d(p, q, b, c), orient3d(p, q, c, a)];
    let positive = e.contains(&Orientation::Positive);
    let negative = e.contains(&Orientation::Negative);
    // Coplanar segment and triangle (all zero) are reported as touching: conservative.
    !(positive && negative)
}

/// Far points for [`Winding::towards`]: the axis along which the point lies past the
/// mesh's box (the side: the sign of that weight), and the fractions of the box's span
/// for the other two coordinates — values no grid of round coordinates shares.
const FAR: [(usize, [f64; 3]); 6] = [
    (0, [1.0, 0.319_427_053, 0.718_281_828]),
    (1, [0.141_421_356, -1.0, 0.577_215_665]),
    (2, [0.692_817_413, 0.267_949_192, 1.0]),
    (0, [-1.0, 0.809_016_994, 0.236_067_977]),
    (1, [0.433_761_279, 1.0, 0.302_775_638]),
    (2, [0.914_213_562, 0.123_105_626, -1.0]),
];

/// A value strictly beyond `x` in direction `dir` (±1), finite when possible.
fn beyond(x: f64, dir: f64) -> f64 {
    let y = x + dir * (x.abs() + 1.0);
    if y.is_finite() {
        y
    } else {
        dir * f64::MAX
    }
}

/// The spacing of `f64` values at `x` (the smallest normal spacing at 0).
fn ulp(x: f64) -> f64 {
    let x = x.abs();
    if x == 0.0 || !x.is_finite() {
        return f64::MIN_POSITIVE;
    }
    let next = f64::from_bits(x.to_bits() + 1);
    (next - x).max(f64::MIN_POSITIVE)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::families;

    fn bounds(mesh: &TriMesh) -> Aabb {
        let mut b = Aabb::EMPTY;
        for p in &mesh.positions {
            b.grow(p);
        }
        b
    }

    fn winding_of(mesh: &TriMesh, p: [f64; 3]) -> Option<i64> {
        let bvh = Bvh::new(mesh);
        let weight = vec![1; mesh.faces.len()];
        Winding::new(mesh, &bvh, &weight, bounds(mesh)).at(&p)
    }

    #[test]
    fn cube_inside_outside_and_inverted() {
        let cube = families::cube();
        let c: Vec<f64> = (0..3)
            .map(|k| cube.positions.iter().map(|p| p[k]).sum::<f64>() / 8.0)
            .collect();
        let inside = [c[0] + 0.013, c[1] - 0.021, c[2] + 0.007];
        assert_eq!(winding_of(&cube, inside), Some(1));
        assert_eq!(winding_of(&cube, [100.0, 0.3, 0.2]), Some(0));
        let mut inverted = cube.clone();
        for f in &mut inverted.faces {
            f.swap(1, 2);
        }
        assert_eq!(winding_of(&inverted, inside), Some(-1));
    }

    #[test]
    fn the_centre_of_a_cube_whose_rays_all_meet_diagonals() {
        // Every axis-parallel ray from the centre of the unit cube passes through the
        // centre of a side, on the diagonal that splits it: the generic far points
        // settle it.
        let cube = families::cube();
        let bvh = Bvh::new(&cube);
        let weight = vec![1; cube.faces.len()];
        let w = Winding::new(&cube, &bvh, &weight, bounds(&cube));
        let centre = [0.5, 0.5, 0.5];
        assert!((0..6).all(|ray| w.along(&centre, ray / 2, ray % 2 == 1).is_none()));
        assert_eq!(w.at(&centre), Some(1));
    }

    #[test]
    fn crossing_signs_and_degenerate_contacts() {
        let (a, b, c) = ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        // Normal +z: p below is behind.
        assert_eq!(
            crossing(&a, &b, &c, &[0.2, 0.2, -1.0], &[0.2, 0.2, 5.0]),
            Crossing::Proper(1)
        );
        assert_eq!(
            crossing(&a, &b, &c, &[0.2, 0.2, 1.0], &[0.2, 0.2, -5.0]),
            Crossing::Proper(-1)
        );
        // Through an edge and through a vertex.
        assert_eq!(
            crossing(&a, &b, &c, &[0.5, 0.0, -1.0], &[0.5, 0.0, 1.0]),
            Crossing::Degenerate
        );
        assert_eq!(
            crossing(&a, &b, &c, &[0.0, 0.0, -1.0], &[0.0, 0.0, 1.0]),
            Crossing::Degenerate
        );
        assert_eq!(
            crossing(&a, &b, &c, &[2.0, 2.0, -1.0], &[2.0, 2.0, 1.0]),
            Crossing::None
        );
    }

    #[test]
    fn in_front_of_a_cube_face_is_outside() {
        let cube = families::cube();
        let bvh = Bvh::new(&cube);
        let weight = vec![1; cube.faces.len()];
        let w = Winding::new(&cube, &bvh, &weight, bounds(&cube));
        for f in 0..cube.faces.len() {
            let [a, b, c] = cube.triangle(f);
            let p: [f64; 3] = std::array::from_fn(|k| (a[k] + b[k] + c[k]) / 3.0);
            assert_eq!(w.in_front_of(f as u32, &p), Some(0), "face {f}");
        }
    }
}

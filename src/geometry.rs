//! Small geometric primitives shared by the stages: 3-vector arithmetic (floating
//! point, for measuring: areas, volumes, normals as hints), axis-aligned boxes, and the
//! exact 2-D queries built on [`crate::predicates`] (deciding: their answers come from
//! orientation signs and coordinate comparisons only, never from a tolerance).
//!
//! Pairwise queries are named `<query>_<a>_<b>` as in parry
//! (`query/intersection_test/mod.rs`): [`intersection_test_segment_segment_2d`].

use crate::predicates::{orient2d, Orientation};

/// `a − b`.
#[inline]
pub fn sub(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// The cross product `a × b`.
#[inline]
pub fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// The dot product `a · b`.
#[inline]
pub fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The Euclidean length `|a|`.
#[inline]
pub fn norm(a: &[f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// The normal `(b−a)×(c−a)` of triangle `t` and the coordinate axis (0, 1, 2) along
/// which it is largest in magnitude: the coordinate plane that drops that axis takes the
/// triangle's largest shadow.
#[inline]
pub fn normal_and_axis(t: &[[f64; 3]; 3]) -> ([f64; 3], usize) {
    let n = cross(&sub(&t[1], &t[0]), &sub(&t[2], &t[0]));
    let k = (0..3).max_by(|&i, &j| n[i].abs().total_cmp(&n[j].abs())).unwrap_or(2);
    (n, k)
}

/// Whether every coordinate of `p` is finite (no NaN, no ±∞).
#[inline]
pub fn is_finite_point(p: &[f64; 3]) -> bool {
    p.iter().all(|c| c.is_finite())
}

/// An axis-aligned box `[min, max]` (closed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Smallest corner.
    pub min: [f64; 3],
    /// Largest corner.
    pub max: [f64; 3],
}

impl Aabb {
    /// The empty box (`min` = +∞, `max` = −∞): the identity of [`Aabb::merge`].
    pub const EMPTY: Aabb = Aabb { min: [f64::INFINITY; 3], max: [f64::NEG_INFINITY; 3] };

    /// The box of a triangle.
    #[inline]
    pub fn of_triangle(t: &[[f64; 3]; 3]) -> Aabb {
        let mut b = Aabb { min: t[0], max: t[0] };
        b.grow(&t[1]);
        b.grow(&t[2]);
        b
    }

    /// Grows the box to contain `p`.
    #[inline]
    pub fn grow(&mut self, p: &[f64; 3]) {
        for k in 0..3 {
            self.min[k] = self.min[k].min(p[k]);
            self.max[k] = self.max[k].max(p[k]);
        }
    }

    /// The smallest box containing both.
    #[inline]
    pub fn merge(&self, o: &Aabb) -> Aabb {
        let mut b = *self;
        for k in 0..3 {
            b.min[k] = b.min[k].min(o.min[k]);
            b.max[k] = b.max[k].max(o.max[k]);
        }
        b
    }

    /// Whether the closed boxes share a point (touching counts: the narrow phase decides).
    #[inline]
    pub fn overlaps(&self, o: &Aabb) -> bool {
        self.min[0] <= o.max[0]
            && o.min[0] <= self.max[0]
            && self.min[1] <= o.max[1]
            && o.min[1] <= self.max[1]
            && self.min[2] <= o.max[2]
            && o.min[2] <= self.max[2]
    }
}

/// Whether the closed 2-D segments `ab` and `cd` share a point (each may be a single
/// point). Exact: four orientation signs, and coordinate comparisons when all four
/// points are collinear.
#[inline]
pub fn intersection_test_segment_segment_2d(
    a: &[f64; 2],
    b: &[f64; 2],
    c: &[f64; 2],
    d: &[f64; 2],
) -> bool {
    let (o1, o2) = (orient2d(a, b, c), orient2d(a, b, d));
    if o1 != Orientation::Zero && o1 == o2 {
        return false;
    }
    let (o3, o4) = (orient2d(c, d, a), orient2d(c, d, b));
    if o3 != Orientation::Zero && o3 == o4 {
        return false;
    }
    if o1 == Orientation::Zero && o2 == Orientation::Zero {
        // `c` and `d` on the line of `ab` (or `a = b`, and then `o3 = o4 = 0` too, else
        // we returned): all four collinear, so they meet iff their extents overlap on
        // both axes.
        return (0..2).all(|k| {
            a[k].min(b[k]) <= c[k].max(d[k]) && c[k].min(d[k]) <= a[k].max(b[k])
        });
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_segment_2d_cases() {
        let t = |a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]| {
            let r = intersection_test_segment_segment_2d(&a, &b, &c, &d);
            // Symmetric in the segments and in each segment's ends.
            assert_eq!(r, intersection_test_segment_segment_2d(&c, &d, &a, &b));
            assert_eq!(r, intersection_test_segment_segment_2d(&b, &a, &d, &c));
            r
        };
        assert!(t([0.0, 0.0], [2.0, 2.0], [0.0, 2.0], [2.0, 0.0]), "crossing");
        assert!(t([0.0, 0.0], [2.0, 0.0], [1.0, 0.0], [1.0, 5.0]), "T");
        assert!(!t([0.0, 0.0], [2.0, 0.0], [1.0, 1e-300], [1.0, 5.0]), "just above");
        assert!(t([0.0, 0.0], [2.0, 0.0], [2.0, 0.0], [3.0, 0.0]), "collinear, touching");
        assert!(!t([0.0, 0.0], [2.0, 0.0], [2.5, 0.0], [3.0, 0.0]), "collinear, apart");
        assert!(t([1.0, 1.0], [1.0, 1.0], [0.0, 0.0], [2.0, 2.0]), "point on segment");
        assert!(!t([1.0, 1.0], [1.0, 1.0], [0.0, 0.0], [2.0, 2.5]), "point off segment");
        assert!(t([1.0, 1.0], [1.0, 1.0], [1.0, 1.0], [1.0, 1.0]), "equal points");
        assert!(!t([1.0, 1.0], [1.0, 1.0], [1.0, 2.0], [1.0, 2.0]), "distinct points");
    }
}

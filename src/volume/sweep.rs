//! The pieces of one face cut by the faces crossing it, and the winding number in front
//! of each, relative to the face's label, by a radial sweep around its corner `f0`.
//!
//! In β coordinates ([`super::cut`]) the face is the triangle `(0,0), (1,0), (0,1)`.
//! A ray from `f0` in direction `u(λ) = (1 − λ, λ)`, `λ ∈ [0, 1]`, leaves the face at
//! `r = 1` on the far edge. Sorting every chord end, every spoke and every crossing of
//! two chords by `λ` cuts the face into wedges in which the chords that span the wedge
//! do not cross, so along any ray of the wedge they come in one order, and the pieces
//! between consecutive chords are quadrilaterals. The piece under a chord hit at `r_a`
//! and `r_b` on the wedge's rays has area fraction `r_a r_b (λ_b − λ_a)` (twice the β
//! area of the triangle `0, r_a u(λ_a), r_b u(λ_b)`), so each piece's fraction is a
//! difference of two such terms.
//!
//! The winding number in front of the face is the *label* (its value near `f0` in the
//! first wedge) plus the spokes passed turning from `f0 f1` towards `f0 f2`, plus the
//! chords crossed going out along the ray: the label is settled later, by one exact
//! winding number ([`super::winding`]). Constructed in `f64`, the pieces' areas carry
//! rounding errors of the order of the rounding of the chords' end points; an error in
//! the order of two chords or of a wedge's ends affects only a wedge or a piece as
//! thin as that rounding.

use super::cut::{lambda_of, Cut};
use crate::deadline::Deadline;

/// One piece of a face.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Piece {
    /// Its fraction of the face's area.
    pub fraction: f64,
    /// Its winding number in front of the face minus the face's label.
    pub offset: i64,
    /// A point inside it (β coordinates): a convex combination of its corners at the
    /// generic `INSIDE_WEIGHTS`.
    pub inside: [f64; 2],
}

/// A face's pieces, summarized.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Pieces {
    /// Area fraction per offset (each offset once).
    pub by_offset: Vec<(i64, f64)>,
    /// The largest pieces, largest first (at most [`SEEDS`]): where to settle the label.
    pub largest: Vec<Piece>,
}

/// Weights of a piece's corners (near and far on the wedge's first ray, then on its
/// second) for its inside point: positive, summing to 1, shared by no round grid.
const INSIDE_WEIGHTS: [f64; 4] =
    [0.207_106_781, 0.309_016_994, 0.190_983_006, 0.292_893_219];

/// How many of the largest pieces are kept as places to settle the label.
pub const SEEDS: usize = 8;

impl Pieces {
    /// The fraction of the face, of `weight` ([`super::Labels::weight`]), that bounds
    /// the region of positive winding number when its label is `label`: where the
    /// winding number in front, `label + offset`, is in `1 − weight ..= 0`.
    pub fn fraction_outside(&self, label: i64, weight: i64) -> f64 {
        self.by_offset
            .iter()
            .filter(|(o, _)| label + o <= 0 && label + o + weight > 0)
            .map(|(_, a)| a)
            .sum()
    }

    fn add(&mut self, piece: Piece) {
        match self.by_offset.iter_mut().find(|(o, _)| *o == piece.offset) {
            Some((_, a)) => *a += piece.fraction,
            None => self.by_offset.push((piece.offset, piece.fraction)),
        }
        let at = self.largest.partition_point(|p| p.fraction >= piece.fraction);
        if at < SEEDS {
            self.largest.insert(at, piece);
            self.largest.truncate(SEEDS);
        }
    }
}

#[inline]
fn cross2(a: &[f64; 2], b: &[f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// A chord with its ends ordered by `λ`.
#[derive(Clone, Copy, Debug)]
struct Chord {
    p: [f64; 2],
    q: [f64; 2],
    lp: f64,
    lq: f64,
    sigma: i64,
}

impl Chord {
    /// Where the ray in direction `u(λ)` meets the chord's line, as `r`.
    #[inline]
    fn r(&self, l: f64) -> f64 {
        let d = [self.q[0] - self.p[0], self.q[1] - self.p[1]];
        let u = [1.0 - l, l];
        let den = cross2(&u, &d);
        let r = if den != 0.0 { cross2(&self.p, &d) / den } else { 0.0 };
        if r.is_finite() {
            r.clamp(0.0, 1.0)
        } else {
            0.0
        }
    }
}

/// The pieces of a face cut by `cuts`, each made by a face of the matching `weights`
/// (its ±1 steps count that many times), or `None` when `deadline` passes first.
pub fn sweep(cuts: &[Cut], weights: &[i64], deadline: &Deadline) -> Option<Pieces> {
    let mut chords = Vec::new();
    let mut spokes = Vec::new();
    for (c, &w) in cuts.iter().zip(weights) {
        match *c {
            Cut::Chord { p, q, lp, lq, sigma } => {
                // A chord seen edge-on from f0 (possible only through rounding) covers
                // no wedge.
                let sigma = sigma as i64 * w;
                if lp < lq {
                    chords.push(Chord { p, q, lp, lq, sigma });
                } else if lq < lp {
                    chords.push(Chord { p: q, q: p, lp: lq, lq: lp, sigma });
                }
            }
            Cut::Spoke { lambda, sigma } => spokes.push((lambda, sigma as i64 * w)),
            Cut::Boundary => {}
        }
    }
    spokes.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut events: Vec<f64> = vec![0.0, 1.0];
    events.extend(chords.iter().flat_map(|c| [c.lp, c.lq]));
    events.extend(spokes.iter().map(|s| s.0));
    for (i, a) in chords.iter().enumerate() {
        for b in &chords[i + 1..] {
            if let Some(l) = crossing_lambda(a, b) {
                events.push(l);
            }
        }
    }
    events.sort_by(f64::total_cmp);
    events.dedup();

    let mut pieces = Pieces::default();
    let mut spoke = 0;
    let mut near = 0i64;
    let mut active: Vec<(f64, f64, f64, i64)> = Vec::new();
    for (i, w) in events.windows(2).enumerate() {
        if i % 1024 == 1023 && deadline.expired() {
            return None;
        }
        let (la, lb) = (w[0], w[1]);
        while spoke < spokes.len() && spokes[spoke].0 <= la {
            near += spokes[spoke].1;
            spoke += 1;
        }
        let width = lb - la;
        if width <= 0.0 {
            continue;
        }
        let lm = 0.5 * (la + lb);
        active.clear();
        for c in &chords {
            if c.lp <= la && c.lq >= lb {
                active.push((c.r(lm), c.r(la), c.r(lb), c.sigma));
            }
        }
        active.sort_by(|x, y| x.0.total_cmp(&y.0));
        let (ua, ub) = ([1.0 - la, la], [1.0 - lb, lb]);
        let (mut ra0, mut rb0, mut offset) = (0.0f64, 0.0f64, near);
        let ends =
            active.iter().map(|&(_, ra, rb, s)| (ra, rb, s)).chain([(1.0, 1.0, 0)]);
        for (ra, rb, sigma) in ends {
            let fraction = width * (ra * rb - ra0 * rb0);
            // A point inside the (convex) piece at generic weights of its corners, not
            // their mean: on CAD parts made of round numbers the mean often lies on
            // another face's edge, where no winding number can be certified.
            let [w0, w1, w2, w3] = INSIDE_WEIGHTS;
            let (a, b) = (w0 * ra0 + w1 * ra, w2 * rb0 + w3 * rb);
            let inside = [a * ua[0] + b * ub[0], a * ua[1] + b * ub[1]];
            pieces.add(Piece { fraction, offset, inside });
            offset += sigma;
            (ra0, rb0) = (ra, rb);
        }
    }
    Some(pieces)
}

/// `λ` where chords `a` and `b` cross strictly inside both, if they do.
fn crossing_lambda(a: &Chord, b: &Chord) -> Option<f64> {
    if a.lq <= b.lp || b.lq <= a.lp {
        return None;
    }
    let d1 = [a.q[0] - a.p[0], a.q[1] - a.p[1]];
    let d2 = [b.q[0] - b.p[0], b.q[1] - b.p[1]];
    let den = cross2(&d1, &d2);
    if den == 0.0 {
        return None;
    }
    let w = [b.p[0] - a.p[0], b.p[1] - a.p[1]];
    let s = cross2(&w, &d2) / den;
    let t = cross2(&w, &d1) / den;
    if !(s > 0.0 && s < 1.0 && t > 0.0 && t < 1.0) {
        return None;
    }
    let x = [a.p[0] + s * d1[0], a.p[1] + s * d1[1]];
    Some(lambda_of(&x))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn total(p: &Pieces) -> f64 {
        p.by_offset.iter().map(|(_, a)| a).sum()
    }

    #[test]
    fn an_uncut_face_is_one_piece() {
        let p = sweep(&[], &[], &Deadline::none()).unwrap();
        assert_eq!(p.by_offset, vec![(0, 1.0)]);
    }

    #[test]
    fn a_chord_parallel_to_the_far_edge_splits_by_its_square() {
        // The chord β1 + β2 = 1/2: the piece near f0 has a quarter of the area.
        let p = sweep(
            &[Cut::Chord { p: [0.5, 0.0], q: [0.0, 0.5], lp: 0.0, lq: 1.0, sigma: 1 }],
            &[1],
            &Deadline::none(),
        )
        .unwrap();
        assert!((total(&p) - 1.0).abs() < 1e-15);
        assert!((p.fraction_outside(0, 1) - 0.25).abs() < 1e-15);
        assert!((p.fraction_outside(-1, 1) - 0.75).abs() < 1e-15);
        // Made by a doubled layer, the chord steps by 2; a face of weight 2 bounds the
        // region where the winding number in front is -1 or 0.
        let p = sweep(
            &[Cut::Chord { p: [0.5, 0.0], q: [0.0, 0.5], lp: 0.0, lq: 1.0, sigma: 1 }],
            &[2],
            &Deadline::none(),
        )
        .unwrap();
        assert_eq!(p.by_offset, vec![(0, 0.25), (2, 0.75)]);
        assert!((p.fraction_outside(-2, 1) - 0.75).abs() < 1e-15);
        assert!((p.fraction_outside(-1, 2) - 0.25).abs() < 1e-15);
        assert!((p.fraction_outside(-2, 2) - 0.75).abs() < 1e-15);
    }

    #[test]
    fn crossing_chords_and_a_spoke() {
        let cuts = [
            Cut::Chord { p: [0.6, 0.0], q: [0.1, 0.9], lp: 0.0, lq: 0.9, sigma: 1 },
            Cut::Chord { p: [0.1, 0.0], q: [0.5, 0.5], lp: 0.0, lq: 0.5, sigma: -1 },
            Cut::Spoke { lambda: 0.3, sigma: 1 },
        ];
        let p = sweep(&cuts, &[1; 3], &Deadline::none()).unwrap();
        assert!((total(&p) - 1.0).abs() < 1e-14, "{p:?}");
        assert!(p.largest.len() <= SEEDS && !p.largest.is_empty());
        assert!(p.largest.windows(2).all(|w| w[0].fraction >= w[1].fraction));
    }
}

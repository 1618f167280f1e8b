//! The stiffness matrix `L` (`#V×#V`, symmetric, negative semi-definite, `L·1 = 0`:
//! libigl's sign convention, `include/igl/cotmatrix.h`).
//!
//! `L_ij = ½(cot α_ij + cot β_ij)` for an edge `ij` with opposite angles `α, β` (one
//! angle on a boundary edge; every face on a non-manifold edge adds its own), and
//! `L_ii = −Σ_j L_ij`. Cotangents come from edge lengths only (the intrinsic formula,
//! as libigl's `cotmatrix_entries`): for the corner opposite edge `a` of a face with
//! edges `a, b, c` and area `A`, `½ cot = (b² + c² − a²) / (8A)`, with `A` by Kahan's
//! numerically stable Heron formula (W. Kahan, "Miscalculating Area and Angles of a
//! Needle-like Triangle", 2014; libigl `doublearea`).
//!
//! Variants ([`Laplacian`]):
//!
//! * cotan: exactly libigl's `cotmatrix` (a zero-area face gives `±inf` or NaN; libigl
//!   turns a NaN Heron area into 0, and so do we);
//! * mollified: Sharp & Crane 2020, "A Laplacian for Nonmanifold Triangle Meshes", §4.5
//!   *intrinsic mollification*: with `δ = 1e-5 ×` mean edge length (over the `#E`
//!   distinct edges), the least `ε ≥ 0` such that every face's lengths `l + ε` satisfy
//!   every triangle inequality with margin δ, `ε = max(0, max_f max_k δ − l_i − l_j +
//!   l_k)`, is added to every edge length. Every face then has a positive area, so
//!   every entry is finite; on a mesh whose faces already have the margin, ε = 0 and
//!   the matrix equals cotan bit for bit;
//! * clipped: after summing, negative off-diagonal entries are set to 0 and the
//!   diagonal recomputed as `−` the row sum (an M-matrix; no longer the cotan
//!   Laplacian on meshes with obtuse angles).
//!
//! Assembly: weights per face in parallel, then a scatter in face order and one row
//! sum per vertex in column order, so the result does not depend on the thread count.

use std::sync::Arc;

use rayon::prelude::*;

use super::pattern::{Pattern, SparseSym};
use super::Laplacian;
use crate::sum::Sum;

/// `L` for `positions` (`#V×3`) on `pattern` (built from the mesh's `#F×3` `faces`),
/// for the variant `laplacian` (`Auto` means its first variant).
pub fn stiffness_matrix(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    pattern: &Arc<Pattern>,
    laplacian: Laplacian,
) -> SparseSym {
    let laplacian = match laplacian {
        Laplacian::Auto => Laplacian::AUTO_SEQUENCE[0].0,
        l => l,
    };
    // Squared edge lengths opposite each corner, from the same subtraction for both
    // faces of an edge (|p − q| = |q − p| exactly), and their square roots.
    let mut squared: Vec<[f64; 3]> = faces
        .par_iter()
        .map(|f| {
            std::array::from_fn(|k| {
                let (p, q) = (
                    positions[f[(k + 1) % 3] as usize],
                    positions[f[(k + 2) % 3] as usize],
                );
                dist2(&p, &q)
            })
        })
        .collect();
    let mut lengths: Vec<[f64; 3]> =
        squared.par_iter().map(|s| s.map(f64::sqrt)).collect();
    if laplacian.mollified() {
        let eps = mollification(positions, pattern, &lengths);
        if eps > 0.0 {
            lengths.par_iter_mut().zip(squared.par_iter_mut()).for_each(|(l, s)| {
                for k in 0..3 {
                    l[k] += eps;
                    s[k] = l[k] * l[k];
                }
            });
        }
    }
    let weights: Vec<[f64; 3]> = lengths
        .par_iter()
        .zip(&squared)
        .map(|(l, s)| half_cotangents(l, s, laplacian.mollified()))
        .collect();
    let mut values = vec![0.0; pattern.nnz()];
    for (w, slots) in weights.iter().zip(&pattern.face_slots) {
        for k in 0..3 {
            values[slots[k][0]] += w[k];
            values[slots[k][1]] += w[k];
        }
    }
    if laplacian.clipped() {
        for v in values.iter_mut() {
            if *v < 0.0 {
                *v = 0.0;
            }
        }
    }
    let p = &**pattern;
    let diag: Vec<f64> = (0..p.n())
        .into_par_iter()
        .with_min_len(4096)
        .map(|i| {
            let mut s = Sum::new();
            for k in p.row_ptr[i]..p.row_ptr[i + 1] {
                if k != p.diag[i] {
                    s.add(values[k]);
                }
            }
            -s.value()
        })
        .collect();
    for (i, d) in diag.into_iter().enumerate() {
        values[p.diag[i]] = d;
    }
    SparseSym { pattern: Arc::clone(pattern), values }
}

/// `½ cot` at each corner from the lengths `l` (and squared lengths `s`) of the
/// opposite edges. With `guard`, a face whose area is not positive (impossible after
/// mollification, but rounding is not proven away) contributes 0 instead of `inf`.
#[inline]
fn half_cotangents(l: &[f64; 3], s: &[f64; 3], guard: bool) -> [f64; 3] {
    let dbl = double_area_from_lengths(l);
    if guard && !(dbl > 0.0 && dbl.is_finite()) {
        return [0.0; 3];
    }
    std::array::from_fn(|k| (s[(k + 1) % 3] + s[(k + 2) % 3] - s[k]) / dbl / 4.0)
}

/// Twice the area of a triangle with edge lengths `l`, by Kahan's Heron formula; 0
/// where rounding makes the product negative (libigl `doublearea(l, 0)`).
#[inline]
pub fn double_area_from_lengths(l: &[f64; 3]) -> f64 {
    let mut s = *l;
    // a ≥ b ≥ c
    if s[0] < s[1] {
        s.swap(0, 1);
    }
    if s[1] < s[2] {
        s.swap(1, 2);
    }
    if s[0] < s[1] {
        s.swap(0, 1);
    }
    let [a, b, c] = s;
    let arg = (a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c));
    let d = 2.0 * 0.25 * arg.sqrt();
    if d.is_nan() {
        0.0
    } else {
        d
    }
}

/// Sharp & Crane's ε for the faces' `lengths` (see the module docs).
fn mollification(positions: &[[f64; 3]], pattern: &Pattern, lengths: &[[f64; 3]]) -> f64 {
    let total: Sum = pattern
        .edges
        .iter()
        .map(|&[u, v]| dist(&positions[u as usize], &positions[v as usize]))
        .collect();
    let delta = 1e-5 * total.value() / pattern.edges.len().max(1) as f64;
    lengths
        .par_iter()
        .map(|l| {
            (0..3)
                .map(|k| delta - l[(k + 1) % 3] - l[(k + 2) % 3] + l[k])
                .fold(0.0f64, f64::max)
        })
        .reduce(|| 0.0, f64::max)
}

#[inline]
fn dist2(p: &[f64; 3], q: &[f64; 3]) -> f64 {
    let d = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
    d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
}

#[inline]
fn dist(p: &[f64; 3], q: &[f64; 3]) -> f64 {
    dist2(p, q).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flow::families;

    const ALL: [Laplacian; 4] = [
        Laplacian::Cotan,
        Laplacian::Mollified,
        Laplacian::Clipped,
        Laplacian::MollifiedClipped,
    ];

    fn build(m: &crate::mesh::TriMesh, l: Laplacian) -> SparseSym {
        let p = Arc::new(Pattern::new(m.positions.len(), &m.faces));
        stiffness_matrix(&m.positions, &m.faces, &p, l)
    }

    #[test]
    fn invariants_on_every_family() {
        for (name, m) in families::flow_families() {
            for l in ALL {
                let lm = build(&m, l);
                if !l.mollified() && !lm.is_finite() {
                    // cotan on a zero-area face, or on a needle whose Heron area
                    // rounds to zero: infinite, as libigl's.
                    assert!(
                        matches!(name, "zero_area_face" | "needle_face"),
                        "{name} {l:?}"
                    );
                    continue;
                }
                assert!(lm.is_finite(), "{name} {l:?}");
                let p = &lm.pattern;
                let ones = vec![[1.0; 3]; p.n()];
                let scale = lm.values.iter().fold(0.0f64, |a, v| a.max(v.abs()));
                for (i, y) in lm.mul(&ones).iter().enumerate() {
                    assert!(
                        y[0].abs() <= 1e-12 * scale.max(1.0),
                        "{name} {l:?} row {i}: {y:?}"
                    );
                }
                for i in 0..p.n() {
                    assert!(lm.values[p.diag[i]] <= 0.0, "{name} {l:?} diag {i}");
                    for k in p.row_ptr[i]..p.row_ptr[i + 1] {
                        let j = p.cols[k] as usize;
                        assert_eq!(lm.values[k], lm.get(j, i), "{name} {l:?} symmetry");
                        if l.clipped() && j != i {
                            assert!(lm.values[k] >= 0.0, "{name} {l:?}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn mollified_equals_cotan_on_a_good_mesh() {
        let m = families::icosphere(2);
        let (a, b) = (build(&m, Laplacian::Cotan), build(&m, Laplacian::Mollified));
        for (x, y) in a.values.iter().zip(&b.values) {
            assert!((x - y).abs() <= 1e-9 * x.abs().max(1e-300), "{x} {y}");
        }
    }

    #[test]
    fn mollified_is_finite_on_zero_area_and_needle_faces() {
        for m in [families::zero_area_face(), families::needle_face()] {
            assert!(build(&m, Laplacian::Mollified).is_finite());
            assert!(build(&m, Laplacian::MollifiedClipped).is_finite());
        }
        assert!(!build(&families::zero_area_face(), Laplacian::Cotan).is_finite());
    }

    #[test]
    fn cotan_matches_the_right_triangle() {
        // Right isosceles triangle: corner angles 90°, 45°, 45°; ½cot = 0, ½, ½.
        let m = crate::mesh::TriMesh::new(
            vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            vec![[0, 1, 2]],
        );
        let l = build(&m, Laplacian::Cotan);
        assert!(l.get(1, 2).abs() < 1e-15);
        assert!((l.get(0, 1) - 0.5).abs() < 1e-15);
        assert!((l.get(0, 2) - 0.5).abs() < 1e-15);
        assert!((l.get(0, 0) + 1.0).abs() < 1e-15);
    }
}

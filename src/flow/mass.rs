//! The lumped mass matrix `M` (`#V×#V` diagonal, returned as its `#V` diagonal; libigl
//! `massmatrix.h`), rebuilt every step from the current positions.
//!
//! * barycentric: a third of each face's area to each corner (positive wherever a
//!   vertex has a face of non-zero area; sums to the area);
//! * voronoi: Meyer, Desbrun, Schröder, Barr 2003, circumcentric Voronoi region of
//!   each corner, `⅛(|e_ij|² cot θ_k + |e_ik|² cot θ_j)`: negative at an obtuse
//!   corner's neighbours when the circumcentre lies outside the face; sums to the area;
//! * mixed: Meyer et al. 2003 Fig. 4 (libigl's `MASSMATRIX_TYPE_VORONOI`): Voronoi on
//!   non-obtuse faces, and on an obtuse face half its area to the obtuse corner and a
//!   quarter to each other corner. Non-negative; sums to the area.
//!
//! Zero-area faces add nothing. Per-face terms are computed in parallel and added per
//! vertex in face order, so the result does not depend on the thread count.

use rayon::prelude::*;

use super::Mass;

/// `M`'s `#V` diagonal for `positions` (`#V×3`) and `faces` (`#F×3`), and the `#F`
/// face areas.
pub fn mass_matrix(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    kind: Mass,
) -> (Vec<f64>, Vec<f64>) {
    let per_face: Vec<([f64; 3], f64)> = faces
        .par_iter()
        .with_min_len(4096)
        .map(|f| corner_areas(positions, f, kind))
        .collect();
    let mut m = vec![0.0; positions.len()];
    for (f, (q, _)) in faces.iter().zip(&per_face) {
        for k in 0..3 {
            m[f[k] as usize] += q[k];
        }
    }
    (m, per_face.into_iter().map(|(_, a)| a).collect())
}

/// The `#F` face areas of `faces` over `positions`, the bits [`mass_matrix`] computes.
pub fn face_areas(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Vec<f64> {
    faces
        .par_iter()
        .with_min_len(4096)
        .map(|f| triangle_area(&f.map(|v| positions[v as usize])))
        .collect()
}

/// The barycentric `M` (`n` vertices) from the face areas of [`face_areas`]: the
/// bits of `mass_matrix(…, Mass::Barycentric).0` without recomputing the areas (the
/// flow has them from its collapse test of the same iterate).
pub fn barycentric_from_areas(n: usize, faces: &[[u32; 3]], areas: &[f64]) -> Vec<f64> {
    let mut m = vec![0.0; n];
    for (f, &a) in faces.iter().zip(areas) {
        if a > 0.0 {
            let q = a / 3.0;
            for &v in f {
                m[v as usize] += q;
            }
        }
    }
    m
}

/// The area of the triangle `p`.
#[inline]
fn triangle_area(p: &[[f64; 3]; 3]) -> f64 {
    0.5 * norm(&cross(&sub(&p[1], &p[0]), &sub(&p[2], &p[0])))
}

/// The three corners' shares of face `f` and its area.
#[inline]
fn corner_areas(positions: &[[f64; 3]], f: &[u32; 3], kind: Mass) -> ([f64; 3], f64) {
    let p = f.map(|v| positions[v as usize]);
    let area = triangle_area(&p);
    if area.is_nan() || area <= 0.0 {
        return ([0.0; 3], area.max(0.0));
    }
    if kind == Mass::Barycentric {
        return ([area / 3.0; 3], area);
    }
    // Edge k is opposite corner k; dot[k] = (p_{k+1} − p_k)·(p_{k+2} − p_k), the
    // cosine's numerator at corner k; cot θ_k = dot[k] / (2A).
    let sq: [f64; 3] = std::array::from_fn(|k| {
        let d = sub(&p[(k + 2) % 3], &p[(k + 1) % 3]);
        dot(&d, &d)
    });
    let dots: [f64; 3] = std::array::from_fn(|k| {
        dot(&sub(&p[(k + 1) % 3], &p[k]), &sub(&p[(k + 2) % 3], &p[k]))
    });
    if kind == Mass::Mixed {
        if let Some(o) = (0..3).find(|&k| dots[k] < 0.0) {
            let mut q = [area / 4.0; 3];
            q[o] = area / 2.0;
            return (q, area);
        }
    }
    // Corner k's Voronoi area: ⅛(|e_{k,k+1}|² cot θ_{k+2} + |e_{k,k+2}|² cot θ_{k+1});
    // edge (k, k+1) is opposite corner k+2.
    let cot = dots.map(|d| d / (2.0 * area));
    let q = std::array::from_fn(|k| {
        let (j, l) = ((k + 1) % 3, (k + 2) % 3);
        (sq[l] * cot[l] + sq[j] * cot[j]) / 8.0
    });
    (q, area)
}

#[inline]
fn sub(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline]
fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline]
pub(crate) fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

#[inline]
fn norm(a: &[f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flow::families;

    #[test]
    fn positive_and_sums_to_the_area() {
        for (name, m) in families::flow_families() {
            for kind in [Mass::Barycentric, Mass::Mixed, Mass::Voronoi] {
                let (d, areas) = mass_matrix(&m.positions, &m.faces, kind);
                let total: f64 = areas.iter().sum();
                let sum: f64 = d.iter().sum();
                assert!((sum - total).abs() <= 1e-12 * total, "{name} {kind:?}");
                if kind != Mass::Voronoi && !families::has_zero_area_face(&m) {
                    assert!(d.iter().all(|&x| x > 0.0), "{name} {kind:?}");
                }
            }
        }
    }

    /// The flow's shortcut: the same bits as the full computation, zero-area faces
    /// included.
    #[test]
    fn barycentric_from_areas_is_mass_matrix() {
        for (name, m) in families::flow_families() {
            let (d, areas) = mass_matrix(&m.positions, &m.faces, Mass::Barycentric);
            let a = face_areas(&m.positions, &m.faces);
            assert!(
                a.iter().zip(&areas).all(|(x, y)| x.to_bits() == y.to_bits()),
                "{name}"
            );
            let b = barycentric_from_areas(m.positions.len(), &m.faces, &a);
            assert!(b.iter().zip(&d).all(|(x, y)| x.to_bits() == y.to_bits()), "{name}");
        }
    }

    #[test]
    fn voronoi_of_an_equilateral_triangle_is_a_third() {
        let s = 3f64.sqrt() / 2.0;
        let p = vec![[0.0; 3], [1.0, 0.0, 0.0], [0.5, s, 0.0]];
        let (d, a) = mass_matrix(&p, &[[0, 1, 2]], Mass::Voronoi);
        for x in d {
            assert!((x - a[0] / 3.0).abs() < 1e-15);
        }
    }

    #[test]
    fn mixed_gives_half_to_the_obtuse_corner() {
        let p = vec![[0.0; 3], [1.0, 0.0, 0.0], [0.5, 0.1, 0.0]];
        let (d, a) = mass_matrix(&p, &[[0, 1, 2]], Mass::Mixed);
        assert!((d[2] - a[0] / 2.0).abs() < 1e-15);
        assert!((d[0] - a[0] / 4.0).abs() < 1e-15);
    }
}

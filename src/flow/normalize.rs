//! Area, area-weighted centroid and signed volume, and the unit-area frame.
//!
//! Sums are compensated ([`Sum`]) over fixed chunks of faces merged in order, so the
//! results do not depend on the thread count.

use rayon::prelude::*;

use super::mass::cross;
use crate::predicates::{max_abs, power_of_two_factors};
use crate::sum::{Sum, Sums};

/// Faces per chunk of the parallel sums (fixed: the result must not depend on how
/// rayon splits the work).
const CHUNK: usize = 8192;

/// The total area of `faces` (`#F×3`) over `positions` (`#V×3`) and the area-weighted
/// centroid of the face barycentres (gptoolbox's recentring).
pub fn area_centroid(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> (f64, [f64; 3]) {
    area_centroid_into(positions, faces, &mut Vec::new())
}

/// [`area_centroid`], and every face's area in `areas` (`#F`, replaced): the
/// iterate's one pass over its faces per flow step.
pub fn area_centroid_into(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    areas: &mut Vec<f64>,
) -> (f64, [f64; 3]) {
    areas.clear();
    areas.resize(faces.len(), 0.0);
    let parts: Vec<Sums<4>> = faces
        .par_chunks(CHUNK)
        .zip(areas.par_chunks_mut(CHUNK))
        .map(|(chunk, out)| {
            let mut s = Sums::new();
            for (f, out) in chunk.iter().zip(out) {
                let p = f.map(|v| positions[v as usize]);
                let n = cross(&sub(&p[1], &p[0]), &sub(&p[2], &p[0]));
                let a = 0.5 * (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
                *out = a;
                let m = |k: usize| a * (p[0][k] + p[1][k] + p[2][k]) / 3.0;
                s.add([a, m(0), m(1), m(2)]);
            }
            s
        })
        .collect();
    let mut total = [Sum::new(); 4];
    for p in parts {
        for k in 0..4 {
            total[k].merge(p.get(k));
        }
    }
    let area = total[0].value();
    (area, std::array::from_fn(|k| total[k + 1].value() / area))
}

/// The signed volume `Σ det[a b c] / 6` (positive for an outward-oriented closed mesh).
pub fn signed_volume(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> f64 {
    let parts: Vec<Sum> = faces
        .par_chunks(CHUNK)
        .map(|chunk| {
            let mut s = Sum::new();
            for f in chunk {
                let [a, b, c] = f.map(|v| positions[v as usize]);
                let n = cross(&b, &c);
                s.add((a[0] * n[0] + a[1] * n[1] + a[2] * n[2]) / 6.0);
            }
            s
        })
        .collect();
    let mut total = Sum::new();
    for p in parts {
        total.merge(p);
    }
    total.value()
}

/// A similarity `x ↦ (x − centre) / scale` to the normalized frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// The centroid.
    pub centre: [f64; 3],
    /// `sqrt(area)`.
    pub scale: f64,
}

impl Frame {
    /// The frame in which `positions` have unit area, centred at their centroid.
    /// `None` when the area is zero or not finite.
    ///
    /// Squared coordinates leave f64's range beyond about `2^±511`, so a mesh whose
    /// largest coordinate lies outside `2^±400` is measured scaled by the
    /// power of two that brings that coordinate into `[1, 2)` — exact, so the frame
    /// is the unscaled mesh's scaled back, to the bit, and the flow of a mesh scaled by
    /// `2^k` is the flow of the mesh (the exact test rescales the same way).
    pub fn of(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Option<Frame> {
        let largest = max_abs(positions);
        let in_range = (FRAME_MIN..=FRAME_MAX).contains(&largest);
        if in_range || largest == 0.0 || !largest.is_finite() {
            let (area, centre) = area_centroid(positions, faces);
            return (area > 0.0 && area.is_finite())
                .then(|| Frame { centre, scale: area.sqrt() });
        }
        let (down, up) = power_of_two_factors(largest, 0);
        let scaled: Vec<[f64; 3]> =
            positions.iter().map(|p| p.map(|c| c * down * up)).collect();
        let (area, centre) = area_centroid(&scaled, faces);
        let back = |x: f64| x / down / up;
        let frame = Frame { centre: centre.map(back), scale: back(area.sqrt()) };
        (area > 0.0 && area.is_finite() && frame.scale > 0.0 && frame.scale.is_finite())
            .then_some(frame)
    }

    /// [`Frame::of`], and the face areas of `positions` mapped into the frame
    /// (`areas`, `#F`: each face's area over the total; replaced).
    pub fn of_with_areas(
        positions: &[[f64; 3]],
        faces: &[[u32; 3]],
        areas: &mut Vec<f64>,
    ) -> Option<Frame> {
        let (area, centre) = area_centroid_into(positions, faces, areas);
        let ok = area > 0.0 && area.is_finite();
        if ok {
            areas.par_iter_mut().with_min_len(4096).for_each(|a| *a /= area);
        }
        ok.then(|| Frame { centre, scale: area.sqrt() })
    }

    /// Maps `positions` into this frame, in place.
    pub fn to_normalized(&self, positions: &mut [[f64; 3]]) {
        let (c, s) = (self.centre, self.scale);
        positions.par_iter_mut().with_min_len(4096).for_each(|p| {
            for k in 0..3 {
                p[k] = (p[k] - c[k]) / s;
            }
        });
    }

    /// `positions` of this frame mapped back (`x·scale + centre`).
    pub fn to_input(&self, positions: &[[f64; 3]], out: &mut Vec<[f64; 3]>) {
        let (c, s) = (self.centre, self.scale);
        out.clear();
        out.par_extend(
            positions
                .par_iter()
                .with_min_len(4096)
                .map(|p| std::array::from_fn(|k| p[k] * s + c[k])),
        );
    }
}

/// Outside `FRAME_MIN..=FRAME_MAX` (`2^-400`, `2^400`) in its largest coordinate, a
/// mesh's frame is measured at a power-of-two scale ([`Frame::of`]): well inside
/// `2^±511`, where squares of coordinate differences stay normal doubles.
const FRAME_MIN: f64 = 3.8725919148493183e-121;
const FRAME_MAX: f64 = 2.5822498780869086e120;

#[inline]
fn sub(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flow::families;

    #[test]
    fn frame_range_is_two_to_the_400() {
        assert_eq!(FRAME_MIN, 2f64.powi(-400));
        assert_eq!(FRAME_MAX, 2f64.powi(400));
    }

    #[test]
    fn cube_area_volume_centroid() {
        let m = families::cube();
        let (a, c) = area_centroid(&m.positions, &m.faces);
        assert!((a - 6.0).abs() < 1e-14);
        for k in 0..3 {
            assert!((c[k] - 0.5).abs() < 1e-14);
        }
        assert!((signed_volume(&m.positions, &m.faces) - 1.0).abs() < 1e-14);
        let f = Frame::of(&m.positions, &m.faces).unwrap();
        let mut p = m.positions.clone();
        f.to_normalized(&mut p);
        let (a, c) = area_centroid(&p, &m.faces);
        assert!((a - 1.0).abs() < 1e-14 && c.iter().all(|x| x.abs() < 1e-15));
        // The normalized face areas of one pass are those of the normalized mesh.
        let mut areas = Vec::new();
        assert_eq!(Frame::of_with_areas(&m.positions, &m.faces, &mut areas), Some(f));
        let want = crate::flow::mass::face_areas(&p, &m.faces);
        assert_eq!(areas.len(), want.len());
        for (a, w) in areas.iter().zip(&want) {
            assert!((a - w).abs() <= 1e-15 * w, "{a} {w}");
        }
        let mut back = Vec::new();
        f.to_input(&p, &mut back);
        for (x, y) in back.iter().zip(&m.positions) {
            for k in 0..3 {
                assert!((x[k] - y[k]).abs() < 1e-15);
            }
        }
    }
}

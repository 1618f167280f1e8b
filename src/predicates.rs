//! Exact orientation predicates: the only place `robust` is called.

/// Whether the triangle `a b c` has exactly zero area (its corners are collinear or
/// coincide), decided exactly: a 3-D triangle has zero area iff its projections onto
/// the three coordinate planes all do.
pub fn is_degenerate_triangle(a: &[f64; 3], b: &[f64; 3], c: &[f64; 3]) -> bool {
    let o = |i: usize, j: usize| {
        robust::orient2d(
            robust::Coord { x: a[i], y: a[j] },
            robust::Coord { x: b[i], y: b[j] },
            robust::Coord { x: c[i], y: c[j] },
        )
    };
    o(0, 1) == 0.0 && o(1, 2) == 0.0 && o(2, 0) == 0.0
}

//! Exact triangle–triangle intersection (placeholder until the narrow phase lands).

/// Placeholder.
pub fn faces_intersect(positions: &[[f64; 3]], f: [u32; 3], g: [u32; 3]) -> bool {
    let _ = (positions, f, g);
    false
}

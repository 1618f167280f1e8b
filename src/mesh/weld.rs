//! Welding (placeholder).
/// Placeholder.
pub struct Welded;
/// Placeholder.
pub fn weld() {}

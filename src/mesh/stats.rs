//! Mesh statistics (placeholder).
/// Placeholder.
pub struct Topology;
/// Placeholder.
pub fn mesh_stats() {}

//! Mesh-level intersection tests (filled after the narrow phase lands).

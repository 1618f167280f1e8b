//! Exact self-intersection detection (placeholder).

pub mod tri_tri;

//! Report types (placeholder).

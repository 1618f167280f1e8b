//! The batch pipeline (placeholder).

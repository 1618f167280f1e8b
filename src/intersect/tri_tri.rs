//! Exact triangle–triangle intersection (placeholder).

//! Accurate summation (placeholder).

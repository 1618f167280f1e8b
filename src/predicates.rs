//! Exact orientation predicates: the only place `robust` is called (placeholder).

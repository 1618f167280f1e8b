//! meshfix: batch diagnosis and repair of triangle meshes.
//!
//! The data flows one way (see `DESIGN.md`):
//!
//! ```text
//! io (read) → mesh (weld, topology, stats) → intersect (BVH + exact tri-tri)
//!           → flow → volume → io (write)
//! pipeline: files → rayon → process_file → FileReport → report (serde)
//! ```
//!
//! The library never depends on clap or indicatif; the `meshfix` binary (feature
//! `cli`, on by default) is a thin layer over [`pipeline`].

// Loops over the three coordinates (`for k in 0..3`) index several arrays at once and
// read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

pub mod deadline;
pub mod error;
pub mod flow;
pub mod intersect;
pub mod io;
pub mod mesh;
pub mod pipeline;
pub mod predicates;
pub mod report;
pub mod sum;
pub use pipeline::{Config, FailOn};

pub use error::{Error, ErrorKind, Result};
pub use mesh::TriMesh;

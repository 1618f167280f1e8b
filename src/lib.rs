//! meshfix: batch diagnosis and repair of triangle meshes.
//!
//! The data flows one way (see `DESIGN.md`):
//!
//! ```text
//! io (read) → mesh (weld, connectivity, stats) → intersect (BVH + exact tri-tri)
//!           → volume (winding numbers) → flow (cMCF) → io (write)
//! config (validated) → pipeline: files → rayon → commands (check | …) → FileReport
//!                    → report (serde) → report::export (JSON, JSONL, …)
//! ```
//!
//! [`geometry`] and [`predicates`] are the primitives every stage shares: float
//! vector arithmetic and boxes, and the exact orientation signs with the queries built
//! on them.
//!
//! The library never depends on clap or indicatif; the `meshfix` binary (feature
//! `cli`, on by default) is a thin layer over [`config`] and [`pipeline`].

// Loops over the three coordinates (`for k in 0..3`) index several arrays at once and
// read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

pub mod commands;
pub mod config;
pub mod deadline;
pub mod error;
pub mod flow;
pub mod geometry;
pub mod intersect;
pub mod io;
pub mod mesh;
pub mod pipeline;
pub mod policy;
pub mod predicates;
pub mod render;
pub mod report;
pub mod sum;
pub mod volume;
pub use config::{Config, FailOn};

pub use error::{Error, ErrorKind, Result};
pub use mesh::TriMesh;

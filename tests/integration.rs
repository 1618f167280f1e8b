//! The one integration-test binary (ripgrep's layout): modules by area.

mod util;

mod assemblies;
mod batch;
mod cli;
mod flow;
mod fuzz;
mod intersect;
mod scenes;
mod shared_meshes;

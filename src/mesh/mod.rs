//! The triangle mesh type and what is computed from its connectivity.
//!
//! A [`TriMesh`] is `#V×3` f64 positions and `#F×3` u32 corner indices, exactly as a
//! reader produced it (a "soup" for STL). [`weld`] merges bit-identical positions,
//! [`Connectivity`] holds the welded mesh's edges, adjacency, components and fans (built
//! once, shared by the statistics and the self-intersection test), and [`mesh_stats`]
//! describes the welded mesh ([`MeshStats`]; the report's type is made from it).
//! [`families`] generates the small meshes that tests loop over. [`Attributes`] holds
//! what a file carries beside the geometry (texture coordinates, normals, colours),
//! per face corner, outside the mesh.

mod attributes;
mod connectivity;
pub mod distance;
pub mod families;
mod stats;
mod weld;

pub use attributes::{Attributes, ColorType, Colors, Corners, NO_VALUE};
pub(crate) use connectivity::{
    face_adjacency_from_corners, sort_corners, sort_corners_with_ends,
};
pub use connectivity::{Connectivity, Topology, NONE};
pub use stats::{mesh_stats, MeshStats};
pub use weld::{weld, Welded};
/// A triangle mesh: `#V×3` positions and `#F×3` faces indexing into them.
///
/// Faces are counter-clockwise seen from outside for an outward-oriented mesh (the
/// convention under which `signed_volume` is positive).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriMesh {
    /// `#V×3` vertex positions.
    pub positions: Vec<[f64; 3]>,
    /// `#F×3` vertex indices, each `< positions.len()`.
    pub faces: Vec<[u32; 3]>,
}

impl TriMesh {
    /// A mesh from positions and faces, without any check.
    pub fn new(positions: Vec<[f64; 3]>, faces: Vec<[u32; 3]>) -> Self {
        TriMesh { positions, faces }
    }

    /// The three corner positions of face `f`.
    #[inline]
    pub fn triangle(&self, f: usize) -> [[f64; 3]; 3] {
        let [a, b, c] = self.faces[f];
        [
            self.positions[a as usize],
            self.positions[b as usize],
            self.positions[c as usize],
        ]
    }
}

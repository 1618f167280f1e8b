//! The report's [`MeshStats`] from the mesh stage's [`mesh::MeshStats`]: the report
//! depends on `mesh`, never the other way round.

use super::{finite, Bbox, MeshStats};
use crate::mesh;

impl From<&mesh::MeshStats> for MeshStats {
    /// The report's statistics, with `solid_volume` and `self_intersections` left
    /// `null` (other stages fill them) and non-finite floats made `null`.
    fn from(s: &mesh::MeshStats) -> MeshStats {
        MeshStats {
            vertices: s.vertices,
            faces: s.faces,
            duplicate_vertices: s.duplicate_vertices,
            unreferenced_vertices: s.unreferenced_vertices,
            degenerate_faces: s.degenerate_faces,
            duplicate_faces: s.duplicate_faces,
            edges: s.edges,
            boundary_edges: s.boundary_edges,
            boundary_loops: s.boundary_loops,
            non_manifold_edges: s.non_manifold_edges,
            non_manifold_vertices: s.non_manifold_vertices,
            inconsistent_edges: s.inconsistent_edges,
            components: s.components,
            euler_characteristic: s.euler_characteristic,
            genus: s.genus,
            closed: s.closed,
            manifold: s.manifold,
            oriented: s.oriented,
            area: finite(s.area),
            signed_volume: finite(s.signed_volume),
            solid_volume: None,
            bbox: Bbox { min: s.bbox.min, max: s.bbox.max },
            self_intersections: None,
            solid_volume_note: None,
        }
    }
}

impl From<mesh::MeshStats> for MeshStats {
    fn from(s: mesh::MeshStats) -> MeshStats {
        MeshStats::from(&s)
    }
}

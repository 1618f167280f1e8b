//! Statistics of a welded mesh: the counts of its [`Connectivity`], area, signed
//! volume, bounding box (DESIGN.md `MeshStats`, less what other modules compute).

use rayon::prelude::*;

use super::connectivity::Connectivity;
use super::Welded;
use crate::geometry::{cross, dot, norm, sub, Aabb};
use crate::predicates::is_degenerate_triangle;
use crate::sum::Sum;

/// What `mesh` computes of DESIGN.md's `MeshStats` (the report's
/// `report::MeshStats` is made from it, adding the self-intersections and the solid
/// volume).
#[derive(Clone, Debug, PartialEq)]
pub struct MeshStats {
    /// Welded vertices that some face uses.
    pub vertices: usize,
    /// Triangles.
    pub faces: usize,
    /// File vertices merged into another with a bit-identical position.
    pub duplicate_vertices: usize,
    /// Welded vertices no face uses (dropped).
    pub unreferenced_vertices: usize,
    /// Faces of exactly zero area (collinear or repeated corners).
    pub degenerate_faces: usize,
    /// Faces with the same vertex set as an earlier face (later copies counted).
    pub duplicate_faces: usize,
    /// Distinct undirected edges.
    pub edges: usize,
    /// Edges used by exactly one face.
    pub boundary_edges: usize,
    /// Connected components of the boundary edges.
    pub boundary_loops: usize,
    /// Edges used by more than two faces.
    pub non_manifold_edges: usize,
    /// Vertices on a non-manifold edge or whose faces form more than one fan.
    pub non_manifold_vertices: usize,
    /// Edges used by exactly two faces that traverse it in the same direction.
    pub inconsistent_edges: usize,
    /// Connected components, connected through shared edges.
    pub components: usize,
    /// V − E + F.
    pub euler_characteristic: i64,
    /// Sum over components of (2 − χ)/2; `None` unless closed and manifold (or when a
    /// component's χ is odd).
    pub genus: Option<i64>,
    /// No boundary edges.
    pub closed: bool,
    /// No non-manifold edges or vertices.
    pub manifold: bool,
    /// No inconsistent edges.
    pub oriented: bool,
    /// Total area (compensated sum; may be infinite on overflow).
    pub area: f64,
    /// Divergence-theorem volume Σ a·(b×c)/6 (compensated sum); positive for a closed
    /// mesh with outward faces.
    pub signed_volume: f64,
    /// Bounding box of the positions (empty: `min` = +∞, `max` = −∞, for no vertex).
    pub bbox: Aabb,
}

/// The statistics of a welded mesh, whose `connectivity` was built from
/// `welded.mesh` ([`Connectivity::new`]).
pub fn mesh_stats(welded: &Welded, connectivity: &Connectivity) -> MeshStats {
    let mesh = &welded.mesh;
    let topo = &connectivity.topology;
    let mut bbox = Aabb::EMPTY;
    for p in &mesh.positions {
        bbox.grow(p);
    }
    let closed = topo.boundary_edges == 0;
    // The divergence-theorem volume Σ a·(b×c)/6 does not depend on the origin when the
    // faces form a 2-cycle (every edge traversed equally often both ways), but its
    // rounding does: a scan in world coordinates 1e8 away from the origin has terms of
    // ~1e24 that cancel to its volume, losing every digit. Then the sum is taken about
    // the bounding box's centre (the same value in exact arithmetic); otherwise (open
    // or inconsistently oriented meshes) the sum depends on the origin, so it stays
    // about the origin, as defined.
    let o = if topo.balanced {
        std::array::from_fn(|k| 0.5 * bbox.min[k] + 0.5 * bbox.max[k])
    } else {
        [0.0; 3]
    };
    // Per face: |(b−a)×(c−a)| (twice the area), a·(b×c) (six times the signed volume)
    // and whether the area is exactly zero. Fixed chunks merged in order keep the sums
    // identical for any thread count.
    let (area, volume, degenerate_faces) = mesh
        .faces
        .par_chunks(4096)
        .enumerate()
        .map(|(chunk, faces)| {
            let (mut area, mut volume, mut degenerate) = (Sum::new(), Sum::new(), 0usize);
            for k in 0..faces.len() {
                let [a, b, c] = mesh.triangle(chunk * 4096 + k);
                if is_degenerate_triangle(&a, &b, &c) {
                    degenerate += 1;
                }
                area.add(norm(&cross(&sub(&b, &a), &sub(&c, &a))));
                let (a, b, c) = (sub(&a, &o), sub(&b, &o), sub(&c, &o));
                volume.add(dot(&a, &cross(&b, &c)));
            }
            (area, volume, degenerate)
        })
        .collect::<Vec<_>>()
        .into_iter()
        .fold((Sum::new(), Sum::new(), 0), |(mut a, mut v, d), (ca, cv, cd)| {
            a.merge(ca);
            v.merge(cv);
            (a, v, d + cd)
        });
    let manifold = topo.non_manifold_edges == 0 && topo.non_manifold_vertices == 0;
    MeshStats {
        vertices: mesh.positions.len(),
        faces: mesh.faces.len(),
        duplicate_vertices: welded.duplicate_vertices,
        unreferenced_vertices: welded.unreferenced_vertices,
        degenerate_faces,
        duplicate_faces: topo.duplicate_faces,
        edges: topo.edges,
        boundary_edges: topo.boundary_edges,
        boundary_loops: topo.boundary_loops,
        non_manifold_edges: topo.non_manifold_edges,
        non_manifold_vertices: topo.non_manifold_vertices,
        inconsistent_edges: topo.inconsistent_edges,
        components: topo.components,
        euler_characteristic: topo.euler_characteristic,
        genus: if closed && manifold { topo.genus_sum } else { None },
        closed,
        manifold,
        oriented: topo.inconsistent_edges == 0,
        // Halve and divide by six once, at the end: one rounding instead of one per face.
        area: 0.5 * area.value(),
        signed_volume: volume.value() / 6.0,
        bbox,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::families::{self, cube};
    use crate::mesh::weld;
    use crate::mesh::TriMesh;

    fn stats(m: &TriMesh) -> MeshStats {
        let w = weld(m);
        let c = Connectivity::new(&w.mesh);
        mesh_stats(&w, &c)
    }

    #[test]
    fn unit_cube() {
        let s = stats(&cube());
        assert_eq!((s.vertices, s.faces, s.edges), (8, 12, 18));
        assert_eq!(s.euler_characteristic, 2);
        assert_eq!(s.genus, Some(0));
        assert!(s.closed && s.manifold && s.oriented);
        assert_eq!(s.components, 1);
        assert_eq!(s.area, 6.0);
        assert_eq!(s.signed_volume, 1.0);
        assert_eq!(s.bbox, Aabb { min: [0.0; 3], max: [1.0; 3] });
        assert_eq!((s.boundary_edges, s.boundary_loops, s.degenerate_faces), (0, 0, 0));
    }

    #[test]
    fn closed_manifold_family_invariants() {
        for (name, m) in families::closed_manifold() {
            let s = stats(&m);
            assert!(s.closed && s.manifold && s.oriented, "{name}");
            assert_eq!((s.boundary_edges, s.boundary_loops), (0, 0), "{name}");
            assert_eq!(2 * s.edges, 3 * s.faces, "{name}: every edge on two faces");
            assert!(s.signed_volume > 0.0, "{name}: outward faces");
            let g = s.genus.expect(name);
            assert_eq!(s.euler_characteristic, 2 * s.components as i64 - 2 * g, "{name}");
            // The volume flips sign with the orientation.
            let mut flipped = m.clone();
            for f in &mut flipped.faces {
                f.swap(1, 2);
            }
            let t = stats(&flipped);
            assert_eq!(t.signed_volume, -s.signed_volume, "{name}");
            assert!(t.oriented, "{name}");
        }
    }

    #[test]
    fn families_have_the_flaws_they_are_named_for() {
        for (name, m) in families::with_boundary() {
            let s = stats(&m);
            assert!(!s.closed && s.boundary_loops == 1 && s.genus.is_none(), "{name}");
            assert!(s.manifold && s.oriented, "{name}");
        }
        for (name, m) in families::non_manifold() {
            let s = stats(&m);
            assert!(!s.manifold && s.non_manifold_vertices > 0, "{name}");
            assert_eq!(s.genus, None, "{name}");
        }
        for (name, m) in families::degenerate() {
            let s = stats(&m);
            assert!(s.area.is_finite() && s.signed_volume.is_finite(), "{name}");
            let zero_area = s.degenerate_faces > 0;
            assert_eq!(
                zero_area,
                matches!(name, "zero_area_face" | "repeated_index_face"),
                "{name}"
            );
            assert_eq!(s.duplicate_faces, (name == "duplicate_face") as usize, "{name}");
        }
    }

    #[test]
    fn volume_of_a_cube_far_from_the_origin_keeps_its_digits() {
        // Integer coordinates near 1e8: origin-based terms are ~1e24 and their rounding
        // errors (~1e8) would swamp the volume 1.
        let m = cube();
        let far = TriMesh::new(
            m.positions.iter().map(|p| [p[0] + 1e8, p[1] - 3e8, p[2] + 7e7]).collect(),
            m.faces.clone(),
        );
        let s = stats(&far);
        assert_eq!(s.signed_volume, 1.0);
        assert_eq!(s.area, 6.0);
    }

    #[test]
    fn one_flipped_face_gives_three_inconsistent_edges() {
        let mut m = cube();
        m.faces[0].swap(1, 2);
        let s = stats(&m);
        assert_eq!(s.inconsistent_edges, 3);
        assert!(!s.oriented);
        assert!(s.closed && s.manifold);
    }

    #[test]
    fn open_box_has_one_boundary_loop() {
        let mut m = cube();
        m.faces.truncate(10);
        let s = stats(&m);
        assert_eq!((s.boundary_edges, s.boundary_loops), (4, 1));
        assert!(!s.closed);
        assert_eq!(s.genus, None);
        assert_eq!(s.euler_characteristic, 1);
    }

    #[test]
    fn fin_makes_a_non_manifold_edge() {
        let (_, m) = families::non_manifold().swap_remove(0);
        let s = stats(&m);
        assert_eq!(s.non_manifold_edges, 1);
        assert_eq!(s.non_manifold_vertices, 2);
        assert!(!s.manifold);
        assert_eq!(s.genus, None);
    }

    #[test]
    fn bowtie_vertex_has_two_fans() {
        let (_, m) = families::non_manifold().swap_remove(1);
        let s = stats(&m);
        assert_eq!(s.non_manifold_edges, 0);
        assert_eq!(s.non_manifold_vertices, 1);
        assert_eq!(s.components, 2);
        assert_eq!(s.boundary_loops, 1);
    }

    #[test]
    fn two_cubes_genus_and_components() {
        let s = stats(&families::translated_union(&cube(), &cube(), [3.0, 0.0, 0.0]));
        assert_eq!(s.components, 2);
        assert_eq!(s.euler_characteristic, 4);
        assert_eq!(s.genus, Some(0));
        assert_eq!(s.signed_volume, 2.0);
    }

    #[test]
    fn torus_has_genus_one() {
        let s = stats(&families::torus(6, 4));
        assert_eq!(s.euler_characteristic, 0);
        assert_eq!(s.genus, Some(1));
        assert!(s.closed && s.manifold && s.oriented);
    }

    #[test]
    fn degenerate_and_duplicate_faces() {
        let mut m = cube();
        m.positions.push([2.0, 0.0, 0.0]);
        m.positions.push([3.0, 0.0, 0.0]);
        m.faces.push([1, 8, 9]); // collinear: zero area
        m.faces.push([2, 0, 3]); // same vertex set as face 0, flipped
        let s = stats(&m);
        assert_eq!(s.degenerate_faces, 1);
        assert_eq!(s.duplicate_faces, 1);
    }
}

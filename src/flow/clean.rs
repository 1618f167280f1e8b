//! Cleaning before the flow (issue #8; issue #27 for duplicate faces).
//!
//! A face with a repeated index (after welding) has no area and no cotangent weights,
//! and a vertex no face uses has no mass, which makes `M − hL` singular: both are
//! removed. Two faces on the same three vertices move together under any flow of the
//! vertices, so they can never be separated and would keep the mesh "intersecting"
//! for ever: at most one face per triangle may remain. Which one (if any) decides
//! whether a closed input stays closed, so the rule is the net orientation that the
//! solid volume uses (`volume::keep_net_orientation`):
//!
//! * faces on the same three vertices form a group; a face counts +1 when it is a
//!   rotation of the group's first face, −1 when it is reversed;
//! * pairs of opposite orientation cancel: with a net count of 0 the whole group is
//!   removed (a doubled wall, a face and its reverse: `vhacd_crank.off` has 12);
//! * otherwise one face is kept, the first of the net orientation.
//!
//! Every directed edge a removed pair used is used once each way by the pair, so a
//! cancelled pair leaves every edge's balance (uses a→b minus uses b→a) as it was:
//! a closed input (every edge balanced) stays closed. Keeping the first of the net
//! orientation changes an edge's balance only when a group's net count is ±2 or more
//! (a triangle written twice the same way), where a closed result would need two
//! coincident faces, which no flow separates: embeddable wins there.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::FlowError;
use crate::mesh::TriMesh;

/// What [`clean`] removed (the report's `repairs`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Repairs {
    /// Faces with a repeated vertex index (after welding).
    pub repeated_index_faces: usize,
    /// Faces removed because another face is on the same three vertices (either
    /// orientation): all of a group whose orientations cancel, all but one of any
    /// other (see the module docs). Counts the faces of `cancelled_pairs` too.
    pub duplicate_faces: usize,
    /// Pairs of faces on the same three vertices in opposite orientations that were
    /// removed together (a doubled wall; two faces each in `duplicate_faces`).
    #[serde(default)]
    pub cancelled_pairs: usize,
    /// Vertices no remaining face uses.
    pub unreferenced_vertices: usize,
}

/// A cleaned mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct Cleaned {
    /// The cleaned mesh: faces in their input order, vertices in their input order.
    pub mesh: TriMesh,
    /// `#V` map: for every vertex of `mesh`, its index in the input.
    pub vertex_map: Vec<u32>,
    /// `#F` map: for every face of `mesh`, its index in the input.
    pub face_map: Vec<u32>,
    /// What was removed.
    pub repairs: Repairs,
}

/// Cleans the welded `mesh` (see the module docs). Fails only on a face index out of
/// range.
pub fn clean(mesh: &TriMesh) -> Result<Cleaned, FlowError> {
    let n = mesh.positions.len();
    if let Some(f) = mesh.faces.iter().position(|f| f.iter().any(|&v| v as usize >= n)) {
        return Err(FlowError::BadIndex(f as u32));
    }
    let mut repairs = Repairs::default();
    // Faces with three distinct indices, with their sorted key.
    let mut keyed: Vec<([u32; 3], u32)> = mesh
        .faces
        .iter()
        .enumerate()
        .filter(|(_, [a, b, c])| a != b && b != c && a != c)
        .map(|(i, f)| {
            let mut k = *f;
            k.sort_unstable();
            (k, i as u32)
        })
        .collect();
    repairs.repeated_index_faces = mesh.faces.len() - keyed.len();
    // (key, index) pairs are distinct, so the unstable sort is deterministic; in each
    // run of equal keys (a group) the faces come in input order.
    keyed.par_sort_unstable();
    let mut keep = vec![false; mesh.faces.len()];
    let mut start = 0;
    while start < keyed.len() {
        let key = keyed[start].0;
        let end = start + keyed[start..].iter().take_while(|(k, _)| *k == key).count();
        let group = &keyed[start..end];
        if let [(_, f)] = group {
            keep[*f as usize] = true;
        } else {
            let first = mesh.faces[group[0].1 as usize];
            let same = |f: u32| is_rotation(mesh.faces[f as usize], first);
            let forward = group.iter().filter(|(_, f)| same(*f)).count();
            let backward = group.len() - forward;
            repairs.cancelled_pairs += forward.min(backward);
            if forward != backward {
                let net_forward = forward > backward;
                let kept = group.iter().find(|(_, f)| same(*f) == net_forward);
                if let Some((_, f)) = kept {
                    keep[*f as usize] = true;
                }
                repairs.duplicate_faces += group.len() - 1;
            } else {
                repairs.duplicate_faces += group.len();
            }
        }
        start = end;
    }
    let face_map: Vec<u32> =
        (0..mesh.faces.len() as u32).filter(|&f| keep[f as usize]).collect();
    let mut new_index = vec![u32::MAX; n];
    for &f in &face_map {
        for v in mesh.faces[f as usize] {
            new_index[v as usize] = 0;
        }
    }
    let mut vertex_map = Vec::new();
    for (v, slot) in new_index.iter_mut().enumerate() {
        if *slot == 0 {
            *slot = vertex_map.len() as u32;
            vertex_map.push(v as u32);
        }
    }
    repairs.unreferenced_vertices = n - vertex_map.len();
    let positions = vertex_map.iter().map(|&v| mesh.positions[v as usize]).collect();
    let faces = face_map
        .iter()
        .map(|&f| mesh.faces[f as usize].map(|v| new_index[v as usize]))
        .collect();
    Ok(Cleaned { mesh: TriMesh::new(positions, faces), vertex_map, face_map, repairs })
}

/// Whether `t` is `u` with its corners rotated (the same orientation).
fn is_rotation(t: [u32; 3], u: [u32; 3]) -> bool {
    (0..3).any(|r| (0..3).all(|i| t[(i + r) % 3] == u[i]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::{families, weld, Connectivity};

    #[test]
    fn removes_and_counts() {
        let p =
            vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [5.0; 3]];
        let faces = vec![[0, 1, 2], [0, 0, 3], [2, 1, 0], [1, 2, 0], [0, 1, 3]];
        let c = clean(&TriMesh::new(p, faces)).unwrap();
        assert_eq!(
            c.repairs,
            Repairs {
                repeated_index_faces: 1,
                duplicate_faces: 2,
                cancelled_pairs: 1,
                unreferenced_vertices: 1
            }
        );
        assert_eq!(c.mesh.faces, vec![[0, 1, 2], [0, 1, 3]]);
        assert_eq!(c.face_map, vec![0, 4]);
        assert_eq!(c.vertex_map, vec![0, 1, 2, 3]);
    }

    /// Two unit cubes side by side, each closed with its own copy of the wall between
    /// them (the same two triangles, reversed): together closed, the wall doubled.
    fn doubled_wall() -> TriMesh {
        let a = families::cube();
        let mut m = a.clone();
        let n = a.positions.len() as u32;
        m.positions.extend(a.positions.iter().map(|p| [p[0] + 1.0, p[1], p[2]]));
        m.faces.extend(a.faces.iter().map(|f| f.map(|v| v + n)));
        weld(&m).mesh
    }

    fn closed(m: &TriMesh) -> bool {
        let t = Connectivity::new(m).topology;
        t.boundary_edges == 0 && t.balanced
    }

    #[test]
    fn a_doubled_wall_cancels_and_the_mesh_stays_closed() {
        let m = doubled_wall();
        assert!(closed(&m));
        assert_eq!(m.faces.len(), 24);
        let c = clean(&m).unwrap();
        let want =
            Repairs { duplicate_faces: 4, cancelled_pairs: 2, ..Repairs::default() };
        assert_eq!(c.repairs, want);
        assert_eq!(c.mesh.faces.len(), 20);
        assert!(closed(&c.mesh), "the 2×1×1 box stays closed");
        // No two kept faces are on the same three vertices.
        let mut keys: Vec<[u32; 3]> = c
            .mesh
            .faces
            .iter()
            .map(|f| {
                let mut k = *f;
                k.sort_unstable();
                k
            })
            .collect();
        keys.sort_unstable();
        keys.dedup();
        assert_eq!(keys.len(), c.mesh.faces.len());
    }

    #[test]
    fn a_surface_written_twice_keeps_one_copy_and_stays_closed() {
        let a = families::cube();
        let mut m = a.clone();
        m.faces.extend(a.faces.iter().map(|&[x, y, z]| [y, z, x]));
        let c = clean(&m).unwrap();
        let want = Repairs { duplicate_faces: 12, ..Repairs::default() };
        assert_eq!(c.repairs, want);
        assert_eq!(c.mesh, a);
        assert!(closed(&c.mesh));
    }

    #[test]
    fn net_orientation_decides_which_face_stays() {
        let p = vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        // Reversed twice, forward once: one reversed face (the first) stays.
        let faces = vec![[0, 1, 2], [2, 1, 0], [0, 2, 1], [1, 0, 2]];
        let c = clean(&TriMesh::new(p.clone(), faces)).unwrap();
        assert_eq!(c.face_map, vec![1]);
        assert_eq!((c.repairs.duplicate_faces, c.repairs.cancelled_pairs), (3, 1));
        // Cancelling to nothing leaves an empty mesh (the flow refuses it).
        let c = clean(&TriMesh::new(p, vec![[0, 1, 2], [1, 0, 2]])).unwrap();
        assert!(c.mesh.faces.is_empty());
        assert_eq!(c.repairs.unreferenced_vertices, 3);
    }

    #[test]
    fn bad_index_is_an_error() {
        let m = TriMesh::new(vec![[0.0; 3]; 3], vec![[0, 1, 3]]);
        assert_eq!(clean(&m), Err(FlowError::BadIndex(0)));
    }
}

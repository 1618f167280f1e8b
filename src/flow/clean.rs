//! Cleaning before the flow (DESIGN.md "cMCF", issue #8).
//!
//! A face with a repeated index (after welding) has no area and no cotangent weights;
//! two faces on the same three vertices, in either orientation, move together under
//! any flow of the vertices, so they can never be separated and would keep the mesh
//! "intersecting" for ever; a vertex no face uses has no mass, which makes `M − hL`
//! singular. All three are removed here and counted.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::FlowError;
use crate::mesh::TriMesh;

/// What [`clean`] removed (the report's `repairs`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Repairs {
    /// Faces with a repeated vertex index (after welding).
    pub repeated_index_faces: usize,
    /// Faces on the same three vertices as an earlier face (either orientation); the
    /// first is kept.
    pub duplicate_faces: usize,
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
    // run of equal keys the smallest index (the first face) comes first.
    keyed.par_sort_unstable();
    let mut keep = vec![false; mesh.faces.len()];
    for (i, &(k, f)) in keyed.iter().enumerate() {
        if i == 0 || keyed[i - 1].0 != k {
            keep[f as usize] = true;
        } else {
            repairs.duplicate_faces += 1;
        }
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

#[cfg(test)]
mod tests {
    use super::*;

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
                unreferenced_vertices: 1
            }
        );
        assert_eq!(c.mesh.faces, vec![[0, 1, 2], [0, 1, 3]]);
        assert_eq!(c.face_map, vec![0, 4]);
        assert_eq!(c.vertex_map, vec![0, 1, 2, 3]);
    }

    #[test]
    fn bad_index_is_an_error() {
        let m = TriMesh::new(vec![[0.0; 3]; 3], vec![[0, 1, 3]]);
        assert_eq!(clean(&m), Err(FlowError::BadIndex(0)));
    }
}

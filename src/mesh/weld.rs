//! Exact welding: merge vertices with bit-identical positions.
//!
//! DESIGN.md "Welding": positions are compared bit for bit, with −0.0 equal to 0.0 (no
//! tolerance: a tolerance would change the mesh a file describes, and no single value
//! suits every scale). Welded vertices are numbered in the order of their first
//! occurrence in the file, and those no face uses are dropped, so every later statistic
//! describes exactly the surface the faces define.

use rayon::prelude::*;

use super::TriMesh;

/// A welded mesh and what welding found.
#[derive(Clone, Debug)]
pub struct Welded {
    /// The welded mesh: only vertices some face uses, numbered in order of first
    /// occurrence; faces renumbered accordingly (a face may now repeat an index).
    pub mesh: TriMesh,
    /// File vertices merged into an earlier vertex with the same position.
    pub duplicate_vertices: usize,
    /// Welded vertices that no face uses (dropped from `mesh`).
    pub unreferenced_vertices: usize,
    /// For every file vertex, its index in `mesh`, or `u32::MAX` when it was dropped.
    pub vertex_map: Vec<u32>,
}

/// The bit pattern that identifies a position: −0.0 and 0.0 compare equal.
#[inline]
fn key(p: &[f64; 3]) -> [u64; 3] {
    // `x + 0.0` maps −0.0 to +0.0 and leaves every other finite value unchanged.
    [(p[0] + 0.0).to_bits(), (p[1] + 0.0).to_bits(), (p[2] + 0.0).to_bits()]
}

/// A 64-bit mix of a position key (splitmix64 finalizer on each word).
#[inline]
fn hash(k: &[u64; 3]) -> u64 {
    let mix = |mut z: u64| {
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
        z ^ (z >> 31)
    };
    mix(k[0] ^ mix(k[1] ^ mix(k[2])))
}

/// Welds `mesh` exactly (DESIGN.md "Welding").
///
/// `mesh.faces` must index into `mesh.positions` (readers guarantee it).
pub fn weld(mesh: &TriMesh) -> Welded {
    let n = mesh.positions.len();
    // Sort (hash of the position, id) pairs — 16-byte records sort far faster than
    // indirect comparisons of 24-byte keys — then split each run of equal hashes by the
    // exact key (runs are almost always one vertex long). The representative of a
    // group is its smallest id: its first occurrence in the file.
    let keys: Vec<[u64; 3]> = mesh.positions.par_iter().map(key).collect();
    let mut order: Vec<(u64, u32)> =
        keys.par_iter().enumerate().map(|(i, k)| (hash(k), i as u32)).collect();
    order.par_sort_unstable();
    let mut representative: Vec<u32> = (0..n as u32).collect();
    let mut duplicate_vertices = 0;
    let mut start = 0;
    while start < n {
        let mut end = start + 1;
        while end < n && order[end].0 == order[start].0 {
            end += 1;
        }
        // Ids ascend within the run, so the first match of each id is its group's
        // smallest id.
        for a in start + 1..end {
            let ia = order[a].1;
            if let Some(b) =
                (start..a).find(|&b| keys[order[b].1 as usize] == keys[ia as usize])
            {
                representative[ia as usize] = representative[order[b].1 as usize];
                duplicate_vertices += 1;
            }
        }
        start = end;
    }
    drop(keys);
    drop(order);

    let mut referenced = vec![false; n];
    for f in &mesh.faces {
        for &v in f {
            referenced[representative[v as usize] as usize] = true;
        }
    }
    // Number the referenced representatives in file order.
    let mut vertex_map = vec![u32::MAX; n];
    let mut positions = Vec::new();
    let mut unreferenced_vertices = 0;
    for i in 0..n {
        if representative[i] as usize == i {
            if referenced[i] {
                vertex_map[i] = positions.len() as u32;
                positions.push(mesh.positions[i]);
            } else {
                unreferenced_vertices += 1;
            }
        }
    }
    for i in 0..n {
        vertex_map[i] = vertex_map[representative[i] as usize];
    }
    let faces = mesh
        .faces
        .iter()
        .map(|f| {
            [
                vertex_map[f[0] as usize],
                vertex_map[f[1] as usize],
                vertex_map[f[2] as usize],
            ]
        })
        .collect();
    Welded {
        mesh: TriMesh { positions, faces },
        duplicate_vertices,
        unreferenced_vertices,
        vertex_map,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merges_bit_identical_and_signed_zero() {
        // Two triangles sharing an edge written twice, one copy with −0.0.
        let mesh = TriMesh::new(
            vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [1.0, -0.0, 0.0],
                [0.0, 1.0, 0.0],
                [1.0, 1.0, 0.0],
                [5.0, 5.0, 5.0],
            ],
            vec![[0, 1, 2], [3, 5, 4]],
        );
        let w = weld(&mesh);
        assert_eq!(w.duplicate_vertices, 2);
        assert_eq!(w.unreferenced_vertices, 1);
        assert_eq!(w.mesh.positions.len(), 4);
        assert_eq!(w.mesh.faces, vec![[0, 1, 2], [1, 3, 2]]);
        assert_eq!(w.vertex_map, vec![0, 1, 2, 1, 2, 3, u32::MAX]);
    }

    #[test]
    fn nearly_equal_positions_stay_apart() {
        let x = 0.1_f64;
        let mesh = TriMesh::new(
            vec![
                [x, 0.0, 0.0],
                [f64::from_bits(x.to_bits() + 1), 0.0, 0.0],
                [0.0, 1.0, 0.0],
            ],
            vec![[0, 1, 2]],
        );
        let w = weld(&mesh);
        assert_eq!(w.duplicate_vertices, 0);
        assert_eq!(w.mesh.positions.len(), 3);
    }

    #[test]
    fn repeated_positions_in_one_face_become_repeated_indices() {
        let mesh = TriMesh::new(
            vec![[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0]],
            vec![[0, 1, 2]],
        );
        let w = weld(&mesh);
        assert_eq!(w.mesh.faces, vec![[0, 0, 1]]);
        assert_eq!(w.duplicate_vertices, 1);
    }
}

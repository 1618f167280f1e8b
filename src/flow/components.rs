//! Per-face connected components through shared edges (libigl `facet_components`).
//!
//! Stands in until the connectivity module (computed once, handed on as arrays, STYLE
//! rule 7) lands; the flow uses it to tell pairs between different parts of an
//! assembly from pairs within one surface, and to watch each part's area.

use rayon::prelude::*;

/// `#F` component ids, numbered `0..` in the order of each component's first face,
/// and the number of components. Faces are connected when they share an edge (two
/// vertex indices); faces meeting at a vertex only are not.
pub fn face_components(faces: &[[u32; 3]]) -> (Vec<u32>, usize) {
    let mut parent: Vec<u32> = (0..faces.len() as u32).collect();
    fn root(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            let p = parent[parent[x as usize] as usize];
            parent[x as usize] = p;
            x = p;
        }
        x
    }
    let mut half: Vec<(u64, u32)> = faces
        .par_iter()
        .enumerate()
        .flat_map_iter(|(f, t)| {
            (0..3).map(move |k| {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let (lo, hi) = (a.min(b), a.max(b));
                ((u64::from(lo) << 32) | u64::from(hi), f as u32)
            })
        })
        .collect();
    half.par_sort_unstable();
    for w in half.windows(2) {
        if w[0].0 == w[1].0 {
            let (a, b) = (root(&mut parent, w[0].1), root(&mut parent, w[1].1));
            if a != b {
                // The smaller id becomes the root: the result does not depend on order.
                let (lo, hi) = (a.min(b), a.max(b));
                parent[hi as usize] = lo;
            }
        }
    }
    let mut id = vec![u32::MAX; faces.len()];
    let mut count = 0u32;
    for f in 0..faces.len() {
        let r = root(&mut parent, f as u32) as usize;
        if id[r] == u32::MAX {
            id[r] = count;
            count += 1;
        }
        id[f] = id[r];
    }
    (id, count as usize)
}

/// `#V` ids of the vertices' connected components through shared faces (vertices
/// of faces meeting at a vertex only are in one), numbered `0..` in the order of each
/// component's lowest vertex, and the number of components; a vertex in no face is a
/// component of its own.
pub fn vertex_components(n: usize, faces: &[[u32; 3]]) -> (Vec<u32>, usize) {
    let mut parent: Vec<u32> = (0..n as u32).collect();
    fn root(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            let p = parent[parent[x as usize] as usize];
            parent[x as usize] = p;
            x = p;
        }
        x
    }
    for t in faces {
        for k in 1..3 {
            let (a, b) = (root(&mut parent, t[0]), root(&mut parent, t[k]));
            if a != b {
                // The smaller id becomes the root: the result does not depend on order.
                let (lo, hi) = (a.min(b), a.max(b));
                parent[hi as usize] = lo;
            }
        }
    }
    let mut id = vec![u32::MAX; n];
    let mut count = 0u32;
    for v in 0..n {
        let r = root(&mut parent, v as u32) as usize;
        if id[r] == u32::MAX {
            id[r] = count;
            count += 1;
        }
        id[v] = id[r];
    }
    (id, count as usize)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_tetrahedra_and_a_bowtie() {
        let tet = |o: u32| {
            [
                [o, o + 1, o + 2],
                [o, o + 3, o + 1],
                [o + 1, o + 3, o + 2],
                [o + 2, o + 3, o],
            ]
        };
        let mut faces: Vec<[u32; 3]> = tet(0).to_vec();
        faces.extend(tet(4));
        // Two faces sharing only vertex 0.
        faces.push([0, 8, 9]);
        let (id, n) = face_components(&faces);
        assert_eq!(n, 3);
        assert_eq!(id, vec![0, 0, 0, 0, 1, 1, 1, 1, 2]);
        // Through vertices the bowtie joins the first tetrahedron; vertex 10 is in
        // no face.
        let (id, n) = vertex_components(11, &faces);
        assert_eq!(n, 3);
        assert_eq!(id, vec![0, 0, 0, 0, 1, 1, 1, 1, 0, 0, 2]);
    }
}

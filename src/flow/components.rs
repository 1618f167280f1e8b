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
    let mut sets = Sets::new(faces.len());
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
            sets.join(w[0].1, w[1].1);
        }
    }
    sets.ids()
}

/// `#V` ids of the vertices' connected components through shared faces (vertices
/// of faces meeting at a vertex only are in one), numbered `0..` in the order of each
/// component's lowest vertex, and the number of components; a vertex in no face is a
/// component of its own.
pub fn vertex_components(n: usize, faces: &[[u32; 3]]) -> (Vec<u32>, usize) {
    let mut sets = Sets::new(n);
    for t in faces {
        sets.join(t[0], t[1]);
        sets.join(t[0], t[2]);
    }
    sets.ids()
}

/// Disjoint sets of `0..n` (union–find with path halving); the smaller id becomes a
/// joined set's root, so the result does not depend on the order of the joins.
struct Sets {
    parent: Vec<u32>,
}

impl Sets {
    fn new(n: usize) -> Self {
        Sets { parent: (0..n as u32).collect() }
    }

    fn root(&mut self, mut x: u32) -> u32 {
        while self.parent[x as usize] != x {
            let p = self.parent[self.parent[x as usize] as usize];
            self.parent[x as usize] = p;
            x = p;
        }
        x
    }

    fn join(&mut self, a: u32, b: u32) {
        let (a, b) = (self.root(a), self.root(b));
        if a != b {
            let (lo, hi) = (a.min(b), a.max(b));
            self.parent[hi as usize] = lo;
        }
    }

    /// Each element's set, numbered `0..` in the order of each set's lowest element,
    /// and the number of sets.
    fn ids(mut self) -> (Vec<u32>, usize) {
        let n = self.parent.len();
        let mut id = vec![u32::MAX; n];
        let mut count = 0u32;
        for x in 0..n {
            let r = self.root(x as u32) as usize;
            if id[r] == u32::MAX {
                id[r] = count;
                count += 1;
            }
            id[x] = id[r];
        }
        (id, count as usize)
    }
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

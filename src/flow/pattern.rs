//! The sparsity pattern shared by every `#V×#V` operator of one mesh.
//!
//! `L`, `M − hL` and the factor's input all have the entries `(i, i)` and `(i, j)` for
//! every edge `ij`. The pattern is built once per mesh (faces do not change during the
//! flow), with, for every face, where its three edges live, so that each assembly is a
//! scatter without searches. Rows are sorted, so the matrix is stored once as
//! compressed rows, which for a symmetric matrix are also its compressed columns.

use std::sync::Arc;

use rayon::prelude::*;

/// The pattern of a symmetric `#V×#V` matrix with the mesh's vertex adjacency.
#[derive(Clone, Debug, PartialEq)]
pub struct Pattern {
    /// `#V+1` row starts into `cols`.
    pub row_ptr: Vec<usize>,
    /// Column of each entry, sorted within each row.
    pub cols: Vec<u32>,
    /// `#V`: the entry index of `(i, i)`.
    pub diag: Vec<usize>,
    /// `#F×3×2`: for corner `k` of face `f`, the entry indices of `(u, v)` and `(v, u)`
    /// where `u v` is the edge opposite the corner (`u = f[k+1]`, `v = f[k+2]`).
    pub face_slots: Vec<[[usize; 2]; 3]>,
    /// `#E×2` undirected edges `u < v` in sorted order.
    pub edges: Vec<[u32; 2]>,
}

impl Pattern {
    /// The pattern of `faces` over `n` vertices (faces must have distinct indices).
    pub fn new(n: usize, faces: &[[u32; 3]]) -> Pattern {
        // Rows bucketed by a counting pass (every face's six directed edges and the
        // diagonal), then each row sorted and deduplicated on its own: a row holds a
        // dozen entries, so this is linear in the faces where one sort of all the
        // `(row, col)` keys was not (venus 22 → 15 ms, loop1 212 → 128 ms).
        let mut start = vec![0usize; n + 1];
        for f in faces {
            for &v in f {
                start[v as usize + 1] += 2;
            }
        }
        for i in 0..n {
            start[i + 1] += start[i] + 1;
        }
        let mut raw = vec![0u32; start[n]];
        let mut at: Vec<usize> = start[..n].to_vec();
        for (i, a) in at.iter_mut().enumerate() {
            raw[*a] = i as u32;
            *a += 1;
        }
        for &[a, b, c] in faces {
            for (u, v, w) in [(a, b, c), (b, c, a), (c, a, b)] {
                let k = &mut at[u as usize];
                raw[*k] = v;
                raw[*k + 1] = w;
                *k += 2;
            }
        }
        // Each row sorted and its distinct entries moved to its front: their count.
        let mut rows: Vec<&mut [u32]> = Vec::with_capacity(n);
        let mut rest = &mut raw[..];
        for i in 0..n {
            let (row, tail) = rest.split_at_mut(start[i + 1] - start[i]);
            rows.push(row);
            rest = tail;
        }
        let counts: Vec<usize> = rows
            .par_iter_mut()
            .with_min_len(1024)
            .map(|row| {
                row.sort_unstable();
                let mut len = 0;
                for k in 0..row.len() {
                    if len == 0 || row[k] != row[len - 1] {
                        row[len] = row[k];
                        len += 1;
                    }
                }
                len
            })
            .collect();
        let mut row_ptr = Vec::with_capacity(n + 1);
        row_ptr.push(0usize);
        let mut cols = Vec::with_capacity(counts.iter().sum());
        for (i, &len) in counts.iter().enumerate() {
            cols.extend_from_slice(&raw[start[i]..start[i] + len]);
            row_ptr.push(cols.len());
        }
        drop(raw);
        // Most rows are short, and a scan finds an entry in them sooner than a
        // bisection; a long row (a fan's apex) is bisected.
        let find = |i: u32, j: u32| -> usize {
            let (s, e) = (row_ptr[i as usize], row_ptr[i as usize + 1]);
            let row = &cols[s..e];
            s + match row.len() <= 16 {
                true => row.iter().position(|&c| c == j),
                false => row.binary_search(&j).ok(),
            }
            .expect("entry in pattern")
        };
        let diag = (0..n as u32)
            .into_par_iter()
            .with_min_len(4096)
            .map(|i| find(i, i))
            .collect();
        let face_slots = faces
            .par_iter()
            .with_min_len(4096)
            .map(|f| {
                std::array::from_fn(|k| {
                    let (u, v) = (f[(k + 1) % 3], f[(k + 2) % 3]);
                    [find(u, v), find(v, u)]
                })
            })
            .collect();
        let mut edges = Vec::with_capacity(cols.len().saturating_sub(n) / 2);
        for i in 0..n {
            for &j in &cols[row_ptr[i]..row_ptr[i + 1]] {
                if (i as u32) < j {
                    edges.push([i as u32, j]);
                }
            }
        }
        Pattern { row_ptr, cols, diag, face_slots, edges }
    }

    /// `#V`.
    pub fn n(&self) -> usize {
        self.diag.len()
    }

    /// Stored entries.
    pub fn nnz(&self) -> usize {
        self.cols.len()
    }
}

/// A symmetric `#V×#V` sparse matrix on a shared [`Pattern`].
#[derive(Clone, Debug, PartialEq)]
pub struct SparseSym {
    /// The pattern.
    pub pattern: Arc<Pattern>,
    /// One value per pattern entry.
    pub values: Vec<f64>,
}

impl SparseSym {
    /// Entry `(i, j)` (0 outside the pattern).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let p = &self.pattern;
        let (s, e) = (p.row_ptr[i], p.row_ptr[i + 1]);
        p.cols[s..e].binary_search(&(j as u32)).map_or(0.0, |k| self.values[s + k])
    }

    /// `y = self · x` for `#V×3` `x` (rows in parallel; each row summed in column
    /// order, so the result does not depend on the thread count).
    pub fn mul(&self, x: &[[f64; 3]]) -> Vec<[f64; 3]> {
        let p = &self.pattern;
        (0..p.n())
            .into_par_iter()
            .with_min_len(4096)
            .map(|i| {
                let mut y = [0.0; 3];
                for k in p.row_ptr[i]..p.row_ptr[i + 1] {
                    let (a, xj) = (self.values[k], &x[p.cols[k] as usize]);
                    for c in 0..3 {
                        y[c] += a * xj[c];
                    }
                }
                y
            })
            .collect()
    }

    /// `y = self · x` into `y` (as [`SparseSym::mul`], without allocating).
    pub fn mul_into(&self, x: &[[f64; 3]], y: &mut [[f64; 3]]) {
        let p = &self.pattern;
        y.par_iter_mut().with_min_len(4096).enumerate().for_each(|(i, yi)| {
            let mut s = [0.0; 3];
            for k in p.row_ptr[i]..p.row_ptr[i + 1] {
                let (a, xj) = (self.values[k], &x[p.cols[k] as usize]);
                for c in 0..3 {
                    s[c] += a * xj[c];
                }
            }
            *yi = s;
        });
    }

    /// Whether every stored value is finite.
    pub fn is_finite(&self) -> bool {
        self.values.iter().all(|v| v.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flow::substitution::tests::solver_meshes;
    use std::collections::BTreeSet;

    /// The pattern as its definition states it: per row, the set of the diagonal and
    /// every vertex sharing a face with it.
    fn reference(n: usize, faces: &[[u32; 3]]) -> Vec<BTreeSet<u32>> {
        let mut rows: Vec<BTreeSet<u32>> = (0..n as u32).map(|i| [i].into()).collect();
        for f in faces {
            for &u in f {
                rows[u as usize].extend(f.iter().copied());
            }
        }
        rows
    }

    /// Rows, diagonal, face slots and edges as defined, on every flow family, an
    /// unreferenced vertex, and a fan whose apex has more neighbours than a row is
    /// scanned for (bisected instead).
    #[test]
    fn patterns_are_the_definitions() {
        let mut meshes: Vec<(String, usize, Vec<[u32; 3]>)> = solver_meshes()
            .into_iter()
            .map(|(name, m)| (name.to_string(), m.positions.len(), m.faces))
            .collect();
        let fan: Vec<[u32; 3]> = (1..40).map(|i| [0, i, i % 39 + 1]).collect();
        meshes.push(("fan with an unreferenced vertex".into(), 41, fan));
        let mut long_row = false;
        for (name, n, faces) in &meshes {
            let p = Pattern::new(*n, faces);
            let want = reference(*n, faces);
            assert_eq!(p.row_ptr.len(), n + 1, "{name}");
            for (i, row) in want.iter().enumerate() {
                let got = &p.cols[p.row_ptr[i]..p.row_ptr[i + 1]];
                assert!(got.iter().copied().eq(row.iter().copied()), "{name}: row {i}");
                assert_eq!(p.cols[p.diag[i]] as usize, i, "{name}");
                assert!((p.row_ptr[i]..p.row_ptr[i + 1]).contains(&p.diag[i]));
                long_row |= row.len() > 16;
            }
            for (f, slots) in faces.iter().zip(&p.face_slots) {
                for k in 0..3 {
                    let (u, v) = (f[(k + 1) % 3] as usize, f[(k + 2) % 3] as usize);
                    assert_eq!(p.cols[slots[k][0]] as usize, v, "{name}");
                    assert!((p.row_ptr[u]..p.row_ptr[u + 1]).contains(&slots[k][0]));
                    assert_eq!(p.cols[slots[k][1]] as usize, u, "{name}");
                    assert!((p.row_ptr[v]..p.row_ptr[v + 1]).contains(&slots[k][1]));
                }
            }
            let edges: Vec<[u32; 2]> = want
                .iter()
                .enumerate()
                .flat_map(|(i, row)| {
                    row.iter()
                        .filter(move |&&j| j > i as u32)
                        .map(move |&j| [i as u32, j])
                })
                .collect();
            assert_eq!(p.edges, edges, "{name}");
        }
        assert!(long_row);
    }

    #[test]
    fn tetrahedron_pattern_is_full() {
        let faces = [[0, 1, 2], [0, 3, 1], [1, 3, 2], [2, 3, 0]];
        let p = Pattern::new(4, &faces);
        assert_eq!(p.nnz(), 16);
        assert_eq!(p.edges.len(), 6);
        for (f, slots) in faces.iter().zip(&p.face_slots) {
            for k in 0..3 {
                let (u, v) = (f[(k + 1) % 3] as usize, f[(k + 2) % 3] as usize);
                assert_eq!(p.cols[slots[k][0]] as usize, v);
                assert_eq!(p.cols[slots[k][1]] as usize, u);
                assert!(p.row_ptr[u] <= slots[k][0] && slots[k][0] < p.row_ptr[u + 1]);
            }
        }
    }
}

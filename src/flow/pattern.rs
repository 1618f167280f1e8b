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
        let mut entries: Vec<u64> = faces
            .par_iter()
            .flat_map_iter(|&[a, b, c]| {
                let key = |i: u32, j: u32| (u64::from(i) << 32) | u64::from(j);
                [key(a, b), key(b, a), key(b, c), key(c, b), key(c, a), key(a, c)]
            })
            .chain(
                (0..n as u32)
                    .into_par_iter()
                    .map(|i| (u64::from(i) << 32) | u64::from(i)),
            )
            .collect();
        entries.par_sort_unstable();
        entries.dedup();
        let mut row_ptr = vec![0usize; n + 1];
        for &e in &entries {
            row_ptr[(e >> 32) as usize + 1] += 1;
        }
        for i in 0..n {
            row_ptr[i + 1] += row_ptr[i];
        }
        let cols: Vec<u32> = entries.iter().map(|&e| e as u32).collect();
        let find = |i: u32, j: u32| -> usize {
            let (s, e) = (row_ptr[i as usize], row_ptr[i as usize + 1]);
            s + cols[s..e].binary_search(&j).expect("entry in pattern")
        };
        let diag = (0..n as u32).map(|i| find(i, i)).collect();
        let face_slots = faces
            .par_iter()
            .map(|f| {
                std::array::from_fn(|k| {
                    let (u, v) = (f[(k + 1) % 3], f[(k + 2) % 3]);
                    [find(u, v), find(v, u)]
                })
            })
            .collect();
        let edges = entries
            .iter()
            .filter(|&&e| ((e >> 32) as u32) < e as u32)
            .map(|&e| [(e >> 32) as u32, e as u32])
            .collect();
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

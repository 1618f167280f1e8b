//! Forward and back substitution `X ← (L Lᵀ)⁻¹ X` with faer's supernodal Cholesky
//! factor, for the flow's three right-hand sides (`#V×3`, one row per vertex).
//!
//! faer's own solve ([`LltRef::solve_in_place_with_conj`]) treats the three columns as
//! a dense `#V×3` block: per supernode a small triangular solve, a small matrix
//! product into a temporary and a scatter, one column at a time. On the flow's
//! factors (tens of thousands of small supernodes) that overhead, not the arithmetic,
//! is most of the time, and a solve is the inner step of every conjugate-gradient
//! iteration. Here the factor is read once per substitution, entry by entry, and each
//! entry updates the three columns of one row together (rows interleaved as
//! `[f64; 3]`).
//!
//! **Parallel and deterministic.** The supernodal elimination tree is cut into
//! subtrees ([`Substitution::parts`]) and a *top* (the supernodes above the cuts,
//! their ancestors). A supernode only updates rows of its ancestors, so the parts are
//! independent: the forward pass runs them as rayon tasks, each writing its own rows
//! and collecting its updates of top rows in a buffer of its own; the buffers are then
//! subtracted in part order and the top is solved. The backward pass solves the top
//! first and then the parts, which read the top's rows and write their own. The cut
//! depends only on the factor's structure, so the arithmetic — and every bit of the
//! result — is the same for any number of threads.
//!
//! Values are read as `f64` whatever the factor's precision: a single-precision
//! factor (`pcg_f32`) halves the memory traffic, and the substitution itself keeps
//! double precision.
//!
//! [`LltRef::solve_in_place_with_conj`]:
//! faer::sparse::linalg::cholesky::LltRef::solve_in_place_with_conj

use std::ops::Range;

use faer::sparse::linalg::cholesky::{SymbolicCholesky, SymbolicCholeskyRaw};

use super::symbolic::Supernodes;
use rayon::prelude::*;

/// No part is cut into its children below this many factor entries: smaller tasks
/// cost more in scheduling and top buffers than they bring.
const MIN_PART: usize = 20_000;

/// One supernode: columns `start..start + size` of the permuted matrix; its values
/// are the column-major `(size + rows.len())×size` block at `val` (the diagonal block
/// on top, then one row per entry of `rows`).
#[derive(Clone, Debug)]
pub(super) struct Node {
    pub(super) start: usize,
    pub(super) size: usize,
    pub(super) val: usize,
    pub(super) rows: Range<usize>,
    /// How many of `rows` lie in the supernode's own part (they come first); all of
    /// them for a supernode of the top.
    inner: usize,
}

/// A subtree: supernodes `nodes` (contiguous in postorder), columns `cols`.
#[derive(Clone, Debug)]
pub(super) struct Part {
    pub(super) nodes: Range<usize>,
    pub(super) cols: Range<usize>,
}

/// The substitution plan of one symbolic factorization.
#[derive(Clone, Debug)]
pub struct Substitution {
    /// `fwd[i]`: the original row at (permuted, relabelled) row `i`.
    pub(super) fwd: Vec<u32>,
    /// The supernodes in postorder: every part's, then the top's.
    pub(super) nodes: Vec<Node>,
    /// Row indices (permuted) below the diagonal blocks, ascending per supernode.
    pub(super) rows: Vec<u32>,
    pub(super) parts: Vec<Part>,
    /// Supernodes of the top, ascending (children before parents).
    pub(super) top: Vec<usize>,
    /// For every permuted row: its index among the top's rows, or `u32::MAX`.
    top_pos: Vec<u32>,
    /// The top's rows, ascending.
    top_rows: Vec<u32>,
    pub(super) len_val: usize,
}

/// A factor value read as `f64`.
pub trait Value: Copy + Send + Sync {
    /// The value in double precision.
    fn get(self) -> f64;
    /// `v` rounded to this precision.
    fn put(v: f64) -> Self;
    /// The values themselves when they are double precision (a factor the
    /// factorization can write in place), else `None`.
    fn as_f64_mut(values: &mut [Self]) -> Option<&mut [f64]>;
}

impl Value for f64 {
    #[inline(always)]
    fn get(self) -> f64 {
        self
    }
    #[inline(always)]
    fn put(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn as_f64_mut(values: &mut [Self]) -> Option<&mut [f64]> {
        Some(values)
    }
}

impl Value for f32 {
    #[inline(always)]
    fn get(self) -> f64 {
        f64::from(self)
    }
    #[inline(always)]
    fn put(v: f64) -> Self {
        v as f32
    }
    #[inline(always)]
    fn as_f64_mut(_: &mut [Self]) -> Option<&mut [f64]> {
        None
    }
}

impl Substitution {
    /// The plan for `symbolic`'s factor; `None` when faer chose a simplicial
    /// factorization (then faer's own solve is used).
    pub fn new(symbolic: &SymbolicCholesky<usize>) -> Option<Substitution> {
        let SymbolicCholeskyRaw::Supernodal(sn) = symbolic.raw() else {
            return None;
        };
        let supernodes = Supernodes::from_faer(sn)?;
        let fwd = symbolic.perm().map(|p| p.arrays().0);
        Substitution::from_supernodes(&supernodes, fwd)
    }

    /// The plan for the factor of structure `sn` (rows and columns permuted by `fwd`,
    /// `fwd[k]` the original row at permuted row `k`; `None`: not permuted); `None` if
    /// `sn` is not a supernodal elimination tree's structure.
    pub fn from_supernodes(
        sn: &Supernodes,
        fwd: Option<&[usize]>,
    ) -> Option<Substitution> {
        let ns = sn.len();
        let n = *sn.begin.last()?;
        let begin = &sn.begin[..ns];
        let end = &sn.begin[1..];
        let vptr = &sn.val_ptr;
        if sn.row_ptr.len() != ns + 1
            || vptr.len() != ns + 1
            || sn.rows.len() < sn.row_ptr[ns]
        {
            return None;
        }
        if fwd.is_some_and(|f| f.len() != n || f.iter().any(|&v| v >= n)) {
            return None;
        }
        let mut owner = vec![0usize; n];
        let mut below = Vec::with_capacity(ns);
        for s in 0..ns {
            let size = end[s].checked_sub(begin[s])?;
            let len = vptr[s + 1].checked_sub(vptr[s])?;
            let rows = sn.row_ptr[s + 1].checked_sub(sn.row_ptr[s])?;
            if size == 0 || len != size * (size + rows) {
                return None;
            }
            below.push(rows);
            owner[begin[s]..end[s]].fill(s);
        }
        if sn.rows[..sn.row_ptr[ns]].iter().any(|&r| r >= n) {
            return None;
        }
        let rptr = &sn.row_ptr;
        let pattern = |s: usize| &sn.rows[rptr[s]..rptr[s] + below[s]];
        // The supernodal elimination tree: a supernode's parent owns its least row
        // below the diagonal block; parents come after their children.
        let mut parent = vec![None; ns];
        for s in 0..ns {
            if let Some(&r) = pattern(s).iter().min() {
                if owner[r] <= s {
                    return None;
                }
                parent[s] = Some(owner[r]);
            }
        }
        let own = |s: usize| (end[s] - begin[s]) * (end[s] - begin[s] + below[s]);
        let mut work: Vec<usize> = (0..ns).map(own).collect();
        let mut children = vec![Vec::new(); ns];
        for s in 0..ns {
            if let Some(p) = parent[s] {
                work[p] += work[s];
                children[p].push(s);
            }
        }
        let roots: Vec<usize> = (0..ns).filter(|&s| parent[s].is_none()).collect();
        let total: usize = roots.iter().map(|&s| work[s]).sum();
        // The cut: starting from the roots, split the heaviest candidate subtree into
        // its children while it is more than an eighth of the total and the top stays
        // within a third (its dense root blocks are sequential anyway).
        let mut candidates = roots.clone();
        let mut is_top = vec![false; ns];
        let mut top_work = 0usize;
        while let Some((k, &s)) =
            candidates.iter().enumerate().max_by_key(|&(_, &s)| (work[s], s))
        {
            if work[s] * 8 <= total
                || work[s] < 2 * MIN_PART
                || (top_work + own(s)) * 3 > total
            {
                break;
            }
            candidates.swap_remove(k);
            is_top[s] = true;
            top_work += own(s);
            candidates.extend(children[s].iter().copied());
        }
        candidates.sort_unstable();
        // Supernodes relabelled in postorder, so that every part is a contiguous
        // range of supernodes and of columns: parts first (in order), the top last.
        // Tiny subtrees join the top rather than become tasks of their own.
        let mut order = Vec::with_capacity(ns);
        let mut part_ranges = Vec::new();
        let mut stack = Vec::new();
        let mut in_top_sub = Vec::new();
        let any_top = is_top.iter().any(|&t| t);
        for &c in &candidates {
            let sub = if work[c] < MIN_PART / 8 && any_top {
                &mut in_top_sub
            } else {
                &mut order
            };
            let from = sub.len();
            postorder(c, &children, &mut stack, sub);
            if !(work[c] < MIN_PART / 8 && any_top) {
                part_ranges.push(from..order.len());
            }
        }
        for s in 0..ns {
            if is_top[s] {
                in_top_sub.push(s);
            }
        }
        // The top in ascending original order: children before parents.
        in_top_sub.sort_unstable();
        let top_from = order.len();
        order.extend_from_slice(&in_top_sub);
        // Every supernode exactly once (a forest of the cut's subtrees and the top);
        // anything else would be a structure this plan does not understand: faer's
        // own solve then.
        if order.len() != ns || (begin.first() != Some(&0)) || end.last() != Some(&n) {
            return None;
        }
        // New column labels.
        let mut label = vec![0u32; n];
        let mut nodes = Vec::with_capacity(ns);
        let mut rows = Vec::new();
        let mut at = 0usize;
        for &s in &order {
            for (k, c) in (begin[s]..end[s]).enumerate() {
                label[c] = (at + k) as u32;
            }
            at += end[s] - begin[s];
        }
        let mut col_ranges = Vec::with_capacity(part_ranges.len());
        let mut node_of = vec![0usize; ns];
        for (k, &s) in order.iter().enumerate() {
            node_of[s] = k;
        }
        for r in &part_ranges {
            let lo = label[begin[order[r.start]]] as usize;
            let last = order[r.end - 1];
            col_ranges.push(lo..label[end[last] - 1] as usize + 1);
        }
        let mut part_of = vec![usize::MAX; ns];
        for (p, r) in part_ranges.iter().enumerate() {
            for &s in &order[r.clone()] {
                part_of[s] = p;
            }
        }
        for &s in &order {
            let size = end[s] - begin[s];
            let r0 = rows.len();
            rows.extend(pattern(s).iter().map(|&r| label[r]));
            // A part's rows below the diagonal are its own first, then the top's
            // (a descendant's index is below its ancestors').
            let inner = match part_of[s] {
                usize::MAX => below[s],
                p => {
                    let cols = &col_ranges[p];
                    let inner =
                        rows[r0..].partition_point(|&r| cols.contains(&(r as usize)));
                    if rows[r0 + inner..].iter().any(|&r| cols.contains(&(r as usize))) {
                        return None;
                    }
                    inner
                }
            };
            nodes.push(Node {
                start: label[begin[s]] as usize,
                size,
                val: vptr[s],
                rows: r0..rows.len(),
                inner,
            });
            debug_assert_eq!(nodes.len() - 1, node_of[s]);
        }
        let parts: Vec<Part> = part_ranges
            .into_iter()
            .zip(col_ranges)
            .map(|(nodes, cols)| Part { nodes, cols })
            .collect();
        let top: Vec<usize> = (top_from..ns).collect();
        let mut top_pos = vec![u32::MAX; n];
        let mut top_rows = Vec::new();
        for &k in &top {
            for c in nodes[k].start..nodes[k].start + nodes[k].size {
                top_pos[c] = top_rows.len() as u32;
                top_rows.push(c as u32);
            }
        }
        // `fwd[new]`: the original row of new row `new` (faer's permutation, then the
        // relabelling).
        let mut relabelled = vec![0u32; n];
        for (k, &l) in label.iter().enumerate() {
            relabelled[l as usize] = fwd.map_or(k, |f| f[k]) as u32;
        }
        let fwd = relabelled;
        Some(Substitution {
            fwd,
            nodes,
            rows,
            parts,
            top,
            top_pos,
            top_rows,
            len_val: vptr[ns],
        })
    }

    /// The number of independent parts (tasks of each pass).
    pub fn parts(&self) -> usize {
        self.parts.len()
    }

    /// `z ← (L Lᵀ)⁻¹ P r Pᵀ…`: solves `A z = r` for the `#V×3` `r` with the factor
    /// `values` of `A` (`len_val` entries, in faer's supernodal layout), through the
    /// scratch `x` (resized as needed).
    pub fn solve<T: Value>(
        &self,
        values: &[T],
        r: &[[f64; 3]],
        z: &mut [[f64; 3]],
        x: &mut Vec<[f64; 3]>,
    ) {
        assert_eq!(values.len(), self.len_val);
        self.permute(r, x);
        self.forward(values, x);
        self.backward_unpermute(values, x, z);
    }

    /// `x ← P r`: the `#V×3` `r` in the factor's row order (the input of
    /// [`Multifrontal::factorize_forward`](super::multifrontal::Multifrontal::factorize_forward)).
    pub fn permute(&self, r: &[[f64; 3]], x: &mut Vec<[f64; 3]>) {
        x.clear();
        x.extend(self.fwd.iter().map(|&i| r[i as usize]));
    }

    /// Finishes a solve whose forward substitution is done (`x = L⁻¹ P r`):
    /// `x ← L⁻ᵀ x`, then `z ← Pᵀ x`.
    pub fn backward_unpermute<T: Value>(
        &self,
        values: &[T],
        x: &mut [[f64; 3]],
        z: &mut [[f64; 3]],
    ) {
        assert_eq!(values.len(), self.len_val);
        self.backward(values, x);
        for (k, &i) in self.fwd.iter().enumerate() {
            z[i as usize] = x[k];
        }
    }

    /// `x ← L⁻¹ x`.
    fn forward<T: Value>(&self, values: &[T], x: &mut [[f64; 3]]) {
        let nt = self.top_rows.len();
        let buffers: Vec<Vec<[f64; 3]>> = split_parts(x, &self.parts)
            .into_par_iter()
            .map(|(part, xl)| {
                let mut buf = vec![[0.0; 3]; nt];
                let mut tmp = Vec::new();
                for s in part.nodes.clone() {
                    self.forward_node(values, s, xl, part.cols.start, &mut buf, &mut tmp);
                }
                buf
            })
            .collect();
        for buf in &buffers {
            for (t, &row) in self.top_rows.iter().enumerate() {
                let xr = &mut x[row as usize];
                for c in 0..3 {
                    xr[c] -= buf[t][c];
                }
            }
        }
        let mut tmp = Vec::new();
        for &s in &self.top {
            self.forward_node(values, s, x, 0, &mut [], &mut tmp);
        }
    }

    /// The forward step of supernode `s` on `xl` = rows `lo..` of `x`: its own rows
    /// are solved with the diagonal block, and the block below updates the rows of
    /// its part in `xl` and adds its updates of top rows to `buf` (indexed by
    /// `top_pos`). The products below the diagonal are summed per row in `tmp` first,
    /// so that each row is gathered and scattered once per supernode, and the factor
    /// is read in its storage order.
    #[inline]
    fn forward_node<T: Value>(
        &self,
        values: &[T],
        s: usize,
        xl: &mut [[f64; 3]],
        lo: usize,
        buf: &mut [[f64; 3]],
        tmp: &mut Vec<[f64; 3]>,
    ) {
        let nd = &self.nodes[s];
        let size = nd.size;
        let rows = &self.rows[nd.rows.clone()];
        let nrows = size + rows.len();
        let block = &values[nd.val..nd.val + nrows * size];
        let c0 = nd.start - lo;
        let own = &mut xl[c0..c0 + size];
        tmp.clear();
        tmp.resize(rows.len(), [0.0; 3]);
        for j in 0..size {
            let col = &block[j * nrows..(j + 1) * nrows];
            let d = col[j].get();
            let xj = own[j].map(|v| v / d);
            own[j] = xj;
            for (xi, l) in own[j + 1..].iter_mut().zip(&col[j + 1..size]) {
                sub_scaled(xi, l.get(), &xj);
            }
            for (ti, l) in tmp.iter_mut().zip(&col[size..]) {
                add_scaled(ti, l.get(), &xj);
            }
        }
        let (inner, outer) = rows.split_at(nd.inner);
        for (&r, t) in inner.iter().zip(tmp.iter()) {
            let xi = &mut xl[r as usize - lo];
            sub_scaled(xi, 1.0, t);
        }
        for (&r, t) in outer.iter().zip(&tmp[nd.inner..]) {
            let bi = &mut buf[self.top_pos[r as usize] as usize];
            add_scaled(bi, 1.0, t);
        }
    }

    /// `x ← L⁻ᵀ x`.
    fn backward<T: Value>(&self, values: &[T], x: &mut [[f64; 3]]) {
        let mut tmp = Vec::new();
        for &s in self.top.iter().rev() {
            self.backward_node(values, s, x, 0, &[], &mut tmp);
        }
        let xt: Vec<[f64; 3]> = self.top_rows.iter().map(|&r| x[r as usize]).collect();
        split_parts(x, &self.parts).into_par_iter().for_each(|(part, xl)| {
            let mut tmp = Vec::new();
            for s in part.nodes.clone().rev() {
                self.backward_node(values, s, xl, part.cols.start, &xt, &mut tmp);
            }
        });
    }

    /// The backward step of supernode `s` on `xl` = rows `lo..` of `x`; rows of the
    /// top are read from `xt` (indexed by `top_pos`). The rows below the diagonal
    /// block are gathered into `tmp` once.
    #[inline]
    fn backward_node<T: Value>(
        &self,
        values: &[T],
        s: usize,
        xl: &mut [[f64; 3]],
        lo: usize,
        xt: &[[f64; 3]],
        tmp: &mut Vec<[f64; 3]>,
    ) {
        let nd = &self.nodes[s];
        let size = nd.size;
        let rows = &self.rows[nd.rows.clone()];
        let nrows = size + rows.len();
        let block = &values[nd.val..nd.val + nrows * size];
        let (inner, outer) = rows.split_at(nd.inner);
        tmp.clear();
        tmp.extend(inner.iter().map(|&r| xl[r as usize - lo]));
        tmp.extend(outer.iter().map(|&r| xt[self.top_pos[r as usize] as usize]));
        let c0 = nd.start - lo;
        let own = &mut xl[c0..c0 + size];
        for j in (0..size).rev() {
            let col = &block[j * nrows..(j + 1) * nrows];
            let mut acc = own[j];
            for (xi, l) in tmp.iter().zip(&col[size..]) {
                sub_scaled(&mut acc, l.get(), xi);
            }
            for (xi, l) in own[j + 1..].iter().zip(&col[j + 1..size]) {
                sub_scaled(&mut acc, l.get(), xi);
            }
            let d = col[j].get();
            own[j] = acc.map(|v| v / d);
        }
    }
}

/// `a −= l·x`, the three columns of one row.
#[inline(always)]
fn sub_scaled(a: &mut [f64; 3], l: f64, x: &[f64; 3]) {
    a[0] -= l * x[0];
    a[1] -= l * x[1];
    a[2] -= l * x[2];
}

/// `a += l·x`, the three columns of one row.
#[inline(always)]
fn add_scaled(a: &mut [f64; 3], l: f64, x: &[f64; 3]) {
    a[0] += l * x[0];
    a[1] += l * x[1];
    a[2] += l * x[2];
}

/// The rows of every part, as disjoint mutable slices (parts are ascending and
/// disjoint).
fn split_parts<'a, 'p>(
    mut x: &'a mut [[f64; 3]],
    parts: &'p [Part],
) -> Vec<(&'p Part, &'a mut [[f64; 3]])> {
    let mut out = Vec::with_capacity(parts.len());
    let mut at = 0;
    for part in parts {
        let (_, rest) = std::mem::take(&mut x).split_at_mut(part.cols.start - at);
        let (mine, rest) = rest.split_at_mut(part.cols.len());
        out.push((part, mine));
        x = rest;
        at = part.cols.end;
    }
    out
}

/// Appends the supernodes of the subtree at `root` in postorder (children in
/// ascending order), without recursion.
fn postorder(
    root: usize,
    children: &[Vec<usize>],
    stack: &mut Vec<(usize, usize)>,
    out: &mut Vec<usize>,
) {
    stack.clear();
    stack.push((root, 0));
    while let Some((s, k)) = stack.pop() {
        if let Some(&c) = children[s].get(k) {
            stack.push((s, k + 1));
            stack.push((c, 0));
        } else {
            out.push(s);
        }
    }
}

#[cfg(test)]
pub(super) mod tests {
    use std::sync::Arc;

    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::sparse::linalg::cholesky::{
        factorize_symbolic_cholesky, CholeskySymbolicParams, LltRef, SymmetricOrdering,
    };
    use faer::sparse::linalg::SupernodalThreshold;
    use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
    use faer::{Conj, Mat, Par, Side};

    use super::*;
    use crate::flow::{
        families, mass::mass_matrix, ordering::nested_dissection_permutation,
        stiffness::stiffness_matrix, Laplacian, Mass, Pattern,
    };
    use crate::mesh::TriMesh;

    /// `A = M − hL` of a mesh: its pattern and values on it (both triangles), and
    /// faer's supernodal symbolic and numeric factorizations of it.
    pub(in crate::flow) struct Factored {
        pub pattern: Arc<Pattern>,
        pub a: Vec<f64>,
        pub symbolic: SymbolicCholesky<usize>,
        pub f64s: Vec<f64>,
        pub f32s: Vec<f32>,
        pub n: usize,
    }

    /// [`Factored`] for `m`: faer's upper-triangle input, its supernodal symbolic
    /// factorization (nested dissection if `nd`, else AMD) and numeric factors.
    pub(in crate::flow) fn factor(m: &TriMesh, nd: bool) -> Factored {
        let n = m.positions.len();
        let pattern = Arc::new(Pattern::new(n, &m.faces));
        let l = stiffness_matrix(&m.positions, &m.faces, &pattern, Laplacian::Mollified);
        let (mass, _) = mass_matrix(&m.positions, &m.faces, Mass::Barycentric);
        let mut a: Vec<f64> = l.values.iter().map(|v| -1e-2 * v).collect();
        for (j, &d) in pattern.diag.iter().enumerate() {
            a[d] += mass[j];
        }
        let mut col_ptr = vec![0usize];
        let mut rows = Vec::new();
        let mut vals = Vec::new();
        for j in 0..n {
            for k in pattern.row_ptr[j]..=pattern.diag[j] {
                rows.push(pattern.cols[k] as usize);
                vals.push(a[k]);
            }
            col_ptr.push(rows.len());
        }
        let sym = SymbolicSparseColMatRef::new_checked(n, n, &col_ptr, None, &rows);
        let (fwd, inv) =
            nested_dissection_permutation(&m.positions, &pattern.row_ptr, &pattern.cols);
        let ordering = match nd {
            true => {
                SymmetricOrdering::Custom(faer::perm::PermRef::new_checked(&fwd, &inv, n))
            }
            false => SymmetricOrdering::Amd,
        };
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
            ..Default::default()
        };
        let symbolic =
            factorize_symbolic_cholesky(sym, Side::Upper, ordering, params).unwrap();
        let mut scratch = MemBuffer::new(
            symbolic
                .factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default())
                .or(symbolic
                    .factorize_numeric_llt_scratch::<f32>(Par::Seq, Default::default())),
        );
        let mut f64s = vec![0.0; symbolic.len_val()];
        let mut f32s = vec![0.0f32; symbolic.len_val()];
        let am = SparseColMatRef::new(sym, &vals);
        symbolic
            .factorize_numeric_llt(
                &mut f64s,
                am,
                Side::Upper,
                Default::default(),
                Par::Seq,
                MemStack::new(&mut scratch),
                Default::default(),
            )
            .unwrap();
        let vals32: Vec<f32> = vals.iter().map(|&v| v as f32).collect();
        let a32 = SparseColMatRef::new(sym, &vals32);
        symbolic
            .factorize_numeric_llt(
                &mut f32s,
                a32,
                Side::Upper,
                Default::default(),
                Par::Seq,
                MemStack::new(&mut scratch),
                Default::default(),
            )
            .unwrap();
        Factored { pattern, a, symbolic, f64s, f32s, n }
    }

    /// faer's own solve of the `#V×3` `r`.
    pub(in crate::flow) fn faer_solve(
        symbolic: &SymbolicCholesky<usize>,
        f: &[f64],
        r: &[[f64; 3]],
    ) -> Vec<[f64; 3]> {
        let n = r.len();
        let mut x = Mat::from_fn(n, 3, |i, c| r[i][c]);
        let mut scratch =
            MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(3, Par::Seq));
        LltRef::new(symbolic, f).solve_in_place_with_conj(
            Conj::No,
            x.as_mut(),
            Par::Seq,
            MemStack::new(&mut scratch),
        );
        (0..n).map(|i| [x[(i, 0)], x[(i, 1)], x[(i, 2)]]).collect()
    }

    pub(in crate::flow) fn rhs(n: usize) -> Vec<[f64; 3]> {
        (0..n)
            .map(|i| {
                let t = i as f64;
                [(t * 0.37).sin(), (t * 0.11).cos() + 0.5, 1.0 / (1.0 + t)]
            })
            .collect()
    }

    pub(in crate::flow) fn max_rel(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
        let scale = b.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        a.iter()
            .flatten()
            .zip(b.iter().flatten())
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
            / scale
    }

    /// Every flow family (degenerate, open and non-manifold ones included), several
    /// components, and a mesh large enough to be cut into parallel parts: the
    /// substitution equals faer's solve to rounding, with both orderings, and the
    /// single-precision factor solves to its own precision.
    /// Every flow family, several components and a sphere large enough to be cut.
    pub(in crate::flow) fn solver_meshes() -> Vec<(&'static str, TriMesh)> {
        let mut meshes: Vec<(&str, TriMesh)> = families::flow_families();
        meshes.push(("three_spheres", {
            let a = families::translated_union(
                &families::icosphere(3),
                &families::bumpy_sphere(),
                [3.0, 0.0, 0.0],
            );
            families::translated_union(&a, &families::torus(30, 20), [0.0, 4.0, 0.0])
        }));
        meshes.push(("icosphere_5", families::icosphere(5)));
        meshes
    }

    #[test]
    fn substitution_matches_faers_solve() {
        let meshes = solver_meshes();
        let mut cut = false;
        for (name, m) in &meshes {
            for nd in [false, true] {
                let Factored { symbolic, f64s, f32s, n, .. } = factor(m, nd);
                let plan = Substitution::new(&symbolic).expect("supernodal");
                cut |= plan.parts() > 1;
                let r = rhs(n);
                let want = faer_solve(&symbolic, &f64s, &r);
                let mut z = vec![[0.0; 3]; n];
                let mut x = Vec::new();
                plan.solve(&f64s, &r, &mut z, &mut x);
                let e = max_rel(&z, &want);
                assert!(e < 1e-12, "{name} nd={nd}: {e:e}");
                plan.solve(&f32s, &r, &mut z, &mut x);
                let e = max_rel(&z, &want);
                assert!(e < 1e-2, "{name} nd={nd} f32: {e:e}");
            }
        }
        assert!(cut, "no mesh was cut into parts: the parallel path is untested");
    }

    /// The parts are fixed by the factor's structure, so one thread and four give the
    /// same bits.
    #[test]
    fn substitution_is_the_same_for_any_thread_count() {
        let m = families::icosphere(5);
        let Factored { symbolic, f64s, n, .. } = factor(&m, true);
        let plan = Substitution::new(&symbolic).unwrap();
        assert!(plan.parts() > 1);
        let r = rhs(n);
        let run = |threads: usize| {
            let pool =
                rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let mut z = vec![[0.0; 3]; n];
                plan.solve(&f64s, &r, &mut z, &mut Vec::new());
                z
            })
        };
        let one = run(1);
        for t in [2, 4] {
            assert!(run(t)
                .iter()
                .flatten()
                .zip(one.iter().flatten())
                .all(|(a, b)| a.to_bits() == b.to_bits()));
        }
    }
}

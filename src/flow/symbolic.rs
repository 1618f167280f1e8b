//! The supernodal symbolic Cholesky analysis of `P A Pᵀ` for a symmetric pattern `A`
//! (`#V×#V`, the mesh's vertex adjacency with its diagonal) and a fill-reducing
//! permutation `P`: the elimination tree, the factor's column counts, the supernodes
//! and each supernode's rows below its diagonal block.
//!
//! It computes exactly the supernodal structure faer's `factorize_symbolic_cholesky`
//! computes for a custom ordering (the same fundamental supernodes, the same relaxed
//! amalgamation with faer's default cutoffs, the same rows in the same order, the same
//! value layout), so a factor computed on it has the bits it had on faer's; a test
//! compares the two on every fixture family. Unlike faer it never chooses a
//! simplicial factor ([`supernodal`]). It is cheaper (venus: ≈ 12 ms in faer) because it reads the full
//! pattern through the permutation instead of materializing `P A Pᵀ`, counts the
//! columns in time nearly linear in `A`'s entries (Gilbert, Ng & Peyton, "An
//! efficient algorithm to compute row and column counts for sparse Cholesky
//! factorization", SIAM J. Matrix Anal. Appl. 1994; the form of Davis, "Direct
//! Methods for Sparse Linear Systems", 2006, `cs_counts`) instead of walking every
//! row subtree (time of the factor's entries), and builds none of the row-major
//! structures faer's own numeric factorization needs.
//!
//! Indices are the permuted ones (`k = inv[v]` for vertex `v`) unless said otherwise.

use faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky;

/// No index (a root's parent, an unset mark).
const NONE: usize = usize::MAX;

/// faer's default relaxation (`SymbolicSupernodalParams::default`): a child merges
/// into its parent when the merged supernode has at most `.0` columns and its
/// explicit zeros are at most the share `.1` of its entries.
const RELAX: [(usize, f64); 4] = [(4, 1.0), (16, 0.8), (48, 0.1), (usize::MAX, 0.05)];

/// faer's choice of a supernodal factor: when the flops per factor entry exceed this
/// (`SupernodalThreshold::AUTO` × `CHOLESKY_SUPERNODAL_RATIO_FACTOR`).
#[cfg(test)]
const SUPERNODAL_RATIO: f64 = 40.0;

/// A supernodal factor's structure, in faer's layout.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Supernodes {
    /// Supernode `s` holds columns `begin[s]..begin[s + 1]` (`#supernodes + 1`).
    pub begin: Vec<usize>,
    /// Its rows below the diagonal block are `rows[row_ptr[s]..row_ptr[s + 1]]`,
    /// ascending.
    pub row_ptr: Vec<usize>,
    pub rows: Vec<usize>,
    /// Its values are the column-major `(size + rows)×size` block at `val_ptr[s]`
    /// (`#supernodes + 1`; the last is the factor's length).
    pub val_ptr: Vec<usize>,
}

impl Supernodes {
    /// The number of supernodes.
    pub fn len(&self) -> usize {
        self.begin.len() - 1
    }

    /// Whether there are no supernodes (`#V = 0`).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// faer's supernodal structure in this form; `None` if it is inconsistent.
    pub fn from_faer(sn: &SymbolicSupernodalCholesky<usize>) -> Option<Supernodes> {
        let ns = sn.n_supernodes();
        let rptr = sn.col_ptr_for_row_idx();
        let vptr = sn.col_ptr_for_val();
        let (begin, end) = (sn.supernode_begin(), sn.supernode_end());
        let mut row_ptr = vec![0usize; ns + 1];
        let mut rows = Vec::with_capacity(sn.row_idx().len());
        for s in 0..ns {
            let size = end[s].checked_sub(begin[s]).filter(|&k| k > 0)?;
            let len = vptr[s + 1].checked_sub(vptr[s])?;
            if len % size != 0 || len / size < size {
                return None;
            }
            let below = len / size - size;
            rows.extend_from_slice(sn.row_idx().get(rptr[s]..rptr[s] + below)?);
            row_ptr[s + 1] = rows.len();
        }
        let mut all = begin.to_vec();
        all.push(*end.last()?);
        Some(Supernodes {
            begin: all,
            row_ptr,
            rows,
            val_ptr: vptr.get(..ns + 1)?.to_vec(),
        })
    }
}

/// The supernodal structure of the Cholesky factor of `P A Pᵀ`, where `A` has the
/// full (both triangles, diagonal included) pattern `row_ptr`/`cols` (row `v`'s
/// columns `cols[row_ptr[v]..row_ptr[v + 1]]`) and `fwd[k]` is the vertex at permuted
/// index `k`, `inv` its inverse; `None` if the inputs are not a permutation and a
/// pattern of `fwd.len()` rows.
///
/// Always supernodal: where faer would choose a simplicial factor (at most 40 flops
/// per factor entry: small or very sparse factors), the multifrontal factorization on
/// this structure is as fast or faster (`flow --laplacian cotan --time-step 1e-3
/// --max-iters 5`, per step, best of 3: crank 77 → 27 ms, drum 15.8 → 6.5 ms, camel
/// 11.9 → 5.0 ms, block 4.1 → 2.1 ms; meshes faer already factorized supernodally
/// unchanged).
pub fn supernodal(
    row_ptr: &[usize],
    cols: &[u32],
    fwd: &[usize],
    inv: &[usize],
) -> Option<Supernodes> {
    supernodal_above(row_ptr, cols, fwd, inv, 0.0)
}

/// [`supernodal`], declining (`None`) at or below `ratio` flops per factor entry
/// (faer's choice of a simplicial factor at [`SUPERNODAL_RATIO`]).
fn supernodal_above(
    row_ptr: &[usize],
    cols: &[u32],
    fwd: &[usize],
    inv: &[usize],
    ratio: f64,
) -> Option<Supernodes> {
    let n = fwd.len();
    if n == 0 || inv.len() != n || row_ptr.len() != n + 1 {
        return None;
    }
    if row_ptr[n] > cols.len()
        || fwd.iter().enumerate().any(|(k, &v)| inv.get(v) != Some(&k))
    {
        return None;
    }
    if cols.iter().any(|&c| c as usize >= n) || row_ptr.windows(2).any(|w| w[0] > w[1]) {
        return None;
    }
    // `P A Pᵀ` off its diagonal, materialized once (the three passes below then read
    // it in order): column k's rows above the diagonal, then those below.
    // (Scattered from the rows in their original order, which reads the pattern in
    // order; a gather through `fwd` is a chain of dependent cache misses per column.)
    let inv32: Vec<u32> = inv.iter().map(|&k| k as u32).collect();
    let mut ptr = Vec::with_capacity(n + 1);
    ptr.push(0usize);
    for &v in fwd {
        let at = ptr[ptr.len() - 1];
        ptr.push(at + (row_ptr[v + 1] - row_ptr[v]));
    }
    let mut adj = vec![0u32; ptr[n]];
    for v in 0..n {
        let k = inv32[v] as usize;
        let dst = &mut adj[ptr[k]..ptr[k + 1]];
        for (d, &c) in dst.iter_mut().zip(&cols[row_ptr[v]..row_ptr[v + 1]]) {
            *d = inv32[c as usize];
        }
    }
    // Rows above the diagonal first (an unstable partition: the passes below do not
    // depend on the order within each side).
    let mut split = Vec::with_capacity(n);
    for k in 0..n {
        let col = &mut adj[ptr[k]..ptr[k + 1]];
        let (mut lo, mut hi) = (0usize, col.len());
        while lo < hi {
            if (col[lo] as usize) < k {
                lo += 1;
            } else {
                hi -= 1;
                col.swap(lo, hi);
            }
        }
        split.push(ptr[k] + lo);
    }
    let above = |k: usize| adj[ptr[k]..split[k]].iter().map(|&i| i as usize);
    let below = |k: usize| adj[split[k]..ptr[k + 1]].iter().map(|&i| i as usize);
    let parent = etree(n, above);
    let counts = column_counts(n, &parent, below);
    // faer's choice between a simplicial and a supernodal factor.
    let (mut div, mut mult, mut nnz) = (0u128, 0u128, 0usize);
    for &c in &counts {
        div += c as u128;
        mult += (c as u128 * (c as u128 + 1)) / 2;
        nnz += c;
    }
    if (div as f64 + mult as f64) / nnz as f64 <= ratio {
        return None;
    }
    let (sizes, degrees) = relaxed_supernodes(n, &parent, &counts);
    let ns = sizes.len();
    let mut begin = Vec::with_capacity(ns + 1);
    let mut row_ptr_s = Vec::with_capacity(ns + 1);
    let mut val_ptr = Vec::with_capacity(ns + 1);
    let (mut b, mut r, mut v) = (0usize, 0usize, 0usize);
    for (&size, &degree) in sizes.iter().zip(&degrees) {
        begin.push(b);
        row_ptr_s.push(r);
        val_ptr.push(v);
        b += size;
        r += degree;
        v = v.checked_add(size.checked_mul(size + degree)?)?;
    }
    begin.push(b);
    row_ptr_s.push(r);
    val_ptr.push(v);
    if b != n {
        return None;
    }
    // The supernodal elimination tree.
    let mut owner = vec![0usize; n];
    for s in 0..ns {
        owner[begin[s]..begin[s + 1]].fill(s);
    }
    let sparent: Vec<usize> = (0..ns)
        .map(|s| match parent[begin[s + 1] - 1] {
            NONE => NONE,
            p => owner[p],
        })
        .collect();
    // Row k is in supernode s's rows when s lies on the path from the supernode of a
    // column i < k with A(i, k) ≠ 0 up to (not including) k's own (faer's
    // `ereach_super`): rows land in ascending order.
    let mut rows = vec![0usize; r];
    let mut at = row_ptr_s[..ns].to_vec();
    let mut visited = vec![NONE; ns];
    for k in 0..n {
        visited[owner[k]] = k;
        for i in above(k) {
            let mut s = owner[i];
            while visited[s] != k {
                if at[s] >= row_ptr_s[s + 1] {
                    return None;
                }
                rows[at[s]] = k;
                at[s] += 1;
                visited[s] = k;
                s = sparent[s];
                if s == NONE {
                    return None;
                }
            }
        }
    }
    if at != row_ptr_s[1..] {
        return None;
    }
    Some(Supernodes { begin, row_ptr: row_ptr_s, rows, val_ptr })
}

/// The elimination tree of `P A Pᵀ` (`parent[k] > k`, or [`NONE`] for a root), by
/// Liu's algorithm with path compression ("A compact row storage scheme for Cholesky
/// factors using elimination trees", ACM TOMS 1986).
fn etree<I: Iterator<Item = usize>>(n: usize, nbrs: impl Fn(usize) -> I) -> Vec<usize> {
    let mut parent = vec![NONE; n];
    let mut ancestor = vec![NONE; n];
    for k in 0..n {
        for mut i in nbrs(k) {
            while i < k {
                let next = ancestor[i];
                ancestor[i] = k;
                if next == NONE {
                    parent[i] = k;
                    break;
                }
                i = next;
            }
        }
    }
    parent
}

/// A postorder of the forest `parent` (children in ascending order).
fn postorder(parent: &[usize]) -> Vec<usize> {
    let n = parent.len();
    let mut head = vec![NONE; n];
    let mut next = vec![NONE; n];
    // Pushed in descending order, so each child list ascends.
    for j in (0..n).rev() {
        if parent[j] != NONE {
            next[j] = head[parent[j]];
            head[parent[j]] = j;
        }
    }
    let mut post = Vec::with_capacity(n);
    let mut stack = Vec::new();
    for root in (0..n).filter(|&j| parent[j] == NONE) {
        stack.push(root);
        while let Some(&j) = stack.last() {
            match head[j] {
                NONE => {
                    stack.pop();
                    post.push(j);
                }
                c => {
                    head[j] = next[c];
                    stack.push(c);
                }
            }
        }
    }
    post
}

/// The number of entries of every column of the factor, its diagonal included
/// (Gilbert, Ng & Peyton 1994, in `cs_counts`' form): a column's count is the number
/// of row subtrees it lies in, found from the leaves of those subtrees and the least
/// common ancestors of consecutive leaves, in time nearly linear in `A`'s entries.
fn column_counts<I: Iterator<Item = usize>>(
    n: usize,
    parent: &[usize],
    nbrs: impl Fn(usize) -> I,
) -> Vec<usize> {
    let post = postorder(parent);
    // `delta` accumulates signed counts (it ends as the column counts).
    let mut delta = vec![0isize; n];
    let mut first = vec![NONE; n];
    for (k, &p) in post.iter().enumerate() {
        let mut j = p;
        delta[j] = isize::from(first[j] == NONE);
        while j != NONE && first[j] == NONE {
            first[j] = k;
            j = parent[j];
        }
    }
    let mut ancestor: Vec<usize> = (0..n).collect();
    let mut maxfirst = vec![NONE; n];
    let mut prevleaf = vec![NONE; n];
    for &j in &post {
        if parent[j] != NONE {
            delta[parent[j]] -= 1;
        }
        for i in nbrs(j) {
            // Is j a leaf of the i-th row subtree (A(i, j) ≠ 0, i > j, and no
            // descendant of j was one)?
            if i <= j || (maxfirst[i] != NONE && first[j] <= maxfirst[i]) {
                continue;
            }
            maxfirst[i] = first[j];
            let jprev = prevleaf[i];
            prevleaf[i] = j;
            delta[j] += 1;
            if jprev != NONE {
                // A later leaf: the least common ancestor of it and the previous
                // leaf is counted once too often.
                let mut q = jprev;
                while q != ancestor[q] {
                    q = ancestor[q];
                }
                let mut s = jprev;
                while s != q {
                    let up = ancestor[s];
                    ancestor[s] = q;
                    s = up;
                }
                delta[q] -= 1;
            }
        }
        if parent[j] != NONE {
            ancestor[j] = parent[j];
        }
    }
    for j in 0..n {
        if parent[j] != NONE {
            delta[parent[j]] += delta[j];
        }
    }
    delta.into_iter().map(|d| d.max(0) as usize).collect()
}

/// The supernodes (sizes, and rows below the diagonal block) of the columns in the
/// given order: fundamental supernodes (a column joins its predecessor's when it is
/// its predecessor's parent, has no other child, and has one entry fewer), then faer's
/// relaxed amalgamation ([`RELAX`]) of a supernode with the one just before it that
/// is its child, transcribed from faer's `ghost_factorize_supernodal_symbolic`.
fn relaxed_supernodes(
    n: usize,
    parent: &[usize],
    counts: &[usize],
) -> (Vec<usize>, Vec<usize>) {
    let mut child_count = vec![0usize; n];
    for &p in parent {
        if p != NONE {
            child_count[p] += 1;
        }
    }
    let mut sizes = vec![1usize];
    for j in 1..n {
        let joins =
            parent[j - 1] == j && child_count[j] == 1 && counts[j - 1] == counts[j] + 1;
        match joins {
            true => *sizes.last_mut().expect("one supernode at least") += 1,
            false => sizes.push(1),
        }
    }
    let nf = sizes.len();
    let mut owner = vec![0usize; n];
    let mut degrees = Vec::with_capacity(nf);
    let mut sparent = Vec::with_capacity(nf);
    let mut b = 0;
    for (s, &size) in sizes.iter().enumerate() {
        owner[b..b + size].fill(s);
        b += size;
    }
    b = 0;
    for &size in &sizes {
        let last = b + size - 1;
        degrees.push(counts[last] - 1);
        sparent.push(match parent[last] {
            NONE => NONE,
            p => owner[p],
        });
        b += size;
    }
    // Child lists, each in descending order (faer pushes ascending onto a list head).
    let mut head = vec![NONE; nf];
    let mut next = vec![NONE; nf];
    for s in 0..nf {
        if sparent[s] != NONE {
            next[s] = head[sparent[s]];
            head[sparent[s]] = s;
        }
    }
    let mut zeros = vec![0usize; nf];
    let mut merge_parent = vec![NONE; nf];
    let mut last_merged = vec![NONE; nf];
    for p in 0..nf {
        loop {
            let (mut merging, mut new_zeros, mut merged_zeros, mut largest) =
                (NONE, 0, 0, 0);
            let mut c = head[p];
            while c != NONE {
                let child = c;
                c = next[child];
                if child + 1 != p || merge_parent[child] != NONE {
                    continue;
                }
                let (psize, csize) = (sizes[p], sizes[child]);
                if csize < largest {
                    continue;
                }
                let (pdeg, cdeg) = (degrees[p], degrees[child]);
                let old = zeros[child] + zeros[p];
                let added = (psize + pdeg).wrapping_sub(cdeg).wrapping_mul(csize);
                let status = if added == 0 {
                    old
                } else {
                    let total = added.wrapping_add(old);
                    let comb = csize + psize;
                    let expanded = (comb * (comb + 1)) / 2 + pdeg * comb;
                    RELAX
                        .iter()
                        .find(|cut| {
                            cut.0 >= comb && expanded as f64 * cut.1 >= total as f64
                        })
                        .map_or(NONE, |_| total)
                };
                if status == NONE {
                    continue;
                }
                let proposed = status.wrapping_sub(old);
                if csize > largest || proposed < new_zeros {
                    merging = child;
                    new_zeros = proposed;
                    merged_zeros = status;
                    largest = csize;
                }
            }
            if merging == NONE {
                break;
            }
            sizes[p] += sizes[merging];
            sizes[merging] = 0;
            zeros[p] = merged_zeros;
            merge_parent[merging] = match last_merged[p] {
                NONE => p,
                c => c,
            };
            last_merged[p] = match last_merged[merging] {
                NONE => merging,
                c => c,
            };
        }
    }
    let keep = |s: &usize| sizes[*s] > 0;
    let out_degrees = (0..nf).filter(keep).map(|s| degrees[s]).collect();
    let out_sizes = (0..nf).filter(keep).map(|s| sizes[s]).collect();
    (out_sizes, out_degrees)
}

#[cfg(test)]
mod tests {
    use faer::perm::PermRef;
    use faer::sparse::linalg::cholesky::{
        factorize_symbolic_cholesky, CholeskySymbolicParams, SymbolicCholeskyRaw,
        SymmetricOrdering,
    };
    use faer::sparse::linalg::SupernodalThreshold;
    use faer::sparse::SymbolicSparseColMatRef;
    use faer::Side;

    use super::*;
    use crate::flow::ordering::{amd_order, nested_dissection_permutation};
    use crate::flow::substitution::tests::solver_meshes;
    use crate::flow::Pattern;

    /// faer's structure for the same ordering: `None` when faer chose a simplicial
    /// factor.
    fn faers(
        p: &Pattern,
        fwd: &[usize],
        inv: &[usize],
        force: bool,
    ) -> Option<Supernodes> {
        let n = p.n();
        let mut col_ptr = vec![0usize];
        let mut rows = Vec::new();
        for j in 0..n {
            rows.extend(p.cols[p.row_ptr[j]..=p.diag[j]].iter().map(|&c| c as usize));
            col_ptr.push(rows.len());
        }
        let sym = SymbolicSparseColMatRef::new_checked(n, n, &col_ptr, None, &rows);
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: match force {
                true => SupernodalThreshold::FORCE_SUPERNODAL,
                false => SupernodalThreshold::AUTO,
            },
            ..Default::default()
        };
        let ordering = SymmetricOrdering::Custom(PermRef::new_checked(fwd, inv, n));
        let symbolic =
            factorize_symbolic_cholesky(sym, Side::Upper, ordering, params).unwrap();
        match symbolic.raw() {
            SymbolicCholeskyRaw::Supernodal(sn) => {
                Some(Supernodes::from_faer(sn).unwrap())
            }
            SymbolicCholeskyRaw::Simplicial(_) => None,
        }
    }

    /// The same structure as faer's, and the same choice of a supernodal factor, on
    /// every flow family (degenerate, open and non-manifold ones included), ordered by
    /// AMD, by nested dissection and by the identity, with faer's automatic choice
    /// and with a supernodal factor forced.
    #[test]
    fn supernodes_are_faers() {
        let (mut supernodal_seen, mut simplicial_seen, mut relaxed_seen) =
            (false, false, false);
        for (name, m) in &solver_meshes() {
            let n = m.positions.len();
            let p = Pattern::new(n, &m.faces);
            let upper_ptr: Vec<u32> = (0..=n)
                .map(|j| if j == n { 0 } else { (p.diag[j] + 1 - p.row_ptr[j]) as u32 })
                .scan(0u32, |acc, c| {
                    let at = *acc;
                    *acc += c;
                    Some(at)
                })
                .collect();
            let upper: Vec<u32> = (0..n)
                .flat_map(|j| p.cols[p.row_ptr[j]..=p.diag[j]].iter().copied())
                .collect();
            let amd: Vec<usize> = amd_order(n, &upper_ptr, &upper)
                .unwrap()
                .into_iter()
                .map(|v| v as usize)
                .collect();
            let (nd, _) =
                nested_dissection_permutation(&m.positions, &p.row_ptr, &p.cols);
            let identity: Vec<usize> = (0..n).collect();
            for (order, fwd) in [("amd", amd), ("nd", nd), ("identity", identity)] {
                let mut inv = vec![0; n];
                for (k, &v) in fwd.iter().enumerate() {
                    inv[v] = k;
                }
                let auto =
                    supernodal_above(&p.row_ptr, &p.cols, &fwd, &inv, SUPERNODAL_RATIO);
                assert_eq!(auto, faers(&p, &fwd, &inv, false), "{name} {order}");
                supernodal_seen |= auto.is_some();
                simplicial_seen |= auto.is_none();
                let forced = supernodal(&p.row_ptr, &p.cols, &fwd, &inv);
                let want = faers(&p, &fwd, &inv, true);
                assert_eq!(forced, want, "{name} {order} forced");
                let sn = forced.unwrap();
                // Fewer supernodes than fundamental ones: the relaxation merged some.
                let parent = etree(n, |k| {
                    p.cols[p.row_ptr[fwd[k]]..p.row_ptr[fwd[k] + 1]]
                        .iter()
                        .map(|&c| inv[c as usize])
                });
                let counts = column_counts(n, &parent, |k| {
                    p.cols[p.row_ptr[fwd[k]]..p.row_ptr[fwd[k] + 1]]
                        .iter()
                        .map(|&c| inv[c as usize])
                });
                let mut children = vec![0; n];
                parent.iter().filter(|&&q| q != NONE).for_each(|&q| children[q] += 1);
                let fundamental = 1
                    + (1..n)
                        .filter(|&j| {
                            !(parent[j - 1] == j
                                && children[j] == 1
                                && counts[j - 1] == counts[j] + 1)
                        })
                        .count();
                relaxed_seen |= sn.len() < fundamental;
            }
        }
        assert!(supernodal_seen && simplicial_seen && relaxed_seen);
    }

    /// The column counts are those of the factor's structure, counted row subtree by
    /// row subtree (the definition).
    #[test]
    fn column_counts_are_the_row_subtree_counts() {
        for (name, m) in &solver_meshes() {
            let n = m.positions.len();
            let p = Pattern::new(n, &m.faces);
            let nbrs = |k: usize| {
                p.cols[p.row_ptr[k]..p.row_ptr[k + 1]].iter().map(|&c| c as usize)
            };
            let parent = etree(n, nbrs);
            let mut want = vec![1usize; n];
            let mut mark = vec![NONE; n];
            for k in 0..n {
                mark[k] = k;
                for mut i in nbrs(k).filter(|&i| i < k) {
                    while mark[i] != k {
                        want[i] += 1;
                        mark[i] = k;
                        i = parent[i];
                    }
                }
            }
            assert_eq!(column_counts(n, &parent, nbrs), want, "{name}");
        }
    }

    /// Not a permutation, or a pattern of another size: no structure.
    #[test]
    fn bad_inputs_have_no_structure() {
        let row_ptr = [0usize, 2, 4];
        let cols = [0u32, 1, 0, 1];
        assert!(supernodal(&row_ptr, &cols, &[0, 0], &[0, 1]).is_none());
        assert!(supernodal(&row_ptr, &cols, &[0], &[0]).is_none());
        assert!(supernodal(&row_ptr, &[0, 1, 0, 7], &[0, 1], &[0, 1]).is_none());
        assert!(supernodal(&[], &[], &[], &[]).is_none());
    }
}

//! A fill-reducing ordering of a mesh's vertices for the Cholesky factor of `M − hL`:
//! geometric nested dissection.
//!
//! A part is split at the median of its vertices along its longest axis; a minimum
//! vertex cover of the edges between the halves (by bipartite matching) is the
//! separator, numbered after both halves, which are ordered recursively; parts of at most [`LEAF`] vertices are ordered by
//! faer's AMD on the graph they induce. The two halves of a part above
//! [`PARALLEL_FROM`] vertices are ordered in parallel (loop1: 0.49 s on one core); the
//! order does not depend on the thread count, since a part's vertices are told apart
//! only by labels that no other part uses.

use std::sync::atomic::AtomicU32;
use std::sync::atomic::Ordering::Relaxed;

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::amd;
use faer::sparse::SymbolicSparseColMatRef;

/// Parts at most this large are ordered by AMD instead of being split: on loop1
/// (537 k vertices) leaves of 64, 256 and 1000 vertices gave 45.0 M, 44.9 M and 44.8 M
/// factor entries and the same factorization time; larger leaves cost less to order.
pub const LEAF: usize = 1000;

/// Parts above this many vertices order their halves as two rayon tasks.
pub const PARALLEL_FROM: usize = 20_000;

/// [`nested_dissection`] as the permutation faer takes: `fwd[k]` = the vertex
/// eliminated `k`-th, `inv[v]` = the step at which vertex `v` is.
pub fn nested_dissection_permutation(
    positions: &[[f64; 3]],
    row_ptr: &[usize],
    cols: &[u32],
) -> (Vec<usize>, Vec<usize>) {
    permutation(nested_dissection(positions, row_ptr, cols))
}

/// An elimination `order` (`order[k]` = the vertex eliminated `k`-th) as the
/// permutation faer takes: `(fwd, inv)`, `fwd[k] = order[k]`, `inv[fwd[k]] = k`.
pub fn permutation(order: Vec<u32>) -> (Vec<usize>, Vec<usize>) {
    let fwd: Vec<usize> = order.into_iter().map(|v| v as usize).collect();
    let mut inv = vec![0; fwd.len()];
    for (k, &v) in fwd.iter().enumerate() {
        inv[v] = k;
    }
    (fwd, inv)
}

/// faer's AMD ordering (Amestoy, Davis and Duff's approximate minimum degree, 1996)
/// of the `m`-column pattern `col_ptr`/`rows` (compressed columns; the pattern of
/// `A + Aᵀ` is ordered, so either triangle or both may be given): `perm[k]` = the
/// column eliminated `k`-th, or `None` if faer fails. Run with 32-bit indices where
/// the pattern allows (faer's workspace of about `2.4·nnz + m` entries must fit in
/// `i32`): the same order as with `usize` indices, in half the memory and a fifth
/// less time (venus, 50 k columns: 27–28 ms against 32–37 ms; igea 86 against 143).
pub fn amd_order(m: usize, col_ptr: &[u32], rows: &[u32]) -> Option<Vec<u32>> {
    if rows.len() <= (i32::MAX as usize).saturating_sub(m) / 3 {
        return amd_with::<u32>(m, col_ptr, rows);
    }
    let col_ptr: Vec<usize> = col_ptr.iter().map(|&c| c as usize).collect();
    let rows: Vec<usize> = rows.iter().map(|&r| r as usize).collect();
    amd_with::<usize>(m, &col_ptr, &rows)
}

/// [`amd_order`] with faer's index type `I`.
fn amd_with<I: faer::Index>(m: usize, col_ptr: &[I], rows: &[I]) -> Option<Vec<u32>> {
    let sym = SymbolicSparseColMatRef::new_checked(m, m, col_ptr, None, rows);
    let (mut perm, mut inv) = (vec![I::truncate(0); m], vec![I::truncate(0); m]);
    let mut mem = MemBuffer::new(amd::order_scratch::<I>(m, rows.len()));
    amd::order(&mut perm, &mut inv, sym, Default::default(), MemStack::new(&mut mem))
        .ok()?;
    Some(perm.into_iter().map(|p| p.zx() as u32).collect())
}

/// The nested-dissection order of the `positions.len()` vertices, `order[k]` = the
/// vertex eliminated `k`-th; the graph is the compressed rows `row_ptr`/`cols`
/// (diagonal entries are ignored).
pub fn nested_dissection(
    positions: &[[f64; 3]],
    row_ptr: &[usize],
    cols: &[u32],
) -> Vec<u32> {
    let n = positions.len();
    let mut order = Vec::with_capacity(n);
    let ctx = Ctx::new(positions, row_ptr, cols);
    let mut verts: Vec<u32> = (0..n as u32).collect();
    ctx.dissect(&mut verts, &mut order);
    debug_assert_eq!(order.len(), n);
    order
}

struct Ctx<'a> {
    positions: &'a [[f64; 3]],
    row_ptr: &'a [usize],
    cols: &'a [u32],
    /// The label of the part (or half) each vertex is in; labels are never reused,
    /// so a stale label means "outside the current part". Parts ordered in parallel
    /// write only their own vertices' entries (and read their neighbours', which
    /// never hold one of their labels), so relaxed atomics suffice.
    mark: Vec<AtomicU32>,
    /// Index of a vertex within its leaf.
    local: Vec<AtomicU32>,
    next_label: AtomicU32,
}

impl<'a> Ctx<'a> {
    /// Every vertex unlabelled.
    fn new(positions: &'a [[f64; 3]], row_ptr: &'a [usize], cols: &'a [u32]) -> Self {
        let n = positions.len();
        Ctx {
            positions,
            row_ptr,
            cols,
            mark: (0..n).map(|_| AtomicU32::new(0)).collect(),
            local: (0..n).map(|_| AtomicU32::new(0)).collect(),
            next_label: AtomicU32::new(0),
        }
    }

    fn label(&self) -> u32 {
        self.next_label.fetch_add(1, Relaxed) + 1
    }

    fn mark_of(&self, v: u32) -> u32 {
        self.mark[v as usize].load(Relaxed)
    }

    fn set_mark(&self, v: u32, label: u32) {
        self.mark[v as usize].store(label, Relaxed);
    }

    fn neighbours(&self, v: u32) -> &[u32] {
        let v = v as usize;
        &self.cols[self.row_ptr[v]..self.row_ptr[v + 1]]
    }

    /// Reorders the part `v` (sorted) by AMD on the graph it induces.
    fn amd_leaf(&self, v: &mut [u32]) {
        let lab = self.label();
        for (k, &x) in v.iter().enumerate() {
            self.set_mark(x, lab);
            self.local[x as usize].store(k as u32, Relaxed);
        }
        let m = v.len();
        let mut col_ptr = Vec::with_capacity(m + 1);
        let mut rows: Vec<u32> = Vec::new();
        col_ptr.push(0u32);
        for &x in v.iter() {
            for &w in self.neighbours(x) {
                if self.mark_of(w) == lab {
                    rows.push(self.local[w as usize].load(Relaxed));
                }
            }
            col_ptr.push(rows.len() as u32);
        }
        if let Some(perm) = amd_order(m, &col_ptr, &rows) {
            let old = v.to_vec();
            for (k, &p) in perm.iter().enumerate() {
                v[k] = old[p as usize];
            }
        }
    }

    /// Splits `verts` at the median along `axis` (reordering it: the first half is the
    /// low side) and labels the halves; returns the two labels.
    fn split(&self, verts: &mut [u32], axis: usize) -> (u32, u32) {
        let mid = verts.len() / 2;
        let pos = self.positions;
        verts.select_nth_unstable_by(mid, |&a, &b| {
            pos[a as usize][axis].total_cmp(&pos[b as usize][axis]).then(a.cmp(&b))
        });
        let (lab_l, lab_r) = (self.label(), self.label());
        for (k, &v) in verts.iter().enumerate() {
            self.set_mark(v, if k < mid { lab_l } else { lab_r });
        }
        (lab_l, lab_r)
    }

    /// The separator of the halves `low` (labelled `lab_l`) and `high` (`lab_r`): a
    /// minimum vertex cover of the edges between them, from a maximum matching of
    /// the bipartite graph those edges form (König's theorem; the refinement of a
    /// separator by bipartite matching is Liu's, "A graph partitioning algorithm by
    /// node separators", ACM TOMS 1989). It is at most the smaller of the two
    /// halves' boundaries, the separator taken before: factor flops −24 % on venus,
    /// −23 % crank, −6 % igea and loop1.
    fn cover_separator(
        &self,
        low: &[u32],
        high: &[u32],
        lab_l: u32,
        lab_r: u32,
    ) -> Vec<u32> {
        let crosses = |v: u32, other: u32| {
            self.neighbours(v).iter().any(|&w| self.mark_of(w) == other)
        };
        let bl: Vec<u32> = low.iter().copied().filter(|&v| crosses(v, lab_r)).collect();
        let br: Vec<u32> = high.iter().copied().filter(|&v| crosses(v, lab_l)).collect();
        // The right boundary's vertices numbered, the left's edges into it listed.
        for (i, &v) in br.iter().enumerate() {
            self.local[v as usize].store(i as u32, Relaxed);
        }
        let mut adj_ptr = Vec::with_capacity(bl.len() + 1);
        adj_ptr.push(0usize);
        let mut adj = Vec::new();
        for &v in &bl {
            for &w in self.neighbours(v) {
                if self.mark_of(w) == lab_r {
                    adj.push(self.local[w as usize].load(Relaxed));
                }
            }
            adj_ptr.push(adj.len());
        }
        let edges = |l: usize| &adj[adj_ptr[l]..adj_ptr[l + 1]];
        let (mate_l, mate_r) = max_matching(bl.len(), br.len(), edges);
        // König: with Z the vertices reachable from the unmatched left ones by
        // alternating paths (any edge left to right, the matching back), the cover is
        // the left vertices outside Z and the right ones in it.
        let mut zl = vec![false; bl.len()];
        let mut zr = vec![false; br.len()];
        let mut todo: Vec<usize> = (0..bl.len()).filter(|&l| mate_l[l] == NONE).collect();
        for &l in &todo {
            zl[l] = true;
        }
        while let Some(l) = todo.pop() {
            for &r in edges(l) {
                let r = r as usize;
                if !zr[r] {
                    zr[r] = true;
                    let m = mate_r[r];
                    if m != NONE && !zl[m as usize] {
                        zl[m as usize] = true;
                        todo.push(m as usize);
                    }
                }
            }
        }
        let mut sep: Vec<u32> =
            (0..bl.len()).filter(|&l| !zl[l]).map(|l| bl[l]).collect();
        sep.extend((0..br.len()).filter(|&r| zr[r]).map(|r| br[r]));
        sep
    }

    /// Appends the order of `verts` (consumed) to `order`.
    fn dissect(&self, verts: &mut [u32], order: &mut Vec<u32>) {
        if verts.len() <= LEAF {
            verts.sort_unstable();
            if verts.len() > 2 {
                self.amd_leaf(verts);
            }
            order.extend_from_slice(verts);
            return;
        }
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for &v in verts.iter() {
            let p = self.positions[v as usize];
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        // The longest axis: trying all three and keeping the smallest separator gave
        // loop1 3 % fewer factor entries for twice the ordering time.
        let axis = (0..3)
            .max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])).then(b.cmp(&a)))
            .unwrap_or(0);
        let (lab_l, lab_r) = self.split(verts, axis);
        let mid = verts.len() / 2;
        let mut sep = self.cover_separator(&verts[..mid], &verts[mid..], lab_l, lab_r);
        // Separator vertices leave both halves.
        let lab_s = self.label();
        for &v in &sep {
            self.set_mark(v, lab_s);
        }
        let mut a = Vec::with_capacity(mid);
        let mut b = Vec::with_capacity(verts.len() - mid);
        for (k, &v) in verts.iter().enumerate() {
            match (self.mark_of(v) == lab_s, k < mid) {
                (true, _) => {}
                (false, true) => a.push(v),
                (false, false) => b.push(v),
            }
        }
        if verts.len() > PARALLEL_FROM {
            let mut order_b = Vec::with_capacity(b.len());
            rayon::join(
                || self.dissect(&mut a, order),
                || self.dissect(&mut b, &mut order_b),
            );
            order.append(&mut order_b);
        } else {
            self.dissect(&mut a, order);
            self.dissect(&mut b, order);
        }
        sep.sort_unstable();
        order.extend_from_slice(&sep);
    }
}

/// No vertex (an unmatched side of [`max_matching`]).
const NONE: u32 = u32::MAX;

/// A maximum matching of the bipartite graph with `nl` left and `nr` right vertices
/// and left vertex `l`'s edges `edges(l)` (right vertices): `(mate_l, mate_r)`, each
/// vertex's partner or [`NONE`]. Greedy, then an augmenting path from every unmatched
/// left vertex by depth-first search (Kuhn's method; the boundaries matched here are
/// a few hundred vertices, so its `O(V·E)` bound does not bite). Deterministic: the
/// result depends only on the numbering and the edge order.
fn max_matching<'e>(
    nl: usize,
    nr: usize,
    edges: impl Fn(usize) -> &'e [u32],
) -> (Vec<u32>, Vec<u32>) {
    let mut mate_l = vec![NONE; nl];
    let mut mate_r = vec![NONE; nr];
    for (l, mate) in mate_l.iter_mut().enumerate() {
        if let Some(&r) = edges(l).iter().find(|&&r| mate_r[r as usize] == NONE) {
            mate_r[r as usize] = l as u32;
            *mate = r;
        }
    }
    // `seen[r] == stamp`: r was reached by the current search.
    let mut seen = vec![0u32; nr];
    // The current alternating path: (left vertex, its next edge).
    let mut path: Vec<(usize, usize)> = Vec::new();
    for (stamp, root) in (1u32..).zip(0..nl) {
        if mate_l[root] != NONE {
            continue;
        }
        path.clear();
        path.push((root, 0));
        let mut free = NONE;
        while let Some(top) = path.last_mut() {
            let Some(&r) = edges(top.0).get(top.1) else {
                path.pop();
                continue;
            };
            top.1 += 1;
            if seen[r as usize] == stamp {
                continue;
            }
            seen[r as usize] = stamp;
            match mate_r[r as usize] {
                NONE => {
                    free = r;
                    break;
                }
                m => path.push((m as usize, 0)),
            }
        }
        if free == NONE {
            continue;
        }
        // Flip the path: each left vertex on it takes the right vertex it reached,
        // which was its successor's partner.
        let mut r = free;
        while let Some((l, _)) = path.pop() {
            let before = mate_l[l];
            mate_l[l] = r;
            mate_r[r as usize] = l as u32;
            r = before;
        }
    }
    (mate_l, mate_r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flow::{families, Pattern};

    #[test]
    fn amd_with_32_bit_indices_is_faers_amd() {
        for (name, m) in [
            ("icosphere 4", families::icosphere(4)),
            ("torus", families::torus(60, 20)),
            ("bumpy sphere", families::bumpy_sphere()),
        ] {
            let n = m.positions.len();
            let p = Pattern::new(n, &m.faces);
            // The upper triangle by columns, as the solver hands it over.
            let (mut col_ptr, mut rows) = (vec![0u32], Vec::new());
            for j in 0..n {
                rows.extend_from_slice(&p.cols[p.row_ptr[j]..=p.diag[j]]);
                col_ptr.push(rows.len() as u32);
            }
            let ours = amd_order(n, &col_ptr, &rows).expect("ordered");
            let wide = |v: &[u32]| v.iter().map(|&x| x as usize).collect::<Vec<_>>();
            let want =
                amd_with::<usize>(n, &wide(&col_ptr), &wide(&rows)).expect("ordered");
            assert_eq!(ours, want, "{name}");
            let mut seen = ours.clone();
            seen.sort_unstable();
            assert!(seen.iter().enumerate().all(|(k, &v)| v as usize == k), "{name}");
        }
    }

    #[test]
    fn is_a_permutation() {
        let mut meshes = families::flow_families();
        // Beyond one leaf: split recursively.
        meshes.push(("icosphere 5", families::icosphere(5)));
        meshes.push(("torus", families::torus(120, 40)));
        for (name, m) in meshes {
            assert!(m.positions.len() > LEAF || name != "icosphere 5");
            let p = Pattern::new(m.positions.len(), &m.faces);
            let mut o = nested_dissection(&m.positions, &p.row_ptr, &p.cols);
            o.sort_unstable();
            assert!(o.iter().enumerate().all(|(k, &v)| v as usize == k), "{name}");
        }
    }

    #[test]
    fn matchings_are_maximum() {
        // Greedy alone matches l0–r0 and leaves l1 (whose only edge is r0) out; the
        // augmenting path l1–r0–l0–r1 reaches 2.
        let graph: Vec<Vec<u32>> = vec![vec![0, 1], vec![0]];
        let (ml, mr) = max_matching(2, 2, |l| &graph[l]);
        assert_eq!(ml.iter().filter(|&&r| r != NONE).count(), 2);
        for (l, &r) in ml.iter().enumerate() {
            if r != NONE {
                assert!(graph[l].contains(&r) && mr[r as usize] == l as u32);
            }
        }
        // Every subset of edges of a 4×4 graph: the size equals a brute-force maximum.
        for mask in 0u32..1 << 16 {
            if mask % 97 != 0 {
                continue;
            }
            let graph: Vec<Vec<u32>> = (0..4)
                .map(|l| (0..4).filter(|r| mask >> (4 * l + r) & 1 == 1).collect())
                .collect();
            let (ml, _) = max_matching(4, 4, |l| &graph[l]);
            let size = ml.iter().filter(|&&r| r != NONE).count();
            // Brute force: the largest set of left vertices with distinct partners.
            let mut best = 0;
            for perm in 0..256u32 {
                let pick: Vec<u32> = (0..4).map(|l| perm >> (2 * l) & 3).collect();
                let mut used = 0u32;
                let mut count = 0;
                for l in 0..4 {
                    let r = pick[l];
                    if graph[l].contains(&r) && used & 1 << r == 0 {
                        used |= 1 << r;
                        count += 1;
                    }
                }
                best = best.max(count);
            }
            assert_eq!(size, best, "mask {mask:#x}");
        }
    }

    #[test]
    fn cover_separators_separate_and_are_least() {
        for (name, m) in
            [("icosphere 5", families::icosphere(5)), ("torus", families::torus(120, 40))]
        {
            let n = m.positions.len();
            let p = Pattern::new(n, &m.faces);
            let ctx = Ctx::new(&m.positions, &p.row_ptr, &p.cols);
            let mut verts: Vec<u32> = (0..n as u32).collect();
            for axis in 0..3 {
                let (lab_l, lab_r) = ctx.split(&mut verts, axis);
                let (low, high) = verts.split_at(n / 2);
                let boundary = |part: &[u32], other: u32| {
                    part.iter()
                        .filter(|&&v| {
                            ctx.neighbours(v).iter().any(|&w| ctx.mark_of(w) == other)
                        })
                        .count()
                };
                let (bl, br) = (boundary(low, lab_r), boundary(high, lab_l));
                let sep = ctx.cover_separator(low, high, lab_l, lab_r);
                let in_sep: std::collections::HashSet<u32> =
                    sep.iter().copied().collect();
                // No edge joins the halves outside the separator.
                for &v in low.iter().filter(|v| !in_sep.contains(v)) {
                    for &w in ctx.neighbours(v) {
                        let across = ctx.mark_of(w) == lab_r && !in_sep.contains(&w);
                        assert!(!across, "{name} axis {axis}: {v}–{w}");
                    }
                }
                assert!(!sep.is_empty() && sep.len() <= bl.min(br), "{name} axis {axis}");
            }
        }
    }

    #[test]
    fn same_order_for_any_thread_count() {
        let m = families::torus(400, 120);
        assert!(m.positions.len() > 2 * PARALLEL_FROM, "big enough to run in parallel");
        let p = Pattern::new(m.positions.len(), &m.faces);
        let order_with = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("a pool")
                .install(|| nested_dissection(&m.positions, &p.row_ptr, &p.cols))
        };
        let one = order_with(1);
        for threads in [2, 4] {
            assert!(one == order_with(threads), "{threads} threads");
        }
    }
}

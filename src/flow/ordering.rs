//! A fill-reducing ordering of a mesh's vertices for the Cholesky factor of `M − hL`:
//! geometric nested dissection.
//!
//! A part is split at the median of its vertices along an axis; the vertices of one
//! half with an edge to the other form the separator, numbered after both halves,
//! which are ordered recursively; parts of at most [`LEAF`] vertices are ordered by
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
    let fwd: Vec<usize> = nested_dissection(positions, row_ptr, cols)
        .into_iter()
        .map(|v| v as usize)
        .collect();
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
    let ctx = Ctx {
        positions,
        row_ptr,
        cols,
        mark: (0..n).map(|_| AtomicU32::new(0)).collect(),
        local: (0..n).map(|_| AtomicU32::new(0)).collect(),
        next_label: AtomicU32::new(0),
    };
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

impl Ctx<'_> {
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
    /// low side) and labels the halves; returns whether the low half's boundary is the
    /// smaller (the separator) and the two labels.
    fn split(&self, verts: &mut [u32], axis: usize) -> (bool, u32, u32) {
        let mid = verts.len() / 2;
        let pos = self.positions;
        verts.select_nth_unstable_by(mid, |&a, &b| {
            pos[a as usize][axis].total_cmp(&pos[b as usize][axis]).then(a.cmp(&b))
        });
        let (lab_l, lab_r) = (self.label(), self.label());
        for (k, &v) in verts.iter().enumerate() {
            self.set_mark(v, if k < mid { lab_l } else { lab_r });
        }
        let crosses = |ctx: &Ctx, v: u32, other: u32| {
            ctx.neighbours(v).iter().any(|&w| ctx.mark_of(w) == other)
        };
        let bl = verts[..mid].iter().filter(|&&v| crosses(self, v, lab_r)).count();
        let br = verts[mid..].iter().filter(|&&v| crosses(self, v, lab_l)).count();
        (bl <= br, lab_l, lab_r)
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
        let (low_side, lab_l, lab_r) = self.split(verts, axis);
        let mid = verts.len() / 2;
        let (sep_lab, other) = if low_side { (lab_l, lab_r) } else { (lab_r, lab_l) };
        let mut sep = Vec::new();
        let mut a = Vec::with_capacity(mid);
        let mut b = Vec::with_capacity(verts.len() - mid);
        for (k, &v) in verts.iter().enumerate() {
            let m = self.mark_of(v);
            if m == sep_lab
                && self.neighbours(v).iter().any(|&w| self.mark_of(w) == other)
            {
                sep.push(v);
            } else if k < mid {
                a.push(v);
            } else {
                b.push(v);
            }
        }
        // Separator vertices leave both halves.
        let lab_s = self.label();
        for &v in &sep {
            self.set_mark(v, lab_s);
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

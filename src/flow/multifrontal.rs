//! Numeric Cholesky factorization `A = L Lᵀ` on a supernodal structure (faer's,
//! [`supernodal`](super::symbolic::supernodal)),
//! multifrontal and parallel over subtrees, for the flow's `A = M − h·L` (`#V×#V`,
//! symmetric positive definite).
//!
//! faer's numeric supernodal factorization is left-looking and parallel only inside a
//! supernode; the flow's factors have tens of thousands of small supernodes, so on two
//! threads it ran no faster than on one (venus: 51–54 ms either way). Here the
//! supernodal elimination tree is cut as the substitution cuts it ([`Substitution`]'s
//! parts and top): a supernode's update reaches only its ancestors, so the parts are
//! factorized as independent rayon tasks and the top after them.
//!
//! **The multifrontal method** (Duff & Reid 1983; Liu, "The multifrontal method for
//! sparse matrix solution: theory and practice", SIAM Review 1992). Supernode `s` with
//! columns `c₀..c₀+k` and rows `R` below its diagonal block (`m = |R|`) has a dense
//! *front* `F` of order `f = k + m` (column-major, lower triangle): `A`'s entries in
//! its columns, plus its children's *update matrices* added at the places their rows
//! take in `s`'s (extend-add; a child's rows lie in `s`'s columns and rows, a property
//! of the elimination tree). The first `k` columns are factorized
//! (`F₁₁ = L₁₁L₁₁ᵀ`, `L₂₁ = F₂₁L₁₁⁻ᵀ`) in the factor in faer's layout (the `f×k`
//! block at the supernode's value offset: a double-precision factor's block is where
//! the front's first columns are assembled and factorized, beside a separate trailing
//! block; a single-precision factor's is written from a contiguous front);
//! `F₂₂ − L₂₁L₂₁ᵀ` is the update matrix handed to the parent. `A`'s entries are
//! gathered in the order the fronts read them before a factorization (one parallel
//! pass of independent loads instead of a cache miss inside each front). Within a part
//! the update matrices form a stack (the supernodes run in postorder, so a supernode's
//! children left theirs on top).
//!
//! Most supernodes are small (venus: 12926 for 50 k columns), and on a small front the
//! dispatch of faer's three dense kernels costs more than the arithmetic: below
//! `SMALL` multiply-adds a front is factorized column by column in place, with
//! contiguous, vectorized column updates. `A`'s entries are gathered column by column
//! from each column's own pattern row (adjacent in memory; the values are exactly
//! symmetric).
//!
//! The parts leave few tasks for the top, whose separators are the widest fronts
//! (venus: the root alone has 541 columns, 53 M of the factor's 292 M multiply-adds):
//! those are factorized in panels whose triangular solves and trailing updates run as
//! two tasks each (from `WIDE` multiply-adds on). The parts and the top's supernodes
//! form one task graph: a supernode of the top becomes a task when the last of its
//! children is done, so it runs beside parts that are still running (rather than
//! after all of them); its children's updates are added in their fixed order, so the
//! schedule does not change the sums.
//!
//! **Fused forward substitution.** After a refactorization the flow solves with the
//! new factor at once, so [`Multifrontal::factorize_forward`] carries the three
//! right-hand sides along: each front also holds its rows of them, solves its own
//! (`y = L₁₁⁻¹ b₁`) while the front is in cache and hands `b₂ − L₂₁y` up beside its
//! update matrix; only the backward substitution reads the factor again (venus: the
//! solves of 5 steps 35–45 → 15 ms).
//!
//! **Deterministic.** Every front is assembled and factorized in an order fixed by the
//! structure alone, so the factor is bitwise the same for any thread count.
//!
//! [`Substitution`]: super::substitution::Substitution

use std::sync::atomic::Ordering::{AcqRel, Relaxed};
use std::sync::atomic::{AtomicBool, AtomicUsize};
use std::sync::Mutex;

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{cholesky_in_place, cholesky_in_place_scratch};
use faer::linalg::matmul::triangular::{self, BlockStructure};
use faer::linalg::triangular_solve::solve_lower_triangular_in_place;
use faer::reborrow::{IntoConst, Reborrow, ReborrowMut};
use faer::{Accum, MatMut, Par};
use rayon::prelude::*;

use super::pattern::Pattern;
use super::substitution::{Substitution, Value};

/// The factorization plan of one [`Substitution`] plan's structure and one matrix
/// pattern.
#[derive(Clone, Debug)]
pub struct Multifrontal {
    /// Children of every supernode (in the substitution's node order), ascending:
    /// `children[child_ptr[s]..child_ptr[s + 1]]`.
    child_ptr: Vec<usize>,
    children: Vec<u32>,
    /// Parallel to the substitution's `rows`: where each row below a supernode's
    /// diagonal block lies in its parent's front (`0..f` of the parent).
    rel: Vec<u32>,
    /// Per supernode, `A`'s entries in its columns: (offset in the front's first `k`
    /// columns, `row + col·f`; index into the pattern's values).
    asm_ptr: Vec<usize>,
    asm: Vec<[u32; 2]>,
    /// The most columns of a supernode.
    max_size: usize,
    /// The supernodes in the order of their blocks in the factor's values.
    by_val: Vec<u32>,
    /// The parent of every supernode (`u32::MAX`: a root).
    parent: Vec<u32>,
    /// Per part, the most values its stack of update matrices holds.
    arena_peak: Vec<usize>,
    /// The parts in the order they are spawned ([`spawn_order`]).
    part_order: Vec<u32>,
}

/// The factorization met a pivot that is not positive (or not finite): `A` is not
/// numerically positive definite.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NotPositiveDefinite;

impl Multifrontal {
    /// The plan for factorizing matrices on `pattern` (full, both triangles) into
    /// `sub`'s structure; `None` if a front would exceed `u32` offsets or the
    /// structure is not an elimination tree's (then faer's factorization is used).
    pub fn new(sub: &Substitution, pattern: &Pattern) -> Option<Multifrontal> {
        let n = sub.fwd.len();
        let ns = sub.nodes.len();
        if pattern.n() != n {
            return None;
        }
        let mut owner = vec![u32::MAX; n];
        for (s, nd) in sub.nodes.iter().enumerate() {
            let f = nd.size + nd.rows.len();
            if f.checked_mul(f).is_none_or(|ff| ff > u32::MAX as usize) {
                return None;
            }
            owner[nd.start..nd.start + nd.size].fill(s as u32);
        }
        let rows_of = |s: usize| &sub.rows[sub.nodes[s].rows.clone()];
        let mut parent = vec![usize::MAX; ns];
        let mut rel = vec![0u32; sub.rows.len()];
        for s in 0..ns {
            let rows = rows_of(s);
            let Some(&first) = rows.first() else { continue };
            let p = owner[first as usize] as usize;
            if p <= s || p >= ns {
                return None;
            }
            parent[s] = p;
            // Both row lists ascend: one merge walk places the child's rows.
            let pn = &sub.nodes[p];
            let prows = rows_of(p);
            let mut at = 0;
            for (i, &r) in rows.iter().enumerate() {
                let ru = r as usize;
                rel[sub.nodes[s].rows.start + i] = if ru < pn.start + pn.size {
                    ru.checked_sub(pn.start)? as u32
                } else {
                    while at < prows.len() && prows[at] < r {
                        at += 1;
                    }
                    if prows.get(at) != Some(&r) {
                        return None;
                    }
                    (pn.size + at) as u32
                };
            }
        }
        let mut count = vec![0usize; ns + 1];
        for &p in &parent {
            if p != usize::MAX {
                count[p + 1] += 1;
            }
        }
        for s in 0..ns {
            count[s + 1] += count[s];
        }
        let child_ptr = count.clone();
        let mut children = vec![0u32; child_ptr[ns]];
        for (s, &p) in parent.iter().enumerate() {
            if p != usize::MAX {
                children[count[p]] = s as u32;
                count[p] += 1;
            }
        }
        // `A`'s lower triangle (in the relabelled order) by supernode, column by
        // column. Entry (i, j), i ≥ j, is read from the pattern's row `fwd[j]` (the
        // values are exactly symmetric, `SparseSym`): a column's entries are then
        // adjacent in `a`, one or two cache lines instead of one per entry.
        let mut inv = vec![0u32; n];
        for (new, &old) in sub.fwd.iter().enumerate() {
            inv[old as usize] = new as u32;
        }
        if pattern.cols.len() >= u32::MAX as usize {
            return None;
        }
        // (i, index into `a`) of column j's lower entries, at `lower[col_ptr[j]..]`:
        // counted, then scattered from the pattern's rows in their own order (a gather
        // through `fwd` is a chain of dependent cache misses per column: venus 8.5 →
        // ≈ 2 ms on one thread).
        let row = |v: usize| pattern.row_ptr[v]..pattern.row_ptr[v + 1];
        let mut col_ptr = vec![0usize; n + 1];
        for v in 0..n {
            let j = inv[v];
            col_ptr[j as usize + 1] =
                pattern.cols[row(v)].iter().filter(|&&c| inv[c as usize] >= j).count();
        }
        for j in 0..n {
            col_ptr[j + 1] += col_ptr[j];
        }
        let mut lower = vec![[0u32; 2]; col_ptr[n]];
        for v in 0..n {
            let j = inv[v];
            let mut at = col_ptr[j as usize];
            for k in row(v) {
                let i = inv[pattern.cols[k] as usize];
                if i >= j {
                    lower[at] = [i, k as u32];
                    at += 1;
                }
            }
        }
        let (col_ptr, lower) = (&col_ptr, &lower);
        let column =
            |j: usize| lower[col_ptr[j]..col_ptr[j + 1]].iter().map(|&[i, k]| (i, k));
        // Each supernode's entries are its columns' (`asm_ptr`, in node order); chunks
        // of supernodes fill their parts of `asm` in parallel, each row of a
        // supernode's front found through a position map of its rows (kept per task,
        // reset after use).
        let mut asm_ptr = Vec::with_capacity(ns + 1);
        asm_ptr.push(0usize);
        for nd in &sub.nodes {
            let cols = col_ptr[nd.start + nd.size] - col_ptr[nd.start];
            asm_ptr.push(asm_ptr[asm_ptr.len() - 1] + cols);
        }
        let mut asm = vec![[0u32; 2]; asm_ptr[ns]];
        let mut chunks = Vec::with_capacity(ns.div_ceil(ASM_CHUNK));
        let mut rest = &mut asm[..];
        for c in 0..ns.div_ceil(ASM_CHUNK) {
            let nodes = c * ASM_CHUNK..((c + 1) * ASM_CHUNK).min(ns);
            let (out, tail) =
                rest.split_at_mut(asm_ptr[nodes.end] - asm_ptr[nodes.start]);
            chunks.push((nodes, out));
            rest = tail;
        }
        let placed = chunks.into_par_iter().map_init(
            || vec![u32::MAX; n],
            |pos, (nodes, out)| {
                let mut at = 0;
                let mut ok = true;
                for s in nodes {
                    let nd = &sub.nodes[s];
                    let (k, end) = (nd.size, nd.start + nd.size);
                    let f = k + nd.rows.len();
                    let rows = rows_of(s);
                    for (i, &r) in rows.iter().enumerate() {
                        pos[r as usize] = (k + i) as u32;
                    }
                    for j in nd.start..end {
                        let base = (j - nd.start) * f;
                        for (i, idx) in column(j) {
                            let i = i as usize;
                            let row = match i < end {
                                true => (i - nd.start) as u32,
                                false => pos[i],
                            };
                            ok &= row != u32::MAX;
                            out[at] = [(base as u32).wrapping_add(row), idx];
                            at += 1;
                        }
                    }
                    for &r in rows {
                        pos[r as usize] = u32::MAX;
                    }
                }
                ok
            },
        );
        if !placed.all(|ok| ok) {
            return None;
        }
        // The order `factorize` relies on, checked once: within a part, the children
        // of each supernode are the last finished subtrees (postorder) and the part
        // ends with its root; a supernode of the top has only top children and part
        // roots, and every supernode is in exactly one part or the top.
        // With it, the most update values a part's stack holds at once (fused: with
        // the right-hand sides' rows), so that its arena is allocated once.
        let update_len = |s: usize| {
            let m = sub.nodes[s].rows.len();
            m * (m + 1) / 2 + 3 * m
        };
        let mut place = vec![0u8; ns];
        let mut finished = Vec::new();
        let mut arena_peak = Vec::with_capacity(sub.parts.len());
        for part in &sub.parts {
            finished.clear();
            let (mut held, mut peak) = (0usize, 0usize);
            for s in part.nodes.clone() {
                let kids = &children[child_ptr[s]..child_ptr[s + 1]];
                let from = finished.len().checked_sub(kids.len())?;
                if finished[from..] != *kids || place[s] != 0 {
                    return None;
                }
                let below: usize = kids.iter().map(|&c| update_len(c as usize)).sum();
                peak = peak.max(held.max(held - below + update_len(s)));
                held = held - below + update_len(s);
                finished.truncate(from);
                finished.push(s as u32);
                place[s] = 1;
            }
            arena_peak.push(peak);
            if finished.len() != 1 || finished[0] as usize + 1 != part.nodes.end {
                return None;
            }
            place[part.nodes.end - 1] = 2;
        }
        for &s in &sub.top {
            let kids = &children[child_ptr[s]..child_ptr[s + 1]];
            if place[s] != 0 || kids.iter().any(|&c| place[c as usize] < 2) {
                return None;
            }
            place[s] = 3;
        }
        if place.contains(&0) {
            return None;
        }
        let max_size = sub.nodes.iter().map(|nd| nd.size).max().unwrap_or(0);
        let part_order = spawn_order(sub, &parent);
        let parent = parent.iter().map(|&p| p.try_into().unwrap_or(u32::MAX)).collect();
        let mut by_val: Vec<u32> = (0..ns as u32).collect();
        by_val.sort_unstable_by_key(|&s| sub.nodes[s as usize].val);
        // The blocks must not overlap (`factorize` carves them apart).
        let mut end = 0;
        for &s in &by_val {
            let nd = &sub.nodes[s as usize];
            if nd.val < end {
                return None;
            }
            end = nd.val + nd.size * (nd.size + nd.rows.len());
        }
        if end > sub.len_val {
            return None;
        }
        Some(Multifrontal {
            part_order,
            child_ptr,
            children,
            rel,
            asm_ptr,
            asm,
            max_size,
            by_val,
            parent,
            arena_peak,
        })
    }

    /// Factorizes `A` (`a`: values on the plan's pattern, exactly symmetric — each
    /// entry of the lower triangle is read from its column's row) into `out` (faer's
    /// supernodal layout, `sub`'s `len_val` entries, in the precision of `T`; the
    /// arithmetic is double precision).
    pub fn factorize<T: Value>(
        &self,
        sub: &Substitution,
        a: &[f64],
        out: &mut [T],
    ) -> Result<(), NotPositiveDefinite> {
        self.factorize_forward(sub, a, out, &mut [])
    }

    /// [`Multifrontal::factorize`], and with it the forward substitution `x ← L⁻¹x`
    /// of the three right-hand sides `x` (`#V×3` in the factor's row order,
    /// [`Substitution::permute`]; empty: none), each front's rows solved while the
    /// front is in cache and their updates handed up with its update matrix. The
    /// backward substitution ([`Substitution::backward_unpermute`]) finishes the
    /// solve.
    pub fn factorize_forward<T: Value>(
        &self,
        sub: &Substitution,
        a: &[f64],
        out: &mut [T],
        x: &mut [[f64; 3]],
    ) -> Result<(), NotPositiveDefinite> {
        assert_eq!(out.len(), sub.len_val);
        let fused = !x.is_empty();
        assert!(!fused || x.len() == sub.fwd.len());
        let ns = sub.nodes.len();
        // Every supernode's block of `out`, carved in value order.
        let mut blocks: Vec<Option<&mut [T]>> = (0..ns).map(|_| None).collect();
        let mut rest = out;
        let mut at = 0usize;
        for &s in &self.by_val {
            let s = s as usize;
            let nd = &sub.nodes[s];
            let len = nd.size * (nd.size + nd.rows.len());
            let (_, tail) = std::mem::take(&mut rest).split_at_mut(nd.val - at);
            let (mine, tail) = tail.split_at_mut(len);
            blocks[s] = Some(mine);
            rest = tail;
            at = nd.val + len;
        }
        // The right-hand sides' rows: each part's columns, each top supernode's.
        let mut part_x: Vec<&mut [[f64; 3]]> = Vec::with_capacity(sub.parts.len());
        let mut top_x: Vec<Option<&mut [[f64; 3]]>> = (0..ns).map(|_| None).collect();
        if fused {
            let mut ranges: Vec<(usize, usize, Option<usize>)> = sub
                .parts
                .iter()
                .enumerate()
                .map(|(p, part)| (part.cols.start, part.cols.len(), Some(p)))
                .chain(
                    sub.top
                        .iter()
                        .map(|&t| (sub.nodes[t].start, sub.nodes[t].size, None)),
                )
                .collect();
            ranges.sort_unstable();
            let mut by_part: Vec<Option<&mut [[f64; 3]]>> =
                (0..sub.parts.len()).map(|_| None).collect();
            let mut top_ranges = sub.top.clone();
            top_ranges.sort_unstable_by_key(|&t| sub.nodes[t].start);
            let mut tops = top_ranges.into_iter();
            let (mut rest, mut at) = (x, 0usize);
            for (start, len, part) in ranges {
                let (_, tail) = std::mem::take(&mut rest).split_at_mut(start - at);
                let (mine, tail) = tail.split_at_mut(len);
                match part {
                    Some(p) => by_part[p] = Some(mine),
                    None => {
                        top_x[tops.next().expect("one per top supernode")] = Some(mine)
                    }
                }
                rest = tail;
                at = start + len;
            }
            part_x.extend(by_part.into_iter().map(|x| x.expect("one per part")));
        } else {
            part_x.extend(sub.parts.iter().map(|_| <&mut [[f64; 3]]>::default()));
        }
        // The parts' blocks, each part's in node order.
        let mut part_blocks: Vec<Vec<&mut [T]>> = Vec::with_capacity(sub.parts.len());
        for part in &sub.parts {
            part_blocks.push(
                part.nodes.clone().map(|s| blocks[s].take().expect("carved")).collect(),
            );
        }
        // The top's blocks and right-hand-side rows, each taken by its supernode's task.
        let slots: Vec<Mutex<Option<Written<'_, T>>>> = (0..ns)
            .map(|s| {
                Mutex::new(blocks[s].take().map(|block| Written {
                    block,
                    own: top_x[s].take().unwrap_or_default(),
                }))
            })
            .collect();
        // `A`'s entries in the order the fronts read them, gathered in one parallel
        // pass of independent loads (inside the fronts each was a cache miss between
        // arithmetic: the pattern's rows are in the mesh's order, the fronts in the
        // elimination order).
        let mut gathered = vec![0.0; self.asm.len()];
        gathered.par_chunks_mut(GATHER).zip(self.asm.par_chunks(GATHER)).for_each(
            |(g, asm)| {
                for (g, &[_, idx]) in g.iter_mut().zip(asm) {
                    *g = a[idx as usize];
                }
            },
        );
        let dag = Dag {
            sub,
            a: &gathered,
            fused,
            slots,
            updates: (0..ns).map(|_| Mutex::new(None)).collect(),
            waiting: (0..ns)
                .map(|s| AtomicUsize::new(self.child_ptr[s + 1] - self.child_ptr[s]))
                .collect(),
            failed: AtomicBool::new(false),
        };
        // Every part is a task; a supernode of the top becomes one when the last of
        // its children is done, so the top's fronts start while other parts still
        // run (rather than after all of them).
        let mut tasks: Vec<_> = part_blocks.into_iter().zip(part_x).map(Some).collect();
        rayon::scope(|sc| {
            for &p in &self.part_order {
                let p = p as usize;
                let (blocks, xl) = tasks[p].take().expect("each part spawned once");
                let dag = &dag;
                let part = &sub.parts[p];
                sc.spawn(move |sc| match self.factor_part(dag, p, blocks, xl) {
                    Ok(update) => self.finish(dag, sc, part.nodes.end - 1, update),
                    Err(NotPositiveDefinite) => dag.failed.store(true, Relaxed),
                });
            }
            for &s in &sub.top {
                if self.child_ptr[s + 1] == self.child_ptr[s] {
                    let dag = &dag;
                    sc.spawn(move |sc| self.factor_top(dag, sc, s));
                }
            }
        });
        match dag.failed.load(Relaxed) {
            true => Err(NotPositiveDefinite),
            false => Ok(()),
        }
    }

    /// Factorizes the supernodes of part `p` in order (postorder: each supernode's
    /// children left their update matrices on top of the stack); returns the update
    /// matrix of its root.
    fn factor_part<T: Value>(
        &self,
        dag: &Dag<'_, T>,
        p: usize,
        mut blocks: Vec<&mut [T]>,
        xl: &mut [[f64; 3]],
    ) -> Result<Vec<f64>, NotPositiveDefinite> {
        let (sub, fused) = (dag.sub, dag.fused);
        let part = &sub.parts[p];
        // The finished subtrees' update matrices, innermost last: (node, offset into
        // `arena`).
        let mut stack: Vec<(usize, usize)> = Vec::new();
        let mut arena = Vec::with_capacity(self.arena_peak[p]);
        let mut work = self.workspace();
        for (s, block) in part.nodes.clone().zip(blocks.iter_mut()) {
            let nc = self.child_ptr[s + 1] - self.child_ptr[s];
            let from = stack.len() - nc;
            let kids = stack[from..].iter().enumerate().map(|(i, &(c, at))| {
                let end = stack.get(from + i + 1).map_or(arena.len(), |x| x.1);
                (c, &arena[at..end])
            });
            let nd = &sub.nodes[s];
            let own = match fused {
                true => {
                    let lo = nd.start - part.cols.start;
                    &mut xl[lo..lo + nd.size]
                }
                false => &mut [],
            };
            self.factor_node(sub, s, dag.a, Written { block, own }, &mut work, kids)?;
            let at = stack.get(from).map_or(arena.len(), |x| x.1);
            stack.truncate(from);
            arena.truncate(at);
            stack.push((s, at));
            push_update(&mut arena, &work, nd.size, nd.rows.len(), fused);
        }
        debug_assert_eq!(stack.len(), 1);
        Ok(arena)
    }

    /// Hands the `update` matrix of supernode `s` to its parent, and starts the
    /// parent's task if `s` was the last of its children.
    fn finish<'s, T: Value>(
        &'s self,
        dag: &'s Dag<'_, T>,
        sc: &rayon::Scope<'s>,
        s: usize,
        update: Vec<f64>,
    ) {
        let p = self.parent[s];
        if p == u32::MAX {
            return;
        }
        *dag.updates[s].lock().unwrap_or_else(|e| e.into_inner()) = Some(update);
        let p = p as usize;
        if dag.waiting[p].fetch_sub(1, AcqRel) == 1 {
            sc.spawn(move |sc| self.factor_top(dag, sc, p));
        }
    }

    /// The task of supernode `s` of the top: its children are done.
    fn factor_top<'s, T: Value>(
        &'s self,
        dag: &'s Dag<'_, T>,
        sc: &rayon::Scope<'s>,
        s: usize,
    ) {
        if dag.failed.load(Relaxed) {
            return;
        }
        let take = |c: u32| {
            let u =
                dag.updates[c as usize].lock().unwrap_or_else(|e| e.into_inner()).take();
            (c as usize, u.expect("children come first"))
        };
        // In the children's order, whichever finished first: the sums do not depend
        // on the schedule.
        let updates: ChildUpdates = self.children
            [self.child_ptr[s]..self.child_ptr[s + 1]]
            .iter()
            .map(|&c| take(c))
            .collect();
        let out = dag.slots[s].lock().unwrap_or_else(|e| e.into_inner()).take();
        let out = out.expect("carved, and taken once");
        let mut work = self.workspace();
        let kids = updates.iter().map(|(c, u)| (*c, &u[..]));
        if self.factor_node(dag.sub, s, dag.a, out, &mut work, kids).is_err() {
            dag.failed.store(true, Relaxed);
            return;
        }
        drop(updates);
        let nd = &dag.sub.nodes[s];
        let m = nd.rows.len();
        // Sized at once (growing it copied the top's widest updates: 0.4 % of a
        // factorization).
        let mut update =
            Vec::with_capacity(m * (m + 1) / 2 + if dag.fused { 3 * m } else { 0 });
        push_update(&mut update, &work, nd.size, nd.rows.len(), dag.fused);
        self.finish(dag, sc, s, update);
    }

    /// A workspace for the fronts, with scratch for the dense Cholesky factorization
    /// of the widest supernode.
    fn workspace(&self) -> Workspace {
        let req =
            cholesky_in_place_scratch::<f64>(self.max_size, Par::Seq, Default::default());
        Workspace {
            front: Vec::new(),
            tail: (0, 0, 0),
            rhs: Vec::new(),
            scratch: MemBuffer::new(req),
        }
    }

    /// Assembles and partially factorizes the front of supernode `s` into `front`
    /// (its `block` of the factor is written; its update matrix stays in the trailing
    /// block) from `a` (`A`'s entries in the order of `asm`) and its children's
    /// packed `updates` (child, values).
    fn factor_node<'u, T: Value>(
        &self,
        sub: &Substitution,
        s: usize,
        a: &[f64],
        out: Written<'_, T>,
        work: &mut Workspace,
        updates: impl Iterator<Item = (usize, &'u [f64])>,
    ) -> Result<(), NotPositiveDefinite> {
        let Written { block, own } = out;
        let Workspace { front: buf, tail: tail_at, rhs, scratch } = work;
        let nd = &sub.nodes[s];
        let (k, m) = (nd.size, nd.rows.len());
        let f = k + m;
        let fused = !own.is_empty();
        rhs.clear();
        if fused {
            rhs.resize(3 * f, 0.0);
            for (i, x) in own.iter().enumerate() {
                for c in 0..3 {
                    rhs[c * f + i] = x[c];
                }
            }
        }
        let wide = k * m * m + k * k * k / 3 >= WIDE;
        // The first k columns are assembled and factorized in the factor's own block
        // when it is double precision (no copy afterwards), the trailing block beside
        // them; a wide front (panels across both) and a single-precision factor use
        // one contiguous front.
        let (mut front, inplace) = match T::as_f64_mut(block) {
            Some(block) if !wide => {
                if buf.len() < m * m {
                    buf.resize(m * m, 0.0);
                }
                let front =
                    Front { head: block, tail: &mut buf[..m * m], f, k, ts: m, off: k };
                (front, true)
            }
            _ => {
                if buf.len() < f * f {
                    buf.resize(f * f, 0.0);
                }
                (Front::contiguous(buf, f, k), false)
            }
        };
        // In place, the head whole (the factor's block has zeros above its
        // diagonal); else, as of the trailing block, only the lower triangle is read
        // and written.
        match inplace {
            true => front.head.fill(0.0),
            false => (0..k).for_each(|c| front.head[c * f + c..(c + 1) * f].fill(0.0)),
        }
        for c in 0..m {
            front.tail_col(k + c).fill(0.0);
        }
        let r = self.asm_ptr[s]..self.asm_ptr[s + 1];
        for (&[offset, _], &v) in self.asm[r.clone()].iter().zip(&a[r]) {
            front.head[offset as usize] += v;
        }
        for (c, upd) in updates {
            let rel = &self.rel[sub.nodes[c].rows.clone()];
            let mut at = 0;
            for (jj, &cj) in rel.iter().enumerate() {
                let col = &upd[at..at + rel.len() - jj];
                at += rel.len() - jj;
                let cj = cj as usize;
                if cj < k {
                    let dst = &mut front.head[cj * f..(cj + 1) * f];
                    for (&ri, &v) in rel[jj..].iter().zip(col) {
                        dst[ri as usize] += v;
                    }
                } else {
                    // Rows of the trailing block from `off` on; all of them lie at
                    // or below the diagonal, `cj ≥ k`.
                    let (ts, off) = (front.ts, front.off);
                    let dst = &mut front.tail[(cj - k) * ts..];
                    for (&ri, &v) in rel[jj..].iter().zip(col) {
                        dst[ri as usize - off] += v;
                    }
                }
            }
            if fused {
                // The child's updates of the right-hand sides follow its matrix.
                for (c, v) in upd[at..].chunks_exact(rel.len().max(1)).enumerate() {
                    let r = &mut rhs[c * f..(c + 1) * f];
                    for (&ri, &v) in rel.iter().zip(v) {
                        r[ri as usize] += v;
                    }
                }
            }
        }
        match wide {
            false => partial_cholesky(&mut front, scratch)?,
            true => partial_cholesky_as(&mut buf[..f * f], f, k, scratch, true)?,
        }
        if inplace {
            if let (true, Some(head)) = (fused, T::as_f64_mut(block)) {
                forward_own(head, rhs, own, f, k);
            }
        } else {
            let head = &buf[..k * f];
            if fused {
                forward_own(head, rhs, own, f, k);
            }
            for (j, col) in block.chunks_exact_mut(f).enumerate() {
                col[..j].fill(T::put(0.0));
                for (o, &v) in col[j..].iter_mut().zip(&head[j * f + j..(j + 1) * f]) {
                    *o = T::put(v);
                }
            }
        }
        *tail_at = match inplace {
            true => (0, m, k),
            false => (k * f, f, 0),
        };
        Ok(())
    }
}

/// `y = L₁₁⁻¹ b₁` for the front's right-hand sides `rhs` (`3×f`, one component after
/// the other) with its factorized `head` (`f×k`), column by column, subtracting
/// `L₂₁·y` from the rows below (the parent's and further ancestors', handed up);
/// `own` receives the solved rows.
fn forward_own(head: &[f64], rhs: &mut [f64], own: &mut [[f64; 3]], f: usize, k: usize) {
    let (r0, rest) = rhs.split_at_mut(f);
    let (r1, r2) = rest.split_at_mut(f);
    for j in 0..k {
        let col = &head[j * f..(j + 1) * f];
        let y = [r0[j] / col[j], r1[j] / col[j], r2[j] / col[j]];
        (r0[j], r1[j], r2[j]) = (y[0], y[1], y[2]);
        // The three components in one pass over the column.
        let below = j + 1..f;
        let rows = r0[below.clone()]
            .iter_mut()
            .zip(&mut r1[below.clone()])
            .zip(&mut r2[below.clone()]);
        for (((a, b), c), &l) in rows.zip(&col[below]) {
            *a -= l * y[0];
            *b -= l * y[1];
            *c -= l * y[2];
        }
    }
    for (i, x) in own.iter_mut().enumerate() {
        for c in 0..3 {
            x[c] = rhs[c * f + i];
        }
    }
}

/// A front of order `f` whose first `k` columns are factorized, in two pieces: the
/// first `k` columns `head` (`f×k`, column-major) and the trailing columns `tail`,
/// column `c ≥ k` at `tail[(c − k)·ts..]` holding the front's rows from `off` on
/// (row `r` at `(c − k)·ts + r − off`). Either both are one contiguous front
/// (`ts = f`, `off = 0`), or `head` is the factor's own block and `tail` a separate
/// `m×m` trailing block (`ts = m = f − k`, `off = k`).
struct Front<'a> {
    head: &'a mut [f64],
    tail: &'a mut [f64],
    f: usize,
    k: usize,
    ts: usize,
    off: usize,
}

impl<'a> Front<'a> {
    /// The `f×f` column-major `front` as one piece.
    fn contiguous(front: &'a mut [f64], f: usize, k: usize) -> Front<'a> {
        let (head, tail) = front[..f * f].split_at_mut(k * f);
        Front { head, tail, f, k, ts: f, off: 0 }
    }

    /// The lower part (rows `c..f`) of trailing column `c ≥ k`.
    fn tail_col(&mut self, c: usize) -> &mut [f64] {
        let base = (c - self.k) * self.ts;
        &mut self.tail[base + c - self.off..base + self.f - self.off]
    }
}

/// What a supernode writes: its `block` of the factor and, when the forward
/// substitution is fused, its `own` rows of the right-hand sides (else empty).
struct Written<'a, T> {
    block: &'a mut [T],
    own: &'a mut [[f64; 3]],
}

/// What the tasks of one factorization share.
struct Dag<'a, T> {
    sub: &'a Substitution,
    /// `A`'s entries in the order of `asm`.
    a: &'a [f64],
    fused: bool,
    /// Per supernode of the top, what it writes (taken by its task).
    slots: Vec<Mutex<Option<Written<'a, T>>>>,
    /// Per supernode, its update matrix until its parent takes it.
    updates: Vec<Mutex<Option<Vec<f64>>>>,
    /// Per supernode, how many of its children are not done.
    waiting: Vec<AtomicUsize>,
    /// Set by a task that met a pivot that is not positive.
    failed: AtomicBool,
}

/// One task's buffers: the current front (`f×f`, column-major) and the dense
/// factorization's scratch.
struct Workspace {
    front: Vec<f64>,
    /// Where the last front's trailing block lies in `front`: (start, column
    /// stride, first row), as [`Front`]'s `tail`, `ts`, `off`.
    tail: (usize, usize, usize),
    /// The front's rows of the right-hand sides when fused: `3×f`, one component
    /// after the other (the column solves run down contiguous rows).
    rhs: Vec<f64>,
    scratch: MemBuffer,
}

/// The order in which the parts are spawned: by their level (their own cost plus that
/// of the supernodes above them up to the root, the longest path of work a part
/// starts; Adam, Chandy and Dickson 1974), highest first for every thread. A thread
/// runs its own spawns last-in first-out and others steal them first-in first-out,
/// so the levels in descending order `d₀ ≥ d₁ ≥ …` are spawned as `d₀ d₂ d₄ … d₅ d₃ d₁`.
/// In the order of the plan, venus's largest part started last, with the other core
/// idle for its path to the root (3 ms of a 15 ms factorization).
fn spawn_order(sub: &Substitution, parent: &[usize]) -> Vec<u32> {
    let level = part_levels(sub, parent);
    let mut by_level: Vec<u32> = (0..sub.parts.len() as u32).collect();
    by_level.sort_by(|&a, &b| {
        level[b as usize].total_cmp(&level[a as usize]).then(a.cmp(&b))
    });
    let even = by_level.iter().step_by(2);
    let odd = by_level.iter().skip(1).step_by(2).rev();
    even.chain(odd).copied().collect()
}

/// Every part's level ([`spawn_order`]), supernode `s`'s parent `parent[s]` (a root's
/// is out of range). A supernode's cost: the multiply-adds of its partial
/// factorization (`k³/3 + k²m + km²`) plus its front's assembly (`(k + m)²`: zeroing
/// and adding the children's updates, memory traffic).
fn part_levels(sub: &Substitution, parent: &[usize]) -> Vec<f64> {
    let cost = |s: usize| {
        let nd = &sub.nodes[s];
        let (k, m) = (nd.size as f64, nd.rows.len() as f64);
        k * m * m + k * k * m + k * k * k / 3.0 + (k + m) * (k + m)
    };
    sub.parts
        .iter()
        .map(|part| {
            let own: f64 = part.nodes.clone().map(cost).sum();
            let mut above = 0.0;
            let mut s = parent[part.nodes.end - 1];
            while s < sub.nodes.len() {
                above += cost(s);
                s = parent[s];
            }
            own + above
        })
        .collect()
}

/// The update matrices of a supernode's children: (child, packed values).
type ChildUpdates = Vec<(usize, Vec<f64>)>;

/// Appends the update matrix left in `work`'s front (order `k + m`, `k` columns
/// factorized) to `out`: its lower triangle, packed by columns (`m(m+1)/2` values),
/// then, if `fused`, the right-hand sides' updates of its `m` rows (`3m` values, one
/// component after the other).
fn push_update(out: &mut Vec<f64>, work: &Workspace, k: usize, m: usize, fused: bool) {
    let f = k + m;
    let (at, ts, off) = work.tail;
    for c in k..f {
        let base = at + (c - k) * ts;
        out.extend_from_slice(&work.front[base + c - off..base + f - off]);
    }
    if fused {
        for c in 0..3 {
            out.extend_from_slice(&work.rhs[c * f + k..(c + 1) * f]);
        }
    }
}

/// From this many multiply-adds (`k·m² + k³/3`) on, a front is factorized in panels of
/// [`PANEL`] columns whose triangular solves and trailing updates run as two tasks
/// each: the wide fronts are the top separators, which run after the parts with few
/// tasks beside them (venus: the root alone is 541 columns, 53 M of 292 M).
const WIDE: usize = 4_000_000;
/// Supernodes per task of the plan's assembly map.
const ASM_CHUNK: usize = 512;
/// Entries of `A` per task of the gather before a factorization.
const GATHER: usize = 16_384;
/// Columns per panel of a wide front.
const PANEL: usize = 64;
/// Below this many multiply-adds a front is factorized by [`small_cholesky`]
/// instead of faer's three kernel calls, whose dispatch dominates on the small
/// fronts that most supernodes have (venus: 12926 supernodes for 50 k columns).
/// Measured on venus (one factorization with the fused forward substitution,
/// medians of 30 alternating in one process): 21.2 → 18.7 ms on two threads, 38.1 →
/// 33.3 ms on one; limits of 3000, 30 000 and 100 000 gave 19.0, 18.8 and 19.8 ms.
const SMALL: usize = 10_000;

/// Factorizes the first `k` columns of `front` (below [`WIDE`] multiply-adds) in
/// place, leaving the Schur complement `F₂₂ − L₂₁L₂₁ᵀ` in its trailing block: below
/// [`SMALL`] column by column ([`small_cholesky`]), else with faer's dense kernels
/// (runtime-dispatched SIMD): the Cholesky factorization of `F₁₁`, the triangular
/// solve `L₂₁ = F₂₁L₁₁⁻ᵀ` and the lower-triangular product. Which way a front goes
/// depends on its shape only, so the bits do not depend on the thread count.
/// `stack`: scratch of [`cholesky_in_place_scratch`] for `k`.
fn partial_cholesky(
    front: &mut Front<'_>,
    stack: &mut MemBuffer,
) -> Result<(), NotPositiveDefinite> {
    let (f, k) = (front.f, front.k);
    let m = f - k;
    if k * m * m + k * k * k / 3 < SMALL {
        return small_cholesky(front);
    }
    kernel_cholesky(front, stack)
}

/// [`partial_cholesky`] with faer's three kernels whatever the front's size.
fn kernel_cholesky(
    front: &mut Front<'_>,
    stack: &mut MemBuffer,
) -> Result<(), NotPositiveDefinite> {
    let (f, k) = (front.f, front.k);
    let m = f - k;
    let head = MatMut::from_column_major_slice_mut(&mut *front.head, f, k);
    let (f11, f21) = head.split_at_row_mut(k);
    let f11 = factor_diagonal(f11, stack)?;
    if m > 0 {
        kernel_trailing(front.tail, front.ts, front.off, k, m, f11, f21);
    }
    // faer's kernel may leave values above the diagonal; the factor's block has
    // zeros there.
    for j in 1..k {
        front.head[j * f..j * f + j].fill(0.0);
    }
    Ok(())
}

/// `L₂₁ = F₂₁L₁₁⁻ᵀ` and `F₂₂ −= L₂₁L₂₁ᵀ` (lower triangle) with faer's kernels, `F₂₂`
/// the `m×m` block at `tail[k − off..]` with column stride `ts` ([`Front`]).
fn kernel_trailing(
    tail: &mut [f64],
    ts: usize,
    off: usize,
    k: usize,
    m: usize,
    f11: faer::MatRef<'_, f64>,
    mut f21: MatMut<'_, f64>,
) {
    solve_lower_triangular_in_place(f11, f21.rb_mut().transpose_mut(), Par::Seq);
    let f22 =
        MatMut::from_column_major_slice_with_stride_mut(&mut tail[k - off..], m, m, ts);
    triangular::matmul(
        f22,
        BlockStructure::TriangularLower,
        Accum::Add,
        f21.rb(),
        BlockStructure::Rectangular,
        f21.rb().transpose(),
        BlockStructure::Rectangular,
        -1.0,
        Par::Seq,
    );
}

/// The right-looking column-by-column factorization of a front of `f` rows whose
/// first `k` columns are factorized: `L[j][j] = √F[j][j]`, the column below it scaled
/// by `1/L[j][j]`, then every later column `c` of the lower triangle updated by
/// `F[c..][c] −= L[c..][j]·L[c][j]` (contiguous, vectorized). Errs on a pivot that is
/// not positive and finite.
///
/// The later columns of the first `k` are updated column by column as they are
/// reached; the trailing `(f−k)×(f−k)` block once, after the `k` columns, four rows
/// at a time held in registers across the `k` products ([`trailing_small`]): each
/// entry's products are subtracted in the same order `j = 0..k`, so the bits are
/// those of the column-by-column order, with a `k`-th of its loads and stores of the
/// block.
fn small_cholesky(front: &mut Front<'_>) -> Result<(), NotPositiveDefinite> {
    let (f, k) = (front.f, front.k);
    for j in 0..k {
        let (done, rest) = front.head.split_at_mut((j + 1) * f);
        let col = &mut done[j * f..];
        let d = col[j];
        if !(d > 0.0 && d.is_finite()) {
            return Err(NotPositiveDefinite);
        }
        let d = d.sqrt();
        col[j] = d;
        let inv = 1.0 / d;
        for x in &mut col[j + 1..] {
            *x *= inv;
        }
        let col = &col[..];
        for c in j + 1..k {
            let l = col[c];
            let dst = &mut rest[(c - j - 1) * f + c..(c - j) * f];
            for (y, &x) in dst.iter_mut().zip(&col[c..]) {
                *y -= x * l;
            }
        }
    }
    trailing_small(front);
    Ok(())
}

/// `T −= L₂₁L₂₁ᵀ` on the lower triangle of a small front's trailing block from its
/// factorized first `k` columns: per entry, `t −= L[r][j]·L[c][j]` for `j = 0..k` in
/// order, two columns and four rows at a time in registers.
fn trailing_small(front: &mut Front<'_>) {
    let (f, k) = (front.f, front.k);
    let (ts, off) = (front.ts, front.off);
    let panel = &*front.head;
    let mut c = k;
    // Two columns at a time: rows below both share the loads of L[r][j].
    while c + 1 < f {
        let base = (c - k) * ts;
        let (left, right) = front.tail.split_at_mut(base + ts);
        let d0 = &mut left[base + c - off..base + f - off];
        let d1 = &mut right[c + 1 - off..f - off];
        // Row c of column c alone.
        let mut acc = d0[0];
        for j in 0..k {
            acc -= panel[j * f + c] * panel[j * f + c];
        }
        d0[0] = acc;
        let (d0, d1) = (&mut d0[1..], &mut d1[..]);
        let rows = d1.len();
        let mut i = 0;
        while i + 4 <= rows {
            let r = c + 1 + i;
            let mut a0 = [d0[i], d0[i + 1], d0[i + 2], d0[i + 3]];
            let mut a1 = [d1[i], d1[i + 1], d1[i + 2], d1[i + 3]];
            for j in 0..k {
                let col = &panel[j * f..(j + 1) * f];
                let (l0, l1) = (col[c], col[c + 1]);
                let x = &col[r..r + 4];
                for t in 0..4 {
                    a0[t] -= x[t] * l0;
                    a1[t] -= x[t] * l1;
                }
            }
            d0[i..i + 4].copy_from_slice(&a0);
            d1[i..i + 4].copy_from_slice(&a1);
            i += 4;
        }
        while i < rows {
            let r = c + 1 + i;
            let (mut a0, mut a1) = (d0[i], d1[i]);
            for j in 0..k {
                let col = &panel[j * f..(j + 1) * f];
                a0 -= col[r] * col[c];
                a1 -= col[r] * col[c + 1];
            }
            d0[i] = a0;
            d1[i] = a1;
            i += 1;
        }
        c += 2;
    }
    if c < f {
        // The last column: its diagonal entry only.
        let base = (c - k) * ts;
        let d = &mut front.tail[base + c - off];
        let mut acc = *d;
        for j in 0..k {
            acc -= panel[j * f + c] * panel[j * f + c];
        }
        *d = acc;
    }
}

/// Factorizes the first `k` columns of the `f×f` column-major lower-triangular
/// `front` in place with faer's kernels ([`kernel_cholesky`]), or if `wide` in panels
/// of [`PANEL`] columns whose triangular solves and trailing updates run as two tasks
/// each.
fn partial_cholesky_as(
    front: &mut [f64],
    f: usize,
    k: usize,
    stack: &mut MemBuffer,
    wide: bool,
) -> Result<(), NotPositiveDefinite> {
    if !wide {
        return kernel_cholesky(&mut Front::contiguous(front, f, k), stack);
    }
    let mut front = MatMut::from_column_major_slice_mut(front, f, f);
    let mut j0 = 0;
    while j0 < k {
        let b = PANEL.min(k - j0);
        let r0 = j0 + b;
        let (left, right) = front.rb_mut().split_at_col_mut(r0);
        let (_, panel) = left.split_at_col_mut(j0);
        let (_, panel) = panel.split_at_row_mut(j0);
        let (d, p) = panel.split_at_row_mut(b);
        let d = factor_diagonal(d, stack)?;
        let t = f - r0;
        let (_, trail) = right.split_at_row_mut(r0);
        trailing_update(d, p, trail, t);
        j0 = r0;
    }
    Ok(())
}

/// `d = L Lᵀ` in place (lower triangle); `L`, or why not.
fn factor_diagonal<'a>(
    mut d: MatMut<'a, f64>,
    stack: &mut MemBuffer,
) -> Result<faer::MatRef<'a, f64>, NotPositiveDefinite> {
    cholesky_in_place(
        d.rb_mut(),
        Default::default(),
        Par::Seq,
        MemStack::new(stack),
        Default::default(),
    )
    .map_err(|_| NotPositiveDefinite)?;
    if !(0..d.nrows()).all(|j| d[(j, j)].is_finite()) {
        return Err(NotPositiveDefinite);
    }
    Ok(d.into_const())
}

/// One panel of a wide front: `P ← P L⁻ᵀ` for the panel's rows below its diagonal
/// block `l` (`p`, `t×b`), then `T −= P Pᵀ` on the lower triangle of the trailing
/// `t×t` block `trail`, each as two tasks (the columns of `Pᵀ` in halves; `T` cut
/// at column `c ≈ t(1 − 1/√2)`, where the two sides hold equal shares of the lower
/// triangle).
fn trailing_update(
    l: faer::MatRef<'_, f64>,
    p: MatMut<'_, f64>,
    trail: MatMut<'_, f64>,
    t: usize,
) {
    if t == 0 {
        return;
    }
    let mut p = p;
    let (pt1, pt2) = p.rb_mut().transpose_mut().split_at_col_mut(t / 2);
    rayon::join(
        || solve_lower_triangular_in_place(l, pt1, Par::Seq),
        || solve_lower_triangular_in_place(l, pt2, Par::Seq),
    );
    let p = p.into_const();
    let c = ((t as f64) * (1.0 - std::f64::consts::FRAC_1_SQRT_2)) as usize;
    let (tl, tr) = trail.split_at_col_mut(c);
    let (tl_top, tl_bot) = tl.split_at_row_mut(c);
    let (_, tr_bot) = tr.split_at_row_mut(c);
    let (p_top, p_bot) = p.split_at_row(c);
    rayon::join(
        || {
            triangular::matmul(
                tl_top,
                BlockStructure::TriangularLower,
                Accum::Add,
                p_top,
                BlockStructure::Rectangular,
                p_top.transpose(),
                BlockStructure::Rectangular,
                -1.0,
                Par::Seq,
            );
            faer::linalg::matmul::matmul(
                tl_bot,
                Accum::Add,
                p_bot,
                p_top.transpose(),
                -1.0,
                Par::Seq,
            );
        },
        || {
            triangular::matmul(
                tr_bot,
                BlockStructure::TriangularLower,
                Accum::Add,
                p_bot,
                BlockStructure::Rectangular,
                p_bot.transpose(),
                BlockStructure::Rectangular,
                -1.0,
                Par::Seq,
            )
        },
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flow::families;
    use crate::flow::substitution::tests::{
        factor, faer_solve, max_rel, rhs, solver_meshes, Factored,
    };

    /// The factor solves `A` as faer's does, in both precisions and orderings, on
    /// every flow family; the parallel paths (parts, top supernodes side by side) run.
    #[test]
    fn multifrontal_matches_faers_factor() {
        let (mut cut, mut waves) = (false, false);
        for (name, m) in &solver_meshes() {
            for nd in [false, true] {
                let Factored { pattern, a, symbolic, f64s, n, .. } = factor(m, nd);
                let sub = Substitution::new(&symbolic).expect("supernodal");
                let mf = Multifrontal::new(&sub, &pattern).expect("a plan");
                cut |= sub.parts() > 1;
                // Two supernodes of the top that can run side by side: neither is
                // the other's ancestor (two with only parts below them).
                let starts = |s: &usize| {
                    mf.children[mf.child_ptr[*s]..mf.child_ptr[*s + 1]]
                        .iter()
                        .all(|&c| !sub.top.contains(&(c as usize)))
                };
                waves |= sub.top.iter().filter(|s| starts(s)).count() > 1;
                let r = rhs(n);
                let want = faer_solve(&symbolic, &f64s, &r);
                let mut own = vec![0.0f64; symbolic.len_val()];
                mf.factorize(&sub, &a, &mut own).unwrap();
                let (mut z, mut x) = (vec![[0.0; 3]; n], Vec::new());
                sub.solve(&own, &r, &mut z, &mut x);
                let e = max_rel(&z, &want);
                assert!(e < 1e-12, "{name} nd={nd}: {e:e}");
                // The forward substitution fused into the factorization: the same
                // factor, bit for bit, and the same solution.
                let mut fused = vec![0.0f64; symbolic.len_val()];
                sub.permute(&r, &mut x);
                mf.factorize_forward(&sub, &a, &mut fused, &mut x).unwrap();
                assert!(fused.iter().zip(&own).all(|(p, q)| p.to_bits() == q.to_bits()));
                sub.backward_unpermute(&fused, &mut x, &mut z);
                let e = max_rel(&z, &want);
                assert!(e < 1e-12, "{name} nd={nd} fused: {e:e}");
                let mut own32 = vec![0.0f32; symbolic.len_val()];
                mf.factorize(&sub, &a, &mut own32).unwrap();
                sub.solve(&own32, &r, &mut z, &mut x);
                let e = max_rel(&z, &want);
                assert!(e < 1e-4, "{name} nd={nd} f32: {e:e}");
            }
        }
        assert!(cut && waves, "the parallel paths are untested: {cut} {waves}");
    }

    /// Every part is spawned once, and both ends of the spawn order (where the
    /// spawning thread and a thief start) hold the two highest levels, the rest
    /// descending towards the middle from either end.
    #[test]
    fn parts_are_spawned_by_level_from_both_ends() {
        let mut seen = false;
        for (name, m) in &solver_meshes() {
            let Factored { pattern, symbolic, .. } = factor(m, true);
            let sub = Substitution::new(&symbolic).expect("supernodal");
            let mf = Multifrontal::new(&sub, &pattern).expect("a plan");
            let np = sub.parts.len();
            let mut sorted = mf.part_order.clone();
            sorted.sort_unstable();
            assert!(sorted.iter().copied().eq(0..np as u32), "{name}");
            let parent: Vec<usize> = mf.parent.iter().map(|&p| p as usize).collect();
            let levels = part_levels(&sub, &parent);
            let level = |p: u32| levels[p as usize];
            // From the front (thieves) and from the back (the spawning thread), each
            // sequence of levels descends, and the two first are the two highest.
            let order = &mf.part_order;
            let half = order.len().div_ceil(2);
            let front: Vec<f64> = order[..half].iter().map(|&p| level(p)).collect();
            let back: Vec<f64> = order[half..].iter().rev().map(|&p| level(p)).collect();
            assert!(front.windows(2).all(|w| w[0] >= w[1]), "{name}");
            assert!(back.windows(2).all(|w| w[0] >= w[1]), "{name}");
            let max = order.iter().map(|&p| level(p)).fold(0.0, f64::max);
            assert_eq!(front[0], max, "{name}");
            if np > 2 {
                seen = true;
                let second = order
                    .iter()
                    .map(|&p| level(p))
                    .filter(|&l| l < max)
                    .fold(0.0, f64::max);
                assert!(back[0] >= second, "{name}");
            }
        }
        assert!(seen, "no plan with more than two parts");
    }

    /// The fronts are fixed by the structure, so one thread and four give the same
    /// bits, factor and fused forward substitution.
    #[test]
    fn multifrontal_is_the_same_for_any_thread_count() {
        let Factored { pattern, a, symbolic, .. } = factor(&families::icosphere(5), true);
        let sub = Substitution::new(&symbolic).unwrap();
        let mf = Multifrontal::new(&sub, &pattern).unwrap();
        let mut r = Vec::new();
        sub.permute(&rhs(sub.fwd.len()), &mut r);
        let run = |threads: usize| {
            let pool =
                rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let mut out = vec![0.0f64; symbolic.len_val()];
            let mut x = r.clone();
            pool.install(|| mf.factorize_forward(&sub, &a, &mut out, &mut x)).unwrap();
            (out, x)
        };
        let (one, x_one) = run(1);
        for t in [2, 4] {
            let (out, x) = run(t);
            assert!(out.iter().zip(&one).all(|(p, q)| p.to_bits() == q.to_bits()));
            assert!(x
                .iter()
                .flatten()
                .zip(x_one.iter().flatten())
                .all(|(p, q)| p.to_bits() == q.to_bits()));
        }
    }

    /// `A = B Bᵀ + f·I` of order `f` (B fixed pseudo-random), lower triangle,
    /// column-major: a dense front that is safely positive definite.
    fn spd_front(f: usize) -> Vec<f64> {
        let b: Vec<f64> =
            (0..f * f).map(|i| ((i * 7919 % 1013) as f64) / 1013.0 - 0.5).collect();
        let mut a = vec![0.0; f * f];
        for j in 0..f {
            for i in j..f {
                let dot: f64 = (0..f).map(|p| b[i + p * f] * b[j + p * f]).sum();
                a[i + j * f] = dot + if i == j { f as f64 } else { 0.0 };
            }
        }
        a
    }

    /// The lower triangles of two factorized fronts agree to `tol` × their largest
    /// entry.
    fn assert_fronts_agree(x: &[f64], y: &[f64], f: usize, k: usize, tol: f64) {
        let scale = x.iter().fold(0.0f64, |s, v| s.max(v.abs()));
        for j in 0..f {
            for i in j..f {
                let (p, q) = (x[i + j * f], y[i + j * f]);
                assert!((p - q).abs() <= tol * scale, "f={f} k={k} ({i},{j}): {p} {q}");
            }
        }
    }

    /// A wide front factorized panel by panel (two tasks per step) equals the front
    /// factorized at once, factor and Schur complement, to rounding.
    #[test]
    fn wide_fronts_factor_as_narrow_ones() {
        for (f, k) in [(300, 200), (250, 250), (200, 70), (130, 129)] {
            let a = spd_front(f);
            let mut stack = MemBuffer::new(cholesky_in_place_scratch::<f64>(
                k,
                Par::Seq,
                Default::default(),
            ));
            let (mut narrow, mut wide) = (a.clone(), a.clone());
            partial_cholesky_as(&mut narrow, f, k, &mut stack, false).unwrap();
            partial_cholesky_as(&mut wide, f, k, &mut stack, true).unwrap();
            assert_fronts_agree(&narrow, &wide, f, k, 1e-12);
            assert!(partial_cholesky_as(
                &mut a.iter().map(|v| -v).collect::<Vec<_>>(),
                f,
                k,
                &mut stack,
                true
            )
            .is_err());
        }
    }

    /// Small fronts, factorized column by column, agree with faer's kernels on
    /// every shape (including `k = f` and one column), and a pivot that is not
    /// positive and finite is refused.
    #[test]
    fn small_fronts_factor_as_faers_kernels() {
        for (f, k) in [(1, 1), (2, 1), (7, 3), (12, 12), (30, 4), (40, 1), (25, 24)] {
            let a = spd_front(f);
            let m = f - k;
            assert!(
                k * m * m + k * k * k / 3 < SMALL,
                "f={f} k={k} takes the small path"
            );
            let mut stack = MemBuffer::new(cholesky_in_place_scratch::<f64>(
                k,
                Par::Seq,
                Default::default(),
            ));
            let (mut faer, mut small) = (a.clone(), a.clone());
            partial_cholesky_as(&mut faer, f, k, &mut stack, false).unwrap();
            partial_cholesky(&mut Front::contiguous(&mut small, f, k), &mut stack)
                .unwrap();
            assert_fronts_agree(&faer, &small, f, k, 1e-13);
            for bad in [-1.0, 0.0, f64::NAN, f64::INFINITY] {
                let mut c = a.clone();
                c[(k - 1) * f + k - 1] = bad;
                let mut c = Front::contiguous(&mut c, f, k);
                assert!(partial_cholesky(&mut c, &mut stack).is_err(), "{bad}");
            }
        }
    }

    /// The trailing block updated four rows at a time in registers has the bits of
    /// the plain column-by-column order (every later column updated by each column
    /// as it is factorized), on shapes with and without a remainder of rows.
    #[test]
    fn small_fronts_have_the_bits_of_the_column_by_column_order() {
        for (f, k) in [(2, 1), (7, 1), (7, 3), (9, 2), (16, 4), (23, 5), (40, 1)] {
            let a = spd_front(f);
            let mut want = a.clone();
            for j in 0..k {
                let d = want[j * f + j].sqrt();
                want[j * f + j] = d;
                let inv = 1.0 / d;
                for r in j + 1..f {
                    want[j * f + r] *= inv;
                }
                for c in j + 1..f {
                    for r in c..f {
                        want[c * f + r] -= want[j * f + r] * want[j * f + c];
                    }
                }
            }
            let mut got = a.clone();
            small_cholesky(&mut Front::contiguous(&mut got, f, k)).unwrap();
            for c in 0..f {
                for r in c..f {
                    let (g, w) = (got[c * f + r], want[c * f + r]);
                    assert_eq!(g.to_bits(), w.to_bits(), "f={f} k={k} ({r}, {c})");
                }
            }
        }
    }

    /// A double-precision factor is assembled and factorized in its own blocks, a
    /// single-precision one in a contiguous front then rounded: the arithmetic is the
    /// same, so the single-precision factor is the double one rounded, bit for bit.
    #[test]
    fn in_place_fronts_compute_what_contiguous_ones_do() {
        for (name, m) in &solver_meshes() {
            let Factored { pattern, a, symbolic, .. } = factor(m, false);
            let sub = Substitution::new(&symbolic).expect("supernodal");
            let mf = Multifrontal::new(&sub, &pattern).expect("a plan");
            let mut f64s = vec![0.0f64; symbolic.len_val()];
            let mut f32s = vec![0.0f32; symbolic.len_val()];
            mf.factorize(&sub, &a, &mut f64s).unwrap();
            mf.factorize(&sub, &a, &mut f32s).unwrap();
            for (i, (&d, &s)) in f64s.iter().zip(&f32s).enumerate() {
                assert_eq!((d as f32).to_bits(), s.to_bits(), "{name} entry {i}");
            }
        }
    }

    /// A matrix that is not positive definite is refused, never factored into NaNs.
    #[test]
    fn an_indefinite_matrix_is_refused() {
        let Factored { pattern, mut a, symbolic, .. } =
            factor(&families::icosphere(3), false);
        let sub = Substitution::new(&symbolic).unwrap();
        let mf = Multifrontal::new(&sub, &pattern).unwrap();
        let mut out = vec![0.0f64; symbolic.len_val()];
        assert!(mf.factorize(&sub, &a, &mut out).is_ok());
        for bad in [-1.0, f64::NAN, f64::INFINITY] {
            let d = pattern.diag[pattern.n() / 2];
            let keep = a[d];
            a[d] = bad;
            assert_eq!(mf.factorize(&sub, &a, &mut out), Err(NotPositiveDefinite));
            a[d] = keep;
        }
    }
}

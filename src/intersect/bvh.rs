//! A linear BVH over the faces of one mesh, built from Morton codes, with a parallel
//! dual-tree self traversal and a refit for meshes whose positions change.
//!
//! Faces are sorted by the 30-bit Morton code of their box centres and the sorted run is
//! split recursively where the highest differing code bit changes (Lauterbach et al.,
//! "Fast BVH construction on GPUs", Eurographics 2009; Karras, "Maximizing parallelism
//! in the construction of BVHs, octrees, and k-d trees", HPG 2012). Every leaf holds one
//! face, so a subtree over `n` faces has exactly `2n − 1` nodes: the depth-first layout
//! of both halves is known before they are built, and they are built in parallel
//! straight into their final place. DESIGN.md names this Morton BVH as meshfix's broad
//! phase: parry3d-f64's `Bvh` (a dev-dependency, kept for the comparison) spends more on
//! its binned SAH build alone than this whole build plus traversal on the shared meshes;
//! BENCHMARKS.md has the side-by-side numbers (`cargo bench --bench intersect`).
//!
//! Boxes are f64, so the broad phase is conservative at every scale (f32 boxes of a
//! mesh near 1e-300 would all collapse into one: quadratic work). The tree's shape is
//! fixed at build time; [`Bvh::refit`] recomputes the boxes for new positions of the
//! same faces, which is what the flow needs after each step.
//!
//! The tree knows boxes and faces only. What a caller wants per node (the patch
//! certificates' orientation masks, say) it describes as a [`NodeFold`]: a value per
//! leaf and a merge, folded bottom-up in the same pass as the boxes
//! ([`Bvh::with_fold`], [`Bvh::refit_with`]) into an array the caller owns, indexed by
//! node id. It offers its results back through [`Bvh::mark_subtrees`] and [`Skip`]:
//! the BVH serves any query over the faces of a mesh, certificates or not.

use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use crate::deadline::{Deadline, TimedOut};
use crate::mesh::TriMesh;

pub use crate::geometry::Aabb;

/// A node: a leaf holding face `index` (`leaf`), or internal with children `self + 1`
/// and `index`.
#[derive(Clone, Copy, Debug)]
struct Node {
    aabb: Aabb,
    index: u32,
    leaf: bool,
}

const PLACEHOLDER: Node = Node { aabb: Aabb::EMPTY, index: 0, leaf: true };

/// The BVH of a mesh's faces.
#[derive(Clone, Debug)]
pub struct Bvh {
    /// `2F − 1` nodes in depth-first preorder; node 0 is the root.
    nodes: Vec<Node>,
    /// The face of each leaf, in depth-first (Morton) order: the leaves below any node
    /// are a contiguous run of it.
    order: Vec<u32>,
    /// Per node, when recorded ([`Bvh::record_shared_vertices`]; else empty): up to two
    /// vertices that every face below has (`u32::MAX` for none; none for leaves).
    shared: Vec<[u32; 2]>,
}

/// What the traversals may leave out without calling the pair test.
#[derive(Clone, Copy, Default)]
pub struct Skip<'a> {
    /// One flag per node, or empty: the subtree's own pairs are known not to intersect
    /// ([`Bvh::mark_subtrees`]).
    pub subtrees: &'a [bool],
    /// Whether vertex `v` is certified: no two faces around it intersect (a star
    /// certificate). Subtrees whose faces all have such a vertex are neither searched
    /// nor crossed with each other: a fan of thousands of slivers, whose boxes all
    /// overlap, costs no pairs. Used only with [`Bvh::record_shared_vertices`].
    pub certified_vertex: Option<&'a (dyn Fn(u32) -> bool + Sync)>,
}

/// A value per node, computed bottom-up together with the boxes ([`Bvh::with_fold`],
/// [`Bvh::refit_with`]): `leaf` at the leaf of each face, `merge` at internal nodes.
/// Folding in the box pass costs no extra walk over the tree, and the leaf sees the
/// triangle the box is made from. `()` folds nothing ([`Bvh::new`], [`Bvh::refit`]).
pub trait NodeFold: Sync {
    /// The value kept per node.
    type Value: Copy + Default + Send + Sync;
    /// The value at the leaf of face `face`, whose corners are `triangle`.
    fn leaf(&self, face: u32, triangle: &[[f64; 3]; 3]) -> Self::Value;
    /// The value at an internal node, from its children's.
    fn merge(&self, left: Self::Value, right: Self::Value) -> Self::Value;
}

impl NodeFold for () {
    type Value = ();
    #[inline]
    fn leaf(&self, _: u32, _: &[[f64; 3]; 3]) {}
    #[inline]
    fn merge(&self, _: (), _: ()) {}
}

/// Spreads the low 10 bits of `x` to every third bit (a 30-bit Morton code).
#[inline]
fn spread(mut x: u32) -> u32 {
    x &= 0x3ff;
    x = (x | x << 16) & 0x030000ff;
    x = (x | x << 8) & 0x0300f00f;
    x = (x | x << 4) & 0x030c30c3;
    x = (x | x << 2) & 0x09249249;
    x
}

/// Subtrees over more faces than this are built (and refitted) in parallel.
const PARALLEL_BUILD: usize = 4096;

impl Bvh {
    /// Builds the tree over the faces of `mesh` (which may be empty).
    pub fn new(mesh: &TriMesh) -> Bvh {
        Bvh::with_fold(mesh, &()).0
    }

    /// Builds the tree over the faces of `mesh` (which may be empty) and `fold`'s value
    /// at every node, indexed by node id (one per node: [`Bvh::node_count`]).
    pub fn with_fold<F: NodeFold>(mesh: &TriMesh, fold: &F) -> (Bvh, Vec<F::Value>) {
        let nf = mesh.faces.len();
        if nf == 0 {
            let bvh = Bvh { nodes: Vec::new(), order: Vec::new(), shared: Vec::new() };
            return (bvh, Vec::new());
        }
        let bounds = mesh
            .positions
            .par_iter()
            .fold(
                || Aabb::EMPTY,
                |mut b, p| {
                    b.grow(p);
                    b
                },
            )
            .reduce(|| Aabb::EMPTY, |a, b| a.merge(&b));
        // Quantize box centres to 10 bits per axis over the mesh's bounding box. A key
        // packs the code above the face id, so one u64 sort orders by code with ties
        // broken by face id (deterministic).
        let scale: [f64; 3] = std::array::from_fn(|k| {
            let extent = bounds.max[k] - bounds.min[k];
            if extent > 0.0 && extent.is_finite() {
                1023.0 / extent
            } else {
                0.0
            }
        });
        let mut keys: Vec<u64> = (0..nf)
            .into_par_iter()
            .map(|f| {
                let b = Aabb::of_triangle(&mesh.triangle(f));
                let mut code = 0;
                for k in 0..3 {
                    let c = 0.5 * b.min[k] + 0.5 * b.max[k];
                    let q = ((c - bounds.min[k]) * scale[k]).clamp(0.0, 1023.0);
                    code |= spread(q as u32) << k;
                }
                (code as u64) << 32 | f as u64
            })
            .collect();
        radix_sort_codes(&mut keys);
        // Filled in parallel: the first touch of 2F − 1 fresh nodes (page faults) is a
        // large part of the build, and a sequential `vec!` would pay it on one core.
        let mut nodes: Vec<Node> =
            (0..2 * nf - 1).into_par_iter().map(|_| PLACEHOLDER).collect();
        let mut values = vec![F::Value::default(); 2 * nf - 1];
        let (order, _) = rayon::join(
            || keys.par_iter().map(|&k| k as u32).collect(),
            || build(mesh, fold, &keys, &mut nodes, &mut values, 0),
        );
        (Bvh { nodes, order, shared: Vec::new() }, values)
    }

    /// Records, for every internal node, the vertices that all faces below have, so
    /// that traversals given [`Skip::certified_vertex`] can leave out subtrees around a certified
    /// vertex. Topology only (kept by [`Bvh::refit`]); worth it for meshes with vertices
    /// of high valence, whose faces' boxes all overlap (a fan of slivers): elsewhere
    /// the pair test's own shared-vertex check is as good.
    pub fn record_shared_vertices(&mut self, mesh: &TriMesh) {
        if self.nodes.is_empty() {
            return;
        }
        let mut shared = vec![[NO_VERTEX; 2]; self.nodes.len()];
        shared_vertices(mesh, &self.nodes, &mut shared, 0);
        self.shared = shared;
    }

    /// The face of every leaf in depth-first order (the leaves of a subtree are a
    /// contiguous run: see [`Bvh::mark_subtrees`]).
    pub fn leaf_order(&self) -> &[u32] {
        &self.order
    }

    /// Calls `visit(f)` for every face `f` whose box overlaps the closed box `query`
    /// (touching counts), in depth-first order: the candidates of a point, segment or
    /// ray query, which the caller then decides exactly.
    pub fn for_each_overlapping(&self, query: &Aabb, mut visit: impl FnMut(u32)) {
        if self.nodes.is_empty() {
            return;
        }
        let mut stack = vec![0usize];
        while let Some(id) = stack.pop() {
            let n = self.nodes[id];
            if !n.aabb.overlaps(query) {
                continue;
            }
            if n.leaf {
                visit(n.index);
            } else {
                stack.push(n.index as usize);
                stack.push(id + 1);
            }
        }
    }

    /// Number of nodes (`2F − 1`, or 0 for no faces): the length of the flags
    /// [`Bvh::mark_subtrees`] returns.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Visits subtrees top-down and flags those that `accept(id, lo, n)` accepts,
    /// where `id` is the subtree's root node and its leaves are
    /// `leaf_order()[lo .. lo + n]`. Below an accepted node nothing is
    /// visited; subtrees of fewer than `min_leaves` leaves are never offered. Returns one
    /// flag per node, for the `skip` argument of the traversals.
    pub fn mark_subtrees<A>(&self, min_leaves: usize, accept: A) -> Vec<bool>
    where
        A: Fn(usize, usize, usize) -> bool + Sync,
    {
        let mut flags = vec![false; self.nodes.len()];
        if self.nodes.is_empty() {
            return flags;
        }
        let ids = self.mark(0, 0, self.order.len(), min_leaves.max(1), &accept);
        for id in ids {
            flags[id as usize] = true;
        }
        flags
    }

    fn mark<A>(&self, id: usize, lo: usize, n: usize, min: usize, accept: &A) -> Vec<u32>
    where
        A: Fn(usize, usize, usize) -> bool + Sync,
    {
        if n < min {
            return Vec::new();
        }
        let node = &self.nodes[id];
        if accept(id, lo, n) {
            return vec![id as u32];
        }
        if node.leaf {
            return Vec::new();
        }
        let right = node.index as usize;
        let nl = (right - id) / 2;
        if n > PARALLEL_BUILD {
            let (mut a, b) = rayon::join(
                || self.mark(id + 1, lo, nl, min, accept),
                || self.mark(right, lo + nl, n - nl, min, accept),
            );
            a.extend(b);
            a
        } else {
            let mut a = self.mark(id + 1, lo, nl, min, accept);
            a.extend(self.mark(right, lo + nl, n - nl, min, accept));
            a
        }
    }

    /// Recomputes every box from `mesh`'s current positions, keeping the tree's shape.
    /// `mesh` must have the faces the tree was built from.
    pub fn refit(&mut self, mesh: &TriMesh) {
        let mut none = vec![(); self.nodes.len()];
        self.refit_with(mesh, &(), &mut none);
    }

    /// [`Bvh::refit`], recomputing `fold`'s value at every node into `values` (one per
    /// node, indexed by node id, as [`Bvh::with_fold`] made them) in the same pass.
    ///
    /// # Panics
    ///
    /// When `values` does not have one entry per node.
    pub fn refit_with<F: NodeFold>(
        &mut self,
        mesh: &TriMesh,
        fold: &F,
        values: &mut [F::Value],
    ) {
        assert_eq!(values.len(), self.nodes.len(), "one value per node");
        if !self.nodes.is_empty() {
            refit(mesh, fold, &mut self.nodes, values, 0);
        }
    }

    /// Calls `test(f, g)` on every unordered pair of distinct faces whose boxes overlap,
    /// in parallel, and returns the pairs `[min, max]` for which it returned true,
    /// sorted. With `first_only`, stops as soon as one pair is found (and then returns
    /// just that one).
    ///
    /// Pairs that `skip` rules out are not visited.
    pub fn self_pairs<T>(
        &self,
        test: T,
        skip: Skip<'_>,
        first_only: bool,
        deadline: &Deadline,
    ) -> Result<Vec<[u32; 2]>, TimedOut>
    where
        T: Fn(u32, u32) -> bool + Sync,
    {
        if self.nodes.is_empty() {
            return Ok(Vec::new());
        }
        let limit = if first_only { 0 } else { u64::MAX };
        let ctx = Traversal::new(&self.nodes, &self.shared, skip, &test, limit, deadline);
        let ctx = Traversal { collect: true, ..ctx };
        let mut out = ctx.self_node(0, PARALLEL_DEPTH).pairs;
        if ctx.timed_out.load(Ordering::Relaxed) {
            return Err(TimedOut);
        }
        if first_only {
            out.truncate(1);
        }
        out.par_sort_unstable();
        Ok(out)
    }

    /// Like [`Bvh::self_pairs`] but stores no pair: counts the pairs for which `test`
    /// returns true, and among them those whose faces have different `groups` (one
    /// label per face: components, say; none counted without), and sets `marks[f]` for
    /// every face `f` in one. Memory stays O(F) however many pairs there are (a mesh of
    /// n coincident faces has n²/2).
    pub fn count_pairs<T>(
        &self,
        test: T,
        skip: Skip<'_>,
        marks: &[AtomicBool],
        groups: Option<&[u32]>,
        deadline: &Deadline,
    ) -> Result<PairCount, TimedOut>
    where
        T: Fn(u32, u32) -> bool + Sync,
    {
        if self.nodes.is_empty() {
            return Ok(PairCount::default());
        }
        let ctx =
            Traversal::new(&self.nodes, &self.shared, skip, &test, u64::MAX, deadline);
        let ctx = Traversal { marks: Some(marks), groups, ..ctx };
        let hits = ctx.self_node(0, PARALLEL_DEPTH);
        if ctx.timed_out.load(Ordering::Relaxed) {
            return Err(TimedOut);
        }
        Ok(PairCount { pairs: hits.count, across_groups: hits.across_groups })
    }

    /// [`Bvh::count_pairs`] without the marks, up to a bound: `None` once more than
    /// `limit` pairs intersect, and the traversal stops there. A mesh crushed into a
    /// blob has about n²/2 intersecting pairs (30 M for 7.7 k faces, issue 27): a
    /// caller that only needs to know whether the count is small (the flow's stall
    /// checkpoints) then pays for about `limit` exact tests, not n²/2. Which pairs
    /// are found first depends on the schedule, whether more than `limit` exist does
    /// not: the answer is deterministic.
    pub fn count_pairs_up_to<T>(
        &self,
        test: T,
        skip: Skip<'_>,
        groups: Option<&[u32]>,
        limit: u64,
        deadline: &Deadline,
    ) -> Result<Option<PairCount>, TimedOut>
    where
        T: Fn(u32, u32) -> bool + Sync,
    {
        if self.nodes.is_empty() {
            return Ok(Some(PairCount::default()));
        }
        let ctx = Traversal::new(&self.nodes, &self.shared, skip, &test, limit, deadline);
        let ctx = Traversal { groups, ..ctx };
        let hits = ctx.self_node(0, PARALLEL_DEPTH);
        if ctx.timed_out.load(Ordering::Relaxed) {
            return Err(TimedOut);
        }
        if ctx.found.load(Ordering::Relaxed) > limit {
            return Ok(None);
        }
        Ok(Some(PairCount { pairs: hits.count, across_groups: hits.across_groups }))
    }
}

/// What [`Bvh::count_pairs`] counted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PairCount {
    /// Pairs for which the test returned true.
    pub pairs: u64,
    /// Those of them whose faces have different group labels.
    pub across_groups: u64,
}

/// What one traversal task found: the pairs (when collecting) and their number.
#[derive(Default)]
struct Hits {
    pairs: Vec<[u32; 2]>,
    count: u64,
    across_groups: u64,
}

impl Hits {
    fn extend(&mut self, other: Hits) {
        self.pairs.extend(other.pairs);
        self.count += other.count;
        self.across_groups += other.across_groups;
    }
}

/// Sorts `keys` (`code << 32 | face`, 30-bit codes) by code, stably: three LSD passes
/// of 10 bits. The keys arrive in face order, so ties stay in face order and the result
/// equals a plain sort of the keys (deterministic). Cheaper than a parallel comparison
/// sort here and single-threaded, which leaves the other core to the vertex rings
/// built alongside ([`SelfIntersector::new`](super::SelfIntersector::new)).
fn radix_sort_codes(keys: &mut Vec<u64>) {
    const BITS: u32 = 10;
    const BUCKETS: usize = 1 << BITS;
    let mut counts = [[0u32; BUCKETS]; 3];
    for &k in keys.iter() {
        for (pass, c) in counts.iter_mut().enumerate() {
            c[((k >> (32 + BITS * pass as u32)) as usize) & (BUCKETS - 1)] += 1;
        }
    }
    let mut other = vec![0u64; keys.len()];
    for (pass, c) in counts.iter_mut().enumerate() {
        let mut sum = 0;
        for x in c.iter_mut() {
            (*x, sum) = (sum, sum + *x);
        }
        let shift = 32 + BITS * pass as u32;
        for &k in keys.iter() {
            let b = ((k >> shift) as usize) & (BUCKETS - 1);
            other[c[b] as usize] = k;
            c[b] += 1;
        }
        std::mem::swap(keys, &mut other);
    }
}

/// Builds the subtree over the sorted `keys` into `nodes` (exactly `2·keys.len() − 1`
/// of them, the subtree's root first; child indices are absolute, `base` being the
/// index of `nodes[0]`) and `fold`'s values into `values` (parallel to `nodes`), and
/// returns the subtree root's box and value.
fn build<F: NodeFold>(
    mesh: &TriMesh,
    fold: &F,
    keys: &[u64],
    nodes: &mut [Node],
    values: &mut [F::Value],
    base: u32,
) -> (Aabb, F::Value) {
    if keys.len() == 1 {
        let f = keys[0] as u32;
        let t = mesh.triangle(f as usize);
        let (aabb, value) = (Aabb::of_triangle(&t), fold.leaf(f, &t));
        nodes[0] = Node { aabb, index: f, leaf: true };
        values[0] = value;
        return (aabb, value);
    }
    let mid = split(keys);
    let (root, rest) = nodes.split_at_mut(1);
    let (left, right) = rest.split_at_mut(2 * mid - 1);
    let (root_value, rest_values) = values.split_at_mut(1);
    let (left_values, right_values) = rest_values.split_at_mut(2 * mid - 1);
    let right_base = base + 2 * mid as u32;
    let (a, b) = if keys.len() > PARALLEL_BUILD {
        rayon::join(
            || build(mesh, fold, &keys[..mid], left, left_values, base + 1),
            || build(mesh, fold, &keys[mid..], right, right_values, right_base),
        )
    } else {
        (
            build(mesh, fold, &keys[..mid], left, left_values, base + 1),
            build(mesh, fold, &keys[mid..], right, right_values, right_base),
        )
    };
    let (aabb, value) = (a.0.merge(&b.0), fold.merge(a.1, b.1));
    root[0] = Node { aabb, index: right_base, leaf: false };
    root_value[0] = value;
    (aabb, value)
}

/// Fills `shared` (parallel to `nodes`, the subtree at `nodes[0]`) with up to two
/// vertices common to all faces below each internal node, and returns the subtree's
/// common vertices (at most three: duplicate faces).
fn shared_vertices(
    mesh: &TriMesh,
    nodes: &[Node],
    shared: &mut [[u32; 2]],
    base: u32,
) -> [u32; 3] {
    let n = nodes[0];
    if n.leaf {
        shared[0] = [NO_VERTEX; 2];
        return mesh.faces[n.index as usize];
    }
    let split = (n.index - base) as usize;
    let (shared_root, rest) = shared.split_at_mut(1);
    let (left, right) = rest.split_at_mut(split - 1);
    let (nodes_left, nodes_right) = (&nodes[1..split], &nodes[split..]);
    let (a, b) = if nodes.len() > 2 * PARALLEL_BUILD {
        rayon::join(
            || shared_vertices(mesh, nodes_left, left, base + 1),
            || shared_vertices(mesh, nodes_right, right, n.index),
        )
    } else {
        (
            shared_vertices(mesh, nodes_left, left, base + 1),
            shared_vertices(mesh, nodes_right, right, n.index),
        )
    };
    let mut common = [NO_VERTEX; 3];
    let mut k = 0;
    for v in a {
        if v != NO_VERTEX && b.contains(&v) && !common[..k].contains(&v) {
            common[k] = v;
            k += 1;
        }
    }
    shared_root[0] = [common[0], common[1]];
    common
}

/// "No vertex" in [`Bvh`]'s shared-vertex lists.
const NO_VERTEX: u32 = u32::MAX;

/// Recomputes the boxes of the subtree whose root is `nodes[0]` (`2n − 1` nodes) and
/// `fold`'s values into `values` (parallel to `nodes`; `base` is the id of `nodes[0]`).
fn refit<F: NodeFold>(
    mesh: &TriMesh,
    fold: &F,
    nodes: &mut [Node],
    values: &mut [F::Value],
    base: u32,
) -> (Aabb, F::Value) {
    let n = nodes[0];
    if n.leaf {
        let t = mesh.triangle(n.index as usize);
        let (aabb, value) = (Aabb::of_triangle(&t), fold.leaf(n.index, &t));
        nodes[0].aabb = aabb;
        values[0] = value;
        return (aabb, value);
    }
    let split = (n.index - base) as usize;
    let (root, rest) = nodes.split_at_mut(1);
    let (left, right) = rest.split_at_mut(split - 1);
    let (root_value, rest_values) = values.split_at_mut(1);
    let (left_values, right_values) = rest_values.split_at_mut(split - 1);
    let (a, b) = if rest_len(left, right) > 2 * PARALLEL_BUILD {
        rayon::join(
            || refit(mesh, fold, left, left_values, base + 1),
            || refit(mesh, fold, right, right_values, n.index),
        )
    } else {
        (
            refit(mesh, fold, left, left_values, base + 1),
            refit(mesh, fold, right, right_values, n.index),
        )
    };
    let (aabb, value) = (a.0.merge(&b.0), fold.merge(a.1, b.1));
    root[0].aabb = aabb;
    root_value[0] = value;
    (aabb, value)
}

#[inline]
fn rest_len(a: &[Node], b: &[Node]) -> usize {
    a.len() + b.len()
}

/// Split point of sorted `keys` (≥ 2): where the highest bit that differs between the
/// first and last Morton code changes; the middle when all codes are equal (many faces
/// in one cell), which keeps the tree balanced there.
fn split(keys: &[u64]) -> usize {
    let code = |k: u64| (k >> 32) as u32;
    let (first, last) = (code(keys[0]), code(keys[keys.len() - 1]));
    if first == last {
        return keys.len() / 2;
    }
    let prefix = (first ^ last).leading_zeros();
    // The first key whose code has the differing bit set; both sides are non-empty.
    keys.partition_point(|&k| (first ^ code(k)).leading_zeros() > prefix)
}

/// Levels of the recursion that fork rayon tasks.
const PARALLEL_DEPTH: u32 = 8;
/// Leaf pairs visited between two deadline checks.
const DEADLINE_EVERY: u32 = 1 << 14;

struct Traversal<'a, T> {
    nodes: &'a [Node],
    shared: &'a [[u32; 2]],
    skip: Skip<'a>,
    test: &'a T,
    /// The traversal stops once more than this many pairs are found (`0`: at the
    /// first; `u64::MAX`: never).
    limit: u64,
    /// Whether to store the pairs found.
    collect: bool,
    /// Counting mode: mark the faces in a pair.
    marks: Option<&'a [AtomicBool]>,
    /// Counting mode: a label per face; pairs across labels are counted apart.
    groups: Option<&'a [u32]>,
    /// The pairs found so far, by all tasks (kept only under a `limit`).
    found: AtomicU64,
    deadline: &'a Deadline,
    timed_out: AtomicBool,
}

impl<'a, T: Fn(u32, u32) -> bool + Sync> Traversal<'a, T> {
    /// A traversal that counts, stores nothing and stops after `limit` pairs.
    fn new(
        nodes: &'a [Node],
        shared: &'a [[u32; 2]],
        skip: Skip<'a>,
        test: &'a T,
        limit: u64,
        deadline: &'a Deadline,
    ) -> Self {
        Traversal {
            nodes,
            shared,
            skip,
            test,
            limit,
            collect: false,
            marks: None,
            groups: None,
            found: AtomicU64::new(0),
            deadline,
            timed_out: AtomicBool::new(false),
        }
    }

    #[inline]
    fn stop(&self) -> bool {
        (self.limit != u64::MAX && self.found.load(Ordering::Relaxed) > self.limit)
            || self.timed_out.load(Ordering::Relaxed)
    }

    /// Polls the deadline (at the start of every sequential task: a traversal split
    /// into many tasks of fewer than [`DEADLINE_EVERY`] leaf pairs would otherwise
    /// never poll it) and records the time-out.
    #[inline]
    fn expired(&self) -> bool {
        if self.timed_out.load(Ordering::Relaxed) {
            return true;
        }
        let expired = self.deadline.expired();
        if expired {
            self.timed_out.store(true, Ordering::Relaxed);
        }
        expired
    }

    /// Whether node `id`'s own pairs are known not to intersect.
    #[inline]
    fn skipped(&self, id: usize) -> bool {
        self.skip.subtrees.get(id).copied().unwrap_or(false)
            || self.share_certified_vertex(id, id)
    }

    /// Whether every face below `a` and every face below `b` have a vertex in common
    /// whose star is certified: then no pair between them intersects.
    #[inline]
    fn share_certified_vertex(&self, a: usize, b: usize) -> bool {
        let Some(certified) = self.skip.certified_vertex else {
            return false;
        };
        let (Some(x), Some(y)) = (self.shared.get(a), self.shared.get(b)) else {
            return false;
        };
        x.iter().any(|&v| v != NO_VERTEX && (v == y[0] || v == y[1]) && certified(v))
    }

    /// Pairs within node `id`'s subtree.
    fn self_node(&self, id: usize, depth: u32) -> Hits {
        let n = self.nodes[id];
        if self.skipped(id) {
            return Hits::default();
        }
        if depth == 0 || n.leaf {
            let mut out = Hits::default();
            if self.expired() {
                return out;
            }
            let mut budget = DEADLINE_EVERY;
            self.self_seq(id, &mut out, &mut budget);
            return out;
        }
        let (l, r) = (id + 1, n.index as usize);
        let ((mut a, b), c) = rayon::join(
            || {
                rayon::join(
                    || self.self_node(l, depth - 1),
                    || self.self_node(r, depth - 1),
                )
            },
            || self.cross_par(l, r, depth - 1),
        );
        a.extend(b);
        a.extend(c);
        a
    }

    /// Pairs between the subtrees of nodes `a` and `b`, forking while `depth` lasts.
    fn cross_par(&self, a: usize, b: usize, depth: u32) -> Hits {
        let (na, nb) = (self.nodes[a], self.nodes[b]);
        if !na.aabb.overlaps(&nb.aabb) || self.share_certified_vertex(a, b) {
            return Hits::default();
        }
        if depth == 0 || (na.leaf && nb.leaf) {
            let mut out = Hits::default();
            if self.expired() {
                return out;
            }
            let mut budget = DEADLINE_EVERY;
            self.cross_seq(a, b, &mut out, &mut budget);
            return out;
        }
        let (x, y) = if self.descend_a(&na, &nb) {
            ((a + 1, b), (na.index as usize, b))
        } else {
            ((a, b + 1), (a, nb.index as usize))
        };
        let (mut p, q) = rayon::join(
            || self.cross_par(x.0, x.1, depth - 1),
            || self.cross_par(y.0, y.1, depth - 1),
        );
        p.extend(q);
        p
    }

    /// Whether to split `a` (rather than `b`) when crossing them: the larger box, so
    /// that both sides shrink evenly.
    #[inline]
    fn descend_a(&self, a: &Node, b: &Node) -> bool {
        if a.leaf || b.leaf {
            return b.leaf;
        }
        let size = |n: &Node| {
            (n.aabb.max[0] - n.aabb.min[0])
                + (n.aabb.max[1] - n.aabb.min[1])
                + (n.aabb.max[2] - n.aabb.min[2])
        };
        size(a) >= size(b)
    }

    fn self_seq(&self, id: usize, out: &mut Hits, budget: &mut u32) {
        let n = self.nodes[id];
        if n.leaf || self.skipped(id) || self.stop() {
            return;
        }
        let (l, r) = (id + 1, n.index as usize);
        self.self_seq(l, out, budget);
        self.self_seq(r, out, budget);
        if self.nodes[l].aabb.overlaps(&self.nodes[r].aabb) {
            self.cross_seq(l, r, out, budget);
        }
    }

    /// Pairs between the subtrees of `a` and `b`, whose boxes overlap. Children are
    /// tested before descending, so a pair that does not overlap costs no call.
    fn cross_seq(&self, a: usize, b: usize, out: &mut Hits, budget: &mut u32) {
        let (na, nb) = (&self.nodes[a], &self.nodes[b]);
        if na.leaf && nb.leaf {
            let (f, g) = (na.index, nb.index);
            if (self.test)(f, g) {
                if let Some(marks) = self.marks {
                    marks[f as usize].store(true, Ordering::Relaxed);
                    marks[g as usize].store(true, Ordering::Relaxed);
                }
                if self.collect {
                    out.pairs.push([f.min(g), f.max(g)]);
                }
                if let Some(groups) = self.groups {
                    out.across_groups +=
                        (groups[f as usize] != groups[g as usize]) as u64;
                }
                out.count += 1;
                if self.limit != u64::MAX {
                    self.found.fetch_add(1, Ordering::Relaxed);
                }
            }
            *budget -= 1;
            if *budget == 0 {
                *budget = DEADLINE_EVERY;
                if self.deadline.expired() {
                    self.timed_out.store(true, Ordering::Relaxed);
                }
            }
            return;
        }
        if self.stop() || self.share_certified_vertex(a, b) {
            return;
        }
        if self.descend_a(na, nb) {
            for c in [a + 1, na.index as usize] {
                if self.nodes[c].aabb.overlaps(&nb.aabb) {
                    self.cross_seq(c, b, out, budget);
                }
            }
        } else {
            for c in [b + 1, nb.index as usize] {
                if na.aabb.overlaps(&self.nodes[c].aabb) {
                    self.cross_seq(a, c, out, budget);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic soup of small random triangles in the unit cube.
    fn soup(n: usize, seed: u64) -> TriMesh {
        let mut s = seed;
        let mut next = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut positions = Vec::new();
        let mut faces = Vec::new();
        for f in 0..n as u32 {
            let c = [next(), next(), next()];
            for _ in 0..3 {
                positions.push([
                    c[0] + 0.05 * next(),
                    c[1] + 0.05 * next(),
                    c[2] + 0.05 * next(),
                ]);
            }
            faces.push([3 * f, 3 * f + 1, 3 * f + 2]);
        }
        TriMesh::new(positions, faces)
    }

    fn brute_force(mesh: &TriMesh) -> Vec<[u32; 2]> {
        let boxes: Vec<Aabb> =
            (0..mesh.faces.len()).map(|f| Aabb::of_triangle(&mesh.triangle(f))).collect();
        let mut out = Vec::new();
        for i in 0..boxes.len() {
            for j in i + 1..boxes.len() {
                if boxes[i].overlaps(&boxes[j]) {
                    out.push([i as u32, j as u32]);
                }
            }
        }
        out
    }

    #[test]
    fn finds_exactly_the_overlapping_boxes() {
        for (n, seed) in [(0, 1), (1, 1), (2, 3), (5, 4), (300, 7), (2000, 9)] {
            let mesh = soup(n, seed);
            let bvh = Bvh::new(&mesh);
            let got = bvh
                .self_pairs(|_, _| true, Skip::default(), false, &Deadline::none())
                .unwrap();
            assert_eq!(got, brute_force(&mesh), "n = {n}");
        }
    }

    #[test]
    fn refit_equals_rebuild() {
        let mut mesh = soup(1500, 11);
        let mut bvh = Bvh::new(&mesh);
        for p in &mut mesh.positions {
            p[0] = 0.7 * p[0] + 0.3 * p[1] * p[1];
            p[2] += 0.1 * p[0];
        }
        bvh.refit(&mesh);
        let got = bvh
            .self_pairs(|_, _| true, Skip::default(), false, &Deadline::none())
            .unwrap();
        assert_eq!(got, brute_force(&mesh));
    }

    /// Counts the faces whose first corner has x > 0.5 (position-dependent).
    struct RightOfHalf;

    impl NodeFold for RightOfHalf {
        type Value = u32;
        fn leaf(&self, _: u32, t: &[[f64; 3]; 3]) -> u32 {
            (t[0][0] > 0.5) as u32
        }
        fn merge(&self, a: u32, b: u32) -> u32 {
            a + b
        }
    }

    #[test]
    fn folds_follow_build_and_refit() {
        let mut mesh = soup(9000, 13);
        let count = |m: &TriMesh| {
            m.faces.iter().filter(|f| m.positions[f[0] as usize][0] > 0.5).count() as u32
        };
        let (mut bvh, mut values) = Bvh::with_fold(&mesh, &RightOfHalf);
        assert_eq!(values.len(), bvh.node_count());
        assert_eq!(values[0], count(&mesh));
        for p in &mut mesh.positions {
            p[0] = 1.0 - p[0] * p[0];
        }
        bvh.refit_with(&mesh, &RightOfHalf, &mut values);
        assert_eq!(values[0], count(&mesh));
        // Every internal node is the sum of its children.
        for (id, n) in bvh.nodes.iter().enumerate() {
            if !n.leaf {
                assert_eq!(values[id], values[id + 1] + values[n.index as usize]);
            }
        }
        let (_, none) = Bvh::with_fold(&TriMesh::default(), &RightOfHalf);
        assert!(none.is_empty());
    }

    #[test]
    fn first_only_stops_with_one_pair() {
        let mesh = soup(2000, 5);
        let bvh = Bvh::new(&mesh);
        let got = bvh
            .self_pairs(|_, _| true, Skip::default(), true, &Deadline::none())
            .unwrap();
        assert_eq!(got.len(), 1);
    }

    #[test]
    fn a_bounded_count_is_exact_below_its_bound_and_stops_above_it() {
        use std::sync::atomic::AtomicU64;
        let mesh = soup(2000, 5);
        let bvh = Bvh::new(&mesh);
        let all = brute_force(&mesh).len() as u64;
        let groups: Vec<u32> = (0..2000).map(|f| f % 3).collect();
        let across = brute_force(&mesh)
            .iter()
            .filter(|[f, g]| groups[*f as usize] != groups[*g as usize])
            .count() as u64;
        let none = Deadline::none();
        for limit in [all, all + 1, u64::MAX - 1] {
            let c = bvh
                .count_pairs_up_to(
                    |_, _| true,
                    Skip::default(),
                    Some(&groups),
                    limit,
                    &none,
                )
                .unwrap();
            assert_eq!(c, Some(PairCount { pairs: all, across_groups: across }));
        }
        // Over the bound: `None` after about `limit` tests, not all of them (every
        // box pair of a blob intersects: n²/2 tests).
        let blob = TriMesh::new(vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], {
            vec![[0, 1, 2]; 3000]
        });
        let bvh = Bvh::new(&blob);
        let tests = AtomicU64::new(0);
        let counting = |_: u32, _: u32| {
            tests.fetch_add(1, Ordering::Relaxed);
            true
        };
        for limit in [0, 1, 1000, 48_000] {
            tests.store(0, Ordering::Relaxed);
            let c = bvh.count_pairs_up_to(counting, Skip::default(), None, limit, &none);
            assert_eq!(c.unwrap(), None, "limit {limit}");
            let done = tests.load(Ordering::Relaxed);
            // Each parallel task stops at its next node once the bound is passed.
            assert!(done > limit && done <= limit + 4096, "limit {limit}: {done} tests");
        }
        assert!(all < 3000 * 2999 / 2);
    }

    #[test]
    fn radix_sort_equals_sort() {
        let mut s = 7u64;
        let mut keys: Vec<u64> = (0..50_000u64)
            .map(|f| {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                // Few distinct codes, so ties are common.
                ((s >> 40) % 5000 * 214_013 % (1 << 30)) << 32 | f
            })
            .collect();
        let mut want = keys.clone();
        want.sort_unstable();
        radix_sort_codes(&mut keys);
        assert_eq!(keys, want);
    }

    #[test]
    fn identical_boxes_do_not_degrade() {
        // Every face in one point: all codes equal, the split falls back to the middle.
        let mesh = TriMesh::new(vec![[0.5; 3]; 3], vec![[0, 1, 2]; 50]);
        let got = Bvh::new(&mesh)
            .self_pairs(|_, _| true, Skip::default(), false, &Deadline::none())
            .unwrap();
        assert_eq!(got.len(), 50 * 49 / 2);
    }
}

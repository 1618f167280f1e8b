//! A linear BVH over the faces of one mesh, built from Morton codes, with a parallel
//! dual-tree self traversal and a refit for meshes whose positions change.
//!
//! Why not parry's `Bvh`: on igea (268 k faces) its binned SAH build alone takes
//! ≈135 ms here, more than the whole exact test's budget, while sorting Morton codes
//! and splitting at their highest differing bit (Karras, "Maximizing parallelism in the
//! construction of BVHs, octrees, and k-d trees", HPG 2012; Lauterbach et al., "Fast
//! BVH construction on GPUs", 2009) takes ≈15 ms and traverses about as fast on
//! scanned surfaces. BENCHMARKS.md has the side-by-side numbers.
//!
//! Boxes are f64 so that the broad phase is conservative at every scale (f32 boxes of
//! a mesh near 1e-300 would all collapse to one box: quadratic work).
//! The tree's shape depends only on the positions at build time; [`Bvh::refit`] keeps
//! the shape and recomputes the boxes, which is what the flow needs after each step.

use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};

use crate::deadline::{Deadline, TimedOut};
use crate::mesh::TriMesh;

/// Primitives per leaf at most.
const LEAF_SIZE: usize = 4;

/// An axis-aligned box `[min, max]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Smallest corner.
    pub min: [f64; 3],
    /// Largest corner.
    pub max: [f64; 3],
}

impl Aabb {
    const EMPTY: Aabb = Aabb { min: [f64::INFINITY; 3], max: [f64::NEG_INFINITY; 3] };

    /// The box of a triangle.
    #[inline]
    pub fn of_triangle(t: &[[f64; 3]; 3]) -> Aabb {
        let mut b = Aabb::EMPTY;
        for p in t {
            b.grow(p);
        }
        b
    }

    #[inline]
    fn grow(&mut self, p: &[f64; 3]) {
        for k in 0..3 {
            self.min[k] = self.min[k].min(p[k]);
            self.max[k] = self.max[k].max(p[k]);
        }
    }

    #[inline]
    fn merge(&self, o: &Aabb) -> Aabb {
        let mut b = *self;
        for k in 0..3 {
            b.min[k] = b.min[k].min(o.min[k]);
            b.max[k] = b.max[k].max(o.max[k]);
        }
        b
    }

    /// Whether the closed boxes share a point (touching counts: the narrow phase decides).
    #[inline]
    pub fn overlaps(&self, o: &Aabb) -> bool {
        self.min[0] <= o.max[0]
            && o.min[0] <= self.max[0]
            && self.min[1] <= o.max[1]
            && o.min[1] <= self.max[1]
            && self.min[2] <= o.max[2]
            && o.min[2] <= self.max[2]
    }
}

/// A node: internal (`count == 0`, children `self + 1` and `index`) or a leaf
/// (primitives `index .. index + count` of [`Bvh::order`]).
#[derive(Clone, Copy, Debug)]
struct Node {
    aabb: Aabb,
    index: u32,
    count: u32,
}

/// The BVH of a mesh's faces.
#[derive(Clone, Debug)]
pub struct Bvh {
    /// Nodes in depth-first preorder; node 0 is the root.
    nodes: Vec<Node>,
    /// Face ids in leaf order.
    order: Vec<u32>,
    /// Face boxes in leaf order (`boxes[i]` is the box of face `order[i]`).
    boxes: Vec<Aabb>,
}

/// Spreads the low 21 bits of `x` to every third bit.
#[inline]
fn spread(mut x: u64) -> u64 {
    x &= 0x1f_ffff;
    x = (x | x << 32) & 0x1f00000000ffff;
    x = (x | x << 16) & 0x1f0000ff0000ff;
    x = (x | x << 8) & 0x100f00f00f00f00f;
    x = (x | x << 4) & 0x10c30c30c30c30c3;
    x = (x | x << 2) & 0x1249249249249249;
    x
}

impl Bvh {
    /// Builds the tree over the faces of `mesh` (which may be empty).
    pub fn new(mesh: &TriMesh) -> Bvh {
        let nf = mesh.faces.len();
        let boxes: Vec<Aabb> = (0..nf)
            .into_par_iter()
            .map(|f| Aabb::of_triangle(&mesh.triangle(f)))
            .collect();
        let bounds = boxes.iter().fold(Aabb::EMPTY, |a, b| a.merge(b));
        // Quantize box centres to 21 bits per axis over the mesh's bounding box.
        let scale: Vec<f64> = (0..3)
            .map(|k| {
                let extent = bounds.max[k] - bounds.min[k];
                if extent > 0.0 && extent.is_finite() {
                    ((1u64 << 21) - 1) as f64 / extent
                } else {
                    0.0
                }
            })
            .collect();
        let mut keyed: Vec<(u64, u32)> = boxes
            .par_iter()
            .enumerate()
            .map(|(f, b)| {
                let mut code = 0;
                for k in 0..3 {
                    let c = 0.5 * b.min[k] + 0.5 * b.max[k];
                    let q = ((c - bounds.min[k]) * scale[k])
                        .clamp(0.0, ((1u64 << 21) - 1) as f64);
                    code |= spread(q as u64) << k;
                }
                (code, f as u32)
            })
            .collect();
        keyed.par_sort_unstable();
        let order: Vec<u32> = keyed.iter().map(|&(_, f)| f).collect();
        let codes: Vec<u64> = keyed.iter().map(|&(c, _)| c).collect();
        drop(keyed);
        let boxes: Vec<Aabb> = order.iter().map(|&f| boxes[f as usize]).collect();
        let mut bvh =
            Bvh { nodes: Vec::with_capacity(2 * nf / LEAF_SIZE + 1), order, boxes };
        if nf > 0 {
            bvh.build(&codes, 0, nf);
        }
        bvh
    }

    /// Appends the subtree over leaf-order primitives `lo..hi` and returns its box.
    fn build(&mut self, codes: &[u64], lo: usize, hi: usize) -> Aabb {
        let id = self.nodes.len();
        self.nodes.push(Node {
            aabb: Aabb::EMPTY,
            index: lo as u32,
            count: (hi - lo) as u32,
        });
        if hi - lo <= LEAF_SIZE {
            let aabb = self.boxes[lo..hi].iter().fold(Aabb::EMPTY, |a, b| a.merge(b));
            self.nodes[id].aabb = aabb;
            return aabb;
        }
        let mid = split(codes, lo, hi);
        let left = self.build(codes, lo, mid);
        let right_id = self.nodes.len();
        let right = self.build(codes, mid, hi);
        let aabb = left.merge(&right);
        self.nodes[id] = Node { aabb, index: right_id as u32, count: 0 };
        aabb
    }

    /// Recomputes every box from `mesh`'s current positions, keeping the tree's shape.
    /// `mesh` must have the faces the tree was built from.
    pub fn refit(&mut self, mesh: &TriMesh) {
        let order = &self.order;
        self.boxes
            .par_iter_mut()
            .zip(order.par_iter())
            .for_each(|(b, &f)| *b = Aabb::of_triangle(&mesh.triangle(f as usize)));
        // Preorder: children come after their parent, so a reverse sweep sees them first.
        for id in (0..self.nodes.len()).rev() {
            let n = self.nodes[id];
            self.nodes[id].aabb = if n.count > 0 {
                let (lo, hi) = (n.index as usize, (n.index + n.count) as usize);
                self.boxes[lo..hi].iter().fold(Aabb::EMPTY, |a, b| a.merge(b))
            } else {
                self.nodes[id + 1].aabb.merge(&self.nodes[n.index as usize].aabb)
            };
        }
    }

    /// Calls `test(f, g)` on every unordered pair of distinct faces whose boxes overlap,
    /// in parallel, and returns the pairs `[min, max]` for which it returned true,
    /// sorted. With `first_only`, stops as soon as one pair is found (and then returns
    /// just that one).
    pub fn self_pairs<T>(
        &self,
        test: T,
        first_only: bool,
        deadline: &Deadline,
    ) -> Result<Vec<[u32; 2]>, TimedOut>
    where
        T: Fn(u32, u32) -> bool + Sync,
    {
        if self.nodes.is_empty() {
            return Ok(Vec::new());
        }
        let ctx = Traversal {
            bvh: self,
            test: &test,
            first_only,
            found: AtomicBool::new(false),
            deadline,
            timed_out: AtomicBool::new(false),
        };
        let mut out = ctx.self_node(0, PARALLEL_DEPTH);
        if ctx.timed_out.load(Ordering::Relaxed) {
            return Err(TimedOut);
        }
        if first_only {
            out.truncate(1);
        }
        out.par_sort_unstable();
        Ok(out)
    }
}

/// Split point of `lo..hi` (sorted codes): where the highest bit that differs between
/// the first and last code changes; the middle when all codes are equal.
fn split(codes: &[u64], lo: usize, hi: usize) -> usize {
    let (first, last) = (codes[lo], codes[hi - 1]);
    if first == last {
        return (lo + hi) / 2;
    }
    let prefix = (first ^ last).leading_zeros();
    // Binary search for the last index sharing more than `prefix` leading bits with
    // `first`.
    let (mut a, mut b) = (lo, hi - 1);
    while b - a > 1 {
        let m = (a + b) / 2;
        if (first ^ codes[m]).leading_zeros() > prefix {
            a = m;
        } else {
            b = m;
        }
    }
    let mid = a + 1;
    // Keep both sides non-empty and avoid very lopsided splits of tiny ranges.
    mid.clamp(lo + 1, hi - 1)
}

/// Levels of the recursion that fork rayon tasks.
const PARALLEL_DEPTH: u32 = 10;
/// Leaf pairs visited between two deadline checks.
const DEADLINE_EVERY: u32 = 4096;

struct Traversal<'a, T> {
    bvh: &'a Bvh,
    test: &'a T,
    first_only: bool,
    found: AtomicBool,
    deadline: &'a Deadline,
    timed_out: AtomicBool,
}

impl<T: Fn(u32, u32) -> bool + Sync> Traversal<'_, T> {
    #[inline]
    fn stop(&self) -> bool {
        (self.first_only && self.found.load(Ordering::Relaxed))
            || self.timed_out.load(Ordering::Relaxed)
    }

    /// Pairs within node `id`'s subtree.
    fn self_node(&self, id: usize, depth: u32) -> Vec<[u32; 2]> {
        if depth == 0 {
            let mut out = Vec::new();
            let mut budget = DEADLINE_EVERY;
            self.self_seq(id, &mut out, &mut budget);
            return out;
        }
        let n = self.bvh.nodes[id];
        if n.count > 0 {
            let mut out = Vec::new();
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

    fn cross_par(&self, a: usize, b: usize, depth: u32) -> Vec<[u32; 2]> {
        let (na, nb) = (self.bvh.nodes[a], self.bvh.nodes[b]);
        if depth == 0 || (na.count > 0 && nb.count > 0) || !na.aabb.overlaps(&nb.aabb) {
            let mut out = Vec::new();
            let mut budget = DEADLINE_EVERY;
            self.cross_seq(a, b, &mut out, &mut budget);
            return out;
        }
        let (x, y) = if nb.count > 0 || (na.count == 0 && self.size(a) >= self.size(b)) {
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

    /// A rough size of a subtree: its box's half perimeter.
    fn size(&self, id: usize) -> f64 {
        let b = self.bvh.nodes[id].aabb;
        (b.max[0] - b.min[0]) + (b.max[1] - b.min[1]) + (b.max[2] - b.min[2])
    }

    fn self_seq(&self, id: usize, out: &mut Vec<[u32; 2]>, budget: &mut u32) {
        if self.stop() {
            return;
        }
        let n = self.bvh.nodes[id];
        if n.count > 0 {
            let (lo, hi) = (n.index as usize, (n.index + n.count) as usize);
            for i in lo..hi {
                for j in i + 1..hi {
                    self.leaf_pair(i, j, out);
                }
            }
            self.tick(budget);
            return;
        }
        let (l, r) = (id + 1, n.index as usize);
        self.self_seq(l, out, budget);
        self.self_seq(r, out, budget);
        self.cross_seq(l, r, out, budget);
    }

    fn cross_seq(&self, a: usize, b: usize, out: &mut Vec<[u32; 2]>, budget: &mut u32) {
        let (na, nb) = (self.bvh.nodes[a], self.bvh.nodes[b]);
        if !na.aabb.overlaps(&nb.aabb) || self.stop() {
            return;
        }
        match (na.count > 0, nb.count > 0) {
            (true, true) => {
                let (alo, ahi) = (na.index as usize, (na.index + na.count) as usize);
                let (blo, bhi) = (nb.index as usize, (nb.index + nb.count) as usize);
                for i in alo..ahi {
                    for j in blo..bhi {
                        self.leaf_pair(i, j, out);
                    }
                }
                self.tick(budget);
            }
            (false, true) => {
                self.cross_seq(a + 1, b, out, budget);
                self.cross_seq(na.index as usize, b, out, budget);
            }
            (true, false) => {
                self.cross_seq(a, b + 1, out, budget);
                self.cross_seq(a, nb.index as usize, out, budget);
            }
            (false, false) => {
                if self.size(a) >= self.size(b) {
                    self.cross_seq(a + 1, b, out, budget);
                    self.cross_seq(na.index as usize, b, out, budget);
                } else {
                    self.cross_seq(a, b + 1, out, budget);
                    self.cross_seq(a, nb.index as usize, out, budget);
                }
            }
        }
    }

    #[inline]
    fn leaf_pair(&self, i: usize, j: usize, out: &mut Vec<[u32; 2]>) {
        if !self.bvh.boxes[i].overlaps(&self.bvh.boxes[j]) {
            return;
        }
        let (f, g) = (self.bvh.order[i], self.bvh.order[j]);
        if (self.test)(f, g) {
            out.push([f.min(g), f.max(g)]);
            if self.first_only {
                self.found.store(true, Ordering::Relaxed);
            }
        }
    }

    #[inline]
    fn tick(&self, budget: &mut u32) {
        *budget -= 1;
        if *budget == 0 {
            *budget = DEADLINE_EVERY;
            if self.deadline.expired() {
                self.timed_out.store(true, Ordering::Relaxed);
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
            let got = bvh.self_pairs(|_, _| true, false, &Deadline::none()).unwrap();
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
        let got = bvh.self_pairs(|_, _| true, false, &Deadline::none()).unwrap();
        assert_eq!(got, brute_force(&mesh));
    }

    #[test]
    fn first_only_stops_with_one_pair() {
        let mesh = soup(2000, 5);
        let bvh = Bvh::new(&mesh);
        let got = bvh.self_pairs(|_, _| true, true, &Deadline::none()).unwrap();
        assert_eq!(got.len(), 1);
    }

    #[test]
    fn identical_boxes_do_not_degrade() {
        // Every face in one point: all codes equal, the split falls back to the middle.
        let mesh = TriMesh::new(vec![[0.5; 3]; 3], vec![[0, 1, 2]; 50]);
        let got =
            Bvh::new(&mesh).self_pairs(|_, _| true, false, &Deadline::none()).unwrap();
        assert_eq!(got.len(), 50 * 49 / 2);
    }
}

//! Exact certificates that a whole BVH subtree (a *patch* of faces) has no intersecting
//! pair, so that the broad phase need not enumerate its pairs at all.
//!
//! On a scanned surface nearly every candidate pair of the broad phase is two nearby
//! faces of one smooth sheet ([`star`](super::star) certifies them vertex by vertex,
//! but the traversal still has to find them: igea's 1.69 M candidate pairs). A subtree of
//! the Morton BVH is a compact piece of the surface; we prove it embedded as a whole.
//!
//! # Prior work
//!
//! This is the *normal cone and contour test* of Volino and Magnenat-Thalmann
//! ("Efficient self-collision detection on smoothly discretized surface animations
//! using geometrical shape regularity", Computer Graphics Forum 13(3), Eurographics
//! 1994): a surface region whose normals all lie in one half-space (here: one
//! coordinate direction, decided by exact signs instead of a cone of float normals)
//! and whose contour does not self-intersect in the projection along it cannot
//! self-intersect. Schvartzman, Pérez and Otaduy ("Star-contours for efficient
//! hierarchical self-collision detection", ACM SIGGRAPH 2010) make the contour test
//! cheap and exact in a hierarchy; our contour test is the projected boundary polygon's
//! simplicity, checked with orientation signs.
//!
//! # The certificate
//!
//! Let `S` be a set of faces and `π` the projection dropping one coordinate axis.
//! Suppose (1) every face of `S` projects with the same strict orientation `s`, and
//! (2) the boundary chain `∂S` — the directed edges of `S`'s faces, where an edge used
//! as `a → b` by one face of `S` and as `b → a` by another cancels — projects onto one
//! simple closed polygon `P`. Then no pair of `S` intersects in the sense of DESIGN.md:
//!
//! 1. *Each face projects injectively*: by (1) its projection has non-zero area.
//! 2. *The projections do not overlap.* For a point `q` of the plane off all projected
//!    edges let `N(q)` be the number of faces of `S` whose projection contains `q`.
//!    Boundary is linear, so the winding number of `π(∂S)` around `q` is the sum of the
//!    faces' own windings, `s·N(q)`; around the simple polygon `P` it is 0 or ±1, so
//!    `N(q) ≤ 1`.
//! 3. *A contact projects to a contact.* If faces `f, g` of `S` met at a point `p` not
//!    shared by index, `π(p)` would lie in both projections; by step 2 their interiors
//!    do not overlap, so `π(p)` is on the boundary of both.
//! 4. *Case by case, such a contact is excluded.* `π(p)` lies on a vertex or an edge of
//!    each projected face. An edge between two faces of `S` has one on each side (both
//!    orient like `s`), so a contact there would overlap the face across it — step 2.
//!    What is left is contact of boundary edges of `P` away from their common vertex
//!    (`P` would not be simple), or two distinct vertices above `π(p)` (by step 1 each
//!    face's point above `π(p)` is its vertex): a vertex off `P` has its faces all
//!    around it, overlapping the other's (step 2), and two on `P` make `P` non-simple.
//! 5. Hence `f` and `g` meet only in what they share by index. This holds even if moved
//!    positions make two vertices coincide (they would then both lie on `P`).
//!
//! The certificate uses only orientation signs (orient2d) and exact coordinate
//! comparisons; where it fails (folds, several boundary loops, a degenerate face) the
//! subtree's children are tried, and pairs not covered by any certified subtree go
//! through the usual star certificates and pairwise test.
//!
//! Condition (1) is a per-face bit mask, AND-ed up the tree into an array indexed by
//! BVH node ([`OrientationMasks`], a [`NodeFold`] computed in the same pass as the
//! boxes when the tree is built or refitted), so a subtree whose normals disagree is
//! rejected for free; condition (2) needs the face adjacency,
//! which is topology: it is taken once per mesh from the [`Connectivity`] and renumbered
//! into the BVH's leaf order ([`Patches::new`]), so that "is the face across this edge
//! in the subtree" is one comparison.

use super::bvh::{Bvh, NodeFold};
use crate::geometry::intersection_test_segment_segment_2d;
use crate::mesh::{Connectivity, TriMesh, NONE};
use crate::predicates::{orient2d, project, projected_orientations, Axis, Orientation};

/// Subtrees of fewer faces are not tried: their pairs are few and the star
/// certificates handle them.
const MIN_PATCH: usize = 16;
/// Subtrees of more faces are not tried (their boundary loops get long, and a
/// failure would be paid again by each child).
const MAX_PATCH: usize = 1 << 14;

/// Bit `a` (`a` = 0, 1, 2 for dropping x, y, z) when the triangle projects with strictly
/// positive orientation along axis `a`; bit `3 + a` when strictly negative.
#[inline]
fn orientation_mask(t: &[[f64; 3]; 3]) -> u8 {
    let mut mask = 0;
    for (axis, o) in projected_orientations(&t[0], &t[1], &t[2]).into_iter().enumerate() {
        match o {
            Orientation::Positive => mask |= 1 << axis,
            Orientation::Negative => mask |= 8 << axis,
            Orientation::Zero => {}
        }
    }
    mask
}

/// The orientation bits shared by every face below each BVH node (bit `a`, for `a` =
/// 0, 1, 2 dropping x, y, z, when the face projects with strictly positive orientation
/// along axis `a`; bit `3 + a` when strictly negative), folded with
/// the boxes ([`Bvh::with_fold`], [`Bvh::refit_with`]): what [`Patches::certify`]
/// takes as `masks`.
#[derive(Clone, Copy, Debug, Default)]
pub struct OrientationMasks;

impl NodeFold for OrientationMasks {
    type Value = u8;

    #[inline]
    fn leaf(&self, _: u32, triangle: &[[f64; 3]; 3]) -> u8 {
        orientation_mask(triangle)
    }

    #[inline]
    fn merge(&self, left: u8, right: u8) -> u8 {
        left & right
    }
}

/// The face adjacency of a mesh in its BVH's leaf order (topology only).
#[derive(Clone, Debug, Default)]
pub struct Patches {
    /// Entry `3i + k`, for leaf position `i` (face `order[i]` = `(a, b, c)`): the leaf
    /// position of the face across edge `k` (`a → b`, `b → c`, `c → a`), or `u32::MAX`
    /// when the edge is not on exactly two faces with opposite directions
    /// ([`Connectivity::face_adjacency`]).
    adj: Vec<u32>,
}

impl Patches {
    /// The face adjacency of `connectivity` renumbered into `bvh`'s leaf order (both
    /// built from the same mesh).
    pub fn new(bvh: &Bvh, connectivity: &Connectivity) -> Patches {
        Patches::from_adjacency(bvh, &connectivity.face_adjacency)
    }

    /// [`Patches::new`] from the face adjacency alone
    /// ([`Connectivity::face_adjacency`]'s array).
    pub fn from_adjacency(bvh: &Bvh, adjacency: &[[u32; 3]]) -> Patches {
        let order = bvh.leaf_order();
        if adjacency.len() != order.len() {
            return Patches::default();
        }
        let mut rank = vec![0u32; order.len()];
        for (i, &f) in order.iter().enumerate() {
            rank[f as usize] = i as u32;
        }
        let adj = order
            .iter()
            .flat_map(|&f| {
                adjacency[f as usize]
                    .map(|g| if g == NONE { NONE } else { rank[g as usize] })
            })
            .collect();
        Patches { adj }
    }

    /// One flag per BVH node: whether its subtree is certified free of intersecting
    /// pairs at `mesh`'s positions (the module docs). `bvh` must be built or refitted
    /// at these positions, from the mesh these patches were made for, and `masks` be
    /// the [`OrientationMasks`] folded with it.
    pub fn certify(&self, mesh: &TriMesh, bvh: &Bvh, masks: &[u8]) -> Vec<bool> {
        if self.adj.len() != 3 * bvh.leaf_order().len()
            || self.adj.is_empty()
            || masks.len() != bvh.node_count()
        {
            return vec![false; bvh.node_count()];
        }
        bvh.mark_subtrees(MIN_PATCH, |id, lo, n| {
            let mask = masks[id];
            mask != 0
                && n <= MAX_PATCH
                && self.embedded(mesh, bvh.leaf_order(), mask, lo, n)
        })
    }

    /// Whether the faces at leaf positions `lo .. lo + n`, which all have the
    /// orientation bits `mask` (non-zero), satisfy the certificate.
    fn embedded(
        &self,
        mesh: &TriMesh,
        order: &[u32],
        mask: u8,
        lo: usize,
        n: usize,
    ) -> bool {
        let bit = mask.trailing_zeros() as usize;
        let axis = Axis::ALL[bit % 3];
        let inside = |j: u32| (j.wrapping_sub(lo as u32) as usize) < n;
        let face = |i: usize| mesh.faces[order[i] as usize];
        // The boundary chain: the face edges `(i, k)` whose face across is not in the
        // run. The run must be a disk (projected injectively onto the polygon's
        // interior), and a triangulated disk of `n` faces has at most `n + 2` boundary
        // edges: a run over that (a soup of separate faces, say) is rejected before any
        // walk.
        let mut count = 0;
        let mut first = None;
        for (i, adj) in self.adj[3 * lo..3 * (lo + n)].chunks_exact(3).enumerate() {
            for (k, &j) in adj.iter().enumerate() {
                if !inside(j) {
                    count += 1;
                    if count > n + 2 {
                        return false;
                    }
                    first.get_or_insert((lo + i, k));
                }
            }
        }
        let Some(start) = first else {
            return false;
        };
        // Walk the chain from `start`: after the boundary edge `a → b`, the next one
        // leaves `b`; find it by turning around `b` through faces of the run (each
        // matched edge `b → c` leads to the face with `c → b`, whose edge after it
        // leaves `b` again). The walk must come back to `start` after exactly `count`
        // edges: then the chain is one closed polygon through all its edges. (Several
        // loops stop it short; a vertex the chain passes twice shows up below as a
        // non-simple polygon.)
        let mut pts = Vec::with_capacity(count);
        let (mut i, mut k) = start;
        loop {
            let t = face(i);
            pts.push(project(&mesh.positions[t[k] as usize], axis));
            if pts.len() > count {
                return false;
            }
            let b = t[(k + 1) % 3];
            k = (k + 1) % 3;
            let mut turns = 0;
            while inside(self.adj[3 * i + k]) {
                i = self.adj[3 * i + k] as usize;
                let Some(m) = face(i).iter().position(|&v| v == b) else {
                    return false;
                };
                k = m;
                turns += 1;
                if turns > n {
                    return false;
                }
            }
            if (i, k) == start {
                break;
            }
        }
        pts.len() == count && is_simple_polygon(&pts)
    }
}

/// Whether the closed polygon `pts[0] → pts[1] → … → pts[0]` is simple: consecutive
/// edges meet only at their common vertex, other edges not at all (closed segments).
/// Exact: orientation signs and coordinate comparisons only. A sweep over the edges'
/// extents keeps it near-linear on the short, well-spread loops of real patches; it
/// answers false (not proven simple) rather than spend more than `O(l)` edge pairs.
fn is_simple_polygon(pts: &[[f64; 2]]) -> bool {
    let l = pts.len();
    if l < 3 {
        return false;
    }
    let seg = |i: usize| (&pts[i], &pts[(i + 1) % l]);
    // Sweep along the longer side of the bounding box (a long strip across the sweep
    // direction would have all its edges overlap).
    let extent = |k: usize| {
        let (lo, hi) =
            pts.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p[k]), hi.max(p[k]))
            });
        hi - lo
    };
    let (s, t) = if extent(1) > extent(0) { (1, 0) } else { (0, 1) };
    let mut by_min: Vec<(f64, u32)> = (0..l)
        .map(|i| {
            let (a, b) = seg(i);
            (a[s].min(b[s]), i as u32)
        })
        .collect();
    by_min.sort_unstable_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
    // Edge pairs examined before giving up: a loop whose edges mostly overlap along the
    // sweep (a comb of slivers, say) would make it quadratic; such a patch is simply
    // not certified (its pairs are then tested the usual way).
    let mut budget = 32 * l + 1024;
    for (ii, &(_, i)) in by_min.iter().enumerate() {
        let i = i as usize;
        let (a, b) = seg(i);
        let max_s = a[s].max(b[s]);
        let (lo_t, hi_t) = (a[t].min(b[t]), a[t].max(b[t]));
        for &(min_s, j) in &by_min[ii + 1..] {
            if min_s > max_s {
                break;
            }
            budget -= 1;
            if budget == 0 {
                return false;
            }
            let j = j as usize;
            let (c, d) = seg(j);
            if c[t].max(d[t]) < lo_t || hi_t < c[t].min(d[t]) {
                continue;
            }
            let meet = if j == (i + 1) % l {
                folds_back(a, b, d)
            } else if i == (j + 1) % l {
                folds_back(b, a, c)
            } else {
                intersection_test_segment_segment_2d(a, b, c, d)
            };
            if meet {
                return false;
            }
        }
    }
    true
}

/// For consecutive edges `p → q → r`: whether they share more than `q`, i.e. `r` lies
/// on the line `pq` on the same side of `q` as `p` (or coincides with `q`).
fn folds_back(p: &[f64; 2], q: &[f64; 2], r: &[f64; 2]) -> bool {
    if r == q || p == q {
        return true;
    }
    if orient2d(p, q, r) != Orientation::Zero {
        return false;
    }
    // Collinear and distinct from `q`: compare along x unless the line is vertical.
    if p[0] != q[0] {
        (p[0] > q[0]) == (r[0] > q[0])
    } else {
        (p[1] > q[1]) == (r[1] > q[1])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Flat `n × n` vertex grids (two faces per cell) at the given offsets, as one mesh;
    /// `share` glues each grid's first vertex to the previous grid's last one.
    fn grids(n: u32, offsets: &[[f64; 2]], share: bool) -> TriMesh {
        let mut positions = Vec::new();
        let mut faces = Vec::new();
        for (g, o) in offsets.iter().enumerate() {
            let base = positions.len() as u32;
            for i in 0..n {
                for j in 0..n {
                    positions.push([o[0] + i as f64, o[1] + j as f64, 0.0]);
                }
            }
            let id = |i: u32, j: u32| {
                if share && g > 0 && i == 0 && j == 0 {
                    base - 1
                } else {
                    base + i * n + j
                }
            };
            for i in 0..n - 1 {
                for j in 0..n - 1 {
                    faces.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                    faces.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
                }
            }
        }
        crate::mesh::weld(&TriMesh::new(positions, faces)).mesh
    }

    fn root_certified(mesh: &TriMesh) -> bool {
        let (bvh, masks) = Bvh::with_fold(mesh, &OrientationMasks);
        Patches::new(&bvh, &Connectivity::new(mesh)).certify(mesh, &bvh, &masks)[0]
    }

    #[test]
    fn only_one_boundary_loop_is_certified() {
        // One disk.
        assert!(root_certified(&grids(6, &[[0.0, 0.0]], false)));
        // Two separate disks: two loops.
        assert!(!root_certified(&grids(4, &[[0.0, 0.0], [10.0, 0.0]], false)));
        // Two disks touching at one vertex (their boundary passes it twice).
        assert!(!root_certified(&grids(4, &[[0.0, 0.0], [3.0, 3.0]], true)));
        // A soup of separate triangles: more boundary edges than a disk can have.
        let positions = (0..60)
            .map(|i| {
                [
                    (i / 3) as f64 * 2.0 + (i % 3 == 1) as u8 as f64,
                    (i % 3 == 2) as u8 as f64,
                    0.0,
                ]
            })
            .collect();
        let faces = (0..20).map(|f| [3 * f, 3 * f + 1, 3 * f + 2]).collect();
        assert!(!root_certified(&TriMesh::new(positions, faces)));
    }

    #[test]
    fn simple_and_non_simple_polygons() {
        let square = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        assert!(is_simple_polygon(&square));
        // A bow tie crosses itself.
        assert!(!is_simple_polygon(&[[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]]));
        // A vertex touching a non-adjacent edge.
        assert!(!is_simple_polygon(&[
            [0.0, 0.0],
            [2.0, 0.0],
            [2.0, 2.0],
            [1.0, 0.0],
            [0.0, 2.0]
        ]));
        // Two distinct vertices at one point.
        assert!(!is_simple_polygon(&[
            [0.0, 0.0],
            [1.0, 1.0],
            [2.0, 0.0],
            [2.0, 2.0],
            [1.0, 1.0],
            [0.0, 2.0]
        ]));
        // A spike folding back along its own edge.
        assert!(!is_simple_polygon(&[[0.0, 0.0], [2.0, 0.0], [1.0, 0.0], [0.0, 1.0]]));
        // Collinear consecutive edges going on are fine.
        assert!(is_simple_polygon(&[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [1.0, 1.0]]));
        // A vertical spike folding back.
        assert!(!is_simple_polygon(&[[0.0, 0.0], [1.0, 0.0], [1.0, 2.0], [1.0, 1.0]]));
        // A polygon winding twice is not simple.
        let twice: Vec<[f64; 2]> = (0..10)
            .map(|i| {
                let t = 4.0 * std::f64::consts::PI * i as f64 / 10.0;
                [t.cos(), t.sin()]
            })
            .collect();
        assert!(!is_simple_polygon(&twice));
        // A simple comb whose teeth all overlap in x: over budget, so not proven simple
        // (never a wrong "simple").
        let mut comb = Vec::new();
        for i in 0..400 {
            let y = i as f64;
            comb.push([0.0, 2.0 * y]);
            comb.push([5000.0 + y, 2.0 * y + 0.5]);
        }
        comb.push([0.0, 2000.0]);
        comb.push([-1.0, 2000.0]);
        comb.push([-1.0, -1.0]);
        assert!(!is_simple_polygon(&comb));
    }
}

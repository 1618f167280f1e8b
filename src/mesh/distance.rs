//! How far one surface lies from another: the symmetric Hausdorff distance, measured
//! at sample points of each surface to the other surface.
//!
//! `H(A, B) = max(h(A → B), h(B → A))` with `h(A → B) = max over a in A of min over b
//! in B of |a − b|`. Here `a` runs over the vertices and face centroids of `A` (and
//! likewise for `B`), and the inner minimum is the exact Euclidean distance to the
//! nearest triangle of the other surface (closest point on a triangle, Ericson,
//! "Real-Time Collision Detection", 2005, §5.1.5), found with a median-split bounding
//! volume tree and branch-and-bound. So the value is a lower bound of the continuous
//! Hausdorff distance that equals it whenever the farthest point of either surface is
//! one of its vertices or centroids — for a flowed mesh, whose faces stay flat between
//! moved vertices, the farthest point is a vertex unless a face's interior bulges past
//! both of the other surface's sheets (libigl's `hausdorff`, Jacobson et al., measures
//! the same vertex-to-surface quantity one way at a time).
//!
//! This is a measurement, not a geometric decision: floating-point distances, no
//! predicate. The result does not depend on the thread count (a maximum of exactly
//! computed values).

use rayon::prelude::*;

use super::TriMesh;
use crate::geometry::{dot, sub};

/// The symmetric Hausdorff distance between the surfaces of `a` and `b` at their
/// vertices and face centroids (see the module docs). `0` when both are the same
/// triangles; `f64::INFINITY` when one has faces and the other none. Only vertices
/// some face uses are sampled.
pub fn hausdorff(a: &TriMesh, b: &TriMesh) -> f64 {
    if a.faces.is_empty() && b.faces.is_empty() {
        return 0.0;
    }
    if a.faces.is_empty() || b.faces.is_empty() {
        return f64::INFINITY;
    }
    if a == b {
        return 0.0;
    }
    let (ab, ba) = rayon::join(|| one_sided(a, b), || one_sided(b, a));
    ab.max(ba)
}

/// Samples per chunk of [`one_sided`]'s parallel loop: fixed, so that which samples
/// are skipped, and so the result's last bit, does not depend on the thread count.
const CHUNK: usize = 2048;

/// One sample in this many is queried first, for the bound every chunk starts from.
const SEED_EVERY: usize = 64;

/// `h(from → to)`: the largest distance from a vertex or face centroid of `from` to
/// the surface of `to`.
///
/// Two things make it cheap where the surfaces agree and where they are far apart. A
/// vertex at a position `to` also has, and a centroid of a face that `to` also has (the
/// same three positions), is at distance 0 and cannot raise the maximum: it is not
/// queried. The others are visited in Morton order, and a sample `p` after a sample
/// `q` at distance `d(q)` is at most `d(q) + |p − q|` from `to` (the triangle
/// inequality): when that bound does not exceed the chunk's maximum so far, `p`
/// cannot raise it and is not queried either.
fn one_sided(from: &TriMesh, to: &TriMesh) -> f64 {
    type HashSet<K> = std::collections::HashSet<K, std::hash::BuildHasherDefault<Mix>>;
    let key = |p: &[f64; 3]| p.map(|c| (c + 0.0).to_bits());
    let at_to: HashSet<[u64; 3]> =
        to.faces.iter().flatten().map(|&v| key(&to.positions[v as usize])).collect();
    let face_key = |m: &TriMesh, f: &[u32; 3]| {
        let mut k = f.map(|v| key(&m.positions[v as usize]));
        k.sort_unstable();
        k
    };
    let faces_of_to: HashSet<[[u64; 3]; 3]> =
        to.faces.iter().map(|f| face_key(to, f)).collect();
    let mut used = vec![false; from.positions.len()];
    for f in &from.faces {
        for &v in f {
            used[v as usize] = true;
        }
    }
    let mut samples: Vec<[f64; 3]> = from
        .positions
        .iter()
        .zip(&used)
        .filter(|(p, &u)| u && !at_to.contains(&key(p)))
        .map(|(p, _)| *p)
        .collect();
    samples.extend(
        from.faces.iter().filter(|f| !faces_of_to.contains(&face_key(from, f))).map(
            |&[i, j, k]| {
                let (p, q, r) = (
                    from.positions[i as usize],
                    from.positions[j as usize],
                    from.positions[k as usize],
                );
                [0, 1, 2].map(|d| (p[d] + q[d] + r[d]) / 3.0)
            },
        ),
    );
    if samples.is_empty() {
        return 0.0;
    }
    let tree = FaceTree::new(to);
    morton_sort(&mut samples);
    // A distance attained by every 64th sample: a lower bound of the maximum that
    // lets every chunk skip from its start.
    let seed = samples
        .par_iter()
        .step_by(SEED_EVERY)
        .map(|p| tree.distance_squared(p).sqrt())
        .reduce(|| 0.0, f64::max);
    samples
        .par_chunks(CHUNK)
        .map(|chunk| {
            let mut max = seed;
            let mut last: Option<([f64; 3], f64)> = None;
            for p in chunk {
                let mut bound = f64::INFINITY;
                if let Some((q, dq)) = last {
                    let e = sub(p, &q);
                    bound = dq + dot(&e, &e).sqrt();
                    if bound <= max {
                        continue;
                    }
                }
                // At most `bound` (so the search starts pruned), and once a face within
                // `max` is found `p` cannot raise the maximum: the search stops there
                // with an upper bound of `p`'s distance, which is all `last` needs.
                let d = tree.bounded_squared(p, bound * bound, max * max).sqrt();
                max = max.max(d);
                last = Some((*p, d));
            }
            max
        })
        .reduce(|| 0.0, f64::max)
}

/// A multiplicative hash of 64-bit words (the keys are coordinate bits, not chosen
/// by an adversary who could exploit collisions: a mesh file only slows its own
/// measurement), several times cheaper than SipHash here.
#[derive(Default)]
struct Mix(u64);

impl std::hash::Hasher for Mix {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for chunk in bytes.chunks(8) {
            let mut word = [0u8; 8];
            word[..chunk.len()].copy_from_slice(chunk);
            self.write_u64(u64::from_le_bytes(word));
        }
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
}

/// Sorts `points` along a Morton (Z-order) curve of their bounding box, so that
/// neighbours in the list are near in space.
fn morton_sort(points: &mut [[f64; 3]]) {
    let (mut min, mut max) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in points.iter() {
        for d in 0..3 {
            min[d] = min[d].min(p[d]);
            max[d] = max[d].max(p[d]);
        }
    }
    let spread = |c: f64, d: usize| -> u64 {
        let w = max[d] - min[d];
        let t = if w > 0.0 && w.is_finite() {
            ((c - min[d]) / w).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let mut x = (t * 2097151.0) as u64; // 21 bits
        x = (x | (x << 32)) & 0x1f00000000ffff;
        x = (x | (x << 16)) & 0x1f0000ff0000ff;
        x = (x | (x << 8)) & 0x100f00f00f00f00f;
        x = (x | (x << 4)) & 0x10c30c30c30c30c3;
        (x | (x << 2)) & 0x1249249249249249
    };
    points.sort_by_cached_key(|p| {
        (
            spread(p[0], 0) | spread(p[1], 1) << 1 | spread(p[2], 2) << 2,
            p.map(f64::to_bits),
        )
    });
}

/// Faces per leaf of [`FaceTree`].
const LEAF: usize = 4;

/// A bounding volume tree over the faces of one mesh, for nearest-face queries:
/// faces split at the median of their centroids along the box's longest axis.
struct FaceTree<'a> {
    mesh: &'a TriMesh,
    /// Faces in leaf order.
    order: Vec<u32>,
    /// Depth-first nodes: a leaf covers `order[start..start + count]`; an internal
    /// node (`count == 0`) has children `self + 1` and `start`.
    nodes: Vec<TreeNode>,
}

#[derive(Clone, Copy)]
struct TreeNode {
    min: [f64; 3],
    max: [f64; 3],
    start: u32,
    count: u32,
}

impl<'a> FaceTree<'a> {
    fn new(mesh: &'a TriMesh) -> Self {
        let mut order: Vec<u32> = (0..mesh.faces.len() as u32).collect();
        let centroids: Vec<[f64; 3]> = (0..mesh.faces.len())
            .map(|f| {
                let t = mesh.triangle(f);
                [0, 1, 2].map(|d| (t[0][d] + t[1][d] + t[2][d]) / 3.0)
            })
            .collect();
        let mut tree = FaceTree { mesh, order: Vec::new(), nodes: Vec::new() };
        tree.build(&mut order, 0, &centroids);
        tree.order = order;
        tree
    }

    /// Builds the subtree over `faces` (the slice of the order starting at `offset`)
    /// and returns its node index.
    fn build(
        &mut self,
        faces: &mut [u32],
        offset: usize,
        centroids: &[[f64; 3]],
    ) -> usize {
        let (mut min, mut max) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for &f in faces.iter() {
            for p in self.mesh.triangle(f as usize) {
                for d in 0..3 {
                    min[d] = min[d].min(p[d]);
                    max[d] = max[d].max(p[d]);
                }
            }
        }
        let id = self.nodes.len();
        self.nodes.push(TreeNode {
            min,
            max,
            start: offset as u32,
            count: faces.len() as u32,
        });
        if faces.len() <= LEAF {
            return id;
        }
        let axis = (0..3)
            .max_by(|&a, &b| (max[a] - min[a]).total_cmp(&(max[b] - min[b])))
            .unwrap_or(0);
        let mid = faces.len() / 2;
        faces.select_nth_unstable_by(mid, |&f, &g| {
            centroids[f as usize][axis].total_cmp(&centroids[g as usize][axis])
        });
        let (left, right) = faces.split_at_mut(mid);
        self.build(left, offset, centroids);
        let right_id = self.build(right, offset + mid, centroids);
        self.nodes[id].count = 0;
        self.nodes[id].start = right_id as u32;
        id
    }

    /// The squared distance from `p` to the nearest face.
    fn distance_squared(&self, p: &[f64; 3]) -> f64 {
        self.bounded_squared(p, f64::INFINITY, -1.0)
    }

    /// The squared distance from `p` to the nearest face when it is above `stop`, else
    /// a value in `[that distance, stop]`; `upper` is an upper bound of the distance
    /// known beforehand (returned when no face beats it).
    fn bounded_squared(&self, p: &[f64; 3], upper: f64, stop: f64) -> f64 {
        let mut best = upper;
        let mut stack = vec![0usize];
        while let Some(n) = stack.pop() {
            let node = self.nodes[n];
            if box_distance_squared(&node, p) >= best {
                continue;
            }
            if node.count > 0 {
                let range = node.start as usize..(node.start + node.count) as usize;
                for &f in &self.order[range] {
                    best = best
                        .min(point_triangle_squared(p, &self.mesh.triangle(f as usize)));
                }
                if best <= stop {
                    return best;
                }
            } else {
                // Nearer child last, so it is popped first.
                let (l, r) = (n + 1, node.start as usize);
                let (dl, dr) = (
                    box_distance_squared(&self.nodes[l], p),
                    box_distance_squared(&self.nodes[r], p),
                );
                if dl <= dr {
                    stack.push(r);
                    stack.push(l);
                } else {
                    stack.push(l);
                    stack.push(r);
                }
            }
        }
        best
    }
}

fn box_distance_squared(node: &TreeNode, p: &[f64; 3]) -> f64 {
    (0..3)
        .map(|d| {
            let e = (node.min[d] - p[d]).max(0.0).max(p[d] - node.max[d]);
            e * e
        })
        .sum()
}

/// The squared distance from `p` to the closed triangle `t` (Ericson 2005, §5.1.5:
/// the closest point by the Voronoi region of `p`; a degenerate triangle falls to its
/// nearest edge or vertex).
fn point_triangle_squared(p: &[f64; 3], t: &[[f64; 3]; 3]) -> f64 {
    let [a, b, c] = *t;
    let (ab, ac, ap) = (sub(&b, &a), sub(&c, &a), sub(p, &a));
    let (d1, d2) = (dot(&ab, &ap), dot(&ac, &ap));
    let at = |q: [f64; 3]| {
        let e = sub(p, &q);
        dot(&e, &e)
    };
    let along = |o: &[f64; 3], e: &[f64; 3], s: f64| [0, 1, 2].map(|d| o[d] + s * e[d]);
    if d1 <= 0.0 && d2 <= 0.0 {
        return at(a);
    }
    let bp = sub(p, &b);
    let (d3, d4) = (dot(&ab, &bp), dot(&ac, &bp));
    if d3 >= 0.0 && d4 <= d3 {
        return at(b);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 && d1 - d3 > 0.0 {
        return at(along(&a, &ab, d1 / (d1 - d3)));
    }
    let cp = sub(p, &c);
    let (d5, d6) = (dot(&ab, &cp), dot(&ac, &cp));
    if d6 >= 0.0 && d5 <= d6 {
        return at(c);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 && d2 - d6 > 0.0 {
        return at(along(&a, &ac, d2 / (d2 - d6)));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 && (d4 - d3) + (d5 - d6) > 0.0 {
        let bc = sub(&c, &b);
        return at(along(&b, &bc, (d4 - d3) / ((d4 - d3) + (d5 - d6))));
    }
    let denom = va + vb + vc;
    if denom > 0.0 && denom.is_finite() {
        let (v, w) = (vb / denom, vc / denom);
        return at([0, 1, 2].map(|d| a[d] + ab[d] * v + ac[d] * w));
    }
    // A degenerate triangle that no region above claimed: its nearest edge.
    let seg = |o: [f64; 3], q: [f64; 3]| {
        let e = sub(&q, &o);
        let len = dot(&e, &e);
        let s =
            if len > 0.0 { (dot(&sub(p, &o), &e) / len).clamp(0.0, 1.0) } else { 0.0 };
        at(along(&o, &e, s))
    };
    seg(a, b).min(seg(b, c)).min(seg(c, a))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(z: f64, shift: f64) -> TriMesh {
        TriMesh::new(
            vec![
                [shift, 0.0, z],
                [1.0 + shift, 0.0, z],
                [1.0 + shift, 1.0, z],
                [shift, 1.0, z],
            ],
            vec![[0, 1, 2], [0, 2, 3]],
        )
    }

    #[test]
    fn point_triangle_distance_in_every_region() {
        let t = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let d = |p: [f64; 3]| point_triangle_squared(&p, &t).sqrt();
        assert_eq!(d([0.25, 0.25, 2.0]), 2.0); // face
        assert_eq!(d([-3.0, -4.0, 0.0]), 5.0); // vertex a
        assert_eq!(d([4.0, -4.0, 0.0]), 5.0); // vertex b
        assert_eq!(d([0.5, -2.0, 0.0]), 2.0); // edge ab
        assert_eq!(d([-2.0, 0.5, 0.0]), 2.0); // edge ac
        assert!((d([1.0, 1.0, 0.0]) - 0.5f64.sqrt()).abs() < 1e-15); // edge bc
                                                                     // A degenerate (collinear) triangle is its segment.
        let s = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
        assert_eq!(point_triangle_squared(&[1.5, 3.0, 0.0], &s), 9.0);
    }

    #[test]
    fn hausdorff_of_moved_and_identical_surfaces() {
        let a = square(0.0, 0.0);
        assert!(hausdorff(&a, &a) < 1e-15, "centroids round, vertices do not");
        // Lifted by 0.5: every sample is 0.5 from the other sheet.
        assert_eq!(hausdorff(&a, &square(0.5, 0.0)), 0.5);
        // Shifted sideways by 0.25 in its own plane: the overhanging edge is 0.25 away.
        assert_eq!(hausdorff(&a, &square(0.0, 0.25)), 0.25);
        // Symmetric.
        let (b, c) = (square(0.0, 0.0), square(0.3, 0.7));
        assert_eq!(hausdorff(&b, &c), hausdorff(&c, &b));
        assert_eq!(hausdorff(&a, &TriMesh::default()), f64::INFINITY);
    }

    /// The tree's answer equals the brute-force minimum on a mesh big enough to have
    /// many levels.
    #[test]
    fn tree_queries_match_brute_force() {
        let m = crate::mesh::families::icosphere(3);
        let tree = FaceTree::new(&m);
        let mut rng = 0x9e3779b97f4a7c15u64;
        for _ in 0..200 {
            let mut next = || {
                rng ^= rng << 13;
                rng ^= rng >> 7;
                rng ^= rng << 17;
                (rng >> 11) as f64 / (1u64 << 53) as f64 * 4.0 - 2.0
            };
            let p = [next(), next(), next()];
            let brute = (0..m.faces.len())
                .map(|f| point_triangle_squared(&p, &m.triangle(f)))
                .fold(f64::INFINITY, f64::min);
            assert_eq!(tree.distance_squared(&p), brute);
        }
    }

    /// The skipped samples (shared positions, the triangle-inequality bound) never
    /// change the result: equal to the maximum over every sample, queried by brute
    /// force, on a sphere with some vertices moved.
    #[test]
    fn skipping_samples_keeps_the_maximum() {
        let a = crate::mesh::families::icosphere(3);
        let mut b = a.clone();
        for (i, p) in b.positions.iter_mut().enumerate() {
            if i % 7 == 0 {
                let s = 1.0 + 0.05 * ((i % 5) as f64);
                *p = p.map(|c| c * s);
            }
        }
        let brute = |from: &TriMesh, to: &TriMesh| {
            let nearest = |p: &[f64; 3]| {
                (0..to.faces.len())
                    .map(|f| point_triangle_squared(p, &to.triangle(f)))
                    .fold(f64::INFINITY, f64::min)
                    .sqrt()
            };
            let v = from.positions.iter().map(nearest).fold(0.0, f64::max);
            let c = (0..from.faces.len())
                .map(|f| {
                    let t = from.triangle(f);
                    nearest(&[0, 1, 2].map(|d| (t[0][d] + t[1][d] + t[2][d]) / 3.0))
                })
                .fold(0.0, f64::max);
            v.max(c)
        };
        let want = brute(&a, &b).max(brute(&b, &a));
        assert!(want > 0.04);
        assert_eq!(hausdorff(&a, &b), want);
    }
}

//! Exact certificates that the faces around a vertex do not intersect each other.
//!
//! On a scanned surface about 97 % of the broad phase's candidate pairs are faces that
//! share a vertex (igea: 1.64 M of 1.69 M), and nearly all of them are fine. Rather than
//! test each such pair, we certify each vertex's whole star at once: project the star
//! onto a coordinate plane; if every face keeps the same non-zero orientation there and
//! the ring of neighbours winds exactly once around the vertex, the projected faces tile
//! the full angle around it as a proper fan. Projected faces then meet only along the
//! edges they share, and since each face projects injectively (non-zero projected
//! area), the 3-D faces meet only there too: no pair in the star intersects in the
//! sense of DESIGN.md. Every step is an exact sign (orient2d) or an exact coordinate
//! comparison, so the certificate is exact; where it fails (folds, boundary or
//! non-manifold vertices, degenerate faces), the pairs go to the exact pairwise test.
//!
//! Prior work: this is Volino and Magnenat-Thalmann's normal cone and contour test
//! ("Efficient self-collision detection on smoothly discretized surface animations
//! using geometrical shape regularity", Eurographics 1994) applied to one vertex star,
//! with the contour test made exact: a star whose faces all orient alike in one
//! projection and whose ring (its contour) winds once is embedded. Schvartzman, Pérez
//! and Otaduy ("Star-contours for efficient hierarchical self-collision detection",
//! SIGGRAPH 2010) test a contour by its star-shapedness about a point; a vertex star's
//! ring winding once around its centre with every face positive is exactly that
//! (star-shaped about the vertex). [`patch`](super::patch) applies the same test to
//! whole BVH subtrees.
//!
//! The ring order is topology only, built once per mesh from its [`Connectivity`] ([`Rings::new`]); the
//! certificate depends on the positions and is recomputed per query ([`Rings::certify`]),
//! which suits the flow (positions change every step, faces never).

use rayon::prelude::*;
use std::sync::atomic::{AtomicU8, Ordering};

use crate::mesh::{Connectivity, TriMesh};
use crate::predicates::{orient2d, project, Axis, Orientation};

/// For every vertex whose incident faces form one closed, consistently oriented fan,
/// its neighbours in fan order; for the others, their corners.
#[derive(Clone, Debug, Default)]
pub struct Rings {
    /// `ring[offset[v] .. offset[v + 1]]` are `v`'s neighbours `w_1 … w_k` with faces
    /// `(v, w_i, w_{i+1})` (cyclically) when `closed[v]`.
    offset: Vec<u32>,
    ring: Vec<u32>,
    /// Whether `v` has such a fan. Without one, `ring` holds, for each of `v`'s faces
    /// `(v, b, c)`, unordered, the vertex `b`.
    closed: Vec<bool>,
}

impl Rings {
    /// The fans of `mesh`'s vertices (topology only), from the corners at each vertex
    /// in `connectivity` (built from `mesh`).
    pub fn new(mesh: &TriMesh, connectivity: &Connectivity) -> Rings {
        let start = &connectivity.vertex_corners_start;
        let ends: Vec<[u32; 2]> = connectivity
            .vertex_corners
            .par_iter()
            .with_min_len(4096)
            .map(|&h| {
                let (f, k) = ((h / 3) as usize, (h % 3) as usize);
                let t = mesh.faces[f];
                [t[(k + 1) % 3], t[(k + 2) % 3]]
            })
            .collect();
        Rings::from_corner_ends(mesh, start, &ends)
    }

    /// [`Rings::new`] from the other two vertices `[b, c]` of every corner at each vertex
    /// (at vertex `a` of face `(a, b, c)`; `start`: `#V+1` offsets into `ends`, grouped
    /// as [`Connectivity::vertex_corners`]).
    pub(crate) fn from_corner_ends(
        mesh: &TriMesh,
        start: &[u32],
        ends: &[[u32; 2]],
    ) -> Rings {
        let nv = mesh.positions.len();
        let corners = ends;
        // Walk each vertex's ring edges into one cycle, in place: the ring has as many
        // entries as the vertex has corners, so it reuses the same offsets. Vertices go
        // in parallel chunks, each owning its slice of the array.
        let mut ring = vec![0u32; corners.len()];
        let mut closed = vec![false; nv];
        let chunk = nv.div_ceil(4 * rayon::current_num_threads()).max(1);
        let mut work = Vec::new();
        let mut rest: &mut [u32] = &mut ring;
        let mut rest_closed: &mut [bool] = &mut closed;
        let mut v0 = 0;
        while v0 < nv {
            let v1 = (v0 + chunk).min(nv);
            let len = (start[v1] - start[v0]) as usize;
            let (head, tail) = rest.split_at_mut(len);
            let (head_closed, tail_closed) = rest_closed.split_at_mut(v1 - v0);
            work.push((v0, v1, head, head_closed));
            (rest, rest_closed) = (tail, tail_closed);
            v0 = v1;
        }
        work.into_par_iter().for_each(|(v0, v1, out, out_closed)| {
            let base = start[v0] as usize;
            // At vertex `a` of face `(a, b, c)`, the directed ring edge `b → c`.
            let mut edges = Vec::new();
            for v in v0..v1 {
                let (lo, hi) = (start[v] as usize, start[v + 1] as usize);
                edges.clear();
                edges.extend(corners[lo..hi].iter().map(|&[b, c]| (b, c)));
                let slot = &mut out[lo - base..hi - base];
                out_closed[v - v0] = fan_cycle(v as u32, &edges, slot);
                if !out_closed[v - v0] {
                    for (s, &(b, _)) in slot.iter_mut().zip(&edges) {
                        *s = b;
                    }
                }
            }
        });
        Rings { offset: start.to_vec(), ring, closed }
    }

    /// The most faces at one vertex.
    pub(crate) fn max_valence(&self) -> usize {
        self.offset.windows(2).map(|w| (w[1] - w[0]) as usize).max().unwrap_or(0)
    }

    /// The fan of `v`, if it has one.
    #[inline]
    fn fan(&self, v: usize) -> Option<&[u32]> {
        let r = &self.ring[self.offset[v] as usize..self.offset[v + 1] as usize];
        self.closed[v].then_some(r)
    }

    /// For every vertex, whether its star is certified free of intersecting pairs at
    /// `positions` (see the module docs). `positions` must be those of the mesh the
    /// rings were built from, possibly moved.
    pub fn certify(&self, positions: &[[f64; 3]]) -> Vec<bool> {
        (0..self.offset.len() - 1)
            .into_par_iter()
            .map(|v| self.certificate(positions, v))
            .collect()
    }

    /// Whether `v` has a fan that is a proper fan at `positions`.
    #[inline]
    fn certificate(&self, positions: &[[f64; 3]], v: usize) -> bool {
        self.fan(v).is_some_and(|r| proper_fan(positions, v, r))
    }

    /// The certificates of [`Rings::certify`], each computed on first use: a query
    /// whose broad phase already skips most vertex stars (patch certificates) pays only
    /// for the vertices it asks about.
    pub(crate) fn lazy<'a>(&'a self, positions: &'a [[f64; 3]]) -> LazyCertificates<'a> {
        LazyCertificates {
            rings: self,
            positions,
            state: (0..self.offset.len() - 1).map(|_| AtomicU8::new(UNKNOWN)).collect(),
        }
    }
}

const UNKNOWN: u8 = 0;
const CERTIFIED: u8 = 1;
const NOT_CERTIFIED: u8 = 2;

/// Per-vertex star certificates computed on demand ([`Rings::lazy`]). Threads that race
/// on one vertex compute the same answer, so relaxed atomics suffice.
pub(crate) struct LazyCertificates<'a> {
    rings: &'a Rings,
    positions: &'a [[f64; 3]],
    state: Vec<AtomicU8>,
}

impl LazyCertificates<'_> {
    /// Whether `v`'s star is certified free of intersecting pairs.
    #[inline]
    pub(crate) fn get(&self, v: u32) -> bool {
        let s = &self.state[v as usize];
        match s.load(Ordering::Relaxed) {
            CERTIFIED => true,
            NOT_CERTIFIED => false,
            _ => {
                let c = self.rings.certificate(self.positions, v as usize);
                s.store(if c { CERTIFIED } else { NOT_CERTIFIED }, Ordering::Relaxed);
                c
            }
        }
    }
}

/// Writes the neighbours of `v` in fan order into `cycle` (one per ring edge) and
/// returns true, when its ring edges `b → c` chain into exactly one cycle through
/// distinct vertices other than `v`.
fn fan_cycle(v: u32, edges: &[(u32, u32)], cycle: &mut [u32]) -> bool {
    let k = edges.len();
    if k < 3 || edges.iter().any(|&(b, c)| b == v || c == v || b == c) {
        return false;
    }
    // The ring edge leaving each vertex: a scan for ordinary valences, a sorted copy
    // for a vertex of high valence (a fan of thousands of slivers would make the scan
    // quadratic).
    let sorted = (k > SCAN_MAX).then(|| {
        let mut e = edges.to_vec();
        e.sort_unstable_by_key(|x| x.0);
        e
    });
    if let Some(e) = &sorted {
        if e.windows(2).any(|w| w[0].0 == w[1].0) {
            return false;
        }
    }
    // The first ring edge leaving `at`. Taking the first is enough: the walk is a
    // function either way, so returning to `first` first at step k means the k
    // vertices visited are distinct; the k edges it used then have k distinct
    // sources, so they are all the edges, and no vertex has a second edge leaving it.
    let leaving = |at: u32| -> Option<(u32, u32)> {
        match &sorted {
            Some(e) => e.binary_search_by_key(&at, |x| x.0).ok().map(|i| e[i]),
            None => edges.iter().find(|x| x.0 == at).copied(),
        }
    };
    let first = edges[0].0;
    let mut at = first;
    for (i, slot) in cycle.iter_mut().enumerate() {
        if i > 0 && at == first {
            return false;
        }
        let Some((_, c)) = leaving(at) else {
            return false;
        };
        *slot = at;
        at = c;
    }
    at == first
}

/// Corner lists up to this long are searched by a linear scan; longer ones are sorted.
const SCAN_MAX: usize = 16;

/// Whether the fan `ring` around `v` projects onto a proper fan along some coordinate
/// axis. The dominant axis of the float area-weighted normal is tried first (only a
/// choice of plane, not a decision: the test is exact in any plane); the other two are
/// tried when it fails, since a convex corner can be a proper fan along one axis only.
fn proper_fan(positions: &[[f64; 3]], v: usize, ring: &[u32]) -> bool {
    let p = |i: u32| &positions[i as usize];
    let c = &positions[v];
    let mut n = [0.0f64; 3];
    for i in 0..ring.len() {
        let (a, b) = (p(ring[i]), p(ring[(i + 1) % ring.len()]));
        let u = [a[0] - c[0], a[1] - c[1], a[2] - c[2]];
        let w = [b[0] - c[0], b[1] - c[1], b[2] - c[2]];
        n[0] += u[1] * w[2] - u[2] * w[1];
        n[1] += u[2] * w[0] - u[0] * w[2];
        n[2] += u[0] * w[1] - u[1] * w[0];
    }
    let first = if n[0].abs() >= n[1].abs() && n[0].abs() >= n[2].abs() {
        Axis::X
    } else if n[1].abs() >= n[2].abs() {
        Axis::Y
    } else {
        Axis::Z
    };
    proper_fan_along(positions, v, ring, first)
        || Axis::ALL
            .iter()
            .any(|&a| a != first && proper_fan_along(positions, v, ring, a))
}

/// The exact fan test in the projection that drops `axis`: every face `(v, w_i,
/// w_{i+1})` with the same non-zero orientation, and the ring winding once around `v`.
fn proper_fan_along(positions: &[[f64; 3]], v: usize, ring: &[u32], axis: Axis) -> bool {
    let p = |i: u32| project(&positions[i as usize], axis);
    let c = project(&positions[v], axis);
    let mut sign = Orientation::Zero;
    let mut winding = 0i32;
    let mut a = p(ring[0]);
    for i in 0..ring.len() {
        let b = p(ring[(i + 1) % ring.len()]);
        let o = orient2d(&c, &a, &b);
        if o == Orientation::Zero || (sign != Orientation::Zero && o != sign) {
            return false;
        }
        sign = o;
        // Crossings of the ray from `c` towards +first coordinate: the edge's ends lie
        // on opposite sides of the line through `c` parallel to that axis (half-open,
        // so an end on the line counts once), and the crossing is right of `c`, which
        // for an edge oriented like its face means going up with the face positive or
        // down with it negative.
        if a[1] <= c[1] && b[1] > c[1] && o == Orientation::Positive {
            winding += 1;
        } else if b[1] <= c[1] && a[1] > c[1] && o == Orientation::Negative {
            winding -= 1;
        }
        a = b;
    }
    winding.abs() == 1
}

#[cfg(test)]
mod tests {
    use super::*;

    fn certify(m: &TriMesh) -> Vec<bool> {
        Rings::new(m, &Connectivity::new(m)).certify(&m.positions)
    }

    /// A square pyramid's apex over a flat ring of 4, plus the base quad.
    fn pyramid(apex_z: f64) -> TriMesh {
        TriMesh::new(
            vec![
                [0.0, 0.0, apex_z],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [-1.0, 0.0, 0.0],
                [0.0, -1.0, 0.0],
            ],
            vec![[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 1], [1, 4, 3], [1, 3, 2]],
        )
    }

    #[test]
    fn convex_vertices_are_certified() {
        let c = certify(&pyramid(1.0));
        assert!(c[0], "apex");
        // A tilted apex: still a proper fan along z.
        let mut m = pyramid(1.0);
        m.positions[0] = [0.3, -0.2, 0.7];
        assert!(certify(&m)[0]);
    }

    #[test]
    fn a_flat_apex_is_certified_and_a_doubly_wound_ring_is_not() {
        // Apex in the plane of its ring: still a proper fan (coplanar neighbours that
        // don't overlap do not intersect).
        assert!(certify(&pyramid(0.0))[0]);
        // A ring that winds twice around its centre: faces overlap in projection.
        let mut positions = vec![[0.0, 0.0, 0.0]];
        let k = 6;
        for i in 0..k {
            let t = 4.0 * std::f64::consts::PI * i as f64 / k as f64;
            positions.push([t.cos(), t.sin(), 0.1 * i as f64]);
        }
        let faces = (0..k).map(|i| [0, 1 + i, 1 + (i + 1) % k]).collect();
        let m = TriMesh::new(positions, faces);
        assert!(!certify(&m)[0]);
    }

    #[test]
    fn folded_and_boundary_vertices_are_not_certified() {
        // Flip one face of the pyramid's fan: orientation changes sign.
        let mut m = pyramid(1.0);
        m.faces[0].swap(1, 2);
        assert!(!certify(&m)[0]);
        // Remove a face: vertex 0's fan is open.
        let mut m = pyramid(1.0);
        m.faces.remove(0);
        assert!(!certify(&m)[0]);
    }

    #[test]
    fn degenerate_faces_are_not_certified() {
        // The apex on the segment between two ring vertices: a zero-area face in 3-D,
        // so zero area in every projection.
        let mut m = pyramid(1.0);
        m.positions[0] = [0.5, 0.5, 0.0];
        assert!(!certify(&m)[0]);
    }
}

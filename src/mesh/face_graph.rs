//! The part of the connectivity the exact intersection test reads, built on its own
//! when nothing else needs the rest: vertex → corners (CSR), the face adjacency across
//! oriented manifold edges and per-face component ids, exactly as
//! [`Connectivity`](super::Connectivity) has them.
//!
//! [`Connectivity::new`](super::Connectivity::new) sorts every face side into edges
//! and runs three union–finds (faces, fans, boundary) for the statistics; a standalone
//! [`SelfIntersector::new`](crate::intersect::SelfIntersector::new) needs none of the
//! edge lists, fans or loops. Here the edges are found through the corner lists
//! instead: the sides on edge `{u, v}` are the sides leaving or entering the endpoint
//! with fewer corners (so a fan of 20 000 slivers around one vertex costs its rim's
//! valence per side, not the centre's). On igea this takes about a quarter of the full
//! connectivity's time (BENCHMARKS.md, #7).

use super::{Connectivity, TriMesh, NONE};

/// The arrays of [`Connectivity`] the intersection test reads (same shapes, same
/// values).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct FaceGraph {
    /// `#V+1` offsets into `vertex_corners`.
    pub vertex_corners_start: Vec<u32>,
    /// The corners `3f + k` at each vertex, increasing.
    pub vertex_corners: Vec<u32>,
    /// `#F×3`: the face across side `k` (`f[k] → f[k+1]`) when that edge has exactly
    /// two sides, in opposite directions; else [`NONE`].
    pub face_adjacency: Vec<[u32; 3]>,
    /// `#F` component ids (faces connected through shared edges), numbered by first
    /// appearance in face order.
    pub face_components: Vec<u32>,
}

/// A borrowed [`FaceGraph`], from either builder.
#[derive(Clone, Copy, Debug)]
pub struct FaceGraphRef<'a> {
    /// See [`FaceGraph::vertex_corners_start`].
    pub vertex_corners_start: &'a [u32],
    /// See [`FaceGraph::vertex_corners`].
    pub vertex_corners: &'a [u32],
    /// See [`FaceGraph::face_adjacency`].
    pub face_adjacency: &'a [[u32; 3]],
    /// See [`FaceGraph::face_components`].
    pub face_components: &'a [u32],
}

impl FaceGraph {
    /// The face graph of `mesh` (faces index `mesh.positions`).
    pub fn new(mesh: &TriMesh) -> FaceGraph {
        let nv = mesh.positions.len();
        let faces = &mesh.faces;
        let nf = faces.len();
        let mut start = vec![0u32; nv + 1];
        for f in faces {
            for &v in f {
                start[v as usize + 1] += 1;
            }
        }
        for i in 0..nv {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut corners = vec![0u32; start[nv] as usize];
        for (fi, f) in faces.iter().enumerate() {
            for (k, &v) in f.iter().enumerate() {
                let slot = &mut fill[v as usize];
                corners[*slot as usize] = 3 * fi as u32 + k as u32;
                *slot += 1;
            }
        }
        drop(fill);

        let mut parent: Vec<u32> = (0..nf as u32).collect();
        let mut adjacency = vec![[NONE; 3]; nf];
        let mut on_edge: Vec<(u32, bool)> = Vec::new();
        for (fi, f) in faces.iter().enumerate() {
            for k in 0..3 {
                let (u, v) = (f[k], f[(k + 1) % 3]);
                if u == v {
                    continue;
                }
                // Scan the endpoint with fewer corners.
                let (a, b) = {
                    let deg = |x: u32| start[x as usize + 1] - start[x as usize];
                    if deg(u) <= deg(v) {
                        (u, v)
                    } else {
                        (v, u)
                    }
                };
                on_edge.clear();
                let at_a =
                    &corners[start[a as usize] as usize..start[a as usize + 1] as usize];
                for &c in at_a {
                    let (g, j) = (c / 3, (c % 3) as usize);
                    let gf = faces[g as usize];
                    // The side leaving `a` at this corner, and the one entering it.
                    if gf[(j + 1) % 3] == b {
                        on_edge.push((3 * g + j as u32, a == u));
                    }
                    if gf[(j + 2) % 3] == b {
                        on_edge.push((3 * g + ((j + 2) % 3) as u32, a != u));
                    }
                }
                for &(h, _) in &on_edge {
                    union(&mut parent, fi as u32, h / 3);
                }
                // `on_edge` holds every side on {u, v}, each once (a side is found at
                // the corner it leaves from or at the one it enters, never both: the
                // two are different corners of its face unless u == v).
                if on_edge.len() == 2 && on_edge[0].1 != on_edge[1].1 {
                    let me = 3 * fi as u32 + k as u32;
                    if let Some(&(other, _)) = on_edge.iter().find(|(h, _)| *h != me) {
                        adjacency[fi][k] = other / 3;
                    }
                }
            }
        }
        let mut id = vec![NONE; nf];
        let mut components = vec![0u32; nf];
        let mut next = 0u32;
        for f in 0..nf {
            let root = find(&mut parent, f as u32) as usize;
            if id[root] == NONE {
                id[root] = next;
                next += 1;
            }
            components[f] = id[root];
        }
        FaceGraph {
            vertex_corners_start: start,
            vertex_corners: corners,
            face_adjacency: adjacency,
            face_components: components,
        }
    }

    /// This graph, borrowed.
    pub fn as_ref(&self) -> FaceGraphRef<'_> {
        FaceGraphRef {
            vertex_corners_start: &self.vertex_corners_start,
            vertex_corners: &self.vertex_corners,
            face_adjacency: &self.face_adjacency,
            face_components: &self.face_components,
        }
    }
}

impl Connectivity {
    /// The arrays the intersection test reads, borrowed.
    pub fn face_graph(&self) -> FaceGraphRef<'_> {
        FaceGraphRef {
            vertex_corners_start: &self.vertex_corners_start,
            vertex_corners: &self.vertex_corners,
            face_adjacency: &self.face_adjacency,
            face_components: &self.face_components,
        }
    }
}

fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let grand = parent[parent[x as usize] as usize];
        parent[x as usize] = grand;
        x = grand;
    }
    x
}

/// Union by index (the smaller root wins), as the full connectivity's union–find.
fn union(parent: &mut [u32], a: u32, b: u32) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    if ra != rb {
        let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
        parent[hi as usize] = lo;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::families;

    #[test]
    fn equals_the_full_connectivity_on_every_family() {
        let mut all = families::all();
        all.extend(families::flow_families());
        for (name, m) in all {
            let g = FaceGraph::new(&m);
            let c = Connectivity::new(&m);
            let r = c.face_graph();
            assert_eq!(g.vertex_corners_start, r.vertex_corners_start, "{name}");
            assert_eq!(g.vertex_corners, r.vertex_corners, "{name}");
            assert_eq!(g.face_adjacency, r.face_adjacency, "{name}: adjacency");
            assert_eq!(g.face_components, r.face_components, "{name}: components");
        }
    }
}

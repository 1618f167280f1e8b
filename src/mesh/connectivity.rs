//! The connectivity of a triangle mesh, computed once and handed on as arrays (libigl
//! `edges.h`, `facet_components.h`, `boundary_loop.h`, `triangle_triangle_adjacency.h`):
//! statistics ([`super::mesh_stats`]), the self-intersection certificates
//! ([`crate::intersect`]) and the flow's cleaning all read the same [`Connectivity`].
//!
//! One fused pass builds it. Two counting sorts run over the faces side by side: the
//! face sides `u → v` bucketed at their smaller vertex (edges: each bucket sorted by the
//! other end, so the edges come out lexicographically sorted), and the corners bucketed
//! at their vertex (vertex fans). Each edge's sides then tell boundary (1 side),
//! manifold (2) and non-manifold (> 2) edges and, for manifold edges, whether the two
//! faces traverse it in opposite directions (consistently oriented: then the faces are
//! adjacent across it); union–find over faces gives the components. Beside that
//! sequential edge pass, each vertex's corners are joined across its two-sided edges
//! (a small union–find per vertex, vertices in parallel), so a vertex with more than
//! one fan (a "bowtie") is non-manifold even when all its edges are manifold.
//!
//! Vocabulary: corner `3f + k` is corner `k` of face `f`; side (half-edge) `3f + k`
//! runs from corner `k` to corner `k + 1 (mod 3)`.

use rayon::prelude::*;

use super::TriMesh;

/// "None" in the index arrays of [`Connectivity`].
pub const NONE: u32 = u32::MAX;

/// Connectivity counts of a mesh (DESIGN.md "Semantics").
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Topology {
    /// Distinct undirected edges (sides `u → u` of a face with a repeated index are not
    /// edges).
    pub edges: usize,
    /// Edges with one side.
    pub boundary_edges: usize,
    /// Connected components of the boundary-edge graph.
    pub boundary_loops: usize,
    /// Edges with more than two sides.
    pub non_manifold_edges: usize,
    /// Vertices on a non-manifold edge or with more than one fan of faces.
    pub non_manifold_vertices: usize,
    /// Edges with two sides in the same direction.
    pub inconsistent_edges: usize,
    /// Faces connected through shared edges.
    pub components: usize,
    /// V − E + F.
    pub euler_characteristic: i64,
    /// Σ over components of (2 − χ_c)/2, when every χ_c is even.
    pub genus_sum: Option<i64>,
    /// Faces whose vertex set repeats an earlier face's.
    pub duplicate_faces: usize,
    /// Every edge is traversed as often in one direction as in the other: the faces
    /// form a 2-cycle, so the divergence-theorem volume does not depend on the origin.
    pub balanced: bool,
}

/// Everything meshfix derives from a mesh's faces alone (no positions), as arrays.
///
/// Shapes use libigl's vocabulary: `#V` vertices (`positions.len()`), `#F` faces, `#E`
/// edges, `#B` boundary edges. Built by [`Connectivity::new`]; valid as long as the
/// faces do not change (positions may).
#[derive(Clone, Debug, Default)]
pub struct Connectivity {
    /// `#E×2` undirected edges `[u, v]` with `u < v`, sorted lexicographically.
    pub edges: Vec<[u32; 2]>,
    /// `#E+1` offsets: the sides of edge `e` are
    /// `edge_sides[edge_sides_start[e] .. edge_sides_start[e + 1]]`.
    pub edge_sides_start: Vec<u32>,
    /// The sides (half-edges `3f + k`) of every edge, grouped by edge, each group in
    /// increasing order.
    pub edge_sides: Vec<u32>,
    /// `#F×3`: the edge of side `k` of face `f` (`f[k] → f[k+1]`), or [`NONE`] for a
    /// side `u → u` of a face with a repeated index.
    pub face_edges: Vec<[u32; 3]>,
    /// `#F×3`: the face across side `k` of face `f`, when that edge has exactly two
    /// sides running in opposite directions (manifold and consistently oriented there;
    /// the face may be `f` itself for a face with a repeated index); [`NONE`] otherwise
    /// (libigl `triangle_triangle_adjacency`'s `TT`, restricted to oriented edges).
    pub face_adjacency: Vec<[u32; 3]>,
    /// `#F`: the connected component of every face (connected through shared edges),
    /// numbered `0 ..` in order of each component's first face (libigl
    /// `facet_components`' `C`).
    pub face_components: Vec<u32>,
    /// `#B`: the edges with exactly one side, increasing.
    pub boundary_edges: Vec<u32>,
    /// `#B`: the boundary loop of each of `boundary_edges` (a connected component of
    /// the boundary-edge graph), numbered `0 ..` in order of first appearance.
    pub boundary_loop_ids: Vec<u32>,
    /// `#V+1` offsets: the corners at vertex `v` are
    /// `vertex_corners[vertex_corners_start[v] .. vertex_corners_start[v + 1]]`.
    pub vertex_corners_start: Vec<u32>,
    /// The corners (`3f + k`) at every vertex, grouped by vertex, each group in
    /// increasing order.
    pub vertex_corners: Vec<u32>,
    /// Faces whose vertex set repeats an earlier face's (the later copies), increasing.
    pub duplicate_faces: Vec<u32>,
    /// Faces with a repeated index (`f[i] == f[j]` for some `i ≠ j`), increasing.
    pub repeated_index_faces: Vec<u32>,
    /// The counts of DESIGN.md's `MeshStats`.
    pub topology: Topology,
}

/// Union–find with path halving and union by index (deterministic).
struct UnionFind(Vec<u32>);

impl UnionFind {
    fn new(n: usize) -> Self {
        UnionFind((0..n as u32).collect())
    }

    #[inline]
    fn find(&mut self, mut x: u32) -> u32 {
        while self.0[x as usize] != x {
            let grand = self.0[self.0[x as usize] as usize];
            self.0[x as usize] = grand;
            x = grand;
        }
        x
    }

    #[inline]
    fn union(&mut self, a: u32, b: u32) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            // Attach the larger root under the smaller: roots are the least member.
            let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
            self.0[hi as usize] = lo;
        }
    }
}

/// One face side `u → v` stored in the bucket of `min(u, v)`.
#[derive(Clone, Copy)]
struct Side {
    /// `max(u, v)`.
    other: u32,
    /// The half-edge `3 × face + k`, from corner `k` to corner `k + 1 (mod 3)`.
    half_edge: u32,
    /// Whether the side runs from the smaller to the larger vertex.
    forward: bool,
}

impl Connectivity {
    /// The connectivity of `mesh`'s faces, which index `mesh.positions` (all of which
    /// must be referenced for `euler_characteristic` to be meaningful, as after
    /// [`super::weld`]).
    pub fn new(mesh: &TriMesh) -> Connectivity {
        let nv = mesh.positions.len();
        let nf = mesh.faces.len();
        let faces = &mesh.faces;

        // The two counting sorts are independent, and so are the edge pass (sequential:
        // edge numbering and union–find) and the vertex fans (per vertex, in parallel
        // chunks): each pair runs side by side.
        let ((start, mut sides, repeated_index_faces), (corner_start, vertex_corners)) =
            rayon::join(|| sort_sides(faces, nv), || sort_corners(faces, nv));
        let (edge_pass, several_fans) = rayon::join(
            || EdgePass::run(faces, &start, &mut sides),
            || several_fans(faces, &corner_start, &vertex_corners),
        );
        let EdgePass {
            mut topo,
            mut face_sets,
            mut boundary_graph,
            on_non_manifold_edge,
            edges,
            edge_sides_start,
            face_edges,
            face_adjacency,
            boundary_edges,
            mut duplicate_faces,
            unbalanced,
        } = edge_pass;
        let edge_sides: Vec<u32> = sides.iter().map(|s| s.half_edge).collect();
        drop(sides);
        topo.edges = edges.len();
        topo.boundary_edges = boundary_edges.len();

        topo.non_manifold_vertices =
            (0..nv).filter(|&v| several_fans[v] || on_non_manifold_edge[v]).count();

        // Boundary loops: the components of the boundary-edge graph, numbered by first
        // appearance among the (sorted) boundary edges.
        let mut loop_id = vec![NONE; nv];
        let boundary_loop_ids: Vec<u32> = boundary_edges
            .iter()
            .map(|&e| {
                let root = boundary_graph.find(edges[e as usize][0]) as usize;
                if loop_id[root] == NONE {
                    loop_id[root] = topo.boundary_loops as u32;
                    topo.boundary_loops += 1;
                }
                loop_id[root]
            })
            .collect();
        drop(loop_id);

        // Components and their Euler characteristics. A vertex belongs to the component
        // of its first face; that is exact whenever genus is asked for (manifold
        // meshes), where a vertex's faces all lie in one component.
        let mut face_components = vec![0u32; nf];
        let mut component_id = vec![NONE; nf];
        for f in 0..nf {
            let root = face_sets.find(f as u32) as usize;
            if component_id[root] == NONE {
                component_id[root] = topo.components as u32;
                topo.components += 1;
            }
            face_components[f] = component_id[root];
        }
        drop(component_id);
        let mut chi = vec![0i64; topo.components];
        for &c in &face_components {
            chi[c as usize] += 1;
        }
        let mut referenced = 0usize;
        for v in 0..nv {
            let (lo, hi) = (corner_start[v] as usize, corner_start[v + 1] as usize);
            if lo < hi {
                referenced += 1;
                chi[face_components[(vertex_corners[lo] / 3) as usize] as usize] += 1;
            }
        }
        for e in 0..edges.len() {
            let h = edge_sides[edge_sides_start[e] as usize];
            chi[face_components[(h / 3) as usize] as usize] -= 1;
        }
        topo.euler_characteristic = referenced as i64 - topo.edges as i64 + nf as i64;
        topo.genus_sum = chi.iter().try_fold(0i64, |g, &c| {
            if (2 - c) % 2 == 0 {
                Some(g + (2 - c) / 2)
            } else {
                None
            }
        });
        point_face_duplicates(faces, &repeated_index_faces, &mut duplicate_faces);
        duplicate_faces.sort_unstable();
        topo.duplicate_faces = duplicate_faces.len();
        topo.balanced = !unbalanced;
        Connectivity {
            edges,
            edge_sides_start,
            edge_sides,
            face_edges,
            face_adjacency,
            face_components,
            boundary_edges,
            boundary_loop_ids,
            vertex_corners_start: corner_start,
            vertex_corners,
            duplicate_faces,
            repeated_index_faces,
            topology: topo,
        }
    }

    // The accessors below are library API for the arrays' readers (the flow's
    // cleaning walks edges and vertex fans with them).

    /// The sides (half-edges `3f + k`) of edge `e`.
    #[inline]
    pub fn sides_of_edge(&self, e: usize) -> &[u32] {
        &self.edge_sides
            [self.edge_sides_start[e] as usize..self.edge_sides_start[e + 1] as usize]
    }

    /// The corners (`3f + k`) at vertex `v`, in increasing order.
    #[inline]
    pub fn corners_of_vertex(&self, v: usize) -> &[u32] {
        &self.vertex_corners[self.vertex_corners_start[v] as usize
            ..self.vertex_corners_start[v + 1] as usize]
    }

    /// The number of vertices these arrays were built for (`#V`).
    #[inline]
    pub fn vertex_count(&self) -> usize {
        self.vertex_corners_start.len().saturating_sub(1)
    }

    /// The number of faces these arrays were built for (`#F`).
    #[inline]
    pub fn face_count(&self) -> usize {
        self.face_components.len()
    }
}

/// The face sides `u → v` (`u ≠ v`) bucketed at `min(u, v)` (a counting sort over the
/// faces): the `#V+1` bucket offsets, the sides, and the faces with a repeated index.
fn sort_sides(faces: &[[u32; 3]], nv: usize) -> (Vec<u32>, Vec<Side>, Vec<u32>) {
    let mut start = vec![0u32; nv + 1];
    let mut repeated_index_faces = Vec::new();
    for (fi, f) in faces.iter().enumerate() {
        for k in 0..3 {
            let (u, v) = (f[k], f[(k + 1) % 3]);
            if u != v {
                start[u.min(v) as usize + 1] += 1;
            }
        }
        if f[0] == f[1] || f[1] == f[2] || f[2] == f[0] {
            repeated_index_faces.push(fi as u32);
        }
    }
    for i in 0..nv {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut sides =
        vec![Side { other: 0, half_edge: 0, forward: false }; start[nv] as usize];
    for (fi, f) in faces.iter().enumerate() {
        for k in 0..3 {
            let (u, v) = (f[k], f[(k + 1) % 3]);
            if u != v {
                let slot = &mut fill[u.min(v) as usize];
                sides[*slot as usize] = Side {
                    other: u.max(v),
                    half_edge: 3 * fi as u32 + k as u32,
                    forward: u < v,
                };
                *slot += 1;
            }
        }
    }
    (start, sides, repeated_index_faces)
}

/// The corners `3f + k` bucketed at their vertex (a counting sort over the faces, so
/// each bucket is increasing): the `#V+1` offsets and the corners.
pub(crate) fn sort_corners(faces: &[[u32; 3]], nv: usize) -> (Vec<u32>, Vec<u32>) {
    let (start, corners, _) = corner_sort(faces, nv, false);
    (start, corners)
}

/// [`sort_corners`], with each corner's two other vertices `[b, c]` (at vertex `a` of
/// face `(a, b, c)`) stored beside it, so that scans of a vertex's corners read one
/// contiguous slice instead of the faces.
pub(crate) fn sort_corners_with_ends(
    faces: &[[u32; 3]],
    nv: usize,
) -> (Vec<u32>, Vec<u32>, Vec<[u32; 2]>) {
    corner_sort(faces, nv, true)
}

/// The counting sort of [`sort_corners`], filling the corners' ends too when `ends`
/// (else that array is empty).
fn corner_sort(
    faces: &[[u32; 3]],
    nv: usize,
    ends: bool,
) -> (Vec<u32>, Vec<u32>, Vec<[u32; 2]>) {
    let mut start = vec![0u32; nv + 1];
    for f in faces {
        for &u in f {
            start[u as usize + 1] += 1;
        }
    }
    for i in 0..nv {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut corners = vec![0u32; start[nv] as usize];
    let mut corner_ends = vec![[0u32; 2]; if ends { start[nv] as usize } else { 0 }];
    for (fi, f) in faces.iter().enumerate() {
        for (k, &u) in f.iter().enumerate() {
            let slot = &mut fill[u as usize];
            corners[*slot as usize] = 3 * fi as u32 + k as u32;
            if ends {
                corner_ends[*slot as usize] = [f[(k + 1) % 3], f[(k + 2) % 3]];
            }
            *slot += 1;
        }
    }
    (start, corners, corner_ends)
}

/// [`Connectivity::face_adjacency`] from the corners at each vertex alone (offsets
/// `start`, corners `corners`, as [`sort_corners`] makes them), each face in parallel:
/// the sides of edge `{u, v}` are the sides between `u` and `v` of the faces at `u`
/// (each seen from exactly one of its corners at `u`), so a scan of `u`'s corners
/// finds them. For the intersection test, which needs no edge numbering: a fraction
/// of [`Connectivity::new`]'s work.
pub(crate) fn face_adjacency_from_corners(
    faces: &[[u32; 3]],
    start: &[u32],
    corners: &[u32],
    ends: &[[u32; 2]],
) -> Vec<[u32; 3]> {
    use std::sync::atomic::{AtomicU32, Ordering};
    let nv = start.len() - 1;
    let adjacency: Vec<AtomicU32> =
        (0..3 * faces.len()).map(|_| AtomicU32::new(NONE)).collect();
    // Each edge {u, v} is settled once, from its smaller end u, which writes the
    // entries of both its sides (no other vertex writes them).
    (0..nv).into_par_iter().with_min_len(1024).for_each(|u| {
        let (lo, hi) = (start[u] as usize, start[u + 1] as usize);
        let u = u as u32;
        for s in lo..hi {
            let v = ends[s][0];
            if v <= u {
                continue;
            }
            // The sides between u and v: count them and remember a forward (u → v) and
            // a backward (v → u) one, as half-edges.
            let (mut sides, mut forward, mut backward) = (0u32, NONE, NONE);
            for t in lo..hi {
                let [b, c] = ends[t];
                let (g, j) = (corners[t] / 3, corners[t] % 3);
                if b == v {
                    sides += 1;
                    forward = 3 * g + j;
                }
                if c == v {
                    sides += 1;
                    backward = 3 * g + (j + 2) % 3;
                }
            }
            // Settled at the first forward side of the edge only.
            if sides == 2
                && forward != NONE
                && backward != NONE
                && corners[s] / 3 == forward / 3
                && corners[s] % 3 == forward % 3
            {
                adjacency[forward as usize].store(backward / 3, Ordering::Relaxed);
                adjacency[backward as usize].store(forward / 3, Ordering::Relaxed);
            }
        }
    });
    adjacency
        .chunks(3)
        .map(|c| std::array::from_fn(|k| c[k].load(Ordering::Relaxed)))
        .collect()
}

/// What the sequential pass over the edges finds (see [`EdgePass::run`]).
struct EdgePass {
    topo: Topology,
    face_sets: UnionFind,
    boundary_graph: UnionFind,
    on_non_manifold_edge: Vec<bool>,
    edges: Vec<[u32; 2]>,
    edge_sides_start: Vec<u32>,
    face_edges: Vec<[u32; 3]>,
    face_adjacency: Vec<[u32; 3]>,
    boundary_edges: Vec<u32>,
    duplicate_faces: Vec<u32>,
    unbalanced: bool,
}

impl EdgePass {
    /// Sorts each bucket of `sides` (offsets `start`, from [`sort_sides`]) by its other
    /// end, so the edges come out lexicographically sorted, and walks the edges:
    /// numbering, face edges and adjacency, boundary, non-manifold and inconsistent
    /// edges, duplicate faces, and the union–find of faces into components.
    fn run(faces: &[[u32; 3]], start: &[u32], sides: &mut [Side]) -> EdgePass {
        let nv = start.len() - 1;
        let nf = faces.len();
        let mut topo = Topology::default();
        let mut face_sets = UnionFind::new(nf);
        let mut boundary_graph = UnionFind::new(nv);
        let mut on_non_manifold_edge = vec![false; nv];
        let mut edges = Vec::with_capacity(sides.len() / 2 + 1);
        let mut edge_sides_start = Vec::with_capacity(sides.len() / 2 + 2);
        let mut face_edges = vec![[NONE; 3]; nf];
        let mut face_adjacency = vec![[NONE; 3]; nf];
        let mut boundary_edges = Vec::new();
        let mut duplicate_faces = Vec::new();
        let mut unbalanced = false;
        for u in 0..nv {
            let bucket = &mut sides[start[u] as usize..start[u + 1] as usize];
            bucket.sort_unstable_by_key(|s| (s.other, s.half_edge));
            let bucket_start = start[u];
            let u = u as u32;
            let mut i = 0;
            while i < bucket.len() {
                let v = bucket[i].other;
                let mut j = i + 1;
                while j < bucket.len() && bucket[j].other == v {
                    j += 1;
                }
                let edge = &bucket[i..j];
                let e = edges.len() as u32;
                edges.push([u, v]);
                edge_sides_start.push(bucket_start + i as u32);
                for s in edge {
                    face_edges[(s.half_edge / 3) as usize][(s.half_edge % 3) as usize] =
                        e;
                }
                let forward = edge.iter().filter(|s| s.forward).count();
                unbalanced |= 2 * forward != edge.len();
                if edge.len() > 1 {
                    duplicates_at_edge(faces, edge, u, v, &mut duplicate_faces);
                }
                for s in &edge[1..] {
                    face_sets.union(edge[0].half_edge / 3, s.half_edge / 3);
                }
                match edge.len() {
                    1 => {
                        boundary_edges.push(e);
                        boundary_graph.union(u, v);
                    }
                    2 => {
                        let (a, b) = (edge[0].half_edge, edge[1].half_edge);
                        if edge[0].forward == edge[1].forward {
                            topo.inconsistent_edges += 1;
                        } else {
                            face_adjacency[(a / 3) as usize][(a % 3) as usize] = b / 3;
                            face_adjacency[(b / 3) as usize][(b % 3) as usize] = a / 3;
                        }
                    }
                    _ => {
                        topo.non_manifold_edges += 1;
                        on_non_manifold_edge[u as usize] = true;
                        on_non_manifold_edge[v as usize] = true;
                    }
                }
                i = j;
            }
        }
        edge_sides_start.push(sides.len() as u32);
        EdgePass {
            topo,
            face_sets,
            boundary_graph,
            on_non_manifold_edge,
            edges,
            edge_sides_start,
            face_edges,
            face_adjacency,
            boundary_edges,
            duplicate_faces,
            unbalanced,
        }
    }
}

/// For every vertex, whether its faces form more than one fan: its corners, joined
/// across the edges at it that have exactly two sides, fall into more than one class.
/// Each vertex is settled from its own corners alone (an edge `{v, w}`'s sides are the
/// sides between `v` and `w` of the faces at `v`, each seen from exactly one of its
/// corners at `v`), so vertices run in parallel chunks.
fn several_fans(faces: &[[u32; 3]], start: &[u32], corners: &[u32]) -> Vec<bool> {
    let nv = start.len() - 1;
    let chunk = nv.div_ceil(4 * rayon::current_num_threads()).max(1);
    let mut out = vec![false; nv];
    out.par_chunks_mut(chunk).enumerate().for_each(|(c, out)| {
        let v0 = c * chunk;
        // `(w, i)`: a side between the vertex and `w`, seen from its local corner `i`.
        let mut ends: Vec<(u32, u32)> = Vec::new();
        let mut parent: Vec<u32> = Vec::new();
        for (dv, several) in out.iter_mut().enumerate() {
            let v = (v0 + dv) as u32;
            let at = &corners[start[v as usize] as usize..start[v as usize + 1] as usize];
            if at.len() < 2 {
                continue;
            }
            ends.clear();
            for (i, &h) in at.iter().enumerate() {
                let t = faces[(h / 3) as usize];
                let k = (h % 3) as usize;
                // The side leaving the corner (`v → a`) and the one entering it (`b → v`).
                let (a, b) = (t[(k + 1) % 3], t[(k + 2) % 3]);
                if a != v {
                    ends.push((a, i as u32));
                }
                if b != v {
                    ends.push((b, i as u32));
                }
            }
            ends.sort_unstable();
            parent.clear();
            parent.extend(0..at.len() as u32);
            let root = |parent: &mut Vec<u32>, mut x: u32| {
                while parent[x as usize] != x {
                    x = parent[x as usize];
                }
                x
            };
            let mut i = 0;
            while i < ends.len() {
                let mut j = i + 1;
                while j < ends.len() && ends[j].0 == ends[i].0 {
                    j += 1;
                }
                if j - i == 2 {
                    let (ra, rb) =
                        (root(&mut parent, ends[i].1), root(&mut parent, ends[i + 1].1));
                    if ra != rb {
                        parent[ra.max(rb) as usize] = ra.min(rb);
                    }
                }
                i = j;
            }
            *several = (1..at.len() as u32).any(|x| root(&mut parent, x) != 0);
        }
    });
    out
}

/// A face's vertices, sorted.
#[inline]
fn sorted(f: [u32; 3]) -> [u32; 3] {
    let mut s = f;
    s.sort_unstable();
    s
}

/// Pushes the duplicate faces found at edge `{u, v}` (`u < v`) whose sides are `edge`:
/// a face that repeats an earlier face's vertex set shares every edge with it, so it is
/// found at its "home" edge (its two smallest distinct vertices) by comparing it with
/// the few other faces on that edge. Looking only at the home edge finds each copy once.
fn duplicates_at_edge(
    faces: &[[u32; 3]],
    edge: &[Side],
    u: u32,
    v: u32,
    out: &mut Vec<u32>,
) {
    // Two copies share the vertex opposite this edge too: on the usual two-sided edge,
    // different opposite vertices settle it without sorting anything.
    if let [s, t] = edge {
        let opposite = |h: u32| faces[(h / 3) as usize][((h + 2) % 3) as usize];
        if opposite(s.half_edge) != opposite(t.half_edge) {
            return;
        }
    }
    for (k, s) in edge.iter().enumerate() {
        let f = s.half_edge / 3;
        let key = sorted(faces[f as usize]);
        let home = if key[0] != key[1] { (key[0], key[1]) } else { (key[1], key[2]) };
        // A face with a repeated index has two sides on this edge: look at it once.
        if home != (u, v) || edge[..k].iter().any(|t| t.half_edge / 3 == f) {
            continue;
        }
        if edge.iter().any(|t| {
            t.half_edge / 3 < f && sorted(faces[(t.half_edge / 3) as usize]) == key
        }) {
            out.push(f);
        }
    }
}

/// Pushes the duplicates among faces whose three indices are equal (points: they have
/// no edge), given the faces with a repeated index.
fn point_face_duplicates(faces: &[[u32; 3]], repeated: &[u32], out: &mut Vec<u32>) {
    let mut points: Vec<(u32, u32)> = repeated
        .iter()
        .map(|&f| faces[f as usize])
        .zip(repeated)
        .filter(|(t, _)| t[0] == t[1] && t[1] == t[2])
        .map(|(t, &f)| (t[0], f))
        .collect();
    points.sort_unstable();
    out.extend(points.windows(2).filter(|w| w[0].0 == w[1].0).map(|w| w[1].1));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::families;

    #[test]
    fn arrays_are_consistent_on_every_family() {
        for (name, mesh) in families::all() {
            let c = Connectivity::new(&mesh);
            let nf = mesh.faces.len();
            assert_eq!(c.face_count(), nf, "{name}");
            assert_eq!(c.vertex_count(), mesh.positions.len(), "{name}");
            assert!(c.edges.windows(2).all(|w| w[0] < w[1]), "{name}: sorted edges");
            for (e, &[u, v]) in c.edges.iter().enumerate() {
                assert!(u < v, "{name}");
                for &h in c.sides_of_edge(e) {
                    let (f, k) = ((h / 3) as usize, (h % 3) as usize);
                    let t = mesh.faces[f];
                    let (a, b) = (t[k], t[(k + 1) % 3]);
                    assert_eq!([a.min(b), a.max(b)], [u, v], "{name}");
                    assert_eq!(c.face_edges[f][k], e as u32, "{name}");
                }
            }
            for (f, adj) in c.face_adjacency.iter().enumerate() {
                for (k, &g) in adj.iter().enumerate() {
                    if g == NONE {
                        continue;
                    }
                    let e = c.face_edges[f][k] as usize;
                    assert_eq!(c.sides_of_edge(e).len(), 2, "{name}");
                    // Symmetric: `f` is across some side of `g` on the same edge.
                    let back = (0..3).any(|j| {
                        c.face_adjacency[g as usize][j] == f as u32
                            && c.face_edges[g as usize][j] == e as u32
                    });
                    assert!(back, "{name}: adjacency symmetric");
                }
            }
            for v in 0..mesh.positions.len() {
                for &h in c.corners_of_vertex(v) {
                    assert_eq!(mesh.faces[(h / 3) as usize][(h % 3) as usize], v as u32);
                }
            }
            assert_eq!(c.vertex_corners.len(), 3 * nf, "{name}");
            let t = &c.topology;
            assert_eq!(t.boundary_edges, c.boundary_edges.len(), "{name}");
            assert_eq!(
                t.boundary_loops,
                c.boundary_loop_ids.iter().map(|&l| l as usize + 1).max().unwrap_or(0),
                "{name}"
            );
            assert_eq!(
                t.components,
                c.face_components.iter().map(|&l| l as usize + 1).max().unwrap_or(0),
                "{name}"
            );
            assert_eq!(t.duplicate_faces, c.duplicate_faces.len(), "{name}");
            for &f in &c.repeated_index_faces {
                let t = mesh.faces[f as usize];
                assert!(t[0] == t[1] || t[1] == t[2] || t[0] == t[2], "{name}");
            }
        }
    }

    #[test]
    fn adjacency_from_corners_equals_the_connectivity_s() {
        let mut meshes = families::all();
        meshes.extend(families::flow_families());
        for (name, mesh) in meshes {
            let c = Connectivity::new(&mesh);
            let (start, corners, ends) =
                sort_corners_with_ends(&mesh.faces, mesh.positions.len());
            let adjacency =
                face_adjacency_from_corners(&mesh.faces, &start, &corners, &ends);
            assert_eq!(adjacency, c.face_adjacency, "{name}");
            assert_eq!(
                (start, corners),
                (c.vertex_corners_start, c.vertex_corners),
                "{name}"
            );
        }
    }

    #[test]
    fn duplicate_and_repeated_index_faces_are_listed() {
        let mut m = families::cube();
        m.faces.push([2, 0, 3]); // face 12 repeats face 0's vertex set
        m.faces.push([1, 1, 5]); // face 13 has a repeated index
        m.faces.push([4, 4, 4]); // 14: a point
        m.faces.push([4, 4, 4]); // 15: the same point again
        let c = Connectivity::new(&m);
        assert_eq!(c.duplicate_faces, vec![12, 15]);
        assert_eq!(c.repeated_index_faces, vec![13, 14, 15]);
        assert_eq!(c.face_edges[13][0], NONE);
    }

    #[test]
    fn boundary_loops_of_two_holes() {
        let mut m = families::cube();
        // Remove the bottom and the top quads: two loops of four edges each.
        m.faces.drain(0..4);
        let c = Connectivity::new(&m);
        assert_eq!(c.boundary_edges.len(), 8);
        assert_eq!(c.topology.boundary_loops, 2);
        let first = c.boundary_loop_ids.iter().filter(|&&l| l == 0).count();
        assert_eq!(first, 4);
    }
}

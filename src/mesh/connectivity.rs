//! The connectivity of a triangle mesh, computed once and handed on as arrays (libigl
//! `edges.h`, `facet_components.h`, `boundary_loop.h`, `triangle_triangle_adjacency.h`):
//! statistics ([`super::mesh_stats`]), the self-intersection certificates
//! ([`crate::intersect`]) and the flow's cleaning all read the same [`Connectivity`].
//!
//! One fused pass builds it. Two counting sorts run over the faces together: the face
//! sides `u → v` bucketed at their smaller vertex (edges: each bucket sorted by the
//! other end, so the edges come out lexicographically sorted), and the corners bucketed
//! at their vertex (vertex fans). Each edge's sides then tell boundary (1 side),
//! manifold (2) and non-manifold (> 2) edges and, for manifold edges, whether the two
//! faces traverse it in opposite directions (consistently oriented: then the faces are
//! adjacent across it). Union–find over faces gives the components; union–find over
//! face corners, joined across manifold edges, gives the fans around each vertex, so a
//! vertex with more than one fan (a "bowtie") is non-manifold even when all its edges
//! are manifold.
//!
//! Vocabulary: corner `3f + k` is corner `k` of face `f`; side (half-edge) `3f + k`
//! runs from corner `k` to corner `k + 1 (mod 3)`.

use rayon::prelude::*;
use std::sync::atomic::{AtomicU32, Ordering};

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

/// Side buckets are split into parallel chunks of about this many sides.
const CHUNK_SIDES: usize = 1 << 15;

/// A `#F×3` (or `#C×2`) array of [`NONE`] that parallel tasks fill, each entry once.
fn atomic_none<const N: usize>(n: usize) -> Vec<[AtomicU32; N]> {
    (0..n)
        .into_par_iter()
        .map(|_| std::array::from_fn(|_| AtomicU32::new(NONE)))
        .collect()
}

/// The values of an array filled by [`atomic_none`].
fn into_values<const N: usize>(a: Vec<[AtomicU32; N]>) -> Vec<[u32; N]> {
    a.into_iter().map(|x| x.map(AtomicU32::into_inner)).collect()
}

/// Splits `0 .. n` (vertices) into consecutive ranges holding about `target` of the
/// entries counted by the offsets `start` (`n + 1` of them) each.
fn chunk_ranges(start: &[u32], target: usize) -> Vec<(usize, usize)> {
    let n = start.len() - 1;
    let mut ranges = Vec::new();
    let mut v0 = 0;
    while v0 < n {
        let goal = start[v0] as usize + target;
        let v1 = v0 + 1 + start[v0 + 1..n].partition_point(|&s| (s as usize) < goal);
        ranges.push((v0, v1.min(n)));
        v0 = v1.min(n);
    }
    ranges
}

/// The counting sort of the face sides `u → v` (`u ≠ v`) by `min(u, v)`: the bucket
/// offsets (`nv + 1`) and the sides, in face order within each bucket.
fn sort_sides(faces: &[[u32; 3]], nv: usize) -> (Vec<u32>, Vec<Side>) {
    let mut start = vec![0u32; nv + 1];
    for f in faces {
        for k in 0..3 {
            let (u, v) = (f[k], f[(k + 1) % 3]);
            if u != v {
                start[u.min(v) as usize + 1] += 1;
            }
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
    (start, sides)
}

/// The counting sort of the corners by vertex (offsets `nv + 1`; each vertex's corners
/// increasing), and the faces with a repeated index.
fn sort_corners(faces: &[[u32; 3]], nv: usize) -> (Vec<u32>, Vec<u32>, Vec<u32>) {
    let mut start = vec![0u32; nv + 1];
    let mut repeated_index_faces = Vec::new();
    for (fi, f) in faces.iter().enumerate() {
        for &v in f {
            start[v as usize + 1] += 1;
        }
        if f[0] == f[1] || f[1] == f[2] || f[2] == f[0] {
            repeated_index_faces.push(fi as u32);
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
    (start, corners, repeated_index_faces)
}

/// The corner of the face of side `h` at its end `x`, and whether `h` arrives there
/// (1: `h` is the corner's incoming side) or leaves (0: its outgoing side).
#[inline]
fn corner_at(faces: &[[u32; 3]], h: u32, x: u32) -> (u32, usize) {
    let (f, k) = (h / 3, h % 3);
    if faces[f as usize][k as usize] == x {
        (h, 0)
    } else {
        (3 * f + (k + 1) % 3, 1)
    }
}

/// The arrays one chunk of side buckets fills in place, and the global ones it writes
/// through atomics (each entry once).
struct Shared<'a> {
    faces: &'a [[u32; 3]],
    face_edges: &'a [[AtomicU32; 3]],
    face_adjacency: &'a [[AtomicU32; 3]],
    /// Per corner, the corner of the same vertex across its outgoing (0) and incoming
    /// (1) side, when that side's edge has exactly two sides.
    links: &'a [[AtomicU32; 2]],
}

/// What one chunk of side buckets yields besides the arrays it fills.
#[derive(Default)]
struct EdgeChunk {
    boundary: Vec<u32>,
    duplicates: Vec<u32>,
    /// Edges with more than two sides.
    non_manifold: Vec<[u32; 2]>,
    inconsistent: usize,
    unbalanced: bool,
}

/// Reads the edges off the sorted buckets of vertices `v0 ..` (`bucket_starts`: their
/// offsets; `sides` their sides, from global position `bucket_starts[0]`), numbered
/// from `first_edge`, into `edges` and `edge_sides_start` (one per edge of the chunk).
fn edge_chunk(
    shared: &Shared<'_>,
    v0: usize,
    bucket_starts: &[u32],
    sides: &[Side],
    first_edge: u32,
    edges: &mut [[u32; 2]],
    edge_sides_start: &mut [u32],
) -> EdgeChunk {
    let mut out = EdgeChunk::default();
    let base = bucket_starts[0];
    let mut e = 0usize;
    for (b, w) in bucket_starts.windows(2).enumerate() {
        let bucket = &sides[(w[0] - base) as usize..(w[1] - base) as usize];
        let u = (v0 + b) as u32;
        let mut i = 0;
        while i < bucket.len() {
            let v = bucket[i].other;
            let mut j = i + 1;
            while j < bucket.len() && bucket[j].other == v {
                j += 1;
            }
            let edge = &bucket[i..j];
            let id = first_edge + e as u32;
            edges[e] = [u, v];
            edge_sides_start[e] = w[0] + i as u32;
            e += 1;
            for s in edge {
                let h = s.half_edge;
                shared.face_edges[(h / 3) as usize][(h % 3) as usize]
                    .store(id, Ordering::Relaxed);
            }
            let forward = edge.iter().filter(|s| s.forward).count();
            out.unbalanced |= 2 * forward != edge.len();
            if edge.len() > 1 {
                duplicates_at_edge(shared.faces, edge, u, v, &mut out.duplicates);
            }
            match edge.len() {
                1 => out.boundary.push(id),
                2 => {
                    let (a, b) = (edge[0].half_edge, edge[1].half_edge);
                    if edge[0].forward == edge[1].forward {
                        out.inconsistent += 1;
                    } else {
                        let adj = shared.face_adjacency;
                        adj[(a / 3) as usize][(a % 3) as usize]
                            .store(b / 3, Ordering::Relaxed);
                        adj[(b / 3) as usize][(b % 3) as usize]
                            .store(a / 3, Ordering::Relaxed);
                    }
                    for x in [u, v] {
                        let (ca, sa) = corner_at(shared.faces, a, x);
                        let (cb, sb) = corner_at(shared.faces, b, x);
                        shared.links[ca as usize][sa].store(cb, Ordering::Relaxed);
                        shared.links[cb as usize][sb].store(ca, Ordering::Relaxed);
                    }
                }
                _ => out.non_manifold.push([u, v]),
            }
            i = j;
        }
    }
    out
}

/// The number of fans of faces at a vertex whose corners are `corners` (increasing):
/// classes of corners joined by `links`. `parent` is scratch space.
fn fans(corners: &[u32], links: &[[u32; 2]], parent: &mut Vec<u32>) -> usize {
    parent.clear();
    parent.extend(0..corners.len() as u32);
    fn find(parent: &mut [u32], mut i: u32) -> u32 {
        while parent[i as usize] != i {
            let grand = parent[parent[i as usize] as usize];
            parent[i as usize] = grand;
            i = grand;
        }
        i
    }
    let mut count = corners.len();
    for (i, &c) in corners.iter().enumerate() {
        for &p in &links[c as usize] {
            // Each link is seen from both ends: take it from the smaller corner.
            if p == NONE || p <= c {
                continue;
            }
            let j = corners.binary_search(&p).expect("a linked corner at the vertex");
            let (ri, rj) = (find(parent, i as u32), find(parent, j as u32));
            if ri != rj {
                parent[ri.max(rj) as usize] = ri.min(rj);
                count -= 1;
            }
        }
    }
    count
}

/// The connected component of every face (through shared edges), numbered `0 ..` in
/// order of each component's first face, and the number of components.
fn components(c: &Connectivity, nf: usize) -> (Vec<u32>, usize) {
    let mut face_sets = UnionFind::new(nf);
    for e in 0..c.edges.len() {
        let sides = c.sides_of_edge(e);
        for &s in &sides[1..] {
            face_sets.union(sides[0] / 3, s / 3);
        }
    }
    let mut count = 0u32;
    let mut component_id = vec![NONE; nf];
    let ids = (0..nf)
        .map(|f| {
            let root = face_sets.find(f as u32) as usize;
            if component_id[root] == NONE {
                component_id[root] = count;
                count += 1;
            }
            component_id[root]
        })
        .collect();
    (ids, count as usize)
}

impl Connectivity {
    /// The connectivity of `mesh`'s faces, which index `mesh.positions` (all of which
    /// must be referenced for `euler_characteristic` to be meaningful, as after
    /// [`super::weld`]). Parallel; the result does not depend on the thread count.
    pub fn new(mesh: &TriMesh) -> Connectivity {
        let nv = mesh.positions.len();
        let nf = mesh.faces.len();
        let faces = &mesh.faces[..];

        // Counting sorts of the sides (by their smaller vertex) and of the corners (by
        // their vertex), side by side, with the atomic arrays the edges fill.
        let (((start, mut sides), (face_edges, face_adjacency)), (corners, links)) =
            rayon::join(
                || {
                    rayon::join(
                        || sort_sides(faces, nv),
                        || (atomic_none::<3>(nf), atomic_none::<3>(nf)),
                    )
                },
                || rayon::join(|| sort_corners(faces, nv), || atomic_none::<2>(3 * nf)),
            );
        let (corner_start, vertex_corners, repeated_index_faces) = corners;

        // Buckets in parallel chunks, each owning its slice of the sides: sort each
        // bucket by its sides' other vertex, count the edges, then (numbered) read
        // them off into their slices of the edge arrays.
        let ranges = chunk_ranges(&start, CHUNK_SIDES);
        let mut slices = Vec::with_capacity(ranges.len());
        let mut rest: &mut [Side] = &mut sides;
        for &(v0, v1) in &ranges {
            let (head, tail) = rest.split_at_mut((start[v1] - start[v0]) as usize);
            slices.push(head);
            rest = tail;
        }
        let counts: Vec<usize> = slices
            .par_iter_mut()
            .zip(&ranges)
            .map(|(slice, &(v0, v1))| {
                let base = start[v0];
                let mut n = 0;
                for w in start[v0..=v1].windows(2) {
                    let bucket =
                        &mut slice[(w[0] - base) as usize..(w[1] - base) as usize];
                    bucket.sort_unstable_by_key(|s| (s.other, s.half_edge));
                    n += bucket.windows(2).filter(|p| p[0].other != p[1].other).count()
                        + !bucket.is_empty() as usize;
                }
                n
            })
            .collect();
        drop(slices);
        let n_edges: usize = counts.iter().sum();
        let mut edges = vec![[0u32; 2]; n_edges];
        let mut edge_sides_start = vec![0u32; n_edges + 1];
        let shared = Shared {
            faces,
            face_edges: &face_edges,
            face_adjacency: &face_adjacency,
            links: &links,
        };
        let mut work = Vec::with_capacity(ranges.len());
        let (mut rest_edges, mut rest_starts): (&mut [[u32; 2]], &mut [u32]) =
            (&mut edges, &mut edge_sides_start[..n_edges]);
        let mut first_edge = 0u32;
        for (&(v0, v1), &n) in ranges.iter().zip(&counts) {
            let (e, e_rest) = rest_edges.split_at_mut(n);
            let (s, s_rest) = rest_starts.split_at_mut(n);
            work.push((v0, v1, first_edge, e, s));
            (rest_edges, rest_starts) = (e_rest, s_rest);
            first_edge += n as u32;
        }
        let chunks: Vec<EdgeChunk> = work
            .into_par_iter()
            .map(|(v0, v1, first, e, s)| {
                let sides = &sides[start[v0] as usize..start[v1] as usize];
                edge_chunk(&shared, v0, &start[v0..=v1], sides, first, e, s)
            })
            .collect();
        edge_sides_start[n_edges] = sides.len() as u32;
        let edge_sides: Vec<u32> = sides.par_iter().map(|s| s.half_edge).collect();
        drop((sides, start));

        let mut topo = Topology::default();
        let mut boundary_edges = Vec::new();
        let mut duplicate_faces = Vec::new();
        let mut on_non_manifold_edge = vec![false; nv];
        let mut unbalanced = false;
        for chunk in chunks {
            boundary_edges.extend_from_slice(&chunk.boundary);
            duplicate_faces.extend_from_slice(&chunk.duplicates);
            for [u, v] in chunk.non_manifold {
                topo.non_manifold_edges += 1;
                on_non_manifold_edge[u as usize] = true;
                on_non_manifold_edge[v as usize] = true;
            }
            topo.inconsistent_edges += chunk.inconsistent;
            unbalanced |= chunk.unbalanced;
        }
        topo.edges = edges.len();
        topo.boundary_edges = boundary_edges.len();
        let (face_edges, face_adjacency, links) =
            (into_values(face_edges), into_values(face_adjacency), into_values(links));

        let mut c = Connectivity {
            edges,
            edge_sides_start,
            edge_sides,
            face_edges,
            face_adjacency,
            face_components: Vec::new(),
            boundary_edges,
            boundary_loop_ids: Vec::new(),
            vertex_corners_start: corner_start,
            vertex_corners,
            duplicate_faces,
            repeated_index_faces,
            topology: topo,
        };

        // Side by side: the components (union–find over the faces of every edge) and,
        // per vertex in parallel, whether it has more than one fan of faces (a "bowtie")
        // or lies on a non-manifold edge.
        let ((face_components, components), non_manifold_vertices) = rayon::join(
            || components(&c, nf),
            || {
                (0..nv)
                    .into_par_iter()
                    .with_min_len(4096)
                    .map_init(Vec::new, |parent, v| {
                        on_non_manifold_edge[v]
                            || fans(c.corners_of_vertex(v), &links, parent) > 1
                    })
                    .filter(|&x| x)
                    .count()
            },
        );
        drop((links, on_non_manifold_edge));
        c.face_components = face_components;
        let topo = &mut c.topology;
        topo.components = components;
        topo.non_manifold_vertices = non_manifold_vertices;

        // Boundary loops: the components of the boundary-edge graph, numbered by first
        // appearance among the (sorted) boundary edges.
        let mut boundary_graph = UnionFind::new(nv);
        for &e in &c.boundary_edges {
            let [u, v] = c.edges[e as usize];
            boundary_graph.union(u, v);
        }
        let mut loop_id = vec![NONE; nv];
        c.boundary_loop_ids = c
            .boundary_edges
            .iter()
            .map(|&e| {
                let root = boundary_graph.find(c.edges[e as usize][0]) as usize;
                if loop_id[root] == NONE {
                    loop_id[root] = topo.boundary_loops as u32;
                    topo.boundary_loops += 1;
                }
                loop_id[root]
            })
            .collect();
        drop(loop_id);

        // Euler characteristics of the components. A vertex belongs to the component of
        // its first face; that is exact whenever genus is asked for (manifold meshes),
        // where a vertex's faces all lie in one component.
        let mut chi = vec![0i64; topo.components];
        for &k in &c.face_components {
            chi[k as usize] += 1;
        }
        let mut referenced = 0usize;
        for w in c.vertex_corners_start.windows(2) {
            if w[0] < w[1] {
                referenced += 1;
                let h = c.vertex_corners[w[0] as usize];
                chi[c.face_components[(h / 3) as usize] as usize] += 1;
            }
        }
        for &s in &c.edge_sides_start[..c.edges.len()] {
            let h = c.edge_sides[s as usize];
            chi[c.face_components[(h / 3) as usize] as usize] -= 1;
        }
        topo.euler_characteristic = referenced as i64 - topo.edges as i64 + nf as i64;
        topo.genus_sum = chi.iter().try_fold(0i64, |g, &k| {
            if (2 - k) % 2 == 0 {
                Some(g + (2 - k) / 2)
            } else {
                None
            }
        });
        point_face_duplicates(faces, &c.repeated_index_faces, &mut c.duplicate_faces);
        c.duplicate_faces.sort_unstable();
        topo.duplicate_faces = c.duplicate_faces.len();
        topo.balanced = !unbalanced;
        c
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

//! `MeshStats` of a welded mesh: topology, area, signed volume, bounding box.
//!
//! Edges are found in linear time by bucketing every face side at its smaller vertex
//! (a counting sort) and sorting the few sides of each bucket; each edge's sides then
//! tell boundary (1 side), manifold (2) and non-manifold (> 2) edges and, for manifold
//! edges, whether the two faces traverse it in opposite directions (consistently
//! oriented). Union–find over faces gives the components; union–find over face corners,
//! joined across manifold edges, gives the fans around each vertex, so a vertex with
//! more than one fan (a "bowtie") is non-manifold even when all its edges are manifold.

use rayon::prelude::*;

use crate::predicates::is_degenerate_triangle;
use crate::report::{finite, Bbox, MeshStats};
use crate::sum::Sum;

use super::{TriMesh, Welded};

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
    /// `3 × face + k` for the side from corner `k` to corner `k + 1 (mod 3)`.
    side: u32,
    /// Whether the side runs from the smaller to the larger vertex.
    forward: bool,
}

/// The topology of `mesh`, whose faces index `mesh.positions` (all of which must be
/// referenced for `euler_characteristic` to be meaningful, as after [`super::weld`]).
pub fn topology(mesh: &TriMesh) -> Topology {
    let nv = mesh.positions.len();
    let nf = mesh.faces.len();
    let faces = &mesh.faces;

    // Counting sort of the sides into buckets by their smaller vertex.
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
    let mut sides = vec![Side { other: 0, side: 0, forward: false }; start[nv] as usize];
    for (fi, f) in faces.iter().enumerate() {
        for k in 0..3 {
            let (u, v) = (f[k], f[(k + 1) % 3]);
            if u != v {
                let slot = &mut fill[u.min(v) as usize];
                sides[*slot as usize] = Side {
                    other: u.max(v),
                    side: 3 * fi as u32 + k as u32,
                    forward: u < v,
                };
                *slot += 1;
            }
        }
    }

    let mut topo = Topology::default();
    let mut face_sets = UnionFind::new(nf);
    let mut corner_fans = UnionFind::new(3 * nf);
    let mut boundary_graph = UnionFind::new(nv);
    let mut on_boundary = vec![false; nv];
    let mut on_non_manifold_edge = vec![false; nv];
    // The corner of the face of `side` that sits at vertex `x`.
    let corner_at = |side: u32, x: u32| -> u32 {
        let (f, k) = (side / 3, side % 3);
        if faces[f as usize][k as usize] == x {
            side
        } else {
            3 * f + (k + 1) % 3
        }
    };
    let mut unbalanced = false;
    for u in 0..nv {
        let bucket = &mut sides[start[u] as usize..start[u + 1] as usize];
        bucket.sort_unstable_by_key(|s| (s.other, s.side));
        let u = u as u32;
        let mut i = 0;
        while i < bucket.len() {
            let v = bucket[i].other;
            let mut j = i + 1;
            while j < bucket.len() && bucket[j].other == v {
                j += 1;
            }
            let edge = &bucket[i..j];
            topo.edges += 1;
            let forward = edge.iter().filter(|s| s.forward).count();
            unbalanced |= 2 * forward != edge.len();
            if edge.len() > 1 {
                topo.duplicate_faces += duplicates_at_edge(faces, edge, u, v);
            }
            for s in &edge[1..] {
                face_sets.union(edge[0].side / 3, s.side / 3);
            }
            match edge.len() {
                1 => {
                    topo.boundary_edges += 1;
                    boundary_graph.union(u, v);
                    on_boundary[u as usize] = true;
                    on_boundary[v as usize] = true;
                }
                2 => {
                    if edge[0].forward == edge[1].forward {
                        topo.inconsistent_edges += 1;
                    }
                    for x in [u, v] {
                        corner_fans.union(
                            corner_at(edge[0].side, x),
                            corner_at(edge[1].side, x),
                        );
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

    // Fans: a vertex whose corners fall into more than one union–find class.
    let mut first_fan = vec![u32::MAX; nv];
    let mut several_fans = vec![false; nv];
    for (fi, f) in faces.iter().enumerate() {
        for (k, &v) in f.iter().enumerate() {
            let root = corner_fans.find(3 * fi as u32 + k as u32);
            let first = &mut first_fan[v as usize];
            if *first == u32::MAX {
                *first = root;
            } else if *first != root {
                several_fans[v as usize] = true;
            }
        }
    }
    topo.non_manifold_vertices =
        (0..nv).filter(|&v| several_fans[v] || on_non_manifold_edge[v]).count();
    topo.boundary_loops = (0..nv as u32)
        .filter(|&v| on_boundary[v as usize] && boundary_graph.find(v) == v)
        .count();

    // Components and their Euler characteristics. A vertex belongs to the component of
    // its first face; that is exact whenever genus is asked for (manifold meshes), where
    // a vertex's faces all lie in one component.
    let mut component_of_face = vec![0u32; nf];
    let mut component_id = vec![u32::MAX; nf];
    for f in 0..nf {
        let root = face_sets.find(f as u32) as usize;
        if component_id[root] == u32::MAX {
            component_id[root] = topo.components as u32;
            topo.components += 1;
        }
        component_of_face[f] = component_id[root];
    }
    let mut chi = vec![0i64; topo.components];
    for &c in &component_of_face {
        chi[c as usize] += 1;
    }
    let mut vertex_seen = vec![false; nv];
    for (fi, f) in faces.iter().enumerate() {
        for &v in f {
            if !vertex_seen[v as usize] {
                vertex_seen[v as usize] = true;
                chi[component_of_face[fi] as usize] += 1;
            }
        }
    }
    // Each edge once, at the first side of its run (the buckets are sorted by now).
    for u in 0..nv {
        let bucket = &sides[start[u] as usize..start[u + 1] as usize];
        for (i, s) in bucket.iter().enumerate() {
            if i == 0 || bucket[i - 1].other != s.other {
                chi[component_of_face[(s.side / 3) as usize] as usize] -= 1;
            }
        }
    }
    let referenced = vertex_seen.iter().filter(|&&b| b).count();
    topo.euler_characteristic = referenced as i64 - topo.edges as i64 + nf as i64;
    topo.genus_sum = chi.iter().try_fold(0i64, |g, &c| {
        if (2 - c) % 2 == 0 {
            Some(g + (2 - c) / 2)
        } else {
            None
        }
    });
    topo.duplicate_faces += point_face_duplicates(faces);
    topo.balanced = !unbalanced;
    topo
}

/// A face's vertices, sorted.
#[inline]
fn sorted(f: [u32; 3]) -> [u32; 3] {
    let mut s = f;
    s.sort_unstable();
    s
}

/// Duplicate faces found at edge `{u, v}` (`u < v`) whose sides are `edge`: a face
/// that repeats an earlier face's vertex set shares every edge with it, so it is found
/// at its "home" edge (its two smallest distinct vertices) by comparing it with the few
/// other faces on that edge. Counting only at the home edge counts each copy once.
fn duplicates_at_edge(faces: &[[u32; 3]], edge: &[Side], u: u32, v: u32) -> usize {
    let mut count = 0;
    for (k, s) in edge.iter().enumerate() {
        let f = s.side / 3;
        let key = sorted(faces[f as usize]);
        let home = if key[0] != key[1] { (key[0], key[1]) } else { (key[1], key[2]) };
        // A face with a repeated index has two sides on this edge: look at it once.
        if home != (u, v) || edge[..k].iter().any(|t| t.side / 3 == f) {
            continue;
        }
        if edge
            .iter()
            .any(|t| t.side / 3 < f && sorted(faces[(t.side / 3) as usize]) == key)
        {
            count += 1;
        }
    }
    count
}

/// Duplicates among faces whose three indices are equal (points: they have no edge).
fn point_face_duplicates(faces: &[[u32; 3]]) -> usize {
    let mut points: Vec<u32> =
        faces.iter().filter(|f| f[0] == f[1] && f[1] == f[2]).map(|f| f[0]).collect();
    points.sort_unstable();
    points.windows(2).filter(|w| w[0] == w[1]).count()
}

/// The complete `MeshStats` of a welded mesh, with `solid_volume` and
/// `self_intersections` left `None` (other modules fill them).
pub fn mesh_stats(welded: &Welded) -> MeshStats {
    let mesh = &welded.mesh;
    let topo = topology(mesh);
    let mut bbox = Bbox { min: [f64::INFINITY; 3], max: [f64::NEG_INFINITY; 3] };
    for p in &mesh.positions {
        for k in 0..3 {
            bbox.min[k] = bbox.min[k].min(p[k]);
            bbox.max[k] = bbox.max[k].max(p[k]);
        }
    }
    let closed = topo.boundary_edges == 0;
    // The divergence-theorem volume Σ a·(b×c)/6 does not depend on the origin when the
    // faces form a 2-cycle (every edge traversed equally often both ways), but its
    // rounding does: a scan in world coordinates 1e8 away from the origin has terms of
    // ~1e24 that cancel to its volume, losing every digit. Then the sum is taken about
    // the bounding box's centre (the same value in exact arithmetic); otherwise (open
    // or inconsistently oriented meshes) the sum depends on the origin, so it stays
    // about the origin, as defined.
    let o = if topo.balanced {
        std::array::from_fn(|k| 0.5 * bbox.min[k] + 0.5 * bbox.max[k])
    } else {
        [0.0; 3]
    };
    // Per face: |(b−a)×(c−a)| (twice the area), a·(b×c) (six times the signed volume)
    // and whether the area is exactly zero. Fixed chunks merged in order keep the sums
    // identical for any thread count.
    let (area, volume, degenerate_faces) = mesh
        .faces
        .par_chunks(4096)
        .enumerate()
        .map(|(chunk, faces)| {
            let (mut area, mut volume, mut degenerate) = (Sum::new(), Sum::new(), 0usize);
            for k in 0..faces.len() {
                let [a, b, c] = mesh.triangle(chunk * 4096 + k);
                if is_degenerate_triangle(&a, &b, &c) {
                    degenerate += 1;
                }
                area.add(norm(&cross(&sub(&b, &a), &sub(&c, &a))));
                let (a, b, c) = (sub(&a, &o), sub(&b, &o), sub(&c, &o));
                volume.add(dot(&a, &cross(&b, &c)));
            }
            (area, volume, degenerate)
        })
        .collect::<Vec<_>>()
        .into_iter()
        .fold((Sum::new(), Sum::new(), 0), |(mut a, mut v, d), (ca, cv, cd)| {
            a.merge(ca);
            v.merge(cv);
            (a, v, d + cd)
        });
    let manifold = topo.non_manifold_edges == 0 && topo.non_manifold_vertices == 0;
    MeshStats {
        vertices: mesh.positions.len(),
        faces: mesh.faces.len(),
        duplicate_vertices: welded.duplicate_vertices,
        unreferenced_vertices: welded.unreferenced_vertices,
        degenerate_faces,
        duplicate_faces: topo.duplicate_faces,
        edges: topo.edges,
        boundary_edges: topo.boundary_edges,
        boundary_loops: topo.boundary_loops,
        non_manifold_edges: topo.non_manifold_edges,
        non_manifold_vertices: topo.non_manifold_vertices,
        inconsistent_edges: topo.inconsistent_edges,
        components: topo.components,
        euler_characteristic: topo.euler_characteristic,
        genus: if closed && manifold { topo.genus_sum } else { None },
        closed,
        manifold,
        oriented: topo.inconsistent_edges == 0,
        // Halve and divide by six once, at the end: one rounding instead of one per face.
        area: finite(0.5 * area.value()),
        signed_volume: finite(volume.value() / 6.0),
        solid_volume: None,
        bbox,
        self_intersections: None,
    }
}

#[inline]
fn sub(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline]
fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

#[inline]
fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline]
fn norm(a: &[f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::weld;

    /// The unit cube, outward faces.
    pub(crate) fn cube() -> TriMesh {
        let p =
            (0..8).map(|i| [(i & 1) as f64, (i >> 1 & 1) as f64, (i >> 2 & 1) as f64]);
        let quads = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        let faces =
            quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
        TriMesh::new(p.collect(), faces)
    }

    fn stats(m: &TriMesh) -> MeshStats {
        mesh_stats(&weld(m))
    }

    #[test]
    fn unit_cube() {
        let s = stats(&cube());
        assert_eq!((s.vertices, s.faces, s.edges), (8, 12, 18));
        assert_eq!(s.euler_characteristic, 2);
        assert_eq!(s.genus, Some(0));
        assert!(s.closed && s.manifold && s.oriented);
        assert_eq!(s.components, 1);
        assert_eq!(s.area, Some(6.0));
        assert_eq!(s.signed_volume, Some(1.0));
        assert_eq!(s.bbox, Bbox { min: [0.0; 3], max: [1.0; 3] });
        assert_eq!((s.boundary_edges, s.boundary_loops, s.degenerate_faces), (0, 0, 0));
    }

    #[test]
    fn volume_of_a_cube_far_from_the_origin_keeps_its_digits() {
        // Integer coordinates near 1e8: origin-based terms are ~1e24 and their rounding
        // errors (~1e8) would swamp the volume 1.
        let m = cube();
        let far = TriMesh::new(
            m.positions.iter().map(|p| [p[0] + 1e8, p[1] - 3e8, p[2] + 7e7]).collect(),
            m.faces.clone(),
        );
        let s = stats(&far);
        assert_eq!(s.signed_volume, Some(1.0));
        assert_eq!(s.area, Some(6.0));
    }

    #[test]
    fn volume_flips_with_orientation() {
        let mut m = cube();
        for f in &mut m.faces {
            f.swap(1, 2);
        }
        let s = stats(&m);
        assert_eq!(s.signed_volume, Some(-1.0));
        assert!(s.oriented);
    }

    #[test]
    fn one_flipped_face_gives_three_inconsistent_edges() {
        let mut m = cube();
        m.faces[0].swap(1, 2);
        let s = stats(&m);
        assert_eq!(s.inconsistent_edges, 3);
        assert!(!s.oriented);
        assert!(s.closed && s.manifold);
    }

    #[test]
    fn open_box_has_one_boundary_loop() {
        let mut m = cube();
        m.faces.truncate(10);
        let s = stats(&m);
        assert_eq!((s.boundary_edges, s.boundary_loops), (4, 1));
        assert!(!s.closed);
        assert_eq!(s.genus, None);
        assert_eq!(s.euler_characteristic, 1);
    }

    #[test]
    fn fin_makes_a_non_manifold_edge() {
        let mut m = cube();
        m.positions.push([0.5, -1.0, 0.5]);
        m.faces.push([0, 1, 8]);
        let s = stats(&m);
        assert_eq!(s.non_manifold_edges, 1);
        assert_eq!(s.non_manifold_vertices, 2);
        assert!(!s.manifold);
        assert_eq!(s.genus, None);
    }

    #[test]
    fn bowtie_vertex_has_two_fans() {
        let m = TriMesh::new(
            vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [1.0, 1.0, 0.0],
                [-1.0, 0.0, 0.0],
                [-1.0, -1.0, 0.0],
            ],
            vec![[0, 1, 2], [0, 3, 4]],
        );
        let s = stats(&m);
        assert_eq!(s.non_manifold_edges, 0);
        assert_eq!(s.non_manifold_vertices, 1);
        assert_eq!(s.components, 2);
        assert_eq!(s.boundary_loops, 1);
    }

    #[test]
    fn two_cubes_genus_and_components() {
        let mut m = cube();
        let c = cube();
        m.positions.extend(c.positions.iter().map(|p| [p[0] + 3.0, p[1], p[2]]));
        m.faces.extend(c.faces.iter().map(|f| [f[0] + 8, f[1] + 8, f[2] + 8]));
        let s = stats(&m);
        assert_eq!(s.components, 2);
        assert_eq!(s.euler_characteristic, 4);
        assert_eq!(s.genus, Some(0));
        assert_eq!(s.signed_volume, Some(2.0));
    }

    #[test]
    fn torus_has_genus_one() {
        // An n×m grid on a torus, each quad split in two.
        let (n, k) = (6u32, 4u32);
        let mut positions = Vec::new();
        for i in 0..n {
            for j in 0..k {
                let (a, b) = (
                    i as f64 / n as f64 * std::f64::consts::TAU,
                    j as f64 / k as f64 * std::f64::consts::TAU,
                );
                let r = 2.0 + b.cos();
                positions.push([r * a.cos(), r * a.sin(), b.sin()]);
            }
        }
        let id = |i: u32, j: u32| (i % n) * k + j % k;
        let mut faces = Vec::new();
        for i in 0..n {
            for j in 0..k {
                faces.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                faces.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        let s = stats(&TriMesh::new(positions, faces));
        assert_eq!(s.euler_characteristic, 0);
        assert_eq!(s.genus, Some(1));
        assert!(s.closed && s.manifold && s.oriented);
    }

    #[test]
    fn degenerate_and_duplicate_faces() {
        let mut m = cube();
        m.positions.push([2.0, 0.0, 0.0]);
        m.positions.push([3.0, 0.0, 0.0]);
        m.faces.push([1, 8, 9]); // collinear: zero area
        m.faces.push([2, 0, 3]); // same vertex set as face 0, flipped
        let s = stats(&m);
        assert_eq!(s.degenerate_faces, 1);
        assert_eq!(s.duplicate_faces, 1);
    }
}

//! Small generated meshes grouped into families, for the invariant tests of every
//! operator (libigl `tests/test_common.h`; STYLE.md "Tests"): unit tests in `src` and
//! the integration tests in `tests/` loop over the same lists.
//!
//! Every family is a list of `(name, mesh)`; every mesh is welded (distinct indices
//! have distinct positions) and uses all its vertices. Faces are counter-clockwise seen
//! from outside where there is an outside.

use super::TriMesh;
use crate::predicates::is_degenerate_triangle;

/// A named mesh of a family.
pub type Named = (&'static str, TriMesh);

/// Closed, manifold, consistently oriented and embedded meshes.
pub fn closed_manifold() -> Vec<Named> {
    vec![
        ("tetrahedron", tetrahedron()),
        ("cube", cube()),
        ("icosphere_0", icosphere(0)),
        ("icosphere_2", icosphere(2)),
        ("torus_8_5", torus(8, 5)),
        ("two_cubes_apart", translated_union(&cube(), &cube(), [3.0, 0.0, 0.0])),
    ]
}

/// Manifold, embedded meshes with boundary edges.
pub fn with_boundary() -> Vec<Named> {
    let mut open_box = cube();
    open_box.faces.truncate(10);
    vec![
        ("open_box", open_box),
        ("grid_5_4", grid(5, 4)),
        (
            "triangle",
            TriMesh::new(
                vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
                vec![[0, 1, 2]],
            ),
        ),
    ]
}

/// Meshes with a non-manifold edge or vertex (embedded).
pub fn non_manifold() -> Vec<Named> {
    let mut fin = cube();
    fin.positions.push([0.5, -1.0, 0.5]);
    fin.faces.push([0, 1, 8]);
    let bowtie = TriMesh::new(
        vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [-1.0, 0.0, 0.0],
            [-1.0, -1.0, 0.0],
        ],
        vec![[0, 1, 2], [0, 3, 4]],
    );
    vec![("fin", fin), ("bowtie", bowtie)]
}

/// Meshes with degenerate faces: zero area, needles and slivers (tiny but non-zero
/// area), a repeated index, a duplicate face.
pub fn degenerate() -> Vec<Named> {
    let mut zero_area = cube();
    zero_area.positions.extend([[2.0, 0.0, 0.0], [3.0, 0.0, 0.0]]);
    zero_area.faces.push([1, 8, 9]); // collinear corners
    let mut needle = tetrahedron();
    needle.positions[3] = [0.0, 0.0, 1e-9]; // 1e-9 from vertex 0
    let mut sliver = tetrahedron();
    sliver.positions[3] = [0.3, 0.3, 1e-12]; // nearly in the base plane
    let mut repeated_index = cube();
    repeated_index.faces.push([1, 1, 5]);
    let mut duplicate_face = cube();
    duplicate_face.faces.push([2, 0, 3]); // face 0's vertices, flipped
    vec![
        ("zero_area_face", zero_area),
        ("needle_tetrahedron", needle),
        ("sliver_tetrahedron", sliver),
        ("repeated_index_face", repeated_index),
        ("duplicate_face", duplicate_face),
    ]
}

/// Self-intersecting meshes: interpenetrating parts, and single components that fold
/// through themselves.
pub fn self_intersecting() -> Vec<Named> {
    vec![
        ("interpenetrating_cubes", interpenetrating_cubes()),
        ("folded_fan", folded_fan()),
        (
            "overlapping_spheres",
            translated_union(&icosphere(1), &icosphere(1), [1.0, 0.3, 0.2]),
        ),
    ]
}

/// Every family, concatenated.
pub fn all() -> Vec<Named> {
    let mut out = closed_manifold();
    out.extend(with_boundary());
    out.extend(non_manifold());
    out.extend(degenerate());
    out.extend(self_intersecting());
    out
}

/// The regular tetrahedron on alternate corners of the cube `[-1, 1]³` (4 vertices,
/// 4 faces).
pub fn tetrahedron() -> TriMesh {
    TriMesh::new(
        vec![[1.0, 1.0, 1.0], [1.0, -1.0, -1.0], [-1.0, 1.0, -1.0], [-1.0, -1.0, 1.0]],
        vec![[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]],
    )
}

/// The unit cube `[0, 1]³` (8 vertices, 12 faces; vertex `i` at the bits of `i`).
pub fn cube() -> TriMesh {
    let p = (0..8).map(|i| [(i & 1) as f64, (i >> 1 & 1) as f64, (i >> 2 & 1) as f64]);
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

/// The icosahedron subdivided `n` times (each face into four), on the unit sphere:
/// `10·4ⁿ + 2` vertices, `20·4ⁿ` faces.
pub fn icosphere(n: u32) -> TriMesh {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut positions: Vec<[f64; 3]> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .into_iter()
    .map(unit)
    .collect();
    let mut faces: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..n {
        let mut mid = std::collections::HashMap::new();
        let mut midpoint = |a: u32, b: u32, positions: &mut Vec<[f64; 3]>| {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                let (p, q) = (positions[a as usize], positions[b as usize]);
                positions.push(unit([p[0] + q[0], p[1] + q[1], p[2] + q[2]]));
                positions.len() as u32 - 1
            })
        };
        faces = faces
            .iter()
            .flat_map(|&[a, b, c]| {
                let ab = midpoint(a, b, &mut positions);
                let bc = midpoint(b, c, &mut positions);
                let ca = midpoint(c, a, &mut positions);
                [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
            })
            .collect();
    }
    TriMesh::new(positions, faces)
}

fn unit(p: [f64; 3]) -> [f64; 3] {
    let l = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
    [p[0] / l, p[1] / l, p[2] / l]
}

/// A torus of radii 2 and 1 around z, `n` segments around the axis and `m` around the
/// tube, each quad split in two (`n·m` vertices, `2·n·m` faces, genus 1).
pub fn torus(n: u32, m: u32) -> TriMesh {
    let mut positions = Vec::new();
    for i in 0..n {
        for j in 0..m {
            let a = i as f64 / n as f64 * std::f64::consts::TAU;
            let b = j as f64 / m as f64 * std::f64::consts::TAU;
            let r = 2.0 + b.cos();
            positions.push([r * a.cos(), r * a.sin(), b.sin()]);
        }
    }
    let id = |i: u32, j: u32| (i % n) * m + j % m;
    let mut faces = Vec::new();
    for i in 0..n {
        for j in 0..m {
            faces.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            faces.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    TriMesh::new(positions, faces)
}

/// A flat `n × m` grid of unit quads in the plane z = 0, each split in two: a disk of
/// `(n+1)(m+1)` vertices and `2nm` faces facing +z.
pub fn grid(n: u32, m: u32) -> TriMesh {
    let id = |i: u32, j: u32| i * (m + 1) + j;
    let positions =
        (0..=n).flat_map(|i| (0..=m).map(move |j| [i as f64, j as f64, 0.0])).collect();
    let mut faces = Vec::new();
    for i in 0..n {
        for j in 0..m {
            faces.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            faces.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    TriMesh::new(positions, faces)
}

/// `a` and a copy of `b` moved by `t`, as one mesh (two components when `a` and `b`
/// are connected).
pub fn translated_union(a: &TriMesh, b: &TriMesh, t: [f64; 3]) -> TriMesh {
    let mut m = a.clone();
    let n = a.positions.len() as u32;
    m.positions
        .extend(b.positions.iter().map(|p| [p[0] + t[0], p[1] + t[1], p[2] + t[2]]));
    m.faces.extend(b.faces.iter().map(|f| [f[0] + n, f[1] + n, f[2] + n]));
    m
}

/// Two unit cubes, the second moved by (0.5, 0.5, 0.5): two components whose faces
/// cross (every intersecting pair is between the components).
pub fn interpenetrating_cubes() -> TriMesh {
    translated_union(&cube(), &cube(), [0.5, 0.5, 0.5])
}

/// One component folded onto itself: a flat fan of six faces around a vertex whose
/// ring winds twice around it, so that faces three apart lie on each other.
pub fn folded_fan() -> TriMesh {
    let k = 6u32;
    let mut positions = vec![[0.0, 0.0, 0.0]];
    for i in 0..k {
        let t = 4.0 * std::f64::consts::PI * i as f64 / k as f64;
        // Radii alternate so that no two ring vertices coincide.
        let r = 1.0 + 0.25 * (i / 3) as f64;
        positions.push([r * t.cos(), r * t.sin(), 0.0]);
    }
    let faces = (0..k).map(|i| [0, 1 + i, 1 + (i + 1) % k]).collect();
    TriMesh::new(positions, faces)
}

// Families for the flow's operator tests: dirty cubes (zero-area, needle, repeated-index,
// duplicate faces, a fin), smooth genus-0 shapes and two-sphere assemblies.

/// The cube with the face `[0, 1, 5]` split at a vertex `m` on edge 0–1 and the
/// sliver `[0, 1, m]` closing the gap: closed, manifold, and the sliver has the area
/// of the triangle `0 1 m`.
fn cube_with_sliver(m: [f64; 3]) -> TriMesh {
    let mut c = cube();
    c.positions.push(m);
    c.faces.retain(|f| *f != [0, 1, 5]);
    c.faces.extend([[0, 8, 5], [8, 1, 5], [0, 1, 8]]);
    c
}

/// Closed cube with an exactly zero-area face (its corners are collinear).
pub fn zero_area_face() -> TriMesh {
    cube_with_sliver([0.5, 0.0, 0.0])
}

/// Closed cube with a needle: a face of area ~5e-13 and one angle ~1e-12.
pub fn needle_face() -> TriMesh {
    cube_with_sliver([0.5, -1e-12, 0.0])
}

/// The cube plus a face with a repeated index.
pub fn repeated_index() -> TriMesh {
    let mut c = cube();
    c.faces.push([0, 0, 1]);
    c
}

/// The cube plus a copy of one face, reversed.
pub fn duplicate_face() -> TriMesh {
    let mut c = cube();
    c.faces.push([3, 2, 0]);
    c
}

/// The cube with a fin: a third face on edge 0–1 (non-manifold edge), pointing away.
pub fn fin() -> TriMesh {
    let mut c = cube();
    c.positions.push([0.5, -1.0, -1.0]);
    c.faces.push([0, 1, 8]);
    c
}

/// A stretched, bumpy genus-0 surface (icosphere 3, radius modulated, x stretched).
pub fn bumpy_sphere() -> TriMesh {
    let mut m = icosphere(3);
    for p in &mut m.positions {
        let r = 1.0
            + 0.25 * (3.0 * p[0]).sin() * (2.0 * p[1]).cos()
            + 0.1 * (5.0 * p[2]).sin();
        *p = [1.8 * r * p[0], r * p[1], 0.7 * r * p[2]];
    }
    m
}

/// An open `n × n` grid over `[0,1]²` with a bump (one boundary loop).
pub fn open_grid(n: u32) -> TriMesh {
    let mut positions = Vec::new();
    for i in 0..=n {
        for j in 0..=n {
            let (x, y) = (i as f64 / n as f64, j as f64 / n as f64);
            positions.push([
                x,
                y,
                0.3 * (std::f64::consts::PI * x).sin() * (3.0 * y).sin(),
            ]);
        }
    }
    let id = |i: u32, j: u32| i * (n + 1) + j;
    let mut faces = Vec::new();
    for i in 0..n {
        for j in 0..n {
            faces.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            faces.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    TriMesh::new(positions, faces)
}

/// A self-intersecting sphere: icosphere 3 with the vertices of a cap around the
/// north pole pushed down through the south side (a finger poking out below).
pub fn poked_sphere() -> TriMesh {
    let mut m = icosphere(3);
    for p in &mut m.positions {
        if p[1] > 0.97 {
            p[1] = -1.3 - (p[1] - 0.97) * 5.0;
        }
    }
    m
}

/// Two unit icospheres overlapping (centres 1 apart): an assembly no flow separates.
pub fn two_overlapping_spheres() -> TriMesh {
    let a = icosphere(2);
    translated_union(&a, &a, [1.0, 0.0, 0.0])
}

/// Two unit spheres about one centre, one rotated: they cross everywhere, and stay
/// so, since both shrink about the same point.
pub fn concentric_spheres() -> TriMesh {
    let a = icosphere(2);
    let (c, s) = (0.3f64.cos(), 0.3f64.sin());
    let rotated = TriMesh::new(
        a.positions
            .iter()
            .map(|p| [c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]])
            .collect(),
        a.faces.clone(),
    );
    translated_union(&a, &rotated, [0.0; 3])
}

/// The box `[lo, hi]` (outward normals), each side split along the diagonal that
/// bit `k` of `diagonals` picks for side `k`.
pub fn grid_box(lo: [f64; 3], hi: [f64; 3], diagonals: u32) -> TriMesh {
    let [x0, y0, z0] = lo;
    let [x1, y1, z1] = hi;
    let sides = [
        [0, 3, 2, 1],
        [4, 5, 6, 7],
        [0, 1, 5, 4],
        [1, 2, 6, 5],
        [2, 3, 7, 6],
        [3, 0, 4, 7],
    ];
    let mut faces = Vec::new();
    for (k, [a, b, c, d]) in sides.into_iter().enumerate() {
        if diagonals >> k & 1 == 0 {
            faces.extend([[a, b, c], [a, c, d]]);
        } else {
            faces.extend([[b, c, d], [b, d, a]]);
        }
    }
    TriMesh::new(
        vec![
            [x0, y0, z0],
            [x1, y0, z0],
            [x1, y1, z0],
            [x0, y1, z0],
            [x0, y0, z1],
            [x1, y0, z1],
            [x1, y1, z1],
            [x0, y1, z1],
        ],
        faces,
    )
}

/// `mesh` with its vertices renumbered, its faces reordered and each face's
/// corners rotated, all by the pseudo-random sequence from `seed`: the symbolic
/// perturbation orders vertices by index, so this exercises its other orders.
pub fn shuffled(mesh: &TriMesh, seed: u64) -> TriMesh {
    let mut state = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
    let mut next = move |n: usize| {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((state >> 33) % n as u64) as usize
    };
    let nv = mesh.positions.len();
    let mut order: Vec<usize> = (0..nv).collect();
    for i in (1..nv).rev() {
        order.swap(i, next(i + 1));
    }
    let mut new_id = vec![0u32; nv];
    for (k, &v) in order.iter().enumerate() {
        new_id[v] = k as u32;
    }
    let positions = order.iter().map(|&v| mesh.positions[v]).collect();
    let mut faces: Vec<[u32; 3]> =
        mesh.faces.iter().map(|f| f.map(|v| new_id[v as usize])).collect();
    for i in (1..faces.len()).rev() {
        let j = next(i + 1);
        faces.swap(i, j);
        faces[i].rotate_left(next(3));
    }
    TriMesh::new(positions, faces)
}

/// The families the operator invariants loop over.
pub fn flow_families() -> Vec<Named> {
    vec![
        ("cube", cube()),
        ("icosphere", icosphere(2)),
        ("bumpy_sphere", bumpy_sphere()),
        ("torus", torus(24, 12)),
        ("open_grid", open_grid(8)),
        ("fin", fin()),
        ("zero_area_face", zero_area_face()),
        ("needle_face", needle_face()),
        ("duplicate_face", duplicate_face()),
        ("poked_sphere", poked_sphere()),
    ]
}

/// Whether some face of `m` has exactly zero area.
pub fn has_zero_area_face(m: &TriMesh) -> bool {
    (0..m.faces.len()).any(|f| {
        let [a, b, c] = m.triangle(f);
        is_degenerate_triangle(&a, &b, &c)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn families_are_welded_and_use_every_vertex() {
        for (name, m) in all() {
            let w = super::super::weld(&m);
            assert_eq!(w.duplicate_vertices, 0, "{name}");
            assert_eq!(w.unreferenced_vertices, 0, "{name}");
            assert_eq!(w.mesh.positions.len(), m.positions.len(), "{name}");
        }
    }
}

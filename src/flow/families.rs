//! Test fixture families for the flow (STYLE rule 12), until the shared families
//! module lands (then these merge into it).

use crate::mesh::TriMesh;
use crate::predicates::is_degenerate_triangle;

/// The unit cube `[0,1]³`, 12 faces, outward.
pub fn cube() -> TriMesh {
    let positions = (0..8)
        .map(|i| [(i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64])
        .collect();
    let faces = vec![
        [0, 2, 3],
        [0, 3, 1],
        [4, 5, 7],
        [4, 7, 6],
        [0, 1, 5],
        [0, 5, 4],
        [2, 6, 7],
        [2, 7, 3],
        [0, 4, 6],
        [0, 6, 2],
        [1, 3, 7],
        [1, 7, 5],
    ];
    TriMesh::new(positions, faces)
}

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

/// The icosahedron subdivided `level` times, on the unit sphere.
pub fn icosphere(level: u32) -> TriMesh {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut positions: Vec<[f64; 3]> = vec![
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
    ];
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
    for _ in 0..level {
        let mut mid = std::collections::HashMap::new();
        let mut next = Vec::with_capacity(faces.len() * 4);
        for f in &faces {
            let m: [u32; 3] = std::array::from_fn(|k| {
                let (a, b) = (f[k], f[(k + 1) % 3]);
                *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                    let (p, q) = (positions[a as usize], positions[b as usize]);
                    positions.push(std::array::from_fn(|c| (p[c] + q[c]) / 2.0));
                    positions.len() as u32 - 1
                })
            });
            next.extend([[f[0], m[0], m[2]], [f[1], m[1], m[0]], [f[2], m[2], m[1]], m]);
        }
        faces = next;
    }
    for p in &mut positions {
        let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        *p = p.map(|x| x / r);
    }
    TriMesh::new(positions, faces)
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

/// A torus (R = 1, r = 0.4), `n × m` quads split in two.
pub fn torus(n: u32, m: u32) -> TriMesh {
    let mut positions = Vec::new();
    for i in 0..n {
        let u = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
        for j in 0..m {
            let v = 2.0 * std::f64::consts::PI * j as f64 / m as f64;
            let r = 1.0 + 0.4 * v.cos();
            positions.push([r * u.cos(), r * u.sin(), 0.4 * v.sin()]);
        }
    }
    let id = |i: u32, j: u32| (i % n) * m + (j % m);
    let mut faces = Vec::new();
    for i in 0..n {
        for j in 0..m {
            faces.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            faces.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    TriMesh::new(positions, faces)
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
    let mut positions = a.positions.clone();
    positions.extend(a.positions.iter().map(|p| [p[0] + 1.0, p[1], p[2]]));
    let n = a.positions.len() as u32;
    let mut faces = a.faces.clone();
    faces.extend(a.faces.iter().map(|f| f.map(|v| v + n)));
    TriMesh::new(positions, faces)
}

/// Two unit spheres about one centre, one rotated: they cross everywhere, and stay
/// so, since both shrink about the same point.
pub fn concentric_spheres() -> TriMesh {
    let a = icosphere(2);
    let (c, s) = (0.3f64.cos(), 0.3f64.sin());
    let mut positions = a.positions.clone();
    positions.extend(
        a.positions.iter().map(|p| [c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]]),
    );
    let n = a.positions.len() as u32;
    let mut faces = a.faces.clone();
    faces.extend(a.faces.iter().map(|f| f.map(|v| v + n)));
    TriMesh::new(positions, faces)
}

/// The families the operator invariants loop over.
pub fn all() -> Vec<(&'static str, TriMesh)> {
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

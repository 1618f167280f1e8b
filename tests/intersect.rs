//! Mesh-level properties of the exact self-intersection test: the BVH finds exactly what
//! an all-pairs loop finds, and the answer does not depend on face order, vertex
//! rotation, power-of-two scaling, integer translation or thread count.

use meshfix::deadline::Deadline;
use meshfix::intersect::{self, tri_tri, SelfIntersector};
use meshfix::mesh::{weld, TriMesh};
use proptest::prelude::*;

/// A welded mesh on a small pool of integer points, so that shared vertices and edges,
/// coplanar, touching, degenerate and duplicate faces are all common.
fn small_mesh() -> impl Strategy<Value = TriMesh> {
    (
        prop::collection::vec(prop::array::uniform3(-4i32..=4), 4..14),
        prop::collection::vec(prop::array::uniform3(0u32..64), 1..40),
    )
        .prop_map(|(points, faces)| {
            let n = points.len() as u32;
            let positions =
                points.iter().map(|p| [p[0] as f64, p[1] as f64, p[2] as f64]).collect();
            let faces = faces.iter().map(|f| [f[0] % n, f[1] % n, f[2] % n]).collect();
            weld(&TriMesh::new(positions, faces)).mesh
        })
}

fn pairs(mesh: &TriMesh) -> Vec<[u32; 2]> {
    intersect::self_intersections(mesh, &Deadline::none()).expect("no deadline")
}

fn brute_force(mesh: &TriMesh) -> Vec<[u32; 2]> {
    let mut out = Vec::new();
    for f in 0..mesh.faces.len() {
        for g in f + 1..mesh.faces.len() {
            if tri_tri::faces_intersect(&mesh.positions, mesh.faces[f], mesh.faces[g]) {
                out.push([f as u32, g as u32]);
            }
        }
    }
    out
}

fn transformed(mesh: &TriMesh, map: impl Fn([f64; 3]) -> [f64; 3]) -> TriMesh {
    TriMesh::new(mesh.positions.iter().map(|&p| map(p)).collect(), mesh.faces.clone())
}

/// A closed torus grid (manifold: every vertex has a fan) on a 1/8 lattice, with some
/// vertices pushed far off so that stars fold and faces cross: exercises the star
/// certificates against the pairwise exact test.
fn bumpy_torus() -> impl Strategy<Value = TriMesh> {
    (
        6u32..12,
        4u32..8,
        prop::collection::vec((0usize..96, prop::array::uniform3(-24i32..24)), 0..12),
    )
        .prop_map(|(n, k, pushes)| {
            let mut positions = Vec::new();
            for i in 0..n {
                for j in 0..k {
                    let (a, b) = (
                        i as f64 / n as f64 * std::f64::consts::TAU,
                        j as f64 / k as f64 * std::f64::consts::TAU,
                    );
                    let r = 3.0 + b.cos();
                    let q = |x: f64| (x * 8.0).round() / 8.0;
                    positions.push([q(r * a.cos()), q(r * a.sin()), q(b.sin())]);
                }
            }
            let nv = positions.len();
            for (v, d) in pushes {
                let p = &mut positions[v % nv];
                for c in 0..3 {
                    p[c] += d[c] as f64 / 8.0;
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
            weld(&TriMesh::new(positions, faces)).mesh
        })
}

/// A grid of `n × m` vertices, two faces per cell, with positions from `at(i, j)`
/// rounded to a 1/8 lattice (so that coplanar, touching and collinear cases are common),
/// then `pushes` added to some vertices (in 1/8 units).
fn grid(
    n: u32,
    m: u32,
    at: impl Fn(u32, u32) -> [f64; 3],
    pushes: &[(usize, [i32; 3])],
) -> TriMesh {
    let q = |x: f64| (x * 8.0).round() / 8.0;
    let mut positions = Vec::new();
    for i in 0..n {
        for j in 0..m {
            let p = at(i, j);
            positions.push([q(p[0]), q(p[1]), q(p[2])]);
        }
    }
    let nv = positions.len();
    for &(v, d) in pushes {
        let p = &mut positions[v % nv];
        for c in 0..3 {
            p[c] += d[c] as f64 / 8.0;
        }
    }
    let id = |i: u32, j: u32| i * m + j;
    let mut faces = Vec::new();
    for i in 0..n - 1 {
        for j in 0..m - 1 {
            faces.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            faces.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    weld(&TriMesh::new(positions, faces)).mesh
}

/// Open sheets that patch certificates accept or nearly accept: bumpy height fields
/// (every face same-oriented along z) with vertices pushed through their neighbours,
/// and helical ramps (same-oriented along z, but overlapping themselves in projection
/// after a full turn) whose turns are close, equal (pitch 0) or pushed into each other.
fn sheet() -> impl Strategy<Value = TriMesh> {
    let pushes =
        prop::collection::vec((0usize..400, prop::array::uniform3(-20i32..20)), 0..6);
    let height_field =
        (6u32..20, 6u32..20, prop::collection::vec(-8i32..8, 16), pushes.clone())
            .prop_map(|(n, m, bumps, pushes)| {
                let h = move |i: u32, j: u32| {
                    bumps[((i * 7 + j * 3) % 16) as usize] as f64 / 16.0
                };
                grid(n, m, |i, j| [i as f64 * 0.5, j as f64 * 0.5, h(i, j)], &pushes)
            });
    // Ramps get vertical pushes only (which keep every face's orientation along z, so
    // that whole turns stay candidates) of up to three turns' separation.
    let lifts = prop::collection::vec((0usize..400, -24i32..24), 0..6);
    let ramp = (6u32..40, 2u32..5, 0i32..6, lifts).prop_map(|(nu, nv, pitch, lifts)| {
        let pushes: Vec<(usize, [i32; 3])> =
            lifts.iter().map(|&(v, dz)| (v, [0, 0, dz * pitch.max(1) / 2])).collect();
        // `nu` steps of a quarter-ish turn: 10 steps per turn.
        let at = move |i: u32, j: u32| {
            let u = i as f64 * std::f64::consts::TAU / 10.0;
            let r = 2.0 + j as f64;
            [r * u.cos(), r * u.sin(), pitch as f64 / 8.0 * i as f64]
        };
        grid(nu, nv, at, &pushes)
    });
    prop_oneof![height_field, ramp]
}

/// A double cone: two apexes over one ring of `k` vertices (valence `k` at each apex,
/// above the threshold at which the BVH prunes subtrees around a certified vertex), on
/// the 1/8 lattice, with vertices pushed so that stars fold, apexes pass through the
/// ring or each other, and faces cross.
fn double_cone() -> impl Strategy<Value = TriMesh> {
    (
        33u32..90,
        prop::collection::vec(-4i32..4, 8),
        prop::collection::vec((0usize..100, prop::array::uniform3(-24i32..24)), 0..5),
    )
        .prop_map(|(k, wobble, pushes)| {
            let q = |x: f64| (x * 8.0).round() / 8.0;
            let mut positions = vec![[0.0, 0.0, 2.0], [0.0, 0.0, -1.5]];
            for i in 0..k {
                let t = i as f64 / k as f64 * std::f64::consts::TAU;
                let z = wobble[i as usize % 8] as f64 / 16.0;
                positions.push([q(3.0 * t.cos()), q(3.0 * t.sin()), q(z)]);
            }
            let nv = positions.len();
            for (v, d) in pushes {
                let p = &mut positions[v % nv];
                for c in 0..3 {
                    p[c] += d[c] as f64 / 8.0;
                }
            }
            let mut faces = Vec::new();
            for i in 0..k {
                let (a, b) = (2 + i, 2 + (i + 1) % k);
                faces.push([0, a, b]);
                faces.push([1, b, a]);
            }
            weld(&TriMesh::new(positions, faces)).mesh
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn pruning_around_high_valence_vertices_never_hides_an_intersection(mesh in double_cone()) {
        let want = brute_force(&mesh);
        prop_assert_eq!(pairs(&mesh), want.clone());
        let si = SelfIntersector::new(&mesh);
        prop_assert_eq!(si.any(&mesh, &Deadline::none()).unwrap(), !want.is_empty());
        let counts = si.count(&mesh, &Deadline::none()).unwrap();
        prop_assert_eq!(counts.pairs as usize, want.len());
    }

    #[test]
    fn patch_certificates_never_hide_an_intersection(mesh in sheet()) {
        let want = brute_force(&mesh);
        prop_assert_eq!(pairs(&mesh), want.clone());
        let si = SelfIntersector::new(&mesh);
        prop_assert_eq!(si.any(&mesh, &Deadline::none()).unwrap(), !want.is_empty());
    }

    #[test]
    fn star_certificates_never_hide_an_intersection(mesh in bumpy_torus()) {
        prop_assert_eq!(pairs(&mesh), brute_force(&mesh));
    }

    #[test]
    fn bvh_finds_what_all_pairs_finds(mesh in small_mesh()) {
        prop_assert_eq!(pairs(&mesh), brute_force(&mesh));
        let si = SelfIntersector::new(&mesh);
        let any = si.any(&mesh, &Deadline::none()).unwrap();
        prop_assert_eq!(any, !brute_force(&mesh).is_empty());
        // Counting without storing agrees with the list.
        let counts = si.count(&mesh, &Deadline::none()).unwrap();
        let want = brute_force(&mesh);
        prop_assert_eq!(counts.pairs as usize, want.len());
        prop_assert_eq!(counts.faces(), intersect::intersecting_faces(&want).len());
    }

    #[test]
    fn face_order_and_vertex_rotation_do_not_matter(mesh in small_mesh(), seed in any::<u64>()) {
        let n = mesh.faces.len();
        // A permutation of the faces and a rotation of each face's corners.
        let mut perm: Vec<usize> = (0..n).collect();
        let mut s = seed | 1;
        for i in (1..n).rev() {
            s ^= s << 13; s ^= s >> 7; s ^= s << 17;
            perm.swap(i, (s % (i as u64 + 1)) as usize);
        }
        let faces = perm.iter().enumerate().map(|(i, &f)| {
            let [a, b, c] = mesh.faces[f];
            match i % 3 { 0 => [a, b, c], 1 => [b, c, a], _ => [c, a, b] }
        }).collect();
        let shuffled = TriMesh::new(mesh.positions.clone(), faces);
        let mut back: Vec<[u32; 2]> = pairs(&shuffled).iter().map(|&[f, g]| {
            let (f, g) = (perm[f as usize] as u32, perm[g as usize] as u32);
            [f.min(g), f.max(g)]
        }).collect();
        back.sort_unstable();
        prop_assert_eq!(back, pairs(&mesh));
    }

    #[test]
    fn power_of_two_scaling_and_integer_translation_do_not_matter(
        mesh in small_mesh(), k in -60i32..60, t in prop::array::uniform3(-1000i32..1000),
    ) {
        let want = pairs(&mesh);
        let s = 2f64.powi(k);
        prop_assert_eq!(&pairs(&transformed(&mesh, |p| [p[0] * s, p[1] * s, p[2] * s])), &want);
        let t = [t[0] as f64, t[1] as f64, t[2] as f64];
        prop_assert_eq!(&pairs(&transformed(&mesh, |p| [p[0] + t[0], p[1] + t[1], p[2] + t[2]])), &want);
        // Mirroring flips every orientation sign; intersection must not care.
        prop_assert_eq!(&pairs(&transformed(&mesh, |p| [-p[0], p[1], p[2]])), &want);
    }
}

#[test]
fn patches_are_certified_on_embedded_sheets_only() {
    use meshfix::intersect::patch::{OrientationMasks, Patches};
    use meshfix::intersect::Bvh;
    use meshfix::mesh::Connectivity;
    let certified = |mesh: &TriMesh| {
        let (bvh, masks) = Bvh::with_fold(mesh, &OrientationMasks);
        let flags =
            Patches::new(&bvh, &Connectivity::new(mesh)).certify(mesh, &bvh, &masks);
        flags.iter().filter(|&&f| f).count()
    };
    // A flat 40 × 40 grid is one embedded patch (the whole tree, 3042 faces).
    let flat = grid(40, 40, |i, j| [i as f64, j as f64, 0.0], &[]);
    let root = {
        let (bvh, masks) = Bvh::with_fold(&flat, &OrientationMasks);
        Patches::new(&bvh, &Connectivity::new(&flat)).certify(&flat, &bvh, &masks)[0]
    };
    assert!(root, "the flat grid's root");
    assert!(pairs(&flat).is_empty());
    // Two full turns of a ramp whose turns are 1 apart: no intersection, but it overlaps
    // itself in projection, so no subtree spanning a turn may be certified — and the
    // answer is still right.
    let ramp = |pitch: f64| {
        grid(
            25,
            3,
            |i, j| {
                let u = i as f64 * std::f64::consts::TAU / 10.0;
                let r = 2.0 + j as f64;
                [r * u.cos(), r * u.sin(), pitch * i as f64]
            },
            &[],
        )
    };
    let embedded = ramp(0.125);
    assert!(certified(&embedded) > 0, "pieces of the ramp are certified");
    assert!(pairs(&embedded).is_empty());
    // Pitch 0: the turns lie on each other (coplanar overlaps) and must all be found.
    let flat_ramp = ramp(0.0);
    let want = brute_force(&flat_ramp);
    assert!(!want.is_empty());
    assert_eq!(pairs(&flat_ramp), want);
}

#[test]
fn a_refitted_intersector_sees_what_a_new_one_sees() {
    // The flow's use: one SelfIntersector, positions moved, refit, test again. The
    // orientation bits behind the patch certificates must follow the positions.
    let mut mesh = grid(30, 30, |i, j| [i as f64, j as f64, 0.0], &[]);
    let mut si = SelfIntersector::new(&mesh);
    assert!(!si.any(&mesh, &Deadline::none()).unwrap());
    // Pull one interior vertex across its neighbours, within the plane: a fold that
    // keeps every face non-degenerate but overlaps faces in the plane.
    let v = 15 * 30 + 15;
    mesh.positions[v][0] += 2.5;
    mesh.positions[v][1] += 0.25;
    si.refit(&mesh);
    let want = brute_force(&mesh);
    assert!(!want.is_empty());
    assert!(si.any(&mesh, &Deadline::none()).unwrap());
    assert_eq!(si.all_pairs(&mesh, &Deadline::none()).unwrap(), want);
    // Back to flat: embedded again.
    mesh.positions[v] = [15.0, 15.0, 0.0];
    si.refit(&mesh);
    assert!(!si.any(&mesh, &Deadline::none()).unwrap());
}

#[test]
fn thread_count_does_not_matter() {
    // A bigger soup so the traversal really forks.
    let mut s = 0x9e3779b97f4a7c15u64;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s % 2001) as f64 / 100.0
    };
    let mut positions = Vec::new();
    let mut faces = Vec::new();
    for f in 0..4000u32 {
        let c = [next(), next(), next()];
        for _ in 0..3 {
            positions.push([
                c[0] + next() / 20.0,
                c[1] + next() / 20.0,
                c[2] + next() / 20.0,
            ]);
        }
        faces.push([3 * f, 3 * f + 1, 3 * f + 2]);
    }
    let mesh = weld(&TriMesh::new(positions, faces)).mesh;
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| pairs(&mesh))
    };
    let one = run(1);
    assert!(!one.is_empty(), "the soup has intersections");
    assert_eq!(one, run(2));
    assert_eq!(one, run(3));
}

/// The invariants over every generated family (`meshfix::mesh::families`): the BVH
/// finds what the all-pairs loop finds, `count` agrees with `all_pairs` (pairs, faces,
/// pairs between components), and the answer ignores face order and vertex rotation.
#[test]
fn every_family_matches_brute_force_and_counts_agree() {
    use meshfix::mesh::{families, Connectivity};
    for (name, mesh) in families::all() {
        let want = brute_force(&mesh);
        assert_eq!(pairs(&mesh), want, "{name}");
        let connectivity = Connectivity::new(&mesh);
        let si = SelfIntersector::with_connectivity(&mesh, &connectivity);
        assert_eq!(si.all_pairs(&mesh, &Deadline::none()).unwrap(), want, "{name}");
        let counts = si.count(&mesh, &Deadline::none()).unwrap();
        let c = &connectivity.face_components;
        let between =
            want.iter().filter(|p| c[p[0] as usize] != c[p[1] as usize]).count() as u64;
        assert_eq!(counts.pairs, want.len() as u64, "{name}");
        assert_eq!(counts.between_components, between, "{name}");
        assert_eq!(counts.faces(), intersect::intersecting_faces(&want).len(), "{name}");
        // Reversed face order and rotated corners: the same pairs, renumbered.
        let nf = mesh.faces.len() as u32;
        let mut moved = mesh.clone();
        moved.faces.reverse();
        for f in &mut moved.faces {
            f.rotate_left(1);
        }
        let mut back: Vec<[u32; 2]> = pairs(&moved)
            .iter()
            .map(|p| {
                let (a, b) = (nf - 1 - p[0], nf - 1 - p[1]);
                [a.min(b), a.max(b)]
            })
            .collect();
        back.sort_unstable();
        assert_eq!(back, want, "{name}: face order and rotation");
    }
    for (name, mesh) in families::self_intersecting() {
        assert!(!pairs(&mesh).is_empty(), "{name}");
    }
    let embedded = [
        families::closed_manifold(),
        families::with_boundary(),
        families::non_manifold(),
    ];
    for (name, mesh) in embedded.concat() {
        assert!(pairs(&mesh).is_empty(), "{name}");
    }
}

#[test]
fn between_components_counts_interpenetrating_parts_only() {
    use meshfix::mesh::families;
    let count =
        |m: &TriMesh| SelfIntersector::new(m).count(m, &Deadline::none()).unwrap();
    // Two interpenetrating cubes: every pair is between the two components.
    let c = count(&families::interpenetrating_cubes());
    assert!(c.pairs > 0);
    assert_eq!(c.between_components, c.pairs);
    // One component folded onto itself: none is.
    let c = count(&families::folded_fan());
    assert!(c.pairs > 0);
    assert_eq!(c.between_components, 0);
    // The fixture file, through the binary's report.
    let out = crate::util::meshfix(&[
        "check",
        "fixtures/meshes/interpenetrating_cubes.obj",
        "--no-timings",
        "-q",
    ]);
    let r = crate::util::report(&out);
    let si = r.files[0].input.as_ref().unwrap().self_intersections.unwrap();
    assert!(si.pairs > 0);
    assert_eq!(si.between_components, si.pairs);
}

#[test]
fn a_deadline_that_expires_inside_the_traversal_stops_it() {
    use std::time::{Duration, Instant};
    // 2 000 copies of one triangle: 2 M candidate pairs, none certified (the deadline
    // is polled every 16 384 leaf pairs), all intersecting.
    let mesh = TriMesh::new(
        vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        vec![[0, 1, 2]; 2000],
    );
    let si = SelfIntersector::new(&mesh);
    let expired = Deadline::after(Some(Duration::ZERO));
    let t = Instant::now();
    assert_eq!(si.count(&mesh, &expired), Err(meshfix::deadline::TimedOut));
    assert_eq!(si.all_pairs(&mesh, &expired), Err(meshfix::deadline::TimedOut));
    assert!(t.elapsed() < Duration::from_secs(5), "stopped promptly: {:?}", t.elapsed());
    // Without a deadline everything is found.
    let all = si.count(&mesh, &Deadline::none()).unwrap();
    assert_eq!(all.pairs, 2000 * 1999 / 2);
}

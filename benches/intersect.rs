//! Criterion benchmarks of the self-intersection test on the shared meshes:
//! broad phase (our LBVH vs parry3d-f64's `Bvh`), all pairs, early exit, refit.
//!
//! Run with `cargo bench --bench intersect` (needs `../shared/meshes`); `scripts/bench`
//! runs it beside the peers. Mesh names can be narrowed with `MESHFIX_BENCH_MESHES`.

use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use meshfix::deadline::Deadline;
use meshfix::intersect::patch::{OrientationMasks, Patches};
use meshfix::intersect::{Bvh, SelfIntersector, Skip};
use meshfix::mesh::{weld, TriMesh};
use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::math::Vector;
use parry3d_f64::partitioning::{Bvh as ParryBvh, BvhBuildStrategy};

fn load(name: &str) -> Option<TriMesh> {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/meshes").join(name);
    let raw = meshfix::io::read(&path).ok()?;
    Some(weld(&raw).mesh)
}

fn parry_boxes(mesh: &TriMesh) -> Vec<Aabb> {
    (0..mesh.faces.len())
        .map(|f| {
            let b = meshfix::intersect::bvh::Aabb::of_triangle(&mesh.triangle(f));
            Aabb::new(
                Vector::new(b.min[0], b.min[1], b.min[2]),
                Vector::new(b.max[0], b.max[1], b.max[2]),
            )
        })
        .collect()
}

fn meshes() -> Vec<String> {
    std::env::var("MESHFIX_BENCH_MESHES")
        .unwrap_or_else(|_| "c3d_igea.ply,vhacd_crank.off,derived_igea_loop1.ply".into())
        .split(',')
        .map(str::to_string)
        .collect()
}

fn bench(c: &mut Criterion) {
    let none = Deadline::none();
    for name in meshes() {
        let Some(mesh) = load(&name) else {
            eprintln!("skipping {name}: not found under ../shared/meshes");
            continue;
        };
        let mut g = c.benchmark_group(&name);
        g.sample_size(10);
        g.bench_function("broad/lbvh_build", |b| b.iter(|| Bvh::new(&mesh)));
        let boxes = parry_boxes(&mesh);
        g.bench_function("broad/parry_binned_build", |b| {
            b.iter(|| ParryBvh::from_leaves(BvhBuildStrategy::Binned, &boxes))
        });
        let ours = Bvh::new(&mesh);
        g.bench_function("broad/lbvh_traverse", |b| {
            b.iter(|| {
                ours.self_pairs(|_, _| false, Skip::default(), false, &none)
                    .map(|p| p.len())
            })
        });
        let parry = ParryBvh::from_leaves(BvhBuildStrategy::Binned, &boxes);
        g.bench_function("broad/parry_traverse", |b| {
            b.iter(|| parry.traverse_bvtt_single_tree_parallel::<false>().len())
        });
        g.bench_function("lbvh_refit", |b| {
            b.iter_batched(|| ours.clone(), |mut t| t.refit(&mesh), BatchSize::LargeInput)
        });
        g.bench_function("all_pairs", |b| {
            b.iter(|| {
                SelfIntersector::new(&mesh).all_pairs(&mesh, &none).map(|p| p.len())
            })
        });
        g.bench_function("any", |b| {
            b.iter(|| SelfIntersector::new(&mesh).any(&mesh, &none))
        });
        g.finish();
    }
}

/// Flat soups of separate pieces, all facing +z: every BVH subtree passes the patch
/// certificate's orientation test and fails on topology, at every level — the worst
/// case for the patch certificates' cost. `hexagons`: fans of 6 faces (as many boundary
/// edges as faces, like a disk); `triangles`: separate faces (3 boundary edges each).
fn flat_soup(hexagons: bool, side: u32) -> TriMesh {
    let mut positions = Vec::new();
    let mut faces = Vec::new();
    for a in 0..side {
        for b in 0..side {
            let (x, y) = (a as f64 * 3.0, b as f64 * 3.0 + (a % 2) as f64);
            let base = positions.len() as u32;
            if hexagons {
                positions.push([x, y, 0.0]);
                for k in 0..6 {
                    let t = k as f64 * std::f64::consts::TAU / 6.0;
                    positions.push([x + t.cos(), y + t.sin(), 0.0]);
                }
                faces
                    .extend((0..6).map(|k| [base, base + 1 + k, base + 1 + (k + 1) % 6]));
            } else {
                positions.extend([[x, y, 0.0], [x + 1.0, y, 0.0], [x, y + 1.0, 0.0]]);
                faces.push([base, base + 1, base + 2]);
            }
        }
    }
    TriMesh::new(positions, faces)
}

fn bench_soups(c: &mut Criterion) {
    let none = Deadline::none();
    for (name, mesh) in [
        ("soup_hexagons", flat_soup(true, 220)),
        ("soup_triangles", flat_soup(false, 520)),
    ] {
        let mut g = c.benchmark_group(name);
        g.sample_size(10);
        let (bvh, masks) = Bvh::with_fold(&mesh, &OrientationMasks);
        let patches = Patches::new(&bvh, &meshfix::mesh::Connectivity::new(&mesh));
        g.bench_function("patch_certify", |b| {
            b.iter(|| patches.certify(&mesh, &bvh, &masks))
        });
        let si = SelfIntersector::new(&mesh);
        g.bench_function("any_prebuilt", |b| b.iter(|| si.any(&mesh, &none)));
        g.finish();
    }
}

/// A closed cylinder of `k` segments whose caps are fans around a centre vertex
/// (valence `k`): every cap face's box contains the cap's centre, so the broad phase
/// alone would enumerate `k²/2` pairs per cap.
fn fan_capped_cylinder(k: u32) -> TriMesh {
    let mut positions = vec![[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]];
    for z in [0.0, 1.0] {
        for i in 0..k {
            let t = i as f64 / k as f64 * std::f64::consts::TAU;
            positions.push([t.cos(), t.sin(), z]);
        }
    }
    let mut faces = Vec::new();
    for i in 0..k {
        let (a, b) = (2 + i, 2 + (i + 1) % k);
        let (c, d) = (a + k, b + k);
        faces.extend([[0, b, a], [1, c, d], [a, b, d], [a, d, c]]);
    }
    TriMesh::new(positions, faces)
}

fn bench_fans(c: &mut Criterion) {
    let none = Deadline::none();
    let mut g = c.benchmark_group("cylinder_fan_caps_16384");
    g.sample_size(10);
    let mesh = fan_capped_cylinder(16384);
    g.bench_function("count", |b| {
        b.iter(|| SelfIntersector::new(&mesh).count(&mesh, &none).map(|c| c.pairs))
    });
    g.finish();
}

criterion_group!(benches, bench, bench_soups, bench_fans);
criterion_main!(benches);

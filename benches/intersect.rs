//! Criterion benchmarks of the self-intersection test on the shared meshes:
//! broad phase (our LBVH vs parry3d-f64's `Bvh`), all pairs, early exit, refit.
//!
//! Run with `cargo bench --bench intersect` (needs `../shared/meshes`); `scripts/bench`
//! runs it beside the peers. Mesh names can be narrowed with `MESHFIX_BENCH_MESHES`.

use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use meshfix::deadline::Deadline;
use meshfix::intersect::{Bvh, SelfIntersector};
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
            b.iter(|| ours.self_pairs(|_, _| false, &[], false, &none).map(|p| p.len()))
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

criterion_group!(benches, bench);
criterion_main!(benches);

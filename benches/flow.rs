//! Criterion benchmark of one cMCF step (mass + solve + normalize) for the two
//! solvers ([`SolverKind::Refactor`]: numeric Cholesky every step; [`SolverKind::Pcg`]:
//! the last factor preconditions a warm-started conjugate gradient) on the shared
//! meshes, plus the once-per-mesh setup (stiffness, symbolic analysis).
//!
//! Run with `cargo bench --bench flow` (needs `../shared/meshes`). Mesh names can be
//! narrowed with `MESHFIX_BENCH_MESHES` (comma-separated; `none` skips them all).
//! Each measured call advances the flow by one step, as in the loop.

use std::path::PathBuf;
use std::sync::Arc;

use criterion::{criterion_group, criterion_main, Criterion};
use meshfix::flow::normalize::Frame;
use meshfix::flow::{
    clean, mass_matrix, stiffness_matrix, Laplacian, Mass, Pattern, Solver, SolverKind,
};
use meshfix::mesh::{weld, TriMesh};

fn load(name: &str) -> Option<TriMesh> {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/meshes").join(name);
    let raw = meshfix::io::read(&path).ok()?;
    Some(clean(&weld(&raw).mesh).ok()?.mesh)
}

fn meshes() -> Vec<String> {
    let names = std::env::var("MESHFIX_BENCH_MESHES").unwrap_or_else(|_| {
        "vhacd_venus-original.off,vhacd_crank.off,derived_igea_loop1.ply".into()
    });
    if names == "none" {
        return Vec::new();
    }
    names.split(',').map(str::to_string).collect()
}

/// One cMCF step from `u` (normalized) with `L0`, in place, as `cmcf` does it (the
/// guess is `u` mapped by the last step's similarity).
fn step(
    solver: &mut Solver,
    l0: &meshfix::flow::SparseSym,
    faces: &[[u32; 3]],
    (u, last): &mut (Vec<[f64; 3]>, Option<Frame>),
    h: f64,
) {
    let (mass, _) = mass_matrix(u, faces, Mass::Barycentric);
    let rhs: Vec<[f64; 3]> =
        u.iter().zip(&mass).map(|(x, &m)| x.map(|c| c * m)).collect();
    solver.set_matrix(l0, &mass, h);
    let mut guess = u.clone();
    if let Some(f) = last {
        f.to_input(u, &mut guess);
    }
    let mut x = solver.solve(&rhs, &guess).expect("solvable");
    let f = Frame::of(&x, faces).expect("area");
    f.to_normalized(&mut x);
    *u = x;
    *last = Some(f);
}

fn bench(c: &mut Criterion) {
    for name in meshes() {
        let Some(mesh) = load(&name) else {
            eprintln!("skipping {name}: not found under ../shared/meshes");
            continue;
        };
        let mut g = c.benchmark_group(format!("flow/{name}"));
        g.sample_size(10);
        let mut u = mesh.positions.clone();
        Frame::of(&u, &mesh.faces).expect("area").to_normalized(&mut u);
        let pattern = Arc::new(Pattern::new(u.len(), &mesh.faces));
        g.bench_function("setup/pattern", |b| {
            b.iter(|| Pattern::new(u.len(), &mesh.faces))
        });
        g.bench_function("setup/stiffness_mollified", |b| {
            b.iter(|| stiffness_matrix(&u, &mesh.faces, &pattern, Laplacian::Mollified))
        });
        g.bench_function("setup/symbolic", |b| {
            b.iter(|| Solver::new(&pattern, &u, SolverKind::Pcg).expect("symbolic"))
        });
        let l0 = stiffness_matrix(&u, &mesh.faces, &pattern, Laplacian::Mollified);
        for (kind, label) in [
            (SolverKind::Refactor, "step/refactor"),
            (SolverKind::Pcg, "step/pcg"),
            (SolverKind::PcgF32, "step/pcg_f32"),
        ] {
            let mut solver = Solver::new(&pattern, &u, kind).expect("symbolic");
            let mut state = (u.clone(), None);
            // The first step factorizes for both.
            step(&mut solver, &l0, &mesh.faces, &mut state, 1e-3);
            g.bench_function(label, |b| {
                b.iter(|| step(&mut solver, &l0, &mesh.faces, &mut state, 1e-3))
            });
            eprintln!(
                "{name} {label}: factor entries {}, factorizations {}, pcg iterations {}",
                solver.factor_nnz(),
                solver.stats.factorizations,
                solver.stats.pcg_iterations
            );
        }
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);

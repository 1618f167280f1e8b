//! Factor sizes and numeric factorization times of `M − hL` under orderings
//! (AMD, geometric nested dissection), for the flow's solver (issue #8).
//!
//! ```text
//! cargo run --release --example solver_lab -- MESH [--reps 5] [--which amd,nd,amd-simp]
//! ```
//!
//! `-simp` forces faer's simplicial factorization; `RELAX="4:1;16:0.8;…"` sets the
//! supernodal relaxation; the hashes of the factors compare runs bit for bit.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LltRef, SymmetricOrdering,
};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, Mat, Par, Side};
use meshfix::flow::normalize::Frame;
use meshfix::flow::ordering::nested_dissection_permutation;
use meshfix::flow::{mass_matrix, stiffness_matrix, Laplacian, Mass, Pattern};

fn med(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let mut args = std::env::args().skip(1);
    let path = PathBuf::from(args.next().expect("a mesh"));
    let mut reps = 5;
    let mut which = "amd,nd,simp".to_string();
    while let Some(a) = args.next() {
        match a.as_str() {
            "--reps" => reps = args.next().unwrap().parse().unwrap(),
            "--which" => which = args.next().unwrap(),
            _ => panic!("{a}"),
        }
    }
    let raw = meshfix::io::read(&path).expect("mesh");
    let mesh = meshfix::mesh::weld(&raw).mesh;
    let mut u = mesh.positions.clone();
    Frame::of(&u, &mesh.faces).unwrap().to_normalized(&mut u);
    let n = u.len();
    let pattern = Arc::new(Pattern::new(n, &mesh.faces));
    let l = stiffness_matrix(&u, &mesh.faces, &pattern, Laplacian::Cotan);
    let (mass, _) = mass_matrix(&u, &mesh.faces, Mass::Barycentric);
    let h = 1e-3;
    let mut a = l.values.iter().map(|x| -h * x).collect::<Vec<_>>();
    for (i, &d) in pattern.diag.iter().enumerate() {
        a[d] += mass[i];
    }
    let mut col_ptr = vec![0usize];
    let mut rows = Vec::new();
    let mut vals = Vec::new();
    for j in 0..n {
        let row = pattern.row_ptr[j]..=pattern.diag[j];
        rows.extend(pattern.cols[row.clone()].iter().map(|&c| c as usize));
        vals.extend_from_slice(&a[row]);
        col_ptr.push(rows.len());
    }
    let vals32: Vec<f32> = vals.iter().map(|&x| x as f32).collect();
    let sym = SymbolicSparseColMatRef::new_checked(n, n, &col_ptr, None, &rows);
    println!("n = {n}, nnz(upper A) = {}", rows.len());
    for name in which.split(',') {
        let t = Instant::now();
        let (fwd, inv): (Vec<usize>, Vec<usize>) = if name.starts_with("nd") {
            nested_dissection_permutation(&u, &pattern.row_ptr, &pattern.cols)
        } else {
            (Vec::new(), Vec::new())
        };
        let t_order = t.elapsed().as_secs_f64();
        let ordering = if name.starts_with("nd") {
            SymmetricOrdering::Custom(PermRef::new_checked(&fwd, &inv, n))
        } else {
            SymmetricOrdering::Amd
        };
        let mut params = CholeskySymbolicParams::default();
        let relax: Vec<(usize, f64)> = std::env::var("RELAX")
            .ok()
            .map(|r| {
                r.split(';')
                    .map(|p| {
                        let mut it = p.split(':');
                        (
                            it.next().unwrap().parse::<usize>().unwrap(),
                            it.next().unwrap().parse::<f64>().unwrap(),
                        )
                    })
                    .collect()
            })
            .unwrap_or_default();
        if !relax.is_empty() {
            params.supernodal_params.relax = Some(&relax);
        }
        if name.ends_with("simp") {
            params.supernodal_flop_ratio_threshold =
                SupernodalThreshold::FORCE_SIMPLICIAL;
        }
        let t = Instant::now();
        let symbolic =
            factorize_symbolic_cholesky(sym, Side::Upper, ordering, params).unwrap();
        let t_sym = t.elapsed().as_secs_f64();
        let supernodal = matches!(
            symbolic.raw(),
            faer::sparse::linalg::cholesky::SymbolicCholeskyRaw::Supernodal(_)
        );
        let par = Par::Seq;
        let req = symbolic
            .factorize_numeric_llt_scratch::<f64>(par, Default::default())
            .or(symbolic.solve_in_place_scratch::<f64>(3, par));
        let mut scratch = MemBuffer::new(req);
        let mut factor = vec![0.0f64; symbolic.len_val()];
        let mut factor32 = vec![0.0f32; symbolic.len_val()];
        let am = SparseColMatRef::new(sym, &vals);
        let am32 = SparseColMatRef::new(sym, &vals32);
        let mut tf = Vec::new();
        let mut tf32 = Vec::new();
        let mut ts = Vec::new();
        let mut ts32 = Vec::new();
        let b = Mat::from_fn(n, 3, |i, j| u[i][j] * mass[i]);
        for _ in 0..reps {
            let t = Instant::now();
            symbolic
                .factorize_numeric_llt(
                    &mut factor,
                    am,
                    Side::Upper,
                    Default::default(),
                    par,
                    MemStack::new(&mut scratch),
                    Default::default(),
                )
                .unwrap();
            tf.push(t.elapsed().as_secs_f64());
            let t = Instant::now();
            symbolic
                .factorize_numeric_llt(
                    &mut factor32,
                    am32,
                    Side::Upper,
                    Default::default(),
                    par,
                    MemStack::new(&mut scratch),
                    Default::default(),
                )
                .unwrap();
            tf32.push(t.elapsed().as_secs_f64());
            let mut x = b.clone();
            let t = Instant::now();
            LltRef::new(&symbolic, &factor).solve_in_place_with_conj(
                Conj::No,
                x.as_mut(),
                Par::Seq,
                MemStack::new(&mut scratch),
            );
            ts.push(t.elapsed().as_secs_f64());
            let mut x32 = Mat::from_fn(n, 3, |i, j| b[(i, j)] as f32);
            let t = Instant::now();
            LltRef::new(&symbolic, &factor32).solve_in_place_with_conj(
                Conj::No,
                x32.as_mut(),
                Par::Seq,
                MemStack::new(&mut scratch),
            );
            ts32.push(t.elapsed().as_secs_f64());
            if let Some(sub) = meshfix::flow::substitution::Substitution::new(&symbolic) {
                let r: Vec<[f64; 3]> =
                    (0..n).map(|i| [b[(i, 0)], b[(i, 1)], b[(i, 2)]]).collect();
                let mut z = vec![[0.0; 3]; n];
                let mut scratch = Vec::new();
                let t = Instant::now();
                sub.solve(&factor, &r, &mut z, &mut scratch);
                let e64 = t.elapsed().as_secs_f64();
                let t = Instant::now();
                let mut z32 = vec![[0.0; 3]; n];
                sub.solve(&factor32, &r, &mut z32, &mut scratch);
                let e32 = t.elapsed().as_secs_f64();
                let err = (0..n)
                    .flat_map(|i| (0..3).map(move |c| (i, c)))
                    .map(|(i, c)| {
                        (z[i][c] - x[(i, c)]).abs() / x[(i, c)].abs().max(1e-300)
                    })
                    .fold(0.0f64, f64::max);
                let err32 = (0..n)
                    .flat_map(|i| (0..3).map(move |c| (i, c)))
                    .map(|(i, c)| {
                        (z32[i][c] - x[(i, c)]).abs() / x[(i, c)].abs().max(1e-300)
                    })
                    .fold(0.0f64, f64::max);
                let t = Instant::now();
                let plan = meshfix::flow::multifrontal::Multifrontal::new(&sub, &pattern);
                let e_plan = t.elapsed().as_secs_f64();
                if let Some(mf) = plan {
                    let mut own = vec![0.0f64; symbolic.len_val()];
                    let t = Instant::now();
                    mf.factorize(&sub, &a, &mut own).unwrap();
                    let e_mf = t.elapsed().as_secs_f64();
                    let mut own32 = vec![0.0f32; symbolic.len_val()];
                    let t = Instant::now();
                    mf.factorize(&sub, &a, &mut own32).unwrap();
                    let e_mf32 = t.elapsed().as_secs_f64();
                    let mut zo = vec![[0.0; 3]; n];
                    sub.solve(&own, &r, &mut zo, &mut scratch);
                    let err = (0..n)
                        .flat_map(|i| (0..3).map(move |c| (i, c)))
                        .map(|(i, c)| {
                            (zo[i][c] - x[(i, c)]).abs() / x[(i, c)].abs().max(1e-300)
                        })
                        .fold(0.0f64, f64::max);
                    eprintln!(
                        "  multifrontal: plan {e_plan:.4}s f64 {e_mf:.4}s f32 {e_mf32:.4}s (solve max rel diff {err:.1e})"
                    );
                }
                eprintln!(
                    "  substitution ({} parts): f64 {e64:.4}s (max rel diff {err:.1e}) f32 {e32:.4}s (max rel diff {err32:.1e})",
                    sub.parts()
                );
            }
            for k in [1usize, 2] {
                let mut y32 = Mat::from_fn(n, k, |i, j| b[(i, j)] as f32);
                let t = Instant::now();
                LltRef::new(&symbolic, &factor32).solve_in_place_with_conj(
                    Conj::No,
                    y32.as_mut(),
                    Par::Seq,
                    MemStack::new(&mut scratch),
                );
                let e = t.elapsed().as_secs_f64();
                let mut y = Mat::from_fn(n, k, |i, j| b[(i, j)]);
                let t = Instant::now();
                LltRef::new(&symbolic, &factor).solve_in_place_with_conj(
                    Conj::No,
                    y.as_mut(),
                    Par::Seq,
                    MemStack::new(&mut scratch),
                );
                let e64 = t.elapsed().as_secs_f64();
                let same = (0..n)
                    .all(|i| (0..k).all(|j| y[(i, j)].to_bits() == x[(i, j)].to_bits()));
                eprintln!(
                    "  {k} rhs: f32 {e:.4}s f64 {e64:.4}s bitwise-equal-to-3rhs {same}"
                );
            }
        }
        let bits: u64 = factor.iter().fold(0u64, |h, x| h.rotate_left(5) ^ x.to_bits());
        let bits32: u64 =
            factor32.iter().fold(0u64, |h, x| h.rotate_left(5) ^ u64::from(x.to_bits()));
        println!("hash f64 {bits:016x} f32 {bits32:016x}");
        println!(
            "{name:6} supernodal={supernodal} nnz(L)={:>10} order {t_order:.4}s symbolic {t_sym:.4}s numeric f64 {:.4}s f32 {:.4}s solve(3) f64 {:.4}s f32 {:.4}s",
            symbolic.len_val(),
            med(tf),
            med(tf32),
            med(ts),
            med(ts32)
        );
    }
}

//! Solving `A X = B` for `A = M − h·L` (`#V×#V`, symmetric positive definite when `M`
//! is positive and `L` negative semi-definite) and three right-hand sides (`#V×3`).
//!
//! A sparse Cholesky factorization (`LLᵀ`): the symbolic analysis (fill-reducing
//! ordering, elimination tree, supernodes) is done once per mesh, since `A`'s pattern
//! is the mesh's vertex adjacency. The ordering is faer's AMD below [`ND_FROM`]
//! vertices and the geometric nested dissection of
//! [`nested_dissection`](super::ordering::nested_dissection) from there on; the
//! supernodal structure is [`supernodal`]'s (faer's, computed in less time: venus
//! 12–13 → 11 ms, loop1 249 → 178 ms), always supernodal (faer would choose a
//! simplicial factor for small or very sparse factors, which the multifrontal
//! factorization beats: crank per step 77 → 27 ms); faer's own analysis only where
//! an ordering or a plan fails.
//! A supernodal factor is computed by [`Multifrontal`] on that structure (parallel
//! over subtrees of the elimination tree: venus 52 → 25–30 ms per factorization; faer's
//! own numeric factorization parallelizes only inside supernodes, which are small
//! here, and ran no faster on two threads than on one) and solved by [`Substitution`]
//! (three interleaved columns per pass, parallel over subtrees: loop1's solves 3.5 →
//! 2.3 s over five steps). faer's factor (only without a plan) is computed and solved
//! by faer with `Par::Seq`, the first two columns and the third as two tasks
//! (`solve_split`). In cMCF `A_t` changes only on its
//! diagonal from step to step, so two strategies ([`SolverKind`]):
//!
//! * `refactor`: a numeric factorization of `A_t` every step, then two triangular
//!   solves;
//! * `pcg`: the last factor as preconditioner for the conjugate gradient method,
//!   warm-started at the current positions; only when it needs more than
//!   [`PCG_MAX_ITERS`] iterations is `A_t` refactorized (and that factor becomes the
//!   preconditioner); after a solve that took more than [`PCG_REFRESH_ITERS`], the
//!   next step refactorizes first. Its residual tolerance is [`PCG_TOLERANCE`].
//!
//! Dot products are summed sequentially in index order and the matrix product runs by
//! rows, so the results do not depend on the thread count.

use std::sync::Arc;
use std::time::Instant;

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LltRef, SymbolicCholesky,
    SymmetricOrdering,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, Mat, Par, Side};
use serde::Serialize;

use super::multifrontal::Multifrontal;
use super::ordering::{amd_order, nested_dissection_permutation, permutation};
use super::pattern::{Pattern, SparseSym};
use super::substitution::Substitution;
use super::symbolic::supernodal;

/// From this many vertices on, the factor's ordering is [`nested_dissection`](super::ordering::nested_dissection) instead
/// of faer's AMD. Measured (factor entries; numeric f64 factorization; ordering and
/// symbolic analysis, `examples/solver_lab.rs`): loop1, 537 k vertices: 44.8 M against
/// 51.1 M entries, 0.96 s against 1.47 s, 0.52 s against 1.07 s; igea, 134 k: 9.6 M
/// against 9.4 M, 0.169 s against 0.213 s, 0.13 s against 0.16 s; venus, 50 k: 3.2 M
/// against 2.3 M, 50–57 ms against 42 ms (AMD is better below about 100 k vertices).
pub const ND_FROM: usize = 100_000;

/// The factor's expected entries per entry of `A`'s pattern (both triangles), for the
/// memory written while AMD runs: venus 6.7, crank 5.3, armadillo 4.7, igea 10; too
/// few leaves the rest to fault in the first factorization, too many is returned.
const TOUCH_PER_ENTRY: usize = 6;

/// `len` zeros, each page written (not the lazily mapped zero pages of `vec!`).
fn vec_touched(len: usize) -> Vec<f64> {
    let mut v = Vec::new();
    if v.try_reserve_exact(len).is_ok() {
        v.resize(len, 0.0);
    }
    v
}

/// faer's AMD order of `pattern` as `(fwd, inv)` ([`permutation`]); both empty if
/// the pattern does not fit 32-bit indices or AMD fails (faer's own analysis then).
fn amd_permutation(pattern: &Pattern) -> (Vec<usize>, Vec<usize>) {
    let (col_ptr, rows) = upper_u32(pattern).unzip();
    match col_ptr.zip(rows).and_then(|(c, r)| amd_order(pattern.n(), &c, &r)) {
        Some(order) => permutation(order),
        None => (Vec::new(), Vec::new()),
    }
}

/// `pattern`'s upper triangle in compressed columns with 32-bit indices (column `j`
/// is row `j`'s prefix up to its diagonal); `None` if it does not fit.
fn upper_u32(pattern: &Pattern) -> Option<(Vec<u32>, Vec<u32>)> {
    let n = pattern.n();
    let mut col_ptr = Vec::with_capacity(n + 1);
    let mut rows = Vec::with_capacity((pattern.nnz() + n) / 2);
    col_ptr.push(0u32);
    for j in 0..n {
        rows.extend_from_slice(&pattern.cols[pattern.row_ptr[j]..=pattern.diag[j]]);
        col_ptr.push(u32::try_from(rows.len()).ok()?);
    }
    Some((col_ptr, rows))
}

/// How [`Solver::solve`] solves each step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SolverKind {
    /// `"refactor"`: numeric Cholesky refactorization every step.
    Refactor,
    /// `"pcg"`: conjugate gradient preconditioned by the last factor.
    Pcg,
    /// `"pcg_f32"`: as `pcg`, with the factor computed and applied in single
    /// precision (half the memory traffic of the triangular solves, which dominate on
    /// large meshes); the iteration itself is in double precision, so the solution
    /// meets the same residual tolerance. Falls back to `pcg` if the single-precision
    /// factorization fails.
    PcgF32,
    /// `"auto"` {default}: [`SolverKind::Refactor`] below [`REFACTOR_BELOW`] vertices,
    /// where a fresh factor per step is cheaper than the conjugate-gradient iterations
    /// a stale one needs (venus, 50 k vertices: 77 ms against 112 ms per step), and
    /// [`SolverKind::PcgF32`] from there on (igea, 134 k vertices: 0.235 s against
    /// 0.264 s; loop1, 537 k vertices: 1.1 s against ≈2.6 s).
    Auto,
}

/// Below this many vertices [`SolverKind::Auto`] refactorizes every step: refactor
/// won on venus (50 k vertices) and lost on igea (134 k; numbers at
/// [`SolverKind::Auto`]), so the crossover lies between; it is where the ordering
/// switches too ([`ND_FROM`]).
pub const REFACTOR_BELOW: usize = 100_000;

impl SolverKind {
    /// The solver `Auto` stands for on a system of `n` unknowns (others: themselves).
    pub fn resolve(self, n: usize) -> SolverKind {
        match self {
            SolverKind::Auto if n < REFACTOR_BELOW => SolverKind::Refactor,
            SolverKind::Auto => SolverKind::PcgF32,
            k => k,
        }
    }

    /// The name in the report's settings.
    pub fn as_str(self) -> &'static str {
        match self {
            SolverKind::Refactor => "refactor",
            SolverKind::Pcg => "pcg",
            SolverKind::PcgF32 => "pcg_f32",
            SolverKind::Auto => "auto",
        }
    }
}

/// Most conjugate-gradient iterations before [`SolverKind::Pcg`] refactorizes.
pub const PCG_MAX_ITERS: usize = 30;
/// After a conjugate-gradient solve that needed more than this many iterations, the
/// next solve refactorizes first (the preconditioner has drifted too far from `A`).
/// A fresh single-precision factor needs 2 iterations, one a step old 7 on loop1's
/// first steps (the lumped masses change by 5–13 % RMS per step there), and its
/// factorization costs about 5 iterations; loop1 per step (5 steps, pcg_f32):
/// 1.31 s with 8 (one factorization), 1.10–1.15 s with 4, 5 or 6 (three), 1.24–1.29 s
/// with 1 (five).
pub const PCG_REFRESH_ITERS: u32 = 5;
/// Relative residual `‖b − Ax‖₂ / ‖b‖₂` at which a column of the conjugate gradient
/// counts as solved. The position error it leaves (about as relative) is far below
/// the flow's own time-discretization error; 1e-10 cost loop1 0.6 s more per step.
pub const PCG_TOLERANCE: f64 = 1e-8;

/// Why a solve failed.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SolveError {
    /// `A` or the right-hand side has a non-finite entry.
    #[error("the system has a non-finite entry")]
    NonFinite,
    /// The Cholesky factorization failed: `A` is not numerically positive definite.
    #[error("the Cholesky factorization failed: {0}")]
    Factorization(String),
    /// The solution has a non-finite entry.
    #[error("the solution is not finite")]
    NonFiniteSolution,
}

/// Counters and seconds of a [`Solver`].
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct SolverStats {
    /// Numeric factorizations.
    pub factorizations: u32,
    /// Conjugate-gradient iterations (summed over steps).
    pub pcg_iterations: u32,
    /// Seconds in symbolic and numeric factorizations.
    pub factor_s: f64,
    /// Seconds in solves (triangular solves, products, conjugate gradient).
    pub solve_s: f64,
}

/// The solver of one mesh's `A = M − hL` systems.
pub struct Solver {
    kind: SolverKind,
    /// Current `A` on the mesh's full pattern.
    a: SparseSym,
    /// The upper triangle of `A` in compressed columns (faer's input): column `j` is
    /// row `j`'s prefix up to its diagonal.
    upper_col_ptr: Vec<usize>,
    upper_rows: Vec<usize>,
    upper_from_full: Vec<usize>,
    upper_values: Vec<f64>,
    /// faer's symbolic analysis, only where its numeric factorization is used (no
    /// multifrontal plan); the structure is the same either way
    /// ([`supernodal`](super::symbolic::supernodal)).
    symbolic: Option<SymbolicCholesky<usize>>,
    /// Entries in the factor.
    len_val: usize,
    factor: Vec<f64>,
    /// The single-precision factor (`pcg_f32`), and its input.
    factor32: Vec<f32>,
    upper_values32: Vec<f32>,
    single: bool,
    factored: bool,
    /// Set when `A` changed since the last factorization.
    stale: bool,
    /// Set when the next conjugate-gradient solve should refactorize first.
    refresh: bool,
    /// Scratch of the numeric factorization and of the solves, and of the third
    /// column's solve ([`solve_split`]).
    scratch: MemBuffer,
    scratch2: MemBuffer,
    /// The right-hand sides of the triangular solves (column-major), reused.
    buf64: Mat<f64>,
    buf32: Mat<f32>,
    /// The substitution plan of a supernodal factor ([`Substitution`]), and its
    /// scratch.
    substitution: Option<Substitution>,
    /// The numeric factorization on that plan ([`Multifrontal`]); faer's when `None`.
    multifrontal: Option<Multifrontal>,
    permuted: Vec<[f64; 3]>,
    /// Counters.
    pub stats: SolverStats,
}

impl Solver {
    /// The symbolic analysis of `pattern`, whose vertices are at `positions` (for the
    /// fill-reducing ordering).
    pub fn new(
        pattern: &Arc<Pattern>,
        positions: &[[f64; 3]],
        kind: SolverKind,
    ) -> Result<Solver, SolveError> {
        Solver::with_ordering(pattern, positions, kind, pattern.n() >= ND_FROM)
    }

    /// As [`Solver::new`], ordered by nested dissection if `nd`, else by AMD.
    fn with_ordering(
        pattern: &Arc<Pattern>,
        positions: &[[f64; 3]],
        kind: SolverKind,
        nd: bool,
    ) -> Result<Solver, SolveError> {
        let t = Instant::now();
        let n = pattern.n();
        let kind = kind.resolve(n);
        let single = kind == SolverKind::PcgF32;
        let ((fwd, inv), touched) = if nd {
            // Nested dissection runs its halves on both cores already.
            let order =
                nested_dissection_permutation(positions, &pattern.row_ptr, &pattern.cols);
            (order, Vec::new())
        } else {
            // faer's AMD on a 32-bit upper triangle (the order faer's own
            // `SymmetricOrdering::Amd` computes, faster: `amd_order`) is sequential;
            // meanwhile the other core writes the factor's likely memory once, so that
            // the first factorization does not take its page faults (venus: 7.4 k
            // faults, ≈ 12 ms, in the first of five steps).
            rayon::join(
                || amd_permutation(pattern),
                || match single {
                    true => Vec::new(),
                    false => vec_touched(pattern.nnz().saturating_mul(TOUCH_PER_ENTRY)),
                },
            )
        };
        // meshfix's own symbolic analysis (faer's structure, cheaper: `symbolic`),
        // then the substitution and multifrontal plans on it; faer's analysis only
        // where those do not apply (no custom order, a plan declined).
        let own = match fwd.is_empty() {
            false => supernodal(&pattern.row_ptr, &pattern.cols, &fwd, &inv),
            true => None,
        };
        let mut substitution =
            own.as_ref().and_then(|sn| Substitution::from_supernodes(sn, Some(&fwd)));
        let mut multifrontal =
            substitution.as_ref().and_then(|sub| Multifrontal::new(sub, pattern));
        let mut symbolic = None;
        let mut len_val = own.as_ref().map_or(0, |sn| sn.val_ptr[sn.len()]);
        // The upper triangle in faer's form, only for faer's analysis and numeric
        // factorization.
        let (mut upper_col_ptr, mut upper_rows, mut upper_from_full) =
            (Vec::new(), Vec::new(), Vec::new());
        if multifrontal.is_none() {
            upper_col_ptr.reserve(n + 1);
            upper_col_ptr.push(0);
            for j in 0..n {
                for k in pattern.row_ptr[j]..=pattern.diag[j] {
                    upper_rows.push(pattern.cols[k] as usize);
                    upper_from_full.push(k);
                }
                upper_col_ptr.push(upper_rows.len());
            }
            let sym = SymbolicSparseColMatRef::new_checked(
                n,
                n,
                &upper_col_ptr,
                None,
                &upper_rows,
            );
            let ordering = match fwd.is_empty() {
                false => SymmetricOrdering::Custom(PermRef::new_checked(&fwd, &inv, n)),
                true => SymmetricOrdering::Amd,
            };
            let faers = factorize_symbolic_cholesky(
                sym,
                Side::Upper,
                ordering,
                CholeskySymbolicParams::default(),
            )
            .map_err(|e| SolveError::Factorization(format!("{e:?}")))?;
            substitution = Substitution::new(&faers);
            multifrontal =
                substitution.as_ref().and_then(|sub| Multifrontal::new(sub, pattern));
            len_val = faers.len_val();
            symbolic = Some(faers);
        }
        // faer's numeric factorization and solves, their scratch and the copies of
        // `A`'s upper triangle they read, only where the own ones do not apply.
        let faer_factors = multifrontal.is_none();
        let (scratch, scratch2) = match (&symbolic, faer_factors) {
            (Some(symbolic), true) => {
                let req = symbolic
                    .factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default())
                    .or(symbolic.solve_in_place_scratch::<f64>(3, Par::Seq))
                    .or(symbolic.factorize_numeric_llt_scratch::<f32>(
                        Par::Seq,
                        Default::default(),
                    ))
                    .or(symbolic.solve_in_place_scratch::<f32>(3, Par::Seq));
                let req2 = symbolic
                    .solve_in_place_scratch::<f64>(1, Par::Seq)
                    .or(symbolic.solve_in_place_scratch::<f32>(1, Par::Seq));
                (MemBuffer::new(req), MemBuffer::new(req2))
            }
            _ => (MemBuffer::new(StackReq::EMPTY), MemBuffer::new(StackReq::EMPTY)),
        };
        let (factor, factor32) = if single {
            (Vec::new(), vec![0.0f32; len_val])
        } else if touched.is_empty() {
            (vec![0.0; len_val], Vec::new())
        } else {
            // Grown or shrunk in place where the allocator can (a large block is
            // remapped, not copied), keeping the pages already written.
            let mut f = touched;
            f.resize(len_val, 0.0);
            f.shrink_to_fit();
            (f, Vec::new())
        };
        let upper_len = if faer_factors { upper_rows.len() } else { 0 };
        let upper_values = vec![0.0; upper_len];
        let upper_values32 = if single { vec![0.0f32; upper_len] } else { Vec::new() };
        let stats =
            SolverStats { factor_s: t.elapsed().as_secs_f64(), ..Default::default() };
        Ok(Solver {
            kind,
            a: SparseSym {
                pattern: Arc::clone(pattern),
                values: vec![0.0; pattern.nnz()],
            },
            upper_col_ptr,
            upper_rows,
            upper_from_full,
            upper_values,
            symbolic,
            len_val,
            factor,
            factor32,
            upper_values32,
            single,
            factored: false,
            stale: true,
            refresh: false,
            scratch,
            scratch2,
            buf64: Mat::new(),
            buf32: Mat::new(),
            substitution,
            multifrontal,
            permuted: Vec::new(),
            stats,
        })
    }

    /// Forgets `A`, the factor and the counters, keeping the analysis: the state of
    /// [`Solver::new`] on the same pattern, for a new flow on it (another stiffness),
    /// without ordering it again (venus: 50 ms).
    pub fn restart(&mut self) {
        self.factored = false;
        self.stale = true;
        self.refresh = false;
        self.stats = SolverStats::default();
    }

    /// Entries in the Cholesky factor.
    pub fn factor_nnz(&self) -> usize {
        self.len_val
    }

    /// Sets `A = diag(mass) − h·stiffness`.
    pub fn set_matrix(&mut self, stiffness: &SparseSym, mass: &[f64], h: f64) {
        let p = Arc::clone(&self.a.pattern);
        for (a, l) in self.a.values.iter_mut().zip(&stiffness.values) {
            *a = -h * l;
        }
        for (i, &d) in p.diag.iter().enumerate() {
            self.a.values[d] += mass[i];
        }
        self.stale = true;
    }

    /// The current `A`.
    pub fn matrix(&self) -> &SparseSym {
        &self.a
    }

    /// Factorizes the current `A` (numeric phase only).
    pub fn refactor(&mut self) -> Result<(), SolveError> {
        let t = Instant::now();
        let r = self.refactor_inner(false);
        self.stats.factor_s += t.elapsed().as_secs_f64();
        r
    }

    /// The numeric factorization; with the multifrontal plan and `fused`, also the
    /// forward substitution of `self.permuted` (double precision only).
    fn refactor_inner(&mut self, fused: bool) -> Result<(), SolveError> {
        if !self.a.is_finite() {
            self.factored = false;
            return Err(SolveError::NonFinite);
        }
        if let (Some(sub), Some(mf)) = (&self.substitution, &self.multifrontal) {
            // Double-precision arithmetic whatever the factor's storage: a failure is
            // `A`'s own, not a rounding of the single-precision factor.
            self.stats.factorizations += 1;
            let x: &mut [[f64; 3]] = if fused { &mut self.permuted } else { &mut [] };
            let r = match self.single {
                true => mf.factorize_forward(sub, &self.a.values, &mut self.factor32, x),
                false => mf.factorize_forward(sub, &self.a.values, &mut self.factor, x),
            };
            self.factored = r.is_ok();
            self.stale = r.is_err();
            return r
                .map_err(|_| SolveError::Factorization("not positive definite".into()));
        }
        let Some(symbolic) = &self.symbolic else {
            self.factored = false;
            return Err(SolveError::Factorization("no symbolic analysis".into()));
        };
        let n = self.a.pattern.n();
        let sym = SymbolicSparseColMatRef::new_checked(
            n,
            n,
            &self.upper_col_ptr,
            None,
            &self.upper_rows,
        );
        if self.single {
            for (u, &k) in self.upper_values32.iter_mut().zip(&self.upper_from_full) {
                *u = self.a.values[k] as f32;
            }
            let a = SparseColMatRef::new(sym, &self.upper_values32);
            let r = symbolic.factorize_numeric_llt(
                &mut self.factor32,
                a,
                Side::Upper,
                Default::default(),
                Par::Seq,
                MemStack::new(&mut self.scratch),
                Default::default(),
            );
            self.stats.factorizations += 1;
            if r.is_ok() && self.factor32.iter().all(|v| v.is_finite()) {
                self.factored = true;
                self.stale = false;
                return Ok(());
            }
            // Not positive definite in single precision: double from now on.
            self.single = false;
            self.factor32 = Vec::new();
            self.upper_values32 = Vec::new();
            self.factor = vec![0.0; self.len_val];
        }
        for (u, &k) in self.upper_values.iter_mut().zip(&self.upper_from_full) {
            *u = self.a.values[k];
        }
        let a = SparseColMatRef::new(sym, &self.upper_values);
        let r = symbolic
            .factorize_numeric_llt(
                &mut self.factor,
                a,
                Side::Upper,
                Default::default(),
                Par::Seq,
                MemStack::new(&mut self.scratch),
                Default::default(),
            )
            .map(|_| ());
        self.stats.factorizations += 1;
        match r {
            Ok(_) if self.factor.iter().all(|v| v.is_finite()) => {
                self.factored = true;
                self.stale = false;
                Ok(())
            }
            Ok(_) => {
                self.factored = false;
                Err(SolveError::Factorization("non-finite factor".into()))
            }
            Err(e) => {
                self.factored = false;
                Err(SolveError::Factorization(format!("{e:?}")))
            }
        }
    }

    /// `z ← F⁻¹ r` with the current factor `F`, through the reused column-major
    /// buffer of the factor's precision (a fresh `#V×3` matrix per application cost
    /// loop1 page faults and strided copies worth ≈ a fifth of a step).
    fn apply_factor(&mut self, r: &[[f64; 3]], z: &mut [[f64; 3]]) {
        let n = r.len();
        if let Some(sub) = &self.substitution {
            match self.single {
                true => sub.solve(&self.factor32, r, z, &mut self.permuted),
                false => sub.solve(&self.factor, r, z, &mut self.permuted),
            }
            return;
        }
        if self.single {
            if self.buf32.nrows() != n {
                self.buf32 = Mat::zeros(n, 3);
            }
            for c in 0..3 {
                for (d, s) in self.buf32.col_as_slice_mut(c).iter_mut().zip(r) {
                    *d = s[c] as f32;
                }
            }
            let Some(symbolic) = &self.symbolic else {
                // Not reached (without faer's analysis there is a substitution plan);
                // a NaN solution would be reported as not finite.
                z.fill([f64::NAN; 3]);
                return;
            };
            let llt = LltRef::new(symbolic, &self.factor32);
            solve_split(llt, self.buf32.as_mut(), &mut self.scratch, &mut self.scratch2);
            for c in 0..3 {
                for (d, s) in z.iter_mut().zip(self.buf32.col_as_slice(c)) {
                    d[c] = f64::from(*s);
                }
            }
            return;
        }
        if self.buf64.nrows() != n {
            self.buf64 = Mat::zeros(n, 3);
        }
        for c in 0..3 {
            for (d, s) in self.buf64.col_as_slice_mut(c).iter_mut().zip(r) {
                *d = s[c];
            }
        }
        let Some(symbolic) = &self.symbolic else {
            z.fill([f64::NAN; 3]);
            return;
        };
        let llt = LltRef::new(symbolic, &self.factor);
        solve_split(llt, self.buf64.as_mut(), &mut self.scratch, &mut self.scratch2);
        for c in 0..3 {
            for (d, s) in z.iter_mut().zip(self.buf64.col_as_slice(c)) {
                d[c] = *s;
            }
        }
    }

    /// Solves `A X = B` for the `#V×3` `rhs`, starting the conjugate gradient from
    /// `guess` (ignored by `refactor`).
    pub fn solve(
        &mut self,
        rhs: &[[f64; 3]],
        guess: &[[f64; 3]],
    ) -> Result<Vec<[f64; 3]>, SolveError> {
        if rhs.iter().any(|r| r.iter().any(|x| !x.is_finite())) {
            return Err(SolveError::NonFinite);
        }
        let direct = match self.kind {
            // `Auto` is resolved in `new`; refactorizing is its safe reading.
            SolverKind::Refactor | SolverKind::Auto => true,
            SolverKind::Pcg => !self.factored || self.refresh,
            // A single-precision factor is never exact: always iterate.
            SolverKind::PcgF32 if self.single => {
                if !self.factored || self.refresh {
                    self.refactor()?;
                }
                false
            }
            SolverKind::PcgF32 => !self.factored || self.refresh,
        };
        self.refresh = false;
        if direct && (self.stale || !self.factored) && !self.single {
            if let Some(x) = self.refactor_and_solve(rhs)? {
                return Ok(x);
            }
        }
        if direct && (self.stale || !self.factored) {
            self.refactor()?;
        }
        let t = Instant::now();
        let x = if direct {
            Some(self.direct(rhs))
        } else {
            let before = self.stats.pcg_iterations;
            let x = self.pcg(rhs, guess);
            self.refresh = self.stats.pcg_iterations - before > PCG_REFRESH_ITERS;
            x
        };
        self.stats.solve_s += t.elapsed().as_secs_f64();
        let x = match x {
            Some(x) => x,
            None => {
                self.refactor()?;
                let t = Instant::now();
                let x = match self.single {
                    true => self.pcg(rhs, guess).ok_or(SolveError::NonFiniteSolution)?,
                    false => self.direct(rhs),
                };
                self.stats.solve_s += t.elapsed().as_secs_f64();
                x
            }
        };
        if x.iter().any(|r| r.iter().any(|v| !v.is_finite())) {
            return Err(SolveError::NonFiniteSolution);
        }
        Ok(x)
    }

    /// Refactorizes `A` with the forward substitution of `rhs` fused in
    /// ([`Multifrontal::factorize_forward`]: each front's rows are solved while it is
    /// in cache, sparing one pass over the factor), then substitutes backward; `None`
    /// without a multifrontal plan.
    fn refactor_and_solve(
        &mut self,
        rhs: &[[f64; 3]],
    ) -> Result<Option<Vec<[f64; 3]>>, SolveError> {
        let Some(sub) =
            self.substitution.as_ref().filter(|_| self.multifrontal.is_some())
        else {
            return Ok(None);
        };
        let t = Instant::now();
        sub.permute(rhs, &mut self.permuted);
        let r = self.refactor_inner(true);
        self.stats.factor_s += t.elapsed().as_secs_f64();
        r?;
        let t = Instant::now();
        let mut x = vec![[0.0; 3]; rhs.len()];
        let sub = self.substitution.as_ref().expect("checked above");
        sub.backward_unpermute(&self.factor, &mut self.permuted, &mut x);
        self.stats.solve_s += t.elapsed().as_secs_f64();
        if x.iter().any(|r| r.iter().any(|v| !v.is_finite())) {
            return Err(SolveError::NonFiniteSolution);
        }
        Ok(Some(x))
    }

    fn direct(&mut self, rhs: &[[f64; 3]]) -> Vec<[f64; 3]> {
        let mut x = vec![[0.0; 3]; rhs.len()];
        self.apply_factor(rhs, &mut x);
        x
    }

    /// The preconditioned conjugate gradient on the three columns at once; `None`
    /// when some column has not converged after [`PCG_MAX_ITERS`] iterations (or
    /// broke down).
    fn pcg(&mut self, b: &[[f64; 3]], guess: &[[f64; 3]]) -> Option<Vec<[f64; 3]>> {
        let n = b.len();
        let mut x = guess.to_vec();
        let mut q = vec![[0.0; 3]; n];
        self.a.mul_into(&x, &mut q);
        let mut r: Vec<[f64; 3]> =
            (0..n).map(|i| std::array::from_fn(|c| b[i][c] - q[i][c])).collect();
        let bnorm = dots(b, b).map(f64::sqrt);
        let mut active: [bool; 3] =
            std::array::from_fn(|c| dots(&r, &r)[c].sqrt() > PCG_TOLERANCE * bnorm[c]);
        if !active.iter().any(|&a| a) {
            return Some(x);
        }
        let mut z = vec![[0.0; 3]; n];
        self.apply_factor(&r, &mut z);
        let mut p = z.clone();
        let mut rz = dots(&r, &z);
        for _ in 0..PCG_MAX_ITERS {
            self.stats.pcg_iterations += 1;
            self.a.mul_into(&p, &mut q);
            let pq = dots(&p, &q);
            let alpha: [f64; 3] = std::array::from_fn(|c| {
                if active[c] && pq[c] > 0.0 {
                    rz[c] / pq[c]
                } else {
                    0.0
                }
            });
            // x += αp and r −= αq, with ‖r‖² summed in index order on the way.
            let mut rr = [0.0; 3];
            for i in 0..n {
                for c in 0..3 {
                    x[i][c] += alpha[c] * p[i][c];
                    r[i][c] -= alpha[c] * q[i][c];
                    rr[c] += r[i][c] * r[i][c];
                }
            }
            for c in 0..3 {
                if !rr[c].is_finite() {
                    return None;
                }
                if active[c]
                    && (rr[c].sqrt() <= PCG_TOLERANCE * bnorm[c]
                        || pq[c].is_nan()
                        || pq[c] <= 0.0)
                {
                    active[c] = false;
                }
            }
            if !active.iter().any(|&a| a) {
                return Some(x);
            }
            self.apply_factor(&r, &mut z);
            let rz_new = dots(&r, &z);
            let beta: [f64; 3] =
                std::array::from_fn(|c| if active[c] { rz_new[c] / rz[c] } else { 0.0 });
            for (pi, zi) in p.iter_mut().zip(&z) {
                for c in 0..3 {
                    pi[c] = zi[c] + beta[c] * pi[c];
                }
            }
            rz = rz_new;
        }
        None
    }
}

/// `X ← F⁻¹ X` for the three columns of `x`: the first two and the third as two
/// tasks (`rayon::join`), so that the second core works on one large mesh's solve.
/// The split is the same whether or not the tasks run in parallel, so the result does
/// not depend on the thread count.
fn solve_split<T: faer::traits::ComplexField>(
    llt: LltRef<'_, usize, T>,
    x: faer::MatMut<'_, T>,
    scratch: &mut MemBuffer,
    scratch2: &mut MemBuffer,
) {
    let (a, b) = x.split_at_col_mut(2);
    rayon::join(
        || llt.solve_in_place_with_conj(Conj::No, a, Par::Seq, MemStack::new(scratch)),
        || llt.solve_in_place_with_conj(Conj::No, b, Par::Seq, MemStack::new(scratch2)),
    );
}

/// Column-wise dot products, summed in index order.
fn dots(a: &[[f64; 3]], b: &[[f64; 3]]) -> [f64; 3] {
    let mut s = [0.0; 3];
    for (x, y) in a.iter().zip(b) {
        for c in 0..3 {
            s[c] += x[c] * y[c];
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flow::{
        families, mass::mass_matrix, stiffness::stiffness_matrix, Laplacian, Mass,
    };

    #[test]
    fn both_solvers_agree_and_solve() {
        let m = families::bumpy_sphere();
        let pattern = Arc::new(Pattern::new(m.positions.len(), &m.faces));
        let l = stiffness_matrix(&m.positions, &m.faces, &pattern, Laplacian::Cotan);
        let (mass, _) = mass_matrix(&m.positions, &m.faces, Mass::Barycentric);
        let rhs: Vec<[f64; 3]> =
            m.positions.iter().zip(&mass).map(|(p, w)| p.map(|x| x * w)).collect();
        let mut out = Vec::new();
        let kinds = [SolverKind::Refactor, SolverKind::Pcg, SolverKind::PcgF32];
        for (kind, nd) in kinds.iter().flat_map(|&k| [(k, false), (k, true)]) {
            let mut s = Solver::with_ordering(&pattern, &m.positions, kind, nd).unwrap();
            s.set_matrix(&l, &mass, 1e-2);
            s.solve(&rhs, &m.positions).unwrap();
            // A different diagonal: PCG reuses the old factor.
            let mass2: Vec<f64> = mass.iter().map(|w| w * 1.1).collect();
            s.set_matrix(&l, &mass2, 1e-2);
            let x = s.solve(&rhs, &m.positions).unwrap();
            let ax = s.matrix().mul(&x);
            for (y, b) in ax.iter().zip(&rhs) {
                for c in 0..3 {
                    assert!((y[c] - b[c]).abs() < 1e-9, "{kind:?} {nd}");
                }
            }
            out.push(x);
        }
        for o in &out[1..] {
            for (a, b) in out[0].iter().zip(o) {
                for c in 0..3 {
                    assert!((a[c] - b[c]).abs() < 1e-8);
                }
            }
        }
    }
    #[test]
    fn a_restarted_solver_is_a_new_one() {
        // A solver kept across a flow's attempts: after `restart`, the solves of a
        // second stiffness are those of a solver made for it, to the bit.
        let m = families::bumpy_sphere();
        let pattern = Arc::new(Pattern::new(m.positions.len(), &m.faces));
        let cotan = stiffness_matrix(&m.positions, &m.faces, &pattern, Laplacian::Cotan);
        let other = stiffness_matrix(
            &m.positions,
            &m.faces,
            &pattern,
            Laplacian::MollifiedClipped,
        );
        let (mass, _) = mass_matrix(&m.positions, &m.faces, Mass::Barycentric);
        let mass2: Vec<f64> = mass.iter().map(|w| w * 1.1).collect();
        let rhs: Vec<[f64; 3]> =
            m.positions.iter().zip(&mass).map(|(p, w)| p.map(|x| x * w)).collect();
        let bits = |x: Vec<[f64; 3]>| -> Vec<u64> {
            x.iter().flat_map(|p| p.map(f64::to_bits)).collect()
        };
        let run = |s: &mut Solver| {
            let mut out = Vec::new();
            for w in [&mass, &mass2] {
                s.set_matrix(&other, w, 1e-2);
                out.extend(bits(s.solve(&rhs, &m.positions).unwrap()));
            }
            (out, s.stats.factorizations)
        };
        for kind in [SolverKind::Refactor, SolverKind::Pcg, SolverKind::PcgF32] {
            let mut kept = Solver::new(&pattern, &m.positions, kind).unwrap();
            kept.set_matrix(&cotan, &mass, 1e-2);
            kept.solve(&rhs, &m.positions).unwrap();
            kept.restart();
            let mut fresh = Solver::new(&pattern, &m.positions, kind).unwrap();
            assert!(run(&mut kept) == run(&mut fresh), "{kind:?}");
        }
    }
}

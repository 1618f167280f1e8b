//! Conformalized mean curvature flow (DESIGN.md "cMCF", issue #8).
//!
//! Kazhdan, Solomon, Ben-Chen, "Can Mean-Curvature Flow be Modified to be
//! Non-singular?", SGP 2012; reference implementation: gptoolbox
//! `mesh/conformalized_mean_curvature_flow.m`. The stiffness variants follow
//! Sharp & Crane, "A Laplacian for Nonmanifold Triangle Meshes", SGP 2020 (intrinsic
//! mollification), and the mass matrices Meyer, Desbrun, Schröder, Barr, "Discrete
//! Differential-Geometry Operators for Triangulated 2-Manifolds", VisMath 2003.
//!
//! One operator per file:
//!
//! * [`mod@clean`]: drops faces with a repeated index, repeated faces and unreferenced
//!   vertices (no flow can separate two faces on the same three vertices);
//! * [`pattern`]: the `#V×#V` sparsity pattern (vertex adjacency + diagonal), built once;
//! * [`components`]: per-face connected-component ids (union-find over shared edges);
//! * [`stiffness`]: the Laplacian `L` (`#V×#V`, negative semi-definite, `L·1 = 0`);
//! * [`mass`]: the lumped mass `M` (`#V`, the diagonal);
//! * [`normalize`]: area, area-weighted centroid, signed volume, unit-area frame;
//! * [`solve`]: sparse Cholesky of `A = M − h·L` (symbolic analysis once) and the
//!   warm-started preconditioned conjugate gradient that reuses one factor;
//! * [`symbolic`]: the supernodal symbolic analysis (elimination tree, column counts,
//!   supernodes and their rows; faer's structure exactly);
//! * [`multifrontal`]: the numeric Cholesky factorization on that supernodal
//!   structure, multifrontal and parallel over subtrees;
//! * [`substitution`]: forward and back substitution with the supernodal factor on
//!   three interleaved right-hand sides, parallel over subtrees;
//! * [`cmcf()`]: the loop, its stop reasons and history.
//!
//! **Frames.** Every step works on the *normalized* iterate (unit area, centred at the
//! area-weighted centroid), so the time step `h` means the same flow for every input
//! scale (gptoolbox normalizes only after the first step). Positions handed out —
//! [`FlowOutcome::positions`], [`FlowObserver::iterate`], the history's area and
//! volume — are in the *input* frame (the input's area and centroid restored), and the
//! self-intersection test runs on exactly those positions.
//!
//! **Boundaries, several components, genus.** The operators need no closed surface:
//! on an open mesh the cotangent weights of boundary edges come from their one face,
//! which is the natural (Neumann) boundary condition of libigl's `cotmatrix`, so the
//! boundary flows too (it shrinks, as in gptoolbox). Components are normalized
//! *together* (one area, one centroid), so each keeps its share of the area only
//! approximately: a small component can shrink towards a point, which is detected
//! ([`StopReason::Collapsed`]). A surface of genus > 0 has no conformal map to a
//! sphere: cMCF pinches its handles in finite time, long before which the flow usually
//! embeds it; without `until_embedded` it runs into `converged`, `collapsed` or
//! `max_iters`.

pub mod clean;
pub mod cmcf;
pub mod components;
pub mod mass;
pub mod multifrontal;
pub mod normalize;
pub mod ordering;
pub mod pattern;
pub mod reinflate;
pub mod solve;
pub mod stiffness;
pub mod substitution;
pub mod symbolic;

/// The test mesh families (one generator for every stage's tests).
#[cfg(test)]
pub(crate) use crate::mesh::families;

use serde::{Deserialize, Serialize};

pub use clean::{clean, Cleaned, Repairs};
pub use cmcf::cmcf;
pub use components::face_components;
pub use mass::mass_matrix;
pub use pattern::{Pattern, SparseSym};
pub use solve::{Solver, SolverKind};
pub use stiffness::stiffness_matrix;

/// The fixed stiffness `L0` (`--laplacian`), built once from the normalized input.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Laplacian {
    /// `"cotan"`: libigl/gptoolbox `cotmatrix` exactly (`½·cot` weights, area by
    /// Kahan's Heron formula from the edge lengths). A zero-area face gives infinite
    /// weights, reported as [`StopReason::NumericalFailure`] (gptoolbox: singular
    /// factor).
    Cotan,
    /// `"mollified"`: cotan weights of intrinsically mollified edge lengths (Sharp &
    /// Crane 2020 §4.5): the least ε added to every edge length so that every triangle
    /// inequality holds with margin δ = 1e-5 × mean edge length. Finite on every input.
    Mollified,
    /// `"clipped"`: cotan with negative off-diagonal weights set to 0 (diagonal = −row
    /// sum), an M-matrix: the flow cannot fold a face over its neighbours as fast.
    Clipped,
    /// `"mollified-clipped"`: mollified, then clipped. Finite on every input.
    MollifiedClipped,
    /// `"auto"`: [`Laplacian::AUTO_SEQUENCE`] in turn, each started from the input,
    /// moving on when one ends intersecting (`until_embedded` only; without it, the
    /// first of the sequence). The default, chosen by the sweep in
    /// `target/flow_sweep.md` (examples/flow_sweep.rs).
    Auto,
}

impl Laplacian {
    /// The variants [`Laplacian::Auto`] tries, in order.
    ///
    /// Measured (target/flow_sweep.md, h = 1e-3, the 17 closed self-intersecting
    /// shared meshes): mollified-clipped embeds 16 (crank in 3 steps, polygirl in 1;
    /// it stalls on thingi10k_68246), mollified embeds 14 (68246 in 1 step; stalls on
    /// cow1, polygirl, crank), cotan 11 and clipped 14 (both fail on the Thingi STLs'
    /// zero-area faces). Mollified-clipped first, then mollified, embeds all 17.
    ///
    /// Both can stall on a coarse mesh whose fold needs a long flow (the bundled
    /// `dented_box.off`: a vertex pushed through the opposite face, 13 vertices): the
    /// stall test fires at flow time 0.064 with h = 1e-3 while the flow needs ≈ 0.2.
    /// The third attempt takes 30× the time step, so the same 64-step budget reaches
    /// flow time ≈ 2 (implicit steps stay stable at any h); it is never reached on the
    /// shared meshes. On the dented box it embeds in 6 steps, but inside out
    /// ([`StopReason::Inverted`]), as every time step does there (and the gptoolbox
    /// port): the flow drags the top through the bottom after the pushed vertex.
    ///
    /// The fourth takes a tenth of the time step, for a mesh whose flow crushes part
    /// of it ([`StopReason::Collapsed`]) before the pairs are gone at every step
    /// above: vhacd_camel with 5 % of its faces removed, with T-junction cracks, or
    /// beside its mirror image collapses with the first three and embeds in one
    /// step of 1e-4 (the shared meshes never reach it). Its stall test looks at a
    /// tenth of the flow time too, so that a flow no step helps ends within about
    /// 64 of its steps; it runs only after an attempt that collapsed.
    ///
    /// Each entry is a stiffness and the factor on `--time-step` it runs with.
    pub const AUTO_SEQUENCE: [(Laplacian, f64); 4] = [
        (Laplacian::MollifiedClipped, 1.0),
        (Laplacian::Mollified, 1.0),
        (Laplacian::MollifiedClipped, 30.0),
        (Laplacian::MollifiedClipped, 0.1),
    ];

    /// The `--laplacian` name.
    pub fn as_str(self) -> &'static str {
        match self {
            Laplacian::Cotan => "cotan",
            Laplacian::Mollified => "mollified",
            Laplacian::Clipped => "clipped",
            Laplacian::MollifiedClipped => "mollified-clipped",
            Laplacian::Auto => "auto",
        }
    }

    /// The variant named `name` (see [`Laplacian::as_str`]).
    pub fn from_name(name: &str) -> Option<Laplacian> {
        [
            Laplacian::Cotan,
            Laplacian::Mollified,
            Laplacian::Clipped,
            Laplacian::MollifiedClipped,
            Laplacian::Auto,
        ]
        .into_iter()
        .find(|l| l.as_str() == name)
    }

    /// Whether the edge lengths are mollified.
    pub fn mollified(self) -> bool {
        matches!(self, Laplacian::Mollified | Laplacian::MollifiedClipped)
    }

    /// Whether negative off-diagonal weights are clipped to 0.
    pub fn clipped(self) -> bool {
        matches!(self, Laplacian::Clipped | Laplacian::MollifiedClipped)
    }
}

/// The lumped mass `M_t` (`--mass`), rebuilt every step from the current positions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Mass {
    /// `"barycentric"`: a third of each face's area to each corner {default}.
    Barycentric,
    /// `"voronoi"`: Meyer et al. 2003 circumcentric Voronoi areas,
    /// `⅛(|e_ij|² cot k + |e_ik|² cot j)`; negative at obtuse corners (then `A` may
    /// not be positive definite: numerical failure).
    Voronoi,
    /// `"mixed"`: Meyer et al. 2003 mixed Voronoi areas (libigl's `MASSMATRIX_TYPE_VORONOI`):
    /// Voronoi for non-obtuse faces; for an obtuse face, half its area to the obtuse
    /// corner and a quarter to each other. Positive; sums to the area.
    Mixed,
}

impl Mass {
    /// The `--mass` name.
    pub fn as_str(self) -> &'static str {
        match self {
            Mass::Barycentric => "barycentric",
            Mass::Voronoi => "voronoi",
            Mass::Mixed => "mixed",
        }
    }

    /// The variant named `name`.
    pub fn from_name(name: &str) -> Option<Mass> {
        [Mass::Barycentric, Mass::Voronoi, Mass::Mixed]
            .into_iter()
            .find(|m| m.as_str() == name)
    }
}

/// `--method`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// `"cmcf"`: conformalized MCF, `L0` fixed from the input {default}.
    Cmcf,
    /// `"mcf"`: classic semi-implicit MCF, `L` rebuilt from the current positions
    /// every step (numeric refactorization every step), for denoising.
    Mcf,
}

impl Method {
    /// The `--method` name.
    pub fn as_str(self) -> &'static str {
        match self {
            Method::Cmcf => "cmcf",
            Method::Mcf => "mcf",
        }
    }
}

/// The parameters of [`cmcf()`]. `FlowParams::default()` is the documented default.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FlowParams {
    /// Time step `h` in normalized (unit-area) units {1e-3}.
    pub time_step: f64,
    /// Most steps per attempt {300}.
    pub max_iters: u32,
    /// Stop at the first embedded iterate; test the input first {true}.
    pub until_embedded: bool,
    /// Bisect the last step `refine` times for the least flow time that still embeds
    /// (only with `until_embedded`) {0}.
    pub refine: u32,
    /// The stiffness {auto}.
    pub laplacian: Laplacian,
    /// The lumped mass {barycentric}.
    pub mass: Mass,
    /// cMCF or classic MCF {cmcf}.
    pub method: Method,
    /// How `A_t` is solved {auto}. Measured per step (mass + solve + normalize,
    /// benches/flow.rs, 2 shared cores, CG tolerance 1e-8): venus 100 k faces:
    /// refactor 77 ms, pcg 149 ms, pcg_f32 112 ms; igea loop1 1.07 M faces (51 M
    /// factor entries under AMD): refactor ≈ 2.6 s, pcg 1.82 s, pcg_f32 1.27 s; with
    /// the nested-dissection ordering (44.8 M entries) and the refresh after 5
    /// iterations, pcg_f32 1.14 s (`flow --max-iters 5`, mass + factorizations +
    /// solve + normalize). The default, `auto`, takes each side where it wins
    /// ([`SolverKind::Auto`]).
    pub solver: SolverKind,
    /// Convergence: the flow is `converged` when the M-weighted RMS displacement of the
    /// unit-area iterate per unit flow time, `sqrt(Σ M_i |U_i − U'_i|²) / h` (Σ M = 1),
    /// falls below this. Scale-free, unlike gptoolbox's `1e-13` on
    /// `trace(((U−U')ᵀM(U−U')).^2)`, which is met after one tiny step. Möbius drift (vertices sliding tangentially on the limit sphere) can keep the measure above it for a long time {1e-3}.
    pub tolerance: f64,
    /// With `until_embedded`: move the first embedded iterate back toward the input
    /// ([`reinflate`](mod@reinflate)) {false}.
    pub reinflate: bool,
    /// How the output format stores coordinates: every exact test that accepts an
    /// iterate runs on them, so that "embedded" holds for the file as written
    /// {exact}.
    pub rounding: Rounding,
}

/// How a format stores coordinates (the writer's rounding of an `f64`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Rounding {
    /// Every `f64` as it is: double PLY, and OBJ/OFF's shortest round-trip decimals.
    #[default]
    Exact,
    /// Single precision, round to nearest (STL, float PLY).
    Single,
}

impl Rounding {
    /// `p` as the format stores it.
    #[inline]
    pub fn apply(self, p: [f64; 3]) -> [f64; 3] {
        match self {
            Rounding::Exact => p,
            // Beyond f32's range the value stays: the writer refuses it, naming the
            // formats that store it.
            Rounding::Single => p.map(|c| match c as f32 {
                r if r.is_finite() => r as f64,
                _ => c,
            }),
        }
    }

    /// Rounds every position in place.
    pub fn apply_all(self, positions: &mut [[f64; 3]]) {
        if self == Rounding::Single {
            for p in positions {
                *p = self.apply(*p);
            }
        }
    }
}

impl Default for FlowParams {
    fn default() -> Self {
        FlowParams {
            time_step: 1e-3,
            max_iters: 300,
            until_embedded: true,
            refine: 0,
            laplacian: Laplacian::Auto,
            mass: Mass::Barycentric,
            method: Method::Cmcf,
            solver: SolverKind::Auto,
            tolerance: 1e-3,
            reinflate: false,
            rounding: Rounding::Exact,
        }
    }
}

/// Why the flow stopped (serialized snake_case, as in the report's `stop_reason`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// `"already_embedded"`: `until_embedded` and the input has no self-intersection:
    /// zero iterations, positions unchanged.
    AlreadyEmbedded,
    /// `"embedded"`: the first embedded iterate (after `refine` bisections).
    Embedded,
    /// `"converged"`: the displacement per unit flow time fell below
    /// [`FlowParams::tolerance`] (with `until_embedded`: while still intersecting).
    Converged,
    /// `"max_iters"`: [`FlowParams::max_iters`] steps were taken.
    MaxIters,
    /// `"numerical_failure"`: a non-finite operator (cotan on a zero-area face), a
    /// failed Cholesky factorization or a non-finite iterate; the last finite iterate
    /// is returned.
    NumericalFailure,
    /// `"timeout"`: the [`Deadline`](crate::deadline::Deadline) passed; the last
    /// finished iterate is returned.
    Timeout,
    /// `"collapsed"`: a component's share of the area fell below 1e-12 of its share in
    /// the input, a face's longest edge fell below 1e-6 of its length in the
    /// normalized input, or a face that had non-zero area in the input has exactly
    /// zero area (exact predicate): the flow is shrinking part of the mesh to a
    /// point. A component (through shared edges) that shares only vertices with a
    /// larger one that has not collapsed, each of its faces one of them (a flap or
    /// a fan at a non-manifold vertex), may: it shrinks onto those vertices. The
    /// iterate before the collapsed one is returned.
    Collapsed,
    /// `"between_components"`: only pairs of faces in different connected components
    /// (through shared edges) intersect: an assembly of interpenetrating parts, which
    /// this flow does not separate (it would shrink each part toward a point). Tested
    /// on the input first: an input whose pairs all lie between components stops at
    /// once, zero iterations, positions unchanged; in an input that also has pairs
    /// within a component, the parts that meet only other parts are held in place
    /// while the rest flows. During the flow: the number of pairs stopped decreasing
    /// at a checkpoint with all of them between components (or the flow converged or
    /// ran out of iterations so).
    BetweenComponents,
    /// `"stalled"`: the number of intersecting pairs, counted at checkpoints
    /// (iterations 16, 32, 64, …), stopped decreasing: the flow stopped helping.
    Stalled,
    /// `"inverted"`: the first embedded iterate of a closed mesh is turned inside out
    /// (its signed volume has the other sign than the input's): the flow pulled part
    /// of the surface through the rest, as cMCF does to a vertex pushed through the
    /// opposite face of a coarse mesh (the gptoolbox port too). The iterate is
    /// returned, free of self-intersections but not a repair; [`Laplacian::Auto`]
    /// tries its next variant first.
    Inverted,
}

impl StopReason {
    /// The report's string.
    pub fn as_str(self) -> &'static str {
        match self {
            StopReason::AlreadyEmbedded => "already_embedded",
            StopReason::Embedded => "embedded",
            StopReason::Converged => "converged",
            StopReason::MaxIters => "max_iters",
            StopReason::NumericalFailure => "numerical_failure",
            StopReason::Timeout => "timeout",
            StopReason::Collapsed => "collapsed",
            StopReason::BetweenComponents => "between_components",
            StopReason::Stalled => "stalled",
            StopReason::Inverted => "inverted",
        }
    }
}

/// One row of [`FlowOutcome::history`]: the state after `iteration` steps (row 0 is
/// the input).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HistoryEntry {
    /// Steps taken.
    pub iteration: u32,
    /// Flow time so far (normalized units).
    pub flow_time: f64,
    /// Whether it self-intersects (`None`: not tested).
    pub intersecting: Option<bool>,
    /// Area, input frame (equals the input's area up to rounding: every iterate is
    /// rescaled to it).
    pub area: f64,
    /// Signed volume, input frame.
    pub signed_volume: f64,
    /// The largest distance of a vertex from its input position, over the input's
    /// bounding-box diagonal (cleaned input). It bounds the symmetric Hausdorff
    /// distance between the iterate and the input from above (every point of a face
    /// is the same barycentric combination of its corners in both), 0 for the input.
    pub moved: f64,
}

/// Seconds spent per phase (summed over steps and attempts).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PhaseTimings {
    /// Cleaning, pattern and components.
    pub clean: f64,
    /// Stiffness assembly.
    pub stiffness: f64,
    /// Mass assembly.
    pub mass: f64,
    /// Symbolic and numeric factorizations.
    pub factor: f64,
    /// Triangular solves and conjugate-gradient iterations.
    pub solve: f64,
    /// Recentring, rescaling, mapping back to the input frame, collapse checks.
    pub normalize: f64,
    /// Exact self-intersection tests.
    pub self_intersections: f64,
    /// The re-inflation (its local flows and exact tests included).
    #[serde(default)]
    pub reinflate: f64,
}

/// One run of the loop for one stiffness variant ([`Laplacian::Auto`] may make two).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Attempt {
    /// The variant used.
    pub laplacian: Laplacian,
    /// Its time step.
    pub time_step: f64,
    /// Steps taken.
    pub iterations: u32,
    /// Why it stopped.
    pub stop_reason: StopReason,
}

/// What [`cmcf()`] returns.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FlowOutcome {
    /// `#V×3` final positions, input frame (of the cleaned mesh's vertices).
    pub positions: Vec<[f64; 3]>,
    /// `#F×3` cleaned faces (indices into `positions`).
    pub faces: Vec<[u32; 3]>,
    /// For every vertex of `positions`, its index in the mesh given to [`cmcf()`].
    pub vertex_map: Vec<u32>,
    /// For every face of `faces`, its index in the mesh given to [`cmcf()`] (what
    /// carries a file's per-corner attributes to the output).
    #[serde(skip)]
    pub face_map: Vec<u32>,
    /// What cleaning removed.
    pub repairs: Repairs,
    /// The stiffness that produced `positions` (never `Auto`).
    pub laplacian: Laplacian,
    /// Every attempt, in order (one unless `Auto` fell back).
    pub attempts: Vec<Attempt>,
    /// Steps taken by the final attempt.
    pub iterations: u32,
    /// Flow time of `positions` (sum of time steps, normalized units; a refined last
    /// step counts with its refined length).
    pub flow_time: f64,
    /// The time step `h` used.
    pub time_step: f64,
    /// Why the final attempt stopped.
    pub stop_reason: StopReason,
    /// Whether `positions` are free of self-intersections (`None`: not tested, i.e.
    /// without `until_embedded`).
    pub embedded: Option<bool>,
    /// `Some(true)` when `positions` intersect as [`FlowParams::rounding`] stores them
    /// but the last iterate is embedded in double precision (the rounding is what
    /// intersects); `None` otherwise.
    pub embedded_in_double: Option<bool>,
    /// The final attempt's history, row 0 = the input.
    pub history: Vec<HistoryEntry>,
    /// The last step's convergence measure (see [`FlowParams::tolerance`]); 0 before
    /// any step.
    pub final_delta: f64,
    /// What the re-inflation did (`None`: not asked for, or nothing embedded to
    /// start from).
    pub reinflation: Option<reinflate::Reinflation>,
    /// Seconds per phase.
    pub timings: PhaseTimings,
}

/// Receives progress from [`cmcf()`].
pub trait FlowObserver {
    /// After each step (`iteration` ≥ 1), with the test's result when it ran.
    fn step(&mut self, iteration: u32, intersecting: Option<bool>) {
        let _ = (iteration, intersecting);
    }

    /// Whether [`FlowObserver::iterate`] wants the positions (they are mapped to the
    /// input frame only then, or when the embedding test needs them).
    fn wants_iterates(&self) -> bool {
        false
    }

    /// Each iterate's `#V×3` positions in the input frame (`--save-steps`), when
    /// [`FlowObserver::wants_iterates`].
    fn iterate(&mut self, iteration: u32, positions: &[[f64; 3]]) {
        let _ = (iteration, positions);
    }
}

/// A [`FlowObserver`] that does nothing.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoObserver;

impl FlowObserver for NoObserver {}

/// Why [`cmcf()`] could not run at all. Failures during the flow are
/// [`StopReason`]s, with the last finite iterate, not errors.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FlowError {
    /// Nothing is left to flow after cleaning (no face with three distinct vertices).
    /// The mesh has no area: there is nothing to repair.
    #[error("no face with three distinct vertices is left after cleaning")]
    Empty,
    /// An input position is NaN or infinite (vertex index given). Fix the file.
    #[error("vertex {0} has a non-finite coordinate")]
    NonFinite(u32),
    /// The input's total area is zero: it cannot be normalized to unit area. Every
    /// face is degenerate (at any scale: the area is measured at a power-of-two scale
    /// where squared coordinates stay in f64's range, [`Frame::of`]).
    ///
    /// [`Frame::of`]: crate::flow::normalize::Frame::of
    #[error("the mesh's area is {0}: every face is degenerate, so it cannot be scaled to unit area")]
    ZeroArea(f64),
    /// A parameter is out of range (`time_step` must be finite and > 0, `tolerance`
    /// ≥ 0).
    #[error("invalid flow parameter: {0}")]
    InvalidParams(String),
    /// A face index is out of range. The mesh was not built by a reader.
    #[error("face {0} indexes a vertex that does not exist")]
    BadIndex(u32),
}

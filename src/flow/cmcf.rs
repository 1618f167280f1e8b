//! The flow loop (DESIGN.md "cMCF"; gptoolbox `conformalized_mean_curvature_flow.m`).
//!
//! 1. [`clean`] the welded input; normalize it to unit area, centred at its
//!    area-weighted centroid (the [`Frame`]).
//! 2. With `until_embedded`, test the cleaned input exactly (or take the test that
//!    `flow` already ran on it, when cleaning changed nothing: [`cmcf_tested`]):
//!    embedded → zero iterations, positions unchanged ([`StopReason::AlreadyEmbedded`]).
//!    Intersecting, but no pair lies within one component (through shared edges) → an
//!    assembly of interpenetrating parts: zero iterations, positions unchanged
//!    ([`StopReason::BetweenComponents`]). The flow would only shrink each part toward
//!    a point until they no longer meet (issue 28: six CAD parts "embedded" in two
//!    steps, crushed). Else the parts (vertex components) none of whose faces is in a
//!    pair within its own part are held where the input has them for the whole flow,
//!    and only the parts that intersect themselves flow (`assembly_parts`), until
//!    no pair lies within a part ([`StopReason::BetweenComponents`]) or none is left.
//! 3. Build `L0` once from the normalized input ([`stiffness_matrix`]); the solver's
//!    symbolic analysis once per mesh (a fallback attempt keeps it: the pattern is
//!    the same).
//! 4. Each step: `M_t` from the current unit-area iterate `U_t` ([`mass_matrix`]);
//!    solve `(M_t − h·L0) U_{t+1} = M_t U_t`; recentre and rescale to unit area; check
//!    for collapse; map to the input frame and test with the one [`SelfIntersector`]
//!    (refitted, early exit). At checkpoints (iterations 4, 8, 16, …) while
//!    intersecting, the pairs are counted (up to [`STALL_PAIRS_PER_FACE`] per face);
//!    once [`STALL_FLOW_TIME`] has passed, a count that did not fall since the
//!    previous checkpoint stops the flow:
//!    [`StopReason::BetweenComponents`] when both checkpoints had only pairs between
//!    different components, else [`StopReason::Stalled`].
//! 5. With `refine = K`, the embedding step is bisected K times for the least step
//!    length from the last intersecting iterate that still embeds (embedding need not
//!    be monotone in the step length: this finds *a* transition point, the smallest
//!    embedded length among those tried).
//!
//! Parts that no step can move are held where they are (their rows of `A` unit rows,
//! their positions put back after each normalization; `Hold`): parts whose mass is
//! zero at the rounding level of their stiffness (`Context::massless`: stray
//! zero-area faces and rounding slivers make `M − hL` singular), parts that collapse
//! within the attempt's first step, and parts that thin until the factorization
//! fails. An embedded iterate is inside out when one of its closed parts is.
//!
//! `Method::Mcf` rebuilds `L` from `U_t` every step (and refactorizes).
//! [`Laplacian::Auto`] runs its variants in turn from the input (see there).

use std::sync::Arc;
use std::time::Instant;

use rayon::prelude::*;

use super::clean::clean;
use super::components::{face_components, vertex_components};
use super::mass::{barycentric_from_areas, cross, face_areas, mass_matrix};
use super::normalize::{signed_volume, Frame};
use super::pattern::{Pattern, SparseSym};
use super::solve::{Solver, SolverKind};
use super::stiffness::stiffness_matrix;
use super::{
    Attempt, FlowError, FlowObserver, FlowOutcome, FlowParams, HistoryEntry, Laplacian,
    Mass, Method, PhaseTimings, StopReason,
};
use crate::deadline::Deadline;
use crate::intersect::SelfIntersector;
use crate::mesh::TriMesh;
use crate::predicates::is_degenerate_triangle;
use crate::sum::Sum;

/// A component whose share of the total area falls below this fraction of its share
/// in the input has collapsed.
pub const COLLAPSE_SHARE: f64 = 1e-12;

/// A face whose longest edge falls below this fraction of its longest edge in the
/// normalized input has collapsed: shrunk a millionfold in size (its area by at
/// least the component test's 1e12), it is on its way to a point. Found on the
/// shared meshes: clipped stiffness crushes part of vhacd_camel by 1e-10 within five
/// steps (far below single precision, and what an STL output stores) while the
/// exact test calls it embedded, and unclipped stiffness crushes polygirl and
/// vhacd_cow1 by 1e-12 while their pairs stall. The least ratio of any other
/// first embedded iterate there (δ = 1e-3) is 4e-3 with the default stiffness, 3e-4
/// with cotan, mollified or clipped, but for one face of thingi10k_37621 (10
/// vertices) under clipped: 5e-6.
pub const COLLAPSE_SIZE: f64 = 1e-6;

/// Between-component and stall decisions are taken only once this much flow time
/// (normalized units; a unit-area sphere has radius 0.28) has passed: the number of
/// intersecting pairs can stay flat for a while before it falls.
pub const STALL_FLOW_TIME: f64 = 0.05;

/// A stall checkpoint counts the intersecting pairs of an iterate up to this many
/// per face (`16·#F`; [`SelfIntersector::count_up_to`]), and any number over that
/// bound compares as equal to any other: two such checkpoints in a row are a count
/// that did not fall. An iterate with that many pairs is crushed, not folded: a
/// local fold or a self-touching part meets a few faces per face (the densest input
/// of the shared meshes, thingi10k_679615, has 161 pairs on 94 faces, 1.7 per face;
/// the next, mannequin-devil, 0.06; two copies of a sphere turned onto each other,
/// whose chords cross all over it, about 4), while a blob has about #F/2 per face
/// (issue 27: 30 M pairs on 7.7 k faces, counted at every checkpoint, 102 s of exact
/// tests in 88 steps). The bound keeps a checkpoint linear in #F, like the step's
/// own `any` test, and is a tenfold margin over the densest real count.
pub const STALL_PAIRS_PER_FACE: u64 = 16;

/// Faces whose normalized area is below `TINY_FACE / #F` are checked exactly for
/// degeneracy (the float area of an exactly degenerate face is rounding noise).
const TINY_FACE: f64 = 1e-12;

/// The exact test of the mesh handed to [`cmcf_tested`], done already (by `flow`'s
/// diagnosis of its input).
pub struct InputTest {
    /// The intersection test built on that mesh.
    pub intersector: SelfIntersector,
    /// Whether it found an intersecting pair.
    pub intersects: bool,
}

/// Runs the flow on the welded `mesh` (see the module docs and [`FlowParams`]).
///
/// Errors only when the flow cannot start ([`FlowError`]); every failure during the
/// flow is a [`StopReason`] with the last finite iterate.
pub fn cmcf(
    mesh: &TriMesh,
    params: &FlowParams,
    deadline: &Deadline,
    observer: &mut dyn FlowObserver,
) -> Result<FlowOutcome, FlowError> {
    cmcf_tested(mesh, params, deadline, observer, None)
}

/// [`cmcf`] given the exact test of `mesh` already made: with `--until-embedded` and
/// a cleaning that changes nothing, the flow starts from its answer and refits its
/// intersector instead of building and running another on the same mesh (loop1:
/// 0.17 s).
pub fn cmcf_tested(
    mesh: &TriMesh,
    params: &FlowParams,
    deadline: &Deadline,
    observer: &mut dyn FlowObserver,
    tested: Option<InputTest>,
) -> Result<FlowOutcome, FlowError> {
    if !(params.time_step > 0.0 && params.time_step.is_finite()) {
        return Err(FlowError::InvalidParams(format!(
            "time_step must be finite and > 0, got {}",
            params.time_step
        )));
    }
    if params.tolerance.is_nan() || params.tolerance < 0.0 {
        return Err(FlowError::InvalidParams(format!(
            "tolerance must be >= 0, got {}",
            params.tolerance
        )));
    }
    let start = Instant::now();
    if let Some(v) = mesh.positions.iter().position(|p| p.iter().any(|x| !x.is_finite()))
    {
        return Err(FlowError::NonFinite(v as u32));
    }
    let cleaned = clean(mesh)?;
    if cleaned.mesh.faces.is_empty() {
        return Err(FlowError::Empty);
    }
    let work = cleaned.mesh;
    let frame = Frame::of(&work.positions, &work.faces).ok_or_else(|| {
        FlowError::ZeroArea(
            super::normalize::area_centroid(&work.positions, &work.faces).0,
        )
    })?;
    let mut timings =
        PhaseTimings { clean: start.elapsed().as_secs_f64(), ..Default::default() };

    let input_area = frame.scale * frame.scale;
    let input_volume = signed_volume(&work.positions, &work.faces);
    let mut outcome = FlowOutcome {
        positions: work.positions.clone(),
        faces: work.faces.clone(),
        vertex_map: cleaned.vertex_map,
        face_map: cleaned.face_map,
        repairs: cleaned.repairs,
        laplacian: first_variant(params.laplacian),
        attempts: Vec::new(),
        iterations: 0,
        flow_time: 0.0,
        time_step: params.time_step,
        stop_reason: StopReason::MaxIters,
        embedded: None,
        embedded_in_double: None,
        history: vec![HistoryEntry {
            iteration: 0,
            flow_time: 0.0,
            intersecting: None,
            area: input_area,
            signed_volume: input_volume,
            moved: 0.0,
        }],
        final_delta: 0.0,
        reinflation: None,
        timings: PhaseTimings::default(),
    };

    let mut intersector = None;
    // With `until_embedded`: the face components, and the vertex components and those
    // of them held from the start (`assembly_parts`), found by the input test.
    let mut early = None;
    if params.until_embedded {
        let t = Instant::now();
        // The input as the output format stores it: the test that says "already
        // embedded" is of what would be written.
        let mut stored = work.positions.clone();
        params.rounding.apply_all(&mut stored);
        let rounds = stored != work.positions;
        // The given test is of `mesh`; it is `work`'s when the cleaning kept every face
        // and vertex in place (and the format stores them as they are).
        let unchanged =
            !rounds && work.faces == mesh.faces && work.positions == mesh.positions;
        // The mesh the test is of: the input as stored.
        let stored_mesh =
            rounds.then(|| TriMesh::new(stored.clone(), work.faces.clone()));
        let tm = stored_mesh.as_ref().unwrap_or(&work);
        let (si, hit) = match tested.filter(|_| unchanged) {
            Some(t) => (t.intersector, Ok(t.intersects)),
            None => {
                let si = SelfIntersector::new(tm);
                let hit = si.any(tm, deadline);
                (si, hit)
            }
        };
        timings.self_intersections += t.elapsed().as_secs_f64();
        match hit {
            Err(_) => {
                outcome.stop_reason = StopReason::Timeout;
                outcome.timings = timings;
                return Ok(outcome);
            }
            Ok(false) => {
                outcome.positions = stored;
                outcome.stop_reason = StopReason::AlreadyEmbedded;
                outcome.embedded = Some(true);
                outcome.history[0].intersecting = Some(false);
                outcome.timings = timings;
                return Ok(outcome);
            }
            Ok(true) => outcome.history[0].intersecting = Some(true),
        }
        // An assembly: the flow would shrink each part toward a point (an embedded
        // iterate is then a crushed one, issue 28), so it stops before a step when no
        // pair lies within one part. In a mixed input, the parts that meet only
        // other parts are held where they are while the rest flows.
        let t = Instant::now();
        let faced = face_components(&work.faces);
        let within = si.any_within(tm, deadline, &faced.0);
        let still = match within {
            Ok(true) => assembly_parts(&si, tm, deadline, &faced.0).map(Some),
            Ok(false) => Ok(None),
            Err(e) => Err(e),
        };
        timings.self_intersections += t.elapsed().as_secs_f64();
        match (within, still) {
            (Err(_), _) | (_, Err(_)) => {
                outcome.stop_reason = StopReason::Timeout;
                outcome.timings = timings;
                return Ok(outcome);
            }
            (Ok(false), _) => {
                outcome.stop_reason = StopReason::BetweenComponents;
                outcome.embedded = Some(false);
                outcome.timings = timings;
                return Ok(outcome);
            }
            (Ok(true), Ok(parts)) => early = Some((faced, parts)),
        }
        intersector = Some(si);
    }

    let sequence: Vec<(Laplacian, f64)> = match params.laplacian {
        Laplacian::Auto if params.until_embedded => Laplacian::AUTO_SEQUENCE
            .iter()
            .map(|&(l, factor)| (l, factor * params.time_step))
            .collect(),
        l => vec![(first_variant(l), params.time_step)],
    };
    // What only a flow needs, after the input test (an embedded input needs none).
    let t = Instant::now();
    let pattern = Arc::new(Pattern::new(work.positions.len(), &work.faces));
    let (faced, parts) = match early {
        Some((faced, parts)) => (faced, parts),
        None => (face_components(&work.faces), None),
    };
    let (components, n_components) = faced;
    let ((groups, n_groups), still) = match parts {
        Some((vertexed, still)) => (vertexed, still),
        None => (vertex_components(work.positions.len(), &work.faces), Vec::new()),
    };
    timings.clean += t.elapsed().as_secs_f64();
    let mut u0 = work.positions.clone();
    frame.to_normalized(&mut u0);
    let diagonal = bbox_diagonal(&u0);
    let ctx = Context {
        work: &work,
        u0: &u0,
        diagonal,
        frame,
        pattern: &pattern,
        components: &components,
        n_components,
        groups: &groups,
        n_groups,
        still: &still,
        params,
        deadline,
    };
    // Whether an embedded iterate can be inside out: per component (through shared
    // edges) that is closed, its signed volume in the normalized frame (scale-free:
    // an input's own volume can leave f64's range beyond about 2^±340), or `None`.
    // Per component, so that an assembly of parts oriented either way (their volumes
    // of both signs) is judged part by part, not by the sign of their sum.
    let oriented: Vec<Option<f64>> = {
        let volumes = component_volumes(&u0, &work.faces, &components, n_components);
        let closed = closed_components(&work.faces, &components, n_components);
        volumes
            .into_iter()
            .zip(closed)
            .map(|(v, closed)| (closed && v != 0.0).then_some(v))
            .collect()
    };
    // One solver for every attempt: its analysis (ordering, supernodes, plans)
    // depends only on the pattern, which the attempts share.
    let mut solver: Option<Solver> = None;
    for (i, &(laplacian, h)) in sequence.iter().enumerate() {
        let mut run = ctx.attempt(
            laplacian,
            h,
            &mut solver,
            intersector.as_mut(),
            observer,
            &mut timings,
        );
        // The embedded iterate's volume in the normalized frame (its reported one is
        // scaled by the frame's scale cubed, which can leave f64's range).
        if let (StopReason::Embedded, Some(u)) = (run.stop_reason, run.positions.as_ref())
        {
            if oriented.iter().any(|v| v.is_some()) {
                let now = component_volumes(u, &work.faces, &components, n_components);
                let flipped = |(v0, v): (&Option<f64>, &f64)| {
                    v0.is_some_and(|v0| (*v > 0.0) != (v0 > 0.0))
                };
                if oriented.iter().zip(&now).any(flipped) {
                    run.stop_reason = StopReason::Inverted;
                }
            }
        }
        outcome.attempts.push(Attempt {
            laplacian,
            time_step: h,
            iterations: run.iterations,
            stop_reason: run.stop_reason,
        });
        // An attempt at a fraction of the time step is for a flow that crushed part
        // of the mesh: it runs only after one that collapsed.
        let collapsed =
            outcome.attempts.iter().any(|a| a.stop_reason == StopReason::Collapsed);
        let next =
            sequence.get(i + 1).filter(|&&(_, h)| h >= params.time_step || collapsed);
        let last = next.is_none()
            || run.stop_reason == StopReason::Embedded
            || matches!(
                run.stop_reason,
                StopReason::Timeout | StopReason::BetweenComponents
            );
        if last {
            outcome.laplacian = laplacian;
            outcome.time_step = h;
            outcome.positions = match &run.positions {
                Some(u) => {
                    let mut out = Vec::new();
                    frame.to_input(u, &mut out);
                    // The parts held from the start are where the input has them, not
                    // a frame's round trip away.
                    if !still.is_empty() {
                        let mut held = vec![false; n_groups];
                        still.iter().for_each(|&g| held[g as usize] = true);
                        for (v, &g) in groups.iter().enumerate() {
                            if held[g as usize] {
                                out[v] = work.positions[v];
                            }
                        }
                    }
                    if params.rounding != super::Rounding::Exact
                        && run.embedded == Some(false)
                    {
                        // Intersecting as stored: is it the rounding?
                        let m = TriMesh::new(out.clone(), work.faces.clone());
                        let si = SelfIntersector::new(&m);
                        if let Ok(false) = si.any(&m, deadline) {
                            outcome.embedded_in_double = Some(true);
                        }
                    }
                    params.rounding.apply_all(&mut out);
                    out
                }
                None => work.positions.clone(),
            };
            outcome.iterations = run.iterations;
            outcome.flow_time = run.flow_time;
            outcome.stop_reason = run.stop_reason;
            outcome.embedded = run.embedded;
            let mut history = vec![outcome.history[0].clone()];
            history.extend(run.history);
            outcome.history = history;
            outcome.final_delta = run.final_delta;
            break;
        }
    }
    let start_from = match outcome.stop_reason {
        StopReason::Embedded => Some(true),
        StopReason::BetweenComponents => Some(false),
        _ => None,
    };
    if let (true, Some(embedded)) = (params.reinflate, start_from) {
        let t = Instant::now();
        let setup = super::reinflate::Setup {
            mesh: &work,
            frame: &frame,
            pattern: &pattern,
            laplacian: outcome.laplacian,
            mass: params.mass,
            time_step: outcome.time_step,
            rounding: params.rounding,
            components: &components,
            embedded: embedded.then_some(&outcome.positions[..]),
        };
        match super::reinflate::reinflate(&setup, deadline) {
            Ok(Some((positions, stats))) => {
                outcome.embedded = Some(stats.kept == 0);
                if stats.kept == 0 {
                    // The parts that met others no longer do.
                    outcome.stop_reason = StopReason::Embedded;
                }
                outcome.positions = positions;
                outcome.reinflation = Some(stats);
            }
            Ok(None) => {}
            Err(_) => outcome.stop_reason = StopReason::Timeout,
        }
        timings.reinflate += t.elapsed().as_secs_f64();
    }
    outcome.timings = timings;
    Ok(outcome)
}

/// Component ids (one per face or vertex) and their number.
type Labels = (Vec<u32>, usize);

/// The vertex components of `work` (intersecting, with a pair within one of its face
/// `components`) and those of them to hold from the start: the parts that intersect
/// other parts and none of whose faces is in a pair within its own part. They meet
/// only other parts,
/// and flowing them would only shrink them (issue 28: an assembly "embedded" by
/// crushing its parts). No part is held when more than [`STALL_PAIRS_PER_FACE`] pairs
/// per face intersect (a list that long is a crushed mesh, not an assembly, and not
/// worth its memory).
fn assembly_parts(
    si: &SelfIntersector,
    work: &TriMesh,
    deadline: &Deadline,
    components: &[u32],
) -> Result<(Labels, Vec<u32>), crate::deadline::TimedOut> {
    let (groups, n_groups) = vertex_components(work.positions.len(), &work.faces);
    if n_groups < 2 {
        return Ok(((groups, n_groups), Vec::new()));
    }
    let cap = STALL_PAIRS_PER_FACE.saturating_mul(work.faces.len() as u64);
    let cap = usize::try_from(cap).unwrap_or(usize::MAX);
    let Some(pairs) = si.all_pairs_capped(work, deadline, cap)? else {
        return Ok(((groups, n_groups), Vec::new()));
    };
    // Per vertex component: whether a face of it is in a pair within its part
    // (`flows`), and in a pair with another part (`meets`). A part that meets nothing
    // flows as before: it is no part of an assembly, and holding it would change
    // how the rest is normalized.
    let (mut flows, mut meets) = (vec![false; n_groups], vec![false; n_groups]);
    let group = |f: u32| groups[work.faces[f as usize][0] as usize] as usize;
    for &[f, g] in &pairs {
        if components[f as usize] == components[g as usize] {
            flows[group(f)] = true;
        } else {
            meets[group(f)] = true;
            meets[group(g)] = true;
        }
    }
    let still = (0..n_groups as u32)
        .filter(|&g| meets[g as usize] && !flows[g as usize])
        .collect();
    Ok(((groups, n_groups), still))
}

/// The bounding-box diagonal of `positions` (0 when empty).
pub(crate) fn bbox_diagonal(positions: &[[f64; 3]]) -> f64 {
    let Some(first) = positions.first() else { return 0.0 };
    let (mut lo, mut hi) = (*first, *first);
    for p in positions {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    crate::geometry::norm(&crate::geometry::sub(&hi, &lo))
}

/// The largest distance between `a[v]` and `b[v]` over `diagonal` (0 when the
/// diagonal is).
pub(crate) fn largest_move(a: &[[f64; 3]], b: &[[f64; 3]], diagonal: f64) -> f64 {
    if diagonal <= 0.0 {
        return 0.0;
    }
    let d2 = a
        .iter()
        .zip(b)
        .map(|(p, q)| {
            let d = crate::geometry::sub(p, q);
            d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
        })
        .fold(0.0f64, f64::max);
    d2.sqrt() / diagonal
}

/// Per face of `faces`, its longest edge squared at `positions`.
fn longest_edges2(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Vec<f64> {
    faces
        .par_iter()
        .with_min_len(4096)
        .map(|f| longest_edge2(&f.map(|v| positions[v as usize])))
        .collect()
}

/// The longest edge of triangle `t`, squared.
fn longest_edge2(t: &[[f64; 3]; 3]) -> f64 {
    let d2 =
        |a: &[f64; 3], b: &[f64; 3]| (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>();
    d2(&t[0], &t[1]).max(d2(&t[1], &t[2])).max(d2(&t[2], &t[0]))
}

/// `Auto`'s first variant, or `l`.
fn first_variant(l: Laplacian) -> Laplacian {
    match l {
        Laplacian::Auto => Laplacian::AUTO_SEQUENCE[0].0,
        l => l,
    }
}

/// What one attempt produced.
struct Run {
    /// The final iterate, normalized frame; `None`: the cleaned input unchanged.
    positions: Option<Vec<[f64; 3]>>,
    iterations: u32,
    flow_time: f64,
    stop_reason: StopReason,
    embedded: Option<bool>,
    /// Rows 1.. (row 0 is the input's, shared by every attempt).
    history: Vec<HistoryEntry>,
    final_delta: f64,
}

/// What every attempt shares.
struct Context<'a> {
    /// The cleaned input, input frame.
    work: &'a TriMesh,
    /// Its positions in the normalized frame.
    u0: &'a [[f64; 3]],
    /// Their bounding-box diagonal (0 for a point).
    diagonal: f64,
    frame: Frame,
    pattern: &'a Arc<Pattern>,
    components: &'a [u32],
    n_components: usize,
    /// Per vertex, its component through shared faces ([`vertex_components`]).
    groups: &'a [u32],
    n_groups: usize,
    /// The vertex components held from the start: the parts of an intersecting input
    /// that meet only other parts ([`assembly_parts`]).
    still: &'a [u32],
    params: &'a FlowParams,
    deadline: &'a Deadline,
}

/// The intersecting pairs at a checkpoint.
struct Checkpoint {
    /// Their number, or `bound + 1` for any number over the bound
    /// ([`STALL_PAIRS_PER_FACE`]).
    pairs: u64,
    /// Whether every one lies between different components.
    all_between: bool,
}

impl Context<'_> {
    fn faces(&self) -> &[[u32; 3]] {
        &self.work.faces
    }

    /// Per-component area of the normalized `u` (sequential in face order).
    fn component_areas(&self, face_areas: &[f64]) -> Vec<f64> {
        let mut a = vec![0.0; self.n_components];
        for (f, &x) in face_areas.iter().enumerate() {
            a[self.components[f] as usize] += x;
        }
        a
    }

    /// One attempt with `laplacian` and step `h`; `solver` is the flow's (made here
    /// by the first attempt, restarted by later ones).
    fn attempt(
        &self,
        laplacian: Laplacian,
        h: f64,
        solver: &mut Option<Solver>,
        mut si: Option<&mut SelfIntersector>,
        observer: &mut dyn FlowObserver,
        timings: &mut PhaseTimings,
    ) -> Run {
        let p = self.params;
        let faces = self.faces();
        let mut run = Run {
            positions: None,
            iterations: 0,
            flow_time: 0.0,
            stop_reason: StopReason::MaxIters,
            embedded: si.as_ref().map(|_| false),
            history: Vec::new(),
            final_delta: 0.0,
        };
        let t = Instant::now();
        let mut u = self.work.positions.clone();
        self.frame.to_normalized(&mut u);
        timings.normalize += t.elapsed().as_secs_f64();
        let t = Instant::now();
        let mut l0 = stiffness_matrix(&u, faces, self.pattern, laplacian);
        timings.stiffness += t.elapsed().as_secs_f64();
        // Non-finite entries (the cotangents of degenerate faces) are allowed only in
        // components that are held.
        let mut hold: Option<Hold> = None;
        if !l0.is_finite() {
            let mut held = Hold::default();
            let massless = self.massless(&mass_matrix(&u, faces, p.mass).0, &l0, h);
            held.add(&massless, self.groups, &u);
            held.add(self.still, self.groups, &u);
            held.release_stiffness(&mut l0);
            if !l0.is_finite() {
                run.stop_reason = StopReason::NumericalFailure;
                return run;
            }
            hold = Some(held);
        }
        let kind = if p.method == Method::Mcf { SolverKind::Refactor } else { p.solver };
        let solver = match solver {
            Some(s) => {
                s.restart();
                s
            }
            None => match Solver::new(self.pattern, &u, kind) {
                Ok(s) => solver.insert(s),
                Err(_) => {
                    run.stop_reason = StopReason::NumericalFailure;
                    return run;
                }
            },
        };
        let initial_share = self.component_areas(&face_areas(&u, faces));
        let initial_size = longest_edges2(&u, faces);
        let mut tested = TriMesh::new(Vec::new(), faces.to_vec());
        let mut last_checkpoint: Option<Checkpoint> = None;
        let mut next_checkpoint = 4u32;
        let mut last_frame: Option<Frame> = None;
        let started = |run: &mut Run, u: &Vec<[f64; 3]>| run.positions = Some(u.clone());
        // The face areas of `u`, when the collapse test of the last step has them.
        let mut u_areas: Option<Vec<f64>> = None;
        let mut retried = false;
        loop {
            if self.deadline.expired() {
                run.stop_reason = StopReason::Timeout;
                break;
            }
            let t = Instant::now();
            let mut mass = match (p.mass, u_areas.take()) {
                (Mass::Barycentric, Some(areas)) => {
                    barycentric_from_areas(u.len(), faces, &areas)
                }
                _ => mass_matrix(&u, faces, p.mass).0,
            };
            // Held vertices (decided on the attempt's first mass) solve to where they
            // are: unit rows of `A` with a mass of the mesh's mean.
            let hold = hold.get_or_insert_with(|| {
                let mut hold = Hold::default();
                hold.add(&self.massless(&mass, &l0, h), self.groups, &u);
                hold.add(self.still, self.groups, &u);
                hold.release_stiffness(&mut l0);
                hold
            });
            let true_mass = hold.apply_mass(&mut mass);
            timings.mass += t.elapsed().as_secs_f64();
            let l_t;
            let l: &SparseSym = if p.method == Method::Mcf && run.iterations > 0 {
                let t = Instant::now();
                let mut l = stiffness_matrix(&u, faces, self.pattern, laplacian);
                hold.release_stiffness(&mut l);
                l_t = l;
                timings.stiffness += t.elapsed().as_secs_f64();
                &l_t
            } else {
                &l0
            };
            let rhs: Vec<[f64; 3]> =
                u.iter().zip(&mass).map(|(x, &m)| x.map(|c| c * m)).collect();
            // The conjugate gradient starts from `u` shrunk and shifted as the last
            // step shrank and shifted its iterate (the un-normalized solution differs
            // from `u` mostly by that similarity: a few per cent per step).
            let guess = match &last_frame {
                Some(f) => {
                    let mut g = Vec::new();
                    f.to_input(&u, &mut g);
                    g
                }
                None => u.clone(),
            };
            let step = self.step(solver, l, &mass, h, &rhs, &guess, hold, timings);
            let Some((x, step_frame, areas)) = step else {
                // A component whose mass has fallen to the rounding level of its
                // stiffness (a thin part the flow thins further) is held from here
                // on, and the step taken again; any other failure stops the flow.
                let now = self.massless(true_mass.as_deref().unwrap_or(&mass), &l0, h);
                let before = hold.verts.len();
                hold.add(&now, self.groups, &u);
                if hold.verts.len() > before {
                    hold.release_stiffness(&mut l0);
                    u_areas = None;
                    continue;
                }
                run.stop_reason = StopReason::NumericalFailure;
                break;
            };
            // Collapse: judged on the new iterate, which is then discarded.
            let t = Instant::now();
            let collapsed =
                self.collapsed(&x, &areas, &initial_share, &initial_size, hold);
            timings.normalize += t.elapsed().as_secs_f64();
            u_areas = Some(areas);
            if collapsed.iter().any(|&c| c) {
                // Components that collapse within the attempt's first step are too
                // small for its time step: held where they are, the step taken again
                // (once). A collapse after that stops the flow.
                let first = run.iterations == 0 && !retried;
                if let Some(groups) = first.then(|| self.holdable(&collapsed)).flatten() {
                    hold.add(&groups, self.groups, &u);
                    hold.release_stiffness(&mut l0);
                    retried = true;
                    u_areas = None;
                    continue;
                }
                run.stop_reason = StopReason::Collapsed;
                break;
            }
            last_frame = Some(step_frame);
            let delta =
                rms_displacement(&x, &u, true_mass.as_deref().unwrap_or(&mass)) / h;
            let u_old = std::mem::replace(&mut u, x);
            started(&mut run, &u);
            run.iterations += 1;
            run.flow_time += h;
            run.final_delta = delta;
            let want = si.is_some() || observer.wants_iterates();
            if want {
                let t = Instant::now();
                self.frame.to_input(&u, &mut tested.positions);
                p.rounding.apply_all(&mut tested.positions);
                timings.normalize += t.elapsed().as_secs_f64();
            }
            let mut intersecting = None;
            if let Some(si) = si.as_deref_mut() {
                let t = Instant::now();
                si.refit(&tested);
                let hit = si.any(&tested, self.deadline);
                timings.self_intersections += t.elapsed().as_secs_f64();
                match hit {
                    Ok(x) => intersecting = Some(x),
                    Err(_) => {
                        run.embedded = None;
                        run.history.push(self.entry(&run, &u, None));
                        run.stop_reason = StopReason::Timeout;
                        break;
                    }
                }
            }
            run.embedded = intersecting.map(|x| !x);
            run.history.push(self.entry(&run, &u, intersecting));
            observer.step(run.iterations, intersecting);
            if observer.wants_iterates() {
                observer.iterate(run.iterations, &tested.positions);
            }
            if intersecting == Some(false) {
                run.stop_reason = StopReason::Embedded;
                if p.refine > 0 {
                    let si = si.as_deref_mut().expect("tested");
                    let last = Last { mass: &mass, rhs: &rhs, u_prev: &u_old, hold, h };
                    self.refine(&mut run, solver, l, &last, si, timings);
                }
                break;
            }
            if intersecting == Some(true) && !self.still.is_empty() {
                // A mixed input whose flowing parts no longer intersect themselves is
                // an assembly now: more steps would only shrink them inside the held
                // parts (the first pair within a part ends the test).
                let si = si.as_deref_mut().expect("tested");
                let t = Instant::now();
                let within = si.any_within(&tested, self.deadline, self.components);
                timings.self_intersections += t.elapsed().as_secs_f64();
                match within {
                    Ok(true) => {}
                    Ok(false) => {
                        run.stop_reason = StopReason::BetweenComponents;
                        break;
                    }
                    Err(_) => {
                        run.stop_reason = StopReason::Timeout;
                        break;
                    }
                }
            }
            if intersecting == Some(true) && run.iterations == next_checkpoint {
                next_checkpoint *= 2;
                let si = si.as_deref_mut().expect("tested");
                let t = Instant::now();
                let now = checkpoint(si, &tested, self.components, self.deadline);
                timings.self_intersections += t.elapsed().as_secs_f64();
                let Ok(now) = now else {
                    run.stop_reason = StopReason::Timeout;
                    break;
                };
                if let Some(before) = &last_checkpoint {
                    // An attempt at a fraction of `--time-step` (`auto`'s last) looks
                    // at that fraction of the flow time: the others have covered the
                    // rest.
                    let gate = STALL_FLOW_TIME * (h / p.time_step).min(1.0);
                    if now.pairs >= before.pairs && run.flow_time >= gate {
                        run.stop_reason = if now.all_between && before.all_between {
                            StopReason::BetweenComponents
                        } else {
                            StopReason::Stalled
                        };
                        break;
                    }
                }
                last_checkpoint = Some(now);
            }
            if delta < p.tolerance {
                run.stop_reason = StopReason::Converged;
                break;
            }
            if run.iterations >= p.max_iters {
                run.stop_reason = StopReason::MaxIters;
                break;
            }
        }
        // A flow that ends intersecting: is it an assembly of interpenetrating parts?
        let ended = matches!(
            run.stop_reason,
            StopReason::Converged | StopReason::MaxIters | StopReason::Stalled
        );
        if let (true, Some(false), Some(si)) = (ended, run.embedded, si) {
            let t = Instant::now();
            // The last iterate intersects (`embedded` is `Some(false)`): an assembly
            // when no pair lies within one part (the first such pair ends the test).
            if let Ok(false) = si.any_within(&tested, self.deadline, self.components) {
                run.stop_reason = StopReason::BetweenComponents;
            }
            timings.self_intersections += t.elapsed().as_secs_f64();
        }
        let stats = &solver.stats;
        timings.factor += stats.factor_s;
        timings.solve += stats.solve_s;
        run
    }

    /// One solve from `u` with step `h` and the normalization, with the normalized
    /// iterate's face areas; `None` on a numerical failure.
    #[allow(clippy::too_many_arguments)]
    fn step(
        &self,
        solver: &mut Solver,
        l: &SparseSym,
        mass: &[f64],
        h: f64,
        rhs: &[[f64; 3]],
        guess: &[[f64; 3]],
        hold: &Hold,
        timings: &mut PhaseTimings,
    ) -> Option<(Vec<[f64; 3]>, Frame, Vec<f64>)> {
        solver.set_matrix(l, mass, h);
        let mut x = solver.solve(rhs, guess).ok()?;
        let t = Instant::now();
        let mut areas = Vec::new();
        let frame = Frame::of_with_areas(&x, self.faces(), &mut areas);
        if let Some(f) = frame {
            f.to_normalized(&mut x);
        }
        hold.restore(&mut x);
        timings.normalize += t.elapsed().as_secs_f64();
        let ok = frame.is_some() && x.iter().all(|p| p.iter().all(|c| c.is_finite()));
        frame.filter(|_| ok).map(|f| (x, f, areas))
    }

    /// Which components (through shared edges) of the normalized iterate `x`, whose
    /// face areas are `areas`, have collapsed (see [`StopReason::Collapsed`]); held
    /// ones never (their float areas can be rounding noise, and they do not move).
    /// `initial_size`: per face, its longest edge squared in the normalized input
    /// ([`longest_edges2`]).
    fn collapsed(
        &self,
        x: &[[f64; 3]],
        areas: &[f64],
        initial_share: &[f64],
        initial_size: &[f64],
        hold: &Hold,
    ) -> Vec<bool> {
        let faces = self.faces();
        let share = self.component_areas(areas);
        let mut hit: Vec<bool> = share
            .iter()
            .zip(initial_share)
            .map(|(&s, &s0)| s < COLLAPSE_SHARE * s0)
            .collect();
        let tiny = TINY_FACE / faces.len() as f64;
        let newly: Vec<u32> = areas
            .par_iter()
            .enumerate()
            .filter(|&(f, &a)| {
                // A triangle's area is at most half its longest edge squared: only
                // faces that small can have shrunk below `COLLAPSE_SIZE`.
                let small = COLLAPSE_SIZE * COLLAPSE_SIZE * initial_size[f];
                if a <= 0.5 * small
                    && longest_edge2(&faces[f].map(|v| x[v as usize])) < small
                {
                    return true;
                }
                if a > tiny {
                    return false;
                }
                let t = faces[f].map(|v| x[v as usize]);
                if !is_degenerate_triangle(&t[0], &t[1], &t[2]) {
                    return false;
                }
                let [a, b, c] = self.work.triangle(f);
                !is_degenerate_triangle(&a, &b, &c)
            })
            .map(|(f, _)| self.components[f])
            .collect();
        for c in newly {
            hit[c as usize] = true;
        }
        if !hold.verts.is_empty() {
            for (f, t) in faces.iter().enumerate() {
                if hold.holds(self.groups[t[0] as usize]) {
                    hit[self.components[f] as usize] = false;
                }
            }
        }
        if hit.iter().any(|&h| h) {
            // A part that shares only vertices with a larger part that does not
            // collapse, each of its faces one of those vertices (a flap or a fan at a
            // non-manifold vertex), shrinks onto them with the flow, where its faces,
            // all sharing them, intersect nothing: it may. Holding it would pin the
            // vertices the rest flows with. A part with faces away from them (a
            // strip) would collapse into faces that meet nowhere but coincide.
            let mut group = vec![0u32; self.n_components];
            let mut owner = vec![u32::MAX; self.groups.len()];
            let mut shared = vec![false; self.groups.len()];
            for (f, t) in faces.iter().enumerate() {
                let c = self.components[f];
                group[c as usize] = self.groups[t[0] as usize];
                for &v in t {
                    match owner[v as usize] {
                        u32::MAX => owner[v as usize] = c,
                        o if o != c => shared[v as usize] = true,
                        _ => {}
                    }
                }
            }
            let mut fan = vec![true; self.n_components];
            for (f, t) in faces.iter().enumerate() {
                if !t.iter().any(|&v| shared[v as usize]) {
                    fan[self.components[f] as usize] = false;
                }
            }
            let mut kept = vec![0.0f64; self.n_groups];
            for (c, &g) in group.iter().enumerate() {
                if !hit[c] {
                    kept[g as usize] = kept[g as usize].max(initial_share[c]);
                }
            }
            for (c, &g) in group.iter().enumerate() {
                if hit[c] && fan[c] && kept[g as usize] > initial_share[c] {
                    hit[c] = false;
                }
            }
        }
        hit
    }

    /// The vertex components to hold so that none of the `collapsed` components
    /// flows: those made of collapsed components only; `None` if some collapsed
    /// component shares a vertex with one that did not collapse, or if nothing would
    /// be left to flow.
    fn holdable(&self, collapsed: &[bool]) -> Option<Vec<u32>> {
        let (mut touched, mut kept) =
            (vec![false; self.n_groups], vec![false; self.n_groups]);
        for (f, t) in self.faces().iter().enumerate() {
            let g = self.groups[t[0] as usize] as usize;
            match collapsed[self.components[f] as usize] {
                true => touched[g] = true,
                false => kept[g] = true,
            }
        }
        let groups: Vec<u32> =
            (0..self.n_groups as u32).filter(|&g| touched[g as usize]).collect();
        let mixed = groups.iter().any(|&g| kept[g as usize]);
        let rest = kept.iter().any(|&k| k);
        (!mixed && rest).then_some(groups)
    }

    /// History row for the normalized iterate `u`.
    fn entry(
        &self,
        run: &Run,
        u: &[[f64; 3]],
        intersecting: Option<bool>,
    ) -> HistoryEntry {
        let s = self.frame.scale;
        HistoryEntry {
            iteration: run.iterations,
            flow_time: run.flow_time,
            intersecting,
            area: s * s,
            signed_volume: signed_volume(u, self.faces()) * s * s * s,
            moved: largest_move(self.u0, u, self.diagonal),
        }
    }

    /// The vertex components (ids into `groups`) to hold for an attempt with
    /// stiffness `l` and step `h`, given the current `mass`: those whose mass is zero
    /// at the rounding level of their stiffness,
    /// `Σ M_i ≤ ε·h·Σ |L_ii|` (ε = `f64::EPSILON`), or, where that stiffness is not
    /// finite (the cotangents of degenerate faces), at the rounding level of the whole
    /// mesh's mass, `Σ M_i ≤ ε·ΣM`. Their block of `M − hL` is singular in double
    /// precision (its constant vector has no mass), so no factorization of the whole
    /// can be trusted: components whose every face is degenerate, exactly or by
    /// rounding, and components too thin for f64 beside their own stiffness. The rest
    /// of the mesh flows; a held component stays where it is when it is held (where
    /// the input has it, when held from the attempt's first step).
    fn massless(&self, mass: &[f64], l: &SparseSym, h: f64) -> Vec<u32> {
        let pattern = &l.pattern;
        let (mut m, mut k) = (vec![0.0; self.n_groups], vec![0.0; self.n_groups]);
        for (v, &g) in self.groups.iter().enumerate() {
            m[g as usize] += mass[v];
            k[g as usize] += l.values[pattern.diag[v]].abs();
        }
        let total: f64 = m.iter().sum();
        // Not above the limit: a NaN mass holds its component too.
        let held: Vec<bool> = m
            .iter()
            .zip(&k)
            .map(|(&m, &k)| {
                let limit = match k.is_finite() {
                    true => f64::EPSILON * h * k,
                    false => f64::EPSILON * total,
                };
                m.partial_cmp(&limit) != Some(std::cmp::Ordering::Greater)
            })
            .collect();
        (0..self.n_groups as u32).filter(|&g| held[g as usize]).collect()
    }

    /// Bisects the last step of `run` (which embedded) `refine` times from `last`,
    /// the last step (its mass, right-hand sides, starting iterate, held vertices and
    /// time step).
    fn refine(
        &self,
        run: &mut Run,
        solver: &mut Solver,
        l: &SparseSym,
        last: &Last<'_>,
        si: &mut SelfIntersector,
        timings: &mut PhaseTimings,
    ) {
        let h = last.h;
        let before = run.flow_time - h;
        let (mut lo, mut hi) = (0.0, h);
        let mut tested = TriMesh::new(Vec::new(), self.faces().to_vec());
        for _ in 0..self.params.refine {
            if self.deadline.expired() {
                break;
            }
            let mid = 0.5 * (lo + hi);
            let Some((x, _, _)) = self.step(
                solver,
                l,
                last.mass,
                mid,
                last.rhs,
                last.u_prev,
                last.hold,
                timings,
            ) else {
                break;
            };
            let t = Instant::now();
            self.frame.to_input(&x, &mut tested.positions);
            self.params.rounding.apply_all(&mut tested.positions);
            si.refit(&tested);
            let hit = si.any(&tested, self.deadline);
            timings.self_intersections += t.elapsed().as_secs_f64();
            match hit {
                Ok(false) => {
                    hi = mid;
                    run.positions = Some(x);
                }
                Ok(true) => lo = mid,
                Err(_) => break,
            }
        }
        run.flow_time = before + hi;
        let u = run.positions.clone().expect("a step was taken");
        let row = self.entry(run, &u, Some(false));
        *run.history.last_mut().expect("a step was taken") = row;
    }
}

/// Vertices held in place during an attempt ([`Context::massless`]): their rows of
/// `L` are zero and their mass is `mass`, so their rows of `A = M − hL` are `mass·I`
/// and they solve to where they are; after each normalization they are put back at
/// their positions `at` (in the normalized input frame: the written mesh has them
/// there, where the input has them if they were held from the first step).
#[derive(Default)]
struct Hold {
    verts: Vec<u32>,
    at: Vec<[f64; 3]>,
    mass: f64,
    /// Per vertex component, whether it is held (empty while none is).
    groups: Vec<bool>,
}

impl Hold {
    /// Zeroes the held vertices' rows of `l` (and so their columns: a held
    /// component's vertices have no neighbours outside it).
    fn release_stiffness(&self, l: &mut SparseSym) {
        let pattern = Arc::clone(&l.pattern);
        for &v in &self.verts {
            let v = v as usize;
            l.values[pattern.row_ptr[v]..pattern.row_ptr[v + 1]].fill(0.0);
        }
    }

    /// Holds also the vertices of the vertex components `add` (ids into `groups`, one
    /// per vertex) at their positions in `u`; the mass of all held ones is the mean
    /// mass of the rest (unit area in the normalized frame). Components already held
    /// keep their positions.
    fn add(&mut self, add: &[u32], groups: &[u32], u: &[[f64; 3]]) {
        let mut new = vec![
            false;
            self.groups.len().max(
                add.iter().map(|&g| g as usize + 1).max().unwrap_or(0)
            )
        ];
        let mut any = false;
        for &g in add {
            if !self.groups.get(g as usize).copied().unwrap_or(false) {
                new[g as usize] = true;
                any = true;
            }
        }
        if !any {
            return;
        }
        for (v, &g) in groups.iter().enumerate() {
            if new.get(g as usize).copied().unwrap_or(false) {
                self.verts.push(v as u32);
                self.at.push(u[v]);
            }
        }
        self.groups.resize(new.len(), false);
        for (held, new) in self.groups.iter_mut().zip(new) {
            *held |= new;
        }
        let rest = (groups.len() - self.verts.len()).max(1);
        self.mass = 1.0 / rest as f64;
    }

    /// Whether vertex component `g` is held.
    fn holds(&self, g: u32) -> bool {
        self.groups.get(g as usize).copied().unwrap_or(false)
    }

    /// Gives the held vertices their mass; the true mass (for the step's
    /// displacement) when there are any.
    fn apply_mass(&self, mass: &mut [f64]) -> Option<Vec<f64>> {
        if self.verts.is_empty() {
            return None;
        }
        let true_mass = mass.to_vec();
        for &v in &self.verts {
            mass[v as usize] = self.mass;
        }
        Some(true_mass)
    }

    /// Puts the held vertices of the normalized iterate `x` back.
    fn restore(&self, x: &mut [[f64; 3]]) {
        for (&v, &p) in self.verts.iter().zip(&self.at) {
            x[v as usize] = p;
        }
    }
}

/// The last step of an attempt, for [`Context::refine`].
struct Last<'a> {
    mass: &'a [f64],
    rhs: &'a [[f64; 3]],
    u_prev: &'a [[f64; 3]],
    hold: &'a Hold,
    h: f64,
}

/// The intersecting pairs of the iterate `tested` (refitted into `si`; `components`
/// per face), counted up to [`STALL_PAIRS_PER_FACE`] per face: a checkpoint over that
/// bound is a crushed iterate, whose count is not worth finishing (about n²/2 pairs),
/// and two such checkpoints in a row compare as a count that did not fall. Whether
/// all pairs lie between components is then asked on its own
/// ([`SelfIntersector::any_within`], which stops at the first pair within one).
fn checkpoint(
    si: &SelfIntersector,
    tested: &TriMesh,
    components: &[u32],
    deadline: &Deadline,
) -> Result<Checkpoint, crate::deadline::TimedOut> {
    let bound = STALL_PAIRS_PER_FACE.saturating_mul(tested.faces.len() as u64);
    Ok(match si.count_up_to(tested, deadline, components, bound)? {
        Some(c) => Checkpoint { pairs: c.pairs, all_between: c.across_groups == c.pairs },
        None => Checkpoint {
            pairs: bound.saturating_add(1),
            all_between: !si.any_within(tested, deadline, components)?,
        },
    })
}

/// `sqrt(Σ M_i |x_i − u_i|² / Σ M_i)`, summed in index order.
fn rms_displacement(x: &[[f64; 3]], u: &[[f64; 3]], mass: &[f64]) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for ((a, b), &m) in x.iter().zip(u).zip(mass) {
        let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        num += m * (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        den += m;
    }
    if den > 0.0 {
        (num / den).sqrt()
    } else {
        0.0
    }
}

/// Whether every edge of `faces` has at least two sides (no boundary edge).
/// Per component (`components`: one id per face, `n` of them), whether it is closed:
/// none of its edges (each in one component only, components being joined through
/// edges) lies on one face only.
fn closed_components(faces: &[[u32; 3]], components: &[u32], n: usize) -> Vec<bool> {
    let mut edges: Vec<(u32, u32, u32)> = faces
        .iter()
        .enumerate()
        .flat_map(|(f, t)| {
            (0..3).map(move |k| {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                (a.min(b), a.max(b), f as u32)
            })
        })
        .collect();
    edges.sort_unstable();
    let mut closed = vec![true; n];
    let mut i = 0;
    while i < edges.len() {
        let e = (edges[i].0, edges[i].1);
        let j = edges[i..]
            .iter()
            .position(|&(a, b, _)| (a, b) != e)
            .map_or(edges.len(), |k| i + k);
        if j - i < 2 {
            closed[components[edges[i].2 as usize] as usize] = false;
        }
        i = j;
    }
    closed
}

/// Per component, the signed volume of `u` (as [`signed_volume`]: `a·(b × c) / 6`
/// over its faces, summed by [`Sum`] in face order).
fn component_volumes(
    u: &[[f64; 3]],
    faces: &[[u32; 3]],
    components: &[u32],
    n: usize,
) -> Vec<f64> {
    let mut v: Vec<Sum> = (0..n).map(|_| Sum::new()).collect();
    for (t, &c) in faces.iter().zip(components) {
        let [a, b, d] = t.map(|i| u[i as usize]);
        let x = cross(&b, &d);
        v[c as usize].add((a[0] * x[0] + a[1] * x[1] + a[2] * x[2]) / 6.0);
    }
    v.into_iter().map(|s| s.value()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flow::{families, Mass, NoObserver};
    use std::time::Duration;

    fn run(m: &TriMesh, params: &FlowParams) -> FlowOutcome {
        cmcf(m, params, &Deadline::none(), &mut NoObserver).unwrap()
    }

    fn free(laplacian: Laplacian, iters: u32, h: f64) -> FlowParams {
        FlowParams {
            until_embedded: false,
            max_iters: iters,
            time_step: h,
            laplacian,
            tolerance: 0.0,
            ..FlowParams::default()
        }
    }

    /// Radii about the area-weighted centroid, in units of the mean radius.
    fn radii(m: &TriMesh, positions: &[[f64; 3]]) -> (Vec<f64>, [f64; 3]) {
        let (_, c) = crate::flow::normalize::area_centroid(positions, &m.faces);
        let r: Vec<f64> = positions
            .iter()
            .map(|p| {
                ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2))
                    .sqrt()
            })
            .collect();
        let mean = r.iter().sum::<f64>() / r.len() as f64;
        (r.iter().map(|x| x / mean).collect(), c)
    }

    fn variance(r: &[f64]) -> f64 {
        let mean = r.iter().sum::<f64>() / r.len() as f64;
        r.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / r.len() as f64
    }

    #[test]
    fn a_sphere_stays_a_sphere() {
        let m = families::icosphere(3);
        let (r0, _) = radii(&m, &m.positions);
        for solver in [SolverKind::Refactor, SolverKind::Pcg] {
            let out = run(&m, &FlowParams { solver, ..free(Laplacian::Cotan, 20, 1e-2) });
            assert_eq!(out.iterations, 20);
            assert_eq!(out.stop_reason, StopReason::MaxIters);
            assert_eq!(out.embedded, None);
            let (r, c) = radii(&m, &out.positions);
            // The icosphere's vertices are not equally spaced: the discrete flow
            // moves them by a little.
            for (a, b) in r.iter().zip(&r0) {
                assert!((a - b).abs() < 5e-3, "{a} {b}");
            }
            assert!(c.iter().all(|x| x.abs() < 1e-12), "{c:?}");
            let (a0, a1) = (out.history[0].area, out.history.last().unwrap().area);
            assert!((a0 - a1).abs() < 1e-12 * a0);
        }
    }

    #[test]
    fn a_bumpy_sphere_rounds() {
        let m = families::bumpy_sphere();
        let (r0, _) = radii(&m, &m.positions);
        let out = run(&m, &free(Laplacian::Cotan, 30, 1e-2));
        let (r, _) = radii(&m, &out.positions);
        assert!(
            variance(&r) < 0.05 * variance(&r0),
            "{} {}",
            variance(&r),
            variance(&r0)
        );
        let out = run(
            &m,
            &FlowParams { tolerance: 0.05, ..free(Laplacian::Mollified, 300, 1e-2) },
        );
        assert_eq!(out.stop_reason, StopReason::Converged);
        assert!(out.final_delta < 0.05);
    }

    #[test]
    fn a_poked_sphere_embeds() {
        let m = families::poked_sphere();
        assert!(crate::intersect::has_self_intersection(&m, &Deadline::none()).unwrap());
        let out = run(&m, &FlowParams::default());
        assert_eq!(out.stop_reason, StopReason::Embedded, "{:?}", out.attempts);
        assert_eq!(out.embedded, Some(true));
        let flowed = TriMesh::new(out.positions.clone(), out.faces.clone());
        assert!(
            !crate::intersect::has_self_intersection(&flowed, &Deadline::none()).unwrap()
        );
        assert!(out.history.last().unwrap().intersecting == Some(false));
        assert!(out.history[..out.history.len() - 1]
            .iter()
            .all(|h| h.intersecting == Some(true)));
        // Refinement never needs more flow.
        let refined = run(&m, &FlowParams { refine: 6, ..FlowParams::default() });
        assert_eq!(refined.stop_reason, StopReason::Embedded);
        assert!(refined.flow_time <= out.flow_time);
        let flowed = TriMesh::new(refined.positions, refined.faces);
        assert!(
            !crate::intersect::has_self_intersection(&flowed, &Deadline::none()).unwrap()
        );
    }

    /// A mesh scaled by a power of two flows as the mesh does, to the bit: the same
    /// steps and stop, outputs scaled by the same power; also where squared
    /// coordinates leave f64's range (2^±600 and 2^1000: the frame is measured
    /// rescaled). At 2^-1000 the centroid (≈ 1e-17 here) and small coordinates are
    /// subnormal, so only the steps and the stop are the same.
    #[test]
    fn power_of_two_scales_flow_the_same() {
        let m = families::poked_sphere();
        for params in [FlowParams::default(), free(Laplacian::Cotan, 5, 1e-3)] {
            let want = run(&m, &params);
            for k in [-1000, -600, 600, 1000] {
                let s = 2f64.powi(k);
                let scaled = TriMesh::new(
                    m.positions.iter().map(|p| p.map(|c| c * s)).collect(),
                    m.faces.clone(),
                );
                let got = run(&scaled, &params);
                assert_eq!(got.stop_reason, want.stop_reason, "2^{k}");
                assert_eq!(got.iterations, want.iterations, "2^{k}");
                assert_eq!(got.embedded, want.embedded, "2^{k}");
                if k == -1000 {
                    continue;
                }
                let expect: Vec<[f64; 3]> =
                    want.positions.iter().map(|p| p.map(|c| c * s)).collect();
                assert!(
                    got.positions
                        .iter()
                        .flatten()
                        .zip(expect.iter().flatten())
                        .all(|(a, b)| a.to_bits() == b.to_bits()),
                    "2^{k}"
                );
            }
        }
    }

    #[test]
    fn already_embedded_is_unchanged() {
        for m in [
            families::bumpy_sphere(),
            families::torus(24, 12),
            families::duplicate_face(),
        ] {
            let out = run(&m, &FlowParams::default());
            assert_eq!(out.stop_reason, StopReason::AlreadyEmbedded);
            assert_eq!(out.iterations, 0);
            assert_eq!(out.embedded, Some(true));
            assert_eq!(out.positions, m.positions);
        }
    }

    #[test]
    fn a_given_input_test_is_the_flows_first() {
        let d = Deadline::none();
        let tested = |m: &TriMesh, intersects: bool| {
            Some(InputTest { intersector: SelfIntersector::new(m), intersects })
        };
        let same = |a: &FlowOutcome, b: &FlowOutcome| {
            assert_eq!(a.positions, b.positions);
            assert_eq!(a.faces, b.faces);
            assert_eq!(a.stop_reason, b.stop_reason);
            assert_eq!(a.iterations, b.iterations);
            assert_eq!(a.history, b.history);
        };
        let p = FlowParams::default();
        // The true answer gives the same flow as testing anew.
        for m in [families::poked_sphere(), families::bumpy_sphere()] {
            let hit = crate::intersect::has_self_intersection(&m, &d).unwrap();
            let given =
                cmcf_tested(&m, &p, &d, &mut NoObserver, tested(&m, hit)).unwrap();
            same(&given, &run(&m, &p));
        }
        // It is used: told that an embedded mesh intersects, the flow believes it (and
        // finding no pair within a part, takes it for an assembly).
        let m = families::bumpy_sphere();
        let told = cmcf_tested(&m, &p, &d, &mut NoObserver, tested(&m, true)).unwrap();
        assert_eq!(told.stop_reason, StopReason::BetweenComponents);
        assert_eq!(told.history[0].intersecting, Some(true));
        // Not when cleaning changed the mesh (a duplicate face dropped): the flow then
        // tests its own mesh.
        let m = families::duplicate_face();
        let told = cmcf_tested(&m, &p, &d, &mut NoObserver, tested(&m, true)).unwrap();
        same(&told, &run(&m, &p));
        assert_eq!(told.stop_reason, StopReason::AlreadyEmbedded);
    }

    #[test]
    fn cleaning_is_counted() {
        let out = run(&families::repeated_index(), &FlowParams::default());
        assert_eq!(out.repairs.repeated_index_faces, 1);
        assert_eq!(out.faces.len(), 12);
        // The duplicate is the cube's face reversed: the pair cancels.
        let out = run(&families::duplicate_face(), &FlowParams::default());
        assert_eq!(out.repairs.duplicate_faces, 2);
        assert_eq!(out.repairs.cancelled_pairs, 1);
        assert_eq!(out.faces.len(), 11);
    }

    #[test]
    fn cotan_on_a_zero_area_face_fails_without_nan() {
        let m = families::zero_area_face();
        let out = run(&m, &free(Laplacian::Cotan, 10, 1e-3));
        assert_eq!(out.stop_reason, StopReason::NumericalFailure);
        assert_eq!(out.iterations, 0);
        assert_eq!(out.positions, m.positions);
        // Mollified flows it.
        for l in [Laplacian::Mollified, Laplacian::MollifiedClipped] {
            let out = run(&m, &free(l, 10, 1e-3));
            assert_eq!(out.stop_reason, StopReason::MaxIters, "{l:?}");
            assert!(out.positions.iter().flatten().all(|x| x.is_finite()));
        }
    }

    #[test]
    fn every_family_flows_finitely() {
        for (name, m) in families::flow_families() {
            for mass in [Mass::Barycentric, Mass::Mixed] {
                for method in [Method::Cmcf, Method::Mcf] {
                    let p = FlowParams {
                        mass,
                        method,
                        ..free(Laplacian::Mollified, 5, 1e-3)
                    };
                    let out = run(&m, &p);
                    assert!(
                        out.positions.iter().flatten().all(|x| x.is_finite()),
                        "{name} {mass:?} {method:?}"
                    );
                    assert!(
                        matches!(
                            out.stop_reason,
                            StopReason::MaxIters | StopReason::Collapsed
                        ),
                        "{name} {mass:?} {method:?} {:?}",
                        out.stop_reason
                    );
                }
            }
        }
    }

    /// `m` with stray parts far from it that no flow can move: a face exactly
    /// degenerate (collinear on an axis), one degenerate only up to rounding, a strip
    /// of two collinear faces, and with `needle` a needle one billionth as high as it
    /// is long (too thin for any step: it collapses within the first); and the strays'
    /// vertices.
    fn with_strays(mut m: TriMesh, needle: bool) -> (TriMesh, std::ops::Range<usize>) {
        let first = m.positions.len();
        let mut add = |pts: &[[f64; 3]], faces: &[[u32; 3]]| {
            let b = m.positions.len() as u32;
            m.positions.extend_from_slice(pts);
            m.faces.extend(faces.iter().map(|f| f.map(|i| i + b)));
        };
        add(&[[5.0, 0.0, 0.0], [6.0, 0.0, 0.0], [5.5, 0.0, 0.0]], &[[0, 1, 2]]);
        add(
            &[[5.0, 3.0, 1.0], [5.3, 3.7, 1.1], [5.1, 3.0 + 0.7 / 3.0, 1.0 + 0.1 / 3.0]],
            &[[0, 1, 2]],
        );
        add(
            &[[7.0, 0.0, 0.0], [8.0, 0.0, 0.0], [9.0, 0.0, 0.0], [7.5, 0.0, 0.0]],
            &[[0, 1, 3], [1, 2, 3]],
        );
        if needle {
            add(
                &[[5.0, -3.0, 0.0], [6.0, -3.0, 0.0], [5.5, -3.0 + 1e-9, 0.0]],
                &[[0, 1, 2]],
            );
        }
        let end = m.positions.len();
        (m, first..end)
    }

    /// The collapse test ([`Context::collapsed`]) of `m`'s normalized input with face
    /// `f` shrunk by `s` about its centroid: per component, and the shrunk positions.
    fn collapsed_after_shrinking(
        m: &TriMesh,
        f: usize,
        s: f64,
    ) -> (Vec<bool>, Vec<[f64; 3]>) {
        let frame = Frame::of(&m.positions, &m.faces).unwrap();
        let mut u = m.positions.clone();
        frame.to_normalized(&mut u);
        let pattern = Arc::new(Pattern::new(m.positions.len(), &m.faces));
        let (components, n_components) = face_components(&m.faces);
        let (groups, n_groups) = vertex_components(m.positions.len(), &m.faces);
        let (params, deadline) = (FlowParams::default(), Deadline::none());
        let ctx = Context {
            work: m,
            u0: &u,
            diagonal: bbox_diagonal(&u),
            frame,
            pattern: &pattern,
            components: &components,
            n_components,
            groups: &groups,
            n_groups,
            still: &[],
            params: &params,
            deadline: &deadline,
        };
        let size = longest_edges2(&u, &m.faces);
        let share = ctx.component_areas(&face_areas(&u, &m.faces));
        let mut x = u.clone();
        let t = m.faces[f].map(|v| v as usize);
        let g: [f64; 3] =
            std::array::from_fn(|k| t.iter().map(|&v| u[v][k]).sum::<f64>() / 3.0);
        for v in t {
            x[v] = std::array::from_fn(|k| g[k] + s * (u[v][k] - g[k]));
        }
        let hit =
            ctx.collapsed(&x, &face_areas(&x, &m.faces), &share, &size, &Hold::default());
        (hit, x)
    }

    /// A face shrunk a millionfold in size about its centroid has collapsed although
    /// its area is not zero (the clipped flow crushed part of vhacd_camel so before
    /// the exact test called it embedded); a hundred-thousandfold has not.
    #[test]
    fn a_face_shrunk_a_millionfold_has_collapsed() {
        let m = families::icosphere(1);
        let crushed = |s: f64| {
            let (hit, x) = collapsed_after_shrinking(&m, 0, s);
            let t = m.faces[0].map(|v| x[v as usize]);
            assert!(!is_degenerate_triangle(&t[0], &t[1], &t[2]), "{s}");
            hit
        };
        assert_eq!(crushed(1e-7), [true]);
        assert_eq!(crushed(1e-5), [false]);
        assert_eq!(crushed(1.0), [false]);
    }

    /// The collapse test lets a part that shares only vertices with a larger part,
    /// each of its faces one of them (a flap), shrink onto them; not a strip whose
    /// far faces would collapse into coincident ones, nor the larger part itself.
    #[test]
    fn a_flap_may_collapse_onto_its_vertex_a_strip_may_not() {
        let mut m = families::icosphere(1);
        let p = |v: u32, m: &TriMesh| m.positions[v as usize];
        let (a, b) = (m.faces[0][0], m.faces[5][1]);
        let k = m.positions.len() as u32;
        // A flap at `a`; a strip of two faces at `b`, its second face away from `b`.
        let out = |q: [f64; 3], t: f64, o: f64| [q[0] * t + o, q[1] * t, q[2] * t + o];
        let (pa, pb) = (p(a, &m), p(b, &m));
        m.positions.extend([out(pa, 1.1, 0.0), out(pa, 1.1, 0.1)]);
        m.positions.extend([out(pb, 1.1, 0.0), out(pb, 1.1, 0.1), out(pb, 1.2, 0.05)]);
        m.faces.extend([[a, k, k + 1], [b, k + 2, k + 3], [k + 2, k + 4, k + 3]]);
        let (components, n_components) = face_components(&m.faces);
        let (_, n_groups) = vertex_components(m.positions.len(), &m.faces);
        assert_eq!((n_components, n_groups), (3, 1));
        // Shrinks face `f` a hundred-millionfold about its centroid.
        let crushed =
            |f: usize| collapsed_after_shrinking(&m, f, 1e-8).0[components[f] as usize];
        let n = m.faces.len();
        assert!(!crushed(n - 3), "the flap may collapse onto its vertex");
        assert!(crushed(n - 1), "the strip's far face may not");
        assert!(crushed(10), "nor the sphere");
    }

    /// A small flap sharing one vertex with the poked sphere (a non-manifold vertex)
    /// shrinks onto that vertex within a step or two; it does not stop the flow of
    /// the rest (before: `collapsed` after one step with every attempt, nothing
    /// repaired), and it stays attached where it was, smaller.
    #[test]
    fn a_flap_at_a_non_manifold_vertex_shrinks_onto_it_and_the_rest_flows() {
        let mut m = families::poked_sphere();
        let alone = run(&m, &FlowParams::default());
        let anchor = m.faces[0][0];
        let p = m.positions[anchor as usize];
        let k = m.positions.len() as u32;
        // Outward (the sphere is centred at the origin), a thousandth of its radius.
        let s = 1e-3 * p.iter().map(|x| x * x).sum::<f64>().sqrt();
        m.positions.push(p.map(|x| x * (1.0 + 1e-3)));
        m.positions.push([p[0] * (1.0 + 1e-3) + s, p[1], p[2] + s]);
        m.faces.push([anchor, k, k + 1]);
        assert!(crate::intersect::has_self_intersection(&m, &Deadline::none()).unwrap());
        let out = run(&m, &FlowParams::default());
        assert_eq!(out.stop_reason, StopReason::Embedded, "{:?}", out.attempts);
        assert_eq!(out.iterations, alone.iterations, "{:?}", out.attempts);
        let q = |v: u32| out.positions[v as usize];
        let d =
            |a: [f64; 3], b: [f64; 3]| (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>();
        assert!(d(q(k), q(anchor)) < d(m.positions[k as usize], p), "the flap shrank");
        let flowed = TriMesh::new(out.positions.clone(), out.faces.clone());
        assert!(
            !crate::intersect::has_self_intersection(&flowed, &Deadline::none()).unwrap()
        );
    }

    #[test]
    fn stray_parts_too_flat_or_thin_to_flow_are_held() {
        let (m, strays) = with_strays(families::poked_sphere(), true);
        let p = |v: usize| m.positions[v];
        // The rounding sliver is not exactly degenerate (its mass is rounding noise).
        let s = strays.start + 3;
        assert!(!is_degenerate_triangle(&p(s), &p(s + 1), &p(s + 2)));
        // gptoolbox's cotangents of the needle are infinite (libigl's area from its
        // lengths is 0) while its mass is not negligible: cotan fails on it, as on any
        // degenerate face of a part that flows (`cotan_on_a_zero_area_face_fails_…`).
        let (flat, flat_strays) = with_strays(families::poked_sphere(), false);
        let cotan = FlowParams { laplacian: Laplacian::Cotan, ..FlowParams::default() };
        assert_eq!(run(&m, &cotan).stop_reason, StopReason::NumericalFailure);
        for laplacian in [Laplacian::Auto, Laplacian::Cotan, Laplacian::Mollified] {
            let (m, strays) = match laplacian {
                Laplacian::Cotan => (&flat, flat_strays.clone()),
                _ => (&m, strays.clone()),
            };
            let params = FlowParams { laplacian, ..FlowParams::default() };
            let alone = run(&families::poked_sphere(), &params);
            let out = run(m, &params);
            // Without holding them: a failed factorization (massless blocks of
            // `M − hL`) or a collapse at the first step.
            assert_eq!(
                out.stop_reason,
                StopReason::Embedded,
                "{laplacian:?} {:?}",
                out.attempts
            );
            assert_eq!(out.iterations, alone.iterations, "{laplacian:?}");
            // The flat strays are held from the start, where the input has them; the
            // needle, with mollified lengths, flows a step (thinning) before it is held
            // (its factorization fails): it stays a triangle.
            let flat_end = flat_strays.end;
            for v in strays.start..flat_end {
                let (a, b) = (out.positions[v], m.positions[v]);
                let d = (0..3).map(|k| (a[k] - b[k]).abs()).fold(0.0, f64::max);
                assert!(d <= 1e-13, "{laplacian:?}: stray vertex {v} moved by {d}");
            }
            if strays.end > flat_end {
                let q = |k: usize| out.positions[flat_end + k];
                assert!(!is_degenerate_triangle(&q(0), &q(1), &q(2)), "{laplacian:?}");
            }
            let flowed = TriMesh::new(out.positions.clone(), out.faces.clone());
            assert!(!crate::intersect::has_self_intersection(&flowed, &Deadline::none())
                .unwrap());
        }
        // A stray through the sphere is held too, and stays: only pairs between the
        // components are left.
        let (mut through, _) = with_strays(families::poked_sphere(), true);
        let b = through.positions.len() as u32;
        through.positions.extend([
            [-2.0, 0.01, 0.02],
            [2.0, 0.01, 0.02],
            [0.0, 0.01, 0.02],
        ]);
        through.faces.push([b, b + 1, b + 2]);
        let out = run(&through, &FlowParams::default());
        assert_eq!(out.stop_reason, StopReason::BetweenComponents, "{:?}", out.attempts);
    }

    #[test]
    fn parts_oriented_either_way_are_not_inside_out() {
        // An inward-facing unit sphere crossed by two outward ones of radius 0.8: the
        // total volume is positive and turns negative as the smaller parts shrink
        // faster, while no part turns inside out.
        let s = families::icosphere(2);
        let scaled = |r: f64| {
            TriMesh::new(
                s.positions.iter().map(|p| p.map(|c| c * r)).collect(),
                s.faces.clone(),
            )
        };
        let inward = TriMesh::new(
            s.positions.clone(),
            s.faces.iter().map(|&[a, b, c]| [a, c, b]).collect(),
        );
        let m = families::translated_union(
            &families::translated_union(&inward, &scaled(0.8), [0.9, 0.0, 0.0]),
            &scaled(0.8),
            [-0.9, 0.0, 0.0],
        );
        assert!(signed_volume(&m.positions, &m.faces) > 0.0);
        // An assembly (every pair between parts) is not flowed at all now, so its
        // parts cannot turn inside out; the per-part judgement is still needed beside
        // parts that flow (the dented box beside a far sphere, below).
        let out = run(&m, &FlowParams::default());
        assert_eq!(out.stop_reason, StopReason::BetweenComponents, "{:?}", out.attempts);
        assert_eq!(out.positions, m.positions);
        // One part turned inside out is still found: the dented sphere below.
    }

    #[test]
    fn interpenetrating_parts_stop_between_components() {
        // Only pairs between parts: the input test stops the flow before a step (the
        // overlapping spheres would separate, each shrunk about its own centre: an
        // assembly flowed apart is an assembly crushed).
        for m in [families::concentric_spheres(), families::two_overlapping_spheres()] {
            let out = run(&m, &FlowParams::default());
            assert_eq!(
                out.stop_reason,
                StopReason::BetweenComponents,
                "{:?}",
                out.attempts
            );
            assert_eq!(out.embedded, Some(false));
            assert_eq!((out.iterations, out.attempts.len()), (0, 0));
            assert_eq!(out.positions, m.positions);
            assert_eq!(out.history.len(), 1);
            assert_eq!(out.history[0].intersecting, Some(true));
        }
    }

    #[test]
    fn parts_that_meet_only_other_parts_are_held_while_the_rest_flows() {
        // A poked sphere (intersecting itself) crossed by a smaller sphere off its
        // centre, which meets only the poked one: the small sphere stays where the
        // input has it, to the bit, while the poked one flows.
        let poked = families::poked_sphere();
        let small = families::icosphere(2);
        let small = TriMesh::new(
            small.positions.iter().map(|p| p.map(|c| 0.3 * c)).collect(),
            small.faces.clone(),
        );
        let m = families::translated_union(&poked, &small, [0.9, 0.0, 0.0]);
        let (components, _) = face_components(&m.faces);
        let si = SelfIntersector::new(&m);
        let none = Deadline::none();
        let pairs = si.all_pairs(&m, &none).unwrap();
        let within =
            |p: &[u32; 2]| components[p[0] as usize] == components[p[1] as usize];
        assert!(pairs.iter().any(within) && !pairs.iter().all(within), "mixed");
        let ((groups, _), still) = assembly_parts(&si, &m, &none, &components).unwrap();
        let small_group = groups[poked.positions.len()];
        assert_eq!(still, vec![small_group]);
        let out = run(&m, &FlowParams::default());
        assert!(out.iterations > 0, "{:?}", out.attempts);
        let n = poked.positions.len();
        assert_eq!(out.positions[n..], m.positions[n..]);
        assert!(out.positions[..n] != m.positions[..n]);
        // The poked sphere's own pairs are gone.
        let flowed = TriMesh::new(out.positions.clone(), out.faces.clone());
        let si = SelfIntersector::new(&flowed);
        let (components, _) = face_components(&flowed.faces);
        assert!(
            !si.any_within(&flowed, &none, &components).unwrap(),
            "{:?}",
            out.stop_reason
        );
    }

    /// `k` copies of an icosphere, each turned a thousandth of a radian further about
    /// `z`: every copy lies on the same sphere, its faces' chords crossing the others'
    /// all over it (about four pairs per face and other copy).
    fn turned_copies(k: u32) -> TriMesh {
        let one = families::icosphere(3);
        let mut m = TriMesh::new(Vec::new(), Vec::new());
        for c in 0..k {
            let (sin, cos) = (1e-3 * f64::from(c)).sin_cos();
            let turned = TriMesh::new(
                one.positions
                    .iter()
                    .map(|p| [cos * p[0] - sin * p[1], sin * p[0] + cos * p[1], p[2]])
                    .collect(),
                one.faces.clone(),
            );
            m = families::translated_union(&m, &turned, [0.0; 3]);
        }
        m
    }

    #[test]
    fn a_stall_checkpoint_counts_to_its_bound_then_asks_for_a_pair_within_a_part() {
        let none = Deadline::none();
        let at = |m: &TriMesh| {
            let si = SelfIntersector::new(m);
            let (components, _) = face_components(&m.faces);
            let all = si.all_pairs(m, &none).unwrap();
            let c = checkpoint(&si, m, &components, &none).unwrap();
            (c.pairs, c.all_between, all.len() as u64, 16 * m.faces.len() as u64)
        };
        // Under the bound the count is exact: three copies, all pairs between.
        let (pairs, between, all, bound) = at(&turned_copies(3));
        assert!(all > 0 && all <= bound, "{all} pairs, bound {bound}");
        assert_eq!((pairs, between), (all, true));
        // Twenty copies are over it: the count stops at bound + 1, and no pair lies
        // within one copy.
        let (pairs, between, all, bound) = at(&turned_copies(20));
        assert!(all > bound, "{all} pairs, bound {bound}");
        assert_eq!((pairs, between), (bound + 1, true));
        // One part crushed into a blob (the icosphere's vertices scattered in a unit
        // cube): over the bound, and its pairs lie within the part.
        let mut blob = families::icosphere(2);
        let mut s = 1u64;
        for p in &mut blob.positions {
            *p = [0; 3].map(|_| {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                (s >> 11) as f64 / (1u64 << 53) as f64
            });
        }
        let (pairs, between, all, bound) = at(&blob);
        assert!(all > bound, "{all} pairs");
        assert_eq!((pairs, between), (bound + 1, false));
        // An assembly over the bound still ends between components.
        let out = run(&turned_copies(20), &FlowParams::default());
        assert_eq!(out.stop_reason, StopReason::BetweenComponents, "{:?}", out.attempts);
        assert_eq!(out.embedded, Some(false));
    }

    #[test]
    fn timeout_returns_the_input() {
        let m = families::poked_sphere();
        let d = Deadline::after(Some(Duration::ZERO));
        let out = cmcf(&m, &FlowParams::default(), &d, &mut NoObserver).unwrap();
        assert_eq!(out.stop_reason, StopReason::Timeout);
        assert_eq!(out.iterations, 0);
        assert_eq!(out.positions, m.positions);
    }

    #[test]
    fn same_result_for_any_thread_count() {
        let m = families::poked_sphere();
        let p = free(Laplacian::Mollified, 5, 1e-2);
        let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let four = rayon::ThreadPoolBuilder::new().num_threads(4).build().unwrap();
        let a = one.install(|| run(&m, &p));
        let b = four.install(|| run(&m, &p));
        assert_eq!(a.positions, b.positions);
        assert_eq!(a.history, b.history);
    }

    #[test]
    fn bad_parameters_and_inputs_are_errors() {
        let m = families::cube();
        let d = Deadline::none();
        let p = FlowParams { time_step: 0.0, ..FlowParams::default() };
        assert!(matches!(
            cmcf(&m, &p, &d, &mut NoObserver),
            Err(FlowError::InvalidParams(_))
        ));
        let mut bad = m.clone();
        bad.positions[3][1] = f64::NAN;
        let p = FlowParams::default();
        assert_eq!(cmcf(&bad, &p, &d, &mut NoObserver), Err(FlowError::NonFinite(3)));
        let flat = TriMesh::new(vec![[0.0; 3]; 3], vec![[0, 1, 2]]);
        assert!(matches!(
            cmcf(&flat, &p, &d, &mut NoObserver),
            Err(FlowError::ZeroArea(_))
        ));
        let empty = TriMesh::new(vec![[0.0; 3]; 3], vec![[0, 0, 2]]);
        assert_eq!(cmcf(&empty, &p, &d, &mut NoObserver), Err(FlowError::Empty));
    }

    /// The bundled dented box (a closed box whose top-centre vertex is pushed through
    /// the bottom): every attempt's flow drags the top through the bottom, and the
    /// first embedded iterate is inside out. Reported as such, not as embedded.
    #[test]
    fn an_embedded_iterate_turned_inside_out_is_not_a_repair() {
        let mut positions =
            vec![[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [2.0, 2.0, 0.0], [0.0, 2.0, 0.0]];
        positions.extend([
            [0.0, 0.0, 2.0],
            [1.0, 0.0, 2.0],
            [2.0, 0.0, 2.0],
            [2.0, 1.0, 2.0],
            [2.0, 2.0, 2.0],
            [1.0, 2.0, 2.0],
            [0.0, 2.0, 2.0],
            [0.0, 1.0, 2.0],
            [1.0, 1.0, -1.0],
        ]);
        let mut faces: Vec<[u32; 3]> = vec![[0, 3, 2], [0, 2, 1]];
        faces.extend((0..8).map(|k| [12, 4 + k, 4 + (k + 1) % 8]));
        for side in
            [[0, 1, 6, 5, 4], [1, 2, 8, 7, 6], [2, 3, 10, 9, 8], [3, 0, 4, 11, 10]]
        {
            faces.extend((1..4).map(|k| [side[0], side[k], side[k + 1]]));
        }
        let dented = TriMesh::new(positions, faces);
        assert!(super::signed_volume(&dented.positions, &dented.faces) > 0.0);
        let out =
            cmcf(&dented, &FlowParams::default(), &Deadline::none(), &mut NoObserver)
                .unwrap();
        assert_eq!(out.stop_reason, StopReason::Inverted, "{:?}", out.attempts);
        assert_eq!(out.embedded, Some(true));
        // The fourth (a tenth of the step) runs only after a collapse.
        assert_eq!(out.attempts.len(), 3);
        assert!(out.history.last().unwrap().signed_volume < 0.0);
        // An open mesh has no inside to turn out: the check does not apply.
        let closed = |faces: &[[u32; 3]]| {
            let (c, n) = face_components(faces);
            closed_components(faces, &c, n)
        };
        assert_eq!(closed(&dented.faces[1..]), vec![false]);
        assert_eq!(closed(&dented.faces), vec![true]);
        // Judged per part: beside a larger sphere far away (the total volume stays
        // positive), the box is still found inside out.
        let far = families::icosphere(3);
        let far = TriMesh::new(
            far.positions.iter().map(|p| p.map(|c| 3.0 * c)).collect(),
            far.faces,
        );
        let both = families::translated_union(&dented, &far, [20.0, 0.0, 0.0]);
        let out = run(&both, &FlowParams::default());
        assert_eq!(out.stop_reason, StopReason::Inverted, "{:?}", out.attempts);
        assert!(out.history.last().unwrap().signed_volume > 0.0);
        assert_eq!(closed(&both.faces), vec![true, true]);
    }
}

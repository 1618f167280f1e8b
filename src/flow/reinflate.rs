//! Re-inflation: the embedded mesh moved back toward the input (Sacht, Jacobson,
//! Panozzo, Schüller, Sorkine-Hornung 2013, "Consistent volumetric discretizations
//! inside self-intersecting surfaces", SGP; gptoolbox `untangle.m`; the idea
//! underneath: Harmon, Panozzo, Sorkine, Zorin 2011, "Interference-aware geometric
//! modeling").
//!
//! Sacht et al. flow the whole surface with cMCF until it is embedded and then march
//! back through the flow's iterates, each move accepted where it creates no
//! intersection. The flowed surface is globally smoothed and rescaled, so where the
//! conflicts are it is far from the input, and a blend toward it leaves the
//! conflict regions far too (measured on meshfix's flow: the cow 4.2 %, the camel
//! 13.4 % of the diagonal away with nine vertices in ten back). Here the conflicts
//! are separated where they are:
//!
//! 1. **Regions.** The vertices of the faces in an intersecting pair, grown by
//!    [`RINGS`] rings, and every hole of the region (a part of the rest of a component
//!    cut off by it, at most a quarter of the component: the tip of a finger pushed
//!    through a wall, the wall inside the loop where it is crossed) added.
//! 2. **Two targets**, each an embedded state of the region with the rest held at
//!    the input:
//!    - *The push.* The region is the faces in conflict and [`RINGS`] rings. Every
//!      face in a pair has vertices on both sides of the other's plane (else the two
//!      could not meet); those on its back move along its normal to its front, by
//!      their distance plus a margin (2⁻²⁰ of the diagonal, doubling while the
//!      vertex stays in conflict; [`PUSH_LEVELS`]), so both faces give way, each by
//!      part of the crossing's depth. The displacements accumulate, spread over the
//!      rings halved per ring, and the exact test decides after each push; if the
//!      pairs multiply ([`PUSH_DIVERGES`]) or [`PUSH_TESTS`] pass, the same with front
//!      and back swapped (a sheet pushed through the other from inside). This is
//!      what separates shallow crossings of nearly parallel sheets (a cup's lip:
//!      0.0113 → 0.0046 of the diagonal), which a smoothing flow moves far first.
//!    - *The local flow.* cMCF on the region with everything else held at the input:
//!      `(M_t − h·L0) U = M_t U_t` restricted to the region's rows, the held
//!      vertices on the right-hand side (a Dirichlet boundary); `L0` the flow's
//!      stiffness of the normalized input, `M_t` its lumped mass, `h` its time step,
//!      no normalization (the held rest fixes scale and place). The region here also
//!      takes in its holes; after each step the exact test, and while pairs remain
//!      and their number stops falling, the region grows around them. The first
//!      embedded local iterate is the target. It fails after [`MAX_GROWTHS`] growths
//!      and [`MAX_LOCAL_STEPS`] steps, or when the region passes three quarters of a
//!      mesh of more than [`SMALL_MESH`] vertices. This is what unfolds a fold and
//!      pulls a finger back through a wall, where no push along planes will. It runs
//!      twice, with the flow's `h` and with [`FINE_STEP`]`·h` (the finer steps stop
//!      nearer the least flow that separates: mannequin-devil 0.0133 → 0.0083 of
//!      the diagonal); the second is skipped when the first finds no target.
//!
//!    Each target found is moved back (3) and confirmed; the result that moved least
//!    (largest vertex move, which bounds the distance from the input and costs
//!    nothing to measure) stands. When neither target is found, the target is the
//!    flow's first embedded iterate (region: the whole mesh; none when the flow
//!    stopped between components: then the flow's result stands).
//! 3. **Back toward the input.** Per region vertex a weight `w` (1 at the target),
//!    its position `X + w·(T − X)` (`X` the input as the format stores it). Each
//!    round proposes a smaller weight for every vertex still moving — first 0, the
//!    input itself — and tests: the proposed vertices of the faces in a new pair,
//!    and their ring, keep their weight and halve their next proposal (a bisection
//!    per vertex, down to [`MIN_STEP`]); the rest are accepted. Every accepted state
//!    is tested exactly on the coordinates as written ([`Rounding`]), so the result
//!    is embedded as written, and every vertex that can return exactly (`w = 0`) has.
//!
//! Only faces with a vertex in the region move, so every test is of those faces
//! ([`MovingTest`]); on the way back only the faces at the vertices proposed in a
//! round differ from the accepted state, and they are tested against the fixed faces
//! and against the moving faces' boxes swept over the whole way ([`Swept`], one tree
//! per way back). A last full test confirms each result, and anything that fails
//! falls back to the flow's embedded iterate. The decisions are exact, the sums
//! sequential: the result is the same for any thread count.
//!
//! When the flow stopped at pairs between different components (through shared
//! edges; `between_components`), such pairs may stay: an assembly's parts are not
//! pushed apart or into each other, and a part that intersects itself is repaired.

use std::sync::Arc;

use serde::Serialize;

use super::cmcf::{bbox_diagonal, largest_move};
use super::components::vertex_components;
use super::mass::mass_matrix;
use super::normalize::Frame;
use super::pattern::{Pattern, SparseSym};
use super::stiffness::stiffness_matrix;
use super::{Laplacian, Mass, Rounding};
use crate::deadline::{Deadline, TimedOut};
use crate::intersect::moving::{MovingTest, Swept};
use crate::intersect::SelfIntersector;
use crate::mesh::{sort_corners, TriMesh};
use crate::predicates::is_degenerate_triangle;

/// Rings of vertices around the faces in conflict that a region takes in (and adds
/// at each growth): the faces next to a crossing bend with it.
pub const RINGS: usize = 2;

/// Times a region grows before the target falls back to the flow's iterate.
pub const MAX_GROWTHS: u32 = 6;

/// Local flow steps per region before it grows (also when the number of conflicts
/// stops falling over [`STALL_STEPS`]).
pub const STEPS_PER_REGION: u32 = 48;

/// Steps over which the number of conflicts must fall (four: on the shared meshes the
/// count that stops falling has stopped by then, and every region that stalls costs
/// these steps again; eight gave the same results at 1.3× the local flow's time).
pub const STALL_STEPS: u32 = 4;

/// Local flow steps in all, over every growth: the local flow's work stays within a
/// small multiple of the flow's own (each step is a solve on the region and a test of
/// its faces); beyond it the target is the flow's iterate.
pub const MAX_LOCAL_STEPS: u32 = 96;

/// A vertex stops moving once its next proposal would change its weight by less than
/// this (its weight is then within this of the least the test accepts, per round).
pub const MIN_STEP: f64 = 1.0 / 64.0;

/// A mesh of at most this many vertices may flow locally as a whole (no vertex held:
/// the flow without its normalization); a larger one falls back to the flow's
/// iterate once its region passes three quarters of it.
pub const SMALL_MESH: usize = 2000;

/// The push's margins, least and greatest: a vertex on the wrong side of a face it
/// is in conflict with moves past that face's plane by `diagonal · 2^level` more,
/// the level raised while it stays (2⁻²⁰ … 2⁻⁵ of the bounding-box diagonal; no
/// vertex is pushed farther than the greatest).
pub const PUSH_LEVELS: (i32, i32) = (-20, -5);

/// Tests per direction of the push.
pub const PUSH_TESTS: u32 = 24;

/// A direction of the push is given up once it has this many times the pairs it
/// started from.
pub const PUSH_DIVERGES: usize = 4;

/// Rounds of moving back toward the input.
pub const MAX_ROUNDS: u32 = 80;

/// Rounds of moving back toward the input when the whole mesh moves (each tests the
/// whole mesh).
pub const MAX_ROUNDS_WHOLE: u32 = 6;

/// Moving the whole mesh back (the flow's iterate as the target) is tried only on
/// meshes of at most this many faces.
pub const WHOLE_UP_TO_FACES: usize = 20_000;

/// Tests per round: after this many a round's remaining proposals are withdrawn.
pub const TESTS_PER_ROUND: u32 = 6;

/// The local flow's second time step, as a fraction of the flow's: the first
/// embedded local iterate of the flow's own step can lie far past the least flow
/// that separates (one step of it flattens a fold), and the way back from there
/// need not find the way the sheets part.
pub const FINE_STEP: f64 = 1.0 / 16.0;

/// Conjugate-gradient iterations per local step (the step need not be exact: only
/// the exact test decides) and the residual at which it stops.
const CG_ITERS: usize = 400;

/// With more than one face in this many moving, a state is tested whole
/// ([`SelfIntersector`], whose certificates skip most pairs).
const FULL_TEST_SHARE: usize = 4;
const CG_TOLERANCE: f64 = 1e-10;

/// Where the re-inflation took its embedded target from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Target {
    /// The faces in conflict pushed past each other's planes, the rest held at the
    /// input (module docs, 2).
    Push,
    /// A local flow of the conflict regions, the rest of the mesh held at the input.
    Local,
    /// The flow's first embedded iterate (the local flow did not embed).
    Flow,
}

impl Target {
    /// The report's string.
    pub fn as_str(self) -> &'static str {
        match self {
            Target::Push => "push",
            Target::Local => "local",
            Target::Flow => "flow",
        }
    }
}

/// What [`reinflate`] did.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Reinflation {
    /// Where the embedded target came from.
    pub target: Target,
    /// Vertices free to move (the conflict regions).
    pub region: usize,
    /// Local flow steps taken, over both local flows (module docs, 2).
    pub steps: u32,
    /// Rounds of moving back toward the input.
    pub rounds: u32,
    /// Exact tests run.
    pub tests: u32,
    /// Vertices at their input coordinates exactly (as the output format stores them).
    pub returned: usize,
    /// Vertices.
    pub vertices: usize,
    /// Pairs between components that the result has (when the flow stopped at
    /// them, `between_components`, such pairs may stay).
    pub kept: usize,
    /// The largest distance of a vertex from its input position over the input's
    /// bounding-box diagonal (an upper bound of the symmetric Hausdorff distance).
    pub moved: f64,
}

/// The re-inflated positions (input frame, as the format stores them) and what was
/// done.
pub type Reinflated = (Vec<[f64; 3]>, Reinflation);

/// An embedded target and its region (per vertex, whether it may move).
type Targeted = (Vec<[f64; 3]>, Vec<bool>);

/// What the re-inflation starts from.
pub struct Setup<'a> {
    /// The cleaned input, input frame (faces distinct, welded).
    pub mesh: &'a TriMesh,
    /// Its normalization: the time step is in its units.
    pub frame: &'a Frame,
    /// The mesh's pattern (the flow's).
    pub pattern: &'a Arc<Pattern>,
    /// The flow's stiffness (resolved), mass and time step.
    pub laplacian: Laplacian,
    /// The lumped mass.
    pub mass: Mass,
    /// `h`, normalized units.
    pub time_step: f64,
    /// How the output stores coordinates.
    pub rounding: Rounding,
    /// Per face, its connected component through shared edges.
    pub components: &'a [u32],
    /// The flow's first embedded iterate, input frame, as the format stores it;
    /// `None` when the flow stopped at pairs between components (then those of the
    /// input are kept).
    pub embedded: Option<&'a [[f64; 3]]>,
}

/// The re-inflated positions (input frame, as the format stores them) and what was
/// done; `None` when nothing better than the flow's iterate was found (then it
/// stands).
pub fn reinflate(
    s: &Setup<'_>,
    deadline: &Deadline,
) -> Result<Option<Reinflated>, TimedOut> {
    let faces = &s.mesh.faces;
    let n = s.mesh.positions.len();
    let mut x = s.mesh.positions.clone();
    s.rounding.apply_all(&mut x);
    let fixed = TriMesh::new(x.clone(), faces.clone());
    let mut stats = Reinflation {
        target: Target::Local,
        region: 0,
        steps: 0,
        rounds: 0,
        tests: 1,
        returned: 0,
        vertices: n,
        kept: 0,
        moved: 0.0,
    };
    let si = SelfIntersector::new(&fixed);
    let cap = 16usize.saturating_mul(faces.len());
    let pairs0 = si.all_pairs_capped(&fixed, deadline, cap)?;
    // When the flow stopped at pairs between components, any such pair may stay
    // (the parts are not pushed apart, and a part repairing itself may meet
    // another differently); otherwise none may.
    let allowed = Allowed { components: s.components, between: s.embedded.is_none() };
    let degenerate0: Vec<bool> =
        (0..faces.len()).map(|f| degenerate(&x, faces[f])).collect();
    let adjacency = VertexFaces::new(n, faces);
    let ctx = Ctx {
        s,
        faces,
        x: &x,
        allowed: &allowed,
        degenerate0: &degenerate0,
        adjacency: &adjacency,
        groups: vertex_components(n, faces),
        si: std::cell::RefCell::new(si),
    };
    let test = MovingTest::new(&fixed);

    let Some(pairs) = &pairs0 else {
        // Crushed beyond the test's cap: only the flow's iterate can be the target.
        return ctx.finish(s.embedded.map(<[_]>::to_vec), &test, stats, cap, deadline);
    };
    let conflict: Vec<[u32; 2]> =
        pairs.iter().copied().filter(|p| !allowed.contains(p)).collect();
    if conflict.is_empty() {
        // Nothing to separate: the input (as written) is the answer.
        stats.returned = n;
        stats.kept = pairs.len();
        return Ok(Some((x, stats)));
    }
    // Every target, each moved back; the result that moved least stands (ties: the
    // push, found first).
    let mut best: Option<Reinflated> = None;
    let mut flows = true;
    for (target, scale) in
        [(Target::Push, 1.0), (Target::Local, 1.0), (Target::Local, FINE_STEP)]
    {
        let found = match target {
            Target::Push => ctx.push_target(&conflict, &test, &mut stats, deadline)?,
            // Where the flow's own step finds no local target, the finer one will
            // not either (it moves less per step, within the same step budget).
            _ if !flows => None,
            _ => ctx.local_target(&conflict, scale, &test, &mut stats, deadline)?,
        };
        if target == Target::Local && found.is_none() {
            flows = false;
        }
        let Some((goal, region)) = found else { continue };
        let mut tried = stats.clone();
        tried.target = target;
        tried.region = region.iter().filter(|&&r| r).count();
        tried.rounds = 0;
        let p = ctx.back(&goal, &region, &test, &mut tried, deadline)?;
        let result = ctx.confirm(p, &mut tried, cap, deadline)?;
        // The work counts whichever stands.
        stats.tests = tried.tests;
        stats.steps = tried.steps;
        if let Some((p, r)) = result {
            if best.as_ref().is_none_or(|(_, b)| r.moved < b.moved) {
                best = Some((p, r));
            }
        }
    }
    match best {
        Some((p, mut r)) => {
            r.tests = stats.tests;
            r.steps = stats.steps;
            Ok(Some((p, r)))
        }
        None => ctx.finish(s.embedded.map(<[_]>::to_vec), &test, stats, cap, deadline),
    }
}

/// Which intersecting pairs may stay.
struct Allowed<'a> {
    /// Per face, its component through shared edges.
    components: &'a [u32],
    /// Whether pairs between different components may.
    between: bool,
}

impl Allowed<'_> {
    fn contains(&self, p: &[u32; 2]) -> bool {
        self.between
            && p[0] != p[1]
            && self.components[p[0] as usize] != self.components[p[1] as usize]
    }
}

/// Whether face `t` is exactly degenerate at `positions`.
fn degenerate(positions: &[[f64; 3]], t: [u32; 3]) -> bool {
    let [a, b, c] = t.map(|v| positions[v as usize]);
    is_degenerate_triangle(&a, &b, &c)
}

/// The faces at each vertex: the mesh's corner sort ([`sort_corners`]), a corner
/// `3f + k` being corner `k` of face `f`.
struct VertexFaces {
    start: Vec<u32>,
    corners: Vec<u32>,
}

impl VertexFaces {
    fn new(n: usize, faces: &[[u32; 3]]) -> VertexFaces {
        let (start, corners) = sort_corners(faces, n);
        VertexFaces { start, corners }
    }

    /// The faces at `v`, ascending.
    fn of(&self, v: u32) -> impl Iterator<Item = u32> + '_ {
        let range = self.start[v as usize] as usize..self.start[v as usize + 1] as usize;
        self.corners[range].iter().map(|&c| c / 3)
    }
}

/// What the phases share.
struct Ctx<'a> {
    s: &'a Setup<'a>,
    faces: &'a [[u32; 3]],
    /// The input as the format stores it.
    x: &'a [[f64; 3]],
    /// Pairs that may stay (between components, kept).
    allowed: &'a Allowed<'a>,
    /// Per face, whether it is degenerate in `x` (a face that is not must not become).
    degenerate0: &'a [bool],
    adjacency: &'a VertexFaces,
    /// Per vertex, its component through shared faces, and their number.
    groups: (Vec<u32>, usize),
    /// The full test, for states in which most faces move.
    si: std::cell::RefCell<SelfIntersector>,
}

impl Ctx<'_> {
    /// The flow's iterate `embedded` (all vertices free) moved back and confirmed;
    /// `None` without one or when that fails.
    fn finish(
        &self,
        embedded: Option<Vec<[f64; 3]>>,
        test: &MovingTest,
        mut stats: Reinflation,
        cap: usize,
        deadline: &Deadline,
    ) -> Result<Option<Reinflated>, TimedOut> {
        let Some(y) = embedded else { return Ok(None) };
        let n = self.x.len();
        stats.target = Target::Flow;
        stats.region = n;
        let p = self.back(&y, &vec![true; n], test, &mut stats, deadline)?;
        self.confirm(p, &mut stats, cap, deadline)
    }

    /// The last word on a result: the full test; `None` when a pair that may not
    /// stay is left or a face of non-zero input area became degenerate.
    fn confirm(
        &self,
        p: Vec<[f64; 3]>,
        stats: &mut Reinflation,
        cap: usize,
        deadline: &Deadline,
    ) -> Result<Option<Reinflated>, TimedOut> {
        let faces = self.faces;
        let result = TriMesh::new(p, faces.to_vec());
        let mut si = self.si.borrow_mut();
        si.refit(&result);
        stats.tests += 1;
        let Some(left) = si.all_pairs_capped(&result, deadline, cap)? else {
            return Ok(None);
        };
        let clean = left.iter().all(|q| self.allowed.contains(q));
        let crushed = (0..faces.len())
            .any(|f| !self.degenerate0[f] && degenerate(&result.positions, faces[f]));
        if !clean || crushed {
            return Ok(None);
        }
        stats.kept = left.len();
        stats.returned =
            result.positions.iter().zip(self.x).filter(|(a, b)| a == b).count();
        stats.moved = largest_move(self.x, &result.positions, bbox_diagonal(self.x));
        Ok(Some((result.positions, stats.clone())))
    }

    /// Adds `rings` rings of vertices around `region`.
    fn grow(&self, region: &mut [bool], rings: usize) {
        for _ in 0..rings {
            let now: Vec<u32> =
                (0..region.len() as u32).filter(|&v| region[v as usize]).collect();
            for v in now {
                for f in self.adjacency.of(v) {
                    for w in self.faces[f as usize] {
                        region[w as usize] = true;
                    }
                }
            }
        }
    }

    /// Adds to `region` every part of the rest of a component that the region cuts
    /// off from the rest's largest part there, if it has at most a quarter of the
    /// component's vertices.
    fn fill_holes(&self, region: &mut [bool]) {
        let n = region.len();
        let (groups, n_groups) = (&self.groups.0, self.groups.1);
        let mut parent: Vec<u32> = (0..n as u32).collect();
        fn find(parent: &mut [u32], mut v: u32) -> u32 {
            while parent[v as usize] != v {
                parent[v as usize] = parent[parent[v as usize] as usize];
                v = parent[v as usize];
            }
            v
        }
        for t in self.faces {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                if !region[a as usize] && !region[b as usize] {
                    let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
                    if ra != rb {
                        parent[ra.max(rb) as usize] = ra.min(rb);
                    }
                }
            }
        }
        let mut size = vec![0usize; n];
        let mut group_size = vec![0usize; n_groups];
        for v in 0..n as u32 {
            group_size[groups[v as usize] as usize] += 1;
            if !region[v as usize] {
                let r = find(&mut parent, v);
                size[r as usize] += 1;
            }
        }
        // Per component the largest part of the rest (ties: the lowest root).
        let mut largest = vec![u32::MAX; n_groups];
        for v in 0..n as u32 {
            if region[v as usize] || parent[v as usize] != v {
                continue;
            }
            let g = groups[v as usize] as usize;
            let better =
                largest[g] == u32::MAX || size[v as usize] > size[largest[g] as usize];
            if better {
                largest[g] = v;
            }
        }
        for v in 0..n as u32 {
            if region[v as usize] {
                continue;
            }
            let r = find(&mut parent, v);
            let g = groups[v as usize] as usize;
            if r != largest[g] && 4 * size[r as usize] <= group_size[g] {
                region[v as usize] = true;
            }
        }
    }

    /// The faces with a vertex in `region` (sorted) and their mask.
    fn moving(&self, region: &[bool]) -> (Vec<u32>, Vec<bool>) {
        let mask: Vec<bool> =
            self.faces.iter().map(|t| t.iter().any(|&v| region[v as usize])).collect();
        let list = (0..self.faces.len() as u32).filter(|&f| mask[f as usize]).collect();
        (list, mask)
    }

    /// The pairs of `positions` with a moving face that may not stay, and the moving
    /// faces that became degenerate (as pairs `[f, f]`).
    fn conflicts(
        &self,
        positions: &[[f64; 3]],
        test: &MovingTest,
        moving: &(Vec<u32>, Vec<bool>),
        stats: &mut Reinflation,
        deadline: &Deadline,
    ) -> Result<Vec<[u32; 2]>, TimedOut> {
        stats.tests += 1;
        let mut pairs = if moving.0.len() * FULL_TEST_SHARE > self.faces.len() {
            // Most faces move: the full test, with its certificates, is faster.
            let mesh = TriMesh::new(positions.to_vec(), self.faces.to_vec());
            let mut si = self.si.borrow_mut();
            si.refit(&mesh);
            let cap = 16usize.saturating_mul(self.faces.len());
            match si.all_pairs_capped(&mesh, deadline, cap)? {
                Some(p) => p,
                // Crushed, not folded: every moving face is in conflict.
                None => moving.0.iter().map(|&f| [f, f]).collect(),
            }
        } else {
            test.pairs(positions, self.faces, &moving.0, &moving.1, deadline)?
        };
        pairs.retain(|p| !self.allowed.contains(p));
        for &f in &moving.0 {
            if !self.degenerate0[f as usize]
                && degenerate(positions, self.faces[f as usize])
            {
                pairs.push([f, f]);
            }
        }
        Ok(pairs)
    }

    /// The push (module docs, 2): the target and its region, or `None` when it does
    /// not separate within [`PUSH_TESTS`] tests.
    fn push_target(
        &self,
        conflict: &[[u32; 2]],
        test: &MovingTest,
        stats: &mut Reinflation,
        deadline: &Deadline,
    ) -> Result<Option<Targeted>, TimedOut> {
        let n = self.x.len();
        let x = self.x;
        let faces = self.faces;
        let diagonal = bbox_diagonal(x);
        let least = diagonal * 2f64.powi(PUSH_LEVELS.0);
        let most = diagonal * 2f64.powi(PUSH_LEVELS.1);
        // The region: the faces in conflict and RINGS rings (no holes: a vertex moves
        // only when a face of its own is pushed, or beside one).
        let mut region = vec![false; n];
        for p in conflict {
            for &f in p {
                for v in faces[f as usize] {
                    region[v as usize] = true;
                }
            }
        }
        self.grow(&mut region, RINGS);
        let moving = self.moving(&region);
        let mut disp = vec![[0.0f64; 3]; n];
        let mut margin = vec![0.0f64; n];
        let mut spread = vec![[0.0f64; 3]; n];
        let mut shown = vec![[0.0f64; 3]; n];
        let mut z = x.to_vec();
        let mut pairs: Vec<[u32; 2]> = conflict.to_vec();
        let norm = |p: [f64; 3]| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        for flipped in [false, true] {
            disp.iter_mut().for_each(|d| *d = [0.0; 3]);
            margin.iter_mut().for_each(|m| *m = 0.0);
            z.copy_from_slice(x);
            pairs.clear();
            pairs.extend_from_slice(conflict);
            for _ in 0..PUSH_TESTS {
                deadline.check()?;
                // Each face in conflict: its vertices on the wrong side of the other's
                // plane (behind it; flipped, in front) go to the right side, by their
                // distance plus a margin that doubles while they stay in conflict.
                let mut push = vec![[0.0f64; 3]; n];
                let mut hit = vec![false; n];
                for &[f, g] in &pairs {
                    if f == g {
                        for v in faces[f as usize] {
                            hit[v as usize] = true;
                        }
                        continue;
                    }
                    for (a, b) in [(f, g), (g, f)] {
                        let [p0, p1, p2] = faces[b as usize].map(|v| z[v as usize]);
                        let e = [p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]];
                        let h = [p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]];
                        let m = [
                            e[1] * h[2] - e[2] * h[1],
                            e[2] * h[0] - e[0] * h[2],
                            e[0] * h[1] - e[1] * h[0],
                        ];
                        let len = norm(m);
                        if !(len > 0.0 && len.is_finite()) {
                            continue;
                        }
                        let nb = m.map(|c| c / len);
                        let nb = if flipped { nb.map(|c| -c) } else { nb };
                        for v in faces[a as usize] {
                            let q = z[v as usize];
                            let s = (q[0] - p0[0]) * nb[0]
                                + (q[1] - p0[1]) * nb[1]
                                + (q[2] - p0[2]) * nb[2];
                            hit[v as usize] = true;
                            if s > 0.0 {
                                continue;
                            }
                            let vm = &mut margin[v as usize];
                            *vm = if *vm == 0.0 { least } else { 2.0 * *vm };
                            let d = (-s + *vm).min(most);
                            let want = nb.map(|c| c * d);
                            if norm(want) > norm(push[v as usize]) {
                                push[v as usize] = want;
                            }
                        }
                    }
                }
                let mut any = false;
                for v in 0..n {
                    if !hit[v] || !region[v] {
                        continue;
                    }
                    any = true;
                    for k in 0..3 {
                        disp[v][k] += push[v][k];
                    }
                    let len = norm(disp[v]);
                    if len > most {
                        disp[v] = disp[v].map(|c| c * most / len);
                    }
                }
                if !any {
                    break;
                }
                // Spread over the rings, halved per ring (the longest of a face wins).
                shown.copy_from_slice(&disp);
                for _ in 0..RINGS {
                    spread.copy_from_slice(&shown);
                    for t in faces {
                        let far = t
                            .iter()
                            .copied()
                            .max_by(|&a, &b| {
                                norm(shown[a as usize])
                                    .total_cmp(&norm(shown[b as usize]))
                            })
                            .expect("three corners");
                        let half = shown[far as usize].map(|c| 0.5 * c);
                        for &v in t {
                            if region[v as usize] && norm(spread[v as usize]) < norm(half)
                            {
                                spread[v as usize] = half;
                            }
                        }
                    }
                    shown.copy_from_slice(&spread);
                }
                for v in 0..n {
                    if region[v] {
                        let d = shown[v];
                        z[v] = self
                            .s
                            .rounding
                            .apply(std::array::from_fn(|k| x[v][k] + d[k]));
                    }
                }
                pairs = self.conflicts(&z, test, &moving, stats, deadline)?;
                if pairs.is_empty() {
                    return Ok(Some((z, region)));
                }
                if pairs.len() > PUSH_DIVERGES * conflict.len() {
                    // Pushing folds more than it separates: this direction will not do.
                    break;
                }
            }
        }
        Ok(None)
    }

    /// The local flow (module docs, 2): the target and its region, or `None`.
    fn local_target(
        &self,
        conflict: &[[u32; 2]],
        scale: f64,
        test: &MovingTest,
        stats: &mut Reinflation,
        deadline: &Deadline,
    ) -> Result<Option<Targeted>, TimedOut> {
        let s = self.s;
        let n = self.x.len();
        let mut region = vec![false; n];
        let mark = |region: &mut Vec<bool>, pairs: &[[u32; 2]]| {
            for p in pairs {
                for &f in p {
                    for v in self.faces[f as usize] {
                        region[v as usize] = true;
                    }
                }
            }
        };
        mark(&mut region, conflict);
        self.grow(&mut region, RINGS);
        self.fill_holes(&mut region);
        let mut u = self.x.to_vec();
        s.frame.to_normalized(&mut u);
        let l0 = stiffness_matrix(&u, self.faces, s.pattern, s.laplacian);
        let mut z = Vec::with_capacity(n);
        for _ in 0..=MAX_GROWTHS {
            if 4 * region.iter().filter(|&&r| r).count() > 3 * n && n > SMALL_MESH {
                return Ok(None);
            }
            let free: Vec<u32> = (0..n as u32).filter(|&v| region[v as usize]).collect();
            if free.iter().any(|&v| !row_finite(&l0, v)) {
                return Ok(None);
            }
            let moving = self.moving(&region);
            let mut history: Vec<usize> = Vec::new();
            let mut left = Vec::new();
            for step in 0..STEPS_PER_REGION {
                deadline.check()?;
                if stats.steps >= MAX_LOCAL_STEPS {
                    return Ok(None);
                }
                let mass = mass_matrix(&u, self.faces, s.mass).0;
                if !local_step(&l0, &mass, s.time_step * scale, &free, &region, &mut u) {
                    return Ok(None);
                }
                stats.steps += 1;
                z.clear();
                s.frame.to_input(&u, &mut z);
                s.rounding.apply_all(&mut z);
                // Held vertices exactly at the input (the frame's round trip rounds).
                for v in 0..n {
                    if !region[v] {
                        z[v] = self.x[v];
                    }
                }
                left = self.conflicts(&z, test, &moving, stats, deadline)?;
                if left.is_empty() {
                    return Ok(Some((z, region)));
                }
                history.push(left.len());
                let k = step as usize;
                if k >= STALL_STEPS as usize
                    && history[k] >= history[k - STALL_STEPS as usize]
                {
                    break;
                }
            }
            // Grow around what is left, from the current iterate.
            let conflict: Vec<[u32; 2]> = left;
            mark(&mut region, &conflict);
            self.grow(&mut region, RINGS);
            self.fill_holes(&mut region);
        }
        Ok(None)
    }

    /// Back toward the input (module docs, 3) from `target` over `region`.
    fn back(
        &self,
        target: &[[f64; 3]],
        region: &[bool],
        test: &MovingTest,
        stats: &mut Reinflation,
        deadline: &Deadline,
    ) -> Result<Vec<[f64; 3]>, TimedOut> {
        let s = self.s;
        let n = self.x.len();
        let moving = self.moving(region);
        let verts: Vec<u32> = (0..n as u32)
            .filter(|&v| region[v as usize] && target[v as usize] != self.x[v as usize])
            .collect();
        let mut w = vec![1.0f64; verts.len()];
        let mut step = vec![1.0f64; verts.len()];
        let mut accepted = target.to_vec();
        let swept = Swept::new(target, self.x, self.faces, &moving.0, &moving.1);
        let mut changed: Vec<u32> = Vec::new();
        let mut is_changed = vec![false; self.faces.len()];
        let mut index = vec![u32::MAX; n];
        for (i, &v) in verts.iter().enumerate() {
            index[v as usize] = i as u32;
        }
        let at = |v: usize, w: f64| -> [f64; 3] {
            if w <= 0.0 {
                self.x[v]
            } else if w >= 1.0 {
                target[v]
            } else {
                let (a, b) = (self.x[v], target[v]);
                s.rounding.apply(std::array::from_fn(|k| a[k] + w * (b[k] - a[k])))
            }
        };
        let whole = stats.target == Target::Flow;
        let max_rounds = match (whole, self.faces.len() <= WHOLE_UP_TO_FACES) {
            (false, _) => MAX_ROUNDS,
            (true, true) => MAX_ROUNDS_WHOLE,
            // Each round would test the whole of a large mesh at states far from
            // embedded (crank: 5 s for 0.160 → 0.155 of the diagonal): the flow's
            // iterate stands.
            (true, false) => 0,
        };
        for _ in 0..max_rounds {
            deadline.check()?;
            // Proposals: every vertex still moving.
            let mut proposed: Vec<u32> = Vec::new();
            let mut next = w.clone();
            for i in 0..verts.len() {
                if w[i] > 0.0 && step[i] >= MIN_STEP {
                    let mut nw = w[i] * (1.0 - step[i]);
                    if nw < MIN_STEP * MIN_STEP {
                        nw = 0.0;
                    }
                    next[i] = nw;
                    proposed.push(i as u32);
                }
            }
            if proposed.is_empty() {
                break;
            }
            stats.rounds += 1;
            let mut candidate = accepted.clone();
            let mut is_proposed = vec![false; verts.len()];
            for &i in &proposed {
                is_proposed[i as usize] = true;
                let v = verts[i as usize] as usize;
                candidate[v] = at(v, next[i as usize]);
            }
            for attempt in 0.. {
                if !is_proposed.iter().any(|&p| p) {
                    break;
                }
                if attempt == TESTS_PER_ROUND {
                    for (i, p) in is_proposed.iter_mut().enumerate() {
                        if *p {
                            *p = false;
                            next[i] = w[i];
                            step[i] *= 0.5;
                        }
                    }
                    candidate.clone_from(&accepted);
                    break;
                }
                // Only the faces at proposed vertices differ from the accepted state.
                changed.clear();
                for (i, &p) in is_proposed.iter().enumerate() {
                    if p {
                        for f in self.adjacency.of(verts[i]) {
                            if !is_changed[f as usize] {
                                is_changed[f as usize] = true;
                                changed.push(f);
                            }
                        }
                    }
                }
                stats.tests += 1;
                let mut left = test.changed_pairs(
                    &candidate,
                    self.faces,
                    &changed,
                    &is_changed,
                    &swept,
                    deadline,
                )?;
                left.retain(|p| !self.allowed.contains(p));
                for &f in &changed {
                    is_changed[f as usize] = false;
                    if !self.degenerate0[f as usize]
                        && degenerate(&candidate, self.faces[f as usize])
                    {
                        left.push([f, f]);
                    }
                }
                if left.is_empty() {
                    break;
                }
                // Blame: the proposed vertices of the faces in conflict and their ring.
                let mut blamed: Vec<u32> = Vec::new();
                for p in &left {
                    for &f in p {
                        for v in self.faces[f as usize] {
                            let i = index[v as usize];
                            if i != u32::MAX && is_proposed[i as usize] {
                                blamed.push(v);
                            }
                        }
                    }
                }
                let mut around = blamed.clone();
                for &v in &blamed {
                    for f in self.adjacency.of(v) {
                        around.extend_from_slice(&self.faces[f as usize]);
                    }
                }
                let mut reverted = false;
                for v in around {
                    let i = index[v as usize];
                    if i != u32::MAX && is_proposed[i as usize] {
                        is_proposed[i as usize] = false;
                        next[i as usize] = w[i as usize];
                        step[i as usize] *= 0.5;
                        candidate[v as usize] = accepted[v as usize];
                        reverted = true;
                    }
                }
                if !reverted {
                    // A conflict with no proposed vertex cannot be (the accepted
                    // state has none): revert everything.
                    for (i, p) in is_proposed.iter_mut().enumerate() {
                        if *p {
                            *p = false;
                            next[i] = w[i];
                            step[i] *= 0.5;
                        }
                    }
                    candidate.clone_from(&accepted);
                }
            }
            accepted = candidate;
            w = next;
        }
        Ok(accepted)
    }
}

/// Whether `l`'s row `v` is finite.
fn row_finite(l: &SparseSym, v: u32) -> bool {
    let p = &l.pattern;
    l.values[p.row_ptr[v as usize]..p.row_ptr[v as usize + 1]]
        .iter()
        .all(|x| x.is_finite())
}

/// One local step: `(M − hL)_RR U_R = M_R U_R + h·L_RB U_B` for the `free` vertices
/// (`region` their mask) of the normalized `u`, solved by the Jacobi-preconditioned
/// conjugate gradient from `U_R` (sequential sums: the same for any thread count);
/// `false` when it is not finite.
fn local_step(
    l: &SparseSym,
    mass: &[f64],
    h: f64,
    free: &[u32],
    region: &[bool],
    u: &mut [[f64; 3]],
) -> bool {
    let p = &l.pattern;
    let m = free.len();
    let mut index = std::collections::HashMap::with_capacity(m);
    for (i, &v) in free.iter().enumerate() {
        index.insert(v, i);
    }
    // Rows: (local column, value of A) and the right-hand side.
    let mut rows: Vec<Vec<(usize, f64)>> = Vec::with_capacity(m);
    let mut b = vec![[0.0f64; 3]; m];
    let mut diag = vec![0.0f64; m];
    for (i, &v) in free.iter().enumerate() {
        let v = v as usize;
        let mut row = Vec::new();
        let mut rhs = u[v].map(|c| c * mass[v]);
        for k in p.row_ptr[v]..p.row_ptr[v + 1] {
            let j = p.cols[k] as usize;
            let lij = l.values[k];
            if j == v {
                let a = mass[v] - h * lij;
                diag[i] = a;
                row.push((i, a));
            } else if region[j] {
                row.push((index[&(j as u32)], -h * lij));
            } else {
                for c in 0..3 {
                    rhs[c] += h * lij * u[j][c];
                }
            }
        }
        rows.push(row);
        b[i] = rhs;
    }
    if diag.iter().any(|&d| !(d > 0.0 && d.is_finite())) {
        return false;
    }
    let mul = |x: &[[f64; 3]], y: &mut [[f64; 3]]| {
        for (i, row) in rows.iter().enumerate() {
            let mut s = [0.0; 3];
            for &(j, a) in row {
                for c in 0..3 {
                    s[c] += a * x[j][c];
                }
            }
            y[i] = s;
        }
    };
    let mut x: Vec<[f64; 3]> = free.iter().map(|&v| u[v as usize]).collect();
    let mut r = vec![[0.0; 3]; m];
    mul(&x, &mut r);
    for i in 0..m {
        for c in 0..3 {
            r[i][c] = b[i][c] - r[i][c];
        }
    }
    let norm_b: [f64; 3] =
        std::array::from_fn(|c| b.iter().map(|v| v[c] * v[c]).sum::<f64>().sqrt());
    let mut z: Vec<[f64; 3]> =
        r.iter().zip(&diag).map(|(r, &d)| r.map(|x| x / d)).collect();
    let mut dir = z.clone();
    let dot = |a: &[[f64; 3]], b: &[[f64; 3]], c: usize| -> f64 {
        a.iter().zip(b).map(|(x, y)| x[c] * y[c]).sum()
    };
    let mut rz: [f64; 3] = std::array::from_fn(|c| dot(&r, &z, c));
    let mut q = vec![[0.0; 3]; m];
    for _ in 0..CG_ITERS {
        let done = (0..3).all(|c| {
            dot(&r, &r, c).sqrt() <= CG_TOLERANCE * norm_b[c].max(f64::MIN_POSITIVE)
        });
        if done {
            break;
        }
        mul(&dir, &mut q);
        for c in 0..3 {
            let pq = dot(&dir, &q, c);
            if pq.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                continue;
            }
            let alpha = rz[c] / pq;
            for i in 0..m {
                x[i][c] += alpha * dir[i][c];
                r[i][c] -= alpha * q[i][c];
            }
        }
        for i in 0..m {
            for c in 0..3 {
                z[i][c] = r[i][c] / diag[i];
            }
        }
        for c in 0..3 {
            let new = dot(&r, &z, c);
            let beta = if rz[c] > 0.0 { new / rz[c] } else { 0.0 };
            rz[c] = new;
            for i in 0..m {
                dir[i][c] = z[i][c] + beta * dir[i][c];
            }
        }
    }
    if x.iter().any(|p| p.iter().any(|c| !c.is_finite())) {
        return false;
    }
    for (i, &v) in free.iter().enumerate() {
        u[v as usize] = x[i];
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flow::{cmcf, FlowOutcome, FlowParams, NoObserver};
    use crate::mesh::families;

    fn flow(m: &TriMesh, reinflate: bool, rounding: Rounding) -> FlowOutcome {
        let p = FlowParams { reinflate, rounding, ..FlowParams::default() };
        cmcf(m, &p, &Deadline::none(), &mut NoObserver).unwrap()
    }

    fn pairs(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Vec<[u32; 2]> {
        let m = TriMesh::new(positions.to_vec(), faces.to_vec());
        SelfIntersector::new(&m).all_pairs(&m, &Deadline::none()).unwrap()
    }

    /// The poked sphere (a finger pushed through the opposite side) comes back: free
    /// of intersections, most vertices exactly where the input has them, far closer
    /// to the input than the flow's iterate.
    #[test]
    fn a_poked_sphere_is_embedded_and_mostly_back_exactly() {
        let m = families::poked_sphere();
        assert!(!pairs(&m.positions, &m.faces).is_empty());
        let plain = flow(&m, false, Rounding::Exact);
        let out = flow(&m, true, Rounding::Exact);
        assert_eq!(out.embedded, Some(true));
        assert!(pairs(&out.positions, &out.faces).is_empty());
        let r = out.reinflation.as_ref().expect("re-inflated");
        assert_eq!(r.target, Target::Local);
        let back = out.positions.iter().zip(&m.positions).filter(|(a, b)| a == b).count();
        assert_eq!(back, r.returned);
        assert!(back * 10 >= m.positions.len() * 8, "{back} of {}", m.positions.len());
        // The flow's iterate has no vertex where the input has it.
        let flowed = plain.positions.iter().zip(&m.positions).filter(|(a, b)| a == b);
        assert_eq!(flowed.count(), 0);
        let diagonal = bbox_diagonal(&m.positions);
        assert_eq!(r.moved, largest_move(&m.positions, &out.positions, diagonal));
        // No face of non-zero area is crushed to zero.
        for t in &out.faces {
            assert!(!degenerate(&out.positions, *t));
        }
    }

    /// Every test runs on the coordinates as stored: in single precision, the result
    /// is representable, and embedded as such.
    #[test]
    fn single_precision_results_are_embedded_as_stored() {
        let mut m = families::poked_sphere();
        // Coordinates that single precision does not hold.
        for p in &mut m.positions {
            for c in p.iter_mut() {
                *c += 1e-9;
            }
        }
        let out = flow(&m, true, Rounding::Single);
        assert_eq!(out.embedded, Some(true));
        assert!(out.positions.iter().all(|p| p.iter().all(|&c| c == c as f32 as f64)));
        assert!(pairs(&out.positions, &out.faces).is_empty());
    }

    /// A thin spheroid whose top pole is dipped through the bottom: a shallow
    /// crossing of two nearly parallel sheets (a cup's lip, a scan's thin wall). The
    /// local flow moves the pole back by about the crossing's depth; the push moves
    /// both sheets, each by part of it, in any orientation.
    #[test]
    fn a_shallow_crossing_is_pushed_apart_by_less_than_its_depth() {
        // A rotation with no axis-aligned direction (unit quaternion (4, 1, 2, 3)/√30).
        let (w, a, b, c) = (4.0, 1.0, 2.0, 3.0);
        let q: f64 = w * w + a * a + b * b + c * c;
        let turn = [
            [w * w + a * a - b * b - c * c, 2.0 * (a * b - w * c), 2.0 * (a * c + w * b)],
            [2.0 * (a * b + w * c), w * w - a * a + b * b - c * c, 2.0 * (b * c - w * a)],
            [2.0 * (a * c - w * b), 2.0 * (b * c + w * a), w * w - a * a - b * b + c * c],
        ];
        for (squash, dip) in [(0.05, 1.5), (0.02, 1.3)] {
            let mut m = families::icosphere(3);
            for p in &mut m.positions {
                p[2] *= squash;
            }
            let top = (0..m.positions.len())
                .max_by(|&a, &b| m.positions[a][2].total_cmp(&m.positions[b][2]))
                .unwrap();
            m.positions[top][2] = -squash * dip;
            // The pole lies this far beyond the bottom sheet.
            let depth = squash * (dip - 1.0);
            let mut turned = m.clone();
            for p in &mut turned.positions {
                *p = std::array::from_fn(|i| (0..3).map(|j| turn[i][j] * p[j] / q).sum());
            }
            for m in [m, turned] {
                assert!(!pairs(&m.positions, &m.faces).is_empty());
                let out = flow(&m, true, Rounding::Exact);
                assert_eq!(out.embedded, Some(true));
                assert!(pairs(&out.positions, &out.faces).is_empty());
                let r = out.reinflation.as_ref().expect("re-inflated");
                assert_eq!(r.target, Target::Push, "{r:?}");
                let bound = 0.8 * depth / bbox_diagonal(&m.positions);
                assert!(r.moved <= bound, "{} > {bound}", r.moved);
                assert!(r.returned * 10 >= r.vertices * 9, "{r:?}");
            }
        }
    }

    #[test]
    fn same_result_for_any_thread_count() {
        let m = families::poked_sphere();
        let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let four = rayon::ThreadPoolBuilder::new().num_threads(4).build().unwrap();
        let a = one.install(|| flow(&m, true, Rounding::Exact));
        let b = four.install(|| flow(&m, true, Rounding::Exact));
        assert_eq!(a.positions, b.positions);
        assert_eq!(a.reinflation, b.reinflation);
    }

    /// When the flow stopped at pairs between components, those stay (the parts are
    /// not flowed into each other) and a part that intersects itself is repaired.
    #[test]
    fn pairs_between_components_stay_and_a_part_is_repaired() {
        let poked = families::poked_sphere();
        let m =
            families::translated_union(&poked, &families::icosphere(2), [1.5, 0.0, 0.0]);
        let all = pairs(&m.positions, &m.faces);
        let (components, _) = crate::flow::face_components(&m.faces);
        let between =
            |p: &[u32; 2]| components[p[0] as usize] != components[p[1] as usize];
        assert!(all.iter().any(between) && all.iter().any(|p| !between(p)));
        let frame = Frame::of(&m.positions, &m.faces).unwrap();
        let pattern = Arc::new(Pattern::new(m.positions.len(), &m.faces));
        let setup = Setup {
            mesh: &m,
            frame: &frame,
            pattern: &pattern,
            laplacian: Laplacian::Mollified,
            mass: Mass::Barycentric,
            time_step: 1e-3,
            rounding: Rounding::Exact,
            components: &components,
            embedded: None,
        };
        let (positions, r) = reinflate(&setup, &Deadline::none()).unwrap().unwrap();
        let left = pairs(&positions, &m.faces);
        assert!(!left.is_empty() && left.iter().all(between));
        assert_eq!(r.kept, left.len());
        // The other sphere is where it was.
        let first_of_other = poked.positions.len();
        assert_eq!(positions[first_of_other..], m.positions[first_of_other..]);
    }
}

//! Exact orientation predicates: the only place `robust` is called.
//!
//! Everything in `intersect` decides by the *signs* returned here, never by a float
//! compared against a tolerance. The exact arithmetic is Shewchuk's adaptive
//! expansion arithmetic (J. R. Shewchuk, "Adaptive Precision Floating-Point
//! Arithmetic and Fast Robust Geometric Predicates", DCG 18, 1997), as ported by the
//! georust `robust` crate (`robust` 1.2, `src/lib.rs`).
//!
//! # Sign conventions
//!
//! * [`orient3d`]`(a, b, c, d)` is the sign of `det[b−a; c−a; d−a] = (d−a)·((b−a)×(c−a))`:
//!   [`Orientation::Positive`] when `d` lies on the side of the plane `abc` into which
//!   the right-hand normal `(b−a)×(c−a)` points (i.e. `a, b, c` appear
//!   counter-clockwise seen from `d`). This is the *opposite* of `robust::orient3d`'s
//!   raw sign, which is positive when `d` is below.
//! * [`orient2d`]`(a, b, c)` is the sign of `(b−a)×(c−a)`: positive when `c` lies to the
//!   left of the directed line `a→b` (counter-clockwise), as `robust::orient2d`.
//! * [`project`] drops one coordinate and keeps the other two in cyclic order, so that
//!   [`orient2d_projected`]`(a, b, c, axis)` has the sign of component `axis` of
//!   `(b−a)×(c−a)`.
//!
//! # Exactness range
//!
//! Shewchuk's arithmetic is exact as long as no intermediate product overflows or
//! loses bits to underflow. With `M` the largest `|coordinate|` among the points of one
//! call (for [`orient3d`]), every intermediate is a polynomial of degree ≤ 3 in the
//! coordinate differences, so it is exact when `M ≤ 2^300` and every coordinate is an
//! integer multiple of `2^-358` (all intermediates are then multiples of `2^-1074`, the
//! subnormal spacing, and below `2^1000`). To cover the whole `f64` range, the public
//! functions here (and the triangle tests in `intersect::tri_tri`, once per pair)
//! first rescale their points by a power of two — exact, and sign-preserving — when `M`
//! lies outside [`SAFE_MIN`]`..=`[`SAFE_MAX`], so that `M` lands in `[2^299, 2^300)`.
//! The guarantee is therefore: **the sign is exact when every non-zero coordinate `c`
//! satisfies `|c| ≥ 2^-306` (≈ 7.6e-93) if `2^-200 ≤ M ≤ 2^300`, or `|c| ≥ 2^-605·M`
//! otherwise** — in particular for any mesh whose coordinates are uniformly scaled into
//! `1e-300 … 1e300`. Only pairs mixing coordinates more than ~600 binades apart fall
//! outside it (their signs may then be wrong). NaN and infinite inputs are not
//! supported (the mesh readers are expected to reject them); they give unspecified
//! signs, never a panic.
//!
//! # Floating-point filter
//!
//! [`PlaneSide`] caches the normal of a plane `abc` so that several points can be
//! classified against it with one 3-component dot product and its permanent, plus the
//! error bound `O3DERRBOUND_A · permanent` of Shewchuk's `orient3d` stage A (the same
//! expression tree with the matrix columns relabelled, so the same bound holds). It
//! only returns a sign when `|det|` strictly exceeds that bound; otherwise it calls
//! the exact [`robust::orient3d`] (which runs its own stage A, then the adaptive stages
//! B–D). Shewchuk's bound assumes relative rounding errors, i.e. no lossy underflow;
//! under the exactness condition above every intermediate is a multiple of `2^-1074`,
//! so results in the subnormal range are exact and the bound holds there too.
//!
//! The signs of the exact calls are memoized per thread, keyed by the four points'
//! bits (see [`forget_memo`]): the undecided calls are mostly exactly coplanar points,
//! asked again by every candidate pair of a flat region.

use robust::{Coord, Coord3D};

/// Smallest `max |coordinate|` that needs no rescaling (`2^-200`).
pub const SAFE_MIN: f64 = 6.223015277861142e-61;
/// Largest `max |coordinate|` that needs no rescaling (`2^300`).
pub const SAFE_MAX: f64 = 2.037035976334486e90;

/// Machine epsilon of Shewchuk's papers: half an ulp of 1, `2^-53`.
const EPSILON: f64 = 1.1102230246251565e-16;
/// Shewchuk's stage-A error bound coefficient for `orient3d`, `(7 + 56ε)ε`.
const O3D_ERRBOUND_A: f64 = (7.0 + 56.0 * EPSILON) * EPSILON;

/// The sign of an orientation determinant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Orientation {
    /// Strictly negative determinant.
    Negative,
    /// Exactly zero determinant (degenerate: coplanar / collinear).
    Zero,
    /// Strictly positive determinant.
    Positive,
}

impl Orientation {
    /// The sign of `x` (`0.0` and `-0.0` give [`Orientation::Zero`]).
    #[inline]
    pub fn of(x: f64) -> Orientation {
        if x > 0.0 {
            Orientation::Positive
        } else if x < 0.0 {
            Orientation::Negative
        } else {
            Orientation::Zero
        }
    }

    /// `-1`, `0` or `1`.
    #[inline]
    pub fn as_i8(self) -> i8 {
        match self {
            Orientation::Negative => -1,
            Orientation::Zero => 0,
            Orientation::Positive => 1,
        }
    }

    /// The opposite sign (`Zero` stays `Zero`).
    #[inline]
    pub fn reversed(self) -> Orientation {
        match self {
            Orientation::Negative => Orientation::Positive,
            Orientation::Zero => Orientation::Zero,
            Orientation::Positive => Orientation::Negative,
        }
    }
}

/// A coordinate axis; as a projection, the axis that is dropped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Axis {
    /// Drop `x`, keep `(y, z)`.
    X = 0,
    /// Drop `y`, keep `(z, x)`.
    Y = 1,
    /// Drop `z`, keep `(x, y)`.
    Z = 2,
}

impl Axis {
    /// All three axes, in the order `X, Y, Z`.
    pub const ALL: [Axis; 3] = [Axis::X, Axis::Y, Axis::Z];
}

/// Projects `p` onto the coordinate plane perpendicular to `drop`, keeping the two
/// remaining coordinates in cyclic order (`X → (y, z)`, `Y → (z, x)`, `Z → (x, y)`), so
/// that 2-D counter-clockwise means "counter-clockwise seen from `+drop`".
#[inline]
pub fn project(p: &[f64; 3], drop: Axis) -> [f64; 2] {
    match drop {
        Axis::X => [p[1], p[2]],
        Axis::Y => [p[2], p[0]],
        Axis::Z => [p[0], p[1]],
    }
}

/// Exact sign of `(b−a)×(c−a)` for 2-D points: [`Orientation::Positive`] when `c` is
/// left of the directed line `a→b` (`a, b, c` counter-clockwise), `Zero` when collinear.
///
/// Exact under the range conditions of the module docs (with `M` over these 6
/// coordinates); rescales by a power of two outside `SAFE_MIN..=SAFE_MAX`.
#[inline]
pub fn orient2d(a: &[f64; 2], b: &[f64; 2], c: &[f64; 2]) -> Orientation {
    let m = a[0].abs().max(a[1].abs()).max(b[0].abs()).max(b[1].abs());
    let m = m.max(c[0].abs()).max(c[1].abs());
    if in_safe_range(m) {
        orient2d_raw(a, b, c)
    } else {
        let s = rescale_factor(m);
        let sc = |p: &[f64; 2]| scale2(p, s);
        orient2d_raw(&sc(a), &sc(b), &sc(c))
    }
}

/// [`orient2d`] of the projections of `a, b, c` along `drop`: the exact sign of
/// component `drop` of `(b−a)×(c−a)`.
#[inline]
pub fn orient2d_projected(
    a: &[f64; 3],
    b: &[f64; 3],
    c: &[f64; 3],
    drop: Axis,
) -> Orientation {
    orient2d(&project(a, drop), &project(b, drop), &project(c, drop))
}

/// The exact signs of the three components of `(b−a)×(c−a)` — the orientations of the
/// triangle's projections along [`Axis::X`], [`Axis::Y`], [`Axis::Z`] — with one range
/// check for all three (`M` over the nine coordinates, as for [`orient3d`]).
#[inline]
pub fn projected_orientations(
    a: &[f64; 3],
    b: &[f64; 3],
    c: &[f64; 3],
) -> [Orientation; 3] {
    if needs_rescale(&[a, b, c]) {
        let [a, b, c] = rescaled([a, b, c]);
        return projected_orientations_in_range(&a, &b, &c);
    }
    projected_orientations_in_range(a, b, c)
}

/// [`projected_orientations`] for points that need no rescaling: `robust::orient2d`'s
/// own first stage (the differences taken about `c`, Ozaki et al.'s bound
/// `θ·|detleft + detright|`) on the three projections at once, the two products of each
/// shared between axes; only a projection that this filter cannot decide goes to the
/// exact [`robust::orient2d`].
#[inline]
fn projected_orientations_in_range(
    a: &[f64; 3],
    b: &[f64; 3],
    c: &[f64; 3],
) -> [Orientation; 3] {
    // θ of `robust` 1.2's `orient2d` (Ozaki, Bünger, Ogita, Oishi, Rump, "Simple floating-
    // point filters for the two-dimensional orientation problem", BIT 56, 2016).
    const THETA: f64 = 3.3306690621773722e-16;
    let u = [a[0] - c[0], a[1] - c[1], a[2] - c[2]];
    let w = [b[0] - c[0], b[1] - c[1], b[2] - c[2]];
    // The projection along `axis` keeps coordinates `(i, j)`, cyclic after `axis`.
    #[inline(always)]
    fn one(u: &[f64; 3], w: &[f64; 3], i: usize, j: usize) -> Option<Orientation> {
        let (left, right) = (u[i] * w[j], u[j] * w[i]);
        let det = left - right;
        let bound = THETA * (left + right).abs();
        if det > bound {
            Some(Orientation::Positive)
        } else if -det > bound {
            Some(Orientation::Negative)
        } else {
            None
        }
    }
    let exact =
        |axis| orient2d_raw(&project(a, axis), &project(b, axis), &project(c, axis));
    [
        one(&u, &w, 1, 2).unwrap_or_else(|| exact(Axis::X)),
        one(&u, &w, 2, 0).unwrap_or_else(|| exact(Axis::Y)),
        one(&u, &w, 0, 1).unwrap_or_else(|| exact(Axis::Z)),
    ]
}

/// Whether the triangle `a b c` has exactly zero area (its corners are collinear or
/// coincide), decided exactly: a 3-D triangle has zero area iff its projections onto
/// the three coordinate planes all do (each projection's orientation is one component
/// of the normal `(b−a)×(c−a)`).
pub fn is_degenerate_triangle(a: &[f64; 3], b: &[f64; 3], c: &[f64; 3]) -> bool {
    Axis::ALL.iter().all(|&axis| orient2d_projected(a, b, c, axis) == Orientation::Zero)
}

/// Exact sign of `det[b−a; c−a; d−a]`: [`Orientation::Positive`] when `d` lies on the
/// side of plane `abc` that `(b−a)×(c−a)` points to, `Zero` when the four points are
/// coplanar (including when `a, b, c` are collinear).
///
/// Exact under the range conditions of the module docs; rescales by a power of two
/// when the largest coordinate is outside `SAFE_MIN..=SAFE_MAX`.
pub fn orient3d(a: &[f64; 3], b: &[f64; 3], c: &[f64; 3], d: &[f64; 3]) -> Orientation {
    let mut pts = [*a, *b, *c, *d];
    normalize_scale(&mut pts);
    let [a, b, c, d] = pts;
    PlaneSide::new(&a, &b, &c).side(&d)
}

/// [`orient3d`] of four mesh vertices (indices `ids`) under a symbolic perturbation
/// (Edelsbrunner and Mücke's Simulation of Simplicity, 1990): vertex `i` moves by
/// `ε_{i,z} e_z + ε_{i,y} e_y + ε_{i,x} e_x`, infinitesimals ordered first by axis
/// (`z`, `y`, `x`), then by vertex index, each dominating all later ones and every
/// product. One perturbation for the whole mesh, so every sign is that of one generic
/// nearby mesh: where the exact determinant is zero, the sign is that of its first
/// non-zero derivative in that order, `±` a component of the normal of the triangle of
/// the other three points — an exact projected [`orient2d`]. `Zero` only when two of
/// `ids` are equal (the same vertex moves with itself) or the four points are
/// collinear.
pub fn orient3d_perturbed(p: [&[f64; 3]; 4], ids: [u32; 4]) -> Orientation {
    let [a, b, c, d] = p;
    let exact = orient3d(a, b, c, d);
    if exact != Orientation::Zero {
        return exact;
    }
    for i in 0..4 {
        for j in i + 1..4 {
            if ids[i] == ids[j] {
                return Orientation::Zero;
            }
        }
    }
    let mut order = [0usize, 1, 2, 3];
    order.sort_by_key(|&i| ids[i]);
    for axis in [Axis::Z, Axis::Y, Axis::X] {
        for &i in &order {
            // det = (d−a)·((b−a)×(c−a)) is alternating in its four points: moving `d`
            // along `e_axis` changes it by component `axis` of (b−a)×(c−a); moving
            // another point, by minus that of the triangle with `d` in its place.
            let t = match i {
                3 => orient2d_projected(a, b, c, axis),
                0 => orient2d_projected(d, b, c, axis).reversed(),
                1 => orient2d_projected(a, d, c, axis).reversed(),
                _ => orient2d_projected(a, b, d, axis).reversed(),
            };
            if t != Orientation::Zero {
                return t;
            }
        }
    }
    Orientation::Zero
}

/// `orient3d` for points already known to be in the safe range (see
/// [`normalize_scale`]): Shewchuk's stage-A filter, then the exact adaptive path.
#[inline]
pub(crate) fn orient3d_in_range(
    a: &[f64; 3],
    b: &[f64; 3],
    c: &[f64; 3],
    d: &[f64; 3],
) -> Orientation {
    PlaneSide::new(a, b, c).side(d)
}

#[inline]
fn orient2d_raw(a: &[f64; 2], b: &[f64; 2], c: &[f64; 2]) -> Orientation {
    let c2 = |p: &[f64; 2]| Coord { x: p[0], y: p[1] };
    Orientation::of(robust::orient2d(c2(a), c2(b), c2(c)))
}

/// The exact sign of `det[b−a; c−a; d−a]` by `robust` (whose raw sign is the opposite),
/// through the calling thread's [`Memo`].
#[cold]
#[inline(never)]
fn orient3d_exact(a: &[f64; 3], b: &[f64; 3], c: &[f64; 3], d: &[f64; 3]) -> Orientation {
    let (key, odd) = memo_key([a, b, c, d]);
    let slot = memo_slot(&key);
    let epoch = MEMO_EPOCH.load(std::sync::atomic::Ordering::Relaxed);
    let hit = MEMO.with(|m| {
        let m = m.borrow();
        let e = &m[slot];
        (e.epoch == epoch && e.sign != MEMO_EMPTY && e.key == key).then_some(e.sign)
    });
    let sign = match hit {
        Some(s) => s,
        None => {
            let [a, b, c, d] = key.map(|p| Coord3D {
                x: f64::from_bits(p[0]),
                y: f64::from_bits(p[1]),
                z: f64::from_bits(p[2]),
            });
            let s = Orientation::of(robust::orient3d(a, b, c, d)).reversed().as_i8();
            MEMO.with(|m| m.borrow_mut()[slot] = MemoEntry { key, epoch, sign: s });
            s
        }
    };
    let sign = if odd { -sign } else { sign };
    match sign {
        1 => Orientation::Positive,
        -1 => Orientation::Negative,
        _ => Orientation::Zero,
    }
}

/// The number of entries of a [`Memo`].
const MEMO_SLOTS: usize = 512;
/// The `sign` of an empty [`MemoEntry`].
const MEMO_EMPTY: i8 = i8::MIN;

/// One memoized sign: the four points' bits (sorted by [`memo_key`]) and the sign
/// of their orientation in that order, −1, 0 or 1.
#[derive(Clone, Copy)]
struct MemoEntry {
    key: [[u64; 3]; 4],
    /// The [`MEMO_EPOCH`] the entry was made in; older entries count as empty.
    epoch: u32,
    sign: i8,
}

/// Incremented by [`forget_memo`].
static MEMO_EPOCH: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);

/// Empties every thread's memo of exact `orient3d` signs (entries made before this
/// call are no longer returned). Signs never depend on the memo; only the time does.
pub fn forget_memo() {
    MEMO_EPOCH.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
}

/// A thread's memo of exact `orient3d` signs.
///
/// Most calls that the stage-A filter cannot decide are exactly coplanar points, and
/// the same four points come back in many candidate pairs (the vertices of a flat
/// region against the planes of its faces): on thingi10k_37863 (96 faces) 699 exact
/// calls are 159 different sets of four points, and each costs `robust`'s stages B–D
/// (the coordinate differences of CAD parts are rarely exact). The memo is
/// direct-mapped, keyed by the four points' bits in a canonical order, so an entry is
/// returned only for exactly the same points: the sign is the one `robust` computed
/// for them. Entries live until [`forget_memo`] (which each new intersection test
/// calls), so that a test's time is its own and not that of an earlier test of the
/// same mesh.
type Memo = [MemoEntry; MEMO_SLOTS];

thread_local! {
    static MEMO: std::cell::RefCell<Box<Memo>> = std::cell::RefCell::new(Box::new(
        [MemoEntry { key: [[0; 3]; 4], epoch: 0, sign: MEMO_EMPTY }; MEMO_SLOTS],
    ));
}

/// The four points' bits sorted (lexicographically), and whether sorting them was an
/// odd permutation — the determinant is alternating in its four points, so the sign
/// of the original order is that of the sorted one, negated when `odd`.
#[inline]
fn memo_key(p: [&[f64; 3]; 4]) -> ([[u64; 3]; 4], bool) {
    let mut k = p.map(|q| q.map(f64::to_bits));
    let mut odd = false;
    // Insertion sort of four: each swap of neighbours flips the parity.
    for i in 1..4 {
        let mut j = i;
        while j > 0 && k[j - 1] > k[j] {
            k.swap(j - 1, j);
            odd = !odd;
            j -= 1;
        }
    }
    (k, odd)
}

/// The memo slot of a key (FxHash-style multiply-rotate over the twelve words).
#[inline]
fn memo_slot(key: &[[u64; 3]; 4]) -> usize {
    let mut h = 0u64;
    for w in key.iter().flatten() {
        h = (h.rotate_left(5) ^ w).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    (h >> 32) as usize % MEMO_SLOTS
}

/// The plane through `a, b, c` prepared for repeated exact [`orient3d`] queries
/// `side(d) = orient3d(a, b, c, d)`.
///
/// Stores `u = b−a`, `v = c−a`, the normal `n = u×v` and the per-component
/// "permanent" `|u_y v_z| + |u_z v_y|, …`. For `w = d−a`, `det = w·n` is Shewchuk's
/// `orient3d` expression tree with the rows relabelled `(ad, bd, cd) → (w, u, v)`
/// (each term is a rounded difference times a rounded 2×2 determinant, summed left to
/// right), so his stage-A bound `|det − exact| ≤ (7+56ε)ε · Σ|w_k|·perm_k` applies; a
/// sign is returned only when `|det|` exceeds it, else the exact path decides.
/// Valid for points in the safe range of the module docs.
#[derive(Clone, Copy, Debug)]
pub struct PlaneSide<'p> {
    a: &'p [f64; 3],
    b: &'p [f64; 3],
    c: &'p [f64; 3],
    n: [f64; 3],
    perm: [f64; 3],
}

impl<'p> PlaneSide<'p> {
    /// Prepares plane `abc` (points in the safe range; see [`normalize_scale`]).
    #[inline]
    pub fn new(a: &'p [f64; 3], b: &'p [f64; 3], c: &'p [f64; 3]) -> PlaneSide<'p> {
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let (p0, q0) = (u[1] * v[2], u[2] * v[1]);
        let (p1, q1) = (u[2] * v[0], u[0] * v[2]);
        let (p2, q2) = (u[0] * v[1], u[1] * v[0]);
        PlaneSide {
            a,
            b,
            c,
            n: [p0 - q0, p1 - q1, p2 - q2],
            perm: [p0.abs() + q0.abs(), p1.abs() + q1.abs(), p2.abs() + q2.abs()],
        }
    }

    /// `orient3d(a, b, c, d)`: the side of the plane `d` lies on (positive towards
    /// `(b−a)×(c−a)`), exact.
    #[inline]
    pub fn side(&self, d: &[f64; 3]) -> Orientation {
        let w = [d[0] - self.a[0], d[1] - self.a[1], d[2] - self.a[2]];
        let det = w[0] * self.n[0] + w[1] * self.n[1] + w[2] * self.n[2];
        let permanent = w[0].abs() * self.perm[0]
            + w[1].abs() * self.perm[1]
            + w[2].abs() * self.perm[2];
        let bound = O3D_ERRBOUND_A * permanent;
        if det > bound {
            Orientation::Positive
        } else if -det > bound {
            Orientation::Negative
        } else {
            orient3d_exact(self.a, self.b, self.c, d)
        }
    }
}

#[inline]
fn in_safe_range(m: f64) -> bool {
    (SAFE_MIN..=SAFE_MAX).contains(&m)
}

/// The largest `|coordinate|` of `points` (NaN propagates as a value above infinity).
#[inline]
pub fn max_abs(points: &[[f64; 3]]) -> f64 {
    f64::from_bits(max_abs_bits(points.iter()))
}

/// `max |coordinate|` as raw bits: for non-negative floats the bit patterns order like
/// the values, and integer `max` is branch-free and vectorizes (unlike `f64::max`,
/// which must handle NaN).
#[inline]
fn max_abs_bits<'a>(points: impl IntoIterator<Item = &'a [f64; 3]>) -> u64 {
    const ABS: u64 = !(1u64 << 63);
    let mut m = 0u64;
    for p in points {
        m = m
            .max(p[0].to_bits() & ABS)
            .max(p[1].to_bits() & ABS)
            .max(p[2].to_bits() & ABS);
    }
    m
}

/// Rescales `points` in place by one power of two so that their largest `|coordinate|`
/// lies in the safe range (`[2^299, 2^300)` after rescaling), unless it already does or
/// all coordinates are zero (or some is not finite). Returns whether it rescaled.
/// Orientation signs and intersection results are unchanged (scaling by `2^k` is exact
/// under the module's range conditions).
#[inline]
pub fn normalize_scale(points: &mut [[f64; 3]]) -> bool {
    let m = max_abs_bits(points.iter());
    if (SAFE_MIN.to_bits()..=SAFE_MAX.to_bits()).contains(&m)
        || m == 0
        || m >= f64::INFINITY.to_bits()
    {
        return false;
    }
    rescale(points, f64::from_bits(m));
    true
}

/// Whether the points need [`rescaled`] before exact predicates (their largest
/// `|coordinate|` is outside `SAFE_MIN..=SAFE_MAX`, and they are finite and not all 0).
#[inline]
pub fn needs_rescale(points: &[&[f64; 3]]) -> bool {
    let m = max_abs_bits(points.iter().copied());
    !((SAFE_MIN.to_bits()..=SAFE_MAX.to_bits()).contains(&m)
        || m == 0
        || m >= f64::INFINITY.to_bits())
}

/// Copies of `points`, rescaled as by [`normalize_scale`].
#[cold]
#[inline(never)]
pub fn rescaled<const N: usize>(points: [&[f64; 3]; N]) -> [[f64; 3]; N] {
    let mut q = points.map(|p| *p);
    normalize_scale(&mut q);
    q
}

#[cold]
#[inline(never)]
fn rescale(points: &mut [[f64; 3]], m: f64) {
    let s = rescale_factor(m);
    for p in points.iter_mut() {
        *p = scale3(p, s);
    }
}

/// A power-of-two scale `(2^k1, 2^k2)` applied as two multiplications (so each factor
/// is representable) that brings `m` into `[2^299, 2^300)`.
#[cold]
fn rescale_factor(m: f64) -> (f64, f64) {
    power_of_two_factors(m, 299)
}

/// A power-of-two scale `(2^k1, 2^k2)`, to be applied as two multiplications (each
/// factor representable: the whole scale may not be), that brings the positive,
/// finite `m` into `[2^to, 2^(to+1))`; for `|to| ≤ 300`, the reciprocals of the two
/// factors are doubles too (the scale back).
pub fn power_of_two_factors(m: f64, to: i32) -> (f64, f64) {
    // exponent of m, computed exactly from the bits (subnormals first scaled up by 2^64)
    let (m2, pre) = if m < f64::MIN_POSITIVE { (m * 2f64.powi(64), 64) } else { (m, 0) };
    let e = ((m2.to_bits() >> 52) & 0x7ff) as i32 - 1023 - pre;
    let k = to - e;
    let k1 = k / 2;
    let k2 = k - k1;
    (2f64.powi(k1), 2f64.powi(k2))
}

#[inline]
fn scale3(p: &[f64; 3], s: (f64, f64)) -> [f64; 3] {
    [p[0] * s.0 * s.1, p[1] * s.0 * s.1, p[2] * s.0 * s.1]
}

#[inline]
fn scale2(p: &[f64; 2], s: (f64, f64)) -> [f64; 2] {
    [p[0] * s.0 * s.1, p[1] * s.0 * s.1]
}

#[cfg(test)]
mod tests {

    #[test]
    fn perturbed_orientation_resolves_coplanar_points_consistently() {
        let (a, b, c) = ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        let d = [0.3, 0.3, 0.0];
        // Vertex 0 (`a`) moves first, along +z: det = −0.4 ε, so negative.
        assert_eq!(
            orient3d_perturbed([&a, &b, &c, &d], [0, 1, 2, 3]),
            Orientation::Negative
        );
        // `d` first: it moves along +z, above the plane abc (normal +z).
        assert_eq!(
            orient3d_perturbed([&a, &b, &c, &d], [1, 2, 3, 0]),
            Orientation::Positive
        );
        // Swapping two points flips the sign, as the determinant does.
        assert_eq!(
            orient3d_perturbed([&b, &a, &c, &d], [1, 0, 2, 3]),
            Orientation::Positive
        );
        // A generic configuration keeps its exact sign; a repeated vertex stays zero.
        let e = [0.3, 0.3, 1.0];
        assert_eq!(
            orient3d_perturbed([&a, &b, &c, &e], [0, 1, 2, 3]),
            Orientation::Positive
        );
        assert_eq!(orient3d_perturbed([&a, &b, &c, &a], [0, 1, 2, 0]), Orientation::Zero);
        // A vertical plane (normal ⊥ z): the z moves slide in the plane and the y moves
        // decide.
        let (p, q, r, s) =
            ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.4, 0.0, 0.4]);
        assert_ne!(orient3d_perturbed([&p, &q, &r, &s], [0, 1, 2, 3]), Orientation::Zero);
    }
    use super::*;

    /// Marsaglia's xorshift64 from `seed` (non-zero): the tests' reproducible draws.
    fn xorshift(mut s: u64) -> impl FnMut() -> u64 {
        move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        }
    }

    #[test]
    fn projected_orientations_agree_with_orient2d_per_axis() {
        let mut next = xorshift(0x2545f4914f6cdd1d);
        for i in 0..20000 {
            // Small integers (many exact zeros), near-collinear floats, huge and tiny.
            let scale = [1.0, 1e-3, 1e300, 1e-300, 3.0f64.powi(40)][i % 5];
            let mut p = [[0.0; 3]; 3];
            for q in p.iter_mut() {
                for x in q.iter_mut() {
                    *x = ((next() % 9) as f64 - 4.0) * scale;
                }
            }
            if i % 3 == 0 {
                // `c` on the segment `ab` up to rounding.
                let t = (next() % 1000) as f64 / 997.0;
                p[2] = std::array::from_fn(|k| p[0][k] + t * (p[1][k] - p[0][k]));
            }
            let got = projected_orientations(&p[0], &p[1], &p[2]);
            let want = Axis::ALL.map(|a| orient2d_projected(&p[0], &p[1], &p[2], a));
            assert_eq!(got, want, "{p:?}");
        }
    }

    #[test]
    fn sign_conventions() {
        let o = [0.0, 0.0, 0.0];
        let x = [1.0, 0.0, 0.0];
        let y = [0.0, 1.0, 0.0];
        let z = [0.0, 0.0, 1.0];
        assert_eq!(orient3d(&o, &x, &y, &z), Orientation::Positive);
        assert_eq!(orient3d(&o, &y, &x, &z), Orientation::Negative);
        assert_eq!(orient3d(&o, &x, &y, &[5.0, 7.0, 0.0]), Orientation::Zero);
        assert_eq!(
            orient2d(&[0.0, 0.0], &[1.0, 0.0], &[0.0, 1.0]),
            Orientation::Positive
        );
        for axis in Axis::ALL {
            let k = axis as usize;
            let mut e = [0.0; 3];
            e[(k + 1) % 3] = 1.0;
            let mut f = [0.0; 3];
            f[(k + 2) % 3] = 1.0;
            assert_eq!(orient2d_projected(&o, &e, &f, axis), Orientation::Positive);
        }
    }

    #[test]
    fn safe_range_constants_are_powers_of_two() {
        assert_eq!(SAFE_MIN, 2f64.powi(-200));
        assert_eq!(SAFE_MAX, 2f64.powi(300));
    }

    #[test]
    fn extreme_scales_are_exact() {
        // d displaced from the plane z = 0 by one ulp-sized step, at several scales
        for k in [-1000, -700, -300, 0, 300, 700, 960] {
            let s = 2f64.powi(k);
            let a = [0.0, 0.0, 0.0];
            let b = [s, 0.0, 0.0];
            let c = [0.0, s, 0.0];
            let d = [s * 0.5, s * 0.25, s * 2f64.powi(-52)];
            assert_eq!(orient3d(&a, &b, &c, &d), Orientation::Positive, "k = {k}");
            let d0 = [s * 0.5, s * 0.25, 0.0];
            assert_eq!(orient3d(&a, &b, &c, &d0), Orientation::Zero, "k = {k}");
        }
    }

    #[test]
    fn memoized_signs_are_robusts_for_every_order() {
        // Quadruples with the fourth point on the plane of the others (dyadic
        // weights: exactly coplanar), nudged off it by an ulp, with a coordinate of
        // 3e-15 beside ones up to 125 (inexact differences, as in CAD exports) or
        // with a repeated point; more of them than the memo has slots, each asked in
        // all 24 orders twice: first asks miss the memo, later ones hit it or find an
        // entry another quadruple overwrote.
        let mut next = xorshift(0x9e3779b97f4a7c15);
        let mut quads = Vec::new();
        for i in 0..2 * MEMO_SLOTS {
            let mut p = [[0.0; 3]; 4];
            for q in p.iter_mut().take(3) {
                for x in q.iter_mut() {
                    *x = ((next() % 2001) as f64 - 1000.0) / 8.0;
                }
            }
            // The fourth point on the plane (dyadic weights) with a tiny z or nudged.
            let (u, v) = ((next() % 9) as f64 / 8.0, (next() % 9) as f64 / 8.0);
            p[3] = std::array::from_fn(|k| {
                p[0][k] + u * (p[1][k] - p[0][k]) + v * (p[2][k] - p[0][k])
            });
            match i % 4 {
                0 => p[3][2] = p[3][2].next_up(),
                1 => p[0][2] = 3e-15,
                2 => p[3] = p[1],
                _ => {}
            }
            quads.push(p);
        }
        let orders: Vec<[usize; 4]> = (0..4)
            .flat_map(|a| {
                (0..4).flat_map(move |b| {
                    (0..4).flat_map(move |c| (0..4).map(move |d| [a, b, c, d]))
                })
            })
            .filter(|o| (0..4).all(|k| o.contains(&k)))
            .collect();
        assert_eq!(orders.len(), 24);
        for round in 0..2 {
            if round == 1 {
                forget_memo();
            }
            for _ in 0..2 {
                for p in &quads {
                    for o in &orders {
                        let [a, b, c, d] = o.map(|k| &p[k]);
                        assert_eq!(
                            orient3d_exact(a, b, c, d),
                            robust_sign(a, b, c, d),
                            "{p:?} {o:?}"
                        );
                    }
                }
            }
        }
    }

    fn robust_sign(
        a: &[f64; 3],
        b: &[f64; 3],
        c: &[f64; 3],
        d: &[f64; 3],
    ) -> Orientation {
        let c3 = |p: &[f64; 3]| Coord3D { x: p[0], y: p[1], z: p[2] };
        Orientation::of(robust::orient3d(c3(a), c3(b), c3(c), c3(d))).reversed()
    }

    use proptest::prelude::*;

    proptest! {
        /// The cached-plane filter never disagrees with robust's exact sign, also for
        /// points nudged by a few ulps off an exactly coplanar configuration.
        #[test]
        fn filter_agrees_with_exact(
            a in [-1.0..1.0f64, -1.0..1.0, -1.0..1.0],
            b in [-1.0..1.0f64, -1.0..1.0, -1.0..1.0],
            c in [-1.0..1.0f64, -1.0..1.0, -1.0..1.0],
            t in (-3i32..=3, -3i32..=3),
            nudge in (0..3usize, -3i32..=3),
        ) {
            // d = a + s(b−a) + r(c−a) with dyadic s, r: close to the plane, often on it
            let (s, r) = (f64::from(t.0) / 4.0, f64::from(t.1) / 4.0);
            let mut d = [0.0; 3];
            for k in 0..3 {
                d[k] = a[k] + s * (b[k] - a[k]) + r * (c[k] - a[k]);
            }
            for _ in 0..nudge.1.unsigned_abs() {
                let x = &mut d[nudge.0];
                *x = if nudge.1 > 0 { x.next_up() } else { x.next_down() };
            }
            let got = PlaneSide::new(&a, &b, &c).side(&d);
            prop_assert_eq!(got, robust_sign(&a, &b, &c, &d));
            prop_assert_eq!(orient3d(&a, &b, &c, &d), got);
            // orientation is antisymmetric in the plane's corners and cyclic
            prop_assert_eq!(orient3d(&b, &a, &c, &d), got.reversed());
            prop_assert_eq!(orient3d(&b, &c, &a, &d), got);
        }
    }
}

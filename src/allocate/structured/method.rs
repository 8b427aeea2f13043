//! The structured interior-point method on a block program.
//!
//! The program is `program.rs`'s: minimise `½ xᵀ P x + qᵀ x` subject to
//! `A_E x = e` (the few coupling equalities) and `b − A_K x ∈ K`, where
//! `x = (y ; x_1 ; … ; x_B)` and each block's rows touch only the globals
//! `y` and its own locals `x_k`. Mehrotra's predictor-corrector with
//! Nesterov–Todd scaling (Vandenberghe 2010, §4 and §7), from the
//! infeasible start of CVXOPT's `coneqp` or a warm start.
//!
//! Each Newton system
//!
//! ```text
//! P Δx + A_Kᵀ Δz + A_Eᵀ Δζ = a_x,   A_E Δx = a_e,   A_K Δx − W² Δz = a_z
//! ```
//!
//! is reduced by eliminating `Δz = W⁻¹ (G Δx − W⁻¹ a_z)` (`G = W⁻¹ A_K`),
//! then each block's locals through its own `H_kk = P_k + G_kkᵀ G_kk`
//! (Boyd and Wegbreit, *Fast computation of optimal contact forces*, IEEE
//! T-RO 23(6), 2007, do the same for the force-optimisation problem): what
//! remains is the coupling system in `(Δy, Δζ)`, at most
//! [`MAX_COUPLING`]² (6×6 on the general path, 7×7 with `min_max_normal`'s
//! bound; at most 7×7 on the screw path), factored by nalgebra's fixed-size Cholesky. So an iteration costs
//! time linear in the number of blocks, with no allocation: every vector
//! lives in one workspace sized once per solve (its storage kept between
//! solves on a thread, `pool.rs`), row vectors in the four-lane chunks of
//! `cones.rs`. A program of globals only (no equalities and no locals: the
//! screw path's, the wrench space's) has nothing to eliminate: `S = P +
//! GᵀG` is the whole system, and the kernels walk each chunk's columns
//! directly. The method steps in the scaled space
//! (`W⁻¹ s = W z = λ`), where the predictor needs no unscaled direction at
//! all; the corrector's `Δs` comes from the primal rows (`Δs = −r_p − A_K
//! Δx`), so they stay exact, and once the iterates near the optimum (or
//! the residuals are small) its solve is refined against the unreduced
//! system, whose accuracy the reduction loses as `W` grows
//! ill-conditioned.
//!
//! Convergence is judged from the original data, not the method's own
//! bookkeeping: each primal row against `1 + |b_k|`, each component of the
//! dual residual against `1 + |q_j|`, below [`FEAS_TOL`]; both `sᵀz` and
//! the true gap (primal objective minus dual objective, `−½ xᵀPx − bᵀz −
//! eᵀζ`) below [`GAP_TOL`] of the objective, constant term included. When
//! the iterates run off (`x` for an unbounded program, `(ζ, z)` for an
//! infeasible one), the normalised point is offered to the caller as a
//! certificate; the caller verifies it independently.

// Numeric kernels over a few indices at once read best as index loops.
#![allow(clippy::needless_range_loop)]

use super::cones::{Chunk, LANES, Lane, Prepared, Rank1, ZERO, axpy4, dot4};
use super::pool::{Buf, Kept, Workspace, bytes, pooled, refill};
use crate::allocate::program::{Cone, Point, Program};
use crate::math::Real;

/// Tolerance on each primal row (relative to `1 + |b_k|`) and each
/// component of the dual residual (relative to `1 + |q_j|`); the data are
/// scaled to order one. The polish that follows removes the residual; what
/// remains of it is at most this in the objective.
pub(crate) const FEAS_TOL: Real = 1e-9;

/// Tolerance on the duality gap, relative to `1 + |objective|`: tighter
/// than clarabel's 1e-8, since the last iterations cost well under a
/// microsecond each.
pub(crate) const GAP_TOL: Real = 1e-10;

/// The looser tolerance (feasibility and relative gap) of an iterate kept
/// in case the strict ones are out of reach: clarabel's own default.
pub(crate) const LOOSE_TOL: Real = 1e-8;

/// Iterations before giving up (the method needs 7 to 20 on these
/// programs; one that needs more goes to clarabel). A smaller
/// `Settings::max_iterations` lowers it.
pub(crate) const MAX_ITER: u32 = 40;

/// How far a warm start's `s` and `z` are moved into the interior (times
/// `e`; the data are of order one). Measured on the reusable bench's load
/// cycles: 1e-3 to 1e-1 all take about 6 iterations where a cold start
/// takes 10; the middle is kept.
pub(crate) const WARM_SHIFT: Real = 1e-2;

/// Iterates beyond this much (the program is scaled to order one) are
/// offered to the caller as certificates of infeasibility.
const PROBE: Real = 1e3;

/// Iterates beyond this mean the program is infeasible or unbounded
/// without a verified certificate: the method gives up.
const DIVERGED: Real = 1e13;

/// After a certificate is refused, the iterates must grow this much more
/// before the next is offered (they grow cleaner as they run off).
const PROBE_STEP: Real = 10.0;

/// The corrector's solve is refined once `μ` falls below this (relative
/// to the data's size) or the relative residuals below [`REFINE_RESIDUAL`]:
/// from there on the reduction's rounding is what the residuals are made
/// of. Measured on the differential test's 20 000 random programs and the
/// allocator bench's grasps: refining from the first iteration took 11 %
/// longer and concluded no more programs; never refining handed 29 of the
/// 20 000 to clarabel and took a third more iterations at eight contacts.
const REFINE_MU: Real = 1e-6;

/// See [`REFINE_MU`].
const REFINE_RESIDUAL: Real = 1e-6;

/// Rounds of refinement, at most: on the same 20 000 programs the second
/// brought the hand-overs to clarabel from 14 to 3 (a third, to 2).
const REFINE_ROUNDS: usize = 2;

/// A further round only follows a correction larger than this fraction
/// of the direction (one far smaller leaves nothing to fix): as many
/// hand-overs as two full rounds, at the cost of about one.
const REFINE_AGAIN: Real = 1e-4;

/// Fraction of the distance to the cone boundary a step may go.
const STEP_FRACTION: Real = 0.99;

/// The largest coupling system: globals plus equalities (every formulation
/// has at most 7; 8 is the force-closure program's one global and seven
/// rows, should it ever come here).
pub(crate) const MAX_COUPLING: usize = 8;

/// A coupling matrix, row-major; the used part is the leading square.
type Mc = [[Real; MAX_COUPLING]; MAX_COUPLING];

/// A coupling vector.
type Vc = [Real; MAX_COUPLING];

/// Runs `$body` with `$P` a constant equal to `$p` (the program's
/// globals, or a coupling factor's dimension; at most [`MAX_COUPLING`]),
/// so that the column kernels over the globals and the coupling solves
/// are compiled for each count: their loops then unroll and lose their
/// bounds checks. Measured with callgrind on the allocator
/// bench's grasps: 4.7 % fewer instructions per allocation at eight
/// contacts (six globals), 2.7 % at three on the screw path (three).
macro_rules! with_globals {
    ($p:expr, $P:ident => $body:expr) => {
        with_globals!(@arms $p, $P => $body; 0 1 2 3 4 5 6 7)
    };
    (@arms $p:expr, $P:ident => $body:expr; $($n:literal)*) => {
        match $p {
            $($n => {
                const $P: usize = $n;
                $body
            })*
            _ => {
                const $P: usize = MAX_COUPLING;
                $body
            }
        }
    };
}

/// The tolerances and the iteration limit of one solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Options {
    pub max_iter: u32,
    pub feas_tol: Real,
    pub gap_tol: Real,
    pub loose_tol: Real,
}

impl Options {
    /// The method's tolerances with at most `max_iter` iterations (and
    /// never more than [`MAX_ITER`]).
    pub(crate) fn with_limit(max_iter: u32) -> Options {
        Options {
            max_iter: max_iter.min(MAX_ITER),
            feas_tol: FEAS_TOL,
            gap_tol: GAP_TOL,
            loose_tol: LOOSE_TOL,
        }
    }
}

/// Which way the iterates ran off.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Divergence {
    /// `x` grows: the program is unbounded below (its dual infeasible).
    Unbounded,
    /// `(ζ, z)` grows: the program is infeasible.
    Infeasible,
}

/// How a solve ended, when it did.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Found {
    /// An optimum to the tolerances (or, failing those, to [`LOOSE_TOL`]).
    Optimal(Point),
    /// A certificate the caller accepted.
    Certificate(Divergence, Point),
}

/// One block's place in the workspace.
#[derive(Clone, Copy, Debug)]
struct BlockWork {
    /// Its chunks: `chunk..chunk + chunks`.
    chunk: usize,
    chunks: usize,
    /// Its locals' offset in `x` (after the globals) and count.
    x: usize,
    locals: usize,
    /// Offsets of its `A_k` / `G_k` (chunk by chunk, each chunk's columns
    /// together: `chunks · (globals + locals)` of them), its `H_kk` factor
    /// (locals²) and `X_k = H_kk⁻¹ [H_ky | E_kᵀ]` (column-major, locals ×
    /// (globals + equalities)).
    a: usize,
    h: usize,
    xk: usize,
    /// Offset of its `P_k` in the program.
    p_local: usize,
}

impl BlockWork {
    /// Its columns (globals first, then locals).
    fn cols(&self, p: usize) -> usize {
        p + self.locals
    }

    /// Every column's entries in its chunk `j`, in `a` or `g`.
    fn chunk<'v>(&self, m: &'v [Lane], p: usize, j: usize) -> &'v [Lane] {
        let cols = self.cols(p);
        &m[self.a + j * cols..self.a + (j + 1) * cols]
    }
}

pooled!(BLOCKS: BlockWork, COLUMNS: ChunkCols);

/// One chunk's columns in the workspace: where they start in `a` and `g`
/// (the globals', then its block's locals'), and its block's locals.
#[derive(Clone, Copy, Debug)]
struct ChunkCols {
    a: usize,
    x: usize,
    locals: usize,
}

impl ChunkCols {
    /// Its columns of `m` (`a` or `g`): the globals', then the locals'.
    #[inline(always)]
    fn of<'v>(&self, m: &'v [Lane], p: usize) -> (&'v [Lane], &'v [Lane]) {
        m[self.a..self.a + p + self.locals].split_at(p)
    }
}

/// `aᵀ b` over chunks.
fn dot_chunks(a: &[Lane], b: &[Lane]) -> Real {
    a.iter().zip(b).map(|(a, b)| dot4(a, b)).sum()
}

/// `aᵀ b` over plain vectors.
fn dot(a: &[Real], b: &[Real]) -> Real {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `‖a‖∞`, NaN if any entry is NaN.
fn amax(a: &[Real]) -> Real {
    // Once `m` is NaN neither test holds, so it stays NaN: one compare
    // per entry, which the compiler makes branch-free.
    a.iter().fold(0.0, |m: Real, v| {
        let v = v.abs();
        if v > m || v.is_nan() { v } else { m }
    })
}

/// `‖a‖∞` over chunks.
fn amax_chunks(a: &[Lane]) -> Real {
    amax(a.as_flattened())
}

fn axpy(alpha: Real, x: &[Real], y: &mut [Real]) {
    for (y, x) in y.iter_mut().zip(x) {
        *y += alpha * x;
    }
}

fn axpy_chunks(alpha: Real, x: &[Lane], y: &mut [Lane]) {
    for (y, x) in y.iter_mut().zip(x) {
        axpy4(alpha, x, y);
    }
}

/// In place: the lower Cholesky factor of a symmetric positive definite
/// column-major `n × n` matrix; false when a pivot is not positive.
///
/// Hand-written: the blocks' `H_kk` are 1 to 4 square on every path (more
/// for an agent's contacts), sized at run time, and nalgebra's dynamic
/// Cholesky allocates its matrix on each call, the fixed-size one needs
/// the size at compile time.
fn cholesky(h: &mut [Real], n: usize) -> bool {
    for j in 0..n {
        let mut d = h[j * n + j];
        for k in 0..j {
            d -= h[k * n + j] * h[k * n + j];
        }
        if !(d > 0.0) {
            return false;
        }
        let d = d.sqrt();
        h[j * n + j] = d;
        for i in j + 1..n {
            let mut v = h[j * n + i];
            for k in 0..j {
                v -= h[k * n + i] * h[k * n + j];
            }
            h[j * n + i] = v / d;
        }
    }
    true
}

/// The smallest regularisation tried, relative to the matrix's trace, and
/// the factor it grows by per retry up to [`REGULARISE_MAX`]. A touch of it
/// keeps a rank-deficient system solvable (a grasp with twist directions
/// no contact resists, a cone whose scaling has grown ill-conditioned near
/// the optimum); the refinement against the unreduced system removes its
/// effect on the step.
const REGULARISE: Real = 1e-14;
const REGULARISE_STEP: Real = 1e3;
const REGULARISE_MAX: Real = 1e-8;

/// [`cholesky`] of `h + δ I` (`h` symmetric, both triangles given, its
/// diagonal also in `diag`), with `δ` the smallest of [`REGULARISE`]
/// times `trace`, growing, that factors; false if none up to
/// [`REGULARISE_MAX`] does. Each retry refills the lower triangle from the
/// upper one, which the factorisation leaves alone.
fn cholesky_regularised(h: &mut [Real], n: usize, diag: &[Real], trace: Real) -> bool {
    let scale = trace.abs().max(1e-300);
    let mut delta = REGULARISE;
    loop {
        for i in 0..n {
            h[i * n + i] = diag[i] + delta * scale;
        }
        if cholesky(h, n) {
            return true;
        }
        delta *= REGULARISE_STEP;
        if delta > REGULARISE_MAX {
            return false;
        }
        // Column j, rows below the diagonal, from row j's entries to the right.
        for j in 0..n {
            for i in j + 1..n {
                h[j * n + i] = h[i * n + j];
            }
        }
    }
}

/// The Cholesky factor of one of the coupling system's two matrices (`S`
/// over the globals, `T` over the equalities), of its own size.
///
/// Hand-written rather than nalgebra's fixed-size `Cholesky`: that one is
/// sized at compile time, so the 1-to-8-square systems had to be padded to
/// 8×8 with the identity, and each factor and solve moved 512-byte
/// matrices. Measured on the allocator bench's grasps (20 000 allocations
/// each way, one session): three contacts on the screw path 30.4 µs per
/// allocation with nalgebra's, 26.2 µs with this; eight on the general
/// path 68.3 µs and 66.9 µs.
#[derive(Clone, Copy, Debug)]
struct Coupling {
    dim: usize,
    /// `L`, row-major, lower triangle; its diagonal inverted.
    l: Mc,
}

impl Coupling {
    const EMPTY: Coupling = Coupling {
        dim: 0,
        l: [[0.0; MAX_COUPLING]; MAX_COUPLING],
    };

    /// In place, the factor of `m + δ I` (lower triangle read), with `δ`
    /// the smallest of [`REGULARISE`] times the trace, growing, that
    /// factors; false if none up to [`REGULARISE_MAX`] does.
    fn factor(&mut self, m: &Mc, dim: usize) -> bool {
        let trace: Real = (0..dim).map(|i| m[i][i]).sum::<Real>().abs().max(1e-300);
        let mut delta = REGULARISE;
        self.dim = dim;
        while !self.try_factor(m, delta * trace) {
            delta *= REGULARISE_STEP;
            if delta > REGULARISE_MAX {
                return false;
            }
        }
        true
    }

    fn try_factor(&mut self, m: &Mc, shift: Real) -> bool {
        with_globals!(self.dim, D => self.try_factor_with::<D>(m, shift))
    }

    /// [`Coupling::try_factor`] of dimension `D`.
    #[inline(always)]
    fn try_factor_with<const D: usize>(&mut self, m: &Mc, shift: Real) -> bool {
        let l = &mut self.l;
        for i in 0..D {
            for j in 0..=i {
                let mut v = m[i][j];
                for k in 0..j {
                    v -= l[i][k] * l[j][k];
                }
                if i == j {
                    v += shift;
                    if !(v > 0.0) {
                        return false;
                    }
                    l[i][i] = 1.0 / v.sqrt();
                } else {
                    l[i][j] = v * l[j][j];
                }
            }
        }
        true
    }

    /// In place: `x = M⁻¹ b` over the first `dim` entries.
    fn solve(&self, b: &mut Vc) {
        with_globals!(self.dim, D => self.solve_with::<D>(b))
    }

    /// [`Coupling::solve`] of dimension `D`.
    #[inline(always)]
    fn solve_with<const D: usize>(&self, b: &mut Vc) {
        let l = &self.l;
        for i in 0..D {
            let mut v = b[i];
            for k in 0..i {
                v -= l[i][k] * b[k];
            }
            b[i] = v * l[i][i];
        }
        for i in (0..D).rev() {
            let mut v = b[i];
            for k in i + 1..D {
                v -= l[k][i] * b[k];
            }
            b[i] = v * l[i][i];
        }
    }
}

/// In place: solves `L Lᵀ x = b` with the factor from [`cholesky`].
fn cholesky_solve(l: &[Real], n: usize, b: &mut [Real]) {
    for i in 0..n {
        let mut v = b[i];
        for k in 0..i {
            v -= l[k * n + i] * b[k];
        }
        b[i] = v / l[i * n + i];
    }
    for i in (0..n).rev() {
        let mut v = b[i];
        for k in i + 1..n {
            v -= l[i * n + k] * b[k];
        }
        b[i] = v / l[i * n + i];
    }
}

/// The workspace of one solve.
struct Ipm<'a> {
    prog: &'a Program,
    /// Globals, equalities, variables, the cone's degree.
    p: usize,
    me: usize,
    n: usize,
    degree: usize,
    /// Whether `P` has a nonzero entry (else `P x` is zero).
    quadratic: bool,
    /// Whether the coupling system is `S` alone: no equalities and no
    /// block with locals (the screw path's programs, and the wrench
    /// space's for `min_normal_sum` without bounds or agents), so that factoring
    /// and solving skip the elimination of blocks and equalities, and the
    /// column kernels read each chunk's columns as `p` contiguous lanes of
    /// `a` and `g` (chunk `k`'s at `k p..(k + 1) p`). Then `p ≥ 1`.
    globals_only: bool,
    blocks: Buf<BlockWork>,
    chunks: Buf<Chunk>,
    cols: Buf<ChunkCols>,
    /// For each block row of the program, its place in the chunked row
    /// vectors (chunk · LANES + lane).
    place: Buf<usize>,
    /// `A_k` per block, and `G_k = W_k⁻¹ A_k`.
    a: Buf<Lane>,
    g: Buf<Lane>,
    /// `H_kk` factors and `X_k` per block.
    h: Buf<Real>,
    xk: Buf<Real>,
    /// The scaling per chunk, `W` and `W⁻¹`, and `λ = W z`.
    w: Buf<Rank1>,
    wi: Buf<Rank1>,
    lambda: Buf<Lane>,
    prepared: Buf<Prepared>,
    /// The coupling system's factors: `S` (globals) and `T = Bᵀ S⁻¹ B − C`
    /// (equalities), and `B` (globals × equalities).
    ls: Coupling,
    lt: Coupling,
    b_mat: Mc,
    /// Scratch: a block's `H_ky` and `H_kk`'s diagonal.
    hy: Buf<Real>,
    hd: Buf<Real>,
}

/// A search direction: `Δx`, `Δζ`, the scaled `W Δz` and `W⁻¹ Δs` (the
/// method steps in the scaled space, where `s` and `z` are both `λ`), `u
/// = λ ⧵ d` of its complementarity right-hand side `d`, and the unscaled
/// `Δz`, `Δs` where needed.
#[derive(Default)]
struct Step {
    dx: Vec<Real>,
    dzeta: Vec<Real>,
    wdz: Vec<Lane>,
    wds: Vec<Lane>,
    u: Vec<Lane>,
    dz: Vec<Lane>,
    ds: Vec<Lane>,
}

impl Step {
    /// Zero, for `n` variables, `me` equalities and `chunks` chunks.
    fn reset(&mut self, n: usize, me: usize, chunks: usize) {
        refill(&mut self.dx, n, 0.0);
        refill(&mut self.dzeta, me, 0.0);
        for v in [
            &mut self.wdz,
            &mut self.wds,
            &mut self.u,
            &mut self.dz,
            &mut self.ds,
        ] {
            refill(v, chunks, ZERO);
        }
    }

    fn largest(&self) -> usize {
        [bytes(&self.dx), bytes(&self.dzeta)]
            .into_iter()
            .chain([&self.wdz, &self.wds, &self.u, &self.dz, &self.ds].map(bytes))
            .max()
            .unwrap_or(0)
    }
}

/// Scratch vectors of one Newton solve.
#[derive(Default)]
struct Scratch {
    ax: Vec<Real>,
    ae: Vec<Real>,
    h: Vec<Lane>,
    ex: Vec<Real>,
    ee: Vec<Real>,
    ez: Vec<Lane>,
}

/// The vectors of a solve's iterations: its three directions (the step,
/// the predictor's and the refinement's correction), the Newton solve's
/// scratch and the residuals (`r_p` and `W⁻¹ r_p`, the corrector's
/// right-hand side; `r_d`, `r_e` and `P x`). Kept between solves on a
/// thread as one piece (`pool.rs`): some thirty vectors, each then only
/// cleared and resized.
#[derive(Default)]
struct Work {
    step: Step,
    affine: Step,
    fix: Step,
    scratch: Scratch,
    rp: Vec<Lane>,
    rpw: Vec<Lane>,
    rhs: Vec<Lane>,
    rd: Vec<Real>,
    re: Vec<Real>,
    px: Vec<Real>,
}

thread_local! {
    static WORK: std::cell::RefCell<Option<Work>> = const { std::cell::RefCell::new(None) };
}

impl Workspace for Work {
    fn largest(&self) -> usize {
        let sc = &self.scratch;
        [&self.step, &self.affine, &self.fix]
            .map(Step::largest)
            .into_iter()
            .chain([&sc.ax, &sc.ae, &sc.ex, &sc.ee, &self.rd, &self.re, &self.px].map(bytes))
            .chain([&sc.h, &sc.ez, &self.rp, &self.rpw, &self.rhs].map(bytes))
            .max()
            .unwrap_or(0)
    }

    fn home() -> &'static std::thread::LocalKey<std::cell::RefCell<Option<Work>>> {
        &WORK
    }
}

impl Work {
    /// Zero, for `n` variables, `me` equalities and `chunks` chunks.
    fn reset(&mut self, n: usize, me: usize, chunks: usize) {
        for s in [&mut self.step, &mut self.affine, &mut self.fix] {
            s.reset(n, me, chunks);
        }
        let sc = &mut self.scratch;
        for (v, len) in [
            (&mut sc.ax, n),
            (&mut sc.ae, me),
            (&mut sc.ex, n),
            (&mut sc.ee, me),
            (&mut self.rd, n),
            (&mut self.re, me),
            (&mut self.px, n),
        ] {
            refill(v, len, 0.0);
        }
        for v in [
            &mut sc.h,
            &mut sc.ez,
            &mut self.rp,
            &mut self.rpw,
            &mut self.rhs,
        ] {
            refill(v, chunks, ZERO);
        }
    }
}

impl<'a> Ipm<'a> {
    /// The workspace for `prog`; `None` for a program this method does not
    /// take (too many globals and equalities, a second-order cone of more
    /// than [`LANES`] rows, non-finite data).
    fn new(prog: &'a Program) -> Option<Ipm<'a>> {
        let (p, me) = (prog.globals, prog.equalities);
        if p + me > MAX_COUPLING || p + me == 0 {
            return None;
        }
        let finite = |v: &[Real]| v.iter().all(|x| x.is_finite());
        if !(finite(&prog.a_global.values)
            && finite(&prog.a_local.values)
            && finite(&prog.p_global.values)
            && finite(&prog.p_local.values)
            && finite(&prog.e_global.values)
            && finite(&prog.e_local.values))
        {
            return None;
        }
        let mut blocks = Buf::empty();
        let mut chunks = Buf::empty();
        let mut place = Buf::empty();
        let (mut a_len, mut h_len, mut x_len) = (0, 0, 0);
        for (k, b) in prog.blocks.iter().enumerate() {
            let first = chunks.len();
            for cone in prog.cones_of(k) {
                match *cone {
                    Cone::Soc(d) if (2..=LANES).contains(&d) => {
                        place.extend((0..d).map(|l| chunks.len() * LANES + l));
                        chunks.push(Chunk {
                            soc: true,
                            lanes: d,
                        });
                    }
                    Cone::Soc(_) => return None,
                    Cone::Nonneg(d) => {
                        for l in 0..d {
                            if l % LANES == 0 {
                                let lanes = (d - l).min(LANES);
                                chunks.push(Chunk { soc: false, lanes });
                            }
                            place.push((chunks.len() - 1) * LANES + l % LANES);
                        }
                    }
                }
            }
            let work = BlockWork {
                chunk: first,
                chunks: chunks.len() - first,
                x: b.x,
                locals: b.locals,
                a: a_len,
                h: h_len,
                xk: x_len,
                p_local: b.p_local,
            };
            a_len += work.chunks * work.cols(p);
            h_len += b.locals * b.locals;
            x_len += b.locals * (p + me);
            blocks.push(work);
        }
        let degree: usize = chunks.iter().map(Chunk::degree).sum();
        if degree == 0 || place.len() != prog.block_rows() {
            return None;
        }
        // A_k's columns, chunked, from the program's row-major blocks.
        let mut a = Buf::filled(a_len, ZERO);
        for (b, w) in prog.blocks.iter().zip(&blocks) {
            for r in 0..b.rows {
                let at = place[b.row + r];
                let (chunk, lane) = (at / LANES - w.chunk, at % LANES);
                let first = w.a + chunk * w.cols(p);
                for c in 0..p {
                    a[first + c][lane] = prog.a_global.values[(b.row + r) * p + c];
                }
                for l in 0..b.locals {
                    a[first + p + l][lane] = prog.a_local.values[b.a_local + r * b.locals + l];
                }
            }
        }
        let most_locals = blocks.iter().map(|b| b.locals).max().unwrap_or(0);
        let mut cols = Buf::empty();
        cols.extend(blocks.iter().flat_map(|b| {
            (0..b.chunks).map(move |j| ChunkCols {
                a: b.a + j * b.cols(p),
                x: p + b.x,
                locals: b.locals,
            })
        }));
        let nchunks = chunks.len();
        Some(Ipm {
            prog,
            p,
            me,
            n: prog.variables(),
            degree,
            quadratic: prog.is_quadratic(),
            globals_only: me == 0 && most_locals == 0,
            blocks,
            chunks,
            cols,
            place,
            g: Buf::filled(a_len, ZERO),
            a,
            h: Buf::filled(h_len, 0.0),
            xk: Buf::filled(x_len, 0.0),
            w: Buf::filled(nchunks, Rank1::IDENTITY),
            wi: Buf::filled(nchunks, Rank1::IDENTITY),
            lambda: Buf::filled(nchunks, ZERO),
            prepared: Buf::filled(nchunks, Prepared::default()),
            ls: Coupling::EMPTY,
            lt: Coupling::EMPTY,
            b_mat: [[0.0; MAX_COUPLING]; MAX_COUPLING],
            hy: Buf::filled(most_locals * p, 0.0),
            hd: Buf::filled(most_locals, 0.0),
        })
    }

    /// A program-order row vector (block rows) in chunks.
    fn chunked(&self, rows: &[Real]) -> Buf<Lane> {
        let mut out = Buf::filled(self.chunks.len(), ZERO);
        let flat = out.as_flattened_mut();
        for (r, at) in rows.iter().zip(&self.place) {
            flat[*at] = *r;
        }
        out
    }

    /// Chunks back in program order, after `head` (the equality rows).
    fn packed(&self, head: &[Real], v: &[Lane]) -> Vec<Real> {
        let flat = v.as_flattened();
        let mut out = Vec::with_capacity(head.len() + self.place.len());
        out.extend_from_slice(head);
        out.extend(self.place.iter().map(|at| flat[*at]));
        out
    }

    /// `out = A_K x` (chunks).
    fn mul_a(&self, x: &[Real], out: &mut [Lane]) {
        self.mul_cols(&self.a, x, None, out);
    }

    /// `out = M x (+ h)` over the chunks, `M` being `A` or `G`.
    fn mul_cols(&self, m: &[Lane], x: &[Real], h: Option<&[Lane]>, out: &mut [Lane]) {
        with_globals!(self.p, P => self.mul_cols_with::<P>(m, x, h, out))
    }

    /// [`Ipm::mul_cols`] with `P` globals.
    #[inline(always)]
    fn mul_cols_with<const P: usize>(
        &self,
        m: &[Lane],
        x: &[Real],
        h: Option<&[Lane]>,
        out: &mut [Lane],
    ) {
        let xy = &x[..P];
        if self.globals_only && P > 0 {
            // Each chunk's `P` columns in turn, and nothing else.
            for (k, (cy, o)) in m.chunks_exact(P).zip(out.iter_mut()).enumerate() {
                let mut acc = h.map_or(ZERO, |h| h[k]);
                for j in 0..P {
                    axpy4(xy[j], &cy[j], &mut acc);
                }
                *o = acc;
            }
            return;
        }
        for (k, (cc, o)) in self.cols.iter().zip(out.iter_mut()).enumerate() {
            let (cy, cl) = cc.of(m, P);
            let cy = &cy[..P];
            let mut acc = h.map_or(ZERO, |h| h[k]);
            for j in 0..P {
                axpy4(xy[j], &cy[j], &mut acc);
            }
            for (c, v) in cl.iter().zip(&x[cc.x..]) {
                axpy4(*v, c, &mut acc);
            }
            *o = acc;
        }
    }

    /// `out += M_Kᵀ z` (variables), `M` being `A` or `G`.
    fn add_mul_t(&self, m: &[Lane], z: &[Lane], out: &mut [Real]) {
        with_globals!(self.p, P => self.add_mul_t_with::<P>(m, z, out))
    }

    /// [`Ipm::add_mul_t`] with `P` globals.
    #[inline(always)]
    fn add_mul_t_with<const P: usize>(&self, m: &[Lane], z: &[Lane], out: &mut [Real]) {
        let (oy, ol) = out.split_at_mut(P);
        let mut acc = [0.0; P];
        if self.globals_only && P > 0 {
            for (cy, zk) in m.chunks_exact(P).zip(z) {
                for j in 0..P {
                    acc[j] += dot4(&cy[j], zk);
                }
            }
            for j in 0..P {
                oy[j] += acc[j];
            }
            return;
        }
        for (cc, zk) in self.cols.iter().zip(z) {
            let (cy, cl) = cc.of(m, P);
            let cy = &cy[..P];
            for j in 0..P {
                acc[j] += dot4(&cy[j], zk);
            }
            for (o, c) in ol[cc.x - P..].iter_mut().zip(cl) {
                *o += dot4(c, zk);
            }
        }
        for j in 0..P {
            oy[j] += acc[j];
        }
    }

    /// `out = A_E x` (equalities).
    fn mul_e(&self, x: &[Real], out: &mut [Real]) {
        let (p, me) = (self.p, self.me);
        for eq in 0..me {
            out[eq] = dot(&self.prog.e_global.values[eq * p..(eq + 1) * p], &x[..p]);
        }
        for b in &self.blocks {
            let off = b.x * me;
            for eq in 0..me {
                let row = &self.prog.e_local.values[off + eq * b.locals..off + (eq + 1) * b.locals];
                out[eq] += dot(row, &x[p + b.x..p + b.x + b.locals]);
            }
        }
    }

    /// `out += A_Eᵀ ζ` (variables).
    fn add_mul_et(&self, zeta: &[Real], out: &mut [Real]) {
        let (p, me) = (self.p, self.me);
        for (eq, z) in zeta.iter().enumerate() {
            axpy(
                *z,
                &self.prog.e_global.values[eq * p..(eq + 1) * p],
                &mut out[..p],
            );
        }
        for b in &self.blocks {
            let off = b.x * me;
            for (eq, z) in zeta.iter().enumerate() {
                let row = &self.prog.e_local.values[off + eq * b.locals..off + (eq + 1) * b.locals];
                axpy(*z, row, &mut out[p + b.x..p + b.x + b.locals]);
            }
        }
    }

    /// `out = P x` (variables).
    fn mul_p(&self, x: &[Real], out: &mut [Real]) {
        if !self.quadratic {
            out.fill(0.0);
            return;
        }
        let p = self.p;
        for i in 0..p {
            out[i] = dot(&self.prog.p_global.values[i * p..(i + 1) * p], &x[..p]);
        }
        for b in &self.blocks {
            let n = b.locals;
            for i in 0..n {
                let row = &self.prog.p_local.values[b.p_local + i * n..b.p_local + (i + 1) * n];
                out[p + b.x + i] = dot(row, &x[p + b.x..p + b.x + n]);
            }
        }
    }

    /// `out = W y` (or `W⁻¹ y`) over all chunks.
    fn apply_w(&self, y: &[Lane], out: &mut [Lane], inverse: bool) {
        let w = if inverse { &self.wi } else { &self.w };
        for ((o, y), w) in out.iter_mut().zip(y).zip(w) {
            *o = w.apply(y);
        }
    }

    /// The NT scaling at `(s, z)`, `λ = W z`, and the factors of the
    /// reduced Newton system; false when a point is not strictly interior
    /// or a system is not positive definite.
    fn linearise(&mut self, s: &[Lane], z: &[Lane]) -> bool {
        for (k, c) in self.chunks.iter().enumerate() {
            match c.scaling(&s[k], &z[k]) {
                Some((w, wi)) => {
                    self.w[k] = w;
                    self.wi[k] = wi;
                    self.lambda[k] = w.apply(&z[k]);
                    match c.prepare(&self.lambda[k]) {
                        Some(p) => self.prepared[k] = p,
                        None => return false,
                    }
                }
                None => return false,
            }
        }
        self.factor()
    }

    /// The identity scaling (`W = I`), for the starting point.
    fn linearise_identity(&mut self) -> bool {
        self.w.fill(Rank1::IDENTITY);
        self.wi.fill(Rank1::IDENTITY);
        self.factor()
    }

    /// Factors the reduced system for the current scaling (see the module
    /// documentation).
    fn factor(&mut self) -> bool {
        let (p, me) = (self.p, self.me);
        // S, C (lower triangles) and B, accumulated in plain arrays.
        let mut sm = [[0.0; MAX_COUPLING]; MAX_COUPLING];
        for i in 0..p {
            sm[i][..p].copy_from_slice(&self.prog.p_global.values[i * p..(i + 1) * p]);
        }
        with_globals!(p, P => self.scale_columns::<P>(&mut sm));
        if self.globals_only {
            self.lt.dim = 0;
            return self.ls.factor(&sm, p);
        }
        let mut cm = [[0.0; MAX_COUPLING]; MAX_COUPLING];
        let mut bm = [[0.0; MAX_COUPLING]; MAX_COUPLING];
        for eq in 0..me {
            for j in 0..p {
                bm[j][eq] = self.prog.e_global.values[eq * p + j];
            }
        }
        for bi in 0..self.blocks.len() {
            let b = self.blocks[bi];
            let nl = b.locals;
            if nl == 0 {
                continue;
            }
            // H_kk = P_k + G_kkᵀ G_kk (+ δ I), factored in place; its upper
            // triangle, which the factorisation leaves alone, refills it for
            // a retry with more regularisation. H_ky = G_kkᵀ G_ky (kept).
            let h = &mut self.h[b.h..b.h + nl * nl];
            let hy = &mut self.hy[..nl * p];
            h.copy_from_slice(&self.prog.p_local.values[b.p_local..b.p_local + nl * nl]);
            hy.fill(0.0);
            for j in 0..b.chunks {
                let gc = b.chunk(&self.g, p, j);
                let (gy, gl) = gc.split_at(p);
                for (i, gi) in gl.iter().enumerate() {
                    for (k, gk) in gl[..=i].iter().enumerate() {
                        h[k * nl + i] += dot4(gi, gk);
                    }
                    for (k, gk) in gy.iter().enumerate() {
                        hy[k * nl + i] += dot4(gi, gk);
                    }
                }
            }
            let diag = &mut self.hd[..nl];
            for i in 0..nl {
                for k in 0..i {
                    h[i * nl + k] = h[k * nl + i];
                }
                diag[i] = h[i * nl + i];
            }
            let trace: Real = diag.iter().sum();
            if !cholesky_regularised(h, nl, diag, trace) {
                return false;
            }
            // X_k = H_kk⁻¹ [H_ky | E_kᵀ].
            let xk = &mut self.xk[b.xk..b.xk + nl * (p + me)];
            xk[..nl * p].copy_from_slice(hy);
            let ek = &self.prog.e_local.values[b.x * me..b.x * me + me * nl];
            xk[nl * p..].copy_from_slice(ek);
            for col in 0..p + me {
                cholesky_solve(h, nl, &mut xk[col * nl..(col + 1) * nl]);
            }
            // S −= H_kyᵀ X_y, B −= H_kyᵀ X_ζ, C −= E_k X_ζ.
            for i in 0..p {
                let hi = &hy[i * nl..(i + 1) * nl];
                for k in 0..=i {
                    sm[i][k] -= dot(hi, &xk[k * nl..(k + 1) * nl]);
                }
                for eq in 0..me {
                    bm[i][eq] -= dot(hi, &xk[(p + eq) * nl..(p + eq + 1) * nl]);
                }
            }
            for e1 in 0..me {
                let er = &ek[e1 * nl..(e1 + 1) * nl];
                for e2 in 0..=e1 {
                    cm[e1][e2] -= dot(er, &xk[(p + e2) * nl..(p + e2 + 1) * nl]);
                }
            }
        }
        if !self.ls.factor(&sm, p) {
            return false;
        }
        if me == 0 {
            // No equalities: no `B`, and `T` is empty.
            self.lt.dim = 0;
            return true;
        }
        self.b_mat = bm;
        // T = Bᵀ S⁻¹ B − C, from X = S⁻¹ B column by column (empty without
        // equalities).
        let mut t = [[0.0; MAX_COUPLING]; MAX_COUPLING];
        for e2 in 0..me {
            let mut x = [0.0; MAX_COUPLING];
            for i in 0..p {
                x[i] = bm[i][e2];
            }
            self.ls.solve(&mut x);
            for e1 in e2..me {
                t[e1][e2] = (0..p).map(|i| bm[i][e1] * x[i]).sum::<Real>() - cm[e1][e2];
            }
        }
        self.lt.factor(&t, me)
    }

    /// `G = W⁻¹ A`, chunk by chunk, and `S_yy += G_kyᵀ G_ky` (lower
    /// triangle), with `P` globals.
    #[inline(always)]
    fn scale_columns<const P: usize>(&mut self, sm: &mut Mc) {
        let mut acc = [[0.0; P]; P];
        if self.globals_only && P > 0 {
            // Each chunk's `P` columns, contiguous.
            let chunks = self.g.chunks_exact_mut(P).zip(self.a.chunks_exact(P));
            for ((gc, ac), wi) in chunks.zip(self.wi.iter()) {
                for j in 0..P {
                    gc[j] = wi.apply(&ac[j]);
                }
                for i in 0..P {
                    for k in 0..=i {
                        acc[i][k] += dot4(&gc[i], &gc[k]);
                    }
                }
            }
        } else {
            for (cc, wi) in self.cols.iter().zip(self.wi.iter()) {
                let at = cc.a..cc.a + P + cc.locals;
                for (g, a) in self.g[at.clone()].iter_mut().zip(&self.a[at]) {
                    *g = wi.apply(a);
                }
                let gc = &self.g[cc.a..cc.a + P];
                for i in 0..P {
                    for k in 0..=i {
                        acc[i][k] += dot4(&gc[i], &gc[k]);
                    }
                }
            }
        }
        for i in 0..P {
            for k in 0..=i {
                sm[i][k] += acc[i][k];
            }
        }
    }

    /// Solves the reduced Newton system for `(a_x, a_e, a_z)` with the
    /// current factors, given `h = −W⁻¹ a_z`: `Δx` and `Δζ` (then `W Δz =
    /// G Δx + h`, [`Ipm::scaled_z`]).
    fn solve_x(
        &self,
        ax: &[Real],
        ae: &[Real],
        h: &[Lane],
        dx: &mut [Real],
        dzeta: &mut [Real],
    ) -> bool {
        if self.globals_only {
            // S Δy = a_x − Gᵀ h, and nothing else.
            with_globals!(self.p, P => self.solve_globals::<P>(ax, h, dx));
            return true;
        }
        let (p, me) = (self.p, self.me);
        let (ls, lt) = (&self.ls, &self.lt);
        // g = a_x − Gᵀ h, t_k = H_kk⁻¹ g_k (in dx), and the coupling
        // right-hand sides.
        let mut ry = [0.0; MAX_COUPLING];
        let mut rz = [0.0; MAX_COUPLING];
        ry[..p].copy_from_slice(&ax[..p]);
        rz[..me].copy_from_slice(ae);
        dx.copy_from_slice(ax);
        with_globals!(p, P => self.sub_mul_gt::<P>(h, &mut ry, dx));
        for b in &self.blocks {
            let nl = b.locals;
            if nl == 0 {
                continue;
            }
            let gk = &mut dx[p + b.x..p + b.x + nl];
            let xk = &self.xk[b.xk..b.xk + nl * (p + me)];
            let mut xcols = xk.chunks_exact(nl);
            for (j, xc) in xcols.by_ref().take(p).enumerate() {
                ry[j] -= dot(xc, gk);
            }
            for (eq, xc) in xcols.enumerate() {
                rz[eq] -= dot(xc, gk);
            }
            cholesky_solve(&self.h[b.h..b.h + nl * nl], nl, gk);
        }
        // The coupling system: S Δy + B Δζ = r_y, Bᵀ Δy + C Δζ = r_z.
        let bm = &self.b_mat;
        let (mut dy, mut dz) = (ry, [0.0; MAX_COUPLING]);
        match me {
            0 => ls.solve(&mut dy),
            _ => {
                // Δζ = T⁻¹ (Bᵀ S⁻¹ r_y − r_z), Δy = S⁻¹ (r_y − B Δζ).
                let mut u = ry;
                ls.solve(&mut u);
                for eq in 0..me {
                    dz[eq] = (0..p).map(|i| bm[i][eq] * u[i]).sum::<Real>() - rz[eq];
                }
                lt.solve(&mut dz);
                for i in 0..p {
                    dy[i] -= (0..me).map(|eq| bm[i][eq] * dz[eq]).sum::<Real>();
                }
                ls.solve(&mut dy);
            }
        }
        dx[..p].copy_from_slice(&dy[..p]);
        dzeta.copy_from_slice(&dz[..me]);
        // Δx_k = t_k − X_k [Δy; Δζ].
        let mut coupled = [0.0; MAX_COUPLING];
        coupled[..p].copy_from_slice(&dy[..p]);
        coupled[p..p + me].copy_from_slice(&dz[..me]);
        for b in &self.blocks {
            let nl = b.locals;
            if nl == 0 {
                continue;
            }
            let xk = &self.xk[b.xk..b.xk + nl * (p + me)];
            let out = &mut dx[p + b.x..p + b.x + nl];
            for (c, xc) in coupled[..p + me].iter().zip(xk.chunks_exact(nl)) {
                axpy(-c, xc, out);
            }
        }
        true
    }

    /// [`Ipm::solve_x`] of a program of `P` globals only: `Δx = S⁻¹ (a_x −
    /// Gᵀ h)`, with no copies through run-time-sized slices.
    #[inline(always)]
    fn solve_globals<const P: usize>(&self, ax: &[Real], h: &[Lane], dx: &mut [Real]) {
        let mut ry = [0.0; MAX_COUPLING];
        ry[..P].copy_from_slice(&ax[..P]);
        let mut acc = [0.0; P];
        if P > 0 {
            for (cy, hk) in self.g.chunks_exact(P).zip(h) {
                for j in 0..P {
                    acc[j] += dot4(&cy[j], hk);
                }
            }
        }
        for j in 0..P {
            ry[j] -= acc[j];
        }
        self.ls.solve(&mut ry);
        dx[..P].copy_from_slice(&ry[..P]);
    }

    /// `r_y −= G_yᵀ h` (globals) and `x_l −= G_lᵀ h` (each block's
    /// locals, in `dx`), with `P` globals.
    #[inline(always)]
    fn sub_mul_gt<const P: usize>(&self, h: &[Lane], ry: &mut Vc, dx: &mut [Real]) {
        let mut acc = [0.0; P];
        for (cc, hk) in self.cols.iter().zip(h) {
            let (cy, cl) = cc.of(&self.g, P);
            let cy = &cy[..P];
            for j in 0..P {
                acc[j] += dot4(&cy[j], hk);
            }
            for (r, c) in dx[cc.x..].iter_mut().zip(cl) {
                *r -= dot4(c, hk);
            }
        }
        for j in 0..P {
            ry[j] -= acc[j];
        }
    }

    /// `out = G Δx + h` over all chunks (`W Δz` of a direction).
    fn scaled_z(&self, dx: &[Real], h: &[Lane], out: &mut [Lane]) {
        self.mul_cols(&self.g, dx, Some(h), out);
    }

    /// The Newton direction for `step.u` (`λ ⧵ d` of the complementarity
    /// right-hand side), given `rpw = W⁻¹ r_p`: `a_x = −r_d`, `a_e = −r_e`,
    /// `a_z = −r_p − W u`, so `h = W⁻¹ r_p + u`; then `W Δz = G Δx + h`
    /// and `W⁻¹ Δs = u − W Δz` (the predictor needs no more). With
    /// `unscaled`, also `Δz = W⁻¹ (W Δz)` and `Δs = −r_p − A_K Δx` (so the
    /// primal rows stay exact), after up to `refine` rounds of iterative
    /// refinement against the unreduced system.
    #[allow(clippy::too_many_arguments)]
    fn direction(
        &self,
        rd: &[Real],
        re: &[Real],
        rp: &[Lane],
        rpw: &[Lane],
        unscaled: bool,
        refine: usize,
        step: &mut Step,
        fix: &mut Step,
        scratch: &mut Scratch,
    ) -> bool {
        let Scratch {
            ax,
            ae,
            h,
            ex,
            ee,
            ez,
        } = scratch;
        for ((h, u), r) in h.iter_mut().zip(step.u.iter()).zip(rpw) {
            for k in 0..LANES {
                h[k] = u[k] + r[k];
            }
        }
        for (a, r) in ax.iter_mut().zip(rd) {
            *a = -r;
        }
        for (a, r) in ae.iter_mut().zip(re) {
            *a = -r;
        }
        if !self.solve_x(ax, ae, h, &mut step.dx, &mut step.dzeta) {
            return false;
        }
        self.scaled_z(&step.dx, h, &mut step.wdz);
        if unscaled {
            self.unscale(rp, step);
            let size = 1.0 + amax(ax).max(amax(ae)).max(amax_chunks(h));
            for _ in 0..refine {
                // e_x = a_x − (P Δx + A_Kᵀ Δz + A_Eᵀ Δζ), e_e = a_e − A_E Δx,
                // e_z = a_z − (A_K Δx − W² Δz) = Δs + W (W Δz − u), from
                // the unreduced data; the correction's h = −W⁻¹ e_z.
                self.mul_p(&step.dx, ex);
                self.add_mul_t(&self.a, &step.dz, ex);
                self.add_mul_et(&step.dzeta, ex);
                for (e, a) in ex.iter_mut().zip(ax.iter()) {
                    *e = a - *e;
                }
                self.mul_e(&step.dx, ee);
                for (e, a) in ee.iter_mut().zip(ae.iter()) {
                    *e = a - *e;
                }
                for (k, w) in self.w.iter().enumerate() {
                    let mut t = w.apply(&step.dz[k]);
                    for l in 0..LANES {
                        t[l] -= step.u[k][l];
                    }
                    ez[k] = w.apply(&t);
                    axpy4(1.0, &step.ds[k], &mut ez[k]);
                    let hk = self.wi[k].apply(&ez[k]);
                    for l in 0..LANES {
                        fix.u[k][l] = -hk[l];
                    }
                }
                if amax(ex).max(amax(ee)).max(amax_chunks(ez)) <= 1e-15 * size
                    || !self.solve_x(ex, ee, &fix.u, &mut fix.dx, &mut fix.dzeta)
                {
                    break;
                }
                axpy(1.0, &fix.dx, &mut step.dx);
                axpy(1.0, &fix.dzeta, &mut step.dzeta);
                self.scaled_z(&fix.dx, &fix.u, &mut fix.wdz);
                axpy_chunks(1.0, &fix.wdz, &mut step.wdz);
                self.unscale(rp, step);
                if amax(&fix.dx).max(amax(&fix.dzeta))
                    <= REFINE_AGAIN * amax(&step.dx).max(amax(&step.dzeta))
                {
                    break;
                }
            }
        }
        for ((ds, u), dz) in step.wds.iter_mut().zip(step.u.iter()).zip(step.wdz.iter()) {
            for k in 0..LANES {
                ds[k] = u[k] - dz[k];
            }
        }
        true
    }

    /// `Δz = W⁻¹ (W Δz)` and `Δs = −r_p − A_K Δx` of `step`.
    fn unscale(&self, rp: &[Lane], step: &mut Step) {
        self.apply_w(&step.wdz, &mut step.dz, true);
        self.mul_a(&step.dx, &mut step.ds);
        for (ds, r) in step.ds.iter_mut().zip(rp) {
            for k in 0..LANES {
                ds[k] = -r[k] - ds[k];
            }
        }
    }

    /// The largest step (up to infinity) keeping both `λ + α d1` and `λ +
    /// α d2` in the cone, over every cone: `W⁻¹ s` and `W z` along a
    /// scaled direction.
    fn step_from_lambda(&self, d1: &[Lane], d2: &[Lane]) -> Real {
        let mut t: Real = 0.0;
        for (k, c) in self.chunks.iter().enumerate() {
            let (l, p) = (&self.lambda[k], &self.prepared[k]);
            t = t
                .max(c.inverse_step(l, p, &d1[k]))
                .max(c.inverse_step(l, p, &d2[k]));
        }
        if t > 0.0 { 1.0 / t } else { Real::INFINITY }
    }

    /// `u += t e` over every cone.
    fn add_identity(&self, u: &mut [Lane], t: Real) {
        for (c, u) in self.chunks.iter().zip(u) {
            c.add_identity(u, t);
        }
    }

    /// `u` moved into the cone's interior: `u + (1 − least) e` when its
    /// smallest eigenvalue `least` is not clearly positive (CVXOPT's rule:
    /// barely inside counts as outside, since a start on the boundary makes
    /// `W` ill-conditioned from the first step).
    fn shift_into_interior(&self, u: &mut [Lane]) {
        let low = self
            .chunks
            .iter()
            .zip(u.iter())
            .map(|(c, u)| c.least(u))
            .fold(Real::INFINITY, Real::min);
        if low <= 1e-8 * (1.0 + amax_chunks(u)) {
            self.add_identity(u, 1.0 - low);
        }
    }
}

/// The primal iterate and its dual: `x`, `ζ`, and the chunked `s`, `z`.
struct Iterate {
    x: Buf<Real>,
    zeta: Buf<Real>,
    s: Buf<Lane>,
    z: Buf<Lane>,
}

impl Iterate {
    /// In program order.
    fn point(&self, ipm: &Ipm<'_>) -> Point {
        Point {
            x: self.x.clone(),
            s: ipm.packed(&vec![0.0; ipm.me], &self.s),
            z: ipm.packed(&self.zeta, &self.z),
        }
    }
}

/// The start: from `warm` (its `s` and `z` moved into the interior by
/// [`WARM_SHIFT`] times `e`) if it fits the program, else CVXOPT's: `x`
/// from `min ½xᵀPx + ½‖A_K x − b‖²` s.t. `A_E x = e`, `s = b − A_K x`, and
/// `z = A_K x_d − b` from the same with `−q` added.
fn start(ipm: &mut Ipm<'_>, q: &[Real], b: &[Lane], warm: Option<&Point>) -> Option<Iterate> {
    let (n, me, nc) = (ipm.n, ipm.me, ipm.chunks.len());
    let rows = ipm.place.len();
    let mut it = match warm {
        Some(w) if w.x.len() == n && w.s.len() == me + rows && w.z.len() == me + rows => {
            let mut s = ipm.chunked(&w.s[me..]);
            let mut z = ipm.chunked(&w.z[me..]);
            ipm.add_identity(&mut s, WARM_SHIFT);
            ipm.add_identity(&mut z, WARM_SHIFT);
            Iterate {
                x: Buf::copied(&w.x),
                zeta: Buf::copied(&w.z[..me]),
                s,
                z,
            }
        }
        _ => {
            if !ipm.linearise_identity() {
                return None;
            }
            let prog = ipm.prog;
            let e = &prog.e_rhs;
            let mut neg_b = Buf::empty();
            neg_b.extend(b.iter().map(|l| l.map(|v| -v)));
            let (mut x, mut zeta) = (Buf::filled(n, 0.0), Buf::filled(me, 0.0));
            if !ipm.solve_x(&Buf::filled(n, 0.0), e, &neg_b, &mut x, &mut zeta) {
                return None;
            }
            let mut s = Buf::filled(nc, ZERO);
            ipm.mul_a(&x, &mut s);
            for (s, b) in s.iter_mut().zip(b) {
                for k in 0..LANES {
                    s[k] = b[k] - s[k];
                }
            }
            let mut neg_q = Buf::empty();
            neg_q.extend(q.iter().map(|v| -v));
            let mut xd = Buf::filled(n, 0.0);
            if !ipm.solve_x(&neg_q, e, &neg_b, &mut xd, &mut zeta) {
                return None;
            }
            let mut z = Buf::filled(nc, ZERO);
            ipm.mul_a(&xd, &mut z);
            for (z, b) in z.iter_mut().zip(b) {
                for k in 0..LANES {
                    z[k] -= b[k];
                }
            }
            Iterate { x, zeta, s, z }
        }
    };
    ipm.shift_into_interior(&mut it.s);
    ipm.shift_into_interior(&mut it.z);
    Some(it)
}

/// Minimises the program from a cold start, or from `warm` (an earlier
/// point of a program with the same structure: its `x` and `ζ`, its `s`
/// and `z` moved into the interior by [`WARM_SHIFT`] times `e`).
///
/// `offset` is the objective's constant term (it does not move the
/// optimum, but the relative gap is measured against the whole objective).
/// When the iterates run off, the normalised point is offered to `accept`
/// with the way it diverged; the solve ends with it if accepted.
///
/// `Err` with the iterations spent when neither an optimum nor an accepted
/// certificate was found.
pub(crate) fn solve(
    prog: &Program,
    offset: Real,
    warm: Option<&Point>,
    options: &Options,
    accept: &mut dyn FnMut(Divergence, &Point) -> bool,
) -> Result<(Found, u32), u32> {
    let Some(mut ipm) = Ipm::new(prog) else {
        return Err(0);
    };
    let (n, me, nc) = (ipm.n, ipm.me, ipm.chunks.len());
    let mut q = Buf::copied(&prog.q_global);
    q.extend_from_slice(&prog.q_local);
    let e = &prog.e_rhs;
    if !(offset.is_finite() && q.iter().chain(&prog.b).chain(e).all(|v| v.is_finite())) {
        return Err(0);
    }
    let b = ipm.chunked(&prog.b);
    let Some(mut it) = start(&mut ipm, &q, &b, warm) else {
        return Err(0);
    };
    let mut work = Kept::<Work>::take();
    work.reset(n, me, nc);
    let Work {
        step,
        affine,
        fix,
        scratch,
        rp,
        rpw,
        rhs,
        rd,
        re,
        px,
    } = &mut *work;
    let mut best = Real::INFINITY;
    // The best iterate that met the loose tolerances (by its worse
    // measure), in case the strict ones are out of reach.
    let mut acceptable: Option<(Real, Point)> = None;
    // The data are of order one, and so is an optimum: iterates beyond
    // PROBE times the data's size are running off.
    let data = 1.0 + amax(&q).max(amax(&prog.b)).max(amax(e));
    let mut spent = 0;
    let (mut probe_x, mut probe_z) = (PROBE * data, PROBE * data);
    for iteration in 0..=options.max_iter {
        spent = iteration;
        let Iterate { x, zeta, s, z } = &mut it;
        // r_p = A_K x + s − b, r_e = A_E x − e, r_d = P x + q + A_Kᵀ z + A_Eᵀ ζ.
        ipm.mul_a(x, rp);
        for ((r, s), b) in rp.iter_mut().zip(s.iter()).zip(&b) {
            for k in 0..LANES {
                r[k] += s[k] - b[k];
            }
        }
        ipm.mul_e(x, re);
        for (r, e) in re.iter_mut().zip(e) {
            *r -= e;
        }
        ipm.mul_p(x, px);
        for ((r, p), q) in rd.iter_mut().zip(px.iter()).zip(&q) {
            *r = p + q;
        }
        ipm.add_mul_t(&ipm.a, z, rd);
        ipm.add_mul_et(zeta, rd);
        let gap = dot_chunks(s, z);
        let xpx = dot(x, px);
        let bz = dot_chunks(&b, z) + dot(e, zeta);
        let primal = 0.5 * xpx + dot(&q, x) + offset;
        let dual = -0.5 * xpx - bz + offset;
        // (Two folds, not one over a chain: a chained iterator costs twice
        // the arithmetic here.)
        let relative = |m: Real, (r, b): (&Real, &Real)| m.max(r.abs() / (1.0 + b.abs()));
        let primal_res = re.iter().zip(e).fold(
            rp.as_flattened()
                .iter()
                .zip(b.as_flattened())
                .fold(0.0, relative),
            relative,
        );
        // Each row and each variable against its own datum, so that a
        // far-away bound (up to the bound cap, in `b` or `q`) loosens only
        // its own row.
        let dual_res = rd
            .iter()
            .zip(&q)
            .map(|(r, q)| r.abs() / (1.0 + q.abs()))
            .fold(0.0, Real::max);
        let feasibility = primal_res.max(dual_res);
        let size = 1.0 + primal.abs().min(dual.abs());
        let relative_gap = gap.max((primal - dual).abs()) / size;
        if !(feasibility.is_finite() && relative_gap.is_finite()) {
            break;
        }
        if feasibility <= options.feas_tol && relative_gap <= options.gap_tol {
            return Ok((Found::Optimal(it.point(&ipm)), iteration));
        }
        let worse = feasibility.max(relative_gap);
        if worse <= options.loose_tol && acceptable.as_ref().is_none_or(|(w, _)| worse < *w) {
            acceptable = Some((worse, it.point(&ipm)));
        }
        let Iterate { x, zeta, s, z } = &mut it;
        // Running off: offer the normalised point as a certificate.
        let (xg, zg) = (amax(x), amax_chunks(z).max(amax(zeta)));
        if xg > probe_x && dot(&q, x) < 0.0 {
            let scale = 1.0 / xg;
            let cand = Point {
                x: x.iter().map(|v| v * scale).collect(),
                s: ipm.packed(
                    &vec![0.0; me],
                    &s.iter().map(|l| l.map(|v| v * scale)).collect::<Vec<_>>(),
                ),
                z: vec![0.0; me + ipm.place.len()],
            };
            if accept(Divergence::Unbounded, &cand) {
                return Ok((Found::Certificate(Divergence::Unbounded, cand), iteration));
            }
            probe_x = xg * PROBE_STEP;
        }
        if zg > probe_z && bz < 0.0 {
            let scale = 1.0 / zg;
            let zs: Vec<Real> = zeta.iter().map(|v| v * scale).collect();
            let cand = Point {
                x: vec![0.0; n],
                s: vec![0.0; me + ipm.place.len()],
                z: ipm.packed(
                    &zs,
                    &z.iter().map(|l| l.map(|v| v * scale)).collect::<Vec<_>>(),
                ),
            };
            if accept(Divergence::Infeasible, &cand) {
                return Ok((Found::Certificate(Divergence::Infeasible, cand), iteration));
            }
            probe_z = zg * PROBE_STEP;
        }
        // Giving up: the iteration limit; iterates running off without a
        // certificate; or residuals growing again after they were small
        // (the normal equations have run out of accuracy).
        if iteration == options.max_iter
            || xg.max(zg) > DIVERGED
            || (feasibility > options.feas_tol && best < 1e-6 && feasibility > 1e3 * best)
        {
            break;
        }
        best = best.min(feasibility);
        if !ipm.linearise(s, z) {
            break;
        }
        ipm.apply_w(rp, rpw, true);
        let mu = gap / ipm.degree as Real;
        // Predictor: d = −λ∘λ, so u = −λ.
        for (u, l) in affine.u.iter_mut().zip(&ipm.lambda) {
            *u = l.map(|v| -v);
        }
        if !ipm.direction(rd, re, rp, rpw, false, 0, affine, fix, scratch) {
            break;
        }
        let lambda = &ipm.lambda;
        let alpha_a = ipm.step_from_lambda(&affine.wds, &affine.wdz).min(1.0);
        // (s + αΔs)ᵀ(z + αΔz), in the scaled space.
        let gap_a: Real = lambda
            .iter()
            .zip(affine.wds.iter().zip(affine.wdz.iter()))
            .map(|(l, (ds, dz))| {
                let (mut a, mut b) = (*l, *l);
                axpy4(alpha_a, ds, &mut a);
                axpy4(alpha_a, dz, &mut b);
                dot4(&a, &b)
            })
            .sum();
        let sigma = (gap_a / gap).clamp(0.0, 1.0).powi(3);
        // Corrector: d = −λ∘λ − (W⁻¹Δs_a)∘(W Δz_a) + σ μ e, and
        // λ ⧵ d = −λ + λ ⧵ (d + λ∘λ).
        for (k, c) in ipm.chunks.iter().enumerate() {
            rhs[k] = c.jordan(&affine.wds[k], &affine.wdz[k]).map(|v| -v);
            c.add_identity(&mut rhs[k], sigma * mu);
            let mut u = c.divide(&ipm.lambda[k], &ipm.prepared[k], &rhs[k]);
            axpy4(-1.0, &ipm.lambda[k], &mut u);
            step.u[k] = u;
        }
        let refine = if mu <= REFINE_MU * data || feasibility <= REFINE_RESIDUAL {
            REFINE_ROUNDS
        } else {
            0
        };
        if !ipm.direction(rd, re, rp, rpw, true, refine, step, fix, scratch) {
            break;
        }
        let alpha = (STEP_FRACTION * ipm.step_from_lambda(&step.wds, &step.wdz)).min(1.0);
        if !(alpha > 1e-10) {
            break;
        }
        axpy(alpha, &step.dx, x);
        axpy(alpha, &step.dzeta, zeta);
        axpy_chunks(alpha, &step.ds, s);
        axpy_chunks(alpha, &step.dz, z);
    }
    match acceptable {
        Some((_, p)) => Ok((Found::Optimal(p), spent)),
        None => Err(spent),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::allocate::clarabel::{Form, Outcome, fast_settings, run_once};

    /// A program of globals only: one block per cone, rows `a` (dense, one
    /// slice per row), right-hand side `b`, quadratic `p` (dense rows) and
    /// linear `q`.
    fn program(cones: &[Cone], a: &[&[Real]], b: &[Real], p: &[&[Real]], q: &[Real]) -> Program {
        let n = q.len();
        let mut prog = Program::new(n, 0);
        let mut row = 0;
        for cone in cones {
            let mut blk = prog.push_block(0, &[*cone]);
            for r in 0..cone.dim() {
                for (c, v) in a[row + r].iter().enumerate() {
                    if *v != 0.0 {
                        blk.a_global(r, c, *v);
                    }
                }
                blk.b(r, b[row + r]);
            }
            row += cone.dim();
        }
        for (r, vals) in p.iter().enumerate() {
            for (c, v) in vals.iter().enumerate() {
                prog.p_global.put(r * n + c, *v);
            }
        }
        prog.q_global.copy_from_slice(q);
        prog
    }

    fn never(_: Divergence, _: &Point) -> bool {
        false
    }

    fn optimum(prog: &Program) -> Point {
        match solve(prog, 0.0, None, &Options::with_limit(MAX_ITER), &mut never) {
            Ok((Found::Optimal(p), _)) => p,
            other => panic!("{other:?}"),
        }
    }

    fn clarabel(prog: &Program, form: Form) -> Point {
        match run_once(prog, fast_settings(form, prog.is_quadratic(), 100)).0 {
            Outcome::Solved { point, .. } => point,
            other => panic!("clarabel: {other:?}"),
        }
    }

    fn close(a: &[Real], b: &[Real], tol: Real) -> bool {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
    }

    /// A small SOCP with a known optimum against clarabel: minimise
    /// `x₀ + x₁` (plus a quadratic term, or not) subject to `‖(x₀ − 1,
    /// x₁ − 2)‖ ≤ 1` and `x₀ ≥ 0.5`.
    #[test]
    fn agrees_with_clarabel_on_a_small_socp() {
        for quadratic in [false, true] {
            // Rows: s = b − A x; SOC: (1, x₀ − 1, x₁ − 2); orthant: x₀ − 0.5.
            let p: &[&[Real]] = if quadratic {
                &[&[2.0, 0.5], &[0.5, 1.0]]
            } else {
                &[]
            };
            let prog = program(
                &[Cone::Soc(3), Cone::Nonneg(1)],
                &[&[0.0, 0.0], &[-1.0, 0.0], &[0.0, -1.0], &[-1.0, 0.0]],
                &[1.0, -1.0, -2.0, -0.5],
                p,
                &[1.0, 1.0],
            );
            let (ours, theirs) = (optimum(&prog), clarabel(&prog, Form::Screw));
            assert!(
                close(&ours.x, &theirs.x, 1e-6),
                "{:?} {:?}",
                ours.x,
                theirs.x
            );
            if !quadratic {
                // The linear one's optimum: the bound x₀ ≥ 0.5 cuts the circle
                // short of its 45° point, so x₀ = 0.5 on the circle.
                assert!(
                    close(&ours.x, &[0.5, 2.0 - 0.75_f64.sqrt()], 1e-8),
                    "{:?}",
                    ours.x
                );
            }
        }
    }

    /// Blocks with locals, equalities coupling them to a global, a
    /// second-order cone and a run of five nonnegative rows (two chunks):
    /// the elimination of the locals and both coupling factors, against
    /// clarabel on the same program.
    ///
    /// `min y + Σ_k ½‖x_k‖² + q_kᵀ x_k` s.t. `Σ_k x_k0 − y = 1`, `‖x_k‖ ≤
    /// y + 2`, and `x_k0 ≥ 0` plus four more copies of it per block.
    #[test]
    fn eliminates_locals_and_equalities_as_clarabel_solves_them() {
        let mut prog = Program::new(1, 1);
        prog.q_global[0] = 1.0;
        prog.e_global.put(0, -1.0);
        prog.e_rhs[0] = 1.0;
        for k in 0..3 {
            let mut blk = prog.push_block(2, &[Cone::Soc(3), Cone::Nonneg(5)]);
            blk.b(0, 2.0);
            blk.a_global(0, 0, -1.0);
            blk.a_local(1, 0, -1.0);
            blk.a_local(2, 1, -1.0);
            for r in 3..8 {
                blk.a_local(r, 0, -1.0 - 0.1 * (r - 3) as Real);
            }
            blk.p_local(0, 0, 1.0);
            blk.p_local(1, 1, 1.0);
            blk.q_local(0, 0.3 * k as Real);
            blk.q_local(1, -0.5);
            blk.e_local(0, 0, 1.0);
        }
        let (ours, theirs) = (optimum(&prog), clarabel(&prog, Form::Contact));
        assert!(
            close(&ours.x, &theirs.x, 1e-6),
            "{:?} {:?}",
            ours.x,
            theirs.x
        );
        // The equality holds, and each cone row is inside.
        let sum: Real = (0..3).map(|k| ours.x[1 + 2 * k]).sum();
        assert!((sum - ours.x[0] - 1.0).abs() < 1e-8);
    }

    /// An infeasible program: the method offers the running-off dual as a
    /// certificate, which the caller checks (here: `Aᵀz = 0`, `z ≥ 0`,
    /// `bᵀz < 0`); refusing every offer, it gives up instead of answering.
    #[test]
    fn offers_an_infeasibility_certificate_and_gives_up_without_one() {
        // x ≥ 1 and x ≤ 0: s = b − A x with rows (−1 + x, −x).
        let prog = program(
            &[Cone::Nonneg(2)],
            &[&[-1.0], &[1.0]],
            &[-1.0, 0.0],
            &[],
            &[1.0],
        );
        let options = Options::with_limit(MAX_ITER);
        assert!(solve(&prog, 0.0, None, &options, &mut never).is_err());
        let mut verifies = |kind: Divergence, p: &Point| {
            let z = &p.z;
            kind == Divergence::Infeasible
                && z.iter().all(|v| *v >= 0.0)
                && (-z[0] + z[1]).abs() <= 1e-9 * (z[0] + z[1])
                && -z[0] < 0.0
        };
        match solve(&prog, 0.0, None, &options, &mut verifies) {
            Ok((Found::Certificate(Divergence::Infeasible, p), _)) => assert!(p.z[0] > 0.5),
            other => panic!("{other:?}"),
        }
    }

    /// An unbounded program (`min −x` over `x ≥ 0`): the offered direction
    /// keeps the rows inside and lowers the objective.
    #[test]
    fn offers_an_unbounded_direction() {
        let prog = program(&[Cone::Nonneg(1)], &[&[-1.0]], &[0.0], &[], &[-1.0]);
        let mut verifies =
            |kind: Divergence, p: &Point| kind == Divergence::Unbounded && p.x[0] > 0.0;
        match solve(
            &prog,
            0.0,
            None,
            &Options::with_limit(MAX_ITER),
            &mut verifies,
        ) {
            Ok((Found::Certificate(Divergence::Unbounded, p), _)) => {
                assert!((p.x[0] - 1.0).abs() < 1e-12)
            }
            other => panic!("{other:?}"),
        }
    }

    /// A warm start from the optimum of a nearby program reaches the new
    /// optimum in fewer iterations than a cold start, and the same answer.
    #[test]
    fn a_warm_start_saves_iterations() {
        let make = |c: Real| {
            program(
                &[Cone::Soc(3), Cone::Nonneg(1)],
                &[&[0.0, 0.0], &[-1.0, 0.0], &[0.0, -1.0], &[-1.0, 0.0]],
                &[1.0, -1.0, -c, -0.5],
                &[],
                &[1.0, 1.0],
            )
        };
        let options = Options::with_limit(MAX_ITER);
        let first = optimum(&make(2.0));
        let next = make(2.05);
        let (Ok((Found::Optimal(cold), cold_it)), Ok((Found::Optimal(warm), warm_it))) = (
            solve(&next, 0.0, None, &options, &mut never),
            solve(&next, 0.0, Some(&first), &options, &mut never),
        ) else {
            panic!("both solve");
        };
        assert!(close(&cold.x, &warm.x, 1e-7), "{:?} {:?}", cold.x, warm.x);
        assert!(warm_it < cold_it, "warm {warm_it}, cold {cold_it}");
    }
}

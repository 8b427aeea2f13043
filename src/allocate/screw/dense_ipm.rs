//! A dense primal-dual interior-point method for the screw path's small
//! cone programs (3 to 7 variables, at most 21 rows).
//!
//! The screw path leaves so few variables that clarabel's time goes almost
//! entirely into its per-solve and per-iteration overhead (setup, sparse
//! factorisation, timers); measured on this machine, a hand-written method
//! on the same 3 variables took about a fifth of clarabel's time. This is
//! that method, kept deliberately narrow:
//!
//! - the program is a block program of globals only (`program.rs` with no
//!   locals and no equalities): minimise `½ xᵀ P x + qᵀ x` subject to
//!   `A x + s = b`, `s ∈ K`, with `K` a product of second-order cones
//!   `{(t, u): t ≥ ‖u‖}` and nonnegative rows;
//! - Mehrotra's predictor-corrector with Nesterov–Todd scaling
//!   (Vandenberghe, *The CVXOPT linear and quadratic cone program
//!   solvers*, 2010, §4 and §7), the Newton system reduced to the normal
//!   equations `(P + Gᵀ G) Δx = r`, `G = W⁻¹ A`, solved by Cholesky and
//!   refined against the unreduced system;
//! - no allocation inside the iteration: every vector lives in one
//!   workspace, sized once per solve (at these sizes allocation would cost
//!   more than the arithmetic).
//! - it only ever *finds an optimum*: it does not detect infeasibility or
//!   unboundedness, and whenever it does not meet its tolerances (a
//!   singular system, a step that stalls, the iteration limit) it returns
//!   `None` and the caller goes to clarabel, which has the homogeneous
//!   embedding and the certificates.
//!
//! Convergence is judged from the original data (`A`, `b`, `P`, `q`), not
//! from the method's own bookkeeping: the primal residual row by row
//! against `1 + |b_k|`, the dual residual against `1 + ‖q‖∞`, below
//! [`FEAS_TOL`], and both the complementarity `sᵀz` and the true duality
//! gap (primal objective minus the dual one, `−½ xᵀPx − bᵀz`) below
//! [`GAP_TOL`] relative to the objective, constant term included. A point
//! that passes is primal and dual feasible to that accuracy with that gap,
//! so by weak duality its objective is within about that of the optimum;
//! the screw
//! path then polishes and verifies the forces as it does clarabel's.

// The kernels below index several slices of one length in step (the
// classic numerical-code form, and the clearest here).
#![allow(clippy::needless_range_loop)]

use crate::allocate::program::{Cone, Program};
use crate::math::Real;

/// Tolerance on the primal and dual residuals, relative to `1 + ‖b‖∞` and
/// `1 + ‖q‖∞` (the data are scaled to order one). The polish that follows
/// removes the residual; what remains of it is at most this in the
/// objective.
pub(crate) const FEAS_TOL: Real = 1e-9;

/// Tolerance on the duality gap `sᵀz`, relative to `1 + |objective|`:
/// tighter than clarabel's 1e-8 on the screw path, since the last
/// iterations cost well under a microsecond each.
pub(crate) const GAP_TOL: Real = 1e-10;

/// The looser tolerance (feasibility and relative gap) of an iterate kept
/// in case the strict ones are out of reach: clarabel's own on the screw
/// path.
const LOOSE_TOL: Real = 1e-8;

/// Iterations before giving up (the method usually needs 7 to 15 on the
/// screw path's programs; a program that needs more goes to clarabel). A
/// smaller [`crate::allocate::Settings::max_iterations`] lowers it.
pub(crate) const MAX_ITER: u32 = 30;

/// How far a warm start's `s` and `z` are moved into the interior (times
/// `e`; the data are of order one). Measured on the reusable bench's load
/// cycles: 1e-3 to 1e-1 all take about 6 iterations where a cold start
/// takes 10; the middle is kept.
pub(crate) const WARM_SHIFT: Real = 1e-2;

/// Iterates beyond this (the program is scaled to order one) mean the
/// program is infeasible or unbounded.
const DIVERGED: Real = 1e12;

/// Rounds of iterative refinement per Newton solve.
const REFINE: usize = 2;

/// Fraction of the distance to the cone boundary a step may go.
const STEP_FRACTION: Real = 0.99;

/// One block of the cone `K`: a second-order cone (first entry the bound)
/// or nonnegative entries, at rows `start..start + dim`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Block {
    start: usize,
    dim: usize,
    soc: bool,
}

/// The data of a small cone program that does not change with the load:
/// `P` (dense, symmetric, column-major), `A` (dense, column-major, `m × n`)
/// and the cone blocks.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct DenseProgram {
    m: usize,
    n: usize,
    p: Vec<Real>,
    a: Vec<Real>,
    blocks: Vec<Block>,
    /// The cone's degree: one per second-order cone, one per nonnegative
    /// entry.
    degree: usize,
}

/// An optimum found by [`DenseProgram::solve`].
#[derive(Clone, Debug)]
pub(crate) struct DenseSolution {
    pub x: Vec<Real>,
    pub s: Vec<Real>,
    pub z: Vec<Real>,
    pub iterations: u32,
}

/// The Nesterov–Todd scaling `W` at an interior pair `(s, z)`, with
/// `W z = W⁻¹ s = λ`: per second-order cone `W = β (2 v vᵀ − J)`,
/// `W⁻¹ = (2 J v vᵀ J − J) / β` with `vᵀ J v = 1`; per nonnegative entry
/// `W = v = sqrt(s / z)`.
struct Scaling {
    v: Vec<Real>,
    /// `β` per block (unused for the orthant).
    beta: Vec<Real>,
}

/// The search direction.
struct Direction {
    dx: Vec<Real>,
    dz: Vec<Real>,
    ds: Vec<Real>,
}

impl Direction {
    fn zeros(m: usize, n: usize) -> Direction {
        Direction {
            dx: vec![0.0; n],
            dz: vec![0.0; m],
            ds: vec![0.0; m],
        }
    }
}

/// Scratch vectors for one Newton solve.
struct Scratch {
    u: Vec<Real>,
    wu: Vec<Real>,
    r1: Vec<Real>,
    r2: Vec<Real>,
    e1: Vec<Real>,
    e2: Vec<Real>,
    cx: Vec<Real>,
    cz: Vec<Real>,
    tm1: Vec<Real>,
    tm2: Vec<Real>,
    tn: Vec<Real>,
}

impl Scratch {
    fn new(m: usize, n: usize) -> Scratch {
        Scratch {
            u: vec![0.0; m],
            wu: vec![0.0; m],
            r1: vec![0.0; n],
            r2: vec![0.0; m],
            e1: vec![0.0; n],
            e2: vec![0.0; m],
            cx: vec![0.0; n],
            cz: vec![0.0; m],
            tm1: vec![0.0; m],
            tm2: vec![0.0; m],
            tn: vec![0.0; n],
        }
    }
}

/// What a Newton step needs from the current point: the scaling, `λ`,
/// `G = W⁻¹ A` and the Cholesky factor of `P + Gᵀ G`.
struct Linearisation {
    w: Scaling,
    lambda: Vec<Real>,
    g: Vec<Real>,
    chol: Vec<Real>,
}

impl DenseProgram {
    /// The dense form of a program of globals only (`None` for a program
    /// with locals or equalities, which this method does not handle).
    pub(crate) fn new(program: &Program) -> Option<DenseProgram> {
        let n = program.globals;
        let m = program.block_rows();
        if n == 0 || program.equalities > 0 || program.blocks.iter().any(|b| b.locals > 0) {
            return None;
        }
        let mut blocks = Vec::with_capacity(program.cones.len());
        let mut start = 0;
        let mut degree = 0;
        for cone in &program.cones {
            let (dim, soc) = match *cone {
                Cone::Soc(dim) if dim >= 1 => (dim, true),
                Cone::Soc(_) => return None,
                Cone::Nonneg(dim) => (dim, false),
            };
            blocks.push(Block { start, dim, soc });
            start += dim;
            degree += if soc { 1 } else { dim };
        }
        if start != m || degree == 0 {
            return None;
        }
        let values = program
            .p_global
            .values
            .iter()
            .chain(&program.a_global.values);
        if values.clone().any(|v| !v.is_finite()) {
            return None;
        }
        // Column-major: A[r, c] at c·m + r, from the row-major blocks.
        let mut a = vec![0.0; m * n];
        for r in 0..m {
            for c in 0..n {
                a[c * m + r] = program.a_global.values[r * n + c];
            }
        }
        Some(DenseProgram {
            m,
            n,
            p: program.p_global.values.clone(),
            a,
            blocks,
            degree,
        })
    }

    /// Minimises `½ xᵀ P x + qᵀ x` subject to `A x + s = b`, `s ∈ K`.
    /// `Err` with the iterations spent unless the tolerances were met (see
    /// the module documentation): the caller then solves with clarabel.
    ///
    /// `warm`, an optimum of the same program under nearby data (the last
    /// control cycle's), is the starting point when given: its `x`, and its
    /// `s` and `z` moved into the interior by [`WARM_SHIFT`] times `e`.
    ///
    /// `offset` is the objective's constant term (the program's objective
    /// is `½ xᵀ P x + qᵀ x + offset`): it does not move the optimum, but
    /// the relative gap is measured against the whole objective.
    pub(crate) fn solve(
        &self,
        b: &[Real],
        q: &[Real],
        offset: Real,
        warm: Option<&DenseSolution>,
        max_iter: u32,
    ) -> Result<DenseSolution, u32> {
        let mut spent = 0;
        let found = self.iterate(b, q, offset, warm, max_iter.min(MAX_ITER), &mut spent);
        found
            .map(|mut f| {
                f.iterations = spent;
                f
            })
            .ok_or(spent)
    }

    /// [`DenseProgram::solve`], counting iterations in `spent`.
    fn iterate(
        &self,
        b: &[Real],
        q: &[Real],
        offset: Real,
        warm: Option<&DenseSolution>,
        max_iter: u32,
        spent: &mut u32,
    ) -> Option<DenseSolution> {
        let (m, n) = (self.m, self.n);
        if b.len() != m
            || q.len() != n
            || !offset.is_finite()
            || b.iter().chain(q).any(|v| !v.is_finite())
        {
            return None;
        }
        let (mut x, mut s, mut z) = match warm {
            Some(w) if w.x.len() == n && w.s.len() == m && w.z.len() == m => {
                let (mut s, mut z) = (w.s.clone(), w.z.clone());
                self.add_identity(&mut s, WARM_SHIFT);
                self.add_identity(&mut z, WARM_SHIFT);
                (w.x.clone(), s, z)
            }
            _ => self.start(b, q)?,
        };
        // The dual residual is judged against the objective's gradient;
        // each primal row against its own right-hand side, so that a
        // far-away bound (up to the bound cap) does not loosen the cone
        // rows.
        let q_scale = 1.0 + amax(q);
        let mut rp = vec![0.0; m];
        let mut rd = vec![0.0; n];
        let mut px = vec![0.0; n];
        let mut scratch = Scratch::new(m, n);
        let mut affine = Direction::zeros(m, n);
        let mut step = Direction::zeros(m, n);
        let mut lin = Linearisation {
            w: Scaling {
                v: vec![0.0; m],
                beta: vec![0.0; self.blocks.len()],
            },
            lambda: vec![0.0; m],
            g: vec![0.0; m * n],
            chol: vec![0.0; n * n],
        };
        let (mut ll, mut rhs, mut t1, mut t2) =
            (vec![0.0; m], vec![0.0; m], vec![0.0; m], vec![0.0; m]);
        let mut best = Real::INFINITY;
        // The last iterate that met clarabel's own tolerances on the screw
        // path (1e-8), taken when the strict ones cannot be reached.
        let mut acceptable = None;
        for it in 0..=max_iter {
            *spent = it;
            // r_p = A x + s − b, r_d = P x + q + Aᵀ z.
            self.mul_a(&x, &mut rp);
            for k in 0..m {
                rp[k] += s[k] - b[k];
            }
            mul(&self.p, n, n, &x, &mut px);
            self.mul_at(&z, &mut rd);
            for k in 0..n {
                rd[k] += px[k] + q[k];
            }
            // The complementarity sᵀz and the true duality gap between the
            // primal objective and the dual one, −½ xᵀPx − bᵀz (they differ
            // by xᵀr_d − zᵀr_p, which large iterates can make large).
            let gap = dot(&s, &z);
            let primal = 0.5 * dot(&x, &px) + dot(q, &x) + offset;
            let dual = -0.5 * dot(&x, &px) - dot(b, &z) + offset;
            let primal_res = rp
                .iter()
                .zip(b)
                .map(|(r, b)| r.abs() / (1.0 + b.abs()))
                .fold(0.0, Real::max);
            let feasibility = primal_res.max(amax(&rd) / q_scale);
            let size = 1.0 + primal.abs().min(dual.abs());
            let relative_gap = gap.max((primal - dual).abs()) / size;
            if !(feasibility.is_finite() && relative_gap.is_finite()) {
                return acceptable;
            }
            let here = || DenseSolution {
                x: x.clone(),
                s: s.clone(),
                z: z.clone(),
                iterations: it,
            };
            if feasibility <= FEAS_TOL && relative_gap <= GAP_TOL {
                return Some(here());
            }
            if feasibility <= LOOSE_TOL && relative_gap <= LOOSE_TOL {
                acceptable = Some(here());
            }
            // Giving up: the iteration limit; iterates running off to
            // infinity (the mark of an infeasible program, whose
            // certificate is clarabel's job); or residuals growing again
            // after they were small (the normal equations have run out of
            // accuracy).
            if it == max_iter
                || amax(&x).max(amax(&z)) > DIVERGED
                || (feasibility > FEAS_TOL && best < 1e-6 && feasibility > 1e3 * best)
            {
                return acceptable;
            }
            best = best.min(feasibility);
            if !self.linearise(&s, &z, &mut lin) {
                return acceptable;
            }
            // Predictor: ds = −λ∘λ.
            self.jordan(&lin.lambda, &lin.lambda, &mut ll);
            for k in 0..m {
                rhs[k] = -ll[k];
            }
            if !self.direction(&lin, &rp, &rd, &rhs, &mut affine, &mut scratch) {
                return acceptable;
            }
            let alpha_a = self
                .max_step(&s, &affine.ds)
                .min(self.max_step(&z, &affine.dz))
                .min(1.0);
            let mu = gap / self.degree as Real;
            let gap_a: Real = (0..m)
                .map(|k| (s[k] + alpha_a * affine.ds[k]) * (z[k] + alpha_a * affine.dz[k]))
                .sum();
            let sigma = (gap_a / gap).clamp(0.0, 1.0).powi(3);
            // Corrector: ds = −λ∘λ − (W⁻¹Δs_a)∘(W Δz_a) + σ μ e.
            self.apply_w(&lin.w, &affine.ds, &mut t1, true);
            self.apply_w(&lin.w, &affine.dz, &mut t2, false);
            self.jordan(&t1, &t2, &mut rhs);
            for k in 0..m {
                rhs[k] = -ll[k] - rhs[k];
            }
            self.add_identity(&mut rhs, sigma * mu);
            if !self.direction(&lin, &rp, &rd, &rhs, &mut step, &mut scratch) {
                return acceptable;
            }
            let alpha = (STEP_FRACTION
                * self.max_step(&s, &step.ds).min(self.max_step(&z, &step.dz)))
            .min(1.0);
            if !(alpha > 1e-10) {
                return acceptable;
            }
            axpy(alpha, &step.dx, &mut x);
            axpy(alpha, &step.ds, &mut s);
            axpy(alpha, &step.dz, &mut z);
        }
        acceptable
    }

    /// The starting point of CVXOPT's `coneqp` (P = 0 there, here the
    /// least-squares systems carry `P`): `x` and `s = b − A x` from
    /// `(P + AᵀA) x = Aᵀ b`, `z = A x_d − b` from `(P + AᵀA) x_d = Aᵀ b − q`,
    /// each then shifted into its cone's interior by a multiple of `e`.
    fn start(&self, b: &[Real], q: &[Real]) -> Option<(Vec<Real>, Vec<Real>, Vec<Real>)> {
        let (m, n) = (self.m, self.n);
        let mut h = self.p.clone();
        for c in 0..n {
            for r in 0..n {
                h[c * n + r] += dot(&self.a[r * m..(r + 1) * m], &self.a[c * m..(c + 1) * m]);
            }
        }
        if !cholesky(&mut h, n) {
            return None;
        }
        let mut x = vec![0.0; n];
        self.mul_at(b, &mut x);
        let mut xd = x.clone();
        for k in 0..n {
            xd[k] -= q[k];
        }
        cholesky_solve(&h, n, &mut x);
        cholesky_solve(&h, n, &mut xd);
        let mut s = vec![0.0; m];
        self.mul_a(&x, &mut s);
        for k in 0..m {
            s[k] = b[k] - s[k];
        }
        let mut z = vec![0.0; m];
        self.mul_a(&xd, &mut z);
        for k in 0..m {
            z[k] -= b[k];
        }
        self.shift_into_interior(&mut s);
        self.shift_into_interior(&mut z);
        Some((x, s, z))
    }

    /// `u` moved into the cone's interior: `u + (1 − least) e` when its
    /// smallest eigenvalue `least` is not clearly positive.
    fn shift_into_interior(&self, u: &mut [Real]) {
        let least = self
            .blocks
            .iter()
            .map(|bl| {
                let ub = &u[bl.start..bl.start + bl.dim];
                if bl.soc {
                    ub[0] - norm(&ub[1..])
                } else {
                    ub.iter().copied().fold(Real::INFINITY, Real::min)
                }
            })
            .fold(Real::INFINITY, Real::min);
        // Barely inside counts as outside (CVXOPT's rule): a start on the
        // boundary makes W ill-conditioned from the first step.
        if least <= 1e-8 * (1.0 + amax(u)) {
            self.add_identity(u, 1.0 - least);
        }
    }

    /// `u += t e`, with `e` the cone's identity.
    fn add_identity(&self, u: &mut [Real], t: Real) {
        for bl in &self.blocks {
            let e = bl.start..bl.start + if bl.soc { 1 } else { bl.dim };
            for k in e {
                u[k] += t;
            }
        }
    }

    /// The scaling, `λ = W z`, `G = W⁻¹ A` and the Cholesky factor of
    /// `P + Gᵀ G` at `(s, z)`; false when a point is not strictly interior
    /// or the system is not positive definite.
    fn linearise(&self, s: &[Real], z: &[Real], lin: &mut Linearisation) -> bool {
        let (m, n) = (self.m, self.n);
        for (i, bl) in self.blocks.iter().enumerate() {
            let r = bl.start..bl.start + bl.dim;
            let (sb, zb) = (&s[r.clone()], &z[r.clone()]);
            let v = &mut lin.w.v[r];
            if bl.soc {
                let (sj, zj) = (soc_det(sb), soc_det(zb));
                if !(sj > 0.0 && zj > 0.0 && sb[0] > 0.0 && zb[0] > 0.0) {
                    return false;
                }
                let (sn, zn) = (sj.sqrt(), zj.sqrt());
                let sz: Real = sb.iter().zip(zb).map(|(a, b)| a * b).sum::<Real>() / (sn * zn);
                let gamma = ((1.0 + sz) / 2.0).sqrt();
                // The scaling point w̄ = (s̄ + J z̄) / (2γ), w̄ᵀ J w̄ = 1, and
                // v = (w̄ + e) / sqrt(2 (w̄₀ + 1)).
                let w0 = (sb[0] / sn + zb[0] / zn) / (2.0 * gamma);
                let scale = (2.0 * (w0 + 1.0)).sqrt();
                v[0] = (w0 + 1.0) / scale;
                for k in 1..bl.dim {
                    v[k] = (sb[k] / sn - zb[k] / zn) / (2.0 * gamma) / scale;
                }
                lin.w.beta[i] = (sn / zn).sqrt();
            } else {
                for k in 0..bl.dim {
                    if !(sb[k] > 0.0 && zb[k] > 0.0) {
                        return false;
                    }
                    v[k] = (sb[k] / zb[k]).sqrt();
                }
            }
        }
        self.apply_w(&lin.w, z, &mut lin.lambda, false);
        for c in 0..n {
            let (col, out) = (&self.a[c * m..(c + 1) * m], &mut lin.g[c * m..(c + 1) * m]);
            self.apply_w(&lin.w, col, out, true);
        }
        for c in 0..n {
            for r in 0..=c {
                let g = dot(&lin.g[r * m..(r + 1) * m], &lin.g[c * m..(c + 1) * m]);
                lin.chol[c * n + r] = self.p[c * n + r] + g;
                lin.chol[r * n + c] = lin.chol[c * n + r];
            }
        }
        cholesky(&mut lin.chol, n)
    }

    /// The Newton direction for the complementarity right-hand side `d`:
    /// with `u = λ ⧵ d`,
    ///
    /// ```text
    /// P Δx + Aᵀ Δz = −r_d,   A Δx − W² Δz = −r_p − W u,   Δs = W u − W² Δz,
    /// ```
    ///
    /// reduced to the normal equations and refined against the unreduced
    /// system while its residual is not at rounding level (the normal
    /// equations lose accuracy as `W` grows ill-conditioned near the
    /// optimum). False when `λ` is not interior.
    fn direction(
        &self,
        lin: &Linearisation,
        rp: &[Real],
        rd: &[Real],
        d: &[Real],
        out: &mut Direction,
        t: &mut Scratch,
    ) -> bool {
        let (m, n) = (self.m, self.n);
        if !self.jordan_div(&lin.lambda, d, &mut t.u) {
            return false;
        }
        self.apply_w(&lin.w, &t.u, &mut t.wu, false);
        for k in 0..n {
            t.r1[k] = -rd[k];
        }
        for k in 0..m {
            t.r2[k] = -rp[k] - t.wu[k];
        }
        let size = 1.0 + amax(&t.r1).max(amax(&t.r2));
        self.reduced(lin, &t.r1, &t.r2, &mut out.dx, &mut out.dz, &mut t.tm1);
        for _ in 0..REFINE {
            // e1 = r1 − (P Δx + Aᵀ Δz), e2 = r2 − (A Δx − W² Δz).
            mul(&self.p, n, n, &out.dx, &mut t.tn);
            self.mul_at(&out.dz, &mut t.e1);
            for k in 0..n {
                t.e1[k] = t.r1[k] - t.tn[k] - t.e1[k];
            }
            self.apply_w(&lin.w, &out.dz, &mut t.tm1, false);
            self.apply_w(&lin.w, &t.tm1, &mut t.tm2, false);
            self.mul_a(&out.dx, &mut t.e2);
            for k in 0..m {
                t.e2[k] = t.r2[k] - t.e2[k] + t.tm2[k];
            }
            if amax(&t.e1).max(amax(&t.e2)) <= 1e-15 * size {
                break;
            }
            self.reduced(lin, &t.e1, &t.e2, &mut t.cx, &mut t.cz, &mut t.tm1);
            axpy(1.0, &t.cx, &mut out.dx);
            axpy(1.0, &t.cz, &mut out.dz);
        }
        self.apply_w(&lin.w, &out.dz, &mut t.tm1, false);
        self.apply_w(&lin.w, &t.tm1, &mut t.tm2, false);
        for k in 0..m {
            out.ds[k] = t.wu[k] - t.tm2[k];
        }
        true
    }

    /// The reduced solve: `H Δx = r1 + Gᵀ W⁻¹ r2`, `Δz = W⁻¹ (G Δx − W⁻¹ r2)`.
    fn reduced(
        &self,
        lin: &Linearisation,
        r1: &[Real],
        r2: &[Real],
        dx: &mut [Real],
        dz: &mut [Real],
        tm: &mut [Real],
    ) {
        let (m, n) = (self.m, self.n);
        self.apply_w(&lin.w, r2, tm, true);
        for c in 0..n {
            dx[c] = r1[c] + dot(&lin.g[c * m..(c + 1) * m], tm);
        }
        cholesky_solve(&lin.chol, n, dx);
        // tm ← G Δx − tm, then Δz = W⁻¹ tm.
        for k in 0..m {
            tm[k] = -tm[k];
        }
        for c in 0..n {
            let g = &lin.g[c * m..(c + 1) * m];
            for k in 0..m {
                tm[k] += g[k] * dx[c];
            }
        }
        self.apply_w(&lin.w, tm, dz, true);
    }

    /// `out = W y`, or `W⁻¹ y` with `inverse`.
    fn apply_w(&self, w: &Scaling, y: &[Real], out: &mut [Real], inverse: bool) {
        for (i, bl) in self.blocks.iter().enumerate() {
            let r = bl.start..bl.start + bl.dim;
            let (v, yb, ob) = (&w.v[r.clone()], &y[r.clone()], &mut out[r]);
            if bl.soc {
                let beta = w.beta[i];
                let j = |k: usize| if k == 0 { 1.0 } else { -1.0 };
                if inverse {
                    // (2 J v ((J v)ᵀ y) − J y) / β
                    let jvy: Real = (0..bl.dim).map(|k| j(k) * v[k] * yb[k]).sum();
                    for k in 0..bl.dim {
                        ob[k] = (2.0 * j(k) * v[k] * jvy - j(k) * yb[k]) / beta;
                    }
                } else {
                    // β (2 v (vᵀ y) − J y)
                    let vy = dot(v, yb);
                    for k in 0..bl.dim {
                        ob[k] = beta * (2.0 * v[k] * vy - j(k) * yb[k]);
                    }
                }
            } else if inverse {
                for k in 0..bl.dim {
                    ob[k] = yb[k] / v[k];
                }
            } else {
                for k in 0..bl.dim {
                    ob[k] = yb[k] * v[k];
                }
            }
        }
    }

    /// The Jordan product `u ∘ v`: `(uᵀv, u₀ v₁ + v₀ u₁)` per second-order
    /// cone, entrywise on the orthant.
    fn jordan(&self, u: &[Real], v: &[Real], out: &mut [Real]) {
        for bl in &self.blocks {
            let r = bl.start..bl.start + bl.dim;
            let (ub, vb, ob) = (&u[r.clone()], &v[r.clone()], &mut out[r]);
            if bl.soc {
                ob[0] = dot(ub, vb);
                for k in 1..bl.dim {
                    ob[k] = ub[0] * vb[k] + vb[0] * ub[k];
                }
            } else {
                for k in 0..bl.dim {
                    ob[k] = ub[k] * vb[k];
                }
            }
        }
    }

    /// The `y` with `λ ∘ y = d`; false when `λ` is not interior.
    fn jordan_div(&self, lambda: &[Real], d: &[Real], out: &mut [Real]) -> bool {
        for bl in &self.blocks {
            let r = bl.start..bl.start + bl.dim;
            let (l, db, ob) = (&lambda[r.clone()], &d[r.clone()], &mut out[r]);
            if bl.soc {
                let det = soc_det(l);
                if !(det > 0.0 && l[0] > 0.0) {
                    return false;
                }
                let l1d1 = dot(&l[1..], &db[1..]);
                let y0 = (l[0] * db[0] - l1d1) / det;
                ob[0] = y0;
                for k in 1..bl.dim {
                    ob[k] = (db[k] - y0 * l[k]) / l[0];
                }
            } else {
                for k in 0..bl.dim {
                    if !(l[k] > 0.0) {
                        return false;
                    }
                    ob[k] = db[k] / l[k];
                }
            }
        }
        true
    }

    /// The largest `α ≥ 0` (up to infinity) with `u + α d` in the cone,
    /// for `u` interior.
    fn max_step(&self, u: &[Real], d: &[Real]) -> Real {
        let mut alpha = Real::INFINITY;
        for bl in &self.blocks {
            let r = bl.start..bl.start + bl.dim;
            let (ub, db) = (&u[r.clone()], &d[r]);
            if bl.soc {
                // (u₀ + α d₀)² − ‖u₁ + α d₁‖² = c + β α + a α², c > 0.
                let a = soc_det(db);
                let beta = 2.0 * (ub[0] * db[0] - dot(&ub[1..], &db[1..]));
                let c = soc_det(ub);
                alpha = alpha.min(first_positive_root(a, beta, c));
                // The line must also not leave through u₀ + α d₀ = 0 (only
                // possible together with a root; kept as a guard).
                if db[0] < 0.0 {
                    alpha = alpha.min(-ub[0] / db[0]);
                }
            } else {
                for k in 0..bl.dim {
                    if db[k] < 0.0 {
                        alpha = alpha.min(-ub[k] / db[k]);
                    }
                }
            }
        }
        alpha
    }

    /// `out = A x`.
    fn mul_a(&self, x: &[Real], out: &mut [Real]) {
        mul(&self.a, self.m, self.n, x, out);
    }

    /// `out = Aᵀ y`.
    fn mul_at(&self, y: &[Real], out: &mut [Real]) {
        let m = self.m;
        for (c, o) in out.iter_mut().enumerate() {
            *o = dot(&self.a[c * m..(c + 1) * m], y);
        }
    }
}

/// `out = M x` for a column-major `rows × cols` matrix.
fn mul(mat: &[Real], rows: usize, cols: usize, x: &[Real], out: &mut [Real]) {
    out.fill(0.0);
    for c in 0..cols {
        let col = &mat[c * rows..(c + 1) * rows];
        for (o, v) in out.iter_mut().zip(col) {
            *o += v * x[c];
        }
    }
}

fn dot(a: &[Real], b: &[Real]) -> Real {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[Real]) -> Real {
    dot(a, a).sqrt()
}

/// `‖a‖∞`, NaN if any entry is NaN.
fn amax(a: &[Real]) -> Real {
    a.iter().fold(0.0, |m: Real, v| {
        if v.is_nan() || m.is_nan() {
            Real::NAN
        } else {
            m.max(v.abs())
        }
    })
}

/// `y += α x`.
fn axpy(alpha: Real, x: &[Real], y: &mut [Real]) {
    for (y, x) in y.iter_mut().zip(x) {
        *y += alpha * x;
    }
}

/// In place: the lower Cholesky factor `L` of a symmetric positive definite
/// column-major `n × n` matrix (its lower triangle overwritten); false when
/// a pivot is not positive.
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

/// `u₀² − ‖u₁‖²`.
fn soc_det(u: &[Real]) -> Real {
    // (u₀ − ‖u₁‖)(u₀ + ‖u₁‖): no cancellation near the boundary.
    let r = norm(&u[1..]);
    (u[0] - r) * (u[0] + r)
}

/// The smallest positive root of `a α² + b α + c` with `c > 0` (infinity
/// when it stays positive for every `α > 0`).
fn first_positive_root(a: Real, b: Real, c: Real) -> Real {
    if a == 0.0 {
        return if b < 0.0 { -c / b } else { Real::INFINITY };
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return Real::INFINITY; // a > 0 here: positive everywhere
    }
    // Stable roots: q = −(b + sign(b) √disc)/2, roots q/a and c/q.
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    [q / a, if q != 0.0 { c / q } else { Real::INFINITY }]
        .into_iter()
        .filter(|r| *r > 0.0)
        .fold(Real::INFINITY, Real::min)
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

    /// The NT scaling's defining identity `W z = W⁻¹ s`, `W W⁻¹ = I`, and
    /// the Jordan division undoing the product.
    #[test]
    fn nesterov_todd_scaling_maps_z_and_s_to_the_same_point() {
        let program = DenseProgram::new(&program(
            &[Cone::Soc(4), Cone::Nonneg(1)],
            &[&[1.0], &[0.0], &[0.0], &[0.0], &[1.0]],
            &[0.0; 5],
            &[],
            &[0.0],
        ))
        .unwrap();
        let s = [2.0, 0.3, -0.7, 1.1, 0.4];
        let z = [1.5, -0.2, 0.9, 0.1, 3.0];
        let mut lin = Linearisation {
            w: Scaling {
                v: vec![0.0; 5],
                beta: vec![0.0; 2],
            },
            lambda: vec![0.0; 5],
            g: vec![0.0; 5],
            chol: vec![0.0; 1],
        };
        assert!(program.linearise(&s, &z, &mut lin));
        let mut rhs = [0.0; 5];
        program.apply_w(&lin.w, &s, &mut rhs, true);
        let diff = lin.lambda.iter().zip(&rhs).map(|(a, b)| (a - b).abs());
        assert!(
            diff.fold(0.0, Real::max) < 1e-14,
            "{:?} {rhs:?}",
            lin.lambda
        );
        let y = [0.1, 0.2, 0.3, 0.4, 0.5];
        let (mut wy, mut back) = ([0.0; 5], [0.0; 5]);
        program.apply_w(&lin.w, &y, &mut wy, true);
        program.apply_w(&lin.w, &wy, &mut back, false);
        assert!(amax(&back.iter().zip(&y).map(|(a, b)| a - b).collect::<Vec<_>>()) < 1e-14);
        let mut l = [0.0; 5];
        program.jordan(&lin.lambda, &y, &mut l);
        let mut y2 = [0.0; 5];
        assert!(program.jordan_div(&lin.lambda, &l, &mut y2));
        assert!(amax(&y2.iter().zip(&y).map(|(a, b)| a - b).collect::<Vec<_>>()) < 1e-13);
    }

    /// The step to the boundary: on it, not beyond.
    #[test]
    fn max_step_lands_on_the_cone_boundary() {
        let program = DenseProgram::new(&program(
            &[Cone::Soc(3)],
            &[&[1.0], &[0.0], &[0.0]],
            &[0.0; 3],
            &[],
            &[0.0],
        ))
        .unwrap();
        let u = [1.0, 0.2, 0.1];
        let d = [-0.3, 1.0, 0.5];
        let alpha = program.max_step(&u, &d);
        let on: Vec<Real> = u.iter().zip(&d).map(|(u, d)| u + alpha * d).collect();
        assert!(alpha.is_finite() && alpha > 0.0);
        assert!(soc_det(&on).abs() < 1e-12 && on[0] > 0.0, "{on:?}");
        assert_eq!(program.max_step(&u, &[1.0, 0.0, 0.0]), Real::INFINITY);
    }

    /// A small SOCP with a known optimum against clarabel: minimise
    /// `x₀ + x₁` subject to `‖(x₀ − 1, x₁ − 2)‖ ≤ 1` and `x₀ ≥ 0.5`.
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
            let dense = DenseProgram::new(&prog).unwrap();
            let ours = dense
                .solve(&prog.b, &prog.q_global, 0.0, None, MAX_ITER)
                .unwrap();
            let (outcome, _) = run_once(&prog, fast_settings(Form::Screw, quadratic, 100));
            let Outcome::Solved { point, .. } = outcome else {
                panic!("clarabel: {outcome:?}");
            };
            for k in 0..2 {
                assert!(
                    (ours.x[k] - point.x[k]).abs() < 1e-6,
                    "{:?} {:?}",
                    ours.x,
                    point.x
                );
            }
        }
    }

    /// An infeasible program is not "solved": the method gives up.
    #[test]
    fn gives_up_on_an_infeasible_program() {
        // x ≥ 1 and x ≤ 0.
        let prog = program(
            &[Cone::Nonneg(2)],
            &[&[-1.0], &[1.0]],
            &[-1.0, 0.0],
            &[],
            &[1.0],
        );
        let dense = DenseProgram::new(&prog).unwrap();
        assert!(
            dense
                .solve(&prog.b, &prog.q_global, 0.0, None, MAX_ITER)
                .is_err()
        );
    }
}

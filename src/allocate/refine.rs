//! Refining a polished optimum on its active set, where the polish cost
//! objective or the forces dwarf the load ([`worth_refining`]).
//!
//! The polish ([`super::polish`]) makes an interior-point answer exactly
//! feasible by the least move. Near the friction a load just needs (μ
//! within a few per cent of the least μ that holds it), the forces are
//! hundreds to millions of times the load, and the feasible set is thin:
//! restoring a cone violation of 1e-10 then costs squeeze of the order of
//! 1e-10 times that amplification. Measured: a `min_force_norm` grasp 1 %
//! above its critical friction came out 5.9e-8 above the optimum after the
//! polish (1.5e-7 through the fallback), one 0.01 % above by 4.5e-4 on a
//! clarabel answer that had stalled; the interior-point methods themselves
//! cannot go further (clarabel stalls at "almost solved" there).
//!
//! This step goes the rest of the way with Newton's method on the optimality
//! conditions of the program restricted to the answer's active set: the
//! contacts at zero stay there, a contact on its cone's boundary keeps
//! `‖(a1, a2, b)‖² = n²` as an equality, an active bound, agent row or
//! largest normal force (`min_max_normal`) holds with equality, and
//! equilibrium holds. On the scaled local variables `z` with multipliers
//! `y`, each step solves the regularised system
//!
//! ```text
//! [ W + δI   Jᵀ  ] [dz]     [∇f + Jᵀ y]
//! [ J       −δI  ] [dy] = − [   c(z)  ]
//! ```
//!
//! with `W` the Hessian of the Lagrangian (the objective's, plus each cone
//! equality's multiplier times `diag(−1, 1, 1, 1)`), and converges
//! quadratically from the polished point, which is within the solver's
//! tolerance of the answer.
//!
//! It can only improve an answer: its point is polished and checked like any
//! other, and it replaces the polished answer only if the independent check
//! passes and its objective is lower. Any feasible point has an objective at
//! least the optimum's, so a lower one is nearer to it.

use nalgebra::{DMatrix, DVector, SVector};

use super::polish::ACTIVE;
use super::settings::Objective;
use super::verify::{CONE_TOL, EQUILIBRIUM_TOL, ForceCheck};
use crate::math::Real;
use crate::scaled::{AgentRow, Local, ScaledContact};

/// Refinement runs when the polish raised the objective by more than this
/// fraction of it: below, the answer is already well inside the 1e-7 we
/// promise and a Newton solve would cost time for nothing. (At 1e-9, with
/// [`AMPLIFIED`] at 10, low-friction grasps with forces 10 to 25 times
/// their load took 1.6 to 2.9 times as long, for gains of at most 4e-9.)
pub(crate) const TRIGGER: Real = 1e-8;

/// The refinement is dense: above this many unknowns (variables and active
/// constraints) it is not tried (a near-critical grasp with more than about
/// a hundred loaded contacts), and the polished answer stands.
const MAX_UNKNOWNS: usize = 600;

/// Newton steps at most; it converges in three to six from a polished point.
const MAX_STEPS: usize = 30;

/// The arithmetic (floating-point operations, counted as dense kernels cost
/// them) that all the refinements of one answer may spend: about 0.1 s on
/// this project's machine. A dense factorisation of `u` unknowns costs
/// `u³ / 1.5`, so a refinement of a hundred unknowns gets all the steps it
/// asks for (it converges in three to six) many times over, one near
/// [`MAX_UNKNOWNS`] two. Without it, a 400-contact grasp with a hundred
/// contacts at their lower bounds ran 4 starts × 4 rounds × 30 steps of
/// 600 × 600 factorisations: 20 s for one solve, for an objective 1.3e-8
/// lower than the polished answer's (at 1e9 it took 0.53 s and gained
/// nothing; at 3e8 the solve takes 0.16 s, `cargo bench`'s
/// `allocator/large_refined/400`).
const WORK: Real = 3e8;

/// What is left of a [`WORK`] budget.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Work(Real);

impl Work {
    /// A full budget.
    pub(crate) fn new() -> Work {
        Work(WORK)
    }

    /// Spends `flops` if that much is left (true), else spends nothing.
    fn spend(&mut self, flops: Real) -> bool {
        let ok = flops <= self.0;
        if ok {
            self.0 -= flops;
        }
        ok
    }
}

/// A refined point is kept only if it passes the independent check with
/// this fraction of its tolerances: near critical friction an objective
/// can fall by the amplification times whatever violation a check
/// forgives, so the refinement must not spend the check's tolerance.
const PROOF: Real = 1e-3;

/// An engine's unpolished answer is kept with at most this fraction of the
/// check's tolerances, and with less as its forces grow past the load
/// ([`raw_fraction`]).
const TRUSTED: Real = 1e-2;

/// The fraction of the check's tolerances an engine's unpolished answer is
/// kept with, for forces `amplification` times the load's force scale: a
/// violation moves the objective by up to the amplification times it, so
/// `10 / amplification` (1e-8 of the objective at most), from [`PROOF`] to
/// [`TRUSTED`]. Its own rounding (balance to 1.3e-12 with forces 1e3
/// times the load) is then no bar.
pub(crate) fn raw_fraction(amplification: Real) -> Real {
    (10.0 / amplification).clamp(PROOF, TRUSTED)
}

/// Whether a point's check passes with `fraction` of each tolerance
/// ([`PROOF`] for a refined point, [`TRUSTED`] where it applies).
pub(crate) fn verified_within(check: &ForceCheck, fraction: Real) -> bool {
    check.equilibrium <= fraction * EQUILIBRIUM_TOL
        && check.cone <= fraction * CONE_TOL
        && check.agents <= fraction * CONE_TOL
}

/// Whether a refined point's check is clean enough to keep it (see
/// [`PROOF`]).
pub(crate) fn refined_verified(check: &ForceCheck) -> bool {
    verified_within(check, PROOF)
}

/// Refinement also runs when the largest normal force exceeds this many
/// times the load's force scale (within about 1 % of critical friction):
/// the amplification of an engine's error grows with it, and the engine's
/// answer itself may be off (clarabel stalls there with a gap of up to
/// 1e-3), so that the polish's cost alone does not show it.
pub(crate) const AMPLIFIED: Real = 100.0;

/// Whether to try [`refine`]: when the polish raised the objective from
/// `before` (the engine's answer) to `after` by more than [`TRIGGER`] of
/// it, or the largest normal force `top` (N) is [`AMPLIFIED`] times
/// `force_scale` (N, the load's).
pub(crate) fn worth_refining(before: Real, after: Real, top: Real, force_scale: Real) -> bool {
    after - before > TRIGGER * after.abs() || top > AMPLIFIED * force_scale
}

/// The scaled program a refinement works on: the contacts, the agents'
/// rows, the scaled load and the objective.
#[derive(Clone, Copy)]
pub(crate) struct Scaled<'c> {
    pub contacts: &'c [ScaledContact],
    pub rows: &'c [AgentRow],
    pub wrench: SVector<Real, 6>,
    pub objective: Objective,
}

/// An agent row's value `Σ_i d_i · (f_i / F)` at locals `x`.
fn row_value(contacts: &[ScaledContact], row: &AgentRow, x: &[Local]) -> Real {
    row.terms
        .iter()
        .map(|(i, d)| contacts[*i].force_coefficients(d).dot(&x[*i]))
        .sum()
}

/// One active constraint of the restricted program.
#[derive(Clone, Copy, Debug)]
enum Active {
    /// `½ (a1² + a2² + b² − n²) = 0` for contact `i`.
    Cone(usize),
    /// `n_i = value`.
    Bound(usize, Real),
    /// Agent row `r` at its bound.
    Row(usize),
    /// `n_i = t` (the largest normal force, `min_max_normal`).
    Top(usize),
}

/// The restricted program at a polished point.
struct Restricted<'c> {
    ctx: Scaled<'c>,
    /// For each contact, the index of its first variable (`None`: fixed at
    /// zero) and its coordinates among `n, a1, a2, b`.
    slots: Vec<Option<(usize, Vec<usize>)>>,
    /// The index of `t` (`min_max_normal`).
    top: Option<usize>,
    vars: usize,
    active: Vec<Active>,
}

impl Restricted<'_> {
    fn at<'c>(ctx: Scaled<'c>, x: &[Local]) -> Restricted<'c> {
        let scale = x.iter().map(|v| v[0]).fold(1.0, Real::max);
        let eta = ACTIVE * scale;
        let mut slots = Vec::with_capacity(x.len());
        let mut vars = 0;
        let mut active = Vec::new();
        for (i, (c, v)) in ctx.contacts.iter().zip(x).enumerate() {
            if v[0] <= eta && c.lo == 0.0 {
                slots.push(None);
                continue;
            }
            let mask = c.kind.mask();
            let coords: Vec<usize> = (0..4).filter(|&k| mask[k] != 0.0).collect();
            let d = (v[1] * v[1] + v[2] * v[2] + v[3] * v[3]).sqrt();
            if coords.len() > 1 && v[0] - d < eta {
                active.push(Active::Cone(i));
            }
            if v[0] - c.lo < eta {
                active.push(Active::Bound(i, c.lo));
            } else if let Some(hi) = c.hi.filter(|hi| hi - v[0] < eta) {
                active.push(Active::Bound(i, hi));
            }
            slots.push(Some((vars, coords.clone())));
            vars += coords.len();
        }
        for (r, row) in ctx.rows.iter().enumerate() {
            let value = row_value(ctx.contacts, row, x);
            if value > row.bound - eta {
                active.push(Active::Row(r));
            }
        }
        let top = (ctx.objective == Objective::MinMaxNormal).then(|| {
            let t = x.iter().map(|v| v[0]).fold(Real::NEG_INFINITY, Real::max);
            for (i, v) in x.iter().enumerate() {
                if slots[i].is_some() && v[0] > t - eta {
                    active.push(Active::Top(i));
                }
            }
            vars
        });
        Restricted {
            ctx,
            slots,
            top,
            vars: vars + usize::from(top.is_some()),
            active,
        }
    }

    /// Corrects the active set at the refined locals `x` with multipliers
    /// `y`: what `x` breaks joins, what has a multiplier of the wrong sign
    /// (beyond rounding) leaves. Whether anything changed.
    fn revise(&mut self, x: &[Local], y: &DVector<Real>) -> bool {
        let ctx = self.ctx;
        let scale = x.iter().map(|v| v[0]).fold(1.0, Real::max);
        let eta = 1e-15 * scale;
        let ymax = y.amax();
        let before = self.active.len();
        // Signs: every constraint is `g ≤ 0` written as `c = ±g`; the
        // Lagrangian `f + yᵀc` needs the `g`-multiplier nonnegative.
        let mut kept = Vec::with_capacity(self.active.len());
        let mut dropped = false;
        for (a, act) in self.active.iter().enumerate() {
            let ya = y[6 + a];
            let sign = match *act {
                Active::Bound(i, value) if value == ctx.contacts[i].lo => -1.0,
                _ => 1.0,
            };
            if sign * ya < -1e-9 * ymax {
                dropped = true;
            } else {
                kept.push(*act);
            }
        }
        self.active = kept;
        let has = |active: &[Active], f: &dyn Fn(&Active) -> bool| active.iter().any(f);
        let mut added = false;
        for (i, (c, v)) in ctx.contacts.iter().zip(x).enumerate() {
            if self.slots[i].is_none() {
                continue;
            }
            let d = (v[1] * v[1] + v[2] * v[2] + v[3] * v[3]).sqrt();
            if d > v[0] + eta && !has(&self.active, &|a| matches!(a, Active::Cone(j) if *j == i)) {
                self.active.push(Active::Cone(i));
                added = true;
            }
            let bound = if v[0] < c.lo - eta {
                Some(c.lo)
            } else {
                c.hi.filter(|hi| v[0] > hi + eta)
            };
            if let Some(b) = bound {
                if !has(
                    &self.active,
                    &|a| matches!(a, Active::Bound(j, _) if *j == i),
                ) {
                    self.active.push(Active::Bound(i, b));
                    added = true;
                }
            }
        }
        for (r, row) in ctx.rows.iter().enumerate() {
            let value = row_value(ctx.contacts, row, x);
            if value > row.bound + eta
                && !has(&self.active, &|a| matches!(a, Active::Row(j) if *j == r))
            {
                self.active.push(Active::Row(r));
                added = true;
            }
        }
        if self.top.is_some() {
            let top = self.active.iter().find_map(|a| match a {
                Active::Top(i) => Some(x[*i][0]),
                _ => None,
            });
            if let Some(top) = top {
                for (i, v) in x.iter().enumerate() {
                    if self.slots[i].is_some()
                        && v[0] > top + eta
                        && !has(&self.active, &|a| matches!(a, Active::Top(j) if *j == i))
                    {
                        self.active.push(Active::Top(i));
                        added = true;
                    }
                }
            }
        }
        dropped || added || self.active.len() != before
    }

    fn rows(&self) -> usize {
        6 + self.active.len()
    }

    /// The unknowns `z` of locals `x` (and `t`, the largest normal force).
    fn pack(&self, x: &[Local]) -> DVector<Real> {
        let mut z = DVector::zeros(self.vars);
        for (slot, v) in self.slots.iter().zip(x) {
            if let Some((at, coords)) = slot {
                for (j, &k) in coords.iter().enumerate() {
                    z[at + j] = v[k];
                }
            }
        }
        if let Some(t) = self.top {
            z[t] = x.iter().map(|v| v[0]).fold(Real::NEG_INFINITY, Real::max);
        }
        z
    }

    /// Locals `x` with the unknowns `z` written in.
    fn unpack(&self, z: &DVector<Real>, x: &mut [Local]) {
        for (slot, v) in self.slots.iter().zip(x.iter_mut()) {
            if let Some((at, coords)) = slot {
                for (j, &k) in coords.iter().enumerate() {
                    v[k] = z[at + j];
                }
            }
        }
    }

    /// The variable index of contact `i`'s coordinate `k`, if it has one.
    fn var(&self, i: usize, k: usize) -> Option<usize> {
        let (at, coords) = self.slots[i].as_ref()?;
        coords.iter().position(|&c| c == k).map(|j| at + j)
    }

    /// The objective's gradient and Hessian (diagonal) at `z`.
    fn objective(&self, z: &DVector<Real>) -> (DVector<Real>, DVector<Real>) {
        let mut g = DVector::zeros(self.vars);
        let mut h = DVector::zeros(self.vars);
        for (i, c) in self.ctx.contacts.iter().enumerate() {
            match self.ctx.objective {
                Objective::MinNormalSum => {
                    if let Some(n) = self.var(i, 0) {
                        g[n] = 1.0;
                    }
                }
                Objective::MinMaxNormal => {}
                Objective::MinForceNorm => {
                    // ‖f / F‖² = n² + μ'² (a1² + a2²).
                    for (k, w) in [(0, 1.0), (1, c.mu * c.mu), (2, c.mu * c.mu)] {
                        if let Some(j) = self.var(i, k) {
                            g[j] = 2.0 * w * z[j];
                            h[j] = 2.0 * w;
                        }
                    }
                }
            }
        }
        if let Some(t) = self.top {
            g[t] = 1.0;
        }
        (g, h)
    }

    /// The constraints `c(z)` and their Jacobian.
    fn constraints(&self, z: &DVector<Real>) -> (DVector<Real>, DMatrix<Real>) {
        let ctx = self.ctx;
        let mut c = DVector::zeros(self.rows());
        let mut jac = DMatrix::zeros(self.rows(), self.vars);
        let w = ctx.wrench;
        for r in 0..6 {
            c[r] = w[r];
        }
        for (i, contact) in ctx.contacts.iter().enumerate() {
            let g = contact.columns();
            for k in 0..4 {
                if let Some(j) = self.var(i, k) {
                    for r in 0..6 {
                        c[r] += g[(r, k)] * z[j];
                        jac[(r, j)] = g[(r, k)];
                    }
                }
            }
        }
        for (a, act) in self.active.iter().enumerate() {
            let r = 6 + a;
            match *act {
                Active::Cone(i) => {
                    for k in 0..4 {
                        if let Some(j) = self.var(i, k) {
                            let s = if k == 0 { -1.0 } else { 1.0 };
                            c[r] += 0.5 * s * z[j] * z[j];
                            jac[(r, j)] = s * z[j];
                        }
                    }
                }
                Active::Bound(i, value) => {
                    if let Some(j) = self.var(i, 0) {
                        c[r] = z[j] - value;
                        jac[(r, j)] = 1.0;
                    }
                }
                Active::Row(row) => {
                    let row = &ctx.rows[row];
                    c[r] = -row.bound;
                    for (i, d) in &row.terms {
                        let coef = ctx.contacts[*i].force_coefficients(d);
                        for k in 0..4 {
                            if let Some(j) = self.var(*i, k) {
                                c[r] += coef[k] * z[j];
                                jac[(r, j)] += coef[k];
                            }
                        }
                    }
                }
                Active::Top(i) => {
                    if let (Some(j), Some(t)) = (self.var(i, 0), self.top) {
                        c[r] = z[j] - z[t];
                        jac[(r, j)] = 1.0;
                        jac[(r, t)] = -1.0;
                    }
                }
            }
        }
        (c, jac)
    }

    /// The Lagrangian's Hessian: the objective's plus, per cone equality,
    /// its multiplier times `diag(−1, 1, 1, 1)`.
    fn hessian(&self, objective: &DVector<Real>, y: &DVector<Real>) -> DMatrix<Real> {
        let mut w = DMatrix::from_diagonal(objective);
        for (a, act) in self.active.iter().enumerate() {
            if let Active::Cone(i) = *act {
                for k in 0..4 {
                    if let Some(j) = self.var(i, k) {
                        w[(j, j)] += if k == 0 { -y[6 + a] } else { y[6 + a] };
                    }
                }
            }
        }
        w
    }
}

/// Newton's method on the restricted program's optimality conditions (see
/// the module docs) from the engine's locals `raw`, within the solver's
/// tolerance of the optimum: the refined locals, not yet polished or
/// checked; `None` when the program is too large or the iteration breaks
/// down. The active set is the one at `raw`, corrected after each solve:
/// a constraint the solution breaks joins it, one whose multiplier has the
/// wrong sign leaves it, up to [`ROUNDS`] times.
pub(crate) fn refine(
    ctx: Scaled<'_>,
    raw: &[Local],
    damped: bool,
    work: &mut Work,
) -> Option<Vec<Local>> {
    let mut prog = Restricted::at(ctx, raw);
    let mut z = prog.pack(raw);
    for _ in 0..ROUNDS {
        let y = newton(&prog, &mut z, damped, work)?;
        let mut x = raw.to_vec();
        prog.unpack(&z, &mut x);
        if !prog.revise(&x, &y) {
            return Some(x);
        }
    }
    let mut x = raw.to_vec();
    prog.unpack(&z, &mut x);
    Some(x)
}

/// Active-set corrections at most.
const ROUNDS: usize = 4;

/// Newton steps on the restricted program from `z` (moved to the point of
/// least `‖F‖` found); its multipliers there. Each step is the Newton
/// direction of the optimality conditions `F(z, y) = (∇f + Jᵀ y, c) = 0`
/// (the system in the module docs is its exact Jacobian, regularised);
/// `damped`: shortened by halving until `‖F‖` falls (from multipliers that
/// are only a least-squares guess, a full step can overshoot by orders of
/// magnitude), else taken in full (which, measured, converges where the
/// damped steps crawl along a narrow valley of `‖F‖`). It stops, at the
/// best point so far, when `work` runs out.
fn newton(
    prog: &Restricted<'_>,
    z: &mut DVector<Real>,
    damped: bool,
    work: &mut Work,
) -> Option<DVector<Real>> {
    let (n, m) = (prog.vars, prog.rows());
    if n == 0 || n + m > MAX_UNKNOWNS {
        return None;
    }
    let (nf, mf) = (n as Real, m as Real);
    // The dense kernels' costs: J Jᵀ and its factor; one residual (the
    // constraints' Jacobian and Jᵀ y); one Newton step's matrix and factor.
    let (start, residual_cost) = (mf * mf * nf + mf * mf * mf / 3.0, 4.0 * nf * mf + nf * nf);
    let step_cost = (nf + mf).powi(3) / 1.5 + nf * nf + 2.0 * nf * mf;
    if !work.spend(start + residual_cost) {
        return None;
    }
    // First multipliers: least squares on stationarity, (J Jᵀ) y = −J ∇f.
    let (_, jac) = prog.constraints(z);
    let (grad, _) = prog.objective(z);
    let mut jjt = &jac * jac.transpose();
    let reg = 1e-14 * jjt.trace().max(1e-300);
    for d in 0..m {
        jjt[(d, d)] += reg;
    }
    let mut y = jjt.cholesky()?.solve(&(-(&jac * &grad)));
    // F(z, y), stacked.
    let residual = |z: &DVector<Real>, y: &DVector<Real>| {
        let (c, jac) = prog.constraints(z);
        let (grad, _) = prog.objective(z);
        let mut f = DVector::zeros(n + m);
        f.rows_mut(0, n).copy_from(&(grad + jac.transpose() * y));
        f.rows_mut(n, m).copy_from(&c);
        f
    };
    let mut now = residual(z, &y).norm();
    let mut best = (now, z.clone(), y.clone());
    for _ in 0..MAX_STEPS {
        if !work.spend(step_cost) {
            break;
        }
        let (_, jac) = prog.constraints(z);
        let (_, hess) = prog.objective(z);
        let w = prog.hessian(&hess, &y);
        let delta = 1e-12 * w.amax().max(jac.amax()).max(1.0);
        let mut k = DMatrix::zeros(n + m, n + m);
        k.view_mut((0, 0), (n, n)).copy_from(&w);
        k.view_mut((n, 0), (m, n)).copy_from(&jac);
        k.view_mut((0, n), (n, m)).copy_from(&jac.transpose());
        for d in 0..n {
            k[(d, d)] += delta;
        }
        for d in n..n + m {
            k[(d, d)] -= delta;
        }
        let rhs = -residual(z, &y);
        let Some(step) = k
            .lu()
            .solve(&rhs)
            .filter(|s| s.iter().all(|v| v.is_finite()))
        else {
            break;
        };
        let mut alpha = 1.0;
        let mut taken = false;
        for _ in 0..40 {
            if !work.spend(residual_cost) {
                break;
            }
            let (tz, ty) = (&*z + step.rows(0, n) * alpha, &y + step.rows(n, m) * alpha);
            let trial = residual(&tz, &ty).norm();
            if !damped || trial < (1.0 - 1e-4 * alpha) * now {
                (*z, y, now) = (tz, ty, trial);
                taken = true;
                break;
            }
            alpha *= 0.5;
        }
        if now < best.0 {
            best = (now, z.clone(), y.clone());
        }
        if !taken || !now.is_finite() || alpha * step.rows(0, n).amax() <= 1e-15 * z.amax().max(1.0)
        {
            break;
        }
    }
    *z = best.1;
    Some(best.2)
}

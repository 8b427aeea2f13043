//! The general path for the linear objectives, solved in wrench space: the
//! dual of the contact-force program.
//!
//! With `G_i` contact `i`'s block of the scaled grasp matrix
//! ([`crate::scaled::ScaledContact::columns`]) and `e_n` its normal-force
//! coordinate, the program
//!
//! ```text
//! min Σ c n_i   s.t.  Σ G_i x_i = −w,  x_i ∈ K_i,  lo_i ≤ n_i ≤ hi_i   (and n_i ≤ z for min_max)
//! ```
//!
//! has the dual, in a twist `λ` (six numbers, the power pairing with
//! wrenches) and bound multipliers `α, β, ρ ≥ 0`,
//!
//! ```text
//! max wᵀλ + Σ lo_i α_i − Σ hi_i β_i
//! s.t. c e_n + G_iᵀλ + (β_i − α_i + ρ_i) e_n ∈ K_i      (every contact)
//!      Σ ρ_i = 1                                       (min_max_normal only)
//! ```
//!
//! An agent's limit rows `Σ_i ĉ_i · x_i ≤ u` (`crate::scaled::AgentRow`)
//! add a multiplier `μ ≥ 0` each: `+ μ ĉ_i` inside each of its contacts'
//! cone constraints and `− u μ` in the objective.
//!
//! In the block form of `program.rs`: `λ` are the six globals, each
//! contact a block whose locals are its multipliers, whose rows are its
//! cone (then one nonnegative row per multiplier), and `Σ ρ = 1` the one
//! coupling equality; an agent with limits is one block of all its
//! contacts' cones and multipliers ([`super::groups`]). The contact forces are the cone rows' duals; when
//! the primal is infeasible the dual is unbounded, and the unbounded
//! direction's `λ` is the escape twist. Measured against the primal form
//! on the same problems: 13 to 18 % faster at every size from 3 to 64
//! contacts.

use crate::allocate::clarabel::Outcome;
use crate::allocate::conclude::{self, Context};
use crate::allocate::general::groups::Groups;
use crate::allocate::program::{Cone, Point, Program};
use crate::allocate::settings::Objective;
use crate::allocate::solution::{SolverTrouble, Status};
use crate::math::Real;
use crate::scaled::{Kind, Local, ScaledContact};

/// The wrench-space program of one problem.
#[derive(Clone, Debug)]
pub(crate) struct WrenchSpace {
    pub program: Program,
    /// Which block each contact is in.
    groups: Groups,
    /// Per contact: its first cone row within its block.
    offsets: Vec<usize>,
    /// Per agent row: its block and the local that is its multiplier.
    row_locals: Vec<(usize, usize)>,
}

/// The cone over a contact's own variables: second-order, or `n ≥ 0`.
pub(crate) fn contact_cone(kind: Kind) -> Cone {
    match kind.vars() {
        1 => Cone::Nonneg(1),
        d => Cone::Soc(d),
    }
}

impl WrenchSpace {
    /// The program: one block per contact, or per agent with limits (its
    /// contacts' cones, then its multipliers' nonnegative rows; an agent
    /// row `Σ d_i · f_i ≤ u` adds a multiplier `μ ≥ 0` with `+μ ĉ_i` in
    /// each of its contacts' cone rows, `ĉ_i` the row's coefficients on the
    /// contact's variables, and `−u μ` to the dual objective).
    pub(crate) fn new(ctx: &Context<'_>) -> WrenchSpace {
        let minmax = ctx.task.objective == Objective::MinMaxNormal;
        let c = if minmax { 0.0 } else { 1.0 };
        let mut p = Program::new(6, usize::from(minmax));
        // The locals a block may have: a contact's bound and min-max
        // multipliers, an agent row's (none in most grasps, and a hint
        // that overshoots allocates for nothing).
        let locals = ctx
            .contacts
            .iter()
            .map(|sc| usize::from(sc.lo > 0.0) + usize::from(sc.hi.is_some()))
            .max()
            .unwrap_or(0)
            + usize::from(minmax)
            + usize::from(!ctx.rows.is_empty());
        p.reserve(ctx.contacts.len(), 6, locals);
        let w = ctx.wrench();
        for j in 0..6 {
            p.q_global[j] = -w[j];
        }
        if minmax {
            p.e_rhs[0] = 1.0;
        }
        let groups = Groups::of(ctx);
        let mut offsets = vec![0; ctx.contacts.len()];
        let mut row_locals = vec![(0, 0); ctx.rows.len()];
        // Each group's cones and its contacts' locals (one pair of vectors
        // for all groups).
        let (mut cones, mut own) = (Vec::new(), Vec::new());
        for (k, group) in groups.groups.iter().enumerate() {
            // Locals: per contact α (lower bound), β (upper bound), ρ
            // (min-max), as present; then one per agent row.
            cones.clear();
            own.clear();
            let mut locals = 0;
            let mut rows = 0;
            for &i in &group.contacts {
                let sc = &ctx.contacts[i];
                offsets[i] = rows;
                rows += sc.kind.vars();
                cones.push(contact_cone(sc.kind));
                let alpha = (sc.lo > 0.0).then(|| post(&mut locals));
                let beta = sc.hi.map(|_| post(&mut locals));
                let rho = minmax.then(|| post(&mut locals));
                own.push((alpha, beta, rho));
            }
            for &r in &group.rows {
                row_locals[r] = (k, post(&mut locals));
            }
            if locals > 0 {
                cones.push(Cone::Nonneg(locals));
            }
            let mut blk = p.push_block(locals, &cones);
            for (&i, &(alpha, beta, rho)) in group.contacts.iter().zip(&own) {
                let sc = &ctx.contacts[i];
                let at = offsets[i];
                let g = sc.columns();
                for r in 0..sc.kind.vars() {
                    let kk = sc.kind.local_index(r);
                    for j in 0..6 {
                        blk.a_global(at + r, j, -g[(j, kk)]);
                    }
                }
                blk.b(at, c);
                if let Some(a) = alpha {
                    blk.a_local(at, a, 1.0);
                    blk.q_local(a, -sc.lo);
                }
                if let (Some(b), Some(hi)) = (beta, sc.hi) {
                    blk.a_local(at, b, -1.0);
                    blk.q_local(b, hi);
                }
                if let Some(r) = rho {
                    blk.a_local(at, r, -1.0);
                    blk.e_local(0, r, 1.0);
                }
            }
            for &r in &group.rows {
                let row = &ctx.rows[r];
                let mu = row_locals[r].1;
                for (i, d) in &row.terms {
                    let sc = &ctx.contacts[*i];
                    let coef = sc.force_coefficients(d);
                    for v in 0..sc.kind.vars() {
                        blk.a_local(offsets[*i] + v, mu, -coef[sc.kind.local_index(v)]);
                    }
                }
                blk.q_local(mu, row.bound);
            }
            for l in 0..locals {
                blk.a_local(rows + l, l, -1.0);
            }
        }
        WrenchSpace {
            program: p,
            groups,
            offsets,
            row_locals,
        }
    }

    /// Each contact's scaled local variables: the duals of its cone rows.
    pub(crate) fn locals(&self, ctx: &Context<'_>, point: &Point) -> Vec<Local> {
        ctx.contacts
            .iter()
            .enumerate()
            .map(|(i, sc)| {
                let duals = point.duals(&self.program, self.groups.place[i].0);
                let at = self.offsets[i];
                sc.kind
                    .expand(duals.get(at..at + sc.kind.vars()).unwrap_or(&[]))
            })
            .collect()
    }

    /// Judges an engine's outcome on this program.
    pub(crate) fn judge(&self, ctx: &Context<'_>, outcome: &Outcome) -> Status {
        match outcome {
            Outcome::Solved { point, .. } => conclude::optimum(ctx, self.locals(ctx, point)),
            Outcome::Unbounded { point } => {
                let rows: Vec<Real> = self
                    .row_locals
                    .iter()
                    .map(|&(k, l)| {
                        point
                            .locals(&self.program, k)
                            .get(l)
                            .copied()
                            .unwrap_or(Real::NAN)
                    })
                    .collect();
                conclude::escape(
                    ctx,
                    conclude::certificate_from_multipliers(ctx, &point.x, &rows),
                )
            }
            // The dual always has a strictly feasible point (λ = 0): a claim
            // that it has none is numerical trouble.
            Outcome::Infeasible { .. } => Status::SolverFailure(SolverTrouble::NumericalError),
            Outcome::Trouble(t) => Status::SolverFailure(*t),
        }
    }
}

/// The next index of a counter, advancing it.
fn post(counter: &mut usize) -> usize {
    *counter += 1;
    *counter - 1
}

/// What a twist is priced as: a dual point (the objective's `c e_n` in
/// each constraint) or a dual ray (an escape direction: no `c`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Pricing {
    Point,
    Ray,
}

/// The twist `λ` (scaled units, six numbers) as a vector; NaN where short.
pub(crate) fn twist_vector(lambda: &[Real]) -> nalgebra::SVector<Real, 6> {
    nalgebra::SVector::<Real, 6>::from_fn(|i, _| lambda.get(i).copied().unwrap_or(Real::NAN))
}

/// Contact `sc`'s `G_iᵀλ`, split into its normal-force coordinate and the
/// norm of the rest (tangential and torsion coordinates, scaled so that
/// the cone is `z0 ≥ ‖z_rest‖`).
pub(crate) fn split(sc: &ScaledContact, l: &nalgebra::SVector<Real, 6>) -> (Real, Real) {
    let z = sc.columns().transpose() * l;
    (z[0], (z[1] * z[1] + z[2] * z[2] + z[3] * z[3]).sqrt())
}

/// Each contact's dual slack under the twist `λ` (scaled units): with
/// `z_i = c e_n + G_iᵀλ` (`c = 1` for min_normal_sum, 0 for min_max_normal
/// and for a ray), how far `z_i` lies inside the contact's cone: `z0 −
/// ‖z_rest‖` (just `z0` for a normal-only contact). Non-negative for every
/// contact that carries no force at an optimum (the KKT condition that
/// lets it be left out of the program), or that does not block an escape
/// ray; and the scale it is measured against: the largest `c + ‖G_iᵀλ‖`,
/// the size of the terms (not of `z_i`, which vanishes for every contact
/// of a flat support patch, where `λ` cancels `c e_n` exactly).
pub(crate) fn dual_slacks(
    ctx: &Context<'_>,
    lambda: &[Real],
    pricing: Pricing,
) -> (Vec<Real>, Real) {
    let c = if pricing == Pricing::Point && ctx.task.objective == Objective::MinNormalSum {
        1.0
    } else {
        0.0
    };
    let l = twist_vector(lambda);
    let mut scale: Real = 0.0;
    let slacks = ctx
        .contacts
        .iter()
        .map(|sc| {
            let (g0, rest) = split(sc, &l);
            scale = scale.max(c + g0.hypot(rest));
            g0 + c - rest
        })
        .collect();
    (slacks, scale)
}

//! The general path in contact-force space: the full cone program in each
//! contact's scaled local frame ([`crate::scaled`]).
//!
//! Per contact, the block's locals are its variables `(n, a1, a2, b)` (as
//! many as its [`crate::scaled::Kind`] has), its rows its cone over them (second-order,
//! or `n ≥ 0` for a normal-only contact), then its bound rows `n ≥ lo`,
//! `n ≤ hi` and, for `min_max_normal`, `z − n ≥ 0` with the one global
//! `z`. The six equilibrium rows `Σ G_i x_i = −w` (torques about the
//! centroid over `L`) are the coupling equalities. The quadratic objective
//! is `½ xᵀ P x = Σ n² + μ'² (a1² + a2²) = Σ ‖f‖² / F²`. An agent with
//! limits is one block of all its contacts' variables, its limit rows
//! `ĉ · x ≤ u` among the block's nonnegative rows ([`super::groups`]).

use crate::allocate::clarabel::Outcome;
use crate::allocate::conclude::{self, Context};
use crate::allocate::general::groups::Groups;
use crate::allocate::general::wrench_space::contact_cone;
use crate::allocate::program::{Cone, Point, Program};
use crate::allocate::settings::Objective;
use crate::allocate::solution::{SolverTrouble, Status};
use crate::math::Real;
use crate::scaled::Local;

/// The contact-force program of one problem.
#[derive(Clone, Debug)]
pub(crate) struct ContactSpace {
    pub program: Program,
    /// Which block each contact is in.
    groups: Groups,
    /// Per contact: its first local within its block.
    offsets: Vec<usize>,
    /// Per agent row: its block and its row within the block.
    row_at: Vec<(usize, usize)>,
}

impl ContactSpace {
    pub(crate) fn new(ctx: &Context<'_>) -> ContactSpace {
        let objective = ctx.task.objective;
        let minmax = objective == Objective::MinMaxNormal;
        let mut p = Program::new(usize::from(minmax), 6);
        p.reserve(ctx.contacts.len(), 6, 4);
        let w = ctx.wrench();
        for k in 0..6 {
            p.e_rhs[k] = -w[k];
        }
        if minmax {
            p.q_global[0] = 1.0;
        }
        let groups = Groups::of(ctx);
        let mut offsets = vec![0; ctx.contacts.len()];
        let mut row_at = vec![(0, 0); ctx.rows.len()];
        let mut certify = vec![0.0; usize::from(minmax)];
        for (k, group) in groups.groups.iter().enumerate() {
            let mut cones = Vec::with_capacity(group.contacts.len() + 1);
            let mut locals = 0;
            let mut extra = group.rows.len();
            for &i in &group.contacts {
                let sc = &ctx.contacts[i];
                offsets[i] = locals;
                locals += sc.kind.vars();
                cones.push(contact_cone(sc.kind));
                extra += usize::from(sc.lo > 0.0) + usize::from(sc.hi.is_some());
                extra += usize::from(minmax);
                certify.push(1.0);
                certify.extend(std::iter::repeat_n(0.0, sc.kind.vars() - 1));
            }
            if extra > 0 {
                cones.push(Cone::Nonneg(extra));
            }
            let mut blk = p.push_block(locals, &cones);
            let mut row = locals;
            for &i in &group.contacts {
                let sc = &ctx.contacts[i];
                let at = offsets[i];
                let g = sc.columns();
                for r in 0..sc.kind.vars() {
                    blk.a_local(at + r, at + r, -1.0);
                    let kk = sc.kind.local_index(r);
                    for eq in 0..6 {
                        blk.e_local(eq, at + r, g[(eq, kk)]);
                    }
                }
                if sc.lo > 0.0 {
                    blk.a_local(row, at, -1.0);
                    blk.b(row, -sc.lo);
                    row += 1;
                }
                if let Some(hi) = sc.hi {
                    blk.a_local(row, at, 1.0);
                    blk.b(row, hi);
                    row += 1;
                }
                if minmax {
                    blk.a_local(row, at, 1.0);
                    blk.a_global(row, 0, -1.0);
                    row += 1;
                }
                match objective {
                    Objective::MinNormalSum => blk.q_local(at, 1.0),
                    Objective::MinMaxNormal => {}
                    Objective::MinForceNorm => {
                        blk.p_local(at, at, 2.0);
                        if sc.kind.has_friction() {
                            blk.p_local(at + 1, at + 1, 2.0 * sc.mu * sc.mu);
                            blk.p_local(at + 2, at + 2, 2.0 * sc.mu * sc.mu);
                        }
                    }
                }
            }
            for &r in &group.rows {
                let agent_row = &ctx.rows[r];
                for (i, d) in &agent_row.terms {
                    let sc = &ctx.contacts[*i];
                    let coef = sc.force_coefficients(d);
                    for v in 0..sc.kind.vars() {
                        blk.a_local(row, offsets[*i] + v, coef[sc.kind.local_index(v)]);
                    }
                }
                blk.b(row, agent_row.bound);
                row_at[r] = (k, row);
                row += 1;
            }
        }
        if objective != Objective::MinNormalSum {
            p.certify = Some(certify);
        }
        ContactSpace {
            program: p,
            groups,
            offsets,
            row_at,
        }
    }

    /// Each contact's scaled local variables in a point of the program.
    pub(crate) fn locals(&self, ctx: &Context<'_>, point: &Point) -> Vec<Local> {
        ctx.contacts
            .iter()
            .enumerate()
            .map(|(i, sc)| {
                let x = point.locals(&self.program, self.groups.place[i].0);
                let at = self.offsets[i];
                sc.kind
                    .expand(x.get(at..at + sc.kind.vars()).unwrap_or(&[]))
            })
            .collect()
    }

    /// Judges an engine's outcome on this program.
    pub(crate) fn judge(&self, ctx: &Context<'_>, outcome: &Outcome) -> Status {
        match outcome {
            Outcome::Solved { point, .. } => conclude::optimum(ctx, self.locals(ctx, point)),
            Outcome::Infeasible { point } => {
                let rows: Vec<Real> = self
                    .row_at
                    .iter()
                    .map(|&(k, r)| {
                        point
                            .duals(&self.program, k)
                            .get(r)
                            .copied()
                            .unwrap_or(Real::NAN)
                    })
                    .collect();
                conclude::escape(
                    ctx,
                    conclude::certificate_from_multipliers(
                        ctx,
                        point.equality_duals(&self.program),
                        &rows,
                    ),
                )
            }
            Outcome::Unbounded { .. } => Status::SolverFailure(SolverTrouble::UnboundedObjective),
            Outcome::Trouble(t) => Status::SolverFailure(*t),
        }
    }
}

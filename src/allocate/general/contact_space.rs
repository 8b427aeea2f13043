//! The general path in contact-force space: the full cone program in each
//! contact's scaled local frame ([`crate::scaled`]).
//!
//! Per contact, the block's locals are its variables `(n, a1, a2, b)` (as
//! many as its [`crate::scaled::Kind`] has), its rows its cone over them (second-order,
//! or `n ≥ 0` for a normal-only contact), then its bound rows `n ≥ lo`,
//! `n ≤ hi` and, for `min_max_normal`, `z − n ≥ 0` with the one global
//! `z`. The six equilibrium rows `Σ G_i x_i = −w` (torques about the
//! centroid over `L`) are the coupling equalities. The quadratic objective
//! is `½ xᵀ P x = Σ n² + μ'² (a1² + a2²) = Σ ‖f‖² / F²`.

use crate::allocate::clarabel::Outcome;
use crate::allocate::conclude::{self, Context};
use crate::allocate::general::wrench_space::contact_cone;
use crate::allocate::program::{Cone, Point, Program};
use crate::allocate::settings::Objective;
use crate::allocate::solution::{SolverTrouble, Status};
use crate::scaled::Local;

/// The contact-force program of one problem.
#[derive(Clone, Debug)]
pub(crate) struct ContactSpace {
    pub program: Program,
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
        let mut certify = vec![0.0; usize::from(minmax)];
        for sc in &ctx.contacts {
            let d = sc.kind.vars();
            let lo = sc.lo > 0.0;
            let extra = usize::from(lo) + usize::from(sc.hi.is_some()) + usize::from(minmax);
            let mut cones = vec![contact_cone(sc.kind)];
            if extra > 0 {
                cones.push(Cone::Nonneg(extra));
            }
            let g = sc.columns();
            let mut blk = p.push_block(d, &cones);
            for r in 0..d {
                blk.a_local(r, r, -1.0);
                let k = sc.kind.local_index(r);
                for eq in 0..6 {
                    blk.e_local(eq, r, g[(eq, k)]);
                }
            }
            let mut row = d;
            if lo {
                blk.a_local(row, 0, -1.0);
                blk.b(row, -sc.lo);
                row += 1;
            }
            if let Some(hi) = sc.hi {
                blk.a_local(row, 0, 1.0);
                blk.b(row, hi);
                row += 1;
            }
            if minmax {
                blk.a_local(row, 0, 1.0);
                blk.a_global(row, 0, -1.0);
            }
            match objective {
                Objective::MinNormalSum => blk.q_local(0, 1.0),
                Objective::MinMaxNormal => {}
                Objective::MinForceNorm => {
                    blk.p_local(0, 0, 2.0);
                    if sc.kind.has_friction() {
                        blk.p_local(1, 1, 2.0 * sc.mu * sc.mu);
                        blk.p_local(2, 2, 2.0 * sc.mu * sc.mu);
                    }
                }
            }
            certify.push(1.0);
            certify.extend(std::iter::repeat_n(0.0, d - 1));
        }
        if objective != Objective::MinNormalSum {
            p.certify = Some(certify);
        }
        ContactSpace { program: p }
    }

    /// Each contact's scaled local variables in a point of the program.
    pub(crate) fn locals(&self, ctx: &Context<'_>, point: &Point) -> Vec<Local> {
        ctx.contacts
            .iter()
            .enumerate()
            .map(|(i, sc)| sc.kind.expand(point.locals(&self.program, i)))
            .collect()
    }

    /// Judges an engine's outcome on this program.
    pub(crate) fn judge(&self, ctx: &Context<'_>, outcome: &Outcome) -> Status {
        match outcome {
            Outcome::Solved { point, .. } => conclude::optimum(ctx, self.locals(ctx, point)),
            Outcome::Infeasible { point } => conclude::escape(
                ctx,
                conclude::twist_from_multipliers(&ctx.scaling, point.equality_duals(&self.program)),
            ),
            Outcome::Unbounded { .. } => Status::SolverFailure(SolverTrouble::UnboundedObjective),
            Outcome::Trouble(t) => Status::SolverFailure(*t),
        }
    }
}

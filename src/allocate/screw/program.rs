//! The screw path's cone program for one load, and reading its answers.
//!
//! Globals are the variables of the §5 map (`n_0..n_2`, the soft contacts'
//! `b_i`, and `z` for `min_max_normal`); each contact is a block with no
//! locals whose rows are its cone `(n_i, e1·t_i/μ'_i, e2·t_i/μ'_i, b_i)`
//! (affine in the globals through the map) and its bound and min-max rows.
//! Equilibrium holds by construction: there are no equality rows. The
//! agents' limit rows, linear in the forces and so affine in the globals,
//! are one more block with no locals.

use super::layout::ScrewLayout;
use crate::allocate::clarabel::Outcome;
use crate::allocate::conclude::{self, Context};
use crate::allocate::program::{Cone, Point, Program};
use crate::allocate::settings::Objective;
use crate::allocate::solution::{SolverTrouble, Status};
use crate::math::{Real, Vector3};
use crate::scaled::Local;

/// The screw path's program for one problem.
#[derive(Clone, Debug)]
pub(crate) struct ScrewForm {
    pub program: Program,
    /// The map's constant term (scaled), this load's.
    pub t0: [Vector3; 3],
    /// The objective's constant term: `Σ ‖t0_i‖²` for `min_force_norm`
    /// (the squared tangential forces at zero normal force), else 0.
    pub offset: Real,
}

impl ScrewForm {
    pub(crate) fn new(layout: &ScrewLayout, ctx: &Context<'_>) -> ScrewForm {
        let objective = ctx.task.objective;
        let minmax = objective == Objective::MinMaxNormal;
        let nv = layout.n_vars;
        let z_col = minmax.then_some(nv);
        let t0 = layout.load_term(ctx.scaling.force, ctx.external);
        let mut p = Program::new(nv + usize::from(minmax), 0);
        p.reserve(3, 6, 0);
        for (i, sc) in ctx.contacts.iter().enumerate() {
            let extra =
                usize::from(sc.lo > 0.0) + usize::from(sc.hi.is_some()) + usize::from(minmax);
            let d = layout.kinds[i].vars();
            let mut cones = vec![Cone::Soc(d)];
            if extra > 0 {
                cones.push(Cone::Nonneg(extra));
            }
            let mut blk = p.push_block(0, &cones);
            blk.a_global(0, i, -1.0);
            for (r, e) in [sc.e1, sc.e2].iter().enumerate() {
                let inv = 1.0 / sc.mu;
                blk.b(1 + r, inv * e.dot(&t0[i]));
                for j in 0..nv {
                    blk.a_global(1 + r, j, -inv * e.dot(&layout.cols[j][i]));
                }
            }
            if let Some(b) = layout.b_col[i] {
                blk.a_global(3, b, -1.0);
            }
            let mut row = d;
            if sc.lo > 0.0 {
                blk.a_global(row, i, -1.0);
                blk.b(row, -sc.lo);
                row += 1;
            }
            if let Some(hi) = sc.hi {
                blk.a_global(row, i, 1.0);
                blk.b(row, hi);
                row += 1;
            }
            if let Some(z) = z_col {
                blk.a_global(row, i, 1.0);
                blk.a_global(row, z, -1.0);
            }
        }
        if !ctx.rows.is_empty() {
            // The agents' rows, affine in the globals through the map:
            // Σ d_i · (ν_i n_i + t0_i + Σ_j cols[j][i] x_j) ≤ bound.
            let mut blk = p.push_block(0, &[Cone::Nonneg(ctx.rows.len())]);
            for (r, row) in ctx.rows.iter().enumerate() {
                let mut b = row.bound;
                for (i, d) in &row.terms {
                    b -= d.dot(&t0[*i]);
                }
                blk.b(r, b);
                for j in 0..nv {
                    let a: Real = row
                        .terms
                        .iter()
                        .map(|(i, d)| d.dot(&layout.cols[j][*i]))
                        .sum();
                    let own: Real = row
                        .terms
                        .iter()
                        .filter(|(i, _)| *i == j)
                        .map(|(i, d)| d.dot(&ctx.contacts[*i].nu))
                        .sum();
                    blk.a_global(r, j, a + own);
                }
            }
        }
        let mut offset = 0.0;
        match objective {
            Objective::MinNormalSum => p.q_global[..3].fill(1.0),
            Objective::MinMaxNormal => {
                if let Some(z) = z_col {
                    p.q_global[z] = 1.0;
                }
            }
            Objective::MinForceNorm => {
                // Σ n_i² + ‖t0_i + T_i x‖²: P = 2 (D + Σ T_iᵀ T_i), q = 2 Σ T_iᵀ t0_i.
                let g = p.globals;
                for j in 0..nv {
                    for k in 0..nv {
                        let tt: Real = (0..3)
                            .map(|i| layout.cols[j][i].dot(&layout.cols[k][i]))
                            .sum();
                        let d = if j == k && j < 3 { 1.0 } else { 0.0 };
                        p.p_global.put(j * g + k, 2.0 * (tt + d));
                    }
                    p.q_global[j] =
                        2.0 * (0..3).map(|i| layout.cols[j][i].dot(&t0[i])).sum::<Real>();
                }
                offset = t0.iter().map(|t| t.norm_squared()).sum();
                let mut certify = vec![0.0; g];
                certify[..3].fill(1.0);
                p.certify = Some(certify);
            }
        }
        ScrewForm {
            program: p,
            t0,
            offset,
        }
    }

    /// Each contact's scaled local variables `(n, a1, a2, b)` for a solution
    /// `x`: the tangential force from the §5 map, in the tangent basis.
    pub(crate) fn locals(&self, layout: &ScrewLayout, ctx: &Context<'_>, x: &[Real]) -> Vec<Local> {
        let at = |k: usize| x.get(k).copied().unwrap_or(Real::NAN);
        ctx.contacts
            .iter()
            .enumerate()
            .map(|(i, sc)| {
                let t = (0..layout.n_vars).fold(self.t0[i], |t, j| t + layout.cols[j][i] * at(j));
                Local::new(
                    at(i),
                    sc.e1.dot(&t) / sc.mu,
                    sc.e2.dot(&t) / sc.mu,
                    layout.b_col[i].map_or(0.0, at),
                )
            })
            .collect()
    }

    /// The equilibrium multipliers `λ` (scaled) from the certificate `z` of
    /// the cone rows: their tangential and torsion parts are `G_tᵀ λ`, with
    /// `G_t` the scaled grasp-matrix columns of `a1, a2, b` (the normal
    /// parts also carry the bound rows' multipliers, so they are not used).
    fn multipliers(&self, layout: &ScrewLayout, ctx: &Context<'_>, z: &Point) -> Option<Vec<Real>> {
        // At most 9 rows (3 contacts × a1, a2, b), zero-padded: a
        // fixed-size least-squares solve by QR, no allocation (this runs
        // on every certificate the method offers).
        let mut a = nalgebra::SMatrix::<Real, 9, 6>::zeros();
        let mut rhs = nalgebra::SVector::<Real, 9>::zeros();
        let mut row = 0;
        let rows = self.row_multipliers(ctx, z)?;
        for (i, sc) in ctx.contacts.iter().enumerate() {
            let g = sc.columns();
            let duals = z.duals(&self.program, i);
            // The agent rows' part of the cone duals: Σ_r m_r ĉ_r,i.
            let mut agents = Local::zeros();
            for (agent_row, m) in ctx.rows.iter().zip(&rows) {
                for (j, d) in &agent_row.terms {
                    if *j == i {
                        agents += sc.force_coefficients(d) * *m;
                    }
                }
            }
            let mut take = |k: usize, r: usize| -> Option<()> {
                a.row_mut(row).copy_from(&g.column(k).transpose());
                rhs[row] = *duals.get(r)? - agents[k];
                row += 1;
                Some(())
            };
            take(1, 1)?;
            take(2, 2)?;
            if layout.b_col[i].is_some() {
                take(3, 3)?;
            }
        }
        let (q, r) = a.qr().unpack();
        let lambda = r.solve_upper_triangular(&(q.transpose() * rhs))?;
        Some(lambda.iter().copied().collect())
    }

    /// The agent rows' multipliers in a certificate `z` (none without agents).
    fn row_multipliers(&self, ctx: &Context<'_>, z: &Point) -> Option<Vec<Real>> {
        if ctx.rows.is_empty() {
            return Some(Vec::new());
        }
        let duals = z.duals(&self.program, 3);
        (duals.len() == ctx.rows.len()).then(|| duals.to_vec())
    }

    /// Judges an engine's outcome on this program.
    pub(crate) fn judge(
        &self,
        layout: &ScrewLayout,
        ctx: &Context<'_>,
        outcome: &Outcome,
    ) -> Status {
        match outcome {
            Outcome::Solved { point, .. } => {
                conclude::optimum(ctx, self.locals(layout, ctx, &point.x))
            }
            Outcome::Infeasible { point } => {
                let certificate = self
                    .multipliers(layout, ctx, point)
                    .zip(self.row_multipliers(ctx, point))
                    .and_then(|(l, m)| conclude::certificate_from_multipliers(ctx, &l, &m));
                conclude::escape(ctx, certificate)
            }
            Outcome::Unbounded { .. } => Status::SolverFailure(SolverTrouble::UnboundedObjective),
            Outcome::Trouble(t) => Status::SolverFailure(*t),
        }
    }
}

//! The general path for the linear objectives, solved in wrench space: the
//! dual of the contact-force program.
//!
//! With the scaled grasp-matrix block `G_i` of contact `i` (columns for its
//! variables `(n, a1, a2, b)`, see `model.rs`) and `e_n` its normal-force
//! coordinate, the program
//!
//! ```text
//! min Σ c_i n_i   s.t.  Σ G_i x_i = −w,  x_i ∈ K_i,  lo_i ≤ n_i ≤ hi_i   (and n_i ≤ z for min_max)
//! ```
//!
//! has the dual, in a twist `λ` (six numbers, the power pairing with
//! wrenches) and bound multipliers `α, β, ρ ≥ 0`,
//!
//! ```text
//! max wᵀλ + Σ lo_i α_i − Σ hi_i β_i
//! s.t. c_i e_n + G_iᵀλ + (β_i − α_i + ρ_i) e_n ∈ K_i      (every contact)
//!      Σ ρ_i = 1                                       (min_max_normal only)
//! ```
//!
//! which clarabel solves in six variables plus the bound multipliers, with
//! one cone per contact and no equality rows (the primal has `3N` variables
//! and `3N + 6` rows). The contact forces are its dual variables (what
//! clarabel returns as `z` for the contact rows); when the primal is
//! infeasible the dual is unbounded, and the unbounded direction's `λ` is
//! the escape twist. Measured against the primal form on the same problems:
//! 13 to 18 % faster at every size from 3 to 64 contacts.

use clarabel::algebra::CscMatrix;
use clarabel::solver::SupportedConeT;

use super::model::{BOUND_CAP, Kind, Scaling, twist_from_multipliers};
use super::polish::{Frame, Local};
use super::solve::{self, ConeProgram, CscBuilder, Outcome, Verdict};
use super::types::{Objective, Settings, SolverTrouble};
use super::verify;
use crate::grasp::Grasp;
use crate::math::Real;
use crate::screw::Wrench;

/// Where one contact's rows and multipliers are.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Slot {
    kind: Kind,
    /// The first of its cone rows (a nonnegative row for a normal-only contact).
    row: usize,
    /// `α_i` (lower bound): column and its `α ≥ 0` row.
    alpha: Option<(usize, usize)>,
    /// `β_i` (upper bound).
    beta: Option<(usize, usize)>,
    /// `ρ_i` (min_max_normal).
    rho: Option<(usize, usize)>,
}

/// The shape of the wrench-space program; equal layouts have equal sparsity.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct WrenchLayout {
    slots: Vec<Slot>,
    n_vars: usize,
    n_rows: usize,
    cones: Vec<SupportedConeT<Real>>,
    objective: Objective,
}

impl WrenchLayout {
    /// The layout for a linear objective.
    pub(crate) fn new(grasp: &Grasp, settings: &Settings) -> WrenchLayout {
        let minmax = settings.objective == Objective::MinMaxNormal;
        let kinds: Vec<Kind> = grasp
            .contacts()
            .iter()
            .map(|c| Kind::of(&c.model, settings.friction_margin))
            .collect();
        let mut cones = Vec::new();
        let mut row = 0;
        if minmax {
            cones.push(SupportedConeT::ZeroConeT(1));
            row = 1;
        }
        let mut slots: Vec<Slot> = kinds
            .iter()
            .map(|&kind| Slot {
                kind,
                row: 0,
                alpha: None,
                beta: None,
                rho: None,
            })
            .collect();
        // Second-order cones first, in contact order ...
        for slot in slots.iter_mut().filter(|s| s.kind != Kind::NormalOnly) {
            slot.row = row;
            row += slot.kind.cone_dim();
            cones.push(SupportedConeT::SecondOrderConeT(slot.kind.cone_dim()));
        }
        // ... then one nonnegative block: normal-only contacts, α, β, ρ rows.
        let nonneg_start = row;
        for slot in slots.iter_mut().filter(|s| s.kind == Kind::NormalOnly) {
            slot.row = row;
            row += 1;
        }
        let mut col = 6;
        for (slot, c) in slots.iter_mut().zip(grasp.contacts()) {
            if c.min_normal_force > 0.0 {
                slot.alpha = Some((col, row));
                col += 1;
                row += 1;
            }
            if c.max_normal_force.is_some() {
                slot.beta = Some((col, row));
                col += 1;
                row += 1;
            }
            if minmax {
                slot.rho = Some((col, row));
                col += 1;
                row += 1;
            }
        }
        if row > nonneg_start {
            cones.push(SupportedConeT::NonnegativeConeT(row - nonneg_start));
        }
        WrenchLayout {
            slots,
            n_vars: col,
            n_rows: row,
            cones,
            objective: settings.objective,
        }
    }

    /// Slots in row order (second-order cone contacts, then normal-only).
    fn in_row_order(&self) -> impl Iterator<Item = (usize, &Slot)> + Clone {
        let soc = self
            .slots
            .iter()
            .enumerate()
            .filter(|(_, s)| s.kind != Kind::NormalOnly);
        let nn = self
            .slots
            .iter()
            .enumerate()
            .filter(|(_, s)| s.kind == Kind::NormalOnly);
        soc.chain(nn)
    }

    /// The linear term: `−w` on the twist, `−lo` on α, `+hi` on β (scaled).
    /// The only data that changes with the external wrench.
    pub(crate) fn q(&self, grasp: &Grasp, external: &Wrench, scaling: &Scaling) -> Vec<Real> {
        let mut q = vec![0.0; self.n_vars];
        let (fs, ts) = scaling.scaled_wrench(external);
        for k in 0..3 {
            q[k] = -fs[k];
            q[3 + k] = -ts[k];
        }
        for (slot, c) in self.slots.iter().zip(grasp.contacts()) {
            if let Some((col, _)) = slot.alpha {
                q[col] = -c.min_normal_force / scaling.force;
            }
            if let (Some((col, _)), Some(hi)) = (slot.beta, c.max_normal_force) {
                q[col] = (hi / scaling.force).min(BOUND_CAP);
            }
        }
        q
    }

    /// The program for one grasp, load and scaling.
    pub(crate) fn program(
        &self,
        grasp: &Grasp,
        external: &Wrench,
        settings: &Settings,
        scaling: &Scaling,
    ) -> ConeProgram {
        let frames = Frame::all(grasp, settings, scaling);
        let blocks: Vec<_> = frames.iter().map(Frame::block).collect();
        let contact_rows: usize = self.slots.iter().map(|s| s.kind.vars()).sum();
        let mut a = CscBuilder::new(
            self.n_rows,
            self.n_vars,
            6 * 4 * contact_rows + 4 * self.n_vars,
        );
        // The twist's columns: −G_iᵀ in every contact's rows.
        for j in 0..6 {
            a.column();
            for (i, slot) in self.in_row_order() {
                for k in 0..slot.kind.vars() {
                    a.push(slot.row + k, -blocks[i][(j, local_index(slot.kind, k))]);
                }
            }
        }
        // The multipliers, in column order: α_i, β_i, ρ_i per contact.
        for slot in &self.slots {
            if let Some((_, row)) = slot.alpha {
                a.column();
                a.push(slot.row, 1.0);
                a.push(row, -1.0);
            }
            if let Some((_, row)) = slot.beta {
                a.column();
                a.push(slot.row, -1.0);
                a.push(row, -1.0);
            }
            if let Some((_, row)) = slot.rho {
                a.column();
                a.push(0, 1.0);
                a.push(slot.row, -1.0);
                a.push(row, -1.0);
            }
        }
        let a = a.finish();
        let mut b = vec![0.0; self.n_rows];
        match self.objective {
            Objective::MinMaxNormal => b[0] = 1.0,
            _ => {
                for slot in &self.slots {
                    b[slot.row] = 1.0;
                }
            }
        }
        ConeProgram {
            form: solve::Form::Wrench,
            p: CscMatrix::zeros((self.n_vars, self.n_vars)),
            q: self.q(grasp, external, scaling),
            q_linear: None,
            a,
            b,
            cones: self.cones.clone(),
        }
    }

    /// Each contact's scaled local variables: the dual `z` of its rows.
    pub(crate) fn locals(&self, z: &[Real]) -> Vec<Local> {
        self.slots
            .iter()
            .map(|slot| {
                let mut v = Local::zeros();
                for k in 0..slot.kind.vars() {
                    v[local_index(slot.kind, k)] =
                        z.get(slot.row + k).copied().unwrap_or(Real::NAN);
                }
                v
            })
            .collect()
    }

    /// Judges clarabel's outcome on the wrench-space program.
    pub(crate) fn judge(
        &self,
        grasp: &Grasp,
        external: &Wrench,
        settings: &Settings,
        scaling: &Scaling,
        outcome: &Outcome,
    ) -> Verdict {
        match outcome {
            Outcome::Solved { z, .. } => {
                verify::finish(grasp, external, settings, scaling, self.locals(z))
            }
            Outcome::Unbounded { x, .. } => verify::verdict_for_twist(
                grasp,
                external,
                settings.friction_margin,
                twist_from_multipliers(scaling, x.get(..6).unwrap_or(&[])),
            ),
            // The dual always has a strictly feasible point (λ = 0): a claim
            // that it has none is numerical trouble.
            Outcome::Infeasible { .. } => Verdict::Trouble(SolverTrouble::NumericalError),
            Outcome::Trouble(t) => Verdict::Trouble(*t),
        }
    }
}

/// Each contact's dual slack under the twist `λ` (scaled units of
/// `scaling`): with `z_i = c e_n + G_iᵀλ` (`c = 1` for min_normal_sum, 0 for
/// min_max_normal), how far `z_i` lies inside the contact's cone:
/// `z0 − ‖z_rest‖` (just `z0` for a normal-only contact). Non-negative for
/// every contact that carries no force at an optimum (the KKT condition
/// that lets it be left out of the program), and the scale it is measured
/// against (the largest `‖z_i‖`).
pub(crate) fn dual_slacks(
    grasp: &Grasp,
    settings: &Settings,
    scaling: &Scaling,
    lambda: &[Real],
) -> (Vec<Real>, Real) {
    let c = if settings.objective == Objective::MinNormalSum {
        1.0
    } else {
        0.0
    };
    let l =
        nalgebra::SVector::<Real, 6>::from_fn(|i, _| lambda.get(i).copied().unwrap_or(Real::NAN));
    let mut scale: Real = 0.0;
    let slacks = Frame::all(grasp, settings, scaling)
        .iter()
        .map(|fr| {
            let mut z = fr.block().transpose() * l;
            z[0] += c;
            let rest = (z[1] * z[1] + z[2] * z[2] + z[3] * z[3]).sqrt();
            scale = scale.max(z.norm());
            z[0] - rest
        })
        .collect();
    (slacks, scale)
}

/// The local coordinate (`n, a1, a2, b` = 0..4) of a contact's `k`-th variable.
fn local_index(kind: Kind, k: usize) -> usize {
    match (kind, k) {
        (Kind::Torsion, 1) => 3,
        _ => k,
    }
}

//! The general path: the full cone program in each contact's local frame,
//! scaled to order one, built directly in clarabel's sparse form.
//!
//! Scaling: lengths are measured from the contacts' centroid `c` in units of
//! their spread `L`; forces in units of the load `F` (the largest of the
//! external force, the external torque about `c` over `L`, and the lower
//! normal-force bounds). Variables per contact, all in units of `F`:
//!
//! | model | variables | cone |
//! |---|---|---|
//! | frictionless (or μ' = 0, γ' = 0) | `n` | `n ≥ min` (nonnegative row) |
//! | point (μ' > 0) | `n, a1, a2` with `t = μ' (a1 e1 + a2 e2)` | `(n, a1, a2) ∈ SOC(3)` |
//! | soft (μ' > 0, γ' > 0) | `n, a1, a2, b` with `τ = γ' b` | `(n, a1, a2, b) ∈ SOC(4)` |
//! | soft with μ' = 0 | `n, b` | `(n, b) ∈ SOC(2)` |
//!
//! where `μ' = (1 − s) μ`, `γ' = (1 − s) γ`. Rows, in order: six
//! equilibrium rows (a zero cone; torques about `c` divided by `L`), one
//! second-order cone per frictional contact, then one nonnegative cone
//! holding the bound rows and, for `min_max_normal`, the rows `z − n_i ≥ 0`.

use clarabel::algebra::CscMatrix;
use clarabel::solver::SupportedConeT;

use super::polish::Local;
use super::solve::{self, ConeProgram, CscBuilder, Outcome, Verdict};
use super::types::{Allocation, ContactForce, Objective, Path, Settings, SolverTrouble, Status};
use super::verify;
use super::wrench_space::WrenchLayout;
use crate::contact::ContactModel;
use crate::grasp::Grasp;
use crate::math::{Real, Vector3};
use crate::screw::{Screw, Wrench};

/// Scaled upper bounds are capped here: a bound a billion times the load
/// cannot be active in any answer worth having, and left as it is it would
/// swamp clarabel's relative tolerances. An answer that reaches half the
/// cap is refused (see `verify::finish`).
pub(crate) const BOUND_CAP: Real = 1e9;

/// Lengths and forces that bring a problem to order one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Scaling {
    /// The contacts' centroid (m): torques are taken about it.
    pub center: Vector3,
    /// The contacts' spread about it (m).
    pub length: Real,
    /// The load (N).
    pub force: Real,
}

/// The length scale (m) of a problem: the contacts' spread about their
/// centroid; where they all coincide, the larger of the torsional
/// coefficients and the load's own lever (|τ| / |f| about the centroid),
/// and 1 m only when there is neither.
pub(crate) fn length_scale(grasp: &Grasp, external: &Wrench) -> Real {
    let (center, fallback) = grasp.center_and_length();
    let spread = grasp.spread();
    if spread > 0.0 && spread.is_finite() {
        return spread;
    }
    let gamma = grasp
        .contacts()
        .iter()
        .map(|c| c.model.torsional_friction())
        .fold(0.0, Real::max);
    let lever = external.moment_at(&center).norm() / external.resultant.norm();
    let l = gamma.max(if lever.is_finite() { lever } else { 0.0 });
    if l > 0.0 && l.is_finite() {
        l
    } else {
        fallback
    }
}

impl Scaling {
    pub(crate) fn of(grasp: &Grasp, external: &Wrench) -> Scaling {
        let (center, _) = grasp.center_and_length();
        let length = length_scale(grasp, external);
        Scaling {
            center,
            length,
            force: force_scale(grasp, external, &center, length),
        }
    }

    /// The external wrench, with torque about the centre, scaled.
    pub(crate) fn scaled_wrench(&self, w: &Wrench) -> (Vector3, Vector3) {
        let torque_c = w.moment_at(&self.center);
        (
            w.resultant / self.force,
            torque_c / (self.length * self.force),
        )
    }

    /// A contact position, scaled.
    pub(crate) fn position(&self, p: &Vector3) -> Vector3 {
        (p - self.center) / self.length
    }
}

/// The load `F` (N) of a problem: the largest of `|f_ext|`, `|τ_ext(c)| / L`
/// and the lower normal-force bounds; 1 N when all are zero.
pub(crate) fn force_scale(
    grasp: &Grasp,
    external: &Wrench,
    center: &Vector3,
    length: Real,
) -> Real {
    let f = external.resultant.norm();
    let t = external.moment_at(center).norm() / length;
    let lo = grasp
        .contacts()
        .iter()
        .map(|c| c.min_normal_force)
        .fold(0.0, Real::max);
    let scale = f.max(t).max(lo);
    if scale > 0.0 && scale.is_finite() {
        scale
    } else {
        1.0
    }
}

/// How a contact enters the program.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kind {
    /// `n` only.
    NormalOnly,
    /// `n, a1, a2`.
    Friction,
    /// `n, b`.
    Torsion,
    /// `n, a1, a2, b`.
    FrictionTorsion,
}

impl Kind {
    pub(crate) fn of(model: &ContactModel, margin: Real) -> Kind {
        let mu = (1.0 - margin) * model.friction();
        let gamma = (1.0 - margin) * model.torsional_friction();
        match (mu > 0.0, gamma > 0.0) {
            (false, false) => Kind::NormalOnly,
            (true, false) => Kind::Friction,
            (false, true) => Kind::Torsion,
            (true, true) => Kind::FrictionTorsion,
        }
    }

    pub(crate) fn has_friction(self) -> bool {
        matches!(self, Kind::Friction | Kind::FrictionTorsion)
    }

    pub(crate) fn has_torsion(self) -> bool {
        matches!(self, Kind::Torsion | Kind::FrictionTorsion)
    }

    /// The size of the contact's cone: its variable count, or 0 for a
    /// normal-only contact (a nonnegative row instead).
    pub(crate) fn cone_dim(self) -> usize {
        match self {
            Kind::NormalOnly => 0,
            Kind::Torsion => 2,
            Kind::Friction => 3,
            Kind::FrictionTorsion => 4,
        }
    }

    pub(crate) fn vars(self) -> usize {
        self.cone_dim().max(1)
    }
}

/// Where one contact's variables and rows are.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Slot {
    pub kind: Kind,
    /// First variable (the normal force).
    pub col: usize,
    /// First row of its second-order cone.
    pub cone_row: usize,
    /// Its `n ≥ min` row, if any.
    pub lo_row: Option<usize>,
    /// Its `n ≤ max` row, if any.
    pub hi_row: Option<usize>,
    /// Its `z − n ≥ 0` row (min_max_normal).
    pub mm_row: Option<usize>,
}

/// The shape of the general program: what depends only on the models,
/// which bounds exist, and the objective. Two problems with equal layouts
/// have the same sparsity pattern.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Layout {
    pub slots: Vec<Slot>,
    pub n_vars: usize,
    pub n_rows: usize,
    /// The column of `z` (min_max_normal).
    pub z_col: Option<usize>,
    pub cones: Vec<SupportedConeT<Real>>,
    pub objective: Objective,
}

impl Layout {
    pub(crate) fn new(grasp: &Grasp, settings: &Settings) -> Layout {
        let margin = settings.friction_margin;
        let minmax = settings.objective == Objective::MinMaxNormal;
        let mut col = 0;
        let mut cone_row = 6;
        let mut cones = vec![SupportedConeT::ZeroConeT(6)];
        let mut slots = Vec::with_capacity(grasp.len());
        for c in grasp.contacts() {
            let kind = Kind::of(&c.model, margin);
            slots.push(Slot {
                kind,
                col,
                cone_row,
                lo_row: None,
                hi_row: None,
                mm_row: None,
            });
            col += kind.vars();
            if kind.cone_dim() > 0 {
                cones.push(SupportedConeT::SecondOrderConeT(kind.cone_dim()));
                cone_row += kind.cone_dim();
            }
        }
        let mut row = cone_row;
        for (slot, c) in slots.iter_mut().zip(grasp.contacts()) {
            if slot.kind == Kind::NormalOnly || c.min_normal_force > 0.0 {
                slot.lo_row = Some(row);
                row += 1;
            }
            if c.max_normal_force.is_some() {
                slot.hi_row = Some(row);
                row += 1;
            }
            if minmax {
                slot.mm_row = Some(row);
                row += 1;
            }
        }
        if row > cone_row {
            cones.push(SupportedConeT::NonnegativeConeT(row - cone_row));
        }
        let z_col = minmax.then_some(col);
        Layout {
            slots,
            n_vars: col + usize::from(minmax),
            n_rows: row,
            z_col,
            cones,
            objective: settings.objective,
        }
    }

    /// The program's data for one grasp, load and scaling.
    pub(crate) fn program(
        &self,
        grasp: &Grasp,
        external: &Wrench,
        settings: &Settings,
        scaling: &Scaling,
    ) -> ConeProgram {
        let margin = settings.friction_margin;
        let inv_l = 1.0 / scaling.length;

        // A, column by column, rows increasing within each column.
        let mut a = CscBuilder::new(self.n_rows, self.n_vars, self.n_vars * 8 + self.n_rows);
        for (slot, c) in self.slots.iter().zip(grasp.contacts()) {
            let r = scaling.position(&c.position);
            let nu = c.normal.into_inner();
            let mu = (1.0 - margin) * c.model.friction();
            let gamma = (1.0 - margin) * c.model.torsional_friction();
            // Normal force column.
            a.column();
            let rn = r.cross(&nu);
            for (k, v) in nu.iter().chain(rn.iter()).enumerate() {
                a.push(k, *v);
            }
            if slot.kind != Kind::NormalOnly {
                a.push(slot.cone_row, -1.0);
            }
            if let Some(row) = slot.lo_row {
                a.push(row, -1.0);
            }
            if let Some(row) = slot.hi_row {
                a.push(row, 1.0);
            }
            if let Some(row) = slot.mm_row {
                a.push(row, 1.0);
            }
            let mut next = slot.cone_row + 1;
            if slot.kind.has_friction() {
                let (e1, e2) = c.tangent_basis();
                for e in [e1, e2] {
                    a.column();
                    let re = r.cross(&e);
                    for (k, v) in e.iter().chain(re.iter()).enumerate() {
                        a.push(k, mu * v);
                    }
                    a.push(next, -1.0);
                    next += 1;
                }
            }
            if slot.kind.has_torsion() {
                a.column();
                for (k, v) in nu.iter().enumerate() {
                    a.push(3 + k, gamma * inv_l * v);
                }
                a.push(next, -1.0);
            }
        }
        if self.z_col.is_some() {
            a.column();
            for slot in &self.slots {
                if let Some(row) = slot.mm_row {
                    a.push(row, -1.0);
                }
            }
        }
        let a = a.finish();

        let b = self.rhs(grasp, external, scaling);

        // Objective.
        let mut q = vec![0.0; self.n_vars];
        let p = match self.objective {
            Objective::MinNormalSum => {
                for slot in &self.slots {
                    q[slot.col] = 1.0;
                }
                CscMatrix::zeros((self.n_vars, self.n_vars))
            }
            Objective::MinMaxNormal => {
                if let Some(z) = self.z_col {
                    q[z] = 1.0;
                }
                CscMatrix::zeros((self.n_vars, self.n_vars))
            }
            Objective::MinForceNorm => {
                // ½ xᵀ P x = Σ n² + μ'² (a1² + a2²) = Σ ‖f‖² / F².
                let mut diag = vec![0.0; self.n_vars];
                for (slot, c) in self.slots.iter().zip(grasp.contacts()) {
                    diag[slot.col] = 2.0;
                    if slot.kind.has_friction() {
                        let mu = (1.0 - margin) * c.model.friction();
                        diag[slot.col + 1] = 2.0 * mu * mu;
                        diag[slot.col + 2] = 2.0 * mu * mu;
                    }
                }
                diagonal(&diag)
            }
        };
        let mut q_linear = vec![0.0; self.n_vars];
        for slot in &self.slots {
            q_linear[slot.col] = 1.0;
        }
        ConeProgram {
            form: solve::Form::Contact,
            p,
            q,
            q_linear: Some(q_linear),
            a,
            b,
            cones: self.cones.clone(),
        }
    }

    /// The right-hand side `b`: the load on the equilibrium rows, the bounds
    /// on theirs. The only data that changes with the external wrench.
    pub(crate) fn rhs(&self, grasp: &Grasp, external: &Wrench, scaling: &Scaling) -> Vec<Real> {
        let f = scaling.force;
        let mut b = vec![0.0; self.n_rows];
        let (fs, ts) = scaling.scaled_wrench(external);
        for k in 0..3 {
            b[k] = -fs[k];
            b[3 + k] = -ts[k];
        }
        for (slot, c) in self.slots.iter().zip(grasp.contacts()) {
            if let Some(row) = slot.lo_row {
                b[row] = -c.min_normal_force / f;
            }
            if let (Some(row), Some(hi)) = (slot.hi_row, c.max_normal_force) {
                b[row] = (hi / f).min(BOUND_CAP);
            }
        }
        b
    }

    /// Each contact's scaled local variables `(n, a1, a2, b)` in a solution
    /// `x` of the program (zero where the model has none).
    pub(crate) fn locals(&self, x: &[Real]) -> Vec<Local> {
        let at = |k: usize| x.get(k).copied().unwrap_or(Real::NAN);
        self.slots
            .iter()
            .map(|slot| {
                let mut v = Local::zeros();
                v[0] = at(slot.col);
                let mut next = slot.col + 1;
                if slot.kind.has_friction() {
                    v[1] = at(next);
                    v[2] = at(next + 1);
                    next += 2;
                }
                if slot.kind.has_torsion() {
                    v[3] = at(next);
                }
                v
            })
            .collect()
    }
}

/// A diagonal CSC matrix (upper triangle, as clarabel takes P), keeping
/// every diagonal entry, zero or not, so the pattern does not depend on
/// the values.
pub(crate) fn diagonal(d: &[Real]) -> CscMatrix<Real> {
    let n = d.len();
    CscMatrix::new(n, n, (0..=n).collect(), (0..n).collect(), d.to_vec())
}

/// The escape twist (SI, about the origin) from the multipliers `λ` of the
/// six scaled equilibrium rows: `v(c) = λ_f`, `ω = λ_m / L`, normalised so
/// that `|v(c)|² + |ω L|² = 1`.
pub(crate) fn twist_from_multipliers(scaling: &Scaling, lambda: &[Real]) -> Option<Screw> {
    if lambda.len() < 6 {
        return None;
    }
    let v_c = Vector3::new(lambda[0], lambda[1], lambda[2]);
    let w_l = Vector3::new(lambda[3], lambda[4], lambda[5]);
    let norm = (v_c.norm_squared() + w_l.norm_squared()).sqrt();
    if !(norm > 0.0 && norm.is_finite()) {
        return None;
    }
    let (v_c, w_l) = (v_c / norm, w_l / norm);
    let omega = w_l / scaling.length;
    // V(o) = V(c) + ω × (o − c) = V(c) − ω × c.
    Some(Screw::new(omega, v_c - omega.cross(&scaling.center)))
}

/// Turns raw forces into the public per-contact results.
pub(crate) fn contact_forces(
    grasp: &Grasp,
    raw: &[(Real, Vector3, Real)],
    settings: &Settings,
    scaling: &Scaling,
) -> Vec<ContactForce> {
    grasp
        .contacts()
        .iter()
        .zip(raw)
        .map(|(c, (n, t, tau))| {
            let usage = if *n > 1e-9 * scaling.force {
                c.model
                    .friction_usage(*n, t.norm(), *tau, settings.friction_margin)
                    .unwrap_or(1.0)
                    .clamp(0.0, 1.0)
            } else {
                0.0
            };
            ContactForce {
                force: c.normal.into_inner() * *n + t,
                normal_force: *n,
                tangential_force: *t,
                torsion: *tau,
                friction_usage: usage,
            }
        })
        .collect()
}

/// The objective value (SI) of a set of contact forces.
pub(crate) fn objective_value(objective: Objective, forces: &[ContactForce]) -> Real {
    match objective {
        Objective::MinNormalSum => forces.iter().map(|c| c.normal_force).sum(),
        Objective::MinMaxNormal => forces
            .iter()
            .map(|c| c.normal_force)
            .fold(Real::NEG_INFINITY, Real::max),
        Objective::MinForceNorm => forces.iter().map(|c| c.force.norm_squared()).sum(),
    }
}

/// Judges a solver outcome for the general program.
pub(crate) fn judge(
    layout: &Layout,
    grasp: &Grasp,
    external: &Wrench,
    settings: &Settings,
    scaling: &Scaling,
    outcome: &Outcome,
) -> Verdict {
    match outcome {
        Outcome::Solved { x, .. } => {
            verify::finish(grasp, external, settings, scaling, layout.locals(x))
        }
        Outcome::Infeasible { z, .. } => verify::verdict_for_twist(
            grasp,
            external,
            settings.friction_margin,
            twist_from_multipliers(scaling, z),
        ),
        Outcome::Unbounded { .. } => Verdict::Trouble(SolverTrouble::UnboundedObjective),
        Outcome::Trouble(t) => Verdict::Trouble(*t),
    }
}

/// The general path's program: in wrench space for the linear objectives
/// (see `wrench_space.rs`, faster), in contact-force space for the
/// quadratic one.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum General {
    Primal(Layout),
    Wrench(WrenchLayout),
}

impl General {
    pub(crate) fn new(grasp: &Grasp, settings: &Settings) -> General {
        match settings.objective {
            Objective::MinForceNorm => General::Primal(Layout::new(grasp, settings)),
            _ => General::Wrench(WrenchLayout::new(grasp, settings)),
        }
    }

    pub(crate) fn program(
        &self,
        grasp: &Grasp,
        external: &Wrench,
        settings: &Settings,
        scaling: &Scaling,
    ) -> ConeProgram {
        match self {
            General::Primal(l) => l.program(grasp, external, settings, scaling),
            General::Wrench(l) => l.program(grasp, external, settings, scaling),
        }
    }

    pub(crate) fn judge(
        &self,
        grasp: &Grasp,
        external: &Wrench,
        settings: &Settings,
        scaling: &Scaling,
        outcome: &Outcome,
    ) -> Verdict {
        match self {
            General::Primal(l) => judge(l, grasp, external, settings, scaling, outcome),
            General::Wrench(l) => l.judge(grasp, external, settings, scaling, outcome),
        }
    }

    /// The contact variables of a solution: from `x` in the primal form,
    /// from the dual `z` in the wrench-space form.
    pub(crate) fn locals(&self, x: &[Real], z: &[Real]) -> Vec<Local> {
        match self {
            General::Primal(l) => l.locals(x),
            General::Wrench(l) => l.locals(z),
        }
    }
}

/// The general path, fresh: build, solve (fast settings, then robust ones
/// if the answer does not verify), judge. Should the wrench-space program
/// not conclude (its unbounded directions, the escape twists, are now and
/// then too blurred to verify), the same problem is solved once more in
/// contact-force space.
pub(crate) fn solve_general(grasp: &Grasp, external: &Wrench, settings: &Settings) -> Allocation {
    let scaling = Scaling::of(grasp, external);
    let general = General::new(grasp, settings);
    let run = run_general(&general, grasp, external, settings, &scaling);
    let run = match (&run.verdict, &general) {
        (Verdict::Trouble(_), General::Wrench(_)) => {
            let primal = General::Primal(Layout::new(grasp, settings));
            let mut second = run_general(&primal, grasp, external, settings, &scaling);
            second.iterations = second.iterations.saturating_add(run.iterations);
            second.attempts = second.attempts.saturating_add(run.attempts);
            second
        }
        _ => run,
    };
    run.into_allocation(settings.objective, Path::General)
}

fn run_general(
    general: &General,
    grasp: &Grasp,
    external: &Wrench,
    settings: &Settings,
    scaling: &Scaling,
) -> solve::Run {
    let program = general.program(grasp, external, settings, scaling);
    solve::run_ladder(&program, settings.max_iterations, |o| {
        general.judge(grasp, external, settings, scaling, o)
    })
}

impl solve::Run {
    /// The public result of a finished run.
    pub(crate) fn into_allocation(self, objective: Objective, path: Path) -> Allocation {
        let mut a = Allocation {
            status: Status::SolverFailure,
            objective,
            contacts: Vec::new(),
            objective_value: None,
            residual: None,
            escape: None,
            trouble: None,
            iterations: self.iterations,
            attempts: self.attempts,
            solve_time: std::time::Duration::ZERO,
            path,
        };
        match self.verdict {
            Verdict::Optimal { contacts, residual } => {
                a.status = Status::Optimal;
                a.objective_value = Some(objective_value(objective, &contacts));
                a.residual = Some(residual);
                a.contacts = contacts;
            }
            Verdict::Infeasible(t) => {
                a.status = Status::Infeasible;
                a.escape = Some(t);
            }
            Verdict::Trouble(t) => a.trouble = Some(t),
        }
        a
    }
}

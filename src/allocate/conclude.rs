//! From an engine's answer to a verified status: the problem's context, the
//! polish and the independent check of an optimum, and the check of a
//! certificate.

use super::polish::{polish, settle};
use super::refine::{
    AMPLIFIED, Scaled, Work, raw_fraction, refine, refined_verified, verified_within,
    worth_refining,
};
use super::settings::{Objective, Task};
use super::solution::{AgentMotion, Certificate, ContactForce, Optimum, SolverTrouble, Status};
use super::verify::{
    CONE_TOL, ForceCheck, agent_forces, blocking_limits, check_certificate, check_forces,
};
use crate::agent::AgentLimit;
use crate::grasp::Grasp;
use crate::math::{Real, Vector3};
use crate::scaled::{AgentRow, BOUND_CAP, Local, ScaledContact, Scaling};
use crate::spatial::{Twist, Wrench};

/// One problem, scaled: what every formulation is built from and every
/// answer is judged against.
#[derive(Clone, Debug)]
pub(crate) struct Context<'a> {
    pub grasp: &'a Grasp,
    pub external: &'a Wrench,
    pub task: Task,
    pub scaling: Scaling,
    pub contacts: Vec<ScaledContact>,
    /// The agents' limits as scaled rows (empty without agents).
    pub rows: Vec<AgentRow>,
}

impl<'a> Context<'a> {
    pub(crate) fn new(grasp: &'a Grasp, external: &'a Wrench, task: Task) -> Context<'a> {
        Context::with_scaling(grasp, external, task, Scaling::of(grasp, external))
    }

    /// The problem in the units of another scaling (a screened support's).
    pub(crate) fn with_scaling(
        grasp: &'a Grasp,
        external: &'a Wrench,
        task: Task,
        scaling: Scaling,
    ) -> Context<'a> {
        Context {
            grasp,
            external,
            task,
            contacts: ScaledContact::all(grasp, task.friction_margin, &scaling),
            rows: AgentRow::all(grasp, &scaling),
            scaling,
        }
    }

    /// The scaled load.
    pub(crate) fn wrench(&self) -> nalgebra::SVector<Real, 6> {
        self.scaling.wrench(self.external)
    }
}

/// The status of an engine's optimum, given as each contact's scaled local
/// variables: polished, turned into SI forces, and checked. Zero within
/// the check's tolerance is set to exactly zero first; should the answer
/// then fail the check, it is polished again without that.
pub(crate) fn optimum(ctx: &Context<'_>, locals: Vec<Local>) -> Status {
    // An answer that leans on a bound capped at BOUND_CAP may be the cap's,
    // not the problem's: refused.
    let capped = ctx
        .contacts
        .iter()
        .zip(&locals)
        .any(|(c, v)| c.hi == Some(BOUND_CAP) && v[0] >= 0.5 * BOUND_CAP);
    if capped {
        return Status::SolverFailure(SolverTrouble::UnverifiedSolution { violation: 1.0 });
    }
    let w = ctx.wrench();
    let check = |x: &[Local]| {
        let forces = contact_forces(ctx, x);
        let check = check_forces(ctx.grasp, ctx.external, ctx.task.friction_margin, &forces);
        (forces, check)
    };
    let attempt = |snap: Real| {
        let mut x = locals.clone();
        polish(&ctx.contacts, &ctx.rows, &w, &mut x, snap);
        let (forces, check) = check(&x);
        (x, forces, check)
    };
    let (mut x, mut forces, mut verified) = attempt(CONE_TOL);
    if !verified.passes() {
        (x, forces, verified) = attempt(0.0);
    }
    // Where the polish cost objective, or the forces dwarf the load (a grasp
    // near its critical friction), the refinement on the active set may
    // find a better point: from the polished answer and from the engine's,
    // with full and with damped Newton steps (each found answers the others
    // missed); a point is kept only if it passes the check well inside its
    // tolerance and has the lower objective.
    let objective = ctx.task.objective;
    // The engine's own objective is computed only for an answer that passed.
    let passed = verified.passes();
    let top = forces.iter().map(|c| c.normal_force).fold(0.0, Real::max);
    let before = if passed {
        objective_value(objective, &contact_forces(ctx, &locals))
    } else {
        Real::NAN
    };
    let after = objective_value(objective, &forces);
    if passed && worth_refining(before, after, top, ctx.scaling.force) {
        let scaled = Scaled {
            contacts: &ctx.contacts,
            rows: &ctx.rows,
            wrench: w,
            objective,
        };
        let polished = std::mem::take(&mut x);
        let starts = [
            (&polished, false),
            (&polished, true),
            (&locals, false),
            (&locals, true),
        ];
        // One budget for them all (see refine::WORK).
        let mut work = Work::new();
        for (start, damped) in starts {
            let Some(mut better) = refine(scaled, start, damped, &mut work) else {
                continue;
            };
            polish(&ctx.contacts, &ctx.rows, &w, &mut better, 0.0);
            let (f, c) = check(&better);
            let value = objective_value(objective, &f);
            if refined_verified(&c) && value < objective_value(objective, &forces) {
                (forces, verified) = (f, c);
                // The polish's cost recovered, where the engine's answer is
                // trusted (forces within AMPLIFIED of the load): done.
                if value <= before && top <= AMPLIFIED * ctx.scaling.force {
                    break;
                }
            }
        }
        // The engine's own answer as it came, where neither the polish nor
        // a refinement did as well and it holds well inside the check
        // (raw_fraction): on an ill-conditioned grasp (μ 5e-5, forces 1e3
        // times the load) the polish cost 2.6e-6 of the objective that
        // either engine's own answer had, in balance to 1.3e-12.
        if before < objective_value(objective, &forces) {
            let mut raw = locals.clone();
            settle(&ctx.contacts, &mut raw);
            let (f, c) = check(&raw);
            if verified_within(&c, raw_fraction(top / ctx.scaling.force))
                && objective_value(objective, &f) < objective_value(objective, &forces)
            {
                (forces, verified) = (f, c);
            }
        }
    }
    verdict(ctx, forces, &verified)
}

/// The status of SI contact forces already polished (a support's, padded
/// with zeros): checked on the whole problem.
pub(crate) fn checked(ctx: &Context<'_>, forces: Vec<ContactForce>) -> Status {
    let check = check_forces(ctx.grasp, ctx.external, ctx.task.friction_margin, &forces);
    verdict(ctx, forces, &check)
}

/// An optimum of `forces` if `check` (theirs) passes, else the violation.
fn verdict(ctx: &Context<'_>, forces: Vec<ContactForce>, check: &ForceCheck) -> Status {
    if check.passes() {
        Status::Optimal(Optimum {
            objective_value: objective_value(ctx.task.objective, &forces),
            residual: check.residual,
            agents: agent_forces(ctx.grasp, &forces, check.force_scale),
            contacts: forces,
        })
    } else {
        Status::SolverFailure(SolverTrouble::UnverifiedSolution {
            violation: check.worst(),
        })
    }
}

/// Cartesian components below this fraction of the force scale are
/// rounding error of the frame change (a tangential force along z written
/// as (0, 2e-15, 3.27)): they are written as exactly zero.
const ROUNDING: Real = 1e-13;

/// `v` with its rounding-level components zero.
fn clean(v: Vector3, scale: Real) -> Vector3 {
    v.map(|c| if c.abs() <= ROUNDING * scale { 0.0 } else { c })
}

/// The public per-contact forces of scaled local variables.
pub(crate) fn contact_forces(ctx: &Context<'_>, x: &[Local]) -> Vec<ContactForce> {
    contact_forces_rounded_at(ctx, x, ctx.scaling.force)
}

/// [`contact_forces`] with components at or below rounding of `scale`
/// (N) written as 0, rather than of the context's force scale: for a load
/// far smaller than the scale its context was made for (a family's tiny
/// load), its own size.
pub(crate) fn contact_forces_rounded_at(
    ctx: &Context<'_>,
    x: &[Local],
    scale: Real,
) -> Vec<ContactForce> {
    let margin = ctx.task.friction_margin;
    ctx.grasp
        .contacts()
        .iter()
        .zip(&ctx.contacts)
        .zip(x)
        .map(|((c, sc), v)| {
            let (n, t, tau) = sc.to_si(v, &ctx.scaling);
            let usage = if n > CONE_TOL * ctx.scaling.force {
                c.model
                    .friction_usage(n, t.norm(), tau, margin)
                    .unwrap_or(1.0)
                    .clamp(0.0, 1.0)
            } else {
                0.0
            };
            ContactForce {
                force: clean(c.normal.into_inner() * n + t, scale),
                normal_force: n,
                tangential_force: clean(t, scale),
                torsion: tau,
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

/// The status of a claimed infeasibility with its certificate (if one
/// could be read off the engine's answer): verified, with the agent limits
/// it leans on.
pub(crate) fn escape(ctx: &Context<'_>, certificate: Option<Certificate>) -> Status {
    let (grasp, external, margin) = (ctx.grasp, ctx.external, ctx.task.friction_margin);
    match certificate {
        Some(mut c) if check_certificate(grasp, external, margin, &c) => {
            c.blocking = blocking_limits(grasp, external, margin, &c);
            Status::Infeasible(c)
        }
        _ => Status::SolverFailure(SolverTrouble::UnverifiedInfeasibility),
    }
}

/// The multipliers `λ` of the six scaled equilibrium rows (up to a positive
/// factor) of a twist about the origin (SI): the inverse of
/// [`certificate_from_multipliers`] without agents, `λ = (v(c) ; ω L)`
/// with `v(c) = v(o) + ω × c`.
pub(crate) fn multipliers_of_twist(ctx: &Context<'_>, twist: &Twist) -> [Real; 6] {
    let v_c = twist.linear + twist.angular.cross(&ctx.scaling.center);
    let w_l = twist.angular * ctx.scaling.length;
    [v_c.x, v_c.y, v_c.z, w_l.x, w_l.y, w_l.z]
}

/// The certificate (SI, twist about the origin) from the multipliers `λ`
/// of the six scaled equilibrium rows and `m` of the agent rows
/// ([`Context::rows`], in order; empty without agents): `v(c) = λ_f`, `ω =
/// λ_m / L`, each agent's joint velocities `q̇_j = −Σ ± m_r / σ_j` over its
/// two rows of joint `j`, its total multiplier `ρ_a = m_r` of its total row,
/// all divided by the norm of `(λ, m)`, so that without agents `|v(c)|² +
/// |ω L|² = 1`.
pub(crate) fn certificate_from_multipliers(
    ctx: &Context<'_>,
    lambda: &[Real],
    rows: &[Real],
) -> Option<Certificate> {
    let [l0, l1, l2, l3, l4, l5] = *lambda.get(..6)? else {
        return None;
    };
    let rows = rows.get(..ctx.rows.len())?;
    let v_c = Vector3::new(l0, l1, l2);
    let w_l = Vector3::new(l3, l4, l5);
    let m2: Real = rows.iter().map(|m| m * m).sum();
    let norm = (v_c.norm_squared() + w_l.norm_squared() + m2).sqrt();
    if !(norm > 0.0 && norm.is_finite()) {
        return None;
    }
    let (v_c, w_l) = (v_c / norm, w_l / norm);
    let omega = w_l / ctx.scaling.length;
    let mut agents = vec![AgentMotion::default(); ctx.grasp.agents().len()];
    for (row, m) in ctx.rows.iter().zip(rows) {
        let m = m / norm;
        if m == 0.0 {
            continue;
        }
        let motion = &mut agents[row.agent];
        match row.limit {
            AgentLimit::TotalNormalForce => {
                *motion.total_normal_multiplier.get_or_insert(0.0) += m;
            }
            AgentLimit::Joint(q) => {
                let joints = ctx.grasp.agents()[row.agent].joints.as_ref()?.joints();
                let qdot = motion
                    .joint_velocities
                    .get_or_insert_with(|| vec![0.0; joints]);
                qdot[q] -= row.sign * m / row.scale;
            }
        }
    }
    if agents.iter().all(|a| *a == AgentMotion::default()) {
        agents.clear();
    }
    Some(Certificate {
        // v(o) = v(c) + ω × (o − c) = v(c) − ω × c.
        twist: Twist::new(omega, v_c - omega.cross(&ctx.scaling.center)),
        agents,
        blocking: Vec::new(),
    })
}

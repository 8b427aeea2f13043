//! Independent checks of an answer, from the returned forces alone.
//!
//! The solver's own residuals are not trusted: before an allocation is
//! called `optimal`, its SI forces are put back into the physics (the
//! equilibrium and every cone and bound, exactly as the problem format
//! states them), and before it is called `infeasible`, the escape twist is
//! checked to be a certificate by the power argument of
//! [`check_certificate`].

use super::model::{BOUND_CAP, Scaling};
use super::polish::{Frame, Local, polish, to_si};
use super::solve::Verdict;
use super::types::{Settings, SolverTrouble, Twist};
use crate::error::InputError;
use crate::grasp::Grasp;
use crate::math::{Real, Vector3, in_range3};
use crate::screw::Wrench;

/// The largest equilibrium residual an `optimal` answer may have, relative
/// to the problem's force scale (forces) and force scale times length
/// scale (torques); see [`ForceCheck`].
pub const EQUILIBRIUM_TOL: Real = 1e-9;

/// The largest cone or bound violation an `optimal` answer may have,
/// relative to the force scale.
pub const CONE_TOL: Real = 1e-9;

/// What [`check_forces`] found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForceCheck {
    /// The largest absolute component of `Σ w_i + w_ext` (N or N·m about
    /// the origin): the `residual` of the solution format.
    pub residual: Real,
    /// The equilibrium residual, relative: force components over the force
    /// scale, torque components (about the contacts' centroid) over the
    /// force scale times the length scale.
    pub equilibrium: Real,
    /// The worst cone, bound or tangency violation over the force scale.
    pub cone: Real,
    /// The force scale (N): the largest of the load and the contact forces.
    pub force_scale: Real,
    /// The length scale (m): the contacts' spread about their centroid.
    pub length_scale: Real,
}

impl ForceCheck {
    /// The worst relative violation.
    pub fn worst(&self) -> Real {
        self.equilibrium.max(self.cone)
    }

    /// Whether it passes [`EQUILIBRIUM_TOL`] and [`CONE_TOL`].
    pub fn passes(&self) -> bool {
        self.equilibrium <= EQUILIBRIUM_TOL && self.cone <= CONE_TOL
    }
}

/// Checks an external wrench: every component 0 or finite with magnitude
/// from [`crate::math::MIN_MAGNITUDE`] to [`crate::math::MAX_MAGNITUDE`]; errors name `external_wrench.force` or `.torque`.
pub fn validate_wrench(w: &Wrench) -> Result<(), InputError> {
    if !in_range3(&w.resultant) {
        return Err(InputError::new(
            "external_wrench.force",
            crate::math::RANGE3,
        ));
    }
    if !in_range3(&w.moment) {
        return Err(InputError::new(
            "external_wrench.torque",
            crate::math::RANGE3,
        ));
    }
    Ok(())
}

/// Checks forces `(n_i, t_i, τ_i)` (N, N, N·m) against equilibrium with
/// `external` and every contact's cone (friction reduced by
/// `friction_margin`) and bounds.
pub fn check_forces(
    grasp: &Grasp,
    external: &Wrench,
    friction_margin: Real,
    forces: &[(Real, Vector3, Real)],
) -> ForceCheck {
    let (center, _) = grasp.center_and_length();
    let length = super::model::length_scale(grasp, external);
    let keep = 1.0 - friction_margin;
    let mut f_sum = external.resultant;
    let mut m_sum = external.moment_at(&center);
    let mut worst_force: Real = 0.0;
    for (c, (n, t, tau)) in grasp.contacts().iter().zip(forces) {
        let nu = c.normal.into_inner();
        let f = nu * *n + t;
        worst_force = worst_force.max(f.norm());
        f_sum += f;
        m_sum += (c.position - center).cross(&f) + nu * *tau;
    }
    let force_scale = super::model::force_scale(grasp, external, &center, length).max(worst_force);
    let mut cone: Real = 0.0;
    if forces.len() != grasp.len() {
        cone = Real::INFINITY;
    }
    for (c, (n, t, tau)) in grasp.contacts().iter().zip(forces) {
        let nu = c.normal.into_inner();
        let (n, tn, tau) = (*n, t.norm(), *tau);
        let mu = keep * c.model.friction();
        let gamma = keep * c.model.torsional_friction();
        // Components the model forbids count directly (torsion over L);
        // the allowed ones give the cone's demand, which must not exceed
        // n. Its excess is in normal-force units; a tangential error is μ'
        // times it, so the stricter of the two is kept.
        let mut forbidden: Real = 0.0;
        let mut demand2: Real = 0.0;
        if mu > 0.0 {
            demand2 += (tn / mu).powi(2);
        } else {
            forbidden += tn;
        }
        if gamma > 0.0 {
            demand2 += (tau / gamma).powi(2);
        } else {
            forbidden += tau.abs() / length;
        }
        let over = forbidden.max((demand2.sqrt() - n).max(0.0) * mu.max(1.0));
        let below = (c.min_normal_force - n).max(0.0).max(-n);
        let above = c.max_normal_force.map_or(0.0, |hi| (n - hi).max(0.0));
        let tangency = t.dot(&nu).abs();
        let v = over.max(below).max(above).max(tangency) / force_scale;
        cone = cone.max(if v.is_nan() { Real::INFINITY } else { v });
    }
    let equilibrium = (f_sum.amax() / force_scale).max(m_sum.amax() / (force_scale * length));
    let residual = forces
        .iter()
        .zip(grasp.contacts())
        .map(|((n, t, tau), c)| c.wrench(*n, t, *tau))
        .fold(*external, |a, b| a + b)
        .to_vector6()
        .amax();
    ForceCheck {
        residual: if residual.is_nan() {
            Real::INFINITY
        } else {
            residual
        },
        equilibrium: if equilibrium.is_nan() {
            Real::INFINITY
        } else {
            equilibrium
        },
        cone,
        force_scale,
        length_scale: length,
    }
}

/// The verdict on a solver's solution, given as each contact's scaled local
/// variables: polished, turned into SI forces, and checked.
pub(crate) fn finish(
    grasp: &Grasp,
    external: &Wrench,
    settings: &Settings,
    scaling: &Scaling,
    mut locals: Vec<Local>,
) -> Verdict {
    // An answer that leans on a bound capped at BOUND_CAP may be the cap's,
    // not the problem's: refused.
    let capped = grasp.contacts().iter().zip(&locals).any(|(c, v)| {
        c.max_normal_force
            .is_some_and(|hi| hi / scaling.force > BOUND_CAP)
            && v[0] >= 0.5 * BOUND_CAP
    });
    if capped {
        return Verdict::Trouble(SolverTrouble::UnverifiedSolution { violation: 1.0 });
    }
    let frames = Frame::all(grasp, settings, scaling);
    polish(&frames, scaling.scaled_wrench(external), &mut locals);
    let raw = to_si(&frames, scaling, &locals);
    let check = check_forces(grasp, external, settings.friction_margin, &raw);
    if check.passes() {
        Verdict::Optimal {
            contacts: super::model::contact_forces(grasp, &raw, settings, scaling),
            residual: check.residual,
        }
    } else {
        Verdict::Trouble(SolverTrouble::UnverifiedSolution {
            violation: check.worst(),
        })
    }
}

/// The verdict on a claimed infeasibility with its escape twist (if one
/// could be read off the solver's certificate).
pub(crate) fn verdict_for_twist(
    grasp: &Grasp,
    external: &Wrench,
    friction_margin: Real,
    twist: Option<Twist>,
) -> Verdict {
    match twist {
        Some(t) if check_certificate(grasp, external, friction_margin, &t) => {
            Verdict::Infeasible(t)
        }
        _ => Verdict::Trouble(SolverTrouble::UnverifiedInfeasibility),
    }
}

/// Whether `twist` proves that no admissible contact forces hold the
/// object against `external`: the power argument (Farkas' lemma).
///
/// With `g_i = v(p_i)` the velocity of contact point `i` under the twist,
/// the least power contact `i` can do per newton of normal force is
/// `c_i = ν_i · g_i − ‖(μ'_i g_t, γ'_i ν_i · ω)‖` (`g_t` the tangential part
/// of `g_i`, `μ' = (1 − s) μ`, `γ' = (1 − s) γ`), so over its normal-force
/// range it does at least `min_i = n_lo c_i` (if `c_i ≥ 0`) or `n_hi c_i`.
/// Equilibrium needs the contacts' power to be `−[w_ext | T]`; if
/// `Σ min_i + [w_ext | T] > 0` that is impossible. (Usually the load does
/// positive power along `T`; with lower force bounds the fingers' least
/// push alone can be what no admissible force can balance.)
///
/// A contact with `c_i < 0` and no upper bound could do unbounded negative
/// power; `c_i` within `1e-9` of the twist's size at the contacts (the
/// largest of `|g_i| + γ'_i |ω|` and `|ω|` times the contacts' spread)
/// below zero is
/// taken as zero (holding the object would need forces beyond 1e9 times
/// the load), and the sum must exceed zero by `1e-9` of the terms'
/// magnitudes.
pub fn check_certificate(
    grasp: &Grasp,
    external: &Wrench,
    friction_margin: Real,
    twist: &Twist,
) -> bool {
    let keep = 1.0 - friction_margin;
    let (center, length) = grasp.center_and_length();
    let omega = twist.resultant;
    let v_c = twist.moment_at(&center);
    let speeds: Vec<(Vector3, Real)> = grasp
        .contacts()
        .iter()
        .map(|c| {
            (
                v_c + omega.cross(&(c.position - center)),
                c.normal.dot(&omega),
            )
        })
        .collect();
    let g_scale = speeds
        .iter()
        .map(|(g, _)| g.norm())
        .fold(omega.norm() * length, Real::max);
    let p_ext = external.resultant.dot(&v_c) + external.moment_at(&center).dot(&omega);
    if !(g_scale > 0.0 && p_ext.is_finite()) {
        return false;
    }
    let mut total = p_ext;
    let mut magnitude = p_ext.abs();
    for (c, (g, spin)) in grasp.contacts().iter().zip(&speeds) {
        let nu = c.normal.into_inner();
        let gn = nu.dot(g);
        let gt = (g - nu * gn).norm();
        let mu = keep * c.model.friction();
        let gamma = keep * c.model.torsional_friction();
        let mut ci = gn - (mu * gt).hypot(gamma * spin);
        if ci < 0.0 && ci >= -1e-9 * g_scale {
            ci = 0.0;
        }
        let least = if ci >= 0.0 {
            c.min_normal_force * ci
        } else {
            match c.max_normal_force {
                Some(hi) => hi * ci,
                None => return false,
            }
        };
        total += least;
        magnitude += least.abs();
    }
    total > 1e-9 * magnitude && total.is_finite()
}

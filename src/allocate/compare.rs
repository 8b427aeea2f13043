//! The optimum beside the analytic allocation, for three contacts.

use super::solution::{Allocation, ContactForce};
use super::verify::{agent_forces, broken_limits};
use crate::agent::AgentLimit;
use crate::closed_form::{AnalyticAllocation, AnalyticError, analytic_allocation};
use crate::contact::Contact;
use crate::grasp::Grasp;
use crate::math::Real;
use crate::scaled::Scaling;
use crate::screw::Screw;
use crate::spatial::Wrench;

/// What the cone program's optimum gains over the paper's closed forms.
#[derive(Clone, Debug, PartialEq)]
pub struct AnalyticComparison {
    /// The analytic allocation (§4 normal forces, §5 friction forces).
    pub analytic: AnalyticAllocation,
    /// The optimum's normal-force sum (N), when optimal.
    pub optimum_normal_sum: Option<Real>,
    /// `(analytic − optimum) / analytic` normal-force sums: the fraction of
    /// squeezing the optimum saves (negative where the analytic allocation
    /// squeezes less, which it can only do by slipping or pulling); `None`
    /// without an optimum or where the analytic sum is not positive.
    pub saving: Option<Real>,
    /// The largest difference (N) between the tangential forces §5 assigns
    /// at the optimum's normal forces and torsions,
    /// `W_T = −w_ext − Σ n_i N_i − Σ τ_i Ω N_i`, and the optimiser's own:
    /// a consistency check that is at rounding level.
    pub optimum_check: Option<Real>,
    /// Per agent of the grasp: the analytic allocation's joint torques `τ =
    /// Jᵀ f_a + bias` (N·m, or N for a prismatic joint; `f_a` the forces the
    /// agent's contacts apply to the object), `None` without a Jacobian (empty without
    /// agents). The closed forms know nothing of the agents' limits.
    pub joint_torques: Vec<Option<Vec<Real>>>,
    /// The agents' limits the analytic allocation breaks, as `(agent,
    /// limit)`: beyond the limit by more than the check's tolerance.
    pub broken_limits: Vec<(usize, AgentLimit)>,
}

/// The fraction of squeezing the optimum saves against the analytic
/// allocation, `(analytic − optimum) / analytic` (normal-force sums, N);
/// `None` where the analytic sum is not positive (a zero load's, or one
/// that pulls), so no NaN or infinite percentage is ever shown.
pub fn saving(analytic_normal_sum: Real, optimum_normal_sum: Real) -> Option<Real> {
    (analytic_normal_sum > 0.0 && analytic_normal_sum.is_finite())
        .then(|| (analytic_normal_sum - optimum_normal_sum) / analytic_normal_sum)
}
/// Compares `allocation` (of three contacts holding the object against
/// `external`) with the analytic allocation. `None` unless the grasp has
/// exactly three contacts; `Some(Err)` names the singular configuration
/// where the closed forms do not exist.
pub fn compare_with_analytic(
    grasp: &Grasp,
    external: &Wrench,
    friction_margin: Real,
    allocation: &Allocation,
) -> Option<Result<AnalyticComparison, AnalyticError>> {
    let &[c0, c1, c2] = grasp.contacts() else {
        return None;
    };
    let contacts: [Contact; 3] = [c0, c1, c2];
    Some(
        analytic_allocation(&contacts, external, friction_margin).map(|analytic| {
            let forces = allocation.contacts();
            let optimal = forces.len() == 3;
            let optimum_normal_sum = optimal.then(|| forces.iter().map(|c| c.normal_force).sum());
            let saving = optimum_normal_sum.and_then(|opt| saving(analytic.normal_sum, opt));
            let optimum_check = optimal.then(|| {
                let w_t = (0..3).fold(-Screw::from(*external), |w, i| {
                    let c = &forces[i];
                    w - contacts[i].normal_line() * c.normal_force
                        - Screw::couple(contacts[i].normal.into_inner() * c.torsion)
                });
                let t = analytic.basis.friction_forces(&w_t);
                (0..3)
                    .map(|i| (t[i] - forces[i].tangential_force).norm())
                    .fold(0.0, Real::max)
            });
            let analytic_forces: Vec<ContactForce> = (0..3)
                .map(|i| {
                    let (n, t) = (analytic.normal_forces[i], analytic.tangential_forces[i]);
                    ContactForce {
                        force: contacts[i].normal.into_inner() * n + t,
                        normal_force: n,
                        tangential_force: t,
                        ..ContactForce::ZERO
                    }
                })
                .collect();
            let scale = Scaling::of(grasp, external).force;
            AnalyticComparison {
                analytic,
                optimum_normal_sum,
                saving,
                optimum_check,
                joint_torques: agent_forces(grasp, &analytic_forces, scale)
                    .into_iter()
                    .map(|a| a.joint_torques)
                    .collect(),
                broken_limits: broken_limits(grasp, &analytic_forces, scale),
            }
        }),
    )
}

//! The analytic allocation for three contacts (the crate root's "How the
//! pieces fit"): what the closed forms alone assign, and what the cone
//! program's optimum is compared against.
//!
//! 1. §4 expands `W = −w_ext` over the unit normal lines `N_i = (ν_i ; p_i ×
//!    ν_i)`: `W = Σ (x_i + ε y_i) N_i`. The real parts `x_i` are the analytic
//!    normal forces.
//! 2. §5 turns the rest, `W_T = W − Σ x_i N_i` (eq. 12), into a friction
//!    force at each contact through the bi-orthogonal basis.
//! 3. Each contact's friction usage says whether that allocation would slip.

use crate::closed_form::expansion::{ExpansionError, expand_wrench};
use crate::closed_form::friction::{FrictionBasis, FrictionBasisError};
use crate::contact::Contact;
use crate::dual::Dual;
use crate::math::{Real, Vector3};
use crate::screw::Screw;
use crate::spatial::Wrench;

/// Why the analytic allocation does not exist.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum AnalyticError {
    /// The §5 basis does not exist.
    #[error("{0}")]
    Basis(FrictionBasisError),
    /// The §4 expansion does not exist (`Re G` vanishes, or the
    /// multipliers overflow). The basis check refuses coplanar normals
    /// first, so this is reached only where the two tests' thresholds
    /// disagree.
    #[error("{0}")]
    Expansion(ExpansionError),
}

impl AnalyticError {
    /// The reason as the `analytic.status` string of the problem format.
    pub fn code(&self) -> &'static str {
        match self {
            AnalyticError::Basis(e) => e.code(),
            AnalyticError::Expansion(ExpansionError::DependentResultants { .. }) => {
                "coplanar_normals"
            }
            AnalyticError::Expansion(ExpansionError::Overflow) => "overflow",
        }
    }
}

/// The analytic allocation of three contacts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnalyticAllocation {
    /// The §4 multipliers `f̂_i = x_i + ε y_i` expanding `W = −w_ext` over
    /// the unit normal lines (`x_i` in N, `y_i` in N·m).
    pub dual_multipliers: [Dual; 3],
    /// The analytic normal forces `x_i` (N).
    pub normal_forces: [Real; 3],
    /// The §5 friction forces completing them to equilibrium (N, object frame).
    pub tangential_forces: [Vector3; 3],
    /// Per contact, `‖t_i‖ / ((1 − s) μ_i x_i)`: above 1 the allocation
    /// would slip. `None` where the finger would have to pull (a negative
    /// normal force), or where friction is needed with no normal force or
    /// no friction to give; 0 for an idle finger.
    pub friction_usage: [Option<Real>; 3],
    /// `Σ x_i` (N), to set beside the optimum's normal-force sum.
    pub normal_sum: Real,
    /// The §5 basis used.
    pub basis: FrictionBasis,
}

/// The analytic allocation of three `contacts` holding the object against
/// `external` (the wrench the world applies, N and N·m about the origin),
/// friction usage measured against the limits reduced by `friction_margin`.
///
/// Fails with the singular configuration that prevents a closed form
/// ([`AnalyticError`]; coplanar normals stop §4 and §5 alike).
/// Torsion is not used: a soft finger is treated here as a point contact.
pub fn analytic_allocation(
    contacts: &[Contact; 3],
    external: &Wrench,
    friction_margin: Real,
) -> Result<AnalyticAllocation, AnalyticError> {
    let basis = FrictionBasis::new(contacts.map(|c| c.position), contacts.map(|c| c.normal))
        .map_err(AnalyticError::Basis)?;
    let lines = contacts.map(|c| c.normal_line());
    let w = -Screw::from(*external);
    let dual_multipliers = expand_wrench(&w, &lines).map_err(AnalyticError::Expansion)?;
    let normal_forces = dual_multipliers.map(|f| f.re);
    let w_t = w - (0..3).map(|i| lines[i] * normal_forces[i]).sum::<Screw>();
    let tangential_forces = basis.friction_forces(&w_t);
    // A finger that would have to pull has no usage, even with no
    // tangential force to carry (the model's ratio reads 0 for that); an
    // idle one (no force at all, as under no load) uses none.
    let friction_usage: [Option<Real>; 3] = std::array::from_fn(|i| {
        contacts[i]
            .model
            .friction_usage(
                normal_forces[i],
                tangential_forces[i].norm(),
                0.0,
                friction_margin,
            )
            .filter(|_| normal_forces[i] >= 0.0)
    });
    Ok(AnalyticAllocation {
        dual_multipliers,
        normal_forces,
        tangential_forces,
        friction_usage,
        normal_sum: normal_forces.iter().sum(),
        basis,
    })
}

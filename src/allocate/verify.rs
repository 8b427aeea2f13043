//! Independent checks of an answer, from the returned SI forces alone.
//!
//! The solver's own residuals are not trusted: before an allocation is
//! called `optimal`, its SI forces are put back into the physics (the
//! equilibrium and every cone and bound, exactly as the problem format
//! states them), and before it is called `infeasible`, the escape twist is
//! checked to be a certificate by the power argument of
//! [`check_certificate`]. Both measure against the problem's own scales
//! ([`crate::scaled::length_scale`], [`crate::scaled::force_scale`]).

use super::solution::ContactForce;
use crate::grasp::Grasp;
use crate::math::Real;
use crate::scaled::{force_scale, length_scale};
use crate::spatial::{Twist, Wrench};

/// The largest equilibrium residual an `optimal` answer may have, relative
/// to the problem's force scale (forces) and force scale times length
/// scale (torques); see [`ForceCheck`]. Two orders of magnitude above what
/// the polish leaves (about 1e-15), two below what any engine's
/// tolerances would leave unpolished.
pub const EQUILIBRIUM_TOL: Real = 1e-9;

/// The largest cone or bound violation an `optimal` answer may have,
/// relative to the force scale (as [`EQUILIBRIUM_TOL`]).
pub const CONE_TOL: Real = 1e-9;

/// A contact's least power per newton of normal force may fall this far
/// below zero, relative to the twist's speed at the contacts, and count as
/// zero: stopping the motion would then need forces beyond 1e9 times the
/// load. The certificate's sum must also exceed zero by this fraction of
/// its terms' magnitudes.
pub const CERTIFICATE_TOL: Real = 1e-9;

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
    /// The force scale (N): the problem's, or the largest contact force if
    /// larger.
    pub force_scale: Real,
    /// The length scale (m): the problem's.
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

fn finite_or_inf(x: Real) -> Real {
    if x.is_nan() { Real::INFINITY } else { x }
}

/// Checks contact forces (N, N·m; one per contact, in order) against
/// equilibrium with `external` (the world's wrench, N and N·m about the
/// origin) and every contact's cone (friction reduced by `friction_margin`)
/// and bounds. Only `normal_force`, `tangential_force` and `torsion` are
/// read; `force` and `friction_usage` are the caller's to keep consistent.
pub fn check_forces(
    grasp: &Grasp,
    external: &Wrench,
    friction_margin: Real,
    forces: &[ContactForce],
) -> ForceCheck {
    let center = grasp.centroid();
    let length = length_scale(grasp, external);
    let mut f_sum = external.force;
    let mut m_sum = external.torque_at(&center);
    let mut worst_force: Real = 0.0;
    for (c, x) in grasp.contacts().iter().zip(forces) {
        let nu = c.normal.into_inner();
        let f = nu * x.normal_force + x.tangential_force;
        worst_force = worst_force.max(f.norm());
        f_sum += f;
        m_sum += (c.position - center).cross(&f) + nu * x.torsion;
    }
    let force_scale = force_scale(grasp, external, &center, length).max(worst_force);
    let mut cone: Real = if forces.len() == grasp.len() {
        0.0
    } else {
        Real::INFINITY
    };
    for (c, x) in grasp.contacts().iter().zip(forces) {
        let nu = c.normal.into_inner();
        let (n, tn, tau) = (x.normal_force, x.tangential_force.norm(), x.torsion);
        let (mu, gamma) = c.model.limits(friction_margin);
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
        let tangency = x.tangential_force.dot(&nu).abs();
        let v = over.max(below).max(above).max(tangency) / force_scale;
        cone = cone.max(finite_or_inf(v));
    }
    let equilibrium = (f_sum.amax() / force_scale).max(m_sum.amax() / (force_scale * length));
    let residual = forces
        .iter()
        .zip(grasp.contacts())
        .map(|(x, c)| c.wrench(x.normal_force, &x.tangential_force, x.torsion))
        .fold(*external, |a, b| a + b)
        .amax();
    ForceCheck {
        residual: finite_or_inf(residual),
        equilibrium: finite_or_inf(equilibrium),
        cone,
        force_scale,
        length_scale: length,
    }
}

/// Whether `twist` proves that no admissible contact forces hold the
/// object against `external`: the power argument (Farkas' lemma).
///
/// With `g_i = v(p_i)` the velocity of contact point `i` under the twist,
/// the least power contact `i` can do per newton of normal force is
/// `c_i = ν_i · g_i − ‖(μ'_i g_t, γ'_i ν_i · ω)‖` (`g_t` the tangential part
/// of `g_i`, `μ' = (1 − s) μ`, `γ' = (1 − s) γ`), so over its normal-force
/// range it does at least `n_lo c_i` (if `c_i ≥ 0`) or `n_hi c_i`.
/// Equilibrium needs the contacts' power to be `−w_ext · T`; if
/// `Σ_i least_i + w_ext · T > 0` that is impossible. (Usually the load does
/// positive power along `T`; with lower force bounds the fingers' least
/// push alone can be what no admissible force can balance.)
///
/// A contact with `c_i < 0` and no upper bound could do unbounded negative
/// power; `c_i` within [`CERTIFICATE_TOL`] of the twist's speed scale
/// below zero is taken as zero. The speed scale is the largest of
/// `|g_i| + γ'_i |ω|` over the contacts and `|ω| L`, with `L` the
/// problem's length scale (also for contacts that all coincide). The sum
/// must exceed zero by [`CERTIFICATE_TOL`] of the terms' magnitudes.
pub fn check_certificate(
    grasp: &Grasp,
    external: &Wrench,
    friction_margin: Real,
    twist: &Twist,
) -> bool {
    // Velocities and torques are taken about the centroid: the same numbers
    // as about the origin, with less cancellation for grasps far from it.
    let center = grasp.centroid();
    let length = length_scale(grasp, external);
    let omega = twist.angular;
    let v_c = twist.velocity_at(&center);
    let mut speed = omega.norm() * length;
    let contacts: Vec<(Real, Real)> = grasp
        .contacts()
        .iter()
        .map(|c| {
            let g = v_c + omega.cross(&(c.position - center));
            let nu = c.normal.into_inner();
            let gn = nu.dot(&g);
            let gt = (g - nu * gn).norm();
            let (mu, gamma) = c.model.limits(friction_margin);
            speed = speed.max(g.norm() + gamma * omega.norm());
            (gn, (mu * gt).hypot(gamma * nu.dot(&omega)))
        })
        .collect();
    let p_ext = external.force.dot(&v_c) + external.torque_at(&center).dot(&omega);
    if !(speed > 0.0 && p_ext.is_finite()) {
        return false;
    }
    let mut total = p_ext;
    let mut magnitude = p_ext.abs();
    for (c, (gn, slip)) in grasp.contacts().iter().zip(contacts) {
        let mut ci = gn - slip;
        if ci < 0.0 && ci >= -CERTIFICATE_TOL * speed {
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
    total > CERTIFICATE_TOL * magnitude && total.is_finite()
}

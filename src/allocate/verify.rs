//! Independent checks of an answer, from the returned SI forces alone.
//!
//! The solver's own residuals are not trusted: before an allocation is
//! called `optimal`, its SI forces are put back into the physics (the
//! equilibrium and every cone and bound, exactly as the problem format
//! states them), and before it is called `infeasible`, the escape twist is
//! checked to be a certificate by the power argument of
//! [`check_certificate`]. Both measure against the problem's own scales
//! ([`crate::scaled::length_scale`], [`crate::scaled::force_scale`]).

use super::solution::{AgentForces, AgentMotion, Certificate, ContactForce};
use crate::agent::{Agent, AgentLimit};
use crate::grasp::Grasp;
use crate::math::{Real, Vector3};
use crate::scaled::{force_scale, length_scale, load_torque_at};
use crate::spatial::Wrench;

/// The largest equilibrium residual an `optimal` answer may have, relative
/// to the load's force scale (forces) and force scale times length scale
/// (torques), or to [`BALANCE_ROUNDING`] of the largest contact force where
/// that is larger; see [`ForceCheck`]. Two orders of magnitude above what
/// the polish leaves (about 1e-15), two below what any engine's
/// tolerances would leave unpolished.
pub const EQUILIBRIUM_TOL: Real = 1e-9;

/// Forces far beyond the load (near critical friction) cannot sum to
/// better than their rounding: the equilibrium residual is measured
/// against the load's force scale or this fraction of the largest contact
/// force, whichever is larger. With [`EQUILIBRIUM_TOL`], a residual of
/// 1e-13 of the largest force (some 500 roundings) is allowed, so forces
/// up to 1e4 times the load are held to 1e-9 of the load itself. (Measured
/// against the largest force alone, an answer with forces of 6.5e10 N
/// passed with 20 N of a 21 N load unbalanced.)
pub const BALANCE_ROUNDING: Real = 1e-4;

/// The largest cone or bound violation an `optimal` answer may have,
/// relative to the force scale (as [`EQUILIBRIUM_TOL`]).
pub const CONE_TOL: Real = 1e-9;

/// A contact's least power per newton of normal force may fall this far
/// below zero, relative to the twist's speed at the contacts, and count as
/// zero: stopping the motion would then need forces beyond 1e9 times the
/// load. The certificate's sum must also exceed zero by this fraction of
/// its terms' magnitudes.
pub const CERTIFICATE_TOL: Real = 1e-9;

/// How far below zero, in [`CERTIFICATE_TOL`] of the speed scale, a
/// contact's least power per newton may fall and count as zero: a tenth,
/// so that a certificate we give holds under any check with the tolerance
/// 1e-9 of a speed scale (an independent reviewer's, with another speed
/// scale, refused 37 of 264 at the full tolerance, with `c_i` 1.0 to 1.6
/// times it below zero).
const BELOW: Real = 0.1;

/// The share of the velocities' sizes that counts as their rounding in the
/// certificate check: with [`CERTIFICATE_TOL`], 1e-13 of them.
const ROUNDING: Real = 1e-4;

/// What [`check_forces`] found.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ForceCheck {
    /// The largest absolute component of `Σ w_i + w_ext` (N or N·m about
    /// the origin): the `residual` of the solution format.
    pub residual: Real,
    /// The equilibrium residual, relative: force components over the
    /// load's force scale (or [`BALANCE_ROUNDING`] of the largest contact
    /// force, if larger), torque components (about the contacts' centroid)
    /// over that times the length scale.
    pub equilibrium: Real,
    /// The worst cone, bound or tangency violation over the force scale.
    pub cone: Real,
    /// The worst agent-limit violation: a total normal force over the
    /// force scale, a joint effort over the force scale times the joint's
    /// Jacobian column norm (the effort a unit force along it makes); each
    /// limit's scale at most 1000 times the limit.
    pub agents: Real,
    /// The force scale (N): the problem's, or the largest contact force if
    /// larger. The cone, bound and agent violations are relative to it, so
    /// where forces dwarf the load (near critical friction, or a squeeze
    /// given from elsewhere) an error below 1e-9 of the largest force
    /// passes, however large against the load.
    pub force_scale: Real,
    /// The load's own force scale (N): `force_scale` when no contact force
    /// exceeds it.
    pub load_scale: Real,
    /// The length scale (m): the problem's.
    pub length_scale: Real,
}

impl ForceCheck {
    /// The worst relative violation.
    pub fn worst(&self) -> Real {
        self.equilibrium.max(self.cone).max(self.agents)
    }

    /// Whether it passes [`EQUILIBRIUM_TOL`] and [`CONE_TOL`] (the latter
    /// also for the agents' limits).
    pub fn passes(&self) -> bool {
        self.equilibrium <= EQUILIBRIUM_TOL && self.cone <= CONE_TOL && self.agents <= CONE_TOL
    }

    /// Whether every relative violation is at most `tolerance` (for forces
    /// from elsewhere, such as a simulator's, judged more loosely than
    /// [`ForceCheck::passes`] judges the allocator's own).
    pub fn passes_within(&self, tolerance: Real) -> bool {
        self.worst() <= tolerance && self.force_scale.is_finite()
    }

    /// Whether the balance is judged only to the rounding of forces that
    /// dwarf the load (the largest above `1 / BALANCE_ROUNDING` times the
    /// load's force scale): a pass then says no more than that.
    pub fn balance_to_rounding(&self) -> bool {
        BALANCE_ROUNDING * self.force_scale > self.load_scale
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
    let load_scale = force_scale(grasp, external, &center, length);
    let force_scale = load_scale.max(worst_force);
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
    let agents = if forces.len() == grasp.len() {
        agent_violation(grasp, forces, force_scale)
    } else {
        Real::INFINITY
    };
    let balance_scale = load_scale.max(BALANCE_ROUNDING * worst_force);
    let equilibrium = (f_sum.amax() / balance_scale).max(m_sum.amax() / (balance_scale * length));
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
        agents,
        force_scale,
        load_scale,
        length_scale: length,
    }
}

/// The forces an agent applies, in its listed order (N).
fn stacked(agent: &Agent, forces: &[ContactForce]) -> Vec<Vector3> {
    agent.contacts.iter().map(|&i| forces[i].force).collect()
}

/// A limit's scale is at most this many times the limit itself: a limit
/// far below the force scale (a joint limit of 1e-12 N·m against 0.25 N·m)
/// is then held to 1e-6 of itself, where against the force scale alone an
/// effort 100 times the limit passed the check.
const LIMIT_REACH: Real = 1e3;

/// One agent's limits measured on contact forces: per limit, how far the
/// value is from it, `value − limit` (≤ 0 when it holds), over its scale
/// (the force scale, times the Jacobian column norm for a joint; at most
/// [`LIMIT_REACH`] times the limit).
fn agent_margins(
    agent: &Agent,
    forces: &[ContactForce],
    force_scale: Real,
) -> (Real, Option<Vec<Real>>, Vec<(AgentLimit, Real)>) {
    let total: Real = agent.contacts.iter().map(|&i| forces[i].normal_force).sum();
    let mut margins = Vec::new();
    if let Some(t) = agent.max_total_normal_force {
        let scale = force_scale.min(LIMIT_REACH * t);
        margins.push((AgentLimit::TotalNormalForce, (total - t) / scale));
    }
    let torques = agent
        .joints
        .as_ref()
        .map(|j| j.torques(&stacked(agent, forces)));
    let limited = agent
        .joints
        .as_ref()
        .and_then(|j| j.max_torque.as_ref().map(|max| (j, max)));
    if let (Some((joints, max)), Some(tau)) = (limited, &torques) {
        for (q, (t, hi)) in tau.iter().zip(max).enumerate() {
            let scale = (force_scale * joints.column_norm(q)).min(LIMIT_REACH * hi);
            let over = t.abs() - hi;
            // A joint no force moves (a zero column) has τ = bias exactly:
            // at its limit it holds with equality, and is active.
            let rel = if scale > 0.0 {
                over / scale
            } else if over > 0.0 {
                Real::INFINITY
            } else if over == 0.0 {
                0.0
            } else {
                Real::NEG_INFINITY
            };
            margins.push((AgentLimit::Joint(q), rel));
        }
    }
    (total, torques, margins)
}

/// The worst agent-limit violation of contact forces (one per contact),
/// relative as [`ForceCheck::agents`] says; 0 when every limit holds.
fn agent_violation(grasp: &Grasp, forces: &[ContactForce], force_scale: Real) -> Real {
    grasp
        .agents()
        .iter()
        .flat_map(|a| agent_margins(a, forces, force_scale).2)
        .map(|(_, m)| finite_or_inf(m.max(0.0)))
        .fold(0.0, Real::max)
}

/// The agents' limits that contact forces (one per contact) break by more
/// than [`CONE_TOL`], measured as [`ForceCheck::agents`]: `(agent, limit)`.
pub(crate) fn broken_limits(
    grasp: &Grasp,
    forces: &[ContactForce],
    force_scale: Real,
) -> Vec<(usize, AgentLimit)> {
    grasp
        .agents()
        .iter()
        .enumerate()
        .flat_map(|(a, agent)| {
            agent_margins(agent, forces, force_scale)
                .2
                .into_iter()
                .filter(|(_, m)| !(*m <= CONE_TOL))
                .map(move |(l, _)| (a, l))
        })
        .collect()
}

/// Each agent's totals, joint torques, usage and active limits for contact
/// forces (N, N·m; one per contact, in order), measured against
/// `force_scale` (N) as [`check_forces`] measures.
pub(crate) fn agent_forces(
    grasp: &Grasp,
    forces: &[ContactForce],
    force_scale: Real,
) -> Vec<AgentForces> {
    grasp
        .agents()
        .iter()
        .map(|agent| {
            let (total, torques, margins) = agent_margins(agent, forces, force_scale);
            let usage = agent
                .joints
                .as_ref()
                .and_then(|j| j.max_torque.as_ref())
                .zip(torques.as_ref())
                .map(|(max, tau)| {
                    tau.iter()
                        .zip(max)
                        .map(|(t, hi)| (t.abs() / hi).min(1.0))
                        .fold(0.0, Real::max)
                });
            AgentForces {
                total_normal_force: total,
                joint_torques: torques,
                joint_torque_usage: usage,
                active_limits: margins
                    .into_iter()
                    .filter(|(_, m)| *m >= -CONE_TOL)
                    .map(|(l, _)| l)
                    .collect(),
            }
        })
        .collect()
}

/// A term of the certificate's power balance leans on an agent's limit
/// when it is at least this fraction of the load's power.
const BLOCKING: Real = 1e-6;

/// What [`certificate_terms`] found: the balance, its terms' size, and
/// each agent limit's term.
struct Balance {
    total: Real,
    magnitude: Real,
    limits: Vec<(usize, AgentLimit, Real)>,
    load: Real,
}

/// The power balance of a certificate (see [`check_certificate`]); `None`
/// when it cannot be one (an agent term on a limit that does not exist, a
/// negative multiplier, a contact that could take out unbounded power).
fn certificate_terms(
    grasp: &Grasp,
    external: &Wrench,
    friction_margin: Real,
    certificate: &Certificate,
) -> Option<Balance> {
    // Velocities and torques are taken about the centroid: the same numbers
    // as about the origin, with less cancellation for grasps far from it.
    let twist = &certificate.twist;
    let center = grasp.centroid();
    let length = length_scale(grasp, external);
    let omega = twist.angular;
    let v_c = twist.velocity_at(&center);
    let none = AgentMotion::default();
    let motion = |a: usize| certificate.agents.get(a).unwrap_or(&none);
    if certificate.agents.len() > grasp.agents().len() {
        return None;
    }
    // A torque at rounding level is none: it proves nothing.
    let torque_c = load_torque_at(external, &center);
    let p_ext = external.force.dot(&v_c) + torque_c.dot(&omega);
    let mut total = p_ext;
    // The load's power is measured against the sizes of its two terms, not
    // their sum: where they cancel, the sum is rounding.
    let mut magnitude = external.force.abs().dot(&v_c.abs()) + torque_c.abs().dot(&omega.abs());
    let mut limits = Vec::new();
    // Per contact: the agent's joint velocity at the point, and its ρ.
    let mut joint_velocity = vec![Vector3::zeros(); grasp.len()];
    let mut rho = vec![0.0; grasp.len()];
    for (a, agent) in grasp.agents().iter().enumerate() {
        let m = motion(a);
        if let Some(r) = m.total_normal_multiplier.filter(|r| *r != 0.0) {
            let t = agent.max_total_normal_force?;
            if !(r > 0.0) {
                return None;
            }
            total -= r * t;
            magnitude += r * t;
            limits.push((a, AgentLimit::TotalNormalForce, r * t));
            for &i in &agent.contacts {
                rho[i] = r;
            }
        }
        let Some(qdot) = &m.joint_velocities else {
            continue;
        };
        let joints = agent.joints.as_ref()?;
        if qdot.len() != joints.joints() {
            return None;
        }
        for (q, &v) in qdot.iter().enumerate() {
            if v == 0.0 {
                continue;
            }
            let hi = joints.max_torque.as_ref()?[q];
            let cost = v.abs() * hi + v * joints.bias[q];
            total -= cost;
            magnitude += v.abs() * hi + (v * joints.bias[q]).abs();
            limits.push((a, AgentLimit::Joint(q), cost));
            for (j, &i) in agent.contacts.iter().enumerate() {
                joint_velocity[i] += joints.column(j, q) * v;
            }
        }
    }
    // The speed scale starts at `|ω| L`, and at the rounding of the twist's
    // velocities moved from the origin to the centroid (positions of 5e83
    // m once made a rounding error, times μ = 5e83, look like a proof's
    // flaw).
    let moved = twist.linear.norm() + omega.norm() * center.norm();
    let mut speed = (omega.norm() * length).max(ROUNDING * moved);
    // Per contact: its least power per newton `c_i`, and its parts: the
    // tangential speed `|h_t|` and the spin about the normal `ν · ω`.
    let mut least_power = Vec::with_capacity(grasp.len());
    for (i, c) in grasp.contacts().iter().enumerate() {
        let h = v_c + omega.cross(&(c.position - center)) - joint_velocity[i];
        let nu = c.normal.into_inner();
        let hn = nu.dot(&h);
        let ht = (h - nu * hn).norm();
        let spin = nu.dot(&omega);
        let (mu, gamma) = c.model.limits(friction_margin);
        speed = speed.max(h.norm() + rho[i]);
        least_power.push((hn - (mu * ht).hypot(gamma * spin) + rho[i], ht, spin.abs()));
    }
    if !(speed > 0.0 && p_ext.is_finite()) {
        return None;
    }
    let slack = CERTIFICATE_TOL * speed;
    let spin_slack = CERTIFICATE_TOL * omega.norm();
    for (c, (mut ci, ht, spin)) in grasp.contacts().iter().zip(least_power) {
        // How far an error of the tolerance in the twist could move `c_i`:
        // up by the normal speed's share, and by a friction term only where
        // its speed is itself within the tolerance of zero (then it may be
        // nothing but rounding times μ = 5e83; a spin of exactly zero
        // excuses nothing, however large γ); down by all three. Within that
        // of zero, `c_i` is zero: it takes out no power, and earns none (a
        // lower bound of 1e24 N times a rounding error is no proof).
        let (mu, gamma) = c.model.limits(friction_margin);
        let noise = |speed: Real, tol: Real| if speed <= tol { speed } else { 0.0 };
        let up = BELOW * slack + mu * noise(ht, slack) + gamma * noise(spin, spin_slack);
        let down = slack * (1.0 + mu) + gamma * spin_slack;
        if (ci < 0.0 && ci >= -up) || (ci > 0.0 && ci <= down) {
            ci = 0.0;
        }
        let least = if ci >= 0.0 {
            c.min_normal_force * ci
        } else {
            c.max_normal_force? * ci
        };
        total += least;
        magnitude += least.abs();
    }
    Some(Balance {
        total,
        magnitude,
        limits,
        load: p_ext,
    })
}

/// Whether `certificate` proves that no admissible contact forces hold the
/// object against `external`: the power argument (Farkas' lemma).
///
/// Move the object with the twist and each agent `a`'s joints with
/// velocities `q̇_a`, and weigh its total normal force with `ρ_a ≥ 0`
/// ([`AgentMotion`]). With `h_i = v(p_i) − J_ai q̇_a` the velocity of
/// contact point `i` relative to its agent's finger tip, the least power
/// contact `i` can take per newton of normal force is `c_i = ν_i · h_i −
/// ‖(μ'_i h_t, γ'_i ν_i · ω)‖ + ρ_a` (`h_t` the tangential part of `h_i`,
/// `μ' = (1 − s) μ`, `γ' = (1 − s) γ`), so over its normal-force range it
/// does at least `n_lo c_i` (if `c_i ≥ 0`) or `n_hi c_i`. The agents'
/// limits can take out at most `Σ_a (Σ_j |q̇_aj| max_aj + q̇_a · bias_a +
/// ρ_a max_total_a)`. Equilibrium within every limit needs the load's power
/// `w_ext · T` to be matched; if `w_ext · T − Σ_a (…) + Σ_i least_i > 0`
/// that is impossible. A joint velocity on a joint without a limit, or a
/// `ρ_a` without a total limit, makes it no certificate.
///
/// A contact with `c_i < 0` and no upper bound could take out unbounded
/// power. With `ε` = [`CERTIFICATE_TOL`], a `c_i` that an error of `ε S` in
/// the velocities and of `ε |ω|` in `ω` could bring to zero is taken as
/// zero (it neither takes out nor earns power): below zero by at most
/// `0.1 ε S`, plus `μ'_i |h_t|` where `|h_t| ≤ ε S` and `γ'_i |ν_i · ω|` where
/// `|ν_i · ω| ≤ ε |ω|` (speeds that may be rounding alone); above by at
/// most `ε S (1 + μ'_i) + γ'_i ε |ω|`.
/// The speed scale `S` is the largest of `|h_i| + ρ_a` over the contacts,
/// `|ω| L`, with `L` the problem's length scale (also for contacts that
/// all coincide), and 1e-4 of `|v(0)| + |ω| |c|` (the velocities' rounding
/// when moved from the origin to the centroid `c`). The sum must exceed zero by
/// [`CERTIFICATE_TOL`] of the terms' magnitudes, the load's power counting
/// as `Σ_k |f_k v_k(c)| + |τ_k(c) ω_k|` (about the centroid `c`).
pub fn check_certificate(
    grasp: &Grasp,
    external: &Wrench,
    friction_margin: Real,
    certificate: &Certificate,
) -> bool {
    certificate_terms(grasp, external, friction_margin, certificate)
        .is_some_and(|b| b.total > CERTIFICATE_TOL * b.magnitude && b.total.is_finite())
}

/// The agent limits a certificate leans on: those whose term in its power
/// balance is at least [`BLOCKING`] of the load's power and of the largest
/// limit's term (see [`Certificate::blocking`]). Against the load's power
/// alone, a certificate resting on one payload limit with the object at
/// rest (load power 3e-12) also named four joints whose terms were 1e-11,
/// and still did with those limits a million times larger.
pub(crate) fn blocking_limits(
    grasp: &Grasp,
    external: &Wrench,
    friction_margin: Real,
    certificate: &Certificate,
) -> Vec<(usize, AgentLimit)> {
    certificate_terms(grasp, external, friction_margin, certificate).map_or_else(Vec::new, |b| {
        let largest = b
            .limits
            .iter()
            .fold(0.0, |m: Real, (_, _, t)| m.max(t.abs()));
        let floor = BLOCKING * b.load.abs().max(b.magnitude * CERTIFICATE_TOL).max(largest);
        b.limits
            .into_iter()
            .filter(|(_, _, term)| term.abs() >= floor)
            .map(|(a, l, _)| (a, l))
            .collect()
    })
}

//! The one independent checker of the tests and the fuzz targets.
//!
//! Written apart from the library's own `verify.rs`, from nothing but the
//! problem's data and the returned SI forces: equilibrium, every cone and
//! bound, the agents' joint and total limits, the reported fields (force,
//! usage, objective, residual, the agents' totals, torques and active
//! limits), and for an infeasible answer the power argument on its escape
//! twist, with the agents' joint velocities and multipliers.
//!
//! Scales (the README's promise): the length scale `L` is the contacts'
//! spread about their centroid, or where a soft finger's torsional
//! coefficient `γ` reaches further, `min(γ, |τ(c)| / |f|)` (the torque per
//! newton the load asks for; `γ` for a couple or no load); where the
//! contacts coincide the larger of `γ` and the load's lever `|τ(c)| / |f|`,
//! else 1 m. A torque `τ(c)` below 1e-12 of the torques that cancel in it
//! (`|τ(o)| + |c × f|`) is rounding and counts as zero in the scales, as
//! does a spread within 1e-12 of the contacts' distance from the origin. The force scale `F` is the largest of `|f_ext|`,
//! `|τ_ext(c)| / L`, the lower bounds and the returned contact forces.
//! Forces are judged against `F`, torques against `F L`; except the
//! equilibrium residual, judged against the load's part of `F` (not the
//! returned forces), or 1e-4 of the largest force where that is larger.
#![allow(dead_code)]
// Matrix entries read best as index loops.
#![allow(clippy::needless_range_loop)]

use screwgrasp::{
    AgentMotion, Allocation, Certificate, ContactModel, Grasp, Objective, Real, Status, Task,
    Twist, Vector3, Wrench,
};

/// The load's torque about `c`, zero where it is rounding (the module docs).
fn torque_about(w: &Wrench, c: &Vector3) -> Vector3 {
    let t = w.torque - c.cross(&w.force);
    if t.norm() <= 1e-12 * (w.torque.norm() + c.cross(&w.force).norm()) {
        Vector3::zeros()
    } else {
        t
    }
}

/// The problem's own length scale `L` (m), as the module docs define it.
pub fn length_scale(grasp: &Grasp, w: &Wrench) -> Real {
    let cs = grasp.contacts();
    let c0 = cs.iter().map(|c| c.position).sum::<Vector3>() / cs.len() as Real;
    let spread = cs
        .iter()
        .map(|c| (c.position - c0).norm())
        .fold(0.0, Real::max);
    // A spread within 1e-12 of the contacts' distance from the origin is
    // the centroid's rounding: they coincide.
    let reach = cs.iter().map(|c| c.position.norm()).fold(0.0, Real::max);
    let spread = if spread <= 1e-12 * reach { 0.0 } else { spread };
    let gamma = cs
        .iter()
        .map(|c| match c.model {
            ContactModel::Soft {
                torsional_friction, ..
            } => torsional_friction,
            _ => 0.0,
        })
        .fold(0.0, Real::max);
    let lever = torque_about(w, &c0).norm() / w.force.norm();
    if spread > 0.0 {
        // Torsion's reach, as far as the load asks for it.
        let reach = if lever.is_nan() {
            gamma
        } else {
            gamma.min(lever)
        };
        return spread.max(reach);
    }
    let l = gamma.max(if lever.is_finite() { lever } else { 0.0 });
    if l > 0.0 { l } else { 1.0 }
}

/// `(μ', γ')`: the friction limits under the margin, from the model.
pub fn limits(model: &ContactModel, margin: Real) -> (Real, Real) {
    let keep = 1.0 - margin;
    match *model {
        ContactModel::Frictionless => (0.0, 0.0),
        ContactModel::Point { friction } => (keep * friction, 0.0),
        ContactModel::Soft {
            friction,
            torsional_friction,
        } => (keep * friction, keep * torsional_friction),
    }
}

/// What the independent check measured, each relative to the problem's
/// scales (see the module docs).
#[derive(Debug, Clone, Copy)]
pub struct Measured {
    /// `Σ w_i + w_ext`, forces over `F`, torques (about the centroid) over `F L`.
    pub equilibrium: Real,
    /// The worst cone violation (components the model forbids included).
    pub cone: Real,
    /// The worst bound violation.
    pub bound: Real,
    /// The worst disagreement among the reported fields: `force` against
    /// `n ν + t`, `t · ν`, the friction usage, the residual.
    pub consistency: Real,
    /// The reported objective value against the one recomputed from the
    /// forces, relative.
    pub objective: Real,
    /// The worst agent-limit violation: a total over `F`, a joint effort
    /// over `F` times the norm of its Jacobian column.
    pub agents: Real,
    /// The worst disagreement of the reported agent fields (totals, joint
    /// torques, usage, active limits) with the recomputed ones, relative.
    pub agent_report: Real,
    /// `F` (N).
    pub force_scale: Real,
    /// `L` (m).
    pub length_scale: Real,
}

/// Recomputes everything of an optimal allocation from its forces.
pub fn measure(grasp: &Grasp, w: &Wrench, task: &Task, a: &Allocation) -> Measured {
    let Status::Optimal(opt) = &a.status else {
        panic!("not optimal: {:?}", a.status);
    };
    assert_eq!(opt.contacts.len(), grasp.len(), "one force per contact");
    let margin = task.friction_margin;
    let cs = grasp.contacts();
    let c0 = cs.iter().map(|c| c.position).sum::<Vector3>() / cs.len() as Real;
    let l = length_scale(grasp, w);
    let torque_c = w.torque - c0.cross(&w.force);
    let lo = cs.iter().map(|c| c.min_normal_force).fold(0.0, Real::max);
    let load = w.force.norm().max(torque_about(w, &c0).norm() / l).max(lo);
    let largest = opt
        .contacts
        .iter()
        .map(|x| x.force.norm())
        .fold(0.0, Real::max);
    let f = load.max(largest);
    // Equilibrium is judged against the load, not against forces far beyond
    // it: only their rounding (1e-13 of the largest, with the 1e-9 the
    // tests allow) may stand in for it.
    let balance = load.max(1e-4 * largest);
    if f == 0.0 {
        // No load, no bound, no force: exact, or not at all.
        let idle = opt
            .contacts
            .iter()
            .all(|x| x.force == Vector3::zeros() && x.torsion == 0.0)
            && w.torque == Vector3::zeros()
            && opt.objective_value == 0.0
            && opt.residual == 0.0;
        let v = if idle { 0.0 } else { Real::INFINITY };
        return Measured {
            equilibrium: v,
            cone: v,
            bound: v,
            consistency: v,
            objective: v,
            agents: v,
            agent_report: v,
            force_scale: 0.0,
            length_scale: l,
        };
    }
    let mut fsum = w.force;
    let mut msum = torque_c;
    let mut about_origin = *w;
    let (mut cone, mut bound, mut consistency) = (0.0f64, 0.0f64, 0.0f64);
    for (c, x) in cs.iter().zip(&opt.contacts) {
        let nu = c.normal.into_inner();
        let force = nu * x.normal_force + x.tangential_force;
        consistency = consistency
            .max((force - x.force).norm())
            .max(x.tangential_force.dot(&nu).abs());
        fsum += force;
        msum += (c.position - c0).cross(&force) + nu * x.torsion;
        about_origin += Wrench::new(force, c.position.cross(&force) + nu * x.torsion);
        let (mu, g) = limits(&c.model, margin);
        let t = x.tangential_force.norm();
        // Components the model forbids count in full (a torsion over L);
        // the rest must fit the cone, whose excess counts in force units.
        let forbidden =
            if mu > 0.0 { 0.0 } else { t } + if g > 0.0 { 0.0 } else { x.torsion.abs() / l };
        let demand =
            (if mu > 0.0 { t / mu } else { 0.0 }).hypot(if g > 0.0 { x.torsion / g } else { 0.0 });
        let over = (demand - x.normal_force).max(0.0) * mu.max(1.0);
        cone = cone
            .max(forbidden)
            .max(over)
            .max((-x.normal_force).max(0.0));
        bound = bound.max((c.min_normal_force - x.normal_force).max(0.0));
        if let Some(hi) = c.max_normal_force {
            bound = bound.max((x.normal_force - hi).max(0.0));
        }
        assert!(
            (0.0..=1.0).contains(&x.friction_usage),
            "usage {}",
            x.friction_usage
        );
        if x.normal_force > 1e-6 * f && mu > 0.0 {
            let usage = demand / x.normal_force;
            consistency = consistency.max((usage.min(1.0) - x.friction_usage).abs() * f);
        }
    }
    let equilibrium = (fsum.amax() / balance).max(msum.amax() / (balance * l));
    let reach = 1.0 + c0.norm() / l;
    let residual = about_origin.force.amax().max(about_origin.torque.amax());
    consistency = consistency.max((residual - opt.residual).abs() / reach);
    let value: Real = match task.objective {
        Objective::MinNormalSum => opt.contacts.iter().map(|x| x.normal_force).sum(),
        Objective::MinMaxNormal => opt
            .contacts
            .iter()
            .map(|x| x.normal_force)
            .fold(Real::NEG_INFINITY, Real::max),
        Objective::MinForceNorm => opt.contacts.iter().map(|x| x.force.norm_squared()).sum(),
    };
    let unit = if task.objective == Objective::MinForceNorm {
        f * f
    } else {
        f
    };
    let (agents, agent_report) = measure_agents(grasp, opt, f);
    Measured {
        equilibrium,
        cone: cone / f,
        bound: bound / f,
        consistency: consistency / f,
        objective: (value - opt.objective_value).abs() / unit,
        agents,
        agent_report,
        force_scale: f,
        length_scale: l,
    }
}

/// Agent `a`'s joint efforts `τ = Jᵀ f_a + bias`, written out entry by
/// entry from the Jacobian's rows.
pub fn joint_torques(grasp: &Grasp, a: usize, forces: &[Vector3]) -> Option<Vec<Real>> {
    let agent = &grasp.agents()[a];
    let joints = agent.joints.as_ref()?;
    let m = joints.jacobian.ncols();
    let mut tau = joints.bias.clone();
    for (j, &i) in agent.contacts.iter().enumerate() {
        for r in 0..3 {
            for q in 0..m {
                tau[q] += joints.jacobian[(3 * j + r, q)] * forces[i][r];
            }
        }
    }
    Some(tau)
}

/// The norm of joint `q`'s Jacobian column of agent `a` (m).
fn column_norm(grasp: &Grasp, a: usize, q: usize) -> Real {
    let j = &grasp.agents()[a].joints.as_ref().unwrap().jacobian;
    (0..j.nrows())
        .map(|r| j[(r, q)] * j[(r, q)])
        .sum::<Real>()
        .sqrt()
}

/// `(worst violation, worst report disagreement)` of an optimum's agents.
fn measure_agents(grasp: &Grasp, opt: &screwgrasp::Optimum, f: Real) -> (Real, Real) {
    assert_eq!(
        opt.agents.len(),
        grasp.agents().len(),
        "one entry per agent"
    );
    let forces: Vec<Vector3> = opt.contacts.iter().map(|x| x.force).collect();
    let (mut worst, mut report) = (0.0f64, 0.0f64);
    for (a, (agent, out)) in grasp.agents().iter().zip(&opt.agents).enumerate() {
        let total: Real = agent
            .contacts
            .iter()
            .map(|&i| opt.contacts[i].normal_force)
            .sum();
        report = report.max((total - out.total_normal_force).abs() / f);
        let mut active = Vec::new();
        if let Some(t) = agent.max_total_normal_force {
            worst = worst.max((total - t) / f);
            if total >= t - 1e-9 * f {
                active.push(screwgrasp::AgentLimit::TotalNormalForce);
            }
        }
        let tau = joint_torques(grasp, a, &forces);
        match (&tau, &out.joint_torques) {
            (Some(t), Some(o)) => {
                for (q, (x, y)) in t.iter().zip(o).enumerate() {
                    let scale = f * column_norm(grasp, a, q).max(1e-300);
                    report = report.max((x - y).abs() / scale);
                }
            }
            (None, None) => {}
            _ => report = Real::INFINITY,
        }
        let max = agent.joints.as_ref().and_then(|j| j.max_torque.clone());
        if let (Some(t), Some(max)) = (&tau, &max) {
            let mut usage: Real = 0.0;
            for (q, (x, hi)) in t.iter().zip(max).enumerate() {
                let scale = f * column_norm(grasp, a, q);
                worst = worst.max((x.abs() - hi) / scale);
                usage = usage.max((x.abs() / hi).min(1.0));
                if x.abs() >= hi - 1e-9 * scale {
                    active.push(screwgrasp::AgentLimit::Joint(q));
                }
            }
            report = report.max((usage - out.joint_torque_usage.unwrap_or(Real::NAN)).abs());
        }
        // The active limits reported are exactly those at equality (1e-9).
        if active != out.active_limits {
            report = Real::INFINITY;
        }
    }
    (worst.max(0.0), report)
}

/// Asserts an optimal allocation passes the independent check at `tol`
/// (equilibrium, cones, bounds) and reports itself consistently (1e-12).
#[track_caller]
pub fn assert_verified(
    grasp: &Grasp,
    w: &Wrench,
    task: &Task,
    a: &Allocation,
    tol: Real,
    what: &str,
) {
    let m = measure(grasp, w, task, a);
    assert!(
        m.equilibrium <= tol
            && m.cone <= tol
            && m.bound <= tol
            && m.agents <= tol
            && m.consistency <= 1e-12
            && m.objective <= 1e-12
            && m.agent_report <= 1e-12,
        "{what}: {m:?} (tolerance {tol:e})"
    );
}

/// The power argument, written here independently: does `twist` prove
/// that no admissible contact forces balance `w`? A contact's least power
/// per newton of normal force within 1e-9 of `S` of zero (`S` its largest
/// speed at the contacts, `|ω| L` or 1e-4 of `|v(0)| + |ω| max |p_i|`),
/// its friction terms left out where their speed is itself within 1e-9 of
/// `S` (or of `|ω|`, for the spin) of zero, counts as zero; a positive one
/// within what such an error could take away earns nothing; the total
/// must exceed zero by 1e-9 of its terms.
pub fn certificate_holds(grasp: &Grasp, w: &Wrench, margin: Real, twist: &Twist) -> bool {
    escape_holds(grasp, w, margin, twist, &[])
}

/// [`certificate_holds`] for a whole certificate, agents' terms included.
pub fn certificate_verified(grasp: &Grasp, w: &Wrench, margin: Real, c: &Certificate) -> bool {
    escape_holds(grasp, w, margin, &c.twist, &c.agents)
}

/// The power argument with the agents: each agent's joints move with
/// `q̇_a`, so its contact points' velocities relative to the finger are
/// `v(p) − J q̇`; its limits can absorb `Σ |q̇_j| max_j + q̇ · bias + ρ T`;
/// `ρ_a` adds to each of its contacts' least power per newton.
fn escape_holds(
    grasp: &Grasp,
    w: &Wrench,
    margin: Real,
    twist: &Twist,
    motions: &[AgentMotion],
) -> bool {
    let omega = twist.angular;
    let v_origin = twist.linear;
    let p_ext = w.force.dot(&v_origin) + w.torque.dot(&omega);
    let mut total = p_ext;
    // Against the sizes of the load's terms: their sum may be rounding.
    let mut size = w.force.abs().dot(&v_origin.abs()) + w.torque.abs().dot(&omega.abs());
    let mut relative = vec![Vector3::zeros(); grasp.len()];
    let mut rho = vec![0.0; grasp.len()];
    for (a, m) in motions.iter().enumerate() {
        let Some(agent) = grasp.agents().get(a) else {
            return false;
        };
        if let Some(r) = m.total_normal_multiplier {
            if r < 0.0 {
                return false;
            }
            if r > 0.0 {
                let Some(t) = agent.max_total_normal_force else {
                    return false;
                };
                total -= r * t;
                size += r * t;
                for &i in &agent.contacts {
                    rho[i] = r;
                }
            }
        }
        if let Some(qdot) = &m.joint_velocities {
            let Some(joints) = &agent.joints else {
                return false;
            };
            for (q, v) in qdot.iter().enumerate() {
                if *v == 0.0 {
                    continue;
                }
                let Some(max) = &joints.max_torque else {
                    return false;
                };
                total -= v.abs() * max[q] + v * joints.bias[q];
                size += v.abs() * max[q] + (v * joints.bias[q]).abs();
                for (j, &i) in agent.contacts.iter().enumerate() {
                    for r in 0..3 {
                        relative[i][r] += joints.jacobian[(3 * j + r, q)] * v;
                    }
                }
            }
        }
    }
    let l = length_scale(grasp, w);
    // At least the rounding of velocities computed about the origin:
    // 1e-13 (with the 1e-9 below) of the sizes that cancel in them.
    let reach = grasp
        .contacts()
        .iter()
        .map(|c| c.position.norm())
        .fold(0.0, Real::max);
    let mut speed: Real = (omega.norm() * l).max(1e-4 * (v_origin.norm() + omega.norm() * reach));
    let mut per_contact = Vec::new();
    for (i, c) in grasp.contacts().iter().enumerate() {
        // The contact point's velocity, relative to its finger's tip.
        let g = v_origin + omega.cross(&c.position) - relative[i];
        let nu = c.normal.into_inner();
        let gn = g.dot(&nu);
        let gt = (g - nu * gn).norm();
        let (mu, gamma) = limits(&c.model, margin);
        let spin = omega.dot(&nu);
        let least = gn - (mu * gt).hypot(gamma * spin) + rho[i];
        speed = speed.max(g.norm() + rho[i]);
        per_contact.push((
            least,
            (mu, gamma, gt, spin.abs()),
            c.min_normal_force,
            c.max_normal_force,
        ));
    }
    let eps_v = 1e-9 * speed;
    let eps_w = 1e-9 * omega.norm();
    for (least, (mu, gamma, gt, spin), lo, hi) in per_contact {
        // What an error of 1e-9 in the twist could do to it: raise it by
        // the normal part, and by a friction term whose speed is itself
        // within that error of zero; lower it by all of them. Within that
        // of zero: no power taken out, none earned.
        let tiny = |x: Real, e: Real| if x <= e { x } else { 0.0 };
        let rise = eps_v + mu * tiny(gt, eps_v) + gamma * tiny(spin, eps_w);
        let fall = eps_v + mu * eps_v + gamma * eps_w;
        let least = if (-rise..=fall).contains(&least) {
            0.0
        } else {
            least
        };
        let p = if least >= 0.0 {
            lo * least
        } else {
            match hi {
                Some(h) => h * least,
                None => return false,
            }
        };
        total += p;
        size += p.abs();
    }
    total > 1e-9 * size && total.is_finite()
}

/// Asserts an answer is what it claims: an optimum verified at 1e-9, or a
/// certificate that holds. Solver failure is allowed only if `failure_ok`.
#[track_caller]
pub fn assert_answer(
    grasp: &Grasp,
    w: &Wrench,
    task: &Task,
    a: &Allocation,
    failure_ok: bool,
    what: &str,
) {
    match &a.status {
        Status::Optimal(_) => assert_verified(grasp, w, task, a, 1e-9, what),
        Status::Infeasible(c) => assert!(
            certificate_verified(grasp, w, task.friction_margin, c),
            "{what}: the escape twist is no certificate: {c:?}"
        ),
        Status::SolverFailure(t) => assert!(failure_ok, "{what}: solver failure: {t}"),
    }
}

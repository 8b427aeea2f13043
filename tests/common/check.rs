//! The one independent checker of the tests and the fuzz targets.
//!
//! Written apart from the library's own `verify.rs`, from nothing but the
//! problem's data and the returned SI forces: equilibrium, every cone and
//! bound, the reported fields (force, usage, objective, residual), and for
//! an infeasible answer the power argument on its escape twist.
//!
//! Scales (the README's promise): the length scale `L` is the contacts'
//! spread about their centroid, or where they coincide the larger of the
//! torsional coefficients and the load's lever `|τ(c)| / |f|`, else 1 m;
//! the force scale `F` the largest of `|f_ext|`, `|τ_ext(c)| / L`, the
//! lower bounds and the returned contact forces. Forces are judged against
//! `F`, torques against `F L`.
#![allow(dead_code)]

use screwgrasp::{
    Allocation, ContactModel, Grasp, Objective, Real, Status, Task, Twist, Vector3, Wrench,
};

/// The problem's own length scale `L` (m), as the module docs define it.
pub fn length_scale(grasp: &Grasp, w: &Wrench) -> Real {
    let cs = grasp.contacts();
    let c0 = cs.iter().map(|c| c.position).sum::<Vector3>() / cs.len() as Real;
    let spread = cs
        .iter()
        .map(|c| (c.position - c0).norm())
        .fold(0.0, Real::max);
    if spread > 0.0 {
        return spread;
    }
    let gamma = cs
        .iter()
        .map(|c| match c.model {
            ContactModel::Soft {
                torsional_friction, ..
            } => torsional_friction,
            _ => 0.0,
        })
        .fold(0.0, Real::max);
    let torque_c = w.torque - c0.cross(&w.force);
    let lever = torque_c.norm() / w.force.norm();
    let l = gamma.max(if lever.is_finite() { lever } else { 0.0 });
    if l > 0.0 { l } else { 1.0 }
}

/// `(μ', γ')`: the friction limits under the margin, from the model.
fn limits(model: &ContactModel, margin: Real) -> (Real, Real) {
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
    let f = opt
        .contacts
        .iter()
        .map(|x| x.force.norm())
        .fold(w.force.norm().max(torque_c.norm() / l).max(lo), Real::max);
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
    let equilibrium = (fsum.amax() / f).max(msum.amax() / (f * l));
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
    Measured {
        equilibrium,
        cone: cone / f,
        bound: bound / f,
        consistency: consistency / f,
        objective: (value - opt.objective_value).abs() / unit,
        force_scale: f,
        length_scale: l,
    }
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
            && m.consistency <= 1e-12
            && m.objective <= 1e-12,
        "{what}: {m:?} (tolerance {tol:e})"
    );
}

/// The power argument, written here independently: does `twist` prove
/// that no admissible contact forces balance `w`? The contacts' least
/// power per newton of normal force may fall 1e-9 of the twist's speed at
/// the contacts below zero and count as zero; the total must exceed zero
/// by 1e-9 of its terms.
pub fn certificate_holds(grasp: &Grasp, w: &Wrench, margin: Real, twist: &Twist) -> bool {
    let omega = twist.angular;
    let v_origin = twist.linear;
    let p_ext = w.force.dot(&v_origin) + w.torque.dot(&omega);
    let mut total = p_ext;
    let mut size = p_ext.abs();
    let l = length_scale(grasp, w);
    let mut speed: Real = omega.norm() * l;
    let mut per_contact = Vec::new();
    for c in grasp.contacts() {
        let g = v_origin + omega.cross(&c.position); // the contact point's velocity
        let nu = c.normal.into_inner();
        let gn = g.dot(&nu);
        let gt = (g - nu * gn).norm();
        let (mu, gamma) = limits(&c.model, margin);
        let least = gn - (mu * gt).hypot(gamma * omega.dot(&nu));
        speed = speed.max(g.norm() + gamma * omega.norm());
        per_contact.push((least, c.min_normal_force, c.max_normal_force));
    }
    for (least, lo, hi) in per_contact {
        let least = if least < 0.0 && least > -1e-9 * speed {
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
            certificate_holds(grasp, w, task.friction_margin, &c.twist),
            "{what}: the escape twist is no certificate: {:?}",
            c.twist
        ),
        Status::SolverFailure(t) => assert!(failure_ok, "{what}: solver failure: {t}"),
    }
}

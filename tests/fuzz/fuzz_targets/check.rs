//! The independent check of the fuzz targets: equilibrium, cones and bounds
//! recomputed from an optimal allocation's forces with nothing but the
//! problem's data; and the power argument for an escape twist. Any failure
//! is a finding (the target panics).

use screwgrasp::allocate::{Allocation, Status};
use screwgrasp::{ContactModel, Grasp, Real, Screw, Vector3};

/// Panics unless an optimal allocation holds to 1e-9 of the problem's
/// force scale (and that times its length scale for torques).
pub fn optimal(grasp: &Grasp, w: &Screw, margin: Real, a: &Allocation) {
    assert_eq!(a.status, Status::Optimal);
    assert_eq!(a.contacts.len(), grasp.len());
    let cs = grasp.contacts();
    let c0 = cs.iter().map(|c| c.position).sum::<Vector3>() / cs.len() as Real;
    let spread = cs
        .iter()
        .map(|c| (c.position - c0).norm())
        .fold(0.0, Real::max);
    let spread = if spread > 0.0 { spread } else { 1.0 };
    let lo = cs.iter().map(|c| c.min_normal_force).fold(0.0, Real::max);
    let scale = a.contacts.iter().map(|f| f.force.norm()).fold(
        w.resultant
            .norm()
            .max(w.moment_at(&c0).norm() / spread)
            .max(lo),
        Real::max,
    );
    if scale == 0.0 {
        return;
    }
    let mut f = w.resultant;
    let mut m = w.moment_at(&c0);
    let keep = 1.0 - margin;
    for (c, x) in cs.iter().zip(&a.contacts) {
        let nu = c.normal.into_inner();
        let force = nu * x.normal_force + x.tangential_force;
        assert!(
            (force - x.force).norm() <= 1e-12 * scale,
            "force != n nu + t"
        );
        assert!(
            x.tangential_force.dot(&nu).abs() <= 1e-9 * scale,
            "t not tangential"
        );
        f += force;
        m += (c.position - c0).cross(&force) + nu * x.torsion;
        let (mu, g) = match c.model {
            ContactModel::Frictionless => (0.0, 0.0),
            ContactModel::Point { friction } => (keep * friction, 0.0),
            ContactModel::Soft {
                friction,
                torsional_friction,
            } => (keep * friction, keep * torsional_friction),
        };
        let t = x.tangential_force.norm();
        let mut demand: Real = 0.0;
        let mut forbidden: Real = 0.0;
        if mu > 0.0 {
            demand += (t / mu).powi(2)
        } else {
            forbidden += t
        }
        if g > 0.0 {
            demand += (x.torsion / g).powi(2)
        } else {
            forbidden += x.torsion.abs() / spread
        }
        let over = forbidden.max((demand.sqrt() - x.normal_force).max(0.0) * mu.max(1.0));
        assert!(
            over <= 1e-9 * scale,
            "cone violated by {over:e} (scale {scale:e})"
        );
        assert!(
            c.min_normal_force - x.normal_force <= 1e-9 * scale,
            "below the lower bound"
        );
        if let Some(hi) = c.max_normal_force {
            assert!(x.normal_force - hi <= 1e-9 * scale, "above the upper bound");
        }
    }
    assert!(
        f.amax() <= 1e-9 * scale,
        "force equilibrium off by {:e} (scale {scale:e})",
        f.amax()
    );
    assert!(
        m.amax() <= 1e-9 * scale * spread,
        "torque equilibrium off by {:e}",
        m.amax()
    );
}

/// Panics unless the escape twist proves infeasibility.
pub fn infeasible(grasp: &Grasp, w: &Screw, margin: Real, a: &Allocation) {
    let t = a.escape.expect("an infeasible answer carries its twist");
    let keep = 1.0 - margin;
    let cs = grasp.contacts();
    let c0 = cs.iter().map(|c| c.position).sum::<Vector3>() / cs.len() as Real;
    let spread = cs
        .iter()
        .map(|c| (c.position - c0).norm())
        .fold(0.0, Real::max);
    let v_c = t.moment_at(&c0);
    // The twist's size at the contacts: their speeds, the torsion levers'
    // share of the spin, and the spin over the true spread.
    let mut speed = t.resultant.norm() * spread;
    let mut least = Vec::new();
    for c in cs {
        let g = v_c + t.resultant.cross(&(c.position - c0));
        speed = speed.max(g.norm() + keep * c.model.torsional_friction() * t.resultant.norm());
        let nu = c.normal.into_inner();
        let gn = g.dot(&nu);
        let gt = (g - nu * gn).norm();
        let spin = t.resultant.dot(&nu);
        let (mu, gamma) = (
            keep * c.model.friction(),
            keep * c.model.torsional_friction(),
        );
        least.push((gn - (mu * gt).hypot(gamma * spin), c));
    }
    let p_ext = w.resultant.dot(&v_c) + w.moment_at(&c0).dot(&t.resultant);
    let mut total = p_ext;
    let mut size = p_ext.abs();
    for (ci, c) in least {
        let ci = if ci < 0.0 && ci >= -1e-9 * speed {
            0.0
        } else {
            ci
        };
        let p = if ci >= 0.0 {
            c.min_normal_force * ci
        } else {
            c.max_normal_force
                .expect("an unbounded contact that could stop the motion")
                * ci
        };
        total += p;
        size += p.abs();
    }
    assert!(
        total > 1e-9 * size,
        "the escape twist is no certificate: {total:e} vs {size:e}"
    );
}

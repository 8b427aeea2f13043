//! Seeded random inputs and independent checks shared by the integration tests.
#![allow(dead_code)]

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use screwgrasp::{Isometry3, Real, Screw, UnitVector3, Vector3};

/// A reproducible generator.
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// A vector with components uniform in `[-scale, scale]`.
pub fn vec3(rng: &mut impl Rng, scale: Real) -> Vector3 {
    Vector3::new(
        rng.random_range(-scale..=scale),
        rng.random_range(-scale..=scale),
        rng.random_range(-scale..=scale),
    )
}

/// A unit vector uniform on the sphere.
pub fn unit(rng: &mut impl Rng) -> UnitVector3 {
    loop {
        let v = vec3(rng, 1.0);
        let n = v.norm();
        if n > 0.1 && n <= 1.0 {
            return UnitVector3::new_normalize(v);
        }
    }
}

/// A screw with components of mixed sizes (0.1 to 10).
pub fn screw(rng: &mut impl Rng) -> Screw {
    let s1 = 10f64.powf(rng.random_range(-1.0..1.0));
    let s2 = 10f64.powf(rng.random_range(-1.0..1.0));
    Screw::new(vec3(rng, s1), vec3(rng, s2))
}

/// A random rigid motion (translation up to `reach`).
pub fn isometry(rng: &mut impl Rng, reach: Real) -> Isometry3 {
    let axis = unit(rng).into_inner() * rng.random_range(0.0..std::f64::consts::PI);
    Isometry3::new(vec3(rng, reach), axis)
}

/// A screw's largest component: the scale its rounding errors are measured against.
pub fn size(s: &Screw) -> Real {
    s.to_vector6().amax()
}

/// `|a - b|∞ ≤ tol · scale`, with a message when not.
#[track_caller]
pub fn assert_close_screw(a: &Screw, b: &Screw, scale: Real, tol: Real, what: &str) {
    let err = (a.to_vector6() - b.to_vector6()).amax();
    assert!(
        err <= tol * scale,
        "{what}: error {err:e} > {tol:e} x scale {scale:e}\n a = {a:?}\n b = {b:?}"
    );
}

#[track_caller]
pub fn assert_close(a: Real, b: Real, scale: Real, tol: Real, what: &str) {
    let err = (a - b).abs();
    assert!(
        err <= tol * scale,
        "{what}: |{a:e} - {b:e}| = {err:e} > {tol:e} x {scale:e}"
    );
}

use screwgrasp::allocate::{Allocation, Status};
use screwgrasp::{ContactModel, Grasp};

/// What the independent check measured, all relative to the problem's own
/// force scale (the larger of the load and the largest contact force) and
/// that times its length scale (the contacts' spread about their centroid).
#[derive(Debug, Clone, Copy)]
pub struct Measured {
    pub equilibrium: Real,
    pub cone: Real,
    pub bound: Real,
    pub consistency: Real,
}

/// Recomputes equilibrium, cones, bounds and the reported fields of an
/// optimal allocation from its forces, with nothing but the problem's data.
pub fn measure(grasp: &Grasp, w: &Screw, margin: Real, a: &Allocation) -> Measured {
    assert_eq!(a.status, Status::Optimal);
    assert_eq!(a.contacts.len(), grasp.len());
    let cs = grasp.contacts();
    let centroid = cs.iter().map(|c| c.position).sum::<Vector3>() / cs.len() as Real;
    let spread = cs
        .iter()
        .map(|c| (c.position - centroid).norm())
        .fold(0.0, Real::max);
    let spread = if spread > 0.0 { spread } else { 1.0 };
    let lo = cs.iter().map(|c| c.min_normal_force).fold(0.0, Real::max);
    let fscale = a
        .contacts
        .iter()
        .map(|f| f.force.norm())
        .fold(w.resultant.norm().max(lo), Real::max);
    if fscale == 0.0 {
        // No load and no force: exact, or not at all.
        let idle = a
            .contacts
            .iter()
            .all(|c| c.force == Vector3::zeros() && c.torsion == 0.0)
            && w.moment == Vector3::zeros();
        let v = if idle { 0.0 } else { Real::INFINITY };
        return Measured {
            equilibrium: v,
            cone: v,
            bound: v,
            consistency: v,
        };
    }
    let mut fsum = w.resultant;
    let mut msum = w.moment - centroid.cross(&w.resultant);
    let (mut cone, mut bound, mut consistency) = (0.0f64, 0.0f64, 0.0f64);
    for (c, f) in cs.iter().zip(&a.contacts) {
        let nu = c.normal.into_inner();
        let force = nu * f.normal_force + f.tangential_force;
        consistency = consistency
            .max((force - f.force).norm())
            .max(f.tangential_force.dot(&nu).abs());
        fsum += force;
        msum += (c.position - centroid).cross(&force) + nu * f.torsion;
        let t = f.tangential_force.norm();
        let keep = 1.0 - margin;
        let v = match c.model {
            ContactModel::Frictionless => t + f.torsion.abs() / spread,
            ContactModel::Point { friction } => {
                (t - keep * friction * f.normal_force).max(0.0) + f.torsion.abs() / spread
            }
            ContactModel::Soft {
                friction,
                torsional_friction,
            } => {
                let (mu, g) = (keep * friction, keep * torsional_friction);
                let excess_t = if mu > 0.0 { 0.0 } else { t };
                let excess_tau = if g > 0.0 {
                    0.0
                } else {
                    f.torsion.abs() / spread
                };
                let tn = if mu > 0.0 { t / mu } else { 0.0 };
                let taun = if g > 0.0 { f.torsion / g } else { 0.0 };
                let over = (tn.hypot(taun) - f.normal_force).max(0.0) * mu.max(1.0);
                over + excess_t + excess_tau
            }
        };
        cone = cone.max(v).max((-f.normal_force).max(0.0));
        bound = bound.max((c.min_normal_force - f.normal_force).max(0.0));
        if let Some(hi) = c.max_normal_force {
            bound = bound.max((f.normal_force - hi).max(0.0));
        }
        assert!(
            (0.0..=1.0).contains(&f.friction_usage),
            "usage {}",
            f.friction_usage
        );
    }
    let equilibrium = (fsum.amax() / fscale).max(msum.amax() / (fscale * spread));
    // The reported residual is the largest absolute component about the origin.
    let about_origin: Screw = cs
        .iter()
        .zip(&a.contacts)
        .map(|(c, f)| {
            Screw::new(
                f.force,
                c.position.cross(&f.force) + c.normal.into_inner() * f.torsion,
            )
        })
        .fold(*w, |s, x| s + x);
    let res = a.residual.unwrap();
    assert!(
        (res - about_origin.to_vector6().amax()).abs()
            <= 1e-12 * fscale * (1.0 + centroid.norm() + spread)
    );
    Measured {
        equilibrium,
        cone: cone / fscale,
        bound: bound / fscale,
        consistency: consistency / fscale,
    }
}

/// Asserts an optimal allocation passes the independent check at `tol`.
#[track_caller]
pub fn assert_verified(
    grasp: &Grasp,
    w: &Screw,
    margin: Real,
    a: &Allocation,
    tol: Real,
    what: &str,
) {
    let m = measure(grasp, w, margin, a);
    assert!(
        m.equilibrium <= tol && m.cone <= tol && m.bound <= tol && m.consistency <= 1e-12,
        "{what}: {m:?} (tolerance {tol:e})"
    );
}

/// The power argument, written here independently: does `twist` (ω ; v(o))
/// prove that no admissible contact forces balance `w`?
pub fn certificate_holds(grasp: &Grasp, w: &Screw, margin: Real, twist: &Screw) -> bool {
    let omega = twist.resultant;
    let v_origin = twist.moment;
    let p_ext = w.resultant.dot(&v_origin) + w.moment.dot(&omega);
    let mut total = p_ext;
    let mut size = p_ext.abs();
    let cs = grasp.contacts();
    let centroid = cs.iter().map(|c| c.position).sum::<Vector3>() / cs.len() as Real;
    let spread = cs
        .iter()
        .map(|c| (c.position - centroid).norm())
        .fold(0.0, Real::max);
    // The twist's own speed scale: its spin times the grasp's size, or the
    // fastest contact point.
    let mut speed: Real = omega.norm() * spread;
    let mut per_contact = Vec::new();
    for c in grasp.contacts() {
        let g = v_origin + omega.cross(&c.position); // velocity of the contact point
        let nu = c.normal.into_inner();
        let gn = g.dot(&nu);
        let gt = (g - nu * gn).norm();
        let spin = omega.dot(&nu);
        let (mu, gamma) = match c.model {
            ContactModel::Frictionless => (0.0, 0.0),
            ContactModel::Point { friction } => (friction, 0.0),
            ContactModel::Soft {
                friction,
                torsional_friction,
            } => (friction, torsional_friction),
        };
        let keep = 1.0 - margin;
        // least power per newton of normal force
        let least = gn - ((keep * mu * gt).powi(2) + (keep * gamma * spin).powi(2)).sqrt();
        // The twist's size here: the point's speed and the torsion lever's
        // share of the spin.
        speed = speed.max(g.norm() + keep * gamma * omega.norm());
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
    total > 1e-9 * size
}

/// The same problem in other units: lengths (positions, torsional friction)
/// times `lf`, forces (bounds, the load) times `ff`, torques times both.
/// The optimal forces scale by `ff`; statuses do not change.
pub fn rescale(grasp: &Grasp, w: &Screw, lf: Real, ff: Real) -> (Grasp, Screw) {
    let contacts = grasp
        .contacts()
        .iter()
        .map(|c| {
            let mut c = *c;
            c.position *= lf;
            if let ContactModel::Soft {
                friction,
                torsional_friction,
            } = c.model
            {
                c.model = ContactModel::Soft {
                    friction,
                    torsional_friction: torsional_friction * lf,
                };
            }
            c.min_normal_force *= ff;
            c.max_normal_force = c.max_normal_force.map(|m| m * ff);
            c
        })
        .collect();
    let scaled = Grasp::new(contacts).expect("a rescaled grasp is valid");
    (scaled, Screw::wrench(w.resultant * ff, w.moment * ff * lf))
}

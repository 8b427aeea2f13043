//! Contacts: where a finger (foot, robot) touches the object, and how.
//!
//! A contact applies to the object a force `f = n ν + t` with `t ⊥ ν`
//! (`n` the normal force, N; `t` the tangential force, N), and for a soft
//! finger a torsional moment `τ` (N·m) about `ν`. Its wrench about the
//! object-frame origin is `(f ; p × f + τ ν)`. The cones:
//!
//! - frictionless: `t = 0`, `τ = 0`, `n ≥ 0`;
//! - point (Coulomb): `‖t‖ ≤ (1 − s) μ n`, `τ = 0`;
//! - soft finger (elliptic): `sqrt(‖t‖²/μ² + τ²/γ²) ≤ (1 − s) n`;
//!
//! with `s` the friction margin; a zero `μ` (or `γ`) forbids the
//! tangential force (or the torsion) instead of dividing by zero.

use crate::error::{InputError, InputErrorKind, check_magnitude3, check_nonnegative};
use crate::math::{Real, UnitVector3, Vector3, is_finite3};
use crate::screw::Screw;
use crate::spatial::Wrench;

/// How a contact can push.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ContactModel {
    /// Normal force only.
    Frictionless,
    /// Point contact with Coulomb friction `μ ≥ 0` (a second-order cone).
    Point {
        /// Coulomb coefficient μ (dimensionless), `≥ 0`.
        friction: Real,
    },
    /// Soft finger: Coulomb friction plus torsional friction about the
    /// normal, elliptic model.
    Soft {
        /// Coulomb coefficient μ (dimensionless), `≥ 0`.
        friction: Real,
        /// Torsional coefficient γ (m), `≥ 0`: the largest torsion is `γ n`.
        torsional_friction: Real,
    },
}

impl ContactModel {
    /// The model's name in the problem format.
    pub fn name(&self) -> &'static str {
        match self {
            ContactModel::Frictionless => "frictionless",
            ContactModel::Point { .. } => "point",
            ContactModel::Soft { .. } => "soft",
        }
    }

    /// The Coulomb coefficient μ (0 for a frictionless contact).
    pub fn friction(&self) -> Real {
        match self {
            ContactModel::Frictionless => 0.0,
            ContactModel::Point { friction } | ContactModel::Soft { friction, .. } => *friction,
        }
    }

    /// The torsional coefficient γ in metres (0 unless soft).
    pub fn torsional_friction(&self) -> Real {
        match self {
            ContactModel::Soft {
                torsional_friction, ..
            } => *torsional_friction,
            _ => 0.0,
        }
    }

    /// The limits in use under the friction margin `s`:
    /// `(μ', γ') = ((1 − s) μ, (1 − s) γ)` (dimensionless, m). The one
    /// place the margin is applied: every formulation, the checks and the
    /// metrics take their cones from here.
    pub fn limits(&self, friction_margin: Real) -> (Real, Real) {
        let keep = 1.0 - friction_margin;
        (keep * self.friction(), keep * self.torsional_friction())
    }

    /// How much of the friction limit the force uses:
    /// `sqrt(‖t‖²/μ² + τ²/γ²) / ((1 − s) n)` (for a point contact
    /// `‖t‖ / ((1 − s) μ n)`), 0 when there is no tangential force nor torsion.
    ///
    /// `None` where the ratio is unbounded: a tangential force (or torsion)
    /// with a non-positive normal force, or at a contact whose μ (or γ) is
    /// zero. `normal_force` in N, `tangential` in N, `torsion` in N·m.
    pub fn friction_usage(
        &self,
        normal_force: Real,
        tangential: Real,
        torsion: Real,
        friction_margin: Real,
    ) -> Option<Real> {
        let (mu, gamma) = self.limits(friction_margin);
        let part = |load: Real, coef: Real| -> Option<Real> {
            if load == 0.0 {
                Some(0.0)
            } else if coef > 0.0 {
                Some(load / coef)
            } else {
                None
            }
        };
        let t = part(tangential.abs(), mu)?;
        let tau = part(torsion.abs(), gamma)?;
        let demand = t.hypot(tau);
        if demand == 0.0 {
            Some(0.0)
        } else if normal_force > 0.0 {
            Some(demand / normal_force)
        } else {
            None
        }
    }
}

/// One contact between a finger and the object, in the object frame.
///
/// Build with [`Contact::point`], [`Contact::soft`] or
/// [`Contact::frictionless`]; the fields are public and a [`crate::Grasp`]
/// validates them all.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// The contact point `p` (m, object frame).
    pub position: Vector3,
    /// The unit normal `ν`, pointing INTO the object (the way the finger pushes).
    pub normal: UnitVector3,
    /// The contact model and its coefficients.
    pub model: ContactModel,
    /// The least normal force (N), `≥ 0` (default 0).
    pub min_normal_force: Real,
    /// The largest normal force (N), if any.
    pub max_normal_force: Option<Real>,
}

/// `normal` normalised, or an error naming `normal` for a zero vector.
pub(crate) fn unit_normal(normal: Vector3) -> Result<UnitVector3, InputError> {
    if let Some(i) = normal.iter().position(|c| !c.is_finite()) {
        return Err(InputError::new(
            format!("normal[{i}]"),
            InputErrorKind::NotFinite { value: normal[i] },
        ));
    }
    crate::math::unit(&normal).ok_or_else(|| InputError::new("normal", InputErrorKind::ZeroVector))
}

impl Contact {
    /// A contact with `model` at `position` (m) pushing along `normal` (into
    /// the object; any non-zero length, it is normalised), no force bounds.
    pub fn new(
        position: Vector3,
        normal: Vector3,
        model: ContactModel,
    ) -> Result<Contact, InputError> {
        let contact = Contact {
            position,
            normal: unit_normal(normal)?,
            model,
            min_normal_force: 0.0,
            max_normal_force: None,
        };
        contact.validate()?;
        Ok(contact)
    }

    /// A point contact with Coulomb coefficient `friction`.
    pub fn point(
        position: Vector3,
        normal: Vector3,
        friction: Real,
    ) -> Result<Contact, InputError> {
        Contact::new(position, normal, ContactModel::Point { friction })
    }

    /// A soft-finger contact with Coulomb coefficient `friction` and
    /// torsional coefficient `torsional_friction` (m).
    pub fn soft(
        position: Vector3,
        normal: Vector3,
        friction: Real,
        torsional_friction: Real,
    ) -> Result<Contact, InputError> {
        Contact::new(
            position,
            normal,
            ContactModel::Soft {
                friction,
                torsional_friction,
            },
        )
    }

    /// A frictionless contact.
    pub fn frictionless(position: Vector3, normal: Vector3) -> Result<Contact, InputError> {
        Contact::new(position, normal, ContactModel::Frictionless)
    }

    /// The same contact with normal-force bounds `min ≤ n ≤ max` (N).
    pub fn with_normal_force_bounds(
        mut self,
        min: Real,
        max: Option<Real>,
    ) -> Result<Contact, InputError> {
        self.min_normal_force = min;
        self.max_normal_force = max;
        self.validate()?;
        Ok(self)
    }

    /// Checks every field; errors name the field (`normal`, `friction`, ...).
    /// The first of [`Contact::problems`].
    pub fn validate(&self) -> Result<(), InputError> {
        self.problems().into_iter().next().map_or(Ok(()), Err)
    }

    /// Every field's error, in field order (`validate` lists every error
    /// in a file, not only the first of each contact).
    pub fn problems(&self) -> Vec<InputError> {
        let mut out = Vec::new();
        let mut keep = |r: Result<(), InputError>| {
            if let Err(e) = r {
                out.push(e);
            }
        };
        keep(check_magnitude3("position", &self.position));
        let n = self.normal.into_inner();
        if !is_finite3(&n) || (n.norm() - 1.0).abs() > 1e-12 {
            keep(Err(InputError::new("normal", InputErrorKind::NotUnit)));
        }
        match self.model {
            ContactModel::Frictionless => {}
            ContactModel::Point { friction } => keep(check_nonnegative("friction", friction)),
            ContactModel::Soft {
                friction,
                torsional_friction,
            } => {
                keep(check_nonnegative("friction", friction));
                keep(check_nonnegative("torsional_friction", torsional_friction));
            }
        }
        keep(check_nonnegative("min_normal_force", self.min_normal_force));
        if let Some(max) = self.max_normal_force {
            let valid = check_nonnegative("max_normal_force", max);
            let fine = valid.is_ok();
            keep(valid);
            // Below a minimum that is itself valid.
            let lo = self.min_normal_force;
            if fine && check_nonnegative("", lo).is_ok() && max < lo {
                keep(Err(InputError::new(
                    "max_normal_force",
                    InputErrorKind::BelowOther {
                        value: max,
                        other: "min_normal_force",
                        bound: lo,
                    },
                )));
            }
        }
        out
    }

    /// The unit normal line `N = (ν ; p × ν)` (the paper's `N_i`, §5).
    pub fn normal_line(&self) -> Screw {
        Screw::line(self.position, self.normal)
    }

    /// The wrench about the frame origin of normal force `n` (N), tangential
    /// force `t` (N, perpendicular to the normal) and torsion `τ` (N·m):
    /// `(n ν + t ; p × (n ν + t) + τ ν)`.
    pub fn wrench(&self, normal_force: Real, tangential: &Vector3, torsion: Real) -> Wrench {
        let nu = self.normal.into_inner();
        let f = nu * normal_force + tangential;
        Wrench::force_at(f, self.position) + Wrench::couple(nu * torsion)
    }

    /// An orthonormal tangent basis `(e1, e2)` with `e1 × e2 = ν`; see
    /// [`tangent_basis`].
    pub fn tangent_basis(&self) -> (Vector3, Vector3) {
        tangent_basis(&self.normal)
    }
}

/// An orthonormal tangent basis `(e1, e2)` of the plane perpendicular to the
/// unit `normal`, right-handed: `e1 × e2 = normal`.
///
/// It is the rotation-minimising frame from the z axis: the standard `(x, y)`
/// turned by the smallest rotation that takes `z` to the normal (Frisvad's
/// closed form), so it is a smooth function of the normal, and exactly
/// `(x, y)` for a normal along `+z` (feet on flat ground). That map is
/// singular at `−z`; for normals with `z < −0.9` the mirrored frame (from
/// `−z`) is used instead, which keeps full precision: the frame is smooth
/// everywhere except across the circle `z = −0.9`.
pub fn tangent_basis(normal: &UnitVector3) -> (Vector3, Vector3) {
    let (x, y, z) = (normal.x, normal.y, normal.z);
    let frisvad = |x: Real, y: Real, z: Real| {
        let a = 1.0 / (1.0 + z);
        let b = -x * y * a;
        (
            Vector3::new(1.0 - x * x * a, b, -x),
            Vector3::new(b, 1.0 - y * y * a, -y),
        )
    };
    if z >= -0.9 {
        frisvad(x, y, z)
    } else {
        // Mirror through the xy plane, build there, mirror back; the mirror
        // flips handedness, so swap the pair to keep e1 × e2 = ν.
        let (e1, e2) = frisvad(x, y, -z);
        (
            Vector3::new(e2.x, e2.y, -e2.z),
            Vector3::new(e1.x, e1.y, -e1.z),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tangent_basis_is_orthonormal_and_right_handed() {
        let mut worst: Real = 0.0;
        for i in 0..2000 {
            // A spiral over the sphere, including both poles' neighbourhoods.
            let z = -1.0 + 2.0 * (i as Real + 0.5) / 2000.0;
            let phi = i as Real * 2.399963;
            let r = (1.0 - z * z).sqrt();
            let nu = UnitVector3::new_normalize(Vector3::new(r * phi.cos(), r * phi.sin(), z));
            let (e1, e2) = tangent_basis(&nu);
            worst = worst
                .max((e1.norm() - 1.0).abs())
                .max((e2.norm() - 1.0).abs())
                .max(e1.dot(&e2).abs())
                .max(e1.dot(&nu).abs())
                .max((e1.cross(&e2) - nu.into_inner()).norm());
        }
        assert!(worst < 1e-14, "worst orthonormality error {worst:e}");
        for nu in [Vector3::z(), -Vector3::z()] {
            let (e1, e2) = tangent_basis(&UnitVector3::new_normalize(nu));
            assert!((e1.cross(&e2) - nu).norm() < 1e-15);
        }
    }

    #[test]
    fn bad_fields_are_named() {
        let p = Vector3::zeros();
        assert_eq!(
            Contact::frictionless(p, Vector3::zeros())
                .unwrap_err()
                .field,
            "normal"
        );
        assert_eq!(
            Contact::point(p, Vector3::z(), -0.1).unwrap_err().field,
            "friction"
        );
        assert_eq!(
            Contact::soft(p, Vector3::z(), 0.5, Real::NAN)
                .unwrap_err()
                .field,
            "torsional_friction"
        );
        let c = Contact::point(p, Vector3::z(), 0.5).unwrap();
        assert_eq!(
            c.with_normal_force_bounds(2.0, Some(1.0))
                .unwrap_err()
                .field,
            "max_normal_force"
        );
        assert!(Contact::point(p, Vector3::new(1e-300, 0.0, 0.0), 0.5).is_ok());
    }

    #[test]
    fn magnitudes_outside_1e_100_to_1e100_are_refused() {
        let p = Vector3::new(0.0, 0.0, 0.0);
        assert_eq!(
            Contact::point(p, Vector3::z(), 1e-200).unwrap_err().field,
            "friction"
        );
        assert_eq!(
            Contact::point(Vector3::new(1e-308, 0.0, 0.0), Vector3::z(), 0.5)
                .unwrap_err()
                .field,
            "position[0]"
        );
        assert!(Contact::point(Vector3::new(1e-100, 0.0, 1e100), Vector3::z(), 0.0).is_ok());
        let tiny = crate::Wrench::new(Vector3::new(0.0, 0.0, -1.1e-308), Vector3::zeros());
        assert_eq!(
            tiny.validate().unwrap_err().within("external_wrench").field,
            "external_wrench.force[2]"
        );
        let tiny = crate::Wrench::new(Vector3::zeros(), Vector3::new(0.0, 1e-101, 0.0));
        assert_eq!(tiny.validate().unwrap_err().field, "torque[1]");
        assert!(crate::Wrench::ZERO.validate().is_ok());
    }
}

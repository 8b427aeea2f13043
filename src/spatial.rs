//! Forces and motions of the rigid object: [`Wrench`] and [`Twist`].
//!
//! Both are six numbers, but they are kept apart (as Pinocchio keeps force
//! and motion apart): the only product between them is the power
//! [`Wrench::power`]. The paper's algebra (brackets, Klein and Killing
//! forms, dual scaling) is on [`Screw`]; either converts into one with
//! `Screw::from`.
//!
//! Both are taken about the object-frame origin: a wrench's torque is its
//! moment about the origin, a twist's linear part the velocity of the body
//! point at the origin.

use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

use crate::error::{InputError, check_magnitude3};
use crate::math::{Real, Vector3, Vector6};
use crate::screw::Screw;

/// A wrench on the object: a force (N) and a torque about the object-frame
/// origin (N·m), in the object frame.
///
/// A pure force `f` through a point `p` is `(f ; p × f)`
/// ([`Wrench::force_at`]).
///
/// ```
/// use screwgrasp::{Vector3, Wrench};
/// // 10 N along x through (0, 1, 0): the torque about the origin is -10 N·m about z.
/// let w = Wrench::force_at(Vector3::new(10.0, 0.0, 0.0), Vector3::new(0.0, 1.0, 0.0));
/// assert_eq!(w.torque, Vector3::new(0.0, 0.0, -10.0));
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Wrench {
    /// The force (N).
    pub force: Vector3,
    /// The torque about the object-frame origin (N·m).
    pub torque: Vector3,
}

/// A twist of the object: its angular velocity (rad/s) and the velocity of
/// the body point at the object-frame origin (m/s), in the object frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Twist {
    /// The angular velocity ω (rad/s).
    pub angular: Vector3,
    /// The velocity of the body point at the origin, v(o) (m/s).
    pub linear: Vector3,
}

impl Wrench {
    /// No force, no torque.
    pub const ZERO: Wrench = Wrench {
        force: Vector3::new(0.0, 0.0, 0.0),
        torque: Vector3::new(0.0, 0.0, 0.0),
    };

    /// A wrench from a force (N) and a torque about the origin (N·m).
    pub const fn new(force: Vector3, torque: Vector3) -> Wrench {
        Wrench { force, torque }
    }

    /// A pure force `force` (N) whose line of action passes through `point`
    /// (m): `(f ; point × f)`.
    pub fn force_at(force: Vector3, point: Vector3) -> Wrench {
        Wrench::new(force, point.cross(&force))
    }

    /// A pure couple (N·m): no force.
    pub const fn couple(torque: Vector3) -> Wrench {
        Wrench::new(Vector3::new(0.0, 0.0, 0.0), torque)
    }

    /// The torque about the point `p` (m): `τ(p) = τ(o) − p × f` (eq. 1 of
    /// the paper, `M(p) = m + f × p`).
    pub fn torque_at(&self, p: &Vector3) -> Vector3 {
        self.torque + self.force.cross(p)
    }

    /// The power (W) the wrench does on the object moving with `twist`:
    /// `f · v(o) + τ(o) · ω`, the Klein form `[w | T]` (eq. 5).
    pub fn power(&self, twist: &Twist) -> Real {
        self.force.dot(&twist.linear) + self.torque.dot(&twist.angular)
    }

    /// `(force ; torque)` as a 6-vector.
    pub fn to_vector6(&self) -> Vector6 {
        let (f, t) = (&self.force, &self.torque);
        Vector6::new(f.x, f.y, f.z, t.x, t.y, t.z)
    }

    /// The largest absolute component (N or N·m).
    pub fn amax(&self) -> Real {
        self.force.amax().max(self.torque.amax())
    }

    /// Checks that every component is 0 or finite with a magnitude from
    /// 1e-100 to 1e100; errors name `force[i]` or `torque[i]` (put the
    /// wrench's own field in front with [`InputError::within`]).
    pub fn validate(&self) -> Result<(), InputError> {
        check_magnitude3("force", &self.force)?;
        check_magnitude3("torque", &self.torque)
    }
}

impl Twist {
    /// A twist from ω (rad/s) and the velocity of the point at the origin (m/s).
    pub const fn new(angular: Vector3, linear: Vector3) -> Twist {
        Twist { angular, linear }
    }

    /// The velocity of the body point at `p` (m): `v(p) = v(o) + ω × p`.
    pub fn velocity_at(&self, p: &Vector3) -> Vector3 {
        self.linear + self.angular.cross(p)
    }

    /// `(ω ; v(o))` as a 6-vector.
    pub fn to_vector6(&self) -> Vector6 {
        let (w, v) = (&self.angular, &self.linear);
        Vector6::new(w.x, w.y, w.z, v.x, v.y, v.z)
    }
}

impl From<Wrench> for Screw {
    /// The wrench as the screw `(f ; τ(o))`.
    fn from(w: Wrench) -> Screw {
        Screw::new(w.force, w.torque)
    }
}

impl From<Screw> for Wrench {
    /// The screw read as a wrench: resultant the force, moment the torque.
    fn from(s: Screw) -> Wrench {
        Wrench::new(s.resultant, s.moment)
    }
}

impl From<Twist> for Screw {
    /// The twist as the screw `(ω ; v(o))`.
    fn from(t: Twist) -> Screw {
        Screw::new(t.angular, t.linear)
    }
}

impl Add for Wrench {
    type Output = Wrench;
    fn add(self, o: Wrench) -> Wrench {
        Wrench::new(self.force + o.force, self.torque + o.torque)
    }
}

impl AddAssign for Wrench {
    fn add_assign(&mut self, o: Wrench) {
        *self = *self + o;
    }
}

impl Sub for Wrench {
    type Output = Wrench;
    fn sub(self, o: Wrench) -> Wrench {
        Wrench::new(self.force - o.force, self.torque - o.torque)
    }
}

impl SubAssign for Wrench {
    fn sub_assign(&mut self, o: Wrench) {
        *self = *self - o;
    }
}

impl Neg for Wrench {
    type Output = Wrench;
    fn neg(self) -> Wrench {
        Wrench::new(-self.force, -self.torque)
    }
}

impl Mul<Real> for Wrench {
    type Output = Wrench;
    fn mul(self, k: Real) -> Wrench {
        Wrench::new(self.force * k, self.torque * k)
    }
}

impl std::iter::Sum for Wrench {
    fn sum<I: Iterator<Item = Wrench>>(iter: I) -> Wrench {
        iter.fold(Wrench::ZERO, |a, b| a + b)
    }
}

impl Mul<Real> for Twist {
    type Output = Twist;
    fn mul(self, k: Real) -> Twist {
        Twist::new(self.angular * k, self.linear * k)
    }
}

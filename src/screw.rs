//! Screws: elements of the helical vector field 𝒟 of the seed paper (§2).
//!
//! A [`Screw`] is the pair `(ω ; X(o))`: its resultant `ω` and its moment
//! `X(o)` about the frame origin `o`. Read as a wrench it is `(f ; m)`,
//! force (N) and torque about the origin (N·m); as a twist `(ω ; v(o))`;
//! as a dual vector `ω + ε X(o)`. The allocator's inputs and outputs are
//! the distinct types [`crate::Wrench`] and [`crate::Twist`] of
//! [`crate::spatial`]; both convert into a `Screw` for the paper's algebra.
//!
//! Implements, each citing the paper's equation (numbers as in the paper,
//! read as the crate root says):
//!
//! | operation | method | paper |
//! |---|---|---|
//! | moment at a point `X(p) = m + ω × p` | [`Screw::moment_at`] | eq. 1 |
//! | Lie bracket `[X, Y]` | [`Screw::bracket`] | eq. 3, 4, 8 |
//! | Klein form (reciprocal product) `[X \| Y]` | [`Screw::klein`] | eq. 5 |
//! | Killing form `(X \| Y) = ωx · ωy` | [`Screw::killing`] | §2 |
//! | `Ω X = (0 ; ω)`, multiplication by ε | [`Screw::omega`] | eq. 6 |
//! | dual scaling `ẑ X = x X + y Ω X` | [`Screw::scale_dual`] | §2 |
//! | dual inner product `{X \| Y} = (X \| Y) + ε [X \| Y]` | [`Screw::dual_inner`] | §2 |
//! | dual triple product `{X ; Y ; Z} = {X \| [Y, Z]}` | [`Screw::triple`] | eq. 7 |
//!
//! and pitch, axis, change of reference point, rigid transformation, and the
//! plain 6×6 matrix form of each linear operation (for checking the fast
//! forms, as Pinocchio does).

use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

use crate::dual::Dual;
use crate::math::{Isometry3, Matrix3, Matrix6, Real, UnitVector3, Vector3, Vector6, skew};

/// A screw `(ω ; X(o))`: resultant and moment about the object-frame origin.
///
/// As a wrench: `resultant` is the force `f` (N) and `moment` the torque
/// about the origin `m` (N·m), in the object frame. A pure force `f` through
/// a point `a` is the zero-pitch screw `(f ; a × f)`.
///
/// ```
/// use screwgrasp::{Screw, Vector3};
/// // A 10 N force along x through (0, 1, 0): torque about the origin is -10 z.
/// let w = Screw::force_at(Vector3::new(10.0, 0.0, 0.0), Vector3::new(0.0, 1.0, 0.0));
/// assert_eq!(w.moment, Vector3::new(0.0, 0.0, -10.0));
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Screw {
    /// The resultant `ω` (a force, in N, for a wrench).
    pub resultant: Vector3,
    /// The moment about the frame origin `X(o)` (a torque, in N·m, for a wrench).
    pub moment: Vector3,
}

/// The axis of a screw: a directed line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Axis {
    /// The point of the line closest to the frame origin, `ω × m / |ω|²` (m).
    pub point: Vector3,
    /// The unit direction of the line, `ω / |ω|`.
    pub direction: UnitVector3,
}

impl Axis {
    /// The point at signed distance `t` (m) from [`Axis::point`] along the direction.
    pub fn at(&self, t: Real) -> Vector3 {
        self.point + self.direction.into_inner() * t
    }

    /// The distance (m) from `q` to this line.
    pub fn distance_to(&self, q: &Vector3) -> Real {
        (q - self.point).cross(&self.direction).norm()
    }
}

impl Screw {
    /// The zero screw.
    pub const ZERO: Screw = Screw {
        resultant: Vector3::new(0.0, 0.0, 0.0),
        moment: Vector3::new(0.0, 0.0, 0.0),
    };

    /// The screw `(resultant ; moment)`, moment about the frame origin.
    pub const fn new(resultant: Vector3, moment: Vector3) -> Screw {
        Screw { resultant, moment }
    }

    /// A pure force `force` (N) whose line of action passes through `point`
    /// (m): `(f ; point × f)`.
    pub fn force_at(force: Vector3, point: Vector3) -> Screw {
        Screw::new(force, point.cross(&force))
    }

    /// The unit zero-pitch screw of the line through `point` with unit
    /// direction `direction`: its Plücker coordinates `(d ; point × d)`.
    pub fn line(point: Vector3, direction: UnitVector3) -> Screw {
        Screw::force_at(direction.into_inner(), point)
    }

    /// A pure couple (N·m): `(0 ; torque)`, a screw of infinite pitch.
    pub const fn couple(torque: Vector3) -> Screw {
        Screw::new(Vector3::new(0.0, 0.0, 0.0), torque)
    }

    /// The screw from its 6-vector `(ω ; X(o))`.
    pub fn from_vector6(v: &Vector6) -> Screw {
        Screw::new(v.fixed_rows::<3>(0).into(), v.fixed_rows::<3>(3).into())
    }

    /// The 6-vector `(ω ; X(o))`.
    pub fn to_vector6(&self) -> Vector6 {
        let (w, m) = (&self.resultant, &self.moment);
        Vector6::new(w.x, w.y, w.z, m.x, m.y, m.z)
    }

    /// Eq. 1: the moment of the field at the point `p` (m),
    /// `X(p) = X(o) + ω × p` (with the origin on the axis reading of eq. 1: `M(p) = m + f × p = m − p × f`).
    pub fn moment_at(&self, p: &Vector3) -> Vector3 {
        self.moment + self.resultant.cross(p)
    }

    /// Eq. 3, 4 and 8: the Lie bracket
    /// `[X, Y] = (ωx × ωy ; ωx × Y(o) + X(o) × ωy)`, the dual cross
    /// product `f1 × f2 + ε (f1 × m2 + m1 × f2)`. Its axis is the common
    /// perpendicular of the axes of `X` and `Y` (§3).
    pub fn bracket(&self, other: &Screw) -> Screw {
        Screw::new(
            self.resultant.cross(&other.resultant),
            self.resultant.cross(&other.moment) + self.moment.cross(&other.resultant),
        )
    }

    /// Eq. 5: the Klein form (reciprocal product)
    /// `[X | Y] = ωx · Y(o) + ωy · X(o)`. For a wrench and a twist it is the
    /// power; it is zero for two lines exactly when they meet or are parallel,
    /// and it does not depend on the reference point.
    pub fn klein(&self, other: &Screw) -> Real {
        self.resultant.dot(&other.moment) + other.resultant.dot(&self.moment)
    }

    /// The Killing form `(X | Y) = ωx · ωy = [X | Ω Y]` (§2).
    pub fn killing(&self, other: &Screw) -> Real {
        self.resultant.dot(&other.resultant)
    }

    /// Eq. 6: `Ω X = (0 ; ωx)`, the resultant moved into the moment slot;
    /// the action of the dual unit ε on the screw.
    pub fn omega(&self) -> Screw {
        Screw::couple(self.resultant)
    }

    /// §2: multiplication by a dual number, `ẑ X = x X + y Ω X` with
    /// `ẑ = x + ε y`; the same as `(x + ε y)(f + ε m)` as dual vectors.
    pub fn scale_dual(&self, z: Dual) -> Screw {
        Screw::new(
            self.resultant * z.re,
            self.moment * z.re + self.resultant * z.du,
        )
    }

    /// §2: the dual inner product `{X | Y} = (X | Y) + ε [X | Y]`
    /// (Killing form plus ε times the Klein form).
    pub fn dual_inner(&self, other: &Screw) -> Dual {
        Dual::new(self.killing(other), self.klein(other))
    }

    /// Eq. 7: the dual triple product `{X ; Y ; Z} = {X | [Y, Z]}`, the
    /// dual determinant of the three dual vectors; cyclic in its arguments.
    pub fn triple(x: &Screw, y: &Screw, z: &Screw) -> Dual {
        x.dual_inner(&y.bracket(z))
    }

    /// The pitch `ω · X(o) / |ω|²` (m), or `None` for a screw with zero
    /// resultant (a couple, infinite pitch).
    pub fn pitch(&self) -> Option<Real> {
        let w2 = self.resultant.norm_squared();
        let h = self.resultant.dot(&self.moment) / w2;
        (w2 > 0.0 && h.is_finite()).then_some(h)
    }

    /// The screw axis: direction `ω/|ω|` through the point closest to the
    /// origin `ω × X(o) / |ω|²` (the paper's `f × m` holds only
    /// for `|f| = 1`). `None` when the resultant is zero (a couple has no axis).
    pub fn axis(&self) -> Option<Axis> {
        let w2 = self.resultant.norm_squared();
        if !(w2 > 0.0) {
            return None;
        }
        let point = self.resultant.cross(&self.moment) / w2;
        let direction = UnitVector3::try_new(self.resultant, 0.0)?;
        point
            .iter()
            .all(|c| c.is_finite())
            .then_some(Axis { point, direction })
    }

    /// The same screw with its moment taken about the point `q` (m) instead
    /// of the origin: `(ω ; X(q))`, i.e. its coordinates in a frame moved
    /// (translated, not rotated) to `q`. Eq. 1.
    pub fn reference_at(&self, q: &Vector3) -> Screw {
        Screw::new(self.resultant, self.moment_at(q))
    }

    /// The screw carried by the rigid motion `g = (R, t)`:
    /// `(R ω ; R X(o) + t × R ω)`. A force through `a` becomes the rotated
    /// force through `g(a)`.
    pub fn transform(&self, g: &Isometry3) -> Screw {
        let r = g.rotation * self.resultant;
        let t = g.translation.vector;
        Screw::new(r, g.rotation * self.moment + t.cross(&r))
    }

    /// The sum of the squared components, `|ω|² + |X(o)|²` (depends on the
    /// reference point and units; for tolerances and tests).
    pub fn norm_squared(&self) -> Real {
        self.resultant.norm_squared() + self.moment.norm_squared()
    }

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.resultant
            .iter()
            .chain(self.moment.iter())
            .all(|c| c.is_finite())
    }

    /// The 6×6 matrix `ad(X)` of the bracket: `[X, Y] = ad(X) · Y`, with
    /// `ad(X) = [[ω×, 0], [X(o)×, ω×]]`.
    pub fn ad_matrix(&self) -> Matrix6 {
        let w = skew(&self.resultant);
        let m = skew(&self.moment);
        let mut a = Matrix6::zeros();
        a.fixed_view_mut::<3, 3>(0, 0).copy_from(&w);
        a.fixed_view_mut::<3, 3>(3, 0).copy_from(&m);
        a.fixed_view_mut::<3, 3>(3, 3).copy_from(&w);
        a
    }

    /// The 6×6 matrix `K = [[0, I], [I, 0]]` of the Klein form:
    /// `[X | Y] = Xᵀ K Y`.
    pub fn klein_matrix() -> Matrix6 {
        let mut k = Matrix6::zeros();
        k.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&Matrix3::identity());
        k.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&Matrix3::identity());
        k
    }

    /// The 6×6 matrix `[[I, 0], [0, 0]]` of the Killing form:
    /// `(X | Y) = Xᵀ C Y`.
    pub fn killing_matrix() -> Matrix6 {
        let mut c = Matrix6::zeros();
        c.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&Matrix3::identity());
        c
    }

    /// The 6×6 matrix of Ω (eq. 6): `Ω X = [[0, 0], [I, 0]] X`.
    pub fn omega_matrix() -> Matrix6 {
        let mut o = Matrix6::zeros();
        o.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&Matrix3::identity());
        o
    }

    /// The 6×6 matrix of [`Screw::reference_at`]: `[[I, 0], [−[q]×, I]]`.
    pub fn reference_matrix(q: &Vector3) -> Matrix6 {
        let mut t = Matrix6::identity();
        t.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-skew(q)));
        t
    }

    /// The 6×6 adjoint matrix of [`Screw::transform`]:
    /// `Ad(g) = [[R, 0], [[t]× R, R]]`.
    pub fn transform_matrix(g: &Isometry3) -> Matrix6 {
        let r = g.rotation.to_rotation_matrix().into_inner();
        let mut a = Matrix6::zeros();
        a.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
        a.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&(skew(&g.translation.vector) * r));
        a.fixed_view_mut::<3, 3>(3, 3).copy_from(&r);
        a
    }
}

impl Add for Screw {
    type Output = Screw;
    fn add(self, rhs: Screw) -> Screw {
        Screw::new(self.resultant + rhs.resultant, self.moment + rhs.moment)
    }
}

impl AddAssign for Screw {
    fn add_assign(&mut self, rhs: Screw) {
        *self = *self + rhs;
    }
}

impl Sub for Screw {
    type Output = Screw;
    fn sub(self, rhs: Screw) -> Screw {
        Screw::new(self.resultant - rhs.resultant, self.moment - rhs.moment)
    }
}

impl SubAssign for Screw {
    fn sub_assign(&mut self, rhs: Screw) {
        *self = *self - rhs;
    }
}

impl Neg for Screw {
    type Output = Screw;
    fn neg(self) -> Screw {
        Screw::new(-self.resultant, -self.moment)
    }
}

impl Mul<Real> for Screw {
    type Output = Screw;
    fn mul(self, k: Real) -> Screw {
        Screw::new(self.resultant * k, self.moment * k)
    }
}

impl Mul<Screw> for Real {
    type Output = Screw;
    fn mul(self, s: Screw) -> Screw {
        s * self
    }
}

impl std::iter::Sum for Screw {
    fn sum<I: Iterator<Item = Screw>>(iter: I) -> Screw {
        iter.fold(Screw::ZERO, |a, b| a + b)
    }
}

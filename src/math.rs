//! Type aliases for the small fixed-size geometry used throughout the crate.
//!
//! Every position and direction is a [`Vector3`] in the object frame, in
//! metres for positions; the rest of the crate names these aliases rather
//! than the concrete `nalgebra` types.

/// The scalar type: every quantity is an `f64` in SI units.
pub type Real = f64;

/// A 3-vector: a position (m, from the object-frame origin), a direction,
/// a force (N) or a torque (N·m), as its name says.
pub type Vector3 = nalgebra::Vector3<Real>;

/// A unit 3-vector (a normal or a line direction).
pub type UnitVector3 = nalgebra::Unit<Vector3>;

/// A 3×3 matrix (rotations, inertia-like forms).
pub type Matrix3 = nalgebra::Matrix3<Real>;

/// A 6-vector in (force ; torque) or (resultant ; moment) order.
pub type Vector6 = nalgebra::Vector6<Real>;

/// A 6×6 matrix acting on [`Vector6`]s.
pub type Matrix6 = nalgebra::Matrix6<Real>;

/// A rotation of the object frame.
pub type Rotation3 = nalgebra::Rotation3<Real>;

/// A rigid motion: rotation followed by translation.
pub type Isometry3 = nalgebra::Isometry3<Real>;

/// The skew-symmetric matrix `[v]×` with `[v]× w = v × w`.
pub fn skew(v: &Vector3) -> Matrix3 {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Whether every component of `v` is finite.
pub fn is_finite3(v: &Vector3) -> bool {
    v.iter().all(|c| c.is_finite())
}

/// The largest magnitude an input length, force, torque or coefficient may
/// have. Physical inputs never come near it; beyond it the products the
/// allocator forms (a position times a force, squared forces) would
/// overflow.
pub const MAX_MAGNITUDE: Real = 1e100;

/// The smallest magnitude a nonzero input length, force, torque or
/// coefficient may have. Below it the squares in a norm underflow to zero,
/// so a load of 1e-308 N would read as no load and be balanced only to the
/// solver's absolute tolerance; write 0 for "none".
pub const MIN_MAGNITUDE: Real = 1e-100;

/// Whether `x` is 0 or finite with magnitude from [`MIN_MAGNITUDE`] to
/// [`MAX_MAGNITUDE`].
pub fn in_range(x: Real) -> bool {
    x == 0.0 || (MIN_MAGNITUDE..=MAX_MAGNITUDE).contains(&x.abs())
}

/// Whether every component of `v` is [`in_range`].
pub fn in_range3(v: &Vector3) -> bool {
    v.iter().all(|c| in_range(*c))
}

/// `v` as a unit vector: normalised, except that a vector already unit to
/// within 4 ε is kept as it is, so that reading back a written unit vector
/// gives the same bits. `None` for zero or non-finite vectors. The largest
/// component is divided out first, so that neither 1e-200 nor 1e200
/// under- or overflows the norm.
pub fn unit(v: &Vector3) -> Option<UnitVector3> {
    if !is_finite3(v) {
        return None;
    }
    if (v.norm() - 1.0).abs() <= 4.0 * Real::EPSILON {
        return Some(UnitVector3::new_unchecked(*v));
    }
    let big = v.amax();
    if !(big > 0.0) {
        return None;
    }
    UnitVector3::try_new(v / big, 0.0)
}

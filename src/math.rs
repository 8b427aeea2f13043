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

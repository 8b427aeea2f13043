//! # screwgrasp
//!
//! Grasp force allocation. Given contacts between fingers (feet, robots) and
//! a rigid object, and the wrench the world applies to the object, find the
//! contact forces that hold it in equilibrium inside every friction cone,
//! squeezing as little as possible.
//!
//! ## Conventions
//!
//! - SI units: metres, newtons, newton-metres.
//! - One object frame for everything. Wrenches are `(force ; torque)`, the
//!   torque about the object-frame origin unless a type says otherwise.
//! - Contact normals point INTO the object (the way a finger pushes).
//! - The external wrench is what the world applies (gravity, a tool load);
//!   the contacts balance it: `Σ w_i + w_ext = 0`.
//!
//! ## The mathematics
//!
//! The seed paper treats wrenches as screws over the dual numbers
//! ([`Dual`], [`Screw`]) and gives three closed forms ([`closed_form`]):
//! where to put a third contact (§3), how to expand a wrench over three
//! grasp wrenches (§4), and the friction forces at three contacts through a
//! bi-orthogonal screw basis (§5).
#![warn(missing_docs)]
#![deny(clippy::unwrap_used, clippy::expect_used)]
// `!(x > t)` is used on purpose throughout: unlike `x <= t` it is also true
// for NaN, so a NaN input takes the refusing branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod allocate;
pub mod closed_form;
pub mod contact;
pub mod dual;
pub mod error;
pub mod grasp;
pub mod math;
pub mod problem;
pub mod random;
pub mod screw;
pub mod shape;

pub use contact::{Contact, ContactModel, tangent_basis};
pub use dual::{Dual, DualDivisionError};
pub use error::InputError;
pub use grasp::{Grasp, GraspMatrix, MAX_CONTACTS};
pub use math::{Isometry3, Matrix3, Matrix6, Real, Rotation3, UnitVector3, Vector3, Vector6};
pub use screw::{Axis, Screw, Wrench};
pub use shape::{LineHit, Shape};

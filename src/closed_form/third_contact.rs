//! §3 of the seed paper: locating a third contact from two contact wrenches.
//!
//! For two contact wrenches `F1`, `F2`, the bracket `F3 = [F1, F2]` (eq. 8)
//! is a screw whose axis is the common perpendicular of the axes of `F1` and
//! `F2` (its pitch is generally not zero, whatever §3 suggests). A pure force `f3 = c (f1
//! × f2)` along that axis makes `{F1, F2, F3}` a basis of 𝒟 over the dual
//! numbers, since `Re{F1; F2; F3} = f3 · (f1 × f2) = c |f1 × f2|² ≠ 0`.
//! Where the axis meets the object's surface, a finger can push along it.

use crate::math::{Real, UnitVector3, Vector3};
use crate::screw::{Axis, Screw};
use crate::shape::Shape;

/// `|f1 × f2|` at or below this fraction of `|f1| |f2|` counts as parallel
/// resultants: the sine of their angle. The axis point `f × m / |f|²` would
/// carry a relative error of about `1e-16 / sin`, so below 1e-9 it is noise.
pub const PARALLEL_RTOL: Real = 1e-9;

/// A push direction within this cosine of tangent to the surface is a
/// graze: no force along it can press into the object.
const GRAZE_COS: Real = 1e-12;

/// Why no third contact could be located.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum ThirdContactError {
    /// The two wrenches have parallel (or zero) resultants: their axes have
    /// no unique common perpendicular, and `[F1, F2]` has no axis.
    #[error("the first two contact forces are parallel: their lines have no common perpendicular")]
    ParallelWrenches {
        /// `|f1 × f2| / (|f1| |f2|)`, compared with [`PARALLEL_RTOL`].
        sine: Real,
    },
    /// The two wrenches act along one line (parallel resultants on the same
    /// axis): `[F1, F2]` vanishes altogether, and any line crossing that one
    /// at right angles is a common perpendicular.
    #[error("the first two contact forces act along one line: [F1, F2] vanishes")]
    CoincidentLines,
    /// The axis of `[F1, F2]` misses the object (or only grazes it).
    #[error("the axis of [F1, F2] misses the object")]
    AxisMissesObject,
}

/// One place for the third contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThirdContactCandidate {
    /// The contact point on the surface, object frame (m).
    pub position: Vector3,
    /// The inward unit surface normal there.
    pub normal: UnitVector3,
    /// The unit direction along the axis in which the third force must push
    /// (into the object: `push · normal > 0`).
    pub push_direction: UnitVector3,
    /// The friction coefficient the contact needs for a force along the
    /// axis to lie in its cone: `tan` of the angle between push direction
    /// and normal.
    pub friction_needed: Real,
    /// The axis parameter of the point: `position = axis.point + t · axis.direction` (m).
    pub t: Real,
}

impl ThirdContactCandidate {
    /// The unit force line of the third contact: along the push direction
    /// through the candidate point.
    pub fn force_line(&self) -> Screw {
        Screw::line(self.position, self.push_direction)
    }
}

/// The result of [`locate_third_contact`].
#[derive(Clone, Debug, PartialEq)]
pub struct ThirdContact {
    /// `[F1, F2]` itself.
    pub bracket: Screw,
    /// Its axis, the common perpendicular of the two contact lines.
    pub axis: Axis,
    /// The candidates, in the order of the axis parameter (at least one).
    pub candidates: Vec<ThirdContactCandidate>,
}

/// Eq. 8: `[F1, F2]` and its axis, or why there is none:
/// [`ThirdContactError::CoincidentLines`] when the two act along one line,
/// [`ThirdContactError::ParallelWrenches`] when along two parallel ones.
///
/// ```
/// use screwgrasp::{Screw, UnitVector3, Vector3, closed_form::bracket_axis};
/// // Two forces along x through (0,0,1) and along y through the origin:
/// // their common perpendicular is the z axis.
/// let f1 = Screw::line(Vector3::new(0., 0., 1.), UnitVector3::new_normalize(Vector3::x()));
/// let f2 = Screw::line(Vector3::zeros(), UnitVector3::new_normalize(Vector3::y()));
/// let (_, axis) = bracket_axis(&f1, &f2).unwrap();
/// assert!(axis.point.norm() < 1e-15 && axis.direction.z.abs() > 1.0 - 1e-15);
/// ```
pub fn bracket_axis(f1: &Screw, f2: &Screw) -> Result<(Screw, Axis), ThirdContactError> {
    let bracket = f1.bracket(f2);
    let size = f1.resultant.norm() * f2.resultant.norm();
    let sine = bracket.resultant.norm() / size;
    if !(sine > PARALLEL_RTOL) {
        // Parallel: one line, or two? The distance between the axes,
        // against their distance from the origin.
        if let (Some(a1), Some(a2)) = (f1.axis(), f2.axis()) {
            let apart = (a2.point - a1.point).cross(&a1.direction).norm();
            let reach = a1.point.norm().max(a2.point.norm());
            if apart <= PARALLEL_RTOL * reach || apart == 0.0 {
                return Err(ThirdContactError::CoincidentLines);
            }
        }
        return Err(ThirdContactError::ParallelWrenches {
            sine: if sine.is_finite() { sine } else { 0.0 },
        });
    }
    bracket
        .axis()
        .map(|axis| (bracket, axis))
        .ok_or(ThirdContactError::ParallelWrenches { sine })
}

/// §3: where the axis of `[F1, F2]` meets `shape`, and how a third force
/// along it must push there.
///
/// Every crossing of the axis with the surface is a candidate, with the
/// push direction chosen along the axis into the object; a crossing where
/// the axis is tangent to the surface is dropped. Frame: the object frame
/// of `f1`, `f2` and `shape`.
pub fn locate_third_contact(
    f1: &Screw,
    f2: &Screw,
    shape: &Shape,
) -> Result<ThirdContact, ThirdContactError> {
    let (bracket, axis) = bracket_axis(f1, f2)?;
    let d = axis.direction.into_inner();
    let candidates: Vec<_> = shape
        .line_hits(&axis.point, &d)
        .into_iter()
        .filter_map(|hit| {
            let normal = -hit.outward_normal;
            let cos = d.dot(&normal);
            if cos.abs() <= GRAZE_COS {
                return None;
            }
            let push = if cos > 0.0 {
                axis.direction
            } else {
                -axis.direction
            };
            let cos = cos.abs();
            let sin = push.cross(&normal).norm();
            Some(ThirdContactCandidate {
                position: hit.point,
                normal,
                push_direction: push,
                friction_needed: sin / cos,
                t: hit.t,
            })
        })
        .collect();
    if candidates.is_empty() {
        return Err(ThirdContactError::AxisMissesObject);
    }
    Ok(ThirdContact {
        bracket,
        axis,
        candidates,
    })
}

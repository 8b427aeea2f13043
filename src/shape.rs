//! Object surfaces for locating a third contact (§3 of the seed paper):
//! sphere, ellipsoid, box and capped cylinder, in the object frame.
//!
//! Implements: validated construction ([`Shape::sphere`], ...), the
//! intersections of a line with the surface ([`Shape::line_hits`]) with the
//! outward normal at each, and an implicit test of "inside".
//!
//! All lengths are metres in the object frame. `rotation` of a box or an
//! ellipsoid maps the shape's own axes to the object frame (`x_object =
//! center + R x_shape`).

use crate::error::{InputError, InputErrorKind, RotationFault, check_magnitude3, check_positive};
use crate::math::{Matrix3, Real, Rotation3, UnitVector3, Vector3};

/// How far a given rotation matrix may be from orthonormal (largest entry
/// of `RᵀR − I`) and still be accepted; it is then re-orthonormalised.
/// Seven significant digits in a file (0.7071068) stay well inside.
pub const ROTATION_TOL: Real = 1e-6;

/// An object surface.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A sphere of `radius` (m) about `center`.
    Sphere {
        /// Centre, object frame (m).
        center: Vector3,
        /// Radius (m), positive.
        radius: Real,
    },
    /// An ellipsoid with semi-axes `radii` along its own axes, rotated by
    /// `rotation` (shape axes to object frame) about `center`.
    Ellipsoid {
        /// Centre, object frame (m).
        center: Vector3,
        /// Semi-axes along the shape's own x, y, z (m), positive.
        radii: Vector3,
        /// Shape axes to object frame.
        rotation: Rotation3,
    },
    /// A box with `half_extents` along its own axes, rotated by `rotation`.
    Box {
        /// Centre, object frame (m).
        center: Vector3,
        /// Half the side lengths along the shape's own x, y, z (m), positive.
        half_extents: Vector3,
        /// Shape axes to object frame.
        rotation: Rotation3,
    },
    /// A capped cylinder: radius `radius` about the line through `center`
    /// along `axis`, from `-half_height` to `+half_height` along it.
    Cylinder {
        /// Centre, object frame (m).
        center: Vector3,
        /// Unit direction of the cylinder's axis.
        axis: UnitVector3,
        /// Radius (m), positive.
        radius: Real,
        /// Half the length along the axis (m), positive.
        half_height: Real,
    },
}

/// Where a line meets a surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineHit {
    /// The line parameter: the point is `origin + t · direction` (m for a
    /// unit direction).
    pub t: Real,
    /// The point on the surface, object frame (m).
    pub point: Vector3,
    /// The outward unit surface normal there (on a box edge or a cylinder
    /// rim: the normal of the face through which the line crosses).
    pub outward_normal: UnitVector3,
}

fn positive3(field: &str, v: &Vector3) -> Result<(), InputError> {
    for (i, c) in v.iter().enumerate() {
        check_positive(&format!("{field}[{i}]"), *c)?;
    }
    let largest = v.max();
    for (i, c) in v.iter().enumerate() {
        not_too_thin(&format!("{field}[{i}]"), *c, largest)?;
    }
    Ok(())
}

/// The least ratio of a shape's dimension to its largest: a line's hits on
/// an ellipsoid 1e-30 as thick as it is wide came out at its centre, with
/// normals in its plane (the unit-sphere coordinates cancel). A sheet of
/// foil a metre wide is 1e-6.
pub const MIN_ASPECT: Real = 1e-9;

fn not_too_thin(field: &str, x: Real, largest: Real) -> Result<(), InputError> {
    let ratio = x / largest;
    if ratio >= MIN_ASPECT {
        Ok(())
    } else {
        Err(InputError::new(
            field,
            InputErrorKind::TooThin {
                ratio,
                limit: MIN_ASPECT,
            },
        ))
    }
}

/// A proper rotation from a 3×3 matrix (rows), refusing anything farther than
/// [`ROTATION_TOL`] from orthonormal or with determinant −1 (a reflection).
pub fn proper_rotation(field: &str, m: &Matrix3) -> Result<Rotation3, InputError> {
    let fault = |f: RotationFault| InputError::new(field, InputErrorKind::Rotation(f));
    if !m.iter().all(|c| c.is_finite()) {
        return Err(fault(RotationFault::Shape));
    }
    let err = (m.transpose() * m - Matrix3::identity()).abs().max();
    if !(err <= ROTATION_TOL) {
        return Err(fault(RotationFault::NotOrthonormal {
            deviation: err,
            tolerance: ROTATION_TOL,
        }));
    }
    if m.determinant() < 0.0 {
        return Err(fault(RotationFault::Reflection));
    }
    // Re-orthonormalise: polar decomposition by a few Newton steps.
    let mut r = *m;
    for _ in 0..3 {
        let Some(inv) = r.try_inverse() else {
            return Err(fault(RotationFault::Singular));
        };
        r = (r + inv.transpose()) * 0.5;
    }
    Ok(Rotation3::from_matrix_unchecked(r))
}

impl Shape {
    /// A validated sphere.
    pub fn sphere(center: Vector3, radius: Real) -> Result<Shape, InputError> {
        check_magnitude3("object.center", &center)?;
        check_positive("object.radius", radius)?;
        Ok(Shape::Sphere { center, radius })
    }

    /// A validated ellipsoid (`rotation`: shape axes to object frame).
    pub fn ellipsoid(
        center: Vector3,
        radii: Vector3,
        rotation: Rotation3,
    ) -> Result<Shape, InputError> {
        check_magnitude3("object.center", &center)?;
        positive3("object.radii", &radii)?;
        Ok(Shape::Ellipsoid {
            center,
            radii,
            rotation,
        })
    }

    /// A validated box (`rotation`: shape axes to object frame).
    pub fn cuboid(
        center: Vector3,
        half_extents: Vector3,
        rotation: Rotation3,
    ) -> Result<Shape, InputError> {
        check_magnitude3("object.center", &center)?;
        positive3("object.half_extents", &half_extents)?;
        Ok(Shape::Box {
            center,
            half_extents,
            rotation,
        })
    }

    /// A validated capped cylinder; `axis` is normalised.
    pub fn cylinder(
        center: Vector3,
        axis: Vector3,
        radius: Real,
        half_height: Real,
    ) -> Result<Shape, InputError> {
        check_magnitude3("object.center", &center)?;
        check_magnitude3("object.axis", &axis)?;
        let axis = crate::math::unit(&axis)
            .ok_or_else(|| InputError::new("object.axis", InputErrorKind::ZeroVector))?;
        check_positive("object.radius", radius)?;
        check_positive("object.half_height", half_height)?;
        let largest = radius.max(half_height);
        not_too_thin("object.radius", radius, largest)?;
        not_too_thin("object.half_height", half_height, largest)?;
        Ok(Shape::Cylinder {
            center,
            axis,
            radius,
            half_height,
        })
    }

    /// The shape's name as in the problem format (`sphere`, `ellipsoid`,
    /// `box`, `cylinder`).
    pub fn name(&self) -> &'static str {
        match self {
            Shape::Sphere { .. } => "sphere",
            Shape::Ellipsoid { .. } => "ellipsoid",
            Shape::Box { .. } => "box",
            Shape::Cylinder { .. } => "cylinder",
        }
    }

    /// The centre of the shape (m).
    pub fn center(&self) -> Vector3 {
        match self {
            Shape::Sphere { center, .. }
            | Shape::Ellipsoid { center, .. }
            | Shape::Box { center, .. }
            | Shape::Cylinder { center, .. } => *center,
        }
    }

    /// The points where the line `origin + t · direction` crosses the
    /// surface, sorted by `t`, with the outward normal at each: none when
    /// it misses, two when it passes through (entry, then exit), one or two
    /// coincident ones when it only grazes.
    ///
    /// `direction` need not be unit; `t` is in its units.
    pub fn line_hits(&self, origin: &Vector3, direction: &Vector3) -> Vec<LineHit> {
        match self {
            Shape::Sphere { center, radius } => {
                let r = Vector3::repeat(*radius);
                ellipsoid_hits(center, &r, &Rotation3::identity(), origin, direction)
            }
            Shape::Ellipsoid {
                center,
                radii,
                rotation,
            } => ellipsoid_hits(center, radii, rotation, origin, direction),
            Shape::Box {
                center,
                half_extents,
                rotation,
            } => box_hits(center, half_extents, rotation, origin, direction),
            Shape::Cylinder {
                center,
                axis,
                radius,
                half_height,
            } => cylinder_hits(center, axis, *radius, *half_height, origin, direction),
        }
    }
}

/// Hits of a line with the ellipsoid `|D⁻¹ Rᵀ (x − c)| = 1`.
fn ellipsoid_hits(
    center: &Vector3,
    radii: &Vector3,
    rotation: &Rotation3,
    origin: &Vector3,
    direction: &Vector3,
) -> Vec<LineHit> {
    // In the unit-sphere coordinates y = D⁻¹ Rᵀ (x − c) the line is a + t d.
    let a = rotation
        .inverse_transform_vector(&(origin - center))
        .component_div(radii);
    let d = rotation
        .inverse_transform_vector(direction)
        .component_div(radii);
    let dd = d.norm_squared();
    if !(dd > 0.0) {
        return Vec::new();
    }
    // Closest approach to the centre, then ± the half chord: stable for
    // lines far from the centre (no cancellation in a quadratic formula).
    let t0 = -a.dot(&d) / dd;
    let q = a + d * t0;
    let h2 = (1.0 - q.norm_squared()) / dd;
    if !(h2 >= 0.0) {
        return Vec::new();
    }
    let h = h2.sqrt();
    [t0 - h, t0 + h]
        .into_iter()
        .filter_map(|t| {
            let point = origin + direction * t;
            let y = a + d * t;
            // Gradient of |D⁻¹ Rᵀ (x − c)|² is 2 R D⁻¹ y.
            let grad = rotation.transform_vector(&y.component_div(radii));
            UnitVector3::try_new(grad, 0.0).map(|outward_normal| LineHit {
                t,
                point,
                outward_normal,
            })
        })
        .collect()
}

/// The parameter interval of a line inside a slab `|s · (x − c)| ≤ half`
/// along the unit `s`, with the outward normals at its ends; `None` when
/// it misses, and the whole line when it runs parallel inside.
fn slab(
    s: &Vector3,
    half: Real,
    rel_origin: &Vector3,
    direction: &Vector3,
) -> Option<[(Real, Vector3); 2]> {
    let a = s.dot(rel_origin);
    let d = s.dot(direction);
    if d == 0.0 {
        return (a.abs() <= half).then_some([
            (Real::NEG_INFINITY, Vector3::zeros()),
            (Real::INFINITY, Vector3::zeros()),
        ]);
    }
    let (t1, t2) = ((-half - a) / d, (half - a) / d);
    // Entering through the face the direction points against.
    if t1 < t2 {
        Some([(t1, -s), (t2, *s)])
    } else {
        Some([(t2, *s), (t1, -s)])
    }
}

/// Intersect parameter intervals, keeping the normal of the face that sets
/// each end.
fn intersect_intervals(parts: &[[(Real, Vector3); 2]]) -> Option<[(Real, Vector3); 2]> {
    let mut lo = (Real::NEG_INFINITY, Vector3::zeros());
    let mut hi = (Real::INFINITY, Vector3::zeros());
    for [a, b] in parts {
        if a.0 > lo.0 {
            lo = *a;
        }
        if b.0 < hi.0 {
            hi = *b;
        }
    }
    (lo.0 <= hi.0 && lo.0.is_finite() && hi.0.is_finite()).then_some([lo, hi])
}

fn interval_hits(
    interval: Option<[(Real, Vector3); 2]>,
    origin: &Vector3,
    direction: &Vector3,
) -> Vec<LineHit> {
    let Some(ends) = interval else {
        return Vec::new();
    };
    ends.iter()
        .filter_map(|(t, n)| {
            UnitVector3::try_new(*n, 0.0).map(|outward_normal| LineHit {
                t: *t,
                point: origin + direction * *t,
                outward_normal,
            })
        })
        .collect()
}

fn box_hits(
    center: &Vector3,
    half_extents: &Vector3,
    rotation: &Rotation3,
    origin: &Vector3,
    direction: &Vector3,
) -> Vec<LineHit> {
    let rel = origin - center;
    let m = rotation.matrix();
    let mut parts = Vec::with_capacity(3);
    for k in 0..3 {
        let axis: Vector3 = m.column(k).into();
        match slab(&axis, half_extents[k], &rel, direction) {
            Some(p) => parts.push(p),
            None => return Vec::new(),
        }
    }
    interval_hits(intersect_intervals(&parts), origin, direction)
}

fn cylinder_hits(
    center: &Vector3,
    axis: &UnitVector3,
    radius: Real,
    half_height: Real,
    origin: &Vector3,
    direction: &Vector3,
) -> Vec<LineHit> {
    let k = axis.into_inner();
    let rel = origin - center;
    let Some(caps) = slab(&k, half_height, &rel, direction) else {
        return Vec::new();
    };
    // The infinite side: |a⊥ + t d⊥| = radius, components across the axis.
    let a = rel - k * k.dot(&rel);
    let d = direction - k * k.dot(direction);
    let dd = d.norm_squared();
    let side = if dd == 0.0 {
        if a.norm() > radius {
            return Vec::new();
        }
        [
            (Real::NEG_INFINITY, Vector3::zeros()),
            (Real::INFINITY, Vector3::zeros()),
        ]
    } else {
        let t0 = -a.dot(&d) / dd;
        let q = a + d * t0;
        let h2 = (radius * radius - q.norm_squared()) / dd;
        if !(h2 >= 0.0) {
            return Vec::new();
        }
        let h = h2.sqrt();
        let (t1, t2) = (t0 - h, t0 + h);
        [(t1, a + d * t1), (t2, a + d * t2)]
    };
    interval_hits(intersect_intervals(&[caps, side]), origin, direction)
}

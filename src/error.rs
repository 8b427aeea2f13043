//! Invalid input, as data: which field, and what kind of fault.
//!
//! Every check of a value the user gives (a problem file, a library call)
//! ends in an [`InputError`]: the field as a JSON path (`contacts[2].normal`,
//! `external_wrench.force`, `friction_margin`) and an [`InputErrorKind`]
//! that says what is wrong, with the offending numbers. Callers match on
//! the kind; the message is only its rendering.

use crate::math::Real;

/// Invalid input: which field, and what is wrong with it.
///
/// `field` uses the problem file's JSON path notation, so a library caller
/// and a file user read the same message; it is empty for the document
/// itself (a file that is not a JSON object).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{}{}{kind}", field, if field.is_empty() { "" } else { ": " })]
pub struct InputError {
    /// The offending field, as a JSON path.
    pub field: String,
    /// What is wrong with it.
    pub kind: InputErrorKind,
}

/// What is wrong with a field.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum InputErrorKind {
    /// A required field is absent.
    #[error("is required but missing")]
    Missing,
    /// A field that the format does not have (misspelt, or of a later version).
    #[error("is not a field of format 1 (expected one of {})", .allowed.join(", "))]
    UnknownField {
        /// The fields this object may have.
        allowed: &'static [&'static str],
    },
    /// A value of the wrong JSON type.
    #[error("expected {expected}, found {found}")]
    WrongType {
        /// What the format wants here (`a number`, `a JSON object (problem format 1)`).
        expected: &'static str,
        /// The JSON type found (`a string`, `an array`, `null`, ...).
        found: &'static str,
    },
    /// An array of the wrong length.
    #[error("must have {expected} entries, found {found}")]
    WrongLength {
        /// The length the format wants.
        expected: usize,
        /// The length found.
        found: usize,
    },
    /// A name that is not one of the allowed ones (a model, an objective, a shape).
    #[error("`{found}` is not known (expected one of {})", .allowed.join(", "))]
    UnknownName {
        /// The name given.
        found: String,
        /// The names allowed here.
        allowed: &'static [&'static str],
    },
    /// Not a finite number (NaN or infinite).
    #[error("must be a finite number, got {}", shown(*.value))]
    NotFinite {
        /// The value given.
        value: Real,
    },
    /// Not finite, or a nonzero magnitude outside
    /// [`crate::math::MIN_MAGNITUDE`]`..=`[`crate::math::MAX_MAGNITUDE`].
    #[error("must be 0 or a finite number of magnitude 1e-100 to 1e100, got {}", shown(*.value))]
    Magnitude {
        /// The value given.
        value: Real,
    },
    /// Not finite, or a positive magnitude outside
    /// [`crate::math::MIN_MAGNITUDE`]`..=`[`crate::math::MAX_MAGNITUDE`], where
    /// only a value `> 0` makes sense (a length, a limit).
    #[error("must be a finite number > 0 of magnitude 1e-100 to 1e100, got {}", shown(*.value))]
    PositiveMagnitude {
        /// The value given.
        value: Real,
    },
    /// A negative value where only `≥ 0` makes sense.
    #[error("must be >= 0, got {}", shown(*.value))]
    Negative {
        /// The value given.
        value: Real,
    },
    /// A value that must be strictly positive.
    #[error("must be > 0, got {}", shown(*.value))]
    NotPositive {
        /// The value given.
        value: Real,
    },
    /// A fraction outside `[0, 1)` (the friction margin).
    #[error("must be in [0, 1), got {}", shown(*.value))]
    NotAFraction {
        /// The value given.
        value: Real,
    },
    /// A value below another field's (a maximum below its minimum).
    #[error("must be >= {other} ({}), got {}", shown(*.bound), shown(*.value))]
    BelowOther {
        /// The value given.
        value: Real,
        /// The field it must not be below.
        other: &'static str,
        /// That field's value.
        bound: Real,
    },
    /// A magnitude above a limit that another field sets.
    #[error("has magnitude {}, above {other} ({})", shown(*.value), shown(*.bound))]
    AboveOther {
        /// The magnitude given.
        value: Real,
        /// The field that bounds it.
        other: String,
        /// That bound.
        bound: Real,
    },
    /// A disturbance that, added to the nominal load, takes a load
    /// component out of the range of [`InputErrorKind::Magnitude`].
    #[error(
        "with external_wrench puts a load component at {}, outside 0 or magnitudes 1e-100 to 1e100",
        shown(*.value)
    )]
    LoadOutOfRange {
        /// The component of `external_wrench + d`.
        value: Real,
    },
    /// A shape dimension so much smaller than the largest that lines cannot
    /// be intersected with the shape in double precision.
    #[error(
        "is {} of the shape's largest dimension, below {}: too thin to intersect lines with",
        shown(*.ratio),
        shown(*.limit)
    )]
    TooThin {
        /// This dimension over the largest.
        ratio: Real,
        /// The least ratio accepted.
        limit: Real,
    },
    /// Fewer entries than a command needs.
    #[error("needs at least {min} entries for {purpose}, found {found}")]
    TooFew {
        /// The entries found.
        found: usize,
        /// The least it needs.
        min: usize,
        /// What needs them (`locate (the first two contacts' normal lines)`).
        purpose: &'static str,
    },
    /// An integer too large for the machine's counts (beyond 64 bits).
    #[error("is an integer beyond 64 bits")]
    IntegerTooLarge,
    /// A count outside the range the tool accepts.
    #[error("must be from {min} to {max}, got {value}")]
    OutOfRange {
        /// The count given.
        value: usize,
        /// The least accepted.
        min: usize,
        /// The most accepted.
        max: usize,
    },
    /// A value that must agree with another's and does not (candidates of
    /// one ranking with different objectives).
    #[error("{value} differs from {other}; they must agree")]
    Differs {
        /// The value given.
        value: &'static str,
        /// What it differs from.
        other: String,
    },
    /// A zero vector where a direction is needed.
    #[error("must be non-zero")]
    ZeroVector,
    /// A normal that is not a finite unit vector (a [`crate::Contact`]
    /// built field by field).
    #[error("must be a finite unit vector")]
    NotUnit,
    /// A 3×3 matrix that is not a proper rotation.
    #[error("{0}")]
    Rotation(RotationFault),
    /// An empty list where at least one entry is needed.
    #[error("needs at least one entry")]
    Empty,
    /// More entries than the tool accepts.
    #[error("has {count} entries, more than the limit of {limit}")]
    TooMany {
        /// How many were given.
        count: usize,
        /// The limit.
        limit: usize,
    },
    /// Joints beyond the grasp's limit ([`crate::agent::MAX_JOINTS`]).
    #[error("brings the agents' joints to {total}, more than the limit of {limit} in one grasp")]
    TooManyJoints {
        /// The agents' joints up to and including this one's.
        total: usize,
        /// The limit.
        limit: usize,
    },
    /// A coefficient that the contact's model does not have.
    #[error("does not apply to a {model} contact (is the model right?)")]
    NotForModel {
        /// The contact's model.
        model: &'static str,
    },
    /// A coefficient that the contact's model needs.
    #[error("is required for a {model} contact")]
    RequiredForModel {
        /// The contact's model.
        model: &'static str,
    },
    /// A field that is only meaningful together with another one.
    #[error("needs {other} as well")]
    Needs {
        /// The field that must be given too.
        other: &'static str,
    },
    /// Two fields that exclude each other.
    #[error("cannot be given together with {other}")]
    Excludes {
        /// The other field.
        other: &'static str,
    },
    /// An index into another list that is out of its range.
    #[error("index {index} is out of range: there are {len}")]
    IndexOutOfRange {
        /// The index given.
        index: usize,
        /// The length of the list it indexes.
        len: usize,
    },
    /// An entry that may appear only once and appears again.
    #[error("repeats {what}, already used by {first}")]
    Repeated {
        /// What is repeated (`contact 3`, `the name "thumb"`).
        what: String,
        /// Where it was first used.
        first: String,
    },
    /// A matrix of the wrong shape.
    #[error("must be {rows} rows of {cols} numbers, found {found}")]
    MatrixShape {
        /// Rows wanted.
        rows: usize,
        /// Columns wanted.
        cols: usize,
        /// What was found, in words.
        found: String,
    },
    /// A contact Jacobian with no columns: an agent with a joint model has
    /// at least one joint.
    #[error("must have one column per joint, at least one; found {rows} rows of 0")]
    NoJoints {
        /// The rows found.
        rows: usize,
    },
    /// A later format version than this build reads.
    #[error("format {found} is newer than this screwgrasp reads (format 1); upgrade screwgrasp")]
    NewerFormat {
        /// The version in the file, as written.
        found: String,
    },
    /// A `format` that is not a version number.
    #[error("must be 1, got {found}")]
    BadFormat {
        /// The value given, as JSON.
        found: String,
    },
    /// A random-problem specification from which no valid problem could
    /// be drawn.
    #[error("no valid problem could be drawn in {attempts} attempts")]
    NoDraw {
        /// How many draws were tried.
        attempts: usize,
    },
    /// The input is needed for what was asked (`locate` needs an object).
    #[error("{purpose} needs it")]
    NeededFor {
        /// What needs it.
        purpose: &'static str,
    },
}

/// Why a 3×3 matrix is not a proper rotation.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum RotationFault {
    /// Not three rows of three (or nine) finite numbers.
    #[error("must be a 3x3 matrix: three rows of three numbers, or nine numbers row by row")]
    Shape,
    /// `RᵀR` is too far from the identity.
    #[error(
        "is not a rotation: R^T R differs from the identity by {deviation:.1e} (tolerance {tolerance:.0e})"
    )]
    NotOrthonormal {
        /// The largest entry of `RᵀR − I`.
        deviation: Real,
        /// The tolerance, [`crate::shape::ROTATION_TOL`].
        tolerance: Real,
    },
    /// Determinant −1.
    #[error("is a reflection (determinant -1), not a proper rotation")]
    Reflection,
    /// Not invertible (only reachable with entries near the tolerance).
    #[error("is singular")]
    Singular,
}

impl InputError {
    /// An error of `kind` at `field`.
    pub fn new(field: impl Into<String>, kind: InputErrorKind) -> InputError {
        InputError {
            field: field.into(),
            kind,
        }
    }

    /// The same error with `prefix` put in front of its field path
    /// (`contacts[2]` + `normal` gives `contacts[2].normal`).
    pub fn within(mut self, prefix: &str) -> InputError {
        self.field = join_path(prefix, &self.field);
        self
    }
}

/// `prefix` and `field` joined as a JSON path: `a` + `b` is `a.b`, `a` +
/// `[2]` is `a[2]`, and either alone when the other is empty.
pub fn join_path(prefix: &str, field: &str) -> String {
    if field.is_empty() {
        prefix.to_string()
    } else if prefix.is_empty() {
        field.to_string()
    } else if field.starts_with('[') {
        format!("{prefix}{field}")
    } else {
        format!("{prefix}.{field}")
    }
}

/// Checks that `x` is 0 or finite with magnitude from
/// [`crate::math::MIN_MAGNITUDE`] to [`crate::math::MAX_MAGNITUDE`].
pub fn check_magnitude(field: &str, x: Real) -> Result<(), InputError> {
    if crate::math::in_range(x) {
        Ok(())
    } else {
        Err(InputError::new(
            field,
            InputErrorKind::Magnitude { value: x },
        ))
    }
}

/// Checks a measured value (a force from a simulator or another solver):
/// finite and at most [`crate::math::MAX_MAGNITUDE`] in magnitude, however
/// small (a simulator's 1e-120 N is a force; past 1e154 a norm overflows).
pub fn check_measured(field: &str, x: Real) -> Result<(), InputError> {
    if !x.is_finite() {
        return Err(InputError::new(
            field,
            InputErrorKind::NotFinite { value: x },
        ));
    }
    if x.abs() > crate::math::MAX_MAGNITUDE {
        return Err(InputError::new(
            field,
            InputErrorKind::AboveOther {
                value: x.abs(),
                other: "the largest magnitude read".to_string(),
                bound: crate::math::MAX_MAGNITUDE,
            },
        ));
    }
    Ok(())
}

/// [`check_magnitude`] for each component of a 3-vector (`field[i]` named).
pub fn check_magnitude3(field: &str, v: &crate::math::Vector3) -> Result<(), InputError> {
    match v.iter().position(|c| !crate::math::in_range(*c)) {
        // The field's name is formatted only for the error.
        Some(i) => check_magnitude(&format!("{field}[{i}]"), v[i]),
        None => Ok(()),
    }
}

/// Checks a coefficient or bound: `≥ 0` and [`check_magnitude`].
pub fn check_nonnegative(field: &str, x: Real) -> Result<(), InputError> {
    check_magnitude(field, x)?;
    if x < 0.0 {
        return Err(InputError::new(
            field,
            InputErrorKind::Negative { value: x },
        ));
    }
    Ok(())
}

/// Checks a length or limit: `> 0` and in [`check_magnitude`]'s range.
pub fn check_positive(field: &str, x: Real) -> Result<(), InputError> {
    if x > 0.0 && crate::math::in_range(x) {
        return Ok(());
    }
    // A finite value at or below 0 is refused for its sign, whatever its
    // size; anything else (NaN, ±∞, 1e-300, 1e300) for its magnitude.
    let kind = if x.is_finite() && x <= 0.0 {
        InputErrorKind::NotPositive { value: x }
    } else {
        InputErrorKind::PositiveMagnitude { value: x }
    };
    Err(InputError::new(field, kind))
}

/// A number as an error message shows it: as Rust prints it where that is
/// short (0, and magnitudes from 1e-4 to below 1e6), else in exponent form
/// (`1e300`, not three hundred digits; `5e-324`, not 324 zeros).
fn shown(value: Real) -> String {
    let size = value.abs();
    if value == 0.0 || !value.is_finite() || (1e-4..1e6).contains(&size) {
        format!("{value}")
    } else {
        format!("{value:e}")
    }
}

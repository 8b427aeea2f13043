//! Dual numbers `x + ε y` with `ε² = 0` (the ring Δ of the seed paper, §2).
//!
//! Implements: construction, `+ - ×` between dual numbers and with reals,
//! negation, and a checked division that refuses a divisor whose real part
//! vanishes (the quotient is undefined there, not infinite).

use std::fmt;
use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

use crate::math::Real;

/// A divisor's real part below this fraction of its size `|re| + |du|` is
/// taken as zero by [`Dual::checked_div`].
///
/// A computed real part that small is at the level of the rounding error of
/// the arithmetic that produced it (about 4500 ε of f64), so a quotient
/// through it would be noise; refusing it is the honest answer.
pub const DIVISION_RTOL: Real = 1e-12;

/// A dual number `re + ε du`, with `ε² = 0`.
///
/// In the paper's notation `ẑ = x + ε y`, `Re(ẑ) = x`, `Du(ẑ) = y`.
/// Multiplying a screw by a dual number is [`crate::Screw::scale_dual`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Dual {
    /// The real part `Re(ẑ)`.
    pub re: Real,
    /// The dual part `Du(ẑ)`, the coefficient of ε.
    pub du: Real,
}

/// Why [`Dual::checked_div`] refused to divide.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum DualDivisionError {
    /// The divisor's real part is zero relative to its size
    /// (`|re| ≤ DIVISION_RTOL · (|re| + |du|)`), where `1/(c + ε d)` does not exist.
    #[error("dual division by a divisor whose real part vanishes ({re:e} + ε {du:e})")]
    ZeroRealPart {
        /// The divisor's real part.
        re: Real,
        /// The divisor's dual part.
        du: Real,
    },
    /// The quotient overflowed (the divisor is tiny against the dividend).
    #[error("dual division overflowed")]
    Overflow,
}

impl Dual {
    /// The dual unit ε (`re = 0`, `du = 1`).
    pub const EPSILON: Dual = Dual { re: 0.0, du: 1.0 };
    /// The dual number zero.
    pub const ZERO: Dual = Dual { re: 0.0, du: 0.0 };
    /// The dual number one.
    pub const ONE: Dual = Dual { re: 1.0, du: 0.0 };

    /// `re + ε du`.
    pub const fn new(re: Real, du: Real) -> Dual {
        Dual { re, du }
    }

    /// The real number `re` as a dual number (`du = 0`).
    pub const fn real(re: Real) -> Dual {
        Dual { re, du: 0.0 }
    }

    /// `(a + ε b) / (c + ε d) = a/c + ε (b c − a d)/c²` (§2), defined
    /// only when `c ≠ 0`.
    ///
    /// Returns [`DualDivisionError::ZeroRealPart`] when the divisor's real
    /// part is zero relative to its size (see [`DIVISION_RTOL`]) and
    /// [`DualDivisionError::Overflow`] when the quotient is not finite; it
    /// never returns inf or NaN for finite inputs.
    ///
    /// ```
    /// use screwgrasp::Dual;
    /// let q = Dual::new(3.0, 1.0).checked_div(Dual::new(2.0, 4.0)).unwrap();
    /// assert_eq!(q, Dual::new(1.5, (1.0 * 2.0 - 3.0 * 4.0) / 4.0));
    /// assert!(Dual::new(1.0, 0.0).checked_div(Dual::EPSILON).is_err());
    /// ```
    pub fn checked_div(self, divisor: Dual) -> Result<Dual, DualDivisionError> {
        let Dual { re: c, du: d } = divisor;
        let size = c.abs() + d.abs();
        if !(c.abs() > DIVISION_RTOL * size) {
            return Err(DualDivisionError::ZeroRealPart { re: c, du: d });
        }
        self.div_nonzero(divisor)
    }

    /// [`Dual::checked_div`] for a caller that has judged the divisor's real
    /// part non-zero on its own scale. The relative test of `checked_div`
    /// weighs `re` against `re + du`, which mixes units where the dual part
    /// is a moment (a length times the real part's unit): the §4 expansion
    /// of one grasp passed it in metres and failed it in millimetres.
    /// Only an exact zero is refused here ([`DualDivisionError::ZeroRealPart`]),
    /// and a quotient that is not finite ([`DualDivisionError::Overflow`]).
    pub fn div_nonzero(self, divisor: Dual) -> Result<Dual, DualDivisionError> {
        let Dual { re: c, du: d } = divisor;
        if c == 0.0 || !c.is_finite() {
            return Err(DualDivisionError::ZeroRealPart { re: c, du: d });
        }
        let re = self.re / c;
        // (b c − a d)/c² written as (b − (a/c) d)/c: no c² to overflow.
        let du = (self.du - re * d) / c;
        if re.is_finite() && du.is_finite() {
            Ok(Dual { re, du })
        } else {
            Err(DualDivisionError::Overflow)
        }
    }

    /// Whether both parts are finite.
    pub fn is_finite(self) -> bool {
        self.re.is_finite() && self.du.is_finite()
    }
}

impl fmt::Display for Dual {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.du.is_sign_negative() {
            write!(f, "{} - ε{}", self.re, -self.du)
        } else {
            write!(f, "{} + ε{}", self.re, self.du)
        }
    }
}

impl From<Real> for Dual {
    fn from(re: Real) -> Dual {
        Dual::real(re)
    }
}

impl Add for Dual {
    type Output = Dual;
    fn add(self, rhs: Dual) -> Dual {
        Dual::new(self.re + rhs.re, self.du + rhs.du)
    }
}

impl AddAssign for Dual {
    fn add_assign(&mut self, rhs: Dual) {
        *self = *self + rhs;
    }
}

impl Sub for Dual {
    type Output = Dual;
    fn sub(self, rhs: Dual) -> Dual {
        Dual::new(self.re - rhs.re, self.du - rhs.du)
    }
}

impl SubAssign for Dual {
    fn sub_assign(&mut self, rhs: Dual) {
        *self = *self - rhs;
    }
}

impl Neg for Dual {
    type Output = Dual;
    fn neg(self) -> Dual {
        Dual::new(-self.re, -self.du)
    }
}

/// `(a + ε b)(c + ε d) = a c + ε (a d + b c)`, since `ε² = 0`.
impl Mul for Dual {
    type Output = Dual;
    fn mul(self, rhs: Dual) -> Dual {
        Dual::new(self.re * rhs.re, self.re * rhs.du + self.du * rhs.re)
    }
}

impl Mul<Real> for Dual {
    type Output = Dual;
    fn mul(self, rhs: Real) -> Dual {
        Dual::new(self.re * rhs, self.du * rhs)
    }
}

impl Mul<Dual> for Real {
    type Output = Dual;
    fn mul(self, rhs: Dual) -> Dual {
        rhs * self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn epsilon_squares_to_zero() {
        assert_eq!(Dual::EPSILON * Dual::EPSILON, Dual::ZERO);
    }

    #[test]
    fn division_inverts_multiplication() {
        let a = Dual::new(0.7, -2.5);
        let b = Dual::new(-1.3, 0.4);
        let q = (a * b).checked_div(b).unwrap();
        assert!((q.re - a.re).abs() < 1e-15 && (q.du - a.du).abs() < 1e-15);
    }

    #[test]
    fn division_by_vanishing_real_part_is_an_error() {
        let e = Dual::ONE.checked_div(Dual::new(1e-14, 100.0)).unwrap_err();
        assert!(matches!(e, DualDivisionError::ZeroRealPart { .. }));
        assert!(Dual::ONE.checked_div(Dual::ZERO).is_err());
        assert!(Dual::ONE.checked_div(Dual::new(Real::NAN, 0.0)).is_err());
    }

    #[test]
    fn division_overflow_is_an_error() {
        let e = Dual::new(1e300, 0.0).checked_div(Dual::new(1e-300, 0.0));
        assert_eq!(e, Err(DualDivisionError::Overflow));
    }
}

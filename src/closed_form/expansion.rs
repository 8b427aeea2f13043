//! §4 of the seed paper: expanding a wrench over three grasp wrenches.
//!
//! If `F1, F2, F3` are a basis of 𝒟 over the dual numbers, every wrench is
//! `W = f̂1 F1 + f̂2 F2 + f̂3 F3` (eq. 10) with dual multipliers (eq. 9)
//!
//! ```text
//! f̂1 = {W; F2; F3} / G,   f̂2 = {W; F3; F1} / G,   f̂3 = {W; F1; F2} / G,
//! G = {F1; F2; F3}.
//! ```
//!
//! With `F_i` the unit normal lines `(ν_i ; p_i × ν_i)` of three contacts,
//! `f̂_i = x_i + ε y_i` is a force `x_i` along normal `i` plus a couple
//! `y_i` about it, and `Re(G) = ν1 · (ν2 × ν3)`: the expansion does not
//! exist when the three normals are coplanar.
//!
//! Sign (the crate root's reading of the paper): the paper expands the wrench the contacts must supply;
//! for an external wrench `w_ext` applied by the world, pass `W = −w_ext`.

use crate::dual::{Dual, DualDivisionError};
use crate::math::Real;
use crate::screw::Screw;

/// `Re(G)` at or below this fraction of `|ω1| |ω2| |ω3|` is taken as zero.
///
/// `Re(G) = ω1 · (ω2 × ω3)`, so the ratio is the volume spanned by the three
/// unit resultants (for unit normals: how far from coplanar they are).
/// Multipliers grow like its inverse; below 1e-9 they would carry errors
/// of order 1e-7 relative from rounding alone.
pub const EXPANSION_RTOL: Real = 1e-9;

/// Why a wrench could not be expanded over three screws.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum ExpansionError {
    /// The resultants of the three screws are linearly dependent (for
    /// contact normal lines: the normals are coplanar), so `Re(G) = 0` and
    /// the screws are no basis over the dual numbers.
    #[error(
        "the three resultants are linearly dependent (coplanar normals): Re(G) = {re_g:e}, relative {relative:e}"
    )]
    DependentResultants {
        /// `Re(G) = ω1 · (ω2 × ω3)`.
        re_g: Real,
        /// `|Re(G)| / (|ω1| |ω2| |ω3|)`, compared with [`EXPANSION_RTOL`].
        relative: Real,
    },
    /// The multipliers are not finite numbers (inputs near the largest
    /// floating-point values).
    #[error("the dual multipliers overflow")]
    Overflow,
}

/// Eq. 9: the dual multipliers `[f̂1, f̂2, f̂3]` with `w = Σ f̂_i basis[i]`.
///
/// Frame and units are those of the inputs (moments about the same
/// origin). Returns [`ExpansionError::DependentResultants`] when `Re(G)`
/// vanishes relative to the resultants' sizes (see [`EXPANSION_RTOL`]).
///
/// ```
/// use screwgrasp::{Screw, UnitVector3, Vector3, closed_form::expand_wrench};
/// let line = |p: [f64; 3], n: [f64; 3]| {
///     Screw::line(Vector3::from(p), UnitVector3::new_normalize(Vector3::from(n)))
/// };
/// let basis = [line([1., 0., 0.], [-1., 0., 0.2]), line([0., 1., 0.], [0., -1., 0.2]),
///              line([-1., -1., 0.], [1., 1., 0.3])];
/// let w = Screw::new(Vector3::new(0.0, 0.0, 9.81), Vector3::new(0.1, 0.0, 0.0));
/// let f = expand_wrench(&w, &basis).unwrap();
/// let back: Screw = (0..3).map(|i| basis[i].scale_dual(f[i])).sum();
/// assert!((back - w).to_vector6().norm() < 1e-12);
/// ```
pub fn expand_wrench(w: &Screw, basis: &[Screw; 3]) -> Result<[Dual; 3], ExpansionError> {
    let [f1, f2, f3] = basis;
    let g = Screw::triple(f1, f2, f3);
    let size = f1.resultant.norm() * f2.resultant.norm() * f3.resultant.norm();
    let relative = g.re.abs() / size;
    let dependent = || ExpansionError::DependentResultants {
        re_g: g.re,
        relative,
    };
    if !(relative > EXPANSION_RTOL) {
        return Err(dependent());
    }
    let numerators = [
        Screw::triple(w, f2, f3),
        Screw::triple(w, f3, f1),
        Screw::triple(w, f1, f2),
    ];
    let mut out = [Dual::ZERO; 3];
    // `Re G` was judged non-zero on its own, unit-free, scale above; the
    // dual part of `G` is a moment, so `checked_div`'s test would weigh a
    // length against it (see `Dual::div_nonzero`).
    for (o, num) in out.iter_mut().zip(numerators) {
        *o = num.div_nonzero(g).map_err(|e| match e {
            DualDivisionError::ZeroRealPart { .. } => dependent(),
            DualDivisionError::Overflow => ExpansionError::Overflow,
        })?;
    }
    Ok(out)
}

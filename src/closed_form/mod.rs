//! The seed paper's three closed forms, one file each, and the analytic
//! allocation they combine into (the crate root's "How the pieces fit").
//!
//! - [`third_contact`]: §3, where to place a third contact, from the axis of
//!   the Lie bracket `[F1, F2]` of two contact wrenches.
//! - [`expansion`]: §4, `W = Σ f̂_i F_i` by dual triple products (eq. 9).
//! - [`friction`]: §5, the bi-orthogonal screw basis `{ξ, η}`, `{Σ, S}` and
//!   the friction forces that complete a set of normal forces.
//! - [`analytic`]: the analytic allocation: normal forces from §4's real
//!   parts, friction forces from §5, and their friction usage.

pub mod analytic;
pub mod expansion;
pub mod friction;
pub mod third_contact;

pub use analytic::{AnalyticAllocation, AnalyticError, analytic_allocation};
pub use expansion::{EXPANSION_RTOL, ExpansionError, expand_wrench};
pub use friction::{FrictionBasis, FrictionBasisError, SINGULAR_RTOL};
pub use third_contact::{
    PARALLEL_RTOL, ThirdContact, ThirdContactCandidate, ThirdContactError, bracket_axis,
    locate_third_contact,
};

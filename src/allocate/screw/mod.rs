//! The three-contact screw path: the §5 map eliminates the tangential
//! forces, leaving 3 to 7 variables, solved first by a dense
//! interior-point method of our own.

pub(crate) mod dense_ipm;
pub(crate) mod layout;
pub(crate) mod program;

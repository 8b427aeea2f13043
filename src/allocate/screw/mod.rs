//! The three-contact screw path: the §5 map eliminates the tangential
//! forces, leaving 3 to 7 variables.

pub(crate) mod layout;
pub(crate) mod program;

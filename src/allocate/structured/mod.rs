//! One structured interior-point method for every formulation: a few
//! coupling variables or rows, a cone per block, each block eliminated so
//! that only the coupling system is factored densely.

pub(crate) mod cones;
pub(crate) mod method;
mod pool;

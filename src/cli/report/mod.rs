//! `screwgrasp report`: what the optimum saves, how fast, and how it
//! scales, as `report.md`, a self-contained `report.html` and the figures
//! as `.svg` files.

mod build;
mod doc;
mod figures;
mod measure;

pub use build::{Args, run};

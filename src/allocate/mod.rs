//! The grasp force allocator: a second-order cone program, solved by our
//! own structured interior-point method, with clarabel as the fallback
//! and the alternative.
//!
//! For contacts `i = 1..N` with normal forces `n_i`, tangential forces
//! `t_i` and (soft fingers) torsions `τ_i`, and the external wrench
//! `w_ext` applied by the world:
//!
//! ```text
//! minimise    Σ n_i                (min_normal_sum, the default)
//!          or max n_i              (min_max_normal)
//!          or Σ ‖n_i ν_i + t_i‖²   (min_force_norm)
//! subject to  Σ w_i(n_i, t_i, τ_i) + w_ext = 0                       (equilibrium)
//!             ‖t_i‖ ≤ (1 − s) μ_i n_i                                (point)
//!             sqrt(‖t_i‖²/μ_i² + τ_i²/γ_i²) ≤ (1 − s) n_i            (soft)
//!             t_i = 0                                                (frictionless)
//!             min_i ≤ n_i ≤ max_i                                    (bounds)
//! ```
//!
//! The pipeline, one file each, read top to bottom:
//!
//! 1. [`dispatch`]: which formulation ([`Path`]), and the answers that need
//!    no solver (zero load, contacts at one point);
//! 2. the problem scaled to order one ([`crate::scaled`]), and one
//!    formulation of it in the block form of `program.rs`: the general
//!    path in wrench space (`general/wrench_space.rs`, the linear
//!    objectives) or contact-force space (`general/contact_space.rs`), or
//!    the three-contact screw path (`screw/`), where the §5 bi-orthogonal
//!    basis gives the tangential forces as an affine function of the normal
//!    forces so that only those (and the torsions) remain;
//! 3. an engine (`solve.rs`): the structured interior-point method
//!    (`structured/`, every formulation, each block eliminated so that only
//!    the 6×6 or 7×7 coupling system is factored), or clarabel
//!    (`clarabel.rs`, with a ladder from fast to robust settings);
//! 4. the polish (`polish.rs`) and the independent check (`verify.rs`) of
//!    the SI forces, or of the escape twist (`conclude.rs`);
//! 5. the [`Allocation`] (`solution.rs`).
//!
//! [`ReusableAllocator`] runs the same pipeline for a control loop, keeping
//! solvers and warm starts; [`force_closure`] and
//! [`compare_with_analytic`] analyse a grasp.

mod clarabel;
mod closure;
mod compare;
mod conclude;
mod dispatch;
mod family;
mod formulation;
mod general;
mod polish;
mod program;
mod pyramid;
mod rank;
mod refine;
mod reusable;
mod screw;
mod settings;
mod solution;
mod solve;
mod structured;
mod verify;

#[doc(hidden)]
pub mod bench_support;

pub use closure::{FORCE_CLOSURE_TOL, ForceClosure, force_closure, min_friction_for_closure};
pub use compare::{AnalyticComparison, compare_with_analytic, saving};
pub use dispatch::allocate;
pub use family::{Disturbance, MAX_DISTURBANCE_WRENCHES, WorstCase, worst_case};
pub use rank::{Candidate, Ranked, Ranking, Standing, rank};
pub use reusable::ReusableAllocator;
pub use screw::layout::{MAX_TORSION_REACH, SCREW_MIN_CONDITIONING};
pub use settings::{EngineChoice, Objective, PathChoice, Settings, Task};
pub use solution::{
    AgentForces, AgentMotion, AllocateError, Allocation, Certificate, ContactForce, Engine,
    Fallback, Optimum, Path, SolverInfo, SolverTrouble, Status,
};
pub use verify::{
    CERTIFICATE_TOL, CONE_TOL, EQUILIBRIUM_TOL, ForceCheck, check_certificate, check_forces,
};

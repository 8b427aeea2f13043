//! The grasp force allocator: a second-order cone program solved with
//! clarabel.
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
//! Two formulations solve it ([`Path`]):
//!
//! - the general path, any number of contacts: variables `(n, t/μ', τ/γ')`
//!   per contact in its local frame (normal plus the tangent basis of
//!   [`crate::tangent_basis`]), one second-order cone per contact, six
//!   equilibrium rows;
//! - the screw path, three point or soft contacts: the §5 bi-orthogonal
//!   basis of the seed paper gives the tangential forces as an affine
//!   function of the normal forces (and torsions), so only those are
//!   variables and equilibrium holds by construction. So small a program
//!   (3 to 7 variables) is solved first by a dense interior-point method
//!   of our own (`dense_ipm`), a fraction of clarabel's fixed cost per
//!   solve; clarabel takes over whenever that does not converge
//!   (infeasible problems among them, which need its certificates).
//!
//! Both are scaled before clarabel sees them (lengths by the contacts'
//! spread about their centroid, forces by the load) and unscaled after, so
//! a grasp in millimetres and millinewtons solves to the same relative
//! accuracy as one in metres and kilonewtons. Every answer is checked
//! independently of the solver before it is called `optimal` (equilibrium
//! and cones recomputed from the returned forces) or `infeasible` (the
//! escape twist is verified to be a certificate); otherwise the solve is
//! retried with clarabel's robust settings, and failing that reported as
//! solver trouble.

mod baseline;
mod closure;
mod compare;
mod dense_ipm;
mod model;
mod polish;
mod reusable;
mod screw_path;
mod solve;
pub mod tuning;
mod types;
mod verify;
mod wrench_space;

pub use baseline::solve_baseline;
pub use closure::{FORCE_CLOSURE_TOL, ForceClosure, force_closure, min_friction_for_closure};
pub use compare::{AnalyticComparison, compare_with_analytic};
pub use reusable::ReusableAllocator;
pub use screw_path::SCREW_MIN_CONDITIONING;
pub use types::{
    Allocation, ContactForce, Fallback, Objective, Path, PathChoice, Settings, SolverTrouble,
    Status, Twist,
};
pub use verify::{
    CONE_TOL, EQUILIBRIUM_TOL, ForceCheck, check_certificate, check_forces, validate_wrench,
};

use crate::error::InputError;
use crate::grasp::Grasp;
use crate::screw::Wrench;

/// Allocates contact forces that hold the object against `external` (the
/// wrench the world applies: N, and N·m about the object-frame origin).
///
/// Returns `Err` only for invalid input (a non-finite wrench, a friction
/// margin outside `[0, 1)`, or `PathChoice::Screw` on a grasp it cannot
/// take). How the solve ended is in [`Allocation::status`].
///
/// ```
/// use screwgrasp::{Contact, Grasp, Screw, Vector3};
/// use screwgrasp::allocate::{allocate, Settings, Status};
/// // Three fingers around a 1 kg ball of radius 5 cm, 30° below the equator.
/// let contacts = (0..3).map(|k| {
///     let a = k as f64 * 2.0 * std::f64::consts::PI / 3.0;
///     let p = Vector3::new(a.cos() * 0.0433, a.sin() * 0.0433, -0.025);
///     Contact::point(p, -p, 0.5).unwrap()
/// }).collect();
/// let grasp = Grasp::new(contacts).unwrap();
/// let gravity = Screw::wrench(Vector3::new(0.0, 0.0, -9.81), Vector3::zeros());
/// let a = allocate(&grasp, &gravity, &Settings::default()).unwrap();
/// assert_eq!(a.status, Status::Optimal);
/// assert!(a.residual.unwrap() < 1e-9);
/// ```
pub fn allocate(
    grasp: &Grasp,
    external: &Wrench,
    settings: &Settings,
) -> Result<Allocation, InputError> {
    settings.validate()?;
    verify::validate_wrench(external)?;
    let start = std::time::Instant::now();
    if let Some(mut a) = zero_load(grasp, external, settings)
        .or_else(|| coincident_infeasible(grasp, external, settings))
    {
        a.solve_time = start.elapsed();
        return Ok(a);
    }
    let mut allocation = match settings.path {
        PathChoice::General => model::solve_general(grasp, external, settings),
        PathChoice::Screw => match screw_path::ScrewPath::new(grasp, external, settings) {
            Ok(path) => path.solve(grasp, external, settings, false),
            Err(reason) => {
                return Err(InputError::new(
                    "path",
                    format!("the screw path does not apply to this grasp: {reason}"),
                ));
            }
        },
        PathChoice::Auto => match screw_path::ScrewPath::new(grasp, external, settings) {
            Ok(path) => {
                let a = path.solve(grasp, external, settings, true);
                if a.status == Status::SolverFailure {
                    let mut g = model::solve_general(grasp, external, settings);
                    g.path = Path::GeneralFallback(Fallback::ScrewPathFailed);
                    g.iterations = g.iterations.saturating_add(a.iterations);
                    g
                } else {
                    a
                }
            }
            Err(reason) => {
                let mut a = model::solve_general(grasp, external, settings);
                if grasp.len() == 3 {
                    a.path = Path::GeneralFallback(reason);
                }
                a
            }
        },
    };
    allocation.solve_time = start.elapsed();
    Ok(allocation)
}

/// The exact answer to a zero load with no lower bounds: no force at all.
pub(crate) fn zero_load(
    grasp: &Grasp,
    external: &Wrench,
    settings: &Settings,
) -> Option<Allocation> {
    let unloaded =
        *external == Wrench::ZERO && grasp.contacts().iter().all(|c| c.min_normal_force == 0.0);
    unloaded.then(|| Allocation {
        status: Status::Optimal,
        objective: settings.objective,
        contacts: vec![
            ContactForce {
                force: crate::math::Vector3::zeros(),
                normal_force: 0.0,
                tangential_force: crate::math::Vector3::zeros(),
                torsion: 0.0,
                friction_usage: 0.0,
            };
            grasp.len()
        ],
        objective_value: Some(0.0),
        residual: Some(0.0),
        escape: None,
        trouble: None,
        iterations: 0,
        attempts: 0,
        solve_time: std::time::Duration::ZERO,
        path: Path::ZeroLoad,
    })
}

/// All contacts at one point: the torque about it can then come only from
/// the soft fingers' torsions. When the load's torque there has a part that
/// no torsion axis can make, no forces hold the object, and that part is the
/// escape rotation (exact, so no solver is needed, and verified like any
/// certificate). `None` otherwise: the solver decides.
pub(crate) fn coincident_infeasible(
    grasp: &Grasp,
    external: &Wrench,
    settings: &Settings,
) -> Option<Allocation> {
    use crate::math::Vector3;
    let (center, _) = grasp.center_and_length();
    let reach = grasp
        .contacts()
        .iter()
        .map(|c| c.position.norm())
        .fold(0.0, crate::math::Real::max);
    if !(grasp.spread() <= 1e-12 * reach.max(1e-300)) {
        return None;
    }
    let keep = 1.0 - settings.friction_margin;
    let mut axes: Vec<Vector3> = Vec::new();
    for c in grasp.contacts() {
        if keep * c.model.torsional_friction() > 0.0 {
            let mut v = c.normal.into_inner();
            for a in &axes {
                v -= a * a.dot(&v);
            }
            if v.norm() > 1e-9 {
                axes.push(v.normalize());
            }
        }
    }
    let torque = external.moment_at(&center);
    let mut perp = torque;
    for a in &axes {
        perp -= a * a.dot(&perp);
    }
    let size = perp.norm();
    if !(size > 1e-9 * torque.norm() && size.is_finite()) {
        return None;
    }
    let omega = perp / size;
    let twist = crate::screw::Screw::new(omega, -omega.cross(&center));
    verify::check_certificate(grasp, external, settings.friction_margin, &twist).then(|| {
        Allocation {
            status: Status::Infeasible,
            objective: settings.objective,
            contacts: Vec::new(),
            objective_value: None,
            residual: None,
            escape: Some(twist),
            trouble: None,
            iterations: 0,
            attempts: 0,
            solve_time: std::time::Duration::ZERO,
            path: Path::General,
        }
    })
}

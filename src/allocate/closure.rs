//! Force closure: can the grasp resist every external wrench?
//!
//! A grasp is force closure exactly when its grasp matrix has rank 6 and
//! some internal force (contact forces with `Σ w_i = 0`) lies strictly
//! inside every friction cone. The second condition is a cone program:
//!
//! ```text
//! maximise d  subject to  Σ w_i = 0,  Σ n_i = N,
//!                         ‖(t_i/μ_i, τ_i/γ_i)‖ ≤ n_i − d    (n_i − d ≥ 0 if frictionless)
//! ```
//!
//! The optimal `d` is the margin: how far (in units of the mean normal
//! force) the best internal force stays inside its least comfortable cone;
//! it lies in `(0, 1]` for a force-closure grasp, 1 meaning pure normal
//! forces that balance by themselves. Force bounds and the friction
//! margin play no part (closure is a property of the geometry and μ).

use super::clarabel::{self, Form, Outcome};
use super::general::wrench_space::contact_cone;
use super::program::Program;
use super::settings::Settings;
use crate::grasp::Grasp;
use crate::math::Real;
use crate::scaled::{Columns, ScaledContact, Scaling, grasp_matrix, length_scale};
use crate::spatial::Wrench;

/// A margin at or below this is not force closure: the internal force
/// would touch a cone's boundary to within solver accuracy.
pub const FORCE_CLOSURE_TOL: Real = 1e-8;

/// The force-closure analysis of a grasp.
#[derive(Clone, Debug, PartialEq)]
pub struct ForceClosure {
    /// The numerical rank of the grasp matrix (see [`crate::grasp_matrix`]).
    pub rank: usize,
    /// Its singular values, largest first (dimensionless, torques over the
    /// length scale).
    pub singular_values: Vec<Real>,
    /// The best internal force's margin `d` (see the module docs), as that
    /// force provably has it: the solver's internal force is moved onto
    /// exact equilibrium and its slacks measured, so the value is within
    /// the solver's tolerance (about 1e-8) below the optimum, never above
    /// it (where the grasp matrix has no full rank, and so no closure,
    /// nothing can be certified and the solver's own value is given).
    /// `None` when no internal force with a positive total normal force
    /// exists.
    pub margin: Option<Real>,
    /// Rank 6 and a margin above [`FORCE_CLOSURE_TOL`].
    pub is_force_closure: bool,
}

/// Analyses whether `grasp` is force closure, and by how much
/// (`settings.max_iterations` bounds the cone program's iterations).
pub fn force_closure(grasp: &Grasp, settings: &Settings) -> ForceClosure {
    let gm = grasp_matrix(grasp);
    let margin = internal_margin(grasp, settings);
    ForceClosure {
        rank: gm.rank,
        is_force_closure: gm.rank == 6 && margin.is_some_and(|d| d > FORCE_CLOSURE_TOL),
        singular_values: gm.singular_values,
        margin,
    }
}

/// The smallest Coulomb coefficient μ* such that the grasp, with every
/// point and soft contact's μ set to a common value above μ*, is force
/// closure (frictionless contacts stay frictionless, γ is kept). `Some(0)`
/// when it is force closure without friction, `None` when no friction up
/// to 10⁴ makes it so. Found by bisection on the margin to a relative
/// 1e-6 (about 20 cone programs).
pub fn min_friction_for_closure(grasp: &Grasp, settings: &Settings) -> Option<Real> {
    let closes =
        |mu: Real| force_closure(&grasp.with_uniform_friction(mu), settings).is_force_closure;
    if closes(0.0) {
        return Some(0.0);
    }
    let mut hi = 1.0;
    while !closes(hi) {
        hi *= 4.0;
        if hi > 1e4 {
            return None;
        }
    }
    let mut lo = 0.0;
    // To a relative 1e-6, or an absolute 1e-9 when μ* is near zero.
    while hi - lo > (1e-6 * hi).max(1e-9) {
        let mid = 0.5 * (lo + hi);
        if closes(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(hi)
}

/// The margin program's optimum `d`, or `None` if infeasible or unsolved.
///
/// In block form: `d` is the one global; each contact a block whose locals
/// are its variables (friction as given, no margin) with the cone over
/// `(n − d, a1, a2, b)`; the coupling equalities are the six equilibrium
/// rows with no load and `Σ n = N` (N contacts).
fn internal_margin(grasp: &Grasp, settings: &Settings) -> Option<Real> {
    let scaling = Scaling {
        center: grasp.centroid(),
        length: length_scale(grasp, &Wrench::ZERO),
        force: 1.0,
    };
    let mut p = Program::new(1, 7);
    p.q_global[0] = -1.0;
    p.e_rhs[6] = grasp.len() as Real;
    let contacts: Vec<ScaledContact> = grasp
        .contacts()
        .iter()
        .map(|c| ScaledContact::new(c, 0.0, &scaling))
        .collect();
    for sc in &contacts {
        let d = sc.kind.vars();
        let g = sc.columns();
        let mut blk = p.push_block(d, &[contact_cone(sc.kind)]);
        blk.a_global(0, 0, 1.0);
        for r in 0..d {
            blk.a_local(r, r, -1.0);
            let k = sc.kind.local_index(r);
            for eq in 0..6 {
                blk.e_local(eq, r, g[(eq, k)]);
            }
        }
        blk.e_local(6, 0, 1.0);
    }
    // Fast settings first; clarabel's robust ones when they do not conclude.
    // The margin is the certified one (see `certified_margin`); where the
    // grasp matrix is not of full rank (no closure anyway) nothing can be
    // certified, and the solver's own `d` is reported.
    let d_of = |o: &Outcome| match o {
        Outcome::Solved { point, .. } => {
            let d = point.x.first().copied().filter(|d| d.is_finite())?;
            let locals = (0..contacts.len()).map(|k| point.locals(&p, k));
            let certified = certified_margin(&contacts, locals);
            Some((certified.unwrap_or(d).min(1.0), certified.is_some(), d))
        }
        _ => None,
    };
    let iters = settings.max_iterations;
    let (first, _) = clarabel::run_once(&p, clarabel::fast_settings(Form::Contact, false, iters));
    let found = match d_of(&first) {
        Some(found) => found,
        None if matches!(first, Outcome::Infeasible { .. }) => return None,
        None => {
            let (second, _) =
                clarabel::run_once(&p, clarabel::robust_settings(Form::Contact, false, iters));
            d_of(&second)?
        }
    };
    // Where certifying cost much of the solver's margin (its balance was
    // off in a weak direction of the grasp matrix, as where only μ of 3e-7
    // gives it rank 6), a tighter solve gets a point that certifies better.
    let (margin, certified, d) = found;
    if certified && margin < d - 1e-6 {
        let mut tight = clarabel::robust_settings(Form::Contact, false, iters);
        tight.tol_feas = 1e-13;
        tight.tol_gap_abs = 1e-12;
        tight.tol_gap_rel = 1e-12;
        let (again, _) = clarabel::run_once(&p, tight);
        if let Some((better, true, _)) = d_of(&again) {
            return Some(margin.max(better));
        }
    }
    Some(margin)
}

/// The margin that the solver's internal force provably has, not the
/// margin the solver reports: the solver meets its constraints only to its
/// tolerances (1e-8), so a grasp whose best internal force touches a cone
/// (margin exactly 0, as where a third contact carries nothing) came back
/// with `d` = 1.2e-8 and was called force closure.
///
/// The point's forces (`locals`, scaled, per contact as in the margin
/// program) are first moved onto `Σ w_i = 0` by the least change
/// `Gᵀ (G Gᵀ)⁻¹ r`; what rounding leaves of the residual, `r'`, could be
/// removed by forces of norm at most `‖r'‖ / σ_min(G)`, which changes a
/// contact's slack `n − ‖(a, b)‖` by at most `√2` times that. The margin
/// is the least slack less that, over the mean normal force. `None` when
/// the scaled grasp matrix has no full rank or the mean normal force is not
/// positive (no internal force to certify).
fn certified_margin<'a>(
    contacts: &[ScaledContact],
    locals: impl Iterator<Item = &'a [Real]>,
) -> Option<Real> {
    use crate::math::{Matrix6, Vector6};
    use crate::scaled::Local;
    let mut blocks: Vec<(Columns, Local)> = Vec::with_capacity(contacts.len());
    for (sc, x) in contacts.iter().zip(locals) {
        let mut v = Local::zeros();
        for (r, value) in x.iter().enumerate().take(sc.kind.vars()) {
            v[sc.kind.local_index(r)] = *value;
        }
        blocks.push((sc.columns(), v));
    }
    let residual =
        |blocks: &[(Columns, Local)]| -> Vector6 { blocks.iter().map(|(g, v)| g * v).sum() };
    let gram: Matrix6 = blocks.iter().map(|(g, _)| g * g.transpose()).sum();
    let y = gram.cholesky()?.solve(&residual(&blocks));
    for (g, v) in &mut blocks {
        *v -= g.transpose() * y;
    }
    let least = gram.symmetric_eigenvalues().min();
    if !(least > 0.0) {
        return None;
    }
    let correction = residual(&blocks).norm() / least.sqrt();
    let slack = blocks
        .iter()
        .map(|(_, v)| v[0] - v.fixed_rows::<3>(1).norm())
        .fold(Real::INFINITY, Real::min);
    let mean = blocks.iter().map(|(_, v)| v[0]).sum::<Real>() / blocks.len() as Real;
    let margin = (slack - std::f64::consts::SQRT_2 * correction) / mean;
    (mean > 0.0 && margin.is_finite()).then_some(margin)
}

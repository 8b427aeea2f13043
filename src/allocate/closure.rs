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

use clarabel::algebra::CscMatrix;
use clarabel::solver::SupportedConeT;

use super::model::Kind;
use super::solve::{self, ConeProgram, Outcome};
use crate::grasp::Grasp;
use crate::math::Real;

/// A margin at or below this is not force closure: the internal force
/// would touch a cone's boundary to within solver accuracy.
pub const FORCE_CLOSURE_TOL: Real = 1e-8;

/// The force-closure analysis of a grasp.
#[derive(Clone, Debug, PartialEq)]
pub struct ForceClosure {
    /// The numerical rank of the grasp matrix (see [`Grasp::grasp_matrix`]).
    pub rank: usize,
    /// Its singular values, largest first (dimensionless, torques over the
    /// length scale).
    pub singular_values: Vec<Real>,
    /// The best internal force's margin `d` (see the module docs); `None`
    /// when no internal force with a positive total normal force exists.
    pub margin: Option<Real>,
    /// Rank 6 and a margin above [`FORCE_CLOSURE_TOL`].
    pub is_force_closure: bool,
}

/// Analyses whether `grasp` is force closure, and by how much.
pub fn force_closure(grasp: &Grasp) -> ForceClosure {
    let gm = grasp.grasp_matrix();
    let margin = internal_margin(grasp);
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
pub fn min_friction_for_closure(grasp: &Grasp) -> Option<Real> {
    let closes = |mu: Real| force_closure(&grasp.with_uniform_friction(mu)).is_force_closure;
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
fn internal_margin(grasp: &Grasp) -> Option<Real> {
    let (center, length) = grasp.center_and_length();
    let count = grasp.len();
    // Columns: per contact its variables (n, a1, a2, b as in the general
    // path, friction margin 0), then d.
    let kinds: Vec<Kind> = grasp
        .contacts()
        .iter()
        .map(|c| Kind::of(&c.model, 0.0))
        .collect();
    let n_vars: usize = kinds.iter().map(|k| k.vars()).sum::<usize>() + 1;
    let d_col = n_vars - 1;
    let cone_rows: usize = kinds.iter().map(|k| k.cone_dim()).sum();
    let nonneg_rows = kinds.iter().filter(|k| **k == Kind::NormalOnly).count();
    let m = 7 + cone_rows + nonneg_rows;

    let mut colptr = Vec::with_capacity(n_vars + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    let mut d_entries = Vec::new();
    let mut cone_row = 7;
    let mut nonneg_row = 7 + cone_rows;
    let mut cones = vec![SupportedConeT::ZeroConeT(7)];
    for (c, kind) in grasp.contacts().iter().zip(&kinds) {
        let r = (c.position - center) / length;
        let nu = c.normal.into_inner();
        let mu = c.model.friction();
        let gamma = c.model.torsional_friction() / length;
        let mut column = |entries: &[(usize, Real)]| {
            colptr.push(rowval.len());
            for &(row, v) in entries {
                rowval.push(row);
                nzval.push(v);
            }
        };
        let rn = r.cross(&nu);
        let own = if *kind == Kind::NormalOnly {
            nonneg_row
        } else {
            cone_row
        };
        column(&[
            (0, nu.x),
            (1, nu.y),
            (2, nu.z),
            (3, rn.x),
            (4, rn.y),
            (5, rn.z),
            (6, 1.0),
            (own, -1.0),
        ]);
        d_entries.push(own);
        let mut next = cone_row + 1;
        if kind.has_friction() {
            let (e1, e2) = c.tangent_basis();
            for e in [e1, e2] {
                let re = r.cross(&e);
                column(&[
                    (0, mu * e.x),
                    (1, mu * e.y),
                    (2, mu * e.z),
                    (3, mu * re.x),
                    (4, mu * re.y),
                    (5, mu * re.z),
                    (next, -1.0),
                ]);
                next += 1;
            }
        }
        if kind.has_torsion() {
            column(&[
                (3, gamma * nu.x),
                (4, gamma * nu.y),
                (5, gamma * nu.z),
                (next, -1.0),
            ]);
        }
        if *kind == Kind::NormalOnly {
            nonneg_row += 1;
        } else {
            cones.push(SupportedConeT::SecondOrderConeT(kind.cone_dim()));
            cone_row += kind.cone_dim();
        }
    }
    // d: +1 in each contact's first cone row (s = n − d).
    d_entries.sort_unstable();
    colptr.push(rowval.len());
    for row in d_entries {
        rowval.push(row);
        nzval.push(1.0);
    }
    colptr.push(rowval.len());
    if nonneg_rows > 0 {
        cones.push(SupportedConeT::NonnegativeConeT(nonneg_rows));
    }
    let mut b = vec![0.0; m];
    b[6] = count as Real;
    let mut q = vec![0.0; n_vars];
    q[d_col] = -1.0;
    let program = ConeProgram {
        form: solve::Form::Contact,
        p: CscMatrix::zeros((n_vars, n_vars)),
        q_linear: None,
        q,
        a: CscMatrix::new(m, n_vars, colptr, rowval, nzval),
        b,
        cones,
    };
    // Fast settings first; clarabel's robust ones when they do not conclude.
    let d_of = |o: &Outcome| match o {
        Outcome::Solved { x, .. } => x.get(d_col).copied().filter(|d| d.is_finite()),
        _ => None,
    };
    let (first, _) = solve::run_once(&program, solve::fast_settings(&program, 100));
    if let Some(d) = d_of(&first) {
        return Some(d.min(1.0));
    }
    if matches!(first, Outcome::Infeasible { .. }) {
        return None;
    }
    let (second, _) = solve::run_once(&program, solve::robust_settings(&program, 100));
    d_of(&second).map(|d| d.min(1.0))
}

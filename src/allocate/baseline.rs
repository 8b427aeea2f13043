//! The benchmark baseline: the plain full formulation with clarabel's
//! default settings, as anyone would first write it.
//!
//! Per contact the variables `(n, t1, t2)` in SI units, one second-order
//! cone `(μ n, t1, t2)` (frictionless: `n ≥ 0`), six equilibrium rows with
//! torques about the frame origin, objective `Σ n`; built from triplets; no
//! scaling; clarabel's `DefaultSettings` except `verbose = false` (printing
//! would time the terminal, not the solver). Torsion, bounds and the other
//! objectives are not modelled. The benches set every path of ours beside
//! this.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

use crate::contact::ContactModel;
use crate::grasp::Grasp;
use crate::math::Real;
use crate::screw::Wrench;

/// Solves `min Σ n` for `grasp` against `external` the plain way; returns
/// clarabel's status, the objective (N) and the iteration count.
pub fn solve_baseline(grasp: &Grasp, external: &Wrench) -> (SolverStatus, Real, u32) {
    let (mut ri, mut ci, mut vi) = (Vec::new(), Vec::new(), Vec::new());
    let mut cones = vec![SupportedConeT::ZeroConeT(6)];
    let mut nonneg = Vec::new();
    let mut row = 6;
    let mut col = 0;
    let mut q = Vec::new();
    for c in grasp.contacts() {
        let nu = c.normal.into_inner();
        let (e1, e2) = c.tangent_basis();
        let mu = c.model.friction();
        let frictional = !matches!(c.model, ContactModel::Frictionless) && mu > 0.0;
        let dirs: &[_] = if frictional { &[nu, e1, e2] } else { &[nu] };
        for (k, d) in dirs.iter().enumerate() {
            let m = c.position.cross(d);
            for (r, v) in d.iter().chain(m.iter()).enumerate() {
                ri.push(r);
                ci.push(col + k);
                vi.push(*v);
            }
            q.push(if k == 0 { 1.0 } else { 0.0 });
        }
        if frictional {
            ri.extend([row, row + 1, row + 2]);
            ci.extend([col, col + 1, col + 2]);
            vi.extend([-mu, -1.0, -1.0]);
            cones.push(SupportedConeT::SecondOrderConeT(3));
            row += 3;
        } else {
            nonneg.push(col);
        }
        col += dirs.len();
    }
    for &n in &nonneg {
        ri.push(row);
        ci.push(n);
        vi.push(-1.0);
        row += 1;
    }
    if !nonneg.is_empty() {
        cones.push(SupportedConeT::NonnegativeConeT(nonneg.len()));
    }
    let a = CscMatrix::new_from_triplets(row, col, ri, ci, vi);
    let mut b = vec![0.0; row];
    for k in 0..3 {
        b[k] = -external.resultant[k];
        b[3 + k] = -external.moment[k];
    }
    let p = CscMatrix::zeros((col, col));
    let settings = DefaultSettings {
        verbose: false,
        ..DefaultSettings::default()
    };
    match DefaultSolver::new(&p, &q, &a, &b, &cones, settings) {
        Ok(mut s) => {
            s.solve();
            (s.solution.status, s.solution.obj_val, s.solution.iterations)
        }
        Err(_) => (SolverStatus::NumericalError, Real::NAN, 0),
    }
}

//! The three-contact screw path: the §5 map eliminates the tangential forces.
//!
//! With the bi-orthogonal basis of [`FrictionBasis`], the tangential forces
//! that restore equilibrium for normal forces `n` (and torsions `τ`) are
//! unique and affine (eq. 12–13):
//!
//! ```text
//! W_T(n, τ) = W − Σ n_j N_j − Σ τ_j Ω N_j,     t_i = x_i u_i + y_i e_i,
//! ```
//!
//! so the cone program keeps only `n` (and `b = τ/γ'` for soft fingers) as
//! variables, three second-order cones, no equality rows; equilibrium holds
//! by construction. The basis is built in the scaled frame (centroid
//! origin, unit spread), where it is best conditioned.

use clarabel::algebra::CscMatrix;
use clarabel::solver::SupportedConeT;
use nalgebra::{DMatrix, DVector};

use super::dense_ipm::{DenseProgram, DenseSolution};
use super::model::{BOUND_CAP, Kind, Scaling, twist_from_multipliers};
use super::polish::Local;
use super::solve::{self, ConeProgram, Outcome, Run, Verdict};
use super::types::{Allocation, Fallback, Objective, Path, Settings, SolverTrouble};
use super::verify;
use crate::closed_form::FrictionBasis;
use crate::grasp::Grasp;
use crate::math::{Real, Vector3};
use crate::screw::{Screw, Wrench};

/// The §5 basis must be at least this far from singular
/// ([`FrictionBasis::conditioning`]) for the screw path to be used. The
/// map's coefficients grow like its inverse; at 1e-3 the tangential forces
/// still carry errors near 1e-13 of the load, and both paths agree to
/// better than 1e-9 (tested); below it the general path is as fast and
/// better conditioned.
pub const SCREW_MIN_CONDITIONING: Real = 1e-3;

/// The screw path's program for one three-contact problem.
#[derive(Clone, Debug)]
pub(crate) struct ScrewPath {
    scaling: Scaling,
    kinds: [Kind; 3],
    /// `μ'_i`.
    mu: [Real; 3],
    /// `γ'_i / L`, the scaled torsion coefficient.
    g: [Real; 3],
    /// Tangent bases `(e1, e2)`.
    frames: [(Vector3, Vector3); 3],
    /// Scaled positions.
    r: [Vector3; 3],
    /// Variable columns: `n_0..n_2`, then `b_i` of the soft contacts.
    b_col: [Option<usize>; 3],
    n_vars: usize,
    z_col: Option<usize>,
    /// Tangential forces (scaled): `t_i = t0[i] + Σ_j cols[j][i] x_j`.
    /// `t0` depends on the load, `cols` only on the geometry.
    t0: [Vector3; 3],
    cols: Vec<[Vector3; 3]>,
    /// The §5 basis in the scaled frame.
    basis: FrictionBasis,
    /// The program's load-independent data for the dense interior-point
    /// method, tried before clarabel.
    dense: Option<DenseProgram>,
}

impl ScrewPath {
    /// The screw path for this problem, or why it does not apply.
    pub(crate) fn new(
        grasp: &Grasp,
        external: &Wrench,
        settings: &Settings,
    ) -> Result<ScrewPath, Fallback> {
        let &[c0, c1, c2] = grasp.contacts() else {
            return Err(Fallback::ContactCount { count: grasp.len() });
        };
        let contacts = [c0, c1, c2];
        let margin = settings.friction_margin;
        let kinds = contacts.map(|c| Kind::of(&c.model, margin));
        if let Some(i) = kinds.iter().position(|k| !k.has_friction()) {
            return Err(Fallback::NoFrictionAtContact { contact: i });
        }
        let scaling = Scaling::of(grasp, external);
        let r = contacts.map(|c| scaling.position(&c.position));
        let basis =
            FrictionBasis::new(r, contacts.map(|c| c.normal)).map_err(Fallback::SingularBasis)?;
        if basis.conditioning < SCREW_MIN_CONDITIONING {
            return Err(Fallback::IllConditioned {
                conditioning: basis.conditioning,
            });
        }
        let mu = contacts.map(|c| (1.0 - margin) * c.model.friction());
        let g = contacts.map(|c| (1.0 - margin) * c.model.torsional_friction() / scaling.length);
        let mut b_col = [None; 3];
        let mut n_vars = 3;
        for i in 0..3 {
            if kinds[i].has_torsion() {
                b_col[i] = Some(n_vars);
                n_vars += 1;
            }
        }
        let minmax = settings.objective == Objective::MinMaxNormal;
        let z_col = minmax.then_some(n_vars);

        // The affine map, column by column: W_T = W − Σ n_j N_j − Σ g_j b_j Ω N_j.
        let t0 = load_term(&basis, &scaling, external);
        let mut cols = Vec::with_capacity(n_vars);
        for j in 0..3 {
            let nu = contacts[j].normal.into_inner();
            cols.push(basis.friction_forces(&-Screw::force_at(nu, r[j])));
        }
        for j in 0..3 {
            if b_col[j].is_some() {
                let nu = contacts[j].normal.into_inner();
                cols.push(basis.friction_forces(&-Screw::couple(nu * g[j])));
            }
        }
        let mut path = ScrewPath {
            scaling,
            kinds,
            mu,
            g,
            frames: contacts.map(|c| c.tangent_basis()),
            r,
            b_col,
            n_vars,
            z_col,
            t0,
            cols,
            basis,
            dense: None,
        };
        let program = path.program(grasp, settings);
        path.dense = DenseProgram::new(&program.p, &program.a, &program.cones);
        Ok(path)
    }

    /// The same grasp under another load: only the force scale and the
    /// constant term of the map change.
    pub(crate) fn reload(&mut self, grasp: &Grasp, external: &Wrench) {
        self.scaling = Scaling::of(grasp, external);
        self.t0 = load_term(&self.basis, &self.scaling, external);
    }

    /// The load-dependent data: `b` (the cone rows' constants and the
    /// bounds) and `q` (which carries `t0` for the quadratic objective).
    pub(crate) fn load_vectors(
        &self,
        grasp: &Grasp,
        settings: &Settings,
    ) -> (Vec<Real>, Vec<Real>) {
        let f = self.scaling.force;
        let nv = self.n_vars + usize::from(self.z_col.is_some());
        let mut b = Vec::with_capacity(16);
        for i in 0..3 {
            b.push(0.0);
            for e in [self.frames[i].0, self.frames[i].1] {
                b.push(e.dot(&self.t0[i]) / self.mu[i]);
            }
            if self.b_col[i].is_some() {
                b.push(0.0);
            }
        }
        for c in grasp.contacts() {
            if c.min_normal_force > 0.0 {
                b.push(-c.min_normal_force / f);
            }
            if let Some(hi) = c.max_normal_force {
                b.push((hi / f).min(BOUND_CAP));
            }
            if self.z_col.is_some() {
                b.push(0.0);
            }
        }
        let mut q = vec![0.0; nv];
        match settings.objective {
            Objective::MinNormalSum => q[..3].fill(1.0),
            Objective::MinMaxNormal => {
                if let Some(z) = self.z_col {
                    q[z] = 1.0;
                }
            }
            Objective::MinForceNorm => {
                for (j, qj) in q.iter_mut().enumerate().take(self.n_vars) {
                    *qj = 2.0
                        * (0..3)
                            .map(|i| self.cols[j][i].dot(&self.t0[i]))
                            .sum::<Real>();
                }
            }
        }
        (b, q)
    }

    /// The cone program: rows are the three contacts' cones (in contact
    /// order), then one nonnegative cone of bound and min-max rows.
    pub(crate) fn program(&self, grasp: &Grasp, settings: &Settings) -> ConeProgram {
        let nv = self.n_vars + usize::from(self.z_col.is_some());
        // Sparse rows (few and short), then CSC with a pattern that depends
        // only on the structure; b and q come from `load_vectors`.
        let mut rows: Vec<Vec<(usize, Real)>> = Vec::with_capacity(16);
        let mut cones = Vec::with_capacity(4);
        for i in 0..3 {
            rows.push(vec![(i, -1.0)]);
            for e in [self.frames[i].0, self.frames[i].1] {
                let inv = 1.0 / self.mu[i];
                rows.push(
                    (0..self.n_vars)
                        .map(|j| (j, -inv * e.dot(&self.cols[j][i])))
                        .collect(),
                );
            }
            if let Some(b) = self.b_col[i] {
                rows.push(vec![(b, -1.0)]);
            }
            cones.push(SupportedConeT::SecondOrderConeT(self.kinds[i].cone_dim()));
        }
        let first_nonneg = rows.len();
        for (i, c) in grasp.contacts().iter().enumerate() {
            if c.min_normal_force > 0.0 {
                rows.push(vec![(i, -1.0)]);
            }
            if c.max_normal_force.is_some() {
                rows.push(vec![(i, 1.0)]);
            }
            if let Some(z) = self.z_col {
                rows.push(vec![(i, 1.0), (z, -1.0)]);
            }
        }
        if rows.len() > first_nonneg {
            cones.push(SupportedConeT::NonnegativeConeT(rows.len() - first_nonneg));
        }
        let a = csc_from_rows(rows.len(), nv, rows.iter().map(|e| e.as_slice()));
        let (b, q) = self.load_vectors(grasp, settings);
        let p = match settings.objective {
            Objective::MinForceNorm => {
                // Σ n_i² + ‖t0_i + T_i x‖²: P = 2 (D + Σ T_iᵀ T_i), q = 2 Σ T_iᵀ t0_i.
                let m = self.n_vars;
                let mut dense = vec![vec![0.0; m]; m];
                for (j, row) in dense.iter_mut().enumerate() {
                    for (k, v) in row.iter_mut().enumerate() {
                        let tt: Real = (0..3).map(|i| self.cols[j][i].dot(&self.cols[k][i])).sum();
                        *v = 2.0 * (tt + if j == k && j < 3 { 1.0 } else { 0.0 });
                    }
                }
                upper_triangle(&dense, nv)
            }
            _ => CscMatrix::zeros((nv, nv)),
        };
        let mut q_linear = vec![0.0; nv];
        q_linear[..3].fill(1.0);
        ConeProgram {
            form: solve::Form::Screw,
            p,
            q,
            q_linear: Some(q_linear),
            a,
            b,
            cones,
        }
    }

    /// Each contact's scaled local variables `(n, a1, a2, b)` for a solution
    /// `x`: the tangential force from the §5 map, in the tangent basis.
    fn locals(&self, x: &[Real]) -> Vec<Local> {
        let at = |k: usize| x.get(k).copied().unwrap_or(Real::NAN);
        (0..3)
            .map(|i| {
                let t = (0..self.n_vars).fold(self.t0[i], |t, j| t + self.cols[j][i] * at(j));
                let (e1, e2) = self.frames[i];
                Local::new(
                    at(i),
                    e1.dot(&t) / self.mu[i],
                    e2.dot(&t) / self.mu[i],
                    self.b_col[i].map_or(0.0, at),
                )
            })
            .collect()
    }

    /// The equilibrium multipliers `λ` (scaled) from the certificate `z` of
    /// the cone rows: their tangential and torsion parts are `G_tᵀ λ`, with
    /// `G_t` the scaled grasp-matrix columns of `a1, a2, b` (the normal
    /// parts also carry the bound rows' multipliers, so they are not used).
    fn multipliers(&self, z: &[Real]) -> Option<Vec<Real>> {
        let mut gt: Vec<[Real; 6]> = Vec::new();
        let mut rhs = Vec::new();
        let mut row = 0;
        for i in 0..3 {
            row += 1; // the normal row
            for e in [self.frames[i].0, self.frames[i].1] {
                let m = self.r[i].cross(&e);
                gt.push([e.x, e.y, e.z, m.x, m.y, m.z].map(|v| v * self.mu[i]));
                rhs.push(*z.get(row)?);
                row += 1;
            }
            if self.b_col[i].is_some() {
                let nu = self.frames[i].0.cross(&self.frames[i].1);
                gt.push([0.0, 0.0, 0.0, nu.x, nu.y, nu.z].map(|v| v * self.g[i]));
                rhs.push(*z.get(row)?);
                row += 1;
            }
        }
        let a = DMatrix::from_fn(gt.len(), 6, |r, c| gt[r][c]);
        let lambda = a
            .svd(true, true)
            .solve(&DVector::from_vec(rhs), 1e-14)
            .ok()?;
        Some(lambda.iter().copied().collect())
    }

    pub(crate) fn judge(
        &self,
        grasp: &Grasp,
        external: &Wrench,
        settings: &Settings,
        outcome: &Outcome,
    ) -> Verdict {
        match outcome {
            Outcome::Solved { x, .. } => {
                verify::finish(grasp, external, settings, &self.scaling, self.locals(x))
            }
            Outcome::Infeasible { z, .. } => verify::verdict_for_twist(
                grasp,
                external,
                settings.friction_margin,
                self.multipliers(z)
                    .and_then(|l| twist_from_multipliers(&self.scaling, &l)),
            ),
            Outcome::Unbounded { .. } => Verdict::Trouble(SolverTrouble::UnboundedObjective),
            Outcome::Trouble(t) => Verdict::Trouble(*t),
        }
    }

    /// Whether the dense interior-point method applies to this program.
    pub(crate) fn has_dense(&self) -> bool {
        self.dense.is_some()
    }

    /// The dense interior-point method on this program (see
    /// [`super::dense_ipm`]), from `warm` if given: `Ok` with a verified
    /// optimum (and the method's solution, a warm start for the next
    /// control cycle), else `Err` with the iterations it spent, and
    /// clarabel takes over.
    pub(crate) fn solve_dense(
        &self,
        grasp: &Grasp,
        external: &Wrench,
        settings: &Settings,
        warm: Option<&DenseSolution>,
    ) -> Result<(Run, DenseSolution), u32> {
        let Some(dense) = &self.dense else {
            return Err(0);
        };
        let (b, q) = self.load_vectors(grasp, settings);
        // The quadratic objective's constant term, Σ ‖t0_i‖² (the squared
        // tangential forces at zero normal force).
        let offset = match settings.objective {
            Objective::MinForceNorm => self.t0.iter().map(|t| t.norm_squared()).sum(),
            _ => 0.0,
        };
        let found = dense.solve(&b, &q, offset, warm)?;
        let outcome = Outcome::Solved {
            x: found.x.clone(),
            z: found.z.clone(),
            almost: false,
        };
        match self.judge(grasp, external, settings, &outcome) {
            verdict @ Verdict::Optimal { .. } => Ok((
                Run {
                    verdict,
                    iterations: found.iterations,
                    attempts: 1,
                },
                found,
            )),
            _ => Err(found.iterations),
        }
    }

    /// Solves (the dense method, then clarabel's fast and robust settings
    /// if needed) and judges. With `strict`, only clean answers are taken
    /// (no last, relaxed rung): where the screw path would need one, the
    /// general path is the better place to go.
    pub(crate) fn solve(
        &self,
        grasp: &Grasp,
        external: &Wrench,
        settings: &Settings,
        strict: bool,
    ) -> Allocation {
        let spent = match self.solve_dense(grasp, external, settings, None) {
            Ok((run, _)) => return run.into_allocation(settings.objective, Path::Screw),
            Err(spent) => spent,
        };
        let program = self.program(grasp, settings);
        let ladder = if strict {
            solve::Ladder::Strict
        } else {
            solve::Ladder::Full
        };
        let mut run = solve::run_ladder_with(&program, settings.max_iterations, ladder, |o| {
            self.judge(grasp, external, settings, o)
        });
        run.iterations = run.iterations.saturating_add(spent);
        run.attempts = run.attempts.saturating_add(u32::from(self.dense.is_some()));
        run.into_allocation(settings.objective, Path::Screw)
    }
}

/// The constant term `t0` of the §5 map: the tangential forces that make up
/// the scaled load when every normal force and torsion is zero.
fn load_term(basis: &FrictionBasis, scaling: &Scaling, external: &Wrench) -> [Vector3; 3] {
    let (fs, ts) = scaling.scaled_wrench(external);
    basis.friction_forces(&Screw::new(-fs, -ts))
}

/// A CSC matrix from sparse rows (each row's entries by column). Every
/// listed entry is kept, zero or not, so the pattern follows the structure.
pub(crate) fn csc_from_rows<'a>(
    m: usize,
    n: usize,
    rows: impl Iterator<Item = &'a [(usize, Real)]> + Clone,
) -> CscMatrix<Real> {
    let mut per_col: Vec<Vec<(usize, Real)>> = vec![Vec::new(); n];
    for (r, entries) in rows.enumerate() {
        for &(c, v) in entries {
            if let Some(col) = per_col.get_mut(c) {
                col.push((r, v));
            }
        }
    }
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for col in &per_col {
        colptr.push(rowval.len());
        for &(r, v) in col {
            rowval.push(r);
            nzval.push(v);
        }
    }
    colptr.push(rowval.len());
    CscMatrix::new(m, n, colptr, rowval, nzval)
}

/// The upper triangle of a dense symmetric `k × k` block as an `n × n`
/// CSC matrix (`n ≥ k`, the rest zero).
fn upper_triangle(dense: &[Vec<Real>], n: usize) -> CscMatrix<Real> {
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for c in 0..n {
        colptr.push(rowval.len());
        if c < dense.len() {
            for (r, row) in dense.iter().enumerate().take(c + 1) {
                rowval.push(r);
                nzval.push(row[c]);
            }
        }
    }
    colptr.push(rowval.len());
    CscMatrix::new(n, n, colptr, rowval, nzval)
}

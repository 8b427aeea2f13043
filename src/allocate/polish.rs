//! Polishing an interior-point answer to machine precision.
//!
//! clarabel stops when its residuals are below its tolerances, relative to
//! norms of the whole problem: an answer can be off equilibrium, or outside
//! a cone, by up to about 1e-9 of the load. That is accurate, but not the
//! 1e-9 everywhere that we promise. So every answer, from either path, is
//! polished in the scaled local variables `(n, a1, a2, b)` of the general
//! formulation before it is checked:
//!
//! 1. project each contact onto its cone and bounds (moves of the size of
//!    the solver's residual);
//! 2. correct the equilibrium residual `r` by the least-norm step
//!    `δ_i = P_i G_iᵀ λ`, `(Σ G_i P_i G_iᵀ) λ = −r`, where `P_i` projects
//!    onto the directions contact `i` may move without leaving its cone to
//!    first order: all of them for a contact well inside, the cone's tangent
//!    plane for one on its boundary, none at the apex, and `δn = 0` at an
//!    active bound;
//! 3. repeat once (the step's second-order effect on the active cones is
//!    projected away).
//!
//! The moves are of the order of the solver's residual, so the objective
//! changes by as little; equilibrium then holds to rounding error, and the
//! cones exactly.

use nalgebra::{Matrix6, SMatrix, SVector};

use super::model::{Kind, Scaling};
use super::types::Settings;
use crate::grasp::Grasp;
use crate::math::{Real, Vector3};

type V4 = SVector<Real, 4>;
type M4 = SMatrix<Real, 4, 4>;
type M64 = SMatrix<Real, 6, 4>;

/// One contact in the scaled local frame.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Frame {
    pub kind: Kind,
    pub nu: Vector3,
    pub e1: Vector3,
    pub e2: Vector3,
    /// Scaled position (centroid origin, unit spread).
    pub r: Vector3,
    /// `μ' = (1 − s) μ`.
    pub mu: Real,
    /// `γ' / L`.
    pub g: Real,
    /// Scaled bounds.
    pub lo: Real,
    pub hi: Option<Real>,
}

impl Frame {
    pub(crate) fn all(grasp: &Grasp, settings: &Settings, scaling: &Scaling) -> Vec<Frame> {
        let keep = 1.0 - settings.friction_margin;
        grasp
            .contacts()
            .iter()
            .map(|c| {
                let (e1, e2) = c.tangent_basis();
                Frame {
                    kind: Kind::of(&c.model, settings.friction_margin),
                    nu: c.normal.into_inner(),
                    e1,
                    e2,
                    r: scaling.position(&c.position),
                    mu: keep * c.model.friction(),
                    g: keep * c.model.torsional_friction() / scaling.length,
                    lo: c.min_normal_force / scaling.force,
                    hi: c.max_normal_force.map(|h| h / scaling.force),
                }
            })
            .collect()
    }

    /// The 6 × 4 block of the scaled grasp matrix for `(n, a1, a2, b)`
    /// (columns the model does not have are zero).
    pub(crate) fn block(&self) -> M64 {
        let mut g = M64::zeros();
        let put = |g: &mut M64, k: usize, f: Vector3, m: Vector3| {
            for i in 0..3 {
                g[(i, k)] = f[i];
                g[(3 + i, k)] = m[i];
            }
        };
        put(&mut g, 0, self.nu, self.r.cross(&self.nu));
        if self.kind.has_friction() {
            put(
                &mut g,
                1,
                self.e1 * self.mu,
                self.r.cross(&self.e1) * self.mu,
            );
            put(
                &mut g,
                2,
                self.e2 * self.mu,
                self.r.cross(&self.e2) * self.mu,
            );
        }
        if self.kind.has_torsion() {
            put(&mut g, 3, Vector3::zeros(), self.nu * self.g);
        }
        g
    }

    /// The mask of the variables the model has.
    fn mask(&self) -> V4 {
        V4::new(
            1.0,
            Real::from(u8::from(self.kind.has_friction())),
            Real::from(u8::from(self.kind.has_friction())),
            Real::from(u8::from(self.kind.has_torsion())),
        )
    }
}

/// A contact's scaled local variables: `n`, `t = μ' (a1 e1 + a2 e2)`, `τ = γ' b`.
pub(crate) type Local = V4;

/// The SI forces `(n, t, τ)` of scaled local variables.
pub(crate) fn to_si(
    frames: &[Frame],
    scaling: &Scaling,
    x: &[Local],
) -> Vec<(Real, Vector3, Real)> {
    let f = scaling.force;
    frames
        .iter()
        .zip(x)
        .map(|(fr, v)| {
            let t = (fr.e1 * v[1] + fr.e2 * v[2]) * (fr.mu * f);
            (v[0] * f, t, v[3] * fr.g * scaling.length * f)
        })
        .collect()
}

/// Onto the cone and the bounds.
fn project(fr: &Frame, v: &mut Local) {
    *v = v.component_mul(&fr.mask());
    if let Some(hi) = fr.hi {
        v[0] = v[0].min(hi);
    }
    v[0] = v[0].max(fr.lo).max(0.0);
    let d = (v[1] * v[1] + v[2] * v[2] + v[3] * v[3]).sqrt();
    if d > v[0] {
        let k = if d > 0.0 { v[0] / d } else { 0.0 };
        for i in 1..4 {
            v[i] *= k;
        }
    }
}

/// The projector onto the directions `v` may move in (see the module docs).
fn mobility(fr: &Frame, v: &Local, eta: Real) -> M4 {
    let mask = M4::from_diagonal(&fr.mask());
    let n = v[0];
    let d = (v[1] * v[1] + v[2] * v[2] + v[3] * v[3]).sqrt();
    let apex = n < eta;
    let on_cone = fr.kind != Kind::NormalOnly && n - d < eta;
    let on_bound = n - fr.lo < eta || fr.hi.is_some_and(|hi| hi - n < eta);
    if apex {
        return M4::zeros();
    }
    // Constraint normals to stay orthogonal to, made orthonormal.
    let mut normals: Vec<V4> = Vec::with_capacity(2);
    if on_bound {
        normals.push(V4::new(1.0, 0.0, 0.0, 0.0));
    }
    if on_cone && d > 0.0 {
        let mut c = V4::new(-1.0, v[1] / d, v[2] / d, v[3] / d);
        for q in &normals {
            c -= q * q.dot(&c);
        }
        let len = c.norm();
        if len > 1e-12 {
            normals.push(c / len);
        }
    }
    let mut p = mask;
    for q in &normals {
        p -= mask * q * q.transpose() * mask;
    }
    p
}

/// Polishes `x` in place (see the module docs); `w` is the scaled load
/// `(force, torque about the centroid over L)`.
pub(crate) fn polish(frames: &[Frame], w: (Vector3, Vector3), x: &mut [Local]) {
    let blocks: Vec<M64> = frames.iter().map(Frame::block).collect();
    for _round in 0..2 {
        for (fr, v) in frames.iter().zip(x.iter_mut()) {
            project(fr, v);
        }
        let mut r = SVector::<Real, 6>::new(w.0.x, w.0.y, w.0.z, w.1.x, w.1.y, w.1.z);
        let mut scale: Real = 1.0;
        for (g, v) in blocks.iter().zip(x.iter()) {
            r += g * v;
            scale = scale.max(v[0]);
        }
        if r.amax() <= 1e-15 * scale {
            return;
        }
        let eta = 1e-7 * scale;
        let projectors: Vec<M4> = frames
            .iter()
            .zip(x.iter())
            .map(|(fr, v)| mobility(fr, v, eta))
            .collect();
        let mut m = Matrix6::<Real>::zeros();
        for (g, p) in blocks.iter().zip(&projectors) {
            m += g * p * g.transpose();
        }
        // A touch of regularisation keeps a rank-deficient system solvable;
        // the step then reduces the residual as far as the mobile contacts can.
        let reg = 1e-14 * m.trace().max(1e-300);
        m += Matrix6::identity() * reg;
        let Some(chol) = m.cholesky() else {
            return;
        };
        let lambda = chol.solve(&-r);
        for ((g, p), v) in blocks.iter().zip(&projectors).zip(x.iter_mut()) {
            *v += p * (g.transpose() * lambda);
        }
    }
    for (fr, v) in frames.iter().zip(x.iter_mut()) {
        project(fr, v);
    }
}

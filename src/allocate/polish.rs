//! Polishing an interior-point answer to machine precision.
//!
//! An interior-point method stops when its residuals are below its
//! tolerances, relative to norms of the whole problem: an answer can be
//! off equilibrium, or outside a cone, by up to about 1e-9 of the load.
//! That is accurate, but not the 1e-9 everywhere that we promise. So every
//! answer, from any formulation and engine, is polished in the scaled local
//! variables `(n, a1, a2, b)` of [`crate::scaled`] before it is checked:
//!
//! 1. set to exactly zero what is zero to within `snap` of the force scale
//!    (a normal force, a tangential force, a torsion: an idle finger then
//!    reads 0, not 1e-17) and keep it there; project each contact onto its
//!    cone and bounds (moves of the size of the solver's residual);
//! 2. correct the equilibrium residual `r` by the least-norm step
//!    `δ_i = P_i G_iᵀ λ`, `(Σ G_i P_i G_iᵀ) λ = −r`, where `P_i` projects
//!    onto the directions contact `i` may move without leaving its cone to
//!    first order: all of them for a contact well inside, the cone's tangent
//!    plane for one on its boundary, none at the apex, and `δn = 0` at an
//!    active bound;
//! 3. repeat once (the step's second-order effect on the active cones is
//!    projected away).
//!
//! An agent's limit rows ([`crate::scaled::AgentRow`]) within the same
//! threshold of their bound join the equilibrium rows in step 2: the step
//! leaves them where they are (or brings one beyond its bound back onto
//! it), so the correction does not push a force past a joint limit.
//!
//! The moves are of the order of the solver's residual, so the objective
//! changes by as little; equilibrium then holds to rounding error, and the
//! cones exactly.

use nalgebra::{DMatrix, DVector, Matrix6, SMatrix, SVector};

use crate::math::Real;
use crate::scaled::{AgentRow, Kind, Local, ScaledContact};

type M4 = SMatrix<Real, 4, 4>;

/// A contact within this fraction of the largest normal force of its
/// cone's boundary (or of a bound, or of the apex) counts as on it: its
/// correction stays in the boundary's tangent plane. The refinement
/// ([`super::refine`]) takes the same active set.
pub(crate) const ACTIVE: Real = 1e-7;

/// Onto the cone and the bounds, with the coordinates outside `mask` zero.
fn project(c: &ScaledContact, mask: &Local, v: &mut Local) {
    *v = v.component_mul(mask);
    if let Some(hi) = c.hi {
        v[0] = v[0].min(hi);
    }
    v[0] = v[0].max(c.lo).max(0.0);
    let d = (v[1] * v[1] + v[2] * v[2] + v[3] * v[3]).sqrt();
    if d > v[0] {
        let k = if d > 0.0 { v[0] / d } else { 0.0 };
        for i in 1..4 {
            v[i] *= k;
        }
    }
}

/// An engine's answer kept as it came, made to read cleanly at each
/// contact: a normal force at or below zero (an idle finger's -2e-13 N)
/// becomes no force at all, and friction beyond its cone (by rounding, but
/// many times the contact's own tiny normal force) is scaled onto it. The
/// bounds are left alone (the check judges them against the force scale),
/// and so is the equilibrium: the moves are below the engine's residual.
pub(crate) fn settle(contacts: &[ScaledContact], x: &mut [Local]) {
    for (c, v) in contacts.iter().zip(x.iter_mut()) {
        if v[0] <= 0.0 && c.lo == 0.0 {
            *v = Local::zeros();
            continue;
        }
        let d = (v[1] * v[1] + v[2] * v[2] + v[3] * v[3]).sqrt();
        if d > v[0] {
            let k = if d > 0.0 { v[0].max(0.0) / d } else { 0.0 };
            for i in 1..4 {
                v[i] *= k;
            }
        }
    }
}

/// The projector onto the directions `v` may move in (see the module
/// docs), within the coordinates of `mask`.
fn mobility(c: &ScaledContact, mask: &Local, v: &Local, eta: Real) -> M4 {
    let mask = M4::from_diagonal(mask);
    let n = v[0];
    let d = (v[1] * v[1] + v[2] * v[2] + v[3] * v[3]).sqrt();
    let apex = n < eta;
    let on_cone = c.kind != Kind::NormalOnly && n - d < eta;
    let on_bound = n - c.lo < eta || c.hi.is_some_and(|hi| hi - n < eta);
    if apex {
        return M4::zeros();
    }
    // Constraint normals to stay orthogonal to, made orthonormal: at most
    // two (in an array: this runs for every contact, twice per answer).
    let mut normals = [Local::zeros(); 2];
    let mut count = 0;
    if on_bound {
        normals[0] = Local::new(1.0, 0.0, 0.0, 0.0);
        count = 1;
    }
    if on_cone && d > 0.0 {
        let mut q = Local::new(-1.0, v[1] / d, v[2] / d, v[3] / d);
        for p in &normals[..count] {
            q -= p * p.dot(&q);
        }
        let len = q.norm();
        if len > 1e-12 {
            normals[count] = q / len;
            count += 1;
        }
    }
    let mut p = mask;
    for q in &normals[..count] {
        p -= mask * q * q.transpose() * mask;
    }
    p
}

/// The agent rows within [`ACTIVE`] of their bound (or beyond it), each as
/// its per-contact coefficients on the local variables and how far it is
/// from its bound (`bound − value`).
fn active_rows(
    contacts: &[ScaledContact],
    rows: &[AgentRow],
    x: &[Local],
    eta: Real,
) -> Vec<(Vec<(usize, Local)>, Real)> {
    rows.iter()
        .filter_map(|row| {
            let coefs: Vec<(usize, Local)> = row
                .terms
                .iter()
                .map(|(i, d)| (*i, contacts[*i].force_coefficients(d)))
                .collect();
            let value: Real = coefs.iter().map(|(i, c)| c.dot(&x[*i])).sum();
            (value > row.bound - eta).then_some((coefs, row.bound - value))
        })
        .collect()
}

/// The correction step with active agent rows: the least-norm `δ_i = P_i
/// A_iᵀ λ` with `A_i` contact `i`'s grasp-matrix block stacked over its
/// coefficients in the active rows, that removes the equilibrium residual
/// `r`, leaves every active row where it is, and brings one beyond its
/// bound back onto it.
fn correct_with_rows(
    blocks: &[crate::scaled::Columns],
    projectors: &[M4],
    active: &[(Vec<(usize, Local)>, Real)],
    r: &SVector<Real, 6>,
    x: &mut [Local],
) {
    let k = 6 + active.len();
    let stacked: Vec<DMatrix<Real>> = (0..blocks.len())
        .map(|i| {
            let mut a = DMatrix::<Real>::zeros(k, 4);
            a.view_mut((0, 0), (6, 4)).copy_from(&blocks[i]);
            for (row, (coefs, _)) in active.iter().enumerate() {
                for (j, c) in coefs {
                    if *j == i {
                        a.row_mut(6 + row).copy_from(&c.transpose());
                    }
                }
            }
            a
        })
        .collect();
    let mut m = DMatrix::<Real>::zeros(k, k);
    for (a, p) in stacked.iter().zip(projectors) {
        m += a * p * a.transpose();
    }
    let reg = 1e-14 * m.trace().max(1e-300);
    for d in 0..k {
        m[(d, d)] += reg;
    }
    let mut target = DVector::<Real>::zeros(k);
    for d in 0..6 {
        target[d] = -r[d];
    }
    // An active row stays where it is (pushing it onto its bound would move
    // the forces by as much as the solver's distance from the bound, and
    // the objective with them); one beyond its bound is brought back.
    for (row, (_, gap)) in active.iter().enumerate() {
        target[6 + row] = gap.min(0.0);
    }
    let Some(chol) = m.cholesky() else {
        return;
    };
    let lambda = chol.solve(&target);
    for ((a, p), v) in stacked.iter().zip(projectors).zip(x.iter_mut()) {
        let step = p * (a.transpose() * &lambda);
        *v += Local::from_column_slice(step.as_slice());
    }
}

/// Polishes `x` in place (see the module docs); `w` is the scaled load
/// ([`crate::scaled::Scaling::wrench`]). What is below `snap` (relative to
/// the force scale, 1 in scaled units, or the largest normal force if
/// larger) is set to zero first and kept there; `snap = 0` sets nothing.
/// The agents' `rows` that are active (within [`ACTIVE`] of their bound)
/// are held by the correction step; the others are left alone (the step
/// is far too small to reach them).
pub(crate) fn polish(
    contacts: &[ScaledContact],
    rows: &[AgentRow],
    w: &SVector<Real, 6>,
    x: &mut [Local],
    snap: Real,
) {
    let blocks: Vec<_> = contacts.iter().map(ScaledContact::columns).collect();
    let top = x.iter().map(|v| v[0]).fold(1.0, Real::max);
    let zero = snap * top;
    let masks: Vec<Local> = contacts
        .iter()
        .zip(x.iter())
        .map(|(c, v)| {
            let mut mask = c.kind.mask();
            if v[0].abs() <= zero && c.lo == 0.0 {
                mask = Local::zeros();
            }
            if v[1].hypot(v[2]) * c.mu <= zero {
                mask[1] = 0.0;
                mask[2] = 0.0;
            }
            if (v[3] * c.g).abs() <= zero {
                mask[3] = 0.0;
            }
            mask
        })
        .collect();
    for _round in 0..2 {
        for ((c, m), v) in contacts.iter().zip(&masks).zip(x.iter_mut()) {
            project(c, m, v);
        }
        let mut r = *w;
        let mut scale: Real = 1.0;
        for (g, v) in blocks.iter().zip(x.iter()) {
            r += g * v;
            scale = scale.max(v[0]);
        }
        let eta = ACTIVE * scale;
        let active = active_rows(contacts, rows, x, eta);
        let rows_off = active.iter().map(|(_, gap)| gap.abs()).fold(0.0, Real::max);
        if r.amax().max(rows_off) <= 1e-15 * scale {
            return;
        }
        let projectors: Vec<M4> = contacts
            .iter()
            .zip(&masks)
            .zip(x.iter())
            .map(|((c, m), v)| mobility(c, m, v, eta))
            .collect();
        if !active.is_empty() {
            correct_with_rows(&blocks, &projectors, &active, &r, x);
            continue;
        }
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
    for ((c, m), v) in contacts.iter().zip(&masks).zip(x.iter_mut()) {
        project(c, m, v);
    }
}

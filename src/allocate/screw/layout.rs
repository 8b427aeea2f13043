//! The screw path's geometry: the §5 map from normal forces (and torsions)
//! to the tangential forces that restore equilibrium.
//!
//! With the bi-orthogonal basis of [`FrictionBasis`], the tangential forces
//! for normal forces `n` and torsions `τ` are unique and affine (eq. 12–13):
//!
//! ```text
//! W_T(n, τ) = W − Σ n_j N_j − Σ τ_j Ω N_j,     t_i = x_i u_i + y_i e_i,
//! ```
//!
//! so the cone program keeps only `n` (and `b = τ/γ'` for soft fingers) as
//! variables. The basis is built in the scaled frame (centroid origin, unit
//! spread), where it is best conditioned; the map's columns depend on the
//! geometry alone, its constant term on the load.

use crate::allocate::solution::Fallback;
use crate::closed_form::FrictionBasis;
use crate::grasp::Grasp;
use crate::math::{Real, Vector3};
use crate::scaled::{Kind, Scaling};
use crate::screw::Screw;
use crate::spatial::Wrench;

/// The §5 basis must be at least this far from singular
/// ([`FrictionBasis::conditioning`]) for the screw path to be used. The
/// map's coefficients grow like its inverse; at 1e-3 the tangential forces
/// still carry errors near 1e-13 of the load, and both paths' optima agree
/// to 1e-7 (`tests/allocator.rs`; 2e-6 for `min_force_norm`, as clarabel
/// pins it); below it the general path is as fast and better conditioned.
pub const SCREW_MIN_CONDITIONING: Real = 1e-3;

/// A soft finger's `γ'` may reach at most this multiple of the contacts'
/// spread for the screw path to be used. Beyond it the torsion columns of
/// the map (`γ' / spread` per unit of torsion) dominate: with `γ'` 1 to 1e4
/// times the spread and loads whose torque asks for torsion, both engines'
/// answers came 5e-7 to 1e-5 above the general path's (an independent
/// reviewer's sweep); up to it the two paths agree to 1e-7 (tested). Soft
/// fingertips have `γ` of millimetres on grasps of centimetres.
pub const MAX_TORSION_REACH: Real = 1.0;

/// The screw path's load-independent data for one grasp and margin.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct ScrewLayout {
    pub kinds: [Kind; 3],
    /// Variable columns: `n_0..n_2`, then `b_i` of the soft contacts.
    pub b_col: [Option<usize>; 3],
    /// The number of those variables (3 to 6).
    pub n_vars: usize,
    /// The §5 basis in the scaled frame.
    pub basis: FrictionBasis,
    /// Tangential forces (scaled) per unit of each variable:
    /// `t_i = t0_i + Σ_j cols[j][i] x_j`.
    pub cols: Vec<[Vector3; 3]>,
    /// The frame the basis is built in (its centre and length; its force
    /// scale plays no part). A load's own scaling may have another length
    /// (a soft finger's `γ` beyond the spread makes the length depend on
    /// the load), so the load term is taken in this frame, not the load's.
    pub frame: Scaling,
}

impl ScrewLayout {
    /// The layout for `grasp` with friction limits under `friction_margin`,
    /// or why the screw path does not apply. Its frame is the contacts'
    /// own: their centroid, and their spread as the unit of length (a
    /// problem's length scale grows with a soft finger's `γ`, which left
    /// the contacts 1e-3 apart in the basis's frame and its optima 1e-5
    /// above the general path's).
    pub(crate) fn new(grasp: &Grasp, friction_margin: Real) -> Result<ScrewLayout, Fallback> {
        let &[c0, c1, c2] = grasp.contacts() else {
            return Err(Fallback::ContactCount { count: grasp.len() });
        };
        let contacts = [c0, c1, c2];
        let spread = grasp.spread();
        for (i, c) in contacts.iter().enumerate() {
            let reach = c.model.limits(friction_margin).1 / spread;
            if reach > MAX_TORSION_REACH {
                return Err(Fallback::TorsionBeyondSpread { contact: i, reach });
            }
        }
        let scaling = &Scaling {
            center: grasp.centroid(),
            length: if spread > 0.0 { spread } else { 1.0 },
            force: 1.0,
        };
        let kinds = contacts.map(|c| Kind::of(&c.model, friction_margin));
        if let Some(i) = kinds.iter().position(|k| !k.has_friction()) {
            return Err(Fallback::NoFrictionAtContact { contact: i });
        }
        let r = contacts.map(|c| scaling.position(&c.position));
        let basis =
            FrictionBasis::new(r, contacts.map(|c| c.normal)).map_err(Fallback::SingularBasis)?;
        if basis.conditioning < SCREW_MIN_CONDITIONING {
            return Err(Fallback::IllConditioned {
                conditioning: basis.conditioning,
            });
        }
        let mut b_col = [None; 3];
        let mut n_vars = 3;
        for i in 0..3 {
            if kinds[i].has_torsion() {
                b_col[i] = Some(n_vars);
                n_vars += 1;
            }
        }
        // The map, column by column: W_T = W − Σ n_j N_j − Σ g_j b_j Ω N_j.
        let mut cols = Vec::with_capacity(n_vars);
        for j in 0..3 {
            let nu = contacts[j].normal.into_inner();
            cols.push(basis.friction_forces(&-Screw::force_at(nu, r[j])));
        }
        for j in 0..3 {
            if b_col[j].is_some() {
                let nu = contacts[j].normal.into_inner();
                let (_, gamma) = contacts[j].model.limits(friction_margin);
                let g = gamma / scaling.length;
                cols.push(basis.friction_forces(&-Screw::couple(nu * g)));
            }
        }
        Ok(ScrewLayout {
            kinds,
            b_col,
            n_vars,
            basis,
            cols,
            frame: *scaling,
        })
    }

    /// The constant term `t0` of the map: the tangential forces (over the
    /// force scale `force`, N) that make up the load when every normal force
    /// and torsion is zero. The load is expressed in the layout's own
    /// [`ScrewLayout::frame`]: the tangential forces do not depend on the
    /// length scale, but the map's columns and the load must share one.
    pub(crate) fn load_term(&self, force: Real, external: &Wrench) -> [Vector3; 3] {
        let w = self.frame.with_force(force).wrench(external);
        let (f, t) = (
            Vector3::new(w[0], w[1], w[2]),
            Vector3::new(w[3], w[4], w[5]),
        );
        self.basis.friction_forces(&Screw::new(-f, -t))
    }
}

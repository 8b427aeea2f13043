//! §5 of the seed paper: the friction forces at three contacts through a
//! bi-orthogonal screw basis.
//!
//! Contacts `p1, p2, p3` with inward unit normals `ν_i` and tangent planes
//! `Π_i`; `(i, j, k)` runs over the cyclic orders (1,2,3), (2,3,1), (3,1,2).
//!
//! - `p`: the common point of the three tangent planes (`ν_i · p = ν_i · p_i`).
//! - `ξ_i`: the unit line through `p` and `p_i`, direction `u_i = (p_i − p)/|p_i − p|`.
//! - `Σ_i`: the unit line through `p_j` and `p_k` (the side opposite `p_i`).
//! - `η_i = [ΩN_i | Σ_k] Σ_j − [ΩN_i | Σ_j] Σ_k`, with `N_i` the normal line
//!   at `p_i` and `[ΩN_i | Σ] = ν_i · (direction of Σ)`: a pure force through
//!   `p_i`, tangent to `Π_i`, in the plane of the contacts.
//! - `S_i`: the unit line where `Π_j` and `Π_k` meet (through `p`).
//!
//! The Klein forms between `{ξ1, ξ2, ξ3, η1, η2, η3}` and `{Σ1, Σ2, Σ3, S1,
//! S2, S3}` form a diagonal matrix ([`FrictionBasis::klein_matrix`]), so a
//! net wrench `W_T = Σ x_i ξ_i + y_i η_i` (eq. 13) has the intensities
//!
//! ```text
//! x_i = [W_T | Σ_i] / [ξ_i | Σ_i],   y_i = [W_T | S_i] / [η_i | S_i],
//! ```
//!
//! and the friction force at contact `i` is `x_i u_i + y_i e_i`, `e_i` the
//! resultant of `η_i`. With `W_T = W − Σ n_i N_i` (eq. 12) this gives, for
//! any normal forces, the unique tangential forces that restore equilibrium.

use crate::math::{Matrix6, Real, UnitVector3, Vector3};
use crate::screw::Screw;

/// The relative tolerance below which a configuration counts as singular.
///
/// Each test compares a dimensionless measure with it: the sine between
/// vectors that must not be parallel, a distance divided by the largest
/// side `L` of the contact triangle, an area divided by `L²`, and
/// `ν1 · (ν2 × ν3)` for unit normals. Intensities grow like the inverse of
/// these measures; below 1e-9 they would be dominated by rounding error.
pub const SINGULAR_RTOL: Real = 1e-9;

/// Why the §5 basis does not exist: its singular configurations (the
/// crate root's reading of §5 lists them).
///
/// `contact` indices are 0-based, in the order the contacts were given.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum FrictionBasisError {
    /// The three contacts are collinear (or two coincide): there is no
    /// contact plane, and the sides `Σ_i` do not span it.
    #[error("the three contact points are collinear: there is no contact plane")]
    CollinearContacts,
    /// The three normals are coplanar (linearly dependent): the tangent
    /// planes have no single common point `p`. The planar tripod is the
    /// common case.
    #[error("the three normals are coplanar: the tangent planes have no common point p")]
    CoplanarNormals,
    /// The common point `p` of the tangent planes is the contact point
    /// itself, so `ξ_i` has no direction.
    #[error("the tangent planes meet at contact {contact}: xi_{contact} has no direction")]
    TangentPointAtContact {
        /// Which contact (0-based).
        contact: usize,
    },
    /// `η_i` vanishes: the normal at contact `i` is perpendicular to the
    /// plane of the contacts, so that plane meets `Π_i` in no line.
    #[error(
        "eta_{contact} vanishes: the normal at contact {contact} is perpendicular to the contact plane"
    )]
    EtaVanishes {
        /// Which contact (0-based).
        contact: usize,
    },
    /// `ξ_i` is parallel to `η_i` (the point `p` lies in the contact plane),
    /// so they do not span the tangent plane `Π_i`.
    #[error("xi_{contact} is parallel to eta_{contact}: p lies in the plane of the contacts")]
    XiParallelEta {
        /// Which contact (0-based).
        contact: usize,
    },
}

impl FrictionBasisError {
    /// The reason as the `analytic.status` string of the problem format.
    pub fn code(&self) -> &'static str {
        match self {
            FrictionBasisError::CollinearContacts => "collinear_contacts",
            FrictionBasisError::CoplanarNormals => "coplanar_normals",
            FrictionBasisError::TangentPointAtContact { .. } => "tangent_point_at_contact",
            FrictionBasisError::EtaVanishes { .. } => "eta_vanishes",
            FrictionBasisError::XiParallelEta { .. } => "xi_parallel_eta",
        }
    }
}

/// The bi-orthogonal screw basis of §5 for three contacts.
///
/// All screws are in the frame of the given positions (moments about its
/// origin); `xi`, `sigma` and `s` are unit lines, `eta` is the paper's
/// combination (a line through `p_i` whose resultant is not unit).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrictionBasis {
    /// The contact points (m).
    pub positions: [Vector3; 3],
    /// The inward unit normals.
    pub normals: [UnitVector3; 3],
    /// `p`, the common point of the three tangent planes (m).
    pub tangent_point: Vector3,
    /// `ξ_i`: the unit line through `p` and `p_i`.
    pub xi: [Screw; 3],
    /// `η_i`, tangent to `Π_i` through `p_i`, in the contact plane.
    pub eta: [Screw; 3],
    /// `Σ_i`: the unit line through `p_j` and `p_k`.
    pub sigma: [Screw; 3],
    /// `S_i`: the unit line `Π_j ∩ Π_k`.
    pub s: [Screw; 3],
    /// The smallest of the dimensionless measures compared with
    /// [`SINGULAR_RTOL`] (in `(SINGULAR_RTOL, ~1]`): how far the
    /// configuration is from the nearest singular one. The intensities'
    /// rounding error grows like `1e-16 / conditioning`.
    pub conditioning: Real,
    xi_sigma: [Real; 3],
    eta_s: [Real; 3],
}

const CYCLIC: [(usize, usize, usize); 3] = [(0, 1, 2), (1, 2, 0), (2, 0, 1)];

impl FrictionBasis {
    /// Builds the basis for contacts at `positions` with inward `normals`,
    /// or says which singular configuration prevents it (checked in the
    /// order of [`FrictionBasisError`]'s variants, with [`SINGULAR_RTOL`]).
    pub fn new(
        positions: [Vector3; 3],
        normals: [UnitVector3; 3],
    ) -> Result<FrictionBasis, FrictionBasisError> {
        let tol = SINGULAR_RTOL;
        let nu = normals.map(|n| n.into_inner());
        let mut conditioning = Real::INFINITY;
        let mut check = |measure: Real, err: FrictionBasisError| {
            conditioning = conditioning.min(measure);
            if measure > tol { Ok(()) } else { Err(err) }
        };

        // Sides Σ_i through p_j, p_k, and the contact plane.
        let side = |i: usize| {
            let (_, j, k) = CYCLIC[i];
            positions[k] - positions[j]
        };
        let sides = [side(0), side(1), side(2)];
        let big_l = sides.iter().map(|s| s.norm()).fold(0.0, Real::max);
        let plane = (positions[1] - positions[0]).cross(&(positions[2] - positions[0]));
        let area_measure = plane.norm() / (big_l * big_l);
        check(
            if area_measure.is_finite() {
                area_measure
            } else {
                0.0
            },
            FrictionBasisError::CollinearContacts,
        )?;
        let plane_normal = plane / plane.norm();
        let sigma_dir = sides.map(|s| s / s.norm());
        let sigma: [Screw; 3] =
            std::array::from_fn(|i| Screw::force_at(sigma_dir[i], positions[CYCLIC[i].1]));

        // p: ν_i · p = ν_i · p_i, solved by Cramer's rule about the centroid.
        let det = nu[0].dot(&nu[1].cross(&nu[2]));
        check(det.abs(), FrictionBasisError::CoplanarNormals)?;
        // One step of iterative refinement: the bi-orthogonality of S_i with
        // η_j rests on p lying on every tangent plane, and with nearly
        // coplanar normals Cramer's rule alone leaves p off them by
        // ε |p| / det.
        let c = (positions[0] + positions[1] + positions[2]) / 3.0;
        let cramer = |rhs: [Real; 3]| {
            CYCLIC
                .iter()
                .map(|&(i, j, k)| nu[j].cross(&nu[k]) * rhs[i])
                .sum::<Vector3>()
                / det
        };
        let mut tangent_point = c + cramer(std::array::from_fn(|i| nu[i].dot(&(positions[i] - c))));
        tangent_point += cramer(std::array::from_fn(|i| {
            nu[i].dot(&(positions[i] - tangent_point))
        }));

        let mut xi = [Screw::ZERO; 3];
        let mut eta = [Screw::ZERO; 3];
        let mut s = [Screw::ZERO; 3];
        for (i, &(_, j, k)) in CYCLIC.iter().enumerate() {
            let to_contact = positions[i] - tangent_point;
            check(
                to_contact.norm() / big_l,
                FrictionBasisError::TangentPointAtContact { contact: i },
            )?;
            let u = to_contact / to_contact.norm();
            xi[i] = Screw::force_at(u, positions[i]);

            // η_i = [ΩN_i | Σ_k] Σ_j − [ΩN_i | Σ_j] Σ_k.
            let omega_n = Screw::couple(nu[i]);
            eta[i] = sigma[j] * omega_n.klein(&sigma[k]) - sigma[k] * omega_n.klein(&sigma[j]);
            let e = eta[i].resultant;
            check(
                nu[i].cross(&plane_normal).norm(),
                FrictionBasisError::EtaVanishes { contact: i },
            )?;
            check(
                u.cross(&(e / e.norm())).norm(),
                FrictionBasisError::XiParallelEta { contact: i },
            )?;

            let sd = nu[j].cross(&nu[k]);
            s[i] = Screw::force_at(sd / sd.norm(), tangent_point);
        }

        let xi_sigma: [Real; 3] = std::array::from_fn(|i| xi[i].klein(&sigma[i]));
        let eta_s: [Real; 3] = std::array::from_fn(|i| eta[i].klein(&s[i]));
        for i in 0..3 {
            // Backstops: implied by the checks above in exact arithmetic.
            check(
                xi_sigma[i].abs() / big_l,
                FrictionBasisError::XiParallelEta { contact: i },
            )?;
            check(
                eta_s[i].abs() / (eta[i].resultant.norm() * big_l),
                FrictionBasisError::XiParallelEta { contact: i },
            )?;
        }
        Ok(FrictionBasis {
            positions,
            normals,
            tangent_point,
            xi,
            eta,
            sigma,
            s,
            conditioning,
            xi_sigma,
            eta_s,
        })
    }

    /// The intensities `(x_i, y_i)` of `W_T = Σ x_i ξ_i + y_i η_i` (eq. 13):
    /// `x_i = [W_T | Σ_i] / [ξ_i | Σ_i]`, `y_i = [W_T | S_i] / [η_i | S_i]`.
    pub fn intensities(&self, w_t: &Screw) -> [(Real, Real); 3] {
        std::array::from_fn(|i| {
            (
                w_t.klein(&self.sigma[i]) / self.xi_sigma[i],
                w_t.klein(&self.s[i]) / self.eta_s[i],
            )
        })
    }

    /// The friction force (N) at each contact that makes up `W_T` (N, N·m
    /// about the frame origin): `x_i u_i + y_i e_i`, tangent to `Π_i`.
    pub fn friction_forces(&self, w_t: &Screw) -> [Vector3; 3] {
        let xy = self.intensities(w_t);
        std::array::from_fn(|i| self.xi[i].resultant * xy[i].0 + self.eta[i].resultant * xy[i].1)
    }

    /// The 6×6 Klein matrix `M[r][c] = [B_r | D_c]` between
    /// `B = (ξ1, ξ2, ξ3, η1, η2, η3)` and `D = (Σ1, Σ2, Σ3, S1, S2, S3)`;
    /// diagonal by bi-orthogonality.
    pub fn klein_matrix(&self) -> Matrix6 {
        let b = [self.xi, self.eta].concat();
        let d = [self.sigma, self.s].concat();
        Matrix6::from_fn(|r, c| b[r].klein(&d[c]))
    }
}

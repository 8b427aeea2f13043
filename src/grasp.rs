//! The grasp: a validated, fixed description of the contacts on one object.
//!
//! Implements: validation ([`Grasp::new`]), the grasp matrix
//! ([`Grasp::grasp_matrix`], with `faer`), its singular values and rank, and
//! the geometric scales used to normalise the cone programs.

use crate::contact::{Contact, ContactModel};
use crate::error::InputError;
use crate::math::{Real, Vector3};
use crate::screw::Wrench;

/// The largest number of contacts a grasp may have. The cone program's size
/// and memory grow linearly in the number of contacts (measured: about
/// 3.5 KiB each, 60 MiB peak for 16 000 contacts); 100 000 contacts fit in
/// some 400 MiB, while a larger count is far more likely a generator's bug
/// than a grasp.
pub const MAX_CONTACTS: usize = 100_000;

/// A validated set of contacts on one rigid object, in the object frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Grasp {
    contacts: Vec<Contact>,
}

/// The grasp matrix of a grasp, normalised, with its singular values.
#[derive(Clone, Debug)]
pub struct GraspMatrix {
    /// The 6 × k matrix: one column per unit contact wrench direction
    /// (normal, two tangents where μ > 0, a couple about the normal where
    /// soft with γ > 0), force rows first, torque rows about the contacts'
    /// centroid divided by the length scale, so that its entries are
    /// dimensionless and its singular values do not depend on units.
    pub matrix: faer::Mat<Real>,
    /// Its singular values, largest first (six, or fewer if k < 6).
    pub singular_values: Vec<Real>,
    /// The numerical rank: singular values above `1e-9 σ_max`.
    pub rank: usize,
    /// The centroid of the contact points (m), the torque reference.
    pub center: Vector3,
    /// The length scale (m): the largest distance of a contact from the
    /// centroid (1 when all contacts coincide).
    pub length: Real,
}

/// Relative threshold on singular values for the numerical rank.
pub const RANK_RTOL: Real = 1e-9;

impl Grasp {
    /// A grasp of `contacts`, each validated; errors name the field as
    /// `contacts[i].field`. At least one and at most [`MAX_CONTACTS`].
    pub fn new(contacts: Vec<Contact>) -> Result<Grasp, InputError> {
        if contacts.is_empty() {
            return Err(InputError::new(
                "contacts",
                "at least one contact is needed",
            ));
        }
        if contacts.len() > MAX_CONTACTS {
            return Err(InputError::new(
                "contacts",
                format!(
                    "{} contacts exceed the limit of {MAX_CONTACTS}",
                    contacts.len()
                ),
            ));
        }
        for (i, c) in contacts.iter().enumerate() {
            c.validate()
                .map_err(|e| e.within(&format!("contacts[{i}]")))?;
        }
        Ok(Grasp { contacts })
    }

    /// The contacts, in the order given.
    pub fn contacts(&self) -> &[Contact] {
        &self.contacts
    }

    /// The number of contacts.
    pub fn len(&self) -> usize {
        self.contacts.len()
    }

    /// Always false: a grasp has at least one contact.
    pub fn is_empty(&self) -> bool {
        self.contacts.is_empty()
    }

    /// The same grasp with every point and soft contact's Coulomb
    /// coefficient set to `friction` (frictionless contacts stay so, γ is kept).
    pub(crate) fn with_uniform_friction(&self, friction: Real) -> Grasp {
        let contacts = self
            .contacts
            .iter()
            .map(|c| {
                let model = match c.model {
                    ContactModel::Frictionless => ContactModel::Frictionless,
                    ContactModel::Point { .. } => ContactModel::Point { friction },
                    ContactModel::Soft {
                        torsional_friction, ..
                    } => ContactModel::Soft {
                        friction,
                        torsional_friction,
                    },
                };
                Contact { model, ..*c }
            })
            .collect();
        Grasp { contacts }
    }

    /// The contacts' spread: the largest distance of a contact from their
    /// centroid (m), 0 when they all coincide.
    pub fn spread(&self) -> Real {
        let n = self.contacts.len() as Real;
        let center = self.contacts.iter().map(|c| c.position).sum::<Vector3>() / n;
        self.contacts
            .iter()
            .map(|c| (c.position - center).norm())
            .fold(0.0, Real::max)
    }

    /// The centroid of the contact points (m) and the length scale: the
    /// largest distance of a contact from it (m), or 1 if they coincide.
    pub fn center_and_length(&self) -> (Vector3, Real) {
        let n = self.contacts.len() as Real;
        let center = self.contacts.iter().map(|c| c.position).sum::<Vector3>() / n;
        let length = self
            .contacts
            .iter()
            .map(|c| (c.position - center).norm())
            .fold(0.0, Real::max);
        (center, if length > 0.0 { length } else { 1.0 })
    }

    /// The sum of the contact wrenches `Σ w_i` (N, N·m about the origin) for
    /// per-contact normal forces, tangential forces and torsions.
    pub fn total_wrench(
        &self,
        normal_forces: &[Real],
        tangential: &[Vector3],
        torsions: &[Real],
    ) -> Wrench {
        self.contacts
            .iter()
            .zip(normal_forces)
            .zip(tangential)
            .zip(torsions)
            .map(|(((c, n), t), tau)| c.wrench(*n, t, *tau))
            .sum()
    }

    /// The grasp matrix (normalised as [`GraspMatrix::matrix`] says), its
    /// singular values and rank, computed with `faer`.
    ///
    /// Columns use the model's friction as given (a contact with μ = 0
    /// contributes only its normal column).
    pub fn grasp_matrix(&self) -> GraspMatrix {
        let (center, length) = self.center_and_length();
        let mut cols: Vec<[Real; 6]> = Vec::with_capacity(4 * self.contacts.len());
        for c in &self.contacts {
            let r = (c.position - center) / length;
            let nu = c.normal.into_inner();
            let (e1, e2) = c.tangent_basis();
            let mut push = |f: Vector3, m: Vector3| {
                cols.push([f.x, f.y, f.z, m.x, m.y, m.z]);
            };
            push(nu, r.cross(&nu));
            if c.model.friction() > 0.0 {
                push(e1, r.cross(&e1));
                push(e2, r.cross(&e2));
            }
            if c.model.torsional_friction() > 0.0 {
                // A couple of L about the normal: unit in the scaled torque rows.
                push(Vector3::zeros(), nu);
            }
        }
        let matrix = faer::Mat::from_fn(6, cols.len(), |i, j| cols[j][i]);
        let mut singular_values = matrix.singular_values().unwrap_or_default();
        singular_values.sort_by(|a, b| b.total_cmp(a));
        let top = singular_values.first().copied().unwrap_or(0.0);
        let rank = singular_values
            .iter()
            .filter(|s| **s > RANK_RTOL * top && **s > 0.0)
            .count();
        GraspMatrix {
            matrix,
            singular_values,
            rank,
            center,
            length,
        }
    }
}

//! The grasp: a validated, fixed description of the contacts on one object.
//!
//! Implements: validation ([`Grasp::new`]), the contacts' centroid and
//! spread (the geometry behind [`crate::scaled`]'s scales), and the net
//! wrench of given contact forces.

use crate::agent::{Agent, validate_agents};
use crate::contact::{Contact, ContactModel};
use crate::error::{InputError, InputErrorKind};
use crate::math::{Real, Vector3};
use crate::spatial::Wrench;

/// Contacts all closer to their centroid than this fraction of their
/// distance from the origin coincide ([`Grasp::spread`]): double precision
/// cannot tell them apart from one point.
pub const COINCIDENT: Real = 1e-12;

/// The largest number of contacts a grasp may have. The cone program's size
/// and memory grow linearly in the number of contacts (measured: about
/// 3.5 KiB each, 60 MiB peak for 16 000 contacts); 100 000 contacts fit in
/// some 400 MiB, while a larger count is far more likely a generator's bug
/// than a grasp.
pub const MAX_CONTACTS: usize = 100_000;

/// A validated set of contacts on one rigid object, in the object frame,
/// and the agents (fingers, robots) that own some of them.
#[derive(Clone, Debug, PartialEq)]
pub struct Grasp {
    contacts: Vec<Contact>,
    agents: Vec<Agent>,
}

impl Grasp {
    /// A grasp of `contacts`, each validated; errors name the field as
    /// `contacts[i].field`. At least one and at most [`MAX_CONTACTS`].
    pub fn new(contacts: Vec<Contact>) -> Result<Grasp, InputError> {
        if contacts.is_empty() {
            return Err(InputError::new("contacts", InputErrorKind::Empty));
        }
        if contacts.len() > MAX_CONTACTS {
            return Err(InputError::new(
                "contacts",
                InputErrorKind::TooMany {
                    count: contacts.len(),
                    limit: MAX_CONTACTS,
                },
            ));
        }
        for (i, c) in contacts.iter().enumerate() {
            c.validate()
                .map_err(|e| e.within(&format!("contacts[{i}]")))?;
        }
        Ok(Grasp {
            contacts,
            agents: Vec::new(),
        })
    }

    /// The same grasp with `agents` (replacing any it had), validated:
    /// indices in range, no contact in two agents, unique names, Jacobians
    /// of `3k` rows, finite numbers, positive limits, biases within their
    /// limits. Errors name the field as `agents[a].field`.
    pub fn with_agents(mut self, agents: Vec<Agent>) -> Result<Grasp, InputError> {
        validate_agents(&agents, self.contacts.len())?;
        self.agents = agents;
        Ok(self)
    }

    /// The same contacts without the agents: the relaxation whose optimum,
    /// when it keeps every agent's limits, is the optimum with them.
    pub(crate) fn without_agents(&self) -> Grasp {
        Grasp {
            contacts: self.contacts.clone(),
            agents: Vec::new(),
        }
    }

    /// The same contacts without normal-force bounds or agents: the grasp
    /// whose cones alone limit the forces (for the wrench resistance).
    pub fn relaxed(&self) -> Grasp {
        Grasp {
            contacts: self
                .contacts
                .iter()
                .map(|c| Contact {
                    min_normal_force: 0.0,
                    max_normal_force: None,
                    ..*c
                })
                .collect(),
            agents: Vec::new(),
        }
    }

    /// Whether any agent constrains the forces (a total or joint limit).
    pub fn has_agent_limits(&self) -> bool {
        self.agents.iter().any(Agent::constrains)
    }

    /// The agents, in the order given (empty when there are none).
    pub fn agents(&self) -> &[Agent] {
        &self.agents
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
        Grasp {
            contacts,
            agents: self.agents.clone(),
        }
    }

    /// The centroid of the contact points (m, object frame).
    pub fn centroid(&self) -> Vector3 {
        self.contacts.iter().map(|c| c.position).sum::<Vector3>() / self.contacts.len() as Real
    }

    /// The contacts' spread: the largest distance of a contact from their
    /// centroid (m), 0 when they all coincide. Coinciding is judged to
    /// rounding: a spread within [`COINCIDENT`] of the contacts' largest
    /// distance from the origin is the centroid's rounding error (nine
    /// copies of one point average to a point 1e-18 m away), not a lever
    /// arm, and counts as 0.
    pub fn spread(&self) -> Real {
        let center = self.centroid();
        let (spread, reach) = self
            .contacts
            .iter()
            .fold((0.0, 0.0), |(s, r): (Real, Real), c| {
                (
                    s.max((c.position - center).norm()),
                    r.max(c.position.norm()),
                )
            });
        if spread <= COINCIDENT * reach {
            0.0
        } else {
            spread
        }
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
}

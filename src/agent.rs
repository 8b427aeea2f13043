//! Grasping agents: fingers, hands or robots that own some of the contacts,
//! with limits that no single contact has.
//!
//! An agent owns `k` contacts (listed in its own order) and may bound
//!
//! - the sum of their normal forces, `Σ n_i ≤ max_total_normal_force` (N);
//! - its joint efforts, through a joint model: the contact Jacobian `J`
//!   (`3k × m`; rows `3j..3j+2` map the `m` joint velocities to the linear
//!   velocity of its `j`-th contact point, object frame, m/rad for a
//!   revolute joint), and `τ = Jᵀ f_a + bias` with `f_a` the `3k` forces
//!   the agent applies to the object, stacked in the listed order; with
//!   `max_joint_torque`, every joint must satisfy `|τ_j| ≤ max_j` (N·m, or
//!   N for a prismatic joint).
//!
//! Torsions of soft contacts are not mapped to joints. The constraints are
//! linear in the contact forces, so every formulation keeps them
//! (`crate::scaled::AgentRow` is their scaled form). Force closure and the
//! closed forms ignore them: they are limits of the agents, not of the
//! contact geometry.

use nalgebra::DMatrix;

use crate::error::{InputError, InputErrorKind, check_magnitude, check_positive};
use crate::math::{Real, Vector3};

/// An agent's joints: its contact Jacobian, effort limits and bias.
#[derive(Clone, Debug, PartialEq)]
pub struct JointModel {
    /// `J`, `3k × m` for the agent's `k` contacts in its listed order: rows
    /// `3j..3j+2` give the linear velocity (object frame, m/s) of contact
    /// `j`'s point per unit velocity of each joint (rad/s or m/s).
    pub jacobian: DMatrix<Real>,
    /// The largest effort of each joint, `m` numbers `> 0` (N·m for a
    /// revolute joint, N for a prismatic one); `None`: torques are reported,
    /// not bounded.
    pub max_torque: Option<Vec<Real>>,
    /// The effort each joint already spends (its own weight, a spring), `m`
    /// numbers, same units; zeros by default. `|bias_j| ≤ max_j`.
    pub bias: Vec<Real>,
}

impl JointModel {
    /// A joint model from the Jacobian's rows (`3k` rows of `m` numbers),
    /// with no limits and zero bias. Errors name `contact_jacobian`.
    pub fn new(rows: &[Vec<Real>]) -> Result<JointModel, InputError> {
        let m = rows.first().map_or(0, Vec::len);
        if let Some(bad) = rows.iter().position(|r| r.len() != m) {
            return Err(InputError::new(
                "contact_jacobian",
                InputErrorKind::MatrixShape {
                    rows: rows.len(),
                    cols: m,
                    found: format!("row {bad} with {} numbers", rows[bad].len()),
                },
            ));
        }
        Ok(JointModel {
            jacobian: DMatrix::from_fn(rows.len(), m, |i, j| rows[i][j]),
            max_torque: None,
            bias: vec![0.0; m],
        })
    }

    /// The same with effort limits (`m` numbers, N·m or N).
    pub fn with_max_torque(mut self, max: Vec<Real>) -> JointModel {
        self.max_torque = Some(max);
        self
    }

    /// The same with a bias (`m` numbers, N·m or N).
    pub fn with_bias(mut self, bias: Vec<Real>) -> JointModel {
        self.bias = bias;
        self
    }

    /// The number of joints `m`.
    pub fn joints(&self) -> usize {
        self.jacobian.ncols()
    }

    /// The `3 × 1` block of column `joint` for the agent's `j`-th contact:
    /// the velocity of that contact point per unit joint velocity.
    ///
    /// # Panics
    /// When `contact` or `joint` is out of range (as slice indexing does).
    pub fn column(&self, contact: usize, joint: usize) -> Vector3 {
        Vector3::new(
            self.jacobian[(3 * contact, joint)],
            self.jacobian[(3 * contact + 1, joint)],
            self.jacobian[(3 * contact + 2, joint)],
        )
    }

    /// `σ_j` (m, or dimensionless for a prismatic joint): the norm of
    /// joint `joint`'s Jacobian column over all the agent's contacts, the
    /// effort per newton of force along it. The scale joint efforts are
    /// measured against.
    ///
    /// # Panics
    /// When `joint` is out of range.
    pub fn column_norm(&self, joint: usize) -> Real {
        self.jacobian.column(joint).norm()
    }

    /// `τ = Jᵀ f_a + bias` (N·m per revolute joint, N per prismatic one) for
    /// `forces`, the forces (N, object frame) that the agent's contacts
    /// apply to the object, in its listed order; forces beyond the
    /// Jacobian's `k` contacts are ignored, missing ones count as zero.
    pub fn torques(&self, forces: &[Vector3]) -> Vec<Real> {
        let k = self.jacobian.nrows() / 3;
        (0..self.joints())
            .map(|q| {
                forces
                    .iter()
                    .take(k)
                    .enumerate()
                    .map(|(j, f)| self.column(j, q).dot(f))
                    .sum::<Real>()
                    + self.bias[q]
            })
            .collect()
    }

    /// Checks it against `k` contacts; errors name the fields as the
    /// format does (`contact_jacobian`, `max_joint_torque[j]`, ...).
    fn validate(&self, k: usize) -> Result<(), InputError> {
        let (rows, m) = self.jacobian.shape();
        if rows == 0 {
            return Err(InputError::new("contact_jacobian", InputErrorKind::Empty));
        }
        if m == 0 {
            return Err(InputError::new(
                "contact_jacobian",
                InputErrorKind::NoJoints { rows },
            ));
        }
        if rows != 3 * k {
            return Err(InputError::new(
                "contact_jacobian",
                InputErrorKind::MatrixShape {
                    rows: 3 * k,
                    cols: m,
                    found: format!("{rows} rows of {m}"),
                },
            ));
        }
        for i in 0..rows {
            for j in 0..m {
                check_magnitude(
                    &format!("contact_jacobian[{i}][{j}]"),
                    self.jacobian[(i, j)],
                )?;
            }
        }
        let length = |field: &str, v: &[Real]| {
            if v.len() == m {
                Ok(())
            } else {
                Err(InputError::new(
                    field,
                    InputErrorKind::WrongLength {
                        expected: m,
                        found: v.len(),
                    },
                ))
            }
        };
        length("joint_torque_bias", &self.bias)?;
        for (j, b) in self.bias.iter().enumerate() {
            check_magnitude(&format!("joint_torque_bias[{j}]"), *b)?;
        }
        if let Some(max) = &self.max_torque {
            length("max_joint_torque", max)?;
            for (j, (hi, b)) in max.iter().zip(&self.bias).enumerate() {
                check_positive(&format!("max_joint_torque[{j}]"), *hi)?;
                if b.abs() > *hi {
                    return Err(InputError::new(
                        format!("joint_torque_bias[{j}]"),
                        InputErrorKind::AboveOther {
                            value: b.abs(),
                            other: format!("max_joint_torque[{j}]"),
                            bound: *hi,
                        },
                    ));
                }
            }
        }
        Ok(())
    }
}

/// A grasping agent: a name, the contacts it owns, and its limits.
///
/// The fields are public; [`crate::Grasp::with_agents`] validates them.
#[derive(Clone, Debug, PartialEq)]
pub struct Agent {
    /// Its name, unique among the grasp's agents.
    pub name: String,
    /// The indices (0-based) of its contacts in the grasp, in the order its
    /// Jacobian lists them; each contact belongs to at most one agent.
    pub contacts: Vec<usize>,
    /// `Σ n_i ≤` this over its contacts (N, `> 0`), if bounded.
    pub max_total_normal_force: Option<Real>,
    /// Its joints, if modelled.
    pub joints: Option<JointModel>,
}

impl Agent {
    /// An agent owning `contacts`, with no limits.
    pub fn new(name: impl Into<String>, contacts: Vec<usize>) -> Agent {
        Agent {
            name: name.into(),
            contacts,
            max_total_normal_force: None,
            joints: None,
        }
    }

    /// The same with `Σ n_i ≤ max` (N).
    pub fn with_max_total_normal_force(mut self, max: Real) -> Agent {
        self.max_total_normal_force = Some(max);
        self
    }

    /// The same with a joint model.
    pub fn with_joints(mut self, joints: JointModel) -> Agent {
        self.joints = Some(joints);
        self
    }

    /// Whether it constrains the forces at all (a total limit, or joint
    /// limits); an agent without either only reports.
    pub fn constrains(&self) -> bool {
        self.max_total_normal_force.is_some()
            || self.joints.as_ref().is_some_and(|j| j.max_torque.is_some())
    }

    /// Checks it against a grasp of `contacts` contacts; field paths are
    /// relative to the agent (`contacts[1]`, `contact_jacobian`).
    pub(crate) fn validate(&self, contacts: usize) -> Result<(), InputError> {
        if self.contacts.is_empty() {
            return Err(InputError::new("contacts", InputErrorKind::Empty));
        }
        // Each contact's first place in the list: a repeat is named before
        // the Jacobian, whose expected shape it would distort.
        let mut first: std::collections::HashMap<usize, usize> =
            std::collections::HashMap::with_capacity(self.contacts.len());
        for (j, &i) in self.contacts.iter().enumerate() {
            if i >= contacts {
                return Err(InputError::new(
                    format!("contacts[{j}]"),
                    InputErrorKind::IndexOutOfRange {
                        index: i,
                        len: contacts,
                    },
                ));
            }
            if let Some(&earlier) = first.get(&i) {
                return Err(InputError::new(
                    format!("contacts[{j}]"),
                    InputErrorKind::Repeated {
                        what: format!("contact {i}"),
                        first: format!("contacts[{earlier}]"),
                    },
                ));
            }
            first.insert(i, j);
        }
        if let Some(t) = self.max_total_normal_force {
            check_positive("max_total_normal_force", t)?;
        }
        if let Some(joints) = &self.joints {
            joints.validate(self.contacts.len())?;
        }
        Ok(())
    }
}

/// The most joints a grasp's agents may have in all. An agent's limits are
/// one block of the programs, stored dense and eliminated in time cubic in
/// its rows (two per joint): 200 000 joints asked for a terabyte and
/// aborted. A thousand is far beyond any hand, arm or team of robots.
pub const MAX_JOINTS: usize = 1024;

/// Validates a grasp's agents against its `contacts` contacts: each agent
/// on its own, unique names, no contact in two agents, and at most
/// [`MAX_JOINTS`] joints in all. The first of [`agent_problems`].
pub(crate) fn validate_agents(agents: &[Agent], contacts: usize) -> Result<(), InputError> {
    match agent_problems(agents, contacts).into_iter().next() {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// Every agent's first error (naming `agents[a].field`), agent by agent:
/// what `validate` lists.
pub(crate) fn agent_problems(agents: &[Agent], contacts: usize) -> Vec<InputError> {
    let mut errors = Vec::new();
    let mut owner: Vec<Option<usize>> = vec![None; contacts];
    // Each name's first agent (a scan of the earlier ones made 80 000
    // agents take 30 s).
    let mut named: std::collections::HashMap<&str, usize> =
        std::collections::HashMap::with_capacity(agents.len());
    let mut joints = 0usize;
    for (a, agent) in agents.iter().enumerate() {
        let at = format!("agents[{a}]");
        if let Err(e) = agent.validate(contacts) {
            errors.push(e.within(&at));
            continue;
        }
        if let Some(&first) = named.get(agent.name.as_str()) {
            errors.push(InputError::new(
                format!("{at}.name"),
                InputErrorKind::Repeated {
                    what: format!("the name \"{}\"", agent.name),
                    first: format!("agents[{first}]"),
                },
            ));
            continue;
        }
        named.insert(&agent.name, a);
        let m = agent.joints.as_ref().map_or(0, JointModel::joints);
        if joints <= MAX_JOINTS && joints + m > MAX_JOINTS {
            errors.push(InputError::new(
                format!("{at}.contact_jacobian"),
                InputErrorKind::TooManyJoints {
                    total: joints + m,
                    limit: MAX_JOINTS,
                },
            ));
        }
        joints += m;
        // Its first repeat is its error; every contact it lists is still
        // marked as taken, so a later agent's repeat is named too.
        let mut repeated = false;
        for (j, &i) in agent.contacts.iter().enumerate() {
            // Repeats within one agent were refused by its own check.
            match owner[i] {
                Some(first) if !repeated => {
                    repeated = true;
                    errors.push(InputError::new(
                        format!("{at}.contacts[{j}]"),
                        InputErrorKind::Repeated {
                            what: format!("contact {i}"),
                            first: format!("agents[{first}]"),
                        },
                    ));
                }
                Some(_) => {}
                None => owner[i] = Some(a),
            }
        }
    }
    errors
}

/// One limit of an agent.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum AgentLimit {
    /// `max_total_normal_force`.
    TotalNormalForce,
    /// `max_joint_torque[j]`, either sign.
    Joint(usize),
}

impl AgentLimit {
    /// Its name in the solution format: `max_total_normal_force`, `joint[j]`.
    pub fn name(&self) -> String {
        match self {
            AgentLimit::TotalNormalForce => "max_total_normal_force".to_string(),
            AgentLimit::Joint(j) => format!("joint[{j}]"),
        }
    }
}

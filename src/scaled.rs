//! The problem brought to order one: the scaling, and each contact's data in
//! the scaled local frame that every cone program is written in.
//!
//! Lengths are measured from the contacts' centroid `c` in units of the
//! problem's length scale `L` ([`length_scale`]); forces in units of its
//! force scale `F` ([`force_scale`]). A contact's variables are, in units
//! of `F`, its normal force `n`, its tangential force as `t = μ' (a1 e1 +
//! a2 e2)` in its tangent basis ([`crate::tangent_basis`]), and its torsion
//! as `τ = γ' b`, with `(μ', γ')` the friction limits under the margin
//! ([`crate::ContactModel::limits`]): its cone is then the unit cone
//! `‖(a1, a2, b)‖ ≤ n`. [`ScaledContact::columns`] is the one place the
//! grasp-matrix columns of a contact are built; every formulation, the
//! polish, the force-closure test, the baseline and the grasp matrix use it.
//!
//! With this scaling a grasp in millimetres and millinewtons is the same
//! program as one in metres and kilonewtons, so both solve to the same
//! relative accuracy.

use nalgebra::{SMatrix, SVector};

use crate::agent::AgentLimit;
use crate::contact::{Contact, ContactModel};
use crate::grasp::Grasp;
use crate::math::{Real, Vector3};
use crate::spatial::Wrench;

/// A contact's scaled local variables `(n, a1, a2, b)` (zero where the
/// model has none).
pub type Local = SVector<Real, 4>;

/// A contact's block of the scaled grasp matrix: the wrench (force ;
/// torque about the centroid over `L`) of a unit of each local variable.
pub type Columns = SMatrix<Real, 6, 4>;

/// Scaled upper bounds are capped here: a bound a billion times the load
/// cannot be active in any answer worth having, and left as it is it would
/// swamp a solver's relative tolerances. An answer that leans on half the
/// cap is refused as unverified.
pub const BOUND_CAP: Real = 1e9;

/// A load's torque below this fraction of the torques that cancel in it
/// (`|τ(o)| + |f × c|`) is rounding, not a torque: some 5000 roundings of
/// those terms (a torque written as `p × f` in decimal is off by about
/// 1e-17 of them).
pub const TORQUE_ROUNDING: Real = 1e-12;

/// The load's torque about `c` (N·m), zero where it is rounding
/// ([`TORQUE_ROUNDING`]). With every contact at one point, a load through
/// it whose torque about it came out at 1e-18 N·m was declared impossible
/// to hold, and its lever of 1e-19 m made the length scale.
pub fn load_torque_at(external: &Wrench, c: &Vector3) -> Vector3 {
    let t = external.torque_at(c);
    let terms = external.torque.norm() + external.force.cross(c).norm();
    if t.norm() <= TORQUE_ROUNDING * terms {
        Vector3::zeros()
    } else {
        t
    }
}

/// The length scale `L` (m) of a problem: the contacts' spread about their
/// centroid, or, where a soft finger's torsion reaches further, the torque
/// per newton that the load asks of it: `min(γ, |τ(c)| / |f|)` (`γ` alone
/// for a couple or no load); where the contacts all coincide, the larger of
/// `γ` and the load's own lever `|τ(c)| / |f|`; 1 m only when there is
/// neither. Every tolerance on torques is relative to `F L`.
pub fn length_scale(grasp: &Grasp, external: &Wrench) -> Real {
    let spread = grasp.spread();
    let gamma = grasp
        .contacts()
        .iter()
        .map(|c| c.model.torsional_friction())
        .fold(0.0, Real::max);
    let lever = load_torque_at(external, &grasp.centroid()).norm() / external.force.norm();
    if spread > 0.0 && spread.is_finite() {
        // A soft finger's torsion reaches γ n: contacts closer together
        // than that make the load's torque through it, not through their
        // levers (with L the spread alone, 12 soft and point fingers 1e-12
        // m apart took forces in units of |τ(c)| / 1e-12 m and failed).
        // But only as far as the load needs: with L = γ a torsional
        // coefficient of 1e11 m left the levers' torques below every
        // tolerance, and "optimal" forces 6 N·m out of balance.
        let reach = if lever.is_nan() {
            gamma
        } else {
            gamma.min(lever)
        };
        return spread.max(reach);
    }
    let l = gamma.max(if lever.is_finite() { lever } else { 0.0 });
    if l > 0.0 && l.is_finite() { l } else { 1.0 }
}

/// The force scale `F` (N) of a problem: the largest of `|f_ext|`,
/// `|τ_ext(c)| / L` and the lower normal-force bounds; 1 N when all are
/// zero. Every tolerance on forces is relative to it.
pub fn force_scale(grasp: &Grasp, external: &Wrench, center: &Vector3, length: Real) -> Real {
    let f = external.force.norm();
    let t = load_torque_at(external, center).norm() / length;
    let lo = grasp
        .contacts()
        .iter()
        .map(|c| c.min_normal_force)
        .fold(0.0, Real::max);
    let scale = f.max(t).max(lo);
    if scale > 0.0 && scale.is_finite() {
        scale
    } else {
        1.0
    }
}

/// Lengths and forces that bring a problem to order one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scaling {
    /// The contacts' centroid (m): scaled torques are taken about it.
    pub center: Vector3,
    /// The length scale `L` (m).
    pub length: Real,
    /// The force scale `F` (N).
    pub force: Real,
}

impl Scaling {
    /// The scaling of a problem: [`length_scale`], [`force_scale`].
    pub fn of(grasp: &Grasp, external: &Wrench) -> Scaling {
        let center = grasp.centroid();
        let length = length_scale(grasp, external);
        Scaling {
            center,
            length,
            force: force_scale(grasp, external, &center, length),
        }
    }

    /// No scaling at all: SI units, torques about the origin (the plain
    /// formulation of the benchmark baseline).
    pub fn identity() -> Scaling {
        Scaling {
            center: Vector3::zeros(),
            length: 1.0,
            force: 1.0,
        }
    }

    /// The same lengths with another force scale.
    pub fn with_force(self, force: Real) -> Scaling {
        Scaling { force, ..self }
    }

    /// A wrench scaled: `(f / F ; τ(c) / (F L))`, as a 6-vector.
    pub fn wrench(&self, w: &Wrench) -> SVector<Real, 6> {
        let f = w.force / self.force;
        let t = w.torque_at(&self.center) / (self.length * self.force);
        SVector::<Real, 6>::new(f.x, f.y, f.z, t.x, t.y, t.z)
    }

    /// A contact position, scaled: `(p − c) / L`.
    pub fn position(&self, p: &Vector3) -> Vector3 {
        (p - self.center) / self.length
    }
}

/// How a contact enters a cone program: which of its local variables
/// exist under the friction margin.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Kind {
    /// `n` only (frictionless, or μ' = γ' = 0).
    NormalOnly,
    /// `n, a1, a2`.
    Friction,
    /// `n, b` (soft with μ' = 0).
    Torsion,
    /// `n, a1, a2, b`.
    FrictionTorsion,
}

impl Kind {
    /// The kind of a contact with `model` under the friction margin.
    pub fn of(model: &ContactModel, friction_margin: Real) -> Kind {
        let (mu, gamma) = model.limits(friction_margin);
        match (mu > 0.0, gamma > 0.0) {
            (false, false) => Kind::NormalOnly,
            (true, false) => Kind::Friction,
            (false, true) => Kind::Torsion,
            (true, true) => Kind::FrictionTorsion,
        }
    }

    /// Whether it has the tangential variables `a1, a2`.
    pub fn has_friction(self) -> bool {
        matches!(self, Kind::Friction | Kind::FrictionTorsion)
    }

    /// Whether it has the torsion variable `b`.
    pub fn has_torsion(self) -> bool {
        matches!(self, Kind::Torsion | Kind::FrictionTorsion)
    }

    /// Its variable count: 1 to 4. The cone over them is the second-order
    /// cone of that dimension, or `n ≥ 0` for a normal-only contact.
    pub fn vars(self) -> usize {
        match self {
            Kind::NormalOnly => 1,
            Kind::Torsion => 2,
            Kind::Friction => 3,
            Kind::FrictionTorsion => 4,
        }
    }

    /// The local coordinate (`n, a1, a2, b` = 0..4) of its `k`-th variable.
    pub fn local_index(self, k: usize) -> usize {
        match (self, k) {
            (Kind::Torsion, 1) => 3,
            _ => k,
        }
    }

    /// Its variables, in program order (`n`, then `a1, a2`, then `b`, as
    /// present), as local coordinates; what is missing reads as NaN.
    pub fn expand(self, values: &[Real]) -> Local {
        let mut v = Local::zeros();
        for k in 0..self.vars() {
            v[self.local_index(k)] = values.get(k).copied().unwrap_or(Real::NAN);
        }
        v
    }

    /// The mask of the local coordinates it has (1) and lacks (0).
    pub fn mask(self) -> Local {
        let f = Real::from(u8::from(self.has_friction()));
        Local::new(1.0, f, f, Real::from(u8::from(self.has_torsion())))
    }
}

/// One contact in the scaled local frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScaledContact {
    /// Which local variables it has.
    pub kind: Kind,
    /// The inward unit normal ν.
    pub nu: Vector3,
    /// The tangent basis `(e1, e2)`, `e1 × e2 = ν`.
    pub e1: Vector3,
    /// See `e1`.
    pub e2: Vector3,
    /// The scaled position `(p − c) / L`.
    pub r: Vector3,
    /// `μ'`, the Coulomb limit in use (dimensionless).
    pub mu: Real,
    /// `γ' / L`, the torsion limit in use, scaled.
    pub g: Real,
    /// The lower normal-force bound over `F`.
    pub lo: Real,
    /// The upper normal-force bound over `F`, if any (capped at [`BOUND_CAP`]).
    pub hi: Option<Real>,
}

impl ScaledContact {
    /// A contact under the friction margin, scaled.
    pub fn new(c: &Contact, friction_margin: Real, scaling: &Scaling) -> ScaledContact {
        let (mu, gamma) = c.model.limits(friction_margin);
        let (e1, e2) = c.tangent_basis();
        ScaledContact {
            kind: Kind::of(&c.model, friction_margin),
            nu: c.normal.into_inner(),
            e1,
            e2,
            r: scaling.position(&c.position),
            mu,
            g: gamma / scaling.length,
            lo: c.min_normal_force / scaling.force,
            hi: c
                .max_normal_force
                .map(|h| (h / scaling.force).min(BOUND_CAP)),
        }
    }

    /// Every contact of a grasp, in order.
    pub fn all(grasp: &Grasp, friction_margin: Real, scaling: &Scaling) -> Vec<ScaledContact> {
        grasp
            .contacts()
            .iter()
            .map(|c| ScaledContact::new(c, friction_margin, scaling))
            .collect()
    }

    /// A contact with unit coefficients (`μ' = 1` where it has friction,
    /// `γ' = L` where it has torsion): its columns are then the unit
    /// wrench directions of the grasp matrix.
    pub fn unit(c: &Contact, scaling: &Scaling) -> ScaledContact {
        let kind = Kind::of(&c.model, 0.0);
        ScaledContact {
            mu: if kind.has_friction() { 1.0 } else { 0.0 },
            g: if kind.has_torsion() { 1.0 } else { 0.0 },
            ..ScaledContact::new(c, 0.0, scaling)
        }
    }

    /// The contact's block of the scaled grasp matrix: per local variable
    /// `(n, a1, a2, b)` the wrench it applies, force over `F` and torque
    /// about the centroid over `F L`:
    ///
    /// ```text
    /// n: (ν ; r × ν),  a_k: μ' (e_k ; r × e_k),  b: (0 ; (γ'/L) ν)
    /// ```
    ///
    /// Columns the model does not have are zero.
    pub fn columns(&self) -> Columns {
        let mut g = Columns::zeros();
        let mut put = |k: usize, f: Vector3, m: Vector3| {
            g.fixed_view_mut::<3, 1>(0, k).copy_from(&f);
            g.fixed_view_mut::<3, 1>(3, k).copy_from(&m);
        };
        put(0, self.nu, self.r.cross(&self.nu));
        if self.kind.has_friction() {
            put(1, self.e1 * self.mu, self.r.cross(&self.e1) * self.mu);
            put(2, self.e2 * self.mu, self.r.cross(&self.e2) * self.mu);
        }
        if self.kind.has_torsion() {
            put(3, Vector3::zeros(), self.nu * self.g);
        }
        g
    }

    /// The SI force of scaled local variables `v`: the normal force (N),
    /// the tangential force (N, object frame) and the torsion (N·m).
    pub fn to_si(&self, v: &Local, scaling: &Scaling) -> (Real, Vector3, Real) {
        let f = scaling.force;
        let t = (self.e1 * v[1] + self.e2 * v[2]) * (self.mu * f);
        (v[0] * f, t, v[3] * self.g * scaling.length * f)
    }
}

impl ScaledContact {
    /// The scaled local variables of an SI force: the inverse of
    /// [`ScaledContact::to_si`] (a tangential or torsion part the contact
    /// cannot carry is dropped).
    pub fn from_si(
        &self,
        normal: Real,
        tangential: &Vector3,
        torsion: Real,
        scaling: &Scaling,
    ) -> Local {
        let f = scaling.force;
        let a = |e: &Vector3| {
            if self.mu > 0.0 {
                e.dot(tangential) / (self.mu * f)
            } else {
                0.0
            }
        };
        let b = if self.g > 0.0 {
            torsion / (self.g * scaling.length * f)
        } else {
            0.0
        };
        Local::new(normal / f, a(&self.e1), a(&self.e2), b)
    }
}

impl ScaledContact {
    /// The coefficients on the local variables `(n, a1, a2, b)` of the
    /// linear functional `d · (f / F)` of the contact's force `f`:
    /// `(d · ν, μ' d · e1, μ' d · e2, 0)` (a torsion maps to no joint).
    pub fn force_coefficients(&self, d: &Vector3) -> Local {
        let f = Real::from(u8::from(self.kind.has_friction())) * self.mu;
        Local::new(
            d.dot(&self.nu),
            f * d.dot(&self.e1),
            f * d.dot(&self.e2),
            0.0,
        )
    }
}

/// One of an agent's limits as a scaled linear row over the contact
/// forces: `Σ_i d_i · (f_i / F) ≤ bound`, the `d_i` of order one.
///
/// A joint limit `|τ_j| ≤ max_j`, `τ_j = Σ_i J_i[:, j] · f_i + bias_j`, is
/// two rows with `d_i = ±J_i[:, j] / σ_j` and bound `(max_j ∓ bias_j) /
/// (F σ_j)`, `σ_j` (m) the norm of the joint's Jacobian column; a total
/// `Σ n_i ≤ T` is one row with `d_i = ν_i`, bound `T / F`. Rows whose
/// bound exceeds [`BOUND_CAP`] (a limit a billion times what the load can
/// need) or whose column is zero are left out: the independent check
/// still verifies every limit from the SI forces.
#[derive(Clone, Debug, PartialEq)]
pub struct AgentRow {
    /// The agent (index into [`Grasp::agents`]).
    pub agent: usize,
    /// Which of its limits.
    pub limit: AgentLimit,
    /// `+1` for `τ_j ≤ max_j`, `−1` for `−τ_j ≤ max_j` (and the total).
    pub sign: Real,
    /// `(contact index in the grasp, d_i)`.
    pub terms: Vec<(usize, Vector3)>,
    /// The scaled bound.
    pub bound: Real,
    /// `σ_j` (m) of a joint row, 1 for a total: a multiplier `m` of the row
    /// is `m / σ_j` of joint velocity in a certificate.
    pub scale: Real,
}

impl AgentRow {
    /// Every limit row of a grasp's agents, agent by agent, in scaled units.
    pub fn all(grasp: &Grasp, scaling: &Scaling) -> Vec<AgentRow> {
        let mut rows = Vec::new();
        let f = scaling.force;
        let kept = |bound: Real| bound <= BOUND_CAP;
        for (a, agent) in grasp.agents().iter().enumerate() {
            if let Some(t) = agent.max_total_normal_force.filter(|t| kept(t / f)) {
                rows.push(AgentRow {
                    agent: a,
                    limit: AgentLimit::TotalNormalForce,
                    sign: 1.0,
                    terms: agent
                        .contacts
                        .iter()
                        .map(|&i| (i, grasp.contacts()[i].normal.into_inner()))
                        .collect(),
                    bound: t / f,
                    scale: 1.0,
                });
            }
            let Some(joints) = &agent.joints else {
                continue;
            };
            let Some(max) = &joints.max_torque else {
                continue;
            };
            for (q, (hi, bias)) in max.iter().zip(&joints.bias).enumerate() {
                let cols: Vec<Vector3> = (0..agent.contacts.len())
                    .map(|j| joints.column(j, q))
                    .collect();
                let sigma = joints.column_norm(q);
                if !(sigma > 0.0 && sigma.is_finite()) {
                    continue;
                }
                for sign in [1.0, -1.0] {
                    let bound = (hi - sign * bias) / (f * sigma);
                    if !kept(bound) {
                        continue;
                    }
                    rows.push(AgentRow {
                        agent: a,
                        limit: AgentLimit::Joint(q),
                        sign,
                        terms: agent
                            .contacts
                            .iter()
                            .zip(&cols)
                            .map(|(&i, c)| (i, c * (sign / sigma)))
                            .collect(),
                        bound,
                        scale: sigma,
                    });
                }
            }
        }
        rows
    }
}

/// The grasp matrix of a grasp, normalised, with its singular values.
#[derive(Clone, Debug)]
pub struct GraspMatrix {
    /// The 6 × k matrix: one column per unit contact wrench direction
    /// (normal, two tangents where μ > 0, a couple about the normal where
    /// soft with γ > 0), force rows first, torque rows about
    /// [`GraspMatrix::center`] divided by [`GraspMatrix::length`], so that
    /// its entries are dimensionless and its singular values do not depend
    /// on units.
    pub matrix: faer::Mat<Real>,
    /// Its singular values, largest first (six, or fewer if k < 6).
    pub singular_values: Vec<Real>,
    /// The numerical rank: singular values above [`RANK_RTOL`] times the largest.
    pub rank: usize,
    /// The torque reference point (m).
    pub center: Vector3,
    /// The length torques are divided by (m).
    pub length: Real,
}

/// Relative threshold on singular values for the numerical rank: a
/// singular value below 1e-9 of the largest is rounding error of entries
/// of order one.
pub const RANK_RTOL: Real = 1e-9;

/// The grasp matrix of `grasp` with torques about the contacts' centroid
/// divided by the problem's length scale ([`length_scale`] without a load),
/// with its singular values (computed with `faer`) and rank.
///
/// Columns use each model's friction as given (a contact with μ = 0
/// contributes only its normal column).
pub fn grasp_matrix(grasp: &Grasp) -> GraspMatrix {
    let center = grasp.centroid();
    grasp_matrix_about(grasp, &center, length_scale(grasp, &Wrench::ZERO))
}

/// The grasp matrix with torques about `center` (m) divided by `length` (m).
pub fn grasp_matrix_about(grasp: &Grasp, center: &Vector3, length: Real) -> GraspMatrix {
    let scaling = Scaling {
        center: *center,
        length,
        force: 1.0,
    };
    let mut cols: Vec<[Real; 6]> = Vec::with_capacity(4 * grasp.len());
    for c in grasp.contacts() {
        let sc = ScaledContact::unit(c, &scaling);
        let g = sc.columns();
        for k in 0..sc.kind.vars() {
            let col = g.column(sc.kind.local_index(k));
            cols.push([col[0], col[1], col[2], col[3], col[4], col[5]]);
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
        center: *center,
        length,
    }
}

//! Grasp quality metrics, as Dex-Net and GraspIt! report them.
//!
//! - **Ferrari–Canny ε** (C. Ferrari and J. Canny, *Planning optimal
//!   grasps*, ICRA 1992; GraspIt!'s `QualEpsilon`, A. Miller and P. Allen,
//!   IEEE RAM 11(4), 2004; Dex-Net's `ferrari_canny_L1`, J. Mahler et al.,
//!   RSS 2017): the radius of the largest origin-centred ball inside the
//!   grasp wrench space, with each cone linearised by [`MetricsSettings::cone_edges`]
//!   generators. L1: the space is the convex hull of every contact's
//!   generators (a unit sum of normal forces); L∞: the Minkowski sum over
//!   contacts of `conv({0} ∪ generators)` (a unit normal force at each).
//!   0 when the origin is not in the interior. Hulls are Qhull's (the
//!   `qhull` crate): C. B. Barber, D. P. Dobkin and H. Huhdanpaa, *The
//!   Quickhull algorithm for convex hulls*, ACM TOMS 22(4), 1996.
//! - **Volume** of the L1 hull (GraspIt!'s `QualVolume`).
//! - **Minimum singular value** of the grasp matrix and the **isotropy
//!   index**, smallest over largest (Z. Li and S. Sastry, *Task-oriented
//!   optimal grasping by multifingered robot hands*, IEEE J. Robotics and
//!   Automation 4(1), 1988; M. Roa and R. Suárez, *Grasp quality measures:
//!   review and performance*, Autonomous Robots 38, 2015, §3.1).
//! - **Wrench resistance**: the largest multiple of the external wrench
//!   held with a unit sum of normal forces on the exact cones (Dex-Net's
//!   `wrench_resistance`, here without linearisation): since holding `λ w`
//!   costs `λ` times holding `w`, it is `1 / Σ n*` with `Σ n*` the least
//!   normal-force sum that holds `w` (one cone program).
//!
//! Wrenches are taken with torques about the object-frame origin (put it at
//! the centre of mass, where these metrics are conventionally measured)
//! divided by [`MetricsSettings::torque_scale`], so that every metric is in
//! units of normal force (dimensionless per unit of it).

use qhull::Qh;

use crate::allocate::{Objective, Settings, Status, Task, allocate};
use crate::contact::{ContactModel, tangent_basis};
use crate::error::{InputError, InputErrorKind, check_positive};
use crate::grasp::Grasp;
use crate::math::{Real, Vector3};
use crate::scaled::{grasp_matrix_about, length_scale};
use crate::spatial::Wrench;

/// Generators per linearised cone unless a caller says otherwise.
pub const DEFAULT_CONE_EDGES: usize = 8;

/// The most generators per cone accepted.
pub const MAX_CONE_EDGES: usize = 64;

/// The most points of the L∞ space, `Π_i (1 + generators_i)`, handed to
/// Qhull unless [`MetricsSettings::linf_points`] says otherwise; more give
/// `epsilon_linf: null`. The sums are highly degenerate
/// (every contact's polygon repeated in parallel copies), and Qhull's
/// merging of coplanar facets in six dimensions is slow on them: measured
/// here, 0.32 s (the `cargo bench` median; about 0.55 s as one cold run)
/// for the 729 points of three point contacts with 8 edges,
/// 9 s for the 6561 of four.
pub const MAX_HULL_POINTS: usize = 1_000;

/// The largest [`MetricsSettings::linf_points`] accepted: a million points
/// of six numbers are 48 MB before Qhull's own structures (and hours of
/// its time); a larger setting is an input error, not an allocation that
/// aborts the process.
pub const MAX_LINF_POINTS: usize = 1_000_000;

/// A wrench in the metrics' coordinates: force (N per unit normal force)
/// and torque about the origin over the torque scale.
pub type Point6 = [Real; 6];

/// How the metrics are taken.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MetricsSettings {
    /// Generators per linearised friction cone (default
    /// [`DEFAULT_CONE_EDGES`]), from 3 to [`MAX_CONE_EDGES`].
    pub cone_edges: usize,
    /// The length (m) torques are divided by; `None` for [`torque_scale`]'s
    /// default, the contacts' spread about their centroid.
    pub torque_scale: Option<Real>,
    /// The friction margin `s`: every limit used at `(1 − s)` of its value.
    pub friction_margin: Real,
    /// The most points of the L∞ space to build (default
    /// [`MAX_HULL_POINTS`], at most [`MAX_LINF_POINTS`]; 0 never builds
    /// it): a grasp planner scoring many grasps may want ε (L1) without
    /// L∞'s cost.
    pub linf_points: usize,
}

impl Default for MetricsSettings {
    fn default() -> MetricsSettings {
        MetricsSettings {
            cone_edges: DEFAULT_CONE_EDGES,
            torque_scale: None,
            friction_margin: 0.0,
            linf_points: MAX_HULL_POINTS,
        }
    }
}

impl MetricsSettings {
    /// Checks the settings; fields named as in the CLI and Python options.
    pub fn validate(&self) -> Result<(), InputError> {
        if !(3..=MAX_CONE_EDGES).contains(&self.cone_edges) {
            return Err(InputError::new(
                "cone_edges",
                InputErrorKind::OutOfRange {
                    value: self.cone_edges,
                    min: 3,
                    max: MAX_CONE_EDGES,
                },
            ));
        }
        if self.linf_points > MAX_LINF_POINTS {
            return Err(InputError::new(
                "linf_points",
                InputErrorKind::OutOfRange {
                    value: self.linf_points,
                    min: 0,
                    max: MAX_LINF_POINTS,
                },
            ));
        }
        if let Some(l) = self.torque_scale {
            check_positive("torque_scale", l)?;
        }
        Task::default()
            .with_friction_margin(self.friction_margin)
            .validate()
    }
}

/// The quality metrics of a grasp, serialised as the `metrics` object of
/// the format's analysis.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct QualityMetrics {
    /// Ferrari–Canny ε with `Σ n_i ≤ 1`; 0 when the origin is not interior.
    pub epsilon_l1: Real,
    /// Ferrari–Canny ε with `n_i ≤ 1` at each contact; 0 when the origin is
    /// not interior; `None` past [`MetricsSettings::linf_points`].
    pub epsilon_linf: Option<Real>,
    /// The 6-D volume of the L1 hull (torques over the scale); 0 when it is
    /// not 6-dimensional. The same whatever point torques are taken about
    /// (the exact hull's, where it is simplicial; else a joggled hull's
    /// about the contacts' centroid).
    pub volume: Real,
    /// Generators per linearised cone.
    pub cone_edges: usize,
    /// The length torques were divided by (m).
    pub torque_scale: Real,
    /// The sixth largest singular value of the grasp matrix (torques about
    /// the origin over the scale; 0 with fewer than six columns).
    pub min_singular_value: Real,
    /// Smallest over largest singular value (0 with fewer than six columns).
    pub isotropy: Real,
    /// The largest `λ` such that `λ w_ext` is held with `Σ n_i ≤ 1` on the
    /// exact cones (friction margin applied; bounds and agents ignored); 0
    /// when no positive multiple can be; `None` when `w_ext` is zero or the
    /// solver could not tell.
    pub wrench_resistance: Option<Real>,
}

/// Why a metric could not be computed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MetricsError {
    /// Bad settings or load.
    #[error("{0}")]
    Input(#[from] InputError),
    /// Qhull refused a hull of points that span six dimensions.
    #[error("Qhull could not build the wrench hull: {0}")]
    Hull(String),
}

/// The torque scale `L` (m) the metrics use for `grasp` with `settings`:
/// the given one, else the contacts' spread about their centroid (the
/// definition Dex-Net and GraspIt! use, even where a soft finger's
/// torsional coefficient is larger); where they all coincide,
/// [`length_scale`] without a load (the largest torsional coefficient,
/// else 1 m).
pub fn torque_scale(grasp: &Grasp, settings: &MetricsSettings) -> Real {
    settings
        .torque_scale
        .unwrap_or_else(|| match grasp.spread() {
            spread if spread > 0.0 => spread,
            _ => length_scale(grasp, &Wrench::ZERO),
        })
}

/// Each contact's generator wrenches, torques about the origin over
/// `length`: `(ν + μ' e_k ; p × (ν + μ' e_k) / L)` for `edges` evenly
/// spaced unit tangents `e_k` (from the first vector of
/// [`tangent_basis`]), inscribed in the cone `μ' = (1 − s) μ`; a soft
/// contact adds `(ν ; (p × ν ± γ' ν) / L)`, `γ' = (1 − s) γ`; a
/// frictionless one has `(ν ; p × ν / L)` alone.
pub fn generators(grasp: &Grasp, edges: usize, length: Real, margin: Real) -> Vec<Vec<Point6>> {
    generators_about(grasp, edges, length, margin, &Vector3::zeros())
}

/// [`generators`] with torques about `center` (m) instead of the origin.
fn generators_about(
    grasp: &Grasp,
    edges: usize,
    length: Real,
    margin: Real,
    center: &Vector3,
) -> Vec<Vec<Point6>> {
    let point = |p: &Vector3, f: Vector3, couple: Vector3| -> Point6 {
        let t = ((p - center).cross(&f) + couple) / length;
        [f.x, f.y, f.z, t.x, t.y, t.z]
    };
    grasp
        .contacts()
        .iter()
        .map(|c| {
            let nu = c.normal.into_inner();
            let (mu, gamma) = c.model.limits(margin);
            let (e1, e2) = tangent_basis(&c.normal);
            let mut g = Vec::with_capacity(edges + 2);
            if matches!(c.model, ContactModel::Frictionless) || mu == 0.0 {
                g.push(point(&c.position, nu, Vector3::zeros()));
            } else {
                for k in 0..edges {
                    let a = 2.0 * std::f64::consts::PI * k as Real / edges as Real;
                    let f = nu + (e1 * a.cos() + e2 * a.sin()) * mu;
                    g.push(point(&c.position, f, Vector3::zeros()));
                }
            }
            if gamma > 0.0 {
                for s in [1.0, -1.0] {
                    g.push(point(&c.position, nu, nu * (s * gamma)));
                }
            }
            g
        })
        .collect()
}

/// A convex hull in six dimensions: its facets (outward unit normal `a`
/// and offset `b`, the facet's plane `a·x + b = 0`, the hull on `a·x + b ≤
/// 0`) and those facets that are simplices (their six vertices).
struct Hull {
    facets: Vec<(Point6, Real)>,
    /// The facets that are simplices (six vertices).
    simplices: Vec<[Point6; 6]>,
}

impl Hull {
    /// Whether every facet is a simplex (none merged from several).
    fn simplicial(&self) -> bool {
        self.simplices.len() == self.facets.len()
    }
}

/// The centroid of `points` (not empty).
fn mean(points: &[Point6]) -> Point6 {
    let n = points.len() as Real;
    std::array::from_fn(|k| points.iter().map(|p| p[k]).sum::<Real>() / n)
}

/// The affine rank of `points`: how many dimensions they span, to a
/// tolerance of 1e-10 of their size.
fn affine_rank(points: &[Point6]) -> usize {
    if points.len() < 2 {
        return 0;
    }
    let c = mean(points);
    let m = faer::Mat::from_fn(points.len(), 6, |i, k| points[i][k] - c[k]);
    let sv = m.singular_values().unwrap_or_default();
    let top = sv.iter().copied().fold(0.0, Real::max);
    sv.iter().filter(|s| **s > 1e-10 * top && **s > 0.0).count()
}

/// Qhull's hull of `points` (full-dimensional: the caller checks), for its
/// facet planes (ε). Qhull's default merging of coplanar facets keeps it
/// exact on these degenerate sets. Where it still meets a precision error
/// (a 5-finger hand with 34 cone edges did), the hull is built once more
/// joggled (`QJ`): every point moved at random by about 1e-11 of the
/// points' size, so the facets are simplicial and ε moves by about that
/// much.
fn hull(points: &[Point6]) -> Result<Hull, MetricsError> {
    hull_with(points, &[]).or_else(|_| hull_with(points, &["QJ"]))
}

/// [`hull`] with these Qhull options; an error is Qhull's first line.
fn hull_with(points: &[Point6], args: &[&str]) -> Result<Hull, MetricsError> {
    let fail = |e: &dyn std::fmt::Display| {
        let text = e.to_string();
        MetricsError::Hull(text.lines().next().unwrap_or_default().trim().to_string())
    };
    let qh = Qh::builder()
        .compute(true)
        .qhull_args(args)
        .map_err(|e| fail(&e))?
        .build_from_iter(points.iter().map(|p| p.to_vec()))
        .map_err(|e| fail(&e))?;
    let mut facets = Vec::new();
    let mut simplices = Vec::new();
    for f in qh.facets() {
        let (Some(normal), Some(vs)) = (f.normal(), f.vertices()) else {
            continue;
        };
        let mut a = [0.0; 6];
        a.copy_from_slice(&normal[..6]);
        facets.push((a, f.offset()));
        let corners: Vec<Point6> = vs
            .iter()
            .filter_map(|v| v.point().and_then(|p| p.get(..6)?.try_into().ok()))
            .collect();
        if let Ok(corners) = <[Point6; 6]>::try_from(corners) {
            simplices.push(corners);
        }
    }
    Ok(Hull { facets, simplices })
}

/// A facet closer to the origin than this fraction of the farthest point
/// passes through it: its distance is the rounding of the plane's offset.
const ON_A_FACET: Real = 1e-12;

/// The radius of the largest origin-centred ball inside the hull of
/// `points`: the least distance `−b` from the origin to a facet's plane, 0
/// when the origin is not strictly inside (a distance of rounding,
/// [`ON_A_FACET`] of the points' size, is the origin on a facet: grasps
/// that are not force closure got ε 1e-16).
fn inner_radius(h: &Hull, points: &[Point6]) -> Real {
    let size = points
        .iter()
        .map(|p| p.iter().map(|x| x * x).sum::<Real>().sqrt())
        .fold(0.0, Real::max);
    let r = h
        .facets
        .iter()
        .map(|(_, b)| -b)
        .fold(Real::INFINITY, Real::min);
    if r.is_finite() && r > ON_A_FACET * size {
        r
    } else {
        0.0
    }
}

/// The volume of the hull `h` of `points`, every facet a simplex: its
/// facets coned from the points' centroid, `Σ |det(v_k − c)| / 6!`. The
/// exact hull where it is simplicial, else the joggled one (`QJ`: the
/// points moved by about 1e-11 of their size, the volume by about 1e-9
/// relative). Not the merged hull triangulated (`Qt`): its simplices
/// overlapped on the polygons of 32 edges and more, and the volume came
/// out up to 4.6 % high.
fn volume(h: &Hull, points: &[Point6]) -> Real {
    let c = mean(points);
    h.simplices
        .iter()
        .map(|s| {
            let m = nalgebra::Matrix6::from_fn(|r, k| s[k][r] - c[r]);
            m.determinant().abs()
        })
        .sum::<Real>()
        / 720.0
}

/// ε (L∞): the Minkowski sum over contacts of `conv({0} ∪ G_i)`; `None`
/// past `limit` points.
fn linf(per_contact: &[Vec<Point6>], limit: usize) -> Result<Option<Real>, MetricsError> {
    let count = per_contact
        .iter()
        .try_fold(1usize, |n, g| n.checked_mul(g.len() + 1));
    if count.is_none_or(|n| n > limit) {
        return Ok(None);
    }
    let mut sum: Vec<Point6> = vec![[0.0; 6]];
    for g in per_contact {
        let mut next = Vec::with_capacity(sum.len() * (g.len() + 1));
        for s in &sum {
            next.push(*s);
            for p in g {
                next.push(std::array::from_fn(|k| s[k] + p[k]));
            }
        }
        sum = next;
    }
    if affine_rank(&sum) < 6 {
        return Ok(Some(0.0));
    }
    Ok(Some(inner_radius(&hull(&sum)?, &sum)))
}

/// The quality metrics of `grasp`, with `external` (N, N·m about the
/// origin, applied by the world) for the wrench resistance, following the
/// definitions of the module documentation and the format's "Grasp
/// quality metrics".
///
/// ```
/// use screwgrasp::{Contact, Grasp, Vector3, Wrench};
/// use screwgrasp::metrics::{MetricsSettings, quality_metrics};
/// // Two point contacts cannot resist a torque about the line joining
/// // them: no force closure, ε = 0.
/// let pinch = Grasp::new(vec![
///     Contact::point(Vector3::new(0.05, 0.0, 0.0), Vector3::new(-1.0, 0.0, 0.0), 0.5)?,
///     Contact::point(Vector3::new(-0.05, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0), 0.5)?,
/// ])?;
/// let gravity = Wrench::new(Vector3::new(0.0, 0.0, -9.81), Vector3::zeros());
/// let m = quality_metrics(&pinch, &gravity, &MetricsSettings::default())?;
/// assert_eq!(m.epsilon_l1, 0.0);
/// // Held with Σ n = 9.81 / 0.5: a unit normal sum holds 0.051 of it.
/// assert!((m.wrench_resistance.unwrap() - 0.5 / 9.81).abs() < 1e-7);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn quality_metrics(
    grasp: &Grasp,
    external: &Wrench,
    settings: &MetricsSettings,
) -> Result<QualityMetrics, MetricsError> {
    settings.validate()?;
    external.validate()?;
    let length = torque_scale(grasp, settings);
    let per_contact = generators(grasp, settings.cone_edges, length, settings.friction_margin);
    let all: Vec<Point6> = per_contact.iter().flatten().copied().collect();
    let exact = if affine_rank(&all) < 6 {
        None
    } else {
        Some(hull(&all)?)
    };
    let epsilon_l1 = exact.as_ref().map_or(0.0, |h| inner_radius(h, &all));
    let volume = match &exact {
        Some(h) if h.simplicial() => volume(h, &all),
        _ => {
            // The joggled hull, with torques about the contacts' centroid:
            // the volume does not depend on the point torques are taken
            // about (moving it is a shear of determinant 1), but its
            // rounding does: about the origin of a grasp 10 km away the
            // hull lost a dimension to the rank test and its volume was 0.
            let centred: Vec<Point6> = generators_about(
                grasp,
                settings.cone_edges,
                length,
                settings.friction_margin,
                &grasp.centroid(),
            )
            .into_iter()
            .flatten()
            .collect();
            if affine_rank(&centred) < 6 {
                0.0
            } else {
                volume(&hull_with(&centred, &["QJ"])?, &centred)
            }
        }
    };
    let epsilon_linf = linf(&per_contact, settings.linf_points)?;
    let gm = grasp_matrix_about(grasp, &Vector3::zeros(), length);
    let sv = &gm.singular_values;
    let min_singular_value = if gm.matrix.ncols() >= 6 {
        sv.get(5).copied().unwrap_or(0.0)
    } else {
        0.0
    };
    let top = sv.first().copied().unwrap_or(0.0);
    let isotropy = if top > 0.0 {
        min_singular_value / top
    } else {
        0.0
    };
    Ok(QualityMetrics {
        epsilon_l1,
        epsilon_linf,
        volume,
        cone_edges: settings.cone_edges,
        torque_scale: length,
        min_singular_value,
        isotropy,
        wrench_resistance: wrench_resistance(grasp, external, settings.friction_margin),
    })
}

/// `1 / Σ n*`, `Σ n*` the least normal-force sum holding `external` on the
/// grasp without bounds or agents (0 when it cannot be held; `None` for a
/// zero load or a solver failure).
fn wrench_resistance(grasp: &Grasp, external: &Wrench, margin: Real) -> Option<Real> {
    if external.amax() == 0.0 {
        return None;
    }
    let free = grasp.relaxed();
    let task = Task::new(Objective::MinNormalSum).with_friction_margin(margin);
    let a = allocate(&free, external, &task, &Settings::default()).ok()?;
    match a.status {
        Status::Optimal(o) if o.objective_value > 0.0 => Some(1.0 / o.objective_value),
        Status::Infeasible(_) => Some(0.0),
        _ => None,
    }
}

//! The analyses behind `screwgrasp analyze` and `locate`, as data (the
//! JSON objects those commands print with `--json`), so that the command
//! line, the library and the Python package share one implementation.

use serde::Serialize;

use super::rank::{RankedOut, RankingOut};
use super::types::Problem;
use crate::allocate::{AllocateError, Settings, force_closure, min_friction_for_closure};
use crate::closed_form::{
    FrictionBasis, ThirdContactError, bracket_axis, expand_wrench, locate_third_contact,
};
use crate::contact::Contact;
use crate::error::{InputError, InputErrorKind};
use crate::grasp::Grasp;
use crate::math::{Real, Vector3};
use crate::metrics::{MetricsError, MetricsSettings, QualityMetrics, quality_metrics};
use crate::scaled::grasp_matrix;
use crate::screw::Screw;

/// The grasp matrix's numerical rank and singular values (torque rows
/// about the contacts' centroid over the length scale: dimensionless).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GraspMatrixOut {
    /// Singular values above 1e-9 of the largest.
    pub rank: usize,
    /// Largest first.
    pub singular_values: Vec<Real>,
    /// The torque reference: the contacts' centroid (m).
    pub center: [Real; 3],
    /// Torque rows are divided by this length (m).
    pub length_scale: Real,
}

/// Force closure ([`crate::allocate::force_closure`]).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ClosureOut {
    /// Whether every wrench can be resisted.
    pub is_force_closure: bool,
    /// The internal-force margin, when closed.
    pub margin: Option<Real>,
}

/// The §5 basis and §4 multipliers; screws as `[ω; moment about origin]`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ClosedFormOut {
    /// `ok`, or why the §5 basis does not exist (a code).
    pub status: &'static str,
    /// `p`, where the three tangent planes meet (m).
    pub tangent_point: Option<[Real; 3]>,
    /// `ξ_i`, the lines through `p` and `p_i`.
    pub xi: Option<Vec<[Real; 6]>>,
    /// `η_i`.
    pub eta: Option<Vec<[Real; 6]>>,
    /// `Σ_i`, the sides opposite `p_i`.
    pub sigma: Option<Vec<[Real; 6]>>,
    /// `S_i = Π_j ∩ Π_k`.
    pub s: Option<Vec<[Real; 6]>>,
    /// §4: `[x_i, y_i]` of `−w_ext` over the normal lines (eq. 9).
    pub dual_multipliers: Option<Vec<[Real; 2]>>,
    /// Largest off-diagonal Klein form over the largest diagonal one.
    pub biorthogonality: Option<Real>,
    /// [`FrictionBasis::conditioning`].
    pub conditioning: Option<Real>,
}

/// `screwgrasp analyze --json`: the grasp itself, independent of any load's
/// optimisation.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AnalysisOut {
    /// Echoed from the problem.
    pub name: Option<String>,
    /// The number of contacts.
    pub contacts: usize,
    /// Its grasp matrix.
    pub grasp_matrix: GraspMatrixOut,
    /// Force closure.
    pub force_closure: ClosureOut,
    /// The least μ (every point and soft contact) for closure, if any up
    /// to 1e4.
    pub min_friction_for_closure: Option<Real>,
    /// For three contacts: the paper's closed forms.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub closed_form: Option<ClosedFormOut>,
    /// The quality metrics (the format's "Grasp quality metrics").
    pub metrics: QualityMetrics,
}

fn screws(s: &[Screw; 3]) -> Vec<[Real; 6]> {
    s.iter()
        .map(|x| {
            let v = x.to_vector6();
            [v[0], v[1], v[2], v[3], v[4], v[5]]
        })
        .collect()
}

fn closed_form(p: &Problem) -> Option<ClosedFormOut> {
    let &[a, b, c] = p.grasp.contacts() else {
        return None;
    };
    let cs = [a, b, c];
    let lines = cs.map(|c| c.normal_line());
    let multipliers = expand_wrench(&-Screw::from(p.external), &lines)
        .ok()
        .map(|f| f.iter().map(|d| [d.re, d.du]).collect());
    Some(
        match FrictionBasis::new(cs.map(|c| c.position), cs.map(|c| c.normal)) {
            Ok(basis) => {
                let m = basis.klein_matrix();
                let diag = (0..6).map(|i| m[(i, i)].abs()).fold(0.0, Real::max);
                let off = (0..6)
                    .flat_map(|r| (0..6).map(move |c| (r, c)))
                    .filter(|(r, c)| r != c)
                    .map(|(r, c)| m[(r, c)].abs())
                    .fold(0.0, Real::max);
                let t = basis.tangent_point;
                ClosedFormOut {
                    status: "ok",
                    tangent_point: Some([t.x, t.y, t.z]),
                    xi: Some(screws(&basis.xi)),
                    eta: Some(screws(&basis.eta)),
                    sigma: Some(screws(&basis.sigma)),
                    s: Some(screws(&basis.s)),
                    dual_multipliers: multipliers,
                    biorthogonality: Some(off / diag),
                    conditioning: Some(basis.conditioning),
                }
            }
            Err(e) => ClosedFormOut {
                status: e.code(),
                tangent_point: None,
                xi: None,
                eta: None,
                sigma: None,
                s: None,
                dual_multipliers: multipliers,
                biorthogonality: None,
                conditioning: None,
            },
        },
    )
}

/// The axis of the Lie bracket `[F1, F2]` (§3).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AxisOut {
    /// A point on it (m, object frame).
    pub point: [Real; 3],
    /// Its unit direction.
    pub direction: [Real; 3],
}

/// One place where the axis meets the object's surface.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CandidateOut {
    /// The contact point (m).
    pub position: [Real; 3],
    /// The inward surface normal there.
    pub normal: [Real; 3],
    /// The direction a push along the axis takes, into the object.
    pub push_direction: [Real; 3],
    /// The least μ for which that push stays in the contact's cone (the
    /// tangent of its angle to the normal).
    pub friction_needed: Real,
    /// Whether the three-contact grasp with this third contact is force
    /// closure.
    pub force_closure: bool,
    /// Given a load (a non-zero `external_wrench`, or a `disturbance`): the
    /// three-contact grasp's worst-case objective over it, from the
    /// ranking of all candidates (`place` 1 needs the least); else null.
    pub allocation: Option<RankedOut>,
}

/// `screwgrasp locate --json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LocateOut {
    /// `ok`, `parallel_wrenches`, `coincident_lines` or `axis_misses_object`.
    pub outcome: &'static str,
    /// The bracket's axis, when it has one.
    pub axis: Option<AxisOut>,
    /// Where it meets the surface.
    pub candidates: Vec<CandidateOut>,
    /// Given a load: the index of the candidate that needs the least
    /// worst-case objective (null without a load, or if none holds it).
    pub least_force: Option<usize>,
    /// Given a load: the programs the ranking solved.
    pub programs_solved: Option<usize>,
}

fn a3(v: &Vector3) -> [Real; 3] {
    [v.x, v.y, v.z]
}

impl AnalysisOut {
    /// The analysis of a problem's grasp: its grasp matrix (rank and
    /// singular values, torques about the contacts' centroid over the
    /// length scale), force closure and its margin, the least friction for
    /// closure, and for three contacts the paper's closed forms (§4
    /// multipliers of the load, eqs. 9–11; the §5 basis, eqs. 12–13), and the
    /// quality metrics with `metrics` (its friction margin replaced by the
    /// file's).
    pub fn new(p: &Problem, metrics: &MetricsSettings) -> Result<AnalysisOut, MetricsError> {
        let metrics = quality_metrics(
            &p.grasp,
            &p.external,
            &MetricsSettings {
                friction_margin: p.task.friction_margin,
                ..*metrics
            },
        )?;
        let settings = Settings::default();
        let gm = grasp_matrix(&p.grasp);
        let fc = force_closure(&p.grasp, &settings);
        Ok(AnalysisOut {
            name: p.name.clone(),
            contacts: p.grasp.len(),
            grasp_matrix: GraspMatrixOut {
                rank: gm.rank,
                singular_values: gm.singular_values.clone(),
                center: a3(&gm.center),
                length_scale: gm.length,
            },
            force_closure: ClosureOut {
                is_force_closure: fc.is_force_closure,
                margin: fc.margin,
            },
            min_friction_for_closure: min_friction_for_closure(&p.grasp, &settings),
            closed_form: closed_form(p),
            metrics,
        })
    }
}

/// With a load (a non-zero `external_wrench` or a `disturbance`), ranks
/// the three-contact grasps (`grasps`, each with its candidate's index) by
/// their worst-case objective with the family machinery, and fills each
/// candidate's `allocation`: the least-force candidate's index and the
/// programs solved (with `settings`). The file's agents are not carried over (their contact
/// indices are the file's, not the new grasp's). A ranking that cannot
/// start (an invalid disturbance cannot reach here: the file was read)
/// leaves every `allocation` null.
fn rank_candidates(
    p: &Problem,
    grasps: Vec<(usize, Grasp)>,
    candidates: &mut [CandidateOut],
    settings: &Settings,
) -> Result<(Option<usize>, Option<usize>), AllocateError> {
    if (p.external.amax() == 0.0 && p.disturbance.is_none()) || grasps.is_empty() {
        return Ok((None, None));
    }
    let order: Vec<usize> = grasps.iter().map(|(k, _)| *k).collect();
    let problems: Vec<(String, Problem)> = grasps
        .into_iter()
        .map(|(k, grasp)| {
            let q = Problem {
                name: None,
                grasp,
                external: p.external,
                task: p.task,
                object: None,
                disturbance: p.disturbance.clone(),
            };
            (format!("candidate {k}"), q)
        })
        .collect();
    // A ranking that cannot start is the caller's to hear of (`--path
    // screw` on candidates it does not apply to), not a silent null.
    let ranking = RankingOut::new(&problems, settings)?;
    // Each ranked entry's `index` is into `problems`, whose order is
    // `order`'s: the candidates' own indices.
    let best = ranking
        .candidates
        .first()
        .filter(|r| r.status == "optimal")
        .and_then(|r| order.get(r.index).copied());
    for r in ranking.candidates {
        if let Some(c) = order.get(r.index).and_then(|&k| candidates.get_mut(k)) {
            c.allocation = Some(r);
        }
    }
    Ok((best, Some(ranking.programs_solved)))
}

/// The template of `locate`'s third finger: the grasp's third contact (its
/// model and its normal-force bounds; the bounds were once dropped, and a
/// candidate that could not be held within them was ranked as held), or
/// without one the first contact's model, unbounded. `None` for a grasp of
/// no contacts. Its position and normal are the template's, not a
/// candidate's.
pub fn third_finger(grasp: &Grasp) -> Option<Contact> {
    let cs = grasp.contacts();
    cs.get(2).copied().or_else(|| {
        cs.first().map(|c| Contact {
            min_normal_force: 0.0,
            max_normal_force: None,
            ..*c
        })
    })
}

impl LocateOut {
    /// Where a third contact should go (§3): the axis of the Lie bracket
    /// `[F1, F2]` of the first two contacts' normal lines, where it meets
    /// the problem's `object`, and whether each resulting three-contact
    /// grasp is force closure (the third finger with the model and the
    /// normal-force bounds of the file's third contact if it has one, else
    /// the first's model, unbounded). Given a load
    /// (a non-zero `external_wrench` or a `disturbance`) each candidate
    /// grasp is ranked by its worst-case objective ([`RankingOut`]), and
    /// the least is marked, solved with `settings`. Errors: no `object`,
    /// or fewer than two contacts.
    pub fn new(p: &Problem, settings: &Settings) -> Result<LocateOut, AllocateError> {
        let Some(shape) = &p.object else {
            return Err(AllocateError::Input(InputError::new(
                "object",
                InputErrorKind::NeededFor {
                    purpose: "locate (the object's surface: a sphere, ellipsoid, box or cylinder)",
                },
            )));
        };
        let cs = p.grasp.contacts();
        if cs.len() < 2 {
            return Err(AllocateError::Input(InputError::new(
                "contacts",
                InputErrorKind::TooFew {
                    found: cs.len(),
                    min: 2,
                    purpose: "locate (the first two contacts' normal lines)",
                },
            )));
        }
        let (f1, f2) = (cs[0].normal_line(), cs[1].normal_line());
        let template = third_finger(&p.grasp).unwrap_or(cs[0]);
        let result = match locate_third_contact(&f1, &f2, shape) {
            Ok(third) => {
                let mut grasps = Vec::new();
                let mut candidates: Vec<CandidateOut> = third
                    .candidates
                    .iter()
                    .enumerate()
                    .map(|(k, c)| {
                        let grasp = Contact::new(c.position, c.normal.into_inner(), template.model)
                            .and_then(|third| {
                                third.with_normal_force_bounds(
                                    template.min_normal_force,
                                    template.max_normal_force,
                                )
                            })
                            .and_then(|third| Grasp::new(vec![cs[0], cs[1], third]));
                        let closes = grasp
                            .as_ref()
                            .is_ok_and(|g| force_closure(g, &Settings::default()).is_force_closure);
                        if let Ok(g) = grasp {
                            grasps.push((k, g));
                        }
                        CandidateOut {
                            position: a3(&c.position),
                            normal: a3(&c.normal),
                            push_direction: a3(&c.push_direction),
                            friction_needed: c.friction_needed,
                            force_closure: closes,
                            allocation: None,
                        }
                    })
                    .collect();
                let (least_force, programs_solved) =
                    rank_candidates(p, grasps, &mut candidates, settings)?;
                LocateOut {
                    outcome: "ok",
                    axis: Some(AxisOut {
                        point: a3(&third.axis.point),
                        direction: a3(&third.axis.direction),
                    }),
                    candidates,
                    least_force,
                    programs_solved,
                }
            }
            Err(ThirdContactError::ParallelWrenches { .. }) => LocateOut {
                outcome: "parallel_wrenches",
                axis: None,
                candidates: Vec::new(),
                least_force: None,
                programs_solved: None,
            },
            Err(ThirdContactError::CoincidentLines) => LocateOut {
                outcome: "coincident_lines",
                axis: None,
                candidates: Vec::new(),
                least_force: None,
                programs_solved: None,
            },
            Err(ThirdContactError::AxisMissesObject) => LocateOut {
                outcome: "axis_misses_object",
                axis: bracket_axis(&f1, &f2).ok().map(|(_, a)| AxisOut {
                    point: a3(&a.point),
                    direction: a3(&a.direction),
                }),
                candidates: Vec::new(),
                least_force: None,
                programs_solved: None,
            },
        };
        Ok(result)
    }
}

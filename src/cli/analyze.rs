//! `screwgrasp analyze`: the grasp itself, independent of optimisation.

use std::path::PathBuf;

use screwgrasp::allocate::{Settings, force_closure, min_friction_for_closure};
use screwgrasp::closed_form::{FrictionBasis, expand_wrench};
use screwgrasp::problem::Problem;
use screwgrasp::{Real, Screw, grasp_matrix};
use serde::Serialize;

use super::table::{num, vec3};
use super::{Exit, Failure, Out, read_problem, shown};

/// Analyse a grasp: rank and singular values of its grasp matrix, force
/// closure and its margin, the least friction for closure, and for three
/// contacts the paper's closed forms.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Examples:\n  screwgrasp analyze problems/tripod_sphere.json\n  screwgrasp analyze problems/form_closure_frictionless.json --json"
)]
pub struct Args {
    /// The problem file (JSON, format 1).
    file: PathBuf,
    /// Print the analysis as JSON.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct GraspMatrixOut {
    rank: usize,
    singular_values: Vec<Real>,
    /// The torque reference: the contacts' centroid (m).
    center: [Real; 3],
    /// Torque rows are divided by this length (m).
    length_scale: Real,
}

#[derive(Serialize)]
struct ClosureOut {
    is_force_closure: bool,
    margin: Option<Real>,
}

/// The §5 basis and §4 multipliers; screws as `[ω; moment about origin]`.
#[derive(Serialize)]
struct ClosedFormOut {
    status: &'static str,
    tangent_point: Option<[Real; 3]>,
    xi: Option<Vec<[Real; 6]>>,
    eta: Option<Vec<[Real; 6]>>,
    sigma: Option<Vec<[Real; 6]>>,
    s: Option<Vec<[Real; 6]>>,
    dual_multipliers: Option<Vec<[Real; 2]>>,
    /// Largest off-diagonal Klein form over the largest diagonal one.
    biorthogonality: Option<Real>,
    conditioning: Option<Real>,
}

#[derive(Serialize)]
struct AnalysisOut {
    name: Option<String>,
    contacts: usize,
    grasp_matrix: GraspMatrixOut,
    force_closure: ClosureOut,
    min_friction_for_closure: Option<Real>,
    #[serde(skip_serializing_if = "Option::is_none")]
    closed_form: Option<ClosedFormOut>,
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

pub fn run(args: Args) -> Result<Exit, Failure> {
    let p = read_problem(&args.file)?;
    let settings = Settings::default();
    let gm = grasp_matrix(&p.grasp);
    let fc = force_closure(&p.grasp, &settings);
    let analysis = AnalysisOut {
        name: p.name.clone(),
        contacts: p.grasp.len(),
        grasp_matrix: GraspMatrixOut {
            rank: gm.rank,
            singular_values: gm.singular_values.clone(),
            center: [gm.center.x, gm.center.y, gm.center.z],
            length_scale: gm.length,
        },
        force_closure: ClosureOut {
            is_force_closure: fc.is_force_closure,
            margin: fc.margin,
        },
        min_friction_for_closure: min_friction_for_closure(&p.grasp, &settings),
        closed_form: closed_form(&p),
    };
    let mut out = Out::new();
    if args.json {
        out.json(&analysis)?;
        out.flush()?;
        return Ok(Exit::Done);
    }
    if let Some(name) = &p.name {
        out.line(name)?;
    }
    out.line(format!("  file              {}", shown(&args.file)))?;
    out.line(format!("  contacts          {}", p.grasp.len()))?;
    let sv: Vec<String> = gm.singular_values.iter().map(|s| num(*s)).collect();
    out.line(format!(
        "  grasp matrix      rank {} of 6; singular values {}",
        gm.rank,
        sv.join(", ")
    ))?;
    out.line(format!(
        "                    (torques about the contacts' centroid {} m, divided by {} m)",
        vec3(&gm.center),
        num(gm.length)
    ))?;
    let margin = fc.margin.map(num).unwrap_or_else(|| "none".to_string());
    out.line(format!(
        "  force closure     {} (internal-force margin {margin})",
        if fc.is_force_closure { "yes" } else { "no" }
    ))?;
    out.line(match analysis.min_friction_for_closure {
        Some(0.0) => "  least friction    0: closed without friction".to_string(),
        Some(mu) if mu < 1e-6 => {
            "  least friction    any μ > 0 closes it (but not μ = 0)".to_string()
        }
        Some(mu) => format!(
            "  least friction    μ > {} closes it (every point and soft contact at that μ)",
            num(mu)
        ),
        None => "  least friction    no friction up to 1e4 closes it".to_string(),
    })?;
    if let Some(cf) = &analysis.closed_form {
        out.line("")?;
        out.line("  the paper's closed forms (three contacts)")?;
        if let Some(m) = &cf.dual_multipliers {
            for (i, d) in m.iter().enumerate() {
                out.line(format!(
                    "    f̂_{} = {} + ε {}   (normal force {} N, couple {} N·m)",
                    i + 1,
                    num(d[0]),
                    num(d[1]),
                    num(d[0]),
                    num(d[1])
                ))?;
            }
        } else {
            out.line("    section 4 expansion: none (the normals are coplanar)")?;
        }
        match (cf.status, cf.tangent_point) {
            ("ok", Some(t)) => {
                out.line(format!(
                    "    tangent planes meet at p = ({}, {}, {}) m",
                    num(t[0]),
                    num(t[1]),
                    num(t[2])
                ))?;
                out.line(format!(
                    "    bi-orthogonality: largest off-diagonal Klein form {:.1e} of the diagonal; conditioning {}",
                    cf.biorthogonality.unwrap_or(Real::NAN),
                    num(cf.conditioning.unwrap_or(Real::NAN))
                ))?;
            }
            (status, _) => out.line(format!("    section 5 basis: none ({status})"))?,
        }
    }
    out.flush()?;
    Ok(Exit::Done)
}

//! `screwgrasp check`: judge contact forces from anywhere against a problem.

use std::path::PathBuf;

use screwgrasp::allocate::{ContactForce, EQUILIBRIUM_TOL, check_forces};
use screwgrasp::problem::{CheckOut, contact_forces_from_json, read_limited};
use screwgrasp::{Problem, Wrench};

use super::table::num;
use super::{Exit, Failure, Out, read_problem, shown};

/// Check contact forces against a problem as every answer of `solve` is
/// checked: equilibrium with the file's `external_wrench` (with a
/// disturbance, the solution's `worst_case.load`), every friction cone
/// (reduced by its `friction_margin`), the normal-force bounds and the
/// agents' limits. SOLUTION is a solution object (`solve --json`'s, or
/// another solver's or a simulator's) of which only `contacts[i].force`
/// (N, object frame, applied by the finger to the object),
/// `contacts[i].torsion` (N·m, default 0) and `worst_case.load` are read.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Example:\n  screwgrasp solve problems/tripod_sphere.json --json > s.json\n  screwgrasp check problems/tripod_sphere.json s.json\n\nWith a disturbance, the forces answer the solution's worst_case.load, which must be one of the set's loads.\nExit code 0 when the forces hold, 1 when they do not, 2 for invalid input."
)]
pub struct Args {
    /// The problem file (JSON, format 1).
    problem: PathBuf,
    /// The solution file (JSON): the forces to check.
    solution: PathBuf,
    /// Print the check as JSON (`passes`, `tolerance`,
    /// `balance_to_rounding`, `residual`, `equilibrium`, `cone`, `agents`,
    /// `force_scale`, `load_scale`, `length_scale`).
    #[arg(long)]
    json: bool,
    /// The relative tolerance of every test: the allocator holds its own
    /// answers to 1e-9; a simulator's forces may balance only to 1e-6.
    #[arg(long, default_value_t = EQUILIBRIUM_TOL, allow_negative_numbers = true)]
    tolerance: f64,
}

pub fn run(args: Args) -> Result<Exit, Failure> {
    screwgrasp::error::check_nonnegative("--tolerance", args.tolerance)
        .map_err(|e| Failure::Input(e.to_string()))?;
    let p = read_problem(&args.problem)?;
    let file = shown(&args.solution);
    let refuse = |what: String| Failure::Input(format!("{file}: {what}"));
    let text = read_limited(&args.solution).map_err(refuse)?;
    let given =
        contact_forces_from_json(&text, p.grasp.len()).map_err(|e| refuse(e.to_string()))?;
    let load = answered_load(&p, given.load).map_err(refuse)?;
    let margin = p.task.friction_margin;
    let forces: Vec<ContactForce> = p
        .grasp
        .contacts()
        .iter()
        .zip(given.contacts)
        .map(|(c, (f, tau))| ContactForce::at(c, f, tau, margin))
        .collect();
    let check = check_forces(&p.grasp, &load, margin, &forces);
    let report = CheckOut::of(&check, args.tolerance);
    let holds = report.passes;
    let mut out = Out::new();
    if args.json {
        out.json(&report)?;
    } else {
        let amplification = check.force_scale / check.load_scale;
        let verdict = match (holds, report.balance_to_rounding) {
            (false, _) => "the forces do not hold".to_string(),
            (true, false) => "the forces hold".to_string(),
            (true, true) => format!(
                "the forces hold to the rounding of forces {} times the load (their balance cannot be judged finer)",
                num(amplification)
            ),
        };
        let tol = args.tolerance;
        out.line(format!("{file}: {verdict}"))?;
        out.line(format!(
            "  residual     {} (largest component of Σ w_i + w_ext, N or N·m)",
            num(check.residual)
        ))?;
        out.line(format!(
            "  equilibrium  {} of the load's force scale {} N, or of larger forces' rounding (at most {tol:e})",
            num(check.equilibrium),
            num(check.load_scale)
        ))?;
        out.line(format!(
            "  cones        {} (cones, bounds, tangency; at most {tol:e})",
            num(check.cone)
        ))?;
        out.line(format!(
            "  agents       {} (agents' limits; at most {tol:e})",
            num(check.agents)
        ))?;
        if amplification > 10.0 {
            out.line(format!(
                "  note: the forces reach {} times the load; cones and limits are judged against the largest, {} N",
                num(amplification),
                num(check.force_scale)
            ))?;
        }
    }
    out.flush()?;
    Ok(if holds { Exit::Done } else { Exit::Rejected })
}

/// The load the forces answer: the problem's `external_wrench`, or with a
/// disturbance the solution's `worst_case.load`, which must be one of the
/// set's loads (a vertex of its box or a listed wrench, to 1e-9 of its
/// size).
fn answered_load(p: &Problem, given: Option<Wrench>) -> Result<Wrench, String> {
    let Some(d) = &p.disturbance else {
        return match given {
            Some(load) if load != p.external => Err(
                "worst_case.load: the problem has no disturbance, and this is not its external_wrench"
                    .to_string(),
            ),
            _ => Ok(p.external),
        };
    };
    let Some(load) = given else {
        return Err(
            "worst_case.load: missing (the problem has a disturbance: which load do the forces answer?)"
                .to_string(),
        );
    };
    let size = load.force.amax().max(load.torque.amax());
    let member = d.loads(&p.external).into_iter().any(|w| {
        (w.force - load.force)
            .amax()
            .max((w.torque - load.torque).amax())
            <= 1e-9 * size
    });
    if member {
        Ok(load)
    } else {
        Err("worst_case.load: not one of the problem's loads (a vertex of its disturbance box or a listed wrench)".to_string())
    }
}

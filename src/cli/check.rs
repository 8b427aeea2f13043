//! `screwgrasp check`: judge contact forces from anywhere against a problem.

use std::path::PathBuf;

use screwgrasp::allocate::{CONE_TOL, ContactForce, EQUILIBRIUM_TOL, check_forces};
use screwgrasp::problem::{contact_forces_from_json, read_limited};

use super::{Exit, Failure, Out, read_problem, shown};

/// Check contact forces against a problem as every answer of `solve` is
/// checked: equilibrium with the file's `external_wrench`, every friction
/// cone (reduced by its `friction_margin`), the normal-force bounds and the
/// agents' limits. SOLUTION is a solution object (`solve --json`'s, or
/// another solver's or a simulator's) of which only `contacts[i].force`
/// (N, object frame, applied by the finger to the object) and
/// `contacts[i].torsion` (N·m, default 0) are read.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Example:\n  screwgrasp solve problems/tripod_sphere.json --json > s.json\n  screwgrasp check problems/tripod_sphere.json s.json\n\nA disturbance in the problem is not read: the forces answer its external_wrench.\nExit code 0 when the forces hold, 1 when they do not, 2 for invalid input."
)]
pub struct Args {
    /// The problem file (JSON, format 1).
    problem: PathBuf,
    /// The solution file (JSON): the forces to check.
    solution: PathBuf,
    /// Print the check as JSON (`passes`, `residual`, `equilibrium`,
    /// `cone`, `agents`, `force_scale`, `length_scale`).
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> Result<Exit, Failure> {
    let p = read_problem(&args.problem)?;
    let file = shown(&args.solution);
    let text = read_limited(&args.solution).map_err(|e| Failure::Input(format!("{file}: {e}")))?;
    let forces = contact_forces_from_json(&text, p.grasp.len())
        .map_err(|e| Failure::Input(format!("{file}: {e}")))?;
    let margin = p.task.friction_margin;
    let forces: Vec<ContactForce> = p
        .grasp
        .contacts()
        .iter()
        .zip(forces)
        .map(|(c, (f, tau))| ContactForce::at(c, f, tau, margin))
        .collect();
    let check = check_forces(&p.grasp, &p.external, margin, &forces);
    let mut out = Out::new();
    if args.json {
        out.json(&serde_json::json!({
            "passes": check.passes(),
            "residual": check.residual,
            "equilibrium": check.equilibrium,
            "cone": check.cone,
            "agents": check.agents,
            "force_scale": check.force_scale,
            "length_scale": check.length_scale,
        }))?;
    } else {
        let verdict = if check.passes() {
            "the forces hold"
        } else {
            "the forces do not hold"
        };
        out.line(format!("{file}: {verdict}"))?;
        out.line(format!(
            "  residual     {:.3e} (largest component of Σ w_i + w_ext, N or N·m)",
            check.residual
        ))?;
        out.line(format!(
            "  equilibrium  {:.3e} of the force scale {:.5} N (at most {EQUILIBRIUM_TOL:e})",
            check.equilibrium, check.force_scale
        ))?;
        out.line(format!(
            "  cones        {:.3e} (cones, bounds, tangency; at most {CONE_TOL:e})",
            check.cone
        ))?;
        out.line(format!(
            "  agents       {:.3e} (agents' limits; at most {CONE_TOL:e})",
            check.agents
        ))?;
    }
    out.flush()?;
    Ok(if check.passes() {
        Exit::Done
    } else {
        Exit::Rejected
    })
}

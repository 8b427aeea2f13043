//! `screwgrasp locate`: where a third contact should go (§3 of the paper).

use std::path::PathBuf;

use screwgrasp::problem::{LocateOut, third_finger};
use screwgrasp::{Contact, ContactModel};

use super::io::one_line;
use super::table::{num, vec3, worst_value};
use super::{Exit, Failure, Out, SolverArgs, allocate_failure, read_problem, shown};

/// Locate a third contact: the axis of the Lie bracket [F1, F2] of the first
/// two contacts' normal lines, where it meets the file's `object`, and
/// whether each resulting three-contact grasp is force closure. Given a
/// load (a non-zero `external_wrench`, or a `disturbance`), each candidate
/// grasp is allocated against it (the worst case over the set) and the one
/// that needs the least force is marked.
///
/// The third finger is given the model and the normal-force bounds of the
/// file's third contact if it has one, else the model of the first
/// (unbounded).
#[derive(clap::Args, Debug)]
#[command(after_help = "Example:\n  screwgrasp locate problems/locate_third_finger.json --json")]
pub struct Args {
    /// The problem file; it needs an `object` and at least two contacts.
    file: PathBuf,
    /// Print the result as JSON.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    solver: SolverArgs,
}

/// The third finger in words, for the explanation line: its model and
/// its normal-force bounds.
fn finger(c: &Contact) -> String {
    let model = match c.model {
        ContactModel::Frictionless => "frictionless".to_string(),
        ContactModel::Point { friction } => format!("a point contact with μ = {friction}"),
        ContactModel::Soft {
            friction,
            torsional_friction,
        } => format!("soft with μ = {friction}, γ = {torsional_friction} m"),
    };
    let (lo, hi) = (c.min_normal_force, c.max_normal_force);
    let bounds = match hi {
        None if lo == 0.0 => String::new(),
        None => format!(", normal force at least {lo} N"),
        Some(hi) if lo == 0.0 => format!(", normal force at most {hi} N"),
        Some(hi) => format!(", normal force {lo} to {hi} N"),
    };
    format!("{model}{bounds}")
}

pub fn run(args: Args) -> Result<Exit, Failure> {
    let p = read_problem(&args.file)?;
    let file = shown(&args.file);
    let result =
        LocateOut::new(&p, &args.solver.settings()).map_err(|e| allocate_failure(&file, e))?;
    let (Some(shape), Some(third)) = (&p.object, third_finger(&p.grasp)) else {
        return Err(Failure::Internal(format!(
            "{file}: locate without an object"
        )));
    };
    // Exit 1 where a candidate's allocation ran into solver trouble.
    let troubled = result.candidates.iter().any(|c| {
        c.allocation
            .as_ref()
            .is_some_and(|a| a.status == "solver_failure")
    });
    let exit = if troubled {
        Exit::SolverFailure
    } else {
        Exit::Done
    };
    let mut out = Out::new();
    if args.json {
        out.json(&result)?;
        out.flush()?;
        return Ok(exit);
    }
    if let Some(name) = &p.name {
        out.line(one_line(name))?;
    }
    out.line(format!("  file   {file}"))?;
    out.line(format!("  object {}", shape.name()))?;
    match (&result.axis, result.outcome) {
        (Some(a), _) => out.line(format!(
            "  axis of [F1, F2]: through {} m along {}",
            vec3(&a.point.into()),
            vec3(&a.direction.into())
        ))?,
        (None, "coincident_lines") => out.line("  the first two contact forces act along one line: [F1, F2] vanishes, so it has no axis (any line crossing theirs at right angles would do)")?,
        (None, _) => out.line("  the first two contact forces are parallel: their lines have no common perpendicular, so [F1, F2] has no axis")?,
    }
    if result.outcome == "axis_misses_object" {
        out.line("  the axis misses the object: no third contact along it")?;
    }
    if !result.candidates.is_empty() {
        out.line(
            "  candidates are where the axis meets the surface. \"friction needed\" is the least",
        )?;
        out.line(
            "  μ at which a push along the axis stays in that contact's cone (tan of its angle",
        )?;
        out.line(format!(
            "  to the normal); \"force closure\" judges the whole grasp, the third finger {}",
            finger(&third)
        ))?;
    }
    for (i, c) in result.candidates.iter().enumerate() {
        out.line(format!("  candidate {i}"))?;
        out.line(format!(
            "    position        {} m",
            vec3(&c.position.into())
        ))?;
        out.line(format!("    inward normal   {}", vec3(&c.normal.into())))?;
        out.line(format!(
            "    push along      {}",
            vec3(&c.push_direction.into())
        ))?;
        out.line(format!("    friction needed {}", num(c.friction_needed)))?;
        out.line(format!(
            "    force closure   {}",
            if c.force_closure { "yes" } else { "no" }
        ))?;
        if let Some(a) = &c.allocation {
            // A value with its unit; without one, the cause stands alone.
            let value = match a.cause.as_deref() {
                Some(cause) if a.worst_value.is_none() && a.lower_bound.is_none() => {
                    cause.to_string()
                }
                _ => format!("{} {}", worst_value(a, ""), p.task.objective.unit()),
            };
            out.line(format!(
                "    {}  {value} ({}, place {})",
                a.objective, a.status, a.place
            ))?;
        }
    }
    if let Some(k) = result.least_force {
        out.line(format!(
            "  least force: candidate {k}, against the file's load{} ({} programs solved)",
            if p.disturbance.is_some() { " set" } else { "" },
            result.programs_solved.unwrap_or(0)
        ))?;
    }
    out.flush()?;
    Ok(exit)
}

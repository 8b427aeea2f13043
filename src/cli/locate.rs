//! `screwgrasp locate`: where a third contact should go (§3 of the paper).

use std::path::PathBuf;

use screwgrasp::allocate::{Settings, force_closure};
use screwgrasp::closed_form::{ThirdContactError, bracket_axis, locate_third_contact};
use screwgrasp::{Contact, ContactModel, Grasp, Real};
use serde::Serialize;

use super::table::{num, vec3};
use super::{Exit, Failure, Out, read_problem, shown};

/// Locate a third contact: the axis of the Lie bracket [F1, F2] of the first
/// two contacts' normal lines, where it meets the file's `object`, and
/// whether each resulting three-contact grasp is force closure.
///
/// The third finger is given the model of the file's third contact if it
/// has one, else that of the first.
#[derive(clap::Args, Debug)]
#[command(after_help = "Example:\n  screwgrasp locate problems/locate_third_finger.json --json")]
pub struct Args {
    /// The problem file; it needs an `object` and at least two contacts.
    file: PathBuf,
    /// Print the result as JSON.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct AxisOut {
    point: [Real; 3],
    direction: [Real; 3],
}

#[derive(Serialize)]
struct CandidateOut {
    position: [Real; 3],
    normal: [Real; 3],
    push_direction: [Real; 3],
    friction_needed: Real,
    force_closure: bool,
}

#[derive(Serialize)]
struct LocateOut {
    /// `ok`, `parallel_wrenches`, `coincident_lines` or `axis_misses_object`.
    outcome: &'static str,
    axis: Option<AxisOut>,
    candidates: Vec<CandidateOut>,
}

/// A contact model in words, for the explanation line.
fn finger_model(m: &ContactModel) -> String {
    match m {
        ContactModel::Frictionless => "frictionless".to_string(),
        ContactModel::Point { friction } => format!("a point contact with μ = {friction}"),
        ContactModel::Soft {
            friction,
            torsional_friction,
        } => format!("soft with μ = {friction}, γ = {torsional_friction} m"),
    }
}

fn a3(v: &screwgrasp::Vector3) -> [Real; 3] {
    [v.x, v.y, v.z]
}

pub fn run(args: Args) -> Result<Exit, Failure> {
    let p = read_problem(&args.file)?;
    let file = shown(&args.file);
    let Some(shape) = &p.object else {
        return Err(Failure::Input(format!(
            "{file}: object: locate needs the object's surface (sphere, ellipsoid, box or cylinder)"
        )));
    };
    let cs = p.grasp.contacts();
    if cs.len() < 2 {
        return Err(Failure::Input(format!(
            "{file}: contacts: locate needs the first two contacts, the file has {}",
            cs.len()
        )));
    }
    let (f1, f2) = (cs[0].normal_line(), cs[1].normal_line());
    let finger = cs.get(2).unwrap_or(&cs[0]).model;
    let result = match locate_third_contact(&f1, &f2, shape) {
        Ok(third) => {
            let candidates = third
                .candidates
                .iter()
                .map(|c| {
                    let closes = Contact::new(c.position, c.normal.into_inner(), finger)
                        .and_then(|third| Grasp::new(vec![cs[0], cs[1], third]))
                        .map(|g| force_closure(&g, &Settings::default()).is_force_closure)
                        .unwrap_or(false);
                    CandidateOut {
                        position: a3(&c.position),
                        normal: a3(&c.normal),
                        push_direction: a3(&c.push_direction),
                        friction_needed: c.friction_needed,
                        force_closure: closes,
                    }
                })
                .collect();
            LocateOut {
                outcome: "ok",
                axis: Some(AxisOut {
                    point: a3(&third.axis.point),
                    direction: a3(&third.axis.direction),
                }),
                candidates,
            }
        }
        Err(ThirdContactError::ParallelWrenches { .. }) => LocateOut {
            outcome: "parallel_wrenches",
            axis: None,
            candidates: Vec::new(),
        },
        Err(ThirdContactError::CoincidentLines) => LocateOut {
            outcome: "coincident_lines",
            axis: None,
            candidates: Vec::new(),
        },
        Err(ThirdContactError::AxisMissesObject) => LocateOut {
            outcome: "axis_misses_object",
            axis: bracket_axis(&f1, &f2).ok().map(|(_, a)| AxisOut {
                point: a3(&a.point),
                direction: a3(&a.direction),
            }),
            candidates: Vec::new(),
        },
    };
    let mut out = Out::new();
    if args.json {
        out.json(&result)?;
        out.flush()?;
        return Ok(Exit::Done);
    }
    if let Some(name) = &p.name {
        out.line(name)?;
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
            finger_model(&finger)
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
    }
    out.flush()?;
    Ok(Exit::Done)
}

//! `screwgrasp analyze`: the grasp itself, independent of optimisation.

use std::path::PathBuf;

use screwgrasp::Real;
use screwgrasp::metrics::{MetricsError, MetricsSettings};
use screwgrasp::problem::AnalysisOut;

use super::io::one_line;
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
    /// Generators per linearised friction cone for the ε metrics and the
    /// hull volume (3 to 64).
    #[arg(long, default_value_t = screwgrasp::metrics::DEFAULT_CONE_EDGES)]
    cone_edges: usize,
    /// The length (m) torques are divided by in the metrics (default: the
    /// contacts' spread about their centroid).
    #[arg(long)]
    torque_scale: Option<Real>,
    /// The most points of the L∞ wrench space to hand to Qhull (0 skips
    /// ε L∞; about 0.3 to 0.55 s at the 729 of a tripod with 8 edges).
    #[arg(long, default_value_t = screwgrasp::metrics::MAX_HULL_POINTS)]
    linf_points: usize,
}

pub fn run(args: Args) -> Result<Exit, Failure> {
    let p = read_problem(&args.file)?;
    let file = shown(&args.file);
    let metrics = MetricsSettings {
        cone_edges: args.cone_edges,
        torque_scale: args.torque_scale,
        linf_points: args.linf_points,
        ..MetricsSettings::default()
    };
    let analysis = AnalysisOut::new(&p, &metrics).map_err(|e| match e {
        MetricsError::Input(e) => Failure::Input(format!(
            "{file}: --{}: {}",
            e.field.replace('_', "-"),
            e.kind
        )),
        e @ MetricsError::Hull(_) => Failure::Internal(format!("{file}: {e}")),
    })?;
    let gm = &analysis.grasp_matrix;
    let fc = &analysis.force_closure;
    let mut out = Out::new();
    if args.json {
        out.json(&analysis)?;
        out.flush()?;
        return Ok(Exit::Done);
    }
    if let Some(name) = &p.name {
        out.line(one_line(name))?;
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
        vec3(&gm.center.into()),
        num(gm.length_scale)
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
    let m = &analysis.metrics;
    out.line(format!(
        "  quality           ε (L1) {}, ε (L∞) {}, hull volume {}",
        num(m.epsilon_l1),
        m.epsilon_linf
            .map(num)
            .unwrap_or_else(|| "not built (past --linf-points)".into()),
        num(m.volume)
    ))?;
    out.line(format!(
        "                    least singular value {}, isotropy {}, wrench resistance {}",
        num(m.min_singular_value),
        num(m.isotropy),
        m.wrench_resistance
            .map(num)
            .unwrap_or_else(|| "none (no load)".into())
    ))?;
    out.line(format!(
        "                    ({} edges per cone; torques about the origin over {} m)",
        m.cone_edges,
        num(m.torque_scale)
    ))?;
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

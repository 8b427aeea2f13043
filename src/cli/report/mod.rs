//! `screwgrasp report`: what the optimum saves, how fast, and how it
//! scales, as `report.md`, a self-contained `report.html` and the figures
//! as `.svg` files.

mod doc;
mod figures;
mod measure;

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

use indicatif::{ProgressBar, ProgressStyle};
use screwgrasp::allocate::{Status, compare_with_analytic};
use screwgrasp::problem::{Problem, SolutionOut};
use screwgrasp::{ContactModel, Real};

use super::bench::time_problem;
use super::{Exit, Failure, shown};
use doc::Block;

/// Write a benchmark report: per-problem results, the optimum against the
/// paper's analytic allocation, a picture of each grasp, scaling with the
/// number of contacts beside plain clarabel, the screw path against the
/// general one, and repeated solves. Timing is `bench`'s (one warm-up, the
/// median of `--repeat` solves); `cargo bench` remains the precise one.
#[derive(clap::Args, Debug)]
#[command(
    after_help = "Example (the committed example report):\n  screwgrasp report --problems problems --out benches/report --repeat 50"
)]
pub struct Args {
    /// The directory of problem files to report on.
    #[arg(long, default_value = "problems")]
    problems: PathBuf,
    /// Where to write report.md, report.html and the figures.
    #[arg(long, default_value = "report")]
    out: PathBuf,
    /// Timed solves per measurement, after a warm-up.
    #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    repeat: u32,
}

/// Contact counts of the scaling figure.
const SCALING: [usize; 10] = [3, 4, 6, 8, 12, 16, 24, 32, 48, 64];
/// Grasps per scaling point.
const GRASPS_PER_POINT: usize = 8;
/// Three-contact grasps for the screw-against-general comparison.
const PATH_PAIRS: usize = 100;
/// Contact counts of the repeated-solve comparison.
const REUSE: [usize; 4] = [3, 8, 16, 32];

fn sig(x: Real) -> String {
    super::table::num(x)
}

fn us(s: Real) -> String {
    format!("{:.1}", s * 1e6)
}

fn models(p: &Problem) -> String {
    let mut counts = [0usize; 3];
    for c in p.grasp.contacts() {
        counts[match c.model {
            ContactModel::Frictionless => 0,
            ContactModel::Point { .. } => 1,
            ContactModel::Soft { .. } => 2,
        }] += 1;
    }
    let names = ["frictionless", "point", "soft"];
    counts
        .iter()
        .zip(names)
        .filter(|(n, _)| **n > 0)
        .map(|(n, name)| format!("{n} {name}"))
        .collect::<Vec<_>>()
        .join(" + ")
}

/// Whether the analytic allocation would hold: `holds`, or what it breaks
/// (`slips`, `pulls`, `over limits`).
fn analytic_verdict(p: &Problem, a: &screwgrasp::closed_form::AnalyticAllocation) -> String {
    let mut broken = Vec::new();
    if a.friction_usage.iter().any(|u| u.is_some_and(|u| u > 1.0)) {
        broken.push("slips");
    }
    if a.normal_forces.iter().any(|n| *n <= 0.0) {
        broken.push("pulls");
    }
    let outside = p
        .grasp
        .contacts()
        .iter()
        .zip(a.normal_forces)
        .any(|(c, n)| n < c.min_normal_force || c.max_normal_force.is_some_and(|hi| n > hi));
    if outside {
        broken.push("over limits");
    }
    if broken.is_empty() {
        "holds".to_string()
    } else {
        broken.join(", ")
    }
}

struct Writer {
    out: PathBuf,
}

impl Writer {
    fn figure(
        &self,
        file: String,
        svg: Result<String, String>,
        caption: String,
    ) -> Result<Block, Failure> {
        let svg = svg.map_err(Failure::Internal)?;
        std::fs::write(self.out.join(&file), &svg)
            .map_err(|e| Failure::Internal(format!("{}: {e}", shown(&self.out.join(&file)))))?;
        Ok(Block::Figure { file, svg, caption })
    }
}

fn problem_files(dir: &Path) -> Result<Vec<PathBuf>, Failure> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| Failure::Input(format!("{}: {e}", shown(dir))))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(Failure::Input(format!(
            "{}: no *.json problem files",
            shown(dir)
        )));
    }
    Ok(files)
}

pub fn run(args: Args) -> Result<Exit, Failure> {
    let files = problem_files(&args.problems)?;
    let problems: Vec<(PathBuf, Problem)> = files
        .iter()
        .map(|f| Ok((f.clone(), Problem::from_file(f)?)))
        .collect::<Result<_, Failure>>()?;
    std::fs::create_dir_all(&args.out)
        .map_err(|e| Failure::Input(format!("{}: cannot create: {e}", shown(&args.out))))?;
    let w = Writer {
        out: args.out.clone(),
    };
    let steps = problems.len() + SCALING.len() + 1 + REUSE.len();
    let bar = if std::io::stderr().is_terminal() {
        let b = ProgressBar::new(steps as u64);
        if let Ok(style) =
            ProgressStyle::with_template("{spinner} report {pos}/{len} {wide_bar} {msg}")
        {
            b.set_style(style);
        }
        b
    } else {
        ProgressBar::hidden()
    };

    let m = measure::machine();
    let mut blocks = vec![
        Block::Heading(1, "Machine and build".into()),
        Block::Table(
            vec!["".into(), "".into()],
            vec![
                vec!["date".into(), m.date.clone()],
                vec!["CPU".into(), m.cpu.clone()],
                vec!["cores".into(), m.cores.to_string()],
                vec!["screwgrasp".into(), m.version.to_string()],
                vec!["clarabel".into(), measure::CLARABEL_VERSION.into()],
                vec![
                    "timing".into(),
                    format!(
                        "one warm-up solve, then the median of {} solves, each the whole allocation (setup, solve, polish, check)",
                        args.repeat
                    ),
                ],
            ],
        ),
        Block::Paragraph(format!(
            "clarabel settings of each formulation's first attempt (a second, robust attempt uses clarabel's defaults with the same tolerances; verbose and presolve are always off). The screw path first runs screwgrasp's dense interior-point method (feasibility {:.0e}, relative gap {:.0e}, at most {} iterations) and calls clarabel only where that does not converge, as on every infeasible problem:",
            screwgrasp::allocate::tuning::DENSE_FEAS_TOL,
            screwgrasp::allocate::tuning::DENSE_GAP_TOL,
            screwgrasp::allocate::tuning::DENSE_MAX_ITER
        )),
    ];
    blocks.push(Block::Table(
        [
            "formulation",
            "iterative refinement",
            "static regularisation",
            "equilibration",
            "tol_feas",
            "tol_gap",
            "max_iter",
        ]
        .map(String::from)
        .to_vec(),
        screwgrasp::allocate::tuning::first_attempt_settings(100)
            .iter()
            .map(|(name, s)| {
                vec![
                    name.to_string(),
                    s.iterative_refinement_enable.to_string(),
                    s.static_regularization_enable.to_string(),
                    s.equilibrate_enable.to_string(),
                    format!("{:.0e}", s.tol_feas),
                    format!("{:.0e}", s.tol_gap_rel),
                    s.max_iter.to_string(),
                ]
            })
            .collect(),
    ));

    // Per problem.
    let mut rows = Vec::new();
    let mut comparisons = Vec::new();
    let mut pictures = Vec::new();
    for (file, p) in &problems {
        bar.set_message(shown(file));
        let t = time_problem(p, file, args.repeat)?;
        let a = &t.allocation;
        let s = SolutionOut::new(p, a);
        let stem = file.file_stem().map_or_else(
            || "problem".to_string(),
            |s| s.to_string_lossy().to_string(),
        );
        let cmp = compare_with_analytic(&p.grasp, &p.external, p.settings.friction_margin, a);
        let (an_sum, saving, slips) = match &cmp {
            Some(Ok(c)) => (
                sig(c.analytic.normal_sum),
                c.saving
                    .map_or("–".to_string(), |x| format!("{:.1}", 100.0 * x)),
                analytic_verdict(p, &c.analytic),
            ),
            Some(Err(e)) => (e.code().to_string(), "–".into(), "–".into()),
            None => ("–".into(), "–".into(), "–".into()),
        };
        rows.push(vec![
            stem.clone(),
            format!("{} ({})", p.grasp.len(), models(p)),
            a.status.name().to_string(),
            s.solver.path.to_string(),
            a.iterations.to_string(),
            us(t.median_s),
            a.objective.name().to_string(),
            a.objective_value.map_or("–".to_string(), sig),
            a.normal_sum().map_or("–".to_string(), sig),
            an_sum,
            saving,
            slips,
        ]);
        if let Some(Ok(c)) = &cmp {
            let optimum: Vec<Real> = a.contacts.iter().map(|c| c.friction_usage).collect();
            let caption = format!(
                "{stem}: friction usage per contact, the paper's analytic allocation (normal sum {} N) against the optimum ({})",
                sig(c.analytic.normal_sum),
                a.normal_sum()
                    .map_or(a.status.name().to_string(), |n| format!("{} N", sig(n)))
            );
            comparisons.push(w.figure(
                format!("usage_{stem}.svg"),
                figures::usage_bars(&c.analytic.friction_usage, &optimum),
                caption,
            )?);
        }
        let caption = format!(
            "{stem}: {} (the optimal forces as arrows, friction cones shaded{})",
            p.name.clone().unwrap_or_default(),
            if a.status == Status::Optimal {
                ""
            } else {
                "; no forces: the problem is not optimal"
            }
        );
        pictures.push(w.figure(
            format!("grasp_{stem}.svg"),
            figures::grasp_views(p, a),
            caption,
        )?);
        bar.inc(1);
    }
    blocks.push(Block::Heading(1, "Problems".into()));
    blocks.push(Block::Paragraph(format!(
        "Every file of {}. Times in µs; objectives in N (N² for min_force_norm); for three contacts, the paper's analytic allocation (normal forces from §4, friction from §5), the saving of the optimum in normal force, and whether the analytic allocation would hold, or slips (a friction usage above 1), pulls (a negative normal force) or breaks the force limits.",
        shown(&args.problems)
    )));
    blocks.push(Block::Table(
        [
            "problem",
            "contacts",
            "status",
            "path",
            "iterations",
            "median µs",
            "objective",
            "value",
            "normal sum N",
            "analytic sum N",
            "saving %",
            "analytic allocation",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    ));
    blocks.push(Block::Heading(
        1,
        "The optimum against the analytic allocation".into(),
    ));
    blocks.push(Block::Paragraph("For each three-contact problem where the closed forms exist: the friction each contact uses, closed form against cone program. The closed forms fix the normal forces from the load alone; the optimum chooses them, squeezing just enough to keep every contact in its cone (at 1 the contact is on the verge of slipping).".into()));
    blocks.extend(comparisons);
    blocks.push(Block::Heading(1, "The grasps".into()));
    blocks.extend(pictures);

    // Scaling.
    let mut points = Vec::new();
    for n in SCALING {
        bar.set_message(format!("scaling, {n} contacts"));
        points.push(measure::scaling_point(n, GRASPS_PER_POINT, args.repeat));
        bar.inc(1);
    }
    let general_pts: Vec<(Real, Real)> = points
        .iter()
        .map(|p| (p.contacts as Real, p.general * 1e6))
        .collect();
    let base: Vec<(Real, Real)> = points
        .iter()
        .map(|p| (p.contacts as Real, p.baseline * 1e6))
        .collect();
    let tail = |v: &[(Real, Real)]| measure::slope(&v[3..]);
    let (sg, sb) = (tail(&general_pts), tail(&base));
    blocks.push(Block::Heading(
        1,
        "Scaling with the number of contacts".into(),
    ));
    blocks.push(Block::Paragraph(format!(
        "Median over {GRASPS_PER_POINT} seeded random grasps (point contacts on a 5 cm sphere, μ from 0.4 to 0.8, a 10 N load with a small torque) of each grasp's median solve time: the general path, and the plain clarabel baseline (the full contact-force formulation with clarabel's default settings). Slopes are least-squares fits of log time against log contacts from 8 contacts up: {sg:.2} for the general path, {sb:.2} for the baseline (1 is linear)."
    )));
    blocks.push(w.figure(
        "scaling.svg".into(),
        figures::scaling(&[
            figures::Series {
                name: "general path",
                points: general_pts,
                slope: sg,
            },
            figures::Series {
                name: "plain clarabel",
                points: base,
                slope: sb,
            },
        ]),
        "median solve time against the number of contacts, log-log".into(),
    )?);
    blocks.push(Block::Table(
        ["contacts", "general µs", "plain clarabel µs", "ratio"]
            .map(String::from)
            .to_vec(),
        points
            .iter()
            .map(|p| {
                vec![
                    p.contacts.to_string(),
                    us(p.general),
                    us(p.baseline),
                    format!("{:.2}", p.general / p.baseline),
                ]
            })
            .collect(),
    ));

    // Screw against general.
    bar.set_message("screw path against general path");
    let pairs = measure::path_pairs(PATH_PAIRS, args.repeat);
    bar.inc(1);
    let mut ratios: Vec<Real> = pairs.iter().map(|p| p.ratio).collect();
    ratios.sort_by(Real::total_cmp);
    let pick = |q: Real| {
        ratios
            .get(((ratios.len() as Real - 1.0) * q).round() as usize)
            .copied()
            .unwrap_or(Real::NAN)
    };
    let worst = pairs
        .iter()
        .map(|p| p.objective_difference)
        .fold(0.0, Real::max);
    blocks.push(Block::Heading(
        1,
        "Three contacts: the screw path against the general path".into(),
    ));
    blocks.push(Block::Paragraph(format!(
        "{} seeded random three-contact grasps where both paths apply: screw-path time over general-path time, median {:.2} (10th percentile {:.2}, 90th {:.2}); the two objectives agree to {:.1e} relative at worst.",
        pairs.len(),
        pick(0.5),
        pick(0.1),
        pick(0.9),
        worst
    )));
    blocks.push(w.figure(
        "screw_vs_general.svg".into(),
        figures::histogram(&ratios, 20, "screw path time / general path time"),
        "the time ratio over the three-contact grasps (below 1: the screw path is faster)".into(),
    )?);

    // Repeated solves.
    let mut reuse = Vec::new();
    for n in REUSE {
        bar.set_message(format!("repeated solves, {n} contacts"));
        reuse.push(measure::reuse_point(n, GRASPS_PER_POINT, args.repeat));
        bar.inc(1);
    }
    blocks.push(Block::Heading(1, "Repeated solves".into()));
    blocks.push(Block::Paragraph("A control loop: each grasp under a slowly turning extra load, one allocation per cycle; the reusable allocator (for three contacts the screw path's dense method warm-started from the last cycle; for more, kept clarabel solvers and contact screening from the second cycle) against a fresh allocation each cycle. Median over the grasps of each one's median cycle time.".into()));
    let labels: Vec<String> = reuse
        .iter()
        .map(|r| format!("{} contacts", r.contacts))
        .collect();
    blocks.push(w.figure(
        "reusable.svg".into(),
        figures::grouped(
            &labels,
            &[
                (
                    "reusable allocator",
                    reuse.iter().map(|r| r.reusable * 1e6).collect(),
                ),
                (
                    "fresh allocation",
                    reuse.iter().map(|r| r.fresh * 1e6).collect(),
                ),
            ],
            "median cycle time [µs]",
        ),
        "per-cycle time of the reusable allocator against fresh allocations".into(),
    )?);
    blocks.push(Block::Table(
        ["contacts", "reusable µs", "fresh µs", "ratio"]
            .map(String::from)
            .to_vec(),
        reuse
            .iter()
            .map(|r| {
                vec![
                    r.contacts.to_string(),
                    us(r.reusable),
                    us(r.fresh),
                    format!("{:.2}", r.reusable / r.fresh),
                ]
            })
            .collect(),
    ));
    blocks.push(Block::Heading(1, "Regenerating".into()));
    blocks.push(Block::Paragraph(format!(
        "screwgrasp report --problems {} --out {} --repeat {}",
        shown(&args.problems),
        shown(&args.out),
        args.repeat
    )));
    bar.finish_and_clear();

    let title = "screwgrasp report";
    let write = |name: &str, text: String| {
        let path = args.out.join(name);
        std::fs::write(&path, text).map_err(|e| Failure::Internal(format!("{}: {e}", shown(&path))))
    };
    write("report.md", doc::markdown(title, &blocks))?;
    write("report.html", doc::html(title, &blocks))?;
    let _ = writeln!(
        std::io::stderr(),
        "screwgrasp report: wrote {}",
        shown(&args.out.join("report.html"))
    );
    Ok(Exit::Done)
}

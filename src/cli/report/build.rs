//! Measuring and writing the report, one section at a time.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

use indicatif::{ProgressBar, ProgressStyle};
use screwgrasp::allocate::{Allocation, Settings, Status, compare_with_analytic};
use screwgrasp::problem::{Problem, SolutionOut};
use screwgrasp::{ContactModel, Real};

use super::super::bench::{Timing, time_problem};
use super::super::{Exit, Failure, escaped, json_files, shown};
use super::doc::{self, Block};
use super::{figures, measure};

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
    super::super::table::num(x)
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
/// (`slips`, `pulls`, `over limits`, `breaks agent limits`).
fn analytic_verdict(p: &Problem, c: &screwgrasp::allocate::AnalyticComparison) -> String {
    let a = &c.analytic;
    let mut broken = Vec::new();
    // A usage above 1 slips; none at all (friction needed where there is
    // no normal force, or no friction) cannot hold either.
    let slips = a
        .friction_usage
        .iter()
        .zip(a.normal_forces)
        .any(|(u, n)| u.map_or(n >= 0.0, |u| u > 1.0));
    if slips {
        broken.push("slips");
    }
    if a.normal_forces.iter().any(|n| *n < 0.0) {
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
    if !c.broken_limits.is_empty() {
        broken.push("breaks agent limits");
    }
    if broken.is_empty() {
        "holds".to_string()
    } else {
        broken.join(", ")
    }
}

/// Writes the figures and pages, and remembers every file it wrote.
struct Writer {
    out: PathBuf,
    written: Vec<PathBuf>,
}

impl Writer {
    fn write(&mut self, name: &str, text: &str) -> Result<(), Failure> {
        let path = self.out.join(name);
        std::fs::write(&path, text)
            .map_err(|e| Failure::Internal(format!("{}: {e}", shown(&path))))?;
        self.written.push(path);
        Ok(())
    }

    fn figure(
        &mut self,
        file: String,
        svg: Result<String, String>,
        caption: String,
    ) -> Result<Block, Failure> {
        let svg = svg.map_err(Failure::Internal)?;
        self.write(&file, &svg)?;
        Ok(Block::Figure { file, svg, caption })
    }
}

fn problem_files(dir: &Path) -> Result<Vec<PathBuf>, Failure> {
    let files = json_files(dir).map_err(|e| Failure::Input(format!("{}: {e}", shown(dir))))?;
    if files.is_empty() {
        return Err(Failure::Input(format!(
            "{}: no *.json problem files",
            shown(dir)
        )));
    }
    Ok(files)
}

/// The report's progress bar, on a terminal only.
fn progress(steps: usize) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::new(steps as u64);
    if let Ok(style) = ProgressStyle::with_template("{spinner} report {pos}/{len} {wide_bar} {msg}")
    {
        b.set_style(style);
    }
    b
}

/// The machine, the build, and the engines' settings.
fn machine_section(repeat: u32) -> Vec<Block> {
    let m = measure::machine();
    let (feas, gap, iters) = screwgrasp::allocate::bench_support::structured_tolerances();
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
                        "one warm-up solve, then the median of {repeat} solves, each the whole allocation (setup, solve, polish, check)"
                    ),
                ],
            ],
        ),
        Block::Paragraph(format!(
            "Every formulation first runs screwgrasp's structured interior-point method (feasibility {feas:.0e}, relative gap {gap:.0e}, at most {iters} iterations; infeasibility proven by a verified certificate as its iterates run off) and calls clarabel only where that does not conclude. clarabel's settings for each formulation's first attempt (a second, robust attempt uses clarabel's defaults with the same tolerances; verbose and presolve are always off):"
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
        screwgrasp::allocate::bench_support::first_attempt_settings(100)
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
    blocks
}

/// One problem's table row, usage comparison (three contacts) and picture.
struct ProblemResult {
    row: Vec<String>,
    comparison: Option<Block>,
    picture: Block,
    agents: Vec<Vec<String>>,
}

/// Numbers as `(a, b, …)` to five digits.
fn numbers(v: &[Real]) -> String {
    let items: Vec<String> = v.iter().map(|x| sig(*x)).collect();
    format!("({})", items.join(", "))
}

/// One row per agent of a problem: its contacts and limits, and what the
/// optimum asks of it (or which of its limits block), beside the paper's
/// analytic allocation for three contacts.
fn agent_rows(stem: &str, p: &Problem, a: &Allocation, s: &SolutionOut) -> Vec<Vec<String>> {
    let analytic = s.analytic.as_ref();
    p.grasp
        .agents()
        .iter()
        .enumerate()
        .map(|(k, agent)| {
            let limits = agent
                .joints
                .as_ref()
                .and_then(|j| j.max_torque.as_deref())
                .map_or("–".to_string(), numbers);
            let (total, torques, usage, state) = match &a.status {
                Status::Optimal(o) => {
                    let f = &o.agents[k];
                    let active: Vec<String> = f.active_limits.iter().map(|l| l.name()).collect();
                    (
                        sig(f.total_normal_force),
                        f.joint_torques.as_deref().map_or("–".to_string(), numbers),
                        f.joint_torque_usage
                            .map_or("–".to_string(), |u| format!("{:.1}", 100.0 * u)),
                        if active.is_empty() {
                            "none active".to_string()
                        } else {
                            format!("active: {}", active.join(", "))
                        },
                    )
                }
                Status::Infeasible(c) => {
                    let blocks: Vec<String> = c
                        .blocking
                        .iter()
                        .filter(|(b, _)| *b == k)
                        .map(|(_, l)| l.name())
                        .collect();
                    let state = if blocks.is_empty() {
                        "–".to_string()
                    } else {
                        format!("blocks: {}", blocks.join(", "))
                    };
                    ("–".into(), "–".into(), "–".into(), state)
                }
                Status::SolverFailure(_) => ("–".into(), "–".into(), "–".into(), "–".into()),
            };
            let analytic_torques = analytic
                .and_then(|an| an.joint_torques.as_ref().and_then(Option::as_ref))
                .and_then(|t| t.get(k).cloned().flatten())
                .map_or("–".to_string(), |t| numbers(&t));
            vec![
                stem.to_string(),
                agent.name.clone(),
                format!("{:?}", agent.contacts),
                agent
                    .max_total_normal_force
                    .map_or("–".to_string(), |t| format!("{} / {}", total, sig(t))),
                limits,
                torques,
                usage,
                state,
                analytic_torques,
            ]
        })
        .collect()
}

fn problem_result(
    w: &mut Writer,
    file: &Path,
    p: &Problem,
    t: &Timing,
) -> Result<ProblemResult, Failure> {
    // What `solve` answers: with a disturbance, the worst load's allocation,
    // compared and drawn at that load.
    let a = t.answer.allocation();
    let s = SolutionOut::of(p, &t.answer);
    let at_load = Problem {
        external: t.answer.load(p),
        ..p.clone()
    };
    let p = &at_load;
    let stem = file
        .file_stem()
        .map_or_else(|| "problem".to_string(), escaped);
    let cmp = compare_with_analytic(&p.grasp, &p.external, p.task.friction_margin, a);
    let (an_sum, saving, slips) = match &cmp {
        Some(Ok(c)) => (
            sig(c.analytic.normal_sum),
            c.saving
                .map_or("–".to_string(), |x| format!("{:.1}", 100.0 * x)),
            analytic_verdict(p, c),
        ),
        Some(Err(e)) => (e.code().to_string(), "–".into(), "–".into()),
        None => ("–".into(), "–".into(), "–".into()),
    };
    let row = vec![
        stem.clone(),
        format!("{} ({})", p.grasp.len(), models(p)),
        a.status.name().to_string(),
        s.solver.path.to_string(),
        s.solver.engine.to_string(),
        a.solver.iterations.to_string(),
        us(t.median_s),
        a.objective.name().to_string(),
        a.objective_value().map_or("–".to_string(), sig),
        a.normal_sum().map_or("–".to_string(), sig),
        an_sum,
        saving,
        slips,
    ];
    let comparison = match &cmp {
        Some(Ok(c)) => {
            let optimum: Vec<Real> = a.contacts().iter().map(|c| c.friction_usage).collect();
            let caption = format!(
                "{stem}: friction usage per contact, the paper's analytic allocation (normal sum {} N) against the optimum ({})",
                sig(c.analytic.normal_sum),
                a.normal_sum()
                    .map_or(a.status.name().to_string(), |n| format!("{} N", sig(n)))
            );
            Some(w.figure(
                format!("usage_{stem}.svg"),
                figures::usage_bars(&c.analytic.friction_usage, &optimum),
                caption,
            )?)
        }
        _ => None,
    };
    let caption = format!(
        "{stem}: {} (the optimal forces as arrows, friction cones shaded{})",
        p.name.clone().unwrap_or_default(),
        if a.is_optimal() {
            ""
        } else {
            "; no forces: the problem is not optimal"
        }
    );
    let picture = w.figure(
        format!("grasp_{stem}.svg"),
        figures::grasp_views(p, a),
        caption,
    )?;
    Ok(ProblemResult {
        agents: agent_rows(&stem, p, a, &s),
        row,
        comparison,
        picture,
    })
}

/// Every problem: the table, the usage comparisons and the pictures.
fn problems_section(
    w: &mut Writer,
    bar: &ProgressBar,
    dir: &Path,
    problems: &[(PathBuf, Problem)],
    repeat: u32,
) -> Result<Vec<Block>, Failure> {
    let mut rows = Vec::new();
    let mut comparisons = Vec::new();
    let mut pictures = Vec::new();
    let mut agents = Vec::new();
    for (file, p) in problems {
        bar.set_message(shown(file));
        let t = time_problem(p, file, repeat, &Settings::default())?;
        let r = problem_result(w, file, p, &t)?;
        rows.push(r.row);
        comparisons.extend(r.comparison);
        pictures.push(r.picture);
        agents.extend(r.agents);
        bar.inc(1);
    }
    let mut blocks = vec![
        Block::Heading(1, "Problems".into()),
        Block::Paragraph(format!(
            "Every file of {}. Times in µs; objectives in N (N² for min_force_norm); the engine that answered (structured: screwgrasp's own interior-point method); for three contacts, the paper's analytic allocation (normal forces from §4, friction from §5), the saving of the optimum in normal force, and whether the analytic allocation would hold, or slips (a friction usage above 1), pulls (a negative normal force) or breaks the force limits; saving % is shown against a positive analytic sum only, and is negative where the optimum needs more (the analytic allocation breaks a limit or the margin, or the objective is not the normal sum).",
            shown(dir)
        )),
        Block::Table(
            [
                "problem",
                "contacts",
                "status",
                "path",
                "engine",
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
        ),
        Block::Heading(1, "The optimum against the analytic allocation".into()),
        Block::Paragraph("For each three-contact problem where the closed forms exist: the friction each contact uses, closed form against cone program. The closed forms fix the normal forces from the load alone; the optimum chooses them, squeezing just enough to keep every contact in its cone (at 1 the contact is on the verge of slipping: the least squeeze uses friction to its limit, and a friction margin buys a safety factor).".into()),
    ];
    blocks.extend(comparisons);
    if !agents.is_empty() {
        blocks.push(Block::Heading(1, "Agents".into()));
        blocks.push(Block::Paragraph("Every agent of the problems that have them (fingers, arms: contacts grouped with joint-effort and payload limits): its contacts, its total normal force against its payload limit, its joint-effort limits and the efforts the optimum asks, the largest as a percentage of its limit, which limits are active at the optimum (or, for an infeasible problem, which of its limits the certificate leans on), and for three contacts the efforts of the paper's analytic allocation, which knows nothing of the limits. Efforts in N·m.".into()));
        blocks.push(Block::Table(
            [
                "problem",
                "agent",
                "contacts",
                "total / limit N",
                "effort limits",
                "efforts at the optimum",
                "usage %",
                "limits",
                "analytic efforts",
            ]
            .map(String::from)
            .to_vec(),
            agents,
        ));
    }
    blocks.push(Block::Heading(1, "The grasps".into()));
    blocks.extend(pictures);
    Ok(blocks)
}

/// Time against the number of contacts, each engine beside plain clarabel.
fn scaling_section(w: &mut Writer, bar: &ProgressBar, repeat: u32) -> Result<Vec<Block>, Failure> {
    let mut points = Vec::new();
    for n in SCALING {
        bar.set_message(format!("scaling, {n} contacts"));
        points.push(measure::scaling_point(n, GRASPS_PER_POINT, repeat));
        bar.inc(1);
    }
    let series = |f: fn(&measure::ScalePoint) -> Real| -> Vec<(Real, Real)> {
        points
            .iter()
            .map(|p| (p.contacts as Real, f(p) * 1e6))
            .collect()
    };
    let (general_pts, clarabel_pts, base) = (
        series(|p| p.general),
        series(|p| p.general_clarabel),
        series(|p| p.baseline),
    );
    let tail = |v: &[(Real, Real)]| measure::slope(&v[3..]);
    let (sg, sc, sb) = (tail(&general_pts), tail(&clarabel_pts), tail(&base));
    Ok(vec![
        Block::Heading(1, "Scaling with the number of contacts".into()),
        Block::Paragraph(format!(
            "Median over {GRASPS_PER_POINT} seeded random grasps (point contacts on a 5 cm sphere, μ from 0.4 to 0.8, a 10 N load with a small torque) of each grasp's median solve time: the general path with the default engine, the general path with clarabel alone, and the plain clarabel baseline (the full contact-force formulation with clarabel's default settings). Slopes are least-squares fits of log time against log contacts from 8 contacts up: {sg:.2} for the general path, {sc:.2} with clarabel alone, {sb:.2} for the baseline (1 is linear)."
        )),
        w.figure(
            "scaling.svg".into(),
            figures::scaling(&[
                figures::Series {
                    name: "general path",
                    points: general_pts,
                    slope: sg,
                },
                figures::Series {
                    name: "general path, clarabel",
                    points: clarabel_pts,
                    slope: sc,
                },
                figures::Series {
                    name: "plain clarabel",
                    points: base,
                    slope: sb,
                },
            ]),
            "median solve time against the number of contacts, log-log".into(),
        )?,
        Block::Table(
            [
                "contacts",
                "general µs",
                "general, clarabel µs",
                "plain clarabel µs",
                "ratio",
            ]
            .map(String::from)
            .to_vec(),
            points
                .iter()
                .map(|p| {
                    vec![
                        p.contacts.to_string(),
                        us(p.general),
                        us(p.general_clarabel),
                        us(p.baseline),
                        format!("{:.2}", p.general / p.baseline),
                    ]
                })
                .collect(),
        ),
    ])
}

/// Three contacts: the screw path's time over the general path's.
fn paths_section(w: &mut Writer, bar: &ProgressBar, repeat: u32) -> Result<Vec<Block>, Failure> {
    bar.set_message("screw path against general path");
    let pairs = measure::path_pairs(PATH_PAIRS, repeat);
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
    Ok(vec![
        Block::Heading(
            1,
            "Three contacts: the screw path against the general path".into(),
        ),
        Block::Paragraph(format!(
            "{} seeded random three-contact grasps where both paths apply: screw-path time over general-path time, median {:.2} (10th percentile {:.2}, 90th {:.2}); the two objectives agree to {:.1e} relative at worst.",
            pairs.len(),
            pick(0.5),
            pick(0.1),
            pick(0.9),
            worst
        )),
        w.figure(
            "screw_vs_general.svg".into(),
            figures::histogram(&ratios, 20, "screw path time / general path time"),
            "the time ratio over the three-contact grasps (below 1: the screw path is faster)"
                .into(),
        )?,
    ])
}

/// A control loop: the reusable allocator against fresh allocations.
fn reuse_section(w: &mut Writer, bar: &ProgressBar, repeat: u32) -> Result<Vec<Block>, Failure> {
    let mut reuse = Vec::new();
    for n in REUSE {
        bar.set_message(format!("repeated solves, {n} contacts"));
        reuse.push(measure::reuse_point(n, GRASPS_PER_POINT, repeat));
        bar.inc(1);
    }
    let labels: Vec<String> = reuse
        .iter()
        .map(|r| format!("{} contacts", r.contacts))
        .collect();
    Ok(vec![
        Block::Heading(1, "Repeated solves".into()),
        Block::Paragraph("A control loop: each grasp under a slowly turning extra load, one allocation per cycle; the reusable allocator (the structured interior-point method warm-started from the last cycle's point, at every size; for many contacts, contact screening from the second cycle; kept clarabel solvers where the method hands over) against a fresh allocation each cycle. Median over the grasps of each one's median cycle time.".into()),
        w.figure(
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
        )?,
        Block::Table(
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
        ),
    ])
}

pub fn run(args: Args) -> Result<Exit, Failure> {
    let files = problem_files(&args.problems)?;
    let problems: Vec<(PathBuf, Problem)> = files
        .iter()
        .map(|f| Ok((f.clone(), Problem::from_file(f)?)))
        .collect::<Result<_, Failure>>()?;
    std::fs::create_dir_all(&args.out)
        .map_err(|e| Failure::Input(format!("{}: cannot create: {e}", shown(&args.out))))?;
    let mut w = Writer {
        out: args.out.clone(),
        written: Vec::new(),
    };
    let bar = progress(problems.len() + SCALING.len() + 1 + REUSE.len());
    let mut blocks = machine_section(args.repeat);
    blocks.extend(problems_section(
        &mut w,
        &bar,
        &args.problems,
        &problems,
        args.repeat,
    )?);
    blocks.extend(scaling_section(&mut w, &bar, args.repeat)?);
    blocks.extend(paths_section(&mut w, &bar, args.repeat)?);
    blocks.extend(reuse_section(&mut w, &bar, args.repeat)?);
    blocks.push(Block::Heading(1, "Regenerating".into()));
    blocks.push(Block::Paragraph(format!(
        "screwgrasp report --problems {} --out {} --repeat {}",
        shown(&args.problems),
        shown(&args.out),
        args.repeat
    )));
    bar.finish_and_clear();
    let title = "screwgrasp report";
    w.write("report.md", &doc::markdown(title, &blocks))?;
    w.write("report.html", &doc::html(title, &blocks))?;
    let mut err = std::io::stderr();
    let _ = writeln!(
        err,
        "screwgrasp report: wrote {} files in {}:",
        w.written.len(),
        shown(&args.out)
    );
    for path in &w.written {
        let _ = writeln!(err, "  {}", shown(path));
    }
    Ok(Exit::Done)
}

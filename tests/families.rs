//! Worst cases over sets of loads, judged by solving every load on its own
//! with [`allocate`] (no warm start, no bound, no skipping):
//!
//! - the same verdict: infeasible exactly when some load cannot be held;
//! - the same worst value to 1e-7 relative, and the reported load needs it;
//! - random loads inside the box need no more than the worst value (the
//!   convexity that makes the vertices enough);
//! - `loads_solved + loads_skipped` is the number of loads.
//!
//! `SCREWGRASP_FAMILY_CASES` sets the number of random families (default
//! 300, sized for CI).

mod common;

use common::*;
use rand::Rng;
use screwgrasp::allocate::{Objective, Settings, Status, Task, allocate};
use screwgrasp::random::{ModelMix, RandomSpec, ShapeKind, random_problem};
use screwgrasp::{Disturbance, Grasp, Real, Vector3, Wrench, worst_case};

fn count() -> usize {
    std::env::var("SCREWGRASP_FAMILY_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(300)
}

/// A random grasp, load and task.
fn problem(seed: u64, r: &mut impl Rng) -> (Grasp, Wrench, Task) {
    let sizes = [2usize, 3, 3, 4, 5, 6, 8, 12];
    let spec = RandomSpec {
        contacts: sizes[r.random_range(0..sizes.len())],
        shape: ShapeKind::ALL[r.random_range(0..4)],
        models: [ModelMix::Point, ModelMix::Soft, ModelMix::Mixed][r.random_range(0..3)],
        friction: (0.2, r.random_range(0.4..1.5)),
        bounds: r.random_bool(0.3),
        ..RandomSpec::default()
    };
    let p = random_problem(&spec, seed).unwrap();
    let margin = if r.random_bool(0.3) { 0.2 } else { 0.0 };
    let task = Task::new(Objective::ALL[r.random_range(0..3)]).with_friction_margin(margin);
    (p.grasp, p.external, task)
}

/// A random box around `w`: each half width zero or up to a fraction of the
/// load's size (torques over the grasp's spread).
fn random_box(r: &mut impl Rng, grasp: &Grasp, w: &Wrench) -> Disturbance {
    let f = w.force.norm().max(1.0);
    let l = grasp.spread().max(1e-3);
    let mut pick = |scale: Real| {
        Vector3::from_fn(|_, _| {
            if r.random_bool(0.6) {
                scale * r.random_range(0.01..0.6)
            } else {
                0.0
            }
        })
    };
    Disturbance::Box {
        force_half_widths: pick(f),
        torque_half_widths: pick(f * l),
    }
}

fn random_list(r: &mut impl Rng, grasp: &Grasp, w: &Wrench) -> Disturbance {
    let f = w.force.norm().max(1.0);
    let l = grasp.spread().max(1e-3);
    let n = r.random_range(1..12);
    Disturbance::List(
        (0..n)
            .map(|_| {
                Wrench::new(
                    vec3(r, 0.5 * f),
                    if r.random_bool(0.5) {
                        vec3(r, 0.5 * f * l)
                    } else {
                        Vector3::zeros()
                    },
                )
            })
            .collect(),
    )
}

#[test]
fn the_worst_case_agrees_with_solving_every_load() {
    let mut r = rng(77);
    let (mut solved, mut skipped, mut loads, mut infeasible) = (0, 0, 0, 0);
    // Over the families where every load holds: loads, solved, auxiliary.
    let (mut held, mut held_solved, mut aux) = (0, 0, 0);
    for seed in 0..count() as u64 {
        let (grasp, w, task) = problem(seed, &mut r);
        let d = if r.random_bool(0.75) {
            random_box(&mut r, &grasp, &w)
        } else {
            random_list(&mut r, &grasp, &w)
        };
        let what = format!("seed {seed}: {} contacts, {task:?}, {d:?}", grasp.len());
        let settings = Settings::default();
        let family = worst_case(&grasp, &w, &d, &task, &settings).unwrap();
        let each: Vec<_> = d
            .loads(&w)
            .iter()
            .map(|l| allocate(&grasp, l, &task, &settings).unwrap())
            .collect();
        assert_eq!(
            family.loads_solved + family.loads_skipped,
            each.len(),
            "{what}"
        );
        solved += family.loads_solved;
        skipped += family.loads_skipped;
        loads += each.len();
        if each
            .iter()
            .any(|a| matches!(a.status, Status::SolverFailure(_)))
        {
            continue;
        }
        let any_infeasible = each
            .iter()
            .any(|a| matches!(a.status, Status::Infeasible(_)));
        match &family.allocation.status {
            Status::Infeasible(_) => {
                infeasible += 1;
                assert!(any_infeasible, "{what}: infeasible, but every load holds");
                assert!(family.value.is_none(), "{what}");
                // The reported load is one that cannot be held.
                let alone = allocate(&grasp, &family.load, &task, &settings).unwrap();
                assert!(
                    matches!(alone.status, Status::Infeasible(_)),
                    "{what}: the reported load holds"
                );
            }
            Status::Optimal(o) => {
                assert!(!any_infeasible, "{what}: a load cannot be held");
                held += each.len();
                held_solved += family.loads_solved;
                aux += family.auxiliary_programs;
                let worst = each
                    .iter()
                    .filter_map(|a| a.objective_value())
                    .fold(0.0, Real::max);
                let value = family.value.unwrap();
                assert_close(value, worst, worst.max(1e-300), 1e-7, &what);
                assert_close(o.objective_value, value, value.max(1e-300), 1e-12, &what);
                let index = family.load_index;
                let alone = each[index].objective_value().unwrap();
                assert_close(alone, value, value.max(1e-300), 1e-7, &what);
                // Loads inside a box need no more.
                if let Disturbance::Box {
                    force_half_widths: fh,
                    torque_half_widths: th,
                } = &d
                {
                    for _ in 0..3 {
                        let inner = Wrench::new(
                            w.force + fh.map(|h| h * r.random_range(-1.0..=1.0)),
                            w.torque + th.map(|h| h * r.random_range(-1.0..=1.0)),
                        );
                        let a = allocate(&grasp, &inner, &task, &settings).unwrap();
                        if let Some(x) = a.objective_value() {
                            assert!(
                                x <= value * (1.0 + 1e-7) + 1e-12,
                                "{what}: an inner load needs {x} > {value}"
                            );
                        }
                    }
                }
            }
            Status::SolverFailure(t) => panic!("{what}: the family failed ({t:?})"),
        }
    }
    eprintln!(
        "families: {loads} loads, {solved} solved, {skipped} skipped; {infeasible} infeasible \
         families; where every load holds: {held} loads, {held_solved} solved, {aux} auxiliary"
    );
    // The bounds do their work: over 10 000 families, 29 % of the loads
    // where every load holds were solved.
    assert!(
        held_solved * 2 < held,
        "{held_solved} of {held} loads solved where every load holds"
    );
}

#[test]
fn ranking_gives_the_order_of_full_solves_with_fewer_programs() {
    use screwgrasp::{Candidate, Standing, rank};
    let mut r = rng(78);
    let (mut programs, mut loads, mut full_programs) = (0, 0, 0);
    for set in 0..(count() / 10).max(10) as u64 {
        let objective = Objective::ALL[r.random_range(0..3)];
        let k = r.random_range(2..7);
        let candidates: Vec<Candidate> = (0..k)
            .map(|j| {
                let (grasp, w, _) = problem(1000 * set + j, &mut r);
                let disturbance = Some(random_box(&mut r, &grasp, &w));
                Candidate {
                    grasp,
                    external: w,
                    disturbance,
                    task: Task::new(objective),
                }
            })
            .collect();
        let settings = Settings::default();
        let ranking = rank(&candidates, &settings).unwrap();
        assert_eq!(ranking.order.len(), k as usize);
        // Each candidate solved in full, on its own.
        let full: Vec<(Option<Real>, bool, usize)> = candidates
            .iter()
            .map(|c| {
                let d = c.disturbance.as_ref().unwrap();
                let w = worst_case(&c.grasp, &c.external, d, &c.task, &settings).unwrap();
                let infeasible = matches!(w.allocation.status, Status::Infeasible(_));
                (w.value, infeasible, w.loads_solved + w.auxiliary_programs)
            })
            .collect();
        full_programs += full.iter().map(|f| f.2).sum::<usize>();
        programs += ranking.programs;
        loads += ranking.loads;
        let mut last = Real::NEG_INFINITY;
        let mut seen_infeasible = false;
        for p in &ranking.order {
            let (value, infeasible, _) = full[p.candidate];
            let what = format!("set {set}, candidate {}: {:?}", p.candidate, p.standing);
            match &p.standing {
                Standing::Infeasible(_) => {
                    assert!(infeasible, "{what}");
                    seen_infeasible = true;
                }
                Standing::Failed(_) => {}
                Standing::Solved(w) => {
                    assert!(!seen_infeasible, "{what}: after an infeasible one");
                    let (v, x) = (w.value.unwrap(), value.unwrap());
                    assert_close(v, x, x.max(1e-300), 1e-7, &what);
                    assert!(x >= last * (1.0 - 1e-7), "{what}: out of order");
                    last = x;
                }
                Standing::Bounded { lower, upper } => {
                    assert!(!seen_infeasible, "{what}: after an infeasible one");
                    let x = value.unwrap();
                    assert!(
                        *lower <= x * (1.0 + 1e-9) && x <= upper * (1.0 + 1e-7),
                        "{what}: full value {x} outside"
                    );
                    assert!(x >= last * (1.0 - 1e-7), "{what}: out of order");
                    last = x;
                }
            }
        }
    }
    eprintln!(
        "ranking: {programs} programs; every candidate solved in full: {full_programs}; \
         every load of every candidate: {loads}"
    );
    assert!(
        programs < loads,
        "the ranking solved {programs} of {loads} loads"
    );
}

fn problem_file(name: &str) -> screwgrasp::Problem {
    screwgrasp::Problem::from_file(std::path::Path::new(name)).unwrap()
}

/// The solution of a bundled problem with a disturbance: its worst case
/// against every vertex allocated alone, and the JSON fields of the format.
#[test]
fn the_swinging_tripod_reports_its_worst_vertex() {
    use screwgrasp::problem::SolutionOut;
    let p = problem_file("problems/tripod_swinging_load.json");
    let settings = Settings::default();
    let answer = p.answer(&p.task, &settings).unwrap();
    let s = SolutionOut::of(&p, &answer);
    let w = s.worst_case.as_ref().unwrap();
    assert_eq!(w.loads_solved + w.loads_skipped, 64);
    // The pyramids' bounds leave a load or two to solve.
    assert!(w.loads_solved <= 3, "{} loads solved", w.loads_solved);
    let d = p.disturbance.as_ref().unwrap();
    let worst = d
        .loads(&p.external)
        .iter()
        .map(|l| allocate(&p.grasp, l, &p.task, &settings).unwrap())
        .map(|a| a.objective_value().unwrap())
        .fold(0.0, Real::max);
    let v = w.objective_value.unwrap();
    assert_close(v, worst, worst, 1e-7, "worst value");
    assert_eq!(
        s.objective_value,
        Some(v),
        "the fields describe the worst load"
    );
    // The reported load is a vertex and needs the worst value alone.
    let load = Wrench::new(w.load.force.into(), w.load.torque.into());
    let alone = allocate(&p.grasp, &load, &p.task, &settings).unwrap();
    assert_close(
        alone.objective_value().unwrap(),
        v,
        v,
        1e-7,
        "the worst load",
    );
    let json = serde_json::to_value(&s).unwrap();
    for key in ["load", "objective_value", "loads_solved", "loads_skipped"] {
        assert!(json["worst_case"].get(key).is_some(), "worst_case.{key}");
    }
    // A problem without a disturbance has no worst_case object.
    let plain = problem_file("problems/tripod_sphere.json");
    let a = plain.answer(&plain.task, &settings).unwrap();
    assert!(
        serde_json::to_value(SolutionOut::of(&plain, &a))
            .unwrap()
            .get("worst_case")
            .is_none()
    );
}

#[test]
fn disturbances_round_trip_and_bad_ones_name_their_field() {
    use screwgrasp::{InputErrorKind, Problem};
    for name in [
        "problems/tripod_swinging_load.json",
        "problems/quadruped_shoves.json",
    ] {
        let p = problem_file(name);
        let again = Problem::from_json(&p.to_json().to_string()).unwrap();
        assert_eq!(again, p, "{name}");
    }
    let base = r#"{"contacts": [{"position": [0, 0, 0], "normal": [0, 0, 1], "friction": 0.5}],
        "external_wrench": {"force": [0, 0, -1e99]}, "disturbance": "#;
    type Kind = fn(&InputErrorKind) -> bool;
    let cases: [(&str, &str, Kind); 8] = [
        (
            r#"{"force_half_widths": [1, -1, 0]}"#,
            "disturbance.force_half_widths[1]",
            |k| matches!(k, InputErrorKind::Negative { .. }),
        ),
        (
            r#"{"torque_half_widths": [1, 0]}"#,
            "disturbance.torque_half_widths",
            |k| matches!(k, InputErrorKind::WrongLength { .. }),
        ),
        (r#"{"wrenches": []}"#, "disturbance.wrenches", |k| {
            matches!(k, InputErrorKind::Empty)
        }),
        (
            r#"{"wrenches": [{"force": [1, 0, 0]}], "force_half_widths": [1, 1, 1]}"#,
            "disturbance.wrenches",
            |k| matches!(k, InputErrorKind::Excludes { .. }),
        ),
        (
            r#"{"wrenches": [{"torque": [1, 0, 0]}]}"#,
            "disturbance.wrenches[0].force",
            |k| matches!(k, InputErrorKind::Missing),
        ),
        (
            r#"{"force_half_width": [1, 1, 1]}"#,
            "disturbance.force_half_width",
            |k| matches!(k, InputErrorKind::UnknownField { .. }),
        ),
        // Widths and offsets that are valid alone but put a load past 1e100
        // (once refused by `solve` as the external wrench's fault, while
        // `validate` said ok and `analyze` solved).
        (
            r#"{"force_half_widths": [0, 0, 1e100]}"#,
            "disturbance.force_half_widths[2]",
            |k| matches!(k, InputErrorKind::LoadOutOfRange { .. }),
        ),
        (
            r#"{"wrenches": [{"force": [0, 0, 0]}, {"force": [0, 0, -1e100], "torque": [0, 1, 0]}]}"#,
            "disturbance.wrenches[1].force[2]",
            |k| matches!(k, InputErrorKind::LoadOutOfRange { .. }),
        ),
    ];
    for (d, field, kind) in cases {
        let text = format!("{base}{d}}}");
        let e = Problem::from_json(&text).unwrap_err();
        let f = e.fields();
        assert!(
            f.iter().any(|e| e.field == field && kind(&e.kind)),
            "{d}: {f:?}"
        );
    }
}

/// `locate` with a load: each candidate's allocation is the three-contact
/// grasp's own (built here from the candidate's point and normal), and the
/// least is marked.
#[test]
fn locate_with_a_load_marks_the_candidate_that_needs_least_force() {
    use screwgrasp::Contact;
    use screwgrasp::problem::LocateOut;
    let p = problem_file("problems/locate_third_finger.json");
    let out = LocateOut::new(&p, &Settings::default()).unwrap();
    let cs = p.grasp.contacts();
    let finger = cs.get(2).unwrap_or(&cs[0]).model;
    let settings = Settings::default();
    let mut values = Vec::new();
    for c in &out.candidates {
        let third = Contact::new(c.position.into(), c.normal.into(), finger).unwrap();
        let g = Grasp::new(vec![cs[0], cs[1], third]).unwrap();
        let a = allocate(&g, &p.external, &p.task, &settings).unwrap();
        let expected = a.objective_value().unwrap_or(Real::INFINITY);
        let got = c.allocation.as_ref().unwrap();
        if let Some(v) = got.worst_value {
            assert_close(v, expected, expected, 1e-7, "candidate");
        } else {
            let (lo, hi) = (got.lower_bound.unwrap(), got.upper_bound.unwrap());
            assert!(lo <= expected * (1.0 + 1e-9) && expected <= hi * (1.0 + 1e-7));
        }
        values.push(expected);
    }
    let best = (0..values.len())
        .min_by(|&a, &b| values[a].total_cmp(&values[b]))
        .unwrap();
    assert_eq!(out.least_force, Some(best));
}

/// The file's third contact is the third finger's template with its
/// normal-force bounds: a candidate that cannot be held within them is
/// infeasible (it was ranked as held, the bounds dropped), and a lower
/// bound raises its objective as in the grasp built here.
#[test]
fn locate_keeps_the_third_fingers_bounds() {
    use screwgrasp::problem::{LocateOut, Problem};
    let p = problem_file("problems/locate_third_finger.json");
    let cs = p.grasp.contacts().to_vec();
    // A template third contact (where it sits plays no part): a point
    // contact with μ = 0.6.
    let template = screwgrasp::Contact::new(
        Vector3::new(0.0, 0.0, 0.03),
        Vector3::new(0.0, 0.0, -1.0),
        screwgrasp::ContactModel::Point { friction: 0.6 },
    )
    .unwrap();
    let settings = Settings::default();
    for (lo, hi) in [(0.0, Some(0.3)), (3.0, None), (0.5, Some(5.0))] {
        let third = template.with_normal_force_bounds(lo, hi).unwrap();
        let bounded = Problem {
            grasp: Grasp::new(vec![cs[0], cs[1], third]).unwrap(),
            ..p.clone()
        };
        let out = LocateOut::new(&bounded, &Settings::default()).unwrap();
        assert!(!out.candidates.is_empty());
        for c in &out.candidates {
            let finger =
                screwgrasp::Contact::new(c.position.into(), c.normal.into(), template.model)
                    .unwrap()
                    .with_normal_force_bounds(lo, hi)
                    .unwrap();
            let g = Grasp::new(vec![cs[0], cs[1], finger]).unwrap();
            let a = allocate(&g, &p.external, &p.task, &settings).unwrap();
            let got = c.allocation.as_ref().unwrap();
            assert_eq!(got.status, a.status.name(), "bounds {lo} to {hi:?}");
            if let Some(expected) = a.objective_value() {
                // Solved in full, or left as an interval the order needed no
                // further.
                match got.worst_value {
                    Some(v) => assert_close(v, expected, expected, 1e-7, "candidate"),
                    None => {
                        let (l, h) = (got.lower_bound.unwrap(), got.upper_bound.unwrap());
                        assert!(l <= expected * (1.0 + 1e-9) && expected <= h * (1.0 + 1e-7));
                    }
                }
            }
        }
    }
}

/// The command line: `rank` on the bundled candidates orders them as their
/// full worst cases do; mixed objectives are refused.
#[test]
fn rank_on_the_command_line() {
    use assert_cmd::Command;
    let mut files: Vec<String> = std::fs::read_dir("problems/candidates")
        .unwrap()
        .map(|e| e.unwrap().path().display().to_string())
        .collect();
    files.sort();
    let out = Command::cargo_bin("screwgrasp")
        .unwrap()
        .arg("rank")
        .args(&files)
        .arg("--json")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let settings = Settings::default();
    let mut last = 0.0;
    for c in v["candidates"].as_array().unwrap() {
        let p = problem_file(c["candidate"].as_str().unwrap());
        let d = p.disturbance.as_ref().unwrap();
        let full = worst_case(&p.grasp, &p.external, d, &p.task, &settings).unwrap();
        let x = full.value.unwrap();
        assert!(x >= last, "out of order");
        last = x;
        let (lo, hi) = (
            c["lower_bound"].as_f64().unwrap(),
            c["upper_bound"].as_f64().unwrap(),
        );
        assert!(lo <= x * (1.0 + 1e-9) && x <= hi * (1.0 + 1e-7), "{c}");
    }
    let mixed = Command::cargo_bin("screwgrasp")
        .unwrap()
        .args([
            "rank",
            "problems/candidates/low.json",
            "problems/objective_min_max_normal.json",
        ])
        .output()
        .unwrap();
    assert_eq!(mixed.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&mixed.stderr).contains("objective"));
}

#[test]
fn loads_tiny_against_the_force_scale_are_not_skipped() {
    // The pyramids' bounds took tolerances absolute in scaled units: a
    // load 1e-12 of the force scale (a zero nominal load, whose scale is
    // 1 N, with a box of 1e-14 N) kept the last load's basis as its
    // "bound", and the family skipped its worst vertex (values 18 % to 82 %
    // low), or an infeasible one. The same family in newtons is the check:
    // optima are homogeneous in the load.
    let mut r = rng(5150);
    let mut compared = 0;
    for seed in 0..60u64 {
        // Without normal-force bounds, so that the optimum is homogeneous.
        let (grasp, _, task) = problem(seed, &mut r);
        let grasp = grasp.relaxed();
        let zero = Wrench::ZERO;
        let tiny = 1e-14;
        let Disturbance::Box {
            force_half_widths: fh,
            torque_half_widths: th,
        } = random_box(
            &mut r,
            &grasp,
            &Wrench::new(Vector3::new(0.0, 0.0, 1.0), Vector3::zeros()),
        )
        else {
            unreachable!()
        };
        let scaled = |k: Real| Disturbance::Box {
            force_half_widths: fh * k,
            torque_half_widths: th * k,
        };
        let settings = Settings::default();
        let small = worst_case(&grasp, &zero, &scaled(tiny), &task, &settings).unwrap();
        let large = worst_case(&grasp, &zero, &scaled(1.0), &task, &settings).unwrap();
        let what = format!("seed {seed}: {} contacts, {task:?}", grasp.len());
        assert_eq!(
            small.allocation.status.name(),
            large.allocation.status.name(),
            "{what}"
        );
        if let (Some(a), Some(b)) = (small.value, large.value) {
            // N, or N² for min_force_norm.
            let power = if task.objective == Objective::MinForceNorm {
                2
            } else {
                1
            };
            let expected = b * tiny.powi(power);
            assert_close(a, expected, expected.max(1e-300), 1e-6, &what);
            compared += 1;
        }
    }
    assert!(compared >= 20, "{compared} families compared");
}

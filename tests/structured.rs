//! The structured interior-point method against clarabel on the same
//! programs: random problems of 1 to 256 contacts, every objective and
//! contact model, bounds, margins, lengths from 1e-4 to 1e2 m and forces
//! from 1e-3 to 1e5 N, each solved with `--engine structured` and `--engine
//! clarabel` (the same formulation, the same scaled program).
//!
//! - Optimal: the statuses agree and the objectives agree to 1e-7.
//! - Infeasible: both certificates verify (the tests' own checker).
//! - Where clarabel alone reports trouble, the structured answer verifies.
//! - Where the structured method does not conclude alone, `auto` hands over
//!   to clarabel and its answer verifies; such hand-overs stay rare.
//! - The reusable allocator's warm starts give what fresh clarabel solves
//!   give.
//! - Contact generation (`auto`, `min_normal_sum`, 16 contacts or more)
//!   gives the optimum clarabel finds on the whole program.
//!
//! `SCREWGRASP_DIFFERENTIAL` sets the number of random problems (default
//! 3000, sized for CI; a local run reported in the README used more).

mod common;

use common::*;
use rand::Rng;
use screwgrasp::allocate::{
    Allocation, Engine, EngineChoice, Objective, PathChoice, ReusableAllocator, Settings, Status,
    Task, allocate,
};
use screwgrasp::random::{ModelMix, RandomSpec, ShapeKind, random_problem};
use screwgrasp::{Grasp, Real, Vector3, Wrench};

fn count() -> usize {
    std::env::var("SCREWGRASP_DIFFERENTIAL")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3000)
}

/// A random problem of the ranges above, from `seed`.
fn problem(seed: u64, r: &mut impl Rng) -> (Grasp, Wrench, Task, PathChoice) {
    let sizes = [1usize, 2, 3, 3, 3, 4, 5, 6, 8, 12, 16, 24, 32, 64, 128, 256];
    let contacts = sizes[r.random_range(0..sizes.len())];
    let models = [
        ModelMix::Point,
        ModelMix::Soft,
        ModelMix::Mixed,
        ModelMix::Frictionless,
    ][r.random_range(0..4)];
    let spec = RandomSpec {
        contacts,
        shape: ShapeKind::ALL[r.random_range(0..4)],
        models,
        friction: (0.0, r.random_range(0.1..2.0)),
        bounds: r.random_bool(0.4),
        ..RandomSpec::default()
    };
    let p = random_problem(&spec, seed).unwrap();
    let lf = 10f64.powf(r.random_range(-4.0..=2.0)) / 0.05;
    let ff = 10f64.powf(r.random_range(-3.0..=5.0)) / 10.0;
    let (grasp, w) = rescale(&p.grasp, &p.external, lf, ff);
    let margin = if r.random_bool(0.3) {
        r.random_range(0.0..0.5)
    } else {
        0.0
    };
    let task = Task::new(Objective::ALL[r.random_range(0..3)]).with_friction_margin(margin);
    let path = if contacts == 3 && r.random_bool(0.5) {
        PathChoice::Auto
    } else {
        PathChoice::General
    };
    (grasp, w, task, path)
}

fn solve(
    grasp: &Grasp,
    w: &Wrench,
    task: &Task,
    path: PathChoice,
    engine: EngineChoice,
) -> Allocation {
    let settings = Settings::default().with_path(path).with_engine(engine);
    allocate(grasp, w, task, &settings).unwrap()
}

/// The general path's optimum by clarabel with every tolerance at 1e-11,
/// where clarabel fully solves it.
fn tight_reference(grasp: &Grasp, w: &Wrench, task: &Task) -> Option<Real> {
    let tight = clarabel::solver::DefaultSettings {
        verbose: false,
        presolve_enable: false,
        tol_feas: 1e-11,
        tol_gap_abs: 1e-11,
        tol_gap_rel: 1e-11,
        max_iter: 400,
        ..clarabel::solver::DefaultSettings::default()
    };
    let r = screwgrasp::allocate::bench_support::raw_general_solve(grasp, w, task, tight);
    r.objective.filter(|_| r.solved)
}

/// Asserts that our optimum `a` and clarabel's `b` have objectives within
/// 1e-7 (relative); returns the gap and whether clarabel's default answer
/// was the one off. clarabel's tolerances (1e-9 of norms of the whole
/// program) can leave it 1e-7 from the optimum on large grasps, and on
/// some it stops "almost solved": a tight clarabel solve then decides
/// where it fully solves; where even that does not, ours must be the lower
/// (both are verified feasible, so the lower is the nearer the optimum).
#[track_caller]
fn objective_gap(
    grasp: &Grasp,
    w: &Wrench,
    task: &Task,
    a: &screwgrasp::allocate::Optimum,
    b: &screwgrasp::allocate::Optimum,
    what: &str,
) -> (Real, bool) {
    let (x, y) = (a.objective_value, b.objective_value);
    let mut rel = (x - y).abs() / x.abs().max(y.abs()).max(1e-300);
    let off = rel > 1e-7;
    if off {
        match tight_reference(grasp, w, task) {
            Some(tight) => rel = (x - tight).abs() / tight.abs().max(1e-300),
            None => {
                assert!(x <= y, "{what}: ours {x} above clarabel {y}");
                rel = 0.0;
            }
        }
    }
    assert!(
        rel <= 1e-7,
        "{what}: objectives {x} (ours) and {y} (clarabel), {rel:e} apart"
    );
    (rel, off)
}

#[test]
fn the_structured_method_agrees_with_clarabel_on_the_same_programs() {
    let mut r = rng(2024);
    let (mut optimal, mut infeasible, mut handed_over, mut clarabel_off) = (0, 0, 0, 0);
    // Clarabel alone in trouble where the structured method's answer
    // verified (above, by the tests' own checker).
    let mut clarabel_trouble = 0;
    let mut worst: Real = 0.0;
    for seed in 0..count() as u64 {
        let (grasp, w, task, path) = problem(seed, &mut r);
        let what = format!("seed {seed}: {} contacts, {task:?}, {path:?}", grasp.len());
        let ours = solve(&grasp, &w, &task, path, EngineChoice::Structured);
        let theirs = solve(&grasp, &w, &task, path, EngineChoice::Clarabel);
        assert_answer(&grasp, &w, &task, &ours, true, &what);
        assert_answer(&grasp, &w, &task, &theirs, true, &what);
        match (&ours.status, &theirs.status) {
            (Status::Optimal(a), Status::Optimal(b)) => {
                let (rel, off) = objective_gap(&grasp, &w, &task, a, b, &what);
                worst = worst.max(rel);
                clarabel_off += usize::from(off);
                optimal += 1;
            }
            (Status::Infeasible(_), Status::Infeasible(_)) => infeasible += 1,
            (Status::SolverFailure(_), _) => {
                // Not concluded alone: auto hands over (or concludes by
                // another of its routes, contact generation or the other
                // formulation), and its answer holds, with clarabel's status.
                let auto = solve(&grasp, &w, &task, path, EngineChoice::Auto);
                assert_answer(&grasp, &w, &task, &auto, false, &what);
                assert_eq!(auto.status.name(), theirs.status.name(), "{what}");
                assert_ne!(auto.solver.engine, Engine::None, "{what}");
                handed_over += 1;
            }
            (_, Status::SolverFailure(_)) => clarabel_trouble += 1,
            (a, b) => panic!("{what}: structured {a} against clarabel {b}"),
        }
    }
    let n = count();
    println!(
        "{n} problems: {optimal} optimal, {infeasible} infeasible, {handed_over} handed over to clarabel; worst objective difference {worst:e}; {clarabel_off} where clarabel's default answer was the one off by more than 1e-7; {clarabel_trouble} where clarabel alone failed and the structured answer verified"
    );
    assert!(
        optimal > n / 3 && infeasible > n / 20,
        "both outcomes in numbers"
    );
    assert!(
        handed_over * 50 <= n,
        "the structured method alone concluded too rarely: {handed_over} of {n}"
    );
}

#[test]
fn warm_starts_through_the_reusable_allocator_give_what_clarabel_gives() {
    let mut r = rng(2025);
    let mut cycles = 0;
    for seed in 0..60u64 {
        let (grasp, w, task, path) = problem(50_000 + seed, &mut r);
        let settings = Settings::default()
            .with_path(path)
            .with_engine(EngineChoice::Structured);
        let mut reuse = ReusableAllocator::new(grasp.clone(), task, settings).unwrap();
        for step in 0..10 {
            let a = step as Real * 0.3;
            let push = Vector3::new(a.cos(), a.sin(), 0.2) * (0.1 * w.force.norm().max(1e-3));
            let load = w + Wrench::new(push, Vector3::zeros());
            let warm = reuse.solve(&load).unwrap();
            let fresh = solve(&grasp, &load, &task, path, EngineChoice::Clarabel);
            let what = format!("seed {seed} step {step}");
            assert_answer(&grasp, &load, &task, &warm, true, &what);
            if let (Some(x), Some(y)) = (warm.objective_value(), fresh.objective_value()) {
                assert!(
                    (x - y).abs() <= 1e-7 * x.abs().max(y.abs()),
                    "{what}: warm {x} against clarabel {y}"
                );
                cycles += 1;
            }
        }
    }
    assert!(cycles > 200, "{cycles} optimal cycles compared");
}

/// `auto` solves large `min_normal_sum` grasps by contact generation (a
/// few contacts, grown until the rest provably carry no force): on random
/// grasps of 16 to 512 contacts of every model, with bounds, margins and
/// scales as above, its answer verifies independently and its objective
/// is clarabel's on the whole program; an infeasible grasp gets a
/// certificate that verifies on the whole grasp. Most answers carry force
/// at a handful of contacts and take more than one round (generation is
/// what answered, not the whole program).
#[test]
fn contact_generation_gives_the_optimum_of_the_whole_program() {
    let mut r = rng(2026);
    let n = (count() / 10).max(50);
    let (mut optimal, mut infeasible, mut rounds, mut few) = (0, 0, 0, 0);
    let mut worst: Real = 0.0;
    for seed in 0..n as u64 {
        let sizes = [16usize, 24, 32, 48, 64, 128, 256, 512];
        let spec = RandomSpec {
            contacts: sizes[r.random_range(0..sizes.len())],
            shape: ShapeKind::ALL[r.random_range(0..4)],
            models: [
                ModelMix::Point,
                ModelMix::Soft,
                ModelMix::Mixed,
                ModelMix::Frictionless,
            ][r.random_range(0..4)],
            friction: (0.0, r.random_range(0.05..1.5)),
            bounds: r.random_bool(0.4),
            ..RandomSpec::default()
        };
        let p = random_problem(&spec, 90_000 + seed).unwrap();
        let lf = 10f64.powf(r.random_range(-4.0..=2.0)) / 0.05;
        let ff = 10f64.powf(r.random_range(-3.0..=5.0)) / 10.0;
        let (grasp, w) = rescale(&p.grasp, &p.external, lf, ff);
        let margin = if r.random_bool(0.3) {
            r.random_range(0.0..0.5)
        } else {
            0.0
        };
        let task = Task::default().with_friction_margin(margin);
        let what = format!("seed {seed}: {} contacts, {spec:?}", grasp.len());
        let ours = solve(&grasp, &w, &task, PathChoice::Auto, EngineChoice::Auto);
        let theirs = solve(&grasp, &w, &task, PathChoice::Auto, EngineChoice::Clarabel);
        assert_answer(&grasp, &w, &task, &ours, false, &what);
        assert_answer(&grasp, &w, &task, &theirs, true, &what);
        match (&ours.status, &theirs.status) {
            (Status::Optimal(a), Status::Optimal(b)) => {
                worst = worst.max(objective_gap(&grasp, &w, &task, a, b, &what).0);
                let top = a
                    .contacts
                    .iter()
                    .map(|c| c.normal_force)
                    .fold(0.0, Real::max);
                let carrying = a
                    .contacts
                    .iter()
                    .filter(|c| c.normal_force > 1e-6 * top)
                    .count();
                few += usize::from(carrying <= 12);
                rounds += usize::from(ours.solver.attempts >= 2);
                optimal += 1;
            }
            (Status::Infeasible(_), Status::Infeasible(_)) => infeasible += 1,
            (_, Status::SolverFailure(_)) => {}
            (a, b) => panic!("{what}: auto {a} against clarabel {b}"),
        }
    }
    println!(
        "{n} large min_normal_sum problems: {optimal} optimal ({rounds} in two rounds or more, {few} carried by 12 contacts or fewer), {infeasible} infeasible; worst objective difference {worst:e}"
    );
    assert!(
        optimal > n / 2 && infeasible > n / 50,
        "both outcomes in numbers"
    );
    assert!(
        rounds * 3 > optimal,
        "generation took more than one round on {rounds} of {optimal}"
    );
}

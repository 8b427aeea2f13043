//! The allocator's speed, each path and engine beside the plain-clarabel
//! baseline (the full formulation with clarabel's default settings,
//! verbose off; see `screwgrasp::allocate::bench_support::solve_baseline`),
//! all in one run.
//!
//! - `scaling/{general,clarabel,baseline}/N`: N = 3 … 64 point contacts,
//!   the general path with the structured method (`auto`) and with
//!   clarabel alone (`--engine clarabel`).
//! - `three_contact/{screw,screw_clarabel,general,baseline}`.
//! - `reusable/{reusable,fresh,baseline}/N`: a control loop whose external
//!   wrench changes every cycle.
//! - `infeasible/{auto,clarabel,baseline}/N`: grasps that cannot hold
//!   their load, N = 3 and 8, each answered with a verified certificate.
//! - `large/N` and `large_clarabel/N`: 125 to 1000 mixed contacts.
//!
//! Each benchmark but the last two cycles through 16 seeded grasps (point
//! contacts on a 5 cm sphere, μ in [0.4, 0.8] (0.05 to 0.3 for the
//! infeasible ones), a 10 N load with a small torque). `python3
//! benches/medians.py` prints the medians and ratios afterwards.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use screwgrasp::allocate::bench_support::solve_baseline;
use screwgrasp::allocate::{
    EngineChoice, PathChoice, ReusableAllocator, Settings, Status, Task, allocate,
};
use screwgrasp::random::{ModelMix, RandomSpec, ShapeKind, random_problem};
use screwgrasp::{Grasp, Vector3, Wrench};
use std::hint::black_box;
use std::time::Duration;

/// 16 feasible problems with `n` point contacts (both paths optimal).
fn problems(n: usize) -> Vec<(Grasp, Wrench)> {
    seeded(n, (0.4, 0.8), |a| a.is_optimal(), n == 3)
}

/// 16 problems with `n` point contacts of `friction` whose allocation on
/// the general path (and on the screw path, with `screw`) satisfies `keep`.
fn seeded(
    n: usize,
    friction: (f64, f64),
    keep: impl Fn(&screwgrasp::allocate::Allocation) -> bool,
    screw: bool,
) -> Vec<(Grasp, Wrench)> {
    let spec = RandomSpec {
        contacts: n,
        shape: ShapeKind::Sphere,
        models: ModelMix::Point,
        friction,
        ..RandomSpec::default()
    };
    let mut out = Vec::new();
    let mut seed = 1000 * n as u64;
    while out.len() < 16 {
        seed += 1;
        let p = random_problem(&spec, seed).unwrap();
        let ok = |path| {
            let s = Settings::default().with_path(path);
            allocate(&p.grasp, &p.external, &Task::default(), &s).is_ok_and(|a| keep(&a))
        };
        if ok(PathChoice::General) && (!screw || ok(PathChoice::Screw)) {
            out.push((p.grasp, p.external));
        }
    }
    out
}

/// Times `allocate` over `ps` in turn.
fn bench_allocate(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    id: BenchmarkId,
    ps: &[(Grasp, Wrench)],
    settings: Settings,
) {
    let task = Task::default();
    let mut i = 0;
    g.bench_function(id, |b| {
        b.iter(|| {
            i = (i + 1) % ps.len();
            black_box(allocate(&ps[i].0, &ps[i].1, &task, &settings))
        })
    });
}

/// Times the baseline over `ps` in turn.
fn bench_baseline(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    id: BenchmarkId,
    ps: &[(Grasp, Wrench)],
) {
    let mut i = 0;
    g.bench_function(id, |b| {
        b.iter(|| {
            i = (i + 1) % ps.len();
            black_box(solve_baseline(&ps[i].0, &ps[i].1))
        })
    });
}

fn configure(c: &mut Criterion) -> criterion::BenchmarkGroup<'_, criterion::measurement::WallTime> {
    let mut g = c.benchmark_group("allocator");
    g.warm_up_time(Duration::from_secs(1));
    g.measurement_time(Duration::from_secs(5));
    g
}

fn scaling(c: &mut Criterion) {
    let mut g = configure(c);
    for n in [3usize, 4, 8, 16, 32, 64] {
        let ps = problems(n);
        let general = Settings::default().with_path(PathChoice::General);
        bench_allocate(&mut g, BenchmarkId::new("scaling/general", n), &ps, general);
        let clarabel = general.with_engine(EngineChoice::Clarabel);
        bench_allocate(
            &mut g,
            BenchmarkId::new("scaling/clarabel", n),
            &ps,
            clarabel,
        );
        bench_baseline(&mut g, BenchmarkId::new("scaling/baseline", n), &ps);
    }
    g.finish();
}

fn three_contact(c: &mut Criterion) {
    let mut g = configure(c);
    let ps = problems(3);
    let screw = Settings::default().with_path(PathChoice::Screw);
    for (name, settings) in [
        ("screw", screw),
        ("screw_clarabel", screw.with_engine(EngineChoice::Clarabel)),
        (
            "general",
            Settings::default().with_path(PathChoice::General),
        ),
    ] {
        bench_allocate(
            &mut g,
            BenchmarkId::new("three_contact", name),
            &ps,
            settings,
        );
    }
    bench_baseline(&mut g, BenchmarkId::new("three_contact", "baseline"), &ps);
    g.finish();
}

/// Grasps that cannot hold their load: the answer is a verified escape
/// twist, from the structured method's diverging iterates (`auto`) or
/// from clarabel's certificate (`clarabel`, as before the method had
/// them).
fn infeasible(c: &mut Criterion) {
    let mut g = configure(c);
    for n in [3usize, 8] {
        let is_infeasible =
            |a: &screwgrasp::allocate::Allocation| matches!(a.status, Status::Infeasible(_));
        let ps = seeded(n, (0.05, 0.3), is_infeasible, false);
        let auto = Settings::default();
        bench_allocate(&mut g, BenchmarkId::new("infeasible/auto", n), &ps, auto);
        let clarabel = auto.with_engine(EngineChoice::Clarabel);
        bench_allocate(
            &mut g,
            BenchmarkId::new("infeasible/clarabel", n),
            &ps,
            clarabel,
        );
        bench_baseline(&mut g, BenchmarkId::new("infeasible/baseline", n), &ps);
    }
    g.finish();
}

fn reusable(c: &mut Criterion) {
    let mut g = configure(c);
    for n in [3usize, 8, 32] {
        let ps = problems(n);
        // A cycle of loads around each problem's: the control loop's input.
        let loads: Vec<Vec<Wrench>> = ps
            .iter()
            .map(|(_, w)| {
                (0..8)
                    .map(|k| {
                        let a = k as f64 * 0.7;
                        *w + Wrench::new(
                            Vector3::new(a.cos(), a.sin(), 0.0) * 0.5,
                            Vector3::zeros(),
                        )
                    })
                    .collect()
            })
            .collect();
        let (task, settings) = (Task::default(), Settings::default());
        let mut reusers: Vec<ReusableAllocator> = ps
            .iter()
            .filter_map(|(grasp, _)| ReusableAllocator::new(grasp.clone(), task, settings).ok())
            .collect();
        let (mut i, mut k) = (0, 0);
        g.bench_function(BenchmarkId::new("reusable/reusable", n), |b| {
            b.iter(|| {
                i = (i + 1) % reusers.len();
                k = (k + 1) % 8;
                black_box(reusers[i].solve(&loads[i][k]))
            })
        });
        g.bench_function(BenchmarkId::new("reusable/fresh", n), |b| {
            b.iter(|| {
                i = (i + 1) % ps.len();
                k = (k + 1) % 8;
                black_box(allocate(&ps[i].0, &loads[i][k], &task, &settings))
            })
        });
        g.bench_function(BenchmarkId::new("reusable/baseline", n), |b| {
            b.iter(|| {
                i = (i + 1) % ps.len();
                k = (k + 1) % 8;
                black_box(solve_baseline(&ps[i].0, &loads[i][k]))
            })
        });
    }
    g.finish();
}

/// Large grasps, 125 to 1000 mixed contacts: time should stay linear.
fn large(c: &mut Criterion) {
    let mut g = c.benchmark_group("allocator");
    g.sample_size(10);
    g.warm_up_time(Duration::from_secs(1));
    g.measurement_time(Duration::from_secs(6));
    for n in [125usize, 250, 500, 1000] {
        let spec = RandomSpec {
            contacts: n,
            models: ModelMix::Mixed,
            ..RandomSpec::default()
        };
        let p = random_problem(&spec, 77).unwrap();
        let (t, s) = (Task::default(), Settings::default());
        g.bench_function(BenchmarkId::new("large", n), |b| {
            b.iter(|| black_box(allocate(&p.grasp, &p.external, &t, &s)))
        });
        let clarabel = s.with_engine(EngineChoice::Clarabel);
        g.bench_function(BenchmarkId::new("large_clarabel", n), |b| {
            b.iter(|| black_box(allocate(&p.grasp, &p.external, &t, &clarabel)))
        });
    }
    g.finish();
}

criterion_group!(benches, scaling, three_contact, reusable, infeasible, large);
criterion_main!(benches);

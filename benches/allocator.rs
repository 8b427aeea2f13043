//! The allocator's speed, each path beside the plain-clarabel baseline
//! (the full formulation with clarabel's default settings, verbose off;
//! see `screwgrasp::allocate::bench_support::solve_baseline`), all in one run.
//!
//! - `scaling/{general,baseline}/N`: N = 3 … 64 point contacts.
//! - `three_contact/{screw,general,baseline}`.
//! - `reusable/{reusable,fresh,baseline}/N`: a control loop whose external
//!   wrench changes every cycle.
//!
//! Each benchmark cycles through 16 seeded feasible grasps (point contacts
//! on a 5 cm sphere, μ in [0.4, 0.8], a 10 N load with a small torque).
//! `python3 benches/medians.py` prints the medians and ratios afterwards.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use screwgrasp::allocate::bench_support::solve_baseline;
use screwgrasp::allocate::{PathChoice, ReusableAllocator, Settings, Task, allocate};
use screwgrasp::random::{ModelMix, RandomSpec, ShapeKind, random_problem};
use screwgrasp::{Grasp, Vector3, Wrench};
use std::hint::black_box;
use std::time::Duration;

/// 16 feasible problems with `n` point contacts (both paths optimal).
fn problems(n: usize) -> Vec<(Grasp, Wrench)> {
    let spec = RandomSpec {
        contacts: n,
        shape: ShapeKind::Sphere,
        models: ModelMix::Point,
        friction: (0.4, 0.8),
        ..RandomSpec::default()
    };
    let mut out = Vec::new();
    let mut seed = 1000 * n as u64;
    while out.len() < 16 {
        seed += 1;
        let p = random_problem(&spec, seed).unwrap();
        let ok = |path| {
            let s = Settings::default().with_path(path);
            allocate(&p.grasp, &p.external, &Task::default(), &s).is_ok_and(|a| a.is_optimal())
        };
        let screw_ok = n != 3 || ok(PathChoice::Screw);
        if ok(PathChoice::General) && screw_ok {
            out.push((p.grasp, p.external));
        }
    }
    out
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
        let task = Task::default();
        let mut i = 0;
        g.bench_with_input(BenchmarkId::new("scaling/general", n), &ps, |b, ps| {
            b.iter(|| {
                i = (i + 1) % ps.len();
                black_box(allocate(&ps[i].0, &ps[i].1, &task, &general))
            })
        });
        g.bench_with_input(BenchmarkId::new("scaling/baseline", n), &ps, |b, ps| {
            b.iter(|| {
                i = (i + 1) % ps.len();
                black_box(solve_baseline(&ps[i].0, &ps[i].1))
            })
        });
    }
    g.finish();
}

fn three_contact(c: &mut Criterion) {
    let mut g = configure(c);
    let ps = problems(3);
    let mut i = 0;
    for (name, path) in [
        ("screw", PathChoice::Screw),
        ("general", PathChoice::General),
    ] {
        let s = Settings::default().with_path(path);
        g.bench_function(format!("three_contact/{name}"), |b| {
            b.iter(|| {
                i = (i + 1) % ps.len();
                black_box(allocate(&ps[i].0, &ps[i].1, &Task::default(), &s))
            })
        });
    }
    g.bench_function("three_contact/baseline", |b| {
        b.iter(|| {
            i = (i + 1) % ps.len();
            black_box(solve_baseline(&ps[i].0, &ps[i].1))
        })
    });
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
    }
    g.finish();
}

criterion_group!(benches, scaling, three_contact, reusable, large);
criterion_main!(benches);

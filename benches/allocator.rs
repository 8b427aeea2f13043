//! The allocator's speed, each path and engine beside the plain-clarabel
//! baseline (the full formulation with clarabel's default settings,
//! verbose off; see `screwgrasp::allocate::bench_support::solve_baseline`),
//! all in one run.
//!
//! - `scaling/{general,clarabel,baseline}/N`: N = 3 … 64 point contacts,
//!   the general path with the structured method (`auto`: from 16
//!   contacts on, contact generation) and with clarabel alone (`--engine
//!   clarabel`).
//! - `three_contact/{screw,screw_clarabel,general,baseline}`.
//! - `reusable/{reusable,fresh,baseline}/N`: a control loop whose external
//!   wrench changes every cycle.
//! - `reusable_swinging/{auto,whole,fresh}/N`: 125 and 1000 mixed
//!   contacts in a control loop whose load swings so far that the support
//!   keeps changing; failed screens answered by contact generation from
//!   the grown support (`auto`) or by the warm-started whole program
//!   (`--engine structured`), against fresh allocations.
//! - `infeasible/{auto,clarabel,baseline}/N`: grasps that cannot hold
//!   their load, N = 3 and 8, each answered with a verified certificate.
//! - `large/N`, `large_whole/N` and `large_clarabel/N`: 125 to 1000 mixed
//!   contacts; `auto` (contact generation), the structured method on the
//!   whole program (`--engine structured`) and clarabel on it;
//!   `large_refined/400`: 400 contacts, a hundred at tiny lower bounds, whose
//!   answer the dense refinement improves within its work budget.
//! - `agents/{none,loose,binding,none_reusable,binding_reusable}/N`: the
//!   same grasps with two-contact fingers of two joints each, without
//!   agents, with effort limits that do not bind and that bind.
//!
//! Each benchmark but the last two cycles through 16 seeded grasps (point
//! contacts on a 5 cm sphere, μ in [0.4, 0.8] (0.05 to 0.3 for the
//! infeasible ones), a 10 N load with a small torque). `python3
//! benches/medians.py` prints the medians and ratios afterwards.
//! `ALLOCATOR_GROUPS=three_contact,scaling` runs only those groups
//! (setup included; criterion's filter skips only the measuring).

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use screwgrasp::allocate::bench_support::solve_baseline;
use screwgrasp::allocate::{
    EngineChoice, PathChoice, ReusableAllocator, Settings, Status, Task, allocate,
};
use screwgrasp::random::{ModelMix, RandomSpec, ShapeKind, random_problem};
use screwgrasp::{Agent, Grasp, JointModel, Vector3, Wrench};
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

/// Whether the group `name` runs: all of them, unless `ALLOCATOR_GROUPS`
/// lists some (comma-separated, e.g. `three_contact,scaling`). Criterion's
/// own filter only skips the measuring: every group's setup (the large
/// grasps, the seeded infeasible ones, the agents' fingers) would still
/// take minutes before the first filtered benchmark ran.
fn wanted(name: &str) -> bool {
    std::env::var("ALLOCATOR_GROUPS").map_or(true, |g| g.split(',').any(|x| x.trim() == name))
}

fn configure(c: &mut Criterion) -> criterion::BenchmarkGroup<'_, criterion::measurement::WallTime> {
    let mut g = c.benchmark_group("allocator");
    g.warm_up_time(Duration::from_secs(1));
    g.measurement_time(Duration::from_secs(5));
    g
}

fn scaling(c: &mut Criterion) {
    if !wanted("scaling") {
        return;
    }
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
    if !wanted("three_contact") {
        return;
    }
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
    if !wanted("infeasible") {
        return;
    }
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
    if !wanted("reusable") {
        return;
    }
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

/// A control loop on a large grasp whose load swings far (half its size,
/// round a circle in eight cycles), so that the support changes and the
/// screened solve fails in half the cycles (1000 contacts) to three in
/// four (125): `auto` then generates
/// contacts from the support grown by the contacts that broke it, `whole`
/// (`--engine structured`) solves the whole program from the last
/// cycle's point; `fresh` allocates each cycle afresh.
fn reusable_swinging(c: &mut Criterion) {
    if !wanted("reusable_swinging") {
        return;
    }
    let mut g = c.benchmark_group("allocator");
    g.sample_size(10);
    g.warm_up_time(Duration::from_secs(1));
    g.measurement_time(Duration::from_secs(4));
    for n in [125usize, 1000] {
        let spec = RandomSpec {
            contacts: n,
            models: ModelMix::Mixed,
            ..RandomSpec::default()
        };
        let p = random_problem(&spec, 77).unwrap();
        let size = p.external.force.norm();
        let loads: Vec<Wrench> = (0..8)
            .map(|k| {
                let a = k as f64 * 0.7;
                p.external
                    + Wrench::new(
                        Vector3::new(a.cos(), a.sin(), 0.0) * 0.5 * size,
                        Vector3::zeros(),
                    )
            })
            .collect();
        let auto = Settings::default();
        for (name, settings) in [
            ("auto", auto),
            ("whole", auto.with_engine(EngineChoice::Structured)),
        ] {
            let mut r = ReusableAllocator::new(p.grasp.clone(), Task::default(), settings).unwrap();
            let mut k = 0;
            g.bench_function(
                BenchmarkId::new(format!("reusable_swinging/{name}"), n),
                |b| {
                    b.iter(|| {
                        k = (k + 1) % 8;
                        black_box(r.solve(&loads[k]))
                    })
                },
            );
        }
        let (task, mut k) = (Task::default(), 0);
        g.bench_function(BenchmarkId::new("reusable_swinging/fresh", n), |b| {
            b.iter(|| {
                k = (k + 1) % 8;
                black_box(allocate(&p.grasp, &loads[k], &task, &auto))
            })
        });
    }
    g.finish();
}

/// Large grasps, 125 to 1000 mixed contacts: time should stay linear.
fn large(c: &mut Criterion) {
    if !wanted("large") {
        return;
    }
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
        let whole = s.with_engine(EngineChoice::Structured);
        g.bench_function(BenchmarkId::new("large_whole", n), |b| {
            b.iter(|| black_box(allocate(&p.grasp, &p.external, &t, &whole)))
        });
        let clarabel = s.with_engine(EngineChoice::Clarabel);
        g.bench_function(BenchmarkId::new("large_clarabel", n), |b| {
            b.iter(|| black_box(allocate(&p.grasp, &p.external, &t, &clarabel)))
        });
    }
    // 400 contacts, a hundred of them at lower bounds of 1e-8 of a 5e7 N
    // load: the polish's cost triggers the dense refinement at its largest,
    // which its work budget bounds (it took 20 s before).
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/near_critical/bounds_400_contacts.json"
    );
    if let Ok(p) = screwgrasp::Problem::from_file(std::path::Path::new(path)) {
        let s = Settings::default();
        g.bench_function(BenchmarkId::new("large_refined", 400), |b| {
            b.iter(|| black_box(allocate(&p.grasp, &p.external, &p.task, &s)))
        });
    }
    g.finish();
}

/// The grasp with its contacts in two-contact fingers (the last one alone
/// when the count is odd), each with two revolute joints about random
/// axes 5 cm from its contacts, and effort limits three times the efforts
/// of the unconstrained optimum (plus 0.01 N·m), except the first
/// finger's first joint: `factor` times its effort.
fn with_fingers(grasp: &Grasp, w: &Wrench, factor: f64, seed: u64) -> Option<Grasp> {
    let free = allocate(grasp, w, &Task::default(), &Settings::default()).ok()?;
    let forces: Vec<Vector3> = free.contacts().iter().map(|c| c.force).collect();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut unit = || {
        let v = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        v / v.norm().max(1e-9)
    };
    let mut agents = Vec::new();
    for (k, chunk) in (0..grasp.len()).collect::<Vec<_>>().chunks(2).enumerate() {
        // Joint axes through points 5 cm from the finger's first contact.
        let tip = grasp.contacts()[chunk[0]].position;
        let joints: Vec<(Vector3, Vector3)> =
            (0..2).map(|_| (unit(), tip + unit() * 0.05)).collect();
        let rows: Vec<Vec<f64>> = chunk
            .iter()
            .flat_map(|&i| {
                let p = grasp.contacts()[i].position;
                let cols: Vec<Vector3> = joints.iter().map(|(a, o)| a.cross(&(p - o))).collect();
                (0..3).map(move |r| cols.iter().map(|c| c[r]).collect::<Vec<f64>>())
            })
            .collect();
        let model = JointModel::new(&rows).ok()?;
        let need: Vec<f64> = model.torques(&chunk.iter().map(|&i| forces[i]).collect::<Vec<_>>());
        let max = need
            .iter()
            .enumerate()
            .map(|(q, t)| match (k, q) {
                (0, 0) => t.abs() * factor,
                _ => t.abs() * 3.0 + 0.01,
            })
            .collect();
        agents.push(
            Agent::new(format!("finger {k}"), chunk.to_vec())
                .with_joints(model.with_max_torque(max)),
        );
    }
    grasp.clone().with_agents(agents).ok()
}

/// Agents' joint limits: the same grasps without agents, with limits that
/// do not bind (three times the efforts needed) and with one that binds
/// (0.9 times), fresh and in a control loop.
fn agents(c: &mut Criterion) {
    if !wanted("agents") {
        return;
    }
    let mut g = configure(c);
    for n in [3usize, 8, 32] {
        let ps = problems(n);
        let (task, settings) = (Task::default(), Settings::default());
        let loose: Vec<(Grasp, Wrench)> = ps
            .iter()
            .enumerate()
            .filter_map(|(k, (g, w))| Some((with_fingers(g, w, 3.0, k as u64)?, *w)))
            .collect();
        let binding: Vec<(Grasp, Wrench)> = ps
            .iter()
            .enumerate()
            .filter_map(|(k, (g, w))| {
                let b = with_fingers(g, w, 0.9, k as u64)?;
                let a = allocate(&b, w, &task, &settings).ok()?;
                let bound = a
                    .optimum()?
                    .agents
                    .iter()
                    .any(|x| !x.active_limits.is_empty());
                bound.then_some((b, *w))
            })
            .collect();
        let bare: Vec<(Grasp, Wrench)> = binding
            .iter()
            .map(|(g, w)| (Grasp::new(g.contacts().to_vec()).unwrap(), *w))
            .collect();
        bench_allocate(&mut g, BenchmarkId::new("agents/none", n), &bare, settings);
        bench_allocate(
            &mut g,
            BenchmarkId::new("agents/loose", n),
            &loose,
            settings,
        );
        bench_allocate(
            &mut g,
            BenchmarkId::new("agents/binding", n),
            &binding,
            settings,
        );
        for (name, set) in [
            ("agents/none_reusable", &bare),
            ("agents/binding_reusable", &binding),
        ] {
            let mut reusers: Vec<ReusableAllocator> = set
                .iter()
                .filter_map(|(grasp, _)| ReusableAllocator::new(grasp.clone(), task, settings).ok())
                .collect();
            let mut i = 0;
            let mut k = 0u32;
            g.bench_function(BenchmarkId::new(name, n), |b| {
                b.iter(|| {
                    i = (i + 1) % reusers.len();
                    k = k.wrapping_add(1);
                    let a = f64::from(k % 8) * 0.7;
                    let w = set[i].1
                        + Wrench::new(Vector3::new(a.cos(), a.sin(), 0.0) * 0.2, Vector3::zeros());
                    black_box(reusers[i].solve(&w))
                })
            });
        }
    }
    g.finish();
}

criterion_group!(
    benches,
    scaling,
    three_contact,
    reusable,
    reusable_swinging,
    infeasible,
    large,
    agents
);
criterion_main!(benches);

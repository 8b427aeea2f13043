//! Which clarabel settings for this problem class: speed (criterion) and
//! accuracy (printed first) of candidate settings on the general path.
//!
//! The problems: seeded random grasps, 3 to 64 contacts, every shape, model
//! and objective, some with bounds, at scales from millimetres and
//! millinewtons to kilometres and meganewtons, plus near-singular ones
//! (nearly planar tripods, μ from 0.01 to 5 side by side).

use clarabel::solver::DefaultSettings;
use criterion::{Criterion, criterion_group, criterion_main};
use screwgrasp::allocate::bench_support::{chosen_settings, raw_general_solve};
use screwgrasp::allocate::{Objective, Task};
use screwgrasp::random::{ModelMix, RandomSpec, ShapeKind, random_problem, rescale};
use screwgrasp::{Contact, Grasp, Real, Vector3, Wrench};
use std::hint::black_box;

fn problems() -> Vec<(Grasp, Wrench, Task)> {
    let mut out = Vec::new();
    let mut seed = 0;
    for &n in &[3usize, 4, 8, 16, 32, 64] {
        for shape in ShapeKind::ALL {
            for models in [ModelMix::Point, ModelMix::Soft, ModelMix::Mixed] {
                seed += 1;
                let objective = Objective::ALL[seed as usize % 3];
                let spec = RandomSpec {
                    contacts: n,
                    shape,
                    models,
                    bounds: seed % 2 == 0,
                    ..RandomSpec::default()
                };
                let p = random_problem(&spec, seed).unwrap();
                // Units: one in three in mm and mN, one in three in km and MN.
                let (lf, ff): (Real, Real) =
                    [(1.0, 1.0), (1e3, 1e3), (1e-3, 1e6)][seed as usize % 3];
                let (grasp, w) = rescale(&p.grasp, &p.external, lf, ff).unwrap();
                out.push((grasp, w, Task::new(objective)));
            }
        }
    }
    // Nearly planar tripods and wildly mixed friction.
    for (k, tilt) in [1e-2, 1e-3, 1e-4].into_iter().enumerate() {
        let contacts = (0..3)
            .map(|i| {
                let a = i as Real * 2.1;
                let p = Vector3::new(a.cos(), a.sin(), 0.0) * 0.05;
                Contact::point(p, -p + Vector3::z() * tilt, [0.01, 0.5, 5.0][(i + k) % 3]).unwrap()
            })
            .collect();
        out.push((
            Grasp::new(contacts).unwrap(),
            Wrench::new(Vector3::new(0.1, 0.0, -9.81), Vector3::zeros()),
            Task::default(),
        ));
    }
    out
}

fn candidates() -> Vec<(&'static str, DefaultSettings<Real>)> {
    let base = DefaultSettings {
        verbose: false,
        presolve_enable: false,
        ..DefaultSettings::default()
    };
    let no_ir = DefaultSettings {
        iterative_refinement_enable: false,
        ..base.clone()
    };
    let no_reg = DefaultSettings {
        static_regularization_enable: false,
        ..base.clone()
    };
    let both = DefaultSettings {
        iterative_refinement_enable: false,
        static_regularization_enable: false,
        ..base.clone()
    };
    let tight = DefaultSettings {
        tol_feas: 1e-9,
        tol_gap_abs: 1e-9,
        tol_gap_rel: 1e-9,
        ..both.clone()
    };
    let tighter = DefaultSettings {
        tol_feas: 1e-10,
        tol_gap_abs: 1e-10,
        tol_gap_rel: 1e-10,
        ..both.clone()
    };
    let feas10 = DefaultSettings {
        tol_feas: 1e-10,
        ..both.clone()
    };
    let feas10_noeq = DefaultSettings {
        tol_feas: 1e-10,
        equilibrate_enable: false,
        ..both.clone()
    };
    let no_eq = DefaultSettings {
        equilibrate_enable: false,
        ..both.clone()
    };
    let tight_no_eq = DefaultSettings {
        equilibrate_enable: false,
        ..tight.clone()
    };
    vec![
        ("defaults", base),
        ("no_refinement", no_ir),
        ("no_static_reg", no_reg),
        ("both_off", both),
        ("both_off_tol1e-9", tight),
        ("both_off_tol1e-10", tighter),
        ("both_off_feas1e-10", feas10),
        ("both_off_feas1e-10_no_equilibration", feas10_noeq),
        ("both_off_no_equilibration", no_eq),
        ("both_off_tol1e-9_no_equilibration", tight_no_eq),
    ]
}

fn bench(c: &mut Criterion) {
    let problems = problems();
    // Reference objectives: clarabel's defaults with every tolerance at 1e-12.
    let reference: Vec<Option<Real>> = problems
        .iter()
        .map(|(g, w, st)| {
            let tight = DefaultSettings {
                verbose: false,
                presolve_enable: false,
                tol_feas: 1e-12,
                tol_gap_abs: 1e-12,
                tol_gap_rel: 1e-12,
                ..DefaultSettings::default()
            };
            raw_general_solve(g, w, st, tight).objective
        })
        .collect();
    println!(
        "\n{:<36} {:>7} {:>8} {:>11} {:>11} {:>9} {:>10}",
        "settings", "solved", "iters", "raw worst", "raw p99", "polished", "obj error"
    );
    for (name, s) in candidates() {
        let mut solved = 0;
        let mut iters = 0;
        let mut raw = Vec::new();
        let mut polished: Real = 0.0;
        let mut obj_err: Real = 0.0;
        for ((g, w, st), reference) in problems.iter().zip(&reference) {
            let r = raw_general_solve(g, w, st, s.clone());
            iters += r.iterations;
            if r.solved {
                solved += 1;
                raw.push(r.raw_violation);
                polished = polished.max(r.polished_violation);
                if let (Some(o), Some(rf)) = (r.objective, reference) {
                    obj_err = obj_err.max((o - rf).abs() / rf.abs().max(1e-300));
                }
            }
        }
        raw.sort_by(Real::total_cmp);
        let p99 = raw.get(raw.len() * 99 / 100).copied().unwrap_or(Real::NAN);
        println!(
            "{name:<36} {:>3}/{:<3} {:>8.2} {:>11.1e} {:>11.1e} {:>9.1e} {:>10.1e}",
            solved,
            problems.len(),
            iters as Real / problems.len() as Real,
            raw.last().copied().unwrap_or(Real::NAN),
            p99,
            polished,
            obj_err
        );
    }
    // The first-attempt settings the allocator uses, for the record.
    let chosen = chosen_settings(Objective::MinNormalSum, 100);
    println!(
        "chosen: refinement {}, static reg {}, tol_feas {:e}, tol_gap {:e}\n",
        chosen.iterative_refinement_enable,
        chosen.static_regularization_enable,
        chosen.tol_feas,
        chosen.tol_gap_rel
    );

    let mut g = c.benchmark_group("clarabel_settings");
    g.sample_size(20);
    for (name, s) in candidates() {
        g.bench_function(name, |b| {
            b.iter(|| {
                for (gr, w, st) in &problems {
                    black_box(raw_general_solve(gr, w, st, s.clone()));
                }
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

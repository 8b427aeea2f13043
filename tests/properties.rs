//! Property tests over wide ranges (proptest, shrinking to the smallest
//! failing case): lengths from 1e-4 to 1e2 m, forces from 1e-3 to 1e5 N, μ
//! from 0 to 5, 1 to 200 contacts, nearly duplicate contacts, nearly
//! parallel normals, contacts on one side. Every optimal answer passes the
//! independent check; every infeasible one carries a certificate the
//! independent power argument accepts, and is confirmed at the boundary by
//! a slightly relaxed problem staying infeasible only when the certificate
//! says so.
//!
//! `PROPTEST_CASES` sets the number of cases (default 64 per property here,
//! sized for CI).

mod common;

use common::*;
use proptest::prelude::*;
use screwgrasp::allocate::{Objective, Settings, Task, allocate};
use screwgrasp::random::{ModelMix, RandomSpec, ShapeKind, random_problem};
use screwgrasp::{Contact, Grasp, Real, Vector3, Wrench};

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(64)
}

/// A problem drawn by the library's generator, then scaled: lengths by
/// `10^l`, forces by `10^f`, friction coefficients drawn in `[0, mu_max]`.
fn scaled_problem(
    seed: u64,
    contacts: usize,
    l: Real,
    f: Real,
    mu_max: Real,
    kind: usize,
    bounds: bool,
) -> (Grasp, Wrench) {
    let spec = RandomSpec {
        contacts,
        shape: ShapeKind::ALL[kind % 4],
        models: [
            ModelMix::Point,
            ModelMix::Soft,
            ModelMix::Mixed,
            ModelMix::Frictionless,
        ][kind / 4 % 4],
        friction: (0.0, mu_max),
        bounds,
        ..RandomSpec::default()
    };
    let p = random_problem(&spec, seed).unwrap();
    // The generator's 5 cm and 10 N, now 10^l m and 10^f N.
    rescale(
        &p.grasp,
        &p.external,
        10f64.powf(l) / 0.05,
        10f64.powf(f) / 10.0,
    )
}

/// The verdict of one solve, checked independently; the status's name.
fn check(grasp: &Grasp, w: &Wrench, task: &Task) -> &'static str {
    let a = allocate(grasp, w, task, &Settings::default()).unwrap();
    assert_answer(
        grasp,
        w,
        task,
        &a,
        true,
        &format!("proptest {grasp:?} {w:?}"),
    );
    a.status.name()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), ..ProptestConfig::default() })]

    #[test]
    fn wide_ranges(seed in 0u64..1_000_000, contacts in 1usize..=40, l in -4.0f64..=2.0, f in -3.0f64..=5.0,
                   mu_max in 0.0f64..=5.0, kind in 0usize..16, bounds: bool, objective in 0usize..3, margin in 0.0f64..0.5) {
        let (grasp, w) = scaled_problem(seed, contacts, l, f, mu_max, kind, bounds);
        let task = Task::new(Objective::ALL[objective]).with_friction_margin(margin);
        check(&grasp, &w, &task);
    }

    #[test]
    fn many_contacts(seed in 0u64..1_000_000, contacts in 41usize..=200, l in -4.0f64..=2.0, f in -3.0f64..=5.0, kind in 0usize..16) {
        let (grasp, w) = scaled_problem(seed, contacts, l, f, 1.0, kind, false);
        let status = check(&grasp, &w, &Task::default());
        prop_assert_ne!(status, "solver_failure");
    }

    #[test]
    fn nearly_duplicate_contacts(seed in 0u64..1_000_000, contacts in 2usize..=12, eps in -12.0f64..=-4.0, copies in 1usize..4) {
        let (grasp, w) = scaled_problem(seed, contacts, -1.3, 1.0, 1.0, 0, false);
        let mut cs = grasp.contacts().to_vec();
        let d = 10f64.powf(eps);
        for k in 0..copies {
            let mut c = cs[k % cs.len()];
            c.position += Vector3::new(d, -d, 0.5 * d) * 0.05;
            c.normal = nalgebra::Unit::new_normalize(c.normal.into_inner() + Vector3::new(0.0, d, -d));
            cs.push(c);
        }
        let grasp = Grasp::new(cs).unwrap();
        check(&grasp, &w, &Task::default());
    }

    #[test]
    fn nearly_parallel_normals_on_one_side(n in 1usize..=16, tilt in -9.0f64..=-1.0, seed in 0u64..1000, up in -1.0f64..1.0, side in -1.0f64..1.0) {
        // Feet (or fingers) on one plane, normals within 10^tilt rad of +z;
        // a load pushing down (feasible) or pulling up (infeasible).
        let t = 10f64.powf(tilt);
        let cs: Vec<Contact> = (0..n)
            .map(|i| {
                let a = (i as Real + seed as Real * 0.1) * 2.399;
                let p = Vector3::new(a.cos(), a.sin(), 0.0) * (0.1 + 0.02 * i as Real);
                let nrm = Vector3::new(t * a.sin(), -t * a.cos(), 1.0);
                Contact::point(p, nrm, 0.5).unwrap()
            })
            .collect();
        let grasp = Grasp::new(cs).unwrap();
        let w = Wrench::new(Vector3::new(side, 0.3 * side, up * 50.0), Vector3::zeros());
        let status = check(&grasp, &w, &Task::default());
        if up > 0.0 {
            // Everything pushes up: an upward load cannot be held.
            prop_assert_eq!(status, "infeasible");
        }
    }
}

/// At the feasibility boundary: a friction coefficient just below the one a
/// grasp needs is infeasible, just above it optimal, both with verified
/// answers. The equatorial pair of a box held against gravity needs
/// μ = weight / (2 n_max) exactly.
#[test]
fn the_boundary_is_sharp() {
    for (weight, n_max) in [(10.0, 25.0), (1e-3, 4e-3), (1e4, 3e4)] {
        let need: Real = weight / (2.0 * n_max);
        for (mu, expect) in [
            (need * (1.0 - 1e-5), "infeasible"),
            (need * (1.0 + 1e-5), "optimal"),
        ] {
            let cs = [1.0, -1.0].map(|s| {
                Contact::point(
                    Vector3::new(s * 0.05, 0.0, 0.0),
                    Vector3::new(-s, 0.0, 0.0),
                    mu,
                )
                .unwrap()
                .with_normal_force_bounds(0.0, Some(n_max))
                .unwrap()
            });
            let grasp = Grasp::new(cs.to_vec()).unwrap();
            let w = Wrench::new(Vector3::new(0.0, 0.0, -weight), Vector3::zeros());
            assert_eq!(
                check(&grasp, &w, &Task::default()),
                expect,
                "weight {weight}, μ {mu} against {need}"
            );
        }
    }
}

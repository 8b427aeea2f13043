//! Grasps near their critical friction: the friction coefficient within
//! 1e-2 to 1e-9 of the least that holds the load, so that the optimal
//! forces are 1e2 to 1e10 times the load and an interior-point answer's
//! last digits turn into squeeze. Each was found by an independent
//! reviewer's reference (its own cone program, friction shrunk by 1e-13 to
//! 1e-8 so that its answer, pushed onto the exact cones, is feasible for
//! the file: an upper bound on the optimum).
//!
//! Judged here: the answer is verified by the tests' own checker (which
//! holds equilibrium to 1e-9 of the load, not of forces that dwarf it),
//! and its objective is at most the reviewer's feasible value (any lower
//! verified value is nearer the optimum). Before the refinement on the
//! active set (`src/allocate/refine.rs`) these came out 1.5e-7 to 6.7e-6
//! above those values; before the equilibrium was judged against the load,
//! four of the last group were called optimal with up to 96 % of the load
//! unbalanced.

mod common;

use common::assert_verified;
use screwgrasp::allocate::{Allocation, EngineChoice, Settings, Status, allocate};
use screwgrasp::{Problem, Real};

fn load(name: &str) -> Problem {
    let path = format!("tests/near_critical/{name}.json");
    Problem::from_file(std::path::Path::new(&path)).unwrap_or_else(|e| panic!("{e}"))
}

/// The file's allocations with the default engine and with clarabel.
fn both_engines(name: &str, p: &Problem) -> [(EngineChoice, Allocation); 2] {
    [EngineChoice::Auto, EngineChoice::Clarabel].map(|engine| {
        let settings = Settings::default().with_engine(engine);
        let a = allocate(&p.grasp, &p.external, &p.task, &settings)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        (engine, a)
    })
}

/// `(file, an independent feasible point's objective)`. The last is no
/// bound but the reference's own optimum at clarabel's 1e-12 (1e-9 is
/// allowed above it).
const SUBOPTIMAL_BEFORE: [(&str, Real); 8] = [
    ("soft_min_force_norm_a", 822_620_848.8),
    ("soft_min_force_norm_b", 1_867.680_063),
    ("min_force_norm_c", 7_845_110.68),
    ("tiny_mu_min_max_normal", 1_558_579.997),
    ("min_max_normal_deep", 3_792_593.34),
    ("mu_074_deep", 2_634.951_59),
    (
        "two_soft_fingers_1pct",
        1_010_873.056_060_345 * (1.0 + 1e-9),
    ),
    // Not near critical: low friction. The reviewer's point, feasible with
    // friction tightened by 1e-6, lies 6e-7 below the 2 371 816.48 that
    // the polished answer had (the engines' own answers: 2 371 810.207).
    ("low_friction_polish_cost", 2_371_815.0),
];

#[test]
fn optima_near_critical_friction_are_as_low_as_an_independent_feasible_point() {
    for (name, bound) in SUBOPTIMAL_BEFORE {
        let p = load(name);
        for (engine, a) in both_engines(name, &p) {
            let Status::Optimal(opt) = &a.status else {
                panic!("{name}: {:?}", a.status);
            };
            assert_verified(&p.grasp, &p.external, &p.task, &a, 1e-9, name);
            assert!(
                opt.objective_value <= bound,
                "{name} ({:?}): {} above the independent {bound} by {:.2e}",
                engine,
                opt.objective_value,
                opt.objective_value / bound - 1.0
            );
        }
    }
}

/// 400 contacts with a hundred at lower bounds of 1e-8 of a 5e7 N load: the
/// polish's cost triggers the dense refinement at its largest, which ran
/// 20 s (600 × 600 factorisations from four starts) before it had a work
/// budget (`refine::WORK`; the speed is `cargo bench`'s
/// `allocator/large_refined/400`). Within the budget the answer must still
/// be verified and within 1e-7 of the 54 660 472.225 N that the unbudgeted
/// refinement reached (a verified point: an upper bound on the optimum;
/// clarabel's answer, refined likewise, agrees).
#[test]
fn a_refinement_of_a_hundred_active_bounds_keeps_its_accuracy_within_its_budget() {
    let name = "bounds_400_contacts";
    let p = load(name);
    for (engine, a) in both_engines(name, &p) {
        let Status::Optimal(opt) = &a.status else {
            panic!("{name} {engine:?}: {:?}", a.status);
        };
        assert_verified(&p.grasp, &p.external, &p.task, &a, 1e-9, name);
        let unbudgeted = 54_660_472.225_325_73;
        assert!(
            (opt.objective_value / unbudgeted - 1.0).abs() <= 1e-7,
            "{engine:?}: {} against {unbudgeted}",
            opt.objective_value
        );
    }
}

/// Every contact of an optimal answer reads cleanly, wherever the answer
/// came from (polished, refined, or an engine's own, kept as it came):
/// no negative normal force, no friction beyond its cone relative to the
/// contact's own normal force, however small that is.
#[test]
fn every_contact_reads_cleanly() {
    let mut names: Vec<&str> = SUBOPTIMAL_BEFORE.iter().map(|(n, _)| *n).collect();
    names.push("idle_finger_low_friction");
    for name in names {
        let p = load(name);
        for (engine, a) in both_engines(name, &p) {
            let Status::Optimal(opt) = &a.status else {
                continue;
            };
            for (i, (c, x)) in p.grasp.contacts().iter().zip(&opt.contacts).enumerate() {
                assert!(
                    x.normal_force >= 0.0,
                    "{name} {engine:?} contact {i}: {x:?}"
                );
                let usage = c.model.friction_usage(
                    x.normal_force,
                    x.tangential_force.norm(),
                    x.torsion,
                    p.task.friction_margin,
                );
                assert!(
                    usage.is_some_and(|u| u <= 1.0 + 1e-9),
                    "{name} {engine:?} contact {i}: usage {usage:?} of {x:?}"
                );
            }
        }
    }
}

#[test]
fn forces_beyond_any_rounding_of_the_load_are_not_called_balanced() {
    for name in [
        "imbalance_mu2e-10",
        "imbalance_ref_infeasible",
        "imbalance_mu2e-9",
        "imbalance_mu057",
    ] {
        let p = load(name);
        let a = allocate(&p.grasp, &p.external, &p.task, &Settings::default())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        // Optimal only if the load itself balances to 1e-9; infeasible or a
        // solver failure are honest answers at these sizes.
        common::assert_answer(&p.grasp, &p.external, &p.task, &a, true, name);
    }
}

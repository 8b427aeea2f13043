//! Every bundled problem in `problems/` gives the outcome its name promises,
//! checked through the library and independently of the solver where a
//! number is claimed.

mod common;

use common::*;
use screwgrasp::allocate::{
    Allocation, Objective, Path, Settings, allocate, force_closure, min_friction_for_closure,
};
use screwgrasp::closed_form::locate_third_contact;
use screwgrasp::problem::Problem;
use screwgrasp::{Contact, Grasp, Real};

fn load(name: &str) -> Problem {
    Problem::from_file(std::path::Path::new(&format!("problems/{name}.json")))
        .unwrap_or_else(|e| panic!("{e}"))
}

/// Solves with the defaults, the answer verified by the independent check.
fn solve(p: &Problem) -> Allocation {
    let a = allocate(&p.grasp, &p.external, &p.task, &Settings::default()).unwrap();
    assert_answer(&p.grasp, &p.external, &p.task, &a, false, "bundled problem");
    a
}

#[test]
fn every_bundled_problem_is_valid_and_named() {
    let mut count = 0;
    for entry in std::fs::read_dir("problems").unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|x| x == "json") {
            let p = Problem::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
            assert!(
                p.name.as_ref().is_some_and(|n| n.len() > 30),
                "{}: a newcomer needs a name that explains it",
                path.display()
            );
            count += 1;
        }
    }
    assert!(count >= 12, "{count} problems");
}

#[test]
fn the_format_version_is_a_whole_number_however_written() {
    let text = std::fs::read_to_string("problems/tripod_sphere.json").unwrap();
    let plain = Problem::from_json(&text).unwrap();
    for version in ["1", "1.0", "1e0"] {
        let written = text.replacen('{', &format!("{{\"format\": {version},"), 1);
        assert_eq!(Problem::from_json(&written).unwrap(), plain, "{version}");
    }
}

#[test]
fn the_generic_tripod_takes_the_screw_path_and_saves_on_the_analytic_allocation() {
    let p = load("tripod_sphere");
    let a = solve(&p);
    assert_eq!((a.status.name(), a.solver.path), ("optimal", Path::Screw));
    // Friction is the binding constraint at every finger.
    assert!(a.contacts().iter().all(|c| c.friction_usage > 0.999));
    let cmp = screwgrasp::allocate::compare_with_analytic(&p.grasp, &p.external, 0.0, &a)
        .unwrap()
        .unwrap();
    assert!(cmp.saving.unwrap() > 0.3, "{:?}", cmp.saving);
}

#[test]
fn the_planar_tripod_falls_back_to_the_general_path() {
    let a = solve(&load("planar_tripod"));
    assert!(a.is_optimal());
    assert_eq!(
        a.solver.path.fallback().map(|f| f.code()),
        Some("coplanar_normals")
    );
}

#[test]
fn the_soft_jaws_hold_the_torque_by_torsion() {
    let p = load("parallel_jaw_soft");
    let a = solve(&p);
    assert!(a.is_optimal());
    let torsion: Real = a.contacts().iter().map(|c| c.torsion.abs()).sum();
    assert!(
        torsion > 1e-3,
        "torsion carries the torque about the jaw axis: {torsion}"
    );
}

#[test]
fn the_box_the_bottle_and_the_feet_are_held() {
    for name in [
        "box_four_fingers",
        "hand_cylinder_five",
        "form_closure_frictionless",
    ] {
        let a = solve(&load(name));
        assert_eq!(
            (a.status.name(), a.solver.path),
            ("optimal", Path::General),
            "{name}"
        );
    }
    let p = load("quadruped_ground");
    assert_eq!(p.task.objective, Objective::MinMaxNormal);
    let a = solve(&p);
    assert!(a.is_optimal());
    assert!(
        a.contacts().iter().all(|c| c.normal_force > 1.0),
        "every foot carries load"
    );
    // The largest foot force is at least a quarter of the weight.
    assert!(a.objective_value().unwrap() >= 196.2 / 4.0);
}

/// A crate on a flat 10 × 10 grid of support points: every allocation
/// that holds it has its normal forces sum to the weight (the vertical
/// balance), so min_normal_sum is 392.4 N exactly; the torque balance about
/// y puts the centre of pressure at `Σ n_i x_i / Σ n_i = (0.3 m · 50 N) /
/// 392.4 N` towards the push, and on the centre line in y; the friction
/// forces sum to −50 N along x. All from the forces, by hand.
#[test]
fn the_crate_on_a_pallet_rests_its_weight_at_the_centre_of_pressure() {
    let p = load("crate_on_pallet");
    assert_eq!(p.grasp.len(), 100);
    let a = solve(&p);
    let weight = 392.4;
    let sum = a.objective_value().unwrap();
    assert!((sum - weight).abs() <= 1e-9 * weight, "{sum}");
    let contacts = p.grasp.contacts();
    let moment = |axis: usize| -> Real {
        (contacts.iter().zip(a.contacts()))
            .map(|(c, f)| c.position[axis] * f.normal_force)
            .sum()
    };
    let (x, y) = (moment(0) / sum, moment(1) / sum);
    assert!((x - 0.3 * 50.0 / weight).abs() < 1e-9, "{x}");
    assert!(y.abs() < 1e-9, "{y}");
    let push: Real = a.contacts().iter().map(|f| f.force.x).sum();
    assert!((push + 50.0).abs() < 1e-9, "{push}");
}

#[test]
fn the_heavy_ball_is_proven_infeasible() {
    let p = load("heavy_infeasible");
    let a = solve(&p);
    let c = a.certificate().expect("infeasible");
    assert!(certificate_holds(&p.grasp, &p.external, 0.0, &c.twist));
}

#[test]
fn seven_frictionless_contacts_are_form_closure() {
    let p = load("form_closure_frictionless");
    assert!(
        p.grasp
            .contacts()
            .iter()
            .all(|c| c.model == screwgrasp::ContactModel::Frictionless)
    );
    assert_eq!(p.grasp.len(), 7);
    let s = Settings::default();
    let fc = force_closure(&p.grasp, &s);
    assert!(fc.is_force_closure && fc.rank == 6, "{fc:?}");
    assert_eq!(min_friction_for_closure(&p.grasp, &s), Some(0.0));
}

#[test]
fn millimetres_and_metres_give_the_same_grasp_to_the_same_relative_accuracy() {
    let base = solve(&load("tripod_sphere"));
    for (name, force) in [("tripod_millimetres", 1e-3), ("tripod_metres", 1e4)] {
        let a = solve(&load(name));
        assert_eq!(
            (a.status.name(), a.solver.path),
            ("optimal", Path::Screw),
            "{name}"
        );
        for (x, y) in base.contacts().iter().zip(a.contacts()) {
            assert!(
                (x.normal_force * force - y.normal_force).abs() <= 1e-9 * y.normal_force,
                "{name}"
            );
        }
    }
}

#[test]
fn the_locate_example_finds_two_force_closure_places() {
    let p = load("locate_third_finger");
    let cs = p.grasp.contacts();
    let shape = p.object.as_ref().unwrap();
    let t = locate_third_contact(&cs[0].normal_line(), &cs[1].normal_line(), shape).unwrap();
    assert_eq!(t.candidates.len(), 2);
    for c in &t.candidates {
        let third = Contact::point(c.position, c.normal.into_inner(), 0.6).unwrap();
        let grasp = Grasp::new(vec![cs[0], cs[1], third]).unwrap();
        assert!(force_closure(&grasp, &Settings::default()).is_force_closure);
    }
}

#[test]
fn the_objectives_differ_as_they_should() {
    let values: Vec<(Objective, Allocation)> =
        ["min_normal_sum", "min_max_normal", "min_force_norm"]
            .iter()
            .map(|o| {
                let p = load(&format!("objective_{o}"));
                (p.task.objective, solve(&p))
            })
            .collect();
    let sum = |a: &Allocation| a.normal_sum().unwrap();
    let max = |a: &Allocation| {
        a.contacts()
            .iter()
            .map(|c| c.normal_force)
            .fold(0.0, Real::max)
    };
    let sq = |a: &Allocation| {
        a.contacts()
            .iter()
            .map(|c| c.force.norm_squared())
            .sum::<Real>()
    };
    let [(_, s), (_, m), (_, q)] = &values[..] else {
        panic!()
    };
    // Each is the best at its own objective.
    for other in [m, q] {
        assert!(sum(s) <= sum(other) * (1.0 + 1e-7));
    }
    for other in [s, q] {
        assert!(max(m) <= max(other) * (1.0 + 1e-7));
    }
    for other in [s, m] {
        assert!(sq(q) <= sq(other) * (1.0 + 1e-7));
    }
    assert_eq!(values[2].0, Objective::MinForceNorm);
}

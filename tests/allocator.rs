//! The allocator against independent checks: equilibrium, cones and bounds
//! recomputed from the returned forces; infeasibility certificates checked
//! by the power argument; both paths against each other; the optimum
//! against an independently built dual program and a brute-force search.

mod common;

use common::*;
use rand::Rng;
use screwgrasp::allocate::{
    AllocateError, ContactForce, Engine, Objective, Path, PathChoice, Settings, Status, Task,
    allocate, check_forces, force_closure, min_friction_for_closure,
};
use screwgrasp::random::{ModelMix, RandomSpec, ShapeKind, random_problem};
use screwgrasp::{Contact, Grasp, Isometry3, Real, Screw, Vector3, Wrench};

/// The accuracy claimed for every optimal answer (relative, see `measure`).
const TOL: Real = 1e-9;

#[test]
fn random_grasps_pass_the_independent_check() {
    let mut counts = [0usize; 3];
    let mut seed = 0;
    for &n in &[2usize, 3, 4, 5, 8, 16, 32, 64] {
        for shape in ShapeKind::ALL {
            for models in [
                ModelMix::Point,
                ModelMix::Soft,
                ModelMix::Mixed,
                ModelMix::Frictionless,
            ] {
                for objective in Objective::ALL {
                    for bounds in [false, true] {
                        seed += 1;
                        let spec = RandomSpec {
                            contacts: n,
                            shape,
                            models,
                            bounds,
                            ..RandomSpec::default()
                        };
                        let p = random_problem(&spec, seed).unwrap();
                        let margin = if seed % 3 == 0 { 0.2 } else { 0.0 };
                        let task = Task::new(objective).with_friction_margin(margin);
                        let a =
                            allocate(&p.grasp, &p.external, &task, &Settings::default()).unwrap();
                        let what = format!(
                            "seed {seed}: {n} contacts, {shape:?}, {models:?}, {objective}, bounds {bounds}"
                        );
                        assert_answer(&p.grasp, &p.external, &task, &a, false, &what);
                        counts[usize::from(!a.is_optimal())] += 1;
                        // The forces alone, split again by `ContactForce::at`
                        // (as forces from a simulator would be), pass the
                        // library's check; half of them do not.
                        if let Status::Optimal(o) = &a.status {
                            let again = |scale: Real| -> Vec<ContactForce> {
                                p.grasp
                                    .contacts()
                                    .iter()
                                    .zip(&o.contacts)
                                    .map(|(c, x)| {
                                        ContactForce::at(c, x.force * scale, x.torsion, margin)
                                    })
                                    .collect()
                            };
                            let check = check_forces(&p.grasp, &p.external, margin, &again(1.0));
                            assert!(check.passes(), "{what}: {check:?}");
                            if p.external.force.norm() > 0.0 {
                                let half = check_forces(&p.grasp, &p.external, margin, &again(0.5));
                                assert!(!half.passes(), "{what}: {half:?}");
                            }
                        }
                    }
                }
            }
        }
    }
    // Both outcomes are exercised in numbers.
    assert!(counts[0] > 400 && counts[1] > 200, "{counts:?}");
}

/// Soft fingers whose torsional coefficient reaches up to the contacts'
/// spread, under loads whose torque asks for torsion (levers 1 to 1000
/// times the spread), with lower bounds: both paths agree. Past the spread
/// the screw path's map is dominated by its torsion columns (answers came
/// 5e-7 to 1e-5 high, and before the map and the load shared one frame up
/// to 60 % high with wrong statuses): it falls back, saying why.
#[test]
fn three_contact_paths_agree_as_torsion_reaches_the_spread() {
    use screwgrasp::allocate::{AllocateError, Fallback};
    let mut compared = 0;
    let mut seed = 50_000;
    while compared < 600 {
        seed += 1;
        let objective = Objective::ALL[(seed % 3) as usize];
        let spec = RandomSpec {
            contacts: 3,
            shape: ShapeKind::ALL[(seed % 4) as usize],
            models: ModelMix::Soft,
            bounds: true,
            ..RandomSpec::default()
        };
        let p = random_problem(&spec, seed).unwrap();
        let spread = p.grasp.spread();
        // γ from 0.2 to just under 1 times the spread, and for one grasp in
        // five past it (1.5 to 1000 times).
        let past = seed % 5 == 0;
        let reach = if past {
            1.5 * [1.0, 10.0, 700.0][(seed % 3) as usize]
        } else {
            0.2 + 0.79 * ((seed % 11) as Real / 10.0)
        };
        let contacts: Vec<Contact> = p
            .grasp
            .contacts()
            .iter()
            .map(|c| {
                let mut c = *c;
                if let screwgrasp::ContactModel::Soft {
                    torsional_friction, ..
                } = &mut c.model
                {
                    *torsional_friction = reach * spread;
                }
                c
            })
            .collect();
        let grasp = Grasp::new(contacts).unwrap();
        let lever = spread * [1.0, 10.0, 100.0, 1000.0][(seed % 4) as usize];
        let f = p.external.force;
        let external = Wrench::new(f, p.external.torque.normalize() * f.norm() * lever);
        let task = Task::new(objective).with_friction_margin(if seed % 4 == 0 { 0.2 } else { 0.0 });
        let settings = Settings::default();
        let screw = allocate(
            &grasp,
            &external,
            &task,
            &settings.with_path(PathChoice::Screw),
        );
        let general = allocate(
            &grasp,
            &external,
            &task,
            &settings.with_path(PathChoice::General),
        )
        .unwrap();
        if past {
            assert!(
                matches!(
                    screw,
                    Err(AllocateError::ScrewPathUnavailable(
                        Fallback::TorsionBeyondSpread { .. }
                    ))
                ),
                "seed {seed}: {screw:?}"
            );
            let auto = allocate(&grasp, &external, &task, &settings).unwrap();
            assert_eq!(
                auto.solver.path.fallback().map(|f| f.code()),
                Some("torsion_beyond_spread")
            );
            continue;
        }
        let Ok(screw) = screw else {
            continue;
        };
        assert_eq!(screw.status.name(), general.status.name(), "seed {seed}");
        if let (Some(s), Some(g)) = (screw.objective_value(), general.objective_value()) {
            let rel = (s - g).abs() / g.abs().max(1e-300);
            assert!(
                rel <= 1e-7,
                "seed {seed} {objective}, γ {reach} spreads, lever {lever}: screw {s} general {g} ({rel:e})"
            );
            assert_verified(&grasp, &external, &task, &screw, TOL, "screw path");
        }
        compared += 1;
    }
}

#[test]
fn three_contact_paths_agree() {
    let mut compared = 0;
    let mut worst: Real = 0.0;
    // Optimal screw-path answers, and how many of them the structured
    // method found alone (one attempt), without clarabel.
    let (mut optimal, mut alone) = (0, 0);
    let mut seed = 10_000;
    while compared < 1500 {
        seed += 1;
        let models = if seed % 2 == 0 {
            ModelMix::Point
        } else {
            ModelMix::Soft
        };
        let objective = Objective::ALL[(seed % 3) as usize];
        let spec = RandomSpec {
            contacts: 3,
            shape: ShapeKind::ALL[(seed % 4) as usize],
            models,
            bounds: seed % 5 == 0,
            ..RandomSpec::default()
        };
        let p = random_problem(&spec, seed).unwrap();
        let task = Task::new(objective);
        let settings = Settings::default();
        let Ok(screw) = allocate(
            &p.grasp,
            &p.external,
            &task,
            &settings.with_path(PathChoice::Screw),
        ) else {
            continue; // the screw path does not apply (singular or ill-conditioned basis)
        };
        let general = allocate(
            &p.grasp,
            &p.external,
            &task,
            &settings.with_path(PathChoice::General),
        )
        .unwrap();
        assert_eq!(screw.solver.path, Path::Screw);
        assert_eq!(screw.status.name(), general.status.name(), "seed {seed}");
        if screw.is_optimal() {
            let (s, g) = (
                screw.objective_value().unwrap(),
                general.objective_value().unwrap(),
            );
            let rel = (s - g).abs() / g.abs().max(1e-300);
            worst = worst.max(rel);
            // The quadratic objective's optimum is pinned by clarabel only to
            // about 1e-6 on ill-conditioned grasps (its answers spread that
            // much across settings, on either path); the linear ones to 1e-8.
            let tol = if objective == Objective::MinForceNorm {
                2e-6
            } else {
                1e-7
            };
            assert!(
                rel <= tol,
                "seed {seed} {objective}: screw {s} general {g} ({rel:e})"
            );
            assert_verified(&p.grasp, &p.external, &task, &screw, TOL, "screw path");
            optimal += 1;
            alone += usize::from(
                screw.solver.attempts == 1 && screw.solver.engine == Engine::Structured,
            );
        } else {
            assert_answer(&p.grasp, &p.external, &task, &screw, false, "screw path");
        }
        compared += 1;
    }
    println!("worst relative objective difference: {worst:e}");
    println!("structured method alone: {alone} of {optimal} optimal");
    assert!(
        alone * 100 >= optimal * 99,
        "the structured method solved only {alone} of {optimal}"
    );
}

/// A far-away upper bound (a row of the cone program with a huge right-hand
/// side) changes nothing: the screw path's answer with every contact
/// bounded at 1e8 times the load equals the unbounded one, for every
/// objective, and both agree with the general path.
#[test]
fn far_away_bounds_do_not_loosen_the_screw_path() {
    let mut compared = 0;
    for seed in 0..400u64 {
        let spec = RandomSpec {
            contacts: 3,
            shape: ShapeKind::ALL[seed as usize % 4],
            ..RandomSpec::default()
        };
        let p = random_problem(&spec, 70_000 + seed).unwrap();
        let load = p.external.force.norm();
        let bounded: Vec<Contact> = p
            .grasp
            .contacts()
            .iter()
            .map(|c| Contact {
                max_normal_force: Some(1e8 * load),
                ..*c
            })
            .collect();
        let bounded = Grasp::new(bounded).unwrap();
        for objective in Objective::ALL {
            let t = Task::new(objective);
            let s = Settings::default();
            let Ok(free) = allocate(&p.grasp, &p.external, &t, &s.with_path(PathChoice::Screw))
            else {
                continue;
            };
            if !free.is_optimal() {
                continue;
            }
            let capped =
                allocate(&bounded, &p.external, &t, &s.with_path(PathChoice::Screw)).unwrap();
            let general =
                allocate(&bounded, &p.external, &t, &s.with_path(PathChoice::General)).unwrap();
            let (a, b, g) = (
                free.objective_value().unwrap(),
                capped.objective_value().unwrap(),
                general.objective_value().unwrap(),
            );
            let tol = if objective == Objective::MinForceNorm {
                2e-6
            } else {
                1e-7
            };
            assert!(
                (a - b).abs() <= tol * a.abs(),
                "seed {seed} {objective}: {a} vs {b}"
            );
            assert!(
                (g - b).abs() <= tol * g.abs(),
                "seed {seed} {objective}: {g} vs {b}"
            );
            compared += 1;
        }
    }
    assert!(compared > 300, "{compared}");
}

#[test]
fn auto_uses_the_screw_path_and_falls_back_where_it_must() {
    let tripod = |z: Real, mu: Real| {
        let contacts = (0..3)
            .map(|k| {
                let a = k as Real * 2.0 * std::f64::consts::PI / 3.0;
                let p = Vector3::new(a.cos() * 0.05, a.sin() * 0.05, z);
                Contact::point(p, -p, mu).unwrap()
            })
            .collect();
        Grasp::new(contacts).unwrap()
    };
    let g = Wrench::new(Vector3::new(0.0, 0.0, -9.81), Vector3::zeros());
    let (task, settings) = (Task::default(), Settings::default());
    let a = allocate(&tripod(-0.02, 0.5), &g, &task, &settings).unwrap();
    assert_eq!(a.solver.path, Path::Screw);
    // The planar tripod: coplanar normals, so the general path, and it says why.
    let planar = allocate(&tripod(0.0, 0.5), &g, &task, &settings).unwrap();
    assert!(planar.is_optimal());
    assert!(
        matches!(
            planar.solver.path.fallback().map(|f| f.code()),
            Some("coplanar_normals")
        ),
        "{:?}",
        planar.solver.path
    );
    assert_verified(&tripod(0.0, 0.5), &g, &task, &planar, TOL, "planar tripod");
    // Asking for the screw path there is an error, not a silent switch, and
    // it carries the reason.
    let e = allocate(
        &tripod(0.0, 0.5),
        &g,
        &task,
        &settings.with_path(PathChoice::Screw),
    )
    .unwrap_err();
    assert!(
        matches!(&e, AllocateError::ScrewPathUnavailable(f) if f.code() == "coplanar_normals"),
        "{e:?}"
    );
    // A frictionless finger among three: general path.
    let mut contacts = tripod(-0.02, 0.5).contacts().to_vec();
    contacts[1].model = screwgrasp::ContactModel::Frictionless;
    let a = allocate(&Grasp::new(contacts).unwrap(), &g, &task, &settings).unwrap();
    assert!(matches!(
        a.solver.path.fallback().map(|f| f.code()),
        Some("no_friction")
    ));
}

#[test]
fn infeasible_for_every_cause_with_a_verified_escape() {
    let v = Vector3::new;
    let gravity = Wrench::new(v(0.0, 0.0, -9.81), Vector3::zeros());
    let ring = |z: Real, r: Real, k: usize| -> Vec<Vector3> {
        (0..k)
            .map(|i| {
                let a = i as Real * 2.0 * std::f64::consts::PI / k as Real + 0.3;
                v(a.cos() * r, a.sin() * r, z)
            })
            .collect()
    };
    let points = |ps: Vec<Vector3>, mu: Real| -> Grasp {
        Grasp::new(
            ps.into_iter()
                .map(|p| Contact::point(p, -p, mu).unwrap())
                .collect(),
        )
        .unwrap()
    };
    let cases: Vec<(&str, Grasp, Wrench)> = vec![
        (
            // All contacts under the object pushing up; the load lifts it.
            "all contacts on one side",
            Grasp::new(
                ring(-0.05, 0.03, 4)
                    .into_iter()
                    .map(|p| Contact::point(p, v(0.0, 0.0, 1.0), 0.8).unwrap())
                    .collect(),
            )
            .unwrap(),
            Wrench::new(v(0.0, 0.0, 5.0), Vector3::zeros()),
        ),
        // Fingers above the equator: their cones point down; tan 30° is needed.
        (
            "friction too small",
            points(ring(0.025, 0.0433, 3), 0.3),
            gravity,
        ),
        (
            "force limits too low",
            Grasp::new(
                ring(-0.025, 0.0433, 3)
                    .into_iter()
                    .map(|p| {
                        Contact::point(p, -p, 0.5)
                            .unwrap()
                            .with_normal_force_bounds(0.0, Some(1.0))
                            .unwrap()
                    })
                    .collect(),
            )
            .unwrap(),
            Wrench::new(v(0.0, 0.0, -50.0), Vector3::zeros()),
        ),
        (
            // Every normal passes through the centre: no torque about it.
            "frictionless against torque",
            Grasp::new(
                ring(-0.02, 0.045, 7)
                    .into_iter()
                    .chain(ring(0.02, 0.045, 3))
                    .map(|p| Contact::frictionless(p, -p).unwrap())
                    .collect(),
            )
            .unwrap(),
            Wrench::new(Vector3::zeros(), v(0.0, 0.0, 0.1)),
        ),
    ];
    for (what, grasp, w) in cases {
        for path in [PathChoice::Auto, PathChoice::General] {
            let a = allocate(
                &grasp,
                &w,
                &Task::default(),
                &Settings::default().with_path(path),
            )
            .unwrap();
            let Status::Infeasible(c) = &a.status else {
                panic!("{what} ({path:?}): {:?}", a.status);
            };
            assert!(a.contacts().is_empty() && a.objective_value().is_none());
            assert!(certificate_holds(&grasp, &w, 0.0, &c.twist), "{what}");
        }
    }
    // The escape of the lifted object is upward: v(c) along +z.
    let grasp = Grasp::new(
        ring(-0.05, 0.03, 4)
            .into_iter()
            .map(|p| Contact::point(p, v(0.0, 0.0, 1.0), 0.8).unwrap())
            .collect(),
    )
    .unwrap();
    let a = allocate(
        &grasp,
        &Wrench::new(v(0.0, 0.0, 5.0), Vector3::zeros()),
        &Task::default(),
        &Settings::default(),
    )
    .unwrap();
    let t = a.certificate().unwrap().twist;
    let centroid = v(0.0, 0.0, -0.05);
    assert!(t.velocity_at(&centroid).z > 0.0);
}

#[test]
fn scaling_the_load_scales_the_forces() {
    let mut r = rng(70);
    for seed in 0..200u64 {
        let spec = RandomSpec {
            contacts: 3 + (seed as usize % 6),
            models: ModelMix::Soft,
            ..RandomSpec::default()
        };
        let p = random_problem(&spec, seed + 300).unwrap();
        let k: Real = 10f64.powf(r.random_range(-3.0..3.0));
        let t = Task::new(Objective::MinForceNorm); // unique optimum
        let s = Settings::default();
        let a = allocate(&p.grasp, &p.external, &t, &s).unwrap();
        let b = allocate(&p.grasp, &(p.external * k), &t, &s).unwrap();
        assert_eq!(a.status.name(), b.status.name());
        if !a.is_optimal() {
            continue;
        }
        let fscale = a
            .contacts()
            .iter()
            .map(|c| c.force.norm())
            .fold(0.0, Real::max);
        // Unique optimum; pinned to about the square root of the solver's
        // gap (1e-12) near a cone's apex: compare at 1e-5 of the largest force.
        for (x, y) in a.contacts().iter().zip(b.contacts()) {
            assert!(
                (x.force * k - y.force).norm() <= 1e-5 * fscale * k,
                "seed {seed}, k = {k}"
            );
        }
        assert_close(
            b.objective_value().unwrap(),
            a.objective_value().unwrap() * k * k,
            b.objective_value().unwrap(),
            1e-7,
            "objective scales by k²",
        );
    }
}

#[test]
fn a_rigid_motion_of_the_problem_moves_the_forces() {
    let mut r = rng(71);
    for seed in 0..200u64 {
        let spec = RandomSpec {
            contacts: 3 + (seed as usize % 5),
            shape: ShapeKind::Box,
            ..RandomSpec::default()
        };
        let p = random_problem(&spec, seed + 600).unwrap();
        let g: Isometry3 = isometry(&mut r, 2.0);
        let moved = Grasp::new(
            p.grasp
                .contacts()
                .iter()
                .map(|c| {
                    let mut m = *c;
                    m.position = g * nalgebra::Point3::from(c.position).coords;
                    m.position = (g * nalgebra::Point3::from(c.position)).coords;
                    m.normal = nalgebra::Unit::new_normalize(g.rotation * c.normal.into_inner());
                    m
                })
                .collect(),
        )
        .unwrap();
        let w = Wrench::from(Screw::from(p.external).transform(&g));
        for objective in Objective::ALL {
            let (t, s) = (Task::new(objective), Settings::default());
            let a = allocate(&p.grasp, &p.external, &t, &s).unwrap();
            let b = allocate(&moved, &w, &t, &s).unwrap();
            assert_eq!(a.status.name(), b.status.name(), "seed {seed}");
            if a.is_optimal() {
                let (x, y) = (a.objective_value().unwrap(), b.objective_value().unwrap());
                assert!(
                    (x - y).abs() <= 1e-7 * x.abs().max(1e-12),
                    "seed {seed} {objective}: {x} vs {y}"
                );
                if objective == Objective::MinForceNorm {
                    let fscale = a
                        .contacts()
                        .iter()
                        .map(|c| c.force.norm())
                        .fold(0.0, Real::max);
                    for (ca, cb) in a.contacts().iter().zip(b.contacts()) {
                        // The quadratic optimum is unique, but an interior-point
                        // method pins contacts near a cone's apex only to about
                        // the square root of its gap (1e-12): 1e-6.
                        let d = (g.rotation * ca.force - cb.force).norm() / fscale;
                        assert!(
                            d <= 1e-5,
                            "seed {seed}: forces differ by {d:e} of the largest"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn more_friction_never_needs_more_force_and_a_margin_never_less() {
    for seed in 0..300u64 {
        let spec = RandomSpec {
            contacts: 3 + (seed as usize % 4),
            models: if seed % 2 == 0 {
                ModelMix::Point
            } else {
                ModelMix::Soft
            },
            ..RandomSpec::default()
        };
        let p = random_problem(&spec, seed + 900).unwrap();
        let solve = |grasp: &Grasp, margin: Real| {
            let task = Task::default().with_friction_margin(margin);
            let a = allocate(grasp, &p.external, &task, &Settings::default()).unwrap();
            a.objective_value()
        };
        let base = solve(&p.grasp, 0.0);
        let more = solve(&scale_friction(&p.grasp, 1.5), 0.0);
        let margin = solve(&p.grasp, 0.25);
        if let Some(b) = base {
            let m = more.expect("more friction keeps feasibility");
            assert!(m <= b * (1.0 + 1e-7), "seed {seed}: {m:?} > {b}");
            if let Some(g) = margin {
                assert!(
                    g >= b * (1.0 - 1e-7),
                    "seed {seed}: margin lowered the force {g} < {b}"
                );
            }
        } else {
            // infeasible without a margin stays infeasible with one
            assert!(margin.is_none(), "seed {seed}");
        }
    }
}

fn scale_friction(grasp: &Grasp, k: Real) -> Grasp {
    Grasp::new(
        grasp
            .contacts()
            .iter()
            .map(|c| {
                let mut c = *c;
                c.model = match c.model {
                    screwgrasp::ContactModel::Point { friction } => {
                        screwgrasp::ContactModel::Point {
                            friction: friction * k,
                        }
                    }
                    screwgrasp::ContactModel::Soft {
                        friction,
                        torsional_friction,
                    } => screwgrasp::ContactModel::Soft {
                        friction: friction * k,
                        torsional_friction: torsional_friction * k,
                    },
                    m => m,
                };
                c
            })
            .collect(),
    )
    .unwrap()
}

#[test]
fn millimetres_and_kilonewtons_solve_to_the_same_relative_accuracy() {
    for seed in 0..150u64 {
        let spec = RandomSpec {
            contacts: 3 + (seed as usize % 8),
            models: ModelMix::Mixed,
            bounds: seed % 2 == 0,
            ..RandomSpec::default()
        };
        let p = random_problem(&spec, seed + 1200).unwrap();
        // (length factor, force factor): mm and mN; m and kN; km and MN.
        for (lf, ff) in [(1e3, 1e3), (1.0, 1e-3), (1e-3, 1e6), (1e3, 1e-3)] {
            let (scaled, w) = rescale(&p.grasp, &p.external, lf, ff);
            for objective in Objective::ALL {
                let (t, s) = (Task::new(objective), Settings::default());
                let a = allocate(&p.grasp, &p.external, &t, &s).unwrap();
                let b = allocate(&scaled, &w, &t, &s).unwrap();
                assert_eq!(
                    a.status.name(),
                    b.status.name(),
                    "seed {seed}, factors {lf} {ff}"
                );
                if a.is_optimal() {
                    assert_verified(
                        &scaled,
                        &w,
                        &t,
                        &b,
                        TOL,
                        &format!("seed {seed} x({lf}, {ff})"),
                    );
                    let unit = if objective == Objective::MinForceNorm {
                        ff * ff
                    } else {
                        ff
                    };
                    let (x, y) = (
                        a.objective_value().unwrap() * unit,
                        b.objective_value().unwrap(),
                    );
                    assert!(
                        (x - y).abs() <= 1e-7 * x.abs().max(1e-300),
                        "seed {seed} {objective}: {x} vs {y}"
                    );
                }
            }
        }
    }
}

#[test]
fn a_zero_load_needs_no_force() {
    for seed in 0..50u64 {
        let spec = RandomSpec {
            contacts: 1 + (seed as usize % 7),
            models: ModelMix::Mixed,
            ..RandomSpec::default()
        };
        let p = random_problem(&spec, seed + 1500).unwrap();
        for objective in Objective::ALL {
            let a = allocate(
                &p.grasp,
                &Wrench::ZERO,
                &Task::new(objective),
                &Settings::default(),
            )
            .unwrap();
            assert!(a.is_optimal());
            for c in a.contacts() {
                assert!(c.force.norm() <= 1e-9 && c.torsion.abs() <= 1e-9, "{c:?}");
            }
        }
    }
}

#[test]
fn force_closure_and_the_friction_it_needs() {
    let ring = |z: Real, k: usize| -> Vec<Vector3> {
        (0..k)
            .map(|i| {
                let a = i as Real * 2.0 * std::f64::consts::PI / k as Real;
                Vector3::new(
                    a.cos() * (0.0025 - z * z).sqrt(),
                    a.sin() * (0.0025 - z * z).sqrt(),
                    z,
                )
            })
            .collect()
    };
    let grasp = |ps: Vec<Vector3>, mu: Real| {
        Grasp::new(
            ps.into_iter()
                .map(|p| Contact::point(p, -p, mu).unwrap())
                .collect(),
        )
        .unwrap()
    };
    // The equatorial tripod on a sphere: every normal through the centre, so
    // no friction resists a torque about the vertical... but with friction
    // the tangential forces do, and any μ > 0 closes it.
    let s = Settings::default();
    let fc = force_closure(&grasp(ring(0.0, 3), 0.5), &s);
    assert!(fc.is_force_closure && fc.rank == 6);
    assert!(fc.margin.unwrap() > 0.0 && fc.margin.unwrap() <= 1.0);
    let mu = min_friction_for_closure(&grasp(ring(0.0, 3), 0.5), &s).unwrap();
    assert!(mu < 1e-5, "{mu}");
    // 30° below the equator: the cones must reach horizontal: μ* = tan 30°.
    let mu = min_friction_for_closure(&grasp(ring(-0.025, 3), 0.5), &s).unwrap();
    assert!((mu - (30f64).to_radians().tan()).abs() < 1e-5, "{mu}");
    // Frictionless contacts on a sphere never resist torque about its centre.
    let f = Grasp::new(
        ring(0.01, 7)
            .into_iter()
            .chain(ring(-0.03, 5))
            .map(|p| Contact::frictionless(p, -p).unwrap())
            .collect(),
    )
    .unwrap();
    let fc = force_closure(&f, &s);
    assert!(!fc.is_force_closure && fc.rank < 6);
    // Two opposed fingers: rank 5 at best (no torque about their line).
    let pinch = grasp(
        vec![Vector3::new(0.05, 0.0, 0.0), Vector3::new(-0.05, 0.0, 0.0)],
        1.0,
    );
    let fc = force_closure(&pinch, &s);
    assert!(!fc.is_force_closure && fc.rank == 5, "{fc:?}");
    // A knife edge: the best internal force squeezes with the first two
    // contacts and leaves the third at zero (a third contact that `locate`
    // placed on a cylinder), so the margin is exactly 0. clarabel returns
    // d = 1.2e-8, above the cutoff; the margin must be what the internal
    // force provably has. Independent evidence: a closure grasp with
    // unbounded forces holds every load, and this one drops 1 N.
    let edge = Grasp::new(vec![
        Contact::point(
            Vector3::new(0.037588, 0.0, -0.013681),
            Vector3::new(-0.939693, -0.0, 0.34202),
            0.6,
        )
        .unwrap(),
        Contact::point(
            Vector3::new(-0.038794, 0.00684, 0.006946),
            Vector3::new(0.969846, -0.17101, -0.173648),
            0.6,
        )
        .unwrap(),
        Contact::point(
            Vector3::new(
                0.009834611058108279,
                0.02834220219629615,
                0.027025216067182903,
            ),
            Vector3::new(-0.3278203686036093, -0.9447400732098717, -0.0),
            0.6,
        )
        .unwrap(),
    ])
    .unwrap();
    let fc = force_closure(&edge, &s);
    assert!(!fc.is_force_closure && fc.rank == 6, "{fc:?}");
    assert!(
        fc.margin.unwrap() <= screwgrasp::allocate::FORCE_CLOSURE_TOL,
        "{fc:?}"
    );
    let drop = Wrench::new(Vector3::new(0.0, 0.0, -1.0), Vector3::zeros());
    let a = allocate(&edge, &drop, &Task::default(), &s).unwrap();
    assert!(
        matches!(a.status, Status::Infeasible { .. }),
        "{:?}",
        a.status
    );
    assert!(min_friction_for_closure(&edge, &s).unwrap() > 0.6);
    // Twelve contacts on a ball with μ 3e-7: closure from the normal
    // forces' squeeze alone (margin 0.445), rank 6 only through the tiny
    // friction columns. Certifying clarabel's point onto exact balance cost
    // its whole margin along those weak directions, and the verdict flipped
    // with μ (yes at 1e-7 and 1e-6, no at 3e-7); a tight re-solve keeps it.
    let p = screwgrasp::Problem::from_file(std::path::Path::new(
        "tests/closure/sphere_12_tiny_friction.json",
    ))
    .unwrap();
    for mu in [1e-7, 3e-7, 1e-6, 3e-6] {
        let g = Grasp::new(
            p.grasp
                .contacts()
                .iter()
                .map(|c| Contact::point(c.position, c.normal.into_inner(), mu).unwrap())
                .collect(),
        )
        .unwrap();
        let fc = force_closure(&g, &s);
        assert!(fc.is_force_closure, "μ {mu}: {fc:?}");
        assert!((fc.margin.unwrap() - 0.4451).abs() < 1e-3, "μ {mu}: {fc:?}");
    }
    // A rank-deficient grasp (two opposed fingers) is no closure, and its
    // margin is still reported (the solver's: nothing can be certified).
    let fc = force_closure(&pinch, &s);
    assert!(
        !fc.is_force_closure && fc.margin.is_some_and(|d| d > 0.99),
        "{fc:?}"
    );
    // Closure implies every random load is held.
    let closed = grasp(ring(-0.01, 4), 0.6);
    assert!(force_closure(&closed, &s).is_force_closure);
    let mut r = rng(72);
    for _ in 0..100 {
        let w = Wrench::new(vec3(&mut r, 50.0), vec3(&mut r, 2.0));
        let a = allocate(&closed, &w, &Task::default(), &s).unwrap();
        assert!(a.is_optimal());
    }
}

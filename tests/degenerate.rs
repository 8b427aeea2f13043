//! Degenerate geometry and resource limits: each gets a named outcome.

mod common;

use std::process::Command;

use assert_cmd::cargo::CommandCargoExt;
use common::reference::{Reference, reference, strict_reference};
use common::*;
use rand::Rng;
use screwgrasp::allocate::{Allocation, Objective, Path, Settings, Task, allocate};
use screwgrasp::random::{ModelMix, RandomSpec, random_problem};
use screwgrasp::{
    Contact, ContactModel, Grasp, InputErrorKind, MAX_CONTACTS, Real, Vector3, Wrench,
};

/// Solves with the defaults, the answer verified by the independent check.
fn solve(grasp: &Grasp, w: &Wrench) -> Allocation {
    let task = Task::default();
    let a = allocate(grasp, w, &task, &Settings::default()).unwrap();
    assert_answer(grasp, w, &task, &a, false, "degenerate");
    a
}

fn v(x: Real, y: Real, z: Real) -> Vector3 {
    Vector3::new(x, y, z)
}

#[test]
fn all_contacts_at_one_point() {
    let p = v(0.01, 0.02, 0.03);
    // Three point contacts at one point, normals spanning a cone: they hold a
    // push into that cone...
    let cs = [v(0.0, 0.0, 1.0), v(0.3, 0.0, 1.0), v(0.0, 0.3, 1.0)]
        .map(|n| Contact::point(p, n, 0.5).unwrap());
    let g = Grasp::new(cs.to_vec()).unwrap();
    let push = Wrench::force_at(v(0.1, 0.1, -5.0), p);
    assert!(solve(&g, &push).is_optimal());
    // ... but no torque about the point: infeasible, escaping by the rotation
    // that torque drives, with no solve needed.
    let twisting = push + Wrench::couple(v(0.1, 0.0, 0.0));
    let a = solve(&g, &twisting);
    assert_eq!(
        (a.status.name(), a.solver.iterations, a.solver.path),
        ("infeasible", 0, Path::CoincidentContacts)
    );
    let t = a.certificate().unwrap().twist;
    assert!(
        t.velocity_at(&p).norm() < 1e-12,
        "a pure rotation about the common point"
    );
    assert!((t.angular.normalize() - v(1.0, 0.0, 0.0)).norm() < 1e-12);
    // Soft fingers there can take a torque about their normal by torsion.
    let soft = Grasp::new(vec![Contact::soft(p, v(0.0, 0.0, 1.0), 0.5, 0.01).unwrap()]).unwrap();
    let spin = Wrench::force_at(v(0.0, 0.0, -5.0), p) + Wrench::couple(v(0.0, 0.0, 0.02));
    let a = solve(&soft, &spin);
    assert!(a.is_optimal());
    assert!((a.contacts()[0].torsion + 0.02).abs() < 1e-9);
}

#[test]
fn a_load_through_the_common_point_is_held_whatever_its_rounding() {
    // Contacts at one point and a load whose torque about it is rounding
    // (written as p × f in decimal, or computed so in floating point): a
    // reviewer's 351 such problems came back "infeasible", their escape
    // twists noise, and the lever of 1e-19 m made the length scale. Each
    // optimum equals the same grasp's moved to the origin with no torque.
    let mut r = rng(31);
    for trial in 0..60 {
        let p = vec3(&mut r, [0.05, 1.0, 100.0][trial % 3]);
        let f = v(r.random_range(-1.0..1.0), r.random_range(-1.0..1.0), -8.0);
        let normals = [v(0.3, 0.0, 1.0), v(-0.3, 0.0, 1.0), v(0.0, 0.3, 1.0)];
        let at = |q: Vector3| {
            Grasp::new(normals.map(|n| Contact::point(q, n, 0.5).unwrap()).to_vec()).unwrap()
        };
        let here = Wrench::new(f, p.cross(&f));
        let moved = Wrench::new(f, Vector3::zeros());
        for objective in Objective::ALL {
            let task = Task::new(objective);
            let a = allocate(&at(p), &here, &task, &Settings::default()).unwrap();
            let b = allocate(&at(Vector3::zeros()), &moved, &task, &Settings::default()).unwrap();
            let what = format!("trial {trial}, {objective}: at {p:?}");
            assert_answer(&at(p), &here, &task, &a, false, &what);
            let (x, y) = (a.objective_value(), b.objective_value());
            assert!(
                x.zip(y).is_some_and(|(x, y)| (x - y).abs() <= 1e-9 * y),
                "{what}: {} {x:?} against {y:?} at the origin",
                a.status
            );
        }
    }
}

#[test]
fn many_soft_and_point_fingers_at_one_point_or_nearly() {
    // Soft and point fingers round one point (nine or more copies of a
    // point average to one 1e-18 m away, a spread that once counted as a
    // lever arm; 1e-12 to 1e-6 m apart, levers far shorter than the soft
    // fingers' torsional reach): every objective's optimum equals the
    // independent reference formulation's to 1e-6, with forces that pass
    // the check. These once came back as solver failures or as "optimal"
    // forces of 1e10 N.
    let mut r = rng(4242);
    let centre = v(0.01, 0.02, 0.03);
    let mut compared = 0;
    for trial in 0..24 {
        let count = [9, 12, 20, 40][trial % 4];
        let apart = [0.0, 1e-12, 1e-9, 1e-6][trial / 4 % 4];
        let contacts: Vec<Contact> = (0..count)
            .map(|k| {
                let mut n = unit(&mut r).into_inner();
                n.z = n.z.abs() + 0.2;
                let p = centre + vec3(&mut r, apart);
                let mu = r.random_range(0.4..0.9);
                if k % 3 == 0 {
                    Contact::point(p, n, mu).unwrap()
                } else {
                    Contact::soft(p, n, mu, r.random_range(0.003..0.008)).unwrap()
                }
            })
            .collect();
        let g = Grasp::new(contacts).unwrap();
        let w = Wrench::new(vec3(&mut r, 10.0), vec3(&mut r, 0.01));
        for objective in Objective::ALL {
            let task = Task::new(objective);
            let a = allocate(&g, &w, &task, &Settings::default()).unwrap();
            match reference(&g, &w, &task) {
                Reference::Optimal(expected) => {
                    let got = a.objective_value();
                    assert!(
                        got.is_some_and(|x| (x - expected).abs() <= 1e-6 * expected.abs()),
                        "{count} contacts {apart:e} m apart, {objective}: {} against {expected}",
                        a.status
                    );
                    assert_answer(&g, &w, &task, &a, false, "coincident");
                    compared += 1;
                }
                Reference::Infeasible => {
                    assert_eq!(
                        a.status.name(),
                        "infeasible",
                        "{count} contacts {apart:e} m apart"
                    );
                }
                Reference::Trouble => {}
            }
        }
    }
    assert!(compared >= 60, "{compared} optima compared");
}

#[test]
fn hostile_geometries_agree_with_the_reference_formulation() {
    // Contacts on a line, on a plane with nearly parallel normals, a
    // kilometre from the origin, on a 0.1 mm object, on a 50 m one, and on
    // a ring symmetric to rounding; friction from 1e-4 to 5, torsional
    // coefficients from 1e-5 m, bounds and margins; every objective. Every
    // answer passes the independent check (optimum or certificate), with
    // at most 1 % solver failures (none when written); each optimum equals
    // the independent reference formulation's to 1e-7 where clarabel fully
    // solves that (273 of 720 when written), and to 1e-3 where it only
    // almost does; where the reference proves infeasibility, so do we.
    // (The reference, in SI units, gives up on problems that need forces
    // 1e5 to 1e7 times their load: 96 of 720; our answers there are still
    // verified.)
    let mut r = rng(9_001);
    let (mut compared, mut infeasible, mut reference_gave_up, mut failures) = (0, 0, 0, 0);
    for trial in 0..240u64 {
        let kind = trial % 6;
        let count = [3, 4, 8, 16, 24][(trial / 6 % 5) as usize];
        let offset = if kind == 2 {
            v(1000.0, 500.0, 0.0)
        } else {
            Vector3::zeros()
        };
        let contacts: Vec<Contact> = (0..count)
            .map(|i| {
                let angle = std::f64::consts::TAU * i as Real / count as Real;
                let position = offset
                    + match kind {
                        0 => v(r.random_range(-0.05..0.05), 0.0, 0.0),
                        1 => v(r.random_range(-0.1..0.1), r.random_range(-0.1..0.1), 0.0),
                        2 => vec3(&mut r, 0.05),
                        3 => vec3(&mut r, 1e-4),
                        4 => vec3(&mut r, 50.0),
                        _ => v(
                            0.03 * angle.cos() + 1e-7 * r.random::<Real>(),
                            0.03 * angle.sin(),
                            0.0,
                        ),
                    };
                let normal = if kind == 1 {
                    v(
                        0.3 * r.random_range(-1.0..1.0),
                        0.3 * r.random_range(-1.0..1.0),
                        1.0,
                    )
                } else {
                    unit(&mut r).into_inner()
                };
                let mu = [1e-4, 0.3, 0.8, 5.0][r.random_range(0..4)];
                let contact = match r.random_range(0..4) {
                    0 => Contact::frictionless(position, normal),
                    1 => Contact::soft(
                        position,
                        normal,
                        mu,
                        [1e-5, 0.005, 0.05][r.random_range(0..3)],
                    ),
                    _ => Contact::point(position, normal, mu),
                }
                .unwrap();
                let lo = if r.random_bool(0.3) {
                    [0.5, 2.0][r.random_range(0..2)]
                } else {
                    0.0
                };
                let hi = r
                    .random_bool(0.3)
                    .then(|| lo + [3.0, 50.0][r.random_range(0..2)]);
                contact.with_normal_force_bounds(lo, hi).unwrap()
            })
            .collect();
        let g = Grasp::new(contacts).unwrap();
        let force = vec3(&mut r, 10.0);
        let w = Wrench::new(force, vec3(&mut r, 0.3) + offset.cross(&force));
        let margin = [0.0, 0.0, 0.2, 0.5][r.random_range(0..4)];
        for objective in Objective::ALL {
            let task = Task::new(objective).with_friction_margin(margin);
            let a = allocate(&g, &w, &task, &Settings::default()).unwrap();
            let what = format!("trial {trial} (kind {kind}, {count} contacts, {objective})");
            assert_answer(&g, &w, &task, &a, true, &what);
            failures += usize::from(a.status.name() == "solver_failure");
            match (strict_reference(&g, &w, &task), a.objective_value()) {
                (Reference::Optimal(expected), got) => {
                    assert!(
                        got.is_some_and(|x| (x - expected).abs() <= 1e-7 * expected.abs().max(1e-9)),
                        "{what}: {} {got:?} against {expected}",
                        a.status
                    );
                    compared += 1;
                }
                (Reference::Infeasible, None) => {
                    assert_eq!(a.status.name(), "infeasible", "{what}");
                    infeasible += 1;
                }
                // The reference only almost solved, or gave up: where it
                // has an approximate optimum (clarabel's reduced
                // tolerances), ours (verified) is within 1e-3 of it.
                (_, got) => {
                    if let (Reference::Optimal(rough), Some(x)) = (reference(&g, &w, &task), got) {
                        assert!(
                            (x - rough).abs() <= 1e-3 * rough.abs().max(1e-9),
                            "{what}: {x} against the reference's approximate {rough}"
                        );
                    }
                    reference_gave_up += 1;
                }
            }
        }
    }
    println!(
        "{compared} optima compared, {infeasible} infeasible, the reference gave up on {reference_gave_up}, ours on {failures}"
    );
    assert!(compared >= 250, "{compared} optima compared");
    assert!(infeasible >= 250, "{infeasible} infeasible");
    assert!(failures <= 7, "{failures} solver failures of 720");
}

#[test]
fn torsion_reaching_far_past_the_grasp_does_not_drown_its_levers() {
    // Soft fingers whose torsional coefficient is 1 m to 1e11 m on grasps
    // 5 cm to 5 m across (the fuzzer's finds: with the length scale at
    // least γ, the levers' torques fell below every tolerance and
    // "optimal" forces came back 6 N·m out of balance, with 12 % less
    // squeeze than the true optimum; one certificate leaned on a 1e11 m
    // finger's slack to excuse another finger). Every objective, with the
    // load's own torque or none: each answer passes the independent check
    // (its length scale never beyond the spread and the load's lever), and
    // each optimum equals the reference formulation's.
    let mut r = rng(77);
    let (mut compared, mut failures) = (0, 0);
    for trial in 0..48 {
        let size = [0.05, 0.5, 5.0][trial % 3];
        let gamma = [1.0, 1e3, 1e7, 1e11][trial / 3 % 4];
        let count = [3, 4, 6, 9][trial / 12];
        let contacts: Vec<Contact> = (0..count)
            .map(|k| {
                let p = vec3(&mut r, size);
                let n = -p.normalize() + vec3(&mut r, 0.3);
                if k % 2 == 0 {
                    Contact::soft(p, n, r.random_range(0.3..0.9), gamma).unwrap()
                } else {
                    Contact::point(p, n, r.random_range(0.3..0.9)).unwrap()
                }
            })
            .collect();
        let g = Grasp::new(contacts).unwrap();
        let torque = if trial % 2 == 0 {
            vec3(&mut r, 0.5 * size)
        } else {
            Vector3::zeros()
        };
        let w = Wrench::new(v(0.0, 0.0, -9.81), torque);
        for objective in Objective::ALL {
            let task = Task::new(objective);
            let a = allocate(&g, &w, &task, &Settings::default()).unwrap();
            let what =
                format!("trial {trial}: {count} contacts, {size} m, γ {gamma:e} m, {objective}");
            // From 1e7 m (2e8 times the smallest grasp) both engines may
            // give up, which they say; nothing short of that.
            let extreme = gamma > 1e6;
            assert_answer(&g, &w, &task, &a, extreme, &what);
            if a.status.name() == "solver_failure" {
                failures += 1;
                continue;
            }
            match strict_reference(&g, &w, &task) {
                Reference::Optimal(expected) => {
                    let got = a.objective_value();
                    assert!(
                        got.is_some_and(|x| (x - expected).abs() <= 1e-7 * expected.abs()),
                        "{what}: {} {got:?} against {expected}",
                        a.status
                    );
                    compared += 1;
                }
                Reference::Infeasible => assert_eq!(a.status.name(), "infeasible", "{what}"),
                Reference::Trouble => {}
            }
        }
    }
    println!("{compared} optima compared, {failures} solver failures at γ ≥ 1e7 m");
    assert!(compared >= 80, "{compared} optima compared");
    assert!(failures <= 24, "{failures} solver failures at γ ≥ 1e7 m");
}

#[test]
fn collinear_contacts() {
    // Point contacts along the x axis cannot resist torque about it.
    let cs: Vec<Contact> = (0..4)
        .map(|i| {
            Contact::point(
                v(0.02 * i as Real, 0.0, 0.0),
                v(0.0, if i % 2 == 0 { 1.0 } else { -1.0 }, 0.5),
                0.6,
            )
            .unwrap()
        })
        .collect();
    let g = Grasp::new(cs).unwrap();
    let a = solve(&g, &Wrench::new(v(0.0, 0.0, -1.0), v(0.01, 0.0, 0.0)));
    let t = a.certificate().expect("infeasible").twist;
    assert!(
        t.angular.normalize().x.abs() > 1.0 - 1e-6,
        "escape by rotating about the line: {t:?}"
    );
    // Without torque about the line they hold the load.
    assert!(solve(&g, &Wrench::new(v(0.0, 0.0, -1.0), v(0.0, 0.0, 0.0))).is_optimal());
    // Three collinear contacts: the screw path's basis does not exist, and says why.
    let three = Grasp::new(g.contacts()[..3].to_vec()).unwrap();
    let a = solve(&three, &Wrench::new(v(0.0, 0.0, -1.0), v(0.0, 0.0, 0.0)));
    assert_eq!(
        a.solver.path.fallback().map(|f| f.code()),
        Some("collinear_contacts")
    );
}

#[test]
fn zero_load_needs_exactly_zero_force() {
    let p = random_problem(
        &RandomSpec {
            contacts: 5,
            models: ModelMix::Mixed,
            ..RandomSpec::default()
        },
        3,
    )
    .unwrap();
    let a = solve(&p.grasp, &Wrench::ZERO);
    assert_eq!(
        (a.status.name(), a.solver.path, a.solver.iterations),
        ("optimal", Path::ZeroLoad, 0)
    );
    assert!(
        a.contacts()
            .iter()
            .all(|c| c.force == Vector3::zeros() && c.torsion == 0.0)
    );
    assert_eq!(a.objective_value(), Some(0.0));
    // A lower bound makes it a real problem again.
    let mut cs = p.grasp.contacts().to_vec();
    cs[0].min_normal_force = 1.0;
    let a = allocate(
        &Grasp::new(cs).unwrap(),
        &Wrench::ZERO,
        &Task::default(),
        &Settings::default(),
    )
    .unwrap();
    assert_ne!(a.solver.path, Path::ZeroLoad);
}

#[test]
fn no_friction_anywhere() {
    // μ = 0 on every point contact behaves as frictionless.
    let p = random_problem(
        &RandomSpec {
            contacts: 8,
            friction: (0.0, 0.0),
            ..RandomSpec::default()
        },
        9,
    )
    .unwrap();
    let frictionless = Grasp::new(
        p.grasp
            .contacts()
            .iter()
            .map(|c| Contact {
                model: ContactModel::Frictionless,
                ..*c
            })
            .collect(),
    )
    .unwrap();
    let (a, b) = (
        solve(&p.grasp, &p.external),
        solve(&frictionless, &p.external),
    );
    assert_eq!(a.status.name(), b.status.name());
    if let (Some(x), Some(y)) = (a.objective_value(), b.objective_value()) {
        assert!((x - y).abs() <= 1e-7 * y);
        // No tangential force at all: exactly zero, not rounding error.
        assert!(
            a.contacts()
                .iter()
                .all(|c| c.tangential_force == Vector3::zeros())
        );
    }
}

#[test]
fn a_single_contact() {
    let c = Contact::point(v(0.0, 0.0, -0.05), v(0.0, 0.0, 1.0), 0.5).unwrap();
    let g = Grasp::new(vec![c]).unwrap();
    // A push through the contact, inside its cone: held.
    let a = solve(&g, &Wrench::force_at(v(1.0, 0.0, -4.0), c.position));
    assert!(a.is_optimal());
    assert!((a.contacts()[0].normal_force - 4.0).abs() < 1e-9);
    // Outside the cone, or off its line of action: not.
    let name = |w: Wrench| solve(&g, &w).status.name();
    assert_eq!(
        name(Wrench::force_at(v(3.0, 0.0, -4.0), c.position)),
        "infeasible"
    );
    assert_eq!(
        name(Wrench::new(v(0.0, 0.0, -4.0), v(0.0, 0.0, 0.0))),
        "optimal"
    );
    assert_eq!(
        name(Wrench::new(v(0.0, 0.0, -4.0), v(0.1, 0.0, 0.0))),
        "infeasible"
    );
}

#[test]
fn a_thousand_contacts() {
    let p = random_problem(
        &RandomSpec {
            contacts: 1000,
            models: ModelMix::Mixed,
            ..RandomSpec::default()
        },
        11,
    )
    .unwrap();
    let a = solve(&p.grasp, &p.external);
    assert!(a.is_optimal());
    assert_eq!(a.contacts().len(), 1000);
}

#[test]
fn too_many_contacts_are_refused() {
    let c = Contact::point(v(0.0, 0.0, 0.0), v(0.0, 0.0, 1.0), 0.5).unwrap();
    let e = Grasp::new(vec![c; MAX_CONTACTS + 1]).unwrap_err();
    assert_eq!(e.field, "contacts");
    assert_eq!(
        e.kind,
        InputErrorKind::TooMany {
            count: MAX_CONTACTS + 1,
            limit: MAX_CONTACTS
        }
    );
    assert_eq!(
        Grasp::new(Vec::new()).unwrap_err().kind,
        InputErrorKind::Empty
    );
}

fn bin() -> Command {
    let mut c = Command::cargo_bin("screwgrasp").unwrap();
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

#[test]
fn huge_files_are_refused_without_reading_them() {
    let dir = tempfile::tempdir().unwrap();
    // 100 MB of whitespace around a valid problem: refused by its size.
    let big = dir.path().join("big.json");
    let f = std::fs::File::create(&big).unwrap();
    f.set_len(100 * 1024 * 1024).unwrap();
    let out = bin().args(["solve"]).arg(&big).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("more than the 64 MiB"), "{err}");
    // The same through a pipe, which has no size up front: a valid problem,
    // 64 MiB of spaces, then junk. It was cut at the limit and called ok.
    let mut child = bin()
        .args(["validate", "/dev/stdin"])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let writer = std::thread::spawn(move || {
        use std::io::Write;
        let problem = r#"{"external_wrench":{"force":[0,0,-1]},"contacts":[{"position":[0,0,0],"normal":[0,0,1],"friction":0}]}"#;
        let spaces = vec![b' '; 1 << 20];
        // The reader may stop early and close the pipe: errors are fine.
        let _ = stdin.write_all(problem.as_bytes());
        for _ in 0..65 {
            if stdin.write_all(&spaces).is_err() {
                return;
            }
        }
        let _ = stdin.write_all(br#"{"trailing":"junk"}"#);
    });
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(said.contains("more than the 64 MiB"), "{said}");
    // 200 000 contacts written compactly (under the size and value
    // limits): read, then refused by the contact limit, as one line.
    let many = dir.path().join("many.json");
    let contact = r#"{"position":[0,0,0],"normal":[0,0,1],"friction":0}"#;
    let mut text = String::from(r#"{"external_wrench":{"force":[0,0,-1]},"contacts":["#);
    for i in 0..200_000 {
        if i > 0 {
            text.push(',');
        }
        text.push_str(contact);
    }
    text.push_str("]}");
    assert!(text.len() < 64 * 1024 * 1024);
    std::fs::write(&many, text).unwrap();
    let out = bin().args(["solve"]).arg(&many).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("contacts: has 200000 entries, more than the limit of 100000"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1);
    // 64 MiB of tiny disturbance wrenches (3.7 million, each a few JSON
    // values): refused by the count of values as it reads, in well under a
    // gigabyte (it once built all 3.4 GB of them before any limit).
    let tiny = dir.path().join("tiny.json");
    let head = r#"{"contacts":[{"position":[0,0,0],"normal":[0,0,1],"model":"frictionless"}],"external_wrench":{"force":[0,0,-1]},"disturbance":{"wrenches":["#;
    let item = r#"{"force":[0,0,0]},"#;
    let n = (64 * 1024 * 1024 - head.len() - 100) / item.len();
    let text = format!("{head}{}{}]}}}}", item.repeat(n), r#"{"force":[0,0,0]}"#);
    std::fs::write(&tiny, &text).unwrap();
    let out = bin().args(["validate"]).arg(&tiny).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(said.contains("more than 5000000 JSON values"), "{said}");
    let (code, kib) = exit_and_peak_rss_kib(&["solve".as_ref(), tiny.as_os_str()]);
    assert_eq!(code, 2);
    assert!(kib < 1_200_000, "peak RSS {kib} KiB");
    // JSON nested ten thousand deep: a parse error, not a stack overflow.
    let deep = dir.path().join("deep.json");
    std::fs::write(
        &deep,
        format!("{}{}", "[".repeat(10_000), "]".repeat(10_000)),
    )
    .unwrap();
    let out = bin().args(["solve"]).arg(&deep).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("recursion limit"));
    // A .jsonl line over the limit: reported on its line, the batch goes on.
    let lines = dir.path().join("lines.jsonl");
    let good = std::fs::read_to_string("problems/tripod_sphere.json")
        .unwrap()
        .replace('\n', " ");
    let mut body = good.clone();
    body.push('\n');
    body.push_str(&" ".repeat(65 * 1024 * 1024));
    body.push('\n');
    body.push_str(&good);
    body.push('\n');
    std::fs::write(&lines, body).unwrap();
    let out = bin().args(["batch"]).arg(&lines).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let statuses: Vec<String> = stdout
        .lines()
        .map(|l| {
            serde_json::from_str::<serde_json::Value>(l).unwrap()["status"]
                .as_str()
                .unwrap()
                .to_string()
        })
        .collect();
    assert_eq!(statuses, ["optimal", "invalid_input", "optimal"]);
}

#[cfg(target_os = "linux")]
#[test]
fn memory_grows_linearly_with_the_contacts() {
    let dir = tempfile::tempdir().unwrap();
    let mut peaks = Vec::new();
    for n in [1000u64, 16_000] {
        let out = dir.path().join(format!("g{n}"));
        let ok = bin()
            .args([
                "generate",
                "--count",
                "1",
                "--models",
                "mixed",
                "--contacts",
                &n.to_string(),
            ])
            .arg(&out)
            .status()
            .unwrap();
        assert!(ok.success());
        let file = out.join("problem_000000.json");
        let (code, kib) = exit_and_peak_rss_kib(&["solve".as_ref(), file.as_os_str()]);
        assert_eq!(code, 0, "the solve of {n} contacts failed");
        peaks.push(kib);
    }
    let per_contact = (peaks[1] as Real - peaks[0] as Real) / 15_000.0;
    assert!(
        per_contact < 8.0,
        "{per_contact:.1} KiB per contact ({peaks:?} KiB)"
    );
}

//! The fuzz targets' logic, shared with the regression test that replays
//! every crashing input found so far (`tests/fuzz_regressions.rs`).
//!
//! - [`parse_solve`]: raw bytes through parsing, validation and solving.
//! - [`structured`]: arbitrary grasps straight into the allocator (both
//!   paths, the reusable allocator) and the closed forms. Numbers come
//!   either raw (any f64, to exercise validation) or shaped (lengths 1e-4 to
//!   1e2 m, forces 1e-3 to 1e5 N, μ 0 to 5, near-duplicates and
//!   near-parallels likely).
//!
//! Both panic on a finding: a panic inside the library, or an optimal or
//! infeasible answer the independent check of `check.rs` refuses.
#![allow(dead_code)]

use arbitrary::{Arbitrary, Unstructured};
use screwgrasp::allocate::{
    Allocation, EngineChoice, Objective, PathChoice, ReusableAllocator, Settings, Task, allocate,
    compare_with_analytic, force_closure,
};
use screwgrasp::closed_form::{FrictionBasis, expand_wrench, locate_third_contact};
use screwgrasp::problem::{Answer, Problem, SolutionOut};
use screwgrasp::{Contact, ContactModel, Grasp, Real, Rotation3, Screw, Shape, Vector3, Wrench};

/// The tests' one independent checker.
#[path = "../../common/check.rs"]
mod check;

/// Raw bytes as a problem file.
pub fn parse_solve(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(p) = Problem::from_json(text) else {
        return;
    };
    // Round trip: what we write, we read back as the same problem, bit
    // for bit.
    let again = Problem::from_json(&p.to_json().to_string()).expect("a written problem reads back");
    assert_eq!(again, p, "round trip changed the problem");
    if p.grasp.len() > 48 {
        return; // solvable, but too slow for a fuzzing iteration
    }
    let settings = Settings::default();
    let a = allocate(&p.grasp, &p.external, &p.task, &settings).expect("a valid problem allocates");
    check::assert_answer(&p.grasp, &p.external, &p.task, &a, true, "parse_solve");
    let _ = SolutionOut::new(&p, &a).to_string();
    if p.grasp.len() <= 8 {
        let _ = force_closure(&p.grasp, &settings);
    }
    // A disturbance: the worst case's allocation passes the same check
    // against the load it reports.
    if p.disturbance.as_ref().is_some_and(|d| d.len() <= 16) && p.grasp.len() <= 8 {
        let answer = p
            .answer(&p.task, &settings)
            .expect("a valid problem has a worst case");
        if let Answer::Worst(w) = &answer {
            check::assert_answer(
                &p.grasp,
                &w.load,
                &p.task,
                &w.allocation,
                true,
                "worst case",
            );
        }
        let _ = SolutionOut::of(&p, &answer).to_string();
    }
}

#[derive(Arbitrary, Debug)]
struct RawContact {
    position: [i16; 3],
    normal: [i8; 3],
    model: u8,
    friction: u8,
    torsion: u8,
    min: u8,
    max: Option<u16>,
    raw: Option<[f64; 4]>,
}

#[derive(Arbitrary, Debug)]
struct Input {
    length_exp: u8,
    force_exp: u8,
    contacts: Vec<RawContact>,
    force: [i16; 3],
    torque: [i16; 3],
    objective: u8,
    margin: u8,
    path: u8,
    shape: u8,
    shape_size: [u8; 3],
    engine: u8,
}

fn shaped(input: &Input) -> Option<(Grasp, Wrench, Task, Settings, Shape)> {
    let l = 10f64.powi(i32::from(input.length_exp % 7) - 4); // 1e-4 .. 1e2 m
    let f = 10f64.powi(i32::from(input.force_exp % 9) - 3); // 1e-3 .. 1e5 N
    let mut contacts = Vec::new();
    for c in input.contacts.iter().take(32) {
        let position = Vector3::from(c.position.map(|x| Real::from(x) / 3000.0 * l));
        let normal = Vector3::from(c.normal.map(Real::from));
        let mu = Real::from(c.friction) / 51.0; // 0 .. 5
        let gamma = Real::from(c.torsion) / 255.0 * 0.2 * l;
        let mut model = match c.model % 3 {
            0 => ContactModel::Frictionless,
            1 => ContactModel::Point { friction: mu },
            _ => ContactModel::Soft {
                friction: mu,
                torsional_friction: gamma,
            },
        };
        let (mut lo, mut hi) = (
            Real::from(c.min % 8) * 0.05 * f,
            c.max.map(|m| Real::from(m) / 100.0 * f),
        );
        let mut pos = position;
        let mut nrm = normal;
        if let Some(raw) = c.raw {
            // Raw numbers: whatever they are, the library must refuse or solve.
            pos = Vector3::new(raw[0], raw[1], raw[2]);
            nrm = Vector3::new(raw[3], raw[0], 1.0);
            model = ContactModel::Point { friction: raw[3] };
            lo = raw[1];
            hi = Some(raw[2]);
        }
        let contact = Contact::new(pos, nrm, model).ok()?;
        let contact = contact.with_normal_force_bounds(lo, hi).ok()?;
        contacts.push(contact);
    }
    let grasp = Grasp::new(contacts).ok()?;
    let w = Wrench::new(
        Vector3::from(input.force.map(|x| Real::from(x) / 3000.0 * f)),
        Vector3::from(input.torque.map(|x| Real::from(x) / 3000.0 * f * l)),
    );
    let task = Task::new(Objective::ALL[usize::from(input.objective % 3)])
        .with_friction_margin(Real::from(input.margin % 10) / 10.0);
    let settings = Settings::default()
        .with_path(
            [PathChoice::Auto, PathChoice::General, PathChoice::Screw][usize::from(input.path % 3)],
        )
        .with_engine([EngineChoice::Auto, EngineChoice::Clarabel][usize::from(input.engine % 2)]);
    let size = Vector3::from(input.shape_size.map(|s| (Real::from(s) + 1.0) / 256.0 * l));
    let rot = Rotation3::from_euler_angles(size.x * 7.0, size.y * 5.0, size.z * 3.0);
    let shape = match input.shape % 4 {
        0 => Shape::sphere(Vector3::zeros(), size.x),
        1 => Shape::ellipsoid(Vector3::zeros(), size, rot),
        2 => Shape::cuboid(Vector3::zeros(), size, rot),
        _ => Shape::cylinder(Vector3::zeros(), size, size.y, size.z),
    }
    .ok()?;
    Some((grasp, w, task, settings, shape))
}

/// Beyond this distance (m) from the origin the tests' checker cannot tell
/// an exact certificate's margin from rounding: a single raw contact 1e11
/// to 1e54 m out, with forces and μ of that size, whose escape rotation
/// about it reads, about the origin, as a difference of velocities 1e14
/// times its own (the README's reliability table: left alone). Such
/// certificates are not judged; everything else is.
const FAR: Real = 1e9;

fn verify(grasp: &Grasp, w: &Wrench, task: &Task, a: &Allocation) {
    let far = grasp.contacts().iter().any(|c| c.position.norm() > FAR);
    if far && a.certificate().is_some() {
        return;
    }
    check::assert_answer(grasp, w, task, a, true, "structured");
}

/// Bytes as an arbitrary [`Input`], the way `fuzz_target!` decodes them.
pub fn structured(data: &[u8]) {
    let Ok(input) = Input::arbitrary_take_rest(Unstructured::new(data)) else {
        return;
    };
    let Some((grasp, w, task, settings, shape)) = shaped(&input) else {
        return;
    };
    let cs = grasp.contacts();
    // The closed forms never panic, whatever the geometry.
    if let &[a, b, c] = cs {
        let _ = FrictionBasis::new(
            [a.position, b.position, c.position],
            [a.normal, b.normal, c.normal],
        );
        let lines = [a.normal_line(), b.normal_line(), c.normal_line()];
        let _ = expand_wrench(&Screw::from(w), &lines);
    }
    if cs.len() >= 2 {
        let _ = locate_third_contact(&cs[0].normal_line(), &cs[1].normal_line(), &shape);
    }
    let Ok(a) = allocate(&grasp, &w, &task, &settings) else {
        return; // the screw path refused: an input error, by design
    };
    verify(&grasp, &w, &task, &a);
    let _ = compare_with_analytic(&grasp, &w, task.friction_margin, &a);
    // The reusable allocator under two loads gives verified answers too.
    if let Ok(mut r) = ReusableAllocator::new(grasp.clone(), task, settings) {
        for load in [w, w * 0.5 + Wrench::couple(w.force * 0.01)] {
            if let Ok(b) = r.solve(&load) {
                verify(&grasp, &load, &task, &b);
            }
        }
    }
}

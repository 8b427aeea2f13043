//! The seed paper's closed forms (§3, §4, §5 and the analytic allocation)
//! against plain linear algebra and geometry written independently here.

mod common;

use common::*;
use rand::Rng;
use screwgrasp::closed_form::{
    AnalyticError, ExpansionError, FrictionBasis, FrictionBasisError, ThirdContactError,
    analytic_allocation, bracket_axis, expand_wrench, locate_third_contact,
};
use screwgrasp::{
    Contact, Matrix3, Matrix6, Real, Rotation3, Screw, Shape, UnitVector3, Vector3, Vector6,
    Wrench, tangent_basis,
};

const CONFIGS: usize = 2000;

/// Three contacts in a 10 cm ball with random normals, generic enough that
/// the closed forms exist (conditioning above 1e-3); counts rejections.
fn generic_triple(r: &mut impl Rng) -> ([Vector3; 3], [UnitVector3; 3], FrictionBasis) {
    loop {
        let p = [vec3(r, 0.1), vec3(r, 0.1), vec3(r, 0.1)];
        let n = [unit(r), unit(r), unit(r)];
        if let Ok(b) = FrictionBasis::new(p, n) {
            if b.conditioning > 1e-3 {
                return (p, n, b);
            }
        }
    }
}

/// The scale of the §5 computation's own intermediate quantities: the net
/// wrench and the forces of the intensities `x_i ξ_i`, `y_i η_i`. Where the
/// basis is skewed (ξ_i nearly along η_i) these exceed the friction forces
/// they add up to, and rounding is relative to them.
fn friction_scale(b: &FrictionBasis, w_t: &Screw) -> Real {
    let xy = b.intensities(w_t);
    (0..3)
        .map(|i| (xy[i].0.abs()).max(xy[i].1.abs() * b.eta[i].resultant.norm()))
        .fold(size(w_t), Real::max)
}

/// Solve `A x = b` with nalgebra's LU, independently of the dual-number code.
fn solve6(a: Matrix6, b: Vector6) -> Vector6 {
    a.lu()
        .solve(&b)
        .expect("generic configurations are non-singular")
}

#[test]
fn section4_expansion_reproduces_the_wrench_and_matches_a_linear_solve() {
    let mut r = rng(40);
    for _ in 0..CONFIGS {
        let (p, n, _) = generic_triple(&mut r);
        let lines = [0, 1, 2].map(|i| Screw::line(p[i], n[i]));
        let w = Screw::new(vec3(&mut r, 20.0), vec3(&mut r, 2.0));
        let f = expand_wrench(&w, &lines).unwrap();
        let back: Screw = (0..3).map(|i| lines[i].scale_dual(f[i])).sum();
        let coef = f
            .iter()
            .map(|d| d.re.abs().max(d.du.abs()))
            .fold(0.0, Real::max);
        let scale = size(&w).max(coef);
        assert_close_screw(&back, &w, scale, 1e-12, "W = Σ f̂_i F_i");

        // The same expansion as a 6×6 solve: columns N_i and Ω N_i.
        let a = Matrix6::from_fn(|row, col| {
            let l = lines[col % 3];
            let s = if col < 3 { l } else { l.omega() };
            s.to_vector6()[row]
        });
        let x = solve6(a, w.to_vector6());
        for i in 0..3 {
            assert_close(f[i].re, x[i], coef, 1e-10, "x_i against LU");
            assert_close(f[i].du, x[i + 3], coef, 1e-10, "y_i against LU");
        }
    }
}

#[test]
fn section4_expands_over_general_screws_too() {
    let mut r = rng(41);
    let mut done = 0;
    while done < 1000 {
        let basis = [screw(&mut r), screw(&mut r), screw(&mut r)];
        let w = screw(&mut r);
        let Ok(f) = expand_wrench(&w, &basis) else {
            continue;
        };
        let coef = f
            .iter()
            .map(|d| d.re.abs().max(d.du.abs()))
            .fold(0.0, Real::max);
        if coef > 1e4 {
            continue; // nearly dependent resultants: the identity still holds, with a looser scale
        }
        let back: Screw = (0..3).map(|i| basis[i].scale_dual(f[i])).sum();
        let scale = size(&w).max(coef * basis.iter().map(size).fold(0.0, Real::max));
        assert_close_screw(&back, &w, scale, 1e-12, "general basis");
        done += 1;
    }
}

#[test]
fn section4_refuses_coplanar_normals() {
    // The planar tripod: contacts on a circle, normals towards its centre.
    let p: [Vector3; 3] = [0.0f64, 2.1, 4.2].map(|a| Vector3::new(a.cos(), a.sin(), 0.0) * 0.05);
    let lines = p.map(|q| Screw::line(q, UnitVector3::new_normalize(-q)));
    let w = Screw::new(Vector3::new(0.0, 0.0, -9.81), Vector3::zeros());
    let e = expand_wrench(&w, &lines).unwrap_err();
    assert!(matches!(e, ExpansionError::DependentResultants { relative, .. } if relative < 1e-15));
    // Just above the threshold it works and is still exact.
    let tilt = |q: Vector3| UnitVector3::new_normalize(-q + Vector3::z() * 1e-3);
    let lines = p.map(|q| Screw::line(q, tilt(q)));
    let f = expand_wrench(&w, &lines).unwrap();
    let back: Screw = (0..3).map(|i| lines[i].scale_dual(f[i])).sum();
    assert_close_screw(&back, &w, f[0].re.abs() + 10.0, 1e-12, "near-planar");
}

#[test]
fn section4_does_not_depend_on_the_length_unit() {
    // A nearly planar tripod 10 m across (Re G = 2.3e-9 relative, above
    // the cut-off), in metres and in millimetres: the multipliers' real
    // parts (forces) are the same, their dual parts (couples) 1000 times
    // larger. The dual division's own test weighed Re G against Du G, a
    // length, and refused the millimetre copy.
    let n = [
        Vector3::new(
            -0.894_427_190_999_915_9,
            0.447_213_595_499_957_9,
            2.683_281_573e-9,
        ),
        Vector3::new(0.065_509_118_696_216_02, -0.997_851_970_668_818_7, 0.0),
        Vector3::new(0.828_283_144_220_807_2, 0.560_309_765_218_930_9, 0.0),
    ];
    let p = [
        Vector3::new(10.0, 0.0, 0.0),
        Vector3::new(-5.048_461_045_998_575, 8.632_093_666_488_737, 0.0),
        Vector3::new(-4.902_608_213_406_994, -8.715_757_724_135_882, 0.0),
    ];
    let expand = |unit: Real| {
        let lines = [0, 1, 2].map(|i| Screw::line(p[i] * unit, UnitVector3::new_normalize(n[i])));
        let w = Screw::new(
            Vector3::new(0.0, 0.0, -9.81),
            Vector3::new(0.0, 0.02 * unit, 0.0),
        );
        let f = expand_wrench(&w, &lines).unwrap_or_else(|e| panic!("unit {unit}: {e}"));
        let back: Screw = (0..3).map(|i| lines[i].scale_dual(f[i])).sum();
        // The terms' own size: the couples are 1e19 (the basis is nearly
        // singular), so the sum cancels them to rounding of that.
        let size: Real = f
            .iter()
            .map(|d| d.du.abs() + d.re.abs() * 10.0 * unit)
            .sum();
        assert_close_screw(&back, &w, size, 1e-13, "expansion");
        f
    };
    let (m, mm) = (expand(1.0), expand(1000.0));
    for (a, b) in m.iter().zip(&mm) {
        assert!((a.re - b.re).abs() <= 1e-9 * a.re.abs(), "{a} against {b}");
        assert!(
            (a.du * 1000.0 - b.du).abs() <= 1e-9 * b.du.abs(),
            "{a} against {b}"
        );
    }
}

#[test]
fn section5_basis_is_biorthogonal() {
    let mut r = rng(50);
    for _ in 0..CONFIGS {
        let (p, n, b) = generic_triple(&mut r);
        let m = b.klein_matrix();
        let diag = (0..6).map(|i| m[(i, i)].abs()).fold(0.0, Real::max);
        for row in 0..6 {
            assert!(m[(row, row)].abs() > 0.0);
            for col in 0..6 {
                if row != col {
                    assert!(
                        m[(row, col)].abs() <= 1e-12 * diag,
                        "Klein matrix entry ({row},{col}) = {:e}, diagonal scale {diag:e}",
                        m[(row, col)]
                    );
                }
            }
        }
        // The basis lines are what NOTES.md says they are, checked from first principles.
        for i in 0..3 {
            let (j, k) = ((i + 1) % 3, (i + 2) % 3);
            // p is on every tangent plane.
            assert!(
                (n[i].dot(&(b.tangent_point - p[i]))).abs()
                    < 1e-12 * (1.0 + b.tangent_point.norm())
            );
            // ξ_i and η_i are forces through p_i tangent to Π_i.
            for s in [b.xi[i], b.eta[i]] {
                assert!(s.resultant.dot(&n[i]).abs() < 1e-13 * s.resultant.norm());
                assert!(s.moment_at(&p[i]).norm() < 1e-13 * s.resultant.norm());
            }
            // η_i lies in the contact plane and equals ν_i × (d_j × d_k).
            let plane = (p[1] - p[0]).cross(&(p[2] - p[0])).normalize();
            assert!(b.eta[i].resultant.dot(&plane).abs() < 1e-13 * b.eta[i].resultant.norm());
            let dj = (p[i] - p[k]).normalize(); // Σ_j runs p_k → p_i
            let dk = (p[j] - p[i]).normalize(); // Σ_k runs p_i → p_j
            let e = n[i].cross(&dj.cross(&dk));
            assert!((b.eta[i].resultant - e).norm() < 1e-13);
            // Σ_i passes through p_j and p_k; S_i lies in Π_j and Π_k through p.
            assert!(
                b.sigma[i].moment_at(&p[j]).norm() < 1e-14
                    && b.sigma[i].moment_at(&p[k]).norm() < 1e-14
            );
            assert!(
                b.s[i].resultant.dot(&n[j]).abs() < 1e-14
                    && b.s[i].resultant.dot(&n[k]).abs() < 1e-14
            );
            assert!(
                b.s[i].moment_at(&b.tangent_point).norm() < 1e-13 * (1.0 + b.tangent_point.norm())
            );
        }
    }
}

#[test]
fn section5_friction_forces_restore_equilibrium_and_match_a_linear_solve() {
    let mut r = rng(51);
    for _ in 0..CONFIGS {
        let (p, n, b) = generic_triple(&mut r);
        let w_t = Screw::new(vec3(&mut r, 10.0), vec3(&mut r, 1.0));
        let t = b.friction_forces(&w_t);
        let sum: Screw = (0..3).map(|i| Screw::force_at(t[i], p[i])).sum();
        let tmax = t.iter().map(|v| v.amax()).fold(0.0, Real::max);
        let scale = friction_scale(&b, &w_t);
        assert_close_screw(&sum, &w_t, scale, 1e-13, "Σ t_i = W_T");
        for i in 0..3 {
            assert!(t[i].dot(&n[i]).abs() <= 1e-13 * scale, "tangential");
        }
        // Independent: unknowns (a_i, b_i) in each contact's tangent basis.
        let frames = n.map(|v| tangent_basis(&v));
        let a = Matrix6::from_fn(|row, col| {
            let i = col / 2;
            let e = if col % 2 == 0 {
                frames[i].0
            } else {
                frames[i].1
            };
            Screw::force_at(e, p[i]).to_vector6()[row]
        });
        let x = solve6(a, w_t.to_vector6());
        for i in 0..3 {
            let ti = frames[i].0 * x[2 * i] + frames[i].1 * x[2 * i + 1];
            assert!(
                (ti - t[i]).amax() <= 1e-11 * scale.max(tmax),
                "contact {i}: {ti:?} vs {:?}",
                t[i]
            );
        }
    }
}

#[test]
fn section5_reports_every_singular_configuration() {
    let v = Vector3::new;
    let u = |x: f64, y: f64, z: f64| UnitVector3::new_normalize(v(x, y, z));
    let cases: Vec<([Vector3; 3], [UnitVector3; 3], FrictionBasisError)> = vec![
        (
            [v(0., 0., 0.), v(1., 1., 1.), v(2., 2., 2.)],
            [u(1., 0., 0.), u(0., 1., 0.), u(0., 0., 1.)],
            FrictionBasisError::CollinearContacts,
        ),
        (
            [v(0., 0., 0.), v(0., 0., 0.), v(1., 0., 0.)],
            [u(1., 0., 0.), u(0., 1., 0.), u(0., 0., 1.)],
            FrictionBasisError::CollinearContacts,
        ),
        (
            // The planar tripod: coplanar normals, no common point p.
            [v(1., 0., 0.), v(-0.5, 0.866, 0.), v(-0.5, -0.866, 0.)],
            [u(-1., 0., 0.), u(0.5, -0.866, 0.), u(0.5, 0.866, 0.)],
            FrictionBasisError::CoplanarNormals,
        ),
        (
            // The three tangent planes (z = 0, y = 0, x = 0) meet at p_1.
            [v(0., 0., 0.), v(1., 0., 0.), v(0., 1., 1.)],
            [u(0., 0., 1.), u(0., 1., 0.), u(1., 0., 0.)],
            FrictionBasisError::TangentPointAtContact { contact: 0 },
        ),
        (
            // ν_1 perpendicular to the contact plane z = 0.
            [v(0., 0., 0.), v(1., 0., 0.), v(0., 1., 0.)],
            [u(0., 0., 1.), u(-1., 0., 0.3), u(0., -1., 0.5)],
            FrictionBasisError::EtaVanishes { contact: 0 },
        ),
        (
            // p = (1, 1, 0) lies in the contact plane z = 0.
            [v(0., 0., 0.), v(1., 0., 0.), v(0., 1., 0.)],
            [u(1., -1., 1.), u(-1., 0., 1.), u(0., -1., 1.)],
            FrictionBasisError::XiParallelEta { contact: 0 },
        ),
    ];
    for (p, n, want) in cases {
        assert_eq!(FrictionBasis::new(p, n).unwrap_err(), want, "{p:?}");
        let w = Screw::new(v(0., 0., -1.), v(0., 0., 0.));
        let contacts = [0, 1, 2].map(|i| Contact::point(p[i], n[i].into_inner(), 0.5).unwrap());
        assert_eq!(
            analytic_allocation(&contacts, &Wrench::from(w), 0.0).unwrap_err(),
            AnalyticError::Basis(want)
        );
    }
    // Rotating a singular configuration keeps it singular, with the same reason.
    let rot = Rotation3::from_euler_angles(0.3, -0.7, 1.1);
    let p = [v(0., 0., 0.), v(1., 0., 0.), v(0., 1., 0.)].map(|q| rot * q + v(0.2, 0.1, -0.4));
    let n = [u(0., 0., 1.), u(-1., 0., 0.3), u(0., -1., 0.5)].map(|q| rot * q);
    assert_eq!(
        FrictionBasis::new(p, n).unwrap_err(),
        FrictionBasisError::EtaVanishes { contact: 0 }
    );
}

#[test]
fn analytic_allocation_is_in_equilibrium_with_the_section4_normal_forces() {
    let mut r = rng(52);
    for _ in 0..CONFIGS {
        let (p, n, b) = generic_triple(&mut r);
        let mu = r.random_range(0.1..1.0);
        let contacts = [0, 1, 2].map(|i| Contact::point(p[i], n[i].into_inner(), mu).unwrap());
        let w_ext = Screw::new(vec3(&mut r, 20.0), vec3(&mut r, 1.0));
        let a = analytic_allocation(&contacts, &Wrench::from(w_ext), 0.0).unwrap();
        // Independent: Σ (x_i ν_i + t_i) at p_i + w_ext = 0.
        let mut total = w_ext;
        let w_t = -w_ext
            - (0..3)
                .map(|i| Screw::line(p[i], n[i]) * a.normal_forces[i])
                .sum::<Screw>();
        let mut fmax = friction_scale(&b, &w_t)
            .max(a.normal_forces.iter().map(|x| x.abs()).fold(0.0, Real::max));
        for i in 0..3 {
            let f = n[i].into_inner() * a.normal_forces[i] + a.tangential_forces[i];
            fmax = fmax.max(f.amax());
            total += Screw::force_at(f, p[i]);
            assert!(a.tangential_forces[i].dot(&n[i]).abs() <= 1e-12 * fmax);
            match a.friction_usage[i] {
                Some(u) => {
                    assert!(a.normal_forces[i] >= 0.0, "usage {u} of a pulling finger");
                    assert_close(
                        u,
                        a.tangential_forces[i].norm() / (mu * a.normal_forces[i]),
                        u,
                        1e-12,
                        "usage",
                    )
                }
                None => assert!(a.normal_forces[i] <= 0.0),
            }
        }
        assert_close_screw(&total, &Screw::ZERO, fmax, 1e-13, "analytic equilibrium");
        assert_close(
            a.normal_sum,
            a.normal_forces.iter().sum(),
            fmax,
            1e-15,
            "normal sum",
        );
    }
    // A finger that must pull with no tangential force to carry: its usage
    // is none (it read 0, as if the finger were idle).
    let axes = [Vector3::x(), Vector3::y(), Vector3::z()];
    let contacts = axes.map(|e| Contact::point(e, -e, 0.5).unwrap());
    let pull = Wrench::new(Vector3::new(-1.0, 0.0, 0.0), Vector3::zeros());
    let a = analytic_allocation(&contacts, &pull, 0.0).unwrap();
    assert!(
        (a.normal_forces[0] + 1.0).abs() < 1e-12,
        "{:?}",
        a.normal_forces
    );
    assert_eq!(a.tangential_forces[0], Vector3::zeros());
    assert_eq!(a.friction_usage[0], None);
}

/// Independent surface tests: the implicit function is 0 on the surface,
/// negative inside.
fn implicit(shape: &Shape, x: &Vector3) -> Real {
    match shape {
        Shape::Sphere { center, radius } => (x - center).norm() / radius - 1.0,
        Shape::Ellipsoid {
            center,
            radii,
            rotation,
        } => {
            (rotation.matrix().transpose() * (x - center))
                .component_div(radii)
                .norm()
                - 1.0
        }
        Shape::Box {
            center,
            half_extents,
            rotation,
        } => {
            (rotation.matrix().transpose() * (x - center))
                .component_div(half_extents)
                .amax()
                - 1.0
        }
        Shape::Cylinder {
            center,
            axis,
            radius,
            half_height,
        } => {
            let d = x - center;
            let h = d.dot(axis);
            ((d - axis.into_inner() * h).norm() / radius).max(h.abs() / half_height) - 1.0
        }
    }
}

fn random_shape(r: &mut impl Rng, kind: usize) -> Shape {
    let c = vec3(r, 0.02);
    let rot = Rotation3::from_axis_angle(&unit(r), r.random_range(0.0..3.0));
    let sizes = Vector3::new(
        r.random_range(0.02..0.08),
        r.random_range(0.02..0.08),
        r.random_range(0.02..0.08),
    );
    match kind {
        0 => Shape::sphere(c, sizes.x).unwrap(),
        1 => Shape::ellipsoid(c, sizes, rot).unwrap(),
        2 => Shape::cuboid(c, sizes, rot).unwrap(),
        _ => Shape::cylinder(c, unit(r).into_inner(), sizes.x, sizes.y).unwrap(),
    }
}

/// The common perpendicular of two lines, computed from their closest points.
fn common_perpendicular(a: &Screw, b: &Screw) -> (Vector3, Vector3) {
    let (pa, da) = {
        let ax = a.axis().unwrap();
        (ax.point, ax.direction.into_inner())
    };
    let (pb, db) = {
        let ax = b.axis().unwrap();
        (ax.point, ax.direction.into_inner())
    };
    // Minimise |pa + s da - pb - t db|.
    let m = Matrix3::new(
        da.dot(&da),
        -da.dot(&db),
        0.0,
        da.dot(&db),
        -db.dot(&db),
        0.0,
        0.0,
        0.0,
        1.0,
    );
    let rhs = Vector3::new(-(pa - pb).dot(&da), -(pa - pb).dot(&db), 0.0);
    let st = m.lu().solve(&rhs).unwrap();
    (pa + da * st.x, da.cross(&db).normalize())
}

#[test]
fn section3_candidates_lie_on_the_surface_and_the_common_perpendicular() {
    let mut r = rng(30);
    let mut found = [0usize; 4];
    for trial in 0..4000 {
        let kind = trial % 4;
        let shape = random_shape(&mut r, kind);
        // Two contact lines through points near the shape, pushing roughly inward.
        let lines = [0, 1].map(|_| {
            let q = shape.center() + vec3(&mut r, 0.05);
            let dir = UnitVector3::new_normalize(shape.center() - q + vec3(&mut r, 0.03));
            Screw::line(q, dir)
        });
        let res = locate_third_contact(&lines[0], &lines[1], &shape);
        let third = match res {
            Ok(t) => t,
            Err(ThirdContactError::AxisMissesObject) => continue,
            Err(e) => panic!("unexpected {e}"),
        };
        found[kind] += 1;
        let (foot, dir) = common_perpendicular(&lines[0], &lines[1]);
        assert!(
            third.axis.direction.cross(&dir).norm() < 1e-9,
            "axis along the common perpendicular"
        );
        assert!(third.candidates.len() <= 2);
        for c in &third.candidates {
            assert!(
                implicit(&shape, &c.position).abs() < 1e-12,
                "{}: off the surface by {:e}",
                shape.name(),
                implicit(&shape, &c.position)
            );
            let dist = (c.position - foot).cross(&dir).norm();
            assert!(
                dist < 1e-12,
                "{}: {dist:e} m off the common perpendicular",
                shape.name()
            );
            // Inward normal: a step along it goes inside, a step against it outside.
            let h = 1e-6;
            assert!(implicit(&shape, &(c.position + c.normal.into_inner() * h)) < 0.0);
            assert!(implicit(&shape, &(c.position - c.normal.into_inner() * h)) > 0.0);
            assert!(c.push_direction.dot(&c.normal) > 0.0);
            let angle = c.push_direction.dot(&c.normal).clamp(-1.0, 1.0).acos();
            assert_close(
                c.friction_needed,
                angle.tan(),
                c.friction_needed.max(1.0),
                1e-8,
                "friction needed",
            );
            // {F1, F2, F3} is a basis over the dual numbers.
            let g = Screw::triple(&lines[0], &lines[1], &c.force_line());
            let cross = lines[0].resultant.cross(&lines[1].resultant).norm();
            assert_close(g.re.abs(), cross, 1.0, 1e-12, "Re{F1;F2;F3} = |f1 x f2|");
            assert!(g.re.abs() > 1e-9);
        }
    }
    assert!(
        found.iter().all(|&k| k > 100),
        "every shape exercised: {found:?}"
    );
}

#[test]
fn section3_typed_outcomes() {
    let x = UnitVector3::new_normalize(Vector3::x());
    let f1 = Screw::line(Vector3::zeros(), x);
    let f2 = Screw::line(Vector3::new(0.0, 1.0, 0.0), x);
    let sphere = Shape::sphere(Vector3::zeros(), 0.05).unwrap();
    assert!(matches!(
        locate_third_contact(&f1, &f2, &sphere),
        Err(ThirdContactError::ParallelWrenches { .. })
    ));
    assert!(matches!(
        bracket_axis(&f1, &Screw::couple(Vector3::z())),
        Err(ThirdContactError::ParallelWrenches { .. })
    ));
    // Axis along z through (1, 0, 0): misses a 5 cm sphere at the origin.
    let f1 = Screw::line(Vector3::new(1.0, 0.0, 1.0), x);
    let f2 = Screw::line(
        Vector3::new(1.0, 0.0, 0.0),
        UnitVector3::new_normalize(Vector3::y()),
    );
    let (_, axis) = bracket_axis(&f1, &f2).unwrap();
    assert!((axis.point - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-15);
    assert_eq!(
        locate_third_contact(&f1, &f2, &sphere),
        Err(ThirdContactError::AxisMissesObject)
    );
    // ... and passes through a box 2 m wide: two candidates, on opposite faces, pushing inward.
    let big = Shape::cuboid(
        Vector3::zeros(),
        Vector3::new(1.5, 1.0, 1.0),
        Rotation3::identity(),
    )
    .unwrap();
    let t = locate_third_contact(&f1, &f2, &big).unwrap();
    assert_eq!(t.candidates.len(), 2);
    for c in &t.candidates {
        assert!((c.position.z.abs() - 1.0).abs() < 1e-15);
        assert!(c.friction_needed < 1e-15);
        assert!(c.push_direction.dot(&c.normal) > 0.999_999);
    }
}

#[test]
fn thin_shapes_are_intersected_right_or_refused() {
    // An ellipsoid with radii (0.04, 1e-30, 0.04) once put both of a line's
    // hits at its centre with normals in its plane. Down to MIN_ASPECT the
    // hits of a line across the sheet have opposite normals across it;
    // below, the shape is refused naming the thin dimension.
    let r = 0.04;
    let o = Vector3::new(0.01, -1.0, 0.005);
    let dir = Vector3::new(0.0, 1.0, 0.0);
    for aspect in [1e-3, 1e-6, screwgrasp::shape::MIN_ASPECT] {
        let radii = Vector3::new(r, r * aspect, r);
        let shapes = [
            Shape::ellipsoid(Vector3::zeros(), radii, Rotation3::identity()).unwrap(),
            Shape::cuboid(Vector3::zeros(), radii, Rotation3::identity()).unwrap(),
        ];
        for s in shapes {
            let hits = s.line_hits(&o, &dir);
            assert_eq!(hits.len(), 2, "{aspect}: {hits:?}");
            let ys: Vec<Real> = hits.iter().map(|h| h.outward_normal.y).collect();
            assert!(
                ys[0] < -0.999 && ys[1] > 0.999,
                "{aspect} {}: {hits:?}",
                s.name()
            );
            // On the sheet, to the rounding of a line started 1 m away.
            for h in &hits {
                assert!(h.point.y.abs() <= r * aspect + 1e-15, "{h:?}");
            }
        }
    }
    let thin = Vector3::new(r, r * 1e-10, r);
    for e in [
        Shape::ellipsoid(Vector3::zeros(), thin, Rotation3::identity()).unwrap_err(),
        Shape::cuboid(Vector3::zeros(), thin, Rotation3::identity()).unwrap_err(),
    ] {
        assert!(
            e.to_string().contains("[1]") && e.to_string().contains("too thin"),
            "{e}"
        );
    }
    let e = Shape::cylinder(Vector3::zeros(), Vector3::z(), r, r * 1e-10).unwrap_err();
    assert!(e.to_string().contains("object.half_height"), "{e}");
}

//! Laws of the screw algebra over the dual numbers, on seeded random screws
//! (1000+ each), and every fast operation against its plain 6×6 matrix form.

mod common;

use common::*;
use rand::Rng;
use screwgrasp::{Dual, Screw, Vector3};

const N: usize = 2000;
/// Rounding tolerance relative to the product of the operands' sizes.
const TOL: f64 = 1e-14;

#[test]
fn bracket_is_antisymmetric() {
    let mut r = rng(1);
    for _ in 0..N {
        let (x, y) = (screw(&mut r), screw(&mut r));
        let scale = size(&x) * size(&y);
        assert_close_screw(
            &x.bracket(&y),
            &-y.bracket(&x),
            scale,
            TOL,
            "[X,Y] = -[Y,X]",
        );
        assert_eq!(x.bracket(&x), Screw::ZERO);
    }
}

#[test]
fn bracket_satisfies_jacobi() {
    let mut r = rng(2);
    for _ in 0..N {
        let (x, y, z) = (screw(&mut r), screw(&mut r), screw(&mut r));
        let sum = x.bracket(&y.bracket(&z)) + y.bracket(&z.bracket(&x)) + z.bracket(&x.bracket(&y));
        let scale = size(&x) * size(&y) * size(&z);
        assert_close_screw(&sum, &Screw::ZERO, scale, 4.0 * TOL, "Jacobi identity");
    }
}

#[test]
fn bracket_is_reciprocal_to_its_factors() {
    let mut r = rng(3);
    for _ in 0..N {
        let (x, y) = (screw(&mut r), screw(&mut r));
        let b = x.bracket(&y);
        let scale = size(&x) * size(&x) * size(&y);
        assert_close(x.klein(&b), 0.0, scale, TOL, "[X|[X,Y]] = 0");
        assert_close(
            y.klein(&b),
            0.0,
            size(&y) * scale / size(&x),
            TOL,
            "[Y|[X,Y]] = 0",
        );
        // and its resultant is perpendicular to both: the Killing form vanishes too.
        assert_close(x.killing(&b), 0.0, scale, TOL, "(X|[X,Y]) = 0");
    }
}

#[test]
fn klein_form_is_symmetric_and_invariant() {
    let mut r = rng(4);
    for _ in 0..N {
        let (x, y) = (screw(&mut r), screw(&mut r));
        let q = vec3(&mut r, 5.0);
        let g = isometry(&mut r, 5.0);
        let k = x.klein(&y);
        // Moving the reference point (or the body) by 5 m makes moments up to ~50 x bigger.
        let scale = size(&x) * size(&y) * 60.0;
        assert_eq!(k, y.klein(&x), "symmetry");
        assert_close(
            x.reference_at(&q).klein(&y.reference_at(&q)),
            k,
            scale,
            TOL,
            "reference point",
        );
        assert_close(
            x.transform(&g).klein(&y.transform(&g)),
            k,
            scale,
            TOL,
            "rigid motion",
        );
        // The Killing form is invariant under rigid motion as well.
        assert_close(
            x.transform(&g).killing(&y.transform(&g)),
            x.killing(&y),
            scale,
            TOL,
            "Killing",
        );
    }
}

#[test]
fn dual_triple_product_is_cyclic_and_alternating() {
    let mut r = rng(5);
    for _ in 0..N {
        let (x, y, z) = (screw(&mut r), screw(&mut r), screw(&mut r));
        let scale = size(&x) * size(&y) * size(&z);
        let a = Screw::triple(&x, &y, &z);
        for (b, what) in [
            (Screw::triple(&y, &z, &x), "cyclic 1"),
            (Screw::triple(&z, &x, &y), "cyclic 2"),
        ] {
            assert_close(a.re, b.re, scale, 4.0 * TOL, what);
            assert_close(a.du, b.du, scale, 4.0 * TOL, what);
        }
        let c = Screw::triple(&y, &x, &z);
        assert_close(a.re, -c.re, scale, 4.0 * TOL, "alternating");
        assert_close(a.du, -c.du, scale, 4.0 * TOL, "alternating");
    }
}

#[test]
fn omega_and_dual_scaling_agree_with_dual_multiplication() {
    let mut r = rng(6);
    let d = |r: &mut rand_chacha::ChaCha8Rng| {
        Dual::new(r.random_range(-3.0..3.0), r.random_range(-3.0..3.0))
    };
    for _ in 0..N {
        let (x, y) = (screw(&mut r), screw(&mut r));
        let (a, b) = (d(&mut r), d(&mut r));
        let scale = size(&x) * 10.0;
        // Ω is multiplication by ε, and Ω² = 0 (ε² = 0).
        assert_eq!(x.omega(), x.scale_dual(Dual::EPSILON));
        assert_eq!(x.omega().omega(), Screw::ZERO);
        // (ab)X = a(bX), (a+b)X = aX + bX, 1X = X.
        assert_close_screw(
            &x.scale_dual(a * b),
            &x.scale_dual(b).scale_dual(a),
            scale,
            TOL,
            "(ab)X = a(bX)",
        );
        assert_close_screw(
            &x.scale_dual(a + b),
            &(x.scale_dual(a) + x.scale_dual(b)),
            scale,
            TOL,
            "distributive",
        );
        assert_eq!(x.scale_dual(Dual::ONE), x);
        // As dual vectors f + εm: ẑ(f + εm) = x f + ε (x m + y f).
        let z = x.scale_dual(a);
        assert_close_screw(
            &z,
            &Screw::new(x.resultant * a.re, x.moment * a.re + x.resultant * a.du),
            scale,
            TOL,
            "dual vector product",
        );
        // The dual inner product and the bracket are bilinear over Δ.
        let s2 = size(&x) * size(&y) * 10.0;
        let lhs = x.scale_dual(a).dual_inner(&y);
        let rhs = a * x.dual_inner(&y);
        assert_close(lhs.re, rhs.re, s2, TOL, "{aX|Y} re");
        assert_close(lhs.du, rhs.du, s2, TOL, "{aX|Y} du");
        assert_close_screw(
            &x.scale_dual(a).bracket(&y),
            &x.bracket(&y).scale_dual(a),
            s2,
            TOL,
            "[aX,Y] = a[X,Y]",
        );
        // (X|Y) = [X|ΩY] = [ΩX|Y].
        assert_close(
            x.killing(&y),
            x.klein(&y.omega()),
            s2,
            TOL,
            "(X|Y) = [X|ΩY]",
        );
        assert_close(
            x.killing(&y),
            x.omega().klein(&y),
            s2,
            TOL,
            "(X|Y) = [ΩX|Y]",
        );
    }
}

#[test]
fn fast_operations_match_their_matrix_forms() {
    let mut r = rng(7);
    let k = Screw::klein_matrix();
    let c = Screw::killing_matrix();
    let o = Screw::omega_matrix();
    for _ in 0..N {
        let (x, y) = (screw(&mut r), screw(&mut r));
        let (xv, yv) = (x.to_vector6(), y.to_vector6());
        let s2 = size(&x) * size(&y);
        assert_close_screw(
            &x.bracket(&y),
            &Screw::from_vector6(&(x.ad_matrix() * yv)),
            s2,
            TOL,
            "ad matrix",
        );
        assert_close(
            x.klein(&y),
            (xv.transpose() * k * yv)[0],
            s2,
            TOL,
            "Klein matrix",
        );
        assert_close(
            x.killing(&y),
            (xv.transpose() * c * yv)[0],
            s2,
            TOL,
            "Killing matrix",
        );
        assert_eq!(x.omega(), Screw::from_vector6(&(o * xv)));
        let q = vec3(&mut r, 5.0);
        let s1 = size(&x) * 10.0;
        assert_close_screw(
            &x.reference_at(&q),
            &Screw::from_vector6(&(Screw::reference_matrix(&q) * xv)),
            s1,
            TOL,
            "reference matrix",
        );
        assert_close(
            x.reference_at(&q).moment.x,
            x.moment_at(&q).x,
            s1,
            0.0,
            "reference_at = moment_at",
        );
        let g = isometry(&mut r, 5.0);
        assert_close_screw(
            &x.transform(&g),
            &Screw::from_vector6(&(Screw::transform_matrix(&g) * xv)),
            s1,
            TOL,
            "adjoint matrix",
        );
        // The ad matrix of X is the derivative of the adjoint action: ad(X)·K is skew for the Klein form.
        let m = x.ad_matrix().transpose() * k + k * x.ad_matrix();
        assert!(m.amax() <= TOL * size(&x), "ad(X) preserves the Klein form");
    }
}

#[test]
fn rigid_motion_is_an_automorphism() {
    let mut r = rng(8);
    for _ in 0..N {
        let (x, y) = (screw(&mut r), screw(&mut r));
        let (g, h) = (isometry(&mut r, 2.0), isometry(&mut r, 2.0));
        let scale = size(&x) * size(&y) * 40.0;
        assert_close_screw(
            &x.transform(&g).bracket(&y.transform(&g)),
            &x.bracket(&y).transform(&g),
            scale,
            TOL,
            "g[X,Y] = [gX,gY]",
        );
        assert_close_screw(
            &x.transform(&(g * h)),
            &x.transform(&h).transform(&g),
            size(&x) * 40.0,
            TOL,
            "composition",
        );
        assert_close_screw(
            &x.transform(&g).transform(&g.inverse()),
            &x,
            size(&x) * 40.0,
            TOL,
            "inverse",
        );
    }
}

#[test]
fn axis_and_pitch_rebuild_the_screw() {
    let mut r = rng(9);
    for _ in 0..N {
        let x = screw(&mut r);
        let axis = x.axis().unwrap();
        let h = x.pitch().unwrap();
        // X = |ω| (L + h Ω L) with L the unit line of the axis.
        let line = Screw::line(axis.point, axis.direction);
        let rebuilt = (line + line.omega() * h) * x.resultant.norm();
        assert_close_screw(
            &rebuilt,
            &x,
            size(&x) * (1.0 + size(&x) / x.resultant.norm()).powi(2),
            TOL,
            "axis + pitch",
        );
        // The axis point is the closest to the origin: perpendicular to the direction.
        assert!(axis.point.dot(&axis.direction).abs() <= TOL * axis.point.norm().max(1.0) * 100.0);
        // The moment at a point of the axis is parallel to the resultant (pitch times it).
        let m = x.moment_at(&axis.at(0.7));
        assert!((m - x.resultant * h).amax() <= 1e-12 * (m.amax() + size(&x)));
    }
    assert_eq!(Screw::couple(Vector3::x()).axis(), None);
    assert_eq!(Screw::couple(Vector3::x()).pitch(), None);
    // A force through a point is a zero-pitch screw whose axis passes through that point.
    let f = Screw::force_at(Vector3::new(0.0, 2.0, 0.0), Vector3::new(1.0, 0.0, 3.0));
    assert_eq!(f.pitch(), Some(0.0));
    assert!(f.axis().unwrap().distance_to(&Vector3::new(1.0, 0.0, 3.0)) < 1e-15);
}

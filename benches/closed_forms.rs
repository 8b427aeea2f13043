//! The paper's closed forms: the bracket (eq. 8), the §4 expansion (eq. 9),
//! and the §5 basis plus decomposition, on seeded generic configurations.

use criterion::{Criterion, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use screwgrasp::closed_form::{FrictionBasis, analytic_allocation, expand_wrench};
use screwgrasp::{Contact, Screw, UnitVector3, Vector3, Wrench};
use std::hint::black_box;

fn v(r: &mut ChaCha8Rng, s: f64) -> Vector3 {
    Vector3::new(
        r.random_range(-s..s),
        r.random_range(-s..s),
        r.random_range(-s..s),
    )
}

/// 64 generic three-contact configurations (positions, normals), cycled through.
fn configs() -> Vec<([Vector3; 3], [UnitVector3; 3])> {
    let mut r = ChaCha8Rng::seed_from_u64(7);
    let mut out = Vec::new();
    while out.len() < 64 {
        let p = [v(&mut r, 0.1), v(&mut r, 0.1), v(&mut r, 0.1)];
        let n = [0, 1, 2].map(|_| UnitVector3::new_normalize(v(&mut r, 1.0)));
        if FrictionBasis::new(p, n).is_ok_and(|b| b.conditioning > 1e-3) {
            out.push((p, n));
        }
    }
    out
}

fn bench(c: &mut Criterion) {
    let cfg = configs();
    let w = Screw::new(
        Vector3::new(0.3, -0.2, -9.81),
        Vector3::new(0.01, 0.02, 0.0),
    );
    let load = Wrench::from(w);
    let lines: Vec<[Screw; 3]> = cfg
        .iter()
        .map(|(p, n)| [0, 1, 2].map(|i| Screw::line(p[i], n[i])))
        .collect();
    let mut g = c.benchmark_group("closed_forms");

    let mut i = 0;
    g.bench_function("bracket", |b| {
        b.iter(|| {
            i = (i + 1) % lines.len();
            black_box(black_box(&lines[i][0]).bracket(black_box(&lines[i][1])))
        })
    });
    g.bench_function("section4_expand", |b| {
        b.iter(|| {
            i = (i + 1) % lines.len();
            black_box(expand_wrench(black_box(&w), black_box(&lines[i])))
        })
    });
    g.bench_function("section5_basis_and_decompose", |b| {
        b.iter(|| {
            i = (i + 1) % cfg.len();
            let (p, n) = black_box(cfg[i]);
            let basis = FrictionBasis::new(p, n).ok();
            black_box(basis.map(|basis| basis.friction_forces(black_box(&w))))
        })
    });
    let contacts: Vec<[Contact; 3]> = cfg
        .iter()
        .filter_map(|(p, n)| {
            let c = [0, 1, 2].map(|i| Contact::point(p[i], n[i].into_inner(), 0.5));
            match c {
                [Ok(a), Ok(b), Ok(c)] => Some([a, b, c]),
                _ => None,
            }
        })
        .collect();
    g.bench_function("analytic_allocation", |b| {
        b.iter(|| {
            i = (i + 1) % contacts.len();
            black_box(analytic_allocation(
                black_box(&contacts[i]),
                black_box(&load),
                0.0,
            ))
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

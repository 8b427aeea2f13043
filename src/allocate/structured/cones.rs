//! The cone algebra of the interior-point method, one chunk at a time:
//! Nesterov–Todd scaling, the Jordan product and its inverse, the step to
//! the boundary, the identity.
//!
//! The method keeps every row vector in chunks of [`LANES`] entries, each
//! chunk holding one cone: a second-order cone `{(t, u) : t ≥ ‖u‖}` of
//! dimension 2 to 4 (every contact cone), or up to four nonnegative rows
//! (a longer run takes several chunks). Unused lanes stay zero. So every
//! kernel here, and every column operation of the method, works on a
//! fixed-size `[f64; 4]` the compiler unrolls and vectorises, instead of
//! slices whose lengths (1 to 4) are known only at run time: measured on
//! the allocator benches, that halved the time per iteration (Vandenberghe,
//! *The CVXOPT linear and quadratic cone program solvers*, 2010, §4 for
//! the scaling, §7 for the steps).

// Numeric kernels over a few indices at once read best as index loops.
#![allow(clippy::needless_range_loop)]

use crate::math::Real;

/// Entries per chunk: the largest contact cone (the soft-finger cone).
pub(crate) const LANES: usize = 4;

/// One chunk of a row vector.
pub(crate) type Lane = [Real; LANES];

/// The zero chunk.
pub(crate) const ZERO: Lane = [0.0; LANES];

/// `aᵀ b` over a chunk.
#[inline(always)]
pub(crate) fn dot4(a: &Lane, b: &Lane) -> Real {
    (a[0] * b[0] + a[1] * b[1]) + (a[2] * b[2] + a[3] * b[3])
}

/// `y += α x` over a chunk.
#[inline(always)]
pub(crate) fn axpy4(alpha: Real, x: &Lane, y: &mut Lane) {
    for k in 0..LANES {
        y[k] += alpha * x[k];
    }
}

/// `u₀² − ‖u₁‖²` of a second-order chunk, without cancellation near the
/// boundary.
#[inline(always)]
fn soc_det(u: &Lane) -> Real {
    let r = (u[1] * u[1] + u[2] * u[2] + u[3] * u[3]).sqrt();
    (u[0] - r) * (u[0] + r)
}

/// A symmetric map `y ↦ d ⊙ y + (aᵀ y) a` on one chunk: the form of the
/// Nesterov–Todd scaling `W` and of its inverse on both kinds of cone.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Rank1 {
    pub d: Lane,
    pub a: Lane,
}

impl Rank1 {
    /// The identity (on every lane, unused ones included: they hold zeros).
    pub(crate) const IDENTITY: Rank1 = Rank1 {
        d: [1.0; LANES],
        a: ZERO,
    };

    /// The map applied to `y`.
    #[inline(always)]
    pub(crate) fn apply(&self, y: &Lane) -> Lane {
        let c = dot4(&self.a, y);
        let mut out = ZERO;
        for k in 0..LANES {
            out[k] = self.d[k] * y[k] + c * self.a[k];
        }
        out
    }
}

/// What the steps need of `λ`, computed once per iteration: per
/// second-order cone its `λ₀² − ‖λ₁‖²`, `1 / (λ₀² − ‖λ₁‖²)` and `1 / λ₀`;
/// per nonnegative lane `1 / λ_k`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Prepared {
    pub det: Real,
    pub inv: Lane,
}

/// One cone in one chunk.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Chunk {
    /// A second-order cone over lanes `0..lanes` (else nonnegative lanes).
    pub soc: bool,
    /// Its rows (1 to [`LANES`]).
    pub lanes: usize,
}

impl Chunk {
    /// Its degree: 1 for a second-order cone, its lanes for the orthant.
    pub(crate) fn degree(&self) -> usize {
        if self.soc { 1 } else { self.lanes }
    }

    /// The Nesterov–Todd scaling of an interior pair `(s, z)`: `W` and
    /// `W⁻¹` with `W z = W⁻¹ s`. Per second-order cone `W = β (2 v vᵀ −
    /// J)`, `W⁻¹ = (2 J v vᵀ J − J) / β` with `vᵀ J v = 1`; per
    /// nonnegative lane `W = sqrt(s / z)`. `None` when the pair is not
    /// strictly interior.
    #[inline]
    pub(crate) fn scaling(&self, s: &Lane, z: &Lane) -> Option<(Rank1, Rank1)> {
        let (mut w, mut wi) = (Rank1::default(), Rank1::default());
        if self.soc {
            let (sj, zj) = (soc_det(s), soc_det(z));
            if !(sj > 0.0 && zj > 0.0 && s[0] > 0.0 && z[0] > 0.0) {
                return None;
            }
            let (sn, zn) = (sj.sqrt(), zj.sqrt());
            // Reciprocals once: divisions are the slow part of this kernel.
            let (isn, izn) = (1.0 / sn, 1.0 / zn);
            let gamma = ((1.0 + dot4(s, z) * isn * izn) * 0.5).sqrt();
            let ig = 0.5 / gamma;
            // The scaling point w̄ = (s̄ + J z̄) / (2γ), w̄ᵀ J w̄ = 1, and
            // v = (w̄ + e) / sqrt(2 (w̄₀ + 1)).
            let w0 = (s[0] * isn + z[0] * izn) * ig;
            let iscale = 1.0 / (2.0 * (w0 + 1.0)).sqrt();
            let mut v = ZERO;
            v[0] = (w0 + 1.0) * iscale;
            for k in 1..self.lanes {
                v[k] = (s[k] * isn - z[k] * izn) * (ig * iscale);
            }
            let beta = (sn * izn).sqrt();
            let ibeta = 1.0 / beta;
            let (rb, rbi) = ((2.0 * beta).sqrt(), (2.0 * ibeta).sqrt());
            for k in 0..self.lanes {
                let sign = if k == 0 { -1.0 } else { 1.0 };
                w.d[k] = sign * beta;
                wi.d[k] = sign * ibeta;
                w.a[k] = rb * v[k];
                wi.a[k] = -sign * rbi * v[k];
            }
        } else {
            for k in 0..self.lanes {
                if !(s[k] > 0.0 && z[k] > 0.0) {
                    return None;
                }
                let v = (s[k] / z[k]).sqrt();
                w.d[k] = v;
                wi.d[k] = 1.0 / v;
            }
        }
        Some((w, wi))
    }

    /// The Jordan product `u ∘ w`: `(uᵀw, u₀ w₁ + w₀ u₁)` on a
    /// second-order cone, entrywise on the orthant.
    #[inline(always)]
    pub(crate) fn jordan(&self, u: &Lane, w: &Lane) -> Lane {
        let mut out = ZERO;
        if self.soc {
            out[0] = dot4(u, w);
            for k in 1..LANES {
                out[k] = u[0] * w[k] + w[0] * u[k];
            }
        } else {
            for k in 0..LANES {
                out[k] = u[k] * w[k];
            }
        }
        out
    }

    /// [`Prepared`] for `λ`; `None` when `λ` is not interior.
    #[inline]
    pub(crate) fn prepare(&self, lambda: &Lane) -> Option<Prepared> {
        let mut p = Prepared::default();
        if self.soc {
            p.det = soc_det(lambda);
            if !(p.det > 0.0 && lambda[0] > 0.0) {
                return None;
            }
            p.inv[0] = 1.0 / p.det;
            p.inv[1] = 1.0 / lambda[0];
        } else {
            for k in 0..self.lanes {
                if !(lambda[k] > 0.0) {
                    return None;
                }
                p.inv[k] = 1.0 / lambda[k];
            }
        }
        Some(p)
    }

    /// `λ ⧵ d`, the `y` with `λ ∘ y = d`, with `λ` prepared.
    #[inline(always)]
    pub(crate) fn divide(&self, lambda: &Lane, prep: &Prepared, d: &Lane) -> Lane {
        let mut out = ZERO;
        if self.soc {
            let y0 = (lambda[0] * d[0] - (lambda[1] * d[1] + lambda[2] * d[2] + lambda[3] * d[3]))
                * prep.inv[0];
            out[0] = y0;
            for k in 1..LANES {
                out[k] = (d[k] - y0 * lambda[k]) * prep.inv[1];
            }
        } else {
            for k in 0..LANES {
                out[k] = d[k] * prep.inv[k];
            }
        }
        out
    }

    /// `1 / α` for the largest `α` (up to infinity, then 0) with `λ + α d`
    /// in the cone, from a prepared `λ`: the inverse, so that a step over
    /// many cones costs one division, not one per cone.
    ///
    /// On a second-order cone `det(λ + α d) = c + b α + a α²` with `c =
    /// det λ > 0`; `t = 1/α` solves `c t² + b t + a = 0`, and the largest
    /// root `t = (−b + √(b² − 4ac)) / 2c` is the first boundary crossing.
    /// It loses digits only when it is small, where the step is not
    /// limited anyway.
    #[inline]
    pub(crate) fn inverse_step(&self, lambda: &Lane, prep: &Prepared, d: &Lane) -> Real {
        if self.soc {
            let a = d[0] * d[0] - (d[1] * d[1] + d[2] * d[2] + d[3] * d[3]);
            let b =
                2.0 * (lambda[0] * d[0] - (lambda[1] * d[1] + lambda[2] * d[2] + lambda[3] * d[3]));
            let disc = b * b - 4.0 * a * prep.det;
            // No real root: det stays positive (a > 0); the line must also
            // not leave through λ₀ + α d₀ = 0 (a guard: only with a root).
            let root = if disc >= 0.0 {
                0.5 * (disc.sqrt() - b) * prep.inv[0]
            } else {
                0.0
            };
            root.max(-d[0] * prep.inv[1]).max(0.0)
        } else {
            let mut most: Real = 0.0;
            for k in 0..self.lanes {
                most = most.max(-d[k] * prep.inv[k]);
            }
            most
        }
    }

    /// `u += t e`, with `e` the cone's identity.
    #[inline(always)]
    pub(crate) fn add_identity(&self, u: &mut Lane, t: Real) {
        if self.soc {
            u[0] += t;
        } else {
            for x in &mut u[..self.lanes] {
                *x += t;
            }
        }
    }

    /// The cone's smallest "eigenvalue" of `u`: `u₀ − ‖u₁‖`, or the
    /// smallest entry.
    #[inline]
    pub(crate) fn least(&self, u: &Lane) -> Real {
        if self.soc {
            u[0] - (u[1] * u[1] + u[2] * u[2] + u[3] * u[3]).sqrt()
        } else {
            u[..self.lanes]
                .iter()
                .copied()
                .fold(Real::INFINITY, Real::min)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lane(v: &[Real]) -> Lane {
        let mut l = ZERO;
        l[..v.len()].copy_from_slice(v);
        l
    }

    /// The NT scaling's defining identity `W z = W⁻¹ s`, `W W⁻¹ = I`, and
    /// the Jordan division undoing the product, on second-order cones of
    /// dimension 3 and 4 and on the orthant, unused lanes staying zero.
    #[test]
    fn nesterov_todd_scaling_maps_z_and_s_to_the_same_point() {
        for (soc, s, z) in [
            (
                true,
                lane(&[2.0, 0.3, -0.7, 1.1]),
                lane(&[1.5, -0.2, 0.9, 0.1]),
            ),
            (true, lane(&[2.0, 0.3, -0.7]), lane(&[1.5, -0.2, 0.9])),
            (false, lane(&[0.4, 2.0]), lane(&[3.0, 0.1])),
        ] {
            let lanes = s.iter().rposition(|v| *v != 0.0).map_or(1, |p| p + 1);
            let chunk = Chunk { soc, lanes };
            let (w, wi) = chunk.scaling(&s, &z).unwrap();
            let (wz, winv_s) = (w.apply(&z), wi.apply(&s));
            for k in 0..LANES {
                assert!((wz[k] - winv_s[k]).abs() < 1e-14, "{wz:?} {winv_s:?}");
            }
            let y = lane(&[0.1, 0.2, 0.3, 0.4][..lanes]);
            let back = w.apply(&wi.apply(&y));
            for k in 0..LANES {
                assert!((back[k] - y[k]).abs() < 1e-14);
            }
            let l = chunk.jordan(&wz, &y);
            let prep = chunk.prepare(&wz).unwrap();
            let y2 = chunk.divide(&wz, &prep, &l);
            for k in 0..LANES {
                assert!((y2[k] - y[k]).abs() < 1e-13);
            }
            assert!(
                wz[lanes..].iter().all(|v| *v == 0.0),
                "unused lanes stay zero"
            );
        }
    }

    /// The step to the boundary: on it, not beyond, on both kinds of cone
    /// and whichever way the direction points.
    #[test]
    fn the_step_lands_on_the_cone_boundary() {
        let chunk = Chunk {
            soc: true,
            lanes: 3,
        };
        let u = lane(&[1.0, 0.2, 0.1]);
        let prep = chunk.prepare(&u).unwrap();
        for d in [
            [-0.3, 1.0, 0.5],
            [-2.0, 0.1, 0.0],
            [0.5, 3.0, -1.0],
            [-1.0, -0.2, -0.1],
        ] {
            let d = lane(&d);
            let alpha = 1.0 / chunk.inverse_step(&u, &prep, &d);
            let mut on = u;
            axpy4(alpha, &d, &mut on);
            assert!(alpha.is_finite() && alpha > 0.0);
            assert!(
                soc_det(&on).abs() < 1e-12 && on[0] >= -1e-15,
                "{d:?}: {on:?}"
            );
        }
        assert_eq!(
            chunk.inverse_step(&u, &prep, &lane(&[1.0])),
            0.0,
            "never leaves"
        );
        let orthant = Chunk {
            soc: false,
            lanes: 2,
        };
        let v = lane(&[1.0, 2.0]);
        let prep = orthant.prepare(&v).unwrap();
        assert_eq!(orthant.inverse_step(&v, &prep, &lane(&[-2.0, 1.0])), 2.0);
    }
}

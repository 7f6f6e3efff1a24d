//! Smoothing kernels in 2D with support `2h` (SPEC §2): Monaghan's cubic B-spline and
//! Wendland C2.
//!
//! Cubic spline: `W = 10/(7 pi h²) (1 - 3/2 q² + 3/4 q³)` for `q < 1`,
//! `10/(7 pi h²) (2 - q)³/4` for `1 <= q < 2`.
//! Wendland C2: `W = 7/(4 pi h²) (1 - q/2)⁴ (2q + 1)` for `q < 2`; `q = r/h`.

use crate::lanes::Real;
use ecap_scene::Kernel;

/// A kernel of fixed smoothing length, evaluated as `W(r)` and `W'(r)/r`.
#[derive(Clone, Copy, Debug)]
pub struct SmoothingKernel {
    kind: Kernel,
    h: f64,
    inv_h: f64,
    norm: f64,
}

impl SmoothingKernel {
    /// The kernel `kind` with smoothing length `h` (mm).
    pub fn new(kind: Kernel, h: f64) -> Self {
        let pi = std::f64::consts::PI;
        let norm = match kind {
            Kernel::CubicSpline => 10.0 / (7.0 * pi * h * h),
            Kernel::WendlandC2 => 7.0 / (4.0 * pi * h * h),
        };
        SmoothingKernel { kind, h, inv_h: 1.0 / h, norm }
    }

    /// Smoothing length h, mm.
    pub fn h(&self) -> f64 {
        self.h
    }

    /// Support radius 2h, mm.
    pub fn support(&self) -> f64 {
        2.0 * self.h
    }

    /// `(W(r), W'(r)/r)`; `W'(r)/r` times `x_a - x_b` is `grad_a W_ab`. Zero beyond 2h.
    #[inline(always)]
    pub fn eval(&self, r: f64) -> (f64, f64) {
        let q = r * self.inv_h;
        if q >= 2.0 {
            return (0.0, 0.0);
        }
        let n = self.norm;
        // dW/dr = (norm/h) dw/dq, divided by r = q h: (norm/h²) (dw/dq)/q.
        let g = n * self.inv_h * self.inv_h;
        match self.kind {
            Kernel::CubicSpline => {
                if q < 1.0 {
                    (n * (1.0 - 1.5 * q * q + 0.75 * q * q * q), g * (-3.0 + 2.25 * q))
                } else {
                    let t = 2.0 - q;
                    // dw/dq = -3/4 (2-q)²; divide by q (q >= 1 here).
                    (n * 0.25 * t * t * t, -g * 0.75 * t * t / q)
                }
            }
            Kernel::WendlandC2 => {
                let t = 1.0 - 0.5 * q;
                let t3 = t * t * t;
                // dw/dq = -5 q (1 - q/2)³, so (dw/dq)/q = -5 (1 - q/2)³.
                (n * t3 * t * (2.0 * q + 1.0), -5.0 * g * t3)
            }
        }
    }

    /// Whether this is the Wendland C2 kernel (for [`SmoothingKernel::eval_in_support`]).
    pub fn is_wendland(&self) -> bool {
        self.kind == Kernel::WendlandC2
    }

    /// `(W(r), W'(r)/r)` for `r < 2h`, the kernel kind fixed at compile time (`WENDLAND`
    /// must match [`SmoothingKernel::is_wendland`]), for one pair or four ([`Real`]); the
    /// hot-loop form of [`SmoothingKernel::eval`], with its operations in its order.
    #[inline(always)]
    pub(crate) fn eval_in_support<const WENDLAND: bool, T: Real>(&self, r: T) -> (T, T) {
        let q = r * self.inv_h;
        let n = self.norm;
        let g = n * self.inv_h * self.inv_h;
        if WENDLAND {
            let t = T::splat(1.0) - q * 0.5;
            let t3 = t * t * t;
            (t3 * n * t * (q * 2.0 + 1.0), t3 * (-5.0 * g))
        } else {
            let w = q.if_less(
                1.0,
                || (T::splat(1.0) - q * 1.5 * q + q * 0.75 * q * q) * n,
                || {
                    let t = T::splat(2.0) - q;
                    t * (n * 0.25) * t * t
                },
            );
            let dw = q.if_less(
                1.0,
                || (q * 2.25 + -3.0) * g,
                || {
                    let t = T::splat(2.0) - q;
                    t * (-g * 0.75) * t / q
                },
            );
            (w, dw)
        }
    }

    /// `W(r)` alone.
    pub fn value(&self, r: f64) -> f64 {
        self.eval(r).0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The kernel of four distances `r` in lanes, bitwise [`SmoothingKernel::eval`] of each.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn lanes_match(k: &SmoothingKernel, r: [f64; 4]) {
        use crate::lanes::F4;
        let lanes = F4::from_lanes(|l| r[l]);
        let (w4, g4) = if k.is_wendland() {
            k.eval_in_support::<true, F4>(lanes)
        } else {
            k.eval_in_support::<false, F4>(lanes)
        };
        for (l, &r) in r.iter().enumerate() {
            let one = k.eval(r);
            assert_eq!((w4.lane(l).to_bits(), g4.lane(l).to_bits()), (one.0.to_bits(), one.1.to_bits()));
        }
    }

    /// The kernel integrates to one over the plane and its gradient matches a finite difference.
    #[test]
    fn normalised_and_consistent() {
        for kind in [Kernel::CubicSpline, Kernel::WendlandC2] {
            let k = SmoothingKernel::new(kind, 0.7);
            let n = 4000;
            let dr = k.support() / n as f64;
            let mut integral = 0.0;
            for i in 0..n {
                let r = (i as f64 + 0.5) * dr;
                integral += 2.0 * std::f64::consts::PI * r * k.value(r) * dr;
                let eps = 1e-6;
                let fd = (k.value(r + eps) - k.value(r - eps)) / (2.0 * eps);
                let (_, g) = k.eval(r);
                assert!((fd - g * r).abs() < 1e-5 * k.value(0.0) / k.h(), "{kind:?} r={r}");
                let fast = if k.is_wendland() {
                    k.eval_in_support::<true, f64>(r)
                } else {
                    k.eval_in_support::<false, f64>(r)
                };
                assert_eq!(fast, k.eval(r));
                #[cfg(target_arch = "x86_64")]
                // SAFETY: the processor has AVX2 (asserted).
                unsafe {
                    assert!(crate::lanes::avx2());
                    lanes_match(&k, [r, r * 0.5, r * 0.9, r]);
                }
            }
            assert!((integral - 1.0).abs() < 1e-6, "{kind:?}: {integral}");
            assert_eq!(k.eval(k.support()), (0.0, 0.0));
        }
    }
}

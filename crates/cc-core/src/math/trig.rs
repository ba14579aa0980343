//! `sin` and `cos` of a batch of joint angles at once, branch-free, for forward kinematics.
//!
//! Forward kinematics needs `(sin q_i, cos q_i)` of every joint of an arm, four times per
//! simulation step; one libm `sincos` per joint is a call with data-dependent branches, and
//! costs ≈ 5 % of a run. Here the whole batch goes through one straight-line loop that the
//! compiler pipelines (and vectorises where it can): Cody–Waite reduction by `π/2` with the
//! three-part constant of fdlibm's `__ieee754_rem_pio2` (medium range), then fdlibm's
//! `__kernel_sin` / `__kernel_cos` polynomials on `[−π/4, π/4]`, then the quadrant by bit
//! operations. Angles beyond [`REDUCED_LIMIT`] (and non-finite ones) go to `f64::sin_cos`.
//!
//! Accuracy against `f64::sin_cos` (the tests below): within 1 ulp of 1 absolutely and 2 ulps
//! relatively, tiny angles and angles next to multiples of `π/2` included.

/// |x| up to which the three-part reduction is used (`n = round(2x/π)` stays below 2²⁰, so
/// `n · PIO2_1` and `n · PIO2_2` are exact, as in fdlibm's medium range).
pub(crate) const REDUCED_LIMIT: f64 = 1.0e5;

/// `2/π`.
const INV_PIO2: f64 = std::f64::consts::FRAC_2_PI;
/// `π/2 = PIO2_1 + PIO2_2 + PIO2_3` (fdlibm's `pio2_1`, `pio2_2`, `pio2_2t`); the first two
/// have 33 significant bits.
const PIO2_1: f64 = f64::from_bits(0x3FF9_21FB_5440_0000);
const PIO2_2: f64 = f64::from_bits(0x3DD0_B461_1A60_0000);
const PIO2_3: f64 = f64::from_bits(0x3BA3_198A_2E03_7073);
/// `1.5 · 2⁵²`: adding and subtracting it rounds to the nearest integer (ties to even), and
/// the low bits of the sum are that integer.
const ROUNDER: f64 = 6_755_399_441_055_744.0;

/// fdlibm `__kernel_sin`: `sin r ≈ r + r³(S1 + r²S2 + …)` on `[−π/4, π/4]`.
const S1: f64 = f64::from_bits(0xBFC5_5555_5555_5549);
const S2: f64 = f64::from_bits(0x3F81_1111_1110_F8A6);
const S3: f64 = f64::from_bits(0xBF2A_01A0_19C1_61D5);
const S4: f64 = f64::from_bits(0x3EC7_1DE3_57B1_FE7D);
const S5: f64 = f64::from_bits(0xBE5A_E5E6_8A2B_9CEB);
const S6: f64 = f64::from_bits(0x3DE5_D93A_5ACF_D57C);
/// fdlibm `__kernel_cos`: `cos r ≈ 1 − r²/2 + r⁴(C1 + r²C2 + …)`.
const C1: f64 = f64::from_bits(0x3FA5_5555_5555_554C);
const C2: f64 = f64::from_bits(0xBF56_C16C_16C1_5177);
const C3: f64 = f64::from_bits(0x3EFA_01A0_19CB_1590);
const C4: f64 = f64::from_bits(0xBE92_7E4F_809C_52AD);
const C5: f64 = f64::from_bits(0x3E21_EE9E_BDB4_B1C4);
const C6: f64 = f64::from_bits(0xBDA8_FAE9_BE88_38D4);

/// `(sin x, cos x)` for `|x| ≤ REDUCED_LIMIT`, without branches.
#[inline(always)]
fn sin_cos_reduced(x: f64) -> (f64, f64) {
    let shifted = x * INV_PIO2 + ROUNDER;
    let n = shifted - ROUNDER;
    let quadrant = shifted.to_bits();
    let r = ((x - n * PIO2_1) - n * PIO2_2) - n * PIO2_3;
    let z = r * r;
    let sin = r + r * z * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))));
    // 1 − z/2 + z²C(z), with the rounding error of 1 − z/2 carried (fdlibm's form for |r| > 0.3,
    // exact enough everywhere).
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let cos = w + (((1.0 - w) - hz) + z * z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6))))));
    // Quadrant q = n mod 4: q odd swaps sin and cos; sin changes sign for q ∈ {2, 3}, cos for
    // q ∈ {1, 2}.
    let odd = (quadrant & 1).wrapping_neg();
    let (s_bits, c_bits) = (sin.to_bits(), cos.to_bits());
    let s = (s_bits & !odd) | (c_bits & odd);
    let c = (c_bits & !odd) | (s_bits & odd);
    let sign_s = (quadrant & 2) << 62;
    let sign_c = (quadrant.wrapping_add(1) & 2) << 62;
    (f64::from_bits(s ^ sign_s), f64::from_bits(c ^ sign_c))
}

/// `(sin x_i, cos x_i)` into `out[i]` for every `x_i` of `x` (`out.len() == x.len()`).
pub(crate) fn sin_cos_batch(x: &[f64], out: &mut [(f64, f64)]) {
    let mut in_range = true;
    for (o, &xi) in out.iter_mut().zip(x) {
        *o = sin_cos_reduced(xi);
        in_range &= xi.abs() <= REDUCED_LIMIT;
    }
    if !in_range {
        for (o, &xi) in out.iter_mut().zip(x) {
            if !(xi.abs() <= REDUCED_LIMIT) {
                *o = xi.sin_cos();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Agreement with `f64::sin_cos`: absolute error within 1 ulp of 1, relative error within
    /// 2 ulps.
    fn check(x: f64) {
        let mut out = [(0.0, 0.0)];
        sin_cos_batch(&[x], &mut out);
        let (s, c) = out[0];
        let (s0, c0) = x.sin_cos();
        for (what, got, want) in [("sin", s, s0), ("cos", c, c0)] {
            let err = (got - want).abs();
            assert!(err <= 1.0 * f64::EPSILON, "{what}({x:e}) = {got:e}, libm {want:e}: error {err:e}");
            if want != 0.0 {
                assert!(err <= 2.0 * f64::EPSILON * want.abs(), "{what}({x:e}) relative error {:e}", err / want.abs());
            }
        }
    }

    #[test]
    fn matches_libm_over_the_reduced_range() {
        // A dense sweep of joint-angle magnitudes, then a coarse one up to the limit.
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut uniform = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..200_000 {
            check((uniform() - 0.5) * 4.0 * std::f64::consts::PI);
        }
        for _ in 0..100_000 {
            check((uniform() - 0.5) * 2.0 * REDUCED_LIMIT);
        }
    }

    #[test]
    fn near_multiples_of_half_pi_and_at_special_values() {
        for k in -4000i32..=4000 {
            let x = f64::from(k) * std::f64::consts::FRAC_PI_2;
            for d in [0.0, 1e-12, -1e-12, 1e-7, -1e-7] {
                check(x + d);
                check(f64::from_bits((x + d).to_bits() + 1));
            }
        }
        for x in [0.0, -0.0, 1e-300, -1e-300, 5e-324, 1e-8, std::f64::consts::FRAC_PI_4, REDUCED_LIMIT, -REDUCED_LIMIT]
        {
            check(x);
        }
        // Tiny angles: sin x = x exactly, cos x = 1.
        let mut out = [(0.0, 0.0); 3];
        sin_cos_batch(&[1e-20, -3e-17, 0.0], &mut out);
        assert_eq!(out[0], (1e-20, 1.0));
        assert_eq!(out[1], (-3e-17, 1.0));
        assert_eq!(out[2].1, 1.0);
        assert_eq!(out[2].0.to_bits(), 0.0f64.to_bits());
    }

    /// Beyond the reduced range and for non-finite angles the batch falls back to libm (a NaN
    /// stays a NaN: it is not hidden), and the in-range angles of the same batch are unchanged.
    #[test]
    fn out_of_range_and_non_finite_angles_fall_back_to_libm() {
        let x = [0.3, 1.0e6, -7.5e12, f64::NAN, f64::INFINITY, -2.0];
        let mut out = [(0.0, 0.0); 6];
        sin_cos_batch(&x, &mut out);
        for (i, (&xi, &(s, c))) in x.iter().zip(&out).enumerate() {
            let (s0, c0) = xi.sin_cos();
            if xi.is_finite() && xi.abs() > REDUCED_LIMIT {
                assert_eq!((s.to_bits(), c.to_bits()), (s0.to_bits(), c0.to_bits()), "angle {i}");
            } else if xi.is_finite() {
                assert!((s - s0).abs() <= 1.5 * f64::EPSILON && (c - c0).abs() <= 1.5 * f64::EPSILON, "angle {i}");
            } else {
                assert!(s.is_nan() && c.is_nan(), "angle {i}: {s}, {c}");
            }
        }
    }
}

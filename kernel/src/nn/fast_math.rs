//! A branch-free single-precision `tanh` the compiler vectorises (the platform `tanhf`
//! is a scalar call and was a tenth of a training step).
//!
//! For `|x| < 0.1` the odd Taylor series to `x⁹` (truncation below `1e-13`); otherwise
//! `tanh|x| = (1 − e)/(1 + e)` with `e = exp(−2|x|)`, where `exp` is evaluated as
//! `2^j · p(r)`: `j = round(y / ln 2)`, `r = y − j ln 2` (`ln 2` split in two parts so `r`
//! is exact), and `p` the degree-7 Taylor polynomial of `eʳ` on `|r| ≤ ln 2 / 2`
//! (truncation `< 6e-9`). `|x|` is clamped at 9, where `tanh` rounds to 1 in `f32`.
//! Measured maximum error against `f64` `tanh`: see the test (`< 4e-7` relative).

/// `tanh x` in `f32`, vectorisable.
#[inline(always)]
pub fn tanh_f32(x: f32) -> f32 {
    let a = x.abs().min(9.0);
    // Series branch.
    let a2 = a * a;
    let series = a
        * (1.0
            + a2 * (-1.0 / 3.0 + a2 * (2.0 / 15.0 + a2 * (-17.0 / 315.0 + a2 * (62.0 / 2835.0)))));
    // exp(−2a) = 2^j · e^r.
    let y = -2.0 * a;
    // Round to nearest without `floor` (a library call on baseline x86-64): adding and
    // subtracting 1.5·2²³ rounds any |t| < 2²² to an integer.
    let t = y * core::f32::consts::LOG2_E;
    let j = (t + 12_582_912.0) - 12_582_912.0;
    let r = (y - j * 0.693_145_75) - j * 1.428_606_8e-6;
    let p = 1.0
        + r * (1.0
            + r * (0.5
                + r * (1.0 / 6.0
                    + r * (1.0 / 24.0
                        + r * (1.0 / 120.0 + r * (1.0 / 720.0 + r * (1.0 / 5040.0)))))));
    let e = p * f32::from_bits((((j as i32) + 127) as u32) << 23);
    let big = (1.0 - e) / (1.0 + e);
    let t = if a < 0.1 { series } else { big };
    let t = if x < 0.0 { -t } else { t };
    // NaN propagates (the clamp above would have turned it into 9).
    if x.is_nan() {
        x
    } else {
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accurate_everywhere() {
        let mut worst = 0.0f64;
        let mut x = -12.0f32;
        while x <= 12.0 {
            let want = libm::tanh(x as f64);
            let got = tanh_f32(x) as f64;
            let e = (got - want).abs() / want.abs().max(1e-30);
            worst = worst.max(e);
            x += 0.000_37;
        }
        for &x in &[
            0.0f32, 1e-30, -1e-20, 0.099_999, 0.1, 0.100_001, 8.9, 9.0, 100.0, -100.0,
        ] {
            let want = libm::tanh(x as f64);
            let got = tanh_f32(x) as f64;
            if want != 0.0 {
                worst = worst.max((got - want).abs() / want.abs());
            } else {
                assert_eq!(got, 0.0);
            }
        }
        assert!(worst < 4e-7, "worst relative error {worst:.2e}");
        assert!(tanh_f32(f32::NAN).is_nan());
    }
}

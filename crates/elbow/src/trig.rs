//! `sin` and `cos` together, branch-free, in plain `f64` arithmetic.
//!
//! Why not `f64::sin_cos`: it calls libm twice through the PLT and cannot be vectorised; on
//! the reference machine it was most of the cost of the dynamics (about 15 ns a call). This
//! is the fdlibm/musl kernel pair (error below 1 ulp on `[−π/4, π/4]`) after a Cody–Waite
//! reduction by `π/2` in three parts, exact for `|x| < 2^19·π/2`; beyond that (and for
//! non-finite input) it defers to libm. Written with selects instead of branches so that the
//! batch loops in [`crate::batch`] vectorise.

// The constants are fdlibm's, digit for digit (more digits than an f64 holds).
#![allow(clippy::excessive_precision)]

/// Largest `|x|` the fast reduction handles exactly (rad).
pub const FAST_RANGE: f64 = 823_549.6;

const FRAC_2_PI: f64 = std::f64::consts::FRAC_2_PI;
const PIO2_1: f64 = 1.570_796_326_734_125_614_17; // first 33 bits of π/2
const PIO2_2: f64 = 6.077_100_506_303_965_976_6e-11; // next 33 bits
const PIO2_3: f64 = 2.022_266_248_711_166_455_8e-21; // next 33 bits
const ROUNDER: f64 = 6_755_399_441_055_744.0; // 1.5 · 2^52: adding it rounds to an integer

const S1: f64 = -1.666_666_666_666_663_243_48e-1;
const S2: f64 = 8.333_333_333_322_489_461_24e-3;
const S3: f64 = -1.984_126_982_985_794_931_34e-4;
const S4: f64 = 2.755_731_370_707_006_767_89e-6;
const S5: f64 = -2.505_076_025_340_686_341_95e-8;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;

const C1: f64 = 4.166_666_666_666_660_190_37e-2;
const C2: f64 = -1.388_888_888_887_410_957_49e-3;
const C3: f64 = 2.480_158_728_947_672_941_78e-5;
const C4: f64 = -2.755_731_435_139_066_330_35e-7;
const C5: f64 = 2.087_572_321_298_174_827_90e-9;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

/// `(sin y, cos y)` for `|y| ≤ π/4`.
#[inline(always)]
fn kernel(y: f64) -> (f64, f64) {
    let z = y * y;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let s = y + z * y * (S1 + z * r);
    let rc = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let one_minus = 1.0 - hz;
    let c = one_minus + (((1.0 - one_minus) - hz) + z * rc);
    (s, c)
}

/// `(sin x, cos x)` without the range check: valid for `|x| <` [`FAST_RANGE`] (a larger or
/// non-finite `x` gives wrong values, never a panic). Branch-free, so loops over it vectorise.
#[inline(always)]
pub fn sin_cos_reduced(x: f64) -> (f64, f64) {
    let t = x * FRAC_2_PI + ROUNDER;
    let quadrant = t.to_bits() & 3; // n mod 4, from the low bits of the rounded value
    let n = t - ROUNDER;
    let y = ((x - n * PIO2_1) - n * PIO2_2) - n * PIO2_3;
    let (s, c) = kernel(y);
    // Quadrant q: (sin, cos) = (s, c), (c, −s), (−s, −c), (−c, s). Done on the bits with
    // masks and xor, which SSE2 has for 64-bit lanes (it has no 64-bit compares).
    let swap = 0u64.wrapping_sub(quadrant & 1); // all ones for odd quadrants
    let (sb, cb) = (s.to_bits(), c.to_bits());
    let s1 = (cb & swap) | (sb & !swap);
    let c1 = (sb & swap) | (cb & !swap);
    let sin_sign = (quadrant & 2) << 62;
    let cos_sign = ((quadrant + 1) & 2) << 62;
    (f64::from_bits(s1 ^ sin_sign), f64::from_bits(c1 ^ cos_sign))
}

/// The same as [`sin_cos_reduced`] with the quadrant chosen by selects, which a scalar CPU
/// runs faster than the bit masks (measured: 18.5 vs 21.9 ns per forward-dynamics call).
#[inline(always)]
fn sin_cos_reduced_scalar(x: f64) -> (f64, f64) {
    let t = x * FRAC_2_PI + ROUNDER;
    let quadrant = t.to_bits() & 3;
    let n = t - ROUNDER;
    let y = ((x - n * PIO2_1) - n * PIO2_2) - n * PIO2_3;
    let (s, c) = kernel(y);
    let (s1, c1) = if quadrant & 1 == 1 { (c, s) } else { (s, c) };
    let sin_neg = quadrant & 2 == 2;
    let cos_neg = (quadrant + 1) & 2 == 2;
    (
        if sin_neg { -s1 } else { s1 },
        if cos_neg { -c1 } else { c1 },
    )
}

/// `(sin x, cos x)` for any `x`, within about 1 ulp of the exact values.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() < FAST_RANGE {
        sin_cos_reduced_scalar(x)
    } else {
        x.sin_cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agrees_with_libm_to_an_ulp_or_two() {
        let mut worst = 0.0f64;
        let mut x = -2000.0;
        while x < 2000.0 {
            let (s, c) = sin_cos(x);
            let (se, ce) = x.sin_cos();
            worst = worst.max((s - se).abs()).max((c - ce).abs());
            x += 0.000_731;
        }
        assert!(worst <= 4.0 * f64::EPSILON, "{worst:e}");
        for x in [
            0.0,
            -0.0,
            1e-300,
            std::f64::consts::FRAC_PI_4,
            std::f64::consts::PI,
            1e7,
            -3e9,
        ] {
            let (s, c) = sin_cos(x);
            let (se, ce) = x.sin_cos();
            assert!(
                (s - se).abs() <= 2.0 * f64::EPSILON && (c - ce).abs() <= 2.0 * f64::EPSILON,
                "{x}"
            );
        }
        // The vector form agrees with the scalar one exactly.
        let mut x = -10.0;
        while x < 10.0 {
            assert_eq!(sin_cos_reduced(x), sin_cos(x), "{x}");
            x += 0.0137;
        }
        let (s, c) = sin_cos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
        assert!(sin_cos(f64::INFINITY).0.is_nan());
    }
}

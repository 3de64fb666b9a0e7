//! Fused `sin_cos` and an `atan2` for the hot paths (FK, IK, Jacobian).
//!
//! `f64::sin_cos` is two libm calls and `f64::atan2` one expensive call; these evaluate a
//! short polynomial after an exact argument reduction, and are accurate to a couple of ulp
//! (checked against std in the unit tests below). Arguments outside the fast range, and the
//! special values, go to std.

use core::f64::consts::{FRAC_PI_2, PI};

/// 1.5·2⁵²: adding and subtracting it rounds to the nearest integer (|v| < 2⁵¹).
const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;
/// π/2 split in three: the first two have 33 significant bits, so `k·P1`, `k·P2` are exact
/// for |k| < 2²⁰ (Cody–Waite reduction).
const P1: f64 = 1.570_796_326_734_125_6;
const P2: f64 = 6.077_100_506_303_966e-11;
const P3: f64 = 2.022_266_248_795_950_6e-21;
/// Largest |x| reduced here (k·32/π < 2²⁰, so the Cody–Waite products stay exact).
const FAST_MAX: f64 = 1.0e5;
const FRAC_32_PI: f64 = 10.185_916_357_881_302;
/// π/32 in three parts (the π/2 split divided by 16, which is exact).
const Q1: f64 = P1 / 16.0;
const Q2: f64 = P2 / 16.0;
const Q3: f64 = P3 / 16.0;

/// `(sin(kπ/32), cos(kπ/32))`, k = 0..63, correctly rounded.
#[allow(clippy::approx_constant)]
#[rustfmt::skip]
const SC_TABLE: [(f64, f64); 64] = [
    (0.0, 1.0),
    (0.0980171403295606, 0.9951847266721969),
    (0.19509032201612828, 0.9807852804032304),
    (0.2902846772544624, 0.9569403357322088),
    (0.3826834323650898, 0.9238795325112867),
    (0.47139673682599764, 0.881921264348355),
    (0.5555702330196022, 0.8314696123025452),
    (0.6343932841636455, 0.773010453362737),
    (0.7071067811865476, 0.7071067811865476),
    (0.773010453362737, 0.6343932841636455),
    (0.8314696123025452, 0.5555702330196022),
    (0.881921264348355, 0.47139673682599764),
    (0.9238795325112867, 0.3826834323650898),
    (0.9569403357322088, 0.2902846772544624),
    (0.9807852804032304, 0.19509032201612828),
    (0.9951847266721969, 0.0980171403295606),
    (1.0, 0.0),
    (0.9951847266721969, -0.0980171403295606),
    (0.9807852804032304, -0.19509032201612828),
    (0.9569403357322088, -0.2902846772544624),
    (0.9238795325112867, -0.3826834323650898),
    (0.881921264348355, -0.47139673682599764),
    (0.8314696123025452, -0.5555702330196022),
    (0.773010453362737, -0.6343932841636455),
    (0.7071067811865476, -0.7071067811865476),
    (0.6343932841636455, -0.773010453362737),
    (0.5555702330196022, -0.8314696123025452),
    (0.47139673682599764, -0.881921264348355),
    (0.3826834323650898, -0.9238795325112867),
    (0.2902846772544624, -0.9569403357322088),
    (0.19509032201612828, -0.9807852804032304),
    (0.0980171403295606, -0.9951847266721969),
    (0.0, -1.0),
    (-0.0980171403295606, -0.9951847266721969),
    (-0.19509032201612828, -0.9807852804032304),
    (-0.2902846772544624, -0.9569403357322088),
    (-0.3826834323650898, -0.9238795325112867),
    (-0.47139673682599764, -0.881921264348355),
    (-0.5555702330196022, -0.8314696123025452),
    (-0.6343932841636455, -0.773010453362737),
    (-0.7071067811865476, -0.7071067811865476),
    (-0.773010453362737, -0.6343932841636455),
    (-0.8314696123025452, -0.5555702330196022),
    (-0.881921264348355, -0.47139673682599764),
    (-0.9238795325112867, -0.3826834323650898),
    (-0.9569403357322088, -0.2902846772544624),
    (-0.9807852804032304, -0.19509032201612828),
    (-0.9951847266721969, -0.0980171403295606),
    (-1.0, 0.0),
    (-0.9951847266721969, 0.0980171403295606),
    (-0.9807852804032304, 0.19509032201612828),
    (-0.9569403357322088, 0.2902846772544624),
    (-0.9238795325112867, 0.3826834323650898),
    (-0.881921264348355, 0.47139673682599764),
    (-0.8314696123025452, 0.5555702330196022),
    (-0.773010453362737, 0.6343932841636455),
    (-0.7071067811865476, 0.7071067811865476),
    (-0.6343932841636455, 0.773010453362737),
    (-0.5555702330196022, 0.8314696123025452),
    (-0.47139673682599764, 0.881921264348355),
    (-0.3826834323650898, 0.9238795325112867),
    (-0.2902846772544624, 0.9569403357322088),
    (-0.19509032201612828, 0.9807852804032304),
    (-0.0980171403295606, 0.9951847266721969),
];

/// `(sin x, cos x)`.
///
/// `x = kπ/32 + r`, |r| ≤ π/64; `sin r`, `cos r − 1` by Taylor polynomials (first neglected
/// terms < 1e-19 relative), then the angle-sum formulas with the tabulated `kπ/32`.
#[inline(always)]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    if x.is_nan() || x.abs() > FAST_MAX {
        return x.sin_cos();
    }
    let k = (x * FRAC_32_PI + ROUND_MAGIC) - ROUND_MAGIC;
    let r = ((x - k * Q1) - k * Q2) - k * Q3;
    let z = r * r;
    let sr =
        r + r * z * (-1.0 / 6.0 + z * (1.0 / 120.0 + z * (-1.0 / 5040.0 + z * (1.0 / 362_880.0))));
    let cm = z * (-0.5 + z * (1.0 / 24.0 + z * (-1.0 / 720.0 + z * (1.0 / 40_320.0))));
    let (sa, ca) = SC_TABLE[(k as i64 & 63) as usize];
    (sa + (sa * cm + ca * sr), ca + (ca * cm - sa * sr))
}

/// `atan(k/8)`, k = 0..8.
#[allow(clippy::approx_constant)]
const ATAN_K8: [f64; 9] = [
    0.0,
    0.124_354_994_546_761_44,
    0.244_978_663_126_864_14,
    0.358_770_670_270_572_25,
    0.463_647_609_000_806_1,
    0.558_599_315_343_562_4,
    0.643_501_108_793_284_4,
    0.718_829_999_621_624_5,
    0.785_398_163_397_448_3,
];

/// `atan2(y, x)` with std's conventions (range (−π, π], signed zeros).
#[inline(always)]
pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    let (ax, ay) = (x.abs(), y.abs());
    // Zeros, infinities and NaN: std.
    if x.is_nan() || y.is_nan() || ax.max(ay) == f64::INFINITY || ax.min(ay) < 1e-290 {
        return y.atan2(x);
    }
    let swap = ay > ax;
    let (num, den) = if swap { (ax, ay) } else { (ay, ax) };
    // k = round(8·num/den) ∈ 0..=8 by comparisons (no division on the critical path).
    let n16 = 16.0 * num;
    let ki = (n16 > den) as usize
        + (n16 > 3.0 * den) as usize
        + (n16 > 5.0 * den) as usize
        + (n16 > 7.0 * den) as usize
        + (n16 > 9.0 * den) as usize
        + (n16 > 11.0 * den) as usize
        + (n16 > 13.0 * den) as usize
        + (n16 > 15.0 * den) as usize;
    let c = ki as f64 * 0.125;
    // atan a = atan c + atan t, |t| ≤ 1/16: Taylor to t¹⁵ (next term < 1e-19).
    let t = (num - c * den) / (den + c * num);
    let z = t * t;
    let p = -1.0 / 3.0
        + z * (1.0 / 5.0
            + z * (-1.0 / 7.0 + z * (1.0 / 9.0 + z * (-1.0 / 11.0 + z * (1.0 / 13.0 - z / 15.0)))));
    let mut r = ATAN_K8[ki] + (t + t * z * p);
    if swap {
        r = FRAC_PI_2 - r;
    }
    if x < 0.0 {
        r = PI - r;
    }
    if y.is_sign_negative() {
        -r
    } else {
        r
    }
}

/// Nearest integer (ties away from zero are not needed here: ties go to even).
#[inline(always)]
pub(crate) fn round(v: f64) -> f64 {
    if v.abs() < 4.0e15 {
        (v + ROUND_MAGIC) - ROUND_MAGIC
    } else {
        v.round()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn ulps(a: f64, b: f64) -> f64 {
        let u = b.abs().max(f64::MIN_POSITIVE) * f64::EPSILON;
        (a - b).abs() / u
    }

    #[test]
    fn sin_cos_matches_std() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let mut worst: f64 = 0.0;
        for i in 0..2_000_000 {
            let scale = [1.0, 10.0, 1e3, 1e5][i % 4];
            let x: f64 = rng.gen_range(-scale..scale);
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            // Absolute error relative to 1 (values near zero crossings have tiny magnitude).
            let e = (s - s0).abs().max((c - c0).abs()) / f64::EPSILON;
            worst = worst.max(e);
            assert!(e <= 2.0 * (1.0 + x.abs() * 1e-11), "{x}: {s} {s0} {c} {c0}");
        }
        for x in [f64::NAN, f64::INFINITY, 1e300, -3e5, 0.0, -0.0, 1e-300] {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            assert!(
                s.to_bits() == s0.to_bits()
                    || (s - s0).abs() < 1e-300
                    || (s.is_nan() && s0.is_nan())
            );
            assert!(c == c0 || (c.is_nan() && c0.is_nan()));
        }
        eprintln!("worst sin_cos error {worst} eps");
    }

    #[test]
    fn atan2_matches_std() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        for i in 0..2_000_000 {
            let scale = [1.0, 1e-6, 1e6, 1e-200][i % 4];
            let y: f64 = rng.gen_range(-scale..scale);
            let x: f64 = rng.gen_range(-1.0..1.0) * if i % 7 == 0 { 1e-9 } else { 1.0 };
            let a = atan2(y, x);
            let b = y.atan2(x);
            assert!(ulps(a, b) <= 2.0, "atan2({y}, {x}) = {a} vs {b}");
        }
        for (y, x) in [
            (0.0, -1.0),
            (-0.0, -1.0),
            (0.0, 0.0),
            (-0.0, 0.0),
            (1.0, 0.0),
            (f64::NAN, 1.0),
            (f64::INFINITY, 1.0),
            (1.0, 1.0),
            (-1.0, -1.0),
        ] {
            let (a, b) = (atan2(y, x), y.atan2(x));
            assert!(
                a.to_bits() == b.to_bits() || ulps(a, b) <= 1.0 || (a.is_nan() && b.is_nan()),
                "{y} {x}: {a} {b}"
            );
        }
    }

    #[test]
    fn round_matches_std_away_from_ties() {
        for v in [0.4, 0.6, -0.6, -1.4, 12345.7, -9e15, 3.2e15] {
            assert_eq!(round(v), v.round());
        }
    }
}

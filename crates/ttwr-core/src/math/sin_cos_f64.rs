//! sin and cos in f64 for the closed loop's angles: the FreeBSD/musl algorithm (Sun's fdlibm:
//! Cody–Waite reduction by a three-part π/2, refined where it cancels, and the minimax kernels
//! `__kernel_sin`/`__kernel_cos`, each under 1 ulp), written without its small-argument special
//! cases and evaluating both kernels once for the pair. Inlined into the stage, it costs about
//! two-thirds of a libm `sincos` call, and it gives the same bits on every platform (glibc, musl,
//! macOS and the `libm` crate round differently in the last place).
//!
//! Origin: FreeBSD /usr/src/lib/msun/src/{e_rem_pio2.c, k_sin.c, k_cos.c, s_sincos.c}.
//! Copyright (C) 1993 by Sun Microsystems, Inc. All rights reserved. Developed at SunPro, a Sun
//! Microsystems, Inc. business. Permission to use, copy, modify, and distribute this software is
//! freely granted, provided that this notice is preserved.

/// 2/π.
const INV_PIO2: f64 = f64::from_bits(0x3FE4_5F30_6DC9_C883);
/// π/2 in three parts of 33 bits each, with the tails t of each rest.
const PIO2_1: f64 = f64::from_bits(0x3FF9_21FB_5440_0000);
const PIO2_1T: f64 = f64::from_bits(0x3DD0_B461_1A62_6331);
const PIO2_2: f64 = f64::from_bits(0x3DD0_B461_1A60_0000);
const PIO2_2T: f64 = f64::from_bits(0x3BA3_198A_2E03_7073);
const PIO2_3: f64 = f64::from_bits(0x3BA3_198A_2E00_0000);
const PIO2_3T: f64 = f64::from_bits(0x397B_839A_2520_49C1);
/// 1.5·2⁵²: adding and subtracting it rounds to an integer (round to nearest).
const TO_INT: f64 = 6_755_399_441_055_744.0;

const S1: f64 = f64::from_bits(0xBFC5_5555_5555_5549);
const S2: f64 = f64::from_bits(0x3F81_1111_1110_F8A6);
const S3: f64 = f64::from_bits(0xBF2A_01A0_19C1_61D5);
const S4: f64 = f64::from_bits(0x3EC7_1DE3_57B1_FE7D);
const S5: f64 = f64::from_bits(0xBE5A_E5E6_8A2B_9CEB);
const S6: f64 = f64::from_bits(0x3DE5_D93A_5ACF_D57C);
const C1: f64 = f64::from_bits(0x3FA5_5555_5555_554C);
const C2: f64 = f64::from_bits(0xBF56_C16C_16C1_5177);
const C3: f64 = f64::from_bits(0x3EFA_01A0_19CB_1590);
const C4: f64 = f64::from_bits(0xBE92_7E4F_809C_52AD);
const C5: f64 = f64::from_bits(0x3E21_EE9E_BDB4_B1C4);
const C6: f64 = f64::from_bits(0xBDA8_FAE9_BE88_38D4);

/// The largest |x| reduced here, 2²⁰·π/2 (fdlibm's medium range); beyond it, and for non-finite
/// x, [`sin_cos_f64`] returns `None`.
pub const MEDIUM_RANGE: f64 = 1_647_099.0;

/// One more round of the reduction: r − n·(part + tail), the exact rest and the new tail.
#[inline(always)]
fn refine(r: f64, f_n: f64, part: f64, tail: f64) -> (f64, f64) {
    let w = f_n * part;
    let rest = r - w;
    (rest, f_n * tail - ((r - rest) - w))
}

/// x − n·π/2 as y0 + y1 (y1 the rounding tail of y0) and n, for |x| ≤ [`MEDIUM_RANGE`].
#[inline(always)]
fn reduce(x: f64) -> (i64, f64, f64) {
    let f_n = (x * INV_PIO2 + TO_INT) - TO_INT;
    let n = f_n as i64;
    let mut r = x - f_n * PIO2_1;
    let mut w = f_n * PIO2_1T; // good to 85 bits
    let mut y0 = r - w;
    let exponent = |v: f64| ((v.to_bits() >> 52) & 0x7ff) as i32;
    let ex = exponent(x);
    // Where x is close to a multiple of π/2 the first round cancels: refine with the next parts.
    if ex - exponent(y0) > 16 {
        (r, w) = refine(r, f_n, PIO2_2, PIO2_2T); // good to 118 bits
        y0 = r - w;
        if ex - exponent(y0) > 49 {
            (r, w) = refine(r, f_n, PIO2_3, PIO2_3T); // good to 151 bits
            y0 = r - w;
        }
    }
    (n, y0, (r - y0) - w)
}

/// sin(y0 + y1) for |y0 + y1| ≤ π/4 (fdlibm `__kernel_sin` with a tail).
#[inline(always)]
fn kernel_sin(x: f64, y: f64) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * x;
    x - ((z * (0.5 * y - v * r) - y) - v * S1)
}

/// cos(y0 + y1) for |y0 + y1| ≤ π/4 (fdlibm `__kernel_cos`).
#[inline(always)]
fn kernel_cos(x: f64, y: f64) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + (z * r - x * y))
}

/// (sin x, cos x), each within 1 ulp, for |x| ≤ [`MEDIUM_RANGE`]; `None` beyond it or for a
/// non-finite x (the caller takes libm's path there). Inlined into every caller on a host
/// (`std`); one shared function on an embedded target, where f64 is soft-float and each inlined
/// copy would cost about 2 kB of flash.
#[cfg_attr(feature = "std", inline(always))]
pub fn sin_cos_f64(x: f64) -> Option<(f64, f64)> {
    if x.is_nan() || x.abs() > MEDIUM_RANGE {
        return None;
    }
    let (n, y0, y1) = reduce(x);
    let (s, c) = (kernel_sin(y0, y1), kernel_cos(y0, y1));
    Some(match n & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    })
}

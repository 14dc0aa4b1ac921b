//! Helpers shared by the core's integration tests (each test file includes this module with
//! `mod support;` and uses what it needs).

#![allow(dead_code)]

use ttwr_core::Configuration;
use ttwr_core::reference::Reference;

/// Central difference refined by one Richardson step: the derivative of `f` at 0, error O(h⁴).
pub fn richardson<V>(f: impl Fn(f64) -> V, h: f64) -> V
where
    V: core::ops::Sub<Output = V> + core::ops::Mul<f64, Output = V> + Copy,
{
    let d = |h: f64| (f(h) - f(-h)) * (1.0 / (2.0 * h));
    (d(h / 2.0) * 4.0 - d(h)) * (1.0 / 3.0)
}

/// A state near the reference `r`: offsets of position, trailer heading and hitch angle, with
/// |ψ| kept within 1.2 rad (the paper's path itself reaches ψr ≈ 0.83 rad at its wobbles).
pub fn near(r: &Reference<f64>, dx: f64, dy: f64, de1: f64, dpsi: f64) -> Configuration<f64> {
    let th1 = r.th1r + de1;
    let psi = (r.th0r - r.th1r + dpsi).clamp(-1.2, 1.2);
    Configuration::new(r.xr + dx, r.yr + dy, th1, th1 + psi)
}

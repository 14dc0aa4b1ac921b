//! The one integrator of ttwr: the classical fixed-step Runge–Kutta method of order 4, generic
//! over the state (the plant's (q, ν), or (q, ν, γ̂) when a continuous controller's estimates
//! are integrated with it), for every closed loop, the simulator and the firmware.

use core::ops::{Add, Mul};

use crate::math::{Real, lit};

/// The times of one step: its start t, its midpoint and its end (given by the caller, so that a
/// loop can use t_end = (k + 1)·h, a product that accumulates no rounding, instead of t + h).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepTimes<T> {
    /// Start of the step \[s\].
    pub start_s: T,
    /// Midpoint t + h/2 \[s\] (stages 2 and 3).
    pub mid_s: T,
    /// End \[s\] (stage 4).
    pub end_s: T,
}

impl<T: Real> StepTimes<T> {
    /// The step from `start_s` of length `h_s`: midpoint start + h/2, end start + h.
    pub fn new(start_s: T, h_s: T) -> Self {
        Self { start_s, mid_s: start_s + lit::<T>(0.5) * h_s, end_s: start_s + h_s }
    }
}

/// One classical RK4 step of length `h` from `x`, whose rate at the step's start `k1` the
/// caller has already evaluated (a closed loop logs that evaluation). `rate(t, x)` gives the
/// rate at the later stages, in order: (mid, x + k1·h/2), (mid, x + k2·h/2), (end, x + k3·h).
///
/// x + (k1 + 2·(k2 + k3) + k4)·h/6, in exactly this association, so that every state type gives
/// the same bits as the same sum written out on its components.
///
/// # Errors
/// The first error of `rate`.
// Inlined into its loop: a call returns the state through memory, which cost the sampled loop
// about 4 % of a step (`cargo bench -p ttwr-sim --bench sim -- sampled`).
#[inline(always)]
pub fn rk4_step<T, S, E>(
    x: &S,
    k1: &S,
    h: T,
    times: &StepTimes<T>,
    mut rate: impl FnMut(T, &S) -> Result<S, E>,
) -> Result<S, E>
where
    T: Real,
    S: Copy + Add<Output = S> + Mul<T, Output = S>,
{
    let half = lit::<T>(0.5) * h;
    let k2 = rate(times.mid_s, &(*x + *k1 * half))?;
    let k3 = rate(times.mid_s, &(*x + k2 * half))?;
    let k4 = rate(times.end_s, &(*x + k3 * h))?;
    let sixth = h / lit::<T>(6.0);
    Ok(*x + (*k1 + (k2 + k3) * lit::<T>(2.0) + k4) * sixth)
}

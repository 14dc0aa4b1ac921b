//! Wheel encoders in the filter (docs/estimator.md, §3): whole counts as a quantised measurement
//! of the wheel angles, (c + ½)·Δ with variance Δ²/12, rebased on every reading, never gated but
//! tested for a disturbance step as a pose is.

use nalgebra::Vector2;

use crate::error::Error;
use crate::math::{Real, lit};

use super::filter::{Filter, PHI_L, PHI_R};

use super::Estimator;

impl<T: Real, const N: usize> Estimator<T, N> {
    /// The encoder reading `seq` at `t_s` fused from `anchor` (the delayed filter, the history
    /// since replayed) under the disturbance-step hypothesis, if a fit passes
    /// [`EstimatorConfig::encoder_step_chi2`].
    pub(super) fn encoder_step(
        &self,
        anchor: &Filter<T>,
        seq: u64,
        t_s: T,
        counts: [i64; 2],
    ) -> Result<Option<Filter<T>>, Error> {
        let reach = |f: &mut Filter<T>| self.advance_before(f, t_s, seq, false);
        let measure = |f: &mut Filter<T>, gate: T| self.fuse_encoders(f, counts, gate);
        let fit = self.fit_disturbance_step(anchor, reach, measure, self.config.encoder_step_chi2)?;
        Ok(fit.map(|(mut f, _)| {
            f.next_event = seq + 1;
            f
        }))
    }

    /// An encoder reading (the regular path fuses it without a gate: a count is never an outlier,
    /// and a sudden disturbance shows first in the wheels, where a gate would refuse exactly the
    /// readings that reveal it): the true angle of count c lies in [c·Δ, (c + 1)·Δ), so the
    /// measurement is (c + ½)·Δ with the variance Δ²/12 of a uniform quantisation error
    /// (relative to the counts of the previous reading, which keeps the states small).
    pub(super) fn fuse_encoders(
        &self,
        f: &mut Filter<T>,
        counts: [i64; 2],
        gate: T,
    ) -> Result<(T, bool), Error> {
        let Some(quantum) = self.config.encoder_quantum_rad() else {
            return Ok((T::zero(), true));
        };
        let half = quantum * lit(0.5);
        let variance = quantum * quantum / lit(12.0);
        let Some(base) = f.encoder_base else {
            forget_wheel_angles(f);
            f.x[PHI_R] = half;
            f.x[PHI_L] = half;
            f.p[(PHI_R, PHI_R)] = variance;
            f.p[(PHI_L, PHI_L)] = variance;
            f.encoder_base = Some(counts);
            return Ok((T::zero(), true));
        };
        let moved = [
            lit::<T>((counts[0].wrapping_sub(base[0])) as f64) * quantum,
            lit::<T>((counts[1].wrapping_sub(base[1])) as f64) * quantum,
        ];
        let y = Vector2::new(moved[0] + half - f.x[PHI_R], moved[1] + half - f.x[PHI_L]);
        let (d2, fused) = f.fuse([PHI_R, PHI_L], &y, &Vector2::new(variance, variance), gate)?;
        if fused {
            f.x[PHI_R] -= moved[0];
            f.x[PHI_L] -= moved[1];
            f.encoder_base = Some(counts);
        }
        Ok((d2, fused))
    }
}

/// Resets the wheel-angle states (no encoders, or before the first reading): zero, uncorrelated.
pub(super) fn forget_wheel_angles<T: Real>(f: &mut Filter<T>) {
    for i in [PHI_R, PHI_L] {
        f.x[i] = T::zero();
        f.p.row_mut(i).fill(T::zero());
        f.p.column_mut(i).fill(T::zero());
    }
}

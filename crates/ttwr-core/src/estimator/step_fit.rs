//! The disturbance-step hypothesis of a gated pose (docs/estimator.md, §5): before a pose is
//! rejected it is tested against a step of the lumped disturbance since the last fused frame,
//! fitted by Gauss–Newton and charged the step's prior cost; and the restart of a filter at a
//! pose after a lockout.

use nalgebra::Vector4;

use crate::Torque;
use crate::error::Error;
use crate::math::{Real, all_finite, lit, wrap_angle};

use super::filter::{DELTA_L, DELTA_R, DELTA_RATE_L, DELTA_RATE_R, Filter, OMEGA0, THETA0, THETA1, V0, X, Y};

use super::{CameraPose, Estimator, STEP_FIT_ITERATIONS};

impl<T: Real, const N: usize> Estimator<T, N> {
    /// The filter with a measurement fused under the disturbance-step hypothesis, if a fit
    /// passes `gate` (see [`Estimator::fuse_delayed`]): `reach` predicts a copy of `before` to the
    /// measurement, `measure` fuses it with a gate. The fit is accepted when the measurement's
    /// squared Mahalanobis distance plus the step's own cost Σ(Δδ_i/δ_step)² — the prior of the
    /// hypothesis, which the inflated variance alone does not charge — stays within `gate`. Each
    /// linearisation's step is kept within 1.5·δ_step of `before`'s δ.
    pub(super) fn fit_disturbance_step(
        &self,
        before: &Filter<T>,
        mut reach: impl FnMut(&mut Filter<T>) -> Result<(), Error>,
        mut measure: impl FnMut(&mut Filter<T>, T) -> Result<(T, bool), Error>,
        gate: T,
    ) -> Result<Option<(Filter<T>, T)>, Error> {
        let bound = self.config.disturbance_step_nm;
        let (step, limit) = (bound * bound, bound * lit(1.5));
        let ungated = T::max_value().unwrap_or(gate);
        let base = Torque::new(before.x[DELTA_R], before.x[DELTA_L]);
        let mut guess = base;
        for _ in 0..STEP_FIT_ITERATIONS {
            let mut f = *before;
            f.x[DELTA_R] = guess[0];
            f.x[DELTA_L] = guess[1];
            f.p[(DELTA_R, DELTA_R)] += step;
            f.p[(DELTA_L, DELTA_L)] += step;
            reach(&mut f)?;
            let mut stepped = f;
            let (d2, fused) = measure(&mut stepped, ungated)?;
            if !fused {
                return Ok(None);
            }
            let change = (Torque::new(stepped.x[DELTA_R], stepped.x[DELTA_L]) - base) / bound;
            let cost = d2 + change.norm_squared();
            if cost <= gate {
                return Ok(Some((stepped, cost)));
            }
            // The fit the gate refused, as the next linearisation's step.
            guess = (Torque::new(stepped.x[DELTA_R], stepped.x[DELTA_L]) - base)
                .map(|v| v.clamp(-limit, limit))
                + base;
            if !all_finite(guess.iter().copied()) {
                return Ok(None);
            }
        }
        Ok(None)
    }

    /// Restarts `f` at the pose after a lockout: q the measured pose (angles continued by the
    /// wrapped difference, so that θ keeps counting turns), δ̇ zero, ν and δ kept with the spreads
    /// of a re-acquisition ([`EstimatorConfig::reacquire_velocity_std`],
    /// [`EstimatorConfig::disturbance_step_nm`]), every correlation with them dropped. Returns
    /// the pose's squared Mahalanobis distance before the restart.
    pub(super) fn restart_at_pose(&self, f: &mut Filter<T>, pose: &CameraPose<T>) -> T {
        let c = &self.config;
        let y = Vector4::new(
            pose.q[0] - f.x[X],
            pose.q[1] - f.x[Y],
            wrap_angle(pose.q[2] - f.x[THETA1]),
            wrap_angle(pose.q[3] - f.x[THETA0]),
        );
        let (pn, hn) = (c.camera_position_noise_m, c.camera_heading_noise_rad);
        let s: nalgebra::Matrix4<T> = nalgebra::Matrix4::from_fn(|i, j| f.p[(i, j)])
            + nalgebra::Matrix4::from_diagonal(&Vector4::new(pn * pn, pn * pn, hn * hn, hn * hn));
        let d2 = s.cholesky().map_or(T::max_value().unwrap_or(T::zero()), |ch| y.dot(&ch.solve(&y)));
        for (i, v) in [(X, y[0]), (Y, y[1]), (THETA1, y[2]), (THETA0, y[3])] {
            f.x[i] += v;
        }
        // A rate of the disturbance learned before the track was lost would keep ramping δ̂.
        f.x[DELTA_RATE_R] = T::zero();
        f.x[DELTA_RATE_L] = T::zero();
        let spread = [
            (X, pn),
            (Y, pn),
            (THETA1, hn),
            (THETA0, hn),
            (V0, c.reacquire_velocity_std[0]),
            (OMEGA0, c.reacquire_velocity_std[1]),
            (DELTA_R, c.disturbance_step_nm),
            (DELTA_L, c.disturbance_step_nm),
            (DELTA_RATE_R, T::zero()),
            (DELTA_RATE_L, T::zero()),
        ];
        for (i, std) in spread {
            f.p.row_mut(i).fill(T::zero());
            f.p.column_mut(i).fill(T::zero());
            f.p[(i, i)] = std * std;
        }
        d2
    }
}

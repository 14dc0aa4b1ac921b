//! One robust update (docs/robust.md): the inputs checked; the observer's correction; the
//! supervisor's mode and the hitch offset in use; the velocity command of the kinematic law
//! (or, outside its domain, the supervisor's manoeuvre); the computed torque with the
//! observer's compensation, fitted into the actuator limit. The state changes only when the
//! whole update succeeds.

use nalgebra::{Matrix2, Vector2};

use super::allocation::allocate_yaw_priority;
use super::hitch_estimator::HitchEstimator;
use super::supervisor::SupervisorMode;
use super::{RobustController, RobustOutput, RobustState, inertia_adapter, offaxle};
use crate::dynamics::inverse2;
use crate::error::Error;
use crate::flat::FlatOutput;
use crate::kinematic_law::{KinematicOutput, tracking_error};
use crate::kinematics::{Trig, angle_rates_nu_with_offset, u_from_nu_matrix_with_offset};
use crate::math::{Real, all_finite, lit, wrap_angle};
use crate::reference::Reference;
use crate::{Configuration, Torque};

/// The velocity command of one update: the kinematic output it came with, ν_c and ν̇_c.
struct VelocityCommand<T> {
    kinematic: KinematicOutput<T>,
    nu_c: Vector2<T>,
    nu_c_dot: Vector2<T>,
}

/// Where a sample is: the measured (q, its trigonometry, ν) with the tracking error e and the
/// hitch angle ψ.
#[derive(Clone, Copy)]
struct Measured<'a, T> {
    q: &'a Configuration<T>,
    trig: &'a Trig<T>,
    nu: &'a Vector2<T>,
    e: &'a nalgebra::Vector4<T>,
    psi: T,
}

impl<T: Real, F: FlatOutput<T>> RobustController<T, F> {
    /// One update on the reference `reference_at` (this controller's own, or a stop-and-go
    /// reference in segments, [`super::stop_and_go::RobustStopAndGo`]); `AT_REST` says whether
    /// the reference holds a stop's pose inside a stop window (docs/robust.md, §9). A const
    /// parameter, so that the update of a reference without stops compiles without the at-rest
    /// branches (the firmware's instruction count).
    #[inline]
    pub(crate) fn step_on<const AT_REST: bool, R: Fn(T) -> Result<Reference<T>, Error>>(
        &self,
        state: &mut RobustState<T>,
        t_s: T,
        q: &Configuration<T>,
        nu: &Vector2<T>,
        estimated: Option<(&Torque<T>, T)>,
        reference_at: R,
    ) -> Result<RobustOutput<T>, Error> {
        let disturbance_nm = estimated.map(|(d, _)| d);
        check_inputs(t_s, q, nu)?;
        let reference = reference_at(t_s)?;
        let mut next = state.core;
        let adapting = disturbance_nm.is_none() && self.config.settings.inertia_adaptation_s > T::zero();
        let correction = match disturbance_nm {
            None => next.observer.correct_detailed(t_s, nu),
            Some(_) => None,
        };
        let trig = Trig::new(q);
        let e = tracking_error(&reference, q);
        let at = Measured { q, trig: &trig, nu, e: &e, psi: wrap_angle(q[3] - q[2]) };
        // At rest the vehicle does not move, so the supervisor's decision is the one it had when
        // the window began: the mode is carried through the window unchanged.
        let mut mode = if AT_REST {
            state.core.mode
        } else {
            self.config.settings.supervisor.next_mode(state.core.mode, e[2], at.psi)
        };
        let d0 = self.offset_in_use::<AT_REST>(&mut next.hitch, estimated, t_s, &at);
        let command = self.velocity_command::<AT_REST, R>((&reference, &reference_at), &at, d0, &mut mode)?;
        let VelocityCommand { kinematic, nu_c, nu_c_dot } = command;
        let (mut gain, mut bias) = inertia_adapter::gain_and_bias(&self.model, &trig, nu)?;
        // The inertia estimate is copied (and written back) only where it is in use.
        let mut inertia = None;
        if adapting {
            let mut adapter = state.inertia;
            (gain, bias) = adapter.step(t_s, q, &trig, nu, correction.as_ref(), &self.model, &gain, &bias)?;
            inertia = Some(adapter);
        }
        let eps = nu_c - nu;
        let tau_feedforward = gain * nu_c_dot + bias;
        let tau_feedback = gain * self.k_discrete.component_mul(&eps);
        let max = self.config.settings.disturbance_max_nm;
        let tau_compensation = match disturbance_nm {
            None => next.observer.compensation_nm(),
            Some(d) => d.map(|v| v.clamp(-max, max)),
        };
        let tau_unallocated = tau_feedforward + tau_feedback + tau_compensation;
        if !all_finite(tau_unallocated.iter().copied()) {
            return Err(Error::NonFinite { what: "torque command" });
        }
        let allocation = allocate_yaw_priority(&tau_unallocated, self.config.settings.tau_max_nm);
        if disturbance_nm.is_none() {
            next.observer.record(t_s, nu, &allocation.tau, &gain, &bias);
        }
        next.mode = mode;
        state.core = next;
        if let Some(adapter) = inertia {
            state.inertia = adapter;
        }
        Ok(RobustOutput {
            reference,
            kinematic,
            mode,
            nu_c,
            nu_c_dot,
            eps,
            tau_feedforward,
            tau_feedback,
            tau_compensation,
            tau_unallocated,
            tau: allocation.tau,
            limited: allocation.limited,
            disturbance_measured_nm: correction.map(|c| c.measured_nm),
        })
    }

    /// The hitch offset d0 of this update: an estimator's (given), the own estimator's (updated
    /// on this sample, paused at rest) or the configured one.
    #[inline(always)]
    fn offset_in_use<const AT_REST: bool>(
        &self,
        hitch: &mut HitchEstimator<T>,
        estimated: Option<(&Torque<T>, T)>,
        t_s: T,
        at: &Measured<'_, T>,
    ) -> T {
        if let Some((_, d0)) = estimated {
            return d0;
        }
        if !self.config.settings.estimate_hitch_offset {
            return self.config.settings.hitch_offset_m;
        }
        if AT_REST {
            // Nothing to learn at rest (ν = 0): no forgetting of what was learnt.
            hitch.pause();
        } else {
            hitch.update(t_s, at.q[2], at.trig.sp, at.trig.cp, at.nu);
        }
        hitch.offset_in_use_m()
    }

    /// The velocity command: the kinematic law (18) where it is defined (off-axle: on the
    /// hitch angle of the towing point's velocity, [`offaxle`]), otherwise the supervisor's
    /// manoeuvre (and `mode` becomes recovering) or, at rest, braking to a hold.
    #[inline(always)]
    fn velocity_command<const AT_REST: bool, R: Fn(T) -> Result<Reference<T>, Error>>(
        &self,
        (reference, reference_at): (&Reference<T>, &R),
        at: &Measured<'_, T>,
        d0: T,
        mode: &mut SupervisorMode,
    ) -> Result<VelocityCommand<T>, Error> {
        let (q, trig) = (at.q, at.trig);
        let j = u_from_nu_matrix_with_offset(trig, d0);
        let u = j * at.nu;
        let (skew, skew_rate) = if d0 == T::zero() || AT_REST {
            (T::zero(), T::zero())
        } else {
            offaxle::skew_by_stable_inversion(reference_at, reference, d0, lit(4.0), 20)?
        };
        let tracking = match *mode {
            _ if AT_REST => self.law.evaluate_trig(reference, q, trig, &u).ok(),
            SupervisorMode::Tracking if d0 == T::zero() => {
                self.law.evaluate_trig(reference, q, trig, &u).ok()
            }
            SupervisorMode::Tracking => {
                // The law sees the hitch angle of the towing point's velocity (offaxle.rs).
                let q_law = Configuration::new(q[0], q[1], q[2], q[3] - skew);
                let u_law = Vector2::new(u[0], u[1] - skew_rate);
                self.law.evaluate(reference, &q_law, &u_law).ok().map(|mut k| {
                    k.u_c[1] += skew_rate;
                    k
                })
            }
            SupervisorMode::Recovering => None,
        };
        if let Some(kinematic) = tracking {
            let (nu_c, nu_c_dot) = self.nu_command(trig, at.nu, &kinematic, d0)?;
            return Ok(VelocityCommand { kinematic, nu_c, nu_c_dot });
        }
        // Outside the law's domain at rest: brake and hold all the same.
        let nu_c = if AT_REST {
            Vector2::zeros()
        } else {
            *mode = SupervisorMode::Recovering;
            self.config.settings.supervisor.recovery_command(
                at.e[2],
                at.psi,
                trig.sp,
                self.config.params.d1_m,
            )
        };
        let kinematic = KinematicOutput {
            e: *at.e,
            z: nalgebra::Vector4::zeros(),
            w: Vector2::zeros(),
            u_c: if AT_REST { Vector2::zeros() } else { j * nu_c },
            du_c: Vector2::zeros(),
            v1: T::zero(),
        };
        Ok(VelocityCommand { kinematic, nu_c, nu_c_dot: Vector2::zeros() })
    }

    /// ν_c = J⁻¹u_c and ν̇_c = J⁻¹(u̇_c − J̇·ν_c) with J(ψ) = [[cos ψ, d0·sin ψ], [0, 1]] and
    /// J̇ = [[−sin ψ·ψ̇, d0·cos ψ·ψ̇], [0, 0]], ψ̇ along the measured motion.
    fn nu_command(
        &self,
        trig: &Trig<T>,
        nu: &Vector2<T>,
        k: &KinematicOutput<T>,
        d0: T,
    ) -> Result<(Vector2<T>, Vector2<T>), Error> {
        let (_, psi_dot) = angle_rates_nu_with_offset(trig, nu, d0, self.config.params.d1_m);
        let j = u_from_nu_matrix_with_offset(trig, d0);
        let j_inv = inverse2(&j, "J(psi)")?;
        let nu_c = j_inv * k.u_c;
        let j_dot = Matrix2::new(-trig.sp * psi_dot, d0 * trig.cp * psi_dot, T::zero(), T::zero());
        let nu_c_dot = j_inv * (k.du_c - j_dot * nu_c);
        Ok((nu_c, nu_c_dot))
    }
}

/// The measurement's own check: a finite configuration, time and velocities.
#[inline(always)]
fn check_inputs<T: Real>(t_s: T, q: &Configuration<T>, nu: &Vector2<T>) -> Result<(), Error> {
    if !all_finite(q.iter().copied()) {
        return Err(Error::NonFinite { what: "configuration q" });
    }
    if !(t_s.is_finite() && all_finite(nu.iter().copied())) {
        return Err(Error::NonFinite { what: "time or tractor velocities nu" });
    }
    Ok(())
}

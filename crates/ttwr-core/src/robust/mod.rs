//! `robust`: the controller that keeps the paper's promise under its literal uncertainties
//! (docs/robust.md). It keeps the paper's structure — the Lyapunov kinematic law (18) gives the
//! velocity command, a computed-torque inner loop tracks it — and changes five things:
//!
//! 1. the inner loop works in tractor velocities ν = (v0, ω0), where the reduced dynamics are
//!    regular at every hitch angle, and its gain is the exact discretisation of K at the sample
//!    period, K_d = (1 − e^(−K·h))/h, so the loop has the designed pole e^(−K·h) at 1 ms and at
//!    33 ms alike ([`RobustConfig::velocity_gain`]);
//! 2. the robust term of (57) is replaced by a disturbance observer ([`observer`]) that estimates
//!    the lumped torque-level disturbance per wheel and cancels it;
//! 3. the torque is fitted into the actuator limit keeping the yaw (differential) torque first
//!    ([`allocation`]), and the observer sees the torque actually applied, so saturation cannot
//!    wind it up;
//! 4. a supervisor ([`supervisor`]) takes over with a manoeuvre in ν outside the kinematic law's
//!    domain (the paper's case 2 starts there) and hands back to tracking inside it;
//! 5. an off-axle hitch is estimated online ([`hitch_estimator`]) and the kinematic law is fed
//!    the hitch angle the tractor must hold, found by stable inversion of the skew dynamics over
//!    the reference's next seconds ([`offaxle`]).
//!
//! The controller is a sampled-data controller by construction: [`RobustController::step`] is
//! called once per sample with the measured configuration q and tractor velocities ν (wheel
//! encoders give ν directly), and its state ([`RobustState`]) is kept apart from its
//! configuration. On a reference with stops and cusps it runs as
//! [`stop_and_go::RobustStopAndGo`] (docs/robust.md, §9).

pub mod allocation;
mod config;
pub mod hitch_estimator;
pub mod inertia_adapter;
pub mod observer;
pub mod observer_design;
pub mod offaxle;
pub mod stop_and_go;
pub mod supervisor;
mod update;

use nalgebra::Vector2;

use crate::error::Error;
use crate::flat::FlatOutput;
use crate::kinematic_law::{KinematicLaw, KinematicOutput};
use crate::math::{Real, all_finite, lit};
use crate::model::Model;
use crate::reference::{Reference, ReferenceConfig};
use crate::{Configuration, Torque};

pub use config::{RobustConfig, RobustSettings};
use hitch_estimator::HitchEstimator;
use inertia_adapter::InertiaAdapter;
use observer::DisturbanceObserver;
use supervisor::SupervisorMode;

/// The robust controller's state: the disturbance observer, the hitch-offset estimator, the
/// supervisor's mode and the online estimate of the masses and inertias.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobustState<T> {
    core: CoreState<T>,
    inertia: InertiaAdapter<T>,
}

/// What every update changes: kept apart from the inertia estimate, so that an update copies
/// (for its all-or-nothing change of the state) only what it uses.
#[derive(Debug, Clone, Copy, PartialEq)]
struct CoreState<T> {
    observer: DisturbanceObserver<T>,
    hitch: HitchEstimator<T>,
    mode: SupervisorMode,
}

impl<T: Real> RobustState<T> {
    /// The state before the first sample: δ̂ = 0, tracking.
    pub fn new(config: &RobustConfig<T>) -> Self {
        Self {
            core: CoreState {
                observer: DisturbanceObserver::new(
                    config.observer_bandwidth_radps(),
                    config.settings.disturbance_max_nm,
                ),
                hitch: HitchEstimator::new(
                    config.settings.hitch_offset_m,
                    config.settings.hitch_forgetting_s,
                    config.params.d1_m,
                ),
                mode: SupervisorMode::Tracking,
            },
            inertia: InertiaAdapter::new(config.settings.inertia_adaptation_s),
        }
    }

    /// The disturbance observer (estimate δ̂, its rate, the compensation).
    pub fn observer(&self) -> &DisturbanceObserver<T> {
        &self.core.observer
    }

    /// The online estimate of the masses and inertias (θ̂ = 0 unless `inertia_adaptation_s`).
    pub fn inertia(&self) -> &InertiaAdapter<T> {
        &self.inertia
    }

    /// The hitch-offset estimator.
    pub fn hitch(&self) -> &HitchEstimator<T> {
        &self.core.hitch
    }

    /// Which law is in charge.
    pub fn mode(&self) -> SupervisorMode {
        self.core.mode
    }

    /// Forgets the last sample: the next step does not update δ̂ (after a measurement gap).
    pub fn forget_sample(&mut self) {
        self.core.observer.forget_sample();
        self.inertia.forget_sample();
    }
}

/// Everything one robust update computed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobustOutput<T> {
    /// The reference at this sample.
    pub reference: Reference<T>,
    /// The kinematic law's output while tracking; during recovery e is the tracking error,
    /// u_c = J(ψ)·ν_c, and z, w, u̇_c and V1 are zero.
    pub kinematic: KinematicOutput<T>,
    /// Which law produced ν_c.
    pub mode: SupervisorMode,
    /// The velocity command ν_c = (v0c, ω0c).
    pub nu_c: Vector2<T>,
    /// Its rate ν̇_c.
    pub nu_c_dot: Vector2<T>,
    /// ε = ν_c − ν.
    pub eps: Vector2<T>,
    /// B̄ν⁻¹(M̄1ν·ν̇_c + M̄2ν·ν + C̄ν) [N·m].
    pub tau_feedforward: Torque<T>,
    /// B̄ν⁻¹M̄1ν·K_d·ε [N·m].
    pub tau_feedback: Torque<T>,
    /// The disturbance compensation δ̂ [N·m].
    pub tau_compensation: Torque<T>,
    /// The sum of the three before allocation [N·m].
    pub tau_unallocated: Torque<T>,
    /// The torque to apply, inside |τ| ≤ τ_max [N·m].
    pub tau: Torque<T>,
    /// Whether the allocation had to reshape the command.
    pub limited: bool,
    /// The raw one-period disturbance measurement δ_k of the observer, if it had a sample.
    pub disturbance_measured_nm: Option<Torque<T>>,
}

/// The hitch offset `robust` uses from an estimator's d̂0 (docs/estimator.md, §6): clamped to
/// ±d1/2 and faded in ([`hitch_estimator::faded_offset_m`]), after checking that δ̂ and d̂0 are
/// finite.
///
/// # Errors
/// [`Error::NonFinite`] for a non-finite δ̂ or d̂0.
#[inline]
pub(crate) fn estimated_offset_m<T: Real>(
    d1_m: T,
    disturbance_nm: &Torque<T>,
    hitch_offset_m: T,
) -> Result<T, Error> {
    if !(hitch_offset_m.is_finite() && all_finite(disturbance_nm.iter().copied())) {
        return Err(Error::NonFinite { what: "disturbance or hitch offset estimate" });
    }
    let half_d1 = d1_m * lit(0.5);
    Ok(hitch_estimator::faded_offset_m(hitch_offset_m.clamp(-half_d1, half_d1)))
}

/// The robust controller on a flat-output reference `F` (configuration only; the state is a
/// [`RobustState`]).
#[derive(Debug, Clone, Copy)]
pub struct RobustController<T, F> {
    config: RobustConfig<T>,
    model: Model<T>,
    law: KinematicLaw<T>,
    reference: ReferenceConfig<T>,
    k_discrete: Vector2<T>,
    flat: F,
}

impl<T: Real, F: FlatOutput<T>> RobustController<T, F> {
    /// Validates `config` and builds the controller.
    ///
    /// # Errors
    /// As [`RobustConfig::validate`] and [`KinematicLaw::new`].
    pub fn new(config: RobustConfig<T>, flat: F) -> Result<Self, Error> {
        config.validate()?;
        let model = Model::new(config.params)?;
        let d = config.params.d1_m;
        let law = KinematicLaw::new(config.kinematic_gains, config.limits, d)?;
        let mut reference = ReferenceConfig::new(d);
        reference.min_speed_mps = config.min_ref_speed_mps;
        reference.validate()?;
        Ok(Self { k_discrete: config.velocity_gain(), config, model, law, reference, flat })
    }

    /// The same controller tracking its flat output in `direction` (docs/reverse.md).
    pub fn with_direction(mut self, direction: crate::reference::Direction) -> Self {
        self.reference.direction = direction;
        self
    }

    /// The configuration.
    pub fn config(&self) -> &RobustConfig<T> {
        &self.config
    }

    /// The nominal model.
    pub fn model(&self) -> &Model<T> {
        &self.model
    }

    /// The flat output being tracked.
    pub fn flat(&self) -> &F {
        &self.flat
    }

    /// How the reference is generated from the flat output (trailer length, minimum speed,
    /// direction).
    pub fn reference_config(&self) -> &ReferenceConfig<T> {
        &self.reference
    }

    /// A fresh state for this controller.
    pub fn initial_state(&self) -> RobustState<T> {
        RobustState::new(&self.config)
    }

    /// The reference at `t_s`.
    ///
    /// # Errors
    /// As [`Reference::at`].
    pub fn reference(&self, t_s: T) -> Result<Reference<T>, Error> {
        Reference::at(&self.flat, t_s, &self.reference)
    }

    /// The reference's pose at `t_s` ([`Reference::pose_at`]).
    ///
    /// # Errors
    /// As [`Reference::at`].
    pub fn reference_pose(&self, t_s: T) -> Result<crate::reference::ReferencePose<T>, Error> {
        Reference::pose_at(&self.flat, t_s, &self.reference)
    }

    /// One sample at time `t_s` with the measured configuration `q` and tractor velocities `nu`:
    /// observer correction, supervisor, velocity command, computed torque with compensation,
    /// allocation. `state` is advanced only when the update succeeds.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for non-finite inputs; the reference's errors. Leaving the kinematic
    /// law's domain is not an error: the supervisor takes over.
    pub fn step(
        &self,
        state: &mut RobustState<T>,
        t_s: T,
        q: &Configuration<T>,
        nu: &Vector2<T>,
    ) -> Result<RobustOutput<T>, Error> {
        self.step_with(state, t_s, q, nu, None)
    }

    /// One sample on an *estimated* state (docs/estimator.md, §6): q̂ and ν̂ of the control
    /// instant, the estimator's lumped disturbance δ̂ [N·m], which is then the compensation, and
    /// its hitch offset d̂0 \[m\] (faded in as [`hitch_estimator::faded_offset_m`] says). The
    /// controller's own one-period observer and d0 estimator are not run: the estimator already
    /// is both, and two observers would read each other's lag as a disturbance.
    ///
    /// # Errors
    /// As [`RobustController::step`]; [`Error::NonFinite`] for a non-finite δ̂.
    pub fn step_estimated(
        &self,
        state: &mut RobustState<T>,
        t_s: T,
        q: &Configuration<T>,
        nu: &Vector2<T>,
        disturbance_nm: &Torque<T>,
        hitch_offset_m: T,
    ) -> Result<RobustOutput<T>, Error> {
        let d0 = estimated_offset_m(self.config.params.d1_m, disturbance_nm, hitch_offset_m)?;
        self.step_with(state, t_s, q, nu, Some((disturbance_nm, d0)))
    }

    /// [`RobustController::step`] with the compensation either from the own observer (`None`)
    /// or given (an estimator's δ̂, bounded by δ_max like the observer's).
    fn step_with(
        &self,
        state: &mut RobustState<T>,
        t_s: T,
        q: &Configuration<T>,
        nu: &Vector2<T>,
        estimated: Option<(&Torque<T>, T)>,
    ) -> Result<RobustOutput<T>, Error> {
        self.step_on::<false, _>(state, t_s, q, nu, estimated, |t| self.reference(t))
    }
}

//! The robust controller's configuration (docs/robust.md, §6): its own settings
//! ([`RobustSettings`], the scenario's `[controller.robust]` table) and every setting of a
//! controller ([`RobustConfig`]), with the one rule its defaults follow and their validation.

use nalgebra::Vector2;

use crate::error::Error;
use crate::kinematic_law::{DomainLimits, KinematicGains};
use crate::math::{Real, lit};
use crate::params::VehicleParams;

use super::observer_design;
use super::supervisor::SupervisorConfig;

/// The robust controller's own settings, those the paper has no value for (docs/robust.md, §6):
/// the scenario format's `[controller.robust]` table, field for field.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields, bound(deserialize = "T: Real + serde::Deserialize<'de>"))
)]
pub struct RobustSettings<T> {
    /// Bandwidth ω_o of the disturbance observer [rad/s] (default 50).
    pub observer_bandwidth_radps: T,
    /// Bound δ_max of each component of the disturbance estimate [N·m] (default 1).
    pub disturbance_max_nm: T,
    /// The actuator limit |τ_r|, |τ_l| ≤ τ_max the allocation respects [N·m] (default 1).
    pub tau_max_nm: T,
    /// The recovery supervisor.
    pub supervisor: SupervisorConfig<T>,
    /// The hitch offset d0 the kinematic law corrects for \[m\], or the estimator's starting
    /// value when `estimate_hitch_offset` (0: the paper's on-axle law; the dynamic model stays
    /// on-axle either way, the observer absorbs the rest).
    pub hitch_offset_m: T,
    /// Whether d0 is estimated online ([`hitch_estimator`](super::hitch_estimator); default true).
    pub estimate_hitch_offset: bool,
    /// Forgetting time constant T_f of the d0 estimator \[s\] (default 5).
    pub hitch_forgetting_s: T,
    /// The relative inertia error u the observer is designed for (docs/robust.md, §3.1): with
    /// u > 0 the observer runs at the bandwidth in (0, ω_o] that maximises the inner loop's
    /// worst-case decay rate over plants whose G = B̄ν⁻¹M̄1ν lies within ±u of the model's, at
    /// the configured period ([`observer_design`]). Default 0: ω_o as configured, as before.
    /// Must lie in [0, 1).
    pub inertia_uncertainty: T,
    /// Time constant T_a of the online estimate of m0, m1, I0, I1 \[s\] ([`inertia_adapter`](super::inertia_adapter),
    /// docs/robust.md §3.2): with T_a > 0 the inner loop uses the model with the estimated
    /// masses and inertias, learnt from the observer's innovation. Default 0: the nominal model,
    /// as before. Only with the controller's own observer (not through `step_estimated`).
    pub inertia_adaptation_s: T,
}

impl<T: Real> Default for RobustSettings<T> {
    /// ω_o = 50 rad/s, δ_max = τ_max = 1 N·m, the default supervisor, d0 estimated from 0 with
    /// T_f = 5 s.
    fn default() -> Self {
        Self {
            observer_bandwidth_radps: lit(50.0),
            disturbance_max_nm: lit(1.0),
            tau_max_nm: lit(1.0),
            supervisor: SupervisorConfig::default(),
            hitch_offset_m: T::zero(),
            estimate_hitch_offset: true,
            hitch_forgetting_s: lit(5.0),
            inertia_uncertainty: T::zero(),
            inertia_adaptation_s: T::zero(),
        }
    }
}

/// Every setting of the robust controller. The defaults ([`RobustConfig::paper`]) follow one
/// rule (docs/robust.md, §6) and are the same in every scenario and mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobustConfig<T> {
    /// The controller's nominal vehicle parameters (Table I); d0 must be 0.
    pub params: VehicleParams<T>,
    /// Kinematic gains of (18), Table II.
    pub kinematic_gains: KinematicGains<T>,
    /// Domain limits of the kinematic law.
    pub limits: DomainLimits<T>,
    /// Minimum reference speed [m/s].
    pub min_ref_speed_mps: T,
    /// Continuous-time velocity-loop gains K = diag(k_v0, k_ω0) [1/s] (Table II's 20, 20).
    pub k_velocity_per_s: [T; 2],
    /// The sample period h the controller is run at \[s\].
    pub period_s: T,
    /// Its own settings (observer, allocation limit, supervisor, hitch offset).
    pub settings: RobustSettings<T>,
}

impl<T: Real> RobustConfig<T> {
    /// The recommended configuration at sample period `period_s`: Table I/II where the paper has
    /// a value, ω_o = 50 rad/s, δ_max = τ_max = 1 N·m, the default supervisor.
    pub fn paper(period_s: T) -> Self {
        Self {
            params: VehicleParams::paper(),
            kinematic_gains: KinematicGains::default(),
            limits: DomainLimits::default(),
            min_ref_speed_mps: lit(1e-3),
            k_velocity_per_s: [lit(20.0), lit(20.0)],
            period_s,
            settings: RobustSettings::default(),
        }
    }

    /// The discrete velocity-loop gains K_d,i = (1 − e^(−K_i·h))/h [1/s]: with them the error
    /// ε = ν_c − ν of a held-acceleration step contracts by exactly e^(−K_i·h) per sample.
    pub fn velocity_gain(&self) -> Vector2<T> {
        let h = self.period_s;
        Vector2::new(self.k_velocity_per_s[0], self.k_velocity_per_s[1])
            .map(|k| (T::one() - (-k * h).exp()) / h)
    }

    /// The bandwidth the disturbance observer runs at [rad/s]: ω_o, or with
    /// `inertia_uncertainty` > 0 the one [`observer_design::bandwidth_for_inertia_uncertainty`]
    /// designs for it at `period_s` (ω_o itself wherever ω_o is already the best, as at 1 ms).
    pub fn observer_bandwidth_radps(&self) -> T {
        let kd = self.velocity_gain();
        observer_design::bandwidth_for_inertia_uncertainty(
            self.settings.observer_bandwidth_radps,
            [kd[0], kd[1]],
            self.period_s,
            self.settings.inertia_uncertainty,
        )
    }

    /// Checks every field.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the field; [`Error::OffAxleModel`] if d0 ≠ 0.
    pub fn validate(&self) -> Result<(), Error> {
        self.params.validate()?;
        if self.params.d0_m != T::zero() {
            return Err(Error::OffAxleModel);
        }
        let positive = |v: T| v.is_finite() && v > T::zero();
        let o = &self.settings;
        let checks = [
            ("k_velocity_per_s[0]", self.k_velocity_per_s[0]),
            ("k_velocity_per_s[1]", self.k_velocity_per_s[1]),
            ("observer_bandwidth_radps", o.observer_bandwidth_radps),
            ("disturbance_max_nm", o.disturbance_max_nm),
            ("tau_max_nm", o.tau_max_nm),
            ("period_s", self.period_s),
            ("hitch_forgetting_s", o.hitch_forgetting_s),
        ];
        if let Some((name, _)) = checks.iter().find(|(_, v)| !positive(*v)) {
            return Err(Error::InvalidParameter { name });
        }
        let u = o.inertia_uncertainty;
        if !(u.is_finite() && u >= T::zero() && u < T::one()) {
            return Err(Error::InvalidParameter { name: "inertia_uncertainty" });
        }
        let t_a = o.inertia_adaptation_s;
        if !(t_a.is_finite() && t_a >= T::zero()) {
            return Err(Error::InvalidParameter { name: "inertia_adaptation_s" });
        }
        let half_d1 = self.params.d1_m * lit(0.5);
        if !(o.hitch_offset_m.is_finite() && o.hitch_offset_m.abs() <= half_d1) {
            return Err(Error::InvalidParameter { name: "hitch_offset_m" });
        }
        o.supervisor.validate()
    }
}

//! The dynamic controllers: the feedback-linearizing FLDC (52) and the robust adaptive RAFLDC
//! (57) with the adaptive upper bounds (58), behind one [`Controller`] whose configuration is
//! immutable (`&self`) and whose adaptive state γ̂ is passed in and advanced by the caller.

use crate::dynamics::Reduced;
use crate::error::Error;
use crate::flat::FlatOutput;
use crate::jackknife::JackknifeGuard;
use crate::kinematic_law::{DomainLimits, KinematicGains, KinematicLaw, KinematicOutput};
use crate::kinematics::Trig;
use crate::math::Real;
use crate::math::{lit, mat_mul, sat_unit, signum0, spectral_norm_4x2, wrap_angle};
use crate::model::Model;
use crate::params::VehicleParams;
use crate::reference::{Direction, Reference, ReferenceConfig, ReferencePose};
use crate::{Configuration, Torque, Velocity};
use nalgebra::{Vector2, Vector4};

/// The robust term's switching function in (57).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(tag = "term", rename_all = "kebab-case", bound(deserialize = "T: Real + serde::Deserialize<'de>"))
)]
pub enum RobustTerm<T> {
    /// sgn(ε) componentwise, sgn(0) = 0: the printed law. It chatters in any sampled or
    /// fixed-step implementation and the adaptive laws integrate the chatter (ERRATA).
    Sign,
    /// sat(ε/φ) componentwise: the boundary layer the paper mentions after (67).
    BoundaryLayer {
        /// Boundary-layer width φ [same units as ε], default 0.05.
        phi: T,
    },
}

/// The boundary-layer width φ of `rafldc-sat`, 0.05 (the paper names a boundary layer after
/// (67) but gives no value).
pub const BOUNDARY_LAYER_PHI: f64 = 0.05;

/// Which dynamic controller.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(tag = "kind", rename_all = "kebab-case", bound(deserialize = "T: Real + serde::Deserialize<'de>"))
)]
pub enum ControllerKind<T> {
    /// FLDC (52): computed torque on the nominal model, no robust term.
    Fldc,
    /// RAFLDC (57)–(58).
    Rafldc {
        /// Adaptation gains β0..β3 of (58), Table II: 100, 1000, 1000, 90.
        beta: [T; 4],
        /// sgn or boundary layer.
        robust: RobustTerm<T>,
    },
}

impl<T: Real> ControllerKind<T> {
    /// The β of Table II.
    pub fn paper_beta() -> [T; 4] {
        [lit(100.0), lit(1000.0), lit(1000.0), lit(90.0)]
    }

    /// RAFLDC as printed: Table II β with sgn(ε).
    pub fn rafldc_sign() -> Self {
        ControllerKind::Rafldc { beta: Self::paper_beta(), robust: RobustTerm::Sign }
    }

    /// RAFLDC with Table II β and the boundary layer sat(ε/φ), φ = 0.05.
    pub fn rafldc_sat() -> Self {
        ControllerKind::Rafldc {
            beta: Self::paper_beta(),
            robust: RobustTerm::BoundaryLayer { phi: lit(BOUNDARY_LAYER_PHI) },
        }
    }
}

/// Complete controller configuration: the nominal model, the reference settings, the kinematic
/// law and the dynamic gain K = diag(k_u1, k_u2) of (52).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerConfig<T> {
    /// The controller's (nominal) vehicle parameters; d0 must be 0.
    pub params: VehicleParams<T>,
    /// Kinematic gains (18).
    pub kinematic_gains: KinematicGains<T>,
    /// Domain limits of the kinematic law.
    pub limits: DomainLimits<T>,
    /// Diagonal of K in (52), Table II: (20, 20).
    pub k_dynamic: [T; 2],
    /// FLDC or RAFLDC.
    pub kind: ControllerKind<T>,
    /// Minimum reference speed [m/s].
    pub min_ref_speed_mps: T,
}

impl<T: Real> ControllerConfig<T> {
    /// Checks every field: the parameters, an on-axle model, the kinematic law's gains and
    /// limits, the reference's minimum speed, positive K, non-negative β and a positive φ. The one
    /// implementation of these rules: [`Controller::new`] and every configuration file's
    /// validation call it.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the field; [`Error::OffAxleModel`] if d0 ≠ 0.
    pub fn validate(&self) -> Result<(), Error> {
        self.params.validate()?;
        if self.params.d0_m != T::zero() {
            return Err(Error::OffAxleModel);
        }
        let d = self.params.d1_m;
        KinematicLaw::new(self.kinematic_gains, self.limits, d)?;
        let mut reference = ReferenceConfig::new(d);
        reference.min_speed_mps = self.min_ref_speed_mps;
        reference.validate()?;
        let positive = |v: T| v.is_finite() && v > T::zero();
        if !positive(self.k_dynamic[0]) {
            return Err(Error::InvalidParameter { name: "k_dynamic[0]" });
        }
        if !positive(self.k_dynamic[1]) {
            return Err(Error::InvalidParameter { name: "k_dynamic[1]" });
        }
        if let ControllerKind::Rafldc { beta, robust } = self.kind {
            const NAMES: [&str; 4] = ["beta[0]", "beta[1]", "beta[2]", "beta[3]"];
            for (b, name) in beta.iter().zip(NAMES) {
                if !(b.is_finite() && *b >= T::zero()) {
                    return Err(Error::InvalidParameter { name });
                }
            }
            if let RobustTerm::BoundaryLayer { phi } = robust
                && !positive(phi)
            {
                return Err(Error::InvalidParameter { name: "phi" });
            }
        }
        Ok(())
    }

    /// The paper's configuration (Tables I and II) for the given kind.
    pub fn paper(kind: ControllerKind<T>) -> Self {
        Self {
            params: VehicleParams::paper(),
            kinematic_gains: KinematicGains::default(),
            limits: DomainLimits::default(),
            k_dynamic: [lit(20.0), lit(20.0)],
            kind,
            min_ref_speed_mps: lit(1e-3),
        }
    }
}

/// Every term of one controller update, for logging and inspection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlOutput<T> {
    /// The reference at this instant.
    pub reference: Reference<T>,
    /// The kinematic law's output (e, z, w, u_c, u̇_c, V1).
    pub kinematic: KinematicOutput<T>,
    /// ε = u_c − u (51).
    pub eps: Vector2<T>,
    /// Feedforward M2†u + M1†u̇_c + C† [N·m].
    pub tau_feedforward: Torque<T>,
    /// Feedback M1†Kε [N·m].
    pub tau_feedback: Torque<T>,
    /// Robust part M1†·sgn(ε)·ρ̂ (or sat(ε/φ)·ρ̂) [N·m]; zero for FLDC.
    pub tau_robust: Torque<T>,
    /// τ, the commanded wheel torques (before any actuator saturation) [N·m].
    pub tau: Torque<T>,
    /// ρ̂ = γ̂0 + γ̂1‖q‖ + γ̂2‖u‖² + γ̂3‖Ṡ‖‖u‖, the estimated bound of ‖δ2‖ (50).
    pub rho: T,
    /// The regressor (1, ‖q‖, ‖u‖², ‖Ṡ‖‖u‖) of (57)–(58).
    pub regressor: Vector4<T>,
    /// dγ̂/dt of (58); zero for FLDC.
    pub gamma_dot: Vector4<T>,
    /// ‖Ṡ‖, the spectral norm of dS/dt (ERRATA 4).
    pub s_dot_norm: T,
}

/// FLDC / RAFLDC on a flat-output reference `F`.
#[derive(Debug, Clone, Copy)]
pub struct Controller<T, F> {
    model: Model<T>,
    law: KinematicLaw<T>,
    reference: ReferenceConfig<T>,
    k: Vector2<T>,
    kind: ControllerKind<T>,
    flat: F,
    /// Jackknife protection, off unless [`Controller::with_jackknife_guard`] sets it.
    jackknife: Option<JackknifeGuard<T>>,
}

impl<T: Real, F: FlatOutput<T>> Controller<T, F> {
    /// The same controller tracking its flat output in `direction` (forward by default;
    /// reverse: u1r < 0, docs/reverse.md).
    pub fn with_direction(mut self, direction: Direction) -> Self {
        self.reference.direction = direction;
        self
    }

    /// The same controller with the hitch-angle governor `guard` between the kinematic law and
    /// the dynamic controller (docs/reverse.md, §3); `None` removes it.
    ///
    /// # Errors
    /// As [`JackknifeGuard::validate`].
    pub fn with_jackknife_guard(mut self, guard: Option<JackknifeGuard<T>>) -> Result<Self, Error> {
        if let Some(g) = &guard {
            g.validate()?;
        }
        self.jackknife = guard;
        Ok(self)
    }

    /// The direction the reference is tracked in.
    pub fn direction(&self) -> Direction {
        self.reference.direction
    }

    /// How the reference is generated from the flat output (trailer length, minimum speed,
    /// direction): with the flat output, all that a reference depends on.
    pub fn reference_config(&self) -> &ReferenceConfig<T> {
        &self.reference
    }

    /// Validates `config` and builds the controller.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the field; [`Error::OffAxleModel`] if d0 ≠ 0.
    pub fn new(config: ControllerConfig<T>, flat: F) -> Result<Self, Error> {
        config.validate()?;
        let model = Model::new(config.params)?;
        let law = KinematicLaw::new(config.kinematic_gains, config.limits, config.params.d1_m)?;
        let mut reference = ReferenceConfig::new(config.params.d1_m);
        reference.min_speed_mps = config.min_ref_speed_mps;
        Ok(Self {
            model,
            law,
            reference,
            k: Vector2::new(config.k_dynamic[0], config.k_dynamic[1]),
            kind: config.kind,
            flat,
            jackknife: None,
        })
    }

    /// The nominal model.
    pub fn model(&self) -> &Model<T> {
        &self.model
    }

    /// The flat output being tracked.
    pub fn flat(&self) -> &F {
        &self.flat
    }

    /// The controller kind.
    pub fn kind(&self) -> &ControllerKind<T> {
        &self.kind
    }

    /// The reference at `t_s`.
    ///
    /// # Errors
    /// As [`Reference::at`].
    #[inline(always)]
    pub fn reference(&self, t_s: T) -> Result<Reference<T>, Error> {
        Reference::at(&self.flat, t_s, &self.reference)
    }

    /// The reference at `t_s` without θ1r and θ0r ([`Reference::at_without_angles`]): what an
    /// update whose tracking error nobody reads needs (an RK4 step's midpoint stages). The
    /// update's torque and every other output are those of the full reference, to the bit.
    ///
    /// # Errors
    /// As [`Reference::at`].
    #[inline(always)]
    pub fn stage_reference(&self, t_s: T) -> Result<Reference<T>, Error> {
        Reference::at_without_angles(&self.flat, t_s, &self.reference)
    }

    /// The reference's pose at `t_s` ([`Reference::pose_at`]).
    ///
    /// # Errors
    /// As [`Reference::at`].
    #[inline(always)]
    pub fn reference_pose(&self, t_s: T) -> Result<ReferencePose<T>, Error> {
        Reference::pose_at(&self.flat, t_s, &self.reference)
    }

    /// One control update at time `t_s` on the measured q, u with adaptive estimates
    /// `gamma_hat`: (18) → u_c, u̇_c; (51) ε; (52) or (57) τ; (58) dγ̂/dt.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for non-finite inputs; the kinematic law's domain errors; the
    /// reference's errors.
    pub fn update(
        &self,
        t_s: T,
        q: &Configuration<T>,
        u: &Velocity<T>,
        gamma_hat: &Vector4<T>,
    ) -> Result<ControlOutput<T>, Error> {
        let reference = self.reference(t_s)?;
        self.update_with(&reference, q, &Trig::new(q), u, gamma_hat)
    }

    /// As [`Controller::update`] with the reference already evaluated (`reference` must be
    /// [`Controller::reference`] at the update's time) and the trigonometry of q shared with the
    /// caller (`trig` must be `Trig::new(q)`): an RK4 integrator evaluates the reference once for
    /// its two mid-step stages and the plant shares the sines and cosines of the state.
    ///
    /// # Errors
    /// As [`Controller::update`].
    #[inline(always)]
    pub fn update_with(
        &self,
        reference: &Reference<T>,
        q: &Configuration<T>,
        trig: &Trig<T>,
        u: &Velocity<T>,
        gamma_hat: &Vector4<T>,
    ) -> Result<ControlOutput<T>, Error> {
        if !gamma_hat.iter().all(|v| v.is_finite()) {
            return Err(Error::NonFinite { what: "gamma_hat" });
        }
        let reference = *reference;
        let mut kinematic = self.law.evaluate_trig(&reference, q, trig, u)?;
        if let Some(guard) = &self.jackknife {
            kinematic = guard.apply(&kinematic, q, trig, u, self.reference.d_m);
        }
        let trig = *trig;
        let reduced = Reduced::from_trig(&self.model, &trig, u)?;
        let eps = kinematic.u_c - u;
        // (52) with B̄⁻¹ taken out of each term: M2†u + M1†u̇_c + C† = B̄⁻¹(M̄2·u + M̄1·u̇_c + C̄)
        // and M1†Kε = B̄⁻¹(M̄1·Kε). One product by B̄⁻¹ per term, not the products M1†, M2†
        // and C† of (31) first.
        let b_inv = &reduced.bbar_inv;
        let generalized_ff =
            mat_mul(&reduced.m2bar, u) + mat_mul(&reduced.m1bar, &kinematic.du_c) + reduced.cbar;
        let tau_feedforward = mat_mul(b_inv, &generalized_ff);
        let tau_feedback = mat_mul(b_inv, &mat_mul(&reduced.m1bar, &self.k.component_mul(&eps)));
        // FLDC uses neither the regressor nor ‖Ṡ‖: they are evaluated for RAFLDC only (and are
        // zero in FLDC's output).
        let (rho, gamma_dot, tau_robust, regressor, s_dot_norm) = match self.kind {
            ControllerKind::Fldc => {
                (T::zero(), Vector4::zeros(), Torque::zeros(), Vector4::zeros(), T::zero())
            }
            ControllerKind::Rafldc { beta, robust } => {
                let s_dot_norm = spectral_norm_4x2(&reduced.s_dot);
                let q_wrapped = Configuration::new(q[0], q[1], wrap_angle(q[2]), wrap_angle(q[3]));
                let q_norm = q_wrapped.norm();
                let u_norm = u.norm();
                let regressor = Vector4::new(T::one(), q_norm, u_norm * u_norm, s_dot_norm * u_norm);
                let rho = gamma_hat.dot(&regressor);
                let direction = match robust {
                    RobustTerm::Sign => eps.map(signum0),
                    RobustTerm::BoundaryLayer { phi } => eps.map(|x| sat_unit(x / phi)),
                };
                let eps_norm = eps.norm();
                let gamma_dot = Vector4::from(beta).component_mul(&regressor) * eps_norm;
                let tau_robust = mat_mul(b_inv, &mat_mul(&reduced.m1bar, &direction)) * rho;
                (rho, gamma_dot, tau_robust, regressor, s_dot_norm)
            }
        };
        let tau = tau_feedforward + tau_feedback + tau_robust;
        if !tau.iter().all(|v| v.is_finite()) {
            return Err(Error::NonFinite { what: "torque command" });
        }
        Ok(ControlOutput {
            reference,
            kinematic,
            eps,
            tau_feedforward,
            tau_feedback,
            tau_robust,
            tau,
            rho,
            regressor,
            gamma_dot,
            s_dot_norm,
        })
    }
}

/// The sampled adaptive law: one forward-Euler step of (58) over `dt_s`,
/// γ̂ ← γ̂ + dt·dγ̂/dt (the one implementation of it: the sampled controller, the closed loops'
/// sampled mode and the stepper of externally closed loops all call it).
#[inline]
pub fn euler_estimates<T: Real>(gamma_hat: &mut Vector4<T>, gamma_dot: &Vector4<T>, dt_s: T) {
    *gamma_hat += gamma_dot * dt_s;
}

/// A controller sampled with period Ts for a real-time loop (Sec. VII.A: 33 ms): it owns γ̂ and
/// advances it once per update by forward Euler, γ̂ ← γ̂ + Ts·dγ̂/dt. An update that fails leaves
/// γ̂ untouched.
#[derive(Debug, Clone, Copy)]
pub struct SampledController<T, F> {
    controller: Controller<T, F>,
    gamma_hat: Vector4<T>,
    period_s: T,
}

impl<T: Real, F: FlatOutput<T>> SampledController<T, F> {
    /// Wraps `controller` with sampling period `period_s` and initial estimates `gamma_hat0`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a non-positive period or a non-finite γ̂(0).
    pub fn new(controller: Controller<T, F>, period_s: T, gamma_hat0: Vector4<T>) -> Result<Self, Error> {
        if !(period_s.is_finite() && period_s > T::zero()) {
            return Err(Error::InvalidParameter { name: "period_s" });
        }
        if !gamma_hat0.iter().all(|v| v.is_finite()) {
            return Err(Error::InvalidParameter { name: "gamma_hat0" });
        }
        Ok(Self { controller, gamma_hat: gamma_hat0, period_s })
    }

    /// One sampled update on a measured state at time `t_s`.
    ///
    /// # Errors
    /// As [`Controller::update`].
    pub fn step(&mut self, t_s: T, q: &Configuration<T>, u: &Velocity<T>) -> Result<ControlOutput<T>, Error> {
        let out = self.controller.update(t_s, q, u, &self.gamma_hat)?;
        euler_estimates(&mut self.gamma_hat, &out.gamma_dot, self.period_s);
        Ok(out)
    }

    /// The current estimates γ̂.
    pub fn gamma_hat(&self) -> &Vector4<T> {
        &self.gamma_hat
    }

    /// The sampling period \[s\].
    pub fn period_s(&self) -> T {
        self.period_s
    }

    /// The wrapped controller.
    pub fn controller(&self) -> &Controller<T, F> {
        &self.controller
    }
}

//! Torque allocation under the actuator limit with yaw priority.
//!
//! A wheel torque pair τ = (τ_r, τ_l) splits into a common part τ_c = (τ_r + τ_l)/2, which drives
//! the speed v0, and a differential part τ_δ = (τ_r − τ_l)/2, which drives the yaw rate ω0. When
//! the command does not fit |τ_r|, |τ_l| ≤ τ_max, clamping each wheel on its own (what the
//! actuator does) shrinks the differential part too, and the tractor loses the yaw torque that
//! keeps the hitch angle away from a jackknife. [`allocate_yaw_priority`] keeps τ_δ (up to τ_max)
//! and gives the common part only what is left: |τ_c| ≤ τ_max − |τ_δ|.

use crate::Torque;
use crate::math::{Real, lit};

/// The allocated torque and whether the command had to be changed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Allocation<T> {
    /// The torque to apply, |τ_r|, |τ_l| ≤ τ_max [N·m].
    pub tau: Torque<T>,
    /// Whether the command exceeded the limit (and was reshaped).
    pub limited: bool,
}

/// Fits `tau` into |τ_r|, |τ_l| ≤ `tau_max_nm` keeping the differential (yaw) part first.
/// A command that already fits is returned unchanged.
pub fn allocate_yaw_priority<T: Real>(tau: &Torque<T>, tau_max_nm: T) -> Allocation<T> {
    if tau[0].abs() <= tau_max_nm && tau[1].abs() <= tau_max_nm {
        return Allocation { tau: *tau, limited: false };
    }
    let half: T = lit(0.5);
    let common = (tau[0] + tau[1]) * half;
    let differential = ((tau[0] - tau[1]) * half).clamp(-tau_max_nm, tau_max_nm);
    let room = tau_max_nm - differential.abs();
    let common = common.clamp(-room, room);
    Allocation { tau: Torque::new(common + differential, common - differential), limited: true }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fitting_command_is_unchanged() {
        let a = allocate_yaw_priority(&Torque::<f64>::new(0.3, -0.9), 1.0);
        assert_eq!(a.tau, Torque::new(0.3, -0.9));
        assert!(!a.limited);
    }

    #[test]
    fn differential_part_is_kept() {
        // τ_c = 0.6, τ_δ = 0.7: per-wheel clamping would give (1, −0.1), τ_δ = 0.55.
        let a = allocate_yaw_priority(&Torque::<f64>::new(1.3, -0.1), 1.0);
        assert!(a.limited);
        assert!((a.tau[0] - a.tau[1] - 1.4).abs() < 1e-12);
        assert!(a.tau.iter().all(|t| t.abs() <= 1.0 + 1e-12));
        assert!((a.tau[0] + a.tau[1] - 0.6).abs() < 1e-12, "common part gets what is left: {:?}", a.tau);
    }

    #[test]
    fn huge_differential_is_clamped_to_the_limit() {
        let a = allocate_yaw_priority(&Torque::<f64>::new(50.0, -30.0), 1.0);
        assert_eq!(a.tau, Torque::new(1.0, -1.0));
    }
}

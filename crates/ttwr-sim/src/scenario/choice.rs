//! Which controller and which control mode a run uses.

use std::fmt;
use std::str::FromStr;
use ttwr_core::dynamic_control::{ControllerKind, RobustTerm};

use crate::error::SimError;
use crate::scenario::ControllerSpec;

/// The dynamic controller of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ControllerChoice {
    /// FLDC (52).
    Fldc,
    /// RAFLDC (57)–(58) as printed, with sgn(ε).
    Rafldc,
    /// RAFLDC with the boundary layer sat(ε/φ) (our named deviation from the printed law).
    RafldcSat,
    /// The recommended controller `robust` (not in the paper): disturbance observer, yaw-priority
    /// allocation and recovery supervisor on the paper's kinematic law (docs/robust.md).
    Robust,
}

impl ControllerChoice {
    /// Every controller, in report order.
    pub const ALL: [ControllerChoice; 4] = [
        ControllerChoice::Fldc,
        ControllerChoice::Rafldc,
        ControllerChoice::RafldcSat,
        ControllerChoice::Robust,
    ];

    /// The controller of a run that names none, on the command line and in Python: `robust`,
    /// the one that tracks every case study without jackknifing (docs/robust.md). The printed
    /// controllers are one flag away (`--controller fldc`, ...).
    pub const DEFAULT: ControllerChoice = ControllerChoice::Robust;

    /// The name used on the command line and in logs.
    pub fn name(&self) -> &'static str {
        match self {
            ControllerChoice::Fldc => "fldc",
            ControllerChoice::Rafldc => "rafldc",
            ControllerChoice::RafldcSat => "rafldc-sat",
            ControllerChoice::Robust => "robust",
        }
    }

    /// One line for `ttwr-sim controllers`: the equations it implements and what it assumes.
    pub fn summary(&self) -> &'static str {
        match self {
            ControllerChoice::Fldc => {
                "FLDC (52): computed torque on the nominal model; assumes the model is exact (no robust term)"
            }
            ControllerChoice::Rafldc => {
                "RAFLDC (57)-(58) as printed: sgn(eps) robust term with adaptive bounds; chatters, diverges when sampled"
            }
            ControllerChoice::RafldcSat => {
                "RAFLDC with the boundary layer sat(eps/phi), phi = 0.05 (deviation the paper mentions after (67))"
            }
            ControllerChoice::Robust => {
                "ours (docs/robust.md): kinematic law (18) + discrete disturbance observer, yaw-priority allocation, recovery supervisor, online d0"
            }
        }
    }

    /// The core controller kind with the scenario's β and φ. `robust` is not one of the paper's
    /// kinds: its paper-form counterpart is FLDC, whose reference and kinematic law it shares.
    pub fn kind(&self, spec: &ControllerSpec) -> ControllerKind<f64> {
        match self {
            ControllerChoice::Fldc | ControllerChoice::Robust => ControllerKind::Fldc,
            ControllerChoice::Rafldc => ControllerKind::Rafldc { beta: spec.beta, robust: RobustTerm::Sign },
            ControllerChoice::RafldcSat => ControllerKind::Rafldc {
                beta: spec.beta,
                robust: RobustTerm::BoundaryLayer { phi: spec.phi },
            },
        }
    }
}

impl FromStr for ControllerChoice {
    type Err = SimError;
    fn from_str(s: &str) -> Result<Self, SimError> {
        ControllerChoice::ALL
            .into_iter()
            .find(|c| c.name() == s)
            .ok_or_else(|| SimError::UnknownController(s.into()))
    }
}

impl fmt::Display for ControllerChoice {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// How the controller is connected to the plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Mode {
    /// Evaluated at every RK4 stage; γ̂ integrated with the plant.
    Continuous,
    /// Zero-order hold at the scenario's sample period; γ̂ advanced once per period.
    Sampled,
}

impl Mode {
    /// The name used on the command line and in logs.
    pub fn name(&self) -> &'static str {
        match self {
            Mode::Continuous => "continuous",
            Mode::Sampled => "sampled",
        }
    }
}

impl FromStr for Mode {
    type Err = SimError;
    fn from_str(s: &str) -> Result<Self, SimError> {
        match s {
            "continuous" => Ok(Mode::Continuous),
            "sampled" => Ok(Mode::Sampled),
            _ => Err(SimError::UnknownMode(s.into())),
        }
    }
}

impl fmt::Display for Mode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

//! The flat output a scenario tracks: the core's built-in [`Trajectory`] (a `Copy` value) or a
//! spline through waypoints ([`SplineSpec`], `kind = "spline"`), whose pieces live in a `Vec`
//! and are shared by the controllers of a run ([`ScenarioFlat`]).

use std::sync::Arc;

use serde::{Deserialize, Serialize};
use ttwr_core::flat::{Circle, Lemniscate, Line, PaperPath, Trajectory};
use ttwr_core::forward_reverse::{ForwardReverse, StopWindow};
use ttwr_core::reference::{Direction, ReferenceConfig};
use ttwr_core::s_curve::SCurve;
use ttwr_core::spline::{Piece, SpeedProfile, Spline, SplineError, Waypoint};
use ttwr_core::stop_and_go::Stop;

use crate::error::SimError;
use crate::scenario::ControllerSpec;
use crate::scenario::flat_output::{ScenarioFlat, VecSpline};

/// The `[trajectory]` table of a scenario: a table tagged by `kind` — `paper` (with `r`,
/// `period_s`, `scale_m`, each defaulting to Sec. VII.B), `circle`, `line`, `lemniscate`,
/// `s-curve`, `forward-reverse` with their fields, or `spline` ([`SplineSpec`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "TrajectoryTable", into = "TrajectoryTable")]
pub enum TrajectorySpec {
    /// One of the core's analytic flat outputs.
    Builtin(Trajectory<f64>),
    /// A spline through waypoints.
    Spline(SplineSpec),
}

impl Default for TrajectorySpec {
    fn default() -> Self {
        TrajectorySpec::Builtin(Trajectory::default())
    }
}

impl From<Trajectory<f64>> for TrajectorySpec {
    fn from(t: Trajectory<f64>) -> Self {
        TrajectorySpec::Builtin(t)
    }
}

/// The written form: the core's kinds and `spline` under one `kind` tag, so that an unknown kind
/// or field is refused by name whatever the format (TOML, JSON).
#[derive(Clone, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
enum TrajectoryTable {
    Paper(PaperPath<f64>),
    Circle(Circle<f64>),
    Line(Line<f64>),
    Lemniscate(Lemniscate<f64>),
    SCurve(SCurve<f64>),
    ForwardReverse(ForwardReverse<f64>),
    Spline(SplineSpec),
}

impl From<TrajectoryTable> for TrajectorySpec {
    fn from(t: TrajectoryTable) -> Self {
        match t {
            TrajectoryTable::Paper(p) => Trajectory::Paper(p).into(),
            TrajectoryTable::Circle(c) => Trajectory::Circle(c).into(),
            TrajectoryTable::Line(l) => Trajectory::Line(l).into(),
            TrajectoryTable::Lemniscate(l) => Trajectory::Lemniscate(l).into(),
            TrajectoryTable::SCurve(c) => Trajectory::SCurve(c).into(),
            TrajectoryTable::ForwardReverse(f) => Trajectory::ForwardReverse(f).into(),
            TrajectoryTable::Spline(s) => TrajectorySpec::Spline(s),
        }
    }
}

impl From<TrajectorySpec> for TrajectoryTable {
    fn from(t: TrajectorySpec) -> Self {
        match t {
            TrajectorySpec::Builtin(Trajectory::Paper(p)) => TrajectoryTable::Paper(p),
            TrajectorySpec::Builtin(Trajectory::Circle(c)) => TrajectoryTable::Circle(c),
            TrajectorySpec::Builtin(Trajectory::Line(l)) => TrajectoryTable::Line(l),
            TrajectorySpec::Builtin(Trajectory::Lemniscate(l)) => TrajectoryTable::Lemniscate(l),
            TrajectorySpec::Builtin(Trajectory::SCurve(c)) => TrajectoryTable::SCurve(c),
            TrajectorySpec::Builtin(Trajectory::ForwardReverse(f)) => TrajectoryTable::ForwardReverse(f),
            TrajectorySpec::Spline(s) => TrajectoryTable::Spline(s),
        }
    }
}

/// `kind = "spline"`: a C⁴ spline through waypoints ([`ttwr_core::spline`], docs/spline.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SplineSpec {
    /// Waypoints of the trailer point P1, each `[x_m, y_m]`, `[x_m, y_m, heading_rad]` or
    /// `[x_m, y_m, heading_rad, speed_mps]`.
    pub waypoints: Vec<Vec<f64>>,
    /// One time per waypoint \[s\] (a timed path), or absent: times from the speed profile.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub times_s: Option<Vec<f64>>,
    /// Indices of the waypoints where the reference stops (speed 0).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub stops: Vec<usize>,
    /// Cruise and largest speed [m/s] (0.05, about the paper path's).
    pub max_speed_mps: f64,
    /// Largest tangential acceleration [m/s²] (0.05).
    pub max_accel_mps2: f64,
    /// Largest curvature [1/m]; absent: tan(`controller.max_abs_psi_rad`)/`controller.params.d1_m`,
    /// what the hitch-angle limit allows.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_curvature_1pm: Option<f64>,
    /// Smallest speed away from stops [m/s]; absent: `controller.min_ref_speed_mps`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_speed_mps: Option<f64>,
    /// Below this speed, around each stop, the reference is the stop's pose at rest [m/s]
    /// (the stop-and-go hold, docs/spline.md §8); absent: [`DEFAULT_HOLD_SPEED_MPS`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hold_speed_mps: Option<f64>,
}

/// The hold speed of a spline's stops when `hold_speed_mps` is absent [m/s] (as
/// `forward-reverse`'s).
pub const DEFAULT_HOLD_SPEED_MPS: f64 = 0.005;

/// The most stops a spline scenario may declare (the stop-and-go controller's fixed capacity).
pub const MAX_STOPS: usize = 16;

impl Default for SplineSpec {
    fn default() -> Self {
        Self {
            waypoints: Vec::new(),
            times_s: None,
            stops: Vec::new(),
            max_speed_mps: 0.05,
            max_accel_mps2: 0.05,
            max_curvature_1pm: None,
            min_speed_mps: None,
            hold_speed_mps: None,
        }
    }
}

impl SplineSpec {
    /// The speed profile, the unset limits taken from the controller's model and law.
    pub fn profile(&self, controller: &ControllerSpec) -> SpeedProfile<f64> {
        SpeedProfile {
            max_speed_mps: self.max_speed_mps,
            max_accel_mps2: self.max_accel_mps2,
            max_curvature_1pm: self.max_curvature_1pm.unwrap_or_else(|| {
                SpeedProfile::hitch_curvature_limit(controller.params.d1_m, controller.max_abs_psi_rad)
            }),
            min_speed_mps: self.min_speed_mps.unwrap_or(controller.min_ref_speed_mps),
        }
    }

    /// Builds the spline.
    ///
    /// # Errors
    /// [`SimError::InvalidScenario`] naming the field (`trajectory.waypoints`, `trajectory.stops`,
    /// `trajectory.times_s`, a profile field) and, from the core, the waypoint or segment.
    pub fn build(&self, controller: &ControllerSpec) -> Result<VecSpline, SimError> {
        let mut waypoints = Vec::with_capacity(self.waypoints.len());
        for (i, row) in self.waypoints.iter().enumerate() {
            let (x_m, y_m, heading_rad, speed_mps) = match row.as_slice() {
                [x, y] => (*x, *y, None, None),
                [x, y, h] => (*x, *y, Some(*h), None),
                [x, y, h, v] => (*x, *y, Some(*h), Some(*v)),
                _ => {
                    return Err(SimError::invalid(
                        &format!("trajectory.waypoints[{i}]"),
                        "expected [x_m, y_m], [x_m, y_m, heading_rad] or [x_m, y_m, heading_rad, speed_mps]",
                    ));
                }
            };
            waypoints.push(Waypoint { x_m, y_m, heading_rad, speed_mps, stop: false });
        }
        for &i in &self.stops {
            let Some(w) = waypoints.get_mut(i) else {
                return Err(SimError::invalid(
                    "trajectory.stops",
                    &format!("waypoint index {i} is beyond the {} waypoints", self.waypoints.len()),
                ));
            };
            w.stop = true;
        }
        let n = waypoints.len();
        let storage = vec![Piece::default(); n.saturating_sub(1)];
        let mut scratch = vec![0.0; 2 * n];
        Spline::new(&waypoints, self.times_s.as_deref(), &self.profile(controller), storage, &mut scratch)
            .map_err(|e| SimError::invalid(&format!("trajectory.{}", spline_field(&e)), &e.to_string()))
    }
}

impl SplineSpec {
    /// Builds the spline once to check it, and that it lasts the run: past its last waypoint the
    /// reference would be the quartic continuation of its end, not a path anyone asked for.
    ///
    /// # Errors
    /// As [`SplineSpec::build`]; `duration_s` longer than the spline.
    pub fn validate(&self, controller: &ControllerSpec, duration_s: f64) -> Result<(), SimError> {
        let spline = self.build(controller)?;
        if !self.stops.is_empty() {
            self.stops_of(&spline, controller, Direction::Forward)?;
        }
        if duration_s > spline.end_s() + 1e-9 {
            return Err(SimError::invalid(
                "duration_s",
                &format!("must not exceed the spline's last waypoint time, {:.6} s", spline.end_s()),
            ));
        }
        Ok(())
    }
}

impl SplineSpec {
    /// The stops of the built `spline` with their windows and the direction after each, the
    /// first segment driven in `initial` direction (docs/spline.md §8).
    ///
    /// # Errors
    /// [`SimError::InvalidScenario`]: more than [`MAX_STOPS`] stops (`trajectory.stops`), a hold
    /// speed not above the minimum reference speed or not below `max_speed_mps`
    /// (`trajectory.hold_speed_mps`).
    pub fn stops_of(
        &self,
        spline: &VecSpline,
        controller: &ControllerSpec,
        initial: Direction,
    ) -> Result<Vec<Stop<f64>>, SimError> {
        if self.stops.len() > MAX_STOPS {
            return Err(SimError::invalid(
                "trajectory.stops",
                &format!("at most {MAX_STOPS} stops, {} given", self.stops.len()),
            ));
        }
        let hold = self.hold_speed_mps.unwrap_or(DEFAULT_HOLD_SPEED_MPS);
        if !(hold.is_finite() && hold < self.max_speed_mps) {
            return Err(SimError::invalid("trajectory.hold_speed_mps", "must be below max_speed_mps"));
        }
        let mut cfg = ReferenceConfig::new(controller.params.d1_m);
        cfg.min_speed_mps = controller.min_ref_speed_mps;
        cfg.direction = initial;
        let rest = StopWindow { start_s: 0.0, end_s: 0.0, x_m: 0.0, y_m: 0.0, th1_rad: 0.0, psi_rad: 0.0 };
        let mut out = vec![Stop { window: rest, after: initial }; self.stops.len()];
        let count = spline.stop_windows(hold, &cfg, &mut out).map_err(|e| {
            let field =
                if matches!(e, SplineError::HoldSpeedNotReached { .. } | SplineError::InvalidHoldSpeed) {
                    "trajectory.hold_speed_mps"
                } else {
                    "trajectory.stops"
                };
            SimError::invalid(field, &e.to_string())
        })?;
        out.truncate(count);
        Ok(out)
    }
}

/// The scenario field a spline refusal is about.
fn spline_field(e: &ttwr_core::spline::SplineError) -> &'static str {
    use ttwr_core::spline::SplineError as E;
    match e {
        E::InvalidProfile { field } => field,
        E::TimesLength { .. } | E::TimesNotIncreasing { .. } => "times_s",
        E::ConsecutiveStops { .. } => "stops",
        _ => "waypoints",
    }
}

impl TrajectorySpec {
    /// The flat output, built and checked (a spline against its profile; the unset limits from
    /// `controller`).
    ///
    /// # Errors
    /// [`SimError::InvalidScenario`] naming the field.
    pub fn flat(&self, controller: &ControllerSpec) -> Result<ScenarioFlat, SimError> {
        match self {
            TrajectorySpec::Builtin(t) => Ok(ScenarioFlat::Builtin(*t)),
            TrajectorySpec::Spline(s) => Ok(ScenarioFlat::Spline(Arc::new(s.build(controller)?))),
        }
    }
}

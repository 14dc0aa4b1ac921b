//! A parking problem as a TOML document (`[plan]`: the chain, start, bay, obstacles, limits;
//! `[track]`: how the plan is driven), for `ttwr-sim plan FILE` and `ttwr.plan(...)`; the planner
//! is `ttwr_core::plan` (docs/planner.md). Configuration only.
//!
//! ```toml
//! [plan]
//! name = "my-bay"
//! trailers = 2
//! start = { x_m = 0.05, y_m = 0.6, heading_rad = 0.0 }     # the last trailer's axle, chain straight
//! goal = { x_m = 0.0, y_m = 0.07, heading_rad = 1.5708 }   # the bay: the last axle, chain straight
//! obstacles = [ { vertices = [[-0.46, 0.0], [-0.21, 0.0], [-0.21, 0.3], [-0.46, 0.3]] } ]
//! [plan.limits]
//! max_abs_hitch_rad = 0.8   # every hitch, along the whole path
//! clearance_m = 0.05        # every footprint from every obstacle
//! max_expansions = 30000    # the search budget
//! [track]
//! speed_mps = 0.05          # cruise speed of the last axle
//! ```

use serde::{Deserialize, Serialize};
use ttwr_core::plan::{BayPose, ChainPose, ConvexPolygon, PlanProblem};

use crate::error::SimError;
use crate::scenario::choice::ControllerChoice;
use crate::scenario::name::validate_name;

/// What drives a plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlanDriver {
    /// The chain's LQ law on the plan's segments (any N).
    ChainLq,
    /// A single-trailer controller on the plan as a spline with stops (one trailer).
    Single(ControllerChoice),
}

/// A whole plan file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanFile {
    /// What to plan.
    pub plan: PlanSpec,
    /// How the plan is driven.
    #[serde(default)]
    pub track: TrackSpec,
}

/// The planning problem.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanSpec {
    /// Name (file names and logs).
    #[serde(default = "default_name")]
    pub name: String,
    /// N, 1 to 3 copies of the paper's trailer.
    pub trailers: usize,
    /// The start, at rest.
    pub start: StartSpec,
    /// The bay.
    pub goal: GoalSpec,
    /// Convex polygons the chain keeps clear of.
    #[serde(default)]
    pub obstacles: Vec<ObstacleSpec>,
    /// The limits and the search budget; each absent one takes the planner's default.
    #[serde(default)]
    pub limits: LimitsSpec,
}

fn default_name() -> String {
    "plan".to_owned()
}

/// The start: the last trailer's axle midpoint and heading and the hitch angles (absent: 0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartSpec {
    /// x of P_N \[m\].
    pub x_m: f64,
    /// y of P_N \[m\].
    pub y_m: f64,
    /// θ_N \[rad\].
    pub heading_rad: f64,
    /// ψ_1 … ψ_N \[rad\] (a steady state of the search's curvatures; straight by default).
    #[serde(default)]
    pub hitch_rad: Vec<f64>,
}

/// The bay: the last trailer's axle midpoint and heading with the chain straight.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GoalSpec {
    /// x of P_N \[m\].
    pub x_m: f64,
    /// y of P_N \[m\].
    pub y_m: f64,
    /// θ_N \[rad\].
    pub heading_rad: f64,
}

/// A convex polygon, its vertices in order (either turn).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSpec {
    /// (x, y) \[m\] of each vertex.
    pub vertices: Vec<[f64; 2]>,
}

/// The plan's limits.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsSpec {
    /// The largest |ψ_i| on the path \[rad\] (default 0.8).
    pub max_abs_hitch_rad: Option<f64>,
    /// The smallest footprint–obstacle distance \[m\] (default 0.05).
    pub clearance_m: Option<f64>,
    /// The search budget in expanded states (default 30,000).
    pub max_expansions: Option<usize>,
}

/// How a plan is driven: each segment from rest to rest at `speed_mps` with `ramp_s` ramps, a
/// `dwell_s` stop at each cusp, `lead_s` at rest before the first and `settle_s` after the last.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackSpec {
    /// Cruise speed of the last axle [m/s].
    pub speed_mps: f64,
    /// Each acceleration and braking \[s\].
    pub ramp_s: f64,
    /// At rest at each cusp \[s\].
    pub dwell_s: f64,
    /// At rest before the first segment \[s\].
    pub lead_s: f64,
    /// At rest after the last \[s\].
    pub settle_s: f64,
    /// The law that drives the plan: `chain-lq` (any N), or for one trailer a single-trailer
    /// controller through the plan as a spline with stops (`robust`, `fldc`, `rafldc`,
    /// `rafldc-sat`); absent: `robust` for one trailer, `chain-lq` for more.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub controller: Option<String>,
}

impl Default for TrackSpec {
    fn default() -> Self {
        Self { speed_mps: 0.05, ramp_s: 2.0, dwell_s: 1.0, lead_s: 1.0, settle_s: 3.0, controller: None }
    }
}

impl PlanFile {
    /// Parses and validates a plan file's text.
    ///
    /// # Errors
    /// [`SimError::Toml`] naming the line, [`SimError::InvalidScenario`] naming the field.
    pub fn from_toml(text: &str) -> Result<Self, SimError> {
        let f: PlanFile = toml::from_str(text).map_err(|e| SimError::toml(text, &e))?;
        f.validate()?;
        Ok(f)
    }

    /// The file as TOML.
    ///
    /// # Errors
    /// Only if serialization fails.
    pub fn to_toml(&self) -> Result<String, SimError> {
        toml::to_string(self).map_err(|e| SimError::Toml(e.to_string()))
    }

    /// Checks what the planner does not: the name, the hitch list, the track's numbers. The
    /// problem itself is validated by the planner (its errors name the field).
    ///
    /// # Errors
    /// [`SimError::InvalidScenario`] naming the field.
    pub fn validate(&self) -> Result<(), SimError> {
        validate_name(&self.plan.name).map_err(|e| match e {
            SimError::InvalidScenario { reason, .. } => SimError::invalid("plan.name", &reason),
            other => other,
        })?;
        if self.plan.start.hitch_rad.len() > 3 {
            return Err(SimError::invalid(
                "plan.start.hitch_rad",
                "at most 3 hitch angles (1 to 3 trailers)",
            ));
        }
        let t = &self.track;
        self.driver()?;
        for (field, v) in [("track.speed_mps", t.speed_mps), ("track.ramp_s", t.ramp_s)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(SimError::invalid(field, "must be finite and positive"));
            }
        }
        for (field, v) in
            [("track.dwell_s", t.dwell_s), ("track.lead_s", t.lead_s), ("track.settle_s", t.settle_s)]
        {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SimError::invalid(field, "must be finite and non-negative"));
            }
        }
        Ok(())
    }

    /// The law that drives the plan (`track.controller`, or the default for N).
    ///
    /// # Errors
    /// [`SimError::InvalidScenario`] (`track.controller`) for an unknown name or a single-trailer
    /// controller asked to drive more than one trailer.
    pub fn driver(&self) -> Result<PlanDriver, SimError> {
        let one = self.plan.trailers == 1;
        match self.track.controller.as_deref() {
            None if one => Ok(PlanDriver::Single(ControllerChoice::Robust)),
            None | Some("chain-lq") => Ok(PlanDriver::ChainLq),
            Some(name) => match name.parse::<ControllerChoice>() {
                Ok(choice) if one => Ok(PlanDriver::Single(choice)),
                Ok(_) => Err(SimError::invalid(
                    "track.controller",
                    &format!("{name} drives one trailer; {} trailers need chain-lq", self.plan.trailers),
                )),
                Err(_) => Err(SimError::invalid(
                    "track.controller",
                    &format!(
                        "unknown controller `{name}`: expected chain-lq, robust, fldc, rafldc or rafldc-sat"
                    ),
                )),
            },
        }
    }

    /// The planner's problem: the paper's chain and footprints, this file's start, bay,
    /// obstacles and limits (the rest at the planner's defaults).
    pub fn problem(&self) -> PlanProblem {
        let p = &self.plan;
        let mut hitch_rad = [0.0; 3];
        for (h, v) in hitch_rad.iter_mut().zip(&p.start.hitch_rad) {
            *h = *v;
        }
        let start =
            ChainPose { x_m: p.start.x_m, y_m: p.start.y_m, heading_rad: p.start.heading_rad, hitch_rad };
        let goal = BayPose { x_m: p.goal.x_m, y_m: p.goal.y_m, heading_rad: p.goal.heading_rad };
        let obstacles = p.obstacles.iter().map(|o| ConvexPolygon::new(o.vertices.clone())).collect();
        let mut problem = PlanProblem::new(p.trailers, start, goal, obstacles);
        if let Some(v) = p.limits.max_abs_hitch_rad {
            problem.limits.max_abs_hitch_rad = v;
        }
        if let Some(v) = p.limits.clearance_m {
            problem.limits.clearance_m = v;
        }
        if let Some(v) = p.limits.max_expansions {
            problem.limits.max_expansions = v;
        }
        problem
    }

    /// A file for `problem` (as the built-ins are written), with the default track.
    pub fn from_problem(name: &str, problem: &PlanProblem) -> Self {
        let n = problem.trailers.min(3);
        PlanFile {
            plan: PlanSpec {
                name: name.to_owned(),
                trailers: problem.trailers,
                start: StartSpec {
                    x_m: problem.start.x_m,
                    y_m: problem.start.y_m,
                    heading_rad: problem.start.heading_rad,
                    hitch_rad: problem.start.hitch_rad[..n].to_vec(),
                },
                goal: GoalSpec {
                    x_m: problem.goal.x_m,
                    y_m: problem.goal.y_m,
                    heading_rad: problem.goal.heading_rad,
                },
                obstacles: problem
                    .obstacles
                    .iter()
                    .map(|o| ObstacleSpec { vertices: o.vertices.clone() })
                    .collect(),
                limits: LimitsSpec {
                    max_abs_hitch_rad: Some(problem.limits.max_abs_hitch_rad),
                    clearance_m: Some(problem.limits.clearance_m),
                    max_expansions: Some(problem.limits.max_expansions),
                },
            },
            track: TrackSpec::default(),
        }
    }
}

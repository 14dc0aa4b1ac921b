//! The N-trailer vehicle's scenario ([`ChainScenario`]): a tractor towing N copies of the
//! paper's trailer along a path of the last trailer (docs/ntrailer.md). Configuration only; its
//! runs are [`crate::ntrailer`].

use serde::Serialize;
use ttwr_core::flat::FlatOutput;
use ttwr_core::ntrailer::MAX_TRAILERS;
use ttwr_core::ntrailer::flat::ChainPath;
use ttwr_core::ntrailer::flat::FlatJet;
use ttwr_core::ntrailer::segments::Segments;
use ttwr_core::ntrailer::timed_path::{RestToRest, TimedPath};
use ttwr_core::plan::SegmentPath;
use ttwr_core::reference::Direction;
use ttwr_core::s_curve::SCurve;

use crate::error::SimError;

/// A run of a tractor with `trailers` copies of the paper's trailer.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainScenario {
    /// Name (file names and logs).
    pub name: String,
    /// One line on what it shows.
    pub description: String,
    /// N, 1…5.
    pub trailers: usize,
    /// The last trailer's reference.
    pub track: ChainTrack,
    /// The tracking law.
    pub controller: ChainLawKind,
    /// Duration \[s\].
    pub duration_s: f64,
    /// RK4 step \[s\].
    pub dt_s: f64,
    /// The controller's period in sampled mode \[s\] (a whole multiple of `dt_s`).
    pub sample_period_s: f64,
    /// Per-wheel torque saturation [N·m]; none if absent.
    pub tau_max_nm: Option<f64>,
    /// The start: the reference at t = 0 displaced by (dx \[m\], dy \[m\], dθ0 \[rad\], dθ_N \[rad\]).
    pub initial_offset: [f64; 4],
    /// The plant's masses over the controller's (1 = nominal).
    pub plant_mass_factor: f64,
    /// Period of the 3D-view and chain messages in the MCAP log \[s\].
    pub viz_period_s: f64,
    /// The summary's tail window: the RMS lateral error over the last `tail_s` \[s\].
    pub tail_s: f64,
}

/// What the last trailer tracks.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum ChainTrack {
    /// A flat output in time through the flatness map, driven in `direction`.
    Path {
        /// P_N(t).
        path: ChainPath<f64>,
        /// Forward or reverse.
        direction: Direction,
    },
    /// An S-shaped manoeuvre in the longitudinal distance λ (`path.speed_mps` = 1, lead-in in
    /// metres) driven from rest to rest: a parking manoeuvre that stops in its bay.
    RestToRest {
        /// P_N(λ).
        path: SCurve<f64>,
        /// λ(t).
        time_law: RestToRest<f64>,
        /// Forward or reverse.
        direction: Direction,
    },
    /// A plan's segments (`ttwr_core::plan`), each driven from rest to rest, joined at stops
    /// and cusps (`ttwr_core::ntrailer::segments`).
    Segments {
        /// The segments in time order.
        #[serde(serialize_with = "serialize_segments")]
        segments: Vec<TimedPath<f64, SegmentPath>>,
    },
}

/// A plan's segments in a log's metadata: each one's direction, length and motion times (the
/// path itself is the plan's, in its own log).
fn serialize_segments<S: serde::Serializer>(
    segments: &[TimedPath<f64, SegmentPath>],
    serializer: S,
) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeSeq;
    let mut seq = serializer.serialize_seq(Some(segments.len()))?;
    for seg in segments {
        seq.serialize_element(&serde_json::json!({
            "direction": seg.direction,
            "length_m": seg.time_law.length,
            "start_s": seg.time_law.start_s,
            "end_s": seg.time_law.end_s(),
        }))?;
    }
    seq.end()
}

impl ChainTrack {
    /// The direction of motion.
    pub fn direction(&self) -> Direction {
        match self {
            ChainTrack::Path { direction, .. } | ChainTrack::RestToRest { direction, .. } => *direction,
            ChainTrack::Segments { segments } => segments.first().map_or(Direction::Forward, |s| s.direction),
        }
    }

    /// The last trailer's reference position at `t_s` (for drawing the path) \[m\].
    pub fn point(&self, t_s: f64) -> (f64, f64) {
        let f = match self {
            ChainTrack::Path { path, .. } => path.sample(t_s),
            ChainTrack::RestToRest { path, time_law, .. } => path.sample(time_law.at(t_s).0),
            ChainTrack::Segments { segments } => {
                return Segments { segments }.segment_at(t_s).map_or((0.0, 0.0), |s| {
                    let (x, y) = s.path.jet(s.start + s.time_law.at(t_s).0, 1);
                    (x.value(), y.value())
                });
            }
        };
        (f.x[0], f.y[0])
    }

    /// The S-curve's timed path (for the core's reference source).
    pub fn timed(
        path: SCurve<f64>,
        time_law: RestToRest<f64>,
        direction: Direction,
    ) -> TimedPath<f64, SCurve<f64>> {
        TimedPath { path, start: 0.0, time_law, direction }
    }
}

/// The chain's tracking laws (docs/ntrailer.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ChainLawKind {
    /// `chain-cascade`: flatness map to the tractor, Lyapunov tractor law, computed torque;
    /// forward only.
    ChainCascade,
    /// `chain-lq`: an LQ law on the whole chain scheduled on the reference, both directions.
    ChainLq,
}

impl ChainLawKind {
    /// Every law, in report order.
    pub const ALL: [ChainLawKind; 2] = [ChainLawKind::ChainCascade, ChainLawKind::ChainLq];

    /// The CLI and summary name.
    pub fn name(self) -> &'static str {
        match self {
            ChainLawKind::ChainCascade => "chain-cascade",
            ChainLawKind::ChainLq => "chain-lq",
        }
    }

    /// The law of a name, `None` for another.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// The law of a name; another name is an error that names it and the laws, for the
    /// boundary to prefix with its option (`invalid --controller …`, `invalid controller …`).
    ///
    /// # Errors
    /// `` `NAME`: an N-trailer scenario takes chain-cascade or chain-lq ``.
    pub fn parse(name: &str) -> Result<Self, String> {
        Self::from_name(name).ok_or_else(|| {
            let laws: Vec<&str> = Self::ALL.iter().map(|k| k.name()).collect();
            format!("`{name}`: an N-trailer scenario takes {}", laws.join(" or "))
        })
    }
}

impl ChainScenario {
    /// Checks every field.
    ///
    /// # Errors
    /// [`SimError::InvalidScenario`] naming the field.
    pub fn validate(&self) -> Result<(), SimError> {
        if !(1..=MAX_TRAILERS).contains(&self.trailers) {
            return Err(SimError::invalid("trailers", "must be 1 to 5"));
        }
        let positive = |field: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(SimError::invalid(field, "must be finite and positive"))
            }
        };
        positive("duration_s", self.duration_s)?;
        positive("dt_s", self.dt_s)?;
        positive("sample_period_s", self.sample_period_s)?;
        positive("plant_mass_factor", self.plant_mass_factor)?;
        positive("viz_period_s", self.viz_period_s)?;
        positive("tail_s", self.tail_s)?;
        if self.controller == ChainLawKind::ChainCascade
            && !matches!(self.track, ChainTrack::Path { direction: Direction::Forward, .. })
        {
            return Err(SimError::invalid(
                "controller",
                "chain-cascade tracks a path forward in time only: this track needs chain-lq",
            ));
        }
        if let Some(t) = self.tau_max_nm {
            positive("tau_max_nm", t)?;
        }
        let ratio = self.sample_period_s / self.dt_s;
        if (ratio - ratio.round()).abs() > 1e-9 * ratio.max(1.0) {
            return Err(SimError::invalid("sample_period_s", "must be a whole multiple of dt_s"));
        }
        if !self.initial_offset.iter().all(|v| v.is_finite()) {
            return Err(SimError::invalid("initial_offset", "must be finite"));
        }
        match &self.track {
            ChainTrack::Path { path, .. } => {
                path.validate().map_err(|e| SimError::invalid("track.path", &e.to_string()))
            }
            ChainTrack::RestToRest { path, time_law, direction } => {
                path.validate().map_err(|e| SimError::invalid("track.path", &e.to_string()))?;
                if self.trailers > 2 {
                    return Err(SimError::invalid("track", "the S-curve is C4: for one or two trailers"));
                }
                ChainTrack::timed(*path, *time_law, *direction)
                    .validate()
                    .map_err(|e| SimError::invalid("track.time_law", &e.to_string()))
            }
            ChainTrack::Segments { segments } => {
                if self.trailers > 3 {
                    return Err(SimError::invalid(
                        "track",
                        "a plan's segments are for one to three trailers",
                    ));
                }
                Segments { segments }
                    .validate()
                    .map_err(|e| SimError::invalid("track.segments", &e.to_string()))
            }
        }
    }

    /// The number of RK4 steps of the run.
    pub fn steps(&self) -> u64 {
        (self.duration_s / self.dt_s).round() as u64
    }
}

//! When each segment of a plan moves: one rest-to-rest time law per segment, shared by the
//! chain's and the single-trailer's drive of a plan.

use ttwr_core::ntrailer::timed_path::RestToRest;
use ttwr_core::plan::Plan;

use crate::scenario::TrackSpec;

/// Each segment's rest-to-rest time law at `track`'s speed and ramps, the first starting at
/// `start_s`, each next one `dwell_s` after the previous stopped.
pub(super) fn time_laws(plan: &Plan, track: &TrackSpec, start_s: f64, dwell_s: f64) -> Vec<RestToRest<f64>> {
    let mut start_s = start_s;
    plan.segments
        .iter()
        .map(|seg| {
            let law = RestToRest {
                start_s,
                length: seg.length_m,
                rate_per_s: track.speed_mps,
                ramp_s: track.ramp_s,
            };
            start_s = law.end_s() + dwell_s;
            law
        })
        .collect()
}

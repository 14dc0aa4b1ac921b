//! A one-trailer plan as the single-trailer simulator's reference: the plan's last axle (the
//! trailer's P1) sampled every 2 cm into a timed spline with a stop at the start, at each cusp
//! and at the bay (`SplineSpec`: positions, directions of motion, speeds and times from the
//! same rest-to-rest time law), tracked through its stops by the stop-and-go controllers.

use ttwr_core::plan::Plan;
use ttwr_core::reference::Direction;

use super::schedule::time_laws;
use crate::scenario::{Initial, PlanFile, Scenario, SplineSpec, TrajectorySpec};

/// The spacing of the spline's waypoints in time \[s\] (2 cm at 5 cm/s): equal steps keep the
/// spline's knot derivatives, estimated from the neighbouring knots, well conditioned near the
/// stops, where equal steps in distance would bunch the times up.
const WAYPOINT_STEP_S: f64 = 0.4;

/// The single-trailer scenario that drives the one-trailer `plan` as `file.track` says (no dwell
/// at a cusp: the spline's stop is an instant, the stop-and-go hold spans it), from the plan's
/// start at rest, |τ| ≤ 1 N·m, ending at the bay's stop.
pub fn single_trailer_scenario(file: &PlanFile, plan: &Plan) -> Scenario {
    let t = &file.track;
    let mut waypoints: Vec<Vec<f64>> = Vec::new();
    let mut times: Vec<f64> = Vec::new();
    let mut stops: Vec<usize> = Vec::new();
    // The spline's knot times start at 0 (the plan's start is the first knot), and a cusp is
    // one knot: no dwell.
    for (k, (seg, law)) in plan.segments.iter().zip(time_laws(plan, t, 0.0, 0.0)).enumerate() {
        let flip = if seg.direction == Direction::Reverse { core::f64::consts::PI } else { 0.0 };
        let span_s = law.end_s() - law.start_s;
        let count = (span_s / WAYPOINT_STEP_S).ceil().max(1.0) as usize;
        // The first segment's start, then every sample after it: a cusp is the previous end.
        for i in usize::from(k > 0)..=count {
            let time = if i == count { law.end_s() } else { law.start_s + span_s * i as f64 / count as f64 };
            let s_m = law.at(time).0;
            let pose = seg.path().pose(s_m);
            let at_rest = i == 0 || i == count;
            if at_rest {
                stops.push(waypoints.len());
                waypoints.push(vec![pose.x_m, pose.y_m]);
            } else {
                let motion = ttwr_core::math::wrap_angle(pose.heading_rad + flip);
                waypoints.push(vec![pose.x_m, pose.y_m, motion, law.at(time).1]);
            }
            times.push(time);
        }
    }
    let first = plan.segments.first();
    let direction = first.map_or(Direction::Forward, |s| s.direction);
    let q0 = plan.dense(1.0).first().map_or([0.0; 4], |d| [d.q[0], d.q[1], d.q[2], d.q[3]]);
    // A spline scenario ends at its last knot (the bay's stop; its hold spans the last few
    // seconds of the braking), on a whole plant step.
    let dt_s = 0.001;
    let end_s = (times.last().copied().unwrap_or(0.0) / dt_s).floor() * dt_s;
    let mut scenario = Scenario {
        name: file.plan.name.clone(),
        description: format!(
            "A one-trailer plan of {} segment(s) as a timed spline with stops.",
            plan.segments.len()
        ),
        trajectory: TrajectorySpec::Spline(SplineSpec {
            waypoints,
            times_s: Some(times),
            stops,
            // A bound only (the times are given): the interpolation may exceed the cruise by a hair.
            max_speed_mps: 1.05 * t.speed_mps,
            ..SplineSpec::default()
        }),
        direction,
        duration_s: end_s,
        dt_s,
        initial: Initial { q: q0, u: [0.0, 0.0] },
        tau_max_nm: Some(1.0),
        windows: vec![[0.0, end_s]],
        ..Scenario::default()
    };
    scenario.controller.sample_period_s = 0.033;
    scenario
}

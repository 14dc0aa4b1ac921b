//! The state estimator's channel of a run through sensors (docs/estimator.md, §7): at every
//! control instant the estimate (q̂, ν̂, δ̂, d̂0 and their standard deviations, the status), the
//! truth it estimates, and the camera pose delivered there, as one JSON message on
//! [`ESTIMATE_TOPIC`] with the field names of [`ESTIMATE_FIELDS`] (Foxglove's plots read them
//! as `/ttwr/estimate.x_hat`, …).

use ttwr_core::estimator::EstimatorStatus;
use ttwr_core::estimator::filter::{DELTA_L, DELTA_R, HITCH_OFFSET, OMEGA0, THETA0, THETA1, V0, X, Y};

use super::write_number;
use crate::record::EstimateRecord;

/// The estimator's topic.
pub const ESTIMATE_TOPIC: &str = "/ttwr/estimate";

/// The schema's name.
pub const ESTIMATE_SCHEMA_NAME: &str = "ttwr.Estimate";

/// The numeric fields of an estimate message, in order: estimate, its standard deviation,
/// truth, and the camera pose of this instant (NaN, written as null, when none arrived).
pub const ESTIMATE_FIELDS: [&str; 34] = [
    "x_hat",
    "y_hat",
    "th1_hat",
    "th0_hat",
    "v0_hat",
    "omega0_hat",
    "delta_r_hat",
    "delta_l_hat",
    "d0_hat",
    "x_std",
    "y_std",
    "th1_std",
    "th0_std",
    "v0_std",
    "omega0_std",
    "delta_r_std",
    "delta_l_std",
    "d0_std",
    "x",
    "y",
    "th1",
    "th0",
    "v0",
    "omega0",
    "disturbance_r",
    "disturbance_l",
    "camera_capture_t",
    "camera_x",
    "camera_y",
    "camera_th1",
    "camera_th0",
    "x_err",
    "y_err",
    "status",
];

/// The values of one estimate message, in [`ESTIMATE_FIELDS`] order (the status as 1 tracking,
/// 2 blind).
pub fn estimate_values(r: &EstimateRecord<'_>) -> [f64; ESTIMATE_FIELDS.len()] {
    let e = r.estimate;
    let x = r.truth;
    let pose = r.pose.map_or([f64::NAN; 5], |p| [p.capture_s, p.q[0], p.q[1], p.q[2], p.q[3]]);
    let status = match e.status {
        EstimatorStatus::Waiting => 0.0,
        EstimatorStatus::Tracking => 1.0,
        EstimatorStatus::Blind => 2.0,
    };
    let std = |i: usize| e.std[i];
    [
        e.q[0],
        e.q[1],
        e.q[2],
        e.q[3],
        e.nu[0],
        e.nu[1],
        e.disturbance_nm[0],
        e.disturbance_nm[1],
        e.hitch_offset_m,
        std(X),
        std(Y),
        std(THETA1),
        std(THETA0),
        std(V0),
        std(OMEGA0),
        std(DELTA_R),
        std(DELTA_L),
        std(HITCH_OFFSET),
        x.q[0],
        x.q[1],
        x.q[2],
        x.q[3],
        x.nu[0],
        x.nu[1],
        r.disturbance_torque[0],
        r.disturbance_torque[1],
        pose[0],
        pose[1],
        pose[2],
        pose[3],
        pose[4],
        e.q[0] - x.q[0],
        e.q[1] - x.q[1],
        status,
    ]
}

/// The message as JSON, written into `out`: `{"t": …, "x_hat": …, …}`.
pub fn write_estimate_json(out: &mut String, t_s: f64, values: &[f64; ESTIMATE_FIELDS.len()]) {
    out.push_str("{\"t\":");
    write_number(out, t_s);
    for (name, v) in ESTIMATE_FIELDS.iter().zip(values) {
        out.push_str(",\"");
        out.push_str(name);
        out.push_str("\":");
        write_number(out, *v);
    }
    out.push('}');
}

/// The JSON schema of the message.
pub fn estimate_schema() -> String {
    let mut s =
        String::from(r#"{"title":"ttwr.Estimate","type":"object","properties":{"t":{"type":"number"}"#);
    for name in ESTIMATE_FIELDS {
        s.push_str(",\"");
        s.push_str(name);
        s.push_str("\":{\"type\":[\"number\",\"null\"]}");
    }
    s.push_str("}}");
    s
}

//! The state estimator's channels of a run through sensors (docs/estimator.md, §8): at every
//! control instant the estimate (q̂, ν̂, δ̂, d̂0 and their standard deviations, the status) with
//! the truth it estimates on [`ESTIMATE_TOPIC`] ([`ESTIMATE_FIELDS`]), and the camera pose
//! delivered there, if one was, on [`CAMERA_TOPIC`] ([`CAMERA_FIELDS`]); JSON, so that
//! Foxglove's plots read them as `/ttwr/estimate.x_hat`, `/ttwr/camera.x`, ….

use ttwr_core::estimator::EstimatorStatus;
use ttwr_core::estimator::filter::{DELTA_L, DELTA_R, HITCH_OFFSET, OMEGA0, THETA0, THETA1, V0, X, Y};

use super::scene::write_number;
use crate::record::EstimateRecord;

/// The estimator's topic.
pub const ESTIMATE_TOPIC: &str = "/ttwr/estimate";

/// The schema's name.
pub const ESTIMATE_SCHEMA_NAME: &str = "ttwr.Estimate";

/// The camera's topic: the pose delivered at a control instant (when one was).
pub const CAMERA_TOPIC: &str = "/ttwr/camera";

/// The camera schema's name.
pub const CAMERA_SCHEMA_NAME: &str = "ttwr.CameraPose";

/// The fields of a camera message: when the frame was exposed, and the measured pose.
pub const CAMERA_FIELDS: [&str; 5] = ["capture_t", "x", "y", "th1", "th0"];

/// The fields of an estimate message on [`ESTIMATE_TOPIC`], in order: the estimate, its standard
/// deviations, the truth, the position error and the status.
pub const ESTIMATE_FIELDS: [&str; 29] = [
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
    "x_err",
    "y_err",
    "status",
];

/// One estimate record's messages: the estimate's values in [`ESTIMATE_FIELDS`] order (the status
/// as 1 tracking, 2 blind) and the camera pose delivered, if one was, in [`CAMERA_FIELDS`] order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimateValues {
    /// The estimate message's values.
    pub estimate: [f64; ESTIMATE_FIELDS.len()],
    /// The camera message's values.
    pub camera: Option<[f64; CAMERA_FIELDS.len()]>,
}

/// The messages of one estimate record.
pub fn estimate_values(r: &EstimateRecord<'_>) -> EstimateValues {
    let e = r.estimate;
    let x = r.truth;
    let status = match e.status {
        EstimatorStatus::Waiting => 0.0,
        EstimatorStatus::Tracking => 1.0,
        EstimatorStatus::Blind => 2.0,
    };
    let std = |i: usize| e.std[i];
    let estimate = [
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
        e.q[0] - x.q[0],
        e.q[1] - x.q[1],
        status,
    ];
    let camera = r.pose.map(|p| [p.capture_s, p.q[0], p.q[1], p.q[2], p.q[3]]);
    EstimateValues { estimate, camera }
}

/// A message of these fields and values as JSON, written into `out`: `{"t": …, "name": …, …}`.
pub fn write_message_json(out: &mut String, t_s: f64, fields: &[&str], values: &[f64]) {
    write_json(out, t_s, fields.iter().zip(values));
}

fn write_json<'a>(out: &mut String, t_s: f64, fields: impl Iterator<Item = (&'a &'a str, &'a f64)>) {
    out.push_str("{\"t\":");
    write_number(out, t_s);
    for (name, v) in fields {
        out.push_str(",\"");
        out.push_str(name);
        out.push_str("\":");
        write_number(out, *v);
    }
    out.push('}');
}

/// The JSON schema of a message of `title` with these numeric fields (each a number or null).
pub fn json_schema(title: &str, fields: &[&str]) -> String {
    let mut s = format!(r#"{{"title":"{title}","type":"object","properties":{{"t":{{"type":"number"}}"#);
    for name in fields {
        s.push_str(",\"");
        s.push_str(name);
        s.push_str("\":{\"type\":[\"number\",\"null\"]}");
    }
    s.push_str("}}");
    s
}

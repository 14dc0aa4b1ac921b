//! The camera model: a frame every 1/rate seconds (at the first plant step at or after its
//! time), the true pose plus Gaussian noise, lost with a probability, delivered after its
//! latency (plus jitter) with its exposure time stamped on it.

use std::collections::VecDeque;

use crate::plant::PlantState;
use ttwr_core::estimator::CameraPose;
use ttwr_core::math::wrap_angle;

use super::rng::SplitMix64;
use crate::scenario::sensors::CameraSpec;

/// A frame on its way to the controller.
#[derive(Debug, Clone, Copy)]
struct InFlight {
    arrival_s: f64,
    pose: CameraPose<f64>,
}

/// The camera of one run.
#[derive(Debug, Clone)]
pub struct CameraModel {
    spec: CameraSpec,
    rng: SplitMix64,
    /// The index of the next frame (exposed at index / rate).
    next_frame: u64,
    in_flight: VecDeque<InFlight>,
    /// Frames exposed, and of them lost.
    exposed: u64,
    dropped: u64,
}

impl CameraModel {
    /// The camera of `spec` (validated), before its first frame.
    pub fn new(spec: &CameraSpec) -> Self {
        Self {
            spec: *spec,
            rng: SplitMix64::new(spec.seed),
            next_frame: 0,
            in_flight: VecDeque::new(),
            exposed: 0,
            dropped: 0,
        }
    }

    /// Sees the true state at plant time `t_s`: exposes a frame if one is due.
    pub fn observe(&mut self, t_s: f64, x: &PlantState) {
        // A nanosecond of slack: frame k is due at k/rate, which k·dt may miss by round-off.
        if t_s + 1e-9 < self.next_frame as f64 / self.spec.rate_hz {
            return;
        }
        // Later frames whose time also passed (a camera faster than the plant step) are skipped:
        // the next frame is the first one due after t.
        let due_by_now = ((t_s + 1e-9) * self.spec.rate_hz).floor();
        self.next_frame = (self.next_frame + 1).max(due_by_now as u64 + 1);
        self.exposed += 1;
        let c = &self.spec;
        let (p, h) = (c.position_noise_m, c.heading_noise_rad);
        let q = &x.q;
        let mut noisy = [q[0], q[1], q[2], q[3]];
        noisy[0] += p * self.rng.normal();
        noisy[1] += p * self.rng.normal();
        noisy[2] = wrap_angle(noisy[2] + h * self.rng.normal());
        noisy[3] = wrap_angle(noisy[3] + h * self.rng.normal());
        let jitter = c.latency_jitter_s * self.rng.uniform();
        // The draws above happen for lost frames too, so that a drop probability does not
        // change the noise of the frames that arrive.
        if self.rng.uniform() < c.drop_probability {
            self.dropped += 1;
            return;
        }
        let pose = CameraPose { capture_s: t_s, q: noisy.into() };
        self.in_flight.push_back(InFlight { arrival_s: t_s + c.latency_s + jitter, pose });
    }

    /// The poses that have arrived by `t_s`, in order of exposure.
    pub fn arrived(&mut self, t_s: f64, out: &mut Vec<CameraPose<f64>>) {
        out.clear();
        // In flight in order of exposure; with jitter a later frame may arrive first.
        self.in_flight.retain(|f| {
            if f.arrival_s <= t_s + 1e-9 {
                out.push(f.pose);
                false
            } else {
                true
            }
        });
    }

    /// Frames exposed so far, and how many of them were lost.
    pub fn frames(&self) -> (u64, u64) {
        (self.exposed, self.dropped)
    }
}

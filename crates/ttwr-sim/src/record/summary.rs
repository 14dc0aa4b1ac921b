//! The outcome of a run: the documented `summary.json` record and the window metrics behind it.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

use ttwr_core::closed_loop::SampleRecord;

/// Tracking and effort statistics over one time window (1 ms samples, both ends included).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WindowMetrics {
    /// RMS of e_x \[m\].
    pub rms_ex: f64,
    /// max |e_x| \[m\].
    pub max_ex: f64,
    /// RMS of e_y \[m\].
    pub rms_ey: f64,
    /// max |e_y| \[m\].
    pub max_ey: f64,
    /// RMS of e_θ1 (wrapped) \[rad\].
    pub rms_eth1: f64,
    /// max |e_θ1| \[rad\].
    pub max_eth1: f64,
    /// RMS of e_θ0 (wrapped) \[rad\].
    pub rms_eth0: f64,
    /// max |e_θ0| \[rad\].
    pub max_eth0: f64,
    /// max |τ_cmd| per wheel [right, left] [N·m].
    pub max_abs_tau_cmd: [f64; 2],
    /// Fraction of samples with at least one wheel saturated.
    pub frac_saturated: f64,
    /// Number of samples in the window.
    pub samples: u64,
    /// Whether the run reached the window's end (false: the metrics cover only its start).
    pub complete: bool,
}

impl WindowMetrics {
    /// The names of the metrics as `summary.json` writes them, in the struct's order: the one
    /// list of them (the Python package reads it through `ttwr._ttwr.defaults()`).
    pub const FIELDS: [&'static str; 12] = [
        "rms_ex",
        "max_ex",
        "rms_ey",
        "max_ey",
        "rms_eth1",
        "max_eth1",
        "rms_eth0",
        "max_eth0",
        "max_abs_tau_cmd",
        "frac_saturated",
        "samples",
        "complete",
    ];
}

/// One `summary.json` entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// `fldc`, `rafldc` or `rafldc-sat`.
    pub controller: String,
    /// `continuous` or `sampled`.
    pub mode: String,
    /// Whether the run reached its end.
    pub survived: bool,
    /// Time of the last sample \[s\].
    pub t_end: f64,
    /// Why the run stopped early, or `null`.
    pub failure: Option<String>,
    /// Final γ̂ (4 values).
    pub gamma_hat: [f64; 4],
    /// Keyed "start-end" in seconds; `null` for a window whose start the run did not reach.
    pub windows: BTreeMap<String, Option<WindowMetrics>>,
    /// The state estimator's errors and consistency, for a run through sensors
    /// (docs/estimator.md); absent on perfect feedback.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimator: Option<crate::sensors::EstimatorSummary>,
}

#[derive(Debug, Clone, Copy, Default)]
struct Accumulator {
    sum_sq: [f64; 4],
    max_abs: [f64; 4],
    max_tau: [f64; 2],
    saturated: u64,
    samples: u64,
}

/// Accumulates [`WindowMetrics`] for a fixed set of windows, one sample at a time, without
/// allocating.
#[derive(Debug, Clone)]
pub struct MetricsAccumulator {
    windows: Vec<[f64; 2]>,
    acc: Vec<Accumulator>,
    half_dt: f64,
    t_last: f64,
}

/// max(m, v) for a running maximum m that is never NaN and an absolute value v: what `f64::max`
/// returns there (a NaN v leaves m), in one compare-and-select, not `max`'s NaN-handling sequence; it runs for every
/// window at every plant step.
#[inline(always)]
fn larger(m: f64, v: f64) -> f64 {
    if v > m { v } else { m }
}

impl MetricsAccumulator {
    /// Windows as [start, end] in seconds, for samples every `dt_s`.
    pub fn new(windows: &[[f64; 2]], dt_s: f64) -> Self {
        Self {
            windows: windows.to_vec(),
            acc: vec![Accumulator::default(); windows.len()],
            half_dt: 0.5 * dt_s,
            t_last: f64::NEG_INFINITY,
        }
    }

    /// Adds one sample to every window that contains its time.
    pub fn add(&mut self, r: &SampleRecord<f64>) {
        // Half a step of slack makes both ends inclusive despite k·dt round-off, and no more.
        let eps = self.half_dt;
        self.t_last = r.t_s;
        for (w, a) in self.windows.iter().zip(self.acc.iter_mut()) {
            if r.t_s + eps < w[0] || r.t_s - eps > w[1] {
                continue;
            }
            for i in 0..4 {
                let e = r.e[i];
                a.sum_sq[i] += e * e;
                a.max_abs[i] = larger(a.max_abs[i], e.abs());
            }
            for i in 0..2 {
                a.max_tau[i] = larger(a.max_tau[i], r.tau_cmd[i].abs());
            }
            a.saturated += u64::from(r.saturated[0] || r.saturated[1]);
            a.samples += 1;
        }
    }

    /// The metrics, keyed "start-end"; `None` for windows with no sample.
    pub fn finish(&self) -> BTreeMap<String, Option<WindowMetrics>> {
        self.windows
            .iter()
            .zip(self.acc.iter())
            .map(|(w, a)| {
                let key = format!("{}-{}", w[0], w[1]);
                let metrics = (a.samples > 0).then(|| {
                    let n = a.samples as f64;
                    let rms = |i: usize| (a.sum_sq[i] / n).sqrt();
                    WindowMetrics {
                        rms_ex: rms(0),
                        max_ex: a.max_abs[0],
                        rms_ey: rms(1),
                        max_ey: a.max_abs[1],
                        rms_eth1: rms(2),
                        max_eth1: a.max_abs[2],
                        rms_eth0: rms(3),
                        max_eth0: a.max_abs[3],
                        max_abs_tau_cmd: a.max_tau,
                        frac_saturated: a.saturated as f64 / n,
                        samples: a.samples,
                        complete: self.t_last + self.half_dt >= w[1],
                    }
                });
                (key, metrics)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_field_list_names_every_serialized_metric_in_order() {
        let m = super::WindowMetrics {
            rms_ex: 1.0,
            max_ex: 2.0,
            rms_ey: 3.0,
            max_ey: 4.0,
            rms_eth1: 5.0,
            max_eth1: 6.0,
            rms_eth0: 7.0,
            max_eth0: 8.0,
            max_abs_tau_cmd: [9.0, 10.0],
            frac_saturated: 0.5,
            samples: 11,
            complete: true,
        };
        let json = serde_json::to_string(&m).unwrap();
        // serde writes the fields in declaration order: each name appears, after the one before.
        let mut from = 0;
        for name in super::WindowMetrics::FIELDS {
            let at = json[from..].find(&format!("\"{name}\":")).map(|i| i + from);
            from = at.unwrap_or_else(|| panic!("{name} missing or out of order in {json}"));
        }
        let value: serde_json::Value = serde_json::from_str(&json).unwrap();
        assert_eq!(value.as_object().unwrap().len(), super::WindowMetrics::FIELDS.len());
    }

    use super::larger;

    #[test]
    fn larger_is_f64_max_for_a_running_maximum() {
        // As used: v is an absolute value (never −0), m starts at +0 and stays a number.
        let values = [0.0, -0.0, 1.5, -2.0, f64::NAN, f64::INFINITY, 1e-300, 3.0].map(f64::abs);
        for m in [0.0, 0.5, 2.0, f64::INFINITY] {
            for v in values {
                assert_eq!(larger(m, v).to_bits(), m.max(v).to_bits(), "max({m}, {v})");
            }
        }
    }
}

//! An in-memory sink: every plant sample as flat columns, for scripting and plotting.

use crate::error::SimError;
use crate::record::{SampleRecord, Sink};

/// Columns of a run, one row per plant sample (row-major, fixed widths).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Recorder {
    /// Time \[s\].
    pub t: Vec<f64>,
    /// q, 4 per row.
    pub q: Vec<f64>,
    /// q_ref, 4 per row.
    pub q_ref: Vec<f64>,
    /// u, 2 per row.
    pub u: Vec<f64>,
    /// u_c, 2 per row.
    pub u_c: Vec<f64>,
    /// τ_cmd, 2 per row.
    pub tau_cmd: Vec<f64>,
    /// τ applied, 2 per row.
    pub tau: Vec<f64>,
    /// γ̂, 4 per row.
    pub gamma_hat: Vec<f64>,
    /// e, 4 per row.
    pub e: Vec<f64>,
    /// Keep every `every`-th plant sample (0 or 1: all).
    pub every: u64,
}

impl Recorder {
    /// A recorder with room for `rows` samples (so that the run does not reallocate).
    pub fn with_capacity(rows: usize) -> Self {
        Self {
            t: Vec::with_capacity(rows),
            q: Vec::with_capacity(4 * rows),
            q_ref: Vec::with_capacity(4 * rows),
            u: Vec::with_capacity(2 * rows),
            u_c: Vec::with_capacity(2 * rows),
            tau_cmd: Vec::with_capacity(2 * rows),
            tau: Vec::with_capacity(2 * rows),
            gamma_hat: Vec::with_capacity(4 * rows),
            e: Vec::with_capacity(4 * rows),
            every: 1,
        }
    }

    /// A recorder keeping every `every`-th plant sample (steps 0, k, 2k, ...), with room for
    /// `rows` of them.
    pub fn with_stride(rows: usize, every: u64) -> Self {
        Self { every, ..Self::with_capacity(rows) }
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether no row was recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

impl Sink for Recorder {
    fn on_sample(&mut self, r: &SampleRecord) -> Result<(), SimError> {
        if let Some(signal) = crate::interrupt::requested() {
            return Err(SimError::Interrupted { signal, t_s: Some(r.t_s) });
        }
        if self.every > 1 && !r.step.is_multiple_of(self.every) {
            return Ok(());
        }
        self.t.push(r.t_s);
        self.q.extend_from_slice(r.q.as_slice());
        self.q_ref.extend_from_slice(r.q_ref.as_slice());
        self.u.extend_from_slice(r.u.as_slice());
        self.u_c.extend_from_slice(r.u_c.as_slice());
        self.tau_cmd.extend_from_slice(r.tau_cmd.as_slice());
        self.tau.extend_from_slice(r.tau_applied.as_slice());
        self.gamma_hat.extend_from_slice(r.gamma_hat.as_slice());
        self.e.extend_from_slice(r.e.as_slice());
        Ok(())
    }
}

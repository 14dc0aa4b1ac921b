//! The reference of a batch's runs, evaluated once per distinct trajectory and shared by the
//! runs that track it (docs/sweep-reference-cache.md).
//!
//! A run's reference, the flatness map (7)–(10) of its flat output, depends only on the
//! trajectory, on how the controller's model generates it ([`ReferenceConfig`]: trailer length,
//! minimum speed, direction) and on the instants the loop asks for it (every plant step, and the
//! midpoints of the continuous loop's RK4 steps). The runs of a Monte Carlo vary the plant, not
//! these, so each would evaluate the same map at the same instants again. A [`ReferenceTable`]
//! holds it evaluated once on the run's time grid; a run reads it through
//! [`ScenarioFlat::Tabulated`], whose [`FlatOutput::tabulated_reference`] the core's flatness map
//! asks first. An entry is the very value the map gives there ([`ReferenceTable::lookup`] checks
//! the configuration and the time to the bit, and answers `None` for anything else, which is then
//! evaluated as before), so a run gives the same bits with or without the table.
//!
//! [`share_references`] plans the tables of a batch: one per [`ReferenceKey`] that at least two
//! of its jobs have, within [`SHARED_REFERENCE_BUDGET_BYTES`]; each is built by the first job
//! that needs it and released when its last job is done ([`crate::runner::run_job_sharing`]).

use std::collections::HashMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use ttwr_core::closed_loop::Timing;
use ttwr_core::flat::{FlatOutput, FlatSample};
use ttwr_core::reference::{Direction, Reference, ReferenceConfig};

use crate::choice::{ControllerChoice, Mode};
use crate::error::SimError;
use crate::runner::Job;
use crate::scenario::Scenario;
use crate::trajectory::ScenarioFlat;

/// The most memory the shared tables of one batch may take together \[bytes\] (256 MiB: 18
/// tables of a 50 s run at 1 ms with midpoints, 13.6 MB each). The keys of a batch beyond it,
/// and a table larger than it alone, are not shared: their runs evaluate the map themselves.
pub const SHARED_REFERENCE_BUDGET_BYTES: usize = 256 << 20;

/// Everything a run's reference samples depend on, compared exactly: two runs share a table if
/// and only if their keys are equal. The trajectory is its JSON text (distinct numbers have
/// distinct shortest round-trip texts, −0 included); the numbers are compared by their bits.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct ReferenceKey {
    /// The `[trajectory]` table as JSON.
    trajectory: String,
    /// The bits of `controller.params.d1_m` (the map's d, and a spline's curvature limit),
    /// `controller.min_ref_speed_mps` (the map's minimum speed, a spline's minimum speed),
    /// `controller.max_abs_psi_rad` (a spline's curvature limit) and `dt_s`.
    bits: [u64; 4],
    /// Whether the trajectory is tracked in reverse.
    reverse: bool,
    /// The plant steps of the run.
    steps: u64,
}

impl ReferenceKey {
    /// The key of `scenario`'s reference, `None` if its trajectory has a non-finite number (JSON
    /// writes NaN and ±∞ alike as `null`; such a run is refused anyway, and never shares).
    pub fn of(scenario: &Scenario) -> Option<Self> {
        let c = &scenario.controller;
        let trajectory = serde_json::to_string(&scenario.trajectory).ok()?;
        // A trajectory writes no `null` otherwise (its optional fields are left out when
        // absent), and any `null` only stops the sharing: it can never make two keys equal.
        if trajectory.contains("null") {
            return None;
        }
        Some(Self {
            trajectory,
            bits: [c.params.d1_m, c.min_ref_speed_mps, c.max_abs_psi_rad, scenario.dt_s].map(f64::to_bits),
            reverse: scenario.direction == Direction::Reverse,
            steps: scenario.steps(),
        })
    }
}

/// The size of one table entry \[bytes\].
const ENTRY_BYTES: usize = std::mem::size_of::<Option<Reference<f64>>>();

/// The entries of a table for `steps` plant steps, with or without the RK4 midpoints.
fn entry_count(steps: u64, midpoints: bool) -> usize {
    let steps = usize::try_from(steps).unwrap_or(usize::MAX);
    steps.saturating_mul(if midpoints { 2 } else { 1 }).saturating_add(1)
}

/// A scenario's reference evaluated on its time grid: the full reference at every plant step
/// t_k = k·dt ([`Timing::time_s`]) and, with midpoints, the reference without angles
/// ([`Reference::at_without_angles`]) at t_k + dt/2, where the continuous loop's inner RK4 stages
/// ask for it. An instant where the map fails has no entry (the run evaluates it, and fails as
/// it would have).
#[derive(Debug)]
pub struct ReferenceTable {
    key: ReferenceKey,
    /// The scenario's own flat output, for whatever the table does not hold.
    flat: ScenarioFlat,
    cfg: ReferenceConfig<f64>,
    midpoints: bool,
    /// Entries per second: 1/dt, or 2/dt with midpoints (entry 2k at t_k, 2k + 1 at its
    /// midpoint).
    per_s: f64,
    entries: Vec<Option<Reference<f64>>>,
}

impl ReferenceTable {
    /// Evaluates `scenario`'s reference on its grid (`midpoints`: also at the RK4 midpoints, for
    /// the continuous loop), with the configuration its controllers use. `scenario` must be
    /// valid ([`Scenario::validate`]): its steps then number at most 10⁹.
    ///
    /// # Errors
    /// [`SimError::InvalidScenario`] if its trajectory cannot be built or keyed.
    pub fn build(scenario: &Scenario, midpoints: bool) -> Result<Self, SimError> {
        let key = ReferenceKey::of(scenario)
            .ok_or_else(|| SimError::invalid("trajectory", "must be finite to share its reference"))?;
        let flat = scenario.trajectory.flat(&scenario.controller)?;
        // What `Controller::new` and `RobustController::new`, then `with_direction`, make of
        // the scenario's controller settings (a test checks that they agree).
        let mut cfg = ReferenceConfig::new(scenario.controller.params.d1_m);
        cfg.min_speed_mps = scenario.controller.min_ref_speed_mps;
        cfg.direction = scenario.direction;
        let timing = Timing { dt_s: scenario.dt_s, steps: scenario.steps() };
        let mut entries = Vec::with_capacity(entry_count(timing.steps, midpoints));
        for k in 0..=timing.steps {
            let t = timing.time_s(k);
            entries.push(Reference::at(&flat, t, &cfg).ok());
            if midpoints && k < timing.steps {
                // The midpoint exactly as `run_continuous` computes it, so that its bits match.
                entries.push(Reference::at_without_angles(&flat, t + 0.5 * timing.dt_s, &cfg).ok());
            }
        }
        let per_s = if midpoints { 2.0 } else { 1.0 } / scenario.dt_s;
        Ok(Self { key, flat, cfg, midpoints, per_s, entries })
    }

    /// The key of the scenario the table was built for.
    pub fn key(&self) -> &ReferenceKey {
        &self.key
    }

    /// Whether it holds the RK4 midpoints.
    pub fn has_midpoints(&self) -> bool {
        self.midpoints
    }

    /// Its entries (instants of the grid, the failed ones included).
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether it has no entries (never: a grid has at least t = 0).
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The memory of its entries \[bytes\].
    pub fn bytes(&self) -> usize {
        self.entries.len() * ENTRY_BYTES
    }

    /// The scenario's own flat output (what [`ScenarioFlat::Tabulated`] samples).
    pub fn flat(&self) -> &ScenarioFlat {
        &self.flat
    }

    /// The flat output's sample at `t_s` (the table holds references, not samples).
    #[inline]
    pub fn sample(&self, t_s: f64) -> FlatSample<f64> {
        self.flat.sample(t_s)
    }

    /// The entry for `t_s` and `cfg`, `None` unless the table holds exactly what the flatness
    /// map gives there: the same configuration (bits), an instant of the grid (the entry's time
    /// equal to `t_s` to the bit) of the kind asked for (with angles at the plant steps, without
    /// at the midpoints) where the map succeeded.
    #[inline]
    pub fn lookup(&self, t_s: f64, cfg: &ReferenceConfig<f64>, with_angles: bool) -> Option<Reference<f64>> {
        let same_cfg = cfg.d_m.to_bits() == self.cfg.d_m.to_bits()
            && cfg.min_speed_mps.to_bits() == self.cfg.min_speed_mps.to_bits()
            && cfg.direction == self.cfg.direction;
        if !same_cfg {
            return None;
        }
        // The nearest entry (the cast saturates: NaN and negative times give 0); its own time,
        // compared below, decides whether it is the one asked for.
        let i = (t_s * self.per_s + 0.5) as usize;
        if (!self.midpoints || i.is_multiple_of(2)) != with_angles {
            return None;
        }
        let r = self.entries.get(i)?.as_ref()?;
        (r.t_s.to_bits() == t_s.to_bits()).then_some(*r)
    }
}

/// Whether a job's loop asks for the reference at the RK4 midpoints: the continuous loop, which
/// every controller but `robust` runs in continuous mode (`robust` samples at every plant step,
/// and a run through sensors is sampled).
fn needs_midpoints(job: &Job) -> bool {
    job.mode == Mode::Continuous
        && job.controller != ControllerChoice::Robust
        && job.scenario.sensors.is_none()
}

/// One shared table: built by the first of its jobs to need it, released by the last.
#[derive(Debug)]
struct Slot {
    key: ReferenceKey,
    midpoints: bool,
    /// Its jobs not yet done.
    pending: AtomicUsize,
    table: Mutex<Option<Arc<ReferenceTable>>>,
}

/// A job's share of a table of its batch ([`share_references`]).
#[derive(Debug, Clone)]
pub struct SharedReference(Arc<Slot>);

impl SharedReference {
    /// The table for `scenario`: built now by the first job to ask (the others wait for it),
    /// `None` if `scenario` is not the one the table was planned for or is invalid (the job then
    /// runs without it, and fails as it would have).
    pub fn table_for(&self, scenario: &Scenario) -> Option<Arc<ReferenceTable>> {
        if ReferenceKey::of(scenario).as_ref() != Some(&self.0.key) || scenario.validate().is_err() {
            return None;
        }
        let mut table = self.0.table.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if table.is_none() {
            *table = ReferenceTable::build(scenario, self.0.midpoints).ok().map(Arc::new);
        }
        table.clone()
    }

    /// Says that one of the table's jobs is done: the last one releases the table (the runs
    /// still holding it keep it until they end).
    pub fn done(&self) {
        if self.0.pending.fetch_sub(1, Ordering::AcqRel) == 1 {
            *self.0.table.lock().unwrap_or_else(std::sync::PoisonError::into_inner) = None;
        }
    }

    /// Whether `other` is a share of the same table.
    pub fn shares_with(&self, other: &SharedReference) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }

    /// The key of the table.
    pub fn key(&self) -> &ReferenceKey {
        &self.0.key
    }
}

/// The shared tables of a batch: for each job (`None`: one that could not be set up), its share
/// of a table or `None`. Jobs with equal [`ReferenceKey`]s share one table when there are at
/// least two of them (for a single run a table would only cost its memory); tables are planned
/// in the order of their first job until [`SHARED_REFERENCE_BUDGET_BYTES`] is spent. A table
/// holds the midpoints if any of its jobs runs the continuous loop.
pub fn share_references<'a>(jobs: impl IntoIterator<Item = Option<&'a Job>>) -> Vec<Option<SharedReference>> {
    let keys: Vec<Option<(ReferenceKey, bool)>> = jobs
        .into_iter()
        .map(|j| j.and_then(|j| ReferenceKey::of(&j.scenario).map(|k| (k, needs_midpoints(j)))))
        .collect();
    // Per key: its jobs and whether any needs the midpoints, in the order of first appearance.
    let mut groups: HashMap<&ReferenceKey, (usize, bool)> = HashMap::new();
    let mut order: Vec<&ReferenceKey> = Vec::new();
    for (key, midpoints) in keys.iter().flatten() {
        let g = groups.entry(key).or_insert_with(|| {
            order.push(key);
            (0, false)
        });
        g.0 += 1;
        g.1 |= *midpoints;
    }
    let mut budget = SHARED_REFERENCE_BUDGET_BYTES;
    let mut slots: HashMap<&ReferenceKey, SharedReference> = HashMap::new();
    for key in order {
        let (count, midpoints) = groups[key];
        let bytes = entry_count(key.steps, midpoints).saturating_mul(ENTRY_BYTES);
        if count < 2 || bytes > budget {
            continue;
        }
        budget -= bytes;
        let slot =
            Slot { key: key.clone(), midpoints, pending: AtomicUsize::new(count), table: Mutex::new(None) };
        slots.insert(key, SharedReference(Arc::new(slot)));
    }
    keys.iter().map(|k| k.as_ref().and_then(|(key, _)| slots.get(key).cloned())).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builtins::builtin;

    #[test]
    fn a_single_job_or_an_invalid_one_shares_nothing() {
        let job = Job::new(builtin("paper-ideal").unwrap(), ControllerChoice::Fldc, Mode::Continuous, None);
        assert!(share_references([Some(&job)])[0].is_none());
        let shares = share_references([Some(&job), None, Some(&job)]);
        assert!(shares[0].as_ref().unwrap().shares_with(shares[2].as_ref().unwrap()));
        assert!(shares[1].is_none());
    }

    #[test]
    fn a_table_is_not_used_for_another_scenario() {
        let job = Job::new(builtin("paper-ideal").unwrap(), ControllerChoice::Fldc, Mode::Continuous, None);
        let shares = share_references([Some(&job), Some(&job)]);
        let share = shares[0].as_ref().unwrap();
        let mut other = job.scenario.clone();
        other.duration_s = 10.0;
        assert!(share.table_for(&other).is_none());
        other = job.scenario.clone();
        other.plant.m0_kg = -1.0; // the same key, but invalid
        assert!(share.table_for(&job.scenario).is_some());
        assert!(share.table_for(&other).is_none());
    }

    #[test]
    fn the_last_job_releases_the_table() {
        let job = Job::new(builtin("paper-ideal").unwrap(), ControllerChoice::Fldc, Mode::Sampled, None);
        let shares = share_references([Some(&job), Some(&job)]);
        let share = shares[0].as_ref().unwrap();
        let table = share.table_for(&job.scenario).unwrap();
        assert!(!table.has_midpoints(), "a sampled batch needs no midpoints");
        share.done();
        assert!(Arc::ptr_eq(&table, &share.table_for(&job.scenario).unwrap()), "one job still to run");
        shares[1].as_ref().unwrap().done();
        assert!(share.0.table.lock().unwrap().is_none());
    }

    #[test]
    fn the_budget_bounds_the_shared_tables() {
        let mut long = builtin("paper-ideal").unwrap();
        // 1000 s at 1 ms with midpoints: 272 MB, over the budget alone.
        long.duration_s = 1000.0;
        let job = Job::new(long, ControllerChoice::Fldc, Mode::Continuous, None);
        assert!(share_references([Some(&job), Some(&job)]).iter().all(Option::is_none));
    }
}

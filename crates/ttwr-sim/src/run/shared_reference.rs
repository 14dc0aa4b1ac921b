//! The reference tables of a batch's runs ([`ReferenceTable`]), one per distinct trajectory,
//! built once and shared by the runs that track it (docs/sweep-reference-cache.md). The runs of a
//! Monte Carlo vary the plant, not the reference, so each would evaluate the same map at the same
//! instants again.
//!
//! [`share_references`] plans the tables of a batch: one per [`ReferenceKey`] that at least two
//! of its jobs have, within [`SHARED_REFERENCE_BUDGET_BYTES`]; each is built by the first job
//! that needs it and released when its last job is done ([`crate::run::run_job_sharing`]).

use std::collections::HashMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use crate::run::Job;
use crate::scenario::Scenario;
use crate::scenario::choice::{ControllerChoice, Mode};
use crate::scenario::flat_output::{ReferenceKey, ReferenceTable};

/// The most memory the shared tables of one batch may take together \[bytes\] (256 MiB: 18
/// tables of a 50 s run at 1 ms with midpoints, 13.6 MB each). The keys of a batch beyond it,
/// and a table larger than it alone, are not shared: their runs evaluate the map themselves.
pub const SHARED_REFERENCE_BUDGET_BYTES: usize = 256 << 20;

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
        let bytes = key.table_bytes(midpoints);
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
    use crate::scenario::builtins::builtin;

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

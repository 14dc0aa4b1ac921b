//! The prefault helper's gate: a run counts itself while it runs (a panicking one included),
//! and the helper starts only while the runs in progress leave a core free. Its own test binary:
//! the count is process-wide, and no other test here runs recorded runs beside it.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::panic::{AssertUnwindSafe, catch_unwind};
use ttwr_sim::record::Recorder;
use ttwr_sim::run::{core_is_free, run_with_prefault, runs_in_progress};

#[test]
fn a_core_is_free_only_while_fewer_runs_than_cores_are_in_progress() {
    assert!(core_is_free(1, 2));
    assert!(!core_is_free(2, 2), "two workers on two cores leave no core to a helper");
    assert!(!core_is_free(1, 1));
    assert!(core_is_free(3, 8));
}

#[test]
fn a_run_counts_itself_while_it_runs_and_nested_runs_count_too() {
    assert_eq!(runs_in_progress(), 0);
    let seen = run_with_prefault(&mut Recorder::with_capacity(100_000), |_| {
        let inner = run_with_prefault(&mut Recorder::default(), |_| runs_in_progress());
        (runs_in_progress(), inner)
    });
    assert_eq!(seen, (1, 2));
    assert_eq!(runs_in_progress(), 0);
    let panicked = catch_unwind(AssertUnwindSafe(|| {
        run_with_prefault(&mut Recorder::with_capacity(100_000), |_| panic!("a failing run"))
    }));
    assert!(panicked.is_err());
    assert_eq!(runs_in_progress(), 0, "a panicking run is uncounted as it unwinds");
}

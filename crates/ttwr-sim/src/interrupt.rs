//! Stopping runs cleanly on SIGINT or SIGTERM: the first signal is recorded here, each run's
//! MCAP sink sees it at its next control loop, marks its log `interrupted` with the time and
//! finishes it, and runs not yet started do not start; a second signal exits at once.

use std::sync::Arc;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use crate::error::SimError;

/// SIGINT's number.
pub const SIGINT: i32 = signal_hook::consts::SIGINT;
/// SIGTERM's number.
pub const SIGTERM: i32 = signal_hook::consts::SIGTERM;

fn flag() -> &'static Arc<AtomicUsize> {
    static FLAG: OnceLock<Arc<AtomicUsize>> = OnceLock::new();
    FLAG.get_or_init(|| Arc::new(AtomicUsize::new(0)))
}

/// The signal that asked the runs to stop, if any.
pub fn requested() -> Option<i32> {
    match flag().load(Ordering::Relaxed) {
        0 => None,
        s => i32::try_from(s).ok(),
    }
}

/// Asks the runs to stop as if `signal` had arrived (tests, embedding programs).
pub fn request(signal: i32) {
    flag().store(usize::try_from(signal).unwrap_or(1), Ordering::Relaxed);
}

/// Forgets a request (an embedding program that goes on after handling it).
pub fn clear() {
    flag().store(0, Ordering::Relaxed);
    received().store(0, Ordering::SeqCst);
}

/// The exit code of a process stopped by `signal`: 128 + its number (130, 143).
pub fn exit_code(signal: i32) -> u8 {
    u8::try_from(128 + signal).unwrap_or(1)
}

/// Signals SIGINT or SIGTERM received since [`install`] (or the last [`clear`]).
fn received() -> &'static AtomicUsize {
    static RECEIVED: AtomicUsize = AtomicUsize::new(0);
    &RECEIVED
}

/// Installs the handlers of SIGINT and SIGTERM: the first one is recorded for [`requested`];
/// any later one exits the process at once with its code. Installing again does nothing.
///
/// Each handler counts the signal and decides by the count it read, in one atomic step: two
/// signals delivered at once to two threads (a stopped process continued with both pending)
/// cannot both take themselves for the first. Registering signal-hook's conditional shutdown
/// and flag actions one after the other left that window open (`a_second_signal_exits_at_once`
/// saw both signals finish the log in 1 run of 25).
///
/// # Errors
/// The handlers could not be installed.
pub fn install() -> Result<(), SimError> {
    static INSTALLED: AtomicBool = AtomicBool::new(false);
    if INSTALLED.swap(true, Ordering::SeqCst) {
        return Ok(());
    }
    for signal in [SIGINT, SIGTERM] {
        let code = i32::from(exit_code(signal));
        let value = usize::try_from(signal).unwrap_or(1);
        let flag = Arc::clone(flag());
        let action = move || {
            if received().fetch_add(1, Ordering::SeqCst) > 0 {
                signal_hook::low_level::exit(code);
            }
            flag.store(value, Ordering::SeqCst);
        };
        // SAFETY: the action runs inside a signal handler and does only what is
        // async-signal-safe there: lock-free atomic operations on memory that lives for the
        // whole process (a static, and an Arc it owns) and `_exit`. It allocates nothing, takes
        // no lock and does not panic.
        #[allow(unsafe_code)]
        unsafe { signal_hook::low_level::register(signal, action) }?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::signal_name;

    #[test]
    fn names_and_codes() {
        assert_eq!(exit_code(SIGINT), 130);
        assert_eq!(exit_code(SIGTERM), 143);
        assert_eq!(signal_name(SIGTERM), "SIGTERM");
    }
}

//! How fast a live run's messages go out: at a multiple of real time, or as fast as the run
//! goes.

use std::time::{Duration, Instant};

use crate::error::SimError;

/// The pace of a live run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Speed {
    /// This many times real time (1: real time; 10: 50 s of simulated time in 5 s).
    Times(f64),
    /// Unpaced: as fast as the simulation runs (`--speed max`).
    Max,
}

impl Speed {
    /// Parses `max` or a positive finite number; the error names `option`.
    ///
    /// # Errors
    /// [`SimError::InvalidArgument`].
    pub fn parse(text: &str, option: &str) -> Result<Self, SimError> {
        let text = text.trim();
        if text.eq_ignore_ascii_case("max") {
            return Ok(Self::Max);
        }
        match text.parse::<f64>() {
            Ok(x) if x.is_finite() && x > 0.0 => Ok(Self::Times(x)),
            _ => Err(SimError::InvalidArgument {
                option: option.to_owned(),
                reason: format!("`{text}`: expected a positive number (times real time) or max (unpaced)"),
            }),
        }
    }
}

/// Holds messages back until their simulated time, scaled by the speed, has passed since the
/// first one.
#[derive(Debug)]
#[cfg_attr(not(feature = "live"), allow(dead_code))] // only the server paces
pub(crate) struct Pacer {
    /// Wall-clock seconds per simulated nanosecond; none: unpaced.
    wall_s_per_ns: Option<f64>,
    /// When the first message went out, and its log time \[ns\].
    start: Option<(Instant, u64)>,
}

/// Sleeps shorter than this are put off to a later message: one sleep per message would cost a
/// system call each at thousands of messages a second, for no visible difference.
const MIN_SLEEP: Duration = Duration::from_millis(2);

#[cfg_attr(not(feature = "live"), allow(dead_code))]
impl Pacer {
    /// A pacer at `speed`.
    pub(crate) fn new(speed: Speed) -> Self {
        let wall_s_per_ns = match speed {
            Speed::Times(x) if x.is_finite() && x > 0.0 => Some(1e-9 / x),
            // Made in code past the parser's check: no pace rather than a wait without end.
            Speed::Times(_) => None,
            Speed::Max => None,
        };
        Self { wall_s_per_ns, start: None }
    }

    /// Waits until the message of log time `log_time_ns` is due.
    pub(crate) fn wait_for(&mut self, log_time_ns: u64) {
        let Some(scale) = self.wall_s_per_ns else { return };
        let (t0, ns0) = *self.start.get_or_insert((Instant::now(), log_time_ns));
        let due = Duration::try_from_secs_f64(log_time_ns.saturating_sub(ns0) as f64 * scale)
            .unwrap_or(Duration::MAX);
        let ahead = due.saturating_sub(t0.elapsed());
        if ahead >= MIN_SLEEP {
            std::thread::sleep(ahead);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `max`, positive numbers parse; zero, negatives, NaN, infinity and words are one error
    /// naming the option.
    #[test]
    fn speeds_parse_or_name_the_option() {
        assert_eq!(Speed::parse("max", "--speed").ok(), Some(Speed::Max));
        assert_eq!(Speed::parse(" MAX ", "--speed").ok(), Some(Speed::Max));
        assert_eq!(Speed::parse("10", "--speed").ok(), Some(Speed::Times(10.0)));
        assert_eq!(Speed::parse("0.5", "--speed").ok(), Some(Speed::Times(0.5)));
        for bad in ["0", "-1", "nan", "inf", "fast", ""] {
            let e = Speed::parse(bad, "--speed").err().map(|e| e.to_string()).unwrap_or_default();
            assert!(e.starts_with("invalid --speed: "), "{bad}: {e}");
        }
    }

    /// At 100 times real time, 0.5 s of simulated time takes at least 5 ms of wall time; unpaced
    /// takes none.
    #[test]
    fn the_pacer_holds_messages_to_their_time() {
        let mut p = Pacer::new(Speed::Times(100.0));
        let t0 = Instant::now();
        p.wait_for(1_000_000_000);
        p.wait_for(1_500_000_000);
        assert!(t0.elapsed() >= Duration::from_millis(5));
        let mut p = Pacer::new(Speed::Max);
        let t0 = Instant::now();
        p.wait_for(0);
        p.wait_for(1_000_000_000_000);
        assert!(t0.elapsed() < Duration::from_millis(5));
    }
}

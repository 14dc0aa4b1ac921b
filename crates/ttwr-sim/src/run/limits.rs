//! Size limits checked before a run starts: the estimated size of its MCAP log on disk and of
//! its in-memory record, against configurable limits (2 GiB and 1 GiB by default), so that a
//! mistyped `duration_s` is refused at once instead of filling the disk or the memory.

use crate::error::SimError;
use crate::scenario::Scenario;
use crate::scenario::choice::Mode;

/// One GiB.
pub const GIB: u64 = 1 << 30;

/// Bytes one control loop takes in an uncompressed log (protobuf message, record and index;
/// measured ~680).
pub const CONTROL_MESSAGE_BYTES: u64 = 700;
/// Bytes one 3D-view message takes in an uncompressed log (measured ~650).
pub const VIEW_MESSAGE_BYTES: u64 = 700;
/// Bytes of a log besides its messages: schemas, metadata, the scene with its path.
pub const LOG_BASE_BYTES: u64 = 2 << 20;
/// Bytes of one recorded row (25 f64 columns).
pub const RECORD_ROW_BYTES: u64 = 25 * 8;

/// The limits of one run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Largest estimated MCAP log \[bytes\] (default 2 GiB).
    pub max_log_bytes: u64,
    /// Largest estimated in-memory record \[bytes\] (default 1 GiB).
    pub max_memory_bytes: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Self { max_log_bytes: 2 * GIB, max_memory_bytes: GIB }
    }
}

/// Control loops a run logs: every plant step (continuous) or every controller sample.
pub fn logged_loops(s: &Scenario, mode: Mode) -> u64 {
    match mode {
        Mode::Continuous => s.steps() + 1,
        Mode::Sampled => s.steps() / s.steps_per_sample().max(1) + 1,
    }
}

/// An upper estimate of the uncompressed MCAP log of `s` in `mode` \[bytes\] (LZ4 makes it
/// ~25 % smaller).
pub fn log_bytes(s: &Scenario, mode: Mode) -> u64 {
    let view_every = (s.viz_period_s / s.dt_s).round().max(1.0) as u64;
    let views = s.steps() / view_every + 1;
    logged_loops(s, mode)
        .saturating_mul(CONTROL_MESSAGE_BYTES)
        .saturating_add(views.saturating_mul(VIEW_MESSAGE_BYTES))
        .saturating_add(LOG_BASE_BYTES)
}

/// The in-memory record of `s` keeping every `record_every`-th plant sample \[bytes\].
pub fn memory_bytes(s: &Scenario, record_every: u64) -> u64 {
    (s.steps() / record_every.max(1) + 1).saturating_mul(RECORD_ROW_BYTES)
}

/// A size for people: `1.9 GiB`, `700.0 MiB`, `2.0 KiB`, `1000 bytes` (never `0.0 MiB` for a
/// limit that is not zero).
pub fn human(bytes: u64) -> String {
    let b = bytes as f64;
    if b >= GIB as f64 {
        format!("{:.1} GiB", b / GIB as f64)
    } else if bytes >= 1 << 20 {
        format!("{:.1} MiB", b / (1 << 20) as f64)
    } else if bytes >= 1 << 10 {
        format!("{:.1} KiB", b / 1024.0)
    } else {
        format!("{bytes} bytes")
    }
}

/// Refuses a log over the limit; `option` is how the caller raises it.
///
/// # Errors
/// [`SimError::TooLarge`].
pub fn check_log(s: &Scenario, mode: Mode, limits: &Limits, option: &str) -> Result<(), SimError> {
    let estimate = log_bytes(s, mode);
    if estimate > limits.max_log_bytes {
        return Err(SimError::TooLarge(format!(
            "the log of `{}` would take about {} ({} control loops over {} s), over the limit of {}: shorten duration_s, use the sampled mode, or raise {option}",
            s.name,
            human(estimate),
            logged_loops(s, mode),
            s.duration_s,
            human(limits.max_log_bytes)
        )));
    }
    Ok(())
}

/// Refuses an in-memory record over the limit; `option` is how the caller raises it.
///
/// # Errors
/// [`SimError::TooLarge`].
pub fn check_memory(s: &Scenario, record_every: u64, limits: &Limits, option: &str) -> Result<(), SimError> {
    let estimate = memory_bytes(s, record_every);
    if estimate > limits.max_memory_bytes {
        return Err(SimError::TooLarge(format!(
            "the record of `{}` would take about {} of memory ({} samples), over the limit of {}: shorten duration_s, record every k-th step (record_every), or raise {option}",
            s.name,
            human(estimate),
            s.steps() / record_every.max(1) + 1,
            human(limits.max_memory_bytes)
        )));
    }
    Ok(())
}

/// Parses a size: bytes, or a number with `K`, `M`, `G` (powers of 1000) or `KiB`, `MiB`,
/// `GiB` (powers of 1024), e.g. `2GiB`, `500M`, `1e9`.
///
/// # Errors
/// [`SimError::InvalidArgument`] naming `option`.
pub fn parse_size(text: &str, option: &str) -> Result<u64, SimError> {
    let t = text.trim();
    let split = t.find(|c: char| c.is_ascii_alphabetic() && c != 'e' && c != 'E').unwrap_or(t.len());
    let (num, unit) = t.split_at(split);
    let scale: f64 = match unit.trim() {
        "" | "B" => 1.0,
        "K" | "KB" | "k" | "kB" => 1e3,
        "M" | "MB" => 1e6,
        "G" | "GB" => 1e9,
        "KiB" => 1024.0,
        "MiB" => (1u64 << 20) as f64,
        "GiB" => GIB as f64,
        _ => f64::NAN,
    };
    let v = num.trim().parse::<f64>().map(|n| n * scale).unwrap_or(f64::NAN);
    if !(1.0..1.8e19).contains(&v) {
        return Err(SimError::InvalidArgument {
            option: option.to_owned(),
            reason: format!("`{text}` is not a size: expected bytes, or e.g. 500M, 2GiB"),
        });
    }
    Ok(v as u64)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn sizes_parse() {
        assert_eq!(parse_size("2GiB", "--x").unwrap(), 2 * GIB);
        assert_eq!(parse_size("500M", "--x").unwrap(), 500_000_000);
        assert_eq!(parse_size("1e9", "--x").unwrap(), 1_000_000_000);
        assert_eq!(parse_size("123", "--x").unwrap(), 123);
        for bad in ["", "-1", "2 parsecs", "NaN", "inf", "0"] {
            assert!(parse_size(bad, "--x").unwrap_err().to_string().contains("--x"), "{bad}");
        }
    }

    #[test]
    fn small_sizes_are_said_in_their_own_unit() {
        assert_eq!(human(1000), "1000 bytes");
        assert_eq!(human(2048), "2.0 KiB");
        assert_eq!(human(700 << 20), "700.0 MiB");
        assert_eq!(human(2 * GIB), "2.0 GiB");
        let s = Scenario { name: "small".into(), ..Scenario::default() };
        let limits = Limits { max_memory_bytes: 1000, ..Limits::default() };
        let e = check_memory(&s, 1, &limits, "max_memory_bytes").unwrap_err().to_string();
        assert!(e.contains("1000 bytes") && !e.contains("0.0 MiB"), "{e}");
    }

    #[test]
    fn a_huge_duration_is_refused_with_the_estimate_and_the_option() {
        let mut s = Scenario { name: "huge".into(), ..Scenario::default() };
        assert!(check_log(&s, Mode::Continuous, &Limits::default(), "--max-log-bytes").is_ok());
        s.duration_s = 1e6;
        let e = check_log(&s, Mode::Continuous, &Limits::default(), "--max-log-bytes").unwrap_err();
        let e = e.to_string();
        assert!(e.contains("684.5 GiB") && e.contains("--max-log-bytes"), "{e}");
        let e = check_memory(&s, 1, &Limits::default(), "max_memory_bytes").unwrap_err().to_string();
        assert!(e.contains("record_every") && e.contains("max_memory_bytes"), "{e}");
        assert!(check_memory(&s, 1000, &Limits::default(), "m").is_ok());
    }
}

//! The text a firmware prints and the host reads back.
//!
//! A final state is printed as two lines:
//!
//! ```text
//! f32 steps=3000 t=3.0000002 x=0.29048735 ... (readable, never parsed)
//! state f32 steps=3000 bits=40400001,3e94bac2,3c893943,...
//! ```
//!
//! The `state` line carries the exact IEEE-754 bit patterns, in the order of
//! [`crate::FIELD_NAMES`], so that the comparison with the host is exact and cannot be masked by
//! decimal rounding. Decimal output would need a correctly rounded shortest-repr printer on both
//! sides to be trusted; hex bit patterns need nothing.
//!
//! The robust loop ([`crate::robust`]) reports the same way, with its own keyword and fields
//! ([`crate::robust::ROBUST_FIELD_NAMES`]):
//!
//! ```text
//! robust f32 steps=1515 t=49.995 x=... (readable, never parsed)
//! state-robust f32 steps=1515 bits=...
//! ```

use crate::robust::{ROBUST_FIELD_COUNT, RobustFinal};
use crate::{FIELD_COUNT, FIELD_NAMES, FinalState, LoopError, ReportReal};
use core::fmt;

/// The keyword of the paper-ideal loop's exact line.
pub const STATE: &str = "state";

/// The keyword of the robust loop's exact line.
pub const STATE_ROBUST: &str = "state-robust";

/// The line a firmware prints last when every run succeeded.
pub const STATUS_OK: &str = "status ok";

/// The readable line of a final state.
pub struct Readable<'a, T>(pub &'a FinalState<T>);

impl<T: ReportReal> fmt::Display for Readable<'_, T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} steps={}", T::NAME, self.0.steps)?;
        for (name, value) in FIELD_NAMES.iter().zip(self.0.values()) {
            write!(f, " {name}={value}")?;
        }
        Ok(())
    }
}

/// The exact, machine-readable line of a final state (see the module documentation).
pub struct StateLine<'a, T>(pub &'a FinalState<T>);

impl<T: ReportReal> fmt::Display for StateLine<'_, T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        BitsLine { keyword: STATE, steps: self.0.steps, values: &self.0.values() }.fmt(f)
    }
}

/// The exact line of a robust loop's final state (keyword [`STATE_ROBUST`]).
pub struct RobustLine<'a, T>(pub &'a RobustFinal<T>);

impl<T: ReportReal> fmt::Display for RobustLine<'_, T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        BitsLine { keyword: STATE_ROBUST, steps: self.0.steps, values: &self.0.values() }.fmt(f)
    }
}

/// A final state as a firmware prints it: its readable line, then its exact line.
pub trait ReportLines {
    /// The readable line (never parsed).
    fn readable(&self) -> impl fmt::Display + '_;
    /// The exact line the host reads back.
    fn exact(&self) -> impl fmt::Display + '_;
}

impl<T: ReportReal> ReportLines for FinalState<T> {
    fn readable(&self) -> impl fmt::Display + '_ {
        Readable(self)
    }
    fn exact(&self) -> impl fmt::Display + '_ {
        StateLine(self)
    }
}

impl<T: ReportReal> ReportLines for RobustFinal<T> {
    fn readable(&self) -> impl fmt::Display + '_ {
        self
    }
    fn exact(&self) -> impl fmt::Display + '_ {
        RobustLine(self)
    }
}

/// An exact line: `{keyword} {type} steps={steps} bits={hex},{hex},...`, every value as its
/// full-width IEEE-754 bit pattern.
pub struct BitsLine<'a, T> {
    /// The line's first word ([`STATE`], [`STATE_ROBUST`]).
    pub keyword: &'static str,
    /// The step count.
    pub steps: u32,
    /// The values, in their loop's field order.
    pub values: &'a [T],
}

impl<T: ReportReal> fmt::Display for BitsLine<'_, T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let width = (T::BITS / 4) as usize;
        write!(f, "{} {} steps={} bits=", self.keyword, T::NAME, self.steps)?;
        for (i, value) in self.values.iter().enumerate() {
            let sep = if i == 0 { "" } else { "," };
            write!(f, "{sep}{:0width$x}", value.to_bits_u64())?;
        }
        Ok(())
    }
}

/// The line a firmware prints when a run failed.
pub struct ErrorLine<'a, T>(pub &'static str, pub &'a LoopError<T>);

impl<T: fmt::Display + fmt::LowerExp> fmt::Display for ErrorLine<'_, T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "status error ({}): {}", self.0, self.1)
    }
}

/// Why a report could not be read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParseError {
    /// No `<keyword> <type>` line.
    Missing {
        /// The line's keyword.
        keyword: &'static str,
        /// The float type looked for.
        ty: &'static str,
    },
    /// More than one `<keyword> <type>` line: which one to trust is not for the reader to guess.
    Duplicate {
        /// The line's keyword.
        keyword: &'static str,
        /// The float type.
        ty: &'static str,
    },
    /// The line is there but does not have the expected shape.
    Malformed {
        /// The line's keyword.
        keyword: &'static str,
        /// The float type.
        ty: &'static str,
        /// What is wrong.
        what: &'static str,
    },
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParseError::Missing { keyword, ty } => write!(f, "no `{keyword} {ty}` line"),
            ParseError::Duplicate { keyword, ty } => write!(f, "more than one `{keyword} {ty}` line"),
            ParseError::Malformed { keyword, ty, what } => {
                write!(f, "malformed `{keyword} {ty}` line: {what}")
            }
        }
    }
}

/// Reads the final state of type `T` from a report (other lines are ignored; a trailing `\r`,
/// as a serial console may add, is tolerated).
///
/// # Errors
/// [`ParseError`] if the `state` line of `T` is missing, repeated or malformed.
pub fn parse_state<T: ReportReal>(text: &str) -> Result<FinalState<T>, ParseError> {
    let (steps, values) = parse_bits::<T, FIELD_COUNT>(text, STATE)?;
    Ok(FinalState::from_values(steps, &values))
}

/// Reads the robust loop's final state of type `T` (its [`STATE_ROBUST`] line) from a report.
///
/// # Errors
/// [`ParseError`] if the line is missing, repeated or malformed.
pub fn parse_robust<T: ReportReal>(text: &str) -> Result<RobustFinal<T>, ParseError> {
    let (steps, values) = parse_bits::<T, ROBUST_FIELD_COUNT>(text, STATE_ROBUST)?;
    Ok(RobustFinal::from_values(steps, &values))
}

/// Reads the step count and the `N` values of the `{keyword} {type}` line of a report.
///
/// # Errors
/// [`ParseError`] if the line is missing, repeated or malformed (a value count other than `N`
/// included).
pub fn parse_bits<T: ReportReal, const N: usize>(
    text: &str,
    keyword: &'static str,
) -> Result<(u32, [T; N]), ParseError> {
    let ty = T::NAME;
    let malformed = |what| ParseError::Malformed { keyword, ty, what };
    let mut found = None;
    for line in text.lines() {
        let line = line.trim_end_matches('\r');
        let Some(rest) =
            line.strip_prefix(keyword).and_then(|r| r.strip_prefix(' ')).and_then(|r| r.strip_prefix(ty))
        else {
            continue;
        };
        let Some(rest) = rest.strip_prefix(' ') else {
            continue;
        };
        if found.is_some() {
            return Err(ParseError::Duplicate { keyword, ty });
        }
        found = Some(rest);
    }
    let rest = found.ok_or(ParseError::Missing { keyword, ty })?;
    let (steps, bits) = rest.split_once(' ').ok_or(malformed("expected `steps=N bits=...`"))?;
    let steps = steps.strip_prefix("steps=").ok_or(malformed("expected `steps=`"))?;
    let steps: u32 = steps.parse().map_err(|_| malformed("steps is not an unsigned integer"))?;
    let bits = bits.strip_prefix("bits=").ok_or(malformed("expected `bits=`"))?;
    let width = (T::BITS / 4) as usize;
    let mut values = [T::zero(); N];
    let mut fields = bits.split(',');
    for value in values.iter_mut() {
        let hex = fields.next().ok_or(malformed("too few values"))?;
        if hex.len() != width || !hex.bytes().all(|b| b.is_ascii_hexdigit()) {
            return Err(malformed("a value is not a full-width hex bit pattern"));
        }
        let raw = u64::from_str_radix(hex, 16).map_err(|_| malformed("bad hex"))?;
        *value = T::from_bits_u64(raw).ok_or(malformed("bit pattern too wide"))?;
    }
    if fields.next().is_some() {
        return Err(malformed("too many values"));
    }
    Ok((steps, values))
}

/// Whether the report's last non-empty line is [`STATUS_OK`]: a firmware that stopped early
/// (a fault, a panic, a timeout) never prints it.
pub fn status_ok(text: &str) -> bool {
    text.lines().map(|l| l.trim_end_matches('\r')).rfind(|l| !l.is_empty()) == Some(STATUS_OK)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{IdealLoopScenario, run};
    use std::format;
    use std::string::{String, ToString};

    fn report() -> (FinalState<f32>, FinalState<f64>, String) {
        let a = run(&IdealLoopScenario::<f32>::paper_ideal()).unwrap();
        let b = run(&IdealLoopScenario::<f64>::paper_ideal()).unwrap();
        let text = format!(
            "banner\n{}\n{}\n{}\n{}\n{STATUS_OK}\n",
            Readable(&a),
            StateLine(&a),
            Readable(&b),
            StateLine(&b)
        );
        (a, b, text)
    }

    #[test]
    fn state_lines_round_trip_bit_for_bit() {
        let (a, b, text) = report();
        let pa = parse_state::<f32>(&text).unwrap();
        let pb = parse_state::<f64>(&text).unwrap();
        assert_eq!(pa.values().map(f32::to_bits), a.values().map(f32::to_bits));
        assert_eq!(pb.values().map(f64::to_bits), b.values().map(f64::to_bits));
        assert_eq!((pa.steps, pb.steps), (3000, 3000));
        assert!(status_ok(&text));
        assert!(status_ok(&text.replace('\n', "\r\n")));
    }

    #[test]
    fn missing_duplicate_and_malformed_lines_are_rejected() {
        let (a, _, text) = report();
        assert_eq!(parse_state::<f32>("status ok\n"), Err(ParseError::Missing { keyword: STATE, ty: "f32" }));
        let twice = format!("{text}{}\n", StateLine(&a));
        assert_eq!(parse_state::<f32>(&twice), Err(ParseError::Duplicate { keyword: STATE, ty: "f32" }));
        let line = StateLine(&a).to_string();
        let cut = &line[..line.len() - 9];
        assert!(matches!(parse_state::<f32>(cut), Err(ParseError::Malformed { .. })));
        let extra = format!("{line},00000000");
        assert!(matches!(parse_state::<f32>(&extra), Err(ParseError::Malformed { .. })));
        let short_hex = line.replacen(",", ",0", 1);
        assert!(matches!(parse_state::<f32>(&short_hex), Err(ParseError::Malformed { .. })));
        assert!(matches!(
            parse_state::<f32>(&line.replace("steps=3000", "steps=-1")),
            Err(ParseError::Malformed { .. })
        ));
    }

    #[test]
    fn a_truncated_run_has_no_ok_status() {
        let (_, _, text) = report();
        assert!(!status_ok(&text.replace(STATUS_OK, "")));
        assert!(!status_ok(&format!("{text}panicked at src/main.rs\n")));
    }
}

//! The table of the `paper` command: one row per run, the RMS errors of the windows each row
//! reports, in three significant digits.

use crate::record::summary::{Summary, WindowMetrics};

/// Significant digits of the table's numbers: enough to compare runs, no false precision.
const SIGNIFICANT_DIGITS: i32 = 3;

/// A number with three significant digits (`53.5`, `1.79`, `0.0290`); huge or tiny magnitudes
/// (a diverged run's torque) with an exponent (`3.04e4`), so never hundreds of digits; `0` for
/// zero. Integers of four digits keep their units digit (`1235`) rather than switch notation.
pub fn sig(x: f64) -> String {
    let a = x.abs();
    if !x.is_finite() {
        return format!("{x}");
    }
    if a == 0.0 {
        return "0".into();
    }
    // The decade after rounding to the shown digits: 9.996 is shown as 10.0, not 10.00.
    let mut decade = a.log10().floor() as i32;
    let step = 10f64.powi(decade - SIGNIFICANT_DIGITS + 1);
    if (a / step).round() * step >= 10f64.powi(decade + 1) {
        decade += 1;
    }
    if !(-3..4).contains(&decade) {
        let decimals = (SIGNIFICANT_DIGITS - 1) as usize;
        return format!("{x:.decimals$e}");
    }
    let decimals = (SIGNIFICANT_DIGITS - 1 - decade).max(0) as usize;
    format!("{x:.decimals$}")
}

/// A window metric scaled, `-` if the window has none, `*` after it if the run ended before
/// the window's end.
fn cell(w: Option<&WindowMetrics>, v: impl Fn(&WindowMetrics) -> f64, scale: f64) -> String {
    w.map_or_else(|| "-".into(), |w| format!("{}{}", sig(v(w) * scale), if w.complete { "" } else { "*" }))
}

/// A window key "start-end" [s] as numbers, `None` if it is not one.
fn window_bounds(key: &str) -> Option<(f64, f64)> {
    let (start, end) = key.split_once('-')?;
    Some((start.parse().ok()?, end.parse().ok()?))
}

/// The two windows a table row reports: the widest (earliest start, then latest end: the whole
/// run for the default windows) and the latest (latest start, then latest end: the settled end).
fn reported_windows(s: &Summary) -> Option<(String, String)> {
    let bounds: Vec<(&String, (f64, f64))> =
        s.windows.keys().filter_map(|k| window_bounds(k).map(|b| (k, b))).collect();
    let widest = bounds.iter().min_by(|a, b| a.1.0.total_cmp(&b.1.0).then(b.1.1.total_cmp(&a.1.1)))?;
    let latest = bounds.iter().max_by(|a, b| a.1.0.total_cmp(&b.1.0).then(a.1.1.total_cmp(&b.1.1)))?;
    Some((widest.0.clone(), latest.0.clone()))
}

/// A window's header label: what it covers, in seconds.
fn window_label(key: &str) -> String {
    format!("{key} s")
}

/// A plain-text table of summaries: survival, RMS lateral error over the widest window (the whole
/// run by default) and the latest one, the tractor heading error, torque use, the final adaptive
/// bound and failures. Each column's header names the window it covers; a value marked * covers
/// only the part of its window before the run ended.
pub fn table(summaries: &[Summary]) -> String {
    let windows: Vec<Option<(String, String)>> = summaries.iter().map(reported_windows).collect();
    let shared = windows.first().cloned().flatten().filter(|w| windows.iter().all(|x| x.as_ref() == Some(w)));
    let (whole, late) = match &shared {
        Some((whole, late)) => (window_label(whole), window_label(late)),
        None => ("widest".to_owned(), "latest".to_owned()),
    };
    let mut out = String::new();
    let row = |cells: [&str; 12]| {
        format!(
            "{:<26} {:<11} {:<10} {:>5} {:>7} {:>11} {:>11} {:>11} {:>11} {:>11} {:>10}  {}\n",
            cells[0],
            cells[1],
            cells[2],
            cells[3],
            cells[4],
            cells[5],
            cells[6],
            cells[7],
            cells[8],
            cells[9],
            cells[10],
            cells[11]
        )
    };
    out.push_str(&row([
        "scenario",
        "controller",
        "mode",
        "ok",
        "t_end",
        "RMS e_y",
        "RMS e_y",
        "RMS e_th0",
        "max|tau|",
        "saturated",
        "gamma0",
        "failure",
    ]));
    out.push_str(&row(["", "", "", "", "[s]", &whole, &late, &late, &whole, &whole, "at t_end", ""]));
    out.push_str(&row(["", "", "", "", "", "[mm]", "[mm]", "[°]", "[N·m]", "[%]", "", ""]));
    let mut partial = false;
    for (s, w) in summaries.iter().zip(&windows) {
        let pick = |key: Option<&String>| key.and_then(|k| s.windows.get(k).copied().flatten());
        let all = pick(w.as_ref().map(|w| &w.0));
        let last = pick(w.as_ref().map(|w| &w.1));
        partial |= [all, last].iter().flatten().any(|w| !w.complete);
        let t_end = format!("{:.2}", s.t_end);
        out.push_str(&row([
            &s.scenario,
            &s.controller,
            &s.mode,
            if s.survived { "yes" } else { "NO" },
            &t_end,
            &cell(all.as_ref(), |w| w.rms_ey, 1e3),
            &cell(last.as_ref(), |w| w.rms_ey, 1e3),
            &cell(last.as_ref(), |w| w.rms_eth0, 180.0 / std::f64::consts::PI),
            &cell(all.as_ref(), |w| w.max_abs_tau_cmd[0].max(w.max_abs_tau_cmd[1]), 1.0),
            &cell(all.as_ref(), |w| w.frac_saturated, 100.0),
            &sig(s.gamma_hat[0]),
            s.failure.as_deref().unwrap_or(""),
        ]));
    }
    if shared.is_none() {
        out.push_str("windows differ between rows; each row's widest and latest window [s]:\n");
        for (s, w) in summaries.iter().zip(&windows) {
            let (a, b) = w.as_ref().map_or(("none", "none"), |(a, b)| (a.as_str(), b.as_str()));
            out.push_str(&format!("  {} / {} / {}: {a}, {b}\n", s.scenario, s.controller, s.mode));
        }
    }
    out.push_str(
        "gamma0: the adaptive bound's constant term of (57)-(58) when the run ended \
         (it only grows, dγ̂0/dt = β0·‖ε‖; 0 for fldc and robust, which do not adapt it)\n",
    );
    if partial {
        out.push_str("* the run ended before the window's end: the value covers only its start\n");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_have_three_significant_digits() {
        assert_eq!(sig(53.4812), "53.5");
        assert_eq!(sig(1.7867), "1.79");
        assert_eq!(sig(0.029), "0.0290");
        assert_eq!(sig(0.0012345), "0.00123");
        assert_eq!(sig(0.14), "0.140");
        assert_eq!(sig(-7.25), "-7.25");
        assert_eq!(sig(1234.6), "1235");
        // Rounding that carries into the next decade keeps three digits.
        assert_eq!(sig(9.996), "10.0");
        assert_eq!(sig(9999.7), "1.00e4");
        assert_eq!(sig(0.0009996), "0.00100");
        assert_eq!(sig(0.00042), "4.20e-4");
        assert_eq!(sig(30427.783), "3.04e4");
        assert_eq!(sig(3.0e300), "3.00e300");
        assert_eq!(sig(-2.5e-7), "-2.50e-7");
        assert_eq!(sig(0.0), "0");
        assert_eq!(sig(f64::NAN), "NaN");
    }

    fn summary(windows: &[(&str, f64)], t_end: f64) -> Summary {
        let metrics = |rms_ey: f64| WindowMetrics {
            rms_ex: 0.0,
            max_ex: 0.0,
            rms_ey,
            max_ey: 0.0,
            rms_eth1: 0.0,
            max_eth1: 0.0,
            rms_eth0: 0.0,
            max_eth0: 0.0,
            max_abs_tau_cmd: [0.5, 0.25],
            frac_saturated: 0.0,
            samples: 1,
            complete: true,
        };
        Summary {
            scenario: "s".into(),
            controller: "fldc".into(),
            mode: "continuous".into(),
            survived: true,
            t_end,
            failure: None,
            gamma_hat: [0.0; 4],
            windows: windows.iter().map(|(k, v)| ((*k).to_owned(), Some(metrics(*v)))).collect(),
            estimator: None,
        }
    }

    #[test]
    fn table_labels_each_column_by_the_window_it_covers() {
        let s = summary(&[("0-20", 0.0123), ("5-20", 0.0045), ("15-20", 0.0011)], 20.0);
        let text = table(&[s]);
        let header: Vec<&str> = text.lines().take(3).collect();
        assert!(header[1].contains("0-20 s") && header[1].contains("15-20 s"), "{text}");
        assert!(!header[1].split_whitespace().any(|t| t == "5-20") && !text.contains("0-50"), "{text}");
        // The widest window's RMS, then the latest's (not the lexicographically first keys).
        let row = text.lines().nth(3).unwrap();
        assert!(row.contains(" 12.3 ") && row.contains(" 1.10 "), "{row}");
        assert!(text.contains("gamma0: the adaptive bound"), "{text}");
    }

    #[test]
    fn table_with_different_windows_per_row_says_which_each_row_uses() {
        let a = summary(&[("0-50", 0.01), ("40-50", 0.002)], 50.0);
        let b = summary(&[("0-10", 0.01), ("8-10", 0.002)], 10.0);
        let text = table(&[a, b]);
        assert!(text.lines().nth(1).unwrap().contains("widest"), "{text}");
        assert!(text.contains("s / fldc / continuous: 0-10, 8-10"), "{text}");
    }
}

//! Checks what the firmware printed under QEMU against the same computation on the host.
//!
//! Usage: `check-firmware <firmware-output-file> <check>...` with checks
//! - `status`: the firmware's last line is `status ok`;
//! - `f32-exact`, `f64-exact`: its final state equals the host's bit for bit;
//! - `f32-vs-f64`: its f32 state lies within [`F32_VS_F64`] of its f64 state;
//! - `robust-f32-exact`, `robust-f64-exact`, `robust-f32-vs-f64`: the same for the robust loop
//!   on paper-case1 (its `state-robust` lines, bounds [`ROBUST_F32_VS_F64`]).
//!
//! Prints `PASS <check>` or `FAIL <check>` with the evidence; exits 0 only if all pass, 1 if
//! any fails, 2 on a usage or I/O error.

use std::fmt::Display;
use std::process::ExitCode;
use ttwr_loop::compare::{
    Deviation, F32_VS_F64, ROBUST_F32_VS_F64, f32_vs_f64, f32_vs_f64_of, mismatches_of,
};
use ttwr_loop::report::{Readable, parse_robust, parse_state, status_ok};
use ttwr_loop::robust::{ROBUST_FIELD_NAMES, RobustScenario};
use ttwr_loop::{FIELD_NAMES, FinalState, IdealLoopScenario, ReportReal, run};

fn exact<T: ReportReal>(firmware_text: &str) -> Result<String, String> {
    let firmware = parse_state::<T>(firmware_text).map_err(|e| format!("firmware output: {e}"))?;
    let host = run(&IdealLoopScenario::<T>::paper_ideal()).map_err(|e| format!("host run: {e}"))?;
    let values = (firmware.values(), host.values());
    judge_exact::<T, _>(FIELD_NAMES, (firmware.steps, values.0), (host.steps, values.1), Readable(&host))
}

fn robust_exact<T: ReportReal>(firmware_text: &str) -> Result<String, String> {
    let firmware = parse_robust::<T>(firmware_text).map_err(|e| format!("firmware output: {e}"))?;
    let host = run(&RobustScenario::<T>::paper_case1()).map_err(|e| format!("host run: {e}"))?;
    let values = (firmware.values(), host.values());
    judge_exact::<T, _>(ROBUST_FIELD_NAMES, (firmware.steps, values.0), (host.steps, values.1), host)
}

/// Every bit pattern and the step count of the firmware's values against the host's.
fn judge_exact<T: ReportReal, const N: usize>(
    names: [&'static str; N],
    (firmware_steps, firmware): (u32, [T; N]),
    (host_steps, host): (u32, [T; N]),
    host_readable: impl Display,
) -> Result<String, String> {
    let mut problems: Vec<String> = mismatches_of(names, firmware, host)
        .map(|m| format!("  {}: firmware {} host {} ({} ulp)", m.field, m.left, m.right, m.ulps))
        .collect();
    if firmware_steps != host_steps {
        problems.insert(0, format!("  steps: firmware {firmware_steps} host {host_steps}"));
    }
    if problems.is_empty() {
        Ok(format!("  {host_readable} (firmware == host, all {N} bit patterns)"))
    } else {
        Err(format!(
            "{} of the firmware's {} values differ from the host's:\n{}",
            problems.len(),
            T::NAME,
            problems.join("\n")
        ))
    }
}

fn single_vs_double(firmware_text: &str) -> Result<String, String> {
    let single: FinalState<f32> = parse_state(firmware_text).map_err(|e| format!("firmware output: {e}"))?;
    let double: FinalState<f64> = parse_state(firmware_text).map_err(|e| format!("firmware output: {e}"))?;
    let rows = f32_vs_f64(&single, &double, &F32_VS_F64);
    judge_deviations(&rows, single.steps, double.steps)
}

fn robust_single_vs_double(firmware_text: &str) -> Result<String, String> {
    let single = parse_robust::<f32>(firmware_text).map_err(|e| format!("firmware output: {e}"))?;
    let double = parse_robust::<f64>(firmware_text).map_err(|e| format!("firmware output: {e}"))?;
    let rows = f32_vs_f64_of(&ROBUST_FIELD_NAMES, &single.values(), &double.values(), &ROBUST_F32_VS_F64);
    judge_deviations(&rows, single.steps, double.steps)
}

/// The f32-vs-f64 table; an error if a field is over its bound or the step counts differ.
fn judge_deviations(rows: &[Deviation], single_steps: u32, double_steps: u32) -> Result<String, String> {
    let table: Vec<String> = rows
        .iter()
        .map(|d| {
            let mark = if d.ok() { "" } else { "  <-- over the bound" };
            format!(
                "  {:>10}: f32 {:>+.9e} f64 {:>+.9e} |diff| {:.3e} bound {:.1e}{mark}",
                d.field, d.single, d.double, d.abs, d.bound
            )
        })
        .collect();
    let over = rows.iter().filter(|d| !d.ok()).count();
    if over == 0 && single_steps == double_steps {
        Ok(table.join("\n"))
    } else {
        Err(format!(
            "{over} field(s) over the bound, steps {single_steps} vs {double_steps}:\n{}",
            table.join("\n")
        ))
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some((path, checks)) = args.split_first().filter(|(_, c)| !c.is_empty()) else {
        eprintln!(
            "usage: check-firmware <firmware-output-file> \
             <status|f32-exact|f64-exact|f32-vs-f64|robust-f32-exact|robust-f64-exact|robust-f32-vs-f64>..."
        );
        return ExitCode::from(2);
    };
    let text = match std::fs::read_to_string(path) {
        Ok(text) => text,
        Err(e) => {
            eprintln!("check-firmware: cannot read {path}: {e}");
            return ExitCode::from(2);
        }
    };
    let mut failed = 0;
    for check in checks {
        let outcome = match check.as_str() {
            "status" => {
                if status_ok(&text) {
                    Ok("  the firmware's last line is `status ok`".to_string())
                } else {
                    Err("the firmware's last line is not `status ok`".to_string())
                }
            }
            "f32-exact" => exact::<f32>(&text),
            "f64-exact" => exact::<f64>(&text),
            "f32-vs-f64" => single_vs_double(&text),
            "robust-f32-exact" => robust_exact::<f32>(&text),
            "robust-f64-exact" => robust_exact::<f64>(&text),
            "robust-f32-vs-f64" => robust_single_vs_double(&text),
            other => {
                eprintln!("check-firmware: unknown check `{other}`");
                return ExitCode::from(2);
            }
        };
        match outcome {
            Ok(detail) => println!("PASS {check}\n{detail}"),
            Err(detail) => {
                failed += 1;
                println!("FAIL {check}: {detail}");
            }
        }
    }
    if failed == 0 { ExitCode::SUCCESS } else { ExitCode::from(1) }
}

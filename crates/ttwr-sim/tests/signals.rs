//! SIGINT and SIGTERM on a real `ttwr-sim` process: the log being written is finished and
//! marked interrupted with its time, `paper` writes `summary.json` for the runs so far, the exit
//! code is 130 / 143, and a second signal exits at once.

#![cfg(unix)]
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use ttwr_sim::log::read_log_file;

fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_ttwr-sim"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn signal(child: &Child, name: &str) {
    let ok = Command::new("kill").args([&format!("-{name}"), &child.id().to_string()]).status().unwrap();
    assert!(ok.success());
}

/// Waits until a file ending in `suffix` exists in `dir` and holds at least `bytes` bytes.
fn wait_for(dir: &Path, suffix: &str, bytes: u64) -> PathBuf {
    let t0 = Instant::now();
    loop {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.to_string_lossy().ends_with(suffix) && p.metadata().map(|m| m.len()).unwrap_or(0) >= bytes {
                return p;
            }
        }
        assert!(t0.elapsed() < Duration::from_secs(60), "no {suffix} file in {}", dir.display());
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn finish(child: Child) -> (i32, String) {
    let out = child.wait_with_output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into())
}

fn long_scenario(dir: &Path) -> PathBuf {
    // Long enough that no run ends before the latest signal (1.53 s) on a fast machine, with
    // room to spare: a run that completes rightly replaces the earlier log, which fails the
    // tests below for a reason that is not theirs. A logged 1,500 s run took 1.4 s once the
    // log writer got faster, and on a faster machine a 2,500 s run ended within 1.46 s. The
    // signals stop the run long before its end, so only its estimated log (about 17.1 GiB, as
    // `ttwr-sim run` estimates it; under LONG_RUN_MAX_LOG) grows with the duration, not what it
    // writes.
    let p = dir.join("long.toml");
    std::fs::write(&p, "name = \"long\"\nduration_s = 25000.0\nwindows = [[0.0, 25000.0]]\n").unwrap();
    p
}

/// The log limit for [`long_scenario`]'s runs, whose estimate is over the 2 GiB default.
const LONG_RUN_MAX_LOG: &str = "64GiB";

/// `ttwr-sim run` of [`long_scenario`] into `log`.
fn spawn_long_run(scenario: &Path, log: &Path) -> Child {
    spawn(&[
        "run",
        scenario.to_str().unwrap(),
        "--out",
        log.to_str().unwrap(),
        "--max-log-bytes",
        LONG_RUN_MAX_LOG,
    ])
}

/// Whether two files' bytes are equal, and if not a short account of how they differ (their
/// lengths and the first differing offset), not the bytes themselves: a log is up to gigabytes.
fn same_bytes(a: &[u8], b: &[u8]) -> Result<(), String> {
    if a == b {
        return Ok(());
    }
    let first = a.iter().zip(b).position(|(x, y)| x != y).unwrap_or(a.len().min(b.len()));
    Err(format!("{} bytes against {} bytes, first difference at byte {first}", a.len(), b.len()))
}

#[test]
fn sigint_and_sigterm_finish_the_log_of_run_and_mark_it_interrupted() {
    for (sig, code) in [("INT", 130), ("TERM", 143)] {
        let dir = tempfile::tempdir().unwrap();
        let scenario = long_scenario(dir.path());
        let log = dir.path().join("long.mcap");
        let child = spawn_long_run(&scenario, &log);
        // After the first chunks (512 KiB uncompressed each) have reached the file.
        wait_for(dir.path(), ".incomplete.mcap", 2_000_000);
        signal(&child, sig);
        let (status, err) = finish(child);
        assert_eq!(status, code, "{err}");
        assert!(err.contains(&format!("interrupted by SIG{sig} at t = ")), "{err}");
        assert!(!log.exists(), "an interrupted run must not take the complete log's name");
        let back = read_log_file(&dir.path().join("long.interrupted.mcap")).unwrap();
        assert!(back.status.complete, "the interrupted log is finished: {:?}", back.status);
        let result = &back.metadata.iter().find(|(n, _)| n == "result").unwrap().1;
        assert_eq!(result["interrupted"], "true");
        assert_eq!(result["survived"], "false");
        let t_end: f64 = result["t_end"].parse().unwrap();
        assert!(t_end > 0.5 && t_end < 600.0, "{t_end}");
        let t = &back.columns[0];
        assert!((t.last().unwrap() - t_end).abs() < 0.0015, "the log reaches the interruption");
        eprintln!("SIG{sig}: exit {status}, {} rows, interrupted at t = {t_end} s", back.status.rows);
        let leftovers: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| ttwr_sim::log::is_temp_name(n))
            .collect();
        assert!(leftovers.is_empty(), "{leftovers:?}");
    }
}

#[test]
fn sigint_during_paper_writes_the_summary_of_the_runs_so_far() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let child = spawn(&["paper", "--out", out, "--workers", "1"]);
    // Once the first log is complete, and the second one is being written.
    wait_for(dir.path(), "__continuous.mcap", 1);
    wait_for(dir.path(), ".incomplete.mcap", 1);
    signal(&child, "INT");
    let (status, err) = finish(child);
    assert_eq!(status, 130, "{err}");
    assert!(err.contains("interrupted by SIGINT") && err.contains("runs complete"), "{err}");
    let summary: Vec<ttwr_sim::Summary> =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap()).unwrap();
    let runs = ttwr_sim::scenario::builtins::NAMES.len() * ttwr_sim::ControllerChoice::ALL.len();
    assert_eq!(summary.len(), runs);
    let done = summary.iter().filter(|s| !ttwr_sim::run::is_unfinished(s)).count();
    assert!((1..runs).contains(&done), "{done}");
    let interrupted: Vec<_> = summary
        .iter()
        .filter(|s| s.failure.as_deref().unwrap_or("").contains("interrupted by SIGINT at"))
        .collect();
    // The run in flight, unless the signal fell between two runs.
    assert!(interrupted.len() <= 1, "{interrupted:?}");
    // Every log in the folder is finished and readable; the interrupted one says so.
    let mut logs = 0;
    for e in std::fs::read_dir(dir.path()).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        assert!(!ttwr_sim::log::is_temp_name(&name), "{name} left behind");
        if name.ends_with(".mcap") {
            let back = read_log_file(&p).unwrap();
            assert!(back.status.complete, "{name}");
            assert_eq!(
                name.ends_with(".interrupted.mcap"),
                back.metadata.iter().any(|(n, m)| n == "result" && m.get("interrupted").is_some())
            );
            logs += 1;
        }
    }
    assert_eq!(logs, done + interrupted.len());
    eprintln!(
        "paper + SIGINT: {done} runs complete, {} interrupted, {} not started",
        interrupted.len(),
        runs - done - interrupted.len()
    );
}

#[test]
fn a_second_signal_exits_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = long_scenario(dir.path());
    let log = dir.path().join("long.mcap");
    let child = spawn_long_run(&scenario, &log);
    wait_for(dir.path(), ".incomplete.mcap", 1);
    // Stopped, the process receives both signals together when it continues: the second one
    // exits before the log can be finished.
    signal(&child, "STOP");
    signal(&child, "INT");
    signal(&child, "TERM");
    signal(&child, "CONT");
    let (status, err) = finish(child);
    assert!(status == 130 || status == 143, "{status}: {err}");
    assert!(dir.path().join("long.incomplete.mcap").exists(), "the process left at once");
    assert!(!dir.path().join("long.interrupted.mcap").exists());
}

/// 10 trials each of SIGINT, SIGTERM and SIGKILL at spread times during `run`, over a complete
/// earlier log of the same name: the earlier log is never changed; SIGINT/SIGTERM always leave
/// a finished `.interrupted.mcap`; after SIGKILL the `.incomplete` file gives its complete
/// chunks (or, killed before the first chunk was written, a clear error).
#[test]
fn signals_at_random_times_never_damage_the_earlier_log() {
    let dir = tempfile::tempdir().unwrap();
    let short = dir.path().join("short.toml");
    std::fs::write(&short, "name = \"long\"\nduration_s = 1.0\n").unwrap();
    let log = dir.path().join("long.mcap");
    let (s, l) = (short.to_str().unwrap(), log.to_str().unwrap());
    assert!(
        Command::new(env!("CARGO_BIN_EXE_ttwr-sim"))
            .args(["run", s, "--out", l])
            .output()
            .unwrap()
            .status
            .success()
    );
    let earlier = std::fs::read(&log).unwrap();
    let scenario = long_scenario(dir.path());
    let mut report = Vec::new();
    for (k, sig) in ["INT", "TERM", "KILL"].iter().enumerate() {
        let (mut finished, mut rows, mut unrecoverable) = (0, 0, 0);
        for trial in 0..10u64 {
            let delay = Duration::from_millis(30 + (trial * 7919 + k as u64 * 104_729) % 1500);
            let child = spawn_long_run(&scenario, &log);
            std::thread::sleep(delay);
            signal(&child, sig);
            let (status, err) = finish(child);
            // A run that ended before the signal replaced the earlier log rightly: say so,
            // rather than report a changed log.
            assert_ne!(
                status, 0,
                "the run ended before SIG{sig} after {delay:?}: long_scenario is too short"
            );
            if let Err(how) = same_bytes(&std::fs::read(&log).unwrap(), &earlier) {
                panic!("SIG{sig} after {delay:?} changed the earlier log: {how}");
            }
            let interrupted = dir.path().join("long.interrupted.mcap");
            let incomplete = dir.path().join("long.incomplete.mcap");
            if *sig == "KILL" {
                assert_eq!(status, -1, "killed");
                match read_log_file(&incomplete) {
                    Ok(part) => rows += part.status.rows,
                    Err(e) => {
                        assert!(e.contains("no complete chunk") || e.contains("bad magic"), "{e}");
                        unrecoverable += 1;
                    }
                }
                let _ = std::fs::remove_file(&incomplete);
            } else {
                assert_eq!(status, if *sig == "INT" { 130 } else { 143 }, "{err}");
                let back = read_log_file(&interrupted).unwrap();
                assert!(back.status.complete);
                finished += 1;
                rows += back.status.rows;
                std::fs::remove_file(&interrupted).unwrap();
                assert!(!incomplete.exists());
            }
        }
        report.push(format!(
            "SIG{sig}: {finished} finished logs, {unrecoverable} unrecoverable, {rows} rows in all"
        ));
    }
    eprintln!("{}", report.join("\n"));
}

//! The `ttwr-sim` binary run as a process: listing, showing, running, the paper command and its
//! summary.json, and clear errors with a non-zero exit for bad input.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::process::Command;

fn ttwr_sim(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_ttwr-sim")).args(args).output().unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

#[test]
fn controllers_are_listed_with_their_equations() {
    let (ok, out, _) = ttwr_sim(&["controllers"]);
    assert!(ok);
    for c in ttwr_sim::ControllerChoice::ALL {
        let line = out.lines().find(|l| l.split_whitespace().next() == Some(c.name()));
        assert!(line.is_some_and(|l| l.contains(c.summary())), "{} missing: {out}", c.name());
    }
}

#[test]
fn scenarios_and_show() {
    let (ok, out, _) = ttwr_sim(&["scenarios"]);
    assert!(ok);
    for name in ttwr_sim::scenario::builtins::NAMES {
        assert!(out.contains(name), "{name} missing from `scenarios`");
    }
    let (ok, toml, _) = ttwr_sim(&["show", "paper-case3"]);
    assert!(ok);
    assert!(toml.contains("d0_m = 0.04"));
    let (ok, _, err) = ttwr_sim(&["show", "nope"]);
    assert!(!ok && err.contains("unknown scenario `nope`"), "{err}");
}

#[test]
fn run_a_toml_file_and_reject_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("short.toml");
    std::fs::write(
        &scenario,
        "name = \"short\"\nduration_s = 0.5\n[disturbance]\nonset_s = 0.1\nlevel = \"acceleration\"\n",
    )
    .unwrap();
    let log = dir.path().join("short.mcap");
    let (ok, out, err) = ttwr_sim(&[
        "run",
        scenario.to_str().unwrap(),
        "--controller",
        "fldc",
        "--mode",
        "sampled",
        "--out",
        log.to_str().unwrap(),
        "--compression",
        "none",
    ]);
    assert!(ok, "{out}\n{err}");
    assert!(out.contains("short") && log.exists());
    assert!(std::fs::metadata(&log).unwrap().len() > 1000);

    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "dt_s = [1, 2]").unwrap();
    let (ok, _, err) = ttwr_sim(&["run", bad.to_str().unwrap()]);
    assert!(!ok && err.contains("malformed scenario TOML"), "{err}");
    std::fs::write(&bad, "[plant]\nr_m = -1.0").unwrap();
    let (ok, _, err) = ttwr_sim(&["run", bad.to_str().unwrap()]);
    assert!(!ok && err.contains("r_m"), "{err}");
    let (ok, _, err) = ttwr_sim(&["run", "paper-ideal", "--controller", "pid"]);
    assert!(!ok && err.contains("unknown controller `pid`"), "{err}");
    let (ok, _, err) = ttwr_sim(&["run", "paper-ideal", "--mode", "fast"]);
    assert!(!ok && err.contains("unknown mode"), "{err}");
    // a run that fails still writes its log and exits non-zero with the reason
    let failing = dir.path().join("case2.mcap");
    let (ok, _, err) =
        ttwr_sim(&["run", "paper-case2", "--controller", "rafldc-sat", "--out", failing.to_str().unwrap()]);
    assert!(!ok && err.contains("e_theta1"), "{err}");
    assert!(failing.exists());
    // … and its summary next to it, the same object as an entry of `paper`'s summary.json.
    let summary: ttwr_sim::Summary =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("case2.summary.json")).unwrap())
            .unwrap();
    assert!(!summary.survived && summary.scenario == "paper-case2");
    let elsewhere = dir.path().join("s.json");
    let (ok, out, err) = ttwr_sim(&[
        "run",
        "paper-case2",
        "--controller",
        "robust",
        "--out",
        failing.to_str().unwrap(),
        "--summary",
        elsewhere.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(out.contains("summary: "), "{out}");
    let summary: ttwr_sim::Summary =
        serde_json::from_str(&std::fs::read_to_string(&elsewhere).unwrap()).unwrap();
    assert!(summary.survived && summary.controller == "robust");
}

#[test]
fn paper_writes_every_run_and_a_documented_summary() {
    let dir = tempfile::tempdir().unwrap();
    let (ok, out, err) = ttwr_sim(&["paper", "--out", dir.path().to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(out.contains("24 runs"));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap()).unwrap();
    let runs = summary.as_array().unwrap();
    assert_eq!(runs.len(), 24);
    for run in runs {
        for key in ["scenario", "controller", "mode", "survived", "t_end", "failure", "gamma_hat", "windows"]
        {
            assert!(run.get(key).is_some(), "{key} missing");
        }
        assert_eq!(run["gamma_hat"].as_array().unwrap().len(), 4);
        let windows = run["windows"].as_object().unwrap();
        assert_eq!(windows.keys().collect::<Vec<_>>(), ["0-50", "25-50", "40-50"]);
        if let Some(w) = windows["0-50"].as_object() {
            for key in ttwr_sim::record::WindowMetrics::FIELDS {
                assert!(w.contains_key(key), "{key}");
            }
            assert_eq!(w.len(), ttwr_sim::record::WindowMetrics::FIELDS.len(), "{w:?}");
        }
        let name = format!(
            "{}__{}__{}.mcap",
            run["scenario"].as_str().unwrap(),
            run["controller"].as_str().unwrap(),
            run["mode"].as_str().unwrap()
        );
        assert!(dir.path().join(name).exists());
    }
    let ideal_fldc =
        runs.iter().find(|r| r["scenario"] == "paper-ideal" && r["controller"] == "fldc").unwrap();
    assert_eq!(ideal_fldc["survived"], true);
    assert!(ideal_fldc["failure"].is_null());
    // A finished run leaves no lock file behind (issue 27: a 0-byte one stayed in every folder).
    assert!(!dir.path().join(ttwr_sim::run::LOCK_FILE).exists());
    a_second_run_is_refused_and_a_killed_one_damages_nothing(dir.path());
}

/// Every file of `dir` but the lock and the `.incomplete` ones, with a CRC of its bytes.
fn snapshot(dir: &std::path::Path) -> std::collections::BTreeMap<String, u32> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .map(|p| (p.file_name().unwrap().to_string_lossy().into_owned(), p))
        .filter(|(n, _)| !ttwr_sim::log::is_temp_name(n) && n != ttwr_sim::run::LOCK_FILE)
        .map(|(n, p)| (n, crc32fast::hash(&std::fs::read(p).unwrap())))
        .collect()
}

/// On a folder holding a complete `paper` output: a re-run is started, a concurrent one is
/// refused at once with one line, the re-run is killed (SIGKILL) while it writes, and every
/// complete output of the first run is still there, byte for byte.
fn a_second_run_is_refused_and_a_killed_one_damages_nothing(dir: &std::path::Path) {
    let before = snapshot(dir);
    assert_eq!(before.len(), 25, "{before:?}");
    let mut rerun = Command::new(env!("CARGO_BIN_EXE_ttwr-sim"))
        .args(["paper", "--out", dir.to_str().unwrap()])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let incomplete = || {
        std::fs::read_dir(dir)
            .unwrap()
            .filter(|e| ttwr_sim::log::is_temp_name(&e.as_ref().unwrap().file_name().to_string_lossy()))
            .count()
    };
    let t0 = std::time::Instant::now();
    while incomplete() == 0 {
        assert!(t0.elapsed().as_secs() < 60, "the re-run never started writing");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let (ok, _, err) = ttwr_sim(&["paper", "--out", dir.to_str().unwrap()]);
    assert!(!ok && err.contains("is in use by another ttwr-sim run"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    std::thread::sleep(std::time::Duration::from_millis(1500));
    rerun.kill().unwrap();
    rerun.wait().unwrap();
    assert_eq!(snapshot(dir), before, "a killed re-run changed a complete output");
    // What the killed run was writing is left as .incomplete files, read back as truncated (or
    // complete, when the kill came between the footer and the rename).
    let mut recovered = 0;
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if !p.file_name().is_some_and(|n| ttwr_sim::log::is_temp_name(&n.to_string_lossy())) {
            continue;
        }
        if let Ok(log) = ttwr_sim::log::read_log_file(&p) {
            assert!(log.status.rows > 0 || log.status.truncated());
            recovered += log.status.rows;
        }
    }
    eprintln!("killed re-run: {} .incomplete logs, {recovered} rows recoverable", incomplete());
    // Once the re-run is gone, the folder is free again.
    drop(ttwr_sim::run::FolderLock::acquire(dir).unwrap());
}

#[test]
fn recover_rewrites_a_log_cut_short_as_a_valid_one() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("ten.toml");
    std::fs::write(&scenario, "name = \"ten\"\nduration_s = 10.0\n").unwrap();
    let log = dir.path().join("ten.mcap");
    let (ok, _, err) = ttwr_sim(&["run", scenario.to_str().unwrap(), "--out", log.to_str().unwrap()]);
    assert!(ok, "{err}");
    let bytes = std::fs::read(&log).unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let part = ttwr_sim::log::read_log_file(&cut).unwrap();
    assert!(part.status.truncated() && part.status.rows > 0);
    let (ok, out, err) = ttwr_sim(&["recover", cut.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(out.contains(&format!("{} messages", part.status.messages)), "{out}");
    // `run` writes zstd chunks, and the recovery says it kept them (it once re-encoded as LZ4).
    assert!(out.contains("(zstd chunks, as the source's)"), "{out}");
    let fixed = ttwr_sim::log::read_log_file(&dir.path().join("cut.recovered.mcap")).unwrap();
    assert!(fixed.status.complete && fixed.status.rows == part.status.rows);
    let (ok, _, err) = ttwr_sim(&["recover", scenario.to_str().unwrap()]);
    assert!(!ok && err.contains("ten.toml") && err.contains("not an MCAP file"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}

#[test]
fn unsafe_scenario_names_are_refused_and_nothing_is_written_outside_out() {
    let dir = tempfile::tempdir().unwrap();
    let inner = dir.path().join("a").join("b");
    std::fs::create_dir_all(&inner).unwrap();
    for (name, expected) in [
        ("../../escaped/x", "character '/' at position 3"),
        ("/tmp/ttwr-absolute", "character '/' at position 1"),
        ("", "must not be empty"),
        ("..", "contains `..`"),
        ("a b", "character ' ' at position 2"),
    ] {
        let toml = inner.join("s.toml");
        std::fs::write(&toml, format!("name = {name:?}\nduration_s = 0.1\n")).unwrap();
        let (ok, _, err) = Command::new(env!("CARGO_BIN_EXE_ttwr-sim"))
            .current_dir(&inner)
            .args(["run", "s.toml"])
            .output()
            .map(|o| (o.status.success(), (), String::from_utf8_lossy(&o.stderr).into_owned()))
            .unwrap();
        assert!(!ok && err.contains(expected) && err.contains("s.toml"), "{name:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
    }
    // Nothing at all was created: no escaped/, no out/, no log.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    assert_eq!(std::fs::read_dir(&inner).unwrap().count(), 1, "only s.toml");
    assert!(!std::path::Path::new("/tmp/ttwr-absolute__rafldc-sat__continuous.mcap").exists());
    // Every output path of a valid name stays inside the folder.
    for name in ttwr_sim::scenario::builtins::NAMES.iter().copied().chain(["x", "a.b-c_d"]) {
        for c in ttwr_sim::ControllerChoice::ALL {
            let p = ttwr_sim::run::mcap_path(dir.path(), name, c, ttwr_sim::Mode::Sampled);
            assert_eq!(p.parent(), Some(dir.path()));
        }
    }
}

#[test]
fn paper_with_one_blocked_log_writes_every_summary_and_names_the_failed_run() {
    let dir = tempfile::tempdir().unwrap();
    // A folder where one run's temporary log must go: that run cannot write its log.
    std::fs::create_dir(dir.path().join("paper-ideal__fldc__continuous.incomplete.mcap")).unwrap();
    let (ok, out, err) = ttwr_sim(&["paper", "--out", dir.path().to_str().unwrap()]);
    assert!(!ok);
    assert!(err.contains("1 of 24 runs failed") && err.contains("paper-ideal with fldc ("), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert_eq!(out.lines().filter(|l| l.starts_with("paper-")).count(), 24, "the table has every run");
    let summary: Vec<ttwr_sim::Summary> =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary.len(), 24);
    let unfinished: Vec<_> = summary.iter().filter(|s| ttwr_sim::run::is_unfinished(s)).collect();
    assert_eq!(unfinished.len(), 1);
    assert_eq!((unfinished[0].scenario.as_str(), unfinished[0].controller.as_str()), ("paper-ideal", "fldc"));
    let logs = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".mcap") && !ttwr_sim::log::is_temp_name(n))
        .count();
    assert_eq!(logs, 23, "every log but the blocked one");
}

#[test]
fn runs_over_the_size_limit_are_refused_before_they_start() {
    let dir = tempfile::tempdir().unwrap();
    let huge = dir.path().join("huge.toml");
    std::fs::write(&huge, "name = \"huge\"\nduration_s = 1e6\n").unwrap();
    let log = dir.path().join("o").join("huge.mcap");
    let (h, l) = (huge.to_str().unwrap(), log.to_str().unwrap());
    let (ok, _, err) = ttwr_sim(&["run", h, "--out", l]);
    assert!(!ok && err.contains("about 684.5 GiB") && err.contains("--max-log-bytes"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(!dir.path().join("o").exists(), "nothing was created");
    let ten = dir.path().join("ten.toml");
    std::fs::write(&ten, "name = \"ten\"\nduration_s = 10.0\n").unwrap();
    let t = ten.to_str().unwrap();
    let (ok, _, err) = ttwr_sim(&["run", t, "--out", l, "--max-log-bytes", "1M"]);
    // 1M is 10^6 bytes: under a MiB, said in KiB.
    assert!(!ok && err.contains("over the limit of 976.6 KiB"), "{err}");
    let (ok, _, err) = ttwr_sim(&["run", t, "--out", l, "--max-log-bytes", "lots"]);
    assert!(!ok && err.contains("invalid --max-log-bytes: `lots` is not a size"), "{err}");
    let (ok, _, err) = ttwr_sim(&["run", t, "--out", l, "--max-log-bytes", "20MiB"]);
    assert!(ok, "{err}");
}

#[test]
fn implausible_parameters_and_bad_input_give_one_line_naming_the_file_or_field_once() {
    let dir = tempfile::tempdir().unwrap();
    let toml = dir.path().join("odd.toml");
    let t = toml.to_str().unwrap();
    let log = dir.path().join("odd.mcap");
    let l = log.to_str().unwrap();
    for (body, field) in [
        ("[plant]\nd0_m = 1e6\n", "plant.d0_m"),
        ("[plant]\nm0_kg = 1e30\n", "plant.m0_kg"),
        ("[plant]\nm0_kg = 1e-30\n", "plant.m0_kg"),
        ("tau_max_nm = 1e-12\n", "tau_max_nm"),
    ] {
        std::fs::write(&toml, format!("name = \"odd\"\nduration_s = 0.2\n{body}")).unwrap();
        let (ok, _, err) = ttwr_sim(&["run", t, "--out", l]);
        assert!(!ok && err.contains(&format!("`{field}`")) && err.contains("allow_implausible"), "{err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert_eq!(err.matches("odd.toml").count(), 1, "{err}");
        std::fs::write(&toml, format!("name = \"odd\"\nduration_s = 0.2\nallow_implausible = true\n{body}"))
            .unwrap();
        let (_, out, err) = ttwr_sim(&["run", t, "--out", l]);
        assert!(out.contains("odd") && !err.contains("implausible"), "{field}: {err}");
    }
    let missing = dir.path().join("missing.toml");
    let (ok, _, err) = ttwr_sim(&["run", missing.to_str().unwrap()]);
    assert!(!ok && err.contains("missing.toml") && err.matches("No such file").count() == 1, "{err}");
    let (ok, _, err) = ttwr_sim(&["run", "paper-ideal", "--out", l, "--compression", "brotli"]);
    assert!(!ok && err.contains("invalid --compression: `brotli`: expected none, lz4 or zstd"), "{err}");
    std::fs::write(&toml, "name = \"odd\"\nduration_s = [1, 2]\n").unwrap();
    let (ok, _, err) = ttwr_sim(&["run", t]);
    assert!(
        !ok && err.contains("odd.toml: malformed scenario TOML") && err.contains("(line 2, column 14)"),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    // A short run's table marks the windows it did not complete.
    std::fs::write(&toml, "name = \"odd\"\nduration_s = 5.0\n").unwrap();
    let (ok, out, err) = ttwr_sim(&["run", t, "--out", l]);
    assert!(ok, "{err}");
    assert!(out.contains("* the run ended before the window's end"), "{out}");
    assert!(out.lines().any(|line| line.starts_with("odd ") && line.contains('*')), "{out}");
}

#[test]
fn the_table_labels_its_columns_by_the_scenario_windows() {
    let dir = tempfile::tempdir().unwrap();
    let toml = dir.path().join("short.toml");
    std::fs::write(&toml, "name = \"short\"\nduration_s = 2.0\nwindows = [[0.0, 2.0], [1.5, 2.0]]\n")
        .unwrap();
    let log = dir.path().join("short.mcap");
    let (ok, out, err) =
        ttwr_sim(&["run", toml.to_str().unwrap(), "--controller", "fldc", "--out", log.to_str().unwrap()]);
    assert!(ok, "{err}");
    let windows_line = out.lines().nth(1).unwrap();
    assert!(windows_line.contains("0-2 s") && windows_line.contains("1.5-2 s"), "{out}");
    assert!(!out.contains("0-50") && !out.contains("40-50"), "{out}");
    // Both windows are complete, so the row has numbers, not dashes or stars.
    let row = out.lines().find(|l| l.starts_with("short ")).unwrap();
    assert!(!row.contains(" - ") && !row.contains('*'), "{row}");
    assert!(out.contains("gamma0: the adaptive bound"), "{out}");
}

#[test]
fn a_reader_that_closed_the_pipe_ends_the_output_quietly() {
    // `ttwr-sim show NAME | head -1`: the reader goes away; print! would panic ("failed printing
    // to stdout"), ttwr-sim stops writing and exits 0 with nothing on stderr.
    for args in [&["show", "paper-case1"][..], &["scenarios"], &["controllers"]] {
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_ttwr-sim"))
            .args(args)
            .stdout(writer)
            .stderr(std::process::Stdio::piped())
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{args:?}: {:?} {stderr}", out.status);
        assert!(stderr.is_empty(), "{args:?}: {stderr}");
    }
}

#[test]
fn the_default_compression_is_the_libraries_and_every_name_is_used() {
    // The CLI's `--compression` default is `LogCompression::default()`, and each name writes
    // chunks with its own compression (read back from the log's chunk index).
    let dir = tempfile::tempdir().unwrap();
    let chunk_compressions = |args: &[&str]| {
        let log = dir.path().join("c.mcap");
        let log_s = log.to_str().unwrap().to_owned();
        let mut all = vec!["run", "paper-ideal", "--controller", "fldc", "--out", log_s.as_str()];
        all.extend_from_slice(args);
        let (ok, _, err) = ttwr_sim(&all);
        assert!(ok, "{err}");
        let bytes = std::fs::read(&log).unwrap();
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        let names: std::collections::BTreeSet<String> =
            summary.chunk_indexes.iter().map(|c| c.compression.clone()).collect();
        names
    };
    let default = ttwr_sim::log::LogCompression::default().name();
    assert_eq!(default, "zstd");
    assert_eq!(chunk_compressions(&[]), [default.to_owned()].into());
    for (name, in_file) in [("none", ""), ("lz4", "lz4"), ("zstd", "zstd")] {
        assert_eq!(chunk_compressions(&["--compression", name]), [in_file.to_owned()].into(), "{name}");
    }
}

/// With no `--controller`, `run` uses the default controller, `robust`, which tracks the literal
/// case 1 to the end where the printed controllers jackknife at the disturbance onset.
#[test]
fn run_without_a_controller_flag_runs_robust_and_case1_survives() {
    assert_eq!(ttwr_sim::ControllerChoice::DEFAULT, ttwr_sim::ControllerChoice::Robust);
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("case1.mcap");
    let (ok, out, err) = ttwr_sim(&["run", "paper-case1", "--out", log.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(out.lines().any(|l| l.starts_with("paper-case1") && l.contains(" robust ")), "{out}");
    let summary: ttwr_sim::Summary =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("case1.summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary.controller, "robust");
    assert!(summary.survived && (summary.t_end - 50.0).abs() < 1e-9, "{summary:?}");
}

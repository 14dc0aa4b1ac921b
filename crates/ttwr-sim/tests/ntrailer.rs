//! N-trailer runs in the simulator: the built-in lemniscates meet the goal (N = 2, 3: RMS lateral
//! error of the last trailer ≤ 10 mm over the second half, continuous and sampled at 33 ms),
//! their MCAP log has every body in the 3D scene at the chain's geometry, the CLI runs them,
//! and they stay out of the paper's name list.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use std::collections::{BTreeMap, BTreeSet};
use std::io::Cursor;
use std::process::Command;

use ttwr_sim::log::{LogCompression, ReadOptions, read_log_from};
use ttwr_sim::ntrailer::{CHAIN_FIELDS, CHAIN_MESSAGE, CHAIN_TOPIC, ChainMcapSink, chain_values};
use ttwr_sim::ntrailer::{ChainRecord, ChainSink, ChainSummary, NullChainSink, run_chain};
use ttwr_sim::scenario::builtins::{self, lemniscate_scenario};
use ttwr_sim::{Mode, SimError};

#[test]
fn two_and_three_trailer_lemniscates_meet_the_goal() {
    for name in ["ntrailer-2-lemniscate", "ntrailer-3-lemniscate"] {
        let s = builtins::ntrailer_builtin(name).unwrap();
        for mode in [Mode::Continuous, Mode::Sampled] {
            let summary = run_chain(&s, mode, &mut NullChainSink).unwrap();
            println!("{}", summary.line());
            assert!(summary.survived, "{name} {mode}");
            assert!(
                summary.rms_lateral_last_half_m <= 0.010,
                "{name} {mode}: {}",
                summary.rms_lateral_last_half_m
            );
            assert!(summary.max_abs_hitch_rad < 1.5 && summary.max_abs_tau_nm <= 1.0);
            assert_eq!(summary.steps, 120_000);
        }
    }
}

#[test]
fn the_log_shows_every_body_at_the_chain_geometry() {
    let s = lemniscate_scenario(3, 2.0);
    let mut buf = Cursor::new(Vec::new());
    {
        let mut sink = ChainMcapSink::new(&mut buf, &s, LogCompression::Lz4).unwrap();
        let summary = run_chain(&s, Mode::Continuous, &mut sink).unwrap();
        assert!(summary.survived);
    }
    let bytes = buf.into_inner();
    let mut per_topic: BTreeMap<String, usize> = BTreeMap::new();
    let mut frames = BTreeSet::new();
    let mut scene_ids = BTreeSet::new();
    let mut worst_bar: f64 = 0.0;
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let m = message.unwrap();
        *per_topic.entry(m.channel.topic.clone()).or_default() += 1;
        if m.channel.topic == CHAIN_TOPIC {
            assert_eq!(
                (m.channel.message_encoding.as_str(), m.channel.schema.as_ref().unwrap().name.as_str()),
                ("protobuf", "ttwr.ChainLoop")
            );
            continue;
        }
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        match m.channel.topic.as_str() {
            "/tf" => {
                let mut at = BTreeMap::new();
                for t in v["transforms"].as_array().unwrap() {
                    let id = t["child_frame_id"].as_str().unwrap().to_owned();
                    at.insert(
                        id.clone(),
                        (t["translation"]["x"].as_f64().unwrap(), t["translation"]["y"].as_f64().unwrap()),
                    );
                    frames.insert(id);
                }
                // Consecutive axles are one hitch bar (0.17 m) apart.
                for (a, b) in [("tractor", "trailer1"), ("trailer1", "trailer2"), ("trailer2", "trailer3")] {
                    let (pa, pb) = (at[a], at[b]);
                    worst_bar = worst_bar.max(((pa.0 - pb.0).hypot(pa.1 - pb.1) - 0.17).abs());
                }
            }
            "/scene" => {
                for e in v["entities"].as_array().unwrap() {
                    scene_ids.insert(e["id"].as_str().unwrap().to_owned());
                }
            }
            other => panic!("unexpected topic {other}"),
        }
    }
    let want: BTreeSet<String> =
        ["tractor", "trailer1", "trailer2", "trailer3", "reference"].map(String::from).into();
    assert_eq!(frames, want);
    assert!(
        want.iter().all(|f| scene_ids.contains(f)) && scene_ids.contains("reference-path"),
        "{scene_ids:?}"
    );
    assert!(worst_bar < 1e-12, "hitch bars off by {worst_bar} m");
    // 2 s at 20 ms: 101 transforms and chain messages, one scene.
    assert_eq!(per_topic["/tf"], 101);
    assert_eq!(per_topic[CHAIN_TOPIC], 101);
    assert_eq!(per_topic["/scene"], 1);
}

/// Passes every record on to a log and keeps it.
struct Kept<S> {
    log: S,
    records: Vec<ChainRecord>,
}

impl<S: ChainSink> ChainSink for Kept<S> {
    fn on_record(&mut self, r: &ChainRecord) -> Result<(), SimError> {
        self.records.push(*r);
        self.log.on_record(r)
    }
    fn end(&mut self, summary: &ChainSummary) -> Result<(), SimError> {
        self.log.end(summary)
    }
}

/// The two laws on the lemniscate and a reversing chain, both modes: `/ttwr/chain` read back by
/// the log reader holds every record's numbers bit for bit at their field names, and an
/// independent protobuf decoder (prost) reads the same; the columns can be chosen by name.
#[test]
fn the_chain_log_reads_back_to_the_same_numbers() {
    #[derive(Clone, PartialEq, prost::Message)]
    struct Some3 {
        #[prost(double, tag = "1")]
        t: f64,
        #[prost(double, tag = "3")]
        lateral_error: f64,
        #[prost(double, tag = "17")]
        psi5: f64,
    }
    for name in ["ntrailer-3-lemniscate", "ntrailer-2-reverse-park"] {
        let mut s = builtins::ntrailer_builtin(name).unwrap();
        s.duration_s = s.duration_s.min(6.0);
        for mode in [Mode::Continuous, Mode::Sampled] {
            let mut buf = Cursor::new(Vec::new());
            let records = {
                let log = ChainMcapSink::new(&mut buf, &s, LogCompression::Zstd).unwrap();
                let mut kept = Kept { log, records: Vec::new() };
                run_chain(&s, mode, &mut kept).unwrap();
                kept.records
            };
            let bytes = buf.into_inner();
            let read = read_log_from(Cursor::new(&bytes), &ReadOptions::of(CHAIN_MESSAGE)).unwrap();
            assert!(read.status.complete && !read.status.truncated(), "{name} {mode}: {:?}", read.status);
            assert_eq!(read.fields, CHAIN_FIELDS);
            assert_eq!(read.status.rows as usize, records.len());
            assert!(records.len() > 100);
            for (row, r) in records.iter().enumerate() {
                let want = chain_values(r);
                for (k, column) in read.columns.iter().enumerate() {
                    assert_eq!(
                        column[row].to_bits(),
                        want[k].to_bits(),
                        "{name} {mode} row {row} {}",
                        CHAIN_FIELDS[k]
                    );
                }
                assert_eq!(want[1] as usize, s.trailers);
            }
            let mut prost_rows = 0;
            for message in mcap::MessageStream::new(&bytes).unwrap() {
                let m = message.unwrap();
                if m.channel.topic == CHAIN_TOPIC {
                    let p = <Some3 as prost::Message>::decode(&m.data[..]).unwrap();
                    let r = &records[prost_rows];
                    assert_eq!((p.t, p.lateral_error, p.psi5), (r.t_s, r.lateral_error_m, r.hitch_rad[4]));
                    prost_rows += 1;
                }
            }
            assert_eq!(prost_rows, records.len());
            let some = ReadOptions::of(CHAIN_MESSAGE).with_columns(&["psi2", "t"]).unwrap();
            let read = read_log_from(Cursor::new(&bytes), &some).unwrap();
            assert_eq!(read.fields, ["t", "psi2"]);
            assert!(read.columns[1].iter().zip(&records).all(|(v, r)| *v == r.hitch_rad[1]));
            let control = read_log_from(Cursor::new(&bytes), &ReadOptions::default()).unwrap_err();
            assert!(control.contains("no /ttwr/control channel of schema ttwr.ControlLoop"), "{control}");
        }
    }
}

#[test]
fn invalid_chain_scenarios_name_the_field() {
    let mut s = lemniscate_scenario(2, 1.0);
    s.trailers = 6;
    let err = run_chain(&s, Mode::Continuous, &mut NullChainSink).unwrap_err();
    assert!(matches!(&err, SimError::InvalidScenario { field, .. } if field == "trailers"), "{err}");
    let mut s = lemniscate_scenario(2, 1.0);
    s.sample_period_s = 0.0335;
    let err = run_chain(&s, Mode::Sampled, &mut NullChainSink).unwrap_err();
    assert!(matches!(&err, SimError::InvalidScenario { field, .. } if field == "sample_period_s"), "{err}");
}

#[test]
fn chain_names_are_not_paper_case_studies() {
    for name in builtins::NTRAILER_NAMES {
        assert!(!ttwr_sim::scenario::builtins::NAMES.contains(&name));
        assert!(ttwr_sim::scenario::builtins::builtin(name).is_err());
        assert_eq!(builtins::ntrailer_builtin(name).unwrap().name, name);
    }
    assert!(builtins::ntrailer_builtin("ntrailer-6-lemniscate").is_err());
}

#[test]
fn the_cli_runs_a_chain_and_refuses_another_controller() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("n1.mcap");
    let run = |extra: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_ttwr-sim"))
            .args(["run", "ntrailer-1-lemniscate", "--out", log.to_str().unwrap()])
            .args(extra)
            .output()
            .unwrap();
        (
            out.status.success(),
            String::from_utf8_lossy(&out.stdout).into_owned(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    let (ok, out, err) = run(&["--mode", "sampled"]);
    assert!(ok, "{err}");
    assert!(out.contains("ran to the end") && log.exists(), "{out}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(log.with_extension("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["trailers"], 1);
    assert_eq!(summary["mode"], "sampled");
    let (ok, _, err) = run(&["--controller", "rafldc"]);
    assert!(!ok && err.contains("invalid --controller `rafldc`") && err.lines().count() == 1, "{err}");
    let out = Command::new(env!("CARGO_BIN_EXE_ttwr-sim")).arg("scenarios").output().unwrap();
    let listing = String::from_utf8_lossy(&out.stdout);
    assert!(builtins::NTRAILER_NAMES.iter().all(|n| listing.contains(n)));
}

/// The reversing goals (docs/ntrailer.md, "Reversing"): two and three trailers backing around a
/// circle of R = 1.5 m (RMS lateral error of the last trailer over the last 10 s ≤ 10 mm and
/// 20 mm, max |ψ| ≤ 0.7 rad) and two backing into a bay (≤ 2 cm and 2° from it), both modes,
/// |τ| ≤ 1 N·m, with the LQ law.
#[test]
fn the_reversing_builtins_meet_the_goals() {
    for (name, rms_limit_m) in [("ntrailer-2-reverse-circle", 0.010), ("ntrailer-3-reverse-circle", 0.020)] {
        let s = builtins::ntrailer_builtin(name).unwrap();
        for mode in [Mode::Continuous, Mode::Sampled] {
            let summary = run_chain(&s, mode, &mut NullChainSink).unwrap();
            println!("{}", summary.line());
            assert!(summary.survived && summary.controller == "chain-lq", "{name} {mode}");
            assert_eq!(summary.tail_s, 10.0);
            assert!(
                summary.rms_lateral_tail_m <= rms_limit_m,
                "{name} {mode}: {}",
                summary.rms_lateral_tail_m
            );
            assert!(summary.max_abs_hitch_rad <= 0.7 && summary.max_abs_tau_nm <= 1.0, "{name} {mode}");
        }
    }
    let s = builtins::ntrailer_builtin("ntrailer-2-reverse-park").unwrap();
    let [bay_x, bay_y, bay_heading] = builtins::REVERSE_PARK_BAY;
    // The reference stops in the bay: the final error against it is the error against the bay.
    let end = s.track.point(s.duration_s);
    assert!((end.0 - bay_x).abs() < 1e-12 && (end.1 - bay_y).abs() < 1e-12, "{end:?}");
    assert_eq!(bay_heading, 0.0);
    for mode in [Mode::Continuous, Mode::Sampled] {
        let summary = run_chain(&s, mode, &mut NullChainSink).unwrap();
        println!("{}", summary.line());
        assert!(summary.survived, "{mode}");
        assert!(
            summary.final_position_error_m <= 0.02
                && summary.final_heading_error_rad.abs() <= 2f64.to_radians(),
            "{mode}: {} m, {} rad",
            summary.final_position_error_m,
            summary.final_heading_error_rad
        );
    }
}

#[test]
fn a_reversing_chain_refuses_the_forward_cascade() {
    let mut s = builtins::ntrailer_builtin("ntrailer-2-reverse-circle").unwrap();
    s.controller = ttwr_sim::scenario::ChainLawKind::ChainCascade;
    let err = run_chain(&s, Mode::Continuous, &mut NullChainSink).unwrap_err();
    assert!(matches!(err, SimError::InvalidScenario { .. }), "{err}");
    assert!(err.to_string().contains("chain-lq"), "{err}");
    // The LQ law also tracks forward.
    let mut s = lemniscate_scenario(2, 20.0);
    s.controller = ttwr_sim::scenario::ChainLawKind::ChainLq;
    let summary = run_chain(&s, Mode::Sampled, &mut NullChainSink).unwrap();
    assert!(summary.survived && summary.rms_lateral_last_half_m < 1e-3, "{}", summary.line());
}

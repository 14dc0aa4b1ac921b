//! Criterion benchmark of the N-trailer closed loop: a 10 s lemniscate run (10,000 RK4 steps,
//! continuous control, no log) for N = 1…5. Before measuring it prints each run's median step
//! cost over nine interleaved rounds and the N = 3 / N = 1 ratio (the goal: ≤ 2.5), and writes
//! the costs to `target/criterion/ntrailer_step_cost_us.json` for the figure script. A second
//! group times the two chain laws against each other on the same 10 s lemniscate (N = 2, 3,
//! continuous and sampled at 33 ms): the LQ law solves a Riccati equation per reference instant,
//! the cascade does not; it prints the median ratio of nine interleaved rounds.

#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::time::Instant;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use ttwr_sim::Mode;
use ttwr_sim::ntrailer::{NullChainSink, run_chain};
use ttwr_sim::scenario::ChainLawKind;
use ttwr_sim::scenario::builtins::lemniscate_scenario;

const DURATION_S: f64 = 10.0;

/// Wall time of one step [µs] of one run with `trailers` trailers.
fn step_us(trailers: usize) -> f64 {
    let s = lemniscate_scenario(trailers, DURATION_S);
    let start = Instant::now();
    let summary = run_chain(&s, Mode::Continuous, &mut NullChainSink).unwrap();
    assert!(summary.survived);
    start.elapsed().as_secs_f64() * 1e6 / summary.steps as f64
}

/// The median step cost [µs] of each N = 1…5 over `rounds` rounds, the N interleaved within a
/// round so that a shared machine's load drifts over all of them alike.
fn median_step_us(rounds: usize) -> Vec<f64> {
    let mut times: Vec<Vec<f64>> = (0..5).map(|_| Vec::with_capacity(rounds)).collect();
    for _ in 0..rounds {
        for (n, t) in times.iter_mut().enumerate() {
            t.push(step_us(n + 1));
        }
    }
    times
        .into_iter()
        .map(|mut t| {
            t.sort_by(f64::total_cmp);
            t[rounds / 2]
        })
        .collect()
}

fn benches(c: &mut Criterion) {
    let costs = median_step_us(9);
    for (n, cost) in costs.iter().enumerate() {
        eprintln!("ntrailer step cost, N = {}: {cost:.3} us", n + 1);
    }
    eprintln!("ntrailer step cost ratio N = 3 / N = 1: {:.2}", costs[2] / costs[0]);
    // For benches/python/ntrailer_step_cost.py, beside criterion's own results.
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map_or_else(|| std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target"), Into::into);
    let json: serde_json::Map<String, serde_json::Value> =
        (1..=5).zip(&costs).map(|(n, c)| (n.to_string(), serde_json::Value::from(*c))).collect();
    let path = target.join("criterion/ntrailer_step_cost_us.json");
    if let Err(e) = std::fs::create_dir_all(target.join("criterion"))
        .and_then(|()| std::fs::write(&path, serde_json::Value::Object(json).to_string()))
    {
        eprintln!("warning: {}: cannot write the step costs: {e}", path.display());
    }
    let mut group = c.benchmark_group("ntrailer_lemniscate_10s");
    group.sample_size(10);
    for trailers in 1..=5 {
        let s = lemniscate_scenario(trailers, DURATION_S);
        group.bench_with_input(BenchmarkId::from_parameter(trailers), &s, |b, s| {
            b.iter(|| run_chain(s, Mode::Continuous, &mut NullChainSink).unwrap())
        });
    }
    group.finish();
}

/// Wall time [s] of one 10 s lemniscate run with `trailers` trailers under `law` in `mode`.
fn run_s(trailers: usize, law: ChainLawKind, mode: Mode) -> f64 {
    let mut s = lemniscate_scenario(trailers, DURATION_S);
    s.controller = law;
    let start = Instant::now();
    let summary = run_chain(&s, mode, &mut NullChainSink).unwrap();
    assert!(summary.survived);
    start.elapsed().as_secs_f64()
}

fn laws(c: &mut Criterion) {
    for trailers in [2, 3] {
        for mode in [Mode::Continuous, Mode::Sampled] {
            let mut ratios: Vec<f64> = (0..9)
                .map(|_| {
                    run_s(trailers, ChainLawKind::ChainLq, mode)
                        / run_s(trailers, ChainLawKind::ChainCascade, mode)
                })
                .collect();
            ratios.sort_by(f64::total_cmp);
            eprintln!(
                "chain-lq / chain-cascade, N = {trailers}, {mode}: {:.2} (median of 9 paired runs)",
                ratios[4]
            );
        }
    }
    let mut group = c.benchmark_group("ntrailer_laws_10s");
    group.sample_size(10);
    for law in ChainLawKind::ALL {
        let mut s = lemniscate_scenario(2, DURATION_S);
        s.controller = law;
        group.bench_with_input(BenchmarkId::new(law.name(), 2), &s, |b, s| {
            b.iter(|| run_chain(s, Mode::Continuous, &mut NullChainSink).unwrap())
        });
    }
    group.finish();
}

criterion_group!(ntrailer_benches, benches, laws);
criterion_main!(ntrailer_benches);

//! Criterion benchmark of the N-trailer closed loop: a 10 s lemniscate run (10,000 RK4 steps,
//! continuous control, no log) for N = 1…5. Before measuring it prints each run's median step
//! cost over a few runs and the N = 3 / N = 1 ratio (the goal: ≤ 2.5).

#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::time::Instant;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use ttwr_sim::Mode;
use ttwr_sim::builtins_ntrailer::lemniscate_scenario;
use ttwr_sim::ntrailer_run::{NullChainSink, run_chain};

const DURATION_S: f64 = 10.0;

/// Median wall time of one step [µs] over `runs` runs.
fn median_step_us(trailers: usize, runs: usize) -> f64 {
    let s = lemniscate_scenario(trailers, DURATION_S);
    let mut times: Vec<f64> = (0..runs)
        .map(|_| {
            let start = Instant::now();
            let summary = run_chain(&s, Mode::Continuous, &mut NullChainSink).unwrap();
            assert!(summary.survived);
            start.elapsed().as_secs_f64() * 1e6 / summary.steps as f64
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[runs / 2]
}

fn benches(c: &mut Criterion) {
    let costs: Vec<f64> = (1..=5).map(|n| median_step_us(n, 7)).collect();
    for (n, cost) in costs.iter().enumerate() {
        eprintln!("ntrailer step cost, N = {}: {cost:.3} us", n + 1);
    }
    eprintln!("ntrailer step cost ratio N = 3 / N = 1: {:.2}", costs[2] / costs[0]);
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

criterion_group!(ntrailer_benches, benches);
criterion_main!(ntrailer_benches);

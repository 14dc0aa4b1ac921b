//! Criterion benchmark of the parking planner: each goal scenario (parallel parking and the
//! 90° bay, N = 1, 2, 3) planned from scratch. Before measuring it prints one plan's wall time,
//! expansions, length and cusps per scenario.

#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::time::Instant;

use criterion::{Criterion, criterion_group, criterion_main};
use ttwr_core::plan::{PlanProblem, plan, scenarios};

fn cases() -> Vec<(String, PlanProblem)> {
    let mut out = Vec::new();
    for n in 1..=3 {
        out.push((format!("parallel_n{n}"), scenarios::parallel_parking(n)));
        out.push((format!("bay90_n{n}"), scenarios::bay_90(n)));
    }
    out
}

fn bench(c: &mut Criterion) {
    for (name, problem) in cases() {
        let t = Instant::now();
        match plan(&problem) {
            Ok(p) => println!(
                "{name}: {:.1} ms, {} expansions, {} shots, {:.3} m, {} cusps",
                t.elapsed().as_secs_f64() * 1e3,
                p.expansions,
                p.shots,
                p.length_m,
                p.cusps()
            ),
            Err(e) => println!("{name}: no plan ({e}) after {:.1} ms", t.elapsed().as_secs_f64() * 1e3),
        }
    }
    let mut group = c.benchmark_group("plan");
    group.sample_size(10);
    for (name, problem) in cases() {
        group.bench_function(&name, |b| b.iter(|| plan(&problem)));
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

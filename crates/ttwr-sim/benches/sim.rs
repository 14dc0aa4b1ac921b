//! Criterion benchmarks: one controller update, one plant RK4 step, and a whole 50 s
//! `paper-ideal` FLDC continuous run without and with MCAP logging (into memory), on the
//! simulation's thread (`mcap_in_memory*`) and on a writer thread (`threaded_*`), for each
//! chunk compression. Each `threaded_*` case first prints its log's size. The same run sampled
//! (`paper_ideal_fldc_sampled_50s`: control every 33 ms, plant every 1 ms).

#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector4;
use std::hint::black_box;
use std::io::Cursor;
use ttwr_core::Velocity;
use ttwr_sim::builtins::builtin;
use ttwr_sim::mcap_log::{LogCompression, McapSink, ThreadedMcapSink};
use ttwr_sim::plant::PlantState;
use ttwr_sim::record::NullSink;
use ttwr_sim::{ControllerChoice, Mode, Simulation};

fn benches(c: &mut Criterion) {
    let scenario = builtin("paper-ideal").unwrap();
    let sim = Simulation::new(&scenario, ControllerChoice::Fldc, Mode::Continuous).unwrap();
    let rafldc = Simulation::new(&scenario, ControllerChoice::RafldcSat, Mode::Continuous).unwrap();
    let q = nalgebra::Vector4::new(0.35, -0.58, 1.3, 1.25);
    let u = Velocity::new(0.05, 0.2);
    let gamma = Vector4::new(0.1, 0.2, 0.3, 0.4);
    c.bench_function("controller_update_rafldc_sat", |b| {
        b.iter(|| rafldc.controller().update(black_box(7.3), black_box(&q), black_box(&u), black_box(&gamma)))
    });
    let state = PlantState { q, nu: nalgebra::Vector2::new(0.05, 0.2) };
    let ctx = sim.plant().context(0.0);
    let tau = nalgebra::Vector2::new(0.1, -0.05);
    c.bench_function("plant_rk4_step", |b| {
        b.iter(|| sim.hold_step(&ctx, black_box(1.0), black_box(&state), black_box(&tau)))
    });
    let mut group = c.benchmark_group("paper_ideal_fldc_continuous_50s");
    group.sample_size(10);
    group.bench_function("unlogged", |b| b.iter(|| sim.run(&mut NullSink).unwrap()));
    group.bench_function("mcap_in_memory", |b| {
        b.iter(|| {
            let mut sink = McapSink::new(Cursor::new(Vec::with_capacity(40 << 20)), &sim).unwrap();
            sim.run(&mut sink).unwrap()
        })
    });
    group.bench_function("mcap_in_memory_uncompressed", |b| {
        b.iter(|| {
            let buf = Cursor::new(Vec::with_capacity(40 << 20));
            let mut sink = McapSink::with_compression(buf, &sim, LogCompression::None).unwrap();
            sim.run(&mut sink).unwrap()
        })
    });
    group.bench_function("mcap_in_memory_zstd", |b| {
        b.iter(|| {
            let buf = Cursor::new(Vec::with_capacity(40 << 20));
            let mut sink = McapSink::with_compression(buf, &sim, LogCompression::Zstd).unwrap();
            sim.run(&mut sink).unwrap()
        })
    });
    for compression in [LogCompression::None, LogCompression::Lz4, LogCompression::Zstd] {
        // Once, and only when the case is selected: a profile of the case then holds its runs.
        let size = std::cell::OnceCell::new();
        group.bench_function(format!("threaded_{}", compression.name()), |b| {
            size.get_or_init(|| {
                let mut log = Cursor::new(Vec::new());
                sim.run(&mut McapSink::with_compression(&mut log, &sim, compression).unwrap()).unwrap();
                eprintln!("log size, {}: {} bytes", compression.name(), log.get_ref().len());
            });
            b.iter(|| {
                let buf = Cursor::new(Vec::with_capacity(40 << 20));
                let sink = McapSink::with_compression(buf, &sim, compression).unwrap();
                sim.run(&mut ThreadedMcapSink::spawn(sink).unwrap()).unwrap()
            })
        });
    }
    group.finish();
    // Sampled-data FLDC (33 ms control period, 1 ms plant steps) against the continuous run
    // above: the controller is evaluated once per period instead of at every RK4 stage.
    let sampled = Simulation::new(&scenario, ControllerChoice::Fldc, Mode::Sampled).unwrap();
    let mut group = c.benchmark_group("paper_ideal_fldc_sampled_50s");
    group.sample_size(10);
    group.bench_function("unlogged", |b| b.iter(|| sampled.run(&mut NullSink).unwrap()));
    group.finish();
}

criterion_group!(sim_benches, benches);
criterion_main!(sim_benches);

//! Criterion benchmarks: one controller update, one plant RK4 step, and a whole 50 s
//! `paper-ideal` FLDC continuous run without and with MCAP logging (into memory), on the
//! simulation's thread (`mcap_in_memory*`) and on a writer thread (`threaded_*`), for each
//! chunk compression. Each `threaded_*` case first prints its log's size. The same run sampled
//! (`paper_ideal_fldc_sampled_50s`: control every 33 ms, plant every 1 ms). The writer thread's
//! work alone (`writer_only_fldc_continuous_50s/*`): the run's records, captured once, encoded
//! and written by an [`McapSink`] into a reused buffer; its time / 50,001 loops is the writer's
//! CPU time per loop record. The zstd codec alone on that log's bytes for several hash-table
//! sizes (`zstd_codec_50s/*`, the choice of [`LogCompression::ZSTD_HASH_LOG`]).

#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector4;
use std::hint::black_box;
use std::io::Cursor;
use ttwr_core::Velocity;
use ttwr_core::plant::Plant as _;
use ttwr_sim::log::LogCompression;
use ttwr_sim::log::{CONTROL_FIELDS, control_values};
use ttwr_sim::log::{McapSink, ThreadedMcapSink};
use ttwr_sim::plant::PlantState;
use ttwr_sim::record::{LoopRecord, NullSink, SampleRecord, Sink};
use ttwr_sim::scenario::builtins::builtin;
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
    writer_only(c, &sim);
    zstd_codec(c, &sim);
    // Sampled-data FLDC (33 ms control period, 1 ms plant steps) against the continuous run
    // above: the controller is evaluated once per period instead of at every RK4 stage.
    let sampled = Simulation::new(&scenario, ControllerChoice::Fldc, Mode::Sampled).unwrap();
    let mut group = c.benchmark_group("paper_ideal_fldc_sampled_50s");
    group.sample_size(10);
    group.bench_function("unlogged", |b| b.iter(|| sampled.run(&mut NullSink).unwrap()));
    group.finish();
}

/// One record of a run as the writer thread receives it.
#[allow(clippy::large_enum_variant)]
enum Captured {
    Loop(u64, [f64; CONTROL_FIELDS.len()]),
    Sample(SampleRecord),
}

/// Keeps every record of a run, in order.
#[derive(Default)]
struct Capture(Vec<Captured>);

impl Sink for Capture {
    fn on_loop(&mut self, r: &LoopRecord<'_>) -> Result<(), ttwr_sim::SimError> {
        self.0.push(Captured::Loop(r.step, control_values(r)));
        Ok(())
    }
    fn on_sample(&mut self, r: &SampleRecord) -> Result<(), ttwr_sim::SimError> {
        self.0.push(Captured::Sample(*r));
        Ok(())
    }
}

/// The writer thread's work alone: the 50 s run's records (captured once) encoded, compressed
/// and written to memory by an [`McapSink`], for each compression. Its time over the number of
/// loops is the writer's CPU time per loop record.
fn writer_only<F: ttwr_core::flat::FlatOutput<f64> + Clone>(c: &mut Criterion, sim: &Simulation<F>) {
    let mut capture = Capture::default();
    sim.run(&mut capture).unwrap();
    let records = capture.0;
    let mut group = c.benchmark_group("writer_only_fldc_continuous_50s");
    group.sample_size(10);
    for compression in [LogCompression::None, LogCompression::Lz4, LogCompression::Zstd] {
        let size = std::cell::OnceCell::new();
        group.bench_function(compression.name(), |b| {
            let mut out = Vec::with_capacity(40 << 20);
            size.get_or_init(|| {
                replay(&records, sim, compression, &mut out);
                eprintln!("log size, {}: {} bytes", compression.name(), out.len());
            });
            b.iter(|| replay(&records, sim, compression, &mut out))
        });
    }
    group.finish();
}

/// The log of `records` written by an [`McapSink`] into `out` (emptied first). Reusing `out`
/// keeps the kernel's page faults of a fresh 30 MB buffer out of the writer's time.
fn replay<F: ttwr_core::flat::FlatOutput<f64> + Clone>(
    records: &[Captured],
    sim: &Simulation<F>,
    compression: LogCompression,
    out: &mut Vec<u8>,
) {
    out.clear();
    let mut buf = Cursor::new(std::mem::take(out));
    let mut sink = McapSink::with_compression(&mut buf, sim, compression).unwrap();
    for r in records {
        match r {
            Captured::Loop(step, values) => sink.write_loop(*step, values).unwrap(),
            Captured::Sample(s) => sink.write_sample(s).unwrap(),
        }
    }
    sink.finish().unwrap();
    drop(sink);
    *out = buf.into_inner();
}

/// The zstd codec alone on the run's uncompressed log, in pieces of the writer's chunk size, at
/// [`LogCompression::ZSTD_LEVEL`] with hash logs 13 (the level's own), 12, 11 (the log's,
/// [`LogCompression::ZSTD_HASH_LOG`]), 10 and 9: each case first prints the compressed size.
fn zstd_codec<F: ttwr_core::flat::FlatOutput<f64> + Clone>(c: &mut Criterion, sim: &Simulation<F>) {
    let mut log = Cursor::new(Vec::new());
    sim.run(&mut McapSink::with_compression(&mut log, sim, LogCompression::None).unwrap()).unwrap();
    let log = log.into_inner();
    let chunks: Vec<&[u8]> = log.chunks(ttwr_sim::log::CHUNK_BYTES).collect();
    let mut group = c.benchmark_group("zstd_codec_50s");
    group.sample_size(20);
    for hash_log in [13, 12, 11, 10, 9] {
        // The log's own context, its table then resized.
        let mut compressor = LogCompression::zstd_compressor().unwrap();
        compressor.set_parameter(zstd::stream::raw::CParameter::HashLog(hash_log)).unwrap();
        let mut out = Vec::with_capacity(zstd::zstd_safe::compress_bound(ttwr_sim::log::CHUNK_BYTES));
        let mut compress_all = |compressor: &mut zstd::bulk::Compressor<'_>| {
            let mut size = 0;
            for chunk in &chunks {
                out.clear();
                compressor.compress_to_buffer(chunk, &mut out).unwrap();
                size += out.len();
            }
            size
        };
        let size = std::cell::OnceCell::new();
        group.bench_function(format!("hash_log_{hash_log}"), |b| {
            size.get_or_init(|| eprintln!("hash log {hash_log}: {} bytes", compress_all(&mut compressor)));
            b.iter(|| compress_all(&mut compressor))
        });
    }
    group.finish();
}

criterion_group!(sim_benches, benches);
criterion_main!(sim_benches);

//! Runs of a tractor with N trailers (`ttwr_core::ntrailer`): a scenario, the closed loop of the
//! core (`ChainLoop`: RK4, the cascade or the LQ law, computed torque), the records a sink
//! receives and the run's summary. N is a const generic in the core; [`run_chain`] picks the
//! instance.

use serde::Serialize;
use ttwr_core::closed_loop::Timing;
use ttwr_core::math::wrap_angle;
use ttwr_core::ntrailer::flat::ChainReferenceConfig;
use ttwr_core::ntrailer::kinematics::ChainTrig;
use ttwr_core::ntrailer::law::{ChainController, ChainControllerConfig};
use ttwr_core::ntrailer::lq_law::{ChainLqConfig, ChainLqController};
use ttwr_core::ntrailer::segments::Segments;
use ttwr_core::ntrailer::simulate::{ChainLoop, ChainMode, ChainSample, ChainState};
use ttwr_core::ntrailer::source::{ChainLaw, ChainReferenceSource, FlatReference};
use ttwr_core::ntrailer::{MAX_TRAILERS, NTrailerModel};
use ttwr_core::plant::DivergenceLimits;

use crate::error::SimError;
use crate::scenario::choice::Mode;
use crate::scenario::{ChainLawKind, ChainScenario, ChainTrack};

/// One logged instant of a chain run, every body included (tractor first).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainRecord {
    /// Step index k (t = k·dt).
    pub step: u64,
    /// t \[s\].
    pub t_s: f64,
    /// The number of bodies N + 1.
    pub bodies: usize,
    /// Each body's axle midpoint and heading (x, y, θ), body 0 (the tractor) first.
    pub poses: [[f64; 3]; MAX_TRAILERS + 1],
    /// The same for the reference chain.
    pub reference_poses: [[f64; 3]; MAX_TRAILERS + 1],
    /// Hitch angles ψ_i = θ_{i−1} − θ_i, trailer 1 first \[rad\].
    pub hitch_rad: [f64; MAX_TRAILERS],
    /// The last trailer's lateral error in its reference frame \[m\].
    pub lateral_error_m: f64,
    /// The tractor's error (e_x, e_y, e_θ).
    pub tractor_error: [f64; 3],
    /// ν = (v0, ω0).
    pub nu: [f64; 2],
    /// ν_c.
    pub nu_c: [f64; 2],
    /// The torque applied (after saturation) [N·m].
    pub tau: [f64; 2],
}

/// What receives a chain run.
pub trait ChainSink {
    /// Every `viz_period_s` of simulated time.
    ///
    /// # Errors
    /// The sink's own failure (I/O) stops the run.
    fn on_record(&mut self, r: &ChainRecord) -> Result<(), SimError>;
    /// Once at the end with the summary.
    ///
    /// # Errors
    /// As [`ChainSink::on_record`].
    fn end(&mut self, _summary: &ChainSummary) -> Result<(), SimError> {
        Ok(())
    }
}

/// A sink that keeps nothing (benchmarks, tests of the summary).
pub struct NullChainSink;

impl ChainSink for NullChainSink {
    fn on_record(&mut self, _r: &ChainRecord) -> Result<(), SimError> {
        Ok(())
    }
}

/// The result of a chain run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainSummary {
    /// Scenario name.
    pub scenario: String,
    /// N.
    pub trailers: usize,
    /// The law: `chain-cascade` or `chain-lq` ([`ChainLawKind::name`]).
    pub controller: &'static str,
    /// `continuous` or `sampled`.
    pub mode: &'static str,
    /// Whether it ran to the end.
    pub survived: bool,
    /// Why it stopped early.
    pub failure: Option<String>,
    /// The time of the last sample \[s\].
    pub t_end: f64,
    /// RMS lateral error of the last trailer over the run's second half \[m\].
    pub rms_lateral_last_half_m: f64,
    /// Largest |lateral error| of the last trailer over the second half \[m\].
    pub max_abs_lateral_last_half_m: f64,
    /// The tail window \[s\] (the scenario's `tail_s`).
    pub tail_s: f64,
    /// RMS lateral error of the last trailer over the last `tail_s` \[m\].
    pub rms_lateral_tail_m: f64,
    /// At the last sample, the last trailer's distance from its reference position \[m\].
    pub final_position_error_m: f64,
    /// At the last sample, the last trailer's heading error \[rad\].
    pub final_heading_error_rad: f64,
    /// Largest |ψ_i| over the run \[rad\].
    pub max_abs_hitch_rad: f64,
    /// Largest |τ| applied [N·m].
    pub max_abs_tau_nm: f64,
    /// RK4 steps integrated.
    pub steps: u64,
}

impl ChainSummary {
    /// One line for the terminal.
    pub fn line(&self) -> String {
        format!(
            "{} (N = {}, {}, {}): {}; RMS lateral error of the last trailer over the second half {:.3e} m \
             (max {:.3e} m), over the last {} s {:.3e} m, final {:.3e} m / {:.3e} rad, max |psi| {:.3} rad, \
             max |tau| {:.3} N.m",
            self.scenario,
            self.trailers,
            self.controller,
            self.mode,
            if self.survived {
                "ran to the end".to_owned()
            } else {
                self.failure.clone().unwrap_or_default()
            },
            self.rms_lateral_last_half_m,
            self.max_abs_lateral_last_half_m,
            self.tail_s,
            self.rms_lateral_tail_m,
            self.final_position_error_m,
            self.final_heading_error_rad,
            self.max_abs_hitch_rad,
            self.max_abs_tau_nm,
        )
    }
}

/// Runs `s` in `mode`, handing records to `sink`.
///
/// # Errors
/// [`SimError::InvalidScenario`] for an invalid scenario, the core's configuration errors, the
/// sink's errors. A run that the controller or plant stops early is a summary with
/// `survived: false`, not an error.
pub fn run_chain(s: &ChainScenario, mode: Mode, sink: &mut dyn ChainSink) -> Result<ChainSummary, SimError> {
    s.validate()?;
    match s.trailers {
        1 => run_n::<1, 4>(s, mode, sink),
        2 => run_n::<2, 5>(s, mode, sink),
        3 => run_n::<3, 6>(s, mode, sink),
        4 => run_n::<4, 7>(s, mode, sink),
        _ => run_n::<5, 8>(s, mode, sink),
    }
}

/// Running maxima and the second half's and the tail's RMS.
#[derive(Default)]
struct Stats {
    sum_sq: f64,
    count: u64,
    tail_sum_sq: f64,
    tail_count: u64,
    max_lateral: f64,
    max_hitch: f64,
    max_tau: f64,
    t_end: f64,
}

/// √(sum / count), NaN for no sample.
fn rms(sum_sq: f64, count: u64) -> f64 {
    if count > 0 { (sum_sq / count as f64).sqrt() } else { f64::NAN }
}

impl Stats {
    /// Takes in one sample with its hitch angles: the lateral error counts from `half_s` on
    /// (and in the tail from `tail_from_s` on).
    fn add<const D: usize>(
        &mut self,
        smp: &ChainSample<f64, D>,
        hitch_rad: &[f64],
        (half_s, tail_from_s): (f64, f64),
    ) {
        let lateral = smp.control.lateral_error_m;
        for h in hitch_rad {
            self.max_hitch = self.max_hitch.max(h.abs());
        }
        if smp.t_s >= half_s {
            self.sum_sq += lateral * lateral;
            self.count += 1;
            self.max_lateral = self.max_lateral.max(lateral.abs());
        }
        if smp.t_s >= tail_from_s {
            self.tail_sum_sq += lateral * lateral;
            self.tail_count += 1;
        }
        self.max_tau = self.max_tau.max(smp.tau_applied.abs().max());
        self.t_end = smp.t_s;
    }
}

/// The hitch angles ψ_i of q, tractor's first (the rest of the array zero).
fn hitch_angles<const N: usize, const D: usize>(q: &nalgebra::SVector<f64, D>) -> [f64; MAX_TRAILERS] {
    let t = ChainTrig::new(q);
    let mut hitch = [0.0; MAX_TRAILERS];
    for (i, h) in hitch.iter_mut().enumerate().take(N) {
        let k = D - 2 - i;
        *h = t.sp[k].atan2(t.cp[k]);
    }
    hitch
}

fn run_n<const N: usize, const D: usize>(
    s: &ChainScenario,
    mode: Mode,
    sink: &mut dyn ChainSink,
) -> Result<ChainSummary, SimError> {
    let config = ChainControllerConfig::<f64, N>::paper_chain();
    let mut plant_params = config.params;
    plant_params.tractor.m_kg *= s.plant_mass_factor;
    for t in plant_params.trailers.iter_mut() {
        t.m_kg *= s.plant_mass_factor;
    }
    let plant = NTrailerModel::<f64, N, D>::new(plant_params)?;
    let lq = ChainLqConfig::<f64, N>::paper_chain();
    match (&s.track, s.controller) {
        (&ChainTrack::Path { path, direction }, kind) => {
            let source =
                FlatReference { flat: path, config: ChainReferenceConfig { min_speed_mps: 1e-3, direction } };
            match kind {
                ChainLawKind::ChainCascade => {
                    let controller = ChainController::<f64, N, D, _>::new(config, path)?;
                    drive(s, mode, sink, &plant, &controller, &source)
                }
                ChainLawKind::ChainLq => {
                    let controller = ChainLqController::<f64, N, D, _>::new(lq, source)?;
                    drive(s, mode, sink, &plant, &controller, &source)
                }
            }
        }
        (ChainTrack::Segments { segments }, _) => {
            let controller = ChainLqController::<f64, N, D, _>::new(lq, Segments { segments })?;
            drive(s, mode, sink, &plant, &controller, &Segments { segments })
        }
        (&ChainTrack::RestToRest { path, time_law, direction }, _) => {
            let source = ChainTrack::timed(path, time_law, direction);
            let controller = ChainLqController::<f64, N, D, _>::new(lq, source)?;
            drive(s, mode, sink, &plant, &controller, &source)
        }
    }
}

/// One run of `controller` on `plant`, from `source`'s reference at t = 0 displaced by the
/// scenario's offset.
fn drive<const N: usize, const D: usize, C: ChainLaw<f64, D>, S: ChainReferenceSource<f64, N, D>>(
    s: &ChainScenario,
    mode: Mode,
    sink: &mut dyn ChainSink,
    plant: &NTrailerModel<f64, N, D>,
    controller: &C,
    source: &S,
) -> Result<ChainSummary, SimError> {
    let (reference0, _) = source.chain_reference(plant, 0.0)?;
    let mut q = reference0.q;
    let [dx, dy, dth0, dth_n] = s.initial_offset;
    q[0] += dx;
    q[1] += dy;
    q[D - 1] += dth0;
    q[2] += dth_n;
    let chain_mode = match mode {
        Mode::Continuous => ChainMode::Continuous,
        Mode::Sampled => ChainMode::Sampled { period_s: s.sample_period_s },
    };
    let limits = DivergenceLimits::default();
    let lp = ChainLoop { plant, controller, mode: chain_mode, tau_max_nm: s.tau_max_nm, limits };
    let timing = Timing { dt_s: s.dt_s, steps: s.steps() };
    let viz_every = (s.viz_period_s / s.dt_s).round().max(1.0) as u64;
    let half_s = 0.5 * s.duration_s;
    let tail_from_s = s.duration_s - s.tail_s;
    let mut last_q = q;
    let mut stats = Stats::default();
    let mut step = 0u64;
    let end = lp.run(ChainState { q, nu: nalgebra::Vector2::zeros() }, timing, |smp| {
        let hitch = hitch_angles::<N, D>(&smp.state.q);
        stats.add(smp, &hitch[..N], (half_s, tail_from_s));
        last_q = smp.state.q;
        let this = step;
        step += 1;
        if this.is_multiple_of(viz_every) {
            // A stop asked for (Ctrl-C, SIGTERM, an embedding interpreter) ends the run here,
            // whatever the sink: its log is then finished and marked interrupted.
            if let Some(signal) = crate::interrupt::requested() {
                return Err(SimError::Interrupted { signal, t_s: Some(smp.t_s) });
            }
            sink.on_record(&record::<N, D>(plant, this, smp, hitch))?;
        }
        Ok::<(), SimError>(())
    })?;
    // Against the reference at the last sample's own time (a sampled law's is up to a period old).
    let final_error = match source.chain_reference(plant, stats.t_end) {
        Ok((r, _)) => ((last_q[0] - r.q[0]).hypot(last_q[1] - r.q[1]), wrap_angle(last_q[2] - r.q[2])),
        Err(_) => (f64::NAN, f64::NAN),
    };
    let summary = ChainSummary {
        scenario: s.name.clone(),
        trailers: N,
        controller: s.controller.name(),
        mode: mode.name(),
        survived: end.failure.is_none(),
        failure: end.failure.map(|f| f.to_string()),
        t_end: stats.t_end,
        rms_lateral_last_half_m: rms(stats.sum_sq, stats.count),
        max_abs_lateral_last_half_m: stats.max_lateral,
        tail_s: s.tail_s,
        rms_lateral_tail_m: rms(stats.tail_sum_sq, stats.tail_count),
        final_position_error_m: final_error.0,
        final_heading_error_rad: final_error.1,
        max_abs_hitch_rad: stats.max_hitch,
        max_abs_tau_nm: stats.max_tau,
        steps: end.steps_done,
    };
    sink.end(&summary)?;
    Ok(summary)
}

fn record<const N: usize, const D: usize>(
    plant: &NTrailerModel<f64, N, D>,
    step: u64,
    smp: &ChainSample<f64, D>,
    hitch_rad: [f64; MAX_TRAILERS],
) -> ChainRecord {
    let mut poses = [[0.0; 3]; MAX_TRAILERS + 1];
    let mut reference_poses = [[0.0; 3]; MAX_TRAILERS + 1];
    for body in 0..=N {
        poses[body] = plant.body_pose(&smp.state.q, body).unwrap_or_default();
        reference_poses[body] = plant.body_pose(&smp.control.reference.q, body).unwrap_or_default();
    }
    let c = &smp.control;
    ChainRecord {
        step,
        t_s: smp.t_s,
        bodies: N + 1,
        poses,
        reference_poses,
        hitch_rad,
        lateral_error_m: c.lateral_error_m,
        tractor_error: [c.e[0], c.e[1], c.e[2]],
        nu: [smp.state.nu[0], smp.state.nu[1]],
        nu_c: [c.nu_c[0], c.nu_c[1]],
        tau: [smp.tau_applied[0], smp.tau_applied[1]],
    }
}

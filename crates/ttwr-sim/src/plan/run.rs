//! Plan, check, drive: the steps of `ttwr-sim plan` and `ttwr.plan`.

use std::path::Path;
use std::time::Instant;

use serde::Serialize;
use ttwr_core::ntrailer::timed_path::TimedPath;
use ttwr_core::plan::{
    ChainFootprints, ConvexPolygon, Plan, PlanProblem, PlanReport, check, rect_polygon_distance,
};

use ttwr_core::math::wrap_angle;

use crate::error::SimError;
use crate::log::{LogCompression, McapSink};
use crate::ntrailer::{ChainMcapSink, ChainRecord, ChainSink, ChainSummary, run_chain};
use crate::record::{SampleRecord, Sink};
use crate::scenario::{ChainLawKind, ChainScenario, ChainTrack, Mode, PlanDriver, PlanFile};
use crate::sim::Simulation;

/// The step of the independent check of every plan \[m\] (the 1 cm).
const CHECK_STEP_M: f64 = 0.01;

/// A plan with its independent check.
#[derive(Debug, Clone)]
pub struct PlanOutcome {
    /// The problem planned.
    pub problem: PlanProblem,
    /// The plan.
    pub plan: Plan,
    /// Its independent check at 1 cm.
    pub report: PlanReport,
    /// Wall time of the search \[s\] (informative: the budget is in expansions).
    pub planning_s: f64,
}

/// What a plan was, for the summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanSummary {
    /// N.
    pub trailers: usize,
    /// Segments (cusps + 1).
    pub segments: usize,
    /// Direction changes.
    pub cusps: usize,
    /// Length of the last axle's path \[m\].
    pub length_m: f64,
    /// States the search expanded.
    pub expansions: usize,
    /// Wall time of the search on this machine \[s\].
    pub planning_s: f64,
    /// The smallest footprint–obstacle distance along the dense plan (1 cm) \[m\].
    pub min_clearance_m: f64,
    /// The largest |ψ_i| along the dense plan \[rad\].
    pub max_abs_hitch_rad: f64,
    /// The plan's end against the bay: position \[m\] and heading \[rad\].
    pub goal_error: [f64; 2],
}

/// A plan and the run that drove it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanRunSummary {
    /// The plan's name.
    pub name: String,
    /// The plan.
    pub plan: PlanSummary,
    /// The law that drove it (`chain-lq`, or a single-trailer controller for one trailer).
    pub controller: String,
    /// `continuous` or `sampled`.
    pub mode: &'static str,
    /// Whether the run reached its end.
    pub survived: bool,
    /// Why it stopped early.
    pub failure: Option<String>,
    /// At the end, the last trailer's distance from the bay \[m\].
    pub final_position_error_m: f64,
    /// At the end, the last trailer's heading error against the bay \[rad\].
    pub final_heading_error_rad: f64,
    /// The smallest footprint–obstacle distance of the driven chain, every 20 ms \[m\].
    pub run_min_clearance_m: f64,
    /// Where that was: time \[s\], body (0 the tractor) and obstacle.
    pub run_min_clearance_at: (f64, usize, usize),
    /// The run's own summary (a chain run's, or a single-trailer run's).
    pub run: serde_json::Value,
}

impl PlanRunSummary {
    /// Lines for the terminal.
    pub fn lines(&self) -> String {
        let p = &self.plan;
        format!(
            "{}: plan of {} segment(s), {} cusp(s), {:.3} m, {} expansions in {:.3} s; clearance {:.3} m, \
             max |psi| {:.3} rad\ndriven by {} ({}): {}; final {:.3e} m / {:.3e} rad from the bay; clearance \
             {:.3} m (t = {:.2} s, body {}, obstacle {})\n",
            self.name,
            p.segments,
            p.cusps,
            p.length_m,
            p.expansions,
            p.planning_s,
            p.min_clearance_m,
            p.max_abs_hitch_rad,
            self.controller,
            self.mode,
            if self.survived {
                "ran to the end".to_owned()
            } else {
                self.failure.clone().unwrap_or_default()
            },
            self.final_position_error_m,
            self.final_heading_error_rad,
            self.run_min_clearance_m,
            self.run_min_clearance_at.0,
            self.run_min_clearance_at.1,
            self.run_min_clearance_at.2,
        )
    }
}

/// Plans `file`'s problem and checks the plan at 1 cm.
///
/// # Errors
/// [`SimError::Plan`] with the planner's one-line reason (an invalid problem, a goal in an
/// obstacle, an unreachable bay, the search budget), or a plan that fails its check.
pub fn make_plan(file: &PlanFile) -> Result<PlanOutcome, SimError> {
    file.validate()?;
    let problem = file.problem();
    let started = Instant::now();
    let plan = ttwr_core::plan::plan(&problem).map_err(|e| SimError::Plan(e.to_string()))?;
    let planning_s = started.elapsed().as_secs_f64();
    let report = check(&problem, &plan, CHECK_STEP_M)
        .map_err(|v| SimError::Plan(format!("the plan failed its independent check: {v}")))?;
    Ok(PlanOutcome { problem, plan, report, planning_s })
}

/// The chain scenario that drives `plan` as `file.track` says: each segment from rest to rest,
/// a dwell at each cusp, the LQ law, |τ| ≤ 1 N·m, from the plan's start exactly.
pub fn tracking_scenario(file: &PlanFile, plan: &Plan) -> ChainScenario {
    let t = &file.track;
    let segments: Vec<_> = plan
        .segments
        .iter()
        .zip(super::schedule::time_laws(plan, t, t.lead_s, t.dwell_s))
        .map(|(seg, time_law)| TimedPath {
            path: seg.path().clone(),
            start: 0.0,
            time_law,
            direction: seg.direction,
        })
        .collect();
    let end_s = segments.last().map_or(t.lead_s, |s| s.time_law.end_s()) + t.settle_s;
    ChainScenario {
        name: file.plan.name.clone(),
        description: format!(
            "{} trailer(s) driving a plan of {} segment(s) into its bay at {} m/s (LQ law), |tau| <= 1 N.m.",
            plan.trailers(),
            plan.segments.len(),
            t.speed_mps
        ),
        trailers: plan.trailers(),
        track: ChainTrack::Segments { segments },
        controller: ChainLawKind::ChainLq,
        duration_s: end_s,
        dt_s: 0.001,
        sample_period_s: 0.033,
        tau_max_nm: Some(1.0),
        initial_offset: [0.0; 4],
        plant_mass_factor: 1.0,
        viz_period_s: 0.02,
        tail_s: t.settle_s.max(1.0),
    }
}

/// The driven chain's smallest clearance from the obstacles and where it was.
#[derive(Debug, Clone)]
pub struct Clearance<'a> {
    obstacles: &'a [ConvexPolygon],
    footprints: ChainFootprints,
    /// The smallest distance so far \[m\] and where: (t, body, obstacle).
    pub min: (f64, (f64, usize, usize)),
}

impl<'a> Clearance<'a> {
    /// Measures against `obstacles` with `footprints`.
    pub fn new(obstacles: &'a [ConvexPolygon], footprints: ChainFootprints) -> Self {
        Self { obstacles, footprints, min: (f64::INFINITY, (0.0, 0, 0)) }
    }

    /// Takes the bodies' poses (x, y, θ of each axle midpoint, tractor first) at `t_s`.
    pub fn add(&mut self, t_s: f64, poses: &[[f64; 3]]) {
        for (body, pose) in poses.iter().enumerate() {
            let rect = self.footprints.body(body).at(*pose);
            for (k, o) in self.obstacles.iter().enumerate() {
                let d = rect_polygon_distance(&rect, &o.vertices).distance_m;
                if d < self.min.0 {
                    self.min = (d, (t_s, body, k));
                }
            }
        }
    }
}

/// A chain sink that measures the clearance at every record, then passes the record on.
pub struct ClearanceSink<'a> {
    inner: &'a mut dyn ChainSink,
    /// The clearance so far.
    pub clearance: Clearance<'a>,
}

impl<'a> ClearanceSink<'a> {
    /// Measures with `clearance`, passing records to `inner`.
    pub fn new(inner: &'a mut dyn ChainSink, clearance: Clearance<'a>) -> Self {
        Self { inner, clearance }
    }
}

impl ChainSink for ClearanceSink<'_> {
    fn on_record(&mut self, r: &ChainRecord) -> Result<(), SimError> {
        self.clearance.add(r.t_s, &r.poses[..r.bodies]);
        self.inner.on_record(r)
    }

    fn end(&mut self, summary: &ChainSummary) -> Result<(), SimError> {
        self.inner.end(summary)
    }
}

/// A single-trailer sink that measures the clearance every `every` samples and keeps the last
/// configuration.
struct SingleClearance<'a> {
    clearance: Clearance<'a>,
    hitch_m: f64,
    every: u64,
    last_q: [f64; 4],
}

impl Sink for SingleClearance<'_> {
    fn on_sample(&mut self, r: &SampleRecord) -> Result<(), SimError> {
        let (x, y, th1, th0) = (r.q[0], r.q[1], r.q[2], r.q[3]);
        self.last_q = [x, y, th1, th0];
        if r.step.is_multiple_of(self.every) {
            let tractor = [x + self.hitch_m * th1.cos(), y + self.hitch_m * th1.sin(), th0];
            self.clearance.add(r.t_s, &[tractor, [x, y, th1]]);
        }
        Ok(())
    }
}

/// Plans `file`, writes the plan's log `DIR/plan.mcap`, drives it in `mode` with its log
/// `DIR/run.mcap`, and returns the summary (also written as `DIR/summary.json`).
///
/// # Errors
/// [`make_plan`]'s; the logs' and the run's I/O errors. A run the controller stops early is
/// a summary with `run.survived: false`.
pub fn plan_and_track(file: &PlanFile, mode: Mode, dir: &Path) -> Result<PlanRunSummary, SimError> {
    let outcome = make_plan(file)?;
    std::fs::create_dir_all(dir).map_err(|e| SimError::file(dir, e))?;
    super::scene::write_plan_log(&dir.join("plan.mcap"), &outcome.problem, &outcome.plan, &outcome.report)?;
    let obstacles = &outcome.problem.obstacles;
    let entities: Vec<serde_json::Value> =
        obstacles.iter().enumerate().map(|(k, o)| super::scene::obstacle_entity(k, o)).collect();
    let clearance = Clearance::new(obstacles, outcome.problem.footprints);
    let run_path = dir.join("run.mcap");
    let goal = outcome.problem.goal;
    let driven = match file.driver()? {
        PlanDriver::ChainLq => {
            let scenario = tracking_scenario(file, &outcome.plan);
            let mut log = ChainMcapSink::create(&run_path, &scenario, LogCompression::default())?;
            log.add_entities(entities)?;
            let mut sink = ClearanceSink::new(&mut log, clearance);
            let run = run_chain(&scenario, mode, &mut sink)?;
            // The reference ends in the bay (to 1e-12 m: the plan's end), so the run's final
            // error against its reference is the error against the bay.
            Driven {
                controller: run.controller.to_owned(),
                survived: run.survived,
                failure: run.failure.clone(),
                final_error: (run.final_position_error_m, run.final_heading_error_rad),
                clearance: sink.clearance.min,
                run: serde_json::to_value(&run)?,
            }
        }
        PlanDriver::Single(choice) => {
            let scenario = super::single::single_trailer_scenario(file, &outcome.plan);
            let sim = Simulation::new(&scenario, choice, mode)?;
            let mut log = McapSink::create(&run_path, &sim, LogCompression::default())?;
            log.add_entities(entities)?;
            let every = (scenario.viz_period_s / scenario.dt_s).round().max(1.0) as u64;
            let hitch_m = scenario.plant.d1_m;
            let mut measure = SingleClearance { clearance, hitch_m, every, last_q: scenario.initial.q };
            let mut sinks = (log, &mut measure);
            let run = sim.run(&mut sinks)?;
            drop(sinks);
            let [x, y, th1, _] = measure.last_q;
            Driven {
                controller: choice.name().to_owned(),
                survived: run.survived,
                failure: run.failure.clone(),
                final_error: ((x - goal.x_m).hypot(y - goal.y_m), wrap_angle(th1 - goal.heading_rad)),
                clearance: measure.clearance.min,
                run: serde_json::to_value(&run)?,
            }
        }
    };
    let p = &outcome.plan;
    let summary = PlanRunSummary {
        name: file.plan.name.clone(),
        plan: PlanSummary {
            trailers: p.trailers(),
            segments: p.segments.len(),
            cusps: p.cusps(),
            length_m: p.length_m,
            expansions: p.expansions,
            planning_s: outcome.planning_s,
            min_clearance_m: outcome.report.min_clearance_m,
            max_abs_hitch_rad: outcome.report.max_abs_hitch_rad,
            goal_error: [outcome.report.goal_position_error_m, outcome.report.goal_heading_error_rad],
        },
        controller: driven.controller,
        mode: mode.name(),
        survived: driven.survived,
        failure: driven.failure,
        final_position_error_m: driven.final_error.0,
        final_heading_error_rad: driven.final_error.1,
        run_min_clearance_m: driven.clearance.0,
        run_min_clearance_at: driven.clearance.1,
        run: driven.run,
    };
    let json = serde_json::to_string_pretty(&summary)?;
    crate::log::write_atomically(&dir.join("summary.json"), json.as_bytes())?;
    Ok(summary)
}

/// What one driven run gives the summary.
struct Driven {
    controller: String,
    survived: bool,
    failure: Option<String>,
    final_error: (f64, f64),
    clearance: (f64, (f64, usize, usize)),
    run: serde_json::Value,
}

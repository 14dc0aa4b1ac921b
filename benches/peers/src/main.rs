//! The ttwr side of the peer benchmark (benches/peers/README.md). Three commands, each printing
//! one JSON object on stdout:
//!
//! - `scenario NAME`: the built-in scenario's settings (what the peer is generated from);
//! - `final NAME CONTROLLER`: the state (q, ν, γ̂) at the run's last sample;
//! - `time NAME CONTROLLER RUNS`: the wall time of RUNS unlogged continuous runs (one warm-up
//!   run first, not reported).
//!
//! Bad arguments get one error line on stderr and exit status 2.

use std::process::ExitCode;
use std::time::Instant;

use ttwr_sim::scenario::builtins::builtin;
use ttwr_sim::record::{LoopRecord, NullSink, Sink};
use ttwr_sim::{ControllerChoice, Mode, SimError, Simulation};

/// Keeps the plant state of the last loop record (the run's final sample).
#[derive(Default)]
struct LastState {
    q: [f64; 4],
    nu: [f64; 2],
    t_s: f64,
}

impl Sink for LastState {
    fn on_loop(&mut self, r: &LoopRecord<'_>) -> Result<(), SimError> {
        self.q = r.q.into();
        self.nu = r.nu.into();
        self.t_s = r.t_s;
        Ok(())
    }
}

fn controller_by_name(name: &str) -> Result<ControllerChoice, String> {
    ControllerChoice::ALL
        .into_iter()
        .find(|c| c.name() == name)
        .ok_or_else(|| format!("controller: expected one of fldc, rafldc, rafldc-sat, robust, got {name:?}"))
}

fn simulation(scenario: &str, controller: &str) -> Result<Simulation, String> {
    let scenario = builtin(scenario).map_err(|e| format!("scenario: {e}"))?;
    let choice = controller_by_name(controller)?;
    Simulation::new(&scenario, choice, Mode::Continuous).map_err(|e| format!("simulation: {e}"))
}

fn final_state(scenario: &str, controller: &str) -> Result<String, String> {
    let sim = simulation(scenario, controller)?;
    let mut last = LastState::default();
    let summary = sim.run(&mut last).map_err(|e| format!("run: {e}"))?;
    let out = serde_json::json!({
        "survived": summary.survived,
        "failure": summary.failure,
        "t_end_s": last.t_s,
        "q": last.q,
        "nu": last.nu,
        "gamma_hat": summary.gamma_hat,
    });
    Ok(out.to_string())
}

fn time_runs(scenario: &str, controller: &str, runs: &str) -> Result<String, String> {
    let runs: usize = runs
        .parse()
        .ok()
        .filter(|n| *n > 0)
        .ok_or_else(|| format!("RUNS: expected a positive integer, got {runs:?}"))?;
    let sim = simulation(scenario, controller)?;
    // One untimed run first: page faults and cold caches are not the loop's cost.
    sim.run(&mut NullSink).map_err(|e| format!("run: {e}"))?;
    let mut times_s = Vec::with_capacity(runs);
    for _ in 0..runs {
        let start = Instant::now();
        let summary = sim.run(&mut NullSink).map_err(|e| format!("run: {e}"))?;
        times_s.push(start.elapsed().as_secs_f64());
        std::hint::black_box(summary);
    }
    Ok(serde_json::json!({ "times_s": times_s }).to_string())
}

fn scenario_json(name: &str) -> Result<String, String> {
    let scenario = builtin(name).map_err(|e| format!("scenario: {e}"))?;
    serde_json::to_string(&scenario).map_err(|e| format!("scenario {name}: {e}"))
}

fn dispatch(args: &[String]) -> Result<String, String> {
    match args {
        [cmd, name] if cmd == "scenario" => scenario_json(name),
        [cmd, name, controller] if cmd == "final" => final_state(name, controller),
        [cmd, name, controller, runs] if cmd == "time" => time_runs(name, controller, runs),
        _ => {
            Err("usage: ttwr-peer-bench scenario NAME | final NAME CONTROLLER | time NAME CONTROLLER RUNS"
                .into())
        }
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match dispatch(&args) {
        Ok(json) => {
            println!("{json}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("ttwr-peer-bench: {e}");
            ExitCode::from(2)
        }
    }
}

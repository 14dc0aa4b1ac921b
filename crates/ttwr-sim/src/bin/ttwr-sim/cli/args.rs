//! The command line: every subcommand and flag (clap derive); what each does is in its module.

use std::path::PathBuf;

use clap::{Parser, Subcommand};

/// Tractor–trailer robot simulator: the paper's FLDC and RAFLDC on an RK4 plant.
#[derive(Parser)]
#[command(name = "ttwr-sim", version, about)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(Subcommand)]
pub(crate) enum Command {
    /// Runs every built-in paper scenario with every controller; writes one MCAP per run,
    /// DIR/summary.json, and prints a table.
    Paper {
        /// Output folder.
        #[arg(long, default_value = "out/paper")]
        out: PathBuf,
        /// Control mode.
        #[arg(long, default_value = "continuous")]
        mode: String,
        /// Worker threads (default: every core).
        #[arg(long)]
        workers: Option<usize>,
        /// MCAP chunk compression: none, lz4 or zstd.
        #[arg(long, default_value = "zstd")]
        compression: String,
        /// Largest estimated log of a run, e.g. 2GiB, 500M (runs over it are refused).
        #[arg(long, default_value = "2GiB")]
        max_log_bytes: String,
    },
    /// Runs one scenario (a built-in name or a TOML file).
    Run {
        /// Built-in name or path to a TOML scenario.
        scenario: String,
        /// fldc, rafldc, rafldc-sat or robust (docs/robust.md); default robust. An N-trailer
        /// scenario (ntrailer-*) takes chain-cascade (forward) or chain-lq (docs/ntrailer.md).
        #[arg(long)]
        controller: Option<String>,
        /// continuous or sampled.
        #[arg(long, default_value = "continuous")]
        mode: String,
        /// Where the MCAP log goes (default out/<scenario>__<controller>__<mode>.mcap).
        #[arg(long)]
        out: Option<PathBuf>,
        /// MCAP chunk compression: none, lz4 or zstd.
        #[arg(long, default_value = "zstd")]
        compression: String,
        /// Largest estimated log, e.g. 2GiB, 500M (a run over it is refused before it starts).
        #[arg(long, default_value = "2GiB")]
        max_log_bytes: String,
        /// Where the run's summary goes (default: next to the log, <log>.summary.json).
        #[arg(long)]
        summary: Option<PathBuf>,
        /// Serve the run live to the Foxglove app while it goes, on IP:PORT (default
        /// 127.0.0.1:8765; port 0: any free port, said on stderr). docs/foxglove.md.
        #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = ttwr_sim::live::DEFAULT_ADDR)]
        live: Option<String>,
        /// With --live: times real time (1: real time, 10: ten times faster), or max (unpaced).
        #[arg(long, value_name = "X", requires = "live")]
        speed: Option<String>,
        /// With --live: wait up to this many seconds for a client to subscribe to /ttwr/control
        /// before the run starts (default 0: start at once).
        #[arg(long, value_name = "SECONDS", requires = "live", allow_negative_numbers = true)]
        live_wait: Option<f64>,
    },
    /// Rewrites a log that a killed run left without footer (or with damaged chunks) as a
    /// valid one, keeping every complete chunk.
    Recover {
        /// The damaged log.
        file: PathBuf,
        /// Where the valid log goes (default <name>.recovered.mcap beside it).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Lists the built-in scenarios.
    Scenarios,
    /// Lists the controllers: name, equations, what each assumes.
    Controllers,
    /// Prints a built-in scenario (or plan, plan-*) as TOML, every field written out, to edit
    /// and run.
    Show {
        /// Built-in name.
        name: String,
    },
    /// Plans a parking manoeuvre (a built-in plan-* or a TOML file with [plan]) and drives it:
    /// DIR/plan.mcap (obstacles, path, footprints), DIR/run.mcap, DIR/summary.json
    /// (docs/planner.md).
    Plan {
        /// Built-in plan name or path to a plan TOML file.
        plan: String,
        /// Output folder (default out/<plan name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// continuous or sampled (33 ms).
        #[arg(long, default_value = "sampled")]
        mode: String,
    },
    /// Lists the built-in plans.
    Plans,
}

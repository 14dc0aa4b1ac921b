//! `ttwr-sim`: runs the paper's case studies and user scenarios, writes MCAP logs and summaries.
//! The program lives in [`cli`], one module per subcommand.

use std::process::ExitCode;

mod cli;

fn main() -> ExitCode {
    cli::main()
}

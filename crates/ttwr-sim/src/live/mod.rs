//! The live view of a run (`ttwr-sim run … --live`, `ttwr.simulate(…, live=…)`): while the run
//! goes, a Foxglove WebSocket server serves the channels of its MCAP log, paced at real time
//! or a multiple of it, and the log and summary are the same as without it (docs/foxglove.md,
//! "Watch a run live").
//!
//! One mechanism carries the messages: the log's writer hands every channel and message it
//! writes to a [`crate::log::write::MessageTee`], which publishes the very schemas and bytes
//! on the SDK's raw channels (`live::server`). Nothing is encoded twice. A run without a log file
//! (`ttwr.simulate` without `mcap=`) still encodes its log, into [`Discard`], so that the live
//! view has one code path.
//!
//! The options ([`LiveOptions`]) are parsed and checked here, with or without the `live` cargo
//! feature; the server is behind it (on by default for the CLI and the bindings).

use std::io::{Seek, SeekFrom, Write};
use std::net::SocketAddr;
use std::path::Path;

use ttwr_core::flat::FlatOutput;

use crate::error::SimError;
use crate::log::compression::LogCompression;
#[cfg(feature = "live")]
use crate::log::sink::McapSink;
use crate::log::sink::ThreadedMcapSink;
use crate::sim::Simulation;

mod pace;
#[cfg(feature = "live")]
pub(crate) mod server;

pub use pace::Speed;

/// Where the live view serves when `--live` is given without an address.
pub const DEFAULT_ADDR: &str = "127.0.0.1:8765";

/// How a run is served live.
#[derive(Debug, Clone, PartialEq)]
pub struct LiveOptions {
    /// The address to bind (port 0: any free port, said on stderr).
    pub addr: SocketAddr,
    /// How fast the messages go out.
    pub speed: Speed,
    /// How long to wait, before the first message, for a client to subscribe to
    /// `/ttwr/control` \[s\] (0: do not wait).
    pub wait_s: f64,
    /// How the caller names the address option in errors: `--live` or `live=`.
    pub option: &'static str,
}

impl LiveOptions {
    /// Checks and gathers the options, each error naming its option: the address (`IP:PORT`)
    /// as `option`, the speed as `speed_option`, the wait as `wait_option`.
    ///
    /// # Errors
    /// [`SimError::InvalidArgument`] for an address that is not `IP:PORT`, a speed that is not
    /// `max` or a positive number, a wait that is negative, not finite or over a day.
    pub fn parse(
        (option, addr): (&'static str, &str),
        (speed_option, speed): (&str, &str),
        (wait_option, wait_s): (&str, f64),
    ) -> Result<Self, SimError> {
        let addr = addr.trim().parse::<SocketAddr>().map_err(|_| SimError::InvalidArgument {
            option: option.to_owned(),
            reason: format!("`{addr}` is not IP:PORT, e.g. {DEFAULT_ADDR} (port 0: any free port)"),
        })?;
        let speed = Speed::parse(speed, speed_option)?;
        // A day bounds the wait so that a typo (1e9) cannot hang a script for years.
        if !(0.0..=86_400.0).contains(&wait_s) {
            return Err(SimError::InvalidArgument {
                option: wait_option.to_owned(),
                reason: format!("{wait_s} s: expected seconds from 0 to 86400"),
            });
        }
        Ok(Self { addr, speed, wait_s, option })
    }
}

/// A writer that keeps nothing: the log of a live run that has no log file.
#[derive(Debug, Default, Clone, Copy)]
pub struct Discard;

impl Write for Discard {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl Seek for Discard {
    fn seek(&mut self, _: SeekFrom) -> std::io::Result<u64> {
        Ok(0)
    }
}

/// A run's log sink with its live server: the log written to `mcap` (or discarded when none),
/// every message also served live. The server closes when dropped ([`LiveRun::close`]).
pub struct LiveRun {
    /// The log sink to run the simulation into.
    pub sink: ThreadedMcapSink,
    #[cfg(feature = "live")]
    server: server::LiveServer,
}

impl LiveRun {
    /// Starts the server (the address bound and said on stderr) and the log on it.
    ///
    /// # Errors
    /// [`SimError::Live`] when the address cannot be bound (in use, not this machine's), or
    /// this build has no live view; the log's errors, naming its file.
    pub fn start<F: FlatOutput<f64> + Clone>(
        sim: &Simulation<F>,
        mcap: Option<&Path>,
        compression: LogCompression,
        options: &LiveOptions,
    ) -> Result<Self, SimError> {
        #[cfg(feature = "live")]
        {
            let server = server::LiveServer::start(options)?;
            let tee = Some(server.tee());
            let sink = match mcap {
                Some(path) => ThreadedMcapSink::create_with_tee(path, sim, compression, tee)?,
                // Uncompressed: no file keeps the chunks, and compressing them would only cost.
                None => {
                    ThreadedMcapSink::spawn(McapSink::with_tee(Discard, sim, LogCompression::None, tee)?)?
                }
            };
            Ok(Self { sink, server })
        }
        #[cfg(not(feature = "live"))]
        {
            let _ = (sim, mcap, compression);
            Err(SimError::Live {
                option: options.option.to_owned(),
                addr: options.addr.to_string(),
                reason: "this build has no live view (built without the `live` feature)".to_owned(),
            })
        }
    }

    /// Closes the server once the run is over: clients still connected get a moment to receive
    /// what is queued for them (`LiveServer::close`).
    pub fn close(self) {
        // The log first: its writer thread still holds the tee until it is finished.
        #[cfg(feature = "live")]
        {
            let Self { sink, server } = self;
            drop(sink);
            server.close();
        }
    }
}

//! The log stack: the MCAP container (format, writer, chunked reader, recovery of a cut log),
//! the control message and its protobuf encoding, the run's log sinks, and the file plumbing they
//! need (atomic placement, write-back, temporary names). Everything that turns a run into bytes on
//! disk and back; the rest of the simulator reaches it through [`sink`] and [`control_log`].

pub mod atomic;
mod chunk;
pub mod compression;
pub mod control_log;
pub mod control_message;
pub mod format;
pub mod read;
pub mod read_options;
pub mod reader;
pub mod recover;
pub mod sink;
mod source;
pub mod write;
pub mod writeback;

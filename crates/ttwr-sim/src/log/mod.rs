//! The log stack: the MCAP container (format, writer, chunked reader, recovery of a cut log),
//! the flat protobuf messages (the control message among them) and their encoding, the run's log sinks, and the file plumbing they
//! need (atomic placement, write-back, temporary names). Everything that turns a run into bytes on
//! disk and back; the rest of the simulator reaches it through [`McapSink`] and
//! [`read_control_log`].

pub(crate) mod atomic;
mod chunk;
pub(crate) mod compression;
pub(crate) mod control_log;
pub(crate) mod control_message;
mod cursor;
pub(crate) mod flat_message;
pub(crate) mod format;
pub(crate) mod read;
pub(crate) mod read_options;
pub(crate) mod reader;
pub(crate) mod recover;
pub(crate) mod sink;
mod source;
pub(crate) mod write;
pub(crate) mod writeback;

pub use atomic::{INCOMPLETE_TAG, is_temp_name, tagged_path, write_atomically};
pub use compression::LogCompression;
pub use control_log::{
    ControlLog, RESULT_METADATA, RUN_METADATA, control_log_from_bytes, read_control_log,
    read_control_log_with,
};
pub use control_message::{CONTROL_FIELDS, CONTROL_MESSAGE, control_values, decode_control_message};
pub use flat_message::{FlatMessage, decode_into};
pub use format::{MAGIC, MAX_CHUNK_BYTES};
pub use read::{Channel, Event, MAX_RECORD_BYTES, Message, ScanEnd, Schema, scan, scan_reader};
pub use read_options::ReadOptions;
pub use reader::{LogData, Metadata, ReadStatus, read_log, read_log_file, read_log_file_with, read_log_from};
pub use recover::{RECOVERY_METADATA, Recovery, default_output, recover_file, recover_from, recover_into};
pub use sink::{
    CAMERA_FIELDS, CAMERA_TOPIC, CONTROL_TOPIC, ESTIMATE_FIELDS, ESTIMATE_TOPIC, LogFile, McapSink,
    SCENE_TOPIC, TF_TOPIC, ThreadedMcapSink, incomplete_tag,
};
pub use write::{CHUNK_BYTES, McapWriter, MessageTee, TeeSchema};

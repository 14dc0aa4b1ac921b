//! The typed view of a ttwr control log: the `/ttwr/control` columns by field name, the
//! metadata records by name and how complete the file was. The bytes are read by
//! [`crate::log::reader`] (itself on [`crate::log::read`]); this module only gives the result
//! names, so that the bindings and the tests do not each restate them. A read may keep some
//! fields and one row in N ([`ReadOptions`]): the columns are what grows with the file.

use std::collections::BTreeMap;
use std::path::Path;

pub use crate::log::read_options::ReadOptions;
use crate::log::reader::{self, LogData, Metadata, ReadStatus};

/// Name of the metadata record that holds the run's summary (one JSON value per field).
pub const RESULT_METADATA: &str = "result";

/// Name of the metadata record that says which run wrote the log (scenario, controller, mode).
pub const RUN_METADATA: &str = "ttwr";

/// A ttwr control log read back: one row per logged control loop.
#[derive(Debug, Clone)]
pub struct ControlLog {
    /// Metadata records in file order (none in a truncated log: they are written last).
    pub metadata: Metadata,
    /// How complete the file was.
    pub status: ReadStatus,
    /// The fields read, in [`crate::log::control_message::CONTROL_FIELDS`] order (all of them unless
    /// [`ReadOptions`] chose some).
    fields: Vec<&'static str>,
    /// One column per name of `fields`, each with one value per row.
    columns: Vec<Vec<f64>>,
}

impl ControlLog {
    fn from_data(data: LogData) -> Self {
        Self { metadata: data.metadata, status: data.status, fields: data.fields, columns: data.columns }
    }

    /// The column of the field `name`, or `None` for a name that is not a field or was not read.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        let i = self.fields.iter().position(|f| *f == name)?;
        self.columns.get(i).map(Vec::as_slice)
    }

    /// Every column read with its field name, in `CONTROL_FIELDS` order.
    pub fn columns(&self) -> impl Iterator<Item = (&'static str, &[f64])> {
        self.fields.iter().copied().zip(self.columns.iter().map(Vec::as_slice))
    }

    /// Moves the columns read out, with their field names, in `CONTROL_FIELDS` order.
    pub fn into_columns(self) -> impl Iterator<Item = (&'static str, Vec<f64>)> {
        self.fields.into_iter().zip(self.columns)
    }

    /// Number of rows: control loops kept (every one unless [`ReadOptions::with_record_every`]),
    /// also when no column was asked for.
    pub fn rows(&self) -> usize {
        usize::try_from(self.status.rows).unwrap_or(usize::MAX)
    }

    /// The first metadata record called `name`.
    pub fn metadata_record(&self, name: &str) -> Option<&BTreeMap<String, String>> {
        self.metadata.iter().find(|(n, _)| n == name).map(|(_, m)| m)
    }

    /// The run's summary record ([`RESULT_METADATA`]): absent from a truncated log.
    pub fn result(&self) -> Option<&BTreeMap<String, String>> {
        self.metadata_record(RESULT_METADATA)
    }
}

/// Reads a control log from its bytes; never panics, whatever the bytes.
///
/// # Errors
/// As [`reader::read_log`]: not an MCAP file, or no `/ttwr/control` channel recovered.
pub fn control_log_from_bytes(bytes: &[u8]) -> Result<ControlLog, String> {
    reader::read_log(bytes).map(ControlLog::from_data)
}

/// Reads the control log at `path`, every field of every row; errors name the file.
///
/// # Errors
/// As [`control_log_from_bytes`], and I/O errors.
pub fn read_control_log(path: &Path) -> Result<ControlLog, String> {
    read_control_log_with(path, &ReadOptions::default())
}

/// Reads the control log at `path` chunk by chunk, keeping the fields and rows of `options`:
/// the memory is one chunk plus the columns kept, whatever the file's size; errors name the
/// file.
///
/// # Errors
/// As [`control_log_from_bytes`], and I/O errors.
pub fn read_control_log_with(path: &Path, options: &ReadOptions) -> Result<ControlLog, String> {
    reader::read_log_file_with(path, options).map(ControlLog::from_data)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::log::control_message::CONTROL_FIELDS;

    #[test]
    fn garbage_is_an_error_not_a_panic() {
        assert!(control_log_from_bytes(b"").is_err());
        assert!(control_log_from_bytes(b"not an mcap file at all").is_err());
        assert!(read_control_log(Path::new("/nonexistent/ttwr.mcap")).unwrap_err().contains("ttwr.mcap"));
    }

    #[test]
    fn columns_are_found_by_field_name() {
        let mut data = LogData {
            fields: CONTROL_FIELDS.to_vec(),
            columns: vec![Vec::new(); CONTROL_FIELDS.len()],
            ..LogData::default()
        };
        for (i, c) in data.columns.iter_mut().enumerate() {
            c.push(i as f64);
        }
        data.status.rows = 1;
        data.metadata
            .push((RESULT_METADATA.to_owned(), BTreeMap::from([("survived".into(), "true".into())])));
        let log = ControlLog::from_data(data);
        assert_eq!(log.rows(), 1);
        assert_eq!(log.column(CONTROL_FIELDS[3]), Some(&[3.0][..]));
        assert_eq!(log.column("no such field"), None);
        assert_eq!(log.result().map(|r| r["survived"].as_str()), Some("true"));
        assert_eq!(log.columns().count(), CONTROL_FIELDS.len());
    }
}

//! What a read of a log keeps: which flat message it reads (`ttwr.ControlLoop` by default),
//! which of its fields become columns and which of its messages become rows. The columns are the one part of a read that grows
//! with the file (the reader itself holds one chunk at a time, [`crate::log::read`]), so these
//! two choices are what bounds the memory of reading a long log.

use crate::log::control_message::CONTROL_MESSAGE;
use crate::log::flat_message::FlatMessage;

/// The message, fields and rows a read keeps; [`ReadOptions::default`] keeps every field of
/// every control message (`ttwr.ControlLoop` on `/ttwr/control`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReadOptions {
    /// The message read.
    message: FlatMessage,
    /// Indexes into the message's fields of the fields kept, ascending, each once.
    fields: Vec<usize>,
    /// Every how many logged messages one row is kept (≥ 1).
    record_every: u64,
}

impl Default for ReadOptions {
    fn default() -> Self {
        Self::of(CONTROL_MESSAGE)
    }
}

impl ReadOptions {
    /// Reads the messages `message` describes (its topic and schema), every field of every row.
    pub fn of(message: FlatMessage) -> Self {
        Self { message, fields: (0..message.fields.len()).collect(), record_every: 1 }
    }

    /// The message read.
    pub fn message(&self) -> &FlatMessage {
        &self.message
    }

    /// Keeps only the fields `names` (each one of the message's), in the message's field order
    /// whatever the order given; a name given twice is kept once.
    ///
    /// # Errors
    /// A name that is not a field: a one-line message naming it and listing the fields.
    pub fn with_columns<S: AsRef<str>>(mut self, names: &[S]) -> Result<Self, String> {
        let all = self.message.fields;
        let mut keep = vec![false; all.len()];
        for name in names {
            let name = name.as_ref();
            let i = self
                .message
                .field_index(name)
                .ok_or_else(|| format!("unknown column `{name}`: the fields are {}", all.join(", ")))?;
            keep[i] = true;
        }
        self.fields = (0..all.len()).filter(|&i| keep[i]).collect();
        Ok(self)
    }

    /// Keeps one logged message in `n`: the 1st, the (n+1)-th, ... (rows 0, n, 2n, ... of
    /// a read that keeps every row).
    ///
    /// # Errors
    /// `n` is 0.
    pub fn with_record_every(mut self, n: u64) -> Result<Self, String> {
        if n == 0 {
            return Err("record_every must be an integer ≥ 1, got 0".to_owned());
        }
        self.record_every = n;
        Ok(self)
    }

    /// The names of the fields kept, in the message's field order.
    pub fn field_names(&self) -> Vec<&'static str> {
        self.fields.iter().filter_map(|&i| self.message.fields.get(i).copied()).collect()
    }

    /// The indexes into the message's fields of the fields kept, ascending.
    pub fn field_indexes(&self) -> &[usize] {
        &self.fields
    }

    /// Every how many logged messages one row is kept.
    pub fn record_every(&self) -> u64 {
        self.record_every
    }

    /// Whether the logged message number `index` (0 for the first decoded one) is kept.
    pub fn keeps_row(&self, index: u64) -> bool {
        index.is_multiple_of(self.record_every)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::log::control_message::CONTROL_FIELDS;

    #[test]
    fn the_default_keeps_every_field_of_every_row() {
        let o = ReadOptions::default();
        assert_eq!(o.field_names(), CONTROL_FIELDS);
        assert!((0..5).all(|i| o.keeps_row(i)));
    }

    #[test]
    fn columns_come_in_field_order_once_each() {
        let o = ReadOptions::default().with_columns(&["y", "t", "y"]);
        assert_eq!(o.map(|o| o.field_names()), Ok(vec!["t", "y"]));
    }

    #[test]
    fn an_unknown_column_is_named_with_the_valid_ones() {
        let e = ReadOptions::default().with_columns(&["t", "speed"]).unwrap_err();
        assert!(e.starts_with("unknown column `speed`: the fields are t, x, y,"), "{e}");
        assert!(!e.contains('\n'));
    }

    #[test]
    fn record_every_keeps_one_row_in_n_and_refuses_zero() {
        let o = ReadOptions::default().with_record_every(3).unwrap_or_default();
        assert_eq!((0..7).filter(|&i| o.keeps_row(i)).collect::<Vec<_>>(), [0, 3, 6]);
        assert!(ReadOptions::default().with_record_every(0).is_err());
    }
}

//! Flat messages: protobuf messages whose fields are all `double`, numbered 1, 2, … in the
//! order of their names, so that Foxglove's plot panel plots each one by its name. The control
//! loop (`ttwr.ControlLoop`, [`crate::log::control_message`]) and the N-trailer's chain state
//! (`ttwr.ChainLoop`, `crate::ntrailer::message`) are two of them: one description
//! ([`FlatMessage`]), one schema builder ([`FlatMessage::descriptor_set`]), one encoder
//! ([`Encoder`]) and one decoder ([`decode_into`]) for both.

use prost::Message;
use prost_types::field_descriptor_proto::{Label, Type};
use prost_types::{DescriptorProto, FieldDescriptorProto, FileDescriptorProto, FileDescriptorSet};

mod encoder;
#[cfg(test)]
pub use encoder::max_encoded_len;
pub use encoder::{Encoder, encoder_room};

/// A flat message's schema and the topic it is logged on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FlatMessage {
    /// The MCAP topic.
    pub topic: &'static str,
    /// The protobuf package (`ttwr`).
    pub package: &'static str,
    /// The message's name in its package: the MCAP schema is `package.message`.
    pub message: &'static str,
    /// The schema's full name, `package.message` (the MCAP schema name).
    pub schema_name: &'static str,
    /// The `.proto` file the descriptor names.
    pub proto_file: &'static str,
    /// Field names in field-number order (number = index + 1); SI units, angles in rad.
    pub fields: &'static [&'static str],
}

impl FlatMessage {
    /// The serialized `FileDescriptorSet` of the message (MCAP schema encoding `protobuf`):
    /// every field an optional `double` named as in [`FlatMessage::fields`].
    pub fn descriptor_set(&self) -> Vec<u8> {
        let field = (1..)
            .zip(self.fields)
            .map(|(number, name)| FieldDescriptorProto {
                name: Some((*name).to_owned()),
                number: Some(number),
                label: Some(Label::Optional as i32),
                r#type: Some(Type::Double as i32),
                json_name: Some((*name).to_owned()),
                ..Default::default()
            })
            .collect();
        let file = FileDescriptorProto {
            name: Some(self.proto_file.into()),
            package: Some(self.package.into()),
            message_type: vec![DescriptorProto {
                name: Some(self.message.into()),
                field,
                ..Default::default()
            }],
            syntax: Some("proto3".into()),
            ..Default::default()
        };
        FileDescriptorSet { file: vec![file] }.encode_to_vec()
    }

    /// The index of the field `name`, if it is one.
    pub fn field_index(&self, name: &str) -> Option<usize> {
        self.fields.iter().position(|f| *f == name)
    }
}

/// Decodes a flat message of `out.len()` fields written by the log's encoder (or any protobuf
/// encoder of the same schema) into `out`: fields absent from the message read as 0, as proto3
/// specifies. Never panics, whatever the bytes.
///
/// # Errors
/// A description of the first malformed byte: a truncated or overlong tag, a field number
/// outside 1..=`out.len()` or not of wire type 64-bit, a truncated double.
pub fn decode_into(bytes: &[u8], out: &mut [f64]) -> Result<(), String> {
    out.fill(0.0);
    let mut i = 0;
    while i < bytes.len() {
        let mut tag: u64 = 0;
        let mut shift = 0;
        loop {
            let Some(&b) = bytes.get(i) else { return Err("truncated tag".into()) };
            i += 1;
            tag |= u64::from(b & 0x7f) << shift;
            if b & 0x80 == 0 {
                break;
            }
            shift += 7;
            if shift > 63 {
                return Err("tag varint too long".into());
            }
        }
        let (number, wire) = ((tag >> 3) as usize, tag & 7);
        let slot = number.checked_sub(1).and_then(|k| out.get_mut(k));
        let (Some(slot), 1) = (slot, wire) else {
            return Err(format!("unexpected field {number} with wire type {wire}"));
        };
        let Some(le) = bytes.get(i..i + 8).and_then(|c| <[u8; 8]>::try_from(c).ok()) else {
            return Err("truncated double".into());
        };
        *slot = f64::from_le_bytes(le);
        i += 8;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Any bytes decode to values or to an error, never a panic, for any message size.
        #[test]
        fn any_bytes_decode_or_err(bytes in prop::collection::vec(any::<u8>(), 0..200), n in 0usize..20) {
            let mut out = vec![0.0; n];
            let _ = decode_into(&bytes, &mut out);
        }
    }

    /// A field past the message's size, another wire type, a truncated tag or double are
    /// errors naming what was wrong; fields absent read as 0 even where `out` held values.
    #[test]
    fn malformed_messages_are_errors_and_absent_fields_read_as_zero() {
        let mut out = [7.0; 3];
        let mut three = vec![0x19];
        three.extend_from_slice(&2.5f64.to_le_bytes());
        assert_eq!(decode_into(&three, &mut out), Ok(()));
        assert_eq!(out, [0.0, 0.0, 2.5]);
        let mut four = vec![0x21];
        four.extend_from_slice(&1.0f64.to_le_bytes());
        assert_eq!(decode_into(&four, &mut out), Err("unexpected field 4 with wire type 1".into()));
        assert_eq!(decode_into(&[0x08, 0x01], &mut out), Err("unexpected field 1 with wire type 0".into()));
        assert_eq!(decode_into(&[0x00], &mut out), Err("unexpected field 0 with wire type 0".into()));
        assert_eq!(decode_into(&[0x89], &mut out), Err("truncated tag".into()));
        assert_eq!(decode_into(&three[..5], &mut out), Err("truncated double".into()));
        assert_eq!(decode_into(&[0xff; 11], &mut out), Err("tag varint too long".into()));
    }

    /// The descriptor names the message, its package and file, and numbers the fields 1, 2, ….
    #[test]
    fn the_descriptor_numbers_the_fields_in_order() {
        let m = FlatMessage {
            topic: "/a",
            package: "p",
            message: "M",
            schema_name: "p.M",
            proto_file: "p/m.proto",
            fields: &["a", "b", "c"],
        };
        let set = FileDescriptorSet::decode(m.descriptor_set().as_slice()).unwrap_or_default();
        let file = &set.file[0];
        assert_eq!((file.name.as_deref(), file.package.as_deref()), (Some("p/m.proto"), Some("p")));
        let fields: Vec<(String, i32)> = file.message_type[0]
            .field
            .iter()
            .map(|f| (f.name.clone().unwrap_or_default(), f.number.unwrap_or(0)))
            .collect();
        assert_eq!(fields, [("a".into(), 1), ("b".into(), 2), ("c".into(), 3)]);
        assert_eq!((m.field_index("c"), m.field_index("d")), (Some(2), None));
    }
}

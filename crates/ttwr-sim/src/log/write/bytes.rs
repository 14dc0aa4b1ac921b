//! The byte encoding of MCAP records: little-endian integers, length-prefixed strings and maps,
//! and whole records (opcode, length, body); the schema and channel records' bodies.

use std::collections::BTreeMap;
use std::io;

use super::{Channel, Schema};

pub(super) fn put_u16(b: &mut Vec<u8>, v: u16) {
    b.extend_from_slice(&v.to_le_bytes());
}
pub(super) fn put_u32(b: &mut Vec<u8>, v: u32) {
    b.extend_from_slice(&v.to_le_bytes());
}
pub(super) fn put_u64(b: &mut Vec<u8>, v: u64) {
    b.extend_from_slice(&v.to_le_bytes());
}

/// A length as MCAP's u32 prefix; a longer field is an error, not a wrapped length.
pub(super) fn len_u32(len: usize, what: &str) -> io::Result<u32> {
    u32::try_from(len).map_err(|_| {
        io::Error::new(io::ErrorKind::InvalidInput, format!("MCAP {what} of {len} bytes exceeds 4 GiB"))
    })
}

pub(super) fn put_str(b: &mut Vec<u8>, s: &str) -> io::Result<()> {
    put_u32(b, len_u32(s.len(), "string")?);
    b.extend_from_slice(s.as_bytes());
    Ok(())
}

/// A `map<string, string>`: its byte length, then key and value of each entry in key order.
pub(super) fn put_string_map(b: &mut Vec<u8>, map: &BTreeMap<String, String>) -> io::Result<()> {
    let bytes: usize = map.iter().map(|(k, v)| 8 + k.len() + v.len()).sum();
    put_u32(b, len_u32(bytes, "map")?);
    for (k, v) in map {
        put_str(b, k)?;
        put_str(b, v)?;
    }
    Ok(())
}

pub(super) fn widen((first, last): (u64, u64), t: u64) -> (u64, u64) {
    (first.min(t), last.max(t))
}

/// Appends a record to `out`: its opcode, its length, and the body that `fill` appends. A
/// body that `fill` refuses leaves `out` as it was.
pub(super) fn put_record(
    out: &mut Vec<u8>,
    op: u8,
    fill: impl FnOnce(&mut Vec<u8>) -> io::Result<()>,
) -> io::Result<()> {
    let at = out.len();
    out.push(op);
    put_u64(out, 0);
    if let Err(e) = fill(out) {
        out.truncate(at);
        return Err(e);
    }
    let len = (out.len() - at - 9) as u64;
    if let Some(slot) = out.get_mut(at + 1..at + 9) {
        slot.copy_from_slice(&len.to_le_bytes());
    }
    Ok(())
}

/// Appends a schema record's body.
pub(super) fn schema_body(body: &mut Vec<u8>, id: u16, s: &Schema) -> io::Result<()> {
    put_u16(body, id);
    put_str(body, &s.name)?;
    put_str(body, &s.encoding)?;
    put_u32(body, len_u32(s.data.len(), "schema")?);
    body.extend_from_slice(&s.data);
    Ok(())
}

/// Appends a channel record's body.
pub(super) fn channel_body(body: &mut Vec<u8>, id: u16, c: &Channel) -> io::Result<()> {
    put_u16(body, id);
    put_u16(body, c.schema_id);
    put_str(body, &c.topic)?;
    put_str(body, &c.message_encoding)?;
    put_string_map(body, &c.metadata)
}

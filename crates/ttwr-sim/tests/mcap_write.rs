//! The MCAP writer checked by readers that share no code with it: the `mcap` crate's streaming
//! reader, its summary reader and its indexed reads (message indexes, then each message sought
//! by its offset), and ttwr's own defensive reader; the data section's and the summary's
//! CRC-32 recomputed from the bytes.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeMap;
use std::io::Write;

use ttwr_sim::log::LogCompression;
use ttwr_sim::log::{self, Event};
use ttwr_sim::log::{CHUNK_BYTES, McapWriter};

/// One message as written: channel, sequence, log time, publish time, data.
type Written = (u16, u32, u64, u64, Vec<u8>);

/// A file of two schemas, three channels (one with metadata, one on no schema) and 3,000
/// messages of varied length (some empty) across several chunks, with a metadata record
/// between two of them; the file and what was written.
fn sample_file(compression: LogCompression) -> (Vec<u8>, Vec<Written>) {
    let mut w = McapWriter::new(Vec::new(), compression, "ttwr test").unwrap();
    let proto = w.add_schema("ttwr.ControlLoop", "protobuf", &[0x0a, 0x03, 1, 2, 3]).unwrap();
    let json = w.add_schema("foxglove.FrameTransforms", "jsonschema", b"{\"type\":\"object\"}").unwrap();
    assert_eq!((proto, json), (1, 2));
    let meta = BTreeMap::from([("rate_hz".to_owned(), "1000".to_owned()), ("é".to_owned(), String::new())]);
    let control = w.add_channel(proto, "/ttwr/control", "protobuf", &BTreeMap::new()).unwrap();
    let tf = w.add_channel(json, "/tf", "json", &meta).unwrap();
    let raw = w.add_channel(0, "/raw", "", &BTreeMap::new()).unwrap();
    assert_eq!((control, tf, raw), (0, 1, 2));
    let mut written = Vec::new();
    for i in 0..3_000u32 {
        let t = 1_000_000 * u64::from(i) + 7;
        let channel = [control, control, tf, raw][i as usize % 4];
        let len = if i % 97 == 0 { 0 } else { 1 + (i as usize * 7919) % 1_200 };
        // Deterministic bytes that are not trivially compressible.
        let data: Vec<u8> =
            (0..len).map(|k| ((k as u32).wrapping_mul(2_654_435_761) >> 13 ^ i) as u8).collect();
        if i % 2 == 0 {
            w.message(channel, i, t, &data).unwrap();
            written.push((channel, i, t, t, data));
        } else {
            w.message_with(channel, i, t, t + 3, |out| out.extend_from_slice(&data)).unwrap();
            written.push((channel, i, t, t + 3, data));
        }
        if i == 1_234 {
            w.write_metadata("ttwr", &BTreeMap::from([("scenario".to_owned(), "paper-ideal".to_owned())]))
                .unwrap();
        }
    }
    w.write_metadata("result", &BTreeMap::from([("survived".to_owned(), "true".to_owned())])).unwrap();
    (w.finish().unwrap(), written)
}

fn u64_at(bytes: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap())
}

fn u32_at(bytes: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap())
}

const COMPRESSIONS: [LogCompression; 3] = [LogCompression::None, LogCompression::Lz4, LogCompression::Zstd];

#[test]
fn the_mcap_crate_streams_back_every_message_in_order() {
    for compression in COMPRESSIONS {
        let (bytes, written) = sample_file(compression);
        let read: Vec<Written> = mcap::MessageStream::new(&bytes)
            .unwrap()
            .map(|m| {
                let m = m.unwrap();
                (m.channel.id, m.sequence, m.log_time, m.publish_time, m.data.into_owned())
            })
            .collect();
        assert_eq!(read, written, "{compression:?}");
    }
}

#[test]
fn the_summary_counts_and_indexes_what_the_file_holds() {
    for compression in COMPRESSIONS {
        let (bytes, written) = sample_file(compression);
        let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
        let stats = summary.stats.as_ref().unwrap();
        assert_eq!(stats.message_count, written.len() as u64);
        assert_eq!((stats.schema_count, stats.channel_count, stats.attachment_count), (2, 3, 0));
        assert_eq!(stats.metadata_count, 2);
        assert_eq!(stats.chunk_count as usize, summary.chunk_indexes.len());
        let payload: usize = written.iter().map(|m| m.4.len() + 31).sum();
        assert!(
            summary.chunk_indexes.len() >= payload / (CHUNK_BYTES + 2_000),
            "{compression:?}: several chunks"
        );
        assert!(summary.chunk_indexes.len() >= 4, "{compression:?}");
        assert_eq!((stats.message_start_time, stats.message_end_time), (written[0].2, written[2_999].2));
        for (id, n) in [(0u16, 1_500u64), (1, 750), (2, 750)] {
            assert_eq!(stats.channel_message_counts.get(&id), Some(&n));
        }
        let tf = &summary.channels[&1];
        assert_eq!((tf.topic.as_str(), tf.message_encoding.as_str()), ("/tf", "json"));
        assert_eq!(tf.metadata.get("rate_hz").map(String::as_str), Some("1000"));
        assert_eq!(tf.schema.as_ref().map(|s| s.name.as_str()), Some("foxglove.FrameTransforms"));
        assert!(summary.channels[&2].schema.is_none());
        assert_eq!(summary.schemas[&1].data.as_ref(), &[0x0a, 0x03, 1, 2, 3]);
        // Every message found again through its chunk's message index and its offset there.
        let mut indexed = Vec::new();
        let name = match compression {
            LogCompression::None => "",
            LogCompression::Lz4 => "lz4",
            LogCompression::Zstd => "zstd",
        };
        for chunk in &summary.chunk_indexes {
            assert_eq!(chunk.compression, name);
            for (channel, entries) in summary.read_message_indexes(&bytes, chunk).unwrap() {
                for entry in entries {
                    let m = summary.seek_message(&bytes, chunk, &entry).unwrap();
                    assert_eq!(m.channel.id, channel.id);
                    assert_eq!(m.log_time, entry.log_time);
                    assert!((chunk.message_start_time..=chunk.message_end_time).contains(&m.log_time));
                    indexed.push((m.channel.id, m.sequence, m.log_time, m.publish_time, m.data.into_owned()));
                }
            }
        }
        indexed.sort_by_key(|m| m.1);
        assert_eq!(indexed, written, "{compression:?}");
        let names: Vec<_> = summary.metadata_indexes.iter().map(|m| m.name.as_str()).collect();
        assert_eq!(names, ["ttwr", "result"]);
        for ix in &summary.metadata_indexes {
            let m = mcap::read::metadata(&bytes, ix).unwrap();
            assert_eq!(m.name, ix.name);
        }
    }
}

/// The data end record's CRC is the CRC-32 of every byte before it (from the leading magic);
/// the footer's is that of the summary up to its own CRC field; the summary offsets name
/// groups that hold records of their opcode.
#[test]
fn both_crcs_are_those_of_the_bytes() {
    for compression in COMPRESSIONS {
        let (bytes, _) = sample_file(compression);
        let n = bytes.len();
        assert_eq!(&bytes[n - 8..], b"\x89MCAP0\r\n");
        let footer = n - 8 - 29;
        assert_eq!((bytes[footer], u64_at(&bytes, footer + 1)), (0x02, 20));
        let summary_start = u64_at(&bytes, footer + 9) as usize;
        let offsets_start = u64_at(&bytes, footer + 17) as usize;
        let summary_crc = u32_at(&bytes, footer + 25);
        assert_eq!(summary_crc, crc32fast::hash(&bytes[summary_start..footer + 25]));
        let data_end = summary_start - 13;
        assert_eq!((bytes[data_end], u64_at(&bytes, data_end + 1)), (0x0F, 4));
        assert_eq!(u32_at(&bytes, data_end + 9), crc32fast::hash(&bytes[..data_end]));
        let mut at = offsets_start;
        let mut groups = Vec::new();
        while at < footer {
            assert_eq!((bytes[at], u64_at(&bytes, at + 1)), (0x0E, 17));
            let (op, start, len) =
                (bytes[at + 9], u64_at(&bytes, at + 10) as usize, u64_at(&bytes, at + 18) as usize);
            let mut r = start;
            while r < start + len {
                assert_eq!(bytes[r], op, "a group holds records of its opcode");
                r += 9 + u64_at(&bytes, r + 1) as usize;
            }
            assert_eq!(r, start + len);
            groups.push(op);
            at += 26;
        }
        assert_eq!(groups, [0x03, 0x04, 0x0B, 0x08, 0x0D]);
    }
}

#[test]
fn ttwrs_own_reader_reads_the_file_as_complete() {
    for compression in COMPRESSIONS {
        let (bytes, written) = sample_file(compression);
        let mut messages = Vec::new();
        let mut metadata = Vec::new();
        let end = log::scan(&bytes, &mut |e| match e {
            Event::Message(m) => {
                messages.push((m.channel_id, m.sequence, m.log_time, m.publish_time, m.data.to_vec()))
            }
            Event::Metadata(name, _) => metadata.push(name),
            Event::Schema(_) | Event::Channel(_) => {}
        })
        .unwrap();
        assert!(end.complete, "{compression:?}: {:?}", end.problem);
        assert_eq!((end.problem, end.damaged_chunks), (None, 0));
        assert_eq!(messages, written);
        assert_eq!(metadata, ["ttwr", "result"]);
    }
}

#[test]
fn unknown_ids_are_errors() {
    let mut w = McapWriter::new(Vec::new(), LogCompression::Zstd, "t").unwrap();
    assert!(w.add_channel(1, "/x", "json", &BTreeMap::new()).unwrap_err().to_string().contains("schema 1"));
    assert!(w.message(0, 0, 0, b"x").unwrap_err().to_string().contains("channel 0"));
    let ch = w.add_channel(0, "/x", "json", &BTreeMap::new()).unwrap();
    w.message(ch, 0, 0, b"x").unwrap();
    assert!(w.message(ch + 1, 0, 0, b"x").is_err());
    assert!(!w.finish().unwrap().is_empty());
}

/// An output that fails once `left` bytes are used up.
struct Failing {
    left: usize,
}

impl Write for Failing {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if buf.len() > self.left {
            return Err(std::io::Error::other("disk full"));
        }
        self.left -= buf.len();
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// A file of 3,000 messages on one channel and a metadata record, written to `out`.
fn write_some<W: Write>(out: W) -> std::io::Result<W> {
    let mut w = McapWriter::new(out, LogCompression::Lz4, "ttwr test")?;
    let s = w.add_schema("s", "jsonschema", b"{}")?;
    let ch = w.add_channel(s, "/x", "json", &BTreeMap::new())?;
    for i in 0..3_000u32 {
        let data: Vec<u8> = (0..600u32).map(|k| (k.wrapping_mul(2_654_435_761) >> 11 ^ i) as u8).collect();
        w.message(ch, i, u64::from(i), &data)?;
    }
    w.write_metadata("m", &BTreeMap::new())?;
    w.finish()
}

/// An output that fails at any point is an error from the call that reached it, never a
/// panic, whichever record it falls in.
#[test]
fn a_failing_output_is_an_error_wherever_it_fails() {
    let full = write_some(Vec::new()).unwrap().len();
    // 1.9 MB of messages: four chunks, the file past the first one.
    assert!(full > CHUNK_BYTES, "{full} bytes");
    for left in [0, 5, 40, 300, 20_000, full / 3, full - 30, full - 1] {
        let e = write_some(Failing { left }).err().expect("the output ran out");
        assert!(e.to_string().contains("disk full"), "{left}: {e}");
    }
    assert!(write_some(Failing { left: full }).is_ok(), "exactly enough room");
}

/// An output that fails its first large write and takes everything else.
struct FailsOnce {
    failed: bool,
}

impl Write for FailsOnce {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if !self.failed && buf.len() > 1_000 {
            self.failed = true;
            return Err(std::io::Error::other("disk full"));
        }
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// After an output error every call is refused, so that a file whose bytes and counts no
/// longer agree is never finished as if whole (a sink dropped after the error then removes it);
/// an id that is refused leaves the writer usable.
#[test]
fn after_an_output_error_every_call_is_refused() {
    let mut w = McapWriter::new(FailsOnce { failed: false }, LogCompression::None, "ttwr test").unwrap();
    let ch = w.add_channel(0, "/x", "raw", &BTreeMap::new()).unwrap();
    assert!(w.message(ch + 1, 0, 0, b"x").is_err(), "an unknown channel");
    let first_error = (0..3_000u32).find_map(|i| w.message(ch, i, u64::from(i), &[7u8; 600]).err());
    assert!(first_error.expect("the first chunk's write fails").to_string().contains("disk full"));
    let later = [
        w.message(ch, 0, 0, b"x").err(),
        w.write_metadata("m", &BTreeMap::new()).err(),
        w.add_channel(0, "/y", "raw", &BTreeMap::new()).err(),
        w.add_schema("s", "jsonschema", b"{}").err(),
    ];
    for e in later {
        assert!(e.expect("refused").to_string().contains("failed earlier"));
    }
    assert!(w.finish().err().expect("refused").to_string().contains("failed earlier"));
    // An encoder that cuts into the chunk damages the messages before it: refused likewise.
    let mut w = McapWriter::new(Vec::new(), LogCompression::Zstd, "ttwr test").unwrap();
    let ch = w.add_channel(0, "/x", "raw", &BTreeMap::new()).unwrap();
    w.message(ch, 0, 0, b"first").unwrap();
    let e = w.message_with(ch, 1, 1, 1, Vec::clear).unwrap_err();
    assert_eq!(e.kind(), std::io::ErrorKind::InvalidInput);
    assert!(w.finish().is_err());
}

//! A chunk record read from the file as [`crate::log::read`] walks it: its fields up to the
//! compressed records, then the records decompressed straight from the file into one buffer
//! reused from chunk to chunk, never larger than the declared size, itself bounded
//! ([`MAX_CHUNK_BYTES`]), and checked against the chunk's CRC.

use std::io::{Read, Seek};

use crate::log::format::MAX_CHUNK_BYTES;
use crate::log::source::{Fail, Source};

/// A chunk record up to its compressed records, which stay in the file to be streamed.
pub(crate) struct ChunkHeader {
    size: u64,
    crc: u32,
    pub(crate) compression: String,
    pub(crate) records_len: u64,
}

/// The longest compression name read \[bytes\]: the names are a few bytes (`zstd`, `lz4`); a
/// longer one is damage, and is not read into memory.
const MAX_COMPRESSION_NAME: u32 = 255;

/// Reads a chunk record's fields before its records, each checked against the record's length.
pub(crate) fn chunk_header<R: Read + Seek>(src: &mut Source<R>) -> Result<ChunkHeader, Fail> {
    let _start = src.u64("chunk start time")?;
    let _end = src.u64("chunk end time")?;
    let size = src.u64("chunk uncompressed size")?;
    let crc = src.u32("chunk crc")?;
    let n = src.u32("chunk compression")?;
    if n > MAX_COMPRESSION_NAME {
        return Err(Fail::Bad(format!("chunk compression name of {n} bytes")));
    }
    let mut name = Vec::new();
    src.read_into(u64::from(n), "chunk compression", &mut name)?;
    let compression =
        String::from_utf8(name).map_err(|_| Fail::Bad("chunk compression is not UTF-8".to_owned()))?;
    let records_len = src.u64("chunk records")?;
    if records_len > src.remaining() {
        let rem = src.remaining();
        return Err(Fail::Bad(format!("chunk records claims {records_len} bytes, {rem} remain")));
    }
    Ok(ChunkHeader { size, crc, compression, records_len })
}

impl ChunkHeader {
    /// Decompresses the chunk's records, streamed from the file by `compressed`, into `out`.
    ///
    /// # Errors
    /// The records do not decompress to the declared size, or do not match the CRC.
    pub(crate) fn decompress(&self, compressed: impl Read, out: &mut Vec<u8>) -> Result<(), Fail> {
        decompress(&self.compression, compressed, self.records_len, self.size, self.crc, out)
    }
}

/// Decompresses a chunk's `compressed` bytes (`n` of them, streamed from the file) into `out`,
/// never more than its declared size, itself bounded by [`MAX_CHUNK_BYTES`] and, for LZ4, by
/// what it can expand the compressed bytes to; `out` is reused from chunk to chunk.
fn decompress(
    compression: &str,
    compressed: impl Read,
    n: u64,
    size: u64,
    crc: u32,
    out: &mut Vec<u8>,
) -> Result<(), Fail> {
    match compression {
        "" => {
            if size != n {
                return Err(Fail::Bad(format!("uncompressed chunk of {n} bytes declares {size}")));
            }
            // Held to the same bound as a compressed chunk: the walk keeps one chunk in memory.
            let capacity = declared_capacity(n, size, 1)?;
            read_declared(compressed, "chunk", capacity, size, out)?;
        }
        "lz4" => {
            // LZ4 expands at most ~255×; a larger declared size is a lie.
            let capacity = declared_capacity(n, size, 256)?;
            let decoder = lz4::Decoder::new(compressed).map_err(|e| Fail::Bad(format!("lz4: {e}")))?;
            read_declared(decoder, "lz4", capacity, size, out)?;
        }
        "zstd" => {
            // A zstd block of 128 KiB can come from a 3-byte RLE block and a frame may repeat
            // them, so the ratio bounds little: the declared size is held to MAX_CHUNK_BYTES.
            let capacity = declared_capacity(n, size, u64::MAX)?;
            let decoder =
                zstd::stream::read::Decoder::new(compressed).map_err(|e| Fail::Bad(format!("zstd: {e}")))?;
            read_declared(decoder, "zstd", capacity, size, out)?;
        }
        other => return Err(Fail::Bad(format!("unsupported chunk compression `{other}`"))),
    }
    if crc != 0 && crc32fast::hash(out) != crc {
        return Err(Fail::Bad("chunk CRC mismatch".to_owned()));
    }
    Ok(())
}

/// The capacity to reserve for a chunk declaring `size` bytes from `n` compressed ones,
/// refused above `max_ratio` times the compressed size or [`MAX_CHUNK_BYTES`].
fn declared_capacity(n: u64, size: u64, max_ratio: u64) -> Result<usize, Fail> {
    let bound = n.saturating_mul(max_ratio).saturating_add(1024).min(MAX_CHUNK_BYTES);
    if size > bound {
        return Err(Fail::Bad(format!(
            "chunk declares {size} bytes from {n} compressed (at most {bound} accepted)"
        )));
    }
    usize::try_from(size).map_err(|_| Fail::Bad("chunk size overflows".to_owned()))
}

/// Reads `decoder` (of the `codec`) into `out` to its end but never past one byte more than the
/// declared `size`, and checks that it gave exactly `size` bytes. An error of the decoder is
/// the chunk's (damaged bytes), even where it wraps one of the file: a file that cannot be read
/// shows up again, as such, at the next record.
fn read_declared(
    decoder: impl Read,
    codec: &str,
    capacity: usize,
    size: u64,
    out: &mut Vec<u8>,
) -> Result<(), Fail> {
    out.clear();
    if out.capacity() < capacity {
        // Exactly the chunk's size (`reserve` would double), and the old buffer freed first:
        // the walk never holds more than its largest chunk.
        *out = Vec::new();
        out.reserve_exact(capacity);
    }
    decoder.take(size.saturating_add(1)).read_to_end(out).map_err(|e| Fail::Bad(format!("{codec}: {e}")))?;
    if out.len() as u64 != size {
        return Err(Fail::Bad(format!("chunk decompresses to {} bytes, declares {size}", out.len())));
    }
    Ok(())
}

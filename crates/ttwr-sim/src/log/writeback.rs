//! A log file whose data start on their way to the disk while the run is still writing it.
//!
//! A finished log is flushed to the disk (`fsync`) before it takes the place of an earlier one
//! ([`crate::log::atomic::place`]), so that a crash never leaves a truncated file where a complete
//! one was. Left to the end, that flush wrote the whole log at once and the run waited for it
//! (measured on the 2-core machine: ~7 ms for 23 MB, over a quarter of the 25 ms run that made
//! them). [`WritebackFile`] asks the kernel to start writing every few MiB as they are written
//! (Linux `sync_file_range`, `SYNC_FILE_RANGE_WRITE`: start, do not wait), so the disk works
//! while the simulation does and the final flush finds little left. It is a hint only: the
//! flush before the file is placed is what makes the data durable, and where the hint is not
//! available or refused nothing changes but the timing.

use std::fs::File;
use std::io::{self, Seek, SeekFrom, Write};

/// Written bytes gathered into one request to start writing them back.
pub const STEP_BYTES: u64 = 4 << 20;

/// A [`File`] that starts the write-back of its data every [`STEP_BYTES`] written.
#[derive(Debug)]
pub struct WritebackFile {
    file: File,
    /// Where the next write goes.
    position: u64,
    /// The data before this offset were asked to be written back.
    requested: u64,
}

impl WritebackFile {
    /// Wraps `file`, positioned at its start.
    pub fn new(file: File) -> Self {
        Self { file, position: 0, requested: 0 }
    }

    /// The file.
    pub fn into_inner(self) -> File {
        self.file
    }

    fn start_writeback(&mut self) {
        if self.position >= self.requested + STEP_BYTES {
            request_writeback(&self.file, self.requested, self.position - self.requested);
            self.requested = self.position;
        }
    }
}

impl Write for WritebackFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let n = self.file.write(buf)?;
        self.position += n as u64;
        self.start_writeback();
        Ok(n)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.file.flush()
    }
}

impl Seek for WritebackFile {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        self.position = self.file.seek(pos)?;
        // Data rewritten behind the requests are asked for again when the next step is due.
        self.requested = self.requested.min(self.position);
        Ok(self.position)
    }
}

/// Asks the kernel to start writing `len` bytes of `file` from `offset` to the disk, without
/// waiting. A refusal (a file system without it, a pipe) changes nothing but the timing.
#[cfg(target_os = "linux")]
#[allow(unsafe_code)]
fn request_writeback(file: &File, offset: u64, len: u64) {
    use std::os::fd::AsRawFd;
    let (Ok(offset), Ok(len)) = (i64::try_from(offset), i64::try_from(len)) else { return };
    // SAFETY: sync_file_range reads and writes no memory of this process; on a descriptor this
    // `File` owns, the worst a bad range can give is an error, which is ignored (a hint).
    let _ = unsafe { libc::sync_file_range(file.as_raw_fd(), offset, len, libc::SYNC_FILE_RANGE_WRITE) };
}

#[cfg(not(target_os = "linux"))]
fn request_writeback(_file: &File, _offset: u64, _len: u64) {}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use std::io::Read;

    /// What goes through is the file's content, seeks included, and write-back is asked for
    /// once per STEP_BYTES written, over the data written since the last request.
    #[test]
    fn the_bytes_are_the_file_and_write_back_is_asked_per_step() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("log.bin");
        let mut w = WritebackFile::new(File::create(&path).unwrap());
        let block: Vec<u8> = (0..1_000_003u32).map(|i| (i % 251) as u8).collect();
        let mut want = Vec::new();
        for k in 0..9 {
            w.write_all(&block).unwrap();
            want.extend_from_slice(&block);
            assert!(w.requested <= w.position, "block {k}");
            assert!(w.position - w.requested < STEP_BYTES, "block {k}: a due request was not made");
        }
        assert_eq!(w.position, want.len() as u64);
        // 4 MiB were due after the fifth block; the next step (another 4 MiB) is not reached.
        assert_eq!(w.requested, 5 * 1_000_003, "one request, over the first five blocks");
        // A seek back and a rewrite: the rewritten part is asked for again.
        w.seek(SeekFrom::Start(10)).unwrap();
        assert_eq!(w.requested, 10);
        w.write_all(b"rewritten").unwrap();
        want[10..19].copy_from_slice(b"rewritten");
        w.flush().unwrap();
        drop(w.into_inner());
        let mut got = Vec::new();
        File::open(&path).unwrap().read_to_end(&mut got).unwrap();
        assert_eq!(got.len(), want.len());
        assert!(got == want, "the file holds what was written");
    }
}

//! The bytes of an MCAP file as [`crate::log::read`] walks them: read in order from any
//! [`Read`] + [`Seek`] (a file, or a byte slice in a [`std::io::Cursor`]), with every length
//! checked against what remains of the file, or of the record being read, before anything is
//! read or allocated. Nothing is kept but what the caller asks for, so a walk over a file of
//! any size holds one record (one chunk) at a time.

use std::io::{self, Read, Seek, SeekFrom};

/// Why a read stopped: the bytes do not hold what they claim (the file is malformed there), or
/// the file could not be read at all (an I/O error, not the file's fault).
#[derive(Debug)]
pub(crate) enum Fail {
    /// Malformed bytes: what was wrong.
    Bad(String),
    /// An I/O error of the underlying reader.
    Io(io::Error),
}

impl From<io::Error> for Fail {
    fn from(e: io::Error) -> Self {
        Fail::Io(e)
    }
}

/// An MCAP file being read from its start, its position and length known.
pub(crate) struct Source<R> {
    inner: R,
    /// Bytes of the file read or skipped so far.
    pos: u64,
    /// The file's length when the walk began: a file that grows while it is read (a run still
    /// writing it) is read as it was then.
    len: u64,
    /// The end of the record being read: reads past it are refused like reads past the file.
    limit: u64,
}

impl<R: Read + Seek> Source<R> {
    /// The file read by `inner`, from its start.
    pub(crate) fn new(mut inner: R) -> io::Result<Self> {
        let len = inner.seek(SeekFrom::End(0))?;
        inner.seek(SeekFrom::Start(0))?;
        Ok(Self { inner, pos: 0, len, limit: len })
    }

    /// Bytes of the file before this point.
    pub(crate) fn position(&self) -> u64 {
        self.pos
    }

    /// Bytes that remain before the end of the record being read (or of the file).
    pub(crate) fn remaining(&self) -> u64 {
        self.limit - self.pos
    }

    /// Bounds the reads to the next `n` bytes (a record's body); [`Source::end_record`] lifts
    /// the bound and moves past them.
    ///
    /// # Errors
    /// `what` claims more bytes than remain.
    pub(crate) fn begin_record(&mut self, n: u64, what: &str) -> Result<(), Fail> {
        self.check(n, what)?;
        self.limit = self.pos + n;
        Ok(())
    }

    /// Moves past what remains of the record being read, however much of it was read.
    pub(crate) fn end_record(&mut self) -> io::Result<()> {
        if self.pos != self.limit {
            self.inner.seek(SeekFrom::Start(self.limit))?;
            self.pos = self.limit;
        }
        self.limit = self.len;
        Ok(())
    }

    fn check(&self, n: u64, what: &str) -> Result<(), Fail> {
        let rem = self.remaining();
        if n > rem {
            return Err(Fail::Bad(format!("{what} claims {n} bytes, {rem} remain")));
        }
        Ok(())
    }

    /// Reads the next `n` bytes into `buf` (replacing its content): `buf` grows to the largest
    /// `n` it is asked for and is reused.
    ///
    /// # Errors
    /// `what` claims more bytes than remain; I/O errors.
    pub(crate) fn read_into(&mut self, n: u64, what: &str, buf: &mut Vec<u8>) -> Result<(), Fail> {
        self.check(n, what)?;
        buf.clear();
        // `check` bounded n by the file, whose bytes this machine addresses (it was opened).
        let len = usize::try_from(n).map_err(|_| Fail::Bad(format!("{what} of {n} bytes overflows")))?;
        buf.resize(len, 0);
        self.inner.read_exact(buf)?;
        self.pos += n;
        Ok(())
    }

    fn array<const N: usize>(&mut self, what: &str) -> Result<[u8; N], Fail> {
        self.check(N as u64, what)?;
        let mut a = [0; N];
        self.inner.read_exact(&mut a)?;
        self.pos += N as u64;
        Ok(a)
    }

    /// The next byte.
    pub(crate) fn u8(&mut self, what: &str) -> Result<u8, Fail> {
        Ok(self.array::<1>(what)?[0])
    }

    /// The next little-endian u32.
    pub(crate) fn u32(&mut self, what: &str) -> Result<u32, Fail> {
        Ok(u32::from_le_bytes(self.array(what)?))
    }

    /// The next little-endian u64.
    pub(crate) fn u64(&mut self, what: &str) -> Result<u64, Fail> {
        Ok(u64::from_le_bytes(self.array(what)?))
    }

    /// The next `n` bytes as a reader, for a decoder that streams them; the position moves past
    /// them when the record ends ([`Source::end_record`]), however many the decoder took.
    ///
    /// # Errors
    /// `what` claims more bytes than remain.
    pub(crate) fn stream(&mut self, n: u64, what: &str) -> Result<impl Read + '_, Fail> {
        self.check(n, what)?;
        Ok(Counted { inner: (&mut self.inner).take(n), pos: &mut self.pos })
    }
}

/// A reader that keeps the source's position up to date as a decoder reads through it.
struct Counted<'a, T> {
    inner: T,
    pos: &'a mut u64,
}

impl<T: Read> Read for Counted<'_, T> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let n = self.inner.read(buf)?;
        *self.pos += n as u64;
        Ok(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    #[test]
    fn lengths_past_the_record_or_the_file_are_refused_before_reading() {
        let mut s = Source::new(Cursor::new(vec![1u8, 0, 0, 0, 9, 9, 9])).unwrap();
        assert_eq!(s.u32("n").unwrap(), 1);
        let mut buf = Vec::new();
        let e = s.read_into(4, "body", &mut buf).unwrap_err();
        assert!(matches!(e, Fail::Bad(m) if m == "body claims 4 bytes, 3 remain"));
        s.begin_record(2, "record").unwrap();
        assert!(s.u32("field").is_err());
        s.end_record().unwrap();
        assert_eq!((s.position(), s.remaining()), (6, 1));
        assert_eq!(s.u8("last").unwrap(), 9);
        assert!(s.u8("past the end").is_err());
    }

    #[test]
    fn a_stream_advances_the_position_and_ends_with_its_bytes() {
        let mut s = Source::new(Cursor::new((0u8..10).collect::<Vec<_>>())).unwrap();
        s.begin_record(6, "record").unwrap();
        let mut got = Vec::new();
        s.stream(4, "payload").unwrap().read_to_end(&mut got).unwrap();
        assert_eq!(got, [0, 1, 2, 3]);
        assert_eq!(s.remaining(), 2);
        s.end_record().unwrap();
        assert_eq!(s.position(), 6);
        assert_eq!(s.u8("next").unwrap(), 6);
    }
}

//! A bounds-checked little-endian reader over one record's bytes: the fields of the records
//! that [`crate::log::scan`] parses, each read refused past the record's end.

use std::collections::BTreeMap;

/// A malformed record: what was wrong.
pub(super) type Bad = String;

/// A bounds-checked little-endian reader over a byte slice.
pub(super) struct Cursor<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Cursor<'a> {
    pub(super) fn new(buf: &'a [u8]) -> Self {
        Self { buf, pos: 0 }
    }

    pub(super) fn remaining(&self) -> usize {
        self.buf.len() - self.pos
    }

    pub(super) fn take(&mut self, n: u64, what: &str) -> Result<&'a [u8], Bad> {
        let rem = self.remaining();
        let n = usize::try_from(n)
            .ok()
            .filter(|&n| n <= rem)
            .ok_or_else(|| format!("{what} claims {n} bytes, {rem} remain"))?;
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    pub(super) fn array<const N: usize>(&mut self, what: &str) -> Result<[u8; N], Bad> {
        let s = self.take(N as u64, what)?;
        let mut a = [0; N];
        a.copy_from_slice(s);
        Ok(a)
    }

    pub(super) fn u8(&mut self, what: &str) -> Result<u8, Bad> {
        Ok(self.array::<1>(what)?[0])
    }

    pub(super) fn u16(&mut self, what: &str) -> Result<u16, Bad> {
        Ok(u16::from_le_bytes(self.array(what)?))
    }

    pub(super) fn u32(&mut self, what: &str) -> Result<u32, Bad> {
        Ok(u32::from_le_bytes(self.array(what)?))
    }

    pub(super) fn u64(&mut self, what: &str) -> Result<u64, Bad> {
        Ok(u64::from_le_bytes(self.array(what)?))
    }

    pub(super) fn bytes32(&mut self, what: &str) -> Result<&'a [u8], Bad> {
        let n = self.u32(what)?;
        self.take(u64::from(n), what)
    }

    pub(super) fn string(&mut self, what: &str) -> Result<String, Bad> {
        let b = self.bytes32(what)?;
        std::str::from_utf8(b).map(str::to_owned).map_err(|_| format!("{what} is not UTF-8"))
    }

    pub(super) fn map(&mut self, what: &str) -> Result<BTreeMap<String, String>, Bad> {
        let mut inner = Cursor::new(self.bytes32(what)?);
        let mut m = BTreeMap::new();
        while inner.remaining() > 0 {
            let k = inner.string(what)?;
            let v = inner.string(what)?;
            m.insert(k, v);
        }
        Ok(m)
    }

    pub(super) fn rest(&mut self) -> &'a [u8] {
        let s = &self.buf[self.pos..];
        self.pos = self.buf.len();
        s
    }
}

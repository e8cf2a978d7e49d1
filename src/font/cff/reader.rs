//! A big-endian reader over a byte slice whose errors say what was being read.

use super::error::{CffReadError, Result};

pub(crate) struct Reader<'a> {
    data: &'a [u8],
    pub(crate) pos: usize,
    what: &'static str,
}

impl<'a> Reader<'a> {
    pub(crate) fn new(data: &'a [u8], pos: usize, what: &'static str) -> Self {
        Reader { data, pos, what }
    }
    pub(crate) fn bytes(&mut self, n: usize) -> Result<&'a [u8]> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.data.len()).ok_or(CffReadError::Truncated {
            what: self.what,
            need: n,
            pos: self.pos,
            len: self.data.len(),
        })?;
        let s = &self.data[self.pos..end];
        self.pos = end;
        Ok(s)
    }
    pub(crate) fn u8(&mut self) -> Result<u8> {
        Ok(self.bytes(1)?[0])
    }
    pub(crate) fn u16(&mut self) -> Result<u16> {
        let b = self.bytes(2)?;
        Ok(u16::from_be_bytes([b[0], b[1]]))
    }
    /// An offset of `size` (1..=4) bytes.
    pub(crate) fn offset(&mut self, size: u8) -> Result<u32> {
        let b = self.bytes(size as usize)?;
        Ok(b.iter().fold(0u32, |acc, &x| (acc << 8) | x as u32))
    }
}

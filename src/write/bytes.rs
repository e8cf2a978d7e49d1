//! Big-endian field access for the tables patched in place.

pub(crate) fn be16(d: &[u8], off: usize) -> Option<u16> {
    d.get(off..off + 2).map(|b| u16::from_be_bytes([b[0], b[1]]))
}

/// Writes `v` at `off`; a field past the end of the table is left out (short tables stay short).
pub(crate) fn put16(d: &mut [u8], off: usize, v: u16) {
    if let Some(b) = d.get_mut(off..off + 2) {
        b.copy_from_slice(&v.to_be_bytes());
    }
}

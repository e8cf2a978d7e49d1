//! Encoding (name-keyed fonts only): kept as bytes, so only its length is read.

use super::reader::Reader;
use super::error::{CffReadError, Result};

/// Byte length of the custom Encoding at `offset` (format 0 or 1, with or without supplements).
pub(crate) fn encoding_len(data: &[u8], offset: usize) -> Result<usize> {
    let mut r = Reader::new(data, offset, "CFF Encoding");
    let format = r.u8()?;
    match format & 0x7f {
        0 => {
            let n = r.u8()? as usize;
            r.bytes(n)?;
        }
        1 => {
            let n = r.u8()? as usize;
            r.bytes(2 * n)?;
        }
        f => return Err(CffReadError::EncodingFormat(f)),
    }
    if format & 0x80 != 0 {
        let n = r.u8()? as usize;
        r.bytes(3 * n)?;
    }
    Ok(r.pos - offset)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lengths() {
        assert_eq!(encoding_len(&[9, 0, 2, 1, 2], 1).unwrap(), 4);
        assert_eq!(encoding_len(&[1, 2, 1, 3, 5, 0], 0).unwrap(), 6);
        assert_eq!(encoding_len(&[0x80, 0, 1, 1, 0, 9], 0).unwrap(), 6);
        assert_eq!(encoding_len(&[2], 0).unwrap_err(), CffReadError::EncodingFormat(2));
        assert!(encoding_len(&[1, 2, 1], 0).is_err());
    }
}

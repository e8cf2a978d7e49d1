//! charset: the SID (name-keyed) or CID (CID-keyed) of every glyph.

use super::reader::Reader;
use super::error::{CffReadError, Result};

pub(crate) enum Charset {
    /// 0 ISOAdobe, 1 Expert, 2 ExpertSubset (name-keyed only).
    Predefined(usize),
    /// SID (name-keyed) or CID (CID-keyed) of every glyph; glyph 0 is 0.
    Ids(Vec<u16>),
}

/// Reads a charset in format 0, 1 or 2 at `offset`: the ids of all `num_glyphs` glyphs.
pub(crate) fn read_charset(data: &[u8], offset: usize, num_glyphs: usize) -> Result<Vec<u16>> {
    let mut r = Reader::new(data, offset, "CFF charset");
    let mut ids = Vec::with_capacity(num_glyphs);
    ids.push(0u16);
    let format = r.u8()?;
    match format {
        0 => {
            while ids.len() < num_glyphs {
                ids.push(r.u16()?);
            }
        }
        1 | 2 => {
            while ids.len() < num_glyphs {
                let first = r.u16()? as u32;
                let n_left = if format == 1 { r.u8()? as u32 } else { r.u16()? as u32 };
                for k in 0..=n_left {
                    if ids.len() == num_glyphs {
                        break;
                    }
                    let id = first + k;
                    if id > 0xffff {
                        return Err(CffReadError::CharsetRange);
                    }
                    ids.push(id as u16);
                }
            }
        }
        _ => return Err(CffReadError::CharsetFormat(format)),
    }
    Ok(ids)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats() {
        assert_eq!(read_charset(&[0, 0, 7, 0, 9], 0, 3).unwrap(), [0, 7, 9]);
        assert_eq!(read_charset(&[1, 0, 5, 2], 0, 4).unwrap(), [0, 5, 6, 7]);
        assert_eq!(read_charset(&[2, 0, 5, 0, 1, 0, 1, 0, 0], 0, 4).unwrap(), [0, 5, 6, 1]);
        assert_eq!(read_charset(&[1, 0xff, 0xff, 1], 0, 3).unwrap_err(), CffReadError::CharsetRange);
        assert_eq!(read_charset(&[3], 0, 2).unwrap_err().to_string(), "CFF charset: unknown format 3");
    }
}

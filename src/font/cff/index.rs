//! INDEX: a count, an offset size, count + 1 offsets and the item data.

use super::reader::Reader;
use super::error::{CffReadError, Result};

/// A parsed INDEX: its raw bytes (to copy it whole) and its items.
#[derive(Debug)]
pub(crate) struct Index<'a> {
    pub(crate) raw: &'a [u8],
    pub(crate) items: Vec<&'a [u8]>,
}

/// Reads the INDEX at `start` of `data` (the whole table); `what` names it in errors.
pub(crate) fn read_index<'a>(data: &'a [u8], start: usize, what: &'static str) -> Result<Index<'a>> {
    let mut r = Reader::new(data, start, what);
    let count = r.u16()? as usize;
    if count == 0 {
        return Ok(Index { raw: &data[start..start + 2], items: Vec::new() });
    }
    let off_size = r.u8()?;
    if !(1..=4).contains(&off_size) {
        return Err(CffReadError::IndexOffSize { what, off_size, start });
    }
    let mut offsets = Vec::with_capacity(count + 1);
    for _ in 0..=count {
        offsets.push(r.offset(off_size)? as usize);
    }
    if offsets[0] != 1 {
        return Err(CffReadError::IndexFirstOffset { what, start, first: offsets[0] });
    }
    let base = r.pos - 1; // offsets are relative to the byte before the data
    let last = offsets[count];
    if base.checked_add(last).is_none_or(|e| e > data.len()) {
        return Err(CffReadError::IndexPastEnd { what, start, base, last, len: data.len() });
    }
    let mut items = Vec::with_capacity(count);
    for w in offsets.windows(2) {
        if w[1] < w[0] || w[1] > last {
            return Err(CffReadError::IndexDecreasing { what, start });
        }
        items.push(&data[base + w[0]..base + w[1]]);
    }
    Ok(Index { raw: &data[start..base + last], items })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn malformed_indexes() {
        assert!(read_index(&[0], 0, "t").is_err());
        assert!(read_index(&[0, 1, 5, 1, 2], 0, "t").is_err()); // offSize 5
        assert!(read_index(&[0, 1, 1, 0, 2, 0], 0, "t").is_err()); // first offset 0
        assert!(read_index(&[0, 1, 1, 1, 9, 0], 0, "t").is_err()); // past the end
        assert!(read_index(&[0, 2, 1, 1, 3, 2, 0, 0], 0, "t").is_err()); // decreasing
    }

    #[test]
    fn error_messages() {
        assert_eq!(read_index(&[0], 0, "t").unwrap_err().to_string(), "t: truncated (need 2 bytes at offset 0, table has 1)");
        assert_eq!(read_index(&[0, 1, 5, 1, 2], 0, "t").unwrap_err().to_string(), "t: invalid INDEX offSize 5 at offset 0");
        assert_eq!(
            read_index(&[0, 1, 1, 1, 9, 0], 0, "t").unwrap_err().to_string(),
            "t: INDEX at offset 0 extends past the end of the table (4 + 9 > 6)"
        );
    }
}

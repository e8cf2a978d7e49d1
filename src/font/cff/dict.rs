//! DICT data: operands and operators, decoded only as far as the tool needs (each entry keeps its
//! raw operand bytes for copying), and the Private DICT with its local subroutines.

use super::error::{CffReadError, Result};
use super::index::read_index;
use super::ops::{OP_DEFAULT_WIDTH, OP_NOMINAL_WIDTH, OP_SUBRS, Op};

/// A DICT operand, decoded only as far as needed (its bytes are kept for copying).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Num {
    Int(i32),
    Real(f64),
}

impl Num {
    fn as_f64(self) -> f64 {
        match self {
            Num::Int(i) => i as f64,
            Num::Real(r) => r,
        }
    }
}

/// One DICT entry: operator (escaped operators are `1200 + b1`), operands and their raw bytes.
#[derive(Clone, Debug)]
pub(crate) struct Entry<'a> {
    pub(crate) op: u16,
    pub(crate) operands: Vec<Num>,
    pub(crate) raw: &'a [u8],
}

pub(crate) fn parse_dict<'a>(data: &'a [u8], what: &'static str) -> Result<Vec<Entry<'a>>> {
    let mut entries = Vec::new();
    let mut operands = Vec::new();
    let mut start = 0;
    let mut i = 0;
    let trunc = CffReadError::DictTruncated { what };
    while i < data.len() {
        let b0 = data[i];
        match b0 {
            0..=21 => {
                let raw = &data[start..i];
                let op = if b0 == 12 {
                    i += 1;
                    1200 + *data.get(i).ok_or(trunc)? as u16
                } else {
                    b0 as u16
                };
                i += 1;
                entries.push(Entry { op, operands: std::mem::take(&mut operands), raw });
                start = i;
            }
            28 => {
                let b = data.get(i + 1..i + 3).ok_or(trunc)?;
                operands.push(Num::Int(i16::from_be_bytes([b[0], b[1]]) as i32));
                i += 3;
            }
            29 => {
                let b = data.get(i + 1..i + 5).ok_or(trunc)?;
                operands.push(Num::Int(i32::from_be_bytes([b[0], b[1], b[2], b[3]])));
                i += 5;
            }
            30 => {
                let (value, len) = parse_real(&data[i + 1..]).ok_or(trunc)?;
                operands.push(Num::Real(value));
                i += 1 + len;
            }
            32..=246 => {
                operands.push(Num::Int(b0 as i32 - 139));
                i += 1;
            }
            247..=250 => {
                let b1 = *data.get(i + 1).ok_or(trunc)? as i32;
                operands.push(Num::Int((b0 as i32 - 247) * 256 + b1 + 108));
                i += 2;
            }
            251..=254 => {
                let b1 = *data.get(i + 1).ok_or(trunc)? as i32;
                operands.push(Num::Int(-(b0 as i32 - 251) * 256 - b1 - 108));
                i += 2;
            }
            _ => return Err(CffReadError::DictByte { what, byte: b0, pos: i }),
        }
        if operands.len() > 48 {
            return Err(CffReadError::DictTooManyOperands { what });
        }
    }
    if !operands.is_empty() {
        return Err(CffReadError::DictTrailingOperands { what });
    }
    Ok(entries)
}

/// Parses the nibbles of a real DICT operand (after the 30 byte): (value, bytes used).
fn parse_real(data: &[u8]) -> Option<(f64, usize)> {
    let mut s = String::new();
    for (n, &b) in data.iter().enumerate() {
        for nib in [b >> 4, b & 0xf] {
            match nib {
                0..=9 => s.push((b'0' + nib) as char),
                0xa => s.push('.'),
                0xb => s.push('E'),
                0xc => s.push_str("E-"),
                0xe => s.push('-'),
                0xf => return Some((s.parse().unwrap_or(0.0), n + 1)),
                _ => {} // 0xd is reserved
            }
        }
    }
    None
}

pub(crate) fn find<'e, 'a>(entries: &'e [Entry<'a>], op: u16) -> Option<&'e Entry<'a>> {
    entries.iter().find(|e| e.op == op)
}

/// The single integer operand of `op`, if present.
pub(crate) fn int_operand(entries: &[Entry], op: u16, what: &'static str) -> Result<Option<i64>> {
    match find(entries, op) {
        None => Ok(None),
        Some(e) => match e.operands.as_slice() {
            [Num::Int(v)] => Ok(Some(*v as i64)),
            [Num::Real(v)] if v.fract() == 0.0 => Ok(Some(*v as i64)),
            _ => Err(CffReadError::NotOneInteger { what, op: Op(op) }),
        },
    }
}

/// A table offset operand: must lie inside the table.
pub(crate) fn offset_operand(entries: &[Entry], op: u16, len: usize, what: &'static str) -> Result<Option<usize>> {
    match int_operand(entries, op, what)? {
        None => Ok(None),
        Some(v) if v >= 0 && (v as usize) < len => Ok(Some(v as usize)),
        Some(v) => Err(CffReadError::OffsetOutside { what, op: Op(op), value: v, len }),
    }
}

/// A Private DICT and its local subroutines.
pub(crate) struct Private<'a> {
    /// (offset, size) in the source table: identifies shared Private DICTs.
    pub(crate) key: (usize, usize),
    pub(crate) entries: Vec<Entry<'a>>,
    pub(crate) subrs: Option<&'a [u8]>,
    pub(crate) default_width: f64,
    pub(crate) nominal_width: f64,
}

/// The Private DICT that `entry` (a `Private` operator: size and offset) points to.
pub(crate) fn read_private<'a>(data: &'a [u8], entry: &Entry, what: &'static str) -> Result<Private<'a>> {
    let (size, offset) = match entry.operands.as_slice() {
        [Num::Int(s), Num::Int(o)] if *s >= 0 && *o >= 0 => (*s as usize, *o as usize),
        _ => return Err(CffReadError::PrivateOperands { what }),
    };
    let bytes = offset
        .checked_add(size)
        .and_then(|end| data.get(offset..end))
        .ok_or(CffReadError::PrivateOutside { what, size, offset })?;
    let entries = parse_dict(bytes, what)?;
    let subrs = match int_operand(&entries, OP_SUBRS, what)? {
        None => None,
        Some(rel) => {
            let start = (offset as i64).checked_add(rel).filter(|&s| s >= 0 && (s as usize) < data.len());
            let start = start.ok_or(CffReadError::SubrsOutside { what, offset: rel })?;
            Some(read_index(data, start as usize, what)?.raw)
        }
    };
    let width = |op, default: f64| -> Result<f64> {
        match find(&entries, op).map(|e| e.operands.as_slice()) {
            None => Ok(default),
            Some([n]) => Ok(n.as_f64()),
            Some(_) => Err(CffReadError::WidthOperand {
                what,
                name: if op == OP_DEFAULT_WIDTH { "defaultWidthX" } else { "nominalWidthX" },
            }),
        }
    };
    let default_width = width(OP_DEFAULT_WIDTH, 0.0)?;
    let nominal_width = width(OP_NOMINAL_WIDTH, 0.0)?;
    Ok(Private { key: (offset, size), entries, subrs, default_width, nominal_width })
}

#[cfg(test)]
mod tests {
    use crate::font::cff::ops::*;
    use super::*;

    #[test]
    fn dicts() {
        // 1000 (2-byte), -1000 (2-byte), 100000 (int32), -2.25 (real), 12 30 escape.
        let d = [0xfa, 0x7c, 0xfe, 0x7c, 29, 0, 1, 0x86, 0xa0, 30, 0xe2, 0xa2, 0x5f, 12, 30, 139, 17];
        let e = parse_dict(&d, "t").unwrap();
        assert_eq!(e.len(), 2);
        assert_eq!(e[0].op, OP_ROS);
        assert_eq!(e[0].operands, vec![Num::Int(1000), Num::Int(-1000), Num::Int(100000), Num::Real(-2.25)]);
        assert_eq!(e[0].raw, &d[..13]);
        assert_eq!(e[1].op, OP_CHARSTRINGS);
        assert_eq!(e[1].operands, vec![Num::Int(0)]);
        assert!(parse_dict(&[139], "t").is_err()); // operand without operator
        assert!(parse_dict(&[255, 17], "t").is_err());
        assert!(parse_dict(&[28, 1], "t").is_err());
        assert!(parse_dict(&[30, 0x12], "t").is_err());
        assert!(parse_dict(&[12], "t").is_err());
        assert!(parse_dict(&[139; 49], "t").is_err());
    }

    #[test]
    fn operand_messages() {
        assert_eq!(parse_dict(&[255, 17], "t").unwrap_err().to_string(), "t: invalid DICT byte 255 at position 0");
        let e = parse_dict(&[139, 139, 17, 139, 12, 30], "t").unwrap();
        assert_eq!(int_operand(&e, OP_CHARSTRINGS, "t").unwrap_err().to_string(), "t: operator CharStrings needs one integer operand");
        assert_eq!(int_operand(&e, OP_ROS, "t").unwrap(), Some(0));
        assert_eq!(offset_operand(&e, OP_ROS, 0, "t").unwrap_err().to_string(), "t: 12 30 offset 0 outside the table (length 0)");
    }
}

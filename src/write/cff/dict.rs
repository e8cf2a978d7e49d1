//! Writing DICT entries: operators, the fixed 5-byte integer form used for every offset (so that
//! a DICT's length does not depend on the layout), and Private DICTs.

use crate::font::cff::{OP_SUBRS, Private};

/// Bytes of operator `op` (escaped operators are `1200 + b1`: two bytes).
pub(super) fn op_len(op: u16) -> usize {
    if op >= 1200 { 2 } else { 1 }
}

pub(super) fn push_op(out: &mut Vec<u8>, op: u16) {
    if op >= 1200 {
        out.extend_from_slice(&[12, (op - 1200) as u8]);
    } else {
        out.push(op as u8);
    }
}

/// A DICT integer in the fixed 5-byte form.
pub(super) fn push_int5(out: &mut Vec<u8>, v: usize) {
    out.push(29);
    out.extend_from_slice(&(v as i32).to_be_bytes());
}

/// A Private DICT whose Subrs (if any) follow it directly: its bytes do not depend on where it
/// is placed, since the Subrs offset is relative to the Private DICT's own start.
pub(super) fn encode_private(p: &Private) -> Vec<u8> {
    let mut len = 0;
    for e in &p.entries {
        len += if e.op == OP_SUBRS { 6 } else { e.raw.len() + op_len(e.op) };
    }
    let mut out = Vec::with_capacity(len);
    for e in &p.entries {
        if e.op == OP_SUBRS {
            // Subrs follow the Private DICT directly.
            push_int5(&mut out, len);
        } else {
            out.extend_from_slice(e.raw);
        }
        push_op(&mut out, e.op);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::font::cff::parse_dict;

    #[test]
    fn operators_and_fixed_integers() {
        let mut out = Vec::new();
        push_int5(&mut out, 0x0102_0304);
        push_op(&mut out, 17);
        push_int5(&mut out, 7);
        push_op(&mut out, 1236);
        assert_eq!(out, [29, 1, 2, 3, 4, 17, 29, 0, 0, 0, 7, 12, 36]);
        assert_eq!((op_len(17), op_len(1236)), (1, 2));
        let e = parse_dict(&out, "t").unwrap();
        assert_eq!((e[0].op, e[1].op), (17, 1236));
    }
}

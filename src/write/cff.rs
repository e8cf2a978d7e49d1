//! Writing `CFF ` (version 1) tables: the source table with new glyphs appended.
//!
//! write-fonts cannot write CFF, so this module parses the table itself and lays it out again:
//! Header, Name INDEX, Top DICT INDEX, String INDEX, Global Subr INDEX, then Encoding (custom
//! only), charset, FDSelect, CharStrings, FDArray, and every Private DICT followed by its local
//! Subrs. Existing charstrings, subroutines and DICT operands are copied as bytes; only offsets
//! are re-encoded, always in the 5-byte integer form so that the layout is computed in one pass.
//! New glyphs become plain Type 2 charstrings (rmoveto/rlineto/rrcurveto/endchar, no hints, no
//! subroutines).
//!
//! Both name-keyed and CID-keyed fonts are handled. Everything is `bytes → bytes`; malformed
//! input gives `Err(message)`, never a panic. CFF2 is not handled (the caller refuses it).

use std::collections::{BTreeMap, HashMap, HashSet};

use kurbo::{BezPath, PathEl, Point};
use read_fonts::ps::Sid;

/// A glyph to append to a CFF font.
#[derive(Clone, Copy, Debug)]
pub struct NewCffGlyph<'a> {
    /// Glyph name; used by name-keyed fonts (charset SID, added to the String INDEX if needed),
    /// ignored by CID-keyed fonts.
    pub name: &'a str,
    /// Outline in font units (y up). Quadratic segments are converted exactly to cubics.
    pub outline: &'a BezPath,
    /// Advance width, encoded relative to the Private DICT's nominalWidthX (omitted when it
    /// equals defaultWidthX).
    pub advance: u16,
    /// CID-keyed fonts: FD index of the new glyph; `None` uses the FD of glyph 0. Ignored by
    /// name-keyed fonts.
    pub fd: Option<u16>,
}

/// Returns a new CFF table: `cff` with `new` appended, in order, as glyphs `num_glyphs..`.
///
/// CID-keyed fonts: the new glyphs get CIDs `max CID + 1, + 2, …` (or, if that passes 65535, the
/// lowest unused CIDs), FDSelect is extended and CIDCount raised to cover them. Name-keyed fonts:
/// the charset gets the glyphs' names (new strings appended to the String INDEX); the Encoding
/// is kept as is.
pub fn extend_cff(cff: &[u8], new: &[NewCffGlyph]) -> Result<Vec<u8>, String> {
    let font = Cff::parse(cff)?;
    font.write(new)
}

/// Like `extend_cff`, but keeps only the first `keep` glyphs of `cff` (at least .notdef): the
/// companion font of `--split-output` is glyph 0 plus the new glyphs. Subroutines, Private DICTs
/// and FDs are kept whole (unused ones are harmless).
pub fn extend_cff_keeping(cff: &[u8], keep: usize, new: &[NewCffGlyph]) -> Result<Vec<u8>, String> {
    let mut font = Cff::parse(cff)?;
    let keep = keep.max(1).min(font.charstrings.len());
    font.charstrings.truncate(keep);
    if let Charset::Ids(ids) = &mut font.charset {
        ids.truncate(keep);
    }
    if let Some(sel) = &mut font.fd_select {
        sel.truncate(keep);
    }
    font.write(new)
}

/// FD index of glyph `gid` for a CID-keyed font, `None` for a name-keyed font.
pub fn fd_of_glyph(cff: &[u8], gid: u16) -> Result<Option<u16>, String> {
    let font = Cff::parse(cff)?;
    if gid as usize >= font.charstrings.len() {
        return Err(format!("CFF: glyph {gid} out of range (the font has {} glyphs)", font.charstrings.len()));
    }
    Ok(font.fd_select.as_ref().map(|s| s[gid as usize] as u16))
}

/// FD index of every glyph for a CID-keyed font (one parse for many look-ups), `None` for a
/// name-keyed font.
pub fn fd_select(cff: &[u8]) -> Result<Option<Vec<u16>>, String> {
    let font = Cff::parse(cff)?;
    Ok(font.fd_select.map(|s| s.into_iter().map(u16::from).collect()))
}

/// Number of glyphs of a CFF table (the count of its CharStrings INDEX).
pub fn num_glyphs(cff: &[u8]) -> Result<u16, String> {
    Ok(Cff::parse(cff)?.charstrings.len() as u16)
}

/// Returns a new `VORG` table: `vorg` with a vertOriginY for each `(gid, y)` of `new_origins`.
/// Values equal to defaultVertOriginY need no record (an existing record for that glyph is
/// removed); records stay sorted by glyph id.
pub fn extend_vorg(vorg: &[u8], new_origins: &[(u16, i16)]) -> Result<Vec<u8>, String> {
    let mut r = Reader::new(vorg, 0, "VORG");
    let major = r.u16()?;
    let minor = r.u16()?;
    if major != 1 {
        return Err(format!("VORG: unsupported version {major}.{minor}"));
    }
    let default = r.u16()? as i16;
    let count = r.u16()? as usize;
    let mut records = BTreeMap::new();
    for _ in 0..count {
        let gid = r.u16()?;
        let y = r.u16()? as i16;
        records.insert(gid, y);
    }
    for &(gid, y) in new_origins {
        if y == default {
            records.remove(&gid);
        } else {
            records.insert(gid, y);
        }
    }
    let mut out = Vec::with_capacity(8 + 4 * records.len());
    for v in [1u16, 0, default as u16, records.len() as u16] {
        out.extend_from_slice(&v.to_be_bytes());
    }
    for (gid, y) in records {
        out.extend_from_slice(&gid.to_be_bytes());
        out.extend_from_slice(&y.to_be_bytes());
    }
    Ok(out)
}

// ---------------------------------------------------------------------------------------------
// Reading

/// Big-endian reader over a byte slice with messages that say what was being read.
struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
    what: &'static str,
}

impl<'a> Reader<'a> {
    fn new(data: &'a [u8], pos: usize, what: &'static str) -> Self {
        Reader { data, pos, what }
    }
    fn bytes(&mut self, n: usize) -> Result<&'a [u8], String> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.data.len()).ok_or_else(|| {
            format!("{}: truncated (need {n} bytes at offset {}, table has {})", self.what, self.pos, self.data.len())
        })?;
        let s = &self.data[self.pos..end];
        self.pos = end;
        Ok(s)
    }
    fn u8(&mut self) -> Result<u8, String> {
        Ok(self.bytes(1)?[0])
    }
    fn u16(&mut self) -> Result<u16, String> {
        let b = self.bytes(2)?;
        Ok(u16::from_be_bytes([b[0], b[1]]))
    }
    fn offset(&mut self, size: u8) -> Result<u32, String> {
        let b = self.bytes(size as usize)?;
        Ok(b.iter().fold(0u32, |acc, &x| (acc << 8) | x as u32))
    }
}

/// A parsed INDEX: its raw bytes (to copy it whole) and its items.
struct Index<'a> {
    raw: &'a [u8],
    items: Vec<&'a [u8]>,
}

fn read_index<'a>(data: &'a [u8], start: usize, what: &'static str) -> Result<Index<'a>, String> {
    let mut r = Reader::new(data, start, what);
    let count = r.u16()? as usize;
    if count == 0 {
        return Ok(Index { raw: &data[start..start + 2], items: Vec::new() });
    }
    let off_size = r.u8()?;
    if !(1..=4).contains(&off_size) {
        return Err(format!("{what}: invalid INDEX offSize {off_size} at offset {start}"));
    }
    let mut offsets = Vec::with_capacity(count + 1);
    for _ in 0..=count {
        offsets.push(r.offset(off_size)? as usize);
    }
    if offsets[0] != 1 {
        return Err(format!("{what}: INDEX at offset {start} has first offset {} (must be 1)", offsets[0]));
    }
    let base = r.pos - 1; // offsets are relative to the byte before the data
    let last = offsets[count];
    if base.checked_add(last).is_none_or(|e| e > data.len()) {
        return Err(format!(
            "{what}: INDEX at offset {start} extends past the end of the table ({} + {last} > {})",
            base,
            data.len()
        ));
    }
    let mut items = Vec::with_capacity(count);
    for w in offsets.windows(2) {
        if w[1] < w[0] || w[1] > last {
            return Err(format!("{what}: INDEX at offset {start} has decreasing offsets"));
        }
        items.push(&data[base + w[0]..base + w[1]]);
    }
    Ok(Index { raw: &data[start..base + last], items })
}

/// A DICT operand, decoded only as far as needed (its bytes are kept for copying).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Num {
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
struct Entry<'a> {
    op: u16,
    operands: Vec<Num>,
    raw: &'a [u8],
}

const OP_CHARSET: u16 = 15;
const OP_ENCODING: u16 = 16;
const OP_CHARSTRINGS: u16 = 17;
const OP_PRIVATE: u16 = 18;
const OP_SUBRS: u16 = 19;
const OP_DEFAULT_WIDTH: u16 = 20;
const OP_NOMINAL_WIDTH: u16 = 21;
const OP_CHARSTRING_TYPE: u16 = 1206;
const OP_ROS: u16 = 1230;
const OP_CID_COUNT: u16 = 1234;
const OP_FD_ARRAY: u16 = 1236;
const OP_FD_SELECT: u16 = 1237;

fn parse_dict<'a>(data: &'a [u8], what: &str) -> Result<Vec<Entry<'a>>, String> {
    let mut entries = Vec::new();
    let mut operands = Vec::new();
    let mut start = 0;
    let mut i = 0;
    let trunc = || format!("{what}: truncated DICT");
    while i < data.len() {
        let b0 = data[i];
        match b0 {
            0..=21 => {
                let raw = &data[start..i];
                let op = if b0 == 12 {
                    i += 1;
                    1200 + *data.get(i).ok_or_else(trunc)? as u16
                } else {
                    b0 as u16
                };
                i += 1;
                entries.push(Entry { op, operands: std::mem::take(&mut operands), raw });
                start = i;
            }
            28 => {
                let b = data.get(i + 1..i + 3).ok_or_else(trunc)?;
                operands.push(Num::Int(i16::from_be_bytes([b[0], b[1]]) as i32));
                i += 3;
            }
            29 => {
                let b = data.get(i + 1..i + 5).ok_or_else(trunc)?;
                operands.push(Num::Int(i32::from_be_bytes([b[0], b[1], b[2], b[3]])));
                i += 5;
            }
            30 => {
                let (value, len) = parse_real(&data[i + 1..]).ok_or_else(trunc)?;
                operands.push(Num::Real(value));
                i += 1 + len;
            }
            32..=246 => {
                operands.push(Num::Int(b0 as i32 - 139));
                i += 1;
            }
            247..=250 => {
                let b1 = *data.get(i + 1).ok_or_else(trunc)? as i32;
                operands.push(Num::Int((b0 as i32 - 247) * 256 + b1 + 108));
                i += 2;
            }
            251..=254 => {
                let b1 = *data.get(i + 1).ok_or_else(trunc)? as i32;
                operands.push(Num::Int(-(b0 as i32 - 251) * 256 - b1 - 108));
                i += 2;
            }
            _ => return Err(format!("{what}: invalid DICT byte {b0} at position {i}")),
        }
        if operands.len() > 48 {
            return Err(format!("{what}: more than 48 operands in a DICT entry"));
        }
    }
    if !operands.is_empty() {
        return Err(format!("{what}: DICT ends with operands but no operator"));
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

fn find<'e, 'a>(entries: &'e [Entry<'a>], op: u16) -> Option<&'e Entry<'a>> {
    entries.iter().find(|e| e.op == op)
}

/// The single integer operand of `op`, if present.
fn int_operand(entries: &[Entry], op: u16, what: &str) -> Result<Option<i64>, String> {
    match find(entries, op) {
        None => Ok(None),
        Some(e) => match e.operands.as_slice() {
            [Num::Int(v)] => Ok(Some(*v as i64)),
            [Num::Real(v)] if v.fract() == 0.0 => Ok(Some(*v as i64)),
            _ => Err(format!("{what}: operator {} needs one integer operand", op_name(op))),
        },
    }
}

/// A table offset operand: must lie inside the table.
fn offset_operand(entries: &[Entry], op: u16, len: usize, what: &str) -> Result<Option<usize>, String> {
    match int_operand(entries, op, what)? {
        None => Ok(None),
        Some(v) if v >= 0 && (v as usize) < len => Ok(Some(v as usize)),
        Some(v) => Err(format!("{what}: {} offset {v} outside the table (length {len})", op_name(op))),
    }
}

fn op_name(op: u16) -> String {
    match op {
        OP_CHARSET => "charset".into(),
        OP_ENCODING => "Encoding".into(),
        OP_CHARSTRINGS => "CharStrings".into(),
        OP_PRIVATE => "Private".into(),
        OP_SUBRS => "Subrs".into(),
        OP_FD_ARRAY => "FDArray".into(),
        OP_FD_SELECT => "FDSelect".into(),
        OP_CID_COUNT => "CIDCount".into(),
        op if op >= 1200 => format!("12 {}", op - 1200),
        op => op.to_string(),
    }
}

/// A Private DICT and its local subroutines.
struct Private<'a> {
    /// (offset, size) in the source table: identifies shared Private DICTs.
    key: (usize, usize),
    entries: Vec<Entry<'a>>,
    subrs: Option<&'a [u8]>,
    default_width: f64,
    nominal_width: f64,
}

fn read_private<'a>(data: &'a [u8], entry: &Entry, what: &'static str) -> Result<Private<'a>, String> {
    let (size, offset) = match entry.operands.as_slice() {
        [Num::Int(s), Num::Int(o)] if *s >= 0 && *o >= 0 => (*s as usize, *o as usize),
        _ => return Err(format!("{what}: Private needs two non-negative integer operands")),
    };
    let bytes = offset
        .checked_add(size)
        .and_then(|end| data.get(offset..end))
        .ok_or_else(|| format!("{what}: Private DICT ({size} bytes at {offset}) outside the table"))?;
    let entries = parse_dict(bytes, what)?;
    let subrs = match int_operand(&entries, OP_SUBRS, what)? {
        None => None,
        Some(rel) => {
            let start = (offset as i64).checked_add(rel).filter(|&s| s >= 0 && (s as usize) < data.len());
            let start = start.ok_or_else(|| format!("{what}: Subrs offset {rel} outside the table"))?;
            Some(read_index(data, start as usize, what)?.raw)
        }
    };
    let width = |op, default: f64| -> Result<f64, String> {
        match find(&entries, op).map(|e| e.operands.as_slice()) {
            None => Ok(default),
            Some([n]) => Ok(n.as_f64()),
            Some(_) => Err(format!(
                "{what}: {} needs one operand",
                if op == OP_DEFAULT_WIDTH { "defaultWidthX" } else { "nominalWidthX" }
            )),
        }
    };
    let default_width = width(OP_DEFAULT_WIDTH, 0.0)?;
    let nominal_width = width(OP_NOMINAL_WIDTH, 0.0)?;
    Ok(Private { key: (offset, size), entries, subrs, default_width, nominal_width })
}

enum Charset {
    /// 0 ISOAdobe, 1 Expert, 2 ExpertSubset (name-keyed only).
    Predefined(usize),
    /// SID (name-keyed) or CID (CID-keyed) of every glyph; glyph 0 is 0.
    Ids(Vec<u16>),
}

fn read_charset(data: &[u8], offset: usize, num_glyphs: usize) -> Result<Vec<u16>, String> {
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
                        return Err("CFF charset: range passes 65535".into());
                    }
                    ids.push(id as u16);
                }
            }
        }
        _ => return Err(format!("CFF charset: unknown format {format}")),
    }
    Ok(ids)
}

fn read_fd_select(data: &[u8], offset: usize, num_glyphs: usize, num_fds: usize) -> Result<Vec<u8>, String> {
    let mut r = Reader::new(data, offset, "CFF FDSelect");
    let format = r.u8()?;
    let fds = match format {
        0 => r.bytes(num_glyphs)?.to_vec(),
        3 => {
            let n_ranges = r.u16()? as usize;
            if n_ranges == 0 {
                return Err("CFF FDSelect: format 3 with no ranges".into());
            }
            let mut ranges = Vec::with_capacity(n_ranges);
            for _ in 0..n_ranges {
                ranges.push((r.u16()? as usize, r.u8()?));
            }
            let sentinel = r.u16()? as usize;
            if ranges[0].0 != 0 || sentinel != num_glyphs {
                return Err(format!(
                    "CFF FDSelect: ranges cover {}..{sentinel}, the font has {num_glyphs} glyphs",
                    ranges[0].0
                ));
            }
            let mut fds = Vec::with_capacity(num_glyphs);
            for (k, &(first, fd)) in ranges.iter().enumerate() {
                let end = ranges.get(k + 1).map_or(sentinel, |r| r.0);
                if end < first {
                    return Err("CFF FDSelect: ranges not in increasing order".into());
                }
                fds.extend(std::iter::repeat_n(fd, end - first));
            }
            fds
        }
        _ => return Err(format!("CFF FDSelect: unsupported format {format}")),
    };
    if let Some(&fd) = fds.iter().find(|&&fd| fd as usize >= num_fds) {
        return Err(format!("CFF FDSelect: FD {fd} out of range (FDArray has {num_fds})"));
    }
    Ok(fds)
}

/// Byte length of a custom Encoding.
fn encoding_len(data: &[u8], offset: usize) -> Result<usize, String> {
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
        f => return Err(format!("CFF Encoding: unknown format {f}")),
    }
    if format & 0x80 != 0 {
        let n = r.u8()? as usize;
        r.bytes(3 * n)?;
    }
    Ok(r.pos - offset)
}

struct FontDict<'a> {
    entries: Vec<Entry<'a>>,
    /// Index into `Cff::privates`.
    private: Option<usize>,
}

/// A parsed CFF table.
struct Cff<'a> {
    header: &'a [u8],
    name_index: &'a [u8],
    top: Vec<Entry<'a>>,
    strings: Index<'a>,
    global_subrs: &'a [u8],
    encoding: Option<&'a [u8]>,
    charset: Charset,
    charstrings: Vec<&'a [u8]>,
    /// CID-keyed: FD of every glyph.
    fd_select: Option<Vec<u8>>,
    fds: Vec<FontDict<'a>>,
    /// Name-keyed: index of the Top DICT's Private in `privates`.
    top_private: Option<usize>,
    /// Distinct Private DICTs, in order of first use.
    privates: Vec<Private<'a>>,
}

impl<'a> Cff<'a> {
    fn parse(data: &'a [u8]) -> Result<Cff<'a>, String> {
        let mut r = Reader::new(data, 0, "CFF header");
        let major = r.u8()?;
        let _minor = r.u8()?;
        let hdr_size = r.u8()? as usize;
        if major != 1 {
            return Err(format!("CFF: unsupported major version {major}"));
        }
        if hdr_size < 4 || hdr_size > data.len() {
            return Err(format!("CFF: bad header size {hdr_size}"));
        }
        let names = read_index(data, hdr_size, "CFF Name INDEX")?;
        let pos = hdr_size + names.raw.len();
        let tops = read_index(data, pos, "CFF Top DICT INDEX")?;
        if tops.items.len() != 1 || names.items.len() != 1 {
            return Err(format!(
                "CFF: {} fonts in the font set (an OpenType CFF table must hold exactly one)",
                tops.items.len()
            ));
        }
        let pos = pos + tops.raw.len();
        let strings = read_index(data, pos, "CFF String INDEX")?;
        let pos = pos + strings.raw.len();
        let global_subrs = read_index(data, pos, "CFF Global Subr INDEX")?.raw;

        let what = "CFF Top DICT";
        let top = parse_dict(tops.items[0], what)?;
        if let Some(t) = int_operand(&top, OP_CHARSTRING_TYPE, what)?
            && t != 2
        {
            return Err(format!("CFF: charstring type {t} is not supported"));
        }
        let cs_off =
            offset_operand(&top, OP_CHARSTRINGS, data.len(), what)?.ok_or("CFF: the Top DICT has no CharStrings")?;
        let charstrings = read_index(data, cs_off, "CFF CharStrings INDEX")?.items;
        let n = charstrings.len();
        if n == 0 {
            return Err("CFF: no glyphs (CharStrings INDEX is empty)".into());
        }
        let cid_keyed = find(&top, OP_ROS).is_some();

        let charset = match int_operand(&top, OP_CHARSET, what)?.unwrap_or(0) {
            v @ 0..=2 if !cid_keyed => Charset::Predefined(v as usize),
            _ => {
                let off = offset_operand(&top, OP_CHARSET, data.len(), what)?
                    .ok_or("CFF: CID-keyed font without a charset")?;
                Charset::Ids(read_charset(data, off, n)?)
            }
        };
        let encoding = match int_operand(&top, OP_ENCODING, what)?.unwrap_or(0) {
            0 | 1 => None,
            _ if cid_keyed => None, // meaningless in CID fonts; dropped
            _ => {
                let off = offset_operand(&top, OP_ENCODING, data.len(), what)?.unwrap_or(0);
                Some(&data[off..off + encoding_len(data, off)?])
            }
        };

        let mut privates: Vec<Private> = Vec::new();
        let mut add_private = |entry: &Entry, what: &'static str| -> Result<usize, String> {
            let p = read_private(data, entry, what)?;
            if let Some(k) = privates.iter().position(|q| q.key == p.key) {
                return Ok(k);
            }
            privates.push(p);
            Ok(privates.len() - 1)
        };
        let mut fds = Vec::new();
        let mut fd_select = None;
        let mut top_private = None;
        if cid_keyed {
            let fda =
                offset_operand(&top, OP_FD_ARRAY, data.len(), what)?.ok_or("CFF: CID-keyed font without FDArray")?;
            let fda = read_index(data, fda, "CFF FDArray")?;
            if fda.items.is_empty() {
                return Err("CFF: empty FDArray".into());
            }
            for item in &fda.items {
                let entries = parse_dict(item, "CFF Font DICT")?;
                let private = match find(&entries, OP_PRIVATE) {
                    Some(e) => Some(add_private(e, "CFF FD Private DICT")?),
                    None => None,
                };
                fds.push(FontDict { entries, private });
            }
            let fs =
                offset_operand(&top, OP_FD_SELECT, data.len(), what)?.ok_or("CFF: CID-keyed font without FDSelect")?;
            fd_select = Some(read_fd_select(data, fs, n, fds.len())?);
        } else {
            let e = find(&top, OP_PRIVATE).ok_or("CFF: the Top DICT has no Private DICT")?;
            top_private = Some(add_private(e, "CFF Private DICT")?);
        }
        Ok(Cff {
            header: &data[..hdr_size],
            name_index: names.raw,
            top,
            strings,
            global_subrs,
            encoding,
            charset,
            charstrings,
            fd_select,
            fds,
            top_private,
            privates,
        })
    }

    fn write(&self, new: &[NewCffGlyph]) -> Result<Vec<u8>, String> {
        let n_old = self.charstrings.len();
        let n_total = n_old + new.len();
        if n_total > 65535 {
            return Err(format!("CFF: {n_old} + {} glyphs is more than the 65535 a font can hold", new.len()));
        }
        let cid_keyed = self.fd_select.is_some();

        // New glyphs: FD, charstring, charset id.
        let mut fd_select = self.fd_select.clone();
        let mut new_charstrings = Vec::with_capacity(new.len());
        for (k, g) in new.iter().enumerate() {
            let private = match &mut fd_select {
                Some(sel) => {
                    let fd = match g.fd {
                        Some(fd) if fd as usize >= self.fds.len() => {
                            return Err(format!(
                                "CFF: new glyph {k} ({}): FD {fd} out of range (FDArray has {})",
                                g.name,
                                self.fds.len()
                            ));
                        }
                        Some(fd) => fd as u8,
                        None => sel[0],
                    };
                    sel.push(fd);
                    self.fds[fd as usize].private.map(|p| &self.privates[p])
                }
                None => self.top_private.map(|p| &self.privates[p]),
            };
            let (default_w, nominal_w) = private.map_or((0.0, 0.0), |p| (p.default_width, p.nominal_width));
            let width = (g.advance as f64 != default_w).then_some(g.advance as f64 - nominal_w);
            let cs =
                encode_charstring(g.outline, width).map_err(|e| format!("CFF: new glyph {k} ({}): {e}", g.name))?;
            new_charstrings.push(cs);
        }

        let mut new_strings: Vec<&[u8]> = Vec::new();
        let charset_ids: Option<Vec<u16>> = if new.is_empty() {
            match &self.charset {
                Charset::Predefined(_) => None,
                Charset::Ids(ids) => Some(ids.clone()),
            }
        } else {
            let mut ids = match &self.charset {
                Charset::Ids(ids) => ids.clone(),
                Charset::Predefined(0) if n_old <= 229 => (0..n_old as u16).collect(),
                Charset::Predefined(p) => {
                    return Err(format!("CFF: cannot extend predefined charset {p} with {n_old} glyphs"));
                }
            };
            if cid_keyed {
                let mut next = ids.iter().copied().max().unwrap_or(0) as u32 + 1;
                if next + new.len() as u32 > 65536 {
                    // Fall back to the lowest unused CIDs.
                    let used: HashSet<u16> = ids.iter().copied().collect();
                    let mut free = (1..=65535u16).filter(|c| !used.contains(c));
                    for _ in new {
                        ids.push(free.next().ok_or("CFF: no free CID left")?);
                    }
                } else {
                    for _ in new {
                        ids.push(next as u16);
                        next += 1;
                    }
                }
            } else {
                let mut known: HashMap<&[u8], u16> = HashMap::new();
                for (i, s) in self.strings.items.iter().enumerate().take(65535 - 391) {
                    known.entry(*s).or_insert((391 + i) as u16);
                }
                let mut used: HashSet<u16> = ids.iter().copied().collect();
                for g in new {
                    let name = g.name.as_bytes();
                    if name.is_empty() || name.len() > 127 || !name.iter().all(|b| b.is_ascii_graphic()) {
                        return Err(format!("CFF: invalid glyph name {:?}", g.name));
                    }
                    let sid = match (0..391u16).find(|&s| Sid::new(s).resolve_standard() == Ok(name)) {
                        Some(s) => s,
                        None => match known.get(name) {
                            Some(&s) => s,
                            None => {
                                let s = 391 + self.strings.items.len() + new_strings.len();
                                if s > 65535 {
                                    return Err("CFF: String INDEX full".into());
                                }
                                new_strings.push(name);
                                known.insert(name, s as u16);
                                s as u16
                            }
                        },
                    };
                    if !used.insert(sid) {
                        return Err(format!("CFF: glyph name {:?} is already used", g.name));
                    }
                    ids.push(sid);
                }
            }
            Some(ids)
        };
        let charset_bytes = charset_ids.as_deref().map(encode_charset);
        let fd_select_bytes = fd_select.as_deref().map(encode_fd_select);
        let cid_count = match (&charset_ids, cid_keyed) {
            (Some(ids), true) => {
                let need = ids.iter().copied().max().unwrap_or(0) as i64 + 1;
                let have = int_operand(&self.top, OP_CID_COUNT, "CFF Top DICT")?.unwrap_or(8720);
                (need > have).then_some(need)
            }
            _ => None,
        };

        // The Top DICT with fixed-size offset operands.
        let mut top_items: Vec<TopItem> = Vec::new();
        let mut seen_charset = false;
        for e in &self.top {
            let item = match e.op {
                OP_CHARSET if charset_bytes.is_some() => {
                    seen_charset = true;
                    TopItem::Offset(e.op, Target::Charset)
                }
                OP_ENCODING if self.encoding.is_some() => TopItem::Offset(e.op, Target::Encoding),
                OP_ENCODING if cid_keyed => continue,
                OP_CHARSTRINGS => TopItem::Offset(e.op, Target::CharStrings),
                OP_PRIVATE if cid_keyed => continue, // not allowed in a CIDFont Top DICT
                OP_PRIVATE => TopItem::Private(self.top_private.unwrap_or(0)),
                OP_FD_ARRAY | OP_FD_SELECT if !cid_keyed => continue,
                OP_FD_ARRAY => TopItem::Offset(e.op, Target::FdArray),
                OP_FD_SELECT => TopItem::Offset(e.op, Target::FdSelect),
                OP_CID_COUNT if cid_count.is_some() => TopItem::Int(e.op, cid_count.unwrap_or(0)),
                _ => TopItem::Raw(e),
            };
            top_items.push(item);
        }
        if charset_bytes.is_some() && !seen_charset {
            top_items.push(TopItem::Offset(OP_CHARSET, Target::Charset));
        }
        if let Some(c) = cid_count
            && find(&self.top, OP_CID_COUNT).is_none()
        {
            top_items.push(TopItem::Int(OP_CID_COUNT, c));
        }

        // Private DICTs (their Subrs offset is relative to their own start, and they are followed
        // by their Subrs, so their bytes do not depend on the layout).
        let private_bytes: Vec<Vec<u8>> = self.privates.iter().map(encode_private).collect();

        // Font DICTs: their Private operand is fixed-size.
        let fd_len: Vec<usize> = self
            .fds
            .iter()
            .map(|fd| {
                let mut len = 0;
                for e in &fd.entries {
                    len += if e.op == OP_PRIVATE { 11 } else { e.raw.len() + op_len(e.op) };
                }
                len
            })
            .collect();

        // String INDEX.
        let strings_raw: std::borrow::Cow<[u8]> = if new_strings.is_empty() {
            self.strings.raw.into()
        } else {
            let items: Vec<&[u8]> = self.strings.items.iter().copied().chain(new_strings.iter().copied()).collect();
            let mut v = Vec::new();
            write_index(&mut v, &items)?;
            v.into()
        };

        // Layout.
        let top_len: usize = top_items.iter().map(TopItem::len).sum();
        let cs_items: Vec<&[u8]> =
            self.charstrings.iter().copied().chain(new_charstrings.iter().map(|c| c.as_slice())).collect();
        let mut pos = self.header.len() + self.name_index.len() + index_len(&[top_len])?;
        pos += strings_raw.len() + self.global_subrs.len();
        let mut at = HashMap::new();
        if let Some(enc) = self.encoding {
            at.insert(Target::Encoding, pos);
            pos += enc.len();
        }
        if let Some(cs) = &charset_bytes {
            at.insert(Target::Charset, pos);
            pos += cs.len();
        }
        if let Some(fs) = &fd_select_bytes {
            at.insert(Target::FdSelect, pos);
            pos += fs.len();
        }
        at.insert(Target::CharStrings, pos);
        pos += index_len_items(&cs_items)?;
        if cid_keyed {
            at.insert(Target::FdArray, pos);
            pos += index_len(&fd_len)?;
        }
        let mut private_at = Vec::with_capacity(self.privates.len());
        for (p, bytes) in self.privates.iter().zip(&private_bytes) {
            private_at.push((pos, bytes.len()));
            pos += bytes.len() + p.subrs.map_or(0, |s| s.len());
        }
        let total = pos;
        if total > i32::MAX as usize {
            return Err(format!("CFF: table of {total} bytes is too large"));
        }

        // Serialise.
        let mut out = Vec::with_capacity(total);
        out.extend_from_slice(self.header);
        out[3] = 4; // absolute offSize
        out.extend_from_slice(self.name_index);
        let mut top_dict = Vec::with_capacity(top_len);
        for item in &top_items {
            match item {
                TopItem::Raw(e) => {
                    top_dict.extend_from_slice(e.raw);
                    push_op(&mut top_dict, e.op);
                }
                TopItem::Offset(op, target) => {
                    let offset = at.get(target).ok_or("CFF: internal layout error (missing target)")?;
                    push_int5(&mut top_dict, *offset);
                    push_op(&mut top_dict, *op);
                }
                TopItem::Int(op, v) => {
                    push_int5(&mut top_dict, *v as usize);
                    push_op(&mut top_dict, *op);
                }
                TopItem::Private(p) => {
                    let (offset, size) = private_at[*p];
                    push_int5(&mut top_dict, size);
                    push_int5(&mut top_dict, offset);
                    push_op(&mut top_dict, OP_PRIVATE);
                }
            }
        }
        debug_assert_eq!(top_dict.len(), top_len);
        write_index(&mut out, &[&top_dict])?;
        out.extend_from_slice(&strings_raw);
        out.extend_from_slice(self.global_subrs);
        if let Some(enc) = self.encoding {
            out.extend_from_slice(enc);
        }
        if let Some(cs) = &charset_bytes {
            out.extend_from_slice(cs);
        }
        if let Some(fs) = &fd_select_bytes {
            out.extend_from_slice(fs);
        }
        write_index(&mut out, &cs_items)?;
        if cid_keyed {
            let mut dicts = Vec::with_capacity(self.fds.len());
            for fd in &self.fds {
                let mut d = Vec::new();
                for e in &fd.entries {
                    if e.op == OP_PRIVATE {
                        let (offset, size) = private_at[fd.private.unwrap_or(0)];
                        push_int5(&mut d, size);
                        push_int5(&mut d, offset);
                    } else {
                        d.extend_from_slice(e.raw);
                    }
                    push_op(&mut d, e.op);
                }
                dicts.push(d);
            }
            let refs: Vec<&[u8]> = dicts.iter().map(|d| d.as_slice()).collect();
            write_index(&mut out, &refs)?;
        }
        for (p, bytes) in self.privates.iter().zip(&private_bytes) {
            out.extend_from_slice(bytes);
            if let Some(s) = p.subrs {
                out.extend_from_slice(s);
            }
        }
        if out.len() != total {
            return Err(format!("CFF: internal layout error ({} bytes written, {total} planned)", out.len()));
        }
        Ok(out)
    }
}

#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
enum Target {
    Charset,
    Encoding,
    CharStrings,
    FdArray,
    FdSelect,
}

enum TopItem<'e, 'a> {
    /// Copied as is.
    Raw(&'e Entry<'a>),
    /// One 5-byte offset operand.
    Offset(u16, Target),
    /// One 5-byte integer operand.
    Int(u16, i64),
    /// Private: size and offset of `privates[i]`.
    Private(usize),
}

impl TopItem<'_, '_> {
    fn len(&self) -> usize {
        match self {
            TopItem::Raw(e) => e.raw.len() + op_len(e.op),
            TopItem::Offset(op, _) | TopItem::Int(op, _) => 5 + op_len(*op),
            TopItem::Private(_) => 11,
        }
    }
}

fn op_len(op: u16) -> usize {
    if op >= 1200 { 2 } else { 1 }
}

fn push_op(out: &mut Vec<u8>, op: u16) {
    if op >= 1200 {
        out.extend_from_slice(&[12, (op - 1200) as u8]);
    } else {
        out.push(op as u8);
    }
}

/// A DICT integer in the fixed 5-byte form.
fn push_int5(out: &mut Vec<u8>, v: usize) {
    out.push(29);
    out.extend_from_slice(&(v as i32).to_be_bytes());
}

fn encode_private(p: &Private) -> Vec<u8> {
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

/// charset in the smallest of formats 0, 1 and 2 (`ids[0]`, .notdef, is implied).
fn encode_charset(ids: &[u16]) -> Vec<u8> {
    let rest = &ids[1.min(ids.len())..];
    let ranges = |max_left: u32| -> Vec<(u16, u32)> {
        let mut ranges: Vec<(u16, u32)> = Vec::new();
        for &id in rest {
            match ranges.last_mut() {
                Some((first, left)) if *left < max_left && *first as u32 + *left + 1 == id as u32 => *left += 1,
                _ => ranges.push((id, 0)),
            }
        }
        ranges
    };
    let r1 = ranges(255);
    let r2 = ranges(65535);
    let (len0, len1, len2) = (2 * rest.len(), 3 * r1.len(), 4 * r2.len());
    let mut out = Vec::new();
    if len0 <= len1 && len0 <= len2 {
        out.push(0);
        for id in rest {
            out.extend_from_slice(&id.to_be_bytes());
        }
    } else if len1 <= len2 {
        out.push(1);
        for (first, left) in r1 {
            out.extend_from_slice(&first.to_be_bytes());
            out.push(left as u8);
        }
    } else {
        out.push(2);
        for (first, left) in r2 {
            out.extend_from_slice(&first.to_be_bytes());
            out.extend_from_slice(&(left as u16).to_be_bytes());
        }
    }
    out
}

/// FDSelect in format 3, or format 0 if that is smaller.
fn encode_fd_select(fds: &[u8]) -> Vec<u8> {
    let mut ranges: Vec<(u16, u8)> = Vec::new();
    for (gid, &fd) in fds.iter().enumerate() {
        if ranges.last().is_none_or(|r| r.1 != fd) {
            ranges.push((gid as u16, fd));
        }
    }
    let mut out = Vec::new();
    if 1 + fds.len() < 5 + 3 * ranges.len() {
        out.push(0);
        out.extend_from_slice(fds);
    } else {
        out.push(3);
        out.extend_from_slice(&(ranges.len() as u16).to_be_bytes());
        for (first, fd) in ranges {
            out.extend_from_slice(&first.to_be_bytes());
            out.push(fd);
        }
        out.extend_from_slice(&(fds.len() as u16).to_be_bytes());
    }
    out
}

// ---------------------------------------------------------------------------------------------
// INDEX writing

fn off_size_for(max_offset: usize) -> u8 {
    match max_offset {
        0..=0xff => 1,
        0x100..=0xffff => 2,
        0x1_0000..=0xff_ffff => 3,
        _ => 4,
    }
}

/// Byte length of an INDEX whose items have lengths `lens`.
fn index_len(lens: &[usize]) -> Result<usize, String> {
    if lens.len() > 65535 {
        return Err(format!("CFF: INDEX of {} items (at most 65535)", lens.len()));
    }
    if lens.is_empty() {
        return Ok(2);
    }
    let data: usize = lens.iter().sum();
    if data >= u32::MAX as usize {
        return Err("CFF: INDEX data too large".into());
    }
    Ok(3 + off_size_for(data + 1) as usize * (lens.len() + 1) + data)
}

fn index_len_items(items: &[&[u8]]) -> Result<usize, String> {
    let lens: Vec<usize> = items.iter().map(|i| i.len()).collect();
    index_len(&lens)
}

/// Appends an INDEX of `items` to `out`, with the smallest offSize that fits.
fn write_index(out: &mut Vec<u8>, items: &[&[u8]]) -> Result<(), String> {
    let total = index_len_items(items)?;
    out.reserve(total);
    out.extend_from_slice(&(items.len() as u16).to_be_bytes());
    if items.is_empty() {
        return Ok(());
    }
    let data: usize = items.iter().map(|i| i.len()).sum();
    let off_size = off_size_for(data + 1);
    out.push(off_size);
    let mut offset = 1usize;
    let push = |out: &mut Vec<u8>, v: usize| out.extend_from_slice(&(v as u32).to_be_bytes()[4 - off_size as usize..]);
    push(out, offset);
    for item in items {
        offset += item.len();
        push(out, offset);
    }
    for item in items {
        out.extend_from_slice(item);
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Charstrings

const OP_RLINETO: u8 = 5;
const OP_RRCURVETO: u8 = 8;
const OP_ENDCHAR: u8 = 14;
const OP_RMOVETO: u8 = 21;

/// A Type 2 charstring for `path`: coordinates rounded to integers (absolute coordinates are
/// rounded, so errors do not accumulate), `width` (already relative to nominalWidthX) first if
/// given. No hints, no subroutines.
fn encode_charstring(path: &BezPath, width: Option<f64>) -> Result<Vec<u8>, String> {
    let round = |p: Point| -> Result<(i32, i32), String> {
        if !p.x.is_finite() || !p.y.is_finite() || p.x.abs() > 1e9 || p.y.abs() > 1e9 {
            return Err(format!("coordinate ({}, {}) out of range", p.x, p.y));
        }
        Ok((p.x.round() as i32, p.y.round() as i32))
    };
    // (operator, absolute rounded points).
    let mut ops: Vec<(u8, Vec<(i32, i32)>)> = Vec::new();
    let mut current = Point::ZERO; // unrounded current point (for quadratic conversion)
    let mut start = Point::ZERO;
    let mut open = false; // a subpath has been started with a move
    for el in path.elements() {
        match *el {
            PathEl::MoveTo(p) => {
                ops.push((OP_RMOVETO, vec![round(p)?]));
                current = p;
                start = p;
                open = true;
                continue;
            }
            PathEl::ClosePath => {
                // Type 2 subpaths close implicitly at the next moveto / endchar.
                current = start;
                open = false;
                continue;
            }
            _ => {}
        }
        if !open {
            if ops.is_empty() {
                return Err("outline segment before the first moveto".into());
            }
            // A segment after closepath starts a new subpath at the previous start.
            ops.push((OP_RMOVETO, vec![round(start)?]));
            open = true;
        }
        match *el {
            PathEl::LineTo(p) => {
                ops.push((OP_RLINETO, vec![round(p)?]));
                current = p;
            }
            PathEl::QuadTo(q, p) => {
                let c1 = current + (q - current) * (2.0 / 3.0);
                let c2 = p + (q - p) * (2.0 / 3.0);
                ops.push((OP_RRCURVETO, vec![round(c1)?, round(c2)?, round(p)?]));
                current = p;
            }
            PathEl::CurveTo(c1, c2, p) => {
                ops.push((OP_RRCURVETO, vec![round(c1)?, round(c2)?, round(p)?]));
                current = p;
            }
            PathEl::MoveTo(_) | PathEl::ClosePath => unreachable!(),
        }
    }

    // Relative arguments, merging runs of rlineto / rrcurveto up to the 48-argument stack limit.
    let mut out = Vec::new();
    let mut pending: Vec<f64> = Vec::new();
    if let Some(w) = width {
        pending.push(w);
    }
    let mut pending_op: Option<u8> = None;
    let mut prev = (0i32, 0i32);
    let flush = |out: &mut Vec<u8>, args: &mut Vec<f64>, op: u8| -> Result<(), String> {
        for &a in args.iter() {
            push_cs_number(out, a)?;
        }
        out.push(op);
        args.clear();
        Ok(())
    };
    for (op, points) in ops {
        let n_args = 2 * points.len();
        if let Some(p_op) = pending_op
            && (p_op != op || op == OP_RMOVETO || pending.len() + n_args > 48)
        {
            flush(&mut out, &mut pending, p_op)?;
        }
        for (x, y) in points {
            pending.push((x as i64 - prev.0 as i64) as f64);
            pending.push((y as i64 - prev.1 as i64) as f64);
            prev = (x, y);
        }
        pending_op = Some(op);
    }
    if let Some(p_op) = pending_op {
        flush(&mut out, &mut pending, p_op)?;
    }
    // endchar (carries the width when the glyph is empty).
    flush(&mut out, &mut pending, OP_ENDCHAR)?;
    Ok(out)
}

/// A Type 2 charstring number: integer forms when integral, else 16.16 fixed.
fn push_cs_number(out: &mut Vec<u8>, v: f64) -> Result<(), String> {
    if v.fract() == 0.0 && (-32768.0..=32767.0).contains(&v) {
        let i = v as i32;
        match i {
            -107..=107 => out.push((i + 139) as u8),
            108..=1131 => {
                let i = i - 108;
                out.extend_from_slice(&[(i / 256 + 247) as u8, (i % 256) as u8]);
            }
            -1131..=-108 => {
                let i = -i - 108;
                out.extend_from_slice(&[(i / 256 + 251) as u8, (i % 256) as u8]);
            }
            _ => {
                out.push(28);
                out.extend_from_slice(&(i as i16).to_be_bytes());
            }
        }
        Ok(())
    } else if (-32768.0..32768.0).contains(&v) {
        out.push(255);
        out.extend_from_slice(&((v * 65536.0).round() as i32).to_be_bytes());
        Ok(())
    } else {
        Err(format!("value {v} does not fit a charstring number (coordinate step too large)"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Numbers and operators of a charstring without subroutine calls or hints.
    fn decode(cs: &[u8]) -> Vec<(Vec<f64>, u8)> {
        let mut out = Vec::new();
        let mut args = Vec::new();
        let mut i = 0;
        while i < cs.len() {
            let b = cs[i];
            match b {
                28 => {
                    args.push(i16::from_be_bytes([cs[i + 1], cs[i + 2]]) as f64);
                    i += 3;
                }
                32..=246 => {
                    args.push(b as f64 - 139.0);
                    i += 1;
                }
                247..=250 => {
                    args.push(((b as f64 - 247.0) * 256.0) + cs[i + 1] as f64 + 108.0);
                    i += 2;
                }
                251..=254 => {
                    args.push(-((b as f64 - 251.0) * 256.0) - cs[i + 1] as f64 - 108.0);
                    i += 2;
                }
                255 => {
                    let v = i32::from_be_bytes([cs[i + 1], cs[i + 2], cs[i + 3], cs[i + 4]]);
                    args.push(v as f64 / 65536.0);
                    i += 5;
                }
                _ => {
                    out.push((std::mem::take(&mut args), b));
                    i += 1;
                }
            }
        }
        assert!(args.is_empty(), "trailing operands");
        out
    }

    #[test]
    fn charstring_numbers() {
        for v in -32768..=32767 {
            let mut out = Vec::new();
            push_cs_number(&mut out, v as f64).unwrap();
            out.push(OP_ENDCHAR);
            assert_eq!(decode(&out), vec![(vec![v as f64], OP_ENDCHAR)], "{v}");
            let expected_len = match v {
                -107..=107 => 1,
                -1131..=1131 => 2,
                _ => 3,
            };
            assert_eq!(out.len() - 1, expected_len, "{v}");
        }
        let mut out = Vec::new();
        push_cs_number(&mut out, 12.5).unwrap();
        push_cs_number(&mut out, -0.25).unwrap();
        out.push(OP_ENDCHAR);
        assert_eq!(decode(&out), vec![(vec![12.5, -0.25], OP_ENDCHAR)]);
        assert!(push_cs_number(&mut Vec::new(), 40000.0).is_err());
    }

    #[test]
    fn charstring_from_path() {
        let mut p = BezPath::new();
        p.move_to((10.4, 20.6));
        p.line_to((110.4, 20.6));
        p.quad_to((110.0, 320.0), (10.0, 320.0)); // cubic (110.13, 220.2) (76.67, 320) (10, 320)
        p.close_path();
        p.line_to((50.0, 50.0)); // after close: starts a new subpath at (10.4, 20.6)
        let cs = encode_charstring(&p, Some(-107.0)).unwrap();
        assert_eq!(
            decode(&cs),
            vec![
                (vec![-107.0, 10.0, 21.0], OP_RMOVETO),
                (vec![100.0, 0.0], OP_RLINETO),
                (vec![0.0, 199.0, -33.0, 100.0, -67.0, 0.0], OP_RRCURVETO),
                (vec![0.0, -299.0], OP_RMOVETO),
                (vec![40.0, 29.0], OP_RLINETO),
                (vec![], OP_ENDCHAR),
            ]
        );
        // Empty glyph: the width goes with endchar.
        assert_eq!(decode(&encode_charstring(&BezPath::new(), Some(5.0)).unwrap()), vec![(vec![5.0], OP_ENDCHAR)]);
        assert_eq!(decode(&encode_charstring(&BezPath::new(), None).unwrap()), vec![(vec![], OP_ENDCHAR)]);
        // Errors rather than panics.
        let mut nan = BezPath::new();
        nan.move_to((f64::NAN, 0.0));
        assert!(encode_charstring(&nan, None).is_err());
        let mut far = BezPath::new();
        far.move_to((0.0, 0.0));
        far.line_to((50000.0, 0.0));
        assert!(encode_charstring(&far, None).is_err());
    }

    #[test]
    fn charstring_respects_stack_limit() {
        // Rounding on absolute coordinates: 1000 steps of 0.4 end at 400, not at 0.
        let mut p = BezPath::new();
        p.move_to((0.0, 0.0));
        for i in 1..=1000 {
            p.line_to((i as f64 * 0.4, (i % 2) as f64));
        }
        for i in 0..100 {
            let x = 400.0 - i as f64;
            p.curve_to((x, 10.0), (x, 20.0), (x - 1.0, 30.0));
        }
        let ops = decode(&encode_charstring(&p, Some(1.0)).unwrap());
        assert!(ops.iter().all(|(args, _)| args.len() <= 48));
        let sum_x: f64 = ops.iter().filter(|(_, op)| *op == OP_RLINETO).flat_map(|(a, _)| a.iter().step_by(2)).sum();
        assert_eq!(sum_x, 400.0);
        assert_eq!(ops.iter().filter(|(_, op)| *op == OP_RLINETO).count(), 1000usize.div_ceil(24));
        assert_eq!(ops.iter().filter(|(_, op)| *op == OP_RRCURVETO).count(), 100usize.div_ceil(8));
    }

    #[test]
    fn index_off_sizes() {
        for (lens, off_size) in [
            (vec![0usize], 1u8),
            (vec![100, 154], 1),
            (vec![100, 155], 2),
            (vec![0xfffe], 2),
            (vec![0xffff], 3),
            (vec![70_000, 3], 3),
            (vec![0xff_fffe], 3),
            (vec![0xff_ffff], 4),
            (vec![10, 17_000_000, 5], 4),
        ] {
            let data: Vec<Vec<u8>> = lens.iter().enumerate().map(|(i, &n)| vec![i as u8 + 1; n]).collect();
            let items: Vec<&[u8]> = data.iter().map(|d| d.as_slice()).collect();
            let mut out = vec![0xaa]; // not at offset 0
            write_index(&mut out, &items).unwrap();
            assert_eq!(out.len() - 1, index_len(&lens).unwrap());
            assert_eq!(out[3], off_size, "{lens:?}");
            let back = read_index(&out, 1, "test").unwrap();
            assert_eq!(back.raw.len(), out.len() - 1);
            assert_eq!(back.items, items);
            // read-fonts agrees.
            let rf = read_fonts::ps::cff::index::Index::new(&out[1..], false).unwrap();
            assert_eq!(rf.count() as usize, items.len());
            assert_eq!(rf.get(items.len() - 1).unwrap(), *items.last().unwrap());
        }
        let mut out = Vec::new();
        write_index(&mut out, &[]).unwrap();
        assert_eq!(out, [0, 0]);
        assert_eq!(read_index(&out, 0, "t").unwrap().items.len(), 0);
        let too_many = vec![&[][..]; 65536];
        assert!(write_index(&mut Vec::new(), &too_many).is_err());
    }

    #[test]
    fn malformed_indexes() {
        assert!(read_index(&[0], 0, "t").is_err());
        assert!(read_index(&[0, 1, 5, 1, 2], 0, "t").is_err()); // offSize 5
        assert!(read_index(&[0, 1, 1, 0, 2, 0], 0, "t").is_err()); // first offset 0
        assert!(read_index(&[0, 1, 1, 1, 9, 0], 0, "t").is_err()); // past the end
        assert!(read_index(&[0, 2, 1, 1, 3, 2, 0, 0], 0, "t").is_err()); // decreasing
    }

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
    fn charset_and_fd_select_encodings() {
        let cases: Vec<Vec<u16>> = vec![
            vec![0],
            vec![0, 5],
            (0..300).collect(),                          // one range: format 1 or 2
            (0..2000).map(|i| (i * 2) as u16).collect(), // no runs: format 0
            (0..70).chain(1000..1200).chain([7, 9, 65535]).collect(),
        ];
        for ids in cases {
            let enc = encode_charset(&ids);
            assert_eq!(read_charset(&enc, 0, ids.len()).unwrap(), ids);
        }
        assert_eq!(encode_charset(&(0..300).collect::<Vec<_>>())[0], 2);
        assert_eq!(encode_charset(&(0..2000).map(|i| (i * 2) as u16).collect::<Vec<_>>())[0], 0);
        for fds in [vec![0u8], vec![0, 0, 1, 1, 1, 0], (0..100).map(|i| (i % 3) as u8).collect(), vec![2; 1000]] {
            let enc = encode_fd_select(&fds);
            assert_eq!(read_fd_select(&enc, 0, fds.len(), 3).unwrap(), fds);
        }
        assert_eq!(encode_fd_select(&[2; 1000])[0], 3);
        assert_eq!(encode_fd_select(&(0..100).map(|i| (i % 3) as u8).collect::<Vec<_>>())[0], 0);
        assert!(read_fd_select(&[0, 0, 5], 0, 2, 3).is_err()); // FD out of range
        assert!(read_fd_select(&[3, 0, 1, 0, 0, 0, 0, 9], 0, 2, 3).is_err()); // bad sentinel
    }

    #[test]
    fn vorg() {
        // default 880, records for glyphs 3 and 9.
        let v = [0, 1, 0, 0, 3, 112, 0, 2, 0, 3, 3, 100, 0, 9, 3, 120];
        let out = extend_vorg(&v, &[(12, 900), (10, 880), (9, 880), (5, -3)]).unwrap();
        assert_eq!(out, [0, 1, 0, 0, 3, 112, 0, 3, 0, 3, 3, 100, 0, 5, 0xff, 0xfd, 0, 12, 3, 132]);
        assert!(extend_vorg(&v[..10], &[]).is_err());
        assert!(extend_vorg(&[0, 2, 0, 0, 0, 0, 0, 0], &[]).is_err());
    }

    fn fixture_cffs() -> Vec<Vec<u8>> {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fonts-fixtures");
        ["NotoSansSC-subset.otf", "NotoSansSC-namekeyed-subset.otf"]
            .iter()
            .map(|name| {
                let data = std::fs::read(dir.join(name)).unwrap();
                let font = read_fonts::FontRef::new(&data).unwrap();
                font.table_data(read_fonts::types::Tag::new(b"CFF ")).unwrap().as_bytes().to_vec()
            })
            .collect()
    }

    /// Truncated and corrupted tables give errors (or some table), never a panic.
    #[test]
    fn malformed_tables_do_not_panic() {
        let mut p = BezPath::new();
        p.move_to((0.0, 0.0));
        p.line_to((100.0, 0.0));
        let new = [NewCffGlyph { name: "n.e.w", outline: &p, advance: 500, fd: Some(0) }];
        for cff in fixture_cffs() {
            assert!(extend_cff(&cff, &new).is_ok());
            // Every truncation inside the header/DICT/charset area, then a sample of the rest.
            let mut lens: Vec<usize> = (0..cff.len().min(4000)).collect();
            lens.extend((4000..cff.len()).step_by(97));
            for len in lens {
                let _ = extend_cff(&cff[..len], &new);
                let _ = fd_of_glyph(&cff[..len], 1);
            }
            let mut seed = 0x2545_f491_4f6c_dd1du64;
            let mut rand = move || {
                seed ^= seed << 13;
                seed ^= seed >> 7;
                seed ^= seed << 17;
                seed
            };
            let iters = std::env::var("CFF_FUZZ_ITERS").ok().and_then(|v| v.parse().ok()).unwrap_or(3000);
            for _ in 0..iters {
                let mut bad = cff.clone();
                for _ in 0..1 + rand() % 4 {
                    // Mostly the structural start of the table, where offsets and counts live.
                    let span = if rand() % 4 == 0 { bad.len() } else { bad.len().min(1500) };
                    let at = (rand() as usize) % span;
                    bad[at] = rand() as u8;
                }
                let _ = extend_cff(&bad, &new);
                let _ = extend_cff(&bad, &[]);
            }
        }
    }
}

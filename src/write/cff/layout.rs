//! Laying out a CFF table with new glyphs, in named steps:
//!
//! 1. [`encode_new_glyphs`]: the FD and the charstring of every new glyph;
//! 2. [`extend_charset`]: the charset with the new glyphs' CIDs or SIDs (and the new strings),
//!    then [`renamed`]: the new names' SIDs (and strings), when the font is renamed;
//! 3. [`raised_cid_count`]: CIDCount, raised when the new CIDs pass it;
//! 4. [`top_dict_items`]: the Top DICT with fixed-size offset operands;
//! 5. [`Parts`]: every block of the table as bytes or lengths;
//! 6. [`Layout::plan`]: the offset of every block (one pass, since offsets are fixed-size);
//! 7. [`serialise`]: the bytes, checked against the planned length.

use std::borrow::Cow;
use std::collections::{HashMap, HashSet};

use read_fonts::ps::Sid;

use super::charset::{encode_charset, encode_fd_select};
use super::charstring::encode_charstring;
use super::dict::{encode_private, op_len, push_int5, push_op};
use super::index::{index_len, index_len_items, write_index};
use super::{CffError, CffNames, NewCffGlyph};
use crate::font::cff::{
    Cff, Charset, Entry, FontDict, OP_CHARSET, OP_CHARSTRINGS, OP_CID_COUNT, OP_ENCODING, OP_FAMILY_NAME, OP_FD_ARRAY,
    OP_FD_SELECT, OP_FONT_NAME, OP_FULL_NAME, OP_PRIVATE, find, int_operand,
};

/// Writes `font` with `new` appended.
pub(super) fn write(font: &Cff, new: &[NewCffGlyph], names: Option<&CffNames>) -> Result<Vec<u8>, CffError> {
    let n_old = font.charstrings.len();
    if n_old + new.len() > 65535 {
        return Err(CffError::TooManyGlyphs { old: n_old, new: new.len() });
    }
    let NewGlyphs { fd_select, charstrings: new_charstrings } = encode_new_glyphs(font, new)?;
    let ExtendedCharset { ids: charset_ids, new_strings } = extend_charset(font, new)?;
    let renamed = match names {
        Some(n) => renamed(font, n, font.strings.items.len() + new_strings.len())?,
        None => Renamed::default(),
    };
    let new_strings: Vec<&[u8]> = new_strings.iter().copied().chain(renamed.strings.iter().map(|s| s.as_slice())).collect();
    let cid_count = raised_cid_count(font, charset_ids.as_deref())?;
    let charset = charset_ids.as_deref().map(encode_charset);
    let top_items = top_dict_items(font, charset.is_some(), cid_count, &renamed.top);
    let parts = Parts {
        font,
        name_index: match &renamed.name_index {
            Some(v) => Cow::Borrowed(v.as_slice()),
            None => Cow::Borrowed(font.name_index),
        },
        top_len: top_items.iter().map(TopItem::len).sum(),
        top_items,
        strings: string_index(font, &new_strings)?,
        charset,
        fd_select: fd_select.as_deref().map(encode_fd_select),
        charstrings: font.charstrings.iter().copied().chain(new_charstrings.iter().map(|c| c.as_slice())).collect(),
        font_dict_lens: font_dict_lens(&font.fds, &renamed.fd_font_names),
        fd_font_names: &renamed.fd_font_names,
        privates: font.privates.iter().map(encode_private).collect(),
    };
    let layout = Layout::plan(&parts)?;
    serialise(&parts, &layout)
}

/// The new glyphs, encoded.
struct NewGlyphs {
    /// CID-keyed fonts: the FDSelect of all glyphs, old and new.
    fd_select: Option<Vec<u8>>,
    charstrings: Vec<Vec<u8>>,
}

/// Step 1: the FDSelect extended with the new glyphs' FDs (CID-keyed fonts) and their
/// charstrings, with the advance relative to the Private DICT of their FD.
fn encode_new_glyphs(font: &Cff, new: &[NewCffGlyph]) -> Result<NewGlyphs, CffError> {
    let mut fd_select = font.fd_select.clone();
    let mut charstrings = Vec::with_capacity(new.len());
    for (k, g) in new.iter().enumerate() {
        let fd = match &mut fd_select {
            Some(sel) => {
                let fd = match g.fd {
                    Some(fd) if fd as usize >= font.fds.len() => {
                        return Err(CffError::NewGlyphFd { index: k, name: g.name.to_string(), fd, num_fds: font.fds.len() });
                    }
                    Some(fd) => fd as u8,
                    None => sel[0],
                };
                sel.push(fd);
                Some(fd as u16)
            }
            None => None,
        };
        charstrings.push(encode_glyph(font, fd, g, k)?);
    }
    Ok(NewGlyphs { fd_select, charstrings })
}

/// One glyph's charstring, its advance relative to the Private DICT of FD `fd` (CID-keyed; in
/// range) or of the Top DICT (name-keyed: `fd` is `None`). `index` names it in an error.
pub(super) fn encode_glyph(font: &Cff, fd: Option<u16>, g: &NewCffGlyph, index: usize) -> Result<Vec<u8>, CffError> {
    let private = match fd {
        Some(fd) => font.fds.get(fd as usize).and_then(|f| f.private).map(|p| &font.privates[p]),
        None => font.top_private.map(|p| &font.privates[p]),
    };
    let (default_w, nominal_w) = private.map_or((0.0, 0.0), |p| (p.default_width, p.nominal_width));
    let width = (g.advance as f64 != default_w).then_some(g.advance as f64 - nominal_w);
    encode_charstring(&g.outline.path(), width).map_err(|source| CffError::NewGlyphOutline { index, name: g.name.to_string(), source })
}

/// The charset of the output table.
struct ExtendedCharset<'n> {
    /// The charset id of every glyph; `None` keeps the source's predefined charset.
    ids: Option<Vec<u16>>,
    /// Names to append to the String INDEX (name-keyed fonts).
    new_strings: Vec<&'n [u8]>,
}

/// Step 2: the charset ids of all glyphs and the strings to append to the String INDEX.
/// CID-keyed fonts: new CIDs after the largest one, or the lowest
/// free ones if that passes 65535. Name-keyed fonts: the SID of each new glyph's name (standard
/// string, existing string, or a new one).
fn extend_charset<'n>(font: &Cff, new: &[NewCffGlyph<'n>]) -> Result<ExtendedCharset<'n>, CffError> {
    let n_old = font.charstrings.len();
    let mut new_strings: Vec<&[u8]> = Vec::new();
    if new.is_empty() {
        let ids = match &font.charset {
            Charset::Predefined(_) => None,
            Charset::Ids(ids) => Some(ids.clone()),
        };
        return Ok(ExtendedCharset { ids, new_strings });
    }
    let mut ids = match &font.charset {
        Charset::Ids(ids) => ids.clone(),
        Charset::Predefined(0) if n_old <= 229 => (0..n_old as u16).collect(),
        Charset::Predefined(p) => return Err(CffError::PredefinedCharset { charset: *p, num_glyphs: n_old }),
    };
    if font.fd_select.is_some() {
        let mut next = ids.iter().copied().max().unwrap_or(0) as u32 + 1;
        if next + new.len() as u32 > 65536 {
            // Fall back to the lowest unused CIDs.
            let used: HashSet<u16> = ids.iter().copied().collect();
            let mut free = (1..=65535u16).filter(|c| !used.contains(c));
            for _ in new {
                ids.push(free.next().ok_or(CffError::NoFreeCid)?);
            }
        } else {
            for _ in new {
                ids.push(next as u16);
                next += 1;
            }
        }
    } else {
        let mut known: HashMap<&[u8], u16> = HashMap::new();
        for (i, s) in font.strings.items.iter().enumerate().take(65535 - 391) {
            known.entry(*s).or_insert((391 + i) as u16);
        }
        let mut used: HashSet<u16> = ids.iter().copied().collect();
        for g in new {
            let name = g.name.as_bytes();
            if name.is_empty() || name.len() > 127 || !name.iter().all(|b| b.is_ascii_graphic()) {
                return Err(CffError::InvalidName(g.name.to_string()));
            }
            let sid = match (0..391u16).find(|&s| Sid::new(s).resolve_standard() == Ok(name)) {
                Some(s) => s,
                None => match known.get(name) {
                    Some(&s) => s,
                    None => {
                        let s = 391 + font.strings.items.len() + new_strings.len();
                        if s > 65535 {
                            return Err(CffError::StringIndexFull);
                        }
                        new_strings.push(name);
                        known.insert(name, s as u16);
                        s as u16
                    }
                },
            };
            if !used.insert(sid) {
                return Err(CffError::DuplicateName(g.name.to_string()));
            }
            ids.push(sid);
        }
    }
    Ok(ExtendedCharset { ids: Some(ids), new_strings })
}

/// A renamed table's new names.
#[derive(Default)]
struct Renamed {
    /// The Name INDEX with the new PostScript name.
    name_index: Option<Vec<u8>>,
    /// Top DICT operator → the SID of its new string (FullName, FamilyName where present).
    top: HashMap<u16, u16>,
    /// Per Font DICT: the SID of its new FontName, when it is renamed.
    fd_font_names: Vec<Option<u16>>,
    /// Strings to append to the String INDEX after the charset's, in SID order.
    strings: Vec<Vec<u8>>,
}

/// Step 2b: the new names and their SIDs; `have` strings (the source's and the charset's new
/// ones) come before them in the String INDEX.
fn renamed(font: &Cff, names: &CffNames, have: usize) -> Result<Renamed, CffError> {
    let ps = names.font_name.as_bytes();
    let valid = (1..=63).contains(&ps.len()) && ps.iter().all(|b| (33..=126).contains(b) && !b"[](){}<>/%".contains(b));
    if !valid {
        return Err(CffError::InvalidFontName(names.font_name.clone()));
    }
    let mut out = Renamed::default();
    let mut index = Vec::new();
    write_index(&mut index, &[ps])?;
    out.name_index = Some(index);
    // New strings are appended, each once.
    let sid_of = |s: Vec<u8>, out: &mut Renamed| -> Result<u16, CffError> {
        if let Some(k) = out.strings.iter().position(|t| *t == s) {
            return Ok((391 + have + k) as u16);
        }
        let sid = 391 + have + out.strings.len();
        if sid > 65535 {
            return Err(CffError::StringIndexFull);
        }
        out.strings.push(s);
        Ok(sid as u16)
    };
    for (op, value) in [(OP_FULL_NAME, &names.full_name), (OP_FAMILY_NAME, &names.family_name)] {
        if find(&font.top, op).is_some() {
            let sid = sid_of(value.as_bytes().to_vec(), &mut out)?;
            out.top.insert(op, sid);
        }
    }
    // "Old-Regular-Alphabetic": the old PostScript name, or its family part, is the prefix.
    let old = font.font_name;
    let old_family = old.split(|&b| b == b'-').next().unwrap_or(old);
    let new_family = ps.split(|&b| b == b'-').next().unwrap_or(ps);
    for fd in &font.fds {
        let sid = int_operand(&fd.entries, OP_FONT_NAME, "CFF Font DICT")?;
        let current = sid.and_then(|s| u16::try_from(s).ok()).and_then(|s| font.string(s));
        let new_name = current.and_then(|c| {
            let (from, to) = if c.starts_with(old) { (old, ps) } else { (old_family, new_family) };
            (c.starts_with(from) && !from.is_empty()).then(|| [to, &c[from.len()..]].concat())
        });
        let sid = match new_name {
            Some(n) => Some(sid_of(n, &mut out)?),
            None => None,
        };
        out.fd_font_names.push(sid);
    }
    Ok(out)
}

/// Step 3: CIDCount when the CIDs pass the font's (8720 when absent); `None` keeps it.
fn raised_cid_count(font: &Cff, charset_ids: Option<&[u16]>) -> Result<Option<i64>, CffError> {
    Ok(match (charset_ids, font.fd_select.is_some()) {
        (Some(ids), true) => {
            let need = ids.iter().copied().max().unwrap_or(0) as i64 + 1;
            let have = int_operand(&font.top, OP_CID_COUNT, "CFF Top DICT")?.unwrap_or(8720);
            (need > have).then_some(need)
        }
        _ => None,
    })
}

/// A block of the table that the Top DICT points to.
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

/// Step 4: the Top DICT entries, in the source's order: offsets become fixed-size, operators a
/// CIDFont must not have are dropped, charset and CIDCount are added when needed.
fn top_dict_items<'e, 'a>(font: &'e Cff<'a>, has_charset: bool, cid_count: Option<i64>, renamed: &HashMap<u16, u16>) -> Vec<TopItem<'e, 'a>> {
    let cid_keyed = font.fd_select.is_some();
    let mut items: Vec<TopItem> = Vec::new();
    let mut seen_charset = false;
    for e in &font.top {
        let item = match e.op {
            OP_CHARSET if has_charset => {
                seen_charset = true;
                TopItem::Offset(e.op, Target::Charset)
            }
            OP_ENCODING if font.encoding.is_some() => TopItem::Offset(e.op, Target::Encoding),
            OP_ENCODING if cid_keyed => continue,
            OP_CHARSTRINGS => TopItem::Offset(e.op, Target::CharStrings),
            OP_PRIVATE if cid_keyed => continue, // not allowed in a CIDFont Top DICT
            OP_PRIVATE => TopItem::Private(font.top_private.unwrap_or(0)),
            OP_FD_ARRAY | OP_FD_SELECT if !cid_keyed => continue,
            OP_FD_ARRAY => TopItem::Offset(e.op, Target::FdArray),
            OP_FD_SELECT => TopItem::Offset(e.op, Target::FdSelect),
            OP_CID_COUNT if cid_count.is_some() => TopItem::Int(e.op, cid_count.unwrap_or(0)),
            op if renamed.contains_key(&op) => TopItem::Int(op, renamed[&op] as i64),
            _ => TopItem::Raw(e),
        };
        items.push(item);
    }
    if has_charset && !seen_charset {
        items.push(TopItem::Offset(OP_CHARSET, Target::Charset));
    }
    if let Some(c) = cid_count
        && find(&font.top, OP_CID_COUNT).is_none()
    {
        items.push(TopItem::Int(OP_CID_COUNT, c));
    }
    items
}

/// Length of each Font DICT: its Private operand is fixed-size, and so is a renamed FontName.
fn font_dict_lens(fds: &[FontDict], renamed: &[Option<u16>]) -> Vec<usize> {
    fds.iter()
        .enumerate()
        .map(|(k, fd)| {
            let renamed = renamed.get(k).copied().flatten().is_some();
            fd.entries
                .iter()
                .map(|e| match e.op {
                    OP_PRIVATE => 11,
                    OP_FONT_NAME if renamed => 5 + op_len(e.op),
                    _ => e.raw.len() + op_len(e.op),
                })
                .sum::<usize>()
        })
        .collect()
}

/// The String INDEX: the source's bytes, or rewritten with `new_strings` appended.
fn string_index<'a>(font: &Cff<'a>, new_strings: &[&[u8]]) -> Result<Cow<'a, [u8]>, CffError> {
    if new_strings.is_empty() {
        return Ok(font.strings.raw.into());
    }
    let items: Vec<&[u8]> = font.strings.items.iter().copied().chain(new_strings.iter().copied()).collect();
    let mut v = Vec::new();
    write_index(&mut v, &items)?;
    Ok(v.into())
}

/// Step 5: every block of the output table (or, for the DICTs with offsets in them, its length).
struct Parts<'f, 'a> {
    font: &'f Cff<'a>,
    name_index: Cow<'f, [u8]>,
    top_items: Vec<TopItem<'f, 'a>>,
    top_len: usize,
    strings: Cow<'a, [u8]>,
    charset: Option<Vec<u8>>,
    fd_select: Option<Vec<u8>>,
    charstrings: Vec<&'f [u8]>,
    font_dict_lens: Vec<usize>,
    /// Per Font DICT: the SID of its new FontName.
    fd_font_names: &'f [Option<u16>],
    /// Encoded Private DICTs, parallel to `font.privates`.
    privates: Vec<Vec<u8>>,
}

/// Step 6: where every block goes.
struct Layout {
    at: HashMap<Target, usize>,
    /// (offset, size) of every Private DICT.
    private_at: Vec<(usize, usize)>,
    total: usize,
}

impl Layout {
    fn plan(parts: &Parts) -> Result<Layout, CffError> {
        let font = parts.font;
        let mut pos = font.header.len() + parts.name_index.len() + index_len(&[parts.top_len])?;
        pos += parts.strings.len() + font.global_subrs.len();
        let mut at = HashMap::new();
        if let Some(enc) = font.encoding {
            at.insert(Target::Encoding, pos);
            pos += enc.len();
        }
        if let Some(cs) = &parts.charset {
            at.insert(Target::Charset, pos);
            pos += cs.len();
        }
        if let Some(fs) = &parts.fd_select {
            at.insert(Target::FdSelect, pos);
            pos += fs.len();
        }
        at.insert(Target::CharStrings, pos);
        pos += index_len_items(&parts.charstrings)?;
        if font.fd_select.is_some() {
            at.insert(Target::FdArray, pos);
            pos += index_len(&parts.font_dict_lens)?;
        }
        let mut private_at = Vec::with_capacity(font.privates.len());
        for (p, bytes) in font.privates.iter().zip(&parts.privates) {
            private_at.push((pos, bytes.len()));
            pos += bytes.len() + p.subrs.map_or(0, |s| s.len());
        }
        if pos > i32::MAX as usize {
            return Err(CffError::TableTooLarge(pos));
        }
        Ok(Layout { at, private_at, total: pos })
    }
}

/// Step 7: the table's bytes, in the order `Layout::plan` placed them.
fn serialise(parts: &Parts, layout: &Layout) -> Result<Vec<u8>, CffError> {
    let font = parts.font;
    let mut out = Vec::with_capacity(layout.total);
    out.extend_from_slice(font.header);
    out[3] = 4; // absolute offSize
    out.extend_from_slice(&parts.name_index);
    let mut top_dict = Vec::with_capacity(parts.top_len);
    for item in &parts.top_items {
        match item {
            TopItem::Raw(e) => {
                top_dict.extend_from_slice(e.raw);
                push_op(&mut top_dict, e.op);
            }
            TopItem::Offset(op, target) => {
                let offset = layout.at.get(target).ok_or(CffError::LayoutMissingTarget)?;
                push_int5(&mut top_dict, *offset);
                push_op(&mut top_dict, *op);
            }
            TopItem::Int(op, v) => {
                push_int5(&mut top_dict, *v as usize);
                push_op(&mut top_dict, *op);
            }
            TopItem::Private(p) => {
                let (offset, size) = layout.private_at[*p];
                push_int5(&mut top_dict, size);
                push_int5(&mut top_dict, offset);
                push_op(&mut top_dict, OP_PRIVATE);
            }
        }
    }
    debug_assert_eq!(top_dict.len(), parts.top_len);
    write_index(&mut out, &[&top_dict])?;
    out.extend_from_slice(&parts.strings);
    out.extend_from_slice(font.global_subrs);
    if let Some(enc) = font.encoding {
        out.extend_from_slice(enc);
    }
    if let Some(cs) = &parts.charset {
        out.extend_from_slice(cs);
    }
    if let Some(fs) = &parts.fd_select {
        out.extend_from_slice(fs);
    }
    write_index(&mut out, &parts.charstrings)?;
    if font.fd_select.is_some() {
        let mut dicts = Vec::with_capacity(font.fds.len());
        for (k, fd) in font.fds.iter().enumerate() {
            let mut d = Vec::new();
            for e in &fd.entries {
                let new_name = parts.fd_font_names.get(k).copied().flatten();
                if e.op == OP_PRIVATE {
                    let (offset, size) = layout.private_at[fd.private.unwrap_or(0)];
                    push_int5(&mut d, size);
                    push_int5(&mut d, offset);
                } else if let (OP_FONT_NAME, Some(sid)) = (e.op, new_name) {
                    push_int5(&mut d, sid as usize);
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
    for (p, bytes) in font.privates.iter().zip(&parts.privates) {
        out.extend_from_slice(bytes);
        if let Some(s) = p.subrs {
            out.extend_from_slice(s);
        }
    }
    if out.len() != layout.total {
        return Err(CffError::LayoutSize { written: out.len(), planned: layout.total });
    }
    Ok(out)
}

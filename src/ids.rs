//! The decomposition table: Ideographic Description Sequences (IDS) per character.
//!
//! The built-in table (`data/ids.txt`, see `data/README.md`) is BabelStone IDS plus the Unicode 17
//! additions of mojidata-ids; `--ids FILE` loads a user table in the same format:
//!
//! ```text
//! U+4E0E	与	^⿹{22}一$(GHTKV)	^⿻{22}一$(J)
//! ```
//!
//! Each `^…$` is one sequence, followed by the regional sources it holds for. `{n}` is an unencoded
//! component (replaced when the table defines a fragment for it with a line `{n}<TAB>IDS`), `？` an
//! unrepresentable one, and `〾` marks a sequence that only describes a variant of the character.
// The example above shows the table's real tab separators.
#![allow(clippy::tabs_in_doc_comments)]

use std::collections::HashMap;
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use crate::error::{Error, Result};
use crate::layout::Idc;

/// One node of a parsed sequence.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Node {
    /// An encoded character (ideograph, radical, stroke...).
    Char(char),
    /// `{n}`: an unencoded component without a fragment in the table.
    Unencoded(u16),
    /// `？`: unrepresentable.
    Unknown,
    /// An IDC with its operands.
    Op(Idc, Vec<Node>),
}

impl fmt::Display for Node {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Node::Char(c) => write!(f, "{c}"),
            Node::Unencoded(n) => write!(f, "{{{n}}}"),
            Node::Unknown => write!(f, "？"),
            Node::Op(idc, kids) => {
                write!(f, "{}", idc.to_char())?;
                kids.iter().try_for_each(|k| write!(f, "{k}"))
            }
        }
    }
}

/// One sequence of a character with its sources.
#[derive(Debug, Clone)]
pub struct Decomposition {
    pub node: Node,
    /// Source letters outside brackets, e.g. "GHTKV" (X = alternative, Z = variant form).
    pub sources: String,
    /// The sequence carried the variation indicator 〾: it describes a variant, not the character.
    pub variant: bool,
}

/// A regional source, `--region` (G PRC, T Taiwan, J Japan, K Korea, H Hong Kong, V Vietnam...).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Region(pub char);

impl std::str::FromStr for Region {
    type Err = Error;
    fn from_str(s: &str) -> Result<Region> {
        let up = s.trim().to_ascii_uppercase();
        match up.as_str() {
            "G" | "T" | "J" | "K" | "H" | "V" | "P" | "M" | "U" | "S" | "B" => Ok(Region(up.chars().next().unwrap_or('G'))),
            _ => Err(Error::Usage(format!("unknown region '{s}' (expected one of G T J K H V P M U)"))),
        }
    }
}

impl Default for Region {
    fn default() -> Self {
        Region('G')
    }
}

#[derive(Debug, Default)]
pub struct IdsTable {
    entries: HashMap<char, Vec<Decomposition>>,
    fragments: HashMap<u16, Node>,
    /// Sequence text → the encoded character it describes (region-agnostic, first wins).
    by_sequence: HashMap<String, char>,
}

static BUILTIN_TEXT: &str = include_str!("../data/ids.txt");
/// BabelStone's replacement fragments for numbered components (see data/README.md).
static BUILTIN_FRAGMENTS: &str = include_str!("../data/ids-fragments.txt");
/// Components of one or two strokes (data/few-strokes.txt, from Unihan: see data/README.md).
static FEW_STROKES_TEXT: &str = include_str!("../data/few-strokes.txt");

/// The stroke count of a component of one or two strokes (十 2, 一 1, ⺀ 2, ㇒ 1), `None` for
/// every other character. Such a part in a layout's slot says where strokes go, not where a
/// component goes, and the planner wants the font's evidence before trusting it there
/// (`plan::Distrusted`).
pub fn few_strokes(c: char) -> Option<u8> {
    static TABLE: OnceLock<HashMap<char, u8>> = OnceLock::new();
    TABLE
        .get_or_init(|| {
            FEW_STROKES_TEXT
                .lines()
                .filter(|l| !l.starts_with('#'))
                .filter_map(|l| {
                    let mut f = l.split('\t').skip(1);
                    let c = f.next()?.chars().next()?;
                    Some((c, f.next()?.trim().parse().ok()?))
                })
                .collect()
        })
        .get(&c)
        .copied()
}

impl IdsTable {
    /// The embedded table, parsed once.
    pub fn builtin() -> &'static IdsTable {
        static TABLE: OnceLock<IdsTable> = OnceLock::new();
        TABLE.get_or_init(|| {
            let text = format!("{BUILTIN_TEXT}\n{BUILTIN_FRAGMENTS}");
            IdsTable::parse(&text, Path::new("<built-in ids.txt>")).expect("built-in table parses (checked by a test)")
        })
    }

    pub fn load(path: &Path) -> Result<IdsTable> {
        let bytes = std::fs::read(path).map_err(|source| Error::Io { path: path.to_path_buf(), source })?;
        let text = String::from_utf8(bytes).map_err(|e| Error::Ids {
            path: path.to_path_buf(),
            line: 0,
            message: format!("not UTF-8 ({e})"),
        })?;
        let t = IdsTable::parse(&text, path)?;
        if t.entries.is_empty() {
            return Err(Error::Ids { path: path.to_path_buf(), line: 0, message: "no IDS lines found".into() });
        }
        Ok(t)
    }

    /// Parses a table. Malformed sequences are errors with their line number: a user table with a
    /// typo should be fixed, not silently half-used.
    pub fn parse(text: &str, path: &Path) -> Result<IdsTable> {
        let err = |line: usize, message: String| Error::Ids { path: PathBuf::from(path), line, message };
        let mut table = IdsTable::default();
        let mut raw_fragments = Vec::new();
        for (i, line) in text.lines().enumerate() {
            let lineno = i + 1;
            let line = line.trim_end_matches('\r');
            if line.is_empty() || line.starts_with('#') || line.starts_with(';') {
                continue;
            }
            let mut fields = line.split('\t');
            let first = fields.next().unwrap_or("");
            if let Some(n) = first.strip_prefix('{').and_then(|s| s.strip_suffix('}')) {
                let n: u16 = n.parse().map_err(|_| err(lineno, format!("bad fragment number '{first}'")))?;
                let body = fields.next().ok_or_else(|| err(lineno, "fragment line without a sequence".into()))?;
                raw_fragments.push((lineno, n, body.trim().trim_start_matches('^').trim_end_matches('$').to_string()));
                continue;
            }
            let cp = first
                .strip_prefix("U+")
                .and_then(|h| u32::from_str_radix(h, 16).ok())
                .and_then(char::from_u32)
                .ok_or_else(|| err(lineno, format!("expected 'U+XXXX' at line start, found '{first}'")))?;
            let ch_field = fields.next().ok_or_else(|| err(lineno, "missing character column".into()))?;
            if !ch_field.starts_with(cp) {
                return Err(err(lineno, format!("character column '{ch_field}' does not match {first}")));
            }
            let mut decs = Vec::new();
            for field in fields {
                let field = field.trim();
                if field.is_empty() || field.starts_with('*') {
                    continue; // BabelStone appends '*' comments
                }
                let (seq, sources) = split_sources(field).ok_or_else(|| err(lineno, format!("malformed sequence '{field}'")))?;
                let (node, variant) = parse_sequence(seq).map_err(|m| err(lineno, format!("{m} in '{field}'")))?;
                decs.push(Decomposition { node, sources, variant });
            }
            table.entries.entry(cp).or_default().extend(decs);
        }
        for (lineno, n, body) in raw_fragments {
            let (node, _) = parse_sequence(&body).map_err(|m| err(lineno, format!("{m} in fragment {{{n}}}")))?;
            table.fragments.insert(n, node);
        }
        // Substitute fragments now, so that every consumer sees the same trees.
        if !table.fragments.is_empty() {
            let frags = table.fragments.clone();
            for decs in table.entries.values_mut() {
                for d in decs.iter_mut() {
                    d.node = substitute(&d.node, &frags, 0);
                }
            }
        }
        let mut keys: Vec<char> = table.entries.keys().copied().collect();
        keys.sort_unstable();
        for c in keys {
            for d in &table.entries[&c] {
                if !d.variant && matches!(d.node, Node::Op(..)) {
                    table.by_sequence.entry(d.node.to_string()).or_insert(c);
                }
            }
        }
        Ok(table)
    }

    pub fn len(&self) -> usize {
        self.entries.len()
    }
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Every character with at least one row, in code point order.
    pub fn chars(&self) -> Vec<char> {
        let mut v: Vec<char> = self.entries.keys().copied().collect();
        v.sort_unstable();
        v
    }

    pub fn get(&self, c: char) -> &[Decomposition] {
        self.entries.get(&c).map(|v| v.as_slice()).unwrap_or(&[])
    }

    /// The sequences to try for `c` in `region`, best first: rows whose sources include the region,
    /// then alternatives (X); if none of those exist, every row. Variant-only rows (〾) and atomic
    /// rows (the character itself) are never candidates.
    pub fn candidates(&self, c: char, region: Region) -> Vec<&Node> {
        let usable: Vec<&Decomposition> =
            self.get(c).iter().filter(|d| !d.variant && d.node != Node::Char(c)).collect();
        let mut out: Vec<&Node> = usable.iter().filter(|d| d.sources.contains(region.0)).map(|d| &d.node).collect();
        out.extend(usable.iter().filter(|d| d.sources.contains('X') && !d.sources.contains(region.0)).map(|d| &d.node));
        if out.is_empty() {
            out = usable.iter().map(|d| &d.node).collect();
        }
        out.dedup();
        out
    }

    /// Every character's first sequence in `region` ([`IdsTable::candidates`]), and whether a row
    /// of the region's own gives it (not an alternative or another region's row).
    pub(crate) fn first_candidates(&self, region: Region) -> Vec<(char, &Node, bool)> {
        self.entries
            .keys()
            .filter_map(|&c| {
                let n = *self.candidates(c, region).first()?;
                let own = self.get(c).iter().any(|d| &d.node == n && d.sources.contains(region.0));
                Some((c, n, own))
            })
            .collect()
    }

    /// The encoded character a (sub-)sequence describes, if any: lets `⿰亻⿱口木` use an encoded
    /// `⿱口木` instead of an unencoded intermediate glyph.
    pub(crate) fn char_for_sequence(&self, node: &Node) -> Option<char> {
        self.by_sequence.get(&node.to_string()).copied()
    }
}

fn substitute(node: &Node, frags: &HashMap<u16, Node>, depth: usize) -> Node {
    match node {
        Node::Unencoded(n) if depth < 8 => match frags.get(n) {
            Some(f) => substitute(f, frags, depth + 1),
            None => node.clone(),
        },
        Node::Op(idc, kids) => Node::Op(*idc, kids.iter().map(|k| substitute(k, frags, depth)).collect()),
        _ => node.clone(),
    }
}

/// `^⿰女子$(GHTJKPV)` → ("⿰女子", "GHTJKPV"). A bare sequence without `^$` is accepted too (user tables).
fn split_sources(field: &str) -> Option<(&str, String)> {
    let (seq, rest) = match field.strip_prefix('^') {
        Some(s) => {
            let end = s.find('$')?;
            (&s[..end], &s[end + 1..])
        }
        None => match field.find('(') {
            Some(p) => (&field[..p], &field[p..]),
            None => (field, ""),
        },
    };
    let mut sources = String::new();
    let mut depth = 0;
    for ch in rest.chars() {
        match ch {
            '[' => depth += 1,
            ']' => depth -= 1,
            '(' | ')' => {}
            c if depth == 0 && c.is_ascii_alphabetic() => sources.push(c),
            _ => {}
        }
    }
    Some((seq, sources))
}

/// Parses one sequence in prefix notation. Returns the tree and whether 〾 occurred.
pub(crate) fn parse_sequence(seq: &str) -> std::result::Result<(Node, bool), String> {
    let chars: Vec<char> = seq.chars().collect();
    let mut pos = 0;
    let mut variant = false;
    let node = parse_node(&chars, &mut pos, &mut variant, 0)?;
    if pos != chars.len() {
        return Err(format!("trailing characters after position {pos}"));
    }
    Ok((node, variant))
}

fn parse_node(chars: &[char], pos: &mut usize, variant: &mut bool, depth: usize) -> std::result::Result<Node, String> {
    if depth > 64 {
        return Err("sequence nested too deeply".into());
    }
    let Some(&c) = chars.get(*pos) else { return Err("sequence ends early".into()) };
    *pos += 1;
    if c == '\u{303E}' {
        *variant = true;
        return parse_node(chars, pos, variant, depth + 1);
    }
    if let Some(idc) = Idc::from_char(c) {
        let mut kids = Vec::with_capacity(idc.arity());
        for _ in 0..idc.arity() {
            kids.push(parse_node(chars, pos, variant, depth + 1)?);
        }
        return Ok(Node::Op(idc, kids));
    }
    match c {
        '{' => {
            let start = *pos;
            while chars.get(*pos).is_some_and(|c| c.is_ascii_digit()) {
                *pos += 1;
            }
            let digits: String = chars[start..*pos].iter().collect();
            if chars.get(*pos) != Some(&'}') || digits.is_empty() {
                return Err("malformed {n} component".into());
            }
            *pos += 1;
            digits.parse().map(Node::Unencoded).map_err(|_| "component number too large".into())
        }
        '？' | '?' => Ok(Node::Unknown),
        c if c.is_whitespace() || c == '^' || c == '$' || c == '(' || c == ')' => Err(format!("unexpected '{c}'")),
        // Variation selectors after a component do not change what it is for our purposes.
        c => {
            while chars.get(*pos).is_some_and(|v| ('\u{FE00}'..='\u{FE0F}').contains(v) || ('\u{E0100}'..='\u{E01EF}').contains(v)) {
                *pos += 1;
            }
            Ok(Node::Char(c))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn few_strokes_table() {
        let n: Vec<Option<u8>> = "一丨十了⺀⺆㇒口木".chars().map(few_strokes).collect();
        assert_eq!(n, vec![Some(1), Some(1), Some(2), Some(2), Some(2), Some(2), Some(1), None, None]);
        assert!(FEW_STROKES_TEXT.lines().filter(|l| !l.starts_with('#')).count() > 150);
    }

    #[test]
    fn parses_every_row_of_the_builtin_table() {
        let t = IdsTable::builtin();
        assert!(t.len() >= 101_996, "table has {} characters", t.len());
        let hao = t.candidates('好', Region('G'));
        assert_eq!(hao, vec![&Node::Op(Idc::LeftRight, vec![Node::Char('女'), Node::Char('子')])]);
        // 与: G row is ⿹{22}一, J row is ⿻{22}一, and data/ids-fragments.txt gives {22} = ⿺㇉一.
        assert_eq!(t.candidates('与', Region('J'))[0].to_string(), "⿻⿺㇉一一");
        assert!(t.candidates('与', Region('G'))[0].to_string().starts_with('⿹'));
        // 七 only has variant (〾) rows: nothing to build from.
        assert!(t.candidates('七', Region('G')).is_empty());
        assert_eq!(t.char_for_sequence(&Node::Op(Idc::LeftRight, vec![Node::Char('女'), Node::Char('子')])), Some('好'));
    }

    #[test]
    fn nested_and_three_part_sequences() {
        let (n, v) = parse_sequence("⿰亻⿳口木一").unwrap();
        assert!(!v);
        let Node::Op(Idc::LeftRight, kids) = n else { panic!() };
        assert_eq!(kids[0], Node::Char('亻'));
        assert!(matches!(&kids[1], Node::Op(Idc::TopMiddleBottom, k) if k.len() == 3));
        assert!(parse_sequence("⿰亻").is_err());
        assert!(parse_sequence("⿰亻木木").is_err());
        assert_eq!(parse_sequence("⿱{12}口").unwrap().0.to_string(), "⿱{12}口");
        assert!(parse_sequence("〾⿱鄕向").unwrap().1);
    }

    #[test]
    fn user_table_with_fragments_and_errors() {
        let text = "{7}\t⿱一口\nU+0001F600\t😀\t^⿰女{7}$(G)\n";
        // fragment defined → substituted
        let t = IdsTable::parse(text, Path::new("t.txt")).unwrap();
        assert_eq!(t.candidates('😀', Region('G'))[0].to_string(), "⿰女⿱一口");
        let bad = IdsTable::parse("U+597D\t好\t^⿰女$(G)\n", Path::new("bad.txt")).unwrap_err();
        assert!(bad.to_string().starts_with("bad.txt:1:"), "{bad}");
        let bad = IdsTable::parse("hello\n", Path::new("bad.txt")).unwrap_err();
        assert!(bad.to_string().contains("U+XXXX"), "{bad}");
    }
}

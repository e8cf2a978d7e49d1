//! The plan: which characters the font lacks and can build from its own glyphs, how, and in which
//! order, within the glyph budget.
//!
//! A character is buildable when one of its sequences resolves, recursively, to glyphs the font has
//! or that the plan builds earlier. Nested sub-sequences that describe an encoded character use that
//! character; the others become unencoded intermediate glyphs (shared between characters).
//! Items come out in dependency order: every part is built before the items that use it.

use std::collections::{BTreeMap, HashMap, HashSet};
use std::sync::Arc;

use rayon::prelude::*;
use serde::Serialize;
use skrifa::GlyphId;

use crate::check::FontFigures;
use crate::font::SourceFont;
use crate::ids::{IdsTable, Node, Region};
use crate::layout::{Enclosure, Idc, Layout};

/// The largest glyph count a font can have (maxp.numGlyphs is 16-bit).
pub const MAX_GLYPHS: usize = 65_535;

/// Where a part's glyph comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Source {
    /// A glyph of the source font.
    Existing(#[serde(serialize_with = "ser_gid")] GlyphId),
    /// An earlier item of the plan (index into `Plan::items`).
    Planned(usize),
    /// A part the font lacks but draws in its own characters, cut from them ([`CutParts`]): the
    /// one part of an item that draws it.
    Cut(CutKey),
}

/// A part the font has no glyph of, drawn as its own characters draw it in one slot: 𢦏 as the
/// outer group of 載 哉 栽 in a font without 𢦏, 氵 as the left group of 江 河 in a font without
/// 氵 (`HarvestPlacer::cut_parts`: the most typical of at least three agreeing characters
/// around or beside a part the font has).
#[derive(Debug, Clone)]
pub struct CutPart {
    /// The outline in font units, where its source draws it (an enclosure's outer part fills the em).
    pub outline: Arc<kurbo::BezPath>,
    /// The character it was cut from.
    pub from: char,
    /// How many of the font's characters drew it alike there.
    pub sources: usize,
}

/// A cut part: the part, and the layout and slot it was cut from. The cut is that part in that
/// slot only, and stands for the character itself where it is a wrapper's outer part
/// ([`WRAPPER_SHARE`]).
pub type CutKey = (char, Layout, usize);

/// The parts the font lacks that the plan draws by their cut ([`CutPart`]).
pub type CutParts = BTreeMap<CutKey, CutPart>;

fn ser_gid<S: serde::Serializer>(g: &GlyphId, s: S) -> std::result::Result<S::Ok, S::Error> {
    s.serialize_u32(g.to_u32())
}

#[derive(Debug, Clone, Serialize)]
pub struct PlanPart {
    /// The encoded character of the part, or `None` for an unencoded intermediate.
    pub ch: Option<char>,
    /// The part's sequence text (the character itself, or e.g. `⿱口木`).
    pub text: String,
    pub source: Source,
}

#[derive(Debug, Clone, Serialize)]
pub struct PlanItem {
    /// The character this glyph is mapped to; `None` for an unencoded intermediate glyph.
    pub target: Option<char>,
    /// The sequence this item realises, e.g. `⿰女子`.
    pub sequence: String,
    pub layout: Layout,
    pub parts: Vec<PlanPart>,
    /// Depth in the dependency graph: 1 when every part is an existing glyph.
    pub depth: usize,
}

impl PlanItem {
    /// The item that builds composition `c` from the glyphs the font has (the rebuild test, and
    /// `eval --three-part`, which give the sequence themselves).
    pub fn of_composition(c: &Composition, sequence: String) -> PlanItem {
        PlanItem {
            target: Some(c.ch),
            sequence,
            layout: c.layout,
            parts: c.parts.iter().map(|&(ch, gid)| PlanPart { ch: Some(ch), text: ch.to_string(), source: Source::Existing(gid) }).collect(),
            depth: 1,
        }
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct Skipped {
    pub ch: char,
    pub reason: String,
}

#[derive(Debug, Default, Serialize)]
pub struct Plan {
    pub items: Vec<PlanItem>,
    /// Requested characters that could not be built, with the reason.
    pub skipped: Vec<Skipped>,
    /// Buildable characters left out because the glyph budget (or --max-new) ran out.
    pub left_out: Vec<char>,
    /// Glyphs the font can still take: 65,535 − numGlyphs.
    pub budget: usize,
    /// Characters the font already has with an outline.
    pub existing_chars: usize,
    /// The rebuild test the plan was made with (`PlanOptions::distrusted`): the self-check also
    /// reads how well each part's slot rebuilds in this font.
    #[serde(skip)]
    pub rebuilds: Option<Arc<Distrusted>>,
    /// The outlines of the [`Source::Cut`] parts (`PlanOptions::cut`).
    #[serde(skip)]
    pub cut: Option<Arc<CutParts>>,
}

/// What to plan for.
#[derive(Debug, Clone, Default)]
pub struct PlanOptions {
    pub region: Region,
    /// Only these characters (their dependencies are built too). `None`: every character of the table.
    pub chars: Option<Vec<char>>,
    /// Only characters in these blocks (see `BLOCKS`, by short name like "URO", "A", "B").
    pub blocks: Option<Vec<String>>,
    /// Only characters of this set (`--standard`: a character standard's list), beside `blocks`.
    pub within: Option<Arc<HashSet<char>>>,
    /// At most this many new glyphs (= new characters; intermediates cost none).
    pub max_new: Option<usize>,
    /// Parts-in-slots this font's own characters are not rebuilt from (`crate::rebuild`).
    pub distrusted: Option<Arc<Distrusted>>,
    /// Characters another output of the run holds (the main font, for its companion): one
    /// needed as a part here is composed inline, unencoded. A fallback stack shows the other
    /// output's glyph, so a second would be dead weight (and listed twice in the report).
    pub elsewhere: Option<Arc<HashSet<char>>>,
    /// Parts the font lacks but draws around its own characters: a character among them is
    /// drawn as its cut, not composed, and its cut serves every character built on it.
    pub cut: Option<Arc<CutParts>>,
}

/// A part in one slot of a layout: 卜 as the lower part of ⿱ is `(NL02, 1, '卜')`.
pub type Slot = (Layout, usize, char);

/// Parts-in-slots the font's own characters are not rebuilt from (`crate::rebuild` measures
/// them): a sequence that puts such a part in such a slot is valid IDS that this font does not
/// draw the way its layout says (斗 ⿽十⺀, 月 ⿵⺆二, 占 ⿱⺊口: strokes that cross or touch), so
/// its glyph would be another shape. The plan tries the character's other sequences first and
/// skips the character, counted with the reason, when it has none: a wrong glyph is worse than
/// none.
#[derive(Debug, Clone, Default)]
pub struct Distrusted {
    /// Slot → (median chamfer of its rebuilds, % of the em; rebuilds measured).
    pub slots: HashMap<Slot, (f64, usize)>,
    /// The median chamfer of all the font's rebuilds, % of the em (what "far" is measured against).
    pub font_median: f64,
    /// Every slot with at least `rebuild::MIN_REBUILDS` rebuilds → (median chamfer, % of the em;
    /// rebuilds): how well the font's own characters with that part there are rebuilt.
    pub rebuilt: HashMap<Slot, (f64, usize)>,
    /// The font had enough compositions for its slots to be judged (`rebuild::MIN_COMPOSITIONS`).
    /// Only then does a part of one or two strokes need a judged slot ([`Distrusted::why`]).
    pub judged: bool,
    /// The median ink of the font's own characters (the self-check's measure, `check::FontFigures`).
    pub figures: FontFigures,
}

impl Distrusted {
    /// How much worse than the font's median rebuild the slots of a glyph's parts rebuild: the
    /// mean of their median rebuild errors minus the font's median, % of the em (a part without
    /// enough rebuilds, an intermediate or a rare slot, counts as the font's median). Relative to
    /// the font: a kai design is rebuilt further off everywhere, and flagging what is off for its
    /// font keeps the share flagged alike across fonts.
    pub fn slot_error(&self, layout: Layout, parts: &[Option<char>]) -> f64 {
        let sum: f64 = parts.iter().enumerate().map(|(k, c)| c.and_then(|c| self.rebuilt.get(&(layout, k, c))).map_or(self.font_median, |v| v.0)).sum();
        sum / parts.len().max(1) as f64 - self.font_median
    }

    /// Why a sequence of `layout` with these operands is distrusted, if it is: a part in a slot
    /// whose rebuilds are far off, or, in a character's own sequence (`top`), a part that says
    /// where strokes go in a slot the font has too few characters with to judge (not in
    /// [`Distrusted::rebuilt`]). A part says where strokes go when it is a single stroke (一 丨 𠄌
    /// ⺄) or when every part of the sequence has one or two strokes (`ids::few_strokes`): 斗
    /// ⿽十⺀, 月 ⿵⺆二, 孒 ⿰了一, 丩 ⿰𠄌丨, 引 ⿰弓丨 describe strokes that cross or touch, and a
    /// pattern no other character of the font shares is most often a basic character drawn as one
    /// shape. Intermediates (a missing component built for another character) are not held to it:
    /// a small font that lacks 糹 or 罒 builds them that way for thousands of characters.
    fn why(&self, layout: Layout, kids: &[Node], top: bool) -> Option<String> {
        // The stroke parts matter only in a character's own sequence, in a judged font.
        let strokes = if top && self.judged {
            stroke_parts(&kids.iter().map(|n| if let Node::Char(c) = n { Some(*c) } else { None }).collect::<Vec<_>>())
        } else {
            vec![None; kids.len()]
        };
        kids.iter().enumerate().find_map(|(k, n)| {
            let Node::Char(c) = n else { return None };
            if let Some((median, count)) = self.slots.get(&(layout, k, *c)) {
                return Some(format!(
                    "{c} as part {} of {} is distrusted: the font's own {count} characters with it there rebuild {median:.1} % of the em off (median; the font's median is {:.1} %)",
                    k + 1,
                    layout.code(),
                    self.font_median
                ));
            }
            let strokes = strokes[k]?;
            if self.rebuilt.contains_key(&(layout, k, *c)) {
                return None;
            }
            Some(format!(
                "{c} as part {} of {} is unproven: the sequence names strokes ({}), and too few of the font's own characters have {c} there to judge it",
                k + 1,
                layout.code(),
                if strokes == 1 { format!("{c} is a single stroke") } else { "every part has one or two strokes".into() },
            ))
        })
    }
}

/// CJK unified ideograph blocks, in the documented priority order: when the budget runs out, earlier
/// blocks win (URO, then Extension A, B, C, ... in letter order), and within a block, lower code
/// points.
pub const BLOCKS: &[(&str, &str, u32, u32)] = &[
    ("URO", "CJK Unified Ideographs", 0x4E00, 0x9FFF),
    ("A", "CJK Extension A", 0x3400, 0x4DBF),
    ("B", "CJK Extension B", 0x20000, 0x2A6DF),
    ("C", "CJK Extension C", 0x2A700, 0x2B73F),
    ("D", "CJK Extension D", 0x2B740, 0x2B81F),
    ("E", "CJK Extension E", 0x2B820, 0x2CEAF),
    ("F", "CJK Extension F", 0x2CEB0, 0x2EBEF),
    ("G", "CJK Extension G", 0x30000, 0x3134F),
    ("H", "CJK Extension H", 0x31350, 0x323AF),
    ("I", "CJK Extension I", 0x2EBF0, 0x2EE5F),
    ("J", "CJK Extension J", 0x323B0, 0x3347F),
];

/// Short block name of a code point ("URO", "A", ...; "other" outside the unified blocks).
pub fn block_of(c: char) -> &'static str {
    let cp = c as u32;
    BLOCKS.iter().find(|b| (b.2..=b.3).contains(&cp)).map(|b| b.0).unwrap_or("other")
}

fn block_rank(c: char) -> usize {
    let cp = c as u32;
    BLOCKS.iter().position(|b| (b.2..=b.3).contains(&cp)).unwrap_or(BLOCKS.len())
}

/// Characters the font has with a non-empty outline (some fonts map code points to empty glyphs,
/// which must count as missing).
pub fn inked_chars(font: &SourceFont) -> BTreeMap<char, GlyphId> {
    let cmap: Vec<(u32, GlyphId)> = font.cmap().into_iter().collect();
    cmap.par_iter()
        .filter_map(|&(cp, gid)| {
            let c = char::from_u32(cp)?;
            if gid.to_u32() == 0 {
                return None;
            }
            let p = font.outline(gid).ok()?;
            (!p.elements().is_empty()).then_some((c, gid))
        })
        .collect()
}

/// A character the font already has together with one single-level decomposition whose parts it
/// also has: training data for CAR, statistics for the geometric placer, held-out sets for eval.
#[derive(Debug, Clone)]
pub struct Composition {
    pub ch: char,
    pub gid: GlyphId,
    pub layout: Layout,
    pub parts: Vec<(char, GlyphId)>,
}

/// The font's side-by-side compositions one of whose parts it composes the same way, as
/// three-part compositions of the leaves: 湖 ⿰氵胡 with 胡 ⿰古月 → 湖 ⿲氵古月 (the first part that
/// works, left or top first). A font has tens of characters whose own sequence is ⿲ or ⿳ and
/// hundreds drawn in three columns or rows: the placers learn the three-part slots from these
/// too, and `eval --three-part` measures the three-part path on them.
///
/// With `strokes` false, readings whose sequence or split part names strokes (宀 ⿱丶冖 in 字, 土
/// ⿱十一 in 垔, 𠮦 ⿱召乙: [`names_strokes`]) are left out: they are not three-part characters,
/// and completion does not compose such sequences as written (`Distrusted::why`). Eval measures
/// without them; the placers are fitted with them, since where their strokes sit still tells
/// where the rows and columns of the font's three-part characters are (left out of the fitting
/// too, the development fonts' ⿳ rows fell: Noto Serif CJK SC 0.367 → 0.341 IoU, TW-Kai 0.351
/// → 0.329).
pub fn three_part_compositions(comps: &[Composition], strokes: bool) -> Vec<Composition> {
    let components = |c: &&Composition| strokes || !names_strokes(&c.parts.iter().map(|p| p.0).collect::<Vec<_>>());
    let by_char: HashMap<char, &Composition> = comps.iter().filter(components).map(|c| (c.ch, c)).collect();
    comps
        .iter()
        .filter(components)
        .filter_map(|c| {
            let three = match c.layout {
                Layout::LeftRight => Layout::LeftMiddleRight,
                Layout::TopBottom => Layout::TopMiddleBottom,
                _ => return None,
            };
            if c.parts.len() != 2 {
                return None;
            }
            (0..2).find_map(|k| {
                let d = by_char.get(&c.parts[k].0).filter(|d| d.layout == c.layout && d.parts.len() == 2)?;
                let parts = if k == 0 { vec![d.parts[0], d.parts[1], c.parts[1]] } else { vec![c.parts[0], d.parts[0], d.parts[1]] };
                Some(Composition { ch: c.ch, gid: c.gid, layout: three, parts })
            })
        })
        .collect()
}

/// Per part of a sequence (`None` for a nested sequence), its stroke count when it says where
/// strokes go rather than where a component goes: a single stroke (一 丨 丶 ⺄), or any part when
/// every part has one or two strokes (十 ⺀, 了 一): `ids::few_strokes`.
fn stroke_parts(parts: &[Option<char>]) -> Vec<Option<u8>> {
    let counts: Vec<Option<u8>> = parts.iter().map(|c| c.and_then(crate::ids::few_strokes)).collect();
    let all_small = counts.iter().all(Option::is_some);
    counts.into_iter().map(|n| n.filter(|&s| s == 1 || all_small)).collect()
}

/// Whether a sequence with these parts names strokes rather than components ([`stroke_parts`]).
pub fn names_strokes(parts: &[char]) -> bool {
    stroke_parts(&parts.iter().copied().map(Some).collect::<Vec<_>>()).iter().any(Option::is_some)
}

impl PlanItem {
    /// Whether the item's parts name strokes rather than components ([`stroke_parts`]; a nested
    /// part is a component): 犬's ⿽大丶, 礻's ⿸⿹丅丿丨. Such strokes touch or cross where the
    /// designer draws them.
    pub fn names_strokes(&self) -> bool {
        stroke_parts(&self.parts.iter().map(|p| p.ch).collect::<Vec<_>>()).iter().any(Option::is_some)
    }
}

/// Every composition the font has (first usable candidate sequence per character), in code point order.
pub fn font_compositions(font: &SourceFont, table: &IdsTable, region: Region) -> Vec<Composition> {
    compositions_in(&inked_chars(font), table, region)
}

/// Radical forms that are their full character drawn narrow or short, the same strokes with the
/// last one turned: 糹 (⿰糹工 紅) is 糸 at the left, 釒 金, 飠 食, 牜 牛, 𤣩 王 (玉 at the left
/// is drawn as 王), 訁 言, 𥫗 竹 on top. A font that lacks the form but has the full character
/// draws it as a part from the full character's glyph: its own characters with the form become
/// compositions the placers learn from (TW-Kai lacks 𤣩 but has 琅 ⿰𤣩良; AR PL KaitiM Big5
/// lacks all seven but has 紅 銅 飯 物 球 語 笑), and new ones are built (Smiley Sans lacks
/// them all; without this, 釒 alone kept 2,055 characters out, and 糹 was built from
/// ⿱幺⿲丶丶丶, three dots that a left slot squeezes into three bars). Not the forms whose
/// strokes differ from the full character's (扌 手, 氵 水, 亻 人, 衤 衣), nor 𧾷 (足's last
/// stroke sweeps: KaitiM's held-out ⿰𧾷X rebuilt from 足 were a third over 2 % of the em; the
/// table builds 𧾷 as ⿱口止) or 𠆢 (人 as a roof: too few characters use it unnested to judge).
/// The form itself, asked for as a character, is still built from its own sequence.
const FULL_FORMS: &[(char, char)] = &[('糹', '糸'), ('釒', '金'), ('飠', '食'), ('牜', '牛'), ('𤣩', '王'), ('訁', '言'), ('𥫗', '竹')];

/// The glyph a part is drawn with: the font's own, else that of its full form ([`FULL_FORMS`]).
fn part_glyph(have: &BTreeMap<char, GlyphId>, c: char) -> Option<GlyphId> {
    have.get(&c).copied().or_else(|| FULL_FORMS.iter().find(|&&(f, _)| f == c).and_then(|(_, full)| have.get(full).copied()))
}

/// `font_compositions` over an already computed `inked_chars` map.
pub fn compositions_in(have: &BTreeMap<char, GlyphId>, table: &IdsTable, region: Region) -> Vec<Composition> {
    let mut out = Vec::new();
    for (&ch, &gid) in have {
        for node in table.candidates(ch, region) {
            let Node::Op(idc, kids) = node else { continue };
            let Some(layout) = idc.layout() else { continue };
            if let Some(parts) = parts_of(have, ch, kids) {
                out.push(Composition { ch, gid, layout, parts });
                break;
            }
        }
    }
    out
}

/// The glyphs of a sequence's parts (`kids`) for character `ch` when the font has every one
/// ([`part_glyph`]), each a character other than `ch`.
fn parts_of(have: &BTreeMap<char, GlyphId>, ch: char, kids: &[Node]) -> Option<Vec<(char, GlyphId)>> {
    kids.iter()
        .map(|k| match k {
            Node::Char(c) if *c != ch => part_glyph(have, *c).map(|g| (*c, g)),
            _ => None,
        })
        .collect()
}

/// The font's two-part characters around or beside a part it has whose other part it lacks
/// (載 ⿹𢦏車 in a font without 𢦏, 江 ⿰氵工 in one without 氵), by their first such sequence,
/// for characters that are no composition ([`compositions_in`]); the lacking part's glyph is
/// `GlyphId::NOTDEF` (it has none), and it is one character, not a single stroke. The harvest
/// placer takes that part's forms in that slot from them, and its cut (`CutPart`,
/// `HarvestPlacer::from_compositions_lacking`); no other placer sees them.
pub fn lacking_compositions(have: &BTreeMap<char, GlyphId>, table: &IdsTable, region: Region) -> Vec<Composition> {
    let mut out = Vec::new();
    'chars: for (&ch, &gid) in have {
        let mut found = None;
        for node in table.candidates(ch, region) {
            let Node::Op(idc, kids) = node else { continue };
            let Some(layout) = idc.layout() else { continue };
            if parts_of(have, ch, kids).is_some() {
                continue 'chars; // a composition
            }
            let [Node::Char(a), Node::Char(b)] = kids.as_slice() else { continue };
            if found.is_some() || *a == ch || *b == ch {
                continue;
            }
            let parts = match (part_glyph(have, *a), part_glyph(have, *b)) {
                (None, Some(g)) if !is_stroke(*a) => vec![(*a, GlyphId::NOTDEF), (*b, g)],
                (Some(g), None) if !is_stroke(*b) => vec![(*a, g), (*b, GlyphId::NOTDEF)],
                _ => continue,
            };
            found = Some(Composition { ch, gid, layout, parts });
        }
        out.extend(found);
    }
    out
}

/// Resolution state of a character.
#[derive(Clone)]
enum State {
    InProgress,
    Done(Option<Resolved>, Option<String>),
}

/// How a character or sequence is obtained: an existing glyph or an arena entry.
#[derive(Clone, Copy, Debug)]
enum Resolved {
    Glyph(GlyphId),
    Build(usize),
    /// A [`CutPart`].
    Cut(CutKey),
}

/// A tentative item, before budget selection.
struct Entry {
    target: Option<char>,
    sequence: String,
    layout: Layout,
    parts: Vec<(Option<char>, String, Resolved)>,
}

struct Resolver<'a> {
    table: &'a IdsTable,
    region: Region,
    have: &'a BTreeMap<char, GlyphId>,
    /// Sequences that are the first of several characters, and the one character each is kept
    /// for ([`sequence_owners`]).
    owners: HashMap<String, char>,
    states: HashMap<char, State>,
    arena: Vec<Entry>,
    /// Unencoded intermediate sequences, shared by every character that uses them, with the
    /// reason of those that cannot be built.
    intermediates: HashMap<String, std::result::Result<Resolved, String>>,
    distrusted: Option<&'a Distrusted>,
    cut: Option<&'a CutParts>,
    /// The cut parts whose cut stands for the character itself, and that cut ([`wrappers`]).
    alone: HashMap<char, CutKey>,
    /// The unencoded entries of the other cuts ([`Resolver::cut_slot`]).
    cut_entries: HashMap<CutKey, usize>,
}

/// Over this share of a part's uses in the table (all rows) being the outer part of an
/// enclosure, the part is a wrapper — 辶 疒 广 廴 門 囗 𢦏 — and its cut from the font's
/// enclosures stands for the character itself (`plan::CutPart`). A part used in other slots
/// as well is drawn alone in other proportions than around another part: the cut of 光 or 見
/// from ⿺光X / ⿺見X is squeezed with a long tail, of 鹿 from ⿸鹿X short of its 比, of 𠂇 from
/// ⿸𠂇X a wide ナ. `eval --cut-parts` on the development fonts (Noto Serif CJK SC, TW-Kai;
/// every part they have that three of their enclosures are cut around, 50 and 46), opened:
/// the cuts of parts over 0.85 read as the character (门 鬥 門 囗 匚 廴 辶 厂 厃 疒 广 勹 𢦏
/// 𠘨, and 走 虍 尸 尣 in their wrapping proportions), those under it mostly not (冂 and 凵
/// read). See docs/results.md, "Parts the font lacks, drawn by their cut".
pub const WRAPPER_SHARE: f64 = 0.85;

/// The cut parts that are wrappers ([`WRAPPER_SHARE`]), by their uses in every row of `table`,
/// each with the cut that stands for it: of the enclosure most of the font's characters draw it
/// around.
fn wrappers(table: &IdsTable, cut: Option<&CutParts>) -> HashMap<char, CutKey> {
    let Some(all) = cut.filter(|k| !k.is_empty()) else { return HashMap::new() };
    let mut outer: HashMap<char, (CutKey, usize)> = HashMap::new();
    for (&key, p) in all {
        if matches!(key.1, Layout::Enclosed(_)) && key.2 == 0 && outer.get(&key.0).is_none_or(|o| o.1 < p.sources) {
            outer.insert(key.0, (key, p.sources));
        }
    }
    let cut: HashMap<char, CutKey> = outer.into_iter().map(|(c, (k, _))| (c, k)).collect();
    // (as an enclosure's outer part, in any other slot) per cut part.
    let mut uses: HashMap<char, (usize, usize)> = HashMap::new();
    fn walk(n: &Node, cut: &HashMap<char, CutKey>, uses: &mut HashMap<char, (usize, usize)>) {
        if let Node::Op(idc, kids) = n {
            let enclosure = matches!(idc.layout(), Some(Layout::Enclosed(_)));
            for (k, kid) in kids.iter().enumerate() {
                if let Node::Char(x) = kid
                    && cut.contains_key(x)
                {
                    let u = uses.entry(*x).or_default();
                    if enclosure && k == 0 { u.0 += 1 } else { u.1 += 1 }
                }
                walk(kid, cut, uses);
            }
        }
    }
    for c in table.chars() {
        for d in table.get(c) {
            walk(&d.node, &cut, &mut uses);
        }
    }
    uses.into_iter().filter(|(_, (o, t))| *o as f64 >= WRAPPER_SHARE * (o + t) as f64).map(|(c, _)| (c, cut[&c])).collect()
}

/// Two encoded characters are never drawn alike (Unicode encodes a character apart from another
/// only where they differ), but the table gives some of them the same first sequence: 𠄞 (上 of
/// old) and 二 are both ⿱一一, 𠔊 and 兵 ⿱丘八, 𨐋 and 辛 ⿱立十. Built from it, the one would be
/// drawn as the other, and read as it. Each such sequence is kept for one character: one the font
/// has, else one whose own region's row gives it, else the first in the plan's order (common
/// blocks first); the others try their next sequence or are skipped and counted.
fn sequence_owners(table: &IdsTable, region: Region, have: &BTreeMap<char, GlyphId>) -> HashMap<String, char> {
    let mut by_seq: HashMap<String, Vec<(char, bool)>> = HashMap::new();
    for (c, n, own) in table.first_candidates(region) {
        by_seq.entry(n.to_string()).or_default().push((c, own));
    }
    by_seq
        .into_iter()
        .filter(|(_, v)| v.len() > 1)
        .filter_map(|(s, v)| v.into_iter().min_by_key(|&(c, own)| (!have.contains_key(&c), !own, block_rank(c), c as u32)).map(|(c, _)| (s, c)))
        .collect()
}

/// Single strokes as components (the CJK Strokes block and the dot/hook radicals 丶 丿 乀 乁 亅):
/// a sequence such as 由 ⿱㇒田 or 卞 ⿱丶下 is valid IDS but names strokes, not the parts the
/// character is drawn with; composed, the stroke lands where no designer puts it. 一 and 丨 are
/// real components (百 ⿱一白) and are not counted.
fn is_stroke(c: char) -> bool {
    matches!(c as u32, 0x31C0..=0x31EF) || matches!(c, '丶' | '丿' | '乀' | '乁' | '亅')
}

/// ⿸(⿸A B)C → ⿸A⿱BC: an upper-left enclosure whose outer part is itself one around other
/// ink (麻 = ⿸广林 in 麾 ⿸麻毛, 厭 = ⿸厂猒 in 㱘 ⿸厭止) is drawn with that ink and the new inner
/// part stacked inside the outer stroke; placing C inside the whole outer part lays it on B (the
/// overlap the self-check sees in ⿸麻X on every font). Only the outer part's first sequence, and
/// only ⿸: on the development fonts (held-out ⿸ rows, IoU / chamfer / share over 2 % of the em)
/// Noto Serif CJK SC 0.558 / 0.724 / 2.38 % → 0.565 / 0.703 / 2.38 %, TW-Kai 0.342 / 1.215 /
/// 35.97 % → 0.349 / 1.186 / 31.65 % (⿸麻X −0.3 to −0.8 px); the same for ⿵ changed one
/// character, 威 ⿵戌女 → ⿵戊⿱一女, 0.9 px further off.
fn regrouped(table: &IdsTable, region: Region, node: &Node) -> Option<Node> {
    let Node::Op(Idc::SurroundUpperLeft, kids) = node else { return None };
    let [Node::Char(outer), inner] = kids.as_slice() else { return None };
    let Node::Op(Idc::SurroundUpperLeft, okids) = table.candidates(*outer, region).into_iter().next()? else { return None };
    let [a, b] = okids.as_slice() else { return None };
    Some(Node::Op(Idc::SurroundUpperLeft, vec![a.clone(), Node::Op(Idc::TopBottom, vec![b.clone(), inner.clone()])]))
}

/// Whether an enclosure `e` around an outer part composed as `outer` (its layout; `last_own`:
/// its last part is a glyph of the font) has a room the font draws: an upper-left enclosure
/// around a stack whose bottom part the font has (屵 ⿱山厂, 𠩺 ⿱⿰未攵厂, 戸 ⿱一尸) is that
/// part's, the enclosing one. Any other outer part composed in the run has no room a designer
/// drew (`compose::MAX_COMPOSED_OUTER_OVERLAP`).
pub(crate) fn room_of_own_part(e: Enclosure, outer: Layout, last_own: bool) -> bool {
    e == Enclosure::UpperLeft && outer == Layout::TopBottom && last_own
}

/// Whether a top-level sequence has a single-stroke part.
fn has_stroke_part(node: &Node) -> bool {
    match node {
        Node::Op(_, kids) => kids.iter().any(|k| matches!(k, Node::Char(x) if is_stroke(*x))),
        _ => false,
    }
}

impl Resolver<'_> {
    /// The character an arena entry would be drawn as: the owner of its sequence when that is
    /// another character ([`sequence_owners`]).
    fn drawn_as(&self, e: usize) -> Option<char> {
        let entry = &self.arena[e];
        self.owners.get(&entry.sequence).copied().filter(|&o| entry.target.is_some_and(|t| t != o))
    }

    /// Whether `node` is an enclosure whose outer part the font does not have: it would be
    /// composed in the run (an intermediate, or a character the font lacks), with no room a
    /// designer drew ([`room_of_own_part`]; `compose::MAX_COMPOSED_OUTER_OVERLAP`).
    fn composed_outer(&self, node: &Node) -> bool {
        let Node::Op(idc, kids) = node else { return false };
        let Some(Layout::Enclosed(e)) = idc.layout() else { return false };
        let outer = match kids.first() {
            Some(Node::Char(x)) if part_glyph(self.have, *x).is_none() && !self.is_cut((*x, Layout::Enclosed(e), 0)) => self.table.candidates(*x, self.region).first().map(|n| (*n).clone()),
            Some(k @ Node::Op(..)) if self.table.char_for_sequence(k).and_then(|c| part_glyph(self.have, c)).is_none() => Some(k.clone()),
            _ => return false,
        };
        // How the outer part would be composed: its first sequence.
        !matches!(outer, Some(Node::Op(oidc, okids)) if oidc.layout().is_some_and(|l| room_of_own_part(e, l, matches!(okids.last(), Some(Node::Char(b)) if part_glyph(self.have, *b).is_some()))))
    }

    /// Whether the plan draws a part by its cut in a slot ([`Resolver::cut_slot`]).
    fn is_cut(&self, key: CutKey) -> bool {
        self.cut.is_some_and(|k| k.contains_key(&key))
    }

    /// The entry drawing part `x` in `slot` of `layout` by its cut from there: the character
    /// itself where its cut stands for it ([`wrappers`]), else an unencoded entry of the cut (户
    /// of ⿸户X in a font without 户, 氵 of ⿰氵X in one without 氵: the part as the font draws it
    /// in that slot, not alone).
    fn cut_slot(&mut self, x: char, layout: Layout, slot: usize) -> Option<Resolved> {
        let key = (x, layout, slot);
        if !self.is_cut(key) {
            return None;
        }
        if self.alone.get(&x) == Some(&key) {
            return self.resolve_char(x).0;
        }
        if let Some(&e) = self.cut_entries.get(&key) {
            return Some(Resolved::Build(e));
        }
        let r = self.push(None, x.to_string(), Layout::Single, vec![(Some(x), x.to_string(), Resolved::Cut(key))]);
        if let Resolved::Build(e) = r {
            self.cut_entries.insert(key, e);
        }
        Some(r)
    }

    fn resolve_char(&mut self, c: char) -> (Option<Resolved>, Option<String>) {
        if let Some(&g) = self.have.get(&c) {
            return (Some(Resolved::Glyph(g)), None);
        }
        match self.states.get(&c) {
            Some(State::InProgress) => return (None, Some("cyclic decomposition".into())),
            Some(State::Done(r, why)) => return (*r, why.clone()),
            None => {}
        }
        // A part the font draws around its own characters is drawn as they draw it, before any
        // sequence: a composition of it is a placer's guess at what the font shows (TW-Kai's 𢦏
        // ⿽戈十 against the 𢦏 of its 載 哉 栽), and many such parts have none (户 ⿱丶尸, 𠂇
        // ⿻一丿: single strokes).
        if let Some(&key) = self.alone.get(&c) {
            let r = self.push(Some(c), c.to_string(), Layout::Single, vec![(Some(c), c.to_string(), Resolved::Cut(key))]);
            self.states.insert(c, State::Done(Some(r), None));
            return (Some(r), None);
        }
        self.states.insert(c, State::InProgress);
        let mut candidates: Vec<Node> = self.table.candidates(c, self.region).into_iter().cloned().collect();
        // A sequence with a single-stroke part is not used ([`is_stroke`]): a character that has
        // only such sequences is skipped and counted, since a wrong glyph is worse than none.
        // Chosen on the development fonts (held-out, default placer, share over 4 % / 2 % of the
        // em): Noto Serif CJK SC 0.64 → 0.32 % / 4.99 → 4.53 % (26 of 4,350 skipped), TW-Kai
        // 0.48 → 0.43 % / 21.34 → 21.25 % (7 of 3,932); docs/results.md, "The tail".
        let stroke_only = !candidates.is_empty() && candidates.iter().all(has_stroke_part);
        candidates.retain(|n| !has_stroke_part(n));
        if stroke_only {
            let why = format!("{}: a single-stroke part (the sequence names strokes, not the parts the character is drawn with)", self.table.candidates(c, self.region)[0]);
            self.states.insert(c, State::Done(None, Some(why.clone())));
            return (None, Some(why));
        }
        // An upper-left enclosure whose outer part encloses ink of its own is tried regrouped
        // first ([`regrouped`]); the sequence as written stays the next candidate.
        let regroup: Vec<(usize, Node)> = candidates.iter().enumerate().filter_map(|(i, n)| regrouped(self.table, self.region, n).map(|r| (i, r))).collect();
        for (i, r) in regroup.into_iter().rev() {
            candidates.insert(i, r);
        }
        // An enclosure around a part the font lacks is drawn around a part composed here, whose
        // room no glyph of the font shows (`compose::MAX_COMPOSED_OUTER_OVERLAP`): the character's
        // other sequences — another region's rows too, not variants — are tried first.
        if candidates.iter().any(|n| self.composed_outer(n)) {
            for d in self.table.get(c) {
                let regional = d.sources.chars().any(|s| s.is_ascii_uppercase() && !matches!(s, 'X' | 'Z'));
                if regional && !d.variant && d.node != Node::Char(c) && !has_stroke_part(&d.node) && !candidates.contains(&d.node) {
                    candidates.push(d.node.clone());
                }
            }
            candidates.sort_by_key(|n| self.composed_outer(n));
        }
        let mut reason = if candidates.is_empty() {
            if self.table.get(c).is_empty() { "no decomposition in the table".to_string() } else { "atomic or variant-only decomposition".to_string() }
        } else {
            String::new()
        };
        let mut result = None;
        for node in &candidates {
            match self.resolve_top(c, node) {
                Ok(r) => {
                    result = Some(r);
                    break;
                }
                Err(why) => {
                    if reason.is_empty() {
                        reason = format!("{node}: {why}");
                    }
                }
            }
        }
        let why = if result.is_some() { None } else { Some(reason) };
        self.states.insert(c, State::Done(result, why.clone()));
        (result, why)
    }

    /// Resolves a character's own top-level sequence into a new arena entry mapped to `c`.
    fn resolve_top(&mut self, c: char, node: &Node) -> std::result::Result<Resolved, String> {
        match node {
            // NL00: the sequence is another single character.
            Node::Char(other) => {
                let r = self.part(*other)?;
                Ok(self.push(Some(c), node.to_string(), Layout::Single, vec![(Some(*other), other.to_string(), r)]))
            }
            Node::Op(idc, kids) => self.op(c, Some(c), node.to_string(), *idc, kids),
            Node::Unencoded(n) => Err(format!("unencoded component {{{n}}}")),
            Node::Unknown => Err("unrepresentable component".into()),
        }
    }

    fn parts(&mut self, c: char, layout: Layout, kids: &[Node]) -> std::result::Result<Vec<(Option<char>, String, Resolved)>, String> {
        let mut parts = Vec::with_capacity(kids.len());
        for (slot, k) in kids.iter().enumerate() {
            let (ch, r) = match k {
                Node::Char(x) if *x == c => return Err("the character contains itself".into()),
                Node::Char(x) => match self.cut_slot(*x, layout, slot) {
                    Some(r) => (Some(*x), r),
                    None => (Some(*x), self.part(*x)?),
                },
                Node::Op(..) => match self.table.char_for_sequence(k).filter(|&e| e != c) {
                    Some(e) => (Some(e), self.part(e)?),
                    None => (None, self.intermediate(c, k)?),
                },
                Node::Unencoded(n) => return Err(format!("unencoded component {{{n}}}")),
                Node::Unknown => return Err("unrepresentable component".into()),
            };
            parts.push((ch, k.to_string(), r));
        }
        Ok(parts)
    }

    fn part(&mut self, x: char) -> std::result::Result<Resolved, String> {
        if let Some(g) = part_glyph(self.have, x) {
            return Ok(Resolved::Glyph(g));
        }
        match self.resolve_char(x) {
            (Some(r), _) => Ok(r),
            (None, why) => Err(format!("part {x} is missing ({})", why.unwrap_or_default())),
        }
    }

    fn intermediate(&mut self, c: char, node: &Node) -> std::result::Result<Resolved, String> {
        let key = node.to_string();
        if let Some(r) = self.intermediates.get(&key) {
            return r.clone();
        }
        let Node::Op(idc, kids) = node else { unreachable!("intermediates are IDC nodes") };
        let r = self.op(c, None, key.clone(), *idc, kids);
        self.intermediates.insert(key, r.clone());
        r
    }

    /// One IDC node of character `c` as an arena entry mapped to `target` (an intermediate when
    /// `None`). An error when its layout is not buildable, when it puts a part in a slot the font
    /// is not rebuilt from ([`Distrusted`]: the character's next sequence is tried), or when a
    /// part cannot be resolved.
    fn op(&mut self, c: char, target: Option<char>, sequence: String, idc: Idc, kids: &[Node]) -> std::result::Result<Resolved, String> {
        let layout = idc.layout().ok_or_else(|| format!("{} layout is not buildable", idc.to_char()))?;
        if let Some(why) = self.distrusted.and_then(|d| d.why(layout, kids, target.is_some())) {
            return Err(why);
        }
        let parts = self.parts(c, layout, kids)?;
        Ok(self.push(target, sequence, layout, parts))
    }

    fn push(&mut self, target: Option<char>, sequence: String, layout: Layout, parts: Vec<(Option<char>, String, Resolved)>) -> Resolved {
        self.arena.push(Entry { target, sequence, layout, parts });
        Resolved::Build(self.arena.len() - 1)
    }
}

/// Plans the completion of `font`.
pub fn plan(font: &SourceFont, table: &IdsTable, opts: &PlanOptions) -> crate::Result<Plan> {
    let have = inked_chars(font);
    plan_with(&have, font.num_glyphs as usize, table, opts)
}

/// `plan` over an already computed `inked_chars` map and glyph count.
pub fn plan_with(have: &BTreeMap<char, GlyphId>, num_glyphs: usize, table: &IdsTable, opts: &PlanOptions) -> crate::Result<Plan> {
    if let Some(blocks) = &opts.blocks {
        for b in blocks {
            if !BLOCKS.iter().any(|x| x.0.eq_ignore_ascii_case(b)) {
                let names: Vec<&str> = BLOCKS.iter().map(|x| x.0).collect();
                return Err(crate::Error::Usage(format!("unknown block '{b}' (expected one of {})", names.join(" "))));
            }
        }
    }
    let in_blocks = |c: char| match &opts.blocks {
        None => true,
        Some(bs) => bs.iter().any(|b| b.eq_ignore_ascii_case(block_of(c))),
    };
    // Targets in priority order.
    let mut targets: Vec<char> = match &opts.chars {
        Some(cs) => {
            let mut v = cs.clone();
            v.sort_unstable();
            v.dedup();
            v
        }
        None => table.chars(),
    };
    targets.retain(|&c| in_blocks(c) && opts.within.as_ref().is_none_or(|w| w.contains(&c)));
    targets.sort_by_key(|&c| (block_rank(c), c as u32));

    let mut res = Resolver { table, region: opts.region, have, owners: sequence_owners(table, opts.region, have), states: HashMap::new(), arena: Vec::new(), intermediates: HashMap::new(), distrusted: opts.distrusted.as_deref(), cut: opts.cut.as_deref(), alone: wrappers(table, opts.cut.as_deref()), cut_entries: HashMap::new() };
    let budget = MAX_GLYPHS.saturating_sub(num_glyphs);
    let limit = opts.max_new.map_or(budget, |m| m.min(budget));
    let mut plan = Plan { budget, existing_chars: have.len(), rebuilds: opts.distrusted.clone(), cut: opts.cut.clone(), ..Plan::default() };
    // arena index → plan index, for entries already emitted.
    let mut emitted: HashMap<usize, usize> = HashMap::new();
    let mut depth_of: Vec<usize> = Vec::new();
    let mut glyphs_used = 0;
    for &c in &targets {
        if have.contains_key(&c) {
            continue; // already in the font
        }
        let (r, why) = res.resolve_char(c);
        let Some(Resolved::Build(root)) = r else {
            if opts.chars.is_some() {
                plan.skipped.push(Skipped { ch: c, reason: why.unwrap_or_else(|| "not buildable".into()) });
            } else if let Some(why) = why {
                plan.skipped.push(Skipped { ch: c, reason: why });
            }
            continue;
        };
        if let Some(o) = res.drawn_as(root) {
            plan.skipped.push(Skipped { ch: c, reason: format!("{} is also {o}'s sequence: built from it, {c} would be drawn as {o}", res.arena[root].sequence) });
            continue;
        }
        if emitted.contains_key(&root) {
            continue; // pulled in earlier as a dependency
        }
        // Post-order of the entries this character needs that are not yet emitted.
        let mut order = Vec::new();
        let mut stack = vec![(root, false)];
        let mut seen = std::collections::HashSet::new();
        while let Some((e, children_done)) = stack.pop() {
            if emitted.contains_key(&e) {
                continue;
            }
            if children_done {
                order.push(e);
                continue;
            }
            if !seen.insert(e) {
                continue;
            }
            stack.push((e, true));
            for (_, _, p) in res.arena[e].parts.iter().rev() {
                if let Resolved::Build(d) = p
                    && !emitted.contains_key(d) && !seen.contains(d) {
                        stack.push((*d, false));
                    }
            }
        }
        // Only encoded items cost a glyph: intermediates are composed inline (see compose).
        // A part that would be drawn as another character ([`sequence_owners`]) is composed
        // inline, unencoded: it serves the characters built on it, not as itself.
        // So is one another output holds (`PlanOptions::elsewhere`).
        let encoded = |e: usize| res.arena[e].target.is_some_and(|t| !opts.elsewhere.as_ref().is_some_and(|s| s.contains(&t))) && res.drawn_as(e).is_none();
        let cost = order.iter().filter(|&&e| encoded(e)).count();
        if glyphs_used + cost > limit {
            plan.left_out.push(c);
            continue;
        }
        glyphs_used += cost;
        for e in order {
            let entry = &res.arena[e];
            let parts: Vec<PlanPart> = entry
                .parts
                .iter()
                .map(|(ch, text, r)| PlanPart {
                    ch: *ch,
                    text: text.clone(),
                    source: match r {
                        Resolved::Glyph(g) => Source::Existing(*g),
                        Resolved::Build(d) => Source::Planned(emitted[d]),
                        Resolved::Cut(k) => Source::Cut(*k),
                    },
                })
                .collect();
            let depth = 1 + parts
                .iter()
                .map(|p| match p.source {
                    Source::Planned(i) => depth_of[i],
                    Source::Existing(_) | Source::Cut(_) => 0,
                })
                .max()
                .unwrap_or(0);
            emitted.insert(e, plan.items.len());
            depth_of.push(depth);
            let target = entry.target.filter(|_| encoded(e));
            plan.items.push(PlanItem { target, sequence: entry.sequence.clone(), layout: entry.layout, parts, depth });
        }
    }
    Ok(plan)
}

/// Counts for `fontcomplete plan`.
#[derive(Debug, Serialize)]
pub struct PlanSummary {
    pub existing_chars: usize,
    pub new_chars: usize,
    pub intermediates: usize,
    pub budget: usize,
    pub left_out: usize,
    pub skipped: usize,
    pub per_layout: BTreeMap<String, usize>,
    pub per_block: BTreeMap<String, usize>,
    pub max_depth: usize,
}

impl Plan {
    /// The outline a [`Source::Cut`] part refers to (`PlanOptions::cut`).
    pub fn cut_part(&self, key: CutKey) -> Option<&CutPart> {
        self.cut.as_ref()?.get(&key)
    }

    pub fn new_chars(&self) -> usize {
        self.items.iter().filter(|i| i.target.is_some()).count()
    }
    pub fn summary(&self) -> PlanSummary {
        let mut per_layout = BTreeMap::new();
        let mut per_block = BTreeMap::new();
        for it in &self.items {
            *per_layout.entry(it.layout.code()).or_insert(0) += 1;
            if let Some(c) = it.target {
                *per_block.entry(block_of(c).to_string()).or_insert(0) += 1;
            } else {
                *per_block.entry("(intermediate)".to_string()).or_insert(0) += 1;
            }
        }
        PlanSummary {
            existing_chars: self.existing_chars,
            new_chars: self.new_chars(),
            intermediates: self.items.len() - self.new_chars(),
            budget: self.budget,
            left_out: self.left_out.len(),
            skipped: self.skipped.len(),
            per_layout,
            per_block,
            max_depth: self.items.iter().map(|i| i.depth).max().unwrap_or(0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn table(text: &str) -> IdsTable {
        IdsTable::parse(text, Path::new("t")).unwrap()
    }
    fn have(chars: &str) -> BTreeMap<char, GlyphId> {
        chars.chars().enumerate().map(|(i, c)| (c, GlyphId::new(i as u32 + 1))).collect()
    }

    #[test]
    fn builds_recursively_in_dependency_order() {
        // 好 = 女子, 𡥆-like: X = ⿱好子 needs 好 first; Y = ⿰女⿱口子 needs an intermediate.
        let t = table("U+597D\t好\t^⿰女子$(G)\nU+4E00\t一\t^⿱好子$(G)\nU+4E01\t丁\t^⿰女⿱口子$(G)\nU+4E02\t丂\t^⿻女子$(G)\n");
        let h = have("女子口");
        let p = plan_with(&h, 10, &t, &PlanOptions::default()).unwrap();
        let seqs: Vec<&str> = p.items.iter().map(|i| i.sequence.as_str()).collect();
        // URO targets in code point order, dependencies first.
        assert_eq!(seqs, vec!["⿰女子", "⿱好子", "⿱口子", "⿰女⿱口子"]);
        assert_eq!(p.items[1].parts[0].source, Source::Planned(0));
        assert_eq!(p.items[2].target, None);
        assert_eq!(p.items[3].depth, 2);
        assert_eq!(p.skipped.len(), 1, "⿻ is not buildable: {:?}", p.skipped);
        assert!(p.skipped[0].reason.contains("not buildable"));
    }

    #[test]
    fn characters_sharing_a_sequence_are_not_drawn_alike() {
        // 二 (in the font) and 𠄞 are both ⿱一一 in region G; 兵 and 𠔊 both ⿱丘八, neither in
        // the font; 𠜧 has ⿰𠑾刀 as its G row, 𠜰 only as a T row. 丄 ⿰𠄞人 uses 𠄞 as a part.
        let t = table(
            "U+4E8C\t二\t^⿱一一$(G)\nU+2011E\t𠄞\t^⿱一一$(GT)\nU+5175\t兵\t^⿱丘八$(G)\nU+2050A\t𠔊\t^⿱丘八$(GT)\n\
             U+20727\t𠜧\t^⿰𠑾刀$(G)\nU+20730\t𠜰\t^⿰𠑾刀$(T)\nU+4E04\t丄\t^⿰𠄞人$(G)\n",
        );
        let p = plan_with(&have("二一丘八𠑾刀人"), 100, &t, &PlanOptions::default()).unwrap();
        let built: Vec<char> = p.items.iter().filter_map(|i| i.target).collect();
        let skipped: Vec<char> = p.skipped.iter().map(|s| s.ch).collect();
        // The font's 二 keeps ⿱一一; of two new ones the common block's 兵 keeps ⿱丘八, and the
        // region's own row 𠜧 keeps ⿰𠑾刀.
        assert_eq!(built, vec!['丄', '兵', '𠜧'], "skipped {skipped:?}");
        assert_eq!(skipped, vec!['𠄞', '𠔊', '𠜰']);
        assert!(p.skipped[0].reason.contains("would be drawn as 二"), "{}", p.skipped[0].reason);
        // 𠄞 still serves 丄 as a part, composed inline (unencoded), not as itself.
        let part = p.items.iter().find(|i| i.sequence == "⿱一一").unwrap();
        assert_eq!(part.target, None);
        // Held out of the font, 二 is built again (it owns its sequence).
        let p = plan_with(&have("一丘八𠑾刀人"), 100, &t, &PlanOptions::default()).unwrap();
        assert!(p.items.iter().any(|i| i.target == Some('二')));
        assert!(p.skipped.iter().any(|s| s.ch == '𠄞'));
    }

    #[test]
    fn parts_another_output_holds_are_composed_inline() {
        // 一 ⿱好子 needs 好 ⿰女子, which is missing: built first and encoded, unless another
        // output of the run holds it (a companion after the main font), then it is inline.
        let t = table("U+597D\t好\t^⿰女子$(G)\nU+4E00\t一\t^⿱好子$(G)\n");
        let opts = PlanOptions { chars: Some(vec!['一']), ..PlanOptions::default() };
        let p = plan_with(&have("女子"), 10, &t, &opts).unwrap();
        assert_eq!(p.items.iter().map(|i| i.target).collect::<Vec<_>>(), vec![Some('好'), Some('一')]);
        let opts = PlanOptions { elsewhere: Some(Arc::new(HashSet::from(['好']))), ..opts };
        let p = plan_with(&have("女子"), 10, &t, &opts).unwrap();
        assert_eq!(p.items.iter().map(|i| i.target).collect::<Vec<_>>(), vec![None, Some('一')]);
        assert_eq!(p.items[1].parts[0].source, Source::Planned(0));
    }

    #[test]
    fn upper_left_enclosures_around_ink_are_regrouped() {
        // The built-in table: 麾 ⿸麻毛 and 麻 ⿸广林. With 广 and 林 in the font, 毛 goes under 林
        // inside 广; without 广 the sequence as written is used.
        let t = IdsTable::builtin();
        let opts = PlanOptions { chars: Some(vec!['麾']), ..PlanOptions::default() };
        let p = plan_with(&have("广林毛麻"), 100, t, &opts).unwrap();
        let item = p.items.iter().find(|i| i.target == Some('麾')).unwrap();
        assert_eq!(item.sequence, "⿸广⿱林毛");
        let p = plan_with(&have("林毛麻"), 100, t, &opts).unwrap();
        assert_eq!(p.items.iter().find(|i| i.target == Some('麾')).unwrap().sequence, "⿸麻毛");
        // Only ⿸: 威 ⿵戌女 (戌 ⿵戊一) is left as written.
        let opts = PlanOptions { chars: Some(vec!['威']), ..PlanOptions::default() };
        let p = plan_with(&have("戊一女戌"), 100, t, &opts).unwrap();
        assert_eq!(p.items.iter().find(|i| i.target == Some('威')).unwrap().sequence, "⿵戌女");
    }

    #[test]
    fn an_enclosure_around_a_part_the_font_lacks_yields_to_another_sequence() {
        // 𣃬's G-less rows: ⿰方⿱𠂉升 (T) and the alternative ⿸𭤨升 (X), tried first; 𭤨 ⿰方𠂉 is
        // not in the font, so that enclosure would be drawn around a part composed in the run.
        let rows = "U+230EC\t𣃬\t^⿰方⿱𠂉升$(T)\t^⿸𭤨升$(X)\nU+2D928\t𭤨\t^⿰方𠂉$(S)\n\
                    U+31876\t𱡶\t^⿸𭤨圭$(X)\nU+29C87\t𩲇\t^⿺⿱甶儿子$(G)\t^⿺鬼子$(Z)\n\
                    U+5D8F\t嶏\t^⿸屵配$(G)\t^⿱山⿸厂配$(T)\nU+5C75\t屵\t^⿱山厂$(G)\n";
        let t = table(rows);
        let seq = |p: &Plan, c: char| p.items.iter().find(|i| i.target == Some(c)).map(|i| i.sequence.clone());
        let p = plan_with(&have("方𠂉升圭甶儿子鬼山厂配"), 100, &t, &PlanOptions::default()).unwrap();
        assert_eq!(seq(&p, '𣃬').as_deref(), Some("⿰方⿱𠂉升"));
        // An upper-left enclosure around a stack on a part the font has (屵 ⿱山厂) is drawn in
        // that part's room (`room_of_own_part`): its sequence is kept first.
        assert_eq!(seq(&p, '嶏').as_deref(), Some("⿸屵配"));
        // With no other sequence the enclosure is built as written, 𭤨 composed first; a variant
        // row (Z) is not taken for another sequence.
        assert_eq!(seq(&p, '𱡶').as_deref(), Some("⿸𭤨圭"));
        assert_eq!(seq(&p, '𭤨').as_deref(), Some("⿰方𠂉"));
        assert_eq!(seq(&p, '𩲇').as_deref(), Some("⿺⿱甶儿子"));
        // A font that has 𭤨 draws 𣃬 around it, by the first candidate.
        let p = plan_with(&have("方𠂉升𭤨"), 100, &t, &PlanOptions::default()).unwrap();
        assert_eq!(seq(&p, '𣃬').as_deref(), Some("⿸𭤨升"));
    }

    #[test]
    fn parts_the_font_lacks_are_drawn_by_their_cut() {
        // 𢦏 is only ever an outer part (a wrapper): its cut stands for it, and serves as a part
        // anywhere. 𠂇 is also a left part (⿰𠂇十): its cut serves ⿸𠂇X only, unencoded, and
        // 𠂇 itself resolves as without a cut (its one sequence names strokes: skipped).
        let rows = "U+2298F\t𢦏\t^⿽戈十$(G)\nU+8F09\t載\t^⿹𢦏車$(G)\nU+54C9\t哉\t^⿹𢦏口$(G)\n\
                    U+683D\t栽\t^⿹𢦏木$(G)\nU+88C1\t裁\t^⿹𢦏衣$(G)\nU+229B7\t𢦷\t^⿹𢦏方$(G)\n\
                    U+22A38\t𢨸\t^⿹𢦏止$(G)\nU+279DF\t𧧟\t^⿰訁𢦏$(G)\nU+20087\t𠂇\t^⿻一丿$(G)\n\
                    U+53F3\t右\t^⿸𠂇口$(G)\nU+5E03\t布\t^⿸𠂇巾$(G)\nU+20001\t𠀁\t^⿰𠂇十$(G)\n";
        let t = table(rows);
        let cut_of = |from| CutPart { outline: Arc::new(kurbo::Shape::to_path(&kurbo::Rect::new(0.0, 0.0, 900.0, 900.0), 0.1)), from, sources: 3 };
        let (zai, zuo) = (('𢦏', Layout::Enclosed(Enclosure::UpperRight), 0), ('𠂇', Layout::Enclosed(Enclosure::UpperLeft), 0));
        let cut: CutParts = [(zai, cut_of('載')), (zuo, cut_of('布'))].into_iter().collect();
        let opts = PlanOptions { cut: Some(Arc::new(cut)), ..PlanOptions::default() };
        let p = plan_with(&have("戈十車口木衣止訁一丿巾方"), 100, &t, &opts).unwrap();
        let item = |c: char| p.items.iter().position(|i| i.target == Some(c));
        let own = item('𢦏').expect("𢦏 drawn by its cut");
        assert_eq!(p.items[own].layout, Layout::Single);
        assert_eq!(p.items[own].parts[0].source, Source::Cut(zai));
        assert!(p.cut.is_some());
        let new = item('𢦷').expect("𢦷 built");
        assert_eq!(p.items[new].parts[0].source, Source::Planned(own));
        let side = item('𧧟').expect("𧧟 built on the cut, like a part the font has");
        assert_eq!(p.items[side].parts[1].source, Source::Planned(own));
        // 𠂇: no glyph of its own; 右 around an unencoded item drawing its cut.
        assert!(item('𠂇').is_none());
        let you = item('右').expect("右 built around 𠂇's cut");
        let Source::Planned(j) = p.items[you].parts[0].source else { panic!("右's outer part is planned") };
        assert_eq!((p.items[j].target, p.items[j].parts[0].source), (None, Source::Cut(zuo)));
        assert!(item('𠀁').is_none(), "⿰𠂇十 does not take the cut of an enclosure's outer part");
        // Without cut parts, 𢦏 is composed ⿽戈十 and 右 is not built.
        let p = plan_with(&have("戈十車口木衣止訁一丿巾方"), 100, &t, &PlanOptions::default()).unwrap();
        assert_eq!(p.items.iter().find(|i| i.target == Some('𢦏')).map(|i| i.sequence.as_str()), Some("⿽戈十"));
        assert!(p.items.iter().all(|i| i.target != Some('右')));
    }

    #[test]
    fn cycles_and_budget() {
        let t = table("U+4E00\t一\t^⿰丁子$(G)\nU+4E01\t丁\t^⿰一子$(G)\nU+4E02\t丂\t^⿰子子$(G)\nU+3400\t㐀\t^⿱子子$(G)\n");
        let h = have("子");
        let p = plan_with(&h, 10, &t, &PlanOptions::default()).unwrap();
        assert_eq!(p.items.len(), 2);
        assert!(p.skipped.iter().any(|s| s.reason.contains("cyclic")), "{:?}", p.skipped);
        // Budget of one glyph: URO wins over Extension A.
        let p = plan_with(&h, MAX_GLYPHS - 1, &t, &PlanOptions::default()).unwrap();
        assert_eq!(p.items.len(), 1);
        assert_eq!(p.items[0].target, Some('丂'));
        assert_eq!(p.left_out, vec!['㐀']);
    }

    #[test]
    fn distrusted_slots_rank_a_sequence_down_or_skip_the_character() {
        // 丁 has two sequences; its first puts 子 under ⿱, which the font does not rebuild from.
        // 丂 has only that kind of sequence and is skipped, counted with the reason.
        let t = table("U+4E01\t丁\t^⿱女子$(G)\t^⿰女子$(G)\nU+4E02\t丂\t^⿱口子$(G)\nU+4E03\t七\t^⿰口子$(G)\n");
        let h = have("女子口");
        let d = Distrusted { slots: [((Layout::TopBottom, 1, '子'), (5.0, 3))].into_iter().collect(), font_median: 1.5, ..Distrusted::default() };
        let opts = PlanOptions { distrusted: Some(Arc::new(d)), ..PlanOptions::default() };
        let p = plan_with(&h, 10, &t, &opts).unwrap();
        let seqs: Vec<&str> = p.items.iter().map(|i| i.sequence.as_str()).collect();
        assert_eq!(seqs, vec!["⿰女子", "⿰口子"]);
        assert_eq!(p.skipped.len(), 1, "{:?}", p.skipped);
        assert_eq!(p.skipped[0].ch, '丂');
        assert!(p.skipped[0].reason.contains("子 as part 2 of NL02 is distrusted"), "{}", p.skipped[0].reason);
        // Without the rebuild test's figures, the first sequence is used and nothing is skipped.
        let p = plan_with(&h, 10, &t, &PlanOptions::default()).unwrap();
        assert_eq!(p.items[0].sequence, "⿱女子");
        assert!(p.skipped.is_empty());
    }

    #[test]
    fn stroke_sequences_need_the_fonts_evidence() {
        // 斗 ⿽十⺀ (every part of one or two strokes) and 引 ⿰弓丨 (a single stroke) put strokes
        // in slots this font has no characters with: both skipped, counted with the reason.
        // 𠮟 ⿰口⿱丨一 needs the unencoded ⿱丨一 as an intermediate: only a character's own
        // sequence is held to this, so it is built.
        let t = table("U+6597\t斗\t^⿽十⺀$(G)\nU+5F15\t引\t^⿰弓丨$(G)\nU+20B9F\t𠮟\t^⿰口⿱丨一$(G)\n");
        let h = have("十⺀弓丨口一");
        let bare = Distrusted { font_median: 1.0, judged: true, ..Distrusted::default() };
        let opts = PlanOptions { distrusted: Some(Arc::new(bare.clone())), ..PlanOptions::default() };
        let p = plan_with(&h, 10, &t, &opts).unwrap();
        let built: Vec<&str> = p.items.iter().map(|i| i.sequence.as_str()).collect();
        assert_eq!(built, vec!["⿱丨一", "⿰口⿱丨一"]);
        let why = |p: &Plan, c: char| p.skipped.iter().find(|s| s.ch == c).map(|s| s.reason.clone()).unwrap_or_default();
        assert!(why(&p, '斗').contains("十 as part 1 of NL03-LowerRight is unproven") && why(&p, '斗').contains("every part has one or two strokes"), "{}", why(&p, '斗'));
        assert!(why(&p, '引').contains("丨 is a single stroke"), "{}", why(&p, '引'));
        // Where the font's own characters have 丨 on the right (judged, not far off), 引 is built.
        let rebuilt = [((Layout::LeftRight, 1, '丨'), (1.0, 5))].into_iter().collect();
        let opts = PlanOptions { distrusted: Some(Arc::new(Distrusted { rebuilt, ..bare.clone() })), ..PlanOptions::default() };
        let p = plan_with(&h, 10, &t, &opts).unwrap();
        assert!(p.items.iter().any(|i| i.target == Some('引')));
        assert!(why(&p, '斗').contains("unproven"));
        // A font too small to be judged (the rebuild test's minimum) builds them all.
        let opts = PlanOptions { distrusted: Some(Arc::new(Distrusted { judged: false, ..bare })), ..PlanOptions::default() };
        assert_eq!(plan_with(&h, 10, &t, &opts).unwrap().items.len(), 4);
    }

    #[test]
    fn side_by_side_compositions_read_as_three_parts() {
        let g = GlyphId::new;
        let c = |ch: char, layout: Layout, parts: &[(char, u32)]| Composition { ch, gid: g(ch as u32 % 1000), layout, parts: parts.iter().map(|&(p, i)| (p, g(i))).collect() };
        let comps = vec![
            c('湖', Layout::LeftRight, &[('氵', 1), ('胡', 2)]),
            c('胡', Layout::LeftRight, &[('古', 3), ('月', 4)]),
            c('花', Layout::TopBottom, &[('艹', 5), ('化', 6)]),
            c('化', Layout::LeftRight, &[('亻', 7), ('匕', 8)]),
            c('意', Layout::TopBottom, &[('音', 9), ('心', 10)]),
            c('音', Layout::TopBottom, &[('立', 11), ('日', 12)]),
            // 宀 ⿱丶冖 names strokes: 字 has no three-part reading ⿳丶冖子.
            c('字', Layout::TopBottom, &[('宀', 13), ('子', 14)]),
            c('宀', Layout::TopBottom, &[('丶', 15), ('冖', 16)]),
        ];
        let three = three_part_compositions(&comps, false);
        assert_eq!(three_part_compositions(&comps, true).len(), 3, "with the stroke readings: 字 ⿳丶冖子 too");
        assert_eq!(three.len(), 2, "{three:?}");
        assert_eq!((three[0].ch, three[0].layout), ('湖', Layout::LeftMiddleRight));
        assert_eq!(three[0].parts.iter().map(|p| p.0).collect::<String>(), "氵古月");
        assert_eq!(three[0].gid, comps[0].gid, "the character's own glyph");
        // 化 is side by side, 花 stacked: no three-part reading.
        assert_eq!((three[1].ch, three[1].layout), ('意', Layout::TopMiddleBottom));
        assert_eq!(three[1].parts.iter().map(|p| p.0).collect::<String>(), "立日心");
    }

    #[test]
    fn slot_error_is_the_parts_rebuilds_over_the_font_median() {
        let rebuilt = [((Layout::LeftRight, 0, '女'), (1.0, 40)), ((Layout::LeftRight, 1, '子'), (4.0, 3))].into_iter().collect();
        let d = Distrusted { font_median: 1.5, rebuilt, ..Distrusted::default() };
        assert_eq!(d.slot_error(Layout::LeftRight, &[Some('女'), Some('子')]), 1.0);
        // A slot without rebuilds (or a part without a character) counts as the font's median.
        assert_eq!(d.slot_error(Layout::LeftRight, &[Some('女'), None]), -0.25);
        assert_eq!(d.slot_error(Layout::TopBottom, &[Some('女'), Some('子')]), 0.0);
        // The plan carries the figures it was made with, for the self-check.
        let t = table("U+4E03\t七\t^⿰女子$(G)\n");
        let opts = PlanOptions { distrusted: Some(Arc::new(d)), ..PlanOptions::default() };
        let p = plan_with(&have("女子"), 10, &t, &opts).unwrap();
        assert_eq!(p.rebuilds.as_ref().map(|d| d.font_median), Some(1.5));
    }
}

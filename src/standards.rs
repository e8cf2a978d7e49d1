//! Character standards (GB 18030-2022, 通用规范汉字表, Big5, HKSCS, Jōyō, JIS, KS X 1001): the
//! vendored lists (`data/standards/`, extracted from Unihan by `scripts/extract_standards.py`;
//! provenance in data/README.md) and how much of each a font has, a plan builds and what stays
//! blocked, and why.
//!
//! Completion can be restricted to a standard's characters (`PlanOptions::within`,
//! `--standard`); the coverage of a standard is measured on the plan made that way, so that its
//! counts are what `fontcomplete --standard ID` builds.

use std::collections::{BTreeMap, HashMap, HashSet};

use serde::Serialize;
use skrifa::GlyphId;

use crate::error::{Error, Result};
use crate::ids::IdsTable;
use crate::plan::Plan;

/// One vendored list.
pub struct Standard {
    /// The name `--standard` takes ("gb18030-2022-2").
    pub id: &'static str,
    text: &'static str,
}

/// Only the id: the list itself is too long to print.
impl std::fmt::Debug for Standard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Standard({})", self.id)
    }
}

macro_rules! standard {
    ($id:literal) => {
        Standard { id: $id, text: include_str!(concat!("../data/standards/", $id, ".txt")) }
    };
}

/// Every vendored standard, in the order tables list them.
pub static STANDARDS: &[Standard] = &[
    standard!("gb2312"),
    standard!("gb12345"),
    standard!("gb18030-2022-1"),
    standard!("gb18030-2022-2"),
    standard!("gb18030-2022-3"),
    standard!("tgh"),
    standard!("tgh-1"),
    standard!("tgh-2"),
    standard!("tgh-3"),
    standard!("big5"),
    standard!("hkscs"),
    standard!("joyo"),
    standard!("jis0208"),
    standard!("jis0213"),
    standard!("ksx1001"),
];

/// Other names `--standard` takes: the whole repertoire of a standard with levels.
const ALIASES: &[(&str, &str)] = &[("gb18030-2022", "gb18030-2022-3"), ("gb18030", "gb18030-2022-3")];

impl Standard {
    /// The standard's name, from the list's first header line ("# gb2312: GB/T 2312-1980").
    pub fn title(&self) -> &'static str {
        let first = self.text.lines().next().unwrap_or("");
        first.split_once(": ").map_or(self.id, |(_, t)| t.trim())
    }

    /// The characters, in code point order.
    pub fn chars(&self) -> Vec<char> {
        self.text.lines().filter(|l| !l.starts_with('#')).flat_map(str::chars).filter(|c| !c.is_whitespace()).collect()
    }

    /// The count the list's header states (`# Count: n`), checked against [`Standard::chars`] by
    /// the tests.
    #[cfg(test)]
    fn stated_count(&self) -> Option<usize> {
        self.text.lines().find_map(|l| l.strip_prefix("# Count: ")).and_then(|n| n.trim().parse().ok())
    }
}

/// The standards named by `ids` ("all" for every one; aliases such as "gb18030-2022").
pub fn find(ids: &[String]) -> Result<Vec<&'static Standard>> {
    let mut out: Vec<&'static Standard> = Vec::new();
    for id in ids {
        let id = id.trim().to_ascii_lowercase();
        if id == "all" {
            out.extend(STANDARDS.iter());
            continue;
        }
        let id = ALIASES.iter().find(|(a, _)| *a == id).map_or(id.as_str(), |(_, to)| to);
        match STANDARDS.iter().find(|s| s.id == id) {
            Some(s) => out.push(s),
            None => {
                let names: Vec<&str> = STANDARDS.iter().map(|s| s.id).chain(ALIASES.iter().map(|a| a.0)).collect();
                return Err(Error::Usage(format!("--standard: unknown standard '{id}' (expected all or one of {})", names.join(" "))));
            }
        }
    }
    let mut seen = HashSet::new();
    out.retain(|s| seen.insert(s.id));
    Ok(out)
}

/// The union of the standards' characters: what `--standard` restricts the plan to.
pub fn union(standards: &[&Standard]) -> HashSet<char> {
    standards.iter().flat_map(|s| s.chars()).collect()
}

/// Where one character of a standard stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// The font has it, with an outline.
    InFont,
    /// The plan builds it.
    Built,
    /// Buildable, but the glyph budget (or `--max-new`) ran out first.
    Budget,
    /// No decomposition in the table (or only atomic and variant ones).
    NoDecomposition,
    /// A part the font lacks and cannot build.
    PartMissing,
    /// Its layout (an IDC such as ⿻ overlap or ㇯ subtraction) is not one the tool composes.
    Layout,
    /// Its part-in-slot is not how the font's own characters are drawn (the rebuild test).
    Distrusted,
    /// Its only sequences name single strokes, not the parts it is drawn with.
    StrokePart,
    /// An unencoded or unrepresentable component.
    UnencodedPart,
    /// Its sequence is another character's: built from it, it would be drawn as that one
    /// (`plan::sequence_owners`).
    DrawnAsAnother,
    /// Anything else (a cyclic decomposition, a character that contains itself).
    Other,
}

impl Status {
    /// The column name in tables and `--json`.
    pub fn name(self) -> &'static str {
        match self {
            Status::InFont => "in font",
            Status::Built => "built",
            Status::Budget => "glyph budget",
            Status::NoDecomposition => "no decomposition",
            Status::PartMissing => "part missing",
            Status::Layout => "layout not buildable",
            Status::Distrusted => "distrusted slot",
            Status::StrokePart => "stroke part",
            Status::UnencodedPart => "unencoded part",
            Status::DrawnAsAnother => "drawn as another",
            Status::Other => "other",
        }
    }

    /// The blocked kind a plan's skip reason names: the first of the known phrases in it (the
    /// reason of a character's first sequence; a nested part's reason follows in brackets).
    fn of_reason(reason: &str) -> Status {
        let kinds: [(&str, Status); 10] = [
            ("would be drawn as", Status::DrawnAsAnother),
            ("no decomposition", Status::NoDecomposition),
            ("atomic or variant-only", Status::NoDecomposition),
            ("is missing", Status::PartMissing),
            ("layout is not buildable", Status::Layout),
            ("is distrusted", Status::Distrusted),
            ("single-stroke part", Status::StrokePart),
            ("unencoded component", Status::UnencodedPart),
            ("unrepresentable component", Status::UnencodedPart),
            ("cyclic", Status::Other),
        ];
        kinds.iter().filter_map(|(p, k)| reason.find(p).map(|at| (at, *k))).min_by_key(|(at, _)| *at).map_or(Status::Other, |(_, k)| k)
    }
}

/// One character's standing, for the list file.
#[derive(Debug, Clone, Serialize)]
pub struct CharStatus {
    pub ch: char,
    pub status: Status,
    /// The plan's reason, for blocked characters.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
}

/// How much of one standard a font covers.
#[derive(Debug, Clone, Serialize)]
pub struct Coverage {
    pub id: &'static str,
    pub title: &'static str,
    /// Characters in the standard.
    pub total: usize,
    /// Characters the font has.
    pub in_font: usize,
    /// Characters the plan builds.
    pub built: usize,
    /// in_font + built.
    pub after: usize,
    /// Buildable characters the glyph budget (or --max-new) left out.
    pub budget: usize,
    /// Characters that cannot be built, by kind.
    pub blocked: BTreeMap<&'static str, usize>,
    #[serde(skip)]
    pub chars: Vec<CharStatus>,
}

/// The coverage of `standard` by a font that has `have`, completed by `plan` (made with the
/// standard's characters among its targets, e.g. `PlanOptions::within`).
pub fn coverage(standard: &'static Standard, have: &BTreeMap<char, GlyphId>, plan: &Plan, table: &IdsTable) -> Coverage {
    let built: HashSet<char> = plan.items.iter().filter_map(|i| i.target).collect();
    let left_out: HashSet<char> = plan.left_out.iter().copied().collect();
    let skipped: HashMap<char, &str> = plan.skipped.iter().map(|s| (s.ch, s.reason.as_str())).collect();
    let mut chars = Vec::new();
    for c in standard.chars() {
        let (status, reason) = if have.contains_key(&c) {
            (Status::InFont, None)
        } else if built.contains(&c) {
            (Status::Built, None)
        } else if left_out.contains(&c) {
            (Status::Budget, None)
        } else if let Some(why) = skipped.get(&c) {
            (Status::of_reason(why), Some(why.to_string()))
        } else if table.get(c).is_empty() {
            // Not a target of the plan at all: the table has no row for it (compatibility
            // ideographs, for one).
            (Status::NoDecomposition, Some("no decomposition in the table".to_string()))
        } else {
            (Status::Other, Some("not planned".to_string()))
        };
        chars.push(CharStatus { ch: c, status, reason });
    }
    let count = |s: Status| chars.iter().filter(|c| c.status == s).count();
    let mut blocked = BTreeMap::new();
    for c in &chars {
        if !matches!(c.status, Status::InFont | Status::Built | Status::Budget) {
            *blocked.entry(c.status.name()).or_insert(0) += 1;
        }
    }
    let (in_font, built) = (count(Status::InFont), count(Status::Built));
    Coverage { id: standard.id, title: standard.title(), total: chars.len(), in_font, built, after: in_font + built, budget: count(Status::Budget), blocked, chars }
}

/// The list file of `fontcomplete plan --standard … --list FILE`: one line per character of each
/// standard, `id<TAB>U+XXXX<TAB>char<TAB>status<TAB>reason`.
pub fn list_file(coverages: &[Coverage]) -> String {
    let mut out = String::from("# standard\tcode point\tcharacter\tstatus\treason\n");
    for cov in coverages {
        for c in &cov.chars {
            out.push_str(&format!("{}\tU+{:04X}\t{}\t{}\t{}\n", cov.id, c.ch as u32, c.ch, c.status.name(), c.reason.as_deref().unwrap_or("")));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_parse_to_their_stated_counts() {
        for s in STANDARDS {
            let chars = s.chars();
            assert_eq!(Some(chars.len()), s.stated_count(), "{}", s.id);
            assert!(chars.windows(2).all(|w| w[0] < w[1]), "{}: code point order, no duplicates", s.id);
            assert!(!s.title().is_empty() && s.title() != s.id, "{}", s.id);
        }
        // Known totals of the standards themselves (data/README.md).
        let n = |id: &str| find(&[id.to_string()]).unwrap()[0].chars().len();
        assert_eq!((n("gb2312"), n("tgh"), n("joyo"), n("gb18030-2022")), (6763, 8105, 2136, 87887));
        assert_eq!(n("tgh-1") + n("tgh-2") + n("tgh-3"), 8105);
    }

    #[test]
    fn names_and_levels() {
        assert_eq!(find(&["GB18030-2022".into()]).unwrap()[0].id, "gb18030-2022-3");
        assert_eq!(find(&["all".into(), "joyo".into()]).unwrap().len(), STANDARDS.len());
        assert!(find(&["gb9999".into()]).unwrap_err().to_string().contains("unknown standard 'gb9999'"));
        // Each level of GB 18030-2022 and of the 通用规范汉字表 contains the one before it.
        let set = |id: &str| find(&[id.to_string()]).unwrap()[0].chars().into_iter().collect::<HashSet<char>>();
        assert!(set("gb18030-2022-1").is_subset(&set("gb18030-2022-2")));
        assert!(set("gb18030-2022-2").is_subset(&set("gb18030-2022-3")));
        assert!(set("tgh").is_subset(&set("gb18030-2022-2")));
        assert!(set("gb2312").is_subset(&set("gb18030-2022-1")));
    }

    #[test]
    fn reasons_are_classified_by_their_first_phrase() {
        assert_eq!(Status::of_reason("⿰亻则: part 则 is missing (⿰贝刂: ⿻ layout is not buildable)"), Status::PartMissing);
        assert_eq!(Status::of_reason("⿻木目: ⿻ layout is not buildable"), Status::Layout);
        assert_eq!(Status::of_reason("⿱一旦: 一 as part 1 of NL02 is distrusted: …"), Status::Distrusted);
        assert_eq!(Status::of_reason("no decomposition in the table"), Status::NoDecomposition);
        assert_eq!(Status::of_reason("something new"), Status::Other);
        assert_eq!(Status::of_reason("⿴囗十 is also 田's sequence: built from it, 𫭂 would be drawn as 田"), Status::DrawnAsAnother);
    }
}

//! The run report (`--report FILE.json`): every generated character with its layout, parts,
//! placer and transforms, every skipped character with the reason, counts and timings. Meant to be
//! diffed and gated on in release CI.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::check::Check;
use crate::compose::ComposedGlyph;
use crate::plan::{Plan, Source};
use crate::write::WriteSummary;

/// One run's report. With a main output and a companion font (`-o` with `--split-output`) it
/// describes both: `output` and the glyph counts are the main output's, `companion` the
/// companion's, and `generated` lists the new glyphs of both, each with the file it is in.
#[derive(Serialize)]
pub struct Report {
    pub tool: String,
    pub input: String,
    pub face_index: u32,
    pub output: Option<String>,
    pub placer: String,
    pub glyphs_before: usize,
    pub glyphs_after: usize,
    pub composites: usize,
    /// The companion font written after the main output, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub companion: Option<OutputEntry>,
    /// New characters (and intermediates, and their layouts and blocks) over every output.
    pub new_characters: usize,
    pub intermediates: usize,
    pub per_layout: BTreeMap<String, usize>,
    pub per_block: BTreeMap<String, usize>,
    /// Of the generated characters (every output), how many the self-check flags for review.
    pub flagged: usize,
    pub generated: Vec<Generated>,
    pub skipped: Vec<SkippedEntry>,
    /// Buildable but in no output because the glyph budget (or --max-new) ran out.
    pub left_out: Vec<String>,
    pub warnings: Vec<String>,
    /// Wall time per stage, milliseconds.
    pub timings_ms: BTreeMap<String, u64>,
}

/// A written font besides the main output.
#[derive(Serialize)]
pub struct OutputEntry {
    pub output: Option<String>,
    pub glyphs_before: usize,
    pub glyphs_after: usize,
    pub composites: usize,
}

impl OutputEntry {
    /// The file of a pass and what the writer did there (0 glyphs when nothing was written).
    fn of(p: &Pass<'_>) -> OutputEntry {
        OutputEntry {
            output: p.output.map(str::to_string),
            glyphs_before: p.write.map_or(0, |w| w.glyphs_before),
            glyphs_after: p.write.map_or(0, |w| w.glyphs_after),
            composites: p.write.map_or(0, |w| w.composites),
        }
    }
}

#[derive(Serialize)]
pub struct Generated {
    pub char: String,
    pub codepoint: String,
    /// The file the glyph is in (the main output or the companion font; none for a dry run).
    pub output: Option<String>,
    /// Glyph id in that file.
    pub gid: u32,
    pub layout: String,
    pub sequence: String,
    pub parts: Vec<PartEntry>,
    /// One affine per part, `[xx, yx, xy, yy, dx, dy]` in font units (kurbo order: x' = xx·x +
    /// xy·y + dx, y' = yx·x + yy·y + dy), as the placer returned it.
    pub transforms: Vec<[f64; 6]>,
    /// The output glyphs the outline is made of (intermediates expanded) and their affines.
    pub components: Vec<(u32, [f64; 6])>,
    /// Whether a part's outline was replaced by the placer (e.g. a harvested positional form).
    pub replaced_outlines: bool,
    /// The self-check (`check` module): score, whether flagged for review, and why.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub check: Option<CheckEntry>,
}

#[derive(Serialize)]
pub struct CheckEntry {
    /// 1 − the estimated chance that the glyph is far off (higher is better).
    pub score: f64,
    /// Below the flag threshold: look at this glyph before shipping it.
    pub flagged: bool,
    pub reasons: Vec<String>,
    /// The figures behind the score.
    pub figures: Check,
}

#[derive(Serialize)]
pub struct PartEntry {
    pub text: String,
    /// "glyph N" for a glyph of the source font, "new" for a character built in this run,
    /// "intermediate" for an unencoded part composed inline.
    pub source: String,
    /// The character whose drawing of this component was used (harvest placer), if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub harvested_from: Option<String>,
}

#[derive(Serialize)]
pub struct SkippedEntry {
    pub char: String,
    pub codepoint: String,
    pub reason: String,
}

fn cp(c: char) -> String {
    format!("U+{:04X}", c as u32)
}

fn coeffs(a: &kurbo::Affine) -> [f64; 6] {
    a.as_coeffs().map(|v| (v * 1e4).round() / 1e4)
}

/// One output's part of a run: the plan of its pass, its new glyphs ([`generated`]) and what
/// the writer did.
pub struct Pass<'a> {
    /// The file written (none for a dry run or when nothing was written).
    pub output: Option<&'a str>,
    pub plan: &'a Plan,
    pub generated: Vec<Generated>,
    pub write: Option<&'a WriteSummary>,
}

/// The report's entries of one pass's new characters (intermediates have none), in `output`.
/// Made as soon as a pass is composed, so that its outlines need not be kept for the report.
pub fn generated(output: Option<&str>, plan: &Plan, glyphs: &[ComposedGlyph]) -> Vec<Generated> {
    glyphs
        .iter()
        .filter_map(|g| {
            let item = &plan.items[g.item];
            let c = item.target?;
            Some(Generated {
                char: c.to_string(),
                codepoint: cp(c),
                output: output.map(str::to_string),
                gid: g.gid().to_u32(),
                layout: item.layout.code(),
                sequence: item.sequence.clone(),
                parts: item
                    .parts
                    .iter()
                    .enumerate()
                    .map(|(k, p)| PartEntry {
                        harvested_from: g.harvested_from.get(k).copied().flatten().map(|c| c.to_string()),
                        text: p.text.clone(),
                        source: match p.source {
                            Source::Existing(gid) => format!("glyph {}", gid.to_u32()),
                            Source::Planned(j) if plan.items[j].target.is_some() => "new".into(),
                            Source::Planned(_) => "intermediate".into(),
                            Source::Cut(_) => "cut".into(),
                        },
                    })
                    .collect(),
                transforms: g.transforms.iter().map(coeffs).collect(),
                components: g.components.iter().map(|(gid, a)| (gid.to_u32(), coeffs(a))).collect(),
                replaced_outlines: !g.composable(),
                check: g.check.map(|k| CheckEntry { score: (k.score * 1e4).round() / 1e4, flagged: k.flagged(), reasons: k.reasons(), figures: k }),
            })
        })
        .collect()
}

/// Assembles the report of a run's passes: the main output's first, then the companion's (or
/// the companion's alone). The companion's pass plans what the main one left out, so its
/// `left_out` is the run's, and the characters either pass skipped are listed once.
pub fn build(input: &str, face_index: u32, placer: &str, passes: Vec<Pass<'_>>, timings_ms: BTreeMap<String, u64>) -> Report {
    let main = passes.first().map(OutputEntry::of);
    let companion = passes.get(1).map(OutputEntry::of);
    let left_out = passes.last().map(|p| p.plan.left_out.iter().map(|&c| cp(c)).collect()).unwrap_or_default();
    let mut per_layout = BTreeMap::new();
    let mut per_block = BTreeMap::new();
    let (mut new_characters, mut intermediates) = (0, 0);
    let mut generated_all = Vec::new();
    let mut skipped: Vec<SkippedEntry> = Vec::new();
    let mut listed = std::collections::HashSet::new();
    let mut warnings = Vec::new();
    for p in passes {
        let summary = p.plan.summary();
        new_characters += summary.new_chars;
        intermediates += summary.intermediates;
        for (k, v) in summary.per_layout {
            *per_layout.entry(k).or_default() += v;
        }
        for (k, v) in summary.per_block {
            *per_block.entry(k).or_default() += v;
        }
        generated_all.extend(p.generated);
        for s in p.plan.skipped.iter().filter(|s| listed.insert(s.ch)) {
            skipped.push(SkippedEntry { char: s.ch.to_string(), codepoint: cp(s.ch), reason: s.reason.clone() });
        }
        warnings.extend(p.write.map(|w| w.warnings.clone()).unwrap_or_default());
    }
    Report {
        flagged: generated_all.iter().filter(|g| g.check.as_ref().is_some_and(|k| k.flagged)).count(),
        tool: format!("fontcomplete {}", env!("CARGO_PKG_VERSION")),
        input: input.to_string(),
        face_index,
        output: main.as_ref().and_then(|m| m.output.clone()),
        placer: placer.to_string(),
        glyphs_before: main.as_ref().map_or(0, |m| m.glyphs_before),
        glyphs_after: main.as_ref().map_or(0, |m| m.glyphs_after),
        composites: main.as_ref().map_or(0, |m| m.composites),
        companion,
        new_characters,
        intermediates,
        per_layout,
        per_block,
        generated: generated_all,
        skipped,
        left_out,
        warnings,
        timings_ms,
    }
}

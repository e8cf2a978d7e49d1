//! The self-check: a score for every new glyph from what the tool knows without the designer's
//! glyph, so that a release engineer can find the few glyphs that are far off among thousands
//! (and a CI step can leave them out: `--min-score`).
//!
//! A glyph is measured on small rasters of its parts as placed ([`CHECK_SIZE`] px per em):
//!
//! * **disagreement** with a second opinion: the glyph is also drawn with every part's own
//!   outline where a second placer puts it, and the chamfer distance between the two drawings is
//!   taken (% of the em). The second placer is the placer's own fallback where the placer asked
//!   it about the glyph anyway (the default's CAR, for a glyph with a part that has no harvested
//!   form), else the *reference* (`Pipeline::reference`: geometric for the default, `harvest`
//!   and `car`, CAR for `geometric`). Two placements built from different evidence that
//!   disagree by a lot mean one of them is off; a harvested form that is a piece of its component
//!   or brings a foreign part disagrees with any placement of the whole component. The two kinds
//!   weigh differently ([`Check::by_fallback`]). Asking CAR about every glyph for the check alone
//!   cost a quarter to a third of a full completion; against the geometric placement where CAR
//!   was not asked anyway, the development fonts' catch rates stay within a point
//!   (docs/results.md);
//! * **overlap**: the largest share of one part's ink that another part covers (the parts of a
//!   composed character meet but do not lie on each other);
//! * **harvested**: the share of the parts that are positional forms drawn by the designer (fewer
//!   far-off glyphs than affine-moved parts);
//! * the **layout**: stacked (⿱) and three-part (⿲ ⿳) characters are far off more often than
//!   side-by-side ones with the same figures;
//! * **rebuilt**: how well this font's own characters with these parts in these slots are
//!   rebuilt (the rebuild test, `crate::rebuild`: the mean over the parts of their slot's median
//!   rebuild error, over the font's median, % of the em). A component the font draws in many
//!   ways, or a slot whose characters are drawn otherwise than their sequence says, is rebuilt
//!   far off there, and so is a new glyph with it — the strongest single figure on the
//!   development fonts (AUC 0.82 / 0.75 alone; with the others 0.88 → 0.92 and 0.70 → 0.79);
//! * **ink**: the glyph's ink over the median of the font's own characters (those the rebuild
//!   test draws). A character of few strokes is far off more often than a dense one placed as
//!   well: each stroke is a larger share of its outline, and the designer draws its parts more
//!   freely (AUC 0.70–0.77 alone on the development fonts; with the others, share of the tail
//!   caught at 10 % of the other glyphs flagged 67 → 80 % and 48 → 52 %). The stroke width
//!   against the font's (ink over outline length) was tried with it and added nothing;
//! * **outside**: how far the ink reaches beyond the em box (reported, not scored: too rare on
//!   the development fonts to weigh).
//!
//! [`Check::score`] is one minus a logistic model's estimate that the glyph is more than 2 % of
//! the em (chamfer) from what the designer would draw, fitted on the held-out characters of the
//! two development fonts (Noto Serif CJK SC, TW-Kai) with `scripts/check_calibration.py --fit`;
//! [`FLAG_BELOW`] is the score under which 10 % of their glyphs under that line fall. How much of
//! the tail it catches on the acceptance fonts is in docs/results.md, "The self-check".

use kurbo::{BezPath, Rect, Shape};
use serde::Serialize;

use crate::layout::Layout;
use crate::metrics::chamfer;
use crate::raster;

/// Raster size of the check (px per em side): small enough to cost little per glyph, large enough
/// that a stroke is a pixel or two wide.
pub const CHECK_SIZE: usize = 40;

/// The logistic model (module docs): weights of glyph disagreement with the fallback and with the
/// reference (% of the em; the other one 0), overlap (share), harvested share, stacked (⿱),
/// three-part (⿲ ⿳), the slots' rebuild error (% of the em), the logarithm of the ink over the
/// font's, and the bias. Fitted on the development fonts (refitted 2026-12-21 on their figures
/// with the exact-area rasters), the weights of disagreement, overlap and rebuild error held at 0 or above
/// (evidence of a defect only: a glyph must not score better for parts on each other).
const WEIGHTS: [f64; 8] = [0.5327, 0.6729, 0.7138, -3.1701, -0.1599, -0.5363, 2.9618, -3.8048];
const BIAS: f64 = -1.6144;

/// A glyph whose parts overlap more than this (share of a part's ink) is composed again with the
/// placement of the placer's own fallback (the harvest placers hand it over), which is kept when
/// its parts overlap less by [`RETRY_MARGIN`] (`compose::compose_with`).
pub const RETRY_OVERLAP: f64 = 0.05;
pub const RETRY_MARGIN: f64 = 0.02;

/// Glyphs scoring below this are flagged (module docs).
pub const FLAG_BELOW: f64 = 0.891;

/// What the check measured on one glyph (module docs).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Check {
    /// Chamfer between the glyph and the glyph the second opinion draws, in % of the em.
    pub disagree: f64,
    /// The second opinion is the placer's own fallback's (else the reference placer's).
    pub by_fallback: bool,
    /// Largest share of a part's ink that another part covers.
    pub overlap: f64,
    /// Share of the parts that are harvested positional forms.
    pub harvested: f64,
    /// How far the ink reaches beyond the em box, in % of the em.
    pub outside: f64,
    /// How well the font's own characters with these parts in these slots are rebuilt: the mean
    /// of the median rebuild errors of the glyph's slots over the font's median, % of the em
    /// (`plan::Distrusted::slot_error`; 0 without the rebuild test).
    pub rebuilt: f64,
    /// The glyph's ink over the median ink of the font's own characters (1 when the font's is not
    /// known).
    pub ink: f64,
    /// 1 − the estimated chance that the glyph is far off (module docs); higher is better.
    pub score: f64,
}

/// The ink of one image (`size × size`, coverage in [0, 1]) as a share of the em.
pub fn ink_share(img: &[f32], size: usize) -> f64 {
    img.iter().map(|&v| v as f64).sum::<f64>() / (size * size) as f64
}

/// The font's own figures a glyph's are measured against: medians over the characters the
/// rebuild test compares with (`rebuild::rebuild_errors`; 0 = not known).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FontFigures {
    /// Median ink share of the em.
    pub ink: f64,
}

/// One part of a glyph to check.
pub struct CheckPart<'a> {
    /// The outline as placed in the glyph.
    pub placed: &'a BezPath,
    /// The part as the other placement draws it: this outline moved by `moved` (the reference
    /// placer's affine on the part's own outline; drawn moved, never copied).
    pub reference: &'a BezPath,
    pub moved: kurbo::Affine,
    /// The part is a harvested positional form (not its own outline moved).
    pub harvested: bool,
}

/// Measures one glyph of layout `layout` (module docs). `em` is the font's em box.
pub fn check(em: Rect, layout: Layout, parts: &[CheckPart<'_>], rebuilt: f64, font: FontFigures, by_fallback: bool) -> Check {
    let size = CHECK_SIZE;
    let to_px = raster::em_to_pixels(em, size);
    let placed: Vec<Vec<f32>> = parts.iter().map(|p| raster::coverage(p.placed, to_px, size)).collect();
    let mut whole = vec![0f32; size * size];
    for img in &placed {
        for (w, &v) in whole.iter_mut().zip(img) {
            *w = (*w + v).min(1.0);
        }
    }
    let mut reference = vec![0f32; size * size];
    for p in parts {
        for (w, v) in reference.iter_mut().zip(raster::coverage(p.reference, to_px * p.moved, size)) {
            *w = (*w + v).min(1.0);
        }
    }
    let mut c = Check { disagree: chamfer(&whole, &reference, size) * 100.0 / size as f64, by_fallback, rebuilt, ink: 1.0, ..Check::default() };
    if font.ink > 0.0 {
        c.ink = ink_share(&whole, size) / font.ink;
    }
    // The ink two parts share is the same sum either way round (min is symmetric): once a pair.
    let totals: Vec<f64> = placed.iter().map(|a| a.iter().map(|&v| v as f64).sum()).collect();
    for (i, a) in placed.iter().enumerate() {
        for (j, b) in placed.iter().enumerate().skip(i + 1) {
            let shared: f64 = a.iter().zip(b).map(|(&x, &y)| x.min(y) as f64).sum();
            for t in [totals[i], totals[j]] {
                if t > 0.0 {
                    c.overlap = c.overlap.max(shared / t);
                }
            }
        }
    }
    c.harvested = parts.iter().filter(|p| p.harvested).count() as f64 / parts.len().max(1) as f64;
    // The control points' box holds the outline's: when it is inside the em box, nothing
    // reaches beyond it, and the exact box (the curves' extremes) is not needed.
    let inside = |b: Rect| b.x0 >= em.x0 && b.x1 <= em.x1 && b.y0 >= em.y0 && b.y1 <= em.y1;
    let reaching = parts.iter().any(|p| !inside(p.placed.control_box()));
    if let Some(b) = parts.iter().filter(|_| reaching).map(|p| p.placed.bounding_box()).reduce(|a, b| a.union(b)) {
        let over = (em.x0 - b.x0).max(b.x1 - em.x1).max(em.y0 - b.y0).max(b.y1 - em.y1).max(0.0);
        c.outside = 100.0 * over / em.width().max(1.0);
    }
    let stacked = matches!(layout, Layout::TopBottom) as u8 as f64;
    let three = matches!(layout, Layout::LeftMiddleRight | Layout::TopMiddleBottom) as u8 as f64;
    let (fallback, reference) = if by_fallback { (c.disagree, 0.0) } else { (0.0, c.disagree) };
    let x = [fallback, reference, c.overlap, c.harvested, stacked, three, c.rebuilt, c.ink.max(1e-3).ln()];
    let logit = BIAS + WEIGHTS.iter().zip(&x).map(|(w, v)| w * v).sum::<f64>();
    c.score = 1.0 - 1.0 / (1.0 + (-logit).exp());
    c
}

impl Check {
    /// Whether the glyph is flagged for review ([`FLAG_BELOW`]).
    pub fn flagged(&self) -> bool {
        self.score < FLAG_BELOW
    }

    /// Why the glyph scores as it does, worst figure first ("" when nothing stands out).
    pub fn reasons(&self) -> Vec<String> {
        let mut r = Vec::new();
        if self.disagree >= 2.0 {
            r.push(format!("placers disagree by {:.1} % of the em", self.disagree));
        }
        if self.overlap >= 0.05 {
            r.push(format!("parts overlap ({:.0} % of a part's ink under another)", 100.0 * self.overlap));
        }
        if self.rebuilt >= 0.5 {
            r.push(format!("the font's own characters with these parts there rebuild {:.1} % of the em further off than its median", self.rebuilt));
        }
        // A glyph of little ink is far off more often with the same other figures (module docs);
        // said when it is under 75 % of the font's median (a twentieth of held-out glyphs).
        if self.ink < 0.75 {
            r.push(format!("little ink ({:.0} % of the font's median): each part a little off shows", 100.0 * self.ink));
        }
        if self.outside >= 1.0 {
            r.push(format!("ink {:.1} % of the em beyond the em box", self.outside));
        }
        if r.is_empty() && self.flagged() {
            r.push("no single figure stands out: its layout and figures together are often far off".into());
        }
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kurbo::Shape;

    /// Two side-by-side bars: a glyph of some ink.
    fn bars() -> (BezPath, BezPath) {
        (Rect::new(100.0, 100.0, 300.0, 900.0).to_path(0.1), Rect::new(600.0, 100.0, 800.0, 900.0).to_path(0.1))
    }

    #[test]
    fn ink_is_measured_against_the_fonts() {
        let em = Rect::new(0.0, 0.0, 1000.0, 1000.0);
        let (a, b) = bars();
        let parts = [
            CheckPart { placed: &a, reference: &a, moved: kurbo::Affine::IDENTITY, harvested: true },
            CheckPart { placed: &b, reference: &b, moved: kurbo::Affine::IDENTITY, harvested: true },
        ];
        // 2 × 200 × 800 of 1000²: 32 % of the em.
        let ink = |c: &Check| c.ink;
        let unknown = check(em, Layout::LeftRight, &parts, 0.0, FontFigures::default(), false);
        assert_eq!(ink(&unknown), 1.0);
        let dense_font = check(em, Layout::LeftRight, &parts, 0.0, FontFigures { ink: 0.64 }, false);
        let light_font = check(em, Layout::LeftRight, &parts, 0.0, FontFigures { ink: 0.16 }, false);
        assert!((dense_font.ink - 0.5).abs() < 0.02, "{}", dense_font.ink);
        assert!((light_font.ink - 2.0).abs() < 0.05, "{}", light_font.ink);
        // The same glyph is likelier far off where it has little ink for its font.
        assert!(dense_font.score < unknown.score && unknown.score < light_font.score);
        assert!(dense_font.reasons().iter().any(|r| r.starts_with("little ink")));
        assert!(!light_font.reasons().iter().any(|r| r.starts_with("little ink")));
    }
}

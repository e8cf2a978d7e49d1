//! `harvest`: reuse each component as the designer drew it in position.
//!
//! An affine transform of a stand-alone component is not what a designer draws: 女 on the left of
//! 好 is narrower, its last stroke rises, its stroke weight is kept. The font already contains
//! those positional forms (女 in 好, 妈, 她 …), so this placer takes them from there.
//!
//! **Harvest.** Every character the font has whose single-level decomposition is known
//! (`compositions_in`) is split into its parts by grouping its contours
//! ([`split_contour_groups`]: holes go with the filled contour that contains them, side-by-side
//! layouts are cut at the widest gap along the layout axis, enclosures by which contours reach the
//! surrounded sides). Each group, kept exactly as drawn (font units, in position), is the
//! positional form of that component in that slot of that layout. A source is rejected as a whole
//! (a bad split spoils every slot) when one of its groups is not a plausible drawing of its
//! component: the stand-alone component stretched onto the group's box must overlap the group's
//! ink ([`shape_iou`] ≥ [`MIN_FORM_IOU`], enclosures [`MIN_FORM_IOU_ENCLOSED`]) and have a similar amount of ink
//! ([`INK_RATIO`]; an enclosure's outer part at most [`INK_RATIO_OUTER`]).
//!
//! **Choice rule.** For a planned character, each part that is an encoded character takes, among
//! the harvested forms of that component in that slot of that layout, the form whose source
//! character's *other* parts are most like this character's other parts: distance 0 for the same
//! component, else `PARTNER_BASE` + |Δ ln aspect| + ½ |Δ ln ink| + ¼ |Δ ln(contours + 1)| of the
//! stand-alone partners (aspect = bbox width / height, ink = filled area / em area), summed over the
//! other slots; plus `IOU_WEIGHT` · (1 − IoU) so that forms that agree with their component win ties;
//! ties by the source's code point. In an enclosure the inner form is chosen first, and when its
//! source has the same outer component the outer form is taken from that same source (the pair as
//! drawn together).
//!
//! **Fit.** A harvested form goes where the best [`CONSENSUS`] candidates of its slot put their
//! component (their boxes' weighted mean, each axis scaled at most to [`AXIS_SCALE`]): the chosen
//! form gives the shape, its peers the position. Side by side (⿰ ⿱ ⿲ ⿳), each boundary between
//! neighbouring slots is the weighted mean of the boundaries measured in both slots' candidates'
//! sources (with their mean gap); when the parts already meet it (within 1 % of the em) nothing
//! moves, otherwise each part keeps its outer edge and its inner edge moves to the common boundary
//! (scale along the layout axis clamped to [`AXIS_SCALE`], then centred), so parts neither collide
//! nor leave a gap. Enclosures: the inner part goes into the mean inner box of the outer form's
//! candidates' sources (or of the fallback's placement), scaled with a limited aspect change.
//!
//! **Three parts.** A three-part source (⿲ ⿳) one of whose groups fails the shape check, and
//! only that, is kept when every group spans its component across the axis ([`PARTIAL_SPAN`]):
//! the groups that pass are forms, every group's box is evidence of where the rows or columns
//! are. A boundary neither of whose slots has three-part candidates takes the third slot's; the
//! boundaries of ⿳ also weigh the two-part sources of an outer part that has no three-part
//! candidate ([`TWO_PART_EVIDENCE`]), and every three-part boundary the rows (columns) its
//! components' shares of a stack give (`Shares`, [`SHARE_WEIGHT`]). A slot whose component has no
//! three-part form there borrows two-part forms (`lend_forms`): the left and middle columns of
//! ⿲ the ⿰ left forms, the right column the right ones, the top and middle rows of ⿳ the ⿱ top
//! forms, the bottom row the ⿱ bottom forms. Borrowed forms are shapes only: they never count
//! as candidates of a boundary.
//!
//! **Every part present.** A harvested form must be its whole component: a source is also rejected
//! when a group's contour count differs from its stand-alone component's ([`CONTOUR_RATIO`]: a cut
//! at the wrong gap leaves 刂 of 则 in 铡 and puts 贝 with 钅; the other checks pass such pieces,
//! a piece stretched onto its own box looks much like the squeezed whole). And a form whose fit
//! would need a scale well beyond its limit ([`CLAMP_EVIDENCE`]) is refused for that character:
//! the slot is chosen again among the other sources' forms, then falls back.
//!
//! **Detached strokes.** A stroke of an enclosure's outer part that reaches none of the surrounded
//! sides (辶's dot, 气's middle stroke, 疒's dots) is cut with the inner part; it is given back to
//! the outer part before the checks (`harvest_one`: by contour counts for ⿺, by the stroke's
//! place in the component's own glyph for the others).
//!
//! **Outer parts drawn without their own inner part.** Some designs put a new part *in place of*
//! the outer component's own inner part: 麋 麇 麈 ⿸鹿X have X where 鹿's 比 was, 虞 ⿸虍吴 drops
//! 虍's inner strokes. An enclosure's outer group is therefore also compared with the outer group
//! of its component's own glyph cut the same way (when that inner group holds at least
//! [`OWN_INNER_SHARE`] of its ink), and passes as that when it fits it better; the inner group
//! must then hold the new part contour for contour, and may take the proportions of the inner
//! part it replaces. Such forms are kept only where most of the font's characters with that outer
//! part there are drawn so (`References`).
//!
//! **Parts the font lacks.** A part it has no glyph of (氵 in a Big5 font, 𢦏 in TW-Kai) is
//! harvested from its two-part characters beside, above or around a part it has (江 河, 載 哉):
//! where the other group is that part exactly and at least [`LACKING_SOURCES`] agree in one slot,
//! the most typical group is the lacking part's reference there and its cut (`plan::CutPart`,
//! [`HarvestPlacer::cut_parts`]), and those sources are forms of the lacking part only
//! ([`lacking_references`]).
//!
//! **Fallback.** Slot by slot: parts without a character (unencoded intermediates), components
//! with no harvested form in that slot, and NL00 are placed by the fallback placer (CAR when
//! available, else geometric), then moved along the layout axis to meet the harvested neighbours.
//! Only characters the font has are sources: generated characters never are.

use std::collections::{BTreeMap, HashMap, HashSet};
use std::sync::Arc;

use kurbo::{Affine, BezPath, PathEl, Rect, Shape};
use rayon::prelude::*;

use super::geometric::{MAX_ENLARGE, axis_cuts, axis_key, contours, ranked_cut};
pub use super::geometric::contours_agree;
use super::placer::{PlaceRequest, Placed, Placer, box_to_box};
use crate::error::{Error, Result};
use crate::font::SourceFont;
use crate::ids::{IdsTable, Region};
use crate::layout::Layout;
use crate::plan::{Composition, CutKey, CutPart, CutParts, compositions_in, inked_chars};
use crate::raster;

/// A harvested group must agree with its stand-alone component stretched onto the group's box at
/// least this much ([`shape_iou`] of 24×24 rasters of the box). Chosen on Noto Sans CJK SC's
/// held-out characters (all-layout IoU 0.659 at 0.5, 0.672 at 0.7, 0.672 at 0.8).
pub const MIN_FORM_IOU: f64 = 0.75;
/// The same for enclosures, whose outer parts change most between characters (NL03 held-out IoU
/// 0.555 at 0.5, 0.547 at 0.7).
pub const MIN_FORM_IOU_ENCLOSED: f64 = 0.5;
/// The largest |ln| of the ratio between the aspect of a ⿺ outer group whose detached strokes
/// `detached_to_outer` moved back and its stand-alone component's (as [`INNER_ASPECT`]). Over
/// the development fonts' repaired sources (111 and 243) the median is 0.003 / 0.04 and the
/// largest after 鶗 ⿺是鳥 (0.53 / 0.56, 是 without its 日) are ⿺辶X with a tall inner part (遝
/// 0.37, 遮 0.38): 0.5 refuses 鶗 alone on both. Its 15 new ⿺是X in TW-Kai's completion, drawn
/// without 日 before, are skipped (the rebuild test then distrusts 是 there); held-out, TW-Kai's
/// 韙 and 匙 (1.44 and 1.84 px) are skipped the same way (NL03 1.040 → 1.036 px, over 2 % 18.2 →
/// 17.7 %), Noto Serif CJK SC identical.
const REPAIRED_OUTER_ASPECT: f64 = 0.5;
/// The largest share of an enclosure source's inner part's box that its outer group may ink and
/// still be a form of its component where the component has another (`from_compositions`). The
/// fonts' own enclosures ink little of it (Noto Serif CJK SC / TW-Kai: median 0.3 / 0.8 %, 98th
/// percentile 7.1 / 7.3 %); above 15 % are 5 and 3 sources (𩴾 21 %, 麢 20 %, 黶, 䬓, 麖; 飋, 颸,
/// 飂), and each of the 70 new glyphs of Noto Serif CJK SC's full completion drawn with one had
/// 14 % or more of a part's ink under the other (median 24 %). Chosen on the
/// development fonts among 0.08, 0.10, 0.12, 0.15 and none (NL03 chamfer px / share over 2 %):
/// Noto Serif CJK SC 0.729 / 5.1, 0.724 / 4.5, 0.725 / 4.5, 0.725 / 4.5, 0.728 / 4.2; TW-Kai
/// 1.036 / 18.0 (two characters fewer built), the same, 1.040 / 18.2, 1.040 / 18.2, 1.041 / 18.2.
pub const MAX_INNER_BOX_INK: f64 = 0.15;
/// The largest |ln| of the ratio between the aspect (width / height) of an enclosure's harvested
/// inner part and its stand-alone component's. A cut that leaves the inner part a piece of its
/// component, or adds a stroke of the outer part, changes its proportions, which the shape check
/// does not see (a piece stretched onto its own box looks like the squeezed whole); an inner part
/// is moved and scaled, not reshaped, by the designer. Chosen on the development fonts among 0.3,
/// 0.5, 0.8 and none (share over 2 % of the em, Noto Serif CJK SC / TW-Kai): 2.70 / 13.96 %,
/// 2.58 / 13.96, 2.58 / 14.01, 2.58 / 14.01 (and 1.0 for every slot: 2.67 / 14.01).
pub const INNER_ASPECT: f64 = 0.5;
/// Allowed ratio of a group's ink to its stand-alone component's ink stretched onto the group's box.
pub const INK_RATIO: (f64, f64) = (0.4, 2.5);
/// The upper ink ratio for the outer part of an enclosure. Its box is the whole surrounded side
/// whatever the cut, so a cut that gives it a piece of the inner part (Smiley Sans: 逦's 辶 with a
/// leg of 丽, 1.99× the ink, was the 辶 of 655 flagged glyphs of the full completion) shows only
/// in its ink. Development fonts: outer groups' ink ratio p95 1.35 (Noto Serif CJK SC) and 1.26
/// (TW-Kai); held-out figures the same at 1.25, 1.4, 1.6 and 2.5 (chamfer 0.707–0.708 px, 1.074).
pub const INK_RATIO_OUTER: f64 = 1.4;
/// Scale along the layout axis when a part is moved to meet its neighbour.
pub const AXIS_SCALE: (f64, f64) = (0.8, 1.15);
/// The contour check of harvested forms is [`CONTOUR_RATIO`] (in `geometric`, shared with the
/// geometric placer's statistics).
pub use super::geometric::CONTOUR_RATIO;
/// A fit that needs more than this factor beyond [`AXIS_SCALE`] along the layout axis is evidence
/// against the form: its extent disagrees with what its neighbours' sources say the slot is (a
/// piece of the component, or a source drawn in other proportions). The form is then not used; the
/// next candidate (another source) or the fallback takes the slot. Chosen on Noto Serif CJK SC
/// and TW-Kai held-out characters (share with chamfer > 2 % of the em, contour check on): no
/// refusal 5.45 % / 22.20 %, 1.0 (every clamped fit) 5.61 % / 22.97 %, 1.3 5.40 % / 22.02 %.
pub const CLAMP_EVIDENCE: f64 = 1.3;
/// [`CLAMP_EVIDENCE`] for a form borrowed by a three-part slot from a two-part source
/// (`lend_forms`). Such a form is drawn for another number of rows (日 on top of 旦 takes most of
/// its height): clamped at [`AXIS_SCALE`], it overflowed its row onto its neighbours (Smiley Sans
/// ⿳穴日心, `tests/harvest_forms.rs`). Development fonts, `eval --three-part`, NL05 IoU / chamfer
/// px / over 2 % of the em, Noto Serif CJK SC · TW-Kai: 1.3 0.438 / 0.960 / 17.2 % · 0.348 / 1.173 /
/// 31.0 %; 1.15 0.436 / 0.963 / 15.9 % · 0.348 / 1.166 / 29.7 %; 1.0 0.426 / 0.981 / 17.2 % · 0.346
/// / 1.169 / 29.7 % (glyphs with over 5 % of a part's ink under another: 13 · 8 at 1.3, 12 · 6).
pub const BORROWED_CLAMP_EVIDENCE: f64 = 1.15;
/// Re-choices per request after forms were refused for their fit.
const MAX_RECHOICE: usize = 4;
/// Weight of the two-part sources' boundaries in a three-part character's (⿲, ⿳), relative to
/// the three-part candidates', for an outer part with no three-part candidate: the boundary under
/// the top part of ⿳ABC is then also where the ⿱ sources with A on top put theirs, ranked by how
/// like B and C together their bottom part is (`HarvestPlacer::two_part_peers`); the same for
/// C at the bottom. A font has a few ⿳ sources per component at most and often hundreds of ⿱
/// ones. Chosen on the development fonts (docs/results.md, "Three-part rows and columns from
/// more sources"): ⿳ 0.25 (0.5 and 0.75 lost TW-Kai's tail), ⿲ none (0.5 cost Noto Serif CJK
/// SC 0.05 NL04 IoU: two columns leave the middle part less room than one column beside it).
/// Since only three-part candidates count as a slot's candidates (lent forms do not: "Outer rows
/// of ⿳ from stacks of two"), ⿲ gains from a little: NL04 at 0 / 0.05 / 0.1 / 0.15 / 0.25,
/// Noto Serif CJK SC 0.555 / 0.565 / 0.564 / **0.566** / 0.564 IoU (0.779 / 0.752 / 0.749 / 0.746
/// / 0.749 px), TW-Kai 0.979 / 0.975 / 0.976 / 0.976 / 0.979 px; ⿳ at 0.1 / 0.5 / 1 still lost
/// TW-Kai's tail (28.3 / 29.0 / 28.3 % against 26.9 % at 0.25).
/// Only where the three-part candidates are missing: used beside them too, the font's own ⿳
/// sequences that wrap a part in 衣 (袞 ⿳亠㕣𧘇) lost (Noto Serif CJK SC 0.96 → 1.20 px), since
/// ⿱亠X draws 亠 higher above its partner than 衣's top sits above the wrapped part.
pub const TWO_PART_EVIDENCE: (f64, f64) = (0.15, 0.25);
/// Weight of a three-part character's boundaries by its components' shares (`Shares`), as a
/// multiple of its candidates' total weight (at least 1), columns (⿲) and rows (⿳). Chosen on
/// the development fonts (docs/results.md, "Three-part rows and columns from more sources, and
/// row shares"): rows 0.25 / 0.5 / 1 / 2 / 4 gave Noto Serif CJK SC NL05 IoU 0.400 / 0.403 / 0.400 / 0.395 / 0.386 at ridge 3, and at
/// ridge 0.3 weight 2 had the lowest share over 2 % of the em on both fonts; columns 0.5 and 1
/// about equal (1 chosen: 6.1 / 15.6 % over 2 % against 7.2 / 15.0 %). On two-part characters
/// (⿱, weight 0.25–1) NL02 moved by less than 0.005 IoU either way: not used there.
pub const SHARE_WEIGHT: (f64, f64) = (1.0, 2.0);
/// Ridge of the appetites, in sources (0.1 / 0.3 / 1 / 3 / 10 tried; 0.3 chosen).
pub const SHARE_RIDGE: f64 = 0.3;
/// Partner distance for a different component (the same one is 0).
const PARTNER_BASE: f64 = 0.3;
const IOU_WEIGHT: f64 = 0.3;
const RASTER: usize = 24;

/// Consensus: a harvested form is placed where the best [`CONSENSUS`] candidates of its slot put
/// that component (their boxes' mean, each weighted `exp(−Δscore / CONSENSUS_TAU)` against the
/// chosen form's score), not where its one source happened to put it. Where a component sits
/// varies from character to character around the place its partners call for; one neighbour's
/// position carries that variation whole, the mean of several does not (a nearest neighbour's
/// error has about twice the variance of the mean's). Chosen on the development fonts (`eval
/// --placer auto`, share over 2 % of the em, Noto Serif CJK SC / TW-Kai): one source 3.57 % /
/// 20.86 %; 3 sources unweighted 3.61 / 17.50; 5: 3.35 / 15.48; 9: 2.94 / 15.38; 20: 3.16 /
/// 14.67; 40: 3.23 / 14.88; 20 weighted (τ 0.5) 3.11 / 14.38; 12 weighted 3.01 / 14.66, with the
/// enclosures' inner box from the outer part's candidates too 2.92 / 14.23. With the partner
/// effects (which correct each candidate's boundary for its partner, so fewer candidates suffice;
/// docs/results.md, "Partner effects"): 1 source 2.35 / 17.62; 5: 2.32 / 13.18; **8: 2.51 /
/// 12.64**; 12: 2.60 / 12.79; 20: 2.60 / 12.67.
pub const CONSENSUS: usize = 8;
/// Weight scale of the consensus (score units; see [`CONSENSUS`]).
pub const CONSENSUS_TAU: f64 = 0.5;
/// Further cuts (the next widest clean gaps) tried when the widest gap's groups of a ⿰ or ⿱
/// character fail the checks (`harvest_one`). Chosen on the development fonts (share over 2 % of
/// the em, Noto Serif CJK SC / TW-Kai), retrying after a contour refusal: none 2.27 / 11.55 %,
/// 1: 2.22 / 11.37 %, 2: 2.27 / 10.40 %, 4: 2.25 / 9.68 %, 10: the same as 4; 4 after any
/// refusal: 2.13 / 9.47 %.
pub const RECUTS: usize = 4;
/// A component's own detached stroke is a contour of a character's inner group whose box, centred
/// on the expected one, overlaps it at least this much ([`own_strokes_to_outer`]) …
pub const OWN_STROKE_IOU: f64 = 0.5;
/// … and whose centre is at most this share of the outer part's size from the expected place.
pub const OWN_STROKE_NEAR: f64 = 0.12;
/// A stroke moves back to a ⿺ outer part whose component has strokes of its own in its inner
/// group ([`like_own_stroke`]) when its height is within these ratios of such a stroke's …
pub const MOVED_STROKE_HEIGHT: (f64, f64) = (0.7, 1.0 / 0.7);
/// … and its centre within this share of the part's height of that stroke's. Set on the
/// development fonts (Noto Serif CJK SC, TW-Kai, and AR PL KaitiM Big5 for these rules) on the
/// strokes that hold counters: 是's 日 and 風's 虫 of 24 sources, all drawn so; the one refused,
/// 䬖's 白 (TW-Kai), is 0.61 of the height of 風's 虫 and 0.37 of the height from it.
pub const MOVED_STROKE_NEAR: f64 = 0.25;
/// An enclosure's outer part is also compared with its own outer group ([`References`]) when its
/// own inner group holds at least this share of its ink.
pub const OWN_INNER_SHARE: f64 = 0.2;

/// A slot's consensus candidates: (source index, weight), the chosen form first (weight 1).
type Peers = Vec<(u32, f64)>;

/// Contour groups of a composed character, one `BezPath` per slot (IDS order), the contours exactly
/// as drawn and in their original order, or `None` when the character does not split cleanly.
///
/// Like `geometric::split_contours`, but returning the contours: a counter (hole, a contour wound
/// against the largest contour) goes with the smallest filled contour that contains it; the filled
/// contours are then grouped (widest gaps along the layout axis; for enclosures, the outer part is
/// every filled contour that reaches a surrounded side).
pub fn split_contour_groups(outline: &BezPath, layout: Layout) -> Option<Vec<BezPath>> {
    split_contour_groups_at(outline, layout, 0)
}

/// The groups of [`split_contour_groups`] with a two-part side-by-side layout (⿰ ⿱) cut at its
/// `rank`-th widest gap (0: the widest) among the clean ones (overlap under a tenth of the extent);
/// `None` when there is no such cut. Other layouts: rank 0 only.
pub fn split_contour_groups_at(outline: &BezPath, layout: Layout, rank: usize) -> Option<Vec<BezPath>> {
    if rank > 0 && !matches!(layout, Layout::LeftRight | Layout::TopBottom) {
        return None;
    }
    let cs = contours(outline);
    let info: Vec<(Rect, f64)> = cs.iter().map(|c| (c.bounding_box(), c.area())).collect();
    let valid: Vec<usize> = (0..cs.len()).filter(|&i| info[i].1.abs() > 0.0).collect();
    if valid.len() < 2 {
        return None;
    }
    let big = *valid.iter().max_by(|&&a, &&b| info[a].0.area().total_cmp(&info[b].0.area()))?;
    let sign = info[big].1.signum();
    // units: (filled contour, its holes)
    let mut units: Vec<(usize, Vec<usize>)> = valid.iter().filter(|&&i| info[i].1.signum() == sign).map(|&i| (i, Vec::new())).collect();
    for &h in valid.iter().filter(|&&i| info[i].1.signum() != sign) {
        let hb = info[h].0;
        let start = cs[h].elements().iter().find_map(|e| if let PathEl::MoveTo(p) = e { Some(*p) } else { None });
        let host = units
            .iter()
            .enumerate()
            .filter(|(_, (f, _))| {
                let fb = info[*f].0;
                fb.x0 <= hb.x0 + 1.0 && fb.y0 <= hb.y0 + 1.0 && fb.x1 >= hb.x1 - 1.0 && fb.y1 >= hb.y1 - 1.0 && start.is_none_or(|p| cs[*f].winding(p) != 0)
            })
            .min_by(|a, b| info[a.1.0].0.area().total_cmp(&info[b.1.0].0.area()))
            .map(|(k, _)| k);
        match host {
            Some(k) => units[k].1.push(h),
            None => units.push((h, Vec::new())),
        }
    }
    let n = units.len();
    let arity = layout.arity();
    if n < arity {
        return None;
    }
    let ub: Vec<Rect> = units.iter().map(|u| info[u.0].0).collect();
    let all = ub.iter().skip(1).fold(ub[0], |a, b| a.union(*b));
    let mut slot_of = vec![0usize; n];
    match layout {
        Layout::LeftRight | Layout::TopBottom | Layout::LeftMiddleRight | Layout::TopMiddleBottom => {
            let horizontal = matches!(layout, Layout::LeftRight | Layout::LeftMiddleRight);
            let mut order: Vec<usize> = (0..n).collect();
            order.sort_by(|&a, &b| axis_key(&ub[a], horizontal).total_cmp(&axis_key(&ub[b], horizontal)));
            let sorted: Vec<Rect> = order.iter().map(|&u| ub[u]).collect();
            let extent = if horizontal { all.width() } else { all.height() };
            let cuts = if rank == 0 { axis_cuts(&sorted, horizontal, arity, extent)? } else { vec![ranked_cut(&sorted, horizontal, extent, rank)?] };
            for (pos, &u) in order.iter().enumerate() {
                slot_of[u] = cuts.iter().filter(|&&k| pos > k).count();
            }
        }
        Layout::Enclosed(e) => {
            let tol = 0.06 * all.width().max(all.height());
            let (l, r, t, b) = e.sides();
            for (u, bb) in ub.iter().enumerate() {
                let touches = (l && bb.x0 - all.x0 < tol) || (r && all.x1 - bb.x1 < tol) || (t && all.y1 - bb.y1 < tol) || (b && bb.y0 - all.y0 < tol);
                slot_of[u] = if touches { 0 } else { 1 };
            }
        }
        Layout::Single => return None,
    }
    let mut idx: Vec<Vec<usize>> = vec![Vec::new(); arity];
    for (u, (f, holes)) in units.iter().enumerate() {
        idx[slot_of[u]].push(*f);
        idx[slot_of[u]].extend(holes.iter().copied());
    }
    if idx.iter().any(|v| v.is_empty()) {
        return None;
    }
    Some(
        idx.into_iter()
            .map(|mut v| {
                v.sort_unstable();
                // At its size: the accepted groups are kept as forms for the whole run.
                let mut els = Vec::with_capacity(v.iter().map(|&i| cs[i].elements().len()).sum());
                for i in v {
                    els.extend_from_slice(cs[i].elements());
                }
                BezPath::from_vec(els)
            })
            .collect(),
    )
}

/// A stand-alone glyph's shape features.
#[derive(Debug, Clone, Copy)]
struct Feat {
    bbox: Rect,
    /// `ln_aspect` of the ink box (kept, not recomputed: a candidate's score takes it for every
    /// partner of every candidate).
    aspect: f64,
    /// |filled area| in font units².
    ink: f64,
    contours: usize,
}

fn feat(p: &BezPath, bbox: Rect) -> Feat {
    let n = p.elements().iter().filter(|e| matches!(e, PathEl::MoveTo(_))).count();
    Feat { bbox, aspect: ln_aspect(bbox), ink: p.area().abs(), contours: n }
}

/// The features of two parts of a request as one stand-alone partner, side by side (`columns`)
/// or stacked along the layout axis: what a two-part source's partner stands for beside an
/// outer part of a three-part character ([`HarvestPlacer::two_part_peers`]).
fn together(columns: bool, p: &super::placer::Part<'_>, q: &super::placer::Part<'_>) -> Feat {
    let (fp, fq) = (feat(p.outline, p.bbox), feat(q.outline, q.bbox));
    let (w, h) = if columns {
        (p.bbox.width() + q.bbox.width(), p.bbox.height().max(q.bbox.height()))
    } else {
        (p.bbox.width().max(q.bbox.width()), p.bbox.height() + q.bbox.height())
    };
    Feat { bbox: Rect::new(0.0, 0.0, w, h), aspect: ln_aspect(Rect::new(0.0, 0.0, w, h)), ink: fp.ink + fq.ink, contours: fp.contours + fq.contours }
}

/// Contours with ink (a zero-area contour is no stroke; `split_contour_groups` drops them).
fn inked_contours(p: &BezPath) -> usize {
    contours(p).iter().filter(|c| c.area().abs() > 0.0).count()
}

fn ln_aspect(b: Rect) -> f64 {
    (b.width().max(1.0) / b.height().max(1.0)).ln()
}

/// Distance between two stand-alone shapes (features in their own ems).
fn feat_dist(a: &Feat, a_em: f64, b: &Feat, b_em: f64) -> f64 {
    let ia = (a.ink / a_em).max(1e-6);
    let ib = (b.ink / b_em).max(1e-6);
    (a.aspect - b.aspect).abs() + 0.5 * (ia / ib).ln().abs() + 0.25 * ((a.contours as f64 + 1.0) / (b.contours as f64 + 1.0)).ln().abs()
}

/// Maps rectangle `r` onto the `size × size` image (y down).
fn rect_to_pixels(r: Rect, size: usize) -> Affine {
    let s = size as f64;
    let sx = s / r.width().max(1e-3);
    let sy = s / r.height().max(1e-3);
    Affine::new([sx, 0.0, 0.0, -sy, -r.x0 * sx, r.y1 * sy])
}

/// One harvested source character: its parts' positional forms.
struct SourceChar {
    ch: char,
    parts: Vec<char>,
    /// The outer part passed as its own outer group, not as the whole component ([`References`]).
    own_outer: bool,
    /// Per slot: the group's ink box (font units, in the em of the harvest font).
    boxes: Vec<Rect>,
    outlines: Vec<Arc<BezPath>>,
    /// Per slot: the group's shape IoU with its stand-alone component; `None` where a three-part
    /// source's group is not a form of its component (穴's 八 in 窗 ⿳宀八囱: the cut is right,
    /// every group has its component's contours, but 八 is drawn flatter than the stand-alone
    /// 八): its box still says where the rows are (`judge_groups`), it is never placed; and where
    /// an enclosure's inner group is its whole component drawn in other proportions
    /// (`Slot::BoxOnly`): its box says where a new inner part goes.
    ious: Vec<Option<f64>>,
    /// A two-part source's form lent to a slot of a three-part layout that has no form of its
    /// component (`lend_forms`): only that slot is a form; its other slots are no rows or columns
    /// of the layout, and its `parts` keep the two-part source's partner next to the lent slot
    /// (for ranking the borrowed forms by their partner, `HarvestPlacer::choose`).
    borrowed: bool,
    /// A source of a part the font lacks ([`lacking_references`]): a form of that part only. The
    /// part effects and row shares are fitted without it: with them, the font's own characters
    /// rebuilt further off for parts beside such a part (LXGW WenKai's 夊 under ⿱, Smiley Sans's
    /// 牛, AR PL KaitiM Big5's 卜), which the rebuild test then distrusted.
    lacking: bool,
}

/// A harvested positional form (for inspection and tests).
#[derive(Debug, Clone, Copy)]
pub struct Form<'a> {
    /// The character it was drawn in.
    pub source: char,
    pub outline: &'a BezPath,
    pub bbox: Rect,
    /// Raster IoU with the stand-alone component stretched onto `bbox`.
    pub iou: f64,
}

/// Counts of the harvest, per layout code: (compositions, split cleanly, accepted).
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct HarvestStats {
    pub per_layout: BTreeMap<String, (usize, usize, usize)>,
    /// Per layout code: sources rejected for their ink, for their shape.
    pub rejected: BTreeMap<String, (usize, usize)>,
    /// Per layout code: sources rejected for their contour count (a piece of a component, or a
    /// component with a piece of its neighbour).
    pub rejected_contours: BTreeMap<String, usize>,
    /// Accepted sources by their lowest slot IoU, in tenths (0.3–0.4 → bin 3).
    pub iou_histogram: [usize; 10],
    pub seconds: f64,
}

impl HarvestStats {
    pub fn accepted(&self) -> usize {
        self.per_layout.values().map(|v| v.2).sum()
    }
    pub fn compositions(&self) -> usize {
        self.per_layout.values().map(|v| v.0).sum()
    }
}

/// What the harvest found: every accepted source character's positional forms, indexed by
/// (layout, slot, component). It does not depend on the fallback placer, so placers with other
/// fallbacks share one ([`HarvestPlacer::with_fallback`]).
struct Forms {
    sources: Vec<SourceChar>,
    /// (layout, slot, component) → indices into `sources`.
    index: HashMap<(Layout, usize, char), Vec<u32>>,
    /// Stand-alone features of every component harvested.
    feats: HashMap<char, Feat>,
    /// The em box of the harvest font.
    em: Rect,
    /// Where each component puts the boundaries of side-by-side characters ([`PartEffects`]).
    effects: PartEffects,
    /// How much height each component takes in a stack (`Shares`).
    shares: Shares,
    /// The parts the font lacks, as its characters draw them in each slot ([`lacking_references`]).
    cut: Arc<CutParts>,
}

/// One source's rows for [`Shares::fit`]: (layout, (columns?, component) per row, centred log
/// row heights).
type ShareObs = (Layout, Vec<(bool, char)>, Vec<f64>);

/// Shares of the rows of stacked parts (⿱ ⿳) and of the columns of parts side by side (⿰ ⿲):
/// a source is cut at the midpoints between its parts' boxes, and the log extent of each row,
/// less the mean of the source's rows, is modelled as `slot[(layout, i)] + appetite[c_i] − the
/// mean appetite of the source's parts`. A component's appetite (rows and columns apart) is
/// learned from every stack it is in, two parts or three, ridge [`SHARE_RIDGE`] in sources: a
/// font has hundreds of ⿱ sources and a few ⿳ ones per component, and how much height 宀 or 皿
/// takes is much the same in both. Used for three-part characters ([`SHARE_WEIGHT`]).
#[derive(Default)]
struct Shares {
    appetite: HashMap<(bool, char), f64>,
    slot: HashMap<(Layout, usize), f64>,
}

impl Shares {
    fn fit(sources: &[SourceChar], layouts: &[Layout], em: Rect) -> Shares {
        let mut obs: Vec<ShareObs> = Vec::new();
        for (s, &layout) in sources.iter().zip(layouts).filter(|(s, _)| !s.lacking) {
            let columns = match layout {
                Layout::TopBottom | Layout::TopMiddleBottom => false,
                Layout::LeftRight | Layout::LeftMiddleRight => true,
                _ => continue,
            };
            // along the axis, from the top or the left: (start, end) of each part
            let span = |b: &Rect| if columns { (b.x0, b.x1) } else { (-b.y1, -b.y0) };
            let n = s.parts.len();
            let mut edges = vec![span(&s.boxes[0]).0];
            for k in 0..n - 1 {
                edges.push((span(&s.boxes[k]).1 + span(&s.boxes[k + 1]).0) / 2.0);
            }
            edges.push(span(&s.boxes[n - 1]).1);
            let rows: Vec<f64> = (0..n).map(|i| edges[i + 1] - edges[i]).collect();
            if rows.iter().any(|&h| h < 0.02 * em.height()) {
                continue;
            }
            let logs: Vec<f64> = rows.iter().map(|h| h.ln()).collect();
            let m = logs.iter().sum::<f64>() / n as f64;
            obs.push((layout, s.parts.iter().map(|&c| (columns, c)).collect(), logs.iter().map(|l| l - m).collect()));
        }
        let mut sh = Shares::default();
        for _ in 0..12 {
            // slot terms: mean residual per (layout, slot)
            let mut acc: HashMap<(Layout, usize), (f64, f64)> = HashMap::new();
            for (l, cs, y) in &obs {
                let ubar = cs.iter().map(|c| sh.appetite.get(c).copied().unwrap_or(0.0)).sum::<f64>() / cs.len() as f64;
                for (i, c) in cs.iter().enumerate() {
                    let e = acc.entry((*l, i)).or_default();
                    e.0 += y[i] - (sh.appetite.get(c).copied().unwrap_or(0.0) - ubar);
                    e.1 += 1.0;
                }
            }
            sh.slot = acc.into_iter().map(|(k, v)| (k, v.0 / v.1)).collect();
            // appetites: ridge mean of the residual with the others' appetites as they are
            let mut acc: HashMap<(bool, char), (f64, f64)> = HashMap::new();
            for (l, cs, y) in &obs {
                let n = cs.len() as f64;
                let u: Vec<f64> = cs.iter().map(|c| sh.appetite.get(c).copied().unwrap_or(0.0)).collect();
                let usum: f64 = u.iter().sum();
                for (i, c) in cs.iter().enumerate() {
                    // y_i − slot = u_i (1 − 1/n) − (Σ_{j≠i} u_j)/n
                    let others = (usum - u[i]) / n;
                    let target = (y[i] - sh.slot[&(*l, i)] + others) / (1.0 - 1.0 / n);
                    let e = acc.entry(*c).or_default();
                    e.0 += target;
                    e.1 += 1.0;
                }
            }
            sh.appetite = acc.into_iter().map(|(k, v)| (k, v.0 / (v.1 + SHARE_RIDGE))).collect();
        }
        sh
    }

    /// Row heights as shares of the stack (summing to 1), for these parts of `layout`.
    fn of(&self, layout: Layout, parts: &[Option<char>]) -> Vec<f64> {
        let columns = matches!(layout, Layout::LeftRight | Layout::LeftMiddleRight);
        let a: Vec<f64> = parts.iter().enumerate().map(|(i, c)| self.slot.get(&(layout, i)).copied().unwrap_or(0.0) + c.and_then(|c| self.appetite.get(&(columns, c)).copied()).unwrap_or(0.0)).collect();
        let z: f64 = a.iter().map(|x| x.exp()).sum();
        a.iter().map(|x| x.exp() / z).collect()
    }
}

/// How far each component pushes the boundary between two neighbouring slots of side-by-side
/// characters, fitted on the harvested sources: the boundary of a source (layout, k: between slots
/// k and k+1) is modelled as `mean + before[c_k] + after[c_k+1]` (fractions of the em along the
/// layout axis; ridge [`EFFECT_RIDGE`], a few alternating passes). A consensus candidate shares one
/// component with the character being placed and has another partner; the boundary it measured is
/// corrected by the difference of the two partners' effects (a tall bottom part pushes the boundary
/// up whichever top part it has), so the estimate is of this pairing, not of the candidates'.
#[derive(Default)]
struct PartEffects {
    /// (layout, boundary k, component before it) → effect.
    before: HashMap<(Layout, usize, char), f64>,
    /// (layout, boundary k, component after it) → effect.
    after: HashMap<(Layout, usize, char), f64>,
}

/// Ridge of the part effects, in sources: a component seen in n sources keeps n / (n + ridge) of
/// its mean residual.
pub const EFFECT_RIDGE: f64 = 3.0;
/// How much of the partners' difference of effects a candidate's boundary is moved by, side by
/// side (⿰) and stacked (⿱). Chosen on the development fonts (`eval --placer auto`, IoU / share
/// over 2 % of the em, Noto Serif CJK SC / TW-Kai; see docs/results.md, "Partner effects").
pub const EFFECT_WEIGHT: (f64, f64) = (1.0, 0.5);

/// Position of a boundary between slots `k` and `k + 1` of a side-by-side source, as a fraction of
/// the em along the layout axis (from the left, or from the top).
fn boundary_at(layout: Layout, boxes: &[Rect], k: usize, em: Rect) -> f64 {
    if matches!(layout, Layout::LeftRight | Layout::LeftMiddleRight) {
        ((boxes[k].x1 + boxes[k + 1].x0) / 2.0 - em.x0) / em.width().max(1e-9)
    } else {
        (em.y1 - (boxes[k].y0 + boxes[k + 1].y1) / 2.0) / em.height().max(1e-9)
    }
}

/// A boundary observation of [`PartEffects::fit`]: (layout, boundary k, component before it,
/// component after it, boundary).
type BoundaryObs = (Layout, usize, char, char, f64);

/// One pass of [`PartEffects::fit`]: each component's ridge-shrunk mean residual on its side of
/// the boundaries (`mine`), the effects of the components on the other side (`theirs`, in
/// `other`) taken out.
fn ridge_pass(obs: &[BoundaryObs], mean: &HashMap<(Layout, usize), f64>, other: &HashMap<(Layout, usize, char), f64>, mine: impl Fn(&BoundaryObs) -> char, theirs: impl Fn(&BoundaryObs) -> char) -> HashMap<(Layout, usize, char), f64> {
    let mut acc: HashMap<(Layout, usize, char), (f64, f64)> = HashMap::new();
    for o in obs {
        let r = o.4 - mean[&(o.0, o.1)] - other.get(&(o.0, o.1, theirs(o))).copied().unwrap_or(0.0);
        let e = acc.entry((o.0, o.1, mine(o))).or_default();
        e.0 += r;
        e.1 += 1.0;
    }
    acc.into_iter().map(|(k, v)| (k, v.0 / (v.1 + EFFECT_RIDGE))).collect()
}

impl PartEffects {
    fn fit(sources: &[SourceChar], layouts: &[Layout], em: Rect) -> PartEffects {
        let mut obs: Vec<BoundaryObs> = Vec::new();
        for (s, &layout) in sources.iter().zip(layouts).filter(|(s, _)| !s.lacking) {
            if !matches!(layout, Layout::LeftRight | Layout::TopBottom) {
                continue;
            }
            for k in 0..s.parts.len().saturating_sub(1) {
                obs.push((layout, k, s.parts[k], s.parts[k + 1], boundary_at(layout, &s.boxes, k, em)));
            }
        }
        let mut mean: HashMap<(Layout, usize), (f64, f64)> = HashMap::new();
        for o in &obs {
            let e = mean.entry((o.0, o.1)).or_default();
            e.0 += o.4;
            e.1 += 1.0;
        }
        let mean: HashMap<(Layout, usize), f64> = mean.into_iter().map(|(k, v)| (k, v.0 / v.1)).collect();
        let mut fx = PartEffects::default();
        for _ in 0..8 {
            fx.before = ridge_pass(&obs, &mean, &fx.after, |o| o.2, |o| o.3);
            fx.after = ridge_pass(&obs, &mean, &fx.before, |o| o.3, |o| o.2);
        }
        fx
    }
}

/// The `harvest` placer (see the module documentation).
pub struct HarvestPlacer {
    forms: Arc<Forms>,
    fallback: Box<dyn Placer>,
    /// Candidates averaged per slot ([`CONSENSUS`]; 1: the chosen form where its source drew it).
    consensus: usize,
    /// Candidates' boundaries corrected for their partners ([`PartEffects`]).
    partner_effects: bool,
    /// Forms chosen already, per request ([`Prescribed`]).
    prescribed: Option<Arc<Prescribed>>,
    pub stats: HarvestStats,
}

/// The source character whose form each slot of a request takes (`None`: the fallback places
/// it), keyed by the request's layout, parts and target. A variable font's masters are composed
/// with the default's choices (`crate::vary`): the same forms, fitted where the master's
/// candidates put them, so that the master's glyph has the default's points.
pub type Prescribed = HashMap<(Layout, Vec<Option<char>>, Option<char>), Vec<Option<char>>>;

/// The key of a request in [`Prescribed`].
pub fn prescription_key(r: &PlaceRequest<'_>) -> (Layout, Vec<Option<char>>, Option<char>) {
    (r.layout, r.parts.iter().map(|p| p.ch).collect(), r.target)
}

/// Outcome of harvesting one composition.
enum Harvest {
    NoSplit,
    /// Implausible group: its ink (true) or its shape (false) differs from the component's.
    Rejected(bool),
    /// A group's contour count differs from the component's ([`CONTOUR_RATIO`]).
    RejectedContours,
    Ok(SourceChar),
}

impl HarvestPlacer {
    /// Harvests every composition of the font.
    pub fn from_font(font: &SourceFont, table: &IdsTable, region: Region, fallback: Box<dyn Placer>) -> Result<HarvestPlacer> {
        let have = inked_chars(font);
        let comps = compositions_in(&have, table, region);
        Ok(HarvestPlacer::from_compositions(font, &comps, font.em_box(), fallback))
    }

    /// Harvests the given compositions only (eval passes its training split).
    pub fn from_compositions(font: &SourceFont, comps: &[Composition], em: Rect, fallback: Box<dyn Placer>) -> HarvestPlacer {
        HarvestPlacer::from_compositions_lacking(font, comps, &[], em, fallback)
    }

    /// Like [`HarvestPlacer::from_compositions`], also harvesting the parts the font lacks from
    /// its characters around or beside a part it has (`plan::lacking_compositions`: 𢦏 from 載
    /// 哉 栽 in a font without 𢦏, 氵 from 江 河 in one without 氵), in each slot where enough of
    /// them agree on the part ([`lacking_references`]): forms of that part there, and its cut
    /// ([`HarvestPlacer::cut_parts`]). Without them an enclosure around a composed part has no
    /// room a designer drew (`compose::MAX_COMPOSED_OUTER_OVERLAP`).
    pub fn from_compositions_lacking(font: &SourceFont, comps: &[Composition], lacking: &[Composition], em: Rect, fallback: Box<dyn Placer>) -> HarvestPlacer {
        let t0 = std::time::Instant::now();
        // Stand-alone components.
        let mut comp_gids: Vec<(char, skrifa::GlyphId)> = comps.iter().flat_map(|c| c.parts.iter().copied()).collect();
        comp_gids.retain(|x| x.1 != skrifa::GlyphId::NOTDEF);
        comp_gids.sort_unstable_by_key(|x| x.0);
        comp_gids.dedup_by_key(|x| x.0);
        let mut standalone: HashMap<char, Standalone> = comp_gids
            .par_iter()
            .filter_map(|&(c, g)| {
                let p = font.outline(g).ok()?;
                if p.elements().is_empty() {
                    return None;
                }
                Some((c, standalone_of(p)))
            })
            .collect();
        // Each enclosure's outer part as it surrounds its own inner part, where its glyph has one
        // (鹿 ⿸{55}比 → the 鹿 without 比): the other whole form such a part takes.
        let mut outers: Vec<(Layout, char, skrifa::GlyphId)> =
            comps.iter().filter(|c| matches!(c.layout, Layout::Enclosed(_))).map(|c| (c.layout, c.parts[0].0, c.parts[0].1)).collect();
        outers.sort_unstable_by_key(|x| (x.0.code(), x.1));
        outers.dedup_by_key(|x| (x.0, x.1));
        // Per outer component: its glyph cut in the layout; the boxes of the filled contours the
        // cut puts inside (its detached strokes), and its outer group when the inner one is a real
        // part, not a dot or a short stroke (辶 疒 气, a tenth of the ink) that the cut may hand to
        // the new part and the inner part's checks would not see.
        type OwnCut = (Option<(Rect, Vec<(Rect, usize)>)>, Option<(Standalone, Rect)>);
        let cuts: Vec<((Layout, char), OwnCut)> = outers
            .par_iter()
            .filter_map(|&(layout, c, g)| {
                let p = font.outline(g).ok()?;
                let mut groups = split_contour_groups(&p, layout)?;
                let inner = groups.pop()?;
                let outer = groups.pop()?;
                let boxes = filled_with_holes(&inner);
                let strokes = (!boxes.is_empty()).then(|| (p.bounding_box(), boxes));
                let real = inked_contours(&inner) > 0 && inked_contours(&outer) > 0 && inner.area().abs() >= OWN_INNER_SHARE * p.area().abs();
                let own = real.then(|| (standalone_of(outer), inner.bounding_box()));
                Some(((layout, c), (strokes, own)))
            })
            .collect();
        let mut own_strokes = HashMap::new();
        let mut own_outer = HashMap::new();
        for (key, (strokes, own)) in cuts {
            own_strokes.extend(strokes.map(|v| (key, v)));
            own_outer.extend(own.map(|v| (key, v)));
        }
        let (lacking, cut) = lacking_references(font, lacking, &mut standalone);
        let by_slot = cut.iter().map(|(k, p)| (*k, standalone_of(p.outline.as_ref().clone()))).collect();
        let refs = References { whole: standalone, lacking: by_slot, own_outer, own_strokes };
        let mut results: Vec<(Layout, Harvest)> = comps.par_iter().filter(|c| c.layout != Layout::Single).map(|c| (c.layout, harvest_one(font, c, &refs))).collect();
        // The sources of a part the font lacks, by the cuts that gave its reference: forms of that
        // part only, their inner groups saying where its room is (an inner form drawn for a
        // part the font lacks drew held-out ⿸尸几 and ⿸疒可 worse).
        results.extend(
            lacking
                .into_par_iter()
                .map(|(c, groups)| match judge_groups(&c, groups, &refs) {
                    Harvest::Ok(mut s) => {
                        if let Some(k) = lacking_slot(&c) {
                            s.ious[1 - k] = None;
                        }
                        s.lacking = true;
                        (c.layout, Harvest::Ok(s))
                    }
                    h => (c.layout, h),
                })
                .collect::<Vec<_>>(),
        );
        let standalone = refs.whole;
        // An outer part's own outer group is its form in a slot only where most of the font's
        // characters with it there draw it so (麋 麇 麈 麂 for ⿸鹿); where most keep the whole
        // component (虎 虐 for ⿸虍), the few that pass without its inner part are cut oddly.
        let mut drawn_as: HashMap<(Layout, char), (usize, usize)> = HashMap::new();
        for (layout, h) in &results {
            if let Harvest::Ok(s) = h
                && matches!(layout, Layout::Enclosed(_))
            {
                let e = drawn_as.entry((*layout, s.parts[0])).or_default();
                if s.own_outer { e.1 += 1 } else { e.0 += 1 }
            }
        }
        let minority = |layout: Layout, s: &SourceChar| s.own_outer && drawn_as.get(&(layout, s.parts[0])).is_some_and(|&(whole, own)| own <= whole);
        let mut stats = HarvestStats::default();
        let mut sources = Vec::new();
        let mut layouts = Vec::new();
        for (layout, h) in results {
            let e = stats.per_layout.entry(layout.code()).or_default();
            e.0 += 1;
            match h {
                Harvest::NoSplit => {}
                Harvest::Rejected(ink) => {
                    e.1 += 1;
                    let r = stats.rejected.entry(layout.code()).or_default();
                    if ink { r.0 += 1 } else { r.1 += 1 }
                }
                Harvest::RejectedContours => {
                    e.1 += 1;
                    *stats.rejected_contours.entry(layout.code()).or_default() += 1;
                }
                Harvest::Ok(s) if minority(layout, &s) => {
                    e.1 += 1;
                    stats.rejected.entry(layout.code()).or_default().1 += 1;
                }
                Harvest::Ok(s) => {
                    e.1 += 1;
                    let lo = s.ious.iter().flatten().copied().fold(1.0, f64::min);
                    stats.iou_histogram[((lo * 10.0) as usize).min(9)] += 1;
                    e.2 += 1;
                    sources.push(s);
                    layouts.push(layout);
                }
            }
        }
        let (mut sources, mut layouts) = enclosure_forms(sources, layouts);
        let mut index = index_of(&sources, &layouts);
        let feats = standalone.into_iter().map(|(c, (_, f, _, _))| (c, f)).collect();
        let effects = PartEffects::fit(&sources, &layouts, em);
        let shares = Shares::fit(&sources, &layouts, em);
        lend_forms(&mut sources, &mut layouts, &mut index);
        stats.seconds = t0.elapsed().as_secs_f64();
        for (l, (n, split, ok)) in &stats.per_layout {
            let (ink, shape) = stats.rejected.get(l).copied().unwrap_or_default();
            log::debug!("harvest {l}: {n} compositions, {split} split, {ok} accepted; refused for ink {ink}, shape {shape}, contours {}", stats.rejected_contours.get(l).copied().unwrap_or_default());
        }
        HarvestPlacer { forms: Arc::new(Forms { sources, index, feats, em, effects, shares, cut: Arc::new(cut) }), fallback, consensus: CONSENSUS, partner_effects: true, prescribed: None, stats }
    }

    /// The same harvested forms with another fallback placer (the forms are not harvested again).
    pub fn with_fallback(&self, fallback: Box<dyn Placer>) -> HarvestPlacer {
        HarvestPlacer { forms: self.forms.clone(), fallback, consensus: self.consensus, partner_effects: self.partner_effects, prescribed: self.prescribed.clone(), stats: self.stats.clone() }
    }

    /// The same placer averaging `k` candidates per slot ([`CONSENSUS`]); 1 takes each slot's
    /// boundary from the chosen form's source alone (the behaviour before the consensus, for
    /// comparison; still corrected for its partner unless [`HarvestPlacer::with_partner_effects`]
    /// turns that off).
    pub fn with_consensus(mut self, k: usize) -> HarvestPlacer {
        self.consensus = k.max(1);
        self
    }

    /// The same placer with or without the partner effects ([`PartEffects`]; with them by
    /// default). `with_consensus(1).with_partner_effects(false)` places every form where its
    /// source drew it.
    pub fn with_partner_effects(mut self, on: bool) -> HarvestPlacer {
        self.partner_effects = on;
        self
    }

    /// The same placer taking, for the requests in `p`, the forms `p` names ([`Prescribed`]).
    pub fn with_prescribed(mut self, p: Arc<Prescribed>) -> HarvestPlacer {
        self.prescribed = Some(p);
        self
    }

    /// The parts the font lacks that its own characters draw alike in a slot: the plan draws such
    /// a part there by its cut, and a wrapper as a character of its own (`plan::PlanOptions::cut`).
    pub fn cut_parts(&self) -> Arc<CutParts> {
        self.forms.cut.clone()
    }

    /// The harvested forms of `component` in `slot` of `layout`.
    pub fn forms(&self, layout: Layout, slot: usize, component: char) -> Vec<Form<'_>> {
        self.forms.index
            .get(&(layout, slot, component))
            .into_iter()
            .flatten()
            .map(|&k| {
                let s = &self.forms.sources[k as usize];
                Form { source: s.ch, outline: &s.outlines[slot], bbox: s.boxes[slot], iou: s.ious[slot].unwrap_or(0.0) }
            })
            .collect()
    }

    /// Number of source characters whose forms were harvested (forms lent to three-part slots,
    /// `lend_forms`, are not counted again).
    pub fn num_sources(&self) -> usize {
        self.forms.sources.iter().filter(|s| !s.borrowed).count()
    }

    /// The chosen source (index into `sources`) for every slot of a request, `None` to fall back;
    /// `excluded` (slot, source) pairs are not candidates.
    fn choose(&self, em: Rect, r: &PlaceRequest<'_>, excluded: &[(usize, u32)]) -> (Vec<Option<u32>>, Vec<Peers>) {
        let n = r.parts.len();
        let mut out = vec![None; n];
        let mut peers = vec![Vec::new(); n];
        if r.layout == Layout::Single {
            return (out, peers);
        }
        let em_area = em.area().max(1.0);
        let pf: Vec<Feat> = r.parts.iter().map(|p| feat(p.outline, p.bbox)).collect();
        let score = |k: u32, slot: usize| -> f64 {
            let s = &self.forms.sources[k as usize];
            let mut d = IOU_WEIGHT * (1.0 - s.ious[slot].unwrap_or(0.0));
            // A form an outer slot borrowed from a two-part source: that source's partner stands
            // for the other two parts together, as in `two_part_peers` (development fonts,
            // docs/results.md "Borrowed forms ranked by their partner": NL04 0.566 → 0.571 and
            // 0.431 → 0.437 IoU, NL05 0.950 → 0.936 and 1.150 → 1.141 px with the middle's partner).
            if s.borrowed && n == 3 && slot != 1 {
                let rest = if slot == 0 { [1, 2] } else { [0, 1] };
                let t = together(r.layout == Layout::LeftMiddleRight, &r.parts[rest[0]], &r.parts[rest[1]]);
                return d + PARTNER_BASE + self.partner_dist(s.parts[1], &t, em_area);
            }
            for j in (0..n).filter(|&j| j != slot) {
                let partner = s.parts[j];
                if r.parts[j].ch == Some(partner) {
                    continue;
                }
                d += PARTNER_BASE + self.partner_dist(partner, &pf[j], em_area);
            }
            d
        };
        // An outer form from a character around a single stroke (大 of 犬 ⿺大丶, 弓 of 㢧, 井 of
        // 丼) leaves the stroke's room for the inner part: a component put there is a speck
        // (TW-Kai's ⿺大虫 read as 大). Such forms serve requests around a stroke only.
        let around_stroke = super::geometric::stroke_enclosure(r.layout, r.parts.get(1).and_then(|p| p.ch));
        let stroke_box = |k: u32| !around_stroke && super::geometric::stroke_enclosure(r.layout, self.forms.sources[k as usize].parts.get(1).copied());
        for (slot, p) in r.parts.iter().enumerate() {
            let Some(c) = p.ch else { continue };
            let Some(cands) = self.forms.index.get(&(r.layout, slot, c)) else { continue };
            let ranked: Vec<(f64, char, u32)> = cands
                .iter()
                .filter(|&&k| !excluded.contains(&(slot, k)) && r.target != Some(self.forms.sources[k as usize].ch) && !stroke_box(k))
                .map(|&k| (score(k, slot), self.forms.sources[k as usize].ch, k))
                .collect();
            peers[slot] = self.consensus_of(ranked);
            out[slot] = peers[slot].first().map(|x| x.0);
        }
        if let (Layout::Enclosed(_), Some(inner)) = (r.layout, out.get(1).copied().flatten()) {
            let s = &self.forms.sources[inner as usize];
            if r.parts[0].ch == Some(s.parts[0]) && s.ious[0].is_some() && !excluded.contains(&(0, inner)) {
                out[0] = Some(inner);
            }
        }
        if let Some(chosen) = self.prescribed.as_ref().and_then(|p| p.get(&prescription_key(r))) {
            for (slot, (o, want)) in out.iter_mut().zip(chosen).enumerate() {
                *o = match (want, r.parts[slot].ch) {
                    (Some(src), Some(c)) => self.forms.index.get(&(r.layout, slot, c)).and_then(|cands| cands.iter().copied().find(|&k| self.forms.sources[k as usize].ch == *src)),
                    _ => None,
                };
            }
        }
        (out, peers)
    }

    /// For an outer slot (0 or 2) of a three-part request, the two-part sources with its component
    /// in the same place (⿳ABC: ⿱A· for A, ⿱·C for C), ranked like [`HarvestPlacer::choose`]'s
    /// candidates with the two other parts taken as one partner: the best [`CONSENSUS`], weighted.
    fn two_part_peers(&self, em: Rect, r: &PlaceRequest<'_>, outer: usize) -> Peers {
        let (two, slot, rest) = match (r.layout, outer) {
            (Layout::LeftMiddleRight, 0) => (Layout::LeftRight, 0, [1, 2]),
            (Layout::LeftMiddleRight, _) => (Layout::LeftRight, 1, [0, 1]),
            (Layout::TopMiddleBottom, 0) => (Layout::TopBottom, 0, [1, 2]),
            (Layout::TopMiddleBottom, _) => (Layout::TopBottom, 1, [0, 1]),
            _ => return Vec::new(),
        };
        let Some(c) = r.parts[outer].ch else { return Vec::new() };
        let Some(cands) = self.forms.index.get(&(two, slot, c)) else { return Vec::new() };
        // The other two parts side by side along the layout axis, as one stand-alone partner.
        let together = together(two == Layout::LeftRight, &r.parts[rest[0]], &r.parts[rest[1]]);
        let em_area = em.area().max(1.0);
        let ranked: Vec<(f64, char, u32)> = cands
            .iter()
            .filter(|&&k| r.target != Some(self.forms.sources[k as usize].ch))
            .map(|&k| {
                let s = &self.forms.sources[k as usize];
                let partner = s.parts[1 - slot];
                let d = IOU_WEIGHT * (1.0 - s.ious[slot].unwrap_or(0.0)) + PARTNER_BASE + self.partner_dist(partner, &together, em_area);
                (d, s.ch, k)
            })
            .collect();
        self.consensus_of(ranked)
    }

    /// The feature distance of a source's partner component to a request's part (features
    /// `theirs`, in a request em of area `em_area`); 2 when the partner has no stand-alone
    /// features. A different partner costs [`PARTNER_BASE`] on top.
    fn partner_dist(&self, partner: char, theirs: &Feat, em_area: f64) -> f64 {
        self.forms.feats.get(&partner).map_or(2.0, |f| feat_dist(f, self.forms.em.area().max(1.0), theirs, em_area))
    }

    /// How far the boundary of a two-part request moves from where candidate `src` of slot `s`
    /// has it, because the candidate's partner is not the request's (a fraction of the em along
    /// the layout axis, towards the second part). By the two partners' effects ([`PartEffects`],
    /// × [`EFFECT_WEIGHT`]) where the request's partner has one; where it has none (no source
    /// of the font has that component in that slot: 巋 over 免, 名 over 井) the unknown effect
    /// was taken as the mean one, and the boundary stayed where the candidate's partner — most
    /// often a flat cap, 艹 of 莬 — had put it. There, the move the two pairings make when each
    /// part takes a share of the axis in proportion to its stand-alone extent
    /// ([`natural_shift`]), in full. Development fonts (docs/results.md, "Unknown partners by
    /// their extent"): NL02 0.543 / 0.753 → 0.546 / 0.747 px (Noto Serif CJK SC) and 0.396 /
    /// 1.041 → 0.398 / 1.035 (TW-Kai), NL01 +0.001 IoU on both.
    fn partner_shift(&self, em: Rect, r: &PlaceRequest<'_>, s: usize, src: u32) -> f64 {
        let (fx, layout) = (&self.forms.effects, r.layout);
        let horizontal = layout == Layout::LeftRight;
        let theirs = self.forms.sources[src as usize].parts[1 - s];
        // The partner's slot is the other one; the boundary is 0 (between slots 0 and 1).
        let (ours, partner_first) = (&r.parts[1 - s], s == 1);
        let effect = |c: char| if partner_first { fx.before.get(&(layout, 0, c)) } else { fx.after.get(&(layout, 0, c)) }.copied();
        let known = ours.ch.and_then(effect);
        let along = |b: Rect, e: Rect| if horizontal { b.width() / e.width().max(1.0) } else { b.height() / e.height().max(1.0) };
        match (known, self.forms.feats.get(&theirs)) {
            (None, Some(f)) => natural_shift(along(r.parts[s].bbox, em), along(ours.bbox, em), along(f.bbox, self.forms.em), partner_first),
            _ => (if horizontal { EFFECT_WEIGHT.0 } else { EFFECT_WEIGHT.1 }) * (known.unwrap_or(0.0) - effect(theirs).unwrap_or(0.0)),
        }
    }

    /// The best [`HarvestPlacer::with_consensus`] of scored candidates (score, source character,
    /// source), best first, each weighted by exp(−Δscore / [`CONSENSUS_TAU`]); ties by the source's
    /// code point.
    fn consensus_of(&self, mut ranked: Vec<(f64, char, u32)>) -> Peers {
        // Only the best `consensus` are needed in order (a slot has up to hundreds of sources).
        let by = |a: &(f64, char, u32), b: &(f64, char, u32)| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1));
        if ranked.len() > self.consensus {
            ranked.select_nth_unstable_by(self.consensus - 1, by);
            ranked.truncate(self.consensus);
        }
        ranked.sort_by(by);
        let best = ranked.first().map_or(0.0, |x| x.0);
        ranked.iter().map(|x| (x.2, (-(x.0 - best) / CONSENSUS_TAU).exp())).collect()
    }

    /// Fits the chosen forms (and the fallback's placements) together. Also returns the slots whose
    /// harvested form needed a fit beyond its limits ([`CLAMP_EVIDENCE`]).
    ///
    /// `None` when a slot needs the fallback's placement and `fb` is `None` (the fallback is
    /// asked only for the requests that need it: [`HarvestPlacer::place_one`]).
    fn fit(&self, em: Rect, r: &PlaceRequest<'_>, choice: &[Option<u32>], peers: &[Peers], fb: Option<&[Placed]>) -> Option<(Vec<Placed>, Vec<usize>)> {
        let m = if (self.forms.em.x0 - em.x0).abs() < 1e-6 && (self.forms.em.y1 - em.y1).abs() < 1e-6 && (self.forms.em.width() - em.width()).abs() < 1e-6 {
            Affine::IDENTITY
        } else {
            box_to_box(self.forms.em, em)
        };
        let n = r.parts.len();
        // base placement and the placed ink box of every slot
        let mut placed: Vec<Placed> = Vec::with_capacity(n);
        let mut boxes: Vec<Rect> = Vec::with_capacity(n);
        for (slot, c) in choice.iter().enumerate().take(n) {
            match *c {
                Some(k) => {
                    let s = &self.forms.sources[k as usize];
                    placed.push(Placed { transform: m, outline: Some(s.outlines[slot].clone()), from: Some(s.ch), reference: None });
                    boxes.push(m.transform_rect_bbox(s.boxes[slot]));
                }
                None => {
                    let p = fb?[slot].clone();
                    boxes.push(placed_box(&p, &r.parts[slot]));
                    placed.push(p);
                }
            }
        }
        let mut strained = Vec::new();
        // A part the fallback placed keeps its stand-alone component's centre across the layout
        // axis ([`keep_centre`]).
        for slot in (0..n).filter(|&s| choice[s].is_none()) {
            let a = keep_centre(r.layout, r.parts[slot].bbox, boxes[slot]);
            placed[slot].transform = a * placed[slot].transform;
            boxes[slot] = a.transform_rect_bbox(boxes[slot]);
        }
        if choice.iter().all(|c| c.is_none()) {
            return Some((placed, strained));
        }
        let src_box = |k: u32, slot: usize| m.transform_rect_bbox(self.forms.sources[k as usize].boxes[slot]);
        // The candidates' weighted mean box of `slot`.
        let mean_box = |c: &[(u32, f64)], slot: usize| -> Rect {
            let w: f64 = c.iter().map(|x| x.1).sum();
            let mut r = [0.0; 4];
            for &(k, wk) in c {
                let b = src_box(k, slot);
                for (acc, v) in r.iter_mut().zip([b.x0, b.y0, b.x1, b.y1]) {
                    *acc += wk * v / w;
                }
            }
            Rect::new(r[0], r[1], r[2], r[3])
        };
        match r.layout {
            Layout::LeftRight | Layout::TopBottom | Layout::LeftMiddleRight | Layout::TopMiddleBottom => {
                let horizontal = matches!(r.layout, Layout::LeftRight | Layout::LeftMiddleRight);
                let lo = |b: &Rect| if horizontal { b.x0 } else { -b.y1 };
                let hi = |b: &Rect| if horizontal { b.x1 } else { -b.y0 };
                let extent = if horizontal { em.width() } else { em.height() };
                // Consensus: each harvested form moves to its candidates' mean box.
                for slot in 0..n {
                    if choice[slot].is_some() && peers[slot].len() > 1 {
                        let a = box_map(boxes[slot], mean_box(&peers[slot], slot), em);
                        placed[slot].transform = a * placed[slot].transform;
                        boxes[slot] = a.transform_rect_bbox(boxes[slot]);
                    }
                }
                // Candidates that are rows (columns) of this layout: forms lent by two-part
                // sources (`lend_forms`) are not, and give no boundary.
                let is_row = |p: &&(u32, f64)| !self.forms.sources[p.0 as usize].borrowed;
                let real = |s: usize| peers[s].iter().any(|p| is_row(&p));
                // (boundary, gap, weight) between slot k and k+1, from the candidates of both slots
                let mut bounds: Vec<(f64, f64)> = Vec::new();
                // A three-part character's rows (columns) by its components' shares (`Shares`),
                // between its outer edges.
                let wh = if horizontal { SHARE_WEIGHT.0 } else { SHARE_WEIGHT.1 };
                let share_bounds: Option<Vec<f64>> = (n == 3 && wh > 0.0).then(|| {
                    let sh = self.forms.shares.of(r.layout, &r.parts.iter().map(|p| p.ch).collect::<Vec<_>>());
                    let (top, bottom) = (lo(&boxes[0]), hi(&boxes[n - 1]));
                    let mut acc = top;
                    (0..n - 1).map(|i| { acc += sh[i] * (bottom - top); acc }).collect()
                });
                for k in 0..n - 1 {
                    let mut est = Vec::new();
                    // The candidates of the two slots; where neither has any, those of the other
                    // slot of a three-part request (their sources' rows are rows of this layout).
                    let mut slots = vec![k, k + 1];
                    if n == 3 && !real(k) && !real(k + 1) {
                        slots = (0..n).filter(|s| real(*s)).collect();
                    }
                    for s in slots {
                        for &(src, w) in peers[s].iter().filter(is_row) {
                            let (a, b) = (src_box(src, k), src_box(src, k + 1));
                            // The candidate's partner is not ours ([`HarvestPlacer::partner_shift`]).
                            let shift = if n != 2 || !self.partner_effects { 0.0 } else { self.partner_shift(em, r, s, src) };
                            est.push(((hi(&a) + lo(&b)) / 2.0 + shift * extent, lo(&b) - hi(&a), w));
                        }
                    }
                    let w2 = if horizontal { TWO_PART_EVIDENCE.0 } else { TWO_PART_EVIDENCE.1 };
                    let outer = if k == 0 { 0 } else { 2 };
                    if n == 3 && w2 > 0.0 && !real(outer) {
                        // The outer part of this boundary, which has no three-part candidate, as
                        // the first or last of two parts (⿳ABC: A on top of a ⿱ whose bottom
                        // part is B and C together; [`TWO_PART_EVIDENCE`]).
                        for (src, w) in self.two_part_peers(em, r, outer) {
                            let (a, b) = (src_box(src, 0), src_box(src, 1));
                            est.push(((hi(&a) + lo(&b)) / 2.0, lo(&b) - hi(&a), w2 * w));
                        }
                    }
                    if let Some(sb) = &share_bounds {
                        let w: f64 = est.iter().map(|e: &(f64, f64, f64)| e.2).sum();
                        let g = if w > 0.0 { est.iter().map(|e| e.1 * e.2).sum::<f64>() / w } else { lo(&boxes[k + 1]) - hi(&boxes[k]) };
                        est.push((sb[k], g, wh * w.max(1.0)));
                    }
                    if est.is_empty() {
                        est.push(((hi(&boxes[k]) + lo(&boxes[k + 1])) / 2.0, lo(&boxes[k + 1]) - hi(&boxes[k]), 1.0));
                    }
                    let wsum = est.iter().map(|e| e.2).sum::<f64>();
                    let b = est.iter().map(|e| e.0 * e.2).sum::<f64>() / wsum;
                    let g = est.iter().map(|e| e.1 * e.2).sum::<f64>() / wsum;
                    bounds.push((b, g));
                }
                for slot in 0..n {
                    let (l0, h0) = (lo(&boxes[slot]), hi(&boxes[slot]));
                    let l1 = if slot == 0 { l0 } else { bounds[slot - 1].0 + bounds[slot - 1].1 / 2.0 };
                    let h1 = if slot == n - 1 { h0 } else { bounds[slot].0 - bounds[slot].1 / 2.0 };
                    if (l1 - l0).abs() < 0.01 * extent && (h1 - h0).abs() < 0.01 * extent {
                        continue; // the sources agree: keep the form where the designer drew it
                    }
                    let e = match choice[slot] {
                        Some(k) if self.forms.sources[k as usize].borrowed => BORROWED_CLAMP_EVIDENCE,
                        _ => CLAMP_EVIDENCE,
                    };
                    if choice[slot].is_some() && strained_fit(l0, h0, l1, h1, extent, e) {
                        strained.push(slot);
                    }
                    let (s, t) = match choice[slot] {
                        Some(_) => axis_map(l0, h0, l1, h1, extent),
                        None => {
                            let own = if horizontal { r.parts[slot].bbox.width() } else { r.parts[slot].bbox.height() };
                            fallback_axis_map(l0, h0, l1, h1, own, extent)
                        }
                    };
                    let a = if horizontal { Affine::new([s, 0.0, 0.0, 1.0, t, 0.0]) } else { Affine::new([1.0, 0.0, 0.0, s, 0.0, -t]) };
                    placed[slot].transform = a * placed[slot].transform;
                }
            }
            Layout::Enclosed(_) => {
                // The inner box: where the outer form's candidates hold their inner parts (one
                // candidate: that of the outer form's source), or the fallback's placement.
                let target = match choice[0] {
                    Some(_) if peers[0].len() > 1 => Some(mean_box(&peers[0], 1)),
                    Some(k) if choice[1] == Some(k) => None, // drawn together: keep both
                    Some(k) => Some(src_box(k, 1)),
                    None => Some(boxes[1]),
                };
                if let Some(t) = target {
                    if choice[1].is_some_and(|k| strained_box(src_box(k, 1), t)) {
                        strained.push(1);
                    }
                    placed[1] = match choice[1] {
                        Some(k) => Placed { transform: fit_limited(src_box(k, 1), t) * m, outline: placed[1].outline.clone(), from: placed[1].from, reference: None },
                        None => Placed { transform: fit_limited(r.parts[1].bbox, t), outline: None, from: None, reference: None },
                    };
                }
            }
            Layout::Single => {}
        }
        Some((placed, strained))
    }

    /// Chooses and fits one request: a form whose fit is strained is refused and the slot chosen
    /// again without it (another source's form, or the fallback once none is left). `None` when
    /// the fallback's placement `fb` is needed and not given: the same steps run again with it
    /// give what they would have given with it from the start, and a request that never needs it
    /// never reads it.
    fn place_one(&self, em: Rect, r: &PlaceRequest<'_>, fb: Option<&[Placed]>) -> Option<Vec<Placed>> {
        let mut excluded: Vec<(usize, u32)> = Vec::new();
        let (mut choice, mut peers) = self.choose(em, r, &excluded);
        // Prescribed forms were accepted where they were chosen: fitted, never chosen again.
        if self.prescribed.as_ref().is_some_and(|p| p.contains_key(&prescription_key(r))) {
            return self.fit(em, r, &choice, &peers, fb).map(|f| f.0);
        }
        for round in 0..=MAX_RECHOICE {
            let (placed, strained) = self.fit(em, r, &choice, &peers, fb)?;
            if strained.is_empty() {
                return Some(placed);
            }
            for &s in &strained {
                if let Some(k) = choice[s] {
                    excluded.push((s, k));
                }
            }
            if round == MAX_RECHOICE {
                for &s in &strained {
                    choice[s] = None;
                    peers[s].clear();
                }
                break;
            }
            (choice, peers) = self.choose(em, r, &excluded);
        }
        self.fit(em, r, &choice, &peers, fb).map(|f| f.0)
    }
}

/// The move of a two-part boundary (fraction of the axis, towards the second part) when the
/// partner of a kept part (stand-alone extent `kept` along the axis, fractions of the em) is one
/// of extent `ours` instead of `theirs`, each part taking a share of the axis in proportion to
/// its extent; `partner_first`: the partner is the first part (top, left).
fn natural_shift(kept: f64, ours: f64, theirs: f64, partner_first: bool) -> f64 {
    let first_share = |first: f64, second: f64| first / (first + second).max(1e-9);
    if partner_first { first_share(ours, kept) - first_share(theirs, kept) } else { first_share(kept, ours) - first_share(kept, theirs) }
}

/// The (layout, slot, component) → sources index of `sources`: every slot with a form.
fn index_of(sources: &[SourceChar], layouts: &[Layout]) -> HashMap<(Layout, usize, char), Vec<u32>> {
    let mut index: HashMap<(Layout, usize, char), Vec<u32>> = HashMap::new();
    for (k, (s, l)) in sources.iter().zip(layouts).enumerate() {
        for (slot, &c) in s.parts.iter().enumerate().filter(|(slot, _)| s.ious[*slot].is_some()) {
            index.entry((*l, slot, c)).or_default().push(k as u32);
        }
    }
    index
}

/// Which enclosure sources give forms of their outer component, given all of them (two rules
/// that compare a source with its outer component's other sources in the same layout).
///
/// A source whose inner group is only a box (`Slot::BoxOnly`) gives its outer component a form
/// only where no other source gives one: among whole sources, those drawn around inner parts of
/// other proportions pull the consensus inner box away (development fonts, NL03 with them
/// everywhere: Noto Serif CJK SC 0.568 / 0.730 → 0.565 / 0.736, ⿺風兑 0.23 → 0.78 px;
/// docs/results.md, "Outer parts whose sources all draw the inner part in other proportions").
///
/// An outer form with ink of its own inside its inner part's box puts that ink under every new
/// inner part (Noto Serif CJK SC's 𩴾 ⿺鬼蔑 draws 鬼's 厶 under 蔑, and 37 new ⿺鬼X had their X
/// on it): it is not a form where its component has another in that layout
/// ([`MAX_INNER_BOX_INK`]; its inner part stays a form).
fn enclosure_forms(sources: Vec<SourceChar>, layouts: Vec<Layout>) -> (Vec<SourceChar>, Vec<Layout>) {
    let enclosed = |l: &Layout| matches!(l, Layout::Enclosed(_));
    let whole_outer: HashSet<(Layout, char)> = sources.iter().zip(&layouts).filter(|(s, l)| enclosed(l) && s.ious[1].is_some()).map(|(s, l)| (*l, s.parts[0])).collect();
    let (mut sources, layouts): (Vec<SourceChar>, Vec<Layout>) = sources.into_iter().zip(layouts).filter(|(s, l)| !enclosed(l) || s.ious[1].is_some() || !whole_outer.contains(&(*l, s.parts[0]))).unzip();
    let inked: Vec<bool> = sources.iter().zip(&layouts).map(|(s, l)| enclosed(l) && s.ious[0].is_some() && inner_box_ink(s) > MAX_INNER_BOX_INK).collect();
    let clean: HashSet<(Layout, char)> = sources.iter().zip(&layouts).zip(&inked).filter(|((s, l), k)| enclosed(l) && s.ious[0].is_some() && !**k).map(|((s, l), _)| (*l, s.parts[0])).collect();
    for ((s, l), k) in sources.iter_mut().zip(&layouts).zip(inked) {
        if k && clean.contains(&(*l, s.parts[0])) {
            s.ious[0] = None;
        }
    }
    (sources, layouts)
}

/// The share of an enclosure source's inner part's box that its outer group inks.
fn inner_box_ink(s: &SourceChar) -> f64 {
    let a = raster::rasterize(&s.outlines[0], rect_to_pixels(s.boxes[1], RASTER), RASTER);
    a.iter().map(|&v| v as f64).sum::<f64>() / (RASTER * RASTER) as f64
}

/// The ink box of a part as placed (its replacement outline's, else its own).
fn placed_box(p: &Placed, part: &super::placer::Part<'_>) -> Rect {
    p.transform.transform_rect_bbox(p.outline.as_deref().map(|o| o.bounding_box()).unwrap_or(part.bbox))
}

/// The move that puts a part the fallback placed (its ink box `placed`) where its stand-alone
/// component (box `own`) is across the layout axis of a ⿰ ⿱ ⿲ ⿳ character — x in a stack, y side
/// by side (identity in other layouts): at the component's own centre, and no wider (taller) than
/// the component. The designer drew the component where it sits in a character (⺊ right of the
/// middle, its stroke over the centre) and at its largest; the fallback's guess of the place only
/// adds error, and CAR widened ⺊ by an eighth. Development fonts (docs/results.md, "Fallback
/// parts keep their centre"): the centre, NL05 chamfer 0.963 → 0.954 and 1.166 → 1.154 px, NL02
/// 0.766 → 0.759 and 1.047 → 1.044 (half the way was worse on NL05); the extent capped at the
/// component's, NL02 0.753 and 1.041 (at 0.95 or 0.9 of it Noto Serif CJK SC's NL01 lost).
fn keep_centre(layout: Layout, own: Rect, placed: Rect) -> Affine {
    let (want, have) = (own.center(), placed.center());
    match layout {
        Layout::TopBottom | Layout::TopMiddleBottom => {
            let k = if placed.width() > own.width() && own.width() > 0.0 { own.width() / placed.width() } else { 1.0 };
            Affine::translate((want.x, 0.0)) * Affine::scale_non_uniform(k, 1.0) * Affine::translate((-have.x, 0.0))
        }
        Layout::LeftRight | Layout::LeftMiddleRight => {
            let k = if placed.height() > own.height() && own.height() > 0.0 { own.height() / placed.height() } else { 1.0 };
            Affine::translate((0.0, want.y)) * Affine::scale_non_uniform(1.0, k) * Affine::translate((0.0, -have.y))
        }
        _ => Affine::IDENTITY,
    }
}

/// Whether moving [l0, h0] to [l1, h1] needs a scale beyond [`AXIS_SCALE`] by more than
/// `e` ([`CLAMP_EVIDENCE`], [`BORROWED_CLAMP_EVIDENCE`]; flat parts are only moved: never strained).
fn strained_fit(l0: f64, h0: f64, l1: f64, h1: f64, extent: f64, e: f64) -> bool {
    let (w0, w1) = (h0 - l0, h1 - l1);
    if w0 < 0.12 * extent {
        return false;
    }
    w1 <= 0.0 || w1 / w0 > AXIS_SCALE.1 * e + 1e-9 || w1 / w0 < AXIS_SCALE.0 / e - 1e-9
}

/// Whether fitting an inner form `from` into `to` needs an aspect change or an enlargement beyond
/// the limits of [`fit_limited`] by more than [`CLAMP_EVIDENCE`] (× 1.25: inner parts change most).
fn strained_box(from: Rect, to: Rect) -> bool {
    if from.width() <= 1e-6 || from.height() <= 1e-6 {
        return false;
    }
    let (sx, sy) = (to.width() / from.width(), to.height() / from.height());
    let e = CLAMP_EVIDENCE * 1.25;
    let aspect = (sx / sy).max(sy / sx);
    aspect > 1.25 * e || sx.min(sy) > MAX_ENLARGE * e
}

/// The 1-D map (scale, translation) taking [l0, h0] to [l1, h1]: scale clamped to `AXIS_SCALE`
/// (flat parts are only moved), centred in the target when clamped.
fn axis_map(l0: f64, h0: f64, l1: f64, h1: f64, extent: f64) -> (f64, f64) {
    fallback_axis_map(l0, h0, l1, h1, h0 - l0, extent)
}

/// [`axis_map`] for a part the fallback placed at [l0, h0] whose stand-alone component's extent
/// along the axis is `own`: it may also grow back up to that extent, and it is flat (only moved)
/// when the component is, not when the fallback squashed it. The fallback's slot boxes come from
/// the statistics of one part where only one has them (the geometric placer's, CAR's frame): in
/// TW-Kai, 井 at the bottom is measured under flat caps only (䨍 宑 穽), and 名 of ⿱名井 was put
/// in the 14 % of the height those leave — a strip of ink under 1.15 × that, too flat to be
/// moved further as a part, while the harvested sources' boundary gives it 45 %. Development
/// fonts (docs/results.md, "Squeezed fallback parts grow back"): held-out figures within 0.002
/// IoU on every layout but NL05 (0.974 → 0.935 and 1.058 → 1.039 px), 26 of 35 and 7 of 15
/// changed characters closer; in a full TW-Kai completion 995 glyphs change, the ⿱X井 and ⿱X八
/// ones from unreadable to readable. ([`axis_map`] is this map for a part whose own extent is
/// the one it has.)
fn fallback_axis_map(l0: f64, h0: f64, l1: f64, h1: f64, own: f64, extent: f64) -> (f64, f64) {
    let (w0, w1) = (h0 - l0, h1 - l1);
    let s = if own < 0.12 * extent || w0 <= 1e-6 || w1 <= 0.0 { 1.0 } else { (w1 / w0).clamp(AXIS_SCALE.0, AXIS_SCALE.1.max(own / w0)) };
    let t = (l1 + h1) / 2.0 - s * (l0 + h0) / 2.0;
    (s, t)
}

/// Moves box `from` onto `to`, each axis by [`axis_map`] (scale clamped to [`AXIS_SCALE`]).
fn box_map(from: Rect, to: Rect, em: Rect) -> Affine {
    let (sx, tx) = axis_map(from.x0, from.x1, to.x0, to.x1, em.width());
    let (sy, ty) = axis_map(from.y0, from.y1, to.y0, to.y1, em.height());
    Affine::new([sx, 0.0, 0.0, sy, tx, ty])
}

/// Fits box `from` into `to`, changing the aspect ratio by at most 1.25 and never enlarging an
/// axis more than `MAX_ENLARGE`; centred.
fn fit_limited(from: Rect, to: Rect) -> Affine {
    let sx0 = if from.width() > 1e-6 { to.width() / from.width() } else { 1.0 };
    let sy0 = if from.height() > 1e-6 { to.height() / from.height() } else { 1.0 };
    let g = (sx0 * sy0).sqrt();
    let mut sx = sx0.clamp(g / 1.25, g * 1.25).min(MAX_ENLARGE);
    let mut sy = sy0.clamp(g / 1.25, g * 1.25).min(MAX_ENLARGE);
    let k = (sx0 / sx).min(sy0 / sy).min(1.0);
    sx *= k;
    sy *= k;
    let tx = to.center().x - sx * from.center().x;
    let ty = to.center().y - sy * from.center().y;
    Affine::new([sx, 0.0, 0.0, sy, tx, ty])
}

/// Shape agreement of two `size × size` images (ink = value ≥ 0.25): the smaller of the fraction of
/// `a`'s ink within one pixel of `b`'s ink and the converse. An extra stroke (a piece of the
/// neighbouring part) or a missing one lowers it; thin strokes drawn a little apart (a positional
/// form against its stand-alone component) do not.
pub fn shape_iou(a: &[f32], b: &[f32], size: usize) -> f64 {
    let mask = |img: &[f32]| -> Vec<bool> { img.iter().map(|&v| v >= 0.25).collect() };
    let dil = |m: &[bool]| -> Vec<bool> {
        let mut out = vec![false; m.len()];
        for y in 0..size {
            for x in 0..size {
                if m[y * size + x] {
                    for yy in y.saturating_sub(1)..(y + 2).min(size) {
                        for xx in x.saturating_sub(1)..(x + 2).min(size) {
                            out[yy * size + xx] = true;
                        }
                    }
                }
            }
        }
        out
    };
    let (ma, mb) = (mask(a), mask(b));
    let (da, db) = (dil(&ma), dil(&mb));
    let cov = |m: &[bool], d: &[bool]| -> f64 {
        let n = m.iter().filter(|&&x| x).count();
        if n == 0 { 1.0 } else { m.iter().zip(d).filter(|(x, y)| **x && **y).count() as f64 / n as f64 }
    };
    cov(&ma, &db).min(cov(&mb, &da))
}

/// [`shape_iou`]'s ink and its one-pixel dilation as bit sets, with the ink's pixel count: the
/// agreement of many images with each other (the medoid of a part's sources,
/// [`lacking_references`]: hundreds of 氵 in a font without 氵) in a few word operations.
struct ShapeMask {
    ink: Vec<u64>,
    dilated: Vec<u64>,
    n: u32,
}

impl ShapeMask {
    fn of(img: &[f32], size: usize) -> ShapeMask {
        let words = (size * size).div_ceil(64);
        let (mut ink, mut dilated) = (vec![0u64; words], vec![0u64; words]);
        let set = |v: &mut [u64], i: usize| v[i / 64] |= 1 << (i % 64);
        for y in 0..size {
            for x in 0..size {
                if img[y * size + x] >= 0.25 {
                    set(&mut ink, y * size + x);
                    for yy in y.saturating_sub(1)..(y + 2).min(size) {
                        for xx in x.saturating_sub(1)..(x + 2).min(size) {
                            set(&mut dilated, yy * size + xx);
                        }
                    }
                }
            }
        }
        let n = ink.iter().map(|w| w.count_ones()).sum();
        ShapeMask { ink, dilated, n }
    }

    /// [`shape_iou`] of the two images.
    fn agreement(&self, other: &ShapeMask) -> f64 {
        let cov = |a: &ShapeMask, b: &ShapeMask| -> f64 {
            if a.n == 0 {
                return 1.0;
            }
            a.ink.iter().zip(&b.dilated).map(|(x, y)| (x & y).count_ones()).sum::<u32>() as f64 / a.n as f64
        };
        cov(self, other).min(cov(other, self))
    }
}

/// A stand-alone component: its outline, shape features, small raster and contour count.
type Standalone = (Arc<BezPath>, Feat, Vec<f32>, usize);

/// The [`Standalone`] of an outline.
fn standalone_of(p: BezPath) -> Standalone {
    let b = p.bounding_box();
    let (f, img, n) = (feat(&p, b), raster::rasterize(&p, rect_to_pixels(b, RASTER), RASTER), inked_contours(&p));
    (Arc::new(p), f, img, n)
}

/// Sources a part the font lacks needs in one slot, their groups there agreeing, before its
/// forms are harvested ([`lacking_references`]): one or two characters are not a pattern.
pub const LACKING_SOURCES: usize = 3;

/// The slot of a source of [`lacking_references`] whose part the font lacks (glyph `NOTDEF`).
fn lacking_slot(c: &Composition) -> Option<usize> {
    c.parts.iter().position(|p| p.1 == skrifa::GlyphId::NOTDEF)
}

/// References for the parts the font lacks, from its two-part characters around or beside a
/// part it has (`lacking`: `plan::lacking_compositions`, the lacking part's glyph `NOTDEF`): each
/// source cut in its layout whose other group is the part it has exactly (every check of its
/// slot, and its contour count; one or two strokes the cut handed it given back) gives the
/// lacking part's group; where at least [`LACKING_SOURCES`] do in one slot of one layout, and
/// agree, the one most like the others (mean shape IoU) stands for the part there, as a glyph of
/// the font would. The sources are then harvested like any composition, that group compared
/// with the reference (`References::lacking`). An enclosure's outer part's reference also stands
/// for the part where no other says what it is (`whole`).
/// Returns the sources of the slots that got one, each with its cut (groups in slot order), and
/// the references as cut parts.
fn lacking_references(font: &SourceFont, lacking: &[Composition], whole: &mut HashMap<char, Standalone>) -> (Vec<(Composition, Vec<BezPath>)>, CutParts) {
    for c in lacking {
        for &(i, g) in &c.parts {
            if g != skrifa::GlyphId::NOTDEF
                && !whole.contains_key(&i)
                && let Ok(p) = font.outline(g)
                && !p.elements().is_empty()
            {
                whole.insert(i, standalone_of(p));
            }
        }
    }
    let refs: &HashMap<char, Standalone> = whole;
    // Per source: (layout, slot, lacking part), its groups in slot order.
    let cuts: Vec<Option<(CutKey, Vec<BezPath>)>> = lacking
        .par_iter()
        .map(|c| {
            let k = lacking_slot(c)?;
            let (p, enclosed) = (1 - k, matches!(c.layout, Layout::Enclosed(_)));
            let part_ref = refs.get(&c.parts[p].0)?;
            let outline = font.outline(c.gid).ok()?;
            let groups = split_contour_groups(&outline, c.layout)?;
            if groups.len() != 2 {
                return None;
            }
            // The part the font has as cut, or with a stroke or two of the lacking part the cut
            // handed it given back (𢦏's 丿 under its 十 in 哉 reaches neither surrounded side):
            // that part's own contours exactly, the best of the readings that pass.
            let whole_part = |g: &BezPath| -> Option<f64> {
                let gb = g.bounding_box();
                if gb.width() <= 0.0 || gb.height() <= 0.0 || inked_contours(g) != part_ref.3 {
                    return None;
                }
                // In its proportions, or an inner part in the source's (車 narrow in 載).
                match judge_slot(c, p, g, gb, part_ref, part_ref.1.bbox) {
                    Slot::Passed(iou) => Some(iou),
                    Slot::Refused(Refusal::Proportions) if enclosed => whole_in_other_proportions(c, g, gb, part_ref),
                    _ => None,
                }
            };
            // (lacking group, present group) readings.
            let readings = std::iter::once([groups[k].clone(), groups[p].clone()]).chain(strokes_given_back(&groups[k], &groups[p], part_ref.3).into_iter().filter_map(|g| g.try_into().ok()));
            let best = readings.filter_map(|[l, h]| whole_part(&h).map(|iou| (iou, l, h))).max_by(|a, b| a.0.total_cmp(&b.0))?;
            (best.1.bounding_box().area() > 0.0).then(|| {
                let mut g = vec![best.2.clone(), best.2];
                g[k] = best.1;
                ((c.parts[k].0, c.layout, k), g)
            })
        })
        .collect();
    // Per slot of a part: the sources' groups there and the sources.
    let mut by_slot: HashMap<CutKey, Vec<(BezPath, char)>> = HashMap::new();
    let mut cut_of: HashMap<char, Vec<BezPath>> = HashMap::new();
    for ((key, g), c) in cuts.into_iter().zip(lacking).filter_map(|(x, c)| x.map(|x| (x, c))) {
        by_slot.entry(key).or_default().push((g[key.2].clone(), c.ch));
        cut_of.insert(c.ch, g);
    }
    let mut keys: Vec<CutKey> = by_slot.keys().copied().collect();
    keys.sort_unstable_by_key(|k| (k.0, k.1.code(), k.2));
    let mut cut = CutParts::new();
    // An enclosure's outer part: the layout with the most agreeing sources stands for the part.
    let mut outer_n: HashMap<char, usize> = HashMap::new();
    for key in keys {
        let groups = &by_slot[&key];
        if groups.len() < LACKING_SOURCES {
            continue;
        }
        let masks: Vec<ShapeMask> = groups.par_iter().map(|(g, _)| ShapeMask::of(&raster::rasterize(g, rect_to_pixels(g.bounding_box(), RASTER), RASTER), RASTER)).collect();
        let mean = |a: usize| (0..masks.len()).filter(|&b| b != a).map(|b| masks[a].agreement(&masks[b])).sum::<f64>() / (masks.len() - 1) as f64;
        let means: Vec<f64> = (0..masks.len()).into_par_iter().map(mean).collect();
        let (best, agree) = means.into_iter().enumerate().fold((0, f64::MIN), |x, y| if y.1 > x.1 { y } else { x });
        // The sources must draw one part: their mean agreement with the medoid is a form's bar.
        let enclosed = matches!(key.1, Layout::Enclosed(_));
        if agree < if enclosed { MIN_FORM_IOU_ENCLOSED } else { MIN_FORM_IOU } {
            continue;
        }
        let (g, from) = groups[best].clone();
        if enclosed && key.2 == 0 && outer_n.get(&key.0).is_none_or(|&n| n < groups.len()) {
            outer_n.insert(key.0, groups.len());
            whole.insert(key.0, standalone_of(g.clone()));
        }
        cut.insert(key, CutPart { outline: Arc::new(g), from, sources: groups.len() });
    }
    log::debug!(
        "harvest: {} characters around or beside a part the font lacks, {} cut with the other part whole, references for {} slots ({})",
        lacking.len(),
        by_slot.values().map(Vec::len).sum::<usize>(),
        cut.len(),
        cut.keys().map(|k| format!("{}{}{}", k.0, k.1.code(), k.2)).collect::<Vec<_>>().join(" ")
    );
    let sources = lacking
        .iter()
        .filter(|c| lacking_slot(c).is_some_and(|k| cut.contains_key(&(c.parts[k].0, c.layout, k))))
        .filter_map(|c| cut_of.remove(&c.ch).map(|g| (c.clone(), g)))
        .collect();
    (sources, cut)
}

/// The cuts ([`moved_to_outer`]: outer, inner group) of `outer` and `inner` with one or two of the
/// inner group's filled contours (each with its holes) moved to the outer group, leaving the inner
/// group `want` contours; none when more would have to move.
fn strokes_given_back(outer: &BezPath, inner: &BezPath, want: usize) -> Vec<Vec<BezPath>> {
    let Some((cs, _, sign)) = inked_with_winding(inner) else { return Vec::new() };
    if cs.len() <= want || cs.len() - want > 2 {
        return Vec::new();
    }
    let units: Vec<Vec<usize>> = (0..cs.len())
        .filter(|&f| cs[f].area().signum() == sign)
        .map(|f| std::iter::once(f).chain(holes_within(&cs, sign, f)).collect())
        .collect();
    let mut moves: Vec<Vec<usize>> = units.iter().filter(|u| u.len() == cs.len() - want).cloned().collect();
    for (a, u) in units.iter().enumerate() {
        for v in &units[a + 1..] {
            if u.len() + v.len() == cs.len() - want {
                moves.push(u.iter().chain(v).copied().collect());
            }
        }
    }
    moves.into_iter().map(|m| moved_to_outer(outer, &cs, &m)).collect()
}

/// What a harvested group is compared with: the stand-alone component, and for an enclosure's
/// outer part also its own outer group (its glyph cut in the same layout). A designer draws
/// 麋 麇 麈 麂 ⿸鹿X with the new part *in place of* 鹿's own inner 比: the outer group of such a
/// character is 鹿 without 比, which is not a piece cut by mistake (the inner group would then
/// hold the missing strokes, which its own checks refuse) but the form 鹿 takes there. Composed
/// whole instead, 鹿 kept its 比 under the new part: a foreign part (Smiley Sans: 129 glyphs of
/// its full completion).
struct References {
    whole: HashMap<char, Standalone>,
    /// A part the font lacks, in one slot of one layout: the reference its sources there are
    /// compared with ([`lacking_references`]); before `whole`.
    lacking: HashMap<CutKey, Standalone>,
    /// (layout, outer component) → its outer group in its own glyph, and the box of its own inner
    /// group (the room a new part takes in its place).
    own_outer: HashMap<(Layout, char), (Standalone, Rect)>,
    /// (layout, outer component) → its glyph's box and the boxes of the filled contours its own
    /// cut puts in the inner group (气's middle stroke under ⿹, 辶's dot under ⿺): strokes of
    /// the component that a character's cut hands to the new part ([`own_strokes_to_outer`]).
    own_strokes: HashMap<(Layout, char), (Rect, Vec<(Rect, usize)>)>,
}

fn harvest_one(font: &SourceFont, c: &Composition, refs: &References) -> Harvest {
    let Ok(outline) = font.outline(c.gid) else { return Harvest::NoSplit };
    let Some(groups) = split_contour_groups(&outline, c.layout) else { return Harvest::NoSplit };
    if matches!(c.layout, Layout::LeftRight | Layout::TopBottom) {
        let first = judge_groups(c, groups, refs);
        if matches!(first, Harvest::Ok(_)) {
            return first;
        }
        // A cut at the widest gap whose groups are not their parts (the wrong stroke groups, ink
        // or shape): the widest gap can be inside a part (between the far-apart strokes of 儿 or
        // 川) while the parts' own gap is narrower, or the parts overlap along the axis; the next
        // widest clean gaps are tried.
        for rank in 1..=RECUTS {
            let Some(g) = split_contour_groups_at(&outline, c.layout, rank) else { break };
            if let h @ Harvest::Ok(_) = judge_groups(c, g, refs) {
                return h;
            }
        }
        return first;
    }
    // A stroke of the outer part that the cut handed to the new part goes back to it: for ⿺ the
    // inner group's farthest contours when the contour counts say so (辶's dot, 瓦's inner
    // stroke; `detached_to_outer`), for the other enclosures the component's own detached strokes
    // found by their boxes (广's and 疒's dots, 气's middle stroke; `own_strokes_to_outer`). Each
    // was the better of the two for its layouts on the development fonts (docs/results.md,
    // "Detached strokes of ⿺ outer parts" and "… of the other enclosures").
    if c.layout != Layout::Enclosed(crate::layout::Enclosure::LowerLeft) {
        if let Some(fixed) = own_strokes_to_outer(c, &groups, refs)
            && let h @ Harvest::Ok(_) = judge_groups(c, fixed, refs)
        {
            return h;
        }
        return judge_groups(c, groups, refs);
    }
    // The strokes moved back must make the outer group the whole component, in its proportions:
    // moved by their distance alone, the wrong ones can be (TW-Kai's 鶗 ⿺是鳥: 鳥's 灬 went to 是,
    // whose 日 stayed with 鳥, and both groups passed the loose enclosure checks; every new ⿺是X
    // was drawn without 日; [`REPAIRED_OUTER_ASPECT`]).
    //
    // The repair is taken whenever the counts say a stroke of the outer part lies in the inner
    // group and the repaired groups pass, not only when the cut as it is fails: that cut can pass
    // too, the outer part's loose checks not seeing the stroke it lacks nor the inner part's the
    // stroke it has over (鬼's 厶 in AR PL KaitiM's 魅 ⿺鬼未, 尣's dot in Noto Serif CJK SC's
    // 尩 ⿺尣王), and every new ⿺鬼X / ⿺尣X was drawn without that stroke, every character
    // taking the inner form with a foreign one (docs/results.md, "Strokes of the outer part left
    // in a passing inner group").
    let whole = refs.whole.get(&c.parts[0].0).map(|w| w.1.bbox);
    let proportioned = |g: &Vec<BezPath>| whole.is_some_and(|b| (ln_aspect(g[0].bounding_box()) - ln_aspect(b)).abs() <= REPAIRED_OUTER_ASPECT);
    match detached_to_outer(c, &groups, refs).filter(proportioned).map(|g| judge_groups(c, g, refs)) {
        Some(h @ Harvest::Ok(_)) => h,
        _ => judge_groups(c, groups, refs),
    }
}

/// A group's contours with ink, the index of its largest (by box) and that one's winding: the
/// largest contour is filled, so the filled ones are those wound like it and the others are holes.
/// `None` for a group without ink.
fn inked_with_winding(g: &BezPath) -> Option<(Vec<BezPath>, usize, f64)> {
    let cs: Vec<BezPath> = contours(g).into_iter().filter(|c| c.area().abs() > 0.0).collect();
    let main = (0..cs.len()).max_by(|&a, &b| cs[a].bounding_box().area().total_cmp(&cs[b].bounding_box().area()))?;
    let sign = cs[main].area().signum();
    Some((cs, main, sign))
}

/// The holes of contour `f` of `cs` ([`inked_with_winding`], filled ones wound as `sign`): the
/// contours wound the other way inside its box.
fn holes_within(cs: &[BezPath], sign: f64, f: usize) -> Vec<usize> {
    let fb = cs[f].bounding_box();
    (0..cs.len()).filter(|&h| cs[h].area().signum() != sign && box_within(cs[h].bounding_box(), fb)).collect()
}

/// Whether box `a` lies within box `b`.
fn box_within(a: Rect, b: Rect) -> bool {
    a.x0 >= b.x0 && a.x1 <= b.x1 && a.y0 >= b.y0 && a.y1 <= b.y1
}

/// The box of each filled contour of a group ([`inked_with_winding`]) and the number of its holes.
fn filled_with_holes(g: &BezPath) -> Vec<(Rect, usize)> {
    let Some((cs, _, sign)) = inked_with_winding(g) else { return Vec::new() };
    (0..cs.len()).filter(|&i| cs[i].area().signum() == sign).map(|i| (cs[i].bounding_box(), holes_within(&cs, sign, i).len())).collect()
}

/// Box IoU.
fn box_iou(a: Rect, b: Rect) -> f64 {
    let i = a.intersect(b);
    let inter = if i.width() > 0.0 && i.height() > 0.0 { i.area() } else { 0.0 };
    inter / (a.area() + b.area() - inter).max(1e-9)
}

/// A source's cut with the outer component's own detached strokes given back to it: each filled
/// contour that the component's own cut puts in the inner group (气's middle stroke under ⿹) is
/// found in the source's inner group by its box, the component's glyph box mapped onto the
/// outer group's ([`OWN_STROKE_IOU`], [`OWN_STROKE_NEAR`]), and moved to the outer group, with
/// the holes it contains. `None` when the component has no such strokes or one is not found.
fn own_strokes_to_outer(c: &Composition, groups: &[BezPath], refs: &References) -> Option<Vec<BezPath>> {
    let (own_box, strokes) = refs.own_strokes.get(&(c.layout, c.parts[0].0))?;
    let to = box_to_box(*own_box, groups[0].bounding_box());
    let (cs, _, sign) = inked_with_winding(&groups[1])?;
    let mut taken: Vec<usize> = Vec::new();
    let em = groups[0].bounding_box().width().max(groups[0].bounding_box().height()).max(1.0);
    for (s, _) in strokes {
        let want = to.transform_rect_bbox(*s);
        // The contour of the most similar size (box IoU with the centres together) near where the
        // stroke is expected: a designer moves a stroke a little from character to character.
        let best = (0..cs.len())
            .filter(|&i| cs[i].area().signum() == sign && !taken.contains(&i))
            .filter(|&i| (cs[i].bounding_box().center() - want.center()).hypot() <= OWN_STROKE_NEAR * em)
            .map(|i| {
                let b = cs[i].bounding_box();
                (i, box_iou(b, want.with_origin((want.x0 + b.center().x - want.center().x, want.y0 + b.center().y - want.center().y))))
            })
            .max_by(|a, b| a.1.total_cmp(&b.1))?;
        if best.1 < OWN_STROKE_IOU {
            return None;
        }
        taken.push(best.0);
    }
    // Holes go with the taken contour that contains them.
    let mut moved: Vec<usize> = taken.iter().flat_map(|&f| holes_within(&cs, sign, f)).chain(taken.iter().copied()).collect();
    moved.sort_unstable();
    moved.dedup();
    if moved.len() == cs.len() {
        return None;
    }
    Some(moved_to_outer(&groups[0], &cs, &moved))
}

/// The two groups of an enclosure with the inner group's contours `moved` (indices into `cs`, the
/// inner group's contours) given to the outer group.
fn moved_to_outer(outer: &BezPath, cs: &[BezPath], moved: &[usize]) -> Vec<BezPath> {
    // Both at their size: they may be kept as forms for the whole run.
    let (mut o, mut inner) = (outer.elements().to_vec(), Vec::new());
    for (i, c) in cs.iter().enumerate() {
        if moved.contains(&i) {
            o.extend_from_slice(c.elements());
        } else {
            inner.extend_from_slice(c.elements());
        }
    }
    o.shrink_to_fit();
    inner.shrink_to_fit();
    vec![BezPath::from_vec(o), BezPath::from_vec(inner)]
}

/// An enclosure's outer part with a stroke of its own inside the enclosed space (瓦's dot in
/// 瓩 ⿺瓦千) is cut by `split_contour_groups` with that stroke in the inner group: the outer group
/// has fewer contours than its stand-alone component and the inner one more. The groups again
/// with the missing number of the inner group's contours moved to the outer part: its filled
/// contours farthest from its largest, each with the holes it holds, until the count is made up
/// exactly; `None` when the counts do not say so or cannot be made up.
///
/// Where the component's own glyph, cut the same way, has strokes in its inner group
/// ([`References::own_strokes`]), only a contour drawn like one of them moves, holes and all
/// ([`like_own_stroke`]): 是's 日 in 題 ⿺是頁 and 風's 虫 in 颶 ⿺風具 do, 皇's 白 in TW-Kai's
/// 䬖 ⿺風皇 (two holes, as 風's 虫) does not, nor 犮's strokes in AR PL KaitiM's 魃 ⿺鬼犮 (moved
/// by their distance, they made 鬼 a 犮 with 鬼's legs, and its 田 went to the inner part).
/// Elsewhere only hole-free contours move. Without strokes with holes as candidates, 是 in every
/// ⿺是X source of AR PL UKai was made up from strokes of X and drawn without 日 (docs/results.md,
/// "Strokes with counters moved back to an outer part").
fn detached_to_outer(c: &Composition, groups: &[BezPath], refs: &References) -> Option<Vec<BezPath>> {
    let (outer_sn, inner_sn) = (refs.whole.get(&c.parts[0].0)?.3, refs.whole.get(&c.parts[1].0)?.3);
    let (outer_n, inner_n) = (inked_contours(&groups[0]), inked_contours(&groups[1]));
    let m = outer_sn.checked_sub(outer_n)?;
    if m == 0 || inner_n < inner_sn + m {
        return None;
    }
    let (cs, main, sign) = inked_with_winding(&groups[1])?;
    let mc = cs[main].bounding_box().center();
    let own = refs.own_strokes.get(&(c.layout, c.parts[0].0));
    let mut far: Vec<(usize, Vec<usize>)> = (0..cs.len())
        .filter(|&i| i != main && cs[i].area().signum() == sign)
        .map(|i| (i, holes_within(&cs, sign, i)))
        .filter(|(i, hs)| match own {
            Some((own_box, strokes)) => like_own_stroke(&groups[0], &cs[*i], hs.len(), *own_box, strokes),
            None => hs.is_empty(),
        })
        .collect();
    far.sort_by(|a, b| (cs[b.0].bounding_box().center() - mc).hypot().total_cmp(&(cs[a.0].bounding_box().center() - mc).hypot()));
    let (mut moved, mut left) = (Vec::new(), m);
    for (i, hs) in far {
        if left == 0 {
            break;
        }
        if 1 + hs.len() <= left {
            left -= 1 + hs.len();
            moved.push(i);
            moved.extend(hs);
        }
    }
    if left > 0 {
        return None;
    }
    Some(moved_to_outer(&groups[0], &cs, &moved))
}

/// Whether `stroke`, a filled contour of a ⿺ source's inner group holding `holes` holes, is drawn
/// like one of the outer component's own detached strokes (`strokes`, in its glyph of box
/// `own_box`; [`References::own_strokes`]): one with as many holes, of a height within
/// [`MOVED_STROKE_HEIGHT`] of it and at its height in the component ([`MOVED_STROKE_NEAR`]),
/// the component's box mapped onto the outer group's with the stroke. Only the vertical is
/// compared: a ⿺ outer part is drawn narrower, towards the left, and its strokes with it (是's 日
/// in 題 sits left of where 是's own 日 does once 是's box is stretched over 題's).
fn like_own_stroke(outer: &BezPath, stroke: &BezPath, holes: usize, own_box: Rect, strokes: &[(Rect, usize)]) -> bool {
    let b = stroke.bounding_box();
    let ub = outer.bounding_box().union(b);
    let to = box_to_box(own_box, ub);
    strokes.iter().any(|&(s, h)| {
        let want = to.transform_rect_bbox(s);
        let r = b.height() / want.height().max(1.0);
        h == holes && (MOVED_STROKE_HEIGHT.0..=MOVED_STROKE_HEIGHT.1).contains(&r) && (b.center().y - want.center().y).abs() <= MOVED_STROKE_NEAR * ub.height()
    })
}

/// The checks of [`harvest_one`] on one cut of the character.
fn judge_groups(c: &Composition, groups: Vec<BezPath>, refs: &References) -> Harvest {
    let enclosed = matches!(c.layout, Layout::Enclosed(_));
    let mut boxes = Vec::with_capacity(groups.len());
    let mut ious = Vec::with_capacity(groups.len());
    let mut verdicts = Vec::with_capacity(groups.len());
    // The outer part is drawn without its own inner part ([`References`]): the box the new part
    // takes is that inner part's.
    let mut in_place_of: Option<Rect> = None;
    for (slot, (g, (pc, _))) in groups.iter().zip(&c.parts).enumerate() {
        let Some(whole) = refs.lacking.get(&(*pc, c.layout, slot)).or_else(|| refs.whole.get(pc)) else { return Harvest::Rejected(false) };
        let gb = g.bounding_box();
        if gb.width() <= 0.0 || gb.height() <= 0.0 {
            return Harvest::Rejected(false);
        }
        let mut v = judge_slot(c, slot, g, gb, whole, in_place_of.map_or(whole.1.bbox, |b| b));
        // An outer group passes as the whole component, or as its own outer group where that fits
        // better (a refusal is the whole component's).
        if let Some((own, inner_box)) = (enclosed && slot == 0).then(|| refs.own_outer.get(&(c.layout, *pc))).flatten()
            && let Slot::Passed(iou) = judge_slot(c, slot, g, gb, own, own.1.bbox)
            && !matches!(v, Slot::Passed(w) if w >= iou)
        {
            v = Slot::Passed(iou);
            in_place_of = Some(*inner_box);
        }
        // That inner part must then be nowhere in the character: the new part is its group
        // exactly, contour for contour (a cut that handed 广's dot to 黃 in 廣 has one contour too
        // many there, within `contours_agree`).
        if in_place_of.is_some() && slot == 1 && matches!(v, Slot::Passed(_)) && inked_contours(g) != whole.3 {
            v = Slot::Refused(Refusal::Contours);
        }
        // An inner part drawn in other proportions than its stand-alone component, but whole
        // (every check but the proportions passes, with its component's contours exactly): the
        // cut is right and the outer form is the form it takes around an inner part of that
        // shape (尾 in 屗 ⿺尾寸, narrow 寸 beside 毛's stretched tail; 走 in 赶). The source is
        // kept, its inner group saying only where the inner part goes ([`SourceChar::ious`]).
        // Refused whole, an outer component with only such sources had no form at all, and the
        // fallback put the new inner part onto its strokes (Noto Serif CJK SC's ⿺尾X, 53 glyphs).
        if enclosed && slot == 1 && matches!(v, Slot::Refused(Refusal::Proportions)) && in_place_of.is_none() && whole_in_other_proportions(c, g, gb, whole).is_some() {
            v = Slot::BoxOnly;
        }
        boxes.push(gb);
        verdicts.push(v);
    }
    // Refusals in the order of the checks: ink and proportions of any slot, then its contours
    // (the whole component and nothing else: a stroke group too few or too many is a wrong cut;
    // the ink and the stretched shape do not see it, a piece stretched onto its own box looks much
    // like the squeezed whole), then its shape.
    let three = matches!(c.layout, Layout::LeftMiddleRight | Layout::TopMiddleBottom);
    for k in [Refusal::Ink, Refusal::Proportions, Refusal::Contours, Refusal::Shape] {
        if verdicts.iter().any(|v| matches!(v, Slot::Refused(r) if *r == k)) {
            // Only shapes refused, in a three-part source: the cut is right (every group has
            // its component's ink and contours), so the source is kept; the groups that pass are
            // forms, the others only say where their slot is. A font draws a part of a part in
            // its own way (穴's 八 in 窗 ⿳宀八囱, 貝's 八): whole-source refusal left TW-Kai's
            // ⿳宀八X characters without a single three-part form (docs/results.md, "Three-part
            // rows and columns from more sources").
            if three && k == Refusal::Shape && verdicts.iter().filter(|v| matches!(v, Slot::Refused(_))).count() == 1 && spans_across(c, &boxes, refs) {
                break;
            }
            return match k {
                Refusal::Ink => Harvest::Rejected(true),
                Refusal::Contours => Harvest::RejectedContours,
                Refusal::Proportions | Refusal::Shape => Harvest::Rejected(false),
            };
        }
    }
    for v in &verdicts {
        ious.push(match v {
            Slot::Passed(iou) => Some(*iou),
            Slot::Refused(_) | Slot::BoxOnly => None,
        });
    }
    Harvest::Ok(SourceChar { ch: c.ch, parts: c.parts.iter().map(|p| p.0).collect(), own_outer: in_place_of.is_some(), boxes, outlines: groups.into_iter().map(Arc::new).collect(), ious, borrowed: false, lacking: false })
}

/// Forms lent by two-part sources to three-part slots that have none of a component
/// (`SourceChar::borrowed`: the lent slot is a form, the others are no rows or columns and give
/// no boundaries). The outer columns of ⿲ take the ⿰ forms of the same side: a column beside
/// two parts is drawn much as a column beside one (氵 彳 on the left, 刂 阝 on the right);
/// development fonts, `eval --three-part`, NL04 IoU / chamfer px / over 2 %: Noto Serif CJK SC
/// 0.515 / 0.854 / 6.1 % → 0.536 / 0.811 / 5.0 %, TW-Kai 0.416 / 1.028 / 15.6 % → 0.427 / 0.994
/// / 12.7 %. The middle column takes the ⿰ left forms (a middle column is drawn narrow, with
/// a part on its right, like a left one): NL04 0.545 / 0.794 → 0.555 / 0.779 and 0.429 / 0.986 /
/// 11.0 % → 0.431 / 0.979 / 9.2 %, the fonts' own ⿲ sequences 0.700 → 0.674 and 1.012 → 0.981
/// px (the right forms: 0.543 / 0.796 and 0.429 / 0.985). The middle row of ⿳ takes the
/// component's forms on top of a ⿱ (a middle part is drawn flat like a top one, 冖 in 蒙 as in
/// 冗): NL05 0.409 / 1.022 → 0.413 / 1.013 and 0.337 /
/// 1.211 / 36.6 % → 0.341 / 1.185 / 31.7 %, the fonts' own ⿳ sequences 1.038 → 1.029 and 1.151 →
/// 1.100 px (the ⿱ bottom form there: 0.407 / 1.028 and 0.338 / 1.207). The top row takes the
/// top forms of ⿱ sources and the bottom row their bottom forms: NL05 0.418 / 1.003 → 0.438 /
/// 0.960 and 0.341 / 1.185 → 0.348 / 1.173, the fonts' own ⿳ sequences 1.029 → 1.064 and 1.100 →
/// 1.047 (bottom rows alone: 0.428 / 0.988 and 0.351 / 1.164, own sequences 1.091 and 1.107; top
/// rows alone lost TW-Kai 0.011 IoU). Lending the outer rows had lost before the boundaries
/// ignored lent forms (`HarvestPlacer::fit`): a lent form hid that its slot had no row of a
/// three-part source, so the boundary beside it took neither the third slot's rows nor the two-part
/// evidence.
fn lend_forms(sources: &mut Vec<SourceChar>, layouts: &mut Vec<Layout>, index: &mut HashMap<(Layout, usize, char), Vec<u32>>) {
    let real: std::collections::HashSet<(Layout, usize, char)> = index.keys().copied().collect();
    for k in 0..sources.len() {
        let (three, pairs): (Layout, Vec<(usize, usize)>) = match layouts[k] {
            Layout::LeftRight => (Layout::LeftMiddleRight, vec![(0, 0), (1, 0), (2, 1)]),
            Layout::TopBottom => (Layout::TopMiddleBottom, vec![(0, 0), (1, 0), (2, 1)]),
            _ => continue,
        };
        for (slot3, slot2) in pairs {
            let s = &sources[k];
            let c = s.parts[slot2];
            if s.ious[slot2].is_none() || real.contains(&(three, slot3, c)) {
                continue;
            }
            // the source's slot behind each slot of the lent three-part source
            let from = |i: usize| match slot3 {
                0 => [0, 1, 1][i],
                2 => [0, 0, 1][i],
                _ => slot2,
            };
            let lent = SourceChar {
                ch: s.ch,
                parts: match slot3 {
                    0 => vec![s.parts[0], s.parts[1], '\u{0}'],
                    2 => vec!['\u{0}', s.parts[0], s.parts[1]],
                    // a middle row or column lent by a top or left part: its partner is what
                    // follows it in both (below it, right of it)
                    _ => vec!['\u{0}', c, s.parts[1]],
                },
                own_outer: false,
                boxes: (0..3).map(|i| s.boxes[from(i)]).collect(),
                outlines: (0..3).map(|i| s.outlines[from(i)].clone()).collect(),
                ious: (0..3).map(|i| if i == slot3 { s.ious[slot2] } else { None }).collect(),
                borrowed: true,
                lacking: s.lacking,
            };
            index.entry((three, slot3, c)).or_default().push(sources.len() as u32);
            sources.push(lent);
            layouts.push(three);
        }
    }
}

/// Whether every group of a three-part cut spans at least [`PARTIAL_SPAN`] of its stand-alone
/// component's extent across the layout axis (height in ⿲, width in ⿳). A wrong cut can refuse
/// one group for its shape and pass a piece as another: Zen Hei's 鰍 ⿲魚禾火 cut 禾's dot off as
/// the middle group (a blob like the squeezed 禾, 15 % of its height), which then placed 楸's 禾
/// as a dot. A part of a part drawn in its own way keeps its size across the axis: 穴's 八 in
/// 窗 is flatter than 八, not narrower.
fn spans_across(c: &Composition, boxes: &[Rect], refs: &References) -> bool {
    let columns = c.layout == Layout::LeftMiddleRight;
    boxes.iter().zip(&c.parts).all(|(b, (pc, _))| {
        let Some(whole) = refs.whole.get(pc) else { return false };
        let w = whole.1.bbox;
        if columns { b.height() >= PARTIAL_SPAN * w.height() } else { b.width() >= PARTIAL_SPAN * w.width() }
    })
}

/// See [`spans_across`].
pub const PARTIAL_SPAN: f64 = 0.5;

/// Why one group of a cut is refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Refusal {
    Ink,
    Proportions,
    Contours,
    Shape,
}

/// An enclosure's inner group (box `gb`) refused for its proportions only that is its stand-alone
/// component `whole` drawn in other ones: its contours exactly, and every other check passed on
/// its own box (尾 in 屗, narrow 寸 beside it; 車 in 載). The shape IoU there.
fn whole_in_other_proportions(c: &Composition, g: &BezPath, gb: Rect, whole: &Standalone) -> Option<f64> {
    if inked_contours(g) != whole.3 {
        return None;
    }
    match judge_slot(c, 1, g, gb, whole, gb) {
        Slot::Passed(iou) => Some(iou),
        _ => None,
    }
}

/// One group's verdict: passed (its shape IoU) or refused.
enum Slot {
    Passed(f64),
    Refused(Refusal),
    /// The group is its whole component but not a form of it: its box says where the slot is.
    BoxOnly,
}

/// The checks of one group `g` (box `gb`) in slot `slot` of `c` against the reference `r`; an
/// enclosure's inner part keeps the proportions of `aspect` (the component's box, or the box of
/// the outer part's own inner part it replaces).
fn judge_slot(c: &Composition, slot: usize, g: &BezPath, gb: Rect, r: &Standalone, aspect: Rect) -> Slot {
    let (_, sf, b, sn) = r;
    let enclosed = matches!(c.layout, Layout::Enclosed(_));
    // The stand-alone component stretched onto the group's box: similar ink, overlapping shape.
    let stretch = (gb.area() / sf.bbox.area().max(1.0)).max(1e-6);
    let ratio = g.area().abs() / (sf.ink * stretch).max(1e-6);
    let flat = sf.bbox.width() < 1.0 || sf.bbox.height() < 1.0;
    let outer = enclosed && slot == 0;
    let hi = if outer { INK_RATIO_OUTER } else { INK_RATIO.1 };
    if !flat && !(INK_RATIO.0..=hi).contains(&ratio) {
        return Slot::Refused(Refusal::Ink);
    }
    // An enclosure's inner part keeps its proportions ([`INNER_ASPECT`]).
    if enclosed && slot == 1 && (ln_aspect(gb) - ln_aspect(aspect)).abs() > INNER_ASPECT {
        return Slot::Refused(Refusal::Proportions);
    }
    // An enclosure's inner part has no fewer contours than its stand-alone component: one
    // contour fewer is a stroke group the outer part took (Noto Sans CJK SC's 召 from 超, whose
    // cut gives 走 the 刀 and leaves 召 a 口: 2 contours against 3, inside `CONTOUR_RATIO`).
    // The outer part's box is the whole character whatever the cut, so this is seen only in the
    // inner part. Development fonts, share over 2 % of the em: Noto Serif CJK SC 2.58 → 2.58 %
    // (mean chamfer 0.665 → 0.664 px), TW-Kai 13.96 → 13.94 %.
    let n = inked_contours(g);
    if (enclosed && slot == 1 && n < *sn) || !contours_agree(n, *sn) {
        return Slot::Refused(Refusal::Contours);
    }
    let a = raster::rasterize(g, rect_to_pixels(gb, RASTER), RASTER);
    let iou = shape_iou(&a, b, RASTER);
    let min_iou = if enclosed { MIN_FORM_IOU_ENCLOSED } else { MIN_FORM_IOU };
    if iou < min_iou {
        return Slot::Refused(Refusal::Shape);
    }
    // Counters drawn as ink ([`MAX_HIDDEN_CONTOURS`]): contours that are not the component's.
    let hidden = hidden_contours(g);
    if hidden > MAX_HIDDEN_CONTOURS && hidden > hidden_contours(&r.0) + MAX_HIDDEN_CONTOURS {
        return Slot::Refused(Refusal::Contours);
    }
    Slot::Passed(iou)
}

/// A harvested group may have at most this many more hidden contours ([`hidden_contours`]) than
/// its stand-alone component. A source glyph can draw a part with its counters' contours turned
/// the outline's way, so that they add no ink and draw no counter: the font itself renders the
/// part as a blot. WenQuanYi Zen Hei's 憴 draws 黽 so (7 of its 8 contours hidden), and passes
/// every other check: the ink ratio (the signed area counts the counters as ink: 2.3 against
/// 2.5), the contour count, the shape at 24 px (a block lies within a pixel of 黽's strokes);
/// held out, 澠 ⿰氵黽 took that 黽 and was drawn as 氵 and a block.
const MAX_HIDDEN_CONTOURS: usize = 1;

/// The contours of an outline that change no pixel: wherever they are (at up to 9 points of a
/// grid over their box inside them), the other contours' winding is already ink, and stays ink
/// with theirs added (nonzero fill). A counter drawn the outline's way is one; a stroke that only
/// partly overlaps another is not.
fn hidden_contours(p: &BezPath) -> usize {
    let cs = super::geometric::contours(p);
    if cs.len() < 2 {
        return 0;
    }
    let boxes: Vec<Rect> = cs.iter().map(|c| c.bounding_box()).collect();
    let mut n = 0;
    for (i, c) in cs.iter().enumerate() {
        // Only a contour inside another's box can be hidden by it (a cheap first test).
        if !boxes.iter().enumerate().any(|(j, b)| j != i && box_within(boxes[i], *b)) {
            continue;
        }
        let b = boxes[i];
        let mut seen = 0;
        let mut hidden = true;
        'grid: for gy in 1..4 {
            for gx in 1..4 {
                let pt = kurbo::Point::new(b.x0 + b.width() * gx as f64 / 4.0, b.y0 + b.height() * gy as f64 / 4.0);
                let own = c.winding(pt);
                if own == 0 {
                    continue;
                }
                seen += 1;
                let others: i32 = cs.iter().enumerate().filter(|&(j, _)| j != i).map(|(_, d)| d.winding(pt)).sum();
                if others == 0 || others + own == 0 {
                    hidden = false;
                    break 'grid;
                }
            }
        }
        if hidden && seen > 0 {
            n += 1;
        }
    }
    n
}

impl Placer for HarvestPlacer {
    fn name(&self) -> &str {
        "harvest"
    }

    /// Without outline replacement, harvesting cannot be expressed: this is the fallback's placement.
    /// The composer calls `place_forms`.
    fn place(&self, em: Rect, requests: &[PlaceRequest<'_>]) -> Result<Vec<Vec<Affine>>> {
        self.fallback.place(em, requests)
    }

    fn place_forms(&self, em: Rect, requests: &[PlaceRequest<'_>]) -> Result<Vec<Vec<Placed>>> {
        // The fallback (CAR for the default: most of a completion's cost) is asked only for the
        // requests with a slot that needs it; the others never read it.
        let mut out: Vec<Option<Vec<Placed>>> = requests.par_iter().map(|r| self.place_one(em, r, None)).collect();
        let need: Vec<usize> = (0..requests.len()).filter(|&i| out[i].is_none()).collect();
        if need.is_empty() {
            return Ok(out.into_iter().flatten().collect());
        }
        let sub: Vec<PlaceRequest<'_>> = need.iter().map(|&i| requests[i].clone()).collect();
        let fb = self.fallback.place_forms(em, &sub)?;
        if fb.len() != sub.len() {
            return Err(Error::Internal(format!("fallback placer '{}' returned {} placements for {} requests", self.fallback.name(), fb.len(), sub.len())));
        }
        if fb.iter().zip(&sub).any(|(p, r)| p.len() != r.parts.len()) {
            return Err(Error::Internal(format!("fallback placer '{}' returned the wrong number of placements", self.fallback.name())));
        }
        // The fallback's placements go along as the self-check's second opinion; a part the
        // fallback placed is compared where the fallback put it, centred as in `fit`
        // ([`keep_centre`]): that rule is not a disagreement between the placers.
        let placed: Vec<Option<Vec<Placed>>> = sub
            .par_iter()
            .zip(fb.par_iter())
            .map(|(r, f)| {
                let mut placed = self.place_one(em, r, Some(f))?;
                for ((p, f), part) in placed.iter_mut().zip(f).zip(&r.parts) {
                    let centre = if p.outline.is_none() { keep_centre(r.layout, part.bbox, placed_box(f, part)) } else { Affine::IDENTITY };
                    p.reference = Some(centre * f.transform);
                }
                Some(placed)
            })
            .collect();
        for (i, p) in need.into_iter().zip(placed) {
            out[i] = Some(p.ok_or_else(|| Error::Internal("harvest placement with its fallback's placement given still asked for it".into()))?);
        }
        Ok(out.into_iter().flatten().collect())
    }

    fn fallback(&self) -> Option<&dyn Placer> {
        Some(self.fallback.as_ref())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shape_masks_agree_as_shape_iou() {
        // Deterministic pseudo-random images with blobs and specks, at the harvest's raster size.
        let mut seed = 12345u64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed % 1000) as f32 / 1000.0
        };
        let imgs: Vec<Vec<f32>> = (0..12).map(|k| (0..RASTER * RASTER).map(|i| if (i / RASTER + i % RASTER + k) % 5 < 2 { next() } else { 0.1 * next() }).collect()).collect();
        for a in &imgs {
            for b in &imgs {
                let (ma, mb) = (ShapeMask::of(a, RASTER), ShapeMask::of(b, RASTER));
                assert_eq!(ma.agreement(&mb), shape_iou(a, b, RASTER));
            }
        }
        let empty = vec![0.0; RASTER * RASTER];
        assert_eq!(ShapeMask::of(&empty, RASTER).agreement(&ShapeMask::of(&imgs[0], RASTER)), shape_iou(&empty, &imgs[0], RASTER));
    }

    /// 辶-like: an outer part whose dot lies inside the enclosed space is cut with the dot in
    /// the inner group; the contour counts of the stand-alone parts move it back.
    #[test]
    fn an_outer_part_may_be_drawn_without_the_inner_part_a_new_one_replaces() {
        // An upper-left frame (┌) with an inner block of its own: the component 鹿 (frame + 比).
        let frame = polygon(&[(0.0, 0.0), (150.0, 0.0), (150.0, 850.0), (1000.0, 850.0), (1000.0, 1000.0), (0.0, 1000.0)]);
        let own_inner = rect(300.0, 100.0, 900.0, 700.0, true);
        let mut outer = frame.clone();
        outer.extend(own_inner.clone());
        // The new part: three columns (川) in the inner block's room.
        let mut new = BezPath::new();
        for (x0, x1) in [(300.0, 500.0), (550.0, 700.0), (750.0, 900.0)] {
            new.extend(rect(x0, 100.0, x1, 700.0, true));
        }
        let layout = Layout::Enclosed(crate::layout::Enclosure::UpperLeft);
        let whole: HashMap<char, Standalone> = [('鹿', standalone_of(outer.clone())), ('川', standalone_of(new.clone()))].into_iter().collect();
        let cut = split_contour_groups(&outer, layout).unwrap();
        let own_outer = [((layout, '鹿'), (standalone_of(cut[0].clone()), cut[1].bounding_box()))].into_iter().collect();
        let refs = References { lacking: HashMap::new(), whole: whole.clone(), own_outer, own_strokes: HashMap::new() };
        let bare = References { lacking: HashMap::new(), whole, own_outer: HashMap::new(), own_strokes: HashMap::new() };
        let c = crate::plan::Composition { ch: '麋', gid: skrifa::GlyphId::new(1), layout, parts: vec![('鹿', skrifa::GlyphId::new(2)), ('川', skrifa::GlyphId::new(3))] };
        let judged = |glyph: &BezPath, refs: &References| judge_groups(&c, split_contour_groups(glyph, layout).unwrap(), refs);
        // Drawn as the designer of 麋 does: the frame without its block, the new part in its place.
        let mut replaced = frame.clone();
        replaced.extend(new.clone());
        assert!(matches!(judged(&replaced, &bare), Harvest::RejectedContours), "as the whole 鹿 the frame is a piece");
        let Harvest::Ok(s) = judged(&replaced, &refs) else { panic!("not harvested as 鹿 without its inner part") };
        assert!(s.own_outer);
        // The block kept but cut into the inner group (as 广's dot with 黃 in 廣): the inner group
        // has one contour too many, within `contours_agree`, and is refused.
        let mut kept = replaced.clone();
        kept.extend(own_inner.clone());
        assert!(contours_agree(4, 3));
        assert!(matches!(judged(&kept, &refs), Harvest::RejectedContours));
    }

    #[test]
    fn a_cut_whose_groups_are_not_their_parts_is_tried_at_the_next_gap() {
        // 川-like left part (three close bars) beside a right part of two bars far apart: the
        // widest gap is inside the right part.
        let bar = |x0: f64, x1: f64| rect(x0, 0.0, x1, 1000.0, true);
        let mut left = BezPath::new();
        for (a, b) in [(0.0, 50.0), (80.0, 130.0), (160.0, 210.0)] {
            left.extend(bar(a, b));
        }
        let mut right = bar(260.0, 300.0);
        right.extend(bar(600.0, 640.0));
        let mut ch = left.clone();
        ch.extend(right.clone());
        let refs = References { lacking: HashMap::new(), whole: [('川', standalone_of(left.clone())), ('儿', standalone_of(right.clone()))].into_iter().collect(), own_outer: HashMap::new(), own_strokes: HashMap::new() };
        let c = crate::plan::Composition { ch: '㕥', gid: skrifa::GlyphId::new(1), layout: Layout::LeftRight, parts: vec![('川', skrifa::GlyphId::new(2)), ('儿', skrifa::GlyphId::new(3))] };
        let widest = split_contour_groups(&ch, Layout::LeftRight).unwrap();
        assert_eq!((inked_contours(&widest[0]), inked_contours(&widest[1])), (4, 1));
        assert!(!matches!(judge_groups(&c, widest, &refs), Harvest::Ok(_)));
        let next = split_contour_groups_at(&ch, Layout::LeftRight, 1).unwrap();
        assert_eq!(next[0].bounding_box(), left.bounding_box());
        assert!(matches!(judge_groups(&c, next, &refs), Harvest::Ok(_)));
        // Enclosures have one cut only.
        assert!(split_contour_groups_at(&ch, Layout::Enclosed(crate::layout::Enclosure::UpperLeft), 1).is_none());
    }

    #[test]
    fn the_components_own_detached_stroke_goes_back_to_the_outer_part() {
        // An upper-left frame (┌) with a short stroke under its top bar that reaches no surrounded
        // side (as 气's middle stroke under ⿹), so that the cut of the component itself and of
        // every character with it outside puts that stroke in the inner group.
        let frame = polygon(&[(0.0, 0.0), (150.0, 0.0), (150.0, 750.0), (1000.0, 750.0), (1000.0, 880.0), (0.0, 880.0)]);
        let dot = rect(300.0, 620.0, 800.0, 700.0, true);
        let mut guang = frame.clone(); // the component
        guang.extend(dot.clone());
        let layout = Layout::Enclosed(crate::layout::Enclosure::UpperLeft);
        let own = split_contour_groups(&guang, layout).unwrap();
        assert_eq!((inked_contours(&own[0]), inked_contours(&own[1])), (1, 1), "the component's own cut puts the stroke inside");
        let inner = rect(350.0, 100.0, 900.0, 550.0, true);
        let mut ch = guang.clone();
        ch.extend(inner.clone());
        let groups = split_contour_groups(&ch, layout).unwrap();
        assert_eq!(inked_contours(&groups[1]), 2, "and so does the character's");
        let own_strokes = [((layout, '广'), (guang.bounding_box(), vec![(dot.bounding_box(), 0)]))].into_iter().collect();
        let refs = References { lacking: HashMap::new(), whole: [('广', standalone_of(guang.clone())), ('口', standalone_of(inner.clone()))].into_iter().collect(), own_outer: HashMap::new(), own_strokes };
        let c = crate::plan::Composition { ch: '庐', gid: skrifa::GlyphId::new(1), layout, parts: vec![('广', skrifa::GlyphId::new(2)), ('口', skrifa::GlyphId::new(3))] };
        let fixed = own_strokes_to_outer(&c, &groups, &refs).unwrap();
        assert_eq!((inked_contours(&fixed[0]), inked_contours(&fixed[1])), (2, 1));
        assert_eq!(fixed[1].bounding_box(), inner.bounding_box());
        assert!(matches!(judge_groups(&c, fixed, &refs), Harvest::Ok(_)));
        // A character drawn without that stroke (its inner part alone inside): no contour of the
        // inner group is at the stroke's place, nothing moves.
        let mut high = frame.clone();
        high.extend(rect(300.0, 100.0, 900.0, 420.0, true));
        let groups = split_contour_groups(&high, layout).unwrap();
        assert!(own_strokes_to_outer(&c, &groups, &refs).is_none());
    }

    #[test]
    fn a_detached_stroke_of_the_outer_part_goes_back_to_it() {
        let body = polygon(&[(0.0, 0.0), (1000.0, 0.0), (1000.0, 150.0), (150.0, 150.0), (150.0, 1000.0), (0.0, 1000.0)]); // an L along the left and the bottom
        let (dot, inner) = (rect(220.0, 700.0, 320.0, 800.0, true), rect(450.0, 300.0, 950.0, 950.0, true));
        let mut ch = body.clone();
        ch.extend(dot.clone());
        ch.extend(inner.clone());
        let layout = Layout::Enclosed(crate::layout::Enclosure::LowerLeft);
        let groups = split_contour_groups(&ch, layout).unwrap();
        assert_eq!((inked_contours(&groups[0]), inked_contours(&groups[1])), (1, 2), "the cut puts the dot with the inner part");
        let mut outer = body.clone();
        outer.extend(dot.clone());
        let standalone = References { lacking: HashMap::new(), whole: [('辶', standalone_of(outer.clone())), ('口', standalone_of(inner.clone()))].into_iter().collect(), own_outer: HashMap::new(), own_strokes: HashMap::new() };
        let c = crate::plan::Composition { ch: '这', gid: skrifa::GlyphId::new(1), layout, parts: vec![('辶', skrifa::GlyphId::new(2)), ('口', skrifa::GlyphId::new(3))] };
        let fixed = detached_to_outer(&c, &groups, &standalone).unwrap();
        assert_eq!((inked_contours(&fixed[0]), inked_contours(&fixed[1])), (2, 1));
        assert_eq!(fixed[1].bounding_box(), inner.bounding_box());
        // Counts that already agree: nothing to move.
        assert!(detached_to_outer(&c, &fixed, &standalone).is_none());
        // Where the component's own cut puts its dot inside (`References::own_strokes`), only a
        // stroke like it moves: the dot does, a tall stroke of the inner part's does not.
        let own_strokes: HashMap<_, _> = [((layout, '辶'), (outer.bounding_box(), vec![(dot.bounding_box(), 0)]))].into_iter().collect();
        let refs = References { own_strokes, ..standalone };
        let fixed = detached_to_outer(&c, &groups, &refs).unwrap();
        assert_eq!(fixed[1].bounding_box(), inner.bounding_box());
        let mut foreign = body.clone();
        foreign.extend(inner.clone());
        foreign.extend(rect(250.0, 250.0, 330.0, 950.0, true));
        let groups = split_contour_groups(&foreign, layout).unwrap();
        assert_eq!((inked_contours(&groups[0]), inked_contours(&groups[1])), (1, 2));
        assert!(detached_to_outer(&c, &groups, &refs).is_none(), "a stroke unlike the component's own moved");
        let no_own = References { own_strokes: HashMap::new(), ..refs };
        assert!(detached_to_outer(&c, &groups, &no_own).is_some(), "by distance alone it moves");
    }

    /// A closed polygon through `pts`.
    #[test]
    fn a_three_part_source_keeps_the_forms_of_the_parts_it_draws_as_themselves() {
        // ⿳ of a wide bar, a part drawn unlike its stand-alone component (a block where the
        // component is a triangle: 穴's 八 in 窗) and another bar.
        let bar = |y0: f64, y1: f64| rect(0.0, y0, 1000.0, y1, true);
        let triangle = polygon(&[(0.0, 0.0), (1000.0, 0.0), (0.0, 1000.0)]);
        let refs = References { lacking: HashMap::new(), whole: [('一', standalone_of(bar(0.0, 300.0))), ('八', standalone_of(triangle)), ('二', standalone_of(bar(0.0, 300.0)))].into_iter().collect(), own_outer: HashMap::new(), own_strokes: HashMap::new() };
        let g = skrifa::GlyphId::new;
        let three = crate::plan::Composition { ch: '㐀', gid: g(1), layout: Layout::TopMiddleBottom, parts: vec![('一', g(2)), ('八', g(3)), ('二', g(4))] };
        let glyph = |middle: BezPath| {
            let mut p = bar(800.0, 1000.0);
            p.extend(middle);
            p.extend(bar(0.0, 350.0));
            split_contour_groups(&p, Layout::TopMiddleBottom).unwrap()
        };
        // The middle group spans its component's width: the source is kept, the middle slot is
        // no form.
        match judge_groups(&three, glyph(rect(100.0, 450.0, 900.0, 700.0, true)), &refs) {
            Harvest::Ok(s) => assert_eq!(s.ious.iter().map(Option::is_some).collect::<Vec<_>>(), vec![true, false, true]),
            _ => panic!("a source with one part drawn its own way is kept"),
        }
        // A middle group a tenth of its component's width is a piece of a wrong cut (鰍's dot
        // of 禾): the source is refused.
        assert!(matches!(judge_groups(&three, glyph(rect(450.0, 450.0, 550.0, 700.0, true)), &refs), Harvest::Rejected(false)));
        // Two parts: a refused shape still refuses the whole source.
        let two = crate::plan::Composition { ch: '㐁', gid: g(5), layout: Layout::TopBottom, parts: vec![('一', g(2)), ('八', g(3))] };
        let mut p = bar(800.0, 1000.0);
        p.extend(rect(100.0, 0.0, 900.0, 600.0, true));
        assert!(matches!(judge_groups(&two, split_contour_groups(&p, Layout::TopBottom).unwrap(), &refs), Harvest::Rejected(false)));
    }

    #[test]
    fn a_components_share_of_a_stack_is_learned_from_stacks_of_two_and_used_in_three() {
        // 一 takes a fifth of its stacks' height and 口 half of theirs, whatever their partner.
        let em = Rect::new(0.0, -120.0, 1000.0, 880.0);
        let source = |parts: [char; 2], split: f64| SourceChar {
            ch: '㐀',
            parts: parts.to_vec(),
            own_outer: false,
            boxes: vec![Rect::new(0.0, split + 10.0, 1000.0, 860.0), Rect::new(0.0, -100.0, 1000.0, split - 10.0)],
            outlines: Vec::new(),
            ious: vec![Some(1.0); 2],
            borrowed: false,
            lacking: false,
        };
        let mut sources = Vec::new();
        for partner in ['木', '火', '水'] {
            sources.push(source(['一', partner], 860.0 - 0.2 * 960.0));
            sources.push(source(['口', partner], 860.0 - 0.5 * 960.0));
        }
        let layouts = vec![Layout::TopBottom; sources.len()];
        let sh = Shares::fit(&sources, &layouts, em);
        let two = |c| sh.of(Layout::TopBottom, &[Some(c), Some('木')])[0];
        assert!((two('一') - 0.2).abs() < 0.06 && (two('口') - 0.5).abs() < 0.06, "{} {}", two('一'), two('口'));
        // In a stack of three (no ⿳ source at all), 一 gets less of the height than 口.
        let three = sh.of(Layout::TopMiddleBottom, &[Some('一'), Some('口'), Some('木')]);
        assert!((three.iter().sum::<f64>() - 1.0).abs() < 1e-9);
        assert!(three[0] < 0.6 * three[1], "{three:?}");
    }

    #[test]
    fn two_part_sources_lend_their_parts_to_three_part_slots_only_where_those_have_none() {
        let source = |ch: char, parts: Vec<char>| SourceChar {
            ch,
            boxes: parts.iter().enumerate().map(|(i, _)| Rect::new(300.0 * i as f64, 0.0, 300.0 * i as f64 + 250.0, 800.0)).collect(),
            outlines: parts.iter().map(|_| Arc::new(rect(0.0, 0.0, 10.0, 10.0, true))).collect(),
            ious: vec![Some(0.9); parts.len()],
            parts,
            own_outer: false,
            borrowed: false,
            lacking: false,
        };
        // 氵 has a ⿲ form of its own (in 湖), 彳 only ⿰ ones (in 徒); 刂 (in 别) none in ⿲.
        let mut sources = vec![source('湖', vec!['氵', '古', '月']), source('徒', vec!['彳', '走']), source('别', vec!['另', '刂']), source('江', vec!['氵', '工'])];
        let mut layouts = vec![Layout::LeftMiddleRight, Layout::LeftRight, Layout::LeftRight, Layout::LeftRight];
        let mut index = index_of(&sources, &layouts);
        lend_forms(&mut sources, &mut layouts, &mut index);
        let lent = |slot: usize, c: char| index.get(&(Layout::LeftMiddleRight, slot, c)).map(|v| v.iter().map(|&k| (sources[k as usize].ch, sources[k as usize].borrowed)).collect::<Vec<_>>());
        assert_eq!(lent(0, '氵'), Some(vec![('湖', false)]), "a component with ⿲ forms borrows none");
        assert_eq!(lent(0, '彳'), Some(vec![('徒', true)]));
        assert_eq!(lent(2, '刂'), Some(vec![('别', true)]));
        assert_eq!(lent(2, '走'), Some(vec![('徒', true)]));
        // The middle column takes left forms: 古 has a ⿲ middle form of its own (in 湖), 另 and
        // 彳 only ⿰ left ones; a right part (刂) is never lent to the middle.
        assert_eq!(lent(1, '古'), Some(vec![('湖', false)]));
        assert_eq!(lent(1, '另'), Some(vec![('别', true)]));
        assert_eq!(lent(1, '彳'), Some(vec![('徒', true)]));
        assert_eq!(lent(1, '刂'), None);
        let k = index[&(Layout::LeftMiddleRight, 1, '另')][0] as usize;
        assert_eq!(sources[k].parts, vec!['\u{0}', '另', '刂'], "a borrowed middle column keeps its partner on its right");
        let k = index[&(Layout::LeftMiddleRight, 2, '刂')][0] as usize;
        assert_eq!(sources[k].boxes[2], sources[2].boxes[1], "the right column is the ⿰ source's right part");
        assert!(sources[k].ious[0].is_none() && sources[k].ious[1].is_none());
        // Stacks lend their top part to the top and middle rows of ⿳ and their bottom part to
        // the bottom row, where the font has no ⿳ form of that component there: 冖 is drawn in
        // the middle of 蒙-like ⿳ sources of its own, so 冗 lends it to the top row only.
        let mut sources = vec![source('冗', vec!['冖', '几']), source('㝉', vec!['艹', '冖', '豕'])];
        let mut layouts = vec![Layout::TopBottom, Layout::TopMiddleBottom];
        let mut index = index_of(&sources, &layouts);
        lend_forms(&mut sources, &mut layouts, &mut index);
        let rows = |slot: usize, c: char| index.get(&(Layout::TopMiddleBottom, slot, c)).map(|v| v.iter().map(|&k| (sources[k as usize].ch, sources[k as usize].borrowed)).collect::<Vec<_>>());
        assert_eq!(rows(1, '冖'), Some(vec![('㝉', false)]), "a component with ⿳ forms in a row borrows none there");
        assert_eq!(rows(0, '冖'), Some(vec![('冗', true)]));
        assert_eq!(rows(2, '几'), Some(vec![('冗', true)]));
        assert_eq!((rows(1, '几'), rows(0, '几'), rows(2, '冖')), (None, None, None), "a bottom part is lent to the bottom row only, a top part to the upper two");
        let k = index[&(Layout::TopMiddleBottom, 2, '几')][0] as usize;
        assert_eq!(sources[k].boxes[2], sources[0].boxes[1], "the bottom row is the ⿱ source's bottom part");
        assert!(sources[k].ious[0].is_none() && sources[k].ious[1].is_none());
    }

    #[test]
    fn a_fallback_part_goes_to_its_components_centre_and_extent_across_the_axis() {
        // ⺊ as drawn alone: right of the middle, 490 units wide.
        let own = Rect::new(376.0, -78.0, 866.0, 838.0);
        // Where the fallback put it in a stack: at the left, an eighth wider, 300 units tall.
        let placed = Rect::new(30.0, 560.0, 582.0, 860.0);
        let b = keep_centre(Layout::TopMiddleBottom, own, placed).transform_rect_bbox(placed);
        assert!((b.center().x - own.center().x).abs() < 1e-9 && (b.width() - own.width()).abs() < 1e-9, "{b:?}");
        assert_eq!((b.y0, b.y1), (placed.y0, placed.y1), "along the axis nothing moves");
        // Side by side the same across y; a part narrower than its component keeps its size.
        let placed = Rect::new(30.0, 100.0, 400.0, 500.0);
        let b = keep_centre(Layout::LeftRight, own, placed).transform_rect_bbox(placed);
        assert!((b.center().y - own.center().y).abs() < 1e-9 && (b.height() - placed.height()).abs() < 1e-9, "{b:?}");
        assert_eq!((b.x0, b.x1), (placed.x0, placed.x1));
        assert_eq!(keep_centre(Layout::Enclosed(crate::layout::Enclosure::Full), own, placed), Affine::IDENTITY);
    }

    fn polygon(pts: &[(f64, f64)]) -> BezPath {
        let mut p = BezPath::new();
        p.move_to(pts[0]);
        for &q in &pts[1..] {
            p.line_to(q);
        }
        p.close_path();
        p
    }

    fn rect(x0: f64, y0: f64, x1: f64, y1: f64, ccw: bool) -> BezPath {
        let mut p = BezPath::new();
        p.move_to((x0, y0));
        if ccw {
            p.line_to((x1, y0));
            p.line_to((x1, y1));
            p.line_to((x0, y1));
        } else {
            p.line_to((x0, y1));
            p.line_to((x1, y1));
            p.line_to((x1, y0));
        }
        p.close_path();
        p
    }

    #[test]
    fn groups_keep_contours_and_holes_with_their_part() {
        // ⿰: 口 (frame + counter) on the left, two strokes on the right.
        let mut p = rect(0.0, 0.0, 400.0, 800.0, true);
        p.extend(rect(100.0, 100.0, 300.0, 700.0, false)); // counter, wider gap on its right than the frame
        p.extend(rect(500.0, 0.0, 900.0, 100.0, true));
        p.extend(rect(650.0, 0.0, 750.0, 800.0, true));
        let g = split_contour_groups(&p, Layout::LeftRight).unwrap();
        assert_eq!(g.len(), 2);
        assert_eq!(contours(&g[0]).len(), 2, "the counter goes with its frame");
        assert_eq!(g[0].bounding_box(), Rect::new(0.0, 0.0, 400.0, 800.0));
        assert_eq!(contours(&g[1]).len(), 2);
        // exactly as drawn: every element of the input is in one group, unchanged
        let n: usize = g.iter().map(|x| x.elements().len()).sum();
        assert_eq!(n, p.elements().len());
        // ⿴: frame with counter around a square.
        let mut f = rect(0.0, 0.0, 1000.0, 1000.0, true);
        f.extend(rect(100.0, 100.0, 900.0, 900.0, false));
        f.extend(rect(300.0, 300.0, 700.0, 700.0, true));
        let g = split_contour_groups(&f, Layout::Enclosed(crate::layout::Enclosure::Full)).unwrap();
        assert_eq!(contours(&g[0]).len(), 2);
        assert_eq!(g[1].bounding_box(), Rect::new(300.0, 300.0, 700.0, 700.0));
        assert!(split_contour_groups(&rect(0.0, 0.0, 1.0, 1.0, true), Layout::LeftRight).is_none());
    }

    #[test]
    fn a_partner_takes_a_share_of_the_axis_in_proportion_to_its_extent() {
        // 免 (0.85 of the em tall) kept at the bottom; its source's top was a flat cap (0.35),
        // ours is a full component (0.9): the boundary moves down by 0.51 − 0.29 of the em.
        let d = natural_shift(0.85, 0.9, 0.35, true);
        assert!((d - (0.9 / 1.75 - 0.35 / 1.2)).abs() < 1e-12, "{d}");
        // The same partner as the source's: no move; a partner after the boundary that is
        // larger than the source's moves it towards the first part.
        assert_eq!(natural_shift(0.85, 0.5, 0.5, false), 0.0);
        assert!(natural_shift(0.4, 0.9, 0.5, false) < 0.0);
        assert!(natural_shift(0.4, 0.9, 0.5, true) > 0.0);
    }

    #[test]
    fn fitting_limits_scale_and_aspect() {
        // agreeing sources: identity
        assert_eq!(axis_map(100.0, 400.0, 100.0, 400.0, 1000.0), (1.0, 0.0));
        // a big move is clamped and centred
        let (s, t) = axis_map(100.0, 400.0, 100.0, 100.0 + 300.0 * 2.0, 1000.0);
        assert_eq!(s, AXIS_SCALE.1);
        assert!((s * 250.0 + t - 400.0).abs() < 1e-9);
        // flat parts only move
        assert_eq!(axis_map(0.0, 50.0, 100.0, 300.0, 1000.0).0, 1.0);
        let a = fit_limited(Rect::new(0.0, 0.0, 100.0, 100.0), Rect::new(0.0, 0.0, 400.0, 100.0));
        let r = a.transform_rect_bbox(Rect::new(0.0, 0.0, 100.0, 100.0));
        assert!(r.width() / r.height() <= 1.25 * 1.25 + 1e-9 && r.width() <= 400.0 + 1e-9 && r.height() <= 100.0 + 1e-9, "{r:?}");
        assert!(shape_iou(&[1.0; 16], &[1.0; 16], 4) == 1.0);
    }
}

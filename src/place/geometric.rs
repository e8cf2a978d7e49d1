//! Placers without a model: `geometric` (slot boxes measured on the font's own characters) and
//! `naive` (fixed boxes), the baselines CAR is compared against.

use std::collections::HashMap;

use kurbo::{Affine, BezPath, Rect, Shape};

use super::placer::{PlaceRequest, Placer, fit_box};
use crate::error::Result;
use crate::font::{SourceFont, median};
use crate::ids::{IdsTable, Region};
use crate::layout::{Enclosure, Layout};
use crate::plan::{Composition, compositions_in, inked_chars};

/// A slot box in em-relative coordinates: (0,0) bottom-left of the em box, (1,1) top-right.
pub type UnitBox = [f64; 4];

/// Fixed boxes: halves, thirds, and a frame with an inner box per enclosure. The baseline of
/// baselines; also the fallback of the geometric placer for layouts the font has too few of.
pub(crate) fn naive_boxes(layout: Layout) -> Vec<UnitBox> {
    let m = 0.06; // margin to the em edge
    let g = 0.02; // half gap between parts
    match layout {
        Layout::Single => vec![[m, m, 1.0 - m, 1.0 - m]],
        Layout::LeftRight => vec![[m, m, 0.5 - g, 1.0 - m], [0.5 + g, m, 1.0 - m, 1.0 - m]],
        Layout::TopBottom => vec![[m, 0.5 + g, 1.0 - m, 1.0 - m], [m, m, 1.0 - m, 0.5 - g]],
        Layout::LeftMiddleRight => {
            let t = (1.0 - 2.0 * m) / 3.0;
            (0..3).map(|i| [m + t * i as f64 + g, m, m + t * (i + 1) as f64 - g, 1.0 - m]).collect()
        }
        Layout::TopMiddleBottom => {
            let t = (1.0 - 2.0 * m) / 3.0;
            (0..3).rev().map(|i| [m, m + t * i as f64 + g, 1.0 - m, m + t * (i + 1) as f64 - g]).collect()
        }
        Layout::Enclosed(e) => {
            let outer = [m, m, 1.0 - m, 1.0 - m];
            let (a, b) = (0.25, 0.75); // inner box spans the middle half on enclosed sides
            let inner = match e {
                Enclosure::Full => [a, a, b, b],
                Enclosure::Above => [a, m, b, b],
                Enclosure::Below => [a, a, b, 1.0 - m],
                Enclosure::Left => [a, a, 1.0 - m, b],
                Enclosure::Right => [m, a, b, b],
                Enclosure::UpperLeft => [0.3, m, 1.0 - m, 0.7],
                Enclosure::UpperRight => [m, m, 0.7, 0.7],
                Enclosure::LowerLeft => [0.3, 0.3, 1.0 - m, 1.0 - m],
                Enclosure::LowerRight => [m, 0.3, 0.7, 1.0 - m],
            };
            vec![outer, inner]
        }
    }
}

fn to_em(b: UnitBox, em: Rect) -> Rect {
    Rect::new(em.x0 + b[0] * em.width(), em.y0 + b[1] * em.height(), em.x0 + b[2] * em.width(), em.y0 + b[3] * em.height())
}

fn place_in_boxes(em: Rect, requests: &[PlaceRequest<'_>], boxes: impl Fn(Layout) -> Vec<UnitBox>) -> Vec<Vec<Affine>> {
    requests
        .iter()
        .map(|r| {
            let b = boxes(r.layout);
            r.parts.iter().zip(b).map(|(p, ub)| fit_box(p.bbox, to_em(ub, em), MAX_ENLARGE)).collect()
        })
        .collect()
}

/// `naive`: each part's ink box stretched onto a fixed box.
pub struct NaivePlacer;

impl Placer for NaivePlacer {
    fn name(&self) -> &str {
        "naive"
    }
    fn place(&self, em: Rect, requests: &[PlaceRequest<'_>]) -> Result<Vec<Vec<Affine>>> {
        Ok(place_in_boxes(em, requests, naive_boxes))
    }
}

/// `geometric`: each part's ink box stretched onto a slot box measured on the characters the font
/// already has. Slots are found by splitting each existing character's contours (see
/// `split_contours`); per layout, the median box of every slot is kept, and per component the
/// median box it occupies in that slot, so that 口 on the left of a ⿰ stays small and centred while
/// 亻 stays narrow. How the boxes are combined for one character:
///
/// * side by side (⿰ ⿱): each part takes its own median box when the font has it in that slot
///   (at least `MIN_PART_SAMPLES` times), else the layout's; the boundary between the parts is the
///   mean of the boundaries measured for the parts that have their own statistics, so that the two
///   boxes meet with the layout's median gap;
/// * enclosures: the outer part's own box, and an inner box measured for that outer component (the
///   inner space of 广 is a property of 广);
/// * three parts (⿲ ⿳): each part's own box in its slot, else the layout's.
#[derive(Clone)]
pub struct GeometricPlacer {
    /// layout → one median box per slot, with the number of characters measured.
    pub boxes: HashMap<Layout, (Vec<UnitBox>, usize)>,
    /// (layout, slot, component) → median box of that component in that slot, and the median
    /// boundary (split position along the layout axis) of the characters it was measured in.
    /// For enclosures the inner slot (1) is keyed by the outer component.
    pub parts: HashMap<(Layout, usize, char), (UnitBox, f64)>,
}

/// How much a box placer may enlarge a part along one axis (see `fit_box`).
pub(crate) const MAX_ENLARGE: f64 = 1.15;

/// Fewer measured characters than this and the layout falls back to the naive boxes.
const MIN_SAMPLES: usize = 5;
/// A component needs this many measured characters in a slot for its own box to be used.
pub(crate) const MIN_PART_SAMPLES: usize = 2;

fn median_box(v: &[UnitBox]) -> UnitBox {
    let mut b = [0.0; 4];
    for (k, out) in b.iter_mut().enumerate() {
        let mut vals: Vec<f64> = v.iter().map(|x| x[k]).collect();
        *out = median(&mut vals).unwrap_or(0.0);
    }
    b
}

/// The boundary between the two parts of a side-by-side layout, in em units along its axis:
/// ⿰ the x between left.x1 and right.x0; ⿱ the y between bottom.y1 and top.y0.
fn boundary(layout: Layout, b: &[UnitBox]) -> Option<f64> {
    match layout {
        Layout::LeftRight => Some((b[0][2] + b[1][0]) / 2.0),
        Layout::TopBottom => Some((b[1][3] + b[0][1]) / 2.0),
        _ => None,
    }
}

impl GeometricPlacer {
    /// Measures slot boxes on every composition of the font.
    pub fn from_font(font: &SourceFont, table: &IdsTable, region: Region) -> Result<GeometricPlacer> {
        let have = inked_chars(font);
        let comps = compositions_in(&have, table, region);
        Ok(GeometricPlacer::from_compositions(font, &comps, font.em_box()))
    }

    /// Measures slot boxes on the given compositions (eval passes only its training split).
    pub fn from_compositions(font: &SourceFont, comps: &[Composition], em: Rect) -> GeometricPlacer {
        let mut samples: HashMap<Layout, Vec<Vec<UnitBox>>> = HashMap::new();
        let mut per_part: HashMap<(Layout, usize, char), Vec<(UnitBox, f64)>> = HashMap::new();
        // Contours of each stand-alone component, counted as `split_contours` counts them.
        let mut standalone: HashMap<skrifa::GlyphId, usize> = HashMap::new();
        for c in comps {
            if c.layout == Layout::Single {
                continue;
            }
            // An enclosure around a single stroke (戍 ⿵戊丶, 犬 ⿺大丶, 弔 ⿹弓丨) measures where
            // the stroke is, not the room a component takes: from 戍 and 戌 alone, TW-Kai's 戊 put
            // every new inner part in the dot's corner, a speck (docs/results.md, "Parts too small
            // to read").
            if stroke_enclosure(c.layout, c.parts.get(1).map(|p| p.0)) {
                continue;
            }
            let Ok(outline) = font.outline(c.gid) else { continue };
            let Some(groups) = split_contours(&outline, c.layout) else { continue };
            // Every part present: in a side-by-side layout, a group whose contour count is not its
            // component's is a cut at the wrong gap (秋 of 愀 reduced to the top of 火 in Smiley
            // Sans: its box, a quarter of the slot, then shrinks 秋 in every ⿰X秋). Such a
            // character says nothing reliable about its slots.
            if !matches!(c.layout, Layout::Enclosed(_))
                && c.parts.iter().zip(&groups).any(|((_, gid), (_, n))| !contours_agree(*n, *standalone.entry(*gid).or_insert_with(|| font.outline(*gid).map(|o| boxed_contours(&o).len()).unwrap_or(0))))
            {
                continue;
            }
            let rects: Vec<Rect> = groups.into_iter().map(|(r, _)| r).collect();
            let unit: Vec<UnitBox> = rects
                .iter()
                .map(|r| [(r.x0 - em.x0) / em.width(), (r.y0 - em.y0) / em.height(), (r.x1 - em.x0) / em.width(), (r.y1 - em.y0) / em.height()])
                .collect();
            let split = boundary(c.layout, &unit).unwrap_or(0.0);
            for (slot, (ch, _)) in c.parts.iter().enumerate() {
                let key_char = if matches!(c.layout, Layout::Enclosed(_)) { c.parts[0].0 } else { *ch };
                per_part.entry((c.layout, slot, key_char)).or_default().push((unit[slot], split));
            }
            samples.entry(c.layout).or_default().push(unit);
        }
        let mut boxes = HashMap::new();
        for (layout, s) in samples {
            if s.len() < MIN_SAMPLES {
                continue;
            }
            let med: Vec<UnitBox> = (0..layout.arity()).map(|i| median_box(&s.iter().map(|x| x[i]).collect::<Vec<_>>())).collect();
            boxes.insert(layout, (med, s.len()));
        }
        let parts = per_part
            .into_iter()
            .filter(|(k, v)| v.len() >= MIN_PART_SAMPLES && boxes.contains_key(&k.0))
            .map(|(k, v)| {
                let b = median_box(&v.iter().map(|x| x.0).collect::<Vec<_>>());
                let mut splits: Vec<f64> = v.iter().map(|x| x.1).collect();
                (k, (b, median(&mut splits).unwrap_or(0.0)))
            })
            .collect();
        GeometricPlacer { boxes, parts }
    }

    pub(crate) fn boxes_for(&self, layout: Layout) -> Vec<UnitBox> {
        self.boxes.get(&layout).map(|(b, _)| b.clone()).unwrap_or_else(|| naive_boxes(layout))
    }

    /// The slot boxes for one character, combining layout and per-component statistics.
    pub(crate) fn boxes_for_parts(&self, layout: Layout, parts: &[Option<char>]) -> Vec<UnitBox> {
        let mut b = self.boxes_for(layout);
        let own = |slot: usize, ch: Option<char>| ch.and_then(|c| self.parts.get(&(layout, slot, c)));
        match layout {
            Layout::LeftRight | Layout::TopBottom => {
                let base = b.clone();
                let gap = match layout {
                    Layout::LeftRight => base[1][0] - base[0][2],
                    _ => base[0][1] - base[1][3],
                };
                let mut splits = Vec::new();
                for (slot, ch) in parts.iter().enumerate().take(2) {
                    if let Some((ob, split)) = own(slot, *ch) {
                        b[slot] = *ob;
                        splits.push(*split);
                    }
                }
                if !splits.is_empty() {
                    let split = splits.iter().sum::<f64>() / splits.len() as f64;
                    match layout {
                        Layout::LeftRight => {
                            b[0][2] = split - gap / 2.0;
                            b[1][0] = split + gap / 2.0;
                        }
                        _ => {
                            b[1][3] = split - gap / 2.0;
                            b[0][1] = split + gap / 2.0;
                        }
                    }
                    for x in b.iter_mut() {
                        if x[0] >= x[2] || x[1] >= x[3] {
                            return base; // inconsistent statistics: keep the layout's boxes
                        }
                    }
                }
            }
            Layout::Enclosed(_) => {
                if let Some(outer) = parts.first().copied().flatten() {
                    for (slot, bs) in b.iter_mut().enumerate().take(2) {
                        if let Some((ob, _)) = self.parts.get(&(layout, slot, outer)) {
                            *bs = *ob;
                        }
                    }
                }
            }
            _ => {
                for (slot, ch) in parts.iter().enumerate() {
                    if let Some((ob, _)) = own(slot, *ch)
                        && slot < b.len()
                    {
                        b[slot] = *ob;
                    }
                }
            }
        }
        b
    }
}

/// Whether a composition of `layout` with inner part `inner` is an enclosure around a single
/// stroke (`ids::few_strokes`): its inner box is the stroke's, which says nothing about where a
/// component goes inside the outer part (the geometric placer's statistics and the harvest
/// placer's outer forms for a component leave such characters out).
pub fn stroke_enclosure(layout: Layout, inner: Option<char>) -> bool {
    matches!(layout, Layout::Enclosed(_)) && inner.and_then(crate::ids::few_strokes) == Some(1)
}

impl Placer for GeometricPlacer {
    fn name(&self) -> &str {
        "geometric"
    }
    fn place(&self, em: Rect, requests: &[PlaceRequest<'_>]) -> Result<Vec<Vec<Affine>>> {
        Ok(requests
            .iter()
            .map(|r| {
                let chars: Vec<Option<char>> = r.parts.iter().map(|p| p.ch).collect();
                let b = self.boxes_for_parts(r.layout, &chars);
                r.parts.iter().zip(b).map(|(p, ub)| fit_box(p.bbox, to_em(ub, em), MAX_ENLARGE)).collect()
            })
            .collect())
    }
}

/// Position of a box along a side-by-side layout's reading direction: left→right, or top→bottom
/// (descending y).
pub(crate) fn axis_key(b: &Rect, horizontal: bool) -> f64 {
    if horizontal { b.center().x } else { -b.center().y }
}

/// `best_cuts` for boxes sorted by `axis_key`: the gap after position k is the start of the rest
/// minus the end of the prefix, along the reading direction.
pub(crate) fn axis_cuts(sorted: &[Rect], horizontal: bool, parts: usize, extent: f64) -> Option<Vec<usize>> {
    let gaps = axis_gaps(sorted, horizontal);
    best_cuts(sorted.len(), parts, |k| gaps[k], extent)
}

/// The gap after each position k of boxes sorted by `axis_key` (k < n − 1): the start of the rest
/// minus the end of the prefix, along the reading direction (negative: overlap).
fn axis_gaps(sorted: &[Rect], horizontal: bool) -> Vec<f64> {
    let lo = |b: &Rect| if horizontal { b.x0 } else { -b.y1 };
    let hi = |b: &Rect| if horizontal { b.x1 } else { -b.y0 };
    let n = sorted.len();
    let mut prefix_hi = vec![f64::MIN; n];
    let mut suffix_lo = vec![f64::MAX; n + 1];
    for i in 0..n {
        prefix_hi[i] = hi(&sorted[i]).max(if i > 0 { prefix_hi[i - 1] } else { f64::MIN });
    }
    for i in (0..n).rev() {
        suffix_lo[i] = lo(&sorted[i]).min(suffix_lo[i + 1]);
    }
    (0..n.saturating_sub(1)).map(|k| suffix_lo[k + 1] - prefix_hi[k]).collect()
}

/// A two-part cut of boxes sorted by `axis_key`: after the position with the `rank`-th widest gap
/// (0: the widest; ties by position) among the clean ones (an overlap under a tenth of `extent`,
/// as `best_cuts` requires). The harvest tries these when the widest gap's groups are not their
/// parts.
pub(crate) fn ranked_cut(sorted: &[Rect], horizontal: bool, extent: f64, rank: usize) -> Option<usize> {
    let mut gaps: Vec<(usize, f64)> = axis_gaps(sorted, horizontal).into_iter().enumerate().filter(|&(_, g)| g >= -0.1 * extent).collect();
    gaps.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    gaps.get(rank).map(|&(k, _)| k)
}

/// Where to cut `n` items sorted along a layout axis into `parts` (2 or 3) consecutive groups:
/// after the item with the widest gap to the rest (for three parts, the pair of cuts whose smaller
/// gap is widest). `gap(k)` is the gap between items `..=k` and `k+1..` (negative: overlap). `None`
/// when a cut would go through groups overlapping by more than a tenth of `extent` (not a clean
/// split). Shared by the geometric statistics and the harvest of positional forms.
pub(crate) fn best_cuts(n: usize, parts: usize, gap: impl Fn(usize) -> f64, extent: f64) -> Option<Vec<usize>> {
    if n < parts || parts < 2 {
        return None;
    }
    let cuts: Vec<usize> = if parts == 2 {
        vec![(0..n - 1).max_by(|&a, &b| gap(a).total_cmp(&gap(b)))?]
    } else {
        let mut best = None;
        let mut best_score = f64::MIN;
        for a in 0..n - 2 {
            for b in a + 1..n - 1 {
                let s = gap(a).min(gap(b));
                if s > best_score {
                    best_score = s;
                    best = Some(vec![a, b]);
                }
            }
        }
        best?
    };
    if cuts.iter().any(|&k| gap(k) < -0.1 * extent) {
        return None;
    }
    Some(cuts)
}

/// Splits a path into closed contours.
pub fn contours(path: &BezPath) -> Vec<BezPath> {
    let mut out = Vec::new();
    let mut cur = BezPath::new();
    for el in path.elements() {
        if matches!(el, kurbo::PathEl::MoveTo(_)) && !cur.elements().is_empty() {
            out.push(std::mem::take(&mut cur));
        }
        cur.push(*el);
    }
    if !cur.elements().is_empty() {
        out.push(cur);
    }
    out
}

/// Allowed ratio (contours + 1) / (stand-alone contours + 1) of a part cut out of a composed
/// character: a part with a stroke group too few is a piece of its component (刂 of 则 cut out of
/// 铡, 女 of 婁 out of 瘻), one with too many carries a piece of its neighbour (钅 with 贝 of 铡).
/// Positional forms are drawn with the component's strokes, so the count rarely changes: on Noto
/// Serif CJK SC and TW-Kai (all ~40,000 groups of both, good and bad splits alike) half of the
/// groups have exactly the stand-alone count and 90 % are within [0.56, 1.5]. The bounds let a
/// stroke of a small component split in two (1 → 2 contours is 1.5) but not in three (1 → 3 is
/// 2.0); a part may lose no contour of two (2 → 1 is 0.67: 辶 without its dot, which a ⿺ cut gives
/// the inner part when the dot does not reach the left side) and up to a third of many (9 → 6 is
/// 0.7; 4 → 2, 则 reduced to 刂, is 0.6). Lower bound 0.65 against 0.7 on the development fonts
/// (share of held-out characters with chamfer > 2 % of the em, all rows, harvest forms): Noto
/// Serif CJK SC 5.40 % / 5.13 %, TW-Kai 22.02 % / 21.49 % (⿺ rows 19.3 % / 12.3 % and 53.0 % /
/// 45.3 %). Used for harvested forms and for the geometric placer's statistics alike.
pub const CONTOUR_RATIO: (f64, f64) = (0.7, 1.6);

/// Whether a part with `group` contours can be the whole of a component with `standalone`
/// ([`CONTOUR_RATIO`]).
pub fn contours_agree(group: usize, standalone: usize) -> bool {
    let r = (group as f64 + 1.0) / (standalone as f64 + 1.0);
    (CONTOUR_RATIO.0..=CONTOUR_RATIO.1).contains(&r)
}

/// The contours [`split_contours`] works on: box and signed area of each contour with a non-empty
/// box.
fn boxed_contours(p: &BezPath) -> Vec<(Rect, f64)> {
    contours(p).iter().map(|c| (c.bounding_box(), c.area())).filter(|(b, _)| b.area() > 0.0).collect()
}

/// The ink boxes of a composed character's parts, with the number of contours in each (for an
/// enclosure, its filled contours), found by grouping its contours, or `None` when the character
/// does not split cleanly.
///
/// Side-by-side layouts: contours sorted by centre along the split axis are cut where the gap
/// between consecutive groups is widest (two cuts for three parts). Enclosures: a contour belongs to
/// the outer part when it reaches the sides the outer part surrounds; counters (holes) go with the
/// contour that contains them.
pub(crate) fn split_contours(outline: &BezPath, layout: Layout) -> Option<Vec<(Rect, usize)>> {
    let cs = boxed_contours(outline);
    if cs.len() < 2 {
        return None;
    }
    let all = cs.iter().fold(cs[0].0, |acc, (b, _)| acc.union(*b));
    let union = |v: &[Rect]| v.iter().skip(1).fold(v[0], |a, b| a.union(*b));
    match layout {
        Layout::LeftRight | Layout::TopBottom | Layout::LeftMiddleRight | Layout::TopMiddleBottom => {
            let horizontal = matches!(layout, Layout::LeftRight | Layout::LeftMiddleRight);
            // Along the reading direction: left→right, or top→bottom (descending y).
            let mut v: Vec<Rect> = cs.iter().map(|c| c.0).collect();
            v.sort_by(|a, b| axis_key(a, horizontal).total_cmp(&axis_key(b, horizontal)));
            let n = v.len();
            let extent = if horizontal { all.width() } else { all.height() };
            let cuts = axis_cuts(&v, horizontal, layout.arity(), extent)?;
            let mut out = Vec::new();
            let mut start = 0;
            for &k in cuts.iter().chain(std::iter::once(&(n - 1))) {
                out.push((union(&v[start..=k]), k + 1 - start));
                start = k + 1;
            }
            Some(out)
        }
        Layout::Enclosed(e) => {
            let tol = 0.06 * all.width().max(all.height());
            let (l, r, t, b) = e.sides();
            let touches = |bb: &Rect| {
                (l && bb.x0 - all.x0 < tol) || (r && all.x1 - bb.x1 < tol) || (t && all.y1 - bb.y1 < tol) || (b && bb.y0 - all.y0 < tol)
            };
            // Orientation of the filled contours: the sign of the largest contour's area.
            let outer_sign = cs.iter().max_by(|a, b| a.0.area().total_cmp(&b.0.area())).map(|c| c.1.signum())?;
            let mut outer = Vec::new();
            let mut inner = Vec::new();
            let filled: Vec<&(Rect, f64)> = cs.iter().filter(|c| c.1.signum() == outer_sign).collect();
            for c in &filled {
                if touches(&c.0) { outer.push(c.0) } else { inner.push(c.0) }
            }
            if outer.is_empty() || inner.is_empty() {
                return None;
            }
            Some(vec![(union(&outer), outer.len()), (union(&inner), inner.len())])
        }
        Layout::Single => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rect_path(x0: f64, y0: f64, x1: f64, y1: f64) -> BezPath {
        let mut p = BezPath::new();
        p.move_to((x0, y0));
        p.line_to((x1, y0));
        p.line_to((x1, y1));
        p.line_to((x0, y1));
        p.close_path();
        p
    }

    #[test]
    fn splits_side_by_side_and_enclosed() {
        let mut p = rect_path(0.0, 0.0, 100.0, 800.0);
        p.extend(rect_path(150.0, 0.0, 300.0, 400.0));
        p.extend(rect_path(400.0, 100.0, 900.0, 800.0));
        p.extend(rect_path(420.0, 0.0, 880.0, 50.0));
        let boxes = |v: Vec<(Rect, usize)>| v.into_iter().map(|(r, _)| r).collect::<Vec<_>>();
        let s = boxes(split_contours(&p, Layout::LeftRight).unwrap());
        assert_eq!(s, vec![Rect::new(0.0, 0.0, 300.0, 800.0), Rect::new(400.0, 0.0, 900.0, 800.0)]);
        let s = boxes(split_contours(&p, Layout::LeftMiddleRight).unwrap());
        assert_eq!(s.len(), 3);
        assert_eq!(s[1], Rect::new(150.0, 0.0, 300.0, 400.0));
        // ⿴: a frame (outer contour + counter) around a small square.
        let mut f = rect_path(0.0, 0.0, 1000.0, 1000.0);
        let mut hole = BezPath::new();
        hole.move_to((100.0, 100.0));
        hole.line_to((100.0, 900.0));
        hole.line_to((900.0, 900.0));
        hole.line_to((900.0, 100.0));
        hole.close_path();
        f.extend(hole);
        f.extend(rect_path(300.0, 300.0, 700.0, 700.0));
        let s = boxes(split_contours(&f, Layout::Enclosed(Enclosure::Full)).unwrap());
        assert_eq!(s, vec![Rect::new(0.0, 0.0, 1000.0, 1000.0), Rect::new(300.0, 300.0, 700.0, 700.0)]);
    }

    #[test]
    fn naive_boxes_have_one_box_per_part() {
        for l in Layout::all() {
            let b = naive_boxes(l);
            assert_eq!(b.len(), l.arity(), "{l:?}");
            assert!(b.iter().all(|x| x[0] < x[2] && x[1] < x[3]));
        }
    }
}

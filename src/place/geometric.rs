//! Placers without a model: `geometric` (slot boxes measured on the font's own characters) and
//! `naive` (fixed boxes), the baselines CAR is compared against.

use std::collections::HashMap;

use kurbo::{Affine, BezPath, Rect, Shape};

use super::{PlaceRequest, Placer, fit_box};
use crate::error::Result;
use crate::font::{SourceFont, median};
use crate::ids::{IdsTable, Region};
use crate::layout::{Enclosure, Layout};
use crate::plan::{Composition, compositions_in, inked_chars};

/// A slot box in em-relative coordinates: (0,0) bottom-left of the em box, (1,1) top-right.
pub type UnitBox = [f64; 4];

/// Fixed boxes: halves, thirds, and a frame with an inner box per enclosure. The baseline of
/// baselines; also the fallback of the geometric placer for layouts the font has too few of.
pub fn naive_boxes(layout: Layout) -> Vec<UnitBox> {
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

/// `geometric`: each part's ink box stretched onto the median box that parts in the same slot of the
/// same layout occupy in the characters the font already has. Slots are found by splitting each
/// existing character's contours (see `split_contours`).
pub struct GeometricPlacer {
    /// layout → one median box per slot, with the number of characters measured.
    pub boxes: HashMap<Layout, (Vec<UnitBox>, usize)>,
}

/// How much a box placer may enlarge a part along one axis (see `fit_box`).
pub const MAX_ENLARGE: f64 = 1.15;

/// Fewer measured characters than this and the layout falls back to the naive boxes.
const MIN_SAMPLES: usize = 5;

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
        for c in comps {
            if c.layout == Layout::Single {
                continue;
            }
            let Ok(outline) = font.outline(c.gid) else { continue };
            if let Some(rects) = split_contours(&outline, c.layout) {
                let unit: Vec<UnitBox> = rects
                    .iter()
                    .map(|r| [(r.x0 - em.x0) / em.width(), (r.y0 - em.y0) / em.height(), (r.x1 - em.x0) / em.width(), (r.y1 - em.y0) / em.height()])
                    .collect();
                samples.entry(c.layout).or_default().push(unit);
            }
        }
        let mut boxes = HashMap::new();
        for (layout, s) in samples {
            if s.len() < MIN_SAMPLES {
                continue;
            }
            let slots = layout.arity();
            let med: Vec<UnitBox> = (0..slots)
                .map(|i| {
                    let mut b = [0.0; 4];
                    for (k, v) in b.iter_mut().enumerate() {
                        let mut vals: Vec<f64> = s.iter().map(|x| x[i][k]).collect();
                        *v = median(&mut vals).unwrap_or(0.0);
                    }
                    b
                })
                .collect();
            boxes.insert(layout, (med, s.len()));
        }
        GeometricPlacer { boxes }
    }

    pub fn boxes_for(&self, layout: Layout) -> Vec<UnitBox> {
        self.boxes.get(&layout).map(|(b, _)| b.clone()).unwrap_or_else(|| naive_boxes(layout))
    }
}

impl Placer for GeometricPlacer {
    fn name(&self) -> &str {
        "geometric"
    }
    fn place(&self, em: Rect, requests: &[PlaceRequest<'_>]) -> Result<Vec<Vec<Affine>>> {
        Ok(place_in_boxes(em, requests, |l| self.boxes_for(l)))
    }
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

/// The ink boxes of a composed character's parts, found by grouping its contours, or `None` when the
/// character does not split cleanly.
///
/// Side-by-side layouts: contours sorted by centre along the split axis are cut where the gap
/// between consecutive groups is widest (two cuts for three parts). Enclosures: a contour belongs to
/// the outer part when it reaches the sides the outer part surrounds; counters (holes) go with the
/// contour that contains them.
pub fn split_contours(outline: &BezPath, layout: Layout) -> Option<Vec<Rect>> {
    let cs: Vec<(Rect, f64)> = contours(outline).iter().map(|c| (c.bounding_box(), c.area())).filter(|(b, _)| b.area() > 0.0).collect();
    if cs.len() < 2 {
        return None;
    }
    let all = cs.iter().fold(cs[0].0, |acc, (b, _)| acc.union(*b));
    let union = |v: &[Rect]| v.iter().skip(1).fold(v[0], |a, b| a.union(*b));
    match layout {
        Layout::LeftRight | Layout::TopBottom | Layout::LeftMiddleRight | Layout::TopMiddleBottom => {
            let horizontal = matches!(layout, Layout::LeftRight | Layout::LeftMiddleRight);
            // Along the reading direction: left→right, or top→bottom (descending y).
            let key = |b: &Rect| if horizontal { b.center().x } else { -b.center().y };
            let lo = |b: &Rect| if horizontal { b.x0 } else { -b.y1 };
            let hi = |b: &Rect| if horizontal { b.x1 } else { -b.y0 };
            let mut v: Vec<Rect> = cs.iter().map(|c| c.0).collect();
            v.sort_by(|a, b| key(a).total_cmp(&key(b)));
            // gap after position k: start of the rest minus the end of the prefix
            let n = v.len();
            let mut prefix_hi = vec![f64::MIN; n];
            let mut suffix_lo = vec![f64::MAX; n + 1];
            for i in 0..n {
                prefix_hi[i] = hi(&v[i]).max(if i > 0 { prefix_hi[i - 1] } else { f64::MIN });
            }
            for i in (0..n).rev() {
                suffix_lo[i] = lo(&v[i]).min(suffix_lo[i + 1]);
            }
            let gap = |k: usize| suffix_lo[k + 1] - prefix_hi[k]; // cut between k and k+1
            let parts = layout.arity();
            if n < parts {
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
            // A cut through heavily overlapping groups is not a clean split.
            let extent = if horizontal { all.width() } else { all.height() };
            if cuts.iter().any(|&k| gap(k) < -0.1 * extent) {
                return None;
            }
            let mut out = Vec::new();
            let mut start = 0;
            for &k in cuts.iter().chain(std::iter::once(&(n - 1))) {
                out.push(union(&v[start..=k]));
                start = k + 1;
            }
            Some(out)
        }
        Layout::Enclosed(e) => {
            let tol = 0.06 * all.width().max(all.height());
            let (l, r, t, b) = match e {
                Enclosure::Full => (true, true, true, true),
                Enclosure::Above => (true, true, true, false),
                Enclosure::Below => (true, true, false, true),
                Enclosure::Left => (true, false, true, true),
                Enclosure::Right => (false, true, true, true),
                Enclosure::UpperLeft => (true, false, true, false),
                Enclosure::UpperRight => (false, true, true, false),
                Enclosure::LowerLeft => (true, false, false, true),
                Enclosure::LowerRight => (false, true, false, true),
            };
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
            Some(vec![union(&outer), union(&inner)])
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
        let s = split_contours(&p, Layout::LeftRight).unwrap();
        assert_eq!(s, vec![Rect::new(0.0, 0.0, 300.0, 800.0), Rect::new(400.0, 0.0, 900.0, 800.0)]);
        let s = split_contours(&p, Layout::LeftMiddleRight).unwrap();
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
        let s = split_contours(&f, Layout::Enclosed(Enclosure::Full)).unwrap();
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

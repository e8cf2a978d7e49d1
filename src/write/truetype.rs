//! glyf/loca for a completed TrueType font: the original glyf table is copied byte for byte (so
//! every original glyph keeps its data and its offset), new glyphs are appended, loca goes long.

use kurbo::{Affine, BezPath};
use rayon::prelude::*;
use read_fonts::{FontRef, TableProvider};
use skrifa::GlyphId;
use write_fonts::tables::glyf::{Anchor, Bbox, Component, ComponentFlags, CompositeGlyph, Glyph, SimpleGlyph, Transform};
use write_fonts::types::F2Dot14;

use crate::compose::ComposedGlyph;

/// The glyf/loca pair plus the maxp figures the new glyphs need.
#[derive(Default)]
pub(crate) struct GlyfOutput {
    pub glyf: Vec<u8>,
    pub loca: Vec<u8>,
    pub bboxes: Vec<kurbo::Rect>,
    pub max_points: u16,
    pub max_contours: u16,
    pub max_composite_points: u16,
    pub max_composite_contours: u16,
    pub max_component_elements: u16,
    pub max_component_depth: u16,
    pub composites: usize,
    /// Per new glyph, in order, the points gvar varies as written (a variable font's glyphs with
    /// masters only; `crate::write::gvar`).
    pub written: Vec<Written>,
}

/// A new glyph as written, for its gvar data.
pub(crate) enum Written {
    /// No masters (a static font, a blank) or no ink: no variation data.
    Static,
    /// A simple glyph: its points at the default, then at each master (phantom points not included).
    Simple(Vec<Vec<[i16; 2]>>),
}

/// Whether a part's affine can be stored in a composite component record.
fn composite_transform(t: Affine) -> Option<(Transform, Anchor)> {
    let [a, b, c, d, e, f] = t.as_coeffs();
    let in_range = |v: f64| (-2.0..2.0 - 1.0 / 16384.0).contains(&v);
    if ![a, b, c, d].into_iter().all(in_range) || !(-32768.0..32767.0).contains(&e.round()) || !(-32768.0..32767.0).contains(&f.round()) {
        return None;
    }
    Some((
        Transform { xx: F2Dot14::from_f32(a as f32), yx: F2Dot14::from_f32(b as f32), xy: F2Dot14::from_f32(c as f32), yy: F2Dot14::from_f32(d as f32) },
        Anchor::Offset { x: e.round() as i16, y: f.round() as i16 },
    ))
}

/// The affine a component record applies, as stored (F2Dot14 matrix, integer offset).
fn stored_transform(c: &Component) -> Affine {
    let t = &c.transform;
    let (dx, dy) = match c.anchor {
        Anchor::Offset { x, y } => (x as f64, y as f64),
        Anchor::Point { .. } => (0.0, 0.0),
    };
    Affine::new([t.xx.to_f32() as f64, t.yx.to_f32() as f64, t.xy.to_f32() as f64, t.yy.to_f32() as f64, dx, dy])
}

/// Coordinates a new glyph may use (any two differ by at most `i16::MAX`).
const COORD_RANGE: std::ops::RangeInclusive<f64> = -16384.0..=16383.0;

/// Whether every point of `path` fits glyf's coordinates ([`COORD_RANGE`]).
pub(crate) fn fits(path: &BezPath) -> bool {
    points(path).all(|p| COORD_RANGE.contains(&p.x.round()) && COORD_RANGE.contains(&p.y.round()))
}

/// Every point of a path, control points included, in order.
fn points(path: &BezPath) -> impl Iterator<Item = kurbo::Point> + '_ {
    use kurbo::PathEl::*;
    path.elements().iter().flat_map(|el| match *el {
        MoveTo(p) | LineTo(p) => [Some(p), None, None],
        QuadTo(a, p) => [Some(a), Some(p), None],
        CurveTo(a, b, p) => [Some(a), Some(b), Some(p)],
        ClosePath => [None, None, None],
    })
    .flatten()
}

/// Rounds control points to integers (TrueType coordinates are integers), leaving out the lines
/// that rounding makes zero-length (to the current point): font review tools flag them, and they
/// draw nothing. (A last point equal to the contour's start is dropped by `SimpleGlyph::from_bezpath`.)
/// Takes the path's elements (a composed glyph's stored outline gives them without a path).
fn rounded(elements: impl Iterator<Item = kurbo::PathEl>) -> BezPath {
    rounded_all(vec![elements]).pop().unwrap_or_default()
}

/// [`rounded`] for a glyph and its masters together (one element sequence each, the same
/// elements): a line is left out only where rounding makes it zero-length in every one of them,
/// so that they stay point-compatible.
fn rounded_all<I: Iterator<Item = kurbo::PathEl>>(mut sequences: Vec<I>) -> Vec<BezPath> {
    use kurbo::PathEl::*;
    let r = |p: kurbo::Point| kurbo::Point::new(p.x.round(), p.y.round());
    let n = sequences.len();
    let mut out: Vec<BezPath> = vec![BezPath::new(); n];
    let mut current = vec![kurbo::Point::ZERO; n];
    loop {
        let els: Vec<kurbo::PathEl> = sequences.iter_mut().filter_map(|i| i.next()).collect();
        if els.len() != n || n == 0 {
            break;
        }
        if els.iter().zip(&current).all(|(e, c)| matches!(e, LineTo(p) if r(*p) == *c)) {
            continue;
        }
        for ((el, o), c) in els.into_iter().zip(out.iter_mut()).zip(current.iter_mut()) {
            let el = match el {
                MoveTo(p) => MoveTo(r(p)),
                LineTo(p) => LineTo(r(p)),
                QuadTo(p1, p2) => QuadTo(r(p1), r(p2)),
                CurveTo(p1, p2, p3) => CurveTo(r(p1), r(p2), r(p3)),
                ClosePath => ClosePath,
            };
            if let Some(p) = el.end_point() {
                *c = p;
            }
            o.push(el);
        }
    }
    out
}

/// Bounding box of every point of a path, control points included.
pub(crate) fn control_box(path: &BezPath) -> kurbo::Rect {
    points(path)
        .fold(None, |r: Option<kurbo::Rect>, p| Some(r.map_or(kurbo::Rect::from_points(p, p), |r| r.union_pt(p))))
        .unwrap_or(kurbo::Rect::ZERO)
}

/// Number of (points, contours) of a simple glyph made from `path`.
fn simple_counts(g: &SimpleGlyph) -> (usize, usize) {
    (g.contours.iter().map(|c| c.len()).sum(), g.contours.len())
}

/// A new glyph's outline as [`build_glyf`] writes it, computed ahead (in parallel).
struct Prepared {
    /// No ink: written as an empty loca range.
    empty: bool,
    points: usize,
    contours: usize,
    /// The box of the rounded outline's points, on and off the curve.
    bbox: kurbo::Rect,
    /// The glyph's data as a simple glyph, where it is not planned as a composite.
    simple: Option<Vec<u8>>,
    /// A glyph with masters (a variable font's, never a composite): its points as written at the
    /// default, then at each master.
    at_masters: Option<Vec<Vec<[i16; 2]>>>,
}

/// Rounds, checks and converts `g` once; its bytes only where it is not planned as a composite.
/// A glyph with masters is converted together with them: [`rounded_all`], and write-fonts'
/// interpolatable conversion (which leaves an on-curve point implied only where it is in every
/// master; for a glyph alone it is `SimpleGlyph::from_bezpath`).
fn prepare(g: &ComposedGlyph, composite_planned: bool) -> Result<Prepared, String> {
    if g.outline.is_empty() {
        return Ok(Prepared { empty: true, points: 0, contours: 0, bbox: kurbo::Rect::ZERO, simple: None, at_masters: None });
    }
    let masters: Vec<crate::compose::Outline> = g.masters.iter().map(|m| g.outline.with_points(m)).collect();
    let paths = rounded_all(std::iter::once(&g.outline).chain(&masters).map(|o| o.elements()).collect());
    // glyf stores each point as an i16 delta from the previous one (write-fonts panics on an
    // overflowing delta): keep every coordinate within half the i16 range.
    for flat in &paths {
        if let Some(p) = points(flat).find(|p| !(COORD_RANGE.contains(&p.x) && COORD_RANGE.contains(&p.y))) {
            return Err(format!("glyph {}: coordinate ({}, {}) out of range", g.gid().to_u32(), p.x, p.y));
        }
    }
    let glyphs = SimpleGlyph::interpolatable_glyphs_from_bezpaths(&paths).map_err(|e| format!("glyph {}: {e:?}", g.gid().to_u32()))?;
    let at_masters = (!masters.is_empty()).then(|| glyphs.iter().map(|s| s.contours.iter().flat_map(|c| c.iter()).map(|p| [p.x, p.y]).collect()).collect());
    let simple = glyphs.into_iter().next().ok_or_else(|| format!("glyph {}: no outline converted", g.gid().to_u32()))?;
    let (points, contours) = simple_counts(&simple);
    // TrueType bounding boxes (and hence hmtx lsb, which rasterisers align xMin to) are taken
    // over every point, off-curve ones included, not over the curves' extrema.
    let bbox = control_box(&paths[0]);
    let simple = if composite_planned { None } else { Some(glyph_bytes(g, &Glyph::from(simple))?) };
    Ok(Prepared { empty: false, points, contours, bbox, simple, at_masters })
}

/// A glyph's rounded outline as simple-glyph data (a planned composite that cannot be one).
fn simple_bytes(g: &ComposedGlyph, flat: &BezPath) -> Result<Vec<u8>, String> {
    let simple = SimpleGlyph::from_bezpath(flat).map_err(|e| format!("glyph {}: {e:?}", g.gid().to_u32()))?;
    glyph_bytes(g, &Glyph::from(simple))
}

/// The glyf data of new glyph `g` drawn as `glyph`.
fn glyph_bytes(g: &ComposedGlyph, glyph: &Glyph) -> Result<Vec<u8>, String> {
    write_fonts::dump_table(glyph).map_err(|e| format!("glyph {}: {e}", g.gid().to_u32()))
}

/// The output's glyf and loca: the source's glyph data as it is (padded to 4 bytes), then the new
/// glyphs in order, with their boxes and the maxp maxima they reach.
///
/// `composites[k]`, when given, are the components glyph `k` is written with (as a composite;
/// else, or when a transform does not fit a composite, as a simple glyph of its outline).
pub(crate) fn build_glyf(font: &FontRef<'_>, num_glyphs: u16, glyphs: &[&ComposedGlyph], composites: &[Option<Vec<(GlyphId, Affine)>>]) -> Result<GlyfOutput, String> {
    let glyf = font.table_data(read_fonts::types::Tag::new(b"glyf")).ok_or("missing 'glyf'")?.as_bytes();
    let loca = font.loca(None).map_err(|e| format!("bad 'loca' table: {e}"))?;
    let maxp = font.maxp().map_err(|e| format!("bad 'maxp' table: {e}"))?;
    let mut offsets: Vec<u32> = Vec::with_capacity(num_glyphs as usize + glyphs.len() + 1);
    for i in 0..=num_glyphs as usize {
        let o = loca.get_raw(i).ok_or_else(|| format!("'loca' has fewer than {} entries", num_glyphs as usize + 1))?;
        if o as usize > glyf.len() || offsets.last().is_some_and(|&p| o < p) {
            return Err(format!("'loca' offset {o} of glyph {i} is out of order or past the end of 'glyf'"));
        }
        offsets.push(o);
    }
    // The original glyf table up to the end of the last glyph, padded to 4 bytes: the padding
    // becomes trailing bytes of the last original glyph (glyph data is self-delimiting).
    let mut data = glyf[..*offsets.last().unwrap_or(&0) as usize].to_vec();
    while data.len() % 4 != 0 {
        data.push(0);
    }
    if !glyphs.is_empty() {
        *offsets.last_mut().unwrap_or(&mut 0) = data.len() as u32;
    }
    // Points/contours per new glyph, for composite maxima of glyphs built on new glyphs.
    let mut counts: Vec<(usize, usize, u16)> = Vec::with_capacity(glyphs.len()); // (points, contours, depth)
    let mut out = GlyfOutput {
        glyf: Vec::new(),
        loca: Vec::new(),
        bboxes: Vec::with_capacity(glyphs.len()),
        max_points: maxp.max_points().unwrap_or(0),
        max_contours: maxp.max_contours().unwrap_or(0),
        max_composite_points: maxp.max_composite_points().unwrap_or(0),
        max_composite_contours: maxp.max_composite_contours().unwrap_or(0),
        max_component_elements: maxp.max_component_elements().unwrap_or(0),
        max_component_depth: maxp.max_component_depth().unwrap_or(0),
        composites: 0,
        written: Vec::with_capacity(glyphs.len()),
    };
    let existing_depth = out.max_component_depth.max(1);
    let source_glyf = font.glyf().ok();
    // Each new glyph's outline rounded, checked and converted once, in parallel (the writing
    // below is sequential: a composite's box and depth come from the glyphs before it); glyphs
    // written as simple glyphs get their bytes here too.
    let mut prepared: Vec<Result<Prepared, String>> = glyphs.par_iter().zip(composites.par_iter()).map(|(g, parts)| prepare(g, parts.is_some())).collect();
    // The masters' points leave `prepared` (which the boxes below borrow) for `written`.
    let mut at_masters: Vec<Option<Vec<Vec<[i16; 2]>>>> = prepared.iter_mut().map(|p| p.as_mut().ok().and_then(|p| p.at_masters.take())).collect();
    // The box a component glyph's points lie in: a source glyph's header, a new glyph's box (a
    // glyph not written yet is a shared form, simple: its own points).
    let component_box = |id: u32| -> Option<kurbo::Rect> {
        let id = id as usize;
        if id < num_glyphs as usize {
            let g = loca.get_glyf(GlyphId::new(id as u32), source_glyf.as_ref()?).ok()??;
            Some(kurbo::Rect::new(g.x_min() as f64, g.y_min() as f64, g.x_max() as f64, g.y_max() as f64))
        } else {
            Some(prepared.get(id - num_glyphs as usize)?.as_ref().ok()?.bbox)
        }
    };
    for (k, ((g, parts), prep)) in glyphs.iter().zip(composites).zip(&prepared).enumerate() {
        let prep = prep.as_ref().map_err(|e| e.clone())?;
        if prep.empty {
            // A glyph without ink (the companion's space): no data, an empty loca range.
            offsets.push(data.len() as u32);
            out.bboxes.push(kurbo::Rect::ZERO);
            counts.push((0, 0, 0));
            out.written.push(Written::Static);
            continue;
        }
        let (pts, cts, bbox) = (prep.points, prep.contours, prep.bbox);
        let composite = match parts {
            None => None,
            Some(parts) => parts
                .iter()
                .map(|(gid, t)| {
                    let (transform, anchor) = composite_transform(*t)?;
                    let flags = ComponentFlags { unscaled_component_offset: true, ..Default::default() };
                    Some(Component::new(*gid, anchor, transform, flags))
                })
                .collect::<Option<Vec<Component>>>(),
        };
        // A composite's box holds its components' points as a rasteriser (and fontbakery's
        // points_out_of_bounds) computes them: each component's box under the stored F2Dot14
        // matrix and integer offset, which rounding moves off the flattened outline's box.
        let composite = composite.filter(|c| !c.is_empty()).map(|c| {
            let boxes: Option<Vec<kurbo::Rect>> = c.iter().map(|comp| component_box(comp.glyph.to_u32()).map(|b| stored_transform(comp).transform_rect_bbox(b))).collect();
            let bbox = boxes.map_or(bbox, |b| b.into_iter().reduce(|a, b| a.union(b)).unwrap_or(bbox));
            (c, kurbo::Rect::new(bbox.x0.floor(), bbox.y0.floor(), bbox.x1.ceil(), bbox.y1.ceil()))
        });
        let bbox = composite.as_ref().map_or(bbox, |c| c.1);
        let glyph = match composite {
            Some((comps, _)) => {
                let bb = Bbox { x_min: bbox.x0 as i16, y_min: bbox.y0 as i16, x_max: bbox.x1 as i16, y_max: bbox.y1 as i16 };
                let mut cg = CompositeGlyph::new(comps[0].clone(), bb);
                for c in &comps[1..] {
                    cg.add_component(c.clone(), bb);
                }
                cg.bbox = bb;
                // Saturating: the existing glyphs' depth comes from maxp, which may hold anything.
                // A new glyph not written yet is a shared form, which is simple (depth 0).
                let depth = parts
                    .iter()
                    .flatten()
                    .map(|(gid, _)| {
                        let id = gid.to_u32() as usize;
                        if id >= num_glyphs as usize { counts.get(id - num_glyphs as usize).map_or(0, |c| c.2) } else { existing_depth - 1 }
                    })
                    .max()
                    .unwrap_or(0)
                    .saturating_add(1);
                out.max_composite_points = out.max_composite_points.max(pts.min(u16::MAX as usize) as u16);
                out.max_composite_contours = out.max_composite_contours.max(cts.min(u16::MAX as usize) as u16);
                out.max_component_elements = out.max_component_elements.max(comps.len() as u16);
                out.max_component_depth = out.max_component_depth.max(depth);
                out.composites += 1;
                counts.push((pts, cts, depth));
                Some(Glyph::Composite(cg))
            }
            _ => {
                out.max_points = out.max_points.max(pts.min(u16::MAX as usize) as u16);
                out.max_contours = out.max_contours.max(cts.min(u16::MAX as usize) as u16);
                counts.push((pts, cts, 0));
                None
            }
        };
        out.written.push(match (&glyph, at_masters[k].take()) {
            (_, None) => Written::Static,
            (None, Some(points)) => Written::Simple(points),
            (Some(_), Some(_)) => return Err(format!("glyph {}: a glyph with masters planned as a composite", g.gid().to_u32())),
        });
        match glyph {
            Some(glyph) => data.extend_from_slice(&glyph_bytes(g, &glyph)?),
            None => match &prep.simple {
                Some(bytes) => data.extend_from_slice(bytes),
                None => data.extend_from_slice(&simple_bytes(g, &rounded(g.outline.elements()))?),
            },
        }
        while data.len() % 4 != 0 {
            data.push(0);
        }
        // loca entry k+1 is the end of glyph k.
        offsets.push(data.len() as u32);
        out.bboxes.push(bbox);
    }
    out.loca = offsets.iter().flat_map(|o| o.to_be_bytes()).collect();
    out.glyf = data;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounding_leaves_out_zero_length_lines() {
        let mut p = BezPath::new();
        p.move_to((0.2, 0.0));
        p.line_to((100.0, 0.0));
        p.line_to((100.3, 0.1)); // rounds onto the current point
        p.line_to((100.0, 100.0));
        p.curve_to((50.0, 120.0), (10.0, 80.0), (0.4, 50.0));
        p.line_to((0.0, 50.3)); // rounds onto the current point
        p.close_path();
        let got: Vec<kurbo::PathEl> = rounded(p.elements().iter().copied()).elements().to_vec();
        use kurbo::PathEl::*;
        let pt = kurbo::Point::new;
        assert_eq!(got, [MoveTo(pt(0.0, 0.0)), LineTo(pt(100.0, 0.0)), LineTo(pt(100.0, 100.0)), CurveTo(pt(50.0, 120.0), pt(10.0, 80.0), pt(0.0, 50.0)), ClosePath]);
    }
}

//! Variable fonts: the new glyphs at each master of a glyf + gvar font's design space.
//!
//! Stage `vary` comes after `compose` and before `write`. Composition decides at the font's
//! default location which parts, which harvested forms (their source characters) and, through
//! the self-check, which placement each new glyph has. Here each glyph gets an outline at every
//! master (`font::design`: the peaks of the font's own regions and, on one axis, its named
//! instances), point for point like the default's; the writer turns them into `gvar` deltas.
//!
//! **Placed at the master, with the default's forms.** At each master the same plan is composed
//! again on the font as drawn there (`SourceFont::at_location`, through
//! `Pipeline::add_masters`): the harvest placer takes the forms the default chose
//! (`place::harvest::Prescribed`) and fits them where the master's own candidates put them; CAR
//! and the geometric placer place the parts as drawn there; stroke compensation is measured on
//! the parts there. A glyph's master is that composition where it has the default's forms and
//! points. Why not one placement for the whole design space: the harvest's fit moves with the
//! weight (heavier strokes widen the parts' boxes, a slot's candidates change), and a fixed
//! placement made the completed font's Regular instance agree with completing the Regular
//! instance itself at 0.80 mean IoU on the fixture, against 0.94 now (docs/results.md). Why not
//! choose forms again per master: another form has other points, and no deltas relate them.
//!
//! **Otherwise, the default's placement.** Where the master's composition has other forms or
//! points (its self-check kept another placement, or a form is not harvested there), the glyph
//! is drawn with the default's affines from its parts as drawn at the master: an affine is
//! linear, so a part's own variation moves with it — where the default's part is `A·q + t`, the
//! master's is `A·(q + d) + t`, the part's deltas transformed by the placement's linear part.
//! Stroke compensation is applied per master there too, and harvested forms are cut from their
//! source character at the master (the same contours).

use std::collections::HashMap;
use std::sync::Arc;

use kurbo::{Affine, BezPath, PathEl};
use read_fonts::types::F2Dot14;
use skrifa::GlyphId;

use crate::compose::{self, ComposeOptions, ComposedGlyph, Outline, StrokeStats};
use crate::error::{Error, Result};
use crate::font::SourceFont;
pub use crate::font::design::{Axis, DesignSpace, Region};
use crate::plan::{Plan, Source};

/// How the masters of a completion were drawn.
#[derive(Debug, Default, Clone, Copy, serde::Serialize)]
pub struct MasterCounts {
    /// Glyph masters taken from the composition at the master (placed there).
    pub placed_at_master: usize,
    /// Glyph masters drawn with the default's placement (the master's composition chose other
    /// forms or drew other points).
    pub default_placement: usize,
}

/// Stores each composed glyph's outline at every master of `space` in
/// [`ComposedGlyph::masters`], point for point like `outline` (module docs): from `run_at(m)`,
/// the same plan composed at master `m` (one glyph per plan item), where that glyph has the same
/// parts drawn from the same sources and the same points; otherwise drawn again with the
/// default's placement. One master at a time: a master's composition is dropped once its
/// outlines are taken. `glyphs` (and the runs) are in the frame of `slant` (the font's for a
/// completion, 0 upright for eval), one per plan item.
pub fn add_masters(
    font: &SourceFont,
    space: &DesignSpace,
    plan: &Plan,
    glyphs: &mut [ComposedGlyph],
    run_at: &mut dyn FnMut(&[F2Dot14]) -> Result<Vec<ComposedGlyph>>,
    opts: &ComposeOptions,
    slant: f64,
) -> Result<MasterCounts> {
    let mut counts = MasterCounts::default();
    if space.regions.is_empty() || glyphs.is_empty() {
        return Ok(counts);
    }
    if glyphs.len() != plan.items.len() {
        return Err(Error::Internal("add_masters: one glyph per plan item expected".into()));
    }
    let forms = FormSources::find(font, glyphs)?;
    for g in glyphs.iter_mut() {
        g.masters = Vec::with_capacity(space.regions.len());
    }
    for coords in space.masters() {
        let run = run_at(&coords)?;
        if run.len() != glyphs.len() {
            return Err(Error::Internal("a master's composition does not match the plan".into()));
        }
        // The master's own glyph where it has the default's forms and points; the others (and
        // the intermediates they are built on) drawn with the default's placement.
        let own: Vec<bool> = glyphs.iter().zip(&run).map(|(g, at)| at.harvested_from == g.harvested_from && g.outline.same_elements(&at.outline)).collect();
        let mut need: Vec<bool> = own.iter().map(|o| !o).collect();
        loop {
            let mut more = false;
            for i in 0..need.len() {
                if need[i] {
                    for p in &plan.items[i].parts {
                        if let Source::Planned(j) = p.source
                            && !need[j]
                        {
                            need[j] = true;
                            more = true;
                        }
                    }
                }
            }
            if !more {
                break;
            }
        }
        let mut fixed = draw_at(font, &coords, plan, glyphs, &forms, opts, slant, &need)?;
        for (((g, at), fixed), own) in glyphs.iter_mut().zip(run).zip(fixed.iter_mut()).zip(own) {
            let m = if own {
                counts.placed_at_master += 1;
                at.outline
            } else {
                counts.default_placement += 1;
                std::mem::take(fixed)
            };
            if !g.outline.same_elements(&m) {
                return Err(Error::Internal(format!("plan item {}: a master's outline does not match the default's points", g.item)));
            }
            g.masters.push(m.master_points());
        }
    }
    Ok(counts)
}

/// Where each harvested form comes from: the source glyph and the indices of its contours (a
/// form is a group of its source character's contours, kept exactly as drawn).
struct FormSources(HashMap<usize, (GlyphId, Vec<usize>)>);

impl FormSources {
    fn find(font: &SourceFont, glyphs: &[ComposedGlyph]) -> Result<FormSources> {
        let cmap = font.cmap();
        let mut out = HashMap::new();
        let mut sources: HashMap<GlyphId, Vec<BezPath>> = HashMap::new();
        for g in glyphs {
            for (form, from) in g.forms.iter().zip(&g.harvested_from) {
                let Some(form) = form else { continue };
                if out.contains_key(&(Arc::as_ptr(form) as usize)) {
                    continue;
                }
                let gid = from.and_then(|c| cmap.get(&(c as u32)).copied()).ok_or_else(|| Error::Internal("a harvested form without its source character".into()))?;
                let contours = match sources.get(&gid) {
                    Some(c) => c,
                    None => {
                        let c = contours_of(&font.outline(gid)?);
                        sources.entry(gid).or_insert(c)
                    }
                };
                let mut idx = Vec::new();
                for c in contours_of(form) {
                    let k = contours.iter().position(|s| s.elements() == c.elements()).ok_or_else(|| {
                        Error::Internal(format!("a form harvested from {} is not made of its contours", from.map_or('?', |c| c)))
                    })?;
                    idx.push(k);
                }
                out.insert(Arc::as_ptr(form) as usize, (gid, idx));
            }
        }
        Ok(FormSources(out))
    }
}

/// A path's contours, each from its move to its close.
fn contours_of(p: &BezPath) -> Vec<BezPath> {
    let mut out: Vec<BezPath> = Vec::new();
    for el in p.elements() {
        if matches!(el, PathEl::MoveTo(_)) || out.is_empty() {
            out.push(BezPath::new());
        }
        if let Some(last) = out.last_mut() {
            last.push(*el);
        }
    }
    out
}

/// The plan items marked in `need` (closed under their intermediate parts) composed at `coords`
/// with the default's placement (module docs), in the frame of `slant`; one outline per item,
/// empty for the others.
#[allow(clippy::too_many_arguments)]
fn draw_at(font: &SourceFont, coords: &[F2Dot14], plan: &Plan, glyphs: &[ComposedGlyph], forms: &FormSources, opts: &ComposeOptions, slant: f64, need: &[bool]) -> Result<Vec<Outline>> {
    use rayon::prelude::*;
    let em = font.em_box();
    let shear = Affine::new([1.0, 0.0, slant, 1.0, 0.0, 0.0]);
    let unshear = shear.inverse();
    let n = plan.items.len();
    let mut upright: Vec<Option<BezPath>> = vec![None; n];
    // How much of each item's parts' counters stroke compensation filled there, as in
    // `compose` (`StrokeStats::filled`): where a glyph built on it may go on.
    let mut filled: Vec<[f64; 2]> = vec![[0.0; 2]; n];
    // The existing parts at this master, each drawn once.
    let needed = || plan.items.iter().zip(need).filter(|(_, n)| **n).map(|(i, _)| i);
    let form_sources = glyphs.iter().zip(need).filter(|(_, n)| **n).flat_map(|(g, _)| g.forms.iter().flatten()).filter_map(|f| forms.0.get(&(Arc::as_ptr(f) as usize)).map(|(g, _)| *g));
    let mut wanted: Vec<GlyphId> = needed()
        .flat_map(|i| i.parts.iter())
        .filter_map(|p| match p.source {
            Source::Existing(g) => Some(g),
            Source::Planned(_) | Source::Cut(_) => None,
        })
        .chain(form_sources)
        .collect();
    wanted.sort_unstable();
    wanted.dedup();
    let drawn: HashMap<GlyphId, BezPath> = wanted
        .into_par_iter()
        .map(|g| font.outline_at(g, coords).map(|o| (g, o)))
        .collect::<Result<_>>()?;
    let stats = |o: &BezPath| if opts.stroke_compensation != 0.0 { StrokeStats::of(o, em) } else { StrokeStats::default() };
    let existing_stats: HashMap<GlyphId, StrokeStats> = drawn.par_iter().map(|(g, o)| (*g, stats(o))).collect();
    let max_depth = plan.items.iter().map(|i| i.depth).max().unwrap_or(0);
    for depth in 1..=max_depth {
        let wave: Vec<usize> = (0..n).filter(|&i| plan.items[i].depth == depth && need[i]).collect();
        let done: Vec<(usize, Result<(BezPath, [f64; 2])>)> = wave
            .par_iter()
            .map(|&i| {
                let g = &glyphs[i];
                let r = (|| {
                    let mut all = BezPath::new();
                    let mut most = [0.0f64; 2];
                    for (k, src) in plan.items[i].parts.iter().enumerate() {
                        // The default's transforms are in the font's frame: back to upright.
                        let t = unshear * g.transforms[k] * shear;
                        let placed = if let Some(Some(form)) = g.forms.get(k) {
                            let (gid, idx) = forms.0.get(&(Arc::as_ptr(form) as usize)).ok_or_else(|| Error::Internal("form without a source".into()))?;
                            let cs = contours_of(&drawn[gid]);
                            let mut f = BezPath::new();
                            for &c in idx {
                                let c = cs.get(c).ok_or_else(|| Error::Internal("a master has fewer contours than the default".into()))?;
                                f.extend(c.elements().iter().copied());
                            }
                            compose::transform_path(&f, t)
                        } else {
                            let (own, st) = match src.source {
                                Source::Existing(gid) => (&drawn[&gid], existing_stats[&gid]),
                                Source::Planned(j) => {
                                    let o = upright[j].as_ref().ok_or_else(|| Error::Internal(format!("plan order broken at item {i}")))?;
                                    (o, StrokeStats { filled: filled[j], ..stats(o) })
                                }
                                // The pipeline plans no cut parts for a variable font (a cut
                                // of the default has no masters).
                                Source::Cut(k) => return Err(Error::Internal(format!("cut part {} at a master", k.0))),
                            };
                            let (placed, w) = compose::place_part(own, t, st, opts.stroke_compensation);
                            most = [0, 1].map(|a| most[a].max(w.filled[a]));
                            placed
                        };
                        all.extend(placed.elements().iter().copied());
                    }
                    Ok((all, most))
                })();
                (i, r)
            })
            .collect();
        for (i, r) in done {
            let (path, most) = r?;
            upright[i] = Some(path);
            filled[i] = most;
        }
    }
    Ok(upright
        .into_iter()
        .map(|p| {
            let mut o = Outline::from_path(&p.unwrap_or_default());
            if slant != 0.0 {
                o.apply_affine(shear);
            }
            o
        })
        .collect())
}

/// A composed glyph at normalised `coords`: its default outline plus each region's deltas
/// (unrounded, from [`DesignSpace::solve`]) scaled by the region's scalar there. For eval and
/// proofs at a location; `None` when the glyph has no masters.
pub fn instance(space: &DesignSpace, g: &ComposedGlyph, coords: &[f32]) -> Result<Option<BezPath>> {
    if g.masters.is_empty() {
        return Ok(None);
    }
    let default: Vec<(f64, f64)> = g.outline.points().iter().map(|p| (p.x, p.y)).collect();
    let masters: Vec<Vec<(f64, f64)>> = g.masters.iter().map(|m| m.0.iter().map(|p| (p[0] as f64, p[1] as f64)).collect()).collect();
    let deltas = space.solve(&default, &masters)?;
    let mut out = default;
    for (r, d) in space.regions.iter().zip(&deltas) {
        let s = DesignSpace::scalar(r, coords) as f64;
        if s != 0.0 {
            for (o, d) in out.iter_mut().zip(d) {
                o.0 += s * d.0;
                o.1 += s * d.1;
            }
        }
    }
    let at = compose::MasterPoints(out.iter().map(|&(x, y)| [x as f32, y as f32]).collect());
    Ok(Some(g.outline.with_points(&at).to_path()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tents_and_their_solution() {
        let space = DesignSpace { axes: vec![], font_regions: vec![], regions: vec![vec![(0.0, 1.0, 1.0)], vec![(0.0, 0.5, 1.0)]], positions: None };
        assert_eq!(DesignSpace::scalar(&space.regions[0], &[0.5]), 0.5);
        assert_eq!(DesignSpace::scalar(&space.regions[1], &[0.25]), 0.5);
        assert_eq!(DesignSpace::scalar(&space.regions[1], &[1.0]), 0.0);
        assert_eq!(DesignSpace::scalar(&space.regions[0], &[-0.5]), 0.0);
        // Masters at 1.0 (x = 10) and 0.5 (x = 7): deltas 10 for the first region, 7 − 5 = 2 for
        // the intermediate one (the first contributes 5 at 0.5).
        let d = space.solve(&[(0.0, 0.0)], &[vec![(10.0, 0.0)], vec![(7.0, 1.0)]]).unwrap();
        assert!((d[0][0].0 - 10.0).abs() < 1e-9 && (d[1][0].0 - 2.0).abs() < 1e-9 && (d[1][0].1 - 1.0).abs() < 1e-9);
    }
}

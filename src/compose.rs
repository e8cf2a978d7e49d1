//! Composition: run the placer over the plan, wave by wave, and transform the parts' outlines.
//!
//! Items of the same dependency depth form one wave and go to the placer as one batch; a wave's
//! composed outlines are the parts of later waves (generated characters become components).
//!
//! **Stroke weight.** An affine that shrinks a part thins its strokes by the same factor, but a
//! designer keeps the weight: 木 squeezed to the left of 椰 is drawn narrower, not lighter. After
//! the placer's affine, each moved part is made heavier by `k · (1 − s) · w` along each axis
//! ([`embolden`]), `s` the affine's scale along that axis, `w` the part's stroke width
//! ([`stroke_width`]) and `k` = [`ComposeOptions::stroke_compensation`] (0.75 by default, chosen on
//! the development fonts: docs/results.md, "Stroke compensation") — but never more than 30 % of
//! the part's moved counters along that axis ([`counters`]), so a part squeezed hard keeps its
//! counters open rather than its full weight; 30 % in all, for a part nested in parts that were
//! emboldened where they were built ([`StrokeStats::filled`]). Harvested positional forms are
//! drawn at their weight already and are left alone. An emboldened part is no longer an affine
//! copy of its glyph, so its character is written as a simple glyph, not a composite; `0`
//! keeps pure affine copies (and composites).
//!
//! **Self-check.** Given a reference placer, every glyph is scored (`crate::check`) against the
//! reference's placement of the same parts. A glyph whose parts lie on each other is composed
//! again with the placer's own fallback placement (handed over in `Placed::reference`), which is
//! kept when its parts overlap less.

use std::collections::HashMap;
use std::sync::Arc;

use kurbo::{Affine, BezPath, Rect, Shape};
use rayon::prelude::*;
use skrifa::GlyphId;

use crate::check::{self, Check, CheckPart};
use crate::error::{Error, Result};
use crate::font::SourceFont;
use crate::layout::Layout;
use crate::place::{Part, PlaceRequest, Placed, Placer};
use crate::plan::{CutPart, Plan, Skipped, Source};

/// A composed glyph's outline as it is kept until the font is written: one verb byte per path
/// element and the element's points. A completion holds every new glyph's outline at once, and
/// kurbo's `PathEl` takes 56 bytes whatever its kind (a quadratic element takes 33 here, a line
/// 17): on a full LXGW WenKai completion these outlines were the largest share of the peak
/// memory (docs/bench.md). Converting to and from a `BezPath` is exact.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Outline {
    verbs: Vec<u8>,
    points: Vec<kurbo::Point>,
}

impl Outline {
    const MOVE: u8 = 0;
    const LINE: u8 = 1;
    const QUAD: u8 = 2;
    const CUBIC: u8 = 3;
    const CLOSE: u8 = 4;

    /// The path's elements, allocated at their size.
    pub fn from_path(path: &BezPath) -> Outline {
        Outline::concat(std::slice::from_ref(path))
    }

    /// The paths' elements one after the other (a composed glyph's parts), allocated at their size.
    pub fn concat(paths: &[BezPath]) -> Outline {
        use kurbo::PathEl::*;
        let els = || paths.iter().flat_map(|p| p.elements());
        let n: usize = els().map(|e| match e {
            MoveTo(_) | LineTo(_) => 1,
            QuadTo(..) => 2,
            CurveTo(..) => 3,
            ClosePath => 0,
        }).sum();
        let mut o = Outline { verbs: Vec::with_capacity(els().count()), points: Vec::with_capacity(n) };
        for e in els() {
            match *e {
                MoveTo(a) => o.push(Self::MOVE, &[a]),
                LineTo(a) => o.push(Self::LINE, &[a]),
                QuadTo(a, b) => o.push(Self::QUAD, &[a, b]),
                CurveTo(a, b, c) => o.push(Self::CUBIC, &[a, b, c]),
                ClosePath => o.push(Self::CLOSE, &[]),
            }
        }
        o
    }

    fn push(&mut self, verb: u8, points: &[kurbo::Point]) {
        self.verbs.push(verb);
        self.points.extend_from_slice(points);
    }

    /// The path elements it was made from, in order.
    pub fn elements(&self) -> impl Iterator<Item = kurbo::PathEl> + '_ {
        use kurbo::PathEl::*;
        let mut p = self.points.iter().copied();
        self.verbs.iter().map(move |&v| {
            let mut next = || p.next().unwrap_or_default();
            match v {
                Self::MOVE => MoveTo(next()),
                Self::LINE => LineTo(next()),
                Self::QUAD => QuadTo(next(), next()),
                Self::CUBIC => CurveTo(next(), next(), next()),
                _ => ClosePath,
            }
        })
    }

    /// The outline as a path (the elements it was made from).
    pub fn to_path(&self) -> BezPath {
        let mut els = Vec::with_capacity(self.verbs.len());
        els.extend(self.elements());
        BezPath::from_vec(els)
    }

    /// No elements (a glyph without ink).
    pub fn is_empty(&self) -> bool {
        self.verbs.is_empty()
    }

    /// The path's bounding box: `Shape::bounding_box` of [`Outline::to_path`], the same union of
    /// its segments' boxes, without building the path.
    pub fn bounding_box(&self) -> Rect {
        use kurbo::ParamCurveExtrema;
        kurbo::segments(self.elements()).map(|s| ParamCurveExtrema::bounding_box(&s)).reduce(|a, b| a.union(b)).unwrap_or_default()
    }

    /// Every point moved by `a` (as `BezPath::apply_affine`).
    pub fn apply_affine(&mut self, a: Affine) {
        for p in &mut self.points {
            *p = a * *p;
        }
    }
}

/// A glyph's points at one master of a variable font, in the order of its `outline`'s points
/// (which give the elements): a completion holds one per master for every new glyph, and f32
/// keeps font units to far under a hundredth.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MasterPoints(pub Vec<[f32; 2]>);

impl Outline {
    /// Every point of the outline, in order (control points included).
    pub fn points(&self) -> &[kurbo::Point] {
        &self.points
    }

    /// The outline's points, for a master ([`MasterPoints`]).
    pub fn master_points(&self) -> MasterPoints {
        MasterPoints(self.points.iter().map(|p| [p.x as f32, p.y as f32]).collect())
    }

    /// The same elements through the points of `m` (one of this outline's masters).
    pub fn with_points(&self, m: &MasterPoints) -> Outline {
        Outline { verbs: self.verbs.clone(), points: m.0.iter().map(|p| kurbo::Point::new(p[0] as f64, p[1] as f64)).collect() }
    }

    /// Whether `other` has the same elements (verbs and so point counts).
    pub fn same_elements(&self, other: &Outline) -> bool {
        self.verbs == other.verbs
    }
}

/// A composed glyph, ready for the writer.
#[derive(Debug, Clone)]
pub struct ComposedGlyph {
    /// Index of the plan item.
    pub item: usize,
    /// Glyph id in the output font (numGlyphs of the source + rank among the plan's encoded
    /// items), `None` for an unencoded intermediate: intermediates are composed (later items are
    /// placed with their outlines) but cost no glyph, since the items that use them reference
    /// their parts directly.
    pub gid: Option<GlyphId>,
    /// The whole outline in font units (parts transformed and concatenated), stored compactly
    /// ([`Outline::to_path`] gives the path).
    pub outline: Outline,
    /// The glyphs the outline is made of and where they went: one per part, with intermediates
    /// expanded into their own parts (affines composed), so every id here is a glyph of the output.
    pub components: Vec<(GlyphId, Affine)>,
    /// The placer's affine for each part, in plan order (before intermediates are expanded).
    pub transforms: Vec<Affine>,
    /// For each part, the character its outline was harvested from, when the placer replaced it.
    pub harvested_from: Vec<Option<char>>,
    /// The outline as affine copies of glyphs and of harvested forms, exactly (intermediates
    /// expanded, as in `components`); `None` when a part was emboldened (no longer an affine copy
    /// of anything). All glyphs: a TrueType composite can be written ([`ComposedGlyph::composable`]);
    /// with forms, only where the writer gives each form a glyph of its own (`--compact`).
    pub exact: Option<Vec<(Drawn, Affine)>>,
    /// The self-check of the glyph (`crate::check`), when composition was given a reference placer.
    pub check: Option<Check>,
    /// For each part, the harvested form drawn in its place (upright, as the placer gave it),
    /// `None` where the part's own outline was drawn. `crate::vary` cuts the same form at
    /// each master.
    pub forms: Vec<Option<Arc<BezPath>>>,
    /// A variable font's new glyph at each master of its design space (`crate::vary`), point
    /// for point like `outline`; empty for a static font.
    pub masters: Vec<MasterPoints>,
    /// The smallest size any of its parts is drawn at, as the square root of its ink box's area
    /// over the part's own outline's ([`part_size`]), and of any intermediate's parts where that
    /// was composed (1 for a glyph of no plan item). Below [`MIN_PART_SIZE`] the part cannot be
    /// read ([`leave_out_illegible`]).
    pub smallest_part: f64,
    /// The largest share of one part's ink that another part covers (the self-check's overlap),
    /// in this glyph or in any intermediate it is built on where that was composed: a part whose
    /// own parts lie on each other is drawn so in every character built on it. 0 without a
    /// self-check. Over [`MAX_OVERLAP`] the parts cannot be read ([`leave_out_illegible`]).
    pub most_overlap: f64,
    /// The parts' overlap where the glyph is an enclosure around an outer part composed in this
    /// run (no designer drew its room), in this glyph or in any intermediate it is built on where
    /// that was composed; 0 otherwise. Over [`MAX_COMPOSED_OUTER_OVERLAP`] the inner part lies
    /// on the outer part's strokes ([`leave_out_illegible`]).
    pub composed_outer_overlap: f64,
    /// The share of its parts' counters (as the font draws them) that stroke compensation has
    /// filled, along x and y, the most of any part at any level of composition: where a glyph
    /// built on this one may go on ([`place_part`]).
    pub counters_filled: [f64; 2],
}

impl ComposedGlyph {
    /// A part is drawn too small to read ([`MIN_PART_SIZE`]) or parts lie on each other
    /// ([`MAX_OVERLAP`]): completion leaves the character out ([`leave_out_illegible`]), and
    /// `eval` does not build it either.
    pub fn illegible(&self) -> bool {
        self.illegible_why().is_some()
    }

    /// Why the glyph cannot be read ([`ComposedGlyph::illegible`]), as `--report` gives it.
    pub fn illegible_why(&self) -> Option<String> {
        if self.smallest_part < MIN_PART_SIZE {
            Some(format!("a part drawn at {:.0} % of its size, too small to read (under {:.0} %)", 100.0 * self.smallest_part, 100.0 * MIN_PART_SIZE))
        } else if self.most_overlap > MAX_OVERLAP {
            Some(format!("parts lie on each other: {:.0} % of a part's ink under another (over {:.0} %)", 100.0 * self.most_overlap, 100.0 * MAX_OVERLAP))
        } else if self.composed_outer_overlap > MAX_COMPOSED_OUTER_OVERLAP {
            Some(format!(
                "parts lie on each other around an outer part composed here, whose room no glyph of the font shows: {:.0} % of a part's ink under another (over {:.0} %)",
                100.0 * self.composed_outer_overlap,
                100.0 * MAX_COMPOSED_OUTER_OVERLAP
            ))
        } else {
            None
        }
    }

    /// The output glyph id of an encoded item (glyph 0 for an intermediate, which is never written).
    pub fn gid(&self) -> GlyphId {
        self.gid.unwrap_or(GlyphId::NOTDEF)
    }

    /// Whether `components` describe the outline exactly: a TrueType composite of them can be
    /// written. False when the placer replaced a part's outline or a part was emboldened.
    pub fn composable(&self) -> bool {
        self.exact.as_ref().is_some_and(|e| e.iter().all(|(d, _)| matches!(d, Drawn::Glyph(_))))
    }

    /// A glyph at `gid` drawn with `outline` as it is, belonging to no plan item (`item` is
    /// `usize::MAX`): the writer's own glyphs (a companion font's space, a shared form), which it
    /// names and maps itself.
    pub(crate) fn standalone(gid: GlyphId, outline: BezPath) -> Self {
        ComposedGlyph {
            item: usize::MAX,
            gid: Some(gid),
            outline: Outline::from_path(&outline),
            components: Vec::new(),
            transforms: Vec::new(),
            harvested_from: Vec::new(),
            exact: None,
            check: None,
            forms: Vec::new(),
            masters: Vec::new(),
            smallest_part: 1.0,
            most_overlap: 0.0,
            composed_outer_overlap: 0.0,
            counters_filled: [0.0; 2],
        }
    }
}

/// What one piece of an exact composition ([`ComposedGlyph::exact`]) is an affine copy of.
#[derive(Debug, Clone)]
pub enum Drawn {
    /// A glyph of the output (a source glyph or a new character's).
    Glyph(GlyphId),
    /// A positional form harvested from another character (shared by every glyph that uses it:
    /// the same allocation, so its address identifies it).
    Form(Arc<BezPath>),
}

/// Output glyph id of every plan item: encoded items get `num_glyphs, num_glyphs + 1, …` in plan
/// order; intermediates get none.
pub(crate) fn output_gids(plan: &Plan, num_glyphs: u16) -> Vec<Option<GlyphId>> {
    let mut next = num_glyphs as u32;
    plan.items
        .iter()
        .map(|it| {
            it.target.map(|_| {
                next += 1;
                GlyphId::new(next - 1)
            })
        })
        .collect()
}

/// Progress callback: (items done, items total).
pub type Progress<'a> = &'a (dyn Fn(usize, usize) + Sync);

/// How parts are turned into the composed outline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ComposeOptions {
    /// Fraction of the stroke weight a shrunk part loses that is given back (module docs).
    pub stroke_compensation: f64,
}

/// The default stroke compensation (module docs).
pub const DEFAULT_STROKE_COMPENSATION: f64 = 0.75;

impl ComposeOptions {
    /// Options with this stroke compensation, checked (the CLI's `--stroke-compensation`).
    pub fn new(stroke_compensation: f64) -> Result<ComposeOptions> {
        if !(0.0..=2.0).contains(&stroke_compensation) {
            return Err(Error::Usage(format!("--stroke-compensation {stroke_compensation}: expected a value from 0 to 2")));
        }
        Ok(ComposeOptions { stroke_compensation })
    }
}

impl Default for ComposeOptions {
    fn default() -> Self {
        ComposeOptions { stroke_compensation: DEFAULT_STROKE_COMPENSATION }
    }
}

/// Emboldening below this (font units, total per axis) is not worth losing the composite.
const MIN_EMBOLDEN: f64 = 0.5;

/// Places and composes every item of the plan, with the default [`ComposeOptions`].
pub fn compose(font: &SourceFont, plan: &Plan, placer: &dyn Placer, em: Rect, progress: Progress<'_>) -> Result<Vec<ComposedGlyph>> {
    compose_with(font, plan, placer, None, em, &ComposeOptions::default(), progress)
}

/// Share of a moved part's counter that emboldening may fill. 0.5 before 2026-12-19: a dense part
/// squeezed hard (義 on top of 𧕶 ⿱義䖵) still closed into a dark band at 150 px; at 0.3 its
/// counters stay visible, and the development fonts' held-out figures are unchanged (Noto Serif
/// CJK SC and TW-Kai: the same shares over 2 % and 4 % of the em, IoU and chamfer within 0.001).
const MAX_COUNTER_FILL: f64 = 0.3;

/// How a part's weight was compensated ([`place_part`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Weight {
    /// The part was emboldened (no longer an affine copy of its outline).
    pub emboldened: bool,
    /// The share of its counters as first drawn (a glyph of the font, or a harvested form) that
    /// emboldening has filled, along x and y, through every level of composition
    /// ([`StrokeStats::filled`]).
    pub filled: [f64; 2],
}

/// The part moved by `t`, with its stroke weight compensated (module docs).
pub(crate) fn place_part(own: &BezPath, t: Affine, stats: StrokeStats, k: f64) -> (BezPath, Weight) {
    let moved = transform_path(own, t);
    let unchanged = Weight { emboldened: false, filled: stats.filled };
    if k == 0.0 {
        return (moved, unchanged);
    }
    let c = t.as_coeffs();
    let (sx, sy) = (c[0].hypot(c[1]), c[2].hypot(c[3]));
    // The weight given back, but at most 30 % of each (moved) counter as first drawn: a part
    // squeezed hard (貝貝 at the top of 嬰) keeps its counters open rather than its full weight.
    // A composed part was emboldened already where it was built, and its counters are what
    // that left (`filled` of the first ones): only the rest of the 30 % may go, or a dense part
    // nested a few levels down (鬯 in 𤓄 ⿰火⿱木⿱冖⿰鬯又) closes a little more at every level,
    // into a blot.
    let give = |s: f64, counter: f64, filled: f64| {
        let room = (MAX_COUNTER_FILL - filled).max(0.0) / (1.0 - filled).max(1e-6) * s * counter;
        let d = (k * (1.0 - s) * stats.width).min(room);
        (d, (filled + d * (1.0 - filled) / (s * counter)).clamp(0.0, MAX_COUNTER_FILL))
    };
    let [fx, fy] = stats.filled;
    let ((dx, fx), (dy, fy)) = (give(sx, stats.counter_x, fx), give(sy, stats.counter_y, fy));
    if !(dx.is_finite() && dy.is_finite()) || dx.abs().max(dy.abs()) < MIN_EMBOLDEN {
        return (moved, unchanged);
    }
    let filled = [fx, fy].map(|f| if f.is_finite() { f } else { 0.0 });
    (embolden(&moved, dx, dy), Weight { emboldened: true, filled })
}

/// Places and composes every item of the plan; with a `reference` placer, every glyph is also
/// self-checked against that placer's placement of the same parts (`crate::check`).
pub fn compose_with(font: &SourceFont, plan: &Plan, placer: &dyn Placer, reference: Option<&dyn Placer>, em: Rect, opts: &ComposeOptions, progress: Progress<'_>) -> Result<Vec<ComposedGlyph>> {
    let n = plan.items.len();
    let mut out: Vec<Option<ComposedGlyph>> = vec![None; n];
    // Existing parts: outline, bounding box, stroke statistics.
    let mut existing: HashMap<GlyphId, (BezPath, Rect, StrokeStats)> = HashMap::new();
    let stats = |o: &BezPath| if opts.stroke_compensation != 0.0 { StrokeStats::of(o, em) } else { StrokeStats::default() };
    let max_depth = plan.items.iter().map(|i| i.depth).max().unwrap_or(0);
    let gids = output_gids(plan, font.num_glyphs);
    let mut done = 0;
    for depth in 1..=max_depth {
        let wave: Vec<usize> = (0..n).filter(|&i| plan.items[i].depth == depth).collect();
        // Load the existing parts of this wave once (outline, box, stroke statistics; in parallel:
        // the statistics walk every part's outline).
        let mut missing: Vec<GlyphId> = wave
            .iter()
            .flat_map(|&i| plan.items[i].parts.iter())
            .filter_map(|p| match p.source {
                Source::Existing(g) if !existing.contains_key(&g) => Some(g),
                _ => None,
            })
            .collect();
        missing.sort_unstable();
        missing.dedup();
        type Loaded = (GlyphId, Result<(BezPath, Rect, StrokeStats)>);
        let loaded: Vec<Loaded> = missing
            .into_par_iter()
            .map(|g| {
                let r = font.outline(g).map(|o| {
                    let b = o.bounding_box();
                    let w = stats(&o);
                    (o, b, w)
                });
                (g, r)
            })
            .collect();
        for (g, r) in loaded {
            existing.insert(g, r?);
        }
        // Composed parts' bounding boxes and stroke statistics, computed once per wave.
        let mut planned: Vec<usize> = wave
            .iter()
            .flat_map(|&i| plan.items[i].parts.iter())
            .filter_map(|p| match p.source {
                Source::Planned(j) => Some(j),
                _ => None,
            })
            .collect();
        planned.sort_unstable();
        planned.dedup();
        // Their paths too, for this wave only (composed glyphs keep compact outlines).
        let planned_parts: HashMap<usize, (BezPath, Rect, StrokeStats)> = planned
            .into_par_iter()
            .filter_map(|j| {
                out[j].as_ref().map(|g| {
                    let path = g.outline.to_path();
                    let (b, w) = (path.bounding_box(), StrokeStats { filled: g.counters_filled, ..stats(&path) });
                    (j, (path, b, w))
                })
            })
            .collect();
        // Batches keep memory bounded and let the placer parallelise inside a batch.
        for chunk in wave.chunks(4096) {
            let requests: Vec<PlaceRequest<'_>> = chunk
                .iter()
                .map(|&i| {
                    let item = &plan.items[i];
                    let parts = item
                        .parts
                        .iter()
                        .map(|p| match p.source {
                            Source::Existing(g) => {
                                let (o, b, _) = &existing[&g];
                                Ok(Part { outline: o, bbox: *b, ch: p.ch })
                            }
                            Source::Planned(j) => {
                                let (o, b, _) = planned_parts.get(&j).ok_or_else(|| Error::Internal(format!("plan order broken at item {i}")))?;
                                Ok(Part { outline: o, bbox: *b, ch: p.ch })
                            }
                            Source::Cut(c) => {
                                let k = plan.cut_part(c).ok_or_else(|| Error::Internal(format!("cut part {} not in the plan", c.0)))?;
                                Ok(Part { outline: &k.outline, bbox: k.outline.bounding_box(), ch: p.ch })
                            }
                        })
                        .collect::<Result<Vec<_>>>()?;
                    Ok(PlaceRequest { layout: item.layout, parts, target: item.target })
                })
                .collect::<Result<Vec<_>>>()?;
            // A character drawn by its cut is not placed: it is where its source draws it, and
            // it is its own second opinion (the self-check finds nothing to disagree with).
            let cut: Vec<Option<&CutPart>> = chunk.iter().map(|&i| cut_item(plan, i)).collect();
            let asked: Vec<PlaceRequest<'_>> = requests.iter().zip(&cut).filter(|(_, k)| k.is_none()).map(|(r, _)| r.clone()).collect();
            let mut placed = if asked.is_empty() { Vec::new() } else { placer.place_forms(em, &asked)? };
            if placed.len() != asked.len() {
                return Err(Error::Internal(format!("placer '{}' returned {} placements for {} requests", placer.name(), placed.len(), asked.len())));
            }
            let mut placed = placed.drain(..);
            let transforms: Vec<Vec<Placed>> = cut
                .iter()
                .map(|k| match k {
                    Some(k) => vec![Placed { transform: Affine::IDENTITY, outline: Some(k.outline.clone()), from: Some(k.from), reference: Some(Affine::IDENTITY) }],
                    None => placed.next().unwrap_or_default(),
                })
                .collect();
            if transforms.iter().zip(&requests).any(|(ts, r)| ts.len() != r.parts.len()) {
                return Err(Error::Internal(format!("placer '{}' returned the wrong number of transforms", placer.name())));
            }
            // The self-check's second opinion for the same parts: the placer's own where it has
            // one for every part (the harvest placers' fallback, for the requests they asked it
            // about), else the reference placer's placement of every part's own outline, asked
            // for those requests only. Unchecked (no reference): nothing is gathered.
            let own: Vec<Option<Vec<Affine>>> = transforms.iter().map(|ts| ts.iter().map(|t| t.reference).collect()).collect();
            let references: Option<Vec<(Vec<Affine>, bool)>> = match reference {
                None => None,
                Some(r) => {
                    let ask: Vec<usize> = (0..own.len()).filter(|&k| own[k].is_none()).collect();
                    let sub: Vec<PlaceRequest<'_>> = ask.iter().map(|&k| requests[k].clone()).collect();
                    let mut refs = if sub.is_empty() { Vec::new() } else { r.place(em, &sub)? };
                    if !placements_fit(&refs, &sub) {
                        return Err(Error::Internal(format!("reference placer '{}' returned the wrong number of transforms", r.name())));
                    }
                    let mut asked = ask.into_iter().zip(refs.drain(..)).peekable();
                    let mut all = Vec::with_capacity(own.len());
                    for (k, o) in own.iter().enumerate() {
                        match o {
                            Some(o) => all.push((o.clone(), true)),
                            None => match asked.next_if(|(j, _)| *j == k) {
                                Some((_, t)) => all.push((t, false)),
                                None => return Err(Error::Internal("reference placements out of order".into())),
                            },
                        }
                    }
                    Some(all)
                }
            };
            // The parts of item `i` drawn with placements `ts`: (outlines, their weight: whether one
            // was emboldened, the most any part's counters are filled).
            let draw = |i: usize, req: &PlaceRequest<'_>, ts: &[Placed]| -> (Vec<BezPath>, Weight) {
                let mut weight = Weight::default();
                let mut drawn: Vec<BezPath> = Vec::with_capacity(ts.len());
                for ((p, t), src) in req.parts.iter().zip(ts).zip(&plan.items[i].parts) {
                    match &t.outline {
                        // A harvested positional form: drawn at its weight already.
                        Some(own) => drawn.push(transform_path(own, t.transform)),
                        None => {
                            let stats = match src.source {
                                Source::Existing(g) => existing[&g].2,
                                Source::Planned(j) => planned_parts[&j].2,
                                // Drawn as its cut, a form ([`cut_item`]).
                                Source::Cut(_) => StrokeStats::default(),
                            };
                            let (moved, w) = place_part(p.outline, t.transform, stats, opts.stroke_compensation);
                            weight.emboldened |= w.emboldened;
                            weight.filled = [0, 1].map(|a| weight.filled[a].max(w.filled[a]));
                            drawn.push(moved);
                        }
                    }
                }
                (drawn, weight)
            };
            let rebuilt = |i: usize, req: &PlaceRequest<'_>| -> f64 {
                plan.rebuilds.as_ref().map_or(0.0, |d| {
                    let chars: Vec<Option<char>> = plan.items[i].parts.iter().map(|p| p.ch).collect();
                    d.slot_error(req.layout, &chars)
                })
            };
            let figures = plan.rebuilds.as_ref().map_or_else(check::FontFigures::default, |d| d.figures);
            // Drawn and checked: (outlines, weight, placements, check).
            type Drawing = (Vec<BezPath>, Weight, Vec<Placed>, Option<Check>);
            let mut drawings: Vec<Drawing> = chunk
                .par_iter()
                .zip(requests.par_iter().zip(transforms.into_par_iter()))
                .enumerate()
                .map(|(k, (&i, (req, ts)))| {
                    let (drawn, weight) = draw(i, req, &ts);
                    let check = references.as_ref().map(|refs| {
                        let (second, by_fallback) = &refs[k];
                        let other: Vec<(&BezPath, Affine)> = req.parts.iter().zip(second).map(|(p, r)| (p.outline, *r)).collect();
                        check::check(em, req.layout, &check_parts(&drawn, &other, &ts), rebuilt(i, req), figures, *by_fallback)
                    });
                    (drawn, weight, ts, check)
                })
                .collect();
            // Each glyph `k` composed again with `alt` (another placement of the same parts); the
            // drawing is replaced when its parts overlap less by [`check::RETRY_MARGIN`].
            let keep_less_overlapping = |drawings: &mut [Drawing], alts: Vec<(usize, Vec<Placed>)>| {
                let current: &[Drawing] = drawings;
                let better: Vec<(usize, Option<Drawing>)> = alts
                    .into_par_iter()
                    .map(|(k, alt)| {
                        let (i, req) = (chunk[k], &requests[k]);
                        let (drawn, _, _, c) = &current[k];
                        let c = c.expect("checked");
                        let (alt_drawn, alt_bold) = draw(i, req, &alt);
                        let first: Vec<(&BezPath, Affine)> = drawn.iter().map(|d| (d, Affine::IDENTITY)).collect();
                        let a = check::check(em, req.layout, &check_parts(&alt_drawn, &first, &alt), rebuilt(i, req), figures, true);
                        (k, (a.overlap < c.overlap - check::RETRY_MARGIN).then_some((alt_drawn, alt_bold, alt, Some(a))))
                    })
                    .collect();
                for (k, b) in better {
                    if let Some(d) = b {
                        drawings[k] = d;
                    }
                }
            };
            // Parts lying on each other are a defect the check sees directly (unlike a
            // disagreement, which does not say which placement is off): the placer's fallback
            // placement is tried, and kept when its parts overlap less. Only the placer's own
            // fallback may replace its placement: `--placer geometric` stays geometric. The
            // fallback is asked about the glyphs whose placement it was not asked for already.
            if let (Some(fallback), true) = (placer.fallback(), references.is_some()) {
                let retry: Vec<usize> = (0..chunk.len()).filter(|&k| drawings[k].3.is_some_and(|c| c.overlap > check::RETRY_OVERLAP)).collect();
                if !retry.is_empty() {
                    let ask: Vec<usize> = retry.iter().copied().filter(|&k| own[k].is_none()).collect();
                    log::debug!("overlap retry: {} of {} glyphs, the fallback asked about {}", retry.len(), chunk.len(), ask.len());
                    let sub: Vec<PlaceRequest<'_>> = ask.iter().map(|&k| requests[k].clone()).collect();
                    let asked = if sub.is_empty() { Vec::new() } else { fallback.place(em, &sub)? };
                    if !placements_fit(&asked, &sub) {
                        return Err(Error::Internal(format!("fallback placer '{}' returned the wrong number of placements", fallback.name())));
                    }
                    let mut asked: HashMap<usize, Vec<Affine>> = ask.into_iter().zip(asked).collect();
                    let alts: Vec<(usize, Vec<Placed>)> = retry
                        .iter()
                        .map(|&k| {
                            let alt = own[k].clone().or_else(|| asked.remove(&k)).ok_or_else(|| Error::Internal("no fallback placement to retry with".into()))?;
                            Ok((k, alt.into_iter().map(Placed::from).collect()))
                        })
                        .collect::<Result<_>>()?;
                    keep_less_overlapping(&mut drawings, alts);
                    // A lower-left enclosure still lying on its outer part, when the font has fewer
                    // than `rebuild::MIN_REBUILDS` characters with that outer part there: the outer
                    // part is most often a left part whose last stroke runs under the right one (光
                    // 先 支 瓦 in 𣆥 ⿺光日, 𠒑 ⿺先元, 㲍 ⿺支毛), which no affine of the whole part
                    // draws. Placed side by side instead (the placer's ⿰ placement), both parts
                    // read; the font's own wrapping is kept where it has enough such characters
                    // (辶 鬼 風 虎). Chosen on the development fonts (docs/results.md, "Lower-left
                    // enclosures that are left parts").
                    let side: Vec<(usize, Layout)> = retry
                        .iter()
                        .filter_map(|&k| unwrapped(requests[k].layout).map(|l| (k, l)))
                        .filter(|&(k, _)| drawings[k].3.is_some_and(|c| c.overlap > check::RETRY_OVERLAP))
                        .filter(|&(k, _)| match (plan.rebuilds.as_ref(), plan.items[chunk[k]].parts[0].ch) {
                            (Some(d), Some(outer)) if d.judged => !d.rebuilt.contains_key(&(requests[k].layout, 0, outer)),
                            _ => false, // nothing says how often the font wraps this part
                        })
                        .collect();
                    if !side.is_empty() {
                        let sub: Vec<PlaceRequest<'_>> = side.iter().map(|&(k, layout)| PlaceRequest { layout, ..requests[k].clone() }).collect();
                        let placed = placer.place_forms(em, &sub)?;
                        if !placements_fit(&placed, &sub) {
                            return Err(Error::Internal(format!("placer '{}' returned the wrong number of placements", placer.name())));
                        }
                        keep_less_overlapping(&mut drawings, side.into_iter().map(|(k, _)| k).zip(placed).collect());
                    }
                }
            }
            let composed: Vec<ComposedGlyph> = chunk
                .par_iter()
                .zip(drawings.into_par_iter())
                .map(|(&i, (drawn, weight, ts, check))| {
                    // Kept compactly until the font is written ([`Outline`]).
                    let outline = Outline::concat(&drawn);
                    // The glyphs each part is drawn from (intermediates expanded), and the exact
                    // composition: those glyphs, or the harvested form that replaced the part.
                    let mut components = Vec::with_capacity(ts.len());
                    let mut exact: Vec<(Drawn, Affine)> = Vec::with_capacity(ts.len());
                    let mut is_exact = !weight.emboldened;
                    for (p, t) in plan.items[i].parts.iter().zip(ts.iter()) {
                        let start = exact.len();
                        match p.source {
                            Source::Existing(g) => {
                                components.push((g, t.transform));
                                exact.push((Drawn::Glyph(g), t.transform));
                            }
                            Source::Planned(j) => match (gids[j], out[j].as_ref()) {
                                (Some(g), _) => {
                                    components.push((g, t.transform));
                                    exact.push((Drawn::Glyph(g), t.transform));
                                }
                                (None, Some(inter)) => {
                                    components.extend(inter.components.iter().map(|(g, t2)| (*g, t.transform * *t2)));
                                    match (&inter.exact, &t.outline) {
                                        (Some(ie), None) => exact.extend(ie.iter().map(|(d, t2)| (d.clone(), t.transform * *t2))),
                                        (None, None) => is_exact = false,
                                        (_, Some(_)) => {}
                                    }
                                }
                                (None, None) => {}
                            },
                            // Its cut, drawn as a form below.
                            Source::Cut(_) => {}
                        }
                        // A harvested form replaces the part, whatever it was made of.
                        if let Some(form) = &t.outline {
                            exact.truncate(start);
                            exact.push((Drawn::Form(form.clone()), t.transform));
                        }
                    }
                    let exact = is_exact.then_some(exact);
                    // How small each part is drawn against its own outline; an intermediate against
                    // its whole outline, and its own smallest part where it was composed (a speck
                    // in a part is one in the glyph; a part shrunk whole with it is not: the font
                    // draws 殼's 一 in its ⿱士冖一 small).
                    // A part drawn as a harvested form is the form, not its own composition: what
                    // that composition drew is not carried up (𢦏 ⿽戈十 composed onto itself does
                    // not matter where ⿹𢦏X takes 𢦏's form from 哉).
                    let composed = |k: usize| ts[k].outline.is_none();
                    let smallest_part = plan.items[i]
                        .parts
                        .iter()
                        .zip(&drawn)
                        .enumerate()
                        .map(|(k, (p, d))| match p.source {
                            Source::Existing(g) => part_size(existing[&g].1, d.bounding_box()),
                            Source::Planned(j) => {
                                let own = planned_parts.get(&j).map_or(1.0, |q| part_size(q.1, d.bounding_box()));
                                own.min(out[j].as_ref().filter(|_| composed(k)).map_or(1.0, |g| g.smallest_part))
                            }
                            Source::Cut(_) => 1.0,
                        })
                        .fold(1.0, f64::min);
                    // The parts' overlap, and any intermediate's where that was composed; parts
                    // that name strokes (犬 ⿽大丶) touch and cross by design and count only
                    // over their own bar.
                    let own_overlap = match check {
                        Some(c) if !plan.items[i].names_strokes() || c.overlap > MAX_STROKE_OVERLAP => c.overlap,
                        _ => 0.0,
                    };
                    // A figure of the intermediates this glyph is built on where they were composed.
                    let done = &out;
                    let carried = |figure: fn(&ComposedGlyph) -> f64| {
                        plan.items[i].parts.iter().enumerate().filter_map(move |(k, p)| match p.source {
                            Source::Planned(j) if composed(k) => done[j].as_ref().map(figure),
                            _ => None,
                        })
                    };
                    let most_overlap = carried(|g| g.most_overlap).fold(own_overlap, f64::max);
                    // An enclosure around a part composed here: its inner box is a placer's
                    // guess, not a room the designer drew ([`MAX_COMPOSED_OUTER_OVERLAP`]).
                    let item = &plan.items[i];
                    let composed_outer = match (item.layout, item.parts.first().map(|p| p.source)) {
                        // A harvested form of the outer part brings the room its source draws.
                        (Layout::Enclosed(_), _) if !composed(0) => false,
                        (Layout::Enclosed(e), Some(Source::Planned(j))) => !crate::plan::room_of_own_part(e, plan.items[j].layout, plan.items[j].parts.last().is_some_and(|p| matches!(p.source, Source::Existing(_)))),
                        _ => false,
                    };
                    let composed_outer_overlap = carried(|g| g.composed_outer_overlap).fold(if composed_outer { own_overlap } else { 0.0 }, f64::max);
                    ComposedGlyph { item: i, gid: gids[i], outline, components, transforms: ts.iter().map(|t| t.transform).collect(), harvested_from: ts.iter().map(|t| t.from).collect(), exact, check, forms: ts.iter().map(|t| t.outline.clone()).collect(), masters: Vec::new(), smallest_part, most_overlap, composed_outer_overlap, counters_filled: weight.filled }
                })
                .collect();
            drop(requests);
            for c in composed {
                let i = c.item;
                out[i] = Some(c);
            }
            done += chunk.len();
            progress(done, n);
        }
    }
    out.into_iter().enumerate().map(|(i, g)| g.ok_or_else(|| Error::Internal(format!("plan item {i} was never composed")))).collect()
}

/// The cut of plan item `i` when the item draws a part the font lacks by its cut
/// ([`crate::plan::CutPart`]: its one part is [`Source::Cut`]).
fn cut_item(plan: &Plan, i: usize) -> Option<&CutPart> {
    match plan.items[i].parts.as_slice() {
        [p] => match p.source {
            Source::Cut(c) => plan.cut_part(c),
            _ => None,
        },
        _ => None,
    }
}

/// Below this size ([`ComposedGlyph::smallest_part`]: the square root of a part's ink box area in
/// the glyph over its stand-alone outline's) a part is a speck: the glyph reads as its other
/// parts, another character. The development fonts' own characters never draw a part that
/// small: of the 34,050 parts of Noto Serif CJK SC's harvested compositions two are under 0.3
/// (毤's 毛 0.24, 䴠's 夭 0.30; the 0.1th percentile is 0.40), of TW-Kai's 37,807 none (smallest
/// 0.36, 0.1th percentile 0.43). Their full completions drew such parts in a handful of
/// enclosures and stacks (⿹弓口, ⿺大虫, ⿴井水: the inner part a dot). See docs/results.md,
/// "Parts too small to read".
pub const MIN_PART_SIZE: f64 = 0.3;

/// Over this share of one part's ink under another ([`ComposedGlyph::most_overlap`], measured by
/// the self-check after the overlap retry) the parts lie on each other and neither reads: the
/// glyph is a blot where the character should be. In the development fonts' full completions
/// (TW-Kai, Noto Serif CJK SC; 26,365 and 64,671 new glyphs) 60 and 132 glyphs were over 0.2,
/// nearly all of them visibly defective — enclosures with no harvested form of their outer part,
/// the inner part drawn over its strokes (TW-Kai's ⿵戊X and ⿶𤕰日, Noto Serif CJK SC's ⿸鹿X
/// from 䴠 and ⿺鬼X from 𩴾's cousins) — while between 0.1 and 0.2 most were parts that merely
/// touch or cross as the designer's do (⿹戈X, ⿳ stacks). Of their held-out characters, 5 of
/// 4,281 and 1 of 3,887 are over 0.2. See docs/results.md, "Parts lying on each other".
pub const MAX_OVERLAP: f64 = 0.2;

/// [`MAX_OVERLAP`] for a sequence whose parts name strokes (`PlanItem::names_strokes`): their
/// strokes touch and cross where the designer puts them (礻 ⿸⿹丅丿丨, 犬 ⿽大丶), so only a stroke
/// lying mostly under another part counts: it is not seen at all. 𦉯 ⿵网一's 一 lies 55 % (TW-Kai)
/// and 49 % (Noto Serif CJK SC) under 网's crossing strokes and the glyph reads as 网; TW-Kai's
/// 𠆱 ⿰亻⿽十丶 reads as 什, its dot under 十. In the development fonts' full completions this
/// leaves out 5 and 6 glyphs (an intermediate's overlap is carried up: ⿽大丶 with its dot under
/// 大 in 𣈌 and 𥆴), every one of them with a stroke hidden or crossed; no held-out character.
/// See docs/results.md, "A stroke under another part".
pub const MAX_STROKE_OVERLAP: f64 = 0.4;

/// [`MAX_OVERLAP`] for an enclosure whose outer part is composed in the same run (an
/// intermediate, or a new character: TW-Kai's 𢦏 of ⿹𢦏X, Noto Serif CJK SC's 𭤨 of ⿸𭤨X, ⿺⿱上乙攵).
/// No glyph of the font draws that part, so no harvested form says where its room is, and
/// the inner part is put where a placer guesses: where it overlaps the outer part at all, it
/// crosses its strokes (𢦏's long stroke through the inner part, which the font's own 載 哉 栽
/// keep below it). An upper-left enclosure around a stack whose bottom part the font has (屵
/// ⿱山厂, 𠩺 ⿱⿰未攵厂, 戸 ⿱一尸) is not held to it: the room is that part's, and AR PL KaitiM's
/// ⿸屵X, ⿸𠩺X and ⿸戸X read with their parts touching (`plan::room_of_own_part`); nor is an
/// outer part drawn as a form harvested from the font's own characters around it (𢦏 from 哉 栽
/// 裁: `HarvestPlacer::from_compositions_lacking`), which brings their room. A part the font lacks
/// drawn by its cut (`plan::CutPart`) where no such form was taken is held to it: its room is as
/// much a guess. The overlap retry
/// has already tried the fallback's placement, and the plan another sequence of the character
/// where it has one (⿰方⿱𠂉升 for ⿸𭤨升). In the development
/// fonts' full completions 35 (TW-Kai) and 25 (Noto Serif CJK SC) such glyphs were over 0.05,
/// every one opened with its inner part over the outer part's strokes (34 and 9 once the plan
/// takes the other sequences); those under it (23 and 18) read. See docs/results.md,
/// "Enclosures around a composed part".
pub const MAX_COMPOSED_OUTER_OVERLAP: f64 = 0.05;

/// The size a part is drawn at in a glyph (`drawn`: its ink box there) against its own outline's
/// ink box `own`: the square root of the ratio of their areas (1 when the outline has no area).
pub fn part_size(own: Rect, drawn: Rect) -> f64 {
    let a = own.width().abs() * own.height().abs();
    if a < 1e-9 {
        return 1.0;
    }
    (drawn.width().abs() * drawn.height().abs() / a).sqrt()
}

/// The check's view of one glyph: each part as drawn, as the other placement draws it, and
/// whether it is a harvested form.
fn check_parts<'a>(drawn: &'a [BezPath], other: &[(&'a BezPath, Affine)], ts: &[Placed]) -> Vec<CheckPart<'a>> {
    drawn.iter().zip(other).zip(ts).map(|((d, &(o, moved)), t)| CheckPart { placed: d, reference: o, moved, harvested: t.outline.is_some() }).collect()
}

/// Whether a placer answered `asked` with one placement per part of every request.
fn placements_fit<T>(placed: &[Vec<T>], asked: &[PlaceRequest<'_>]) -> bool {
    placed.len() == asked.len() && placed.iter().zip(asked).all(|(ts, r)| ts.len() == r.parts.len())
}

/// The two-part layout an enclosure is placed as when its outer part is not an enclosing
/// component in this font (`compose_with`): ⿺ side by side. (⿸ and ⿹ stacked were tried: no
/// held-out character of the development fonts changed, and in TW-Kai's full completion the
/// 100 that did, ⿹𢦏X most, read as two stacked components rather than as their characters.)
fn unwrapped(layout: Layout) -> Option<Layout> {
    use crate::layout::Enclosure;
    match layout {
        Layout::Enclosed(Enclosure::LowerLeft) => Some(Layout::LeftRight),
        _ => None,
    }
}

/// Applies an affine to every control point (the outline stays exactly as drawn, only moved).
pub fn transform_path(path: &BezPath, t: Affine) -> BezPath {
    let mut p = path.clone();
    p.apply_affine(t);
    p
}

/// What stroke compensation needs to know of a part (in its own glyph's font units).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct StrokeStats {
    /// Stroke width ([`stroke_width`]).
    pub width: f64,
    /// Median counter (white run between two ink runs) along rows and along columns
    /// ([`counters`]); infinite where there is none.
    pub counter_x: f64,
    pub counter_y: f64,
    /// The share of the outline's counters as first drawn that emboldening has filled already,
    /// along x and y: 0 for a glyph of the font; for a composed part, the most of any of its
    /// parts ([`ComposedGlyph::counters_filled`]).
    pub filled: [f64; 2],
}

impl StrokeStats {
    /// The statistics of a glyph of the font (nothing filled).
    pub fn of(path: &BezPath, em: Rect) -> StrokeStats {
        let (counter_x, counter_y) = counters(path, em);
        StrokeStats { width: stroke_width(path), counter_x, counter_y, filled: [0.0; 2] }
    }
}

/// Scanlines per axis across the ink box for [`counters`].
const COUNTER_LINES: usize = 64;

/// The median white run between two ink runs along rows (x) and along columns (y), in font units:
/// the room between neighbouring strokes that emboldening eats. Exact on the flattened outline
/// (nonzero winding) at [`COUNTER_LINES`] scanlines per axis across the ink box; gaps under one
/// font unit (overlapping contours) do not count.
pub(crate) fn counters(path: &BezPath, em: Rect) -> (f64, f64) {
    let tolerance = (em.width().abs() / 1000.0).max(1e-3);
    let mut segs: Vec<(kurbo::Point, kurbo::Point)> = Vec::new();
    let (mut start, mut last) = (kurbo::Point::ZERO, kurbo::Point::ZERO);
    kurbo::flatten(path.iter(), tolerance, |el| match el {
        kurbo::PathEl::MoveTo(p) => {
            if last != start {
                segs.push((last, start));
            }
            start = p;
            last = p;
        }
        kurbo::PathEl::LineTo(p) => {
            segs.push((last, p));
            last = p;
        }
        kurbo::PathEl::ClosePath => {
            if last != start {
                segs.push((last, start));
            }
            last = start;
        }
        _ => {}
    });
    if last != start {
        segs.push((last, start));
    }
    let bbox = path.bounding_box();
    // Gaps along lines of constant `v` (v = y for rows); `coord` picks (along, across) of a point.
    let gaps_along = |coord: &dyn Fn(kurbo::Point) -> (f64, f64), lo: f64, hi: f64| -> Vec<f64> {
        let mut gaps = Vec::new();
        let mut cross: Vec<(f64, i32)> = Vec::new();
        for k in 0..COUNTER_LINES {
            let v = lo + (k as f64 + 0.5) / COUNTER_LINES as f64 * (hi - lo);
            cross.clear();
            for &(p, q) in &segs {
                let ((pu, pv), (qu, qv)) = (coord(p), coord(q));
                if (pv <= v) != (qv <= v) {
                    let u = pu + (v - pv) / (qv - pv) * (qu - pu);
                    cross.push((u, if qv > pv { 1 } else { -1 }));
                }
            }
            cross.sort_by(|a, b| a.0.total_cmp(&b.0));
            let (mut wind, mut ink_end) = (0, None::<f64>);
            for &(u, d) in &cross {
                let was = wind != 0;
                wind += d;
                match (was, wind != 0) {
                    (false, true) => {
                        if let Some(e) = ink_end
                            && u - e >= 1.0 {
                                gaps.push(u - e);
                            }
                    }
                    (true, false) => ink_end = Some(u),
                    _ => {}
                }
            }
        }
        gaps
    };
    let median = |mut g: Vec<f64>| {
        if g.is_empty() {
            return f64::INFINITY;
        }
        g.sort_by(f64::total_cmp);
        g[g.len() / 2]
    };
    let gx = median(gaps_along(&|p| (p.x, p.y), bbox.y0, bbox.y1));
    let gy = median(gaps_along(&|p| (p.y, p.x), bbox.x0, bbox.x1));
    (gx, gy)
}

/// Stroke weight of an outline, estimated as `2 · ink area / perimeter` (exact for a long stroke
/// of constant width: area = length · width, perimeter ≈ 2 · length).
pub fn stroke_width(path: &BezPath) -> f64 {
    // Accuracy relative to the outline's size: an absolute tolerance makes a hostile outline with
    // huge coordinates subdivide for minutes.
    let accuracy = (path.bounding_box().size().to_vec2().hypot() * 1e-3).max(0.1);
    let p = path.perimeter(accuracy);
    let w = if p > 0.0 { 2.0 * path.area().abs() / p } else { 0.0 };
    if w.is_finite() { w } else { 0.0 }
}

/// Makes an outline's strokes heavier by `dx` in x and `dy` in y (total, both sides; negative
/// thins), moving every point — control points too — along the bisector of its neighbours'
/// edge normals, away from the ink (FreeType's `FT_Outline_EmboldenXY`, without its translation,
/// so the ink box grows about its centre). The orientation of the whole outline (which side is
/// ink) comes from its signed area.
pub(crate) fn embolden(path: &BezPath, dx: f64, dy: f64) -> BezPath {
    use kurbo::{PathEl, Point, Vec2};
    if dx == 0.0 && dy == 0.0 {
        return path.clone();
    }
    // Contours as point lists with the element structure to rebuild them.
    let mut contours: Vec<(Vec<Point>, Vec<u8>)> = Vec::new();
    for el in path.elements() {
        match *el {
            PathEl::MoveTo(p) => contours.push((vec![p], vec![0])),
            PathEl::LineTo(p) => if let Some(c) = contours.last_mut() { c.0.push(p); c.1.push(1) },
            PathEl::QuadTo(a, p) => if let Some(c) = contours.last_mut() { c.0.extend([a, p]); c.1.push(2) },
            PathEl::CurveTo(a, b, p) => if let Some(c) = contours.last_mut() { c.0.extend([a, b, p]); c.1.push(3) },
            PathEl::ClosePath => if let Some(c) = contours.last_mut() { c.1.push(4) },
        }
    }
    let signed: f64 = contours
        .iter()
        .map(|(pts, _)| (0..pts.len()).map(|i| { let (a, b) = (pts[i], pts[(i + 1) % pts.len()]); a.x * b.y - b.x * a.y }).sum::<f64>())
        .sum();
    // y up: positive area = counter-clockwise outer contours (ink on the left of travel).
    let ccw = signed >= 0.0;
    let (hx, hy) = (dx / 2.0, dy / 2.0);
    let mut out = BezPath::new();
    for (pts, ops) in &contours {
        let n = pts.len();
        let mut moved = pts.clone();
        if n >= 3 {
            for i in 0..n {
                let cur = pts[i];
                // The nearest distinct neighbours.
                let prev = (1..n).map(|k| pts[(i + n - k) % n]).find(|p| (*p - cur).hypot() > 1e-9);
                let next = (1..n).map(|k| pts[(i + k) % n]).find(|p| (*p - cur).hypot() > 1e-9);
                let (Some(prev), Some(next)) = (prev, next) else { continue };
                let (vin, vout) = (cur - prev, next - cur);
                let (l_in, l_out) = (vin.hypot(), vout.hypot());
                let (vin, vout) = (vin / l_in, vout / l_out);
                let d = vin.dot(vout);
                if d <= -0.9375 {
                    continue; // a near-reversal: no stable bisector
                }
                let d = d + 1.0;
                let mut shift = Vec2::new(vin.y + vout.y, vin.x + vout.x);
                let mut q = vout.x * vin.y - vout.y * vin.x;
                if ccw { shift.y = -shift.y } else { shift.x = -shift.x; q = -q }
                let l = l_in.min(l_out);
                // Limit the shift where segments would collapse (FreeType's rule).
                let sx = if hx * q <= l * d { shift.x * hx / d } else { shift.x * l / q };
                let sy = if hy * q <= l * d { shift.y * hy / d } else { shift.y * l / q };
                moved[i] = cur + Vec2::new(sx, sy);
            }
        }
        let mut k = 0;
        for &op in ops {
            match op {
                0 => { out.move_to(moved[k]); k += 1 }
                1 => { out.line_to(moved[k]); k += 1 }
                2 => { out.quad_to(moved[k], moved[k + 1]); k += 2 }
                3 => { out.curve_to(moved[k], moved[k + 1], moved[k + 2]); k += 3 }
                _ => out.close_path(),
            }
        }
    }
    out
}

/// Puts an oblique design's slant back into composed glyphs (composition works upright:
/// [`SourceFont::outline`]): outlines sheared by `x += slant · y`, every affine conjugated
/// (`S·t·S⁻¹`, so that it applies to the glyphs as the font draws them), harvested forms sheared
/// (each once: shared forms stay shared). For the writer, the report and the proofs of a
/// completion; eval compares upright glyphs with upright truth and does not call it.
pub fn to_font_frame(glyphs: &mut [ComposedGlyph], slant: f64) {
    if slant == 0.0 {
        return;
    }
    let shear = Affine::new([1.0, 0.0, slant, 1.0, 0.0, 0.0]);
    let conj = |t: Affine| shear * t * shear.inverse();
    let mut forms: HashMap<*const BezPath, Arc<BezPath>> = HashMap::new();
    for g in glyphs.iter_mut() {
        g.outline.apply_affine(shear);
        g.components.iter_mut().for_each(|(_, t)| *t = conj(*t));
        g.transforms.iter_mut().for_each(|t| *t = conj(*t));
        for (d, t) in g.exact.iter_mut().flatten() {
            *t = conj(*t);
            if let Drawn::Form(f) = d {
                let sheared = forms.entry(Arc::as_ptr(f)).or_insert_with(|| Arc::new(transform_path(f, shear)));
                *f = sheared.clone();
            }
        }
    }
}

/// Leaves out of the font every new character whose glyph scores below `min` (`--min-score`):
/// its item becomes an unencoded intermediate (still composed, so characters built on it keep
/// their part, drawn inline), the remaining new glyphs are renumbered, and each left-out character
/// is added to the plan's skipped list with its score. Returns how many were left out.
pub fn leave_out_below(plan: &mut Plan, glyphs: &mut [ComposedGlyph], num_glyphs: u16, min: f64) -> usize {
    leave_out_where(plan, glyphs, num_glyphs, |g| g.check.filter(|k| k.score < min).map(|k| format!("self-check score {:.3} below --min-score {min}", k.score)))
}

/// Leaves out of the font every new character that cannot be read ([`ComposedGlyph::illegible`]:
/// a part drawn below [`MIN_PART_SIZE`], parts lying on each other over [`MAX_OVERLAP`], or an
/// inner part over a composed outer part's strokes ([`MAX_COMPOSED_OUTER_OVERLAP`]); an
/// intermediate's count for every character built on it), as [`leave_out_below`] does, each
/// skipped with why. Returns how many were left out.
pub fn leave_out_illegible(plan: &mut Plan, glyphs: &mut [ComposedGlyph], num_glyphs: u16) -> usize {
    leave_out_where(plan, glyphs, num_glyphs, ComposedGlyph::illegible_why)
}

/// Leaves out every new character whose glyph `why` gives a reason for: its item becomes an
/// unencoded intermediate, it is skipped with that reason, and the rest are renumbered.
fn leave_out_where(plan: &mut Plan, glyphs: &mut [ComposedGlyph], num_glyphs: u16, why: impl Fn(&ComposedGlyph) -> Option<String>) -> usize {
    let mut left = 0;
    for g in glyphs.iter() {
        let Some(ch) = plan.items[g.item].target else { continue };
        if let Some(reason) = why(g) {
            plan.items[g.item].target = None;
            plan.skipped.push(Skipped { ch, reason });
            left += 1;
        }
    }
    if left > 0 {
        renumber(plan, glyphs, num_glyphs);
    }
    left
}

/// Leaves out the last `n` new characters of the plan (its lowest priority) as the glyph budget
/// does, for glyphs the writer needs besides them (`--compact`'s shared forms): added to the
/// plan's `left_out`, their items kept as unencoded intermediates as in [`leave_out_below`].
pub fn leave_out_last(plan: &mut Plan, glyphs: &mut [ComposedGlyph], num_glyphs: u16, n: usize) {
    let mut left = Vec::new();
    for item in plan.items.iter_mut().rev().filter(|i| i.target.is_some()).take(n) {
        left.extend(item.target.take());
    }
    if !left.is_empty() {
        left.reverse();
        plan.left_out.splice(0..0, left);
        renumber(plan, glyphs, num_glyphs);
    }
}

/// Gives the encoded items of `plan` their output glyph ids again after some lost their
/// character: component lists and exact compositions that name a left-out glyph draw its parts
/// inline instead.
fn renumber(plan: &Plan, glyphs: &mut [ComposedGlyph], num_glyphs: u16) {
    // Old new-glyph id → item; every id at or above `num_glyphs` in a component list is one.
    let item_of_gid: HashMap<GlyphId, usize> = glyphs.iter().filter_map(|g| g.gid.map(|id| (id, g.item))).collect();
    let new_gids = output_gids(plan, num_glyphs);
    let mut order: Vec<usize> = (0..glyphs.len()).collect();
    order.sort_by_key(|&i| plan.items[glyphs[i].item].depth);
    for i in order {
        let mut components = Vec::with_capacity(glyphs[i].components.len());
        for &(gid, t) in &glyphs[i].components {
            match item_of_gid.get(&gid).map(|&j| (j, new_gids[j])) {
                None => components.push((gid, t)),
                Some((_, Some(n))) => components.push((n, t)),
                // Left out: drawn inline from its own (already renumbered: lower depth) parts.
                Some((j, None)) => components.extend(glyphs[j].components.iter().map(|(g2, t2)| (*g2, t * *t2))),
            }
        }
        let exact = glyphs[i].exact.as_ref().and_then(|e| {
            let mut out = Vec::with_capacity(e.len());
            for (d, t) in e {
                match d {
                    Drawn::Glyph(gid) => match item_of_gid.get(gid).map(|&j| (j, new_gids[j])) {
                        None => out.push((d.clone(), *t)),
                        Some((_, Some(n))) => out.push((Drawn::Glyph(n), *t)),
                        Some((j, None)) => out.extend(glyphs[j].exact.as_ref()?.iter().map(|(d2, t2)| (d2.clone(), *t * *t2))),
                    },
                    Drawn::Form(_) => out.push((d.clone(), *t)),
                }
            }
            Some(out)
        });
        let g = &mut glyphs[i];
        g.components = components;
        g.exact = exact;
        g.gid = new_gids[g.item];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kurbo::Shape;

    #[test]
    fn stored_outlines_are_the_paths_they_were_made_from() {
        // Every element kind, two contours, a curve whose box is not its control points' box.
        let mut p = BezPath::new();
        p.move_to((10.25, -3.0));
        p.line_to((400.0, 0.5));
        p.quad_to((500.0, 300.0), (380.0, 620.0));
        p.curve_to((300.0, 900.0), (-80.0, 700.0), (10.25, -3.0));
        p.close_path();
        p.move_to((100.0, 100.0));
        p.line_to((200.0, 100.0));
        p.close_path();
        let o = Outline::from_path(&p);
        assert_eq!(o.to_path(), p);
        assert_eq!(o.elements().collect::<Vec<_>>(), p.elements());
        assert_eq!(o.bounding_box(), p.bounding_box());
        let a = Affine::new([0.93, 0.02, 0.14, 1.01, -35.5, 12.25]);
        let (mut o2, mut p2) = (o.clone(), p.clone());
        o2.apply_affine(a);
        p2.apply_affine(a);
        assert_eq!(o2.to_path(), p2);
        assert!(Outline::from_path(&BezPath::new()).is_empty() && !o.is_empty());
        assert_eq!(Outline::from_path(&BezPath::new()).bounding_box(), BezPath::new().bounding_box());
    }

    fn rect(x0: f64, y0: f64, x1: f64, y1: f64, ccw: bool) -> BezPath {
        let mut p = BezPath::new();
        let pts = if ccw { [(x0, y0), (x1, y0), (x1, y1), (x0, y1)] } else { [(x0, y0), (x0, y1), (x1, y1), (x1, y0)] };
        p.move_to(pts[0]);
        for q in &pts[1..] {
            p.line_to(*q);
        }
        p.close_path();
        p
    }

    #[test]
    fn embolden_grows_ink_whatever_the_contour_direction_and_shrinks_holes() {
        for ccw in [true, false] {
            let b = embolden(&rect(0.0, 0.0, 100.0, 50.0, ccw), 10.0, 4.0).bounding_box();
            assert!((b.x0 + 5.0).abs() < 1e-9 && (b.x1 - 105.0).abs() < 1e-9, "{ccw}: {b:?}");
            assert!((b.y0 + 2.0).abs() < 1e-9 && (b.y1 - 52.0).abs() < 1e-9, "{ccw}: {b:?}");
            // Thinning is the inverse.
            let t = embolden(&rect(0.0, 0.0, 100.0, 50.0, ccw), -10.0, -4.0).bounding_box();
            assert!((t.width() - 90.0).abs() < 1e-9 && (t.height() - 46.0).abs() < 1e-9);
        }
        // A frame: outer contour one way, hole the other; the hole shrinks as the ink grows.
        let mut frame = rect(0.0, 0.0, 100.0, 100.0, true);
        frame.extend(rect(20.0, 20.0, 80.0, 80.0, false));
        let area = frame.area().abs();
        let bold = embolden(&frame, 4.0, 4.0);
        let segs = crate::place::geometric::contours(&bold);
        assert_eq!(segs[0].bounding_box(), Rect::new(-2.0, -2.0, 102.0, 102.0));
        assert_eq!(segs[1].bounding_box(), Rect::new(22.0, 22.0, 78.0, 78.0));
        assert!(bold.area().abs() > area);
        assert_eq!(embolden(&frame, 0.0, 0.0), frame);
    }

    #[test]
    fn stroke_width_and_counters_of_bars() {
        // Two vertical bars 60 wide, 800 tall, 200 apart, in a 1000-unit em.
        let mut bars = rect(200.0, 100.0, 260.0, 900.0, true);
        bars.extend(rect(460.0, 100.0, 520.0, 900.0, true));
        let w = stroke_width(&bars);
        assert!((w - 60.0).abs() < 5.0, "width {w}");
        let (cx, cy) = counters(&bars, Rect::new(0.0, 0.0, 1000.0, 1000.0));
        assert!((cx - 200.0).abs() < 1e-6, "counter x {cx}");
        assert!(cy.is_infinite(), "no counter along the columns: {cy}");
        // A frame (hole wound the other way): the hole is the counter both ways.
        let mut frame = rect(0.0, 0.0, 100.0, 100.0, true);
        frame.extend(rect(20.0, 30.0, 80.0, 70.0, false));
        let (fx, fy) = counters(&frame, Rect::new(0.0, 0.0, 1000.0, 1000.0));
        assert!((fx - 60.0).abs() < 1e-6 && (fy - 40.0).abs() < 1e-6, "{fx} {fy}");
    }

    /// A dense part built into a part and shrunk again (鬯 in 𤓄 ⿰火⿱木⿱冖⿰鬯又, three levels
    /// down) gets no more than 30 % of its counters filled in all: each level only the rest.
    /// Measured on a real glyph: 瓤 of the Smiley Sans fixture (a dense bold outline), squeezed
    /// to 0.6 in both axes twice, its median counters after against its own scaled by 0.36.
    #[test]
    fn nested_compensation_fills_no_more_of_the_counters_in_all() {
        let font = crate::font::SourceFont::open(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fonts-fixtures/SmileySans-compositions.ttf"), 0).unwrap();
        let em = font.em_box();
        let own = font.outline(font.cmap()[&('瓤' as u32)]).unwrap();
        let squeeze = Affine::scale(0.6);
        let once = place_part(&own, squeeze, StrokeStats::of(&own, em), 0.75);
        assert!(once.1.emboldened && once.1.filled.iter().all(|&f| f > 0.0 && f <= MAX_COUNTER_FILL + 1e-9), "{:?}", once.1);
        // The part as a composed intermediate: its statistics carry what was filled.
        let stats = StrokeStats { filled: once.1.filled, ..StrokeStats::of(&once.0, em) };
        let twice = place_part(&once.0, squeeze, stats, 0.75);
        let (c0, c2) = (counters(&own, em), counters(&twice.0, em));
        for (axis, (before, after)) in [("x", (c0.0, c2.0)), ("y", (c0.1, c2.1))] {
            let fill = 1.0 - after / (0.36 * before);
            assert!(fill < MAX_COUNTER_FILL + 0.05, "{axis}: {:.0} % of the counters filled ({before:.1} → {after:.1} units)", 100.0 * fill);
        }
        // Filled to the limit already, a part is not made heavier again.
        let full = StrokeStats { filled: [MAX_COUNTER_FILL; 2], ..StrokeStats::of(&own, em) };
        assert!(!place_part(&own, squeeze, full, 0.75).1.emboldened);
    }

    #[test]
    fn compensation_is_limited_by_the_counters_and_off_at_zero() {
        let bars = {
            let mut b = rect(200.0, 100.0, 260.0, 900.0, true);
            b.extend(rect(460.0, 100.0, 520.0, 900.0, true));
            b
        };
        let stats = StrokeStats::of(&bars, Rect::new(0.0, 0.0, 1000.0, 1000.0));
        let squeeze = Affine::scale_non_uniform(0.5, 1.0);
        let (plain, w) = place_part(&bars, squeeze, stats, 0.0);
        assert!(!w.emboldened);
        assert_eq!(plain, transform_path(&bars, squeeze));
        // k · (1 − s) · w = 0.75 · 0.5 · w ≈ 21 total in x (w ≈ 56: the bar ends count in the
        // perimeter), under 30 % of the moved counter (100 · 0.3 = 30).
        let (out, w) = place_part(&bars, squeeze, stats, 0.75);
        assert!(w.emboldened);
        let b = out.bounding_box();
        assert!((b.width() - (160.0 + 0.375 * stats.width)).abs() < 1e-6, "{b:?}");
        assert!((b.height() - 800.0).abs() < 1e-6, "no change along y (scale 1): {b:?}");
        // Squeezed to 0.1: the weight given back would be 40.5, but 30 % of the counter is 6.
        let (out, _) = place_part(&bars, Affine::scale_non_uniform(0.1, 1.0), stats, 0.75);
        assert!((out.bounding_box().width() - (32.0 + 6.0)).abs() < 1.5, "{:?}", out.bounding_box());
    }
}

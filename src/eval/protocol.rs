//! The held-out split and the evaluation (see the [module docs](super) for the protocol).

use std::collections::{BTreeMap, HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::time::Instant;

use kurbo::BezPath;
use rayon::prelude::*;

use super::report::{CharResult, EvalOptions, EvalPlacer, EvalReport, Held};
use super::{proofs, tables};
use crate::car;
use crate::check::Check;
use crate::error::{Error, Result};
use crate::font::SourceFont;
use crate::ids::IdsTable;
use crate::layout::{Idc, Layout};
use crate::metrics::Metrics;
use crate::pipeline::{self, Options, Pipeline, Quiet};
use crate::plan::{self, Composition, PlanOptions};
use crate::raster;

/// A whole `fontcomplete eval` run: which font, which placers, where the proofs go.
#[derive(Debug, Clone)]
pub struct EvalRequest {
    pub font: PathBuf,
    /// Face index in a collection.
    pub index: u32,
    /// Decomposition table in BabelStone IDS format (`None`: the built-in one).
    pub ids: Option<PathBuf>,
    /// Placers to compare; `None`: [`DEFAULT_PLACERS`] (car only when a model is available).
    pub placers: Option<Vec<String>>,
    /// CAR model files replacing the built-in ones of their layout class.
    pub models: Vec<PathBuf>,
    /// Proof sheets: the directory and the characters per strip.
    pub proof: Option<(PathBuf, usize)>,
    pub options: EvalOptions,
}

fn sequence(c: &Composition) -> String {
    let idc: String = idc_of(c.layout).map(Idc::to_char).into_iter().collect();
    let parts: String = c.parts.iter().map(|p| p.0).collect();
    format!("{idc}{parts}")
}

/// The IDC whose layout is `l` (none for a single-part layout).
fn idc_of(l: Layout) -> Option<Idc> {
    ('\u{2FF0}'..='\u{2FFF}').filter_map(Idc::from_char).find(|i| i.layout() == Some(l))
}

fn layout_selected(filter: &Option<Vec<String>>, l: Layout) -> bool {
    match filter {
        None => true,
        Some(f) => f.iter().any(|x| x.eq_ignore_ascii_case(&l.code()) || x.eq_ignore_ascii_case(l.class())),
    }
}

/// The held-out split: per layout class, exactly `car::data::split(class comps, seed, fraction)`.
/// Returns (train, held out in split order).
pub fn holdout_split(comps: &[Composition], seed: u64, fraction: f64) -> (Vec<Composition>, Vec<Composition>) {
    let mut by_class: BTreeMap<&'static str, Vec<Composition>> = BTreeMap::new();
    for c in comps {
        by_class.entry(c.layout.class()).or_default().push(c.clone());
    }
    let (mut train, mut val) = (Vec::new(), Vec::new());
    for (_, v) in by_class {
        let (t, h) = car::data::split(v, seed, fraction);
        train.extend(t);
        val.extend(h);
    }
    (train, val)
}

/// Runs the evaluation of the placers `make_placers` builds on `font`. It receives the pipeline of
/// the reduced font (the held-out characters removed), whose compositions are the training split:
/// placers fitted on the font, like `geometric`, are fitted on that ([`Pipeline::placer`] builds
/// them as completion does). With `proof`, writes proof sheets there.
pub fn evaluate(
    font: &SourceFont,
    table: &IdsTable,
    opts: &EvalOptions,
    make_placers: &dyn Fn(&Pipeline<'_>) -> Result<Vec<EvalPlacer>>,
    proof: Option<(&Path, usize)>,
) -> Result<EvalReport> {
    let t0 = Instant::now();
    if !(0.0..1.0).contains(&opts.holdout) || opts.holdout == 0.0 {
        return Err(Error::Usage(format!("--holdout {}: must be in (0, 1)", opts.holdout)));
    }
    if opts.size < 4 {
        return Err(Error::Usage(format!("--size {}: too small", opts.size)));
    }
    if let Some(f) = &opts.layouts {
        for x in f {
            if !Layout::all().iter().any(|l| x.eq_ignore_ascii_case(&l.code()) || x.eq_ignore_ascii_case(l.class())) {
                return Err(Error::Usage(format!("--layouts: unknown layout '{x}' (NL01 NL02 NL03 NL03-Full … NL04 NL05)")));
            }
        }
    }
    let em = font.em_box();
    let have = plan::inked_chars(font);
    let comps = plan::compositions_in(&have, table, opts.region);
    let (train, val) = holdout_split(&comps, opts.seed, opts.holdout);
    let val_set: HashSet<char> = val.iter().map(|c| c.ch).collect();
    let mut nested = 0;
    let mut per_row: HashMap<Layout, usize> = HashMap::new();
    let mut held: Vec<Held> = Vec::new();
    // --three-part: the held-out characters as three-part compositions of the font's leaves (a
    // leaf held out itself is not in the reduced font: those are not used).
    let flat: Vec<Composition> = if opts.three_part {
        plan::three_part_compositions(&comps, false).into_iter().filter(|c| val_set.contains(&c.ch) && !c.parts.iter().any(|p| val_set.contains(&p.0))).collect()
    } else {
        Vec::new()
    };
    // --cut-parts: the characters the font has that its enclosures would give a cut of, were it
    // to lack them, in place of the split (`cut_candidates`).
    let cut = if opts.cut_parts { cut_candidates(&comps, &have) } else { Vec::new() };
    for c in if opts.three_part { &flat } else if opts.cut_parts { &cut } else { &val } {
        if !opts.cut_parts && c.parts.iter().any(|p| val_set.contains(&p.0)) {
            nested += 1;
            if !opts.nested {
                continue;
            }
        }
        if !layout_selected(&opts.layouts, c.layout) {
            continue;
        }
        let k = per_row.entry(c.layout).or_default();
        if opts.max_per_layout.is_some_and(|m| *k >= m) {
            continue;
        }
        *k += 1;
        let sequence = if opts.cut_parts { c.ch.to_string() } else { sequence(c) };
        held.push(Held { comp: c.clone(), sequence });
    }
    // The completion path on the font without the held-out characters, placers fitted on the
    // training split.
    let held_set: HashSet<char> = held.iter().map(|h| h.comp.ch).collect();
    let mut reduced = have.clone();
    for h in &held {
        reduced.remove(&h.comp.ch);
    }
    // With --cut-parts every composition of the reduced font is a source, as in completion.
    let fitted = if opts.cut_parts { plan::compositions_in(&reduced, table, opts.region) } else { train.clone() };
    let pipe = Pipeline::held_out(font, table, opts.region, reduced, fitted);
    let placers = make_placers(&pipe)?;
    let chars: Vec<char> = held.iter().map(|h| h.comp.ch).collect();
    // Eval writes no font (`write: None`): the glyph budget does not apply.
    let popts = Options {
        plan: PlanOptions { region: opts.region, chars: Some(chars.clone()), blocks: None, within: None, max_new: None, distrusted: None, elsewhere: None, cut: None },
        rebuild_test: opts.rebuild_test,
        compose: opts.compose,
        write: None,
        ..Options::default()
    };
    let the_plan = if opts.three_part {
        // The three-part items as given: the planner would choose the character's own sequence.
        let items = held.iter().map(|h| plan::PlanItem::of_composition(&h.comp, h.sequence.clone())).collect();
        let rebuilds = if opts.rebuild_test { Some(pipe.distrusted(&popts.placer, &opts.compose)?) } else { None };
        plan::Plan { items, rebuilds, ..plan::Plan::default() }
    } else {
        pipe.plan(&popts)?
    };
    let item_of: HashMap<char, usize> = the_plan.items.iter().enumerate().filter_map(|(i, it)| it.target.map(|c| (c, i))).collect();

    // Truth images.
    let size = opts.size;
    let truth: Vec<Vec<f32>> = held
        .par_iter()
        .map(|h| font.outline(h.comp.gid).map(|o| raster::rasterize_em(&o, em, size)).unwrap_or_else(|_| vec![0.0; size * size]))
        .collect();

    // A variable font measured at locations: each placer's glyphs get their masters.
    let space = match (opts.locations.is_empty(), font.design_space().filter(|s| !s.regions.is_empty())) {
        (true, _) => None,
        (false, None) => return Err(Error::Usage(format!("--location: {} is not a variable font (no glyph variations)", font.path.display()))),
        (false, Some(s)) => Some(s),
    };
    let coords: Vec<(String, Vec<f32>)> = match space {
        None => Vec::new(),
        Some(s) => opts
            .locations
            .iter()
            .map(|l| Ok((l.iter().map(|(t, v)| format!("{t}={v}")).collect::<Vec<_>>().join(","), s.normalise(&font.font_ref(), l)?)))
            .collect::<Result<_>>()?,
    };
    // Compose with each placer; keep the outlines of the held-out characters.
    let mut generated: Vec<HashMap<char, BezPath>> = Vec::new();
    let mut checks: Vec<HashMap<char, Check>> = Vec::new();
    let mut illegible: BTreeMap<String, Vec<char>> = BTreeMap::new();
    let mut at_locations: Vec<Vec<HashMap<char, BezPath>>> = vec![Vec::new(); coords.len()];
    for p in &placers {
        let mut glyphs = pipe.compose(&the_plan, p.placer.as_ref(), p.reference.as_deref(), &opts.compose, &Quiet)?;
        if let Some(space) = space {
            pipe.add_masters(&the_plan, &mut glyphs, &p.name, &p.models, &opts.compose, false, false)?;
            for ((_, c), out) in coords.iter().zip(at_locations.iter_mut()) {
                let mut m = HashMap::new();
                for (ch, &i) in &item_of {
                    let g = &glyphs[i];
                    m.insert(*ch, crate::vary::instance(space, g, c)?.unwrap_or_else(|| g.outline.to_path()));
                }
                out.push(m);
            }
        }
        let mut m = HashMap::new();
        let mut ch = HashMap::new();
        let mut left_out = Vec::new();
        for (c, &i) in &item_of {
            // Completion leaves such a glyph out (`compose::leave_out_illegible`). Measured here all
            // the same, and listed: dropped, it would make the placer that draws the most
            // unreadable glyphs look best, and the rows of two placers would hold other characters.
            if glyphs[i].illegible() {
                left_out.push(*c);
            }
            m.insert(*c, glyphs[i].outline.to_path());
            if let Some(k) = glyphs[i].check {
                ch.insert(*c, k);
            }
        }
        generated.push(m);
        checks.push(ch);
        left_out.sort_unstable();
        illegible.insert(p.name.clone(), left_out);
    }

    let measure = |generated: &[HashMap<char, BezPath>], truth: &[Vec<f32>]| -> Vec<CharResult> {
        held
        .par_iter()
        .zip(truth)
        .map(|(h, t)| {
            let item = item_of.get(&h.comp.ch).map(|&i| &the_plan.items[i]);
            // A part rebuilt first is the held-out decomposition when that part is held out too.
            let rebuilt = |a: &plan::PlanPart| matches!(a.source, plan::Source::Planned(_)) && !a.ch.is_some_and(|c| held_set.contains(&c));
            let different = item.is_some_and(|it| {
                it.layout != h.comp.layout || it.parts.len() != h.comp.parts.len() || it.parts.iter().zip(&h.comp.parts).any(|(a, b)| a.ch != Some(b.0) || rebuilt(a))
            });
            let nested = h.comp.parts.iter().any(|p| held_set.contains(&p.0));
            let metrics = placers
                .iter()
                .zip(generated)
                .map(|(p, g)| {
                    let it = item?;
                    if let Some(cov) = &p.covers
                        && (!cov.contains(&h.comp.layout) || !cov.contains(&it.layout))
                    {
                        return None;
                    }
                    let img = raster::rasterize_em(g.get(&h.comp.ch)?, em, size);
                    Some(Metrics::of(&img, t, size))
                })
                .collect();
            CharResult {
                ch: h.comp.ch,
                layout: h.comp.layout.code(),
                held_out: h.sequence.clone(),
                planned: item.map(|it| it.sequence.clone()),
                different,
                nested,
                metrics,
                checks: checks.iter().map(|m| m.get(&h.comp.ch).copied()).collect(),
            }
        })
        .collect()
    };
    let results = measure(&generated, &truth);
    let names: Vec<String> = placers.iter().map(|p| p.name.clone()).collect();
    let px = tables::tail_px(size);
    let rows = tables::summarise(&results, &names, px);
    let tail = tables::tail_chars(&results, &names, px);
    let report = EvalReport {
        font: font.path.clone(),
        index: font.index,
        size,
        holdout: opts.holdout,
        seed: opts.seed,
        placers: names.clone(),
        car_models: Vec::new(),
        stroke_compensation: opts.compose.stroke_compensation,
        compositions: comps.len(),
        train: train.len(),
        held_out: val.len(),
        nested,
        nested_evaluated: opts.nested,
        evaluated: held.len(),
        rows,
        tail_px: px,
        tail,
        illegible,
        chars: results,
        locations: Vec::new(),
        seconds: 0.0,
        notes: Vec::new(),
    };
    // At each location: the designer's glyph drawn there against each generated glyph instanced
    // there, with the same tables.
    let mut located = Vec::new();
    for ((name, c), generated) in coords.iter().zip(&at_locations) {
        let f2: Vec<read_fonts::types::F2Dot14> = c.iter().map(|&v| read_fonts::types::F2Dot14::from_f32(v)).collect();
        let truth: Vec<Vec<f32>> = held
            .par_iter()
            .map(|h| font.outline_at(h.comp.gid, &f2).map(|o| raster::rasterize_em(&o, em, size)).unwrap_or_else(|_| vec![0.0; size * size]))
            .collect();
        let results = measure(generated, &truth);
        let rows = tables::summarise(&results, &names, px);
        let tail = tables::tail_chars(&results, &names, px);
        let r = EvalReport { rows, tail, chars: results, ..report.clone() };
        if let Some((dir, columns)) = proof {
            let sub = dir.join(name.replace(['=', ','], "-"));
            let proof_data = proofs::ProofData { font, em, held: &held, truth: &truth, generated, report: &r };
            proofs::write_proofs(&sub, &proof_data, columns)?;
        }
        located.push((name.clone(), r));
    }
    let report = EvalReport { locations: located, ..report };
    if let Some((dir, columns)) = proof {
        let proof_data = proofs::ProofData { font, em, held: &held, truth: &truth, generated: &generated, report: &report };
        proofs::write_proofs(dir, &proof_data, columns)?;
    }
    let seconds = t0.elapsed().as_secs_f64();
    let locations = report.locations.iter().map(|(n, r)| (n.clone(), EvalReport { seconds, ..r.clone() })).collect();
    Ok(EvalReport { seconds, locations, ..report })
}

/// The characters `eval --cut-parts` measures: each character the font has that is the outer
/// part of at least `harvest::LACKING_SOURCES` of its enclosures around a part it has, as a
/// composition with no parts in the enclosure layout where it is most often outer (its row).
/// Without it, completion would draw it by its cut from those enclosures (`plan::CutPart`).
fn cut_candidates(comps: &[Composition], have: &BTreeMap<char, skrifa::GlyphId>) -> Vec<Composition> {
    let mut by_part: BTreeMap<char, BTreeMap<Layout, usize>> = BTreeMap::new();
    for c in comps.iter().filter(|c| matches!(c.layout, Layout::Enclosed(_))) {
        *by_part.entry(c.parts[0].0).or_default().entry(c.layout).or_default() += 1;
    }
    by_part
        .into_iter()
        .filter_map(|(ch, layouts)| {
            let (layout, n) = layouts.into_iter().max_by_key(|x| x.1)?;
            let gid = *have.get(&ch)?;
            (n >= crate::place::harvest::LACKING_SOURCES).then_some(Composition { ch, gid, layout, parts: Vec::new() })
        })
        .collect()
}

/// The placers `eval` compares when `--placer` is not given.
pub const DEFAULT_PLACERS: &[&str] = &["auto", "car", "geometric", "naive"];

/// Runs the evaluation `req` asks for: opens the font and the table, builds the placers (each as
/// `fontcomplete` builds it, fitted on the training split), evaluates, writes the proofs.
pub fn evaluate_font(req: &EvalRequest) -> Result<EvalReport> {
    let t0 = Instant::now();
    let font = SourceFont::open(&req.font, req.index)?;
    let table_owned = req.ids.as_deref().map(IdsTable::load).transpose()?;
    let table = table_owned.as_ref().unwrap_or_else(|| IdsTable::builtin());
    let explicit = req.placers.clone();
    // The default list starts with what users get (`auto`), then the placers it is made of.
    let names: Vec<String> = explicit.clone().unwrap_or_else(|| DEFAULT_PLACERS.iter().map(|s| s.to_string()).collect());
    for n in &names {
        if !matches!(n.as_str(), "car" | "geometric" | "naive" | "harvest" | "auto") {
            return Err(Error::Usage(format!("--placer: unknown placer '{n}' (auto, car, geometric, naive, harvest)")));
        }
    }
    let mut notes = Vec::new();
    let car = if names.iter().any(|n| n == "car") { pipeline::car_coverage(&req.models)? } else { None };
    if car.is_none() && names.iter().any(|n| n == "car") {
        if explicit.is_some() {
            return Err(Error::Usage("--placer car: no CAR model (none built in; give --model FILE)".into()));
        }
        notes.push("no CAR model built in and no --model given: car not evaluated".to_string());
    }
    let car_sources: Vec<String> = car.as_ref().map(|(_, sources)| sources.clone()).unwrap_or_default();
    // Every placer is built as `fontcomplete` builds it, by the pipeline, fitted on the training
    // split only; the geometric placer (fallback and CAR prior of the others) is fitted once.
    let make = |pipe: &Pipeline<'_>| -> Result<Vec<EvalPlacer>> {
        let mut v = Vec::new();
        for n in &names {
            if n == "car" {
                // Layouts CAR has no model for go to geometric and are not measured for car.
                if let Some((covers, _)) = &car {
                    v.push(EvalPlacer { name: n.clone(), placer: pipe.placer(n, &req.models)?, reference: pipe.reference(n, &req.models)?, covers: Some(covers.clone()), models: req.models.clone() });
                }
            } else {
                v.push(EvalPlacer { name: n.clone(), placer: pipe.placer(n, &req.models)?, reference: pipe.reference(n, &req.models)?, covers: None, models: req.models.clone() });
            }
        }
        Ok(v)
    };
    let proof = req.proof.as_ref().map(|(d, columns)| (d.as_path(), (*columns).max(1)));
    let report = evaluate(&font, table, &req.options, &make, proof)?;
    Ok(EvalReport { car_models: car_sources, seconds: t0.elapsed().as_secs_f64(), notes, ..report })
}

//! `fontcomplete eval`: how well the placers rebuild characters the font already has.
//!
//! **Protocol.** The font's compositions (characters it has together with a single-level
//! decomposition whose parts it also has, [`crate::plan::compositions_in`]) are grouped by layout
//! class (NL01, NL02, NL03, NL04, NL05) and each class is split with [`crate::car::data::split`]
//! at the given seed and fraction (default seed 30, 20 %): exactly the split `fontcomplete train`
//! makes for that class (its `layout_data`), so on the training font the held-out characters were
//! never trained on. A held-out character is kept only when none of its parts is itself held out
//! (its components stay in the font). Optionally a deterministic sample is taken per layout (the
//! first `--max-per-layout` of the shuffled split order).
//!
//! The kept characters are removed from the font's character set and rebuilt through the same
//! path as completion: [`crate::plan::plan_with`] over the reduced `have` map with
//! `PlanOptions { chars: Some(held_out), .. }`, then [`crate::compose::compose`] with each placer.
//! The planner may pick another decomposition than the held-out one (another candidate sequence,
//! or a recursive build): such characters are evaluated all the same and counted (`diff`).
//! The geometric placer is fitted on the training split only. The glyph budget does not apply
//! (eval writes no font).
//!
//! **Metrics**, per character, on the generated and the real glyph rasterised in the em box at
//! `size × size` pixels ([`crate::raster::rasterize_em`], anti-aliased, values in [0, 1], 1 = ink):
//!
//! * MAE: mean |g − t| over the pixels; RMSE: per layout `sqrt(mean over characters of the mean
//!   squared pixel error)` (all images have the same pixel count, so this is the RMSE over all
//!   pixels of the layout, as torchmetrics computes it over a data set);
//! * IoU: ink intersection over union, ink = value ≥ 0.5 ([`crate::raster::ink_iou`]; 1 when both
//!   are empty);
//! * chamfer: see [`chamfer`] — symmetric mean distance between the ink boundaries, in pixels at
//!   the stated size.
//!
//! Layout figures are means over the layout's characters; every placer is measured on the same
//! characters in the same run (a placer without a model for a layout, e.g. CAR without an NL03
//! model, is reported as not measured for it).

use std::collections::{BTreeMap, HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::time::Instant;

use kurbo::{BezPath, Rect};
use rayon::prelude::*;
use serde::Serialize;

use crate::car::{self, CarPlacer};
use crate::compose;
use crate::error::{Error, Result};
use crate::font::SourceFont;
use crate::ids::{IdsTable, Region};
use crate::layout::Layout;
use crate::place::{GeometricPlacer, Placer};
use crate::plan::{self, Composition, PlanOptions};
use crate::raster;

// ---------------------------------------------------------------------------------------------
// Metrics

/// Per-character figures.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Metrics {
    pub mae: f64,
    /// Mean squared pixel error (the layout RMSE is the root of the mean of these).
    pub mse: f64,
    pub iou: f64,
    pub chamfer: f64,
}

/// Mean absolute pixel difference (0 for empty images).
pub fn mae(a: &[f32], b: &[f32]) -> f64 {
    if a.is_empty() {
        return 0.0;
    }
    a.iter().zip(b).map(|(x, y)| (x - y).abs() as f64).sum::<f64>() / a.len() as f64
}

/// Mean squared pixel difference (0 for empty images).
pub fn mse(a: &[f32], b: &[f32]) -> f64 {
    if a.is_empty() {
        return 0.0;
    }
    a.iter().zip(b).map(|(x, y)| ((x - y) as f64).powi(2)).sum::<f64>() / a.len() as f64
}

/// Ink mask: value ≥ 0.5.
pub fn ink_mask(img: &[f32]) -> Vec<bool> {
    img.iter().map(|&v| v >= 0.5).collect()
}

/// Boundary of an ink mask: ink pixels with at least one 4-neighbour that is not ink or outside
/// the image.
pub fn boundary(mask: &[bool], size: usize) -> Vec<bool> {
    let mut out = vec![false; mask.len()];
    for j in 0..size {
        for i in 0..size {
            let k = j * size + i;
            if !mask[k] {
                continue;
            }
            let edge = i == 0 || j == 0 || i + 1 == size || j + 1 == size;
            out[k] = edge || !mask[k - 1] || !mask[k + 1] || !mask[k - size] || !mask[k + size];
        }
    }
    out
}

/// 1-D squared distance transform (Felzenszwalb & Huttenlocher 2012) of `f` into `d`.
fn dt1(f: &[f64], d: &mut [f64]) {
    let n = f.len();
    if n == 0 {
        return;
    }
    let mut v = vec![0usize; n];
    let mut z = vec![0f64; n + 1];
    let mut k = 0usize;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    for q in 1..n {
        let qf = q as f64;
        let mut s;
        loop {
            let p = v[k] as f64;
            s = ((f[q] + qf * qf) - (f[v[k]] + p * p)) / (2.0 * qf - 2.0 * p);
            // z[0] = −∞: k never goes below 0.
            if s <= z[k] { k -= 1 } else { break }
        }
        k += 1;
        v[k] = q;
        z[k] = s;
        z[k + 1] = f64::INFINITY;
    }
    k = 0;
    for (q, out) in d.iter_mut().enumerate() {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let p = v[k];
        *out = (q as f64 - p as f64).powi(2) + f[p];
    }
}

/// Exact squared Euclidean distance (in pixels, between pixel centres) from every pixel to the
/// nearest `true` pixel of `mask`. All values are "infinite" (1e12) when the mask is empty.
pub fn squared_distance_transform(mask: &[bool], size: usize) -> Vec<f64> {
    const INF: f64 = 1e12;
    let mut g: Vec<f64> = mask.iter().map(|&m| if m { 0.0 } else { INF }).collect();
    let mut col = vec![0f64; size];
    let mut out = vec![0f64; size];
    for i in 0..size {
        for j in 0..size {
            col[j] = g[j * size + i];
        }
        dt1(&col, &mut out);
        for j in 0..size {
            g[j * size + i] = out[j];
        }
    }
    for j in 0..size {
        let row = g[j * size..(j + 1) * size].to_vec();
        dt1(&row, &mut g[j * size..(j + 1) * size]);
    }
    g.iter_mut().for_each(|v| *v = v.min(INF));
    g
}

/// Chamfer distance between the ink of two `size × size` images, in pixels.
///
/// Ink is value ≥ 0.5; the *boundary* of the ink is its ink pixels that have a non-ink (or
/// out-of-image) 4-neighbour. With `A`, `B` the boundary pixel sets and `d(p, S)` the Euclidean
/// distance between the centre of pixel `p` and the nearest pixel centre of `S`:
///
/// `chamfer = ½ · ( mean_{p∈A} d(p, B) + mean_{q∈B} d(q, A) )`
///
/// (the symmetric mean of the two directed means). Identical images give 0; a filled square
/// shifted by `k` pixels gives less than `k` (boundary pixels along the shift overlap).
/// Edge cases: both images empty → 0; exactly one empty → the image diagonal `size·√2`, the
/// largest distance possible, so that a missing glyph counts as the worst case instead of NaN.
pub fn chamfer(a: &[f32], b: &[f32], size: usize) -> f64 {
    let ba = boundary(&ink_mask(a), size);
    let bb = boundary(&ink_mask(b), size);
    let na = ba.iter().filter(|&&x| x).count();
    let nb = bb.iter().filter(|&&x| x).count();
    match (na, nb) {
        (0, 0) => return 0.0,
        (0, _) | (_, 0) => return size as f64 * std::f64::consts::SQRT_2,
        _ => {}
    }
    let da = squared_distance_transform(&ba, size);
    let db = squared_distance_transform(&bb, size);
    let directed = |from: &[bool], n: usize, to: &[f64]| -> f64 {
        from.iter().zip(to).filter(|(f, _)| **f).map(|(_, d)| d.sqrt()).sum::<f64>() / n as f64
    };
    0.5 * (directed(&ba, na, &db) + directed(&bb, nb, &da))
}

/// All figures of one generated image `g` against the truth `t`.
pub fn metrics(g: &[f32], t: &[f32], size: usize) -> Metrics {
    Metrics { mae: mae(g, t), mse: mse(g, t), iou: raster::ink_iou(g, t), chamfer: chamfer(g, t, size) }
}

/// Means over characters.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Summary {
    pub n: usize,
    pub mae: f64,
    pub rmse: f64,
    pub iou: f64,
    pub chamfer: f64,
}

impl Summary {
    pub fn of<'a>(ms: impl IntoIterator<Item = &'a Metrics>) -> Summary {
        let mut s = Summary::default();
        let mut msum = 0.0;
        for m in ms {
            s.n += 1;
            s.mae += m.mae;
            msum += m.mse;
            s.iou += m.iou;
            s.chamfer += m.chamfer;
        }
        if s.n > 0 {
            let n = s.n as f64;
            s.mae /= n;
            s.rmse = (msum / n).sqrt();
            s.iou /= n;
            s.chamfer /= n;
        }
        s
    }
}

// ---------------------------------------------------------------------------------------------
// Arguments

/// Arguments of `fontcomplete eval`.
#[derive(Debug, Clone, clap::Args)]
pub struct EvalArgs {
    /// Font to evaluate on (never modified).
    pub font: PathBuf,
    /// Face index in a collection (NotoSansCJK-Regular.ttc: 2 = SC).
    #[arg(long, default_value_t = 0)]
    pub index: u32,
    /// Placers to compare, comma separated: car, geometric, naive, harvest. Default: all three, car only
    /// when a CAR model is available (built in, or --model).
    #[arg(long, value_delimiter = ',')]
    pub placer: Option<Vec<String>>,
    /// CAR model file(s), comma separated (one per layout class; replace the built-in ones).
    #[arg(long, value_delimiter = ',')]
    pub model: Vec<PathBuf>,
    /// Fraction of each layout class's compositions held out (the training split's validation
    /// fraction).
    #[arg(long, default_value_t = 0.2)]
    pub holdout: f64,
    /// Seed of the split (the training seed).
    #[arg(long, default_value_t = 30)]
    pub seed: u64,
    /// Only these layouts, comma separated: classes (NL01 … NL05) or NL03 variants (NL03-Full …).
    #[arg(long, value_delimiter = ',')]
    pub layouts: Option<Vec<String>>,
    /// At most this many characters per layout row (the first ones of the seeded split order).
    #[arg(long)]
    pub max_per_layout: Option<usize>,
    /// Raster size in pixels (the em box → size × size) for every metric.
    #[arg(long, default_value_t = 64)]
    pub size: usize,
    /// Print the report as JSON (per-character figures included).
    #[arg(long)]
    pub json: bool,
    /// Print the table as Markdown (as in docs/results.md).
    #[arg(long, conflicts_with = "json")]
    pub markdown: bool,
    /// Write proof sheets (PNG) and an index.html page into this directory.
    #[arg(long)]
    pub proof: Option<PathBuf>,
    /// Characters per best / worst / sample strip in the proofs.
    #[arg(long, default_value_t = 8)]
    pub proof_columns: usize,
    /// Decomposition table in BabelStone IDS format (default: the built-in one, as in training).
    #[arg(long)]
    pub ids: Option<PathBuf>,
    /// Regional source whose decompositions are preferred: G T J K H V.
    #[arg(long, default_value = "G")]
    pub region: String,
    /// Stroke compensation of shrunk parts (0 = pure affine copies), as in completion.
    #[arg(long, default_value_t = crate::compose::DEFAULT_STROKE_COMPENSATION)]
    pub stroke_compensation: f64,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
}

/// What to evaluate (the library form of the arguments).
#[derive(Debug, Clone)]
pub struct EvalOptions {
    pub region: Region,
    pub holdout: f64,
    pub seed: u64,
    pub layouts: Option<Vec<String>>,
    pub max_per_layout: Option<usize>,
    pub size: usize,
    /// How parts are composed (as in completion).
    pub compose: compose::ComposeOptions,
}

impl Default for EvalOptions {
    fn default() -> Self {
        EvalOptions { region: Region::default(), holdout: 0.2, seed: 30, layouts: None, max_per_layout: None, size: 64, compose: Default::default() }
    }
}

/// A placer under evaluation, with the layouts it really handles (others are not measured).
pub struct EvalPlacer {
    pub name: String,
    pub placer: Box<dyn Placer>,
    /// Layouts the placer has a method for; `None`: all.
    pub covers: Option<HashSet<Layout>>,
}

// ---------------------------------------------------------------------------------------------
// Report

#[derive(Debug, Clone, Serialize)]
pub struct CharResult {
    pub ch: char,
    /// Layout code of the held-out composition ("NL01", "NL03-Full", ...).
    pub layout: String,
    /// The held-out composition, e.g. `⿰女子`.
    pub held_out: String,
    /// The sequence the plan built, when it built the character.
    pub planned: Option<String>,
    /// The plan used another decomposition than the held-out one.
    pub different: bool,
    /// Per placer (same order as `EvalReport::placers`): `None` when not built or not covered.
    pub metrics: Vec<Option<Metrics>>,
}

#[derive(Debug, Clone, Serialize)]
pub struct LayoutRow {
    /// "NL01", "NL03-Full", ..., "NL03" (all variants) or "all".
    pub layout: String,
    /// Held-out characters evaluated in this row.
    pub count: usize,
    /// Of which built with another decomposition than the held-out one.
    pub different: usize,
    /// Of which the plan could not build (no figures).
    pub unbuilt: usize,
    /// Placer name → figures.
    pub placers: BTreeMap<String, Summary>,
}

#[derive(Debug, Clone, Serialize)]
pub struct EvalReport {
    pub font: PathBuf,
    pub index: u32,
    /// Raster size in pixels (em box → size × size) of every figure.
    pub size: usize,
    pub holdout: f64,
    pub seed: u64,
    pub placers: Vec<String>,
    /// Where the CAR models come from ("NL01=models/car-nl01.safetensors", ...), when CAR runs.
    pub car_models: Vec<String>,
    /// Stroke compensation the glyphs were composed with.
    pub stroke_compensation: f64,
    /// Compositions of the font (all layouts) / in the training split / held out by the split.
    pub compositions: usize,
    pub train: usize,
    pub held_out: usize,
    /// Held-out characters dropped because one of their parts is held out too.
    pub nested: usize,
    /// Characters evaluated (after the layout filter and --max-per-layout).
    pub evaluated: usize,
    pub rows: Vec<LayoutRow>,
    pub chars: Vec<CharResult>,
    pub seconds: f64,
}

// ---------------------------------------------------------------------------------------------
// The evaluation

/// A held-out character with its composition.
struct Held {
    comp: Composition,
    sequence: String,
}

fn sequence(c: &Composition) -> String {
    let idc = match c.layout {
        Layout::Single => String::new(),
        _ => idc_char(c.layout).to_string(),
    };
    let parts: String = c.parts.iter().map(|p| p.0).collect();
    format!("{idc}{parts}")
}

fn idc_char(l: Layout) -> char {
    use crate::layout::Enclosure::*;
    match l {
        Layout::Single => ' ',
        Layout::LeftRight => '⿰',
        Layout::TopBottom => '⿱',
        Layout::LeftMiddleRight => '⿲',
        Layout::TopMiddleBottom => '⿳',
        Layout::Enclosed(e) => match e {
            Full => '⿴',
            Above => '⿵',
            Below => '⿶',
            Left => '⿷',
            UpperLeft => '⿸',
            UpperRight => '⿹',
            LowerLeft => '⿺',
            Right => '⿼',
            LowerRight => '⿽',
        },
    }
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

/// Runs the evaluation of `placers` on `font`. `make_placers` receives the training split (for
/// placers fitted on the font, like `geometric`). With `proof`, writes proof sheets there.
pub fn evaluate(
    font: &SourceFont,
    table: &IdsTable,
    opts: &EvalOptions,
    make_placers: &dyn Fn(&[Composition]) -> Result<Vec<EvalPlacer>>,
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
    for c in &val {
        if c.parts.iter().any(|p| val_set.contains(&p.0)) {
            nested += 1;
            continue;
        }
        if !layout_selected(&opts.layouts, c.layout) {
            continue;
        }
        let k = per_row.entry(c.layout).or_default();
        if opts.max_per_layout.is_some_and(|m| *k >= m) {
            continue;
        }
        *k += 1;
        held.push(Held { comp: c.clone(), sequence: sequence(c) });
    }
    let placers = make_placers(&train)?;

    // Plan the held-out characters on the font without them: the completion path.
    let mut reduced = have.clone();
    for h in &held {
        reduced.remove(&h.comp.ch);
    }
    let chars: Vec<char> = held.iter().map(|h| h.comp.ch).collect();
    let popts = PlanOptions { region: opts.region, chars: Some(chars.clone()), blocks: None, max_new: None };
    // Eval writes no font: the glyph budget does not apply.
    let the_plan = plan::plan_with(&reduced, 0, table, &popts)?;
    let item_of: HashMap<char, usize> = the_plan.items.iter().enumerate().filter_map(|(i, it)| it.target.map(|c| (c, i))).collect();

    // Truth images.
    let size = opts.size;
    let truth: Vec<Vec<f32>> = held
        .par_iter()
        .map(|h| font.outline(h.comp.gid).map(|o| raster::rasterize_em(&o, em, size)).unwrap_or_else(|_| vec![0.0; size * size]))
        .collect();

    // Compose with each placer; keep the outlines of the held-out characters.
    let mut generated: Vec<HashMap<char, BezPath>> = Vec::new();
    for p in &placers {
        let glyphs = compose::compose_with(font, &the_plan, p.placer.as_ref(), em, &opts.compose, &|_, _| {})?;
        let mut m = HashMap::new();
        for (c, &i) in &item_of {
            m.insert(*c, glyphs[i].outline.clone());
        }
        generated.push(m);
    }

    let results: Vec<CharResult> = held
        .par_iter()
        .zip(&truth)
        .map(|(h, t)| {
            let item = item_of.get(&h.comp.ch).map(|&i| &the_plan.items[i]);
            let different = item.is_some_and(|it| {
                it.layout != h.comp.layout || it.parts.len() != h.comp.parts.len() || it.parts.iter().zip(&h.comp.parts).any(|(a, b)| a.ch != Some(b.0) || matches!(a.source, plan::Source::Planned(_)))
            });
            let metrics = placers
                .iter()
                .zip(&generated)
                .map(|(p, g)| {
                    let it = item?;
                    if let Some(cov) = &p.covers {
                        if !cov.contains(&h.comp.layout) || !cov.contains(&it.layout) {
                            return None;
                        }
                    }
                    let img = raster::rasterize_em(g.get(&h.comp.ch)?, em, size);
                    Some(metrics(&img, t, size))
                })
                .collect();
            CharResult {
                ch: h.comp.ch,
                layout: h.comp.layout.code(),
                held_out: h.sequence.clone(),
                planned: item.map(|it| it.sequence.clone()),
                different,
                metrics,
            }
        })
        .collect();

    let names: Vec<String> = placers.iter().map(|p| p.name.clone()).collect();
    let rows = summarise(&results, &names);
    let report = EvalReport {
        font: font.path.clone(),
        index: font.index,
        size,
        holdout: opts.holdout,
        seed: opts.seed,
        placers: names,
        car_models: Vec::new(),
        stroke_compensation: opts.compose.stroke_compensation,
        compositions: comps.len(),
        train: train.len(),
        held_out: val.len(),
        nested,
        evaluated: held.len(),
        rows,
        chars: results,
        seconds: 0.0,
    };
    if let Some((dir, columns)) = proof {
        let proof_data = ProofData { font, em, held: &held, truth: &truth, generated: &generated, report: &report };
        write_proofs(dir, &proof_data, columns)?;
    }
    Ok(EvalReport { seconds: t0.elapsed().as_secs_f64(), ..report })
}

/// Row order: layouts in `Layout::all()` order, an NL03 total after the NL03 variants, then "all".
fn row_keys(results: &[CharResult]) -> Vec<String> {
    let present: HashSet<&str> = results.iter().map(|r| r.layout.as_str()).collect();
    let mut keys = Vec::new();
    let mut any03 = 0;
    for l in Layout::all() {
        let code = l.code();
        if present.contains(code.as_str()) {
            if matches!(l, Layout::Enclosed(_)) {
                any03 += 1;
            }
            keys.push(code);
        }
        if l == Layout::Enclosed(crate::layout::Enclosure::LowerRight) && any03 > 1 {
            keys.push("NL03".into());
        }
    }
    keys.push("all".into());
    keys
}

fn in_row(key: &str, layout: &str) -> bool {
    key == "all" || key == layout || (key == "NL03" && layout.starts_with("NL03"))
}

fn summarise(results: &[CharResult], names: &[String]) -> Vec<LayoutRow> {
    row_keys(results)
        .into_iter()
        .map(|key| {
            let rs: Vec<&CharResult> = results.iter().filter(|r| in_row(&key, &r.layout)).collect();
            let placers = names
                .iter()
                .enumerate()
                .map(|(k, n)| (n.clone(), Summary::of(rs.iter().filter_map(|r| r.metrics[k].as_ref()))))
                .collect();
            LayoutRow {
                layout: key,
                count: rs.len(),
                different: rs.iter().filter(|r| r.different).count(),
                unbuilt: rs.iter().filter(|r| r.planned.is_none()).count(),
                placers,
            }
        })
        .collect()
}

impl EvalReport {
    /// The terminal table.
    pub fn table(&self) -> String {
        let mut s = String::new();
        use std::fmt::Write;
        let _ = writeln!(s, "font: {} (face {})", self.font.display(), self.index);
        let _ = writeln!(
            s,
            "compositions: {}   split seed {} / {:.0} % held out: {} train, {} held out, {} dropped (a part is held out too), {} evaluated",
            self.compositions,
            self.seed,
            self.holdout * 100.0,
            self.train,
            self.held_out,
            self.nested,
            self.evaluated
        );
        if !self.car_models.is_empty() {
            let _ = writeln!(s, "car models: {}", self.car_models.join(", "));
        }
        let _ = writeln!(
            s,
            "images: em box at {0}×{0} px; MAE/RMSE on [0,1] grey; IoU of ink ≥ 0.5; chamfer = symmetric mean ink-boundary distance in px at {0} px",
            self.size
        );
        let _ = writeln!(s, "{:<16} {:>5} {:>5} {:>5}  {:<10} {:>7} {:>7} {:>7} {:>8}", "layout", "n", "diff", "unblt", "placer", "MAE", "RMSE", "IoU", "chamfer");
        for r in &self.rows {
            for (k, name) in self.placers.iter().enumerate() {
                let head = if k == 0 {
                    format!("{:<16} {:>5} {:>5} {:>5}", r.layout, r.count, r.different, r.unbuilt)
                } else {
                    format!("{:<16} {:>5} {:>5} {:>5}", "", "", "", "")
                };
                let m = &r.placers[name];
                if m.n == 0 {
                    let _ = writeln!(s, "{head}  {name:<10} {:>7}", "—");
                } else {
                    let note = if m.n < r.count - r.unbuilt { format!("  (n={})", m.n) } else { String::new() };
                    let _ = writeln!(s, "{head}  {name:<10} {:>7.4} {:>7.4} {:>7.4} {:>8.3}{note}", m.mae, m.rmse, m.iou, m.chamfer);
                }
            }
        }
        let _ = writeln!(s, "({:.1} s)", self.seconds);
        s
    }

    /// The table as Markdown (for docs/results.md).
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        use std::fmt::Write;
        let _ = writeln!(s, "| layout | n | diff | placer | MAE | RMSE | IoU | chamfer (px) |");
        let _ = writeln!(s, "|---|---:|---:|---|---:|---:|---:|---:|");
        for r in &self.rows {
            for (k, name) in self.placers.iter().enumerate() {
                let m = &r.placers[name];
                let head = if k == 0 { format!("| {} | {} | {} ", r.layout, r.count, r.different) } else { "| | | ".to_string() };
                if m.n == 0 {
                    let _ = writeln!(s, "{head}| {name} | — | — | — | — |");
                } else {
                    let _ = writeln!(s, "{head}| {name} | {:.4} | {:.4} | {:.3} | {:.2} |", m.mae, m.rmse, m.iou, m.chamfer);
                }
            }
        }
        s
    }
}

// ---------------------------------------------------------------------------------------------
// CLI

fn load_car(models: &[PathBuf]) -> Result<Option<CarPlacer>> {
    let car = if models.is_empty() { CarPlacer::builtin()? } else { CarPlacer::from_files(models)? };
    let any = Layout::all().into_iter().any(|l| l != Layout::Single && car.has_layout(l));
    Ok(any.then_some(car))
}

/// `fontcomplete eval`: prints the table (or JSON), writes proofs; returns the exit code.
pub fn main(a: &EvalArgs) -> Result<u8> {
    let t0 = Instant::now();
    let region: Region = a.region.parse()?;
    let font = SourceFont::open(&a.font, a.index)?;
    let table_owned = a.ids.as_deref().map(IdsTable::load).transpose()?;
    let table = table_owned.as_ref().unwrap_or_else(|| IdsTable::builtin());
    let explicit = a.placer.clone();
    let names: Vec<String> = explicit.clone().unwrap_or_else(|| vec!["car".into(), "geometric".into(), "naive".into()]);
    for n in &names {
        if !matches!(n.as_str(), "car" | "geometric" | "naive" | "harvest" | "auto") {
            return Err(Error::Usage(format!("--placer: unknown placer '{n}' (auto, car, geometric, naive, harvest)")));
        }
    }
    let car = if names.iter().any(|n| n == "car") { load_car(&a.model)? } else { None };
    if car.is_none() && names.iter().any(|n| n == "car") {
        if explicit.is_some() {
            return Err(Error::Usage("--placer car: no CAR model (none built in; give --model FILE)".into()));
        }
        eprintln!("note: no CAR model built in and no --model given: evaluating geometric and naive only");
    }
    let car_sources: Vec<String> = car.as_ref().map(|c| c.sources().to_vec()).unwrap_or_default();
    let car_cell = std::sync::Mutex::new(car);
    let em = font.em_box();
    // Every placer is built as `fontcomplete` builds it, fitted on the training split only; the
    // geometric placer (fallback and CAR prior of the others) is fitted once.
    let make = |train: &[Composition]| -> Result<Vec<EvalPlacer>> {
        let geometric = GeometricPlacer::from_compositions(&font, train, em);
        let mut v = Vec::new();
        for n in &names {
            if n == "car" {
                // The model loaded above; layouts it has no model for go to geometric and are not
                // measured for car.
                if let Some(car) = car_cell.lock().unwrap().take() {
                    let covers: HashSet<Layout> = Layout::all().into_iter().filter(|&l| car.has_layout(l)).collect();
                    let placer = crate::pipeline::car_or_geometric(car.with_prior(geometric.clone()), geometric.clone());
                    v.push(EvalPlacer { name: n.clone(), placer, covers: Some(covers) });
                }
            } else {
                v.push(EvalPlacer { name: n.clone(), placer: crate::pipeline::fitted_placer(n, &font, train, &geometric, &a.model)?, covers: None });
            }
        }
        Ok(v)
    };
    let compose = compose::ComposeOptions::new(a.stroke_compensation)?;
    let opts = EvalOptions { region, holdout: a.holdout, seed: a.seed, layouts: a.layouts.clone(), max_per_layout: a.max_per_layout, size: a.size, compose };
    let mut report = evaluate(&font, table, &opts, &make, a.proof.as_deref().map(|d| (d, a.proof_columns.max(1))))?;
    report.car_models = car_sources;
    report.seconds = t0.elapsed().as_secs_f64();
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report).map_err(|e| Error::Usage(e.to_string()))?);
    } else if a.markdown {
        print!("{}", report.markdown());
    } else {
        print!("{}", report.table());
        if let Some(d) = &a.proof {
            println!("proofs: {}", d.join("index.html").display());
        }
    }
    Ok(0)
}

// ---------------------------------------------------------------------------------------------
// Proofs

struct ProofData<'a> {
    font: &'a SourceFont,
    em: Rect,
    held: &'a [Held],
    truth: &'a [Vec<f32>],
    generated: &'a [HashMap<char, BezPath>],
    report: &'a EvalReport,
}

/// Proof pixels are the metric pixels, enlarged by this factor (nearest neighbour).
const PROOF_SCALE: usize = 2;
const GUTTER: usize = 2;

/// An RGB sheet of `cols × rows` tiles.
struct Sheet {
    w: usize,
    h: usize,
    tile: usize,
    px: Vec<[u8; 3]>,
}

impl Sheet {
    fn new(cols: usize, rows: usize, size: usize) -> Sheet {
        let tile = size * PROOF_SCALE;
        let w = cols * (tile + GUTTER) + GUTTER;
        let h = rows * (tile + GUTTER) + GUTTER;
        Sheet { w, h, tile, px: vec![[200, 200, 200]; w * h] }
    }
    fn put(&mut self, col: usize, row: usize, size: usize, f: impl Fn(usize) -> [u8; 3]) {
        let x0 = GUTTER + col * (self.tile + GUTTER);
        let y0 = GUTTER + row * (self.tile + GUTTER);
        for y in 0..self.tile {
            for x in 0..self.tile {
                let k = (y / PROOF_SCALE) * size + x / PROOF_SCALE;
                self.px[(y0 + y) * self.w + x0 + x] = f(k);
            }
        }
    }
    fn save(&self, path: &Path) -> Result<()> {
        let io = |e: std::io::Error| Error::Io { path: path.to_path_buf(), source: e };
        let file = std::fs::File::create(path).map_err(io)?;
        let mut enc = png::Encoder::new(std::io::BufWriter::new(file), self.w as u32, self.h as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().map_err(|e| io(std::io::Error::other(e)))?;
        let data: Vec<u8> = self.px.iter().flatten().copied().collect();
        w.write_image_data(&data).map_err(|e| io(std::io::Error::other(e)))?;
        Ok(())
    }
}

fn grey(v: f32) -> [u8; 3] {
    let g = 255 - (v.clamp(0.0, 1.0) * 255.0).round() as u8;
    [g, g, g]
}

/// Difference colour: generated only red, truth only blue, both black, neither white.
fn diff_colour(g: f32, t: f32) -> [u8; 3] {
    let (g, t) = (g.clamp(0.0, 1.0), t.clamp(0.0, 1.0));
    let c = |v: f32| (v * 255.0).round() as u8;
    [c(1.0 - t), c(1.0 - g.max(t)), c(1.0 - g)]
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

fn write_proofs(dir: &Path, d: &ProofData<'_>, columns: usize) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::Io { path: dir.to_path_buf(), source: e })?;
    let r = d.report;
    let size = r.size;
    let idx: HashMap<char, usize> = d.held.iter().enumerate().map(|(i, h)| (h.comp.ch, i)).collect();
    let mut html = String::new();
    html.push_str("<!doctype html><meta charset=utf-8><title>fontcomplete eval</title>\n<style>body{font-family:sans-serif;margin:1em}table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}img{image-rendering:pixelated}.strip{display:flex;gap:8px;align-items:flex-start;margin:6px 0 18px}.labels div{text-align:right;font-size:12px;display:flex;align-items:center;justify-content:flex-end}.chars td{text-align:center;font-size:12px;border:none;padding:0}</style>\n");
    html.push_str(&format!(
        "<h1>fontcomplete eval: {} (face {})</h1>\n<p>Held-out split: seed {}, {:.0}% per layout class (the training split); {} compositions, {} held out, {} evaluated. Images: em box at {}×{} px (shown ×{}). MAE/RMSE on [0,1] grey, IoU of ink ≥ 0.5, chamfer = symmetric mean ink-boundary distance in px. Difference: <span style=color:red>generated only</span>, <span style=color:blue>truth only</span>, both black.</p>\n",
        html_escape(&r.font.display().to_string()),
        r.index,
        r.seed,
        r.holdout * 100.0,
        r.compositions,
        r.held_out,
        r.evaluated,
        size,
        size,
        PROOF_SCALE
    ));
    if !r.car_models.is_empty() {
        html.push_str(&format!("<p>CAR models: {}</p>\n", html_escape(&r.car_models.join(", "))));
    }
    html.push_str("<table><tr><th>layout</th><th>n</th><th>diff</th><th>placer</th><th>MAE</th><th>RMSE</th><th>IoU</th><th>chamfer</th></tr>\n");
    for row in &r.rows {
        for (k, name) in r.placers.iter().enumerate() {
            let m = &row.placers[name];
            let head = if k == 0 {
                format!("<td rowspan={n}><a href=#{l}>{l}</a></td><td rowspan={n}>{}</td><td rowspan={n}>{}</td>", row.count, row.different, n = r.placers.len(), l = row.layout)
            } else {
                String::new()
            };
            if m.n == 0 {
                html.push_str(&format!("<tr>{head}<td>{name}</td><td colspan=4>not measured</td></tr>\n"));
            } else {
                html.push_str(&format!("<tr>{head}<td>{name}</td><td>{:.4}</td><td>{:.4}</td><td>{:.3}</td><td>{:.2}</td></tr>\n", m.mae, m.rmse, m.iou, m.chamfer));
            }
        }
    }
    html.push_str("</table>\n");

    for row in r.rows.iter().filter(|row| row.layout != "all" && row.layout != "NL03") {
        let rs: Vec<&CharResult> = r.chars.iter().filter(|c| c.layout == row.layout && c.planned.is_some()).collect();
        if rs.is_empty() {
            continue;
        }
        html.push_str(&format!("<h2 id={0}>{0}</h2>\n", row.layout));
        let mut groups: Vec<(String, Vec<char>)> = vec![("sample (split order)".into(), rs.iter().take(columns).map(|c| c.ch).collect())];
        for (k, name) in r.placers.iter().enumerate() {
            let mut scored: Vec<(&CharResult, Metrics)> = rs.iter().filter_map(|c| c.metrics[k].map(|m| (*c, m))).collect();
            if scored.is_empty() {
                continue;
            }
            scored.sort_by(|a, b| b.1.iou.total_cmp(&a.1.iou).then(a.1.mae.total_cmp(&b.1.mae)));
            groups.push((format!("best for {name} (IoU)"), scored.iter().take(columns).map(|x| x.0.ch).collect()));
            let worst: Vec<char> = scored.iter().rev().take(columns).map(|x| x.0.ch).collect();
            groups.push((format!("worst for {name} (IoU)"), worst));
        }
        let arity = d.held.get(idx[&rs[0].ch]).map(|h| h.comp.parts.len()).unwrap_or(2);
        let np = r.placers.len();
        let nrows = arity + np + 1 + np;
        let mut labels: Vec<String> = (0..arity).map(|i| format!("part {}", i + 1)).collect();
        labels.extend(r.placers.iter().cloned());
        labels.push("truth".into());
        labels.extend(r.placers.iter().map(|n| format!("diff {n}")));
        for (gi, (title, chars)) in groups.iter().enumerate() {
            let mut sheet = Sheet::new(chars.len(), nrows, size);
            for (col, ch) in chars.iter().enumerate() {
                let i = idx[ch];
                let h = &d.held[i];
                for (p, (_, gid)) in h.comp.parts.iter().enumerate().take(arity) {
                    let img = d.font.outline(*gid).map(|o| raster::rasterize_em(&o, d.em, size)).unwrap_or_else(|_| vec![0.0; size * size]);
                    sheet.put(col, p, size, |k| grey(img[k]));
                }
                let t = &d.truth[i];
                for (k, g) in d.generated.iter().enumerate() {
                    let img = g.get(ch).map(|o| raster::rasterize_em(o, d.em, size)).unwrap_or_else(|| vec![0.0; size * size]);
                    sheet.put(col, arity + k, size, |q| grey(img[q]));
                    sheet.put(col, arity + np + 1 + k, size, |q| diff_colour(img[q], t[q]));
                }
                sheet.put(col, arity + np, size, |q| grey(t[q]));
            }
            let file = format!("{}-{}.png", row.layout, gi);
            sheet.save(&dir.join(&file))?;
            let step = (sheet.tile + GUTTER) as f64;
            html.push_str(&format!("<h3>{}</h3>\n<div class=strip><div class=labels style=\"padding-top:{GUTTER}px\">", html_escape(title)));
            for l in &labels {
                html.push_str(&format!("<div style=\"height:{}px;margin-bottom:{GUTTER}px\">{}</div>", sheet.tile, html_escape(l)));
            }
            html.push_str(&format!("</div><div><img src=\"{file}\" width={} height={}><table class=chars><tr>", sheet.w, sheet.h));
            for ch in chars {
                let c = r.chars.iter().find(|c| c.ch == *ch).unwrap();
                let figs: Vec<String> = c.metrics.iter().map(|m| m.map(|m| format!("{:.2}", m.iou)).unwrap_or_else(|| "–".into())).collect();
                let mark = if c.different { format!("<br>plan {}", html_escape(c.planned.as_deref().unwrap_or(""))) } else { String::new() };
                html.push_str(&format!(
                    "<td style=\"width:{step}px;max-width:{step}px\" title=\"U+{:04X} {}\">{} {}<br>{}{}</td>",
                    *ch as u32,
                    html_escape(&c.held_out),
                    ch,
                    html_escape(&c.held_out),
                    figs.join("/"),
                    mark
                ));
            }
            html.push_str("</tr></table></div></div>\n");
        }
        html.push_str(&format!("<p style=font-size:12px>IoU under each column: {}</p>\n", r.placers.join(" / ")));
    }
    let p = dir.join("index.html");
    std::fs::write(&p, html).map_err(|e| Error::Io { path: p.clone(), source: e })?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_transform_matches_brute_force() {
        let size = 9;
        let mut m = vec![false; size * size];
        m[2 * size + 3] = true;
        m[7 * size + 8] = true;
        let d = squared_distance_transform(&m, size);
        for j in 0..size {
            for i in 0..size {
                let want = [(3.0, 2.0), (8.0, 7.0)].iter().map(|(x, y)| (i as f64 - x).powi(2) + (j as f64 - y).powi(2)).fold(f64::MAX, f64::min);
                assert_eq!(d[j * size + i], want, "({i},{j})");
            }
        }
    }

    #[test]
    fn diff_colours() {
        assert_eq!(diff_colour(1.0, 0.0), [255, 0, 0]);
        assert_eq!(diff_colour(0.0, 1.0), [0, 0, 255]);
        assert_eq!(diff_colour(1.0, 1.0), [0, 0, 0]);
        assert_eq!(diff_colour(0.0, 0.0), [255, 255, 255]);
    }
}

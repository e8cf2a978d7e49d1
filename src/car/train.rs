//! Training CAR on a font's own compositions (`fontcomplete train`).
//!
//! The paper's recipe: seed-30 80/20 split, SGD with momentum 0.9, lr 2e-3 halved every 6 epochs,
//! per-layout loss weights ([`LossWeights::paper`]), random flips. NL02 starts from NL01 through the
//! switcher; fine-tuning starts from any model (`--init builtin` = the shipped one).
//!
//! **Flips.** The paper "randomly flips" the component images. Flipping parts alone would make the
//! target inconsistent with them, and mirroring left↔right would swap which part is on the left.
//! We therefore flip a whole sample (target and all its parts) along the axis that does not carry
//! the layout: top↔bottom for NL01, left↔right for NL02 — the IDS order of the parts stays valid
//! and the target stays exactly the composition of the flipped parts. NL03 is not flipped (a flip
//! would change the enclosure variant).
//!
//! **Style augmentation** (off by default; `--stroke-aug`, `--prior-jitter`). The shipped models
//! are applied zero-shot to fonts of other styles. `--stroke-aug p` makes a sample's strokes
//! heavier or lighter with probability p: target and parts alike are blended with their 3×3 max
//! (dilation) or min (erosion) filter, by a uniform random amount — up to one pixel per side at
//! 64 px, about ±30 font units — so the placement it teaches is the same at another stroke weight
//! (dilation commutes with the union of parts exactly; erosion only where parts do not touch).
//! `--prior-jitter s` (prior frame only) warps each training part image by a random scale in
//! [1 − s, 1 + s] per axis about its ink centre and a random shift in ±s of the em box: the prior a
//! model meets on another font errs differently from the fold-wise Noto priors it trains on, and a
//! model that sees only those can learn their average error instead of reading the images.

use std::collections::{BTreeMap, HashMap};
use std::path::PathBuf;
use std::time::Instant;

use candle_core::{DType, Device, Tensor, Var};
use candle_nn::{VarBuilder, VarMap};
use serde::{Deserialize, Serialize};

use super::data::{self, Dataset, Rng};
use super::loss::{LossTerms, LossWeights, car_loss};
use super::model::{self, Car, CarConfig, Frame, Fusion, ModelFile};
use super::sampler;
use crate::error::{Error, Result};
use crate::font::SourceFont;
use crate::layout::{Enclosure, Layout};
use crate::metrics::{Metrics, MetricsAcc, Summary};

/// What to train (the flags of `fontcomplete train`; [`TrainConfig::new`] has their defaults).
///
/// Model files record it (`config` in the training record).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TrainConfig {
    /// Font to learn from (its own compositions are the training data).
    pub font: PathBuf,
    /// Face index in a collection (NotoSansCJK-Regular.ttc: 2 = SC).
    pub index: u32,
    /// Layout class to train: NL01, NL02 or NL03. NL04/NL05 train a three-part model (the
    /// ablation of iterative invocation, which reuses NL01/NL02 and is what ships).
    pub layout: String,
    /// Output model file (.safetensors). A checkpoint `<out>.ckpt` is written next to it.
    pub out: Option<PathBuf>,
    /// Start from this model file, or `builtin` (the shipped model of the same class, or of NL01
    /// for NL02 through the switcher). An NL01 model given for NL02 goes through the switcher.
    pub init: Option<String>,
    /// With --init: re-initialise the regressor's last layer (zero weights, identity bias), keeping
    /// the extractor and hidden layers (e.g. NL03 from NL01).
    pub reset_head: bool,
    /// NL02 from an NL01 --init without the switcher (ablation): the NL01 regressor is used as is.
    pub no_switcher: bool,
    /// Part framing of a new model (or of one started from --init, with --reset-head): `centred`
    /// (the paper's) or `prior` (a correction of the font's geometric placement).
    pub frame: Option<Frame>,
    /// With --init: keep only the feature extractor; fusion and the whole regressor start fresh
    /// (so --fusion may differ from the init model's; the fusion ablation in the prior frame).
    pub reset_regressor: bool,
    /// Slots whose transform stays the identity (the prior, in the prior frame): `0` = the outer
    /// part of an enclosure.
    pub fixed_parts: Option<Vec<usize>>,
    /// Continue from `<out>.ckpt` (weights, momentum, epoch).
    pub resume: bool,
    pub epochs: usize,
    pub batch: usize,
    pub lr: f64,
    /// Halve the learning rate every this many epochs.
    pub lr_step: usize,
    pub momentum: f64,
    /// Seed of the train/validation split (and of shuffles and flips).
    pub seed: u64,
    pub val_fraction: f64,
    pub image_size: usize,
    /// Conv block widths (one 2× pooling per block).
    pub channels: Vec<usize>,
    /// Average-pool the part images by this factor before the CNN (sampler and losses stay at
    /// --image-size).
    pub cnn_downsample: usize,
    /// Regressor hidden widths.
    pub hidden: Vec<usize>,
    pub fusion: Fusion,
    /// Probability of flipping a sample (see module docs).
    pub flip: f64,
    /// Probability of changing a sample's stroke weight (see module docs, *Style augmentation*).
    pub stroke_aug: f64,
    /// Prior frame: move each training part off its prior by a random scale (up to ± this
    /// fraction, about its ink centre) and shift (up to ± this fraction of the em), see module docs.
    pub prior_jitter: f64,
    /// Overlap loss weight (default: the paper's table, 1 for every layout; it says "0 or 1" for
    /// NL01/NL02). 0 disables the term (loss ablation).
    pub overlap: Option<f64>,
    /// Centroid loss weight in the paper's units (256-px moments; default its table: 5e-2 for
    /// NL03, 0 otherwise).
    pub centroid: Option<f64>,
    /// Inertia loss weight in the paper's units (default its table: 1e-8 for NL03, 0 otherwise).
    pub inertia: Option<f64>,
    /// NL03 only: train on these enclosure variants (comma separated, e.g. Full,Above).
    pub variants: Vec<String>,
    /// Worker threads of the run (0: all cores / RAYON_NUM_THREADS), as recorded in the model file;
    /// the caller sets up the thread pools (training does not).
    pub threads: usize,
    /// Use at most this many training samples (quick experiments).
    pub limit: Option<usize>,
    /// Stop after the epoch during which this many minutes have elapsed.
    pub max_minutes: Option<f64>,
    /// IDS region for decompositions.
    pub region: String,
}

impl TrainConfig {
    /// The configuration `fontcomplete train FONT --layout LAYOUT` runs with (every other flag at
    /// its default).
    pub fn new(font: PathBuf, layout: &str) -> TrainConfig {
        TrainConfig {
            font,
            index: 0,
            layout: layout.to_string(),
            out: None,
            init: None,
            reset_head: false,
            no_switcher: false,
            frame: None,
            reset_regressor: false,
            fixed_parts: None,
            resume: false,
            epochs: 12,
            batch: 32,
            lr: 2e-3,
            lr_step: 6,
            momentum: 0.9,
            seed: 30,
            val_fraction: 0.2,
            image_size: 64,
            channels: vec![16, 32, 64],
            cnn_downsample: 2,
            hidden: vec![256],
            fusion: Fusion::Stack,
            flip: 0.5,
            stroke_aug: 0.0,
            prior_jitter: 0.0,
            overlap: None,
            centroid: None,
            inertia: None,
            variants: Vec::new(),
            threads: 0,
            limit: None,
            max_minutes: None,
            region: "G".to_string(),
        }
    }
}

/// The configuration as the training record holds it: the keys of the former evaluation flags
/// of `fontcomplete train` (which never trained) keep their values of a training run, so that
/// records stay as they were.
#[derive(Serialize)]
struct RecordedConfig<'a> {
    #[serde(flatten)]
    cfg: &'a TrainConfig,
    eval_only: bool,
    models: [PathBuf; 0],
    compare_geometric: bool,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct EpochRecord {
    pub epoch: usize,
    pub lr: f64,
    pub train_loss: LossTerms,
    pub seconds: f64,
    /// Validation figures per layout code ("NL01", "NL03-Full", ...) and "all" (no chamfer).
    pub val: BTreeMap<String, Summary>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TrainReport {
    pub out: PathBuf,
    pub layout: String,
    pub train_samples: usize,
    pub val_samples: usize,
    pub mean_step_seconds: f64,
    pub epochs: Vec<EpochRecord>,
    pub init: Option<String>,
}

fn merr(e: candle_core::Error) -> Error {
    Error::Model { path: PathBuf::from("<train>"), message: e.to_string() }
}

/// SGD with momentum (PyTorch semantics: `v ← μv + g; p ← p − lr·v`).
pub(crate) struct SgdMomentum {
    vars: Vec<(String, Var)>,
    pub(crate) bufs: HashMap<String, Tensor>,
    momentum: f64,
}

impl SgdMomentum {
    pub(crate) fn new(vm: &VarMap, momentum: f64) -> SgdMomentum {
        let mut vars: Vec<(String, Var)> = vm.data().lock().unwrap().iter().map(|(k, v)| (k.clone(), v.clone())).collect();
        vars.sort_by(|a, b| a.0.cmp(&b.0));
        SgdMomentum { vars, bufs: HashMap::new(), momentum }
    }
    pub(crate) fn step(&mut self, grads: &candle_core::backprop::GradStore, lr: f64) -> candle_core::Result<()> {
        for (name, var) in &self.vars {
            let Some(g) = grads.get(var.as_tensor()) else { continue };
            let buf = match self.bufs.get(name) {
                Some(b) => ((b * self.momentum)? + g)?,
                None => g.detach(),
            };
            var.set(&(var.as_tensor().detach() - (&buf * lr)?)?)?;
            self.bufs.insert(name.clone(), buf.detach());
        }
        Ok(())
    }
}

/// Which axis a sample of this layout may be flipped along (`Some(true)` = left↔right).
fn flip_axis(layout: Layout) -> Option<bool> {
    match layout {
        Layout::LeftRight | Layout::LeftMiddleRight => Some(false),
        Layout::TopBottom | Layout::TopMiddleBottom => Some(true),
        _ => None,
    }
}

/// Random changes applied to training batches (see module docs).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Augment {
    /// Probability of flipping a sample.
    pub(crate) flip: f64,
    /// Probability of dilating or eroding a sample's strokes.
    pub(crate) stroke: f64,
}

/// A batch as tensors: parts (B·P, 1, S, S), targets (B, S, S), variants (B, V) or None.
pub(crate) fn batch_tensors(
    ds: &Dataset,
    idx: &[usize],
    cfg: &CarConfig,
    augment: Option<(&mut Rng, Augment)>,
) -> candle_core::Result<(Tensor, Tensor, Option<Tensor>)> {
    let s = ds.size;
    let p = cfg.parts;
    let b = idx.len();
    let mut parts = Vec::with_capacity(b * p * s * s);
    let mut targets = Vec::with_capacity(b * s * s);
    let mut variants = vec![0f32; b * cfg.variants];
    let mut augment = augment;
    for (k, &i) in idx.iter().enumerate() {
        let smp = &ds.samples[i];
        let axis = match augment.as_mut() {
            Some((rng, aug)) => {
                if rng.unit() < aug.flip {
                    match smp.layout {
                        // Either axis: the variant input is mirrored with the image.
                        Layout::Enclosed(_) => Some(rng.unit() < 0.5),
                        l => flip_axis(l),
                    }
                } else {
                    None
                }
            }
            None => None,
        };
        // (dilate?, amount) for the whole sample.
        let stroke = match augment.as_mut() {
            Some((rng, aug)) if aug.stroke > 0.0 => (rng.unit() < aug.stroke).then(|| (rng.unit() < 0.5, rng.unit() as f32)),
            _ => None,
        };
        let prepare = |mut img: Vec<f32>| {
            if let Some(h) = axis {
                data::flip(&mut img, s, h);
            }
            if let Some((dilate, amount)) = stroke {
                data::stroke_weight(&mut img, s, dilate, amount);
            }
            img
        };
        targets.extend_from_slice(&prepare(ds.targets[smp.target].iter().map(|&x| x as f32 / 255.0).collect()));
        for &pi in &smp.parts {
            parts.extend_from_slice(&prepare(ds.parts[pi].iter().map(|&x| x as f32 / 255.0).collect()));
        }
        if cfg.variants > 0
            && let Layout::Enclosed(e) = smp.layout
        {
            let e = axis.map_or(e, |h| e.mirrored(h));
            variants[k * cfg.variants + e.index()] = 1.0;
        }
    }
    let dev = Device::Cpu;
    let parts = Tensor::from_vec(parts, (b * p, 1, s, s), &dev)?;
    let targets = Tensor::from_vec(targets, (b, s, s), &dev)?;
    let variants = if cfg.variants > 0 { Some(Tensor::from_vec(variants, (b, cfg.variants), &dev)?) } else { None };
    Ok((parts, targets, variants))
}

/// `--prior-jitter`: each part image (N, 1, S, S) warped by a random scale in [1 − j, 1 + j] per
/// axis about its ink centre and a random shift in ±j of the image (normalised units: the image
/// spans 2, so a shift of j·2·S/2 pixels at most).
pub(crate) fn jitter_parts(parts: &Tensor, rng: &mut Rng, j: f64) -> candle_core::Result<Tensor> {
    let (n, _, s, _) = parts.dims4()?;
    let v: Vec<f32> = parts.flatten_all()?.to_vec1()?;
    let mut theta = Vec::with_capacity(n * 6);
    for img in v.chunks_exact(s * s) {
        // Ink centre in normalised coordinates (x right, y down, [-1, 1]).
        let (mut m, mut mx, mut my) = (0f64, 0f64, 0f64);
        for (k, &x) in img.iter().enumerate() {
            let x = x as f64;
            m += x;
            mx += x * ((2 * (k % s) + 1) as f64 / s as f64 - 1.0);
            my += x * ((2 * (k / s) + 1) as f64 / s as f64 - 1.0);
        }
        let (cx, cy) = if m > 0.0 { (mx / m, my / m) } else { (0.0, 0.0) };
        let mut u = || 2.0 * rng.unit() - 1.0;
        let (a, d) = (1.0 + j * u(), 1.0 + j * u());
        let (tx, ty) = (2.0 * j * u(), 2.0 * j * u());
        // θ maps output to input: x_in = c + a (x_out − c) + t.
        theta.extend_from_slice(&[a as f32, 0.0, (cx * (1.0 - a) + tx) as f32, 0.0, d as f32, (cy * (1.0 - d) + ty) as f32]);
    }
    let theta = Tensor::from_vec(theta, (n, 2, 3), parts.device())?;
    sampler::warp(&parts.reshape((n, s, s))?, &theta)?.reshape((n, 1, s, s))
}

/// Forward + composition: the synthesised images (B, S, S) (plain sum of the warped parts).
pub(crate) fn synthesise(car: &Car, parts: &Tensor, variants: Option<&Tensor>, train: bool) -> candle_core::Result<Tensor> {
    let (n, _, s, _) = parts.dims4()?;
    let p = car.config.parts;
    let theta = car.forward(parts, variants, train)?.reshape((n, 2, 3))?;
    let warped = sampler::warp(&parts.reshape((n, s, s))?, &theta)?;
    warped.reshape((n / p, p, s, s))?.sum(1)
}

/// Validation figures (MAE, RMSE, IoU on `min(S, 1)`) per layout code and overall.
pub(crate) fn validate(car: &Car, ds: &Dataset, idx: &[usize]) -> candle_core::Result<BTreeMap<String, Summary>> {
    let mut acc = MetricsAcc::default();
    for chunk in idx.chunks(64) {
        let (parts, targets, variants) = batch_tensors(ds, chunk, &car.config, None)?;
        let out = synthesise(car, &parts, variants.as_ref(), false)?.clamp(0.0, 1.0)?;
        let o: Vec<f32> = out.flatten_all()?.to_vec1()?;
        let t: Vec<f32> = targets.flatten_all()?.to_vec1()?;
        let n = ds.size * ds.size;
        if let Some(dir) = std::env::var_os("FONTCOMPLETE_CAR_DUMP")
            && chunk.as_ptr() == idx.as_ptr()
        {
            let pv: Vec<f32> = parts.flatten_all()?.to_vec1()?;
            dump_strips(std::path::Path::new(&dir), ds, chunk, &pv, &o, &t);
        }
        for (k, &i) in chunk.iter().enumerate() {
            let m = Metrics::pixels(&o[k * n..(k + 1) * n], &t[k * n..(k + 1) * n]);
            acc.add(&ds.samples[i].layout.code(), &m);
            acc.add("all", &m);
        }
    }
    Ok(acc.finish())
}

/// Debugging aid: `FONTCOMPLETE_CAR_DUMP=dir` writes the first validation batch as PNG strips
/// (part 0 | part 1 | synthesised | target).
fn dump_strips(dir: &std::path::Path, ds: &Dataset, chunk: &[usize], parts: &[f32], synth: &[f32], target: &[f32]) {
    let s = ds.size;
    let n = s * s;
    let _ = std::fs::create_dir_all(dir);
    for (k, &i) in chunk.iter().enumerate().take(16) {
        let tiles = [&parts[2 * k * n..(2 * k + 1) * n], &parts[(2 * k + 1) * n..(2 * k + 2) * n], &synth[k * n..(k + 1) * n], &target[k * n..(k + 1) * n]];
        let mut img = vec![0f32; 4 * n];
        for (t, tile) in tiles.iter().enumerate() {
            for j in 0..s {
                for x in 0..s {
                    img[j * 4 * s + t * s + x] = tile[j * s + x];
                }
            }
        }
        let _ = crate::raster::save_png(&dir.join(format!("{:04}-U+{:04X}.png", k, ds.samples[i].ch as u32)), &img, 4 * s, s);
    }
}

/// Compositions of one layout class from the font, split (train, val) with the seed. With
/// `frame` = prior, each part is drawn at its geometric prior placement (see [`prior_affines`]).
pub fn layout_data(cfg: &TrainConfig, font: &SourceFont, frame: Frame) -> Result<(Dataset, Vec<usize>, Vec<usize>)> {
    let region: crate::ids::Region = cfg.region.parse()?;
    let table = crate::ids::IdsTable::builtin();
    let wanted: Vec<Enclosure> = cfg
        .variants
        .iter()
        .map(|v| {
            Enclosure::ALL
                .iter()
                .copied()
                .find(|e| format!("{e:?}").eq_ignore_ascii_case(v))
                .ok_or_else(|| Error::Usage(format!("unknown enclosure variant '{v}'")))
        })
        .collect::<Result<_>>()?;
    let all_comps = crate::plan::font_compositions(font, table, region);
    let comps: Vec<_> = all_comps
        .iter()
        .filter(|c| c.layout.class() == cfg.layout && c.parts.len() == c.layout.arity())
        .filter(|c| match c.layout {
            Layout::Enclosed(e) => wanted.is_empty() || wanted.contains(&e),
            _ => true,
        })
        .cloned()
        .collect();
    if comps.len() < 10 {
        return Err(Error::Usage(format!(
            "{}: only {} {} compositions in the font: not enough to train",
            cfg.font.display(),
            comps.len(),
            cfg.layout
        )));
    }
    let (mut train, val) = data::split(comps, cfg.seed, cfg.val_fraction);
    if let Some(l) = cfg.limit {
        train.truncate(l);
    }
    let em = font.em_box();
    let n_train = train.len();
    let mut all = train;
    all.extend(val);
    let priors = (frame == Frame::Prior).then(|| prior_affines(font, em, &all_comps, &all, n_train));
    let ds = data::build(font, em, &all, cfg.image_size, priors.as_deref());
    // `build` may drop compositions with empty glyphs; split by the original position.
    let train_chars: std::collections::HashSet<char> = all[..n_train].iter().map(|c| c.ch).collect();
    let (mut ti, mut vi) = (Vec::new(), Vec::new());
    for (k, s) in ds.samples.iter().enumerate() {
        if train_chars.contains(&s.ch) { ti.push(k) } else { vi.push(k) }
    }
    Ok((ds, ti, vi))
}

/// The loss weights of a run: the paper's table for the layout class, overridden by the flags
/// (given in the paper's units; see `loss` for the conversion).
pub fn loss_weights(cfg: &TrainConfig) -> LossWeights {
    let mut w = LossWeights::paper(&cfg.layout);
    let paper = LossWeights::from_paper(1.0, cfg.overlap.unwrap_or(w.overlap), cfg.centroid.unwrap_or(0.0), cfg.inertia.unwrap_or(0.0));
    w.overlap = paper.overlap;
    if cfg.centroid.is_some() {
        w.centroid = paper.centroid;
    }
    if cfg.inertia.is_some() {
        w.inertia = paper.inertia;
    }
    w
}

/// Folds of the training split for the priors of prior-framed training.
const PRIOR_FOLDS: usize = 4;

/// Font-unit prior placements for `samples` (the first `n_train` train, the rest validate), from
/// geometric placers that never saw the character placed: validation characters get the placer
/// fitted on all compositions but the validation ones (as `fontcomplete eval` fits it on its
/// training split); training characters, in `PRIOR_FOLDS` folds, the placer fitted without the
/// validation characters and their own fold. A placer fitted on the character itself would copy
/// its own boxes (a component seen twice in a slot has its median taken over two characters), and
/// the model would learn to trust a prior better than it ever is on new characters.
pub(crate) fn prior_affines(font: &SourceFont, em: kurbo::Rect, all_comps: &[crate::plan::Composition], samples: &[crate::plan::Composition], n_train: usize) -> Vec<Vec<kurbo::Affine>> {
    use rayon::prelude::*;
    let val: std::collections::HashSet<char> = samples[n_train..].iter().map(|c| c.ch).collect();
    let fold_of = |k: usize| if k < n_train { k % PRIOR_FOLDS } else { PRIOR_FOLDS };
    let placed: Vec<Vec<(usize, Vec<kurbo::Affine>)>> = (0..=PRIOR_FOLDS)
        .into_par_iter()
        .map(|fold| {
            let held: std::collections::HashSet<char> =
                samples.iter().enumerate().filter(|(k, _)| fold_of(*k) == fold).map(|(_, c)| c.ch).collect();
            let fit: Vec<_> = all_comps.iter().filter(|c| !val.contains(&c.ch) && !held.contains(&c.ch)).cloned().collect();
            let placer = crate::place::GeometricPlacer::from_compositions(font, &fit, em);
            samples
                .iter()
                .enumerate()
                .filter(|(k, _)| fold_of(*k) == fold)
                .map(|(k, c)| (k, composition_prior(font, em, &placer, c)))
                .collect()
        })
        .collect();
    let mut out = vec![Vec::new(); samples.len()];
    for (k, a) in placed.into_iter().flatten() {
        out[k] = a;
    }
    out
}

/// One composition placed by `placer` (identity for parts without an outline).
fn composition_prior(font: &SourceFont, em: kurbo::Rect, placer: &crate::place::GeometricPlacer, c: &crate::plan::Composition) -> Vec<kurbo::Affine> {
    use crate::place::Placer;
    use kurbo::Shape;
    let outlines: Vec<kurbo::BezPath> = c.parts.iter().map(|p| font.outline(p.1).unwrap_or_default()).collect();
    let req = crate::place::PlaceRequest {
        layout: c.layout,
        parts: c.parts.iter().zip(&outlines).map(|(p, o)| crate::place::Part { outline: o, bbox: o.bounding_box(), ch: Some(p.0) }).collect(),
        target: None,
    };
    placer.place(em, &[req]).ok().and_then(|mut v| v.pop()).unwrap_or_else(|| vec![kurbo::Affine::IDENTITY; c.parts.len()])
}

/// Loads `init` (path or "builtin") as the starting tensors for a model of `layout`, with the
/// switcher applied for NL01 → NL02, and a zero-padded variant input for NL01/NL02 → NL03.
fn init_tensors(init: &str, layout: &str, no_switcher: bool) -> Result<(CarConfig, HashMap<String, Tensor>)> {
    let mf = if init == "builtin" {
        let src = if layout == "NL02" && super::builtin_file("NL02").is_none() { "NL01" } else { layout };
        let (name, bytes) = super::builtin_file(src).ok_or_else(|| Error::Usage(format!("no builtin model for {src}")))?;
        ModelFile::from_bytes(bytes, std::path::Path::new(name))?
    } else {
        ModelFile::read(std::path::Path::new(init))?
    };
    let mut tensors = mf.tensors;
    let mut config = mf.config.clone();
    if mf.config.layout == "NL01" && layout == "NL02" && !no_switcher {
        model::apply_switcher(&mut tensors, config.parts).map_err(merr)?;
    }
    let want_variants = if layout == "NL03" { Enclosure::ALL.len() } else { 0 };
    if config.variants != want_variants {
        // Regressor input = features ++ one-hot variant: add/remove zero columns of the first layer.
        let name = if config.hidden.is_empty() { "regressor.out.weight".to_string() } else { "regressor.0.weight".to_string() };
        if let Some(w) = tensors.get(&name) {
            let (rows, cols) = w.dims2().map_err(merr)?;
            let base = cols - config.variants;
            let w2 = w.narrow(1, 0, base).map_err(merr)?;
            let w2 = if want_variants > 0 {
                Tensor::cat(&[w2, Tensor::zeros((rows, want_variants), DType::F32, &Device::Cpu).map_err(merr)?], 1).map_err(merr)?
            } else {
                w2
            };
            tensors.insert(name, w2);
        }
        config.variants = want_variants;
    }
    config.layout = layout.to_string();
    Ok((config, tensors))
}

/// Sets the VarMap's variables from `tensors`; the regressor's last layer may be absent (it then
/// keeps its fresh zero/identity initialisation).
fn set_vars(vm: &VarMap, tensors: &HashMap<String, Tensor>, what: &str) -> Result<()> {
    let data = vm.data().lock().unwrap();
    // --reset-regressor keeps only the extractor: fusion and regressor then start fresh.
    let regressor_reset = !tensors.keys().any(|k| k.starts_with("regressor."));
    for (name, var) in data.iter() {
        let Some(t) = tensors.get(name) else {
            // Absent from the start tensors = reset: keeps its fresh initialisation.
            if name.starts_with("regressor.out.") || (regressor_reset && !name.starts_with("extractor.")) {
                continue;
            }
            return Err(Error::Usage(format!("{what}: tensor '{name}' missing")));
        };
        if t.dims() != var.dims() {
            return Err(Error::Usage(format!("{what}: tensor '{name}' has shape {:?}, model needs {:?}", t.dims(), var.dims())));
        }
        var.set(t).map_err(merr)?;
    }
    Ok(())
}

fn ckpt_path(out: &std::path::Path) -> PathBuf {
    let mut s = out.as_os_str().to_owned();
    s.push(".ckpt");
    PathBuf::from(s)
}

/// Where a run starts: the model configuration, its tensors (none: fresh), and the state a
/// resumed run continues with.
struct Start {
    config: CarConfig,
    tensors: Option<HashMap<String, Tensor>>,
    first_epoch: usize,
    history: Vec<EpochRecord>,
    momentum: HashMap<String, Tensor>,
}

/// The starting model: from the checkpoint (`--resume`), from an `--init` model, or fresh; checked
/// against the configuration.
fn starting_model(cfg: &TrainConfig, ckpt: &std::path::Path) -> Result<Start> {
    let mut start = if cfg.resume && ckpt.exists() {
        resumed(ckpt)?
    } else {
        let (config, tensors) = match &cfg.init {
            Some(init) => initial(cfg, init)?,
            None => (fresh(cfg), None),
        };
        Start { config, tensors, first_epoch: 0, history: Vec::new(), momentum: HashMap::new() }
    };
    let config = &mut start.config;
    if config.image_size != cfg.image_size {
        return Err(Error::Usage(format!(
            "the starting model uses {}px images; pass --image-size {}",
            config.image_size, config.image_size
        )));
    }
    if let (Some(f), false) = (&cfg.fixed_parts, cfg.resume) {
        config.fixed = f.clone();
    }
    if config.parts != CarConfig::default_for(&cfg.layout).parts {
        return Err(Error::Usage(format!("the starting model takes {} parts; {} needs {}", config.parts, cfg.layout, CarConfig::default_for(&cfg.layout).parts)));
    }
    Ok(start)
}

/// `--resume`: weights, momentum buffers, next epoch and history from the checkpoint.
fn resumed(ckpt: &std::path::Path) -> Result<Start> {
    let bytes = std::fs::read(ckpt).map_err(|source| Error::Io { path: ckpt.to_path_buf(), source })?;
    let mf = ModelFile::from_bytes(&bytes, ckpt)?;
    let rec: serde_json::Value = serde_json::from_str(mf.train_record.as_deref().unwrap_or("{}")).unwrap_or_default();
    let first_epoch = rec["next_epoch"].as_u64().unwrap_or(0) as usize;
    let history = serde_json::from_value(rec["epochs"].clone()).unwrap_or_default();
    let mut momentum = HashMap::new();
    let mut t = HashMap::new();
    for (k, v) in mf.tensors {
        if let Some(n) = k.strip_prefix("momentum.") {
            momentum.insert(n.to_string(), v);
        } else {
            t.insert(k, v);
        }
    }
    log::info!("resuming from {} at epoch {}", ckpt.display(), first_epoch + 1);
    Ok(Start { config: mf.config, tensors: Some(t), first_epoch, history, momentum })
}

/// `--init`: the init model's configuration and tensors, with the resets the flags ask for.
fn initial(cfg: &TrainConfig, init: &str) -> Result<(CarConfig, Option<HashMap<String, Tensor>>)> {
    let (mut c, mut t) = init_tensors(init, &cfg.layout, cfg.no_switcher)?;
    // The inference correction scales were calibrated for the init model used zero-shot; a
    // model trained on the font it will complete starts trusting its own correction again.
    c.correction_scale = 1.0;
    c.variant_scale.clear();
    if cfg.reset_head {
        t.remove("regressor.out.weight");
        t.remove("regressor.out.bias");
    }
    if cfg.reset_regressor {
        t.retain(|k, _| k.starts_with("extractor."));
        c.fusion = cfg.fusion;
        c.hidden = cfg.hidden.clone();
    }
    if let Some(f) = cfg.frame {
        if f != c.frame && !cfg.reset_head && !cfg.reset_regressor {
            return Err(Error::Usage(format!("--frame {f:?} differs from the --init model's: add --reset-head")));
        }
        c.frame = f;
    }
    Ok((c, Some(t)))
}

/// A new model of the configured shape.
fn fresh(cfg: &TrainConfig) -> CarConfig {
    let mut c = CarConfig::default_for(&cfg.layout);
    c.image_size = cfg.image_size;
    c.channels = cfg.channels.clone();
    c.cnn_downsample = cfg.cnn_downsample;
    c.hidden = cfg.hidden.clone();
    c.fusion = cfg.fusion;
    c.frame = cfg.frame.unwrap_or_default();
    c
}

/// The model and its optimiser, set to the starting tensors and momentum buffers.
fn init_model(cfg: &TrainConfig, start: &mut Start) -> Result<(VarMap, Car, SgdMomentum)> {
    let vm = VarMap::new();
    let vb = VarBuilder::from_varmap(&vm, DType::F32, &Device::Cpu);
    let car = Car::new(start.config.clone(), vb).map_err(merr)?;
    if let Some(t) = &start.tensors {
        set_vars(&vm, t, "starting model")?;
    }
    let mut opt = SgdMomentum::new(&vm, cfg.momentum);
    opt.bufs = std::mem::take(&mut start.momentum);
    Ok((vm, car, opt))
}

/// Seconds spent in optimiser steps and their number, over the run.
#[derive(Default)]
struct StepTime(f64, usize);

impl StepTime {
    fn mean(&self) -> f64 {
        self.0 / self.1.max(1) as f64
    }
}

/// What one epoch works with.
struct Epoch<'a> {
    cfg: &'a TrainConfig,
    ds: &'a Dataset,
    train_idx: &'a [usize],
    weights: &'a LossWeights,
    out: &'a std::path::Path,
}

/// One pass over the training samples (shuffled with the epoch's seed) at `lr`: the mean loss terms.
fn train_epoch(e: &Epoch<'_>, car: &Car, opt: &mut SgdMomentum, rng: &mut Rng, epoch: usize, lr: f64, step_time: &mut StepTime) -> Result<LossTerms> {
    let cfg = e.cfg;
    let steps_per_epoch = e.train_idx.len().div_ceil(cfg.batch);
    let mut order = e.train_idx.to_vec();
    Rng(cfg.seed.wrapping_add(epoch as u64 * 7919)).shuffle(&mut order);
    let bar = indicatif::ProgressBar::new(steps_per_epoch as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} {msg} ({eta})")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_prefix(format!("epoch {}/{}", epoch + 1, cfg.epochs));
    let (mut sum, mut count) = (LossTerms::default(), 0usize);
    let mut running = None::<f32>;
    let mut last_log = Instant::now();
    for (k, chunk) in order.chunks(cfg.batch).enumerate() {
        if chunk.len() < 2 {
            continue; // batch norm needs more than one sample
        }
        let ts = Instant::now();
        let augment = Augment { flip: cfg.flip, stroke: cfg.stroke_aug };
        let (parts, targets, variants) = batch_tensors(e.ds, chunk, &car.config, Some((&mut *rng, augment))).map_err(merr)?;
        let parts = if cfg.prior_jitter > 0.0 { jitter_parts(&parts, rng, cfg.prior_jitter).map_err(merr)? } else { parts };
        let synth = synthesise(car, &parts, variants.as_ref(), true).map_err(merr)?;
        let (loss, terms) = car_loss(&synth, &targets, e.weights).map_err(merr)?;
        if !terms.total.is_finite() {
            return Err(Error::Model { path: e.out.to_path_buf(), message: format!("loss diverged at epoch {} step {k}", epoch + 1) });
        }
        let grads = loss.backward().map_err(merr)?;
        opt.step(&grads, lr).map_err(merr)?;
        step_time.0 += ts.elapsed().as_secs_f64();
        step_time.1 += 1;
        sum.pixel += terms.pixel;
        sum.overlap += terms.overlap;
        sum.centroid += terms.centroid;
        sum.inertia += terms.inertia;
        sum.total += terms.total;
        count += 1;
        let r = running.map_or(terms.total, |r| 0.98 * r + 0.02 * terms.total);
        running = Some(r);
        bar.set_message(format!("loss {r:.4}"));
        bar.inc(1);
        if bar.is_hidden() && last_log.elapsed().as_secs() >= 60 {
            log::info!(
                "epoch {} step {}/{} running loss {r:.4} ({:.3}s/step)",
                epoch + 1,
                k + 1,
                steps_per_epoch,
                step_time.0 / step_time.1 as f64
            );
            last_log = Instant::now();
        }
    }
    bar.finish_and_clear();
    let c = count.max(1) as f32;
    Ok(LossTerms {
        pixel: sum.pixel / c,
        overlap: sum.overlap / c,
        centroid: sum.centroid / c,
        inertia: sum.inertia / c,
        total: sum.total / c,
    })
}

/// The epoch's line on stderr.
fn log_epoch(cfg: &TrainConfig, rec: &EpochRecord) {
    let all = rec.val.get("all").copied().unwrap_or_default();
    let mean = &rec.train_loss;
    log::info!(
        "epoch {}/{} lr {:.2e} loss {:.4} (pixel {:.4} overlap {:.4} centroid {:.4} inertia {:.5}) | val MAE {:.4} RMSE {:.4} IoU {:.4} | {:.0}s",
        rec.epoch,
        cfg.epochs,
        rec.lr,
        mean.total,
        mean.pixel,
        mean.overlap,
        mean.centroid,
        mean.inertia,
        all.mae,
        all.rmse,
        all.iou,
        rec.seconds
    );
}

/// The training record model files carry (JSON): configuration, sample counts, history.
fn training_record(cfg: &TrainConfig, train_samples: usize, val_samples: usize, next_epoch: usize, history: &[EpochRecord], step_time: &StepTime) -> String {
    let config = RecordedConfig { cfg, eval_only: false, models: [], compare_geometric: false };
    serde_json::json!({
        "font": cfg.font, "index": cfg.index, "config": config, "train_samples": train_samples,
        "val_samples": val_samples, "next_epoch": next_epoch, "epochs": history,
        "mean_step_seconds": step_time.mean(),
    })
    .to_string()
}

/// Writes the model (`out`) and the resumable checkpoint (weights and momentum buffers).
fn save_checkpoint(out: &std::path::Path, ckpt: &std::path::Path, config: &CarConfig, vm: &VarMap, opt: &SgdMomentum, record: String) -> Result<()> {
    model::save_model(out, config, vm, Some(record.clone()))?;
    let mut tensors = model::varmap_tensors(vm);
    let mut names: Vec<&String> = opt.bufs.keys().collect();
    names.sort();
    for n in names {
        tensors.push((format!("momentum.{n}"), opt.bufs[n].clone()));
    }
    let mut md = HashMap::new();
    md.insert(model::META_CONFIG.to_string(), serde_json::to_string(config).unwrap());
    md.insert(model::META_TRAIN.to_string(), record);
    model::save_tensors(ckpt, &tensors, md)
}

/// Trains one layout class ([`TrainConfig`]): writes the model after every epoch (and a resumable
/// checkpoint `<out>.ckpt`) and returns the history.
pub fn train(cfg: &TrainConfig) -> Result<TrainReport> {
    if !matches!(cfg.layout.as_str(), "NL01" | "NL02" | "NL03" | "NL04" | "NL05") {
        return Err(Error::Usage(format!("--layout {}: CAR models are trained for NL01 to NL05", cfg.layout)));
    }
    let out = cfg.out.clone().ok_or_else(|| Error::Usage("train: -o/--out is required".into()))?;
    let t0 = Instant::now();
    let font = SourceFont::open(&cfg.font, cfg.index)?;

    // Data and starting model.
    let ckpt = ckpt_path(&out);
    let mut start = starting_model(cfg, &ckpt)?;
    let (ds, train_idx, val_idx) = layout_data(cfg, &font, start.config.frame)?;
    log::info!(
        "{} {}: {} training / {} validation samples, {} part images, {:?} frame ({:.1}s)",
        cfg.font.display(),
        cfg.layout,
        train_idx.len(),
        val_idx.len(),
        ds.parts.len(),
        start.config.frame,
        t0.elapsed().as_secs_f64()
    );
    let (vm, car, mut opt) = init_model(cfg, &mut start)?;

    // Epochs.
    let weights = loss_weights(cfg);
    let mut rng = Rng(cfg.seed ^ 0xC0FFEE);
    for _ in 0..start.first_epoch {
        rng.next_u64();
    }
    let mut history = std::mem::take(&mut start.history);
    let mut step_time = StepTime::default();
    let e = Epoch { cfg, ds: &ds, train_idx: &train_idx, weights: &weights, out: &out };
    for epoch in start.first_epoch..cfg.epochs {
        let te = Instant::now();
        let lr = cfg.lr * 0.5f64.powi((epoch / cfg.lr_step.max(1)) as i32);
        let train_loss = train_epoch(&e, &car, &mut opt, &mut rng, epoch, lr, &mut step_time)?;
        let val = validate(&car, &ds, &val_idx).map_err(merr)?;
        let rec = EpochRecord { epoch: epoch + 1, lr, train_loss, seconds: te.elapsed().as_secs_f64(), val };
        log_epoch(cfg, &rec);
        history.push(rec);
        let record = training_record(cfg, train_idx.len(), val_idx.len(), epoch + 1, &history, &step_time);
        save_checkpoint(&out, &ckpt, &start.config, &vm, &opt, record)?;
        if let Some(m) = cfg.max_minutes
            && t0.elapsed().as_secs_f64() > m * 60.0
            && epoch + 1 < cfg.epochs
        {
            log::info!("stopping after epoch {}: --max-minutes {m} reached", epoch + 1);
            break;
        }
    }

    // Report.
    Ok(TrainReport {
        out,
        layout: cfg.layout.clone(),
        train_samples: train_idx.len(),
        val_samples: val_idx.len(),
        mean_step_seconds: step_time.mean(),
        epochs: history,
        init: cfg.init.clone(),
    })
}

#[cfg(test)]
mod bench {
    use super::*;
    #[test]
    #[ignore]
    fn bench_step() {
        for (chs, size, ds) in [(vec![16, 32, 64, 64], 64, 1), (vec![16, 32, 64], 64, 2), (vec![16, 32, 32], 64, 2), (vec![32, 64, 64], 64, 2)] {
            let vm = VarMap::new();
            let vb = VarBuilder::from_varmap(&vm, DType::F32, &Device::Cpu);
            let mut c = CarConfig::default_for("NL01");
            c.channels = chs.clone();
            c.image_size = size;
            c.cnn_downsample = ds;
            let car = Car::new(c, vb).unwrap();
            let parts = Tensor::rand(0f32, 1f32, (64, 1, size, size), &Device::Cpu).unwrap();
            let tgt = Tensor::rand(0f32, 1f32, (32, size, size), &Device::Cpu).unwrap();
            let mut opt = SgdMomentum::new(&vm, 0.9);
            for it in 0..3 {
                let t = Instant::now();
                let f = car.features(&parts, true).unwrap();
                let tf = t.elapsed().as_secs_f64();
                let s = synthesise(&car, &parts, None, true).unwrap();
                let tfw = t.elapsed().as_secs_f64();
                let (l, _) = car_loss(&s, &tgt, &LossWeights::paper("NL01")).unwrap();
                let g = l.backward().unwrap();
                let tb = t.elapsed().as_secs_f64();
                opt.step(&g, 1e-3).unwrap();
                let tt = Instant::now();
                let _g2 = car.features(&parts, true).unwrap().sum_all().unwrap().backward().unwrap();
                let tfb = tt.elapsed().as_secs_f64();
                let tt = Instant::now();
                let th = Var::from_tensor(&Tensor::rand(0.9f32, 1.1f32, (64, 2, 3), &Device::Cpu).unwrap()).unwrap();
                let _g3 = sampler::warp(&parts.reshape((64, size, size)).unwrap(), th.as_tensor()).unwrap().sum_all().unwrap().backward().unwrap();
                let tsb = tt.elapsed().as_secs_f64();
                if it == 2 { eprintln!("features fwd+bwd {tfb:.3}s sampler fwd+bwd {tsb:.3}s"); }
                let _ = f;
                if it == 2 { eprintln!("{chs:?} {size}: features {tf:.3}s fwd {:.3}s bwd {:.3}s total {:.3}s", tfw - tf, tb - tfw, t.elapsed().as_secs_f64()); }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 16×16 image with a 4×6 block of ink off the centre.
    fn block() -> Tensor {
        let v: Vec<f32> = (0..256).map(|k| if (2..6).contains(&(k % 16)) && (3..9).contains(&(k / 16)) { 1.0 } else { 0.0 }).collect();
        Tensor::from_vec(v, (1, 1, 16, 16), &Device::Cpu).unwrap()
    }

    #[test]
    fn prior_jitter_is_identity_at_zero_and_moves_ink_within_its_bounds() {
        let img = block();
        let same = jitter_parts(&img, &mut Rng(1), 0.0).unwrap();
        let d: f32 = (same - &img).unwrap().abs().unwrap().max_all().unwrap().to_scalar().unwrap();
        assert!(d < 1e-5, "zero jitter changed the image by {d}");
        let mut rng = Rng(7);
        let mut moved = 0;
        for _ in 0..20 {
            let out: Vec<f32> = jitter_parts(&img, &mut rng, 0.2).unwrap().flatten_all().unwrap().to_vec1().unwrap();
            let mass: f32 = out.iter().sum();
            // Area scales by 1/(a·d), a, d in [0.8, 1.2]; the block stays in the image.
            assert!((24.0 / 1.44 - 0.5..=24.0 / 0.64 + 0.5).contains(&mass), "mass {mass}");
            // Ink centre: shifted by at most 0.2 of the half-width (+ scaling about the centre: none).
            let cx: f32 = out.iter().enumerate().map(|(k, v)| v * (k % 16) as f32).sum::<f32>() / mass;
            assert!((cx - 3.5).abs() <= 0.2 * 16.0 + 0.5, "centre x {cx}");
            if (cx - 3.5).abs() > 0.1 {
                moved += 1;
            }
        }
        assert!(moved > 10, "jitter hardly moved the ink");
    }
}

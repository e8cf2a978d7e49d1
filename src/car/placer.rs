//! The `car` placer: runs the CAR models over batches of place requests, with a feature cache.
//!
//! NL01/NL02/NL03 run their own model; NL04/NL05 invoke the NL01/NL02 model twice (first two parts
//! → intermediate, then intermediate + third part), or a three-part model when one is loaded.

use std::collections::HashMap;
use std::hash::{Hash, Hasher};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use candle_core::{DType, Device, Tensor};
use kurbo::{Affine, BezPath, PathEl, Rect, Shape};
use rayon::prelude::*;

use super::model::{self, Car, Frame, ModelFile};
use super::builtin::BUILTIN;
use super::frames::{theta_to_font_affine, theta_to_font_residual};
use crate::error::{Error, Result};
use crate::layout::Layout;
use crate::place::{GeometricPlacer, PlaceRequest, Placer};
use crate::raster;

fn outline_key(model: &str, path: &BezPath, em: Rect, prior: Option<Affine>) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    model.hash(&mut h);
    if let Some(a) = prior {
        for v in a.as_coeffs() {
            v.to_bits().hash(&mut h);
        }
    }
    for v in [em.width(), em.height()] {
        v.to_bits().hash(&mut h);
    }
    for el in path.elements() {
        let pts: &[kurbo::Point] = match el {
            PathEl::MoveTo(a) => {
                0u8.hash(&mut h);
                std::slice::from_ref(a)
            }
            PathEl::LineTo(a) => {
                1u8.hash(&mut h);
                std::slice::from_ref(a)
            }
            PathEl::QuadTo(a, b) => {
                2u8.hash(&mut h);
                for p in [a, b] {
                    p.x.to_bits().hash(&mut h);
                    p.y.to_bits().hash(&mut h);
                }
                &[]
            }
            PathEl::CurveTo(a, b, c) => {
                3u8.hash(&mut h);
                for p in [a, b, c] {
                    p.x.to_bits().hash(&mut h);
                    p.y.to_bits().hash(&mut h);
                }
                &[]
            }
            PathEl::ClosePath => {
                4u8.hash(&mut h);
                &[]
            }
        };
        for p in pts {
            p.x.to_bits().hash(&mut h);
            p.y.to_bits().hash(&mut h);
        }
    }
    h.finish()
}

/// Rows of every regressor call (the default batch): see `CarPlacer::run`.
const HEAD_ROWS: usize = 64;

/// One model invocation (two parts, or three for a three-part model).
struct Job<'a> {
    model: &'static str,
    parts: Vec<std::borrow::Cow<'a, BezPath>>,
    /// Font-unit prior placement of each part (prior-framed models; identity otherwise).
    prior: Vec<Affine>,
    /// Intermediate images are unique: not worth caching.
    cache: bool,
    variant: Option<usize>,
}

/// The `car` placer.
pub struct CarPlacer {
    models: HashMap<String, Car>,
    sources: Vec<String>,
    /// Feature maps (C, s, s) per (model, outline, frame, em size).
    cache: Mutex<HashMap<u64, Tensor>>,
    /// The font's own geometric placer: the prior of prior-framed models.
    prior: Option<GeometricPlacer>,
    /// Requests per model call.
    pub batch: usize,
}

impl CarPlacer {
    fn empty() -> CarPlacer {
        CarPlacer { models: HashMap::new(), sources: Vec::new(), cache: Mutex::new(HashMap::new()), prior: None, batch: 64 }
    }

    /// The embedded default models.
    pub fn builtin() -> Result<CarPlacer> {
        let mut p = CarPlacer::empty();
        for (_, name, bytes) in BUILTIN {
            p.add(ModelFile::from_bytes(bytes, Path::new(name))?, name)?;
        }
        Ok(p)
    }

    /// The embedded models, with the layout class of the model file `path` replaced by it (so a
    /// model fine-tuned for NL01 only still leaves NL02/NL03 to the defaults).
    pub fn from_file(path: &Path) -> Result<CarPlacer> {
        CarPlacer::from_files(&[path.to_path_buf()])
    }

    /// Like [`CarPlacer::from_file`] for several model files.
    pub fn from_files(paths: &[PathBuf]) -> Result<CarPlacer> {
        let mut p = CarPlacer::builtin()?;
        for path in paths {
            p.add(ModelFile::read(path)?, &path.display().to_string())?;
        }
        Ok(p)
    }

    /// Only the given model files, no defaults.
    pub fn only_files(paths: &[PathBuf]) -> Result<CarPlacer> {
        let mut p = CarPlacer::empty();
        for path in paths {
            p.add(ModelFile::read(path)?, &path.display().to_string())?;
        }
        Ok(p)
    }

    /// Sets the prior of prior-framed models: the geometric placer fitted on the font being
    /// completed (or, in evaluation, on its training split).
    pub fn with_prior(mut self, prior: GeometricPlacer) -> CarPlacer {
        self.prior = Some(prior);
        self.cache.lock().unwrap().clear();
        self
    }

    /// Whether any model needs a prior ([`CarPlacer::with_prior`]).
    pub fn needs_prior(&self) -> bool {
        self.models.values().any(|m| m.config.frame == Frame::Prior)
    }

    fn add(&mut self, mf: ModelFile, name: &str) -> Result<()> {
        let car = mf.build(Path::new(name))?;
        let layout = car.config.layout.clone();
        self.sources.retain(|s| !s.starts_with(&format!("{layout}=")));
        self.sources.push(format!("{layout}={name}"));
        self.models.insert(layout, car);
        self.cache.lock().unwrap().clear();
        Ok(())
    }

    /// "NL01=models/car-nl01.safetensors", ... (for reports).
    pub fn sources(&self) -> &[String] {
        &self.sources
    }

    pub fn has_layout(&self, layout: Layout) -> bool {
        match layout {
            Layout::Single => true,
            Layout::LeftMiddleRight => self.models.contains_key("NL01") || self.models.contains_key("NL04"),
            Layout::TopMiddleBottom => self.models.contains_key("NL02") || self.models.contains_key("NL05"),
            l => self.models.contains_key(l.class()),
        }
    }

    fn model(&self, class: &str) -> Result<&Car> {
        self.models.get(class).ok_or_else(|| Error::model("car", format!("no CAR model for {class}")))
    }

    fn prior_placer(&self) -> Result<&GeometricPlacer> {
        self.prior.as_ref().ok_or_else(|| Error::model("car", "a prior-framed CAR model needs the font's geometric placer (CarPlacer::with_prior)"))
    }

    /// Feature maps for a list of (outline, prior, cacheable) under one model, from the cache or
    /// computed in one batch.
    fn features(&self, class: &'static str, em: Rect, outlines: &[(&BezPath, Affine, bool)]) -> Result<Vec<Tensor>> {
        let car = self.model(class)?;
        let frame = car.config.frame;
        let keys: Vec<u64> = outlines.iter().map(|(p, a, _)| outline_key(class, p, em, (frame == Frame::Prior).then_some(*a))).collect();
        let mut out: Vec<Option<Tensor>> = {
            let cache = self.cache.lock().unwrap();
            keys.iter().zip(outlines).map(|(k, (_, _, c))| if *c { cache.get(k).cloned() } else { None }).collect()
        };
        let mut missing: Vec<usize> = (0..outlines.len()).filter(|&i| out[i].is_none()).collect();
        // Outlines repeated within the batch are computed once.
        missing.sort_by_key(|&i| keys[i]);
        missing.dedup_by_key(|i| keys[*i]);
        if !missing.is_empty() {
            // Drawn at the CNN's resolution by exact area coverage: the same as drawing at
            // `image_size` and average-pooling (what training does, with tiny-skia), up to that
            // rasteriser's 8-bit supersampled coverage, at a fraction of the cost.
            let side = car.cnn_size();
            let mut pix = Vec::with_capacity(missing.len() * side * side);
            for &i in &missing {
                let (p, a, _) = outlines[i];
                match frame {
                    Frame::Centred => pix.extend(raster::coverage(p, raster::centred_to_pixels(em, p.bounding_box(), side), side)),
                    Frame::Prior => pix.extend(raster::coverage(p, raster::em_to_pixels(em, side) * a, side)),
                }
            }
            let f = car.features_at_cnn_size(pix, missing.len(), 1, side).map_err(merr)?;
            let mut cache = self.cache.lock().unwrap();
            for (k, &i) in missing.iter().enumerate() {
                let t = f.get(k).map_err(merr)?;
                if outlines[i].2 {
                    cache.insert(keys[i], t.clone());
                }
                out[i] = Some(t);
            }
        }
        let mut by_key: HashMap<u64, Tensor> = HashMap::new();
        for (i, t) in out.iter().enumerate() {
            if let Some(t) = t {
                by_key.entry(keys[i]).or_insert_with(|| t.clone());
            }
        }
        Ok(keys.iter().map(|k| by_key[k].clone()).collect())
    }

    /// Runs jobs of one model in one batch → font-unit affines of the parts.
    fn run(&self, em: Rect, class: &'static str, jobs: &[&Job<'_>]) -> Result<Vec<Vec<Affine>>> {
        let car = self.model(class)?;
        let np = car.config.parts;
        if let Some(j) = jobs.iter().find(|j| j.parts.len() != np) {
            return Err(Error::model("car", format!("{class} model takes {np} parts, job has {}", j.parts.len())));
        }
        let outlines: Vec<(&BezPath, Affine, bool)> =
            jobs.iter().flat_map(|j| j.parts.iter().zip(&j.prior).map(move |(p, a)| (p.as_ref(), *a, j.cache))).collect();
        let feats = self.features(class, em, &outlines)?;
        // The regressor always sees HEAD_ROWS rows (zeros after the jobs): the matrix product
        // takes other paths for fewer rows, whose sums differ in the last bit, and a job's
        // placement must not depend on which other jobs share its batch (the harvest placer asks
        // its fallback for some requests only, the composer retries a few glyphs).
        let rows = jobs.len().max(HEAD_ROWS);
        let pad = feats.first().map(|f| f.zeros_like()).transpose().map_err(merr)?;
        let per_slot: Vec<Tensor> = (0..np)
            .map(|s| {
                let mut v: Vec<&Tensor> = feats.iter().skip(s).step_by(np).collect();
                v.extend(pad.iter().cycle().take(rows - jobs.len()));
                Tensor::stack(&v, 0)
            })
            .collect::<candle_core::Result<_>>()
            .map_err(merr)?;
        let variant = if car.config.variants > 0 {
            let mut v = vec![0f32; rows * car.config.variants];
            for (k, j) in jobs.iter().enumerate() {
                if let Some(i) = j.variant {
                    v[k * car.config.variants + i] = 1.0;
                }
            }
            Some(Tensor::from_vec(v, (rows, car.config.variants), &Device::Cpu).map_err(merr)?)
        } else {
            None
        };
        let mut theta: Vec<f32> = car.head(&per_slot, variant.as_ref()).and_then(|t| t.to_dtype(DType::F32)?.flatten_all()?.to_vec1()).map_err(merr)?;
        for (k, job) in jobs.iter().enumerate() {
            let scale = car.config.scale_for(job.variant);
            if scale != 1.0 {
                for (m, t) in theta[k * np * 6..(k + 1) * np * 6].iter_mut().enumerate() {
                    let i = model::IDENTITY[m % 6];
                    *t = i + scale * (*t - i);
                }
            }
        }
        let frame = car.config.frame;
        Ok(jobs
            .iter()
            .enumerate()
            .map(|(k, j)| {
                (0..np)
                    .map(|p| {
                        let th: [f32; 6] = theta[(k * np + p) * 6..(k * np + p) * 6 + 6].try_into().unwrap();
                        match frame {
                            Frame::Centred => theta_to_font_affine(&th, em, j.parts[p].bounding_box()),
                            Frame::Prior => theta_to_font_residual(&th, em) * j.prior[p],
                        }
                    })
                    .collect()
            })
            .collect())
    }

    /// Runs jobs grouped by model, in batches of `self.batch`, batches in parallel.
    fn run_all(&self, em: Rect, jobs: &[Job<'_>]) -> Result<Vec<Vec<Affine>>> {
        let mut out = vec![Vec::new(); jobs.len()];
        let mut groups: HashMap<&'static str, Vec<usize>> = HashMap::new();
        for (i, j) in jobs.iter().enumerate() {
            groups.entry(j.model).or_default().push(i);
        }
        let mut chunks: Vec<(&'static str, Vec<usize>)> = Vec::new();
        let mut models: Vec<&'static str> = groups.keys().copied().collect();
        models.sort_unstable();
        for m in models {
            for c in groups[m].chunks(self.batch.max(1)) {
                chunks.push((m, c.to_vec()));
            }
        }
        // Per chunk: its job indices and their placements.
        type ChunkResult = Result<(Vec<usize>, Vec<Vec<Affine>>)>;
        let results: Vec<ChunkResult> = chunks
            .into_par_iter()
            .map(|(m, idx)| {
                let js: Vec<&Job> = idx.iter().map(|&i| &jobs[i]).collect();
                Ok((idx, self.run(em, m, &js)?))
            })
            .collect();
        for r in results {
            let (idx, affs) = r?;
            for (i, a) in idx.into_iter().zip(affs) {
                out[i] = a;
            }
        }
        Ok(out)
    }

    /// The prior placement of every request (identity for centred models).
    fn priors(&self, em: Rect, requests: &[PlaceRequest<'_>]) -> Result<Vec<Vec<Affine>>> {
        if !self.needs_prior() {
            return Ok(requests.iter().map(|r| vec![Affine::IDENTITY; r.parts.len()]).collect());
        }
        self.prior_placer()?.place(em, requests)
    }
}

fn merr(e: candle_core::Error) -> Error {
    Error::model("car", e.to_string())
}

/// The first two parts of a three-part request, placed by `a`, as one outline (the intermediate of
/// iterative invocation).
fn first_two(a: &[Affine], r: &PlaceRequest<'_>) -> BezPath {
    let mut inter = transformed(a[0], r.parts[0].outline);
    inter.extend(transformed(a[1], r.parts[1].outline));
    inter
}

fn transformed(a: Affine, p: &BezPath) -> BezPath {
    let mut q = p.clone();
    q.apply_affine(a);
    q
}

impl Placer for CarPlacer {
    fn name(&self) -> &str {
        "car"
    }

    fn place(&self, em: Rect, requests: &[PlaceRequest<'_>]) -> Result<Vec<Vec<Affine>>> {
        let mut out: Vec<Vec<Affine>> = requests.iter().map(|r| vec![Affine::IDENTITY; r.parts.len()]).collect();
        for r in requests {
            if r.parts.len() != r.layout.arity() {
                return Err(Error::Internal(format!("{} request with {} parts", r.layout.code(), r.parts.len())));
            }
        }
        let priors = self.priors(em, requests)?;
        let prior_of = |class: &str| self.models.get(class).is_some_and(|m| m.config.frame == Frame::Prior);
        // Stage 1: every two-part layout; three-part layouts with a three-part model; the first
        // two parts of NL04/NL05 for centred iterative invocation.
        let mut jobs = Vec::new();
        let mut owner = Vec::new();
        // Three-part requests placed by a prior-framed two-part model: the prior places all
        // three, then one invocation refines (first two parts as one, third part).
        let mut prior_iter = Vec::new();
        for (i, r) in requests.iter().enumerate() {
            let borrowed = |n: usize| -> Vec<std::borrow::Cow<'_, BezPath>> { r.parts[..n].iter().map(|p| std::borrow::Cow::Borrowed(p.outline)).collect() };
            let (model, variant): (&'static str, _) = match r.layout {
                Layout::Single => continue,
                Layout::LeftRight => ("NL01", None),
                Layout::TopBottom => ("NL02", None),
                Layout::LeftMiddleRight | Layout::TopMiddleBottom => {
                    let (three, two) = if r.layout == Layout::LeftMiddleRight { ("NL04", "NL01") } else { ("NL05", "NL02") };
                    if self.models.contains_key(three) {
                        jobs.push(Job { model: three, parts: borrowed(3), prior: priors[i].clone(), cache: true, variant: None });
                        owner.push(i);
                        continue;
                    }
                    if prior_of(two) {
                        prior_iter.push((i, two));
                        continue;
                    }
                    (two, None)
                }
                Layout::Enclosed(e) => ("NL03", Some(e.index())),
            };
            jobs.push(Job { model, parts: borrowed(2), prior: priors[i][..2].to_vec(), cache: true, variant });
            owner.push(i);
        }
        let first = self.run_all(em, &jobs)?;
        // Stage 2: NL04/NL05 — the composed first two parts are one part next to the third.
        let mut jobs2 = Vec::new();
        let mut owner2 = Vec::new();
        for (k, &i) in owner.iter().enumerate() {
            let r = &requests[i];
            out[i][..first[k].len()].copy_from_slice(&first[k]);
            if r.parts.len() == 3 && first[k].len() == 2 {
                jobs2.push(Job {
                    model: jobs[k].model,
                    parts: vec![std::borrow::Cow::Owned(first_two(&first[k], r)), std::borrow::Cow::Borrowed(r.parts[2].outline)],
                    prior: vec![Affine::IDENTITY; 2],
                    cache: false,
                    variant: None,
                });
                owner2.push(i);
            }
        }
        for &(i, two) in &prior_iter {
            let r = &requests[i];
            out[i].copy_from_slice(&priors[i]);
            jobs2.push(Job {
                model: two,
                parts: vec![std::borrow::Cow::Owned(first_two(&priors[i], r)), std::borrow::Cow::Owned(transformed(priors[i][2], r.parts[2].outline))],
                prior: vec![Affine::IDENTITY; 2],
                cache: false,
                variant: None,
            });
            owner2.push(i);
        }
        let second = self.run_all(em, &jobs2)?;
        for (k, &i) in owner2.iter().enumerate() {
            let (ai, a2) = (second[k][0], second[k][1]);
            out[i][0] = ai * out[i][0];
            out[i][1] = ai * out[i][1];
            out[i][2] = a2 * out[i][2];
        }
        Ok(out)
    }
}

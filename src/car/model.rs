//! The CAR network: a shared CNN feature extractor, a fusion module and an MLP regressor that
//! outputs one 2×3 affine (PyTorch `affine_grid` convention, see [`super::sampler`]) per part.
//!
//! Model files are safetensors: the tensors (`extractor.*`, `fusion.*`, `regressor.*`, f32) and a
//! metadata entry `fontcomplete.car` holding the [`CarConfig`] as JSON (plus `fontcomplete.train`,
//! the training record, when the file was written by `car::train`).

use std::collections::HashMap;
use std::path::Path;

use candle_core::{D, DType, Device, Module, ModuleT, Result, Tensor};
use candle_nn::{BatchNorm, Conv2d, Linear, VarBuilder, VarMap};
use serde::{Deserialize, Serialize};

/// How part features are fused before the regressor (supplementary "Fusion Strategies").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Fusion {
    /// Concatenate all parts' features, in IDS order (the paper's best strategy).
    Stack,
    /// AdaIN: each part's feature map takes the channel statistics of the other part's.
    Adain,
    /// Cross attention: each part's feature tokens attend to the other part's.
    Attention,
    /// No fusion (ablation): each part's transform is regressed from its own features (and a
    /// one-hot of its slot), blind to the other part.
    None,
}

/// The frame each part image is drawn in before the CNN sees it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Frame {
    /// The paper's: each part centred on its ink box at the em scale; the model predicts the whole
    /// placement.
    #[default]
    Centred,
    /// Each part drawn in the em box where the font's own geometric placer puts it (a prior fitted
    /// on the font being completed); the model predicts a correction of that placement, and its
    /// zero-weight/identity-bias last layer starts exactly at the prior.
    Prior,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CarConfig {
    /// Layout class the model was trained for: "NL01", "NL02" or "NL03".
    pub layout: String,
    /// Image side in pixels (images are `image_size²`).
    pub image_size: usize,
    /// The CNN sees the part images average-pooled by this factor (1 = full resolution); the
    /// sampler and the losses always work at `image_size`.
    #[serde(default = "one")]
    pub cnn_downsample: usize,
    /// Output channels of the conv blocks; each block is conv3×3-BN-ReLU + 2×2 max-pool.
    pub channels: Vec<usize>,
    /// Hidden widths of the regressor MLP (its last layer, 6·parts outputs, comes on top).
    pub hidden: Vec<usize>,
    pub fusion: Fusion,
    /// Parts per request (2: NL04/NL05 use iterative invocation of 2-part models).
    pub parts: usize,
    /// Length of the one-hot layout-variant input of the regressor (9 for NL03, else 0).
    pub variants: usize,
    /// How part images are framed (absent in older model files: centred).
    #[serde(default)]
    pub frame: Frame,
    /// Slots whose transform is fixed to the identity (with the prior frame: left at the prior),
    /// e.g. `[0]` for the outer part of an enclosure, which fonts draw at its final size.
    #[serde(default)]
    pub fixed: Vec<usize>,
    /// Inference only: the predicted correction is scaled by this about the identity,
    /// `θ' = I + s·(θ − I)` (prior frame: 0 = the prior, 1 = the model as trained). Calibrated
    /// on development fonts, never on the evaluation fonts (`scripts/calibrate_scale.py`).
    #[serde(default = "unit_scale")]
    pub correction_scale: f32,
    /// Inference only, NL03: the correction scale per enclosure variant (`Enclosure::index`
    /// order), overriding `correction_scale` where given; empty = `correction_scale` for all.
    /// Calibrated like it, per variant (`scripts/calibrate_scale.py`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub variant_scale: Vec<f32>,
}

fn unit_scale() -> f32 {
    1.0
}

fn one() -> usize {
    1
}

impl CarConfig {
    /// The inference correction scale of a request of this enclosure variant (or none).
    pub fn scale_for(&self, variant: Option<usize>) -> f32 {
        variant.and_then(|v| self.variant_scale.get(v).copied()).unwrap_or(self.correction_scale)
    }

    pub fn default_for(layout: &str) -> CarConfig {
        CarConfig {
            layout: layout.to_string(),
            image_size: 64,
            cnn_downsample: 2,
            channels: vec![16, 32, 64],
            hidden: vec![256],
            fusion: Fusion::Stack,
            parts: if matches!(layout, "NL04" | "NL05") { 3 } else { 2 },
            variants: if layout == "NL03" { crate::layout::Enclosure::ALL.len() } else { 0 },
            frame: Frame::Centred,
            fixed: Vec::new(),
            correction_scale: 1.0,
            variant_scale: Vec::new(),
        }
    }
    /// Side of the final feature map.
    pub fn feature_side(&self) -> usize {
        (self.image_size / self.cnn_downsample.max(1)) >> self.channels.len()
    }
    pub fn feature_channels(&self) -> usize {
        *self.channels.last().unwrap_or(&1)
    }
    /// Length of one part's flattened feature.
    pub fn feature_len(&self) -> usize {
        self.feature_channels() * self.feature_side() * self.feature_side()
    }
}

/// A 3×3 convolution (padding 1, no bias) written as im2col (shifted views) + matmul. candle's
/// CPU conv2d backward goes through a slow conv_transpose2d and a huge-kernel conv; this form's
/// backward is matmuls and slicing, several times faster for our small images. The weight has
/// candle's / PyTorch's layout (O, C, 3, 3).
struct Conv3 {
    weight: Tensor,
}

impl Conv3 {
    fn forward(&self, x: &Tensor) -> Result<Tensor> {
        let (n, c, h, w) = x.dims4()?;
        let o = self.weight.dim(0)?;
        let wm = self.weight.reshape((o, c * 9))?;
        if !x.track_op() && x.dtype() == DType::F32 {
            let xs: Vec<f32> = x.flatten_all()?.to_vec1()?;
            return Tensor::from_vec(self.infer(&xs, n, c, h, w)?, (n, o, h, w), x.device());
        }
        let xp = x.pad_with_zeros(2, 1, 1)?.pad_with_zeros(3, 1, 1)?;
        let mut shifts = Vec::with_capacity(9);
        for dy in 0..3 {
            for dx in 0..3 {
                shifts.push(xp.narrow(2, dy, h)?.narrow(3, dx, w)?);
            }
        }
        let cols = Tensor::stack(&shifts, 2)?.reshape((n, c * 9, h * w))?;
        wm.broadcast_matmul(&cols)?.reshape((n, o, h, w))
    }

    /// Inference on plain data, `n` images of `c` × `h` × `w` → `n` × `o` × `h` × `w`: the im2col
    /// columns written in one pass over the input (the padded, shifted and stacked tensors of
    /// [`Conv3::forward`] each cost a copy, and candle's stack and reshape of narrowed tensors two
    /// more), handed to the same matrix product, so the result is the same to the bit.
    fn infer(&self, xs: &[f32], n: usize, c: usize, h: usize, w: usize) -> Result<Vec<f32>> {
        let o = self.weight.dim(0)?;
        let wm = self.weight.reshape((o, c * 9))?;
        let mut cols = vec![0f32; n * c * 9 * h * w];
        for (img, out) in xs.chunks_exact(h * w).zip(cols.chunks_exact_mut(9 * h * w)) {
            for (k, plane) in out.chunks_exact_mut(h * w).enumerate() {
                let (dy, dx) = (k / 3, k % 3);
                for y in 0..h {
                    let Some(sy) = (y + dy).checked_sub(1).filter(|&sy| sy < h) else { continue };
                    let (src, dst) = (&img[sy * w..(sy + 1) * w], &mut plane[y * w..(y + 1) * w]);
                    // dst[xx] = src[xx + dx - 1] where that is inside the row
                    match dx {
                        0 => dst[1..].copy_from_slice(&src[..w - 1]),
                        1 => dst.copy_from_slice(src),
                        _ => dst[..w - 1].copy_from_slice(&src[1..]),
                    }
                }
            }
        }
        let cols = Tensor::from_vec(cols, (n, c * 9, h * w), &Device::Cpu)?;
        wm.broadcast_matmul(&cols)?.flatten_all()?.to_vec1()
    }
}

// CAR's feature pass at inference (`Car::features_at_cnn_size`) keeps every image channels last,
// `h` × `w` × `c`: a pixel's channels are contiguous, so the im2col row of a 3×3 neighbourhood is
// three runs of 3·c values of the zero-padded image, batch norm and pooling write contiguous
// runs, and nothing is transposed between blocks (the planes the head reads are made once, at
// the end). It sums each output in another order than candle's conv ops, so its features differ
// from theirs in the last bits (tested against them with a tolerance).

/// The weights of a 3×3 convolution (O, C, 3, 3) as the (9·C, O) matrix of channels-last
/// im2col rows: row (dy·3 + dx)·C + c.
fn weight_rows_channels_last(weight: &Tensor) -> Result<Tensor> {
    let (o, c, _, _) = weight.dims4()?;
    weight.permute((2, 3, 1, 0))?.contiguous()?.reshape((9 * c, o))
}

/// Defines a function whose body is compiled twice, for AVX2 and for x86-64's baseline (SSE2,
/// which the loops are vectorised for otherwise), and run as the first where the processor has
/// AVX2: the same operations in the same order on wider registers — no fused multiply-add, which
/// would round differently — so the same bits either way.
macro_rules! with_avx2 {
    ($(#[$m:meta])* fn $name:ident($($a:ident: $t:ty),* $(,)?) $body:block) => {
        $(#[$m])*
        fn $name($($a: $t),*) {
            #[inline(always)]
            fn body($($a: $t),*) $body
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2")]
                fn wide($($a: $t),*) {
                    body($($a),*)
                }
                if std::arch::is_x86_feature_detected!("avx2") {
                    // SAFETY: the processor has AVX2 (checked just above).
                    return unsafe { wide($($a),*) };
                }
            }
            body($($a),*)
        }
    };
}

/// Each of `n` images (`h` × `w` × `c`) zero-padded by one pixel, handed to `each` in turn
/// (one buffer, reused).
fn for_each_padded(xs: &[f32], c: usize, h: usize, w: usize, mut each: impl FnMut(&[f32])) {
    let pw = w + 2;
    let mut padded = vec![0f32; (h + 2) * pw * c];
    for img in xs.chunks_exact(h * w * c) {
        for (src, dst) in img.chunks_exact(w * c).zip(padded.chunks_exact_mut(pw * c).skip(1)) {
            dst[c..c + w * c].copy_from_slice(src);
        }
        each(&padded);
    }
}

/// A 3×3 convolution (padding 1) of `n` channels-last images `h` × `w` × `c` → `n` × `h` × `w`
/// × `o`: one matrix product of the im2col rows of the whole batch with `rows`
/// ([`weight_rows_channels_last`]).
fn conv3_channels_last(rows: &Tensor, xs: &[f32], n: usize, c: usize, h: usize, w: usize) -> Result<Vec<f32>> {
    let (k9, run, pw) = (9 * c, 3 * c, w + 2);
    let mut out = Vec::with_capacity(n * h * w * rows.dim(1)?);
    // A few images per product, so that their im2col rows are still in the cache when the
    // product reads them (a whole batch's are megabytes).
    let per = (IM2COL_FLOATS / (h * w * k9)).max(1);
    for chunk in xs.chunks(per * h * w * c) {
        let m = chunk.len() / c;
        // Every value written once (no zeroed buffer first).
        let mut cols: Vec<f32> = Vec::with_capacity(m * k9);
        for_each_padded(chunk, c, h, w, |padded| {
            for y in 0..h {
                for x in 0..w {
                    for dy in 0..3 {
                        let at = ((y + dy) * pw + x) * c;
                        cols.extend_from_slice(&padded[at..at + run]);
                    }
                }
            }
        });
        let cols = Tensor::from_vec(cols, (m, k9), &Device::Cpu)?;
        out.extend(cols.matmul(rows)?.flatten_all()?.to_vec1::<f32>()?);
    }
    Ok(out)
}

/// The size of one product's im2col rows in [`conv3_channels_last`] (1 MiB).
const IM2COL_FLOATS: usize = 1 << 18;

/// [`conv3_channels_last`] of one-channel images into 16 channels (the first block), summed
/// directly: its im2col rows would be nine values long, where the matrix product spends more on
/// packing than on multiplying. `None` for other shapes.
fn conv3_one_channel(rows: &Tensor, xs: &[f32], n: usize, h: usize, w: usize) -> Result<Option<Vec<f32>>> {
    const O: usize = 16;
    if rows.dims() != [9, O] {
        return Ok(None);
    }
    let wk: Vec<f32> = rows.flatten_all()?.to_vec1()?;
    let mut taps = [[0f32; O]; 9];
    for (t, r) in taps.iter_mut().zip(wk.chunks_exact(O)) {
        t.copy_from_slice(r);
    }
    let mut out = vec![0f32; n * h * w * O];
    one_channel_taps(&taps, xs, h, w, &mut out);
    Ok(Some(out))
}

with_avx2! {
    /// The sums of [`conv3_one_channel`]: each image padded, every pixel's nine neighbours times
    /// the nine taps of the 16 output channels.
    fn one_channel_taps(taps: &[[f32; 16]; 9], xs: &[f32], h: usize, w: usize, out: &mut [f32]) {
        const O: usize = 16;
        let pw = w + 2;
        // Padded here, not by `for_each_padded`: a closure handed to it is compiled on its own,
        // for the baseline, and this loop would lose its AVX2 copy (checked in the binary).
        let mut padded = vec![0f32; (h + 2) * pw];
        for (img, dst) in xs.chunks_exact(h * w).zip(out.chunks_exact_mut(h * w * O)) {
            for (src, row) in img.chunks_exact(w).zip(padded.chunks_exact_mut(pw).skip(1)) {
                row[1..1 + w].copy_from_slice(src);
            }
            for y in 0..h {
                let (r0, r1, r2) = (&padded[y * pw..], &padded[(y + 1) * pw..], &padded[(y + 2) * pw..]);
                for x in 0..w {
                    let v = [r0[x], r0[x + 1], r0[x + 2], r1[x], r1[x + 1], r1[x + 2], r2[x], r2[x + 1], r2[x + 2]];
                    let mut acc = [0f32; O];
                    for (t, &vk) in taps.iter().zip(&v) {
                        for (a, &wv) in acc.iter_mut().zip(t) {
                            *a += vk * wv;
                        }
                    }
                    dst[(y * w + x) * O..(y * w + x + 1) * O].copy_from_slice(&acc);
                }
            }
        }
    }
}

/// Batch norm at inference, ReLU and 2×2 max-pool in one pass over `n` channels-last images
/// `h` × `w` × `c` → `h`/2 × `w`/2 × `c`. The normalisation is folded into one multiply-add per
/// value (`(x − mean) / √(var + eps) · weight + bias` = `x · scale + shift`).
fn bn_relu_pool_channels_last(bn: &BatchNorm, x: &[f32], n: usize, c: usize, h: usize, w: usize) -> Result<Vec<f32>> {
    let mean: Vec<f32> = bn.running_mean().to_vec1()?;
    let var: Vec<f32> = bn.running_var().to_vec1()?;
    let eps = bn.eps() as f32;
    let (wt, bias): (Vec<f32>, Vec<f32>) = match bn.weight_and_bias() {
        Some((a, b)) => (a.to_vec1()?, b.to_vec1()?),
        None => (vec![1.0; c], vec![0.0; c]),
    };
    let scale: Vec<f32> = (0..c).map(|ch| wt[ch] / (var[ch] + eps).sqrt()).collect();
    let shift: Vec<f32> = (0..c).map(|ch| bias[ch] - mean[ch] * scale[ch]).collect();
    let (ho, wo) = (h / 2, w / 2);
    let mut out = vec![0f32; n * ho * wo * c];
    // The normalisation is monotonic in x (rising for scale ≥ 0, falling for scale < 0), and so is
    // its rounding: the largest of the four normalised values is the normalised largest (or
    // smallest) value, to the bit. One multiply-add per output instead of four.
    let rising: Vec<bool> = scale.iter().map(|&s| s >= 0.0).collect();
    pool_normalised(x, &mut out, (&scale, &shift, &rising), c, h, w);
    Ok(out)
}

with_avx2! {
    /// The pass of [`bn_relu_pool_channels_last`]: per output pixel and channel, the largest (or
    /// smallest) of four values, normalised, ReLU.
    fn pool_normalised(x: &[f32], out: &mut [f32], norm: (&[f32], &[f32], &[bool]), c: usize, h: usize, w: usize) {
        let (scale, shift, rising) = norm;
        let (ho, wo) = (h / 2, w / 2);
        for (src, dst) in x.chunks_exact(h * w * c).zip(out.chunks_exact_mut(ho * wo * c)) {
            for (i, d) in dst.chunks_exact_mut(c).enumerate() {
                let (yy, xx) = (i / wo, i % wo);
                let at = |y: usize, x: usize| (y * w + x) * c;
                let (p0, p1, p2, p3) = (at(2 * yy, 2 * xx), at(2 * yy, 2 * xx + 1), at(2 * yy + 1, 2 * xx), at(2 * yy + 1, 2 * xx + 1));
                let (s0, s1, s2, s3) = (&src[p0..p0 + c], &src[p1..p1 + c], &src[p2..p2 + c], &src[p3..p3 + c]);
                let quads = s0.iter().zip(s1).zip(s2.iter().zip(s3));
                for ((out, ((&a, &b), (&e, &g))), ((&sc, &sh), &up)) in d.iter_mut().zip(quads).zip(scale.iter().zip(shift).zip(rising)) {
                    let (hi, lo) = (a.max(b).max(e.max(g)), a.min(b).min(e.min(g)));
                    *out = ((if up { hi } else { lo }) * sc + sh).max(0.0);
                }
            }
        }
    }
}

/// `avg_pool2d(d)` of `n` single-channel `s` × `s` images, in candle's order of summation.
fn avg_pool(x: &[f32], n: usize, s: usize, d: usize) -> Vec<f32> {
    let so = s / d;
    let scale = (1f64 / (d * d) as f64) as f32;
    let mut out = vec![0f32; n * so * so];
    for (src, dst) in x.chunks_exact(s * s).zip(out.chunks_exact_mut(so * so)) {
        for y in 0..so {
            for xx in 0..so {
                let mut sum = 0f32;
                for m in 0..d {
                    for k in 0..d {
                        sum += src[(d * y + m) * s + d * xx + k];
                    }
                }
                dst[y * so + xx] = sum * scale;
            }
        }
    }
    out
}

#[allow(dead_code)]
struct Block {
    conv: Conv3,
    bn: BatchNorm,
    _unused: Option<Conv2d>,
}

pub struct Car {
    pub config: CarConfig,
    blocks: Vec<Block>,
    attn: Option<(Linear, Linear, Linear)>,
    layers: Vec<Linear>,
    out: Linear,
}

/// The identity affine, as the 6 regressor outputs of one part.
pub const IDENTITY: [f32; 6] = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0];

impl Car {
    /// Builds the network, creating (in a `VarMap` builder) or reading its variables. New variables
    /// get the paper's initialisation of the last layer: zero weights, identity bias.
    pub fn new(config: CarConfig, vb: VarBuilder) -> Result<Car> {
        let side = config.image_size / config.cnn_downsample.max(1);
        if !config.image_size.is_multiple_of(config.cnn_downsample.max(1)) || !side.is_multiple_of(1 << config.channels.len()) || config.feature_side() == 0 {
            candle_core::bail!(
                "image size {} / {} not divisible by 2^{}",
                config.image_size,
                config.cnn_downsample,
                config.channels.len()
            );
        }
        if matches!(config.fusion, Fusion::Adain | Fusion::Attention) && config.parts != 2 {
            candle_core::bail!("AdaIN/attention fusion is implemented for 2 parts");
        }
        let mut blocks = Vec::new();
        let mut cin = 1;
        for (i, &c) in config.channels.iter().enumerate() {
            let conv_cfg = candle_nn::Conv2dConfig { padding: 1, ..Default::default() };
            let conv = candle_nn::conv2d_no_bias(cin, c, 3, conv_cfg, vb.pp(format!("extractor.{i}.conv")))?;
            let conv = Conv3 { weight: conv.weight().clone() };
            let bn = candle_nn::batch_norm(c, candle_nn::BatchNormConfig::default(), vb.pp(format!("extractor.{i}.bn")))?;
            blocks.push(Block { conv, bn, _unused: None });
            cin = c;
        }
        let c = config.feature_channels();
        let attn = if config.fusion == Fusion::Attention {
            let f = vb.pp("fusion");
            Some((candle_nn::linear(c, c, f.pp("q"))?, candle_nn::linear(c, c, f.pp("k"))?, candle_nn::linear(c, c, f.pp("v"))?))
        } else {
            None
        };
        let mut layers = Vec::new();
        // Without fusion one regressor, shared by the slots, sees one part (+ its slot one-hot).
        let (per_part, regressed) = if config.fusion == Fusion::None { (config.parts, 1) } else { (0, config.parts) };
        let mut din = config.feature_len() * regressed + per_part + config.variants;
        for (i, &h) in config.hidden.iter().enumerate() {
            layers.push(candle_nn::linear(din, h, vb.pp(format!("regressor.{i}")))?);
            din = h;
        }
        let nout = 6 * regressed;
        let ov = vb.pp("regressor.out");
        let w = ov.get_with_hints((nout, din), "weight", candle_nn::Init::Const(0.0))?;
        let bias: Vec<f32> = (0..regressed).flat_map(|_| IDENTITY).collect();
        let b = ov.get_with_hints(nout, "bias", candle_nn::Init::Const(0.0))?;
        if b.is_variable() && b.abs()?.sum_all()?.to_scalar::<f32>()? == 0.0 {
            // A freshly created variable: set the identity bias in place.
            let var = candle_core::Var::from_tensor(&b)?;
            var.set(&Tensor::from_vec(bias, nout, b.device())?)?;
        }
        let out = Linear::new(w, Some(b));
        Ok(Car { config, blocks, attn, layers, out })
    }

    /// Feature maps of part images (N, 1, S, S) → (N, C, s, s).
    pub fn features(&self, imgs: &Tensor, train: bool) -> Result<Tensor> {
        if !train && !imgs.track_op() && imgs.dtype() == DType::F32 {
            return self.features_infer(imgs);
        }
        let mut x = if self.config.cnn_downsample > 1 { imgs.avg_pool2d(self.config.cnn_downsample)? } else { imgs.clone() };
        for b in &self.blocks {
            x = b.conv.forward(&x)?;
            x = b.bn.forward_t(&x, train)?;
            x = x.relu()?.max_pool2d(2)?;
        }
        Ok(x)
    }

    /// [`Car::features`] at inference on plain data: the same operations, without a tensor (and
    /// its allocation and pass over the data) per operation, channels last; the same features
    /// up to float rounding (tested).
    fn features_infer(&self, imgs: &Tensor) -> Result<Tensor> {
        let (n, c0, s, _) = imgs.dims4()?;
        let d = self.config.cnn_downsample.max(1);
        let mut x: Vec<f32> = imgs.flatten_all()?.to_vec1()?;
        let mut side = s;
        if d > 1 {
            x = avg_pool(&x, n, s, d);
            side = s / d;
        }
        self.features_at_cnn_size(x, n, c0, side)
    }

    /// The side of the images the CNN sees: `image_size` over `cnn_downsample`.
    pub fn cnn_size(&self) -> usize {
        self.config.image_size / self.config.cnn_downsample.max(1)
    }

    /// [`Car::features`] at inference of `n` images of `c` planes already at the CNN's
    /// resolution ([`Car::cnn_size`]: drawn there instead of drawn at `image_size` and pooled).
    pub fn features_at_cnn_size(&self, mut x: Vec<f32>, n: usize, c0: usize, side: usize) -> Result<Tensor> {
        let (mut c, mut side) = (c0, side);
        // One-channel input: channels last and planes are the same layout.
        if c0 != 1 {
            candle_core::bail!("part images have one channel, got {c0}");
        }
        for b in &self.blocks {
            let rows = weight_rows_channels_last(&b.conv.weight)?;
            let o = rows.dim(1)?;
            let y = match if c == 1 { conv3_one_channel(&rows, &x, n, side, side)? } else { None } {
                Some(y) => y,
                None => conv3_channels_last(&rows, &x, n, c, side, side)?,
            };
            x = bn_relu_pool_channels_last(&b.bn, &y, n, o, side, side)?;
            c = o;
            side /= 2;
        }
        // The head reads (N, C, s, s): the last maps back to planes.
        let plane = side * side;
        let mut planes = vec![0f32; x.len()];
        for (src, dst) in x.chunks_exact(plane * c).zip(planes.chunks_exact_mut(plane * c)) {
            for (px, chans) in src.chunks_exact(c).enumerate() {
                for (ch, &v) in chans.iter().enumerate() {
                    dst[ch * plane + px] = v;
                }
            }
        }
        Tensor::from_vec(planes, (n, c, side, side), &Device::Cpu)
    }

    /// Fusion + regressor: one feature map (B, C, s, s) per part (IDS order) and the optional
    /// one-hot variant (B, V) → theta (B, parts, 2, 3).
    pub fn head(&self, feats: &[Tensor], variant: Option<&Tensor>) -> Result<Tensor> {
        let b = feats[0].dim(0)?;
        if self.config.fusion == Fusion::None {
            let p = self.config.parts;
            let mut thetas = Vec::with_capacity(p);
            for (slot, f) in feats.iter().enumerate() {
                let mut onehot = vec![0f32; b * p];
                for k in 0..b {
                    onehot[k * p + slot] = 1.0;
                }
                let mut xs = vec![f.flatten_from(1)?, Tensor::from_vec(onehot, (b, p), f.device())?];
                if self.config.variants > 0 {
                    xs.push(match variant {
                        Some(v) => v.clone(),
                        None => Tensor::zeros((b, self.config.variants), DType::F32, f.device())?,
                    });
                }
                thetas.push(self.regress(Tensor::cat(&xs, 1)?)?);
            }
            return self.fix(Tensor::stack(&thetas, 1)?.reshape((b, p, 2, 3))?);
        }
        let fused: Vec<Tensor> = match self.config.fusion {
            Fusion::Stack => feats.to_vec(),
            Fusion::None => unreachable!(),
            Fusion::Adain => vec![adain(&feats[0], &feats[1])?, adain(&feats[1], &feats[0])?],
            Fusion::Attention => {
                let (q, k, v) = self.attn.as_ref().expect("attention layers");
                let tok = |f: &Tensor| -> Result<Tensor> { f.flatten_from(2)?.transpose(1, 2)?.contiguous() };
                let (t0, t1) = (tok(&feats[0])?, tok(&feats[1])?);
                let att = |a: &Tensor, o: &Tensor| -> Result<Tensor> {
                    let d = a.dim(2)? as f64;
                    let s = (q.forward(a)?.matmul(&k.forward(o)?.transpose(1, 2)?)? / d.sqrt())?;
                    candle_nn::ops::softmax(&s, D::Minus1)?.matmul(&v.forward(o)?)
                };
                vec![att(&t0, &t1)?, att(&t1, &t0)?]
            }
        };
        let mut parts: Vec<Tensor> = fused.iter().map(|f| f.flatten_from(1)).collect::<Result<_>>()?;
        if self.config.variants > 0 {
            match variant {
                Some(v) => parts.push(v.clone()),
                None => parts.push(Tensor::zeros((b, self.config.variants), DType::F32, feats[0].device())?),
            }
        }
        self.fix(self.regress(Tensor::cat(&parts, 1)?)?.reshape((b, self.config.parts, 2, 3))?)
    }

    /// Replaces the transforms of the fixed slots by the identity (no gradient reaches them).
    fn fix(&self, theta: Tensor) -> Result<Tensor> {
        if self.config.fixed.is_empty() {
            return Ok(theta);
        }
        let (b, p, _, _) = theta.dims4()?;
        let mut keep = vec![1f32; p * 6];
        let mut ident = vec![0f32; p * 6];
        for &slot in self.config.fixed.iter().filter(|&&s| s < p) {
            for k in 0..6 {
                keep[slot * 6 + k] = 0.0;
                ident[slot * 6 + k] = IDENTITY[k];
            }
        }
        let keep = Tensor::from_vec(keep, (1, p, 2, 3), theta.device())?;
        let ident = Tensor::from_vec(ident, (1, p, 2, 3), theta.device())?;
        theta.broadcast_mul(&keep)?.broadcast_add(&ident)?.reshape((b, p, 2, 3))
    }

    /// The MLP regressor: (B, din) → (B, 6·k).
    fn regress(&self, mut x: Tensor) -> Result<Tensor> {
        for l in &self.layers {
            x = l.forward(&x)?.relu()?;
        }
        // The last layer sees its input scaled by 1/√width: with zero-initialised weights, one SGD
        // step changes theta by lr·g·|x|², and |x|² grows with the width (hundreds here), which
        // made the first steps shrink every part out of the image (see models/README.md).
        let width = x.dim(1)? as f64;
        let x = (x / width.sqrt())?;
        self.out.forward(&x)
    }

    /// Whole forward pass: part images (B·parts, 1, S, S), parts of a request consecutive.
    pub fn forward(&self, imgs: &Tensor, variant: Option<&Tensor>, train: bool) -> Result<Tensor> {
        let f = self.features(imgs, train)?;
        let (n, c, h, w) = f.dims4()?;
        let p = self.config.parts;
        let f = f.reshape((n / p, p, c, h, w))?;
        let feats: Vec<Tensor> = (0..p).map(|i| f.narrow(1, i, 1)?.squeeze(1)).collect::<Result<_>>()?;
        self.head(&feats, variant)
    }
}

/// AdaIN (supplementary eq.): `σ(g)·(f − μ(f))/σ(f) + μ(g)`, statistics per channel over space.
fn adain(f: &Tensor, g: &Tensor) -> Result<Tensor> {
    let stats = |x: &Tensor| -> Result<(Tensor, Tensor)> {
        let x = x.flatten_from(2)?;
        let mu = x.mean_keepdim(2)?;
        let var = x.broadcast_sub(&mu)?.sqr()?.mean_keepdim(2)?;
        Ok((mu.unsqueeze(3)?, (var + 1e-5)?.sqrt()?.unsqueeze(3)?))
    };
    let (mf, sf) = stats(f)?;
    let (mg, sg) = stats(g)?;
    f.broadcast_sub(&mf)?.broadcast_div(&sf)?.broadcast_mul(&sg)?.broadcast_add(&mg)
}

/// The switcher (supplementary "NL02: Switcher Module"), as a permutation of the 6 affine outputs
/// of each part: NL01 `[a, b, tx, c, d, ty]` → NL02 `[d, c, ty, b, a, tx]`, i.e. theta conjugated by
/// the x↔y swap. The paper's 6×6 matrix swaps (0,4) and (2,5) and zeroes the skews; we also swap
/// the skews (1,3) so that the map is the exact transpose of the transform, not a projection.
pub const SWITCHER: [usize; 6] = [4, 3, 5, 1, 0, 2];

/// Applies the switcher to a model's tensors in place: rows of the last layer's weight and bias
/// are permuted per part, so the switched model predicts, for the same features, the x↔y
/// transposed affine (and the identity bias stays the identity).
pub fn apply_switcher(tensors: &mut HashMap<String, Tensor>, parts: usize) -> Result<()> {
    let perm: Vec<u32> = (0..parts).flat_map(|p| SWITCHER.iter().map(move |&k| (p * 6 + k) as u32)).collect();
    for name in ["regressor.out.weight", "regressor.out.bias"] {
        if let Some(t) = tensors.get(name) {
            let idx = Tensor::new(perm.as_slice(), t.device())?;
            let t2 = t.index_select(&idx, 0)?;
            tensors.insert(name.to_string(), t2);
        }
    }
    Ok(())
}

/// A model file read into memory: config, tensors, optional training record.
pub struct ModelFile {
    pub config: CarConfig,
    pub tensors: HashMap<String, Tensor>,
    pub train_record: Option<String>,
}

pub const META_CONFIG: &str = "fontcomplete.car";
pub const META_TRAIN: &str = "fontcomplete.train";

impl ModelFile {
    pub fn from_bytes(bytes: &[u8], what: &Path) -> crate::Result<ModelFile> {
        let err = |m: String| crate::Error::model(what, m);
        let (_, meta) = safetensors::SafeTensors::read_metadata(bytes).map_err(|e| err(format!("not a safetensors file: {e}")))?;
        let md = meta.metadata().clone().unwrap_or_default();
        let config: CarConfig = serde_json::from_str(md.get(META_CONFIG).ok_or_else(|| err(format!("no '{META_CONFIG}' metadata: not a CAR model")))?)
            .map_err(|e| err(format!("bad model config: {e}")))?;
        let st = safetensors::SafeTensors::deserialize(bytes).map_err(|e| err(e.to_string()))?;
        let mut tensors = HashMap::new();
        for (name, view) in st.tensors() {
            if view.dtype() != safetensors::Dtype::F32 {
                return Err(err(format!("tensor {name}: dtype {:?}, expected F32", view.dtype())));
            }
            let data: Vec<f32> = view.data().chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
            let t = Tensor::from_vec(data, view.shape(), &Device::Cpu).map_err(|e| err(e.to_string()))?;
            tensors.insert(name, t);
        }
        Ok(ModelFile { config, tensors, train_record: md.get(META_TRAIN).cloned() })
    }

    pub fn read(path: &Path) -> crate::Result<ModelFile> {
        let bytes = std::fs::read(path).map_err(|source| crate::Error::Io { path: path.to_path_buf(), source })?;
        ModelFile::from_bytes(&bytes, path)
    }

    /// An inference model (batch norm in eval mode uses the stored running statistics).
    pub fn build(&self, what: &Path) -> crate::Result<Car> {
        let vb = VarBuilder::from_tensors(self.tensors.clone(), DType::F32, &Device::Cpu);
        Car::new(self.config.clone(), vb).map_err(|e| crate::Error::model(what, format!("model does not match its config: {e}")))
    }
}

/// Writes named tensors + metadata as safetensors (f32), atomically (write then rename).
pub fn save_tensors(path: &Path, tensors: &[(String, Tensor)], metadata: HashMap<String, String>) -> crate::Result<()> {
    let err = |m: String| crate::Error::model(path, m);
    let mut bufs: Vec<(String, Vec<usize>, Vec<u8>)> = Vec::new();
    for (name, t) in tensors {
        let v: Vec<f32> = t.flatten_all().and_then(|t| t.to_vec1()).map_err(|e| err(e.to_string()))?;
        let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
        bufs.push((name.clone(), t.dims().to_vec(), bytes));
    }
    let mut views = Vec::new();
    for (name, shape, bytes) in &bufs {
        let view = safetensors::tensor::TensorView::new(safetensors::Dtype::F32, shape.clone(), bytes).map_err(|e| err(e.to_string()))?;
        views.push((name.clone(), view));
    }
    let data = safetensors::tensor::serialize(views, Some(metadata)).map_err(|e| err(e.to_string()))?;
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, data).map_err(|source| crate::Error::Io { path: tmp.clone(), source })?;
    std::fs::rename(&tmp, path).map_err(|source| crate::Error::Io { path: path.to_path_buf(), source })?;
    Ok(())
}

/// The variables of a VarMap as sorted (name, tensor) pairs.
pub fn varmap_tensors(vm: &VarMap) -> Vec<(String, Tensor)> {
    let data = vm.data().lock().unwrap();
    let mut v: Vec<(String, Tensor)> = data.iter().map(|(k, var)| (k.clone(), var.as_tensor().detach())).collect();
    v.sort_by(|a, b| a.0.cmp(&b.0));
    v
}

/// Saves a trainable model (VarMap) as a model file.
pub fn save_model(path: &Path, config: &CarConfig, vm: &VarMap, train_record: Option<String>) -> crate::Result<()> {
    let mut md = HashMap::new();
    md.insert(META_CONFIG.to_string(), serde_json::to_string(config).unwrap());
    if let Some(r) = train_record {
        md.insert(META_TRAIN.to_string(), r);
    }
    save_tensors(path, &varmap_tensors(vm), md)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conv3_matches_candle_conv2d() {
        let dev = Device::Cpu;
        let x = Tensor::rand(-1f32, 1f32, (2, 3, 7, 5), &dev).unwrap();
        let w = Tensor::rand(-1f32, 1f32, (4, 3, 3, 3), &dev).unwrap();
        let want = x.conv2d(&w, 1, 1, 1, 1).unwrap();
        let got = Conv3 { weight: w.clone() }.forward(&x).unwrap();
        let d = (want - &got).unwrap().abs().unwrap().max_all().unwrap().to_scalar::<f32>().unwrap();
        assert!(d < 1e-5, "max diff {d}");
        // The inference path (plain tensors) and the training path (a variable input, through
        // candle's ops for the gradient) give the same bits.
        let var = candle_core::Var::from_tensor(&x).unwrap();
        let tracked = Conv3 { weight: w }.forward(var.as_tensor()).unwrap();
        assert!(var.as_tensor().track_op());
        let a: Vec<f32> = got.flatten_all().unwrap().to_vec1().unwrap();
        let b: Vec<f32> = tracked.flatten_all().unwrap().to_vec1().unwrap();
        assert_eq!(a, b);
    }

    #[test]
    fn inference_features_agree_with_the_ops() {
        // A model with non-trivial batch-norm statistics and affine: the channels-last inference
        // path gives candle's ops' features (on a variable input: the training graph, evaluated)
        // up to the rounding of another summation order.
        let vm = VarMap::new();
        let vb = VarBuilder::from_varmap(&vm, DType::F32, &Device::Cpu);
        let car = Car::new(CarConfig::default_for("NL01"), vb).unwrap();
        for (name, var) in vm.data().lock().unwrap().iter() {
            if name.contains(".bn.") {
                let shape = var.as_tensor().shape().clone();
                let lo = if name.ends_with("running_var") { 0.2f32 } else { -0.5 };
                var.set(&Tensor::rand(lo, 1.5f32, shape, &Device::Cpu).unwrap()).unwrap();
            }
        }
        // Part-like images: mostly empty, some ink.
        let imgs = Tensor::rand(-1.5f32, 1f32, (3, 1, 64, 64), &Device::Cpu).unwrap().relu().unwrap();
        let fast: Vec<f32> = car.features(&imgs, false).unwrap().flatten_all().unwrap().to_vec1().unwrap();
        let var = candle_core::Var::from_tensor(&imgs).unwrap();
        let slow = car.features(var.as_tensor(), false).unwrap();
        assert_eq!(slow.dims(), &[3, 64, 4, 4]);
        let slow: Vec<f32> = slow.flatten_all().unwrap().to_vec1().unwrap();
        assert!(fast.iter().any(|&v| v > 0.0));
        let largest = slow.iter().fold(0f32, |m, v| m.max(v.abs()));
        for (k, (a, b)) in fast.iter().zip(&slow).enumerate() {
            assert!((a - b).abs() <= 1e-5 * largest.max(1.0), "feature {k}: {a} against {b}");
        }
        // The same images one at a time: a part's features do not depend on its batch.
        for i in 0..3 {
            let one: Vec<f32> = car.features(&imgs.narrow(0, i, 1).unwrap(), false).unwrap().flatten_all().unwrap().to_vec1().unwrap();
            assert_eq!(one, fast[i * one.len()..(i + 1) * one.len()]);
        }
    }

    #[test]
    fn fresh_model_predicts_identity_and_switcher_transposes() {
        let vm = VarMap::new();
        let vb = VarBuilder::from_varmap(&vm, DType::F32, &Device::Cpu);
        let mut cfg = CarConfig::default_for("NL01");
        cfg.image_size = 16;
        cfg.channels = vec![4, 4];
        cfg.hidden = vec![8];
        let car = Car::new(cfg.clone(), vb).unwrap();
        let imgs = Tensor::rand(0f32, 1f32, (4, 1, 16, 16), &Device::Cpu).unwrap();
        let th: Vec<f32> = car.forward(&imgs, None, false).unwrap().flatten_all().unwrap().to_vec1().unwrap();
        assert_eq!(th.len(), 2 * 2 * 6);
        for (k, v) in th.iter().enumerate() {
            assert!((v - IDENTITY[k % 6]).abs() < 1e-6);
        }
        // Switcher on a non-trivial bias: [a, b, tx, c, d, ty] -> [d, c, ty, b, a, tx].
        let mut t = HashMap::new();
        let bias: Vec<f32> = vec![1., 2., 3., 4., 5., 6., 7., 8., 9., 10., 11., 12.];
        t.insert("regressor.out.bias".to_string(), Tensor::new(bias.as_slice(), &Device::Cpu).unwrap());
        apply_switcher(&mut t, 2).unwrap();
        let sw: Vec<f32> = t["regressor.out.bias"].to_vec1().unwrap();
        assert_eq!(sw, vec![5., 4., 6., 2., 1., 3., 11., 10., 12., 8., 7., 9.]);
    }
}

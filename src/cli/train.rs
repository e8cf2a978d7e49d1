//! `fontcomplete train`: the arguments and their conversion into a [`TrainConfig`].

use std::path::PathBuf;

use fontcomplete::Error;
use fontcomplete::car::model::{Frame, Fusion};
use fontcomplete::car::train::{TrainConfig, train};

/// How part features are fused before the regressor (supplementary "Fusion Strategies").
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FusionArg {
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

impl From<FusionArg> for Fusion {
    fn from(f: FusionArg) -> Fusion {
        match f {
            FusionArg::Stack => Fusion::Stack,
            FusionArg::Adain => Fusion::Adain,
            FusionArg::Attention => Fusion::Attention,
            FusionArg::None => Fusion::None,
        }
    }
}

/// The frame each part image is drawn in before the CNN sees it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FrameArg {
    /// The paper's: each part centred on its ink box at the em scale; the model predicts the whole
    /// placement.
    Centred,
    /// Each part drawn in the em box where the font's own geometric placer puts it (a prior fitted
    /// on the font being completed); the model predicts a correction of that placement, and its
    /// zero-weight/identity-bias last layer starts exactly at the prior.
    Prior,
}

impl From<FrameArg> for Frame {
    fn from(f: FrameArg) -> Frame {
        match f {
            FrameArg::Centred => Frame::Centred,
            FrameArg::Prior => Frame::Prior,
        }
    }
}

/// Arguments of `fontcomplete train`.
#[derive(Debug, Clone, clap::Args)]
pub struct TrainArgs {
    /// Font to learn from (its own compositions are the training data).
    pub font: PathBuf,
    /// Face index in a collection (NotoSansCJK-Regular.ttc: 2 = SC).
    #[arg(long, default_value_t = 0)]
    pub index: u32,
    /// Layout class to train: NL01, NL02 or NL03. NL04/NL05 train a three-part model (the
    /// ablation of iterative invocation, which reuses NL01/NL02 and is what ships).
    #[arg(long, default_value = "NL01")]
    pub layout: String,
    /// Output model file (.safetensors). A checkpoint `<out>.ckpt` is written next to it.
    #[arg(short = 'o', long, required_unless_present = "eval_only")]
    pub out: Option<PathBuf>,
    /// Start from this model file, or `builtin` (the shipped model of the same class, or of NL01
    /// for NL02 through the switcher). An NL01 model given for NL02 goes through the switcher.
    #[arg(long)]
    pub init: Option<String>,
    /// With --init: re-initialise the regressor's last layer (zero weights, identity bias), keeping
    /// the extractor and hidden layers (e.g. NL03 from NL01).
    #[arg(long)]
    pub reset_head: bool,
    /// NL02 from an NL01 --init without the switcher (ablation): the NL01 regressor is used as is.
    #[arg(long)]
    pub no_switcher: bool,
    /// Part framing of a new model (or of one started from --init, with --reset-head): `centred`
    /// (the paper's) or `prior` (a correction of the font's geometric placement).
    #[arg(long, value_enum)]
    pub frame: Option<FrameArg>,
    /// With --init: keep only the feature extractor; fusion and the whole regressor start fresh
    /// (so --fusion may differ from the init model's; the fusion ablation in the prior frame).
    #[arg(long)]
    pub reset_regressor: bool,
    /// Slots whose transform stays the identity (the prior, in the prior frame): `0` = the outer
    /// part of an enclosure.
    #[arg(long, value_delimiter = ',')]
    pub fixed_parts: Option<Vec<usize>>,
    /// Continue from `<out>.ckpt` (weights, momentum, epoch).
    #[arg(long)]
    pub resume: bool,
    #[arg(long, default_value_t = 12)]
    pub epochs: usize,
    #[arg(long, default_value_t = 32)]
    pub batch: usize,
    #[arg(long, default_value_t = 2e-3)]
    pub lr: f64,
    /// Halve the learning rate every this many epochs.
    #[arg(long, default_value_t = 6)]
    pub lr_step: usize,
    #[arg(long, default_value_t = 0.9)]
    pub momentum: f64,
    /// Seed of the train/validation split (and of shuffles and flips).
    #[arg(long, default_value_t = 30)]
    pub seed: u64,
    #[arg(long, default_value_t = 0.2)]
    pub val_fraction: f64,
    #[arg(long, default_value_t = 64)]
    pub image_size: usize,
    /// Conv block widths (one 2× pooling per block).
    #[arg(long, value_delimiter = ',', default_value = "16,32,64")]
    pub channels: Vec<usize>,
    /// Average-pool the part images by this factor before the CNN (sampler and losses stay at
    /// --image-size).
    #[arg(long, default_value_t = 2)]
    pub cnn_downsample: usize,
    /// Regressor hidden widths.
    #[arg(long, value_delimiter = ',', default_value = "256")]
    pub hidden: Vec<usize>,
    #[arg(long, value_enum, default_value_t = FusionArg::Stack)]
    pub fusion: FusionArg,
    /// Probability of flipping a sample (see module docs).
    #[arg(long, default_value_t = 0.5)]
    pub flip: f64,
    /// Probability of changing a sample's stroke weight (see module docs, *Style augmentation*).
    #[arg(long, default_value_t = 0.0)]
    pub stroke_aug: f64,
    /// Prior frame: move each training part off its prior by a random scale (up to ± this
    /// fraction, about its ink centre) and shift (up to ± this fraction of the em), see module docs.
    #[arg(long, default_value_t = 0.0)]
    pub prior_jitter: f64,
    /// Overlap loss weight (default: the paper's table, 1 for every layout; it says "0 or 1" for
    /// NL01/NL02). 0 disables the term (loss ablation).
    #[arg(long)]
    pub overlap: Option<f64>,
    /// Centroid loss weight in the paper's units (256-px moments; default its table: 5e-2 for
    /// NL03, 0 otherwise).
    #[arg(long)]
    pub centroid: Option<f64>,
    /// Inertia loss weight in the paper's units (default its table: 1e-8 for NL03, 0 otherwise).
    #[arg(long)]
    pub inertia: Option<f64>,
    /// NL03 only: train on these enclosure variants (comma separated, e.g. Full,Above).
    #[arg(long, value_delimiter = ',')]
    pub variants: Vec<String>,
    /// Worker threads (0: all cores / RAYON_NUM_THREADS).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Use at most this many training samples (quick experiments).
    #[arg(long)]
    pub limit: Option<usize>,
    /// Stop after the epoch during which this many minutes have elapsed.
    #[arg(long)]
    pub max_minutes: Option<f64>,
    /// IDS region for decompositions.
    #[arg(long, default_value = "G")]
    pub region: String,
    /// Do not train: evaluate as `fontcomplete eval --json` does, the `car` placer on the held-out
    /// split of --layout (this --seed and --val-fraction), at --image-size, parts placed as pure
    /// affine copies (stroke compensation 0); print the JSON report to stdout.
    #[arg(long)]
    pub eval_only: bool,
    /// --eval-only: model files overriding the built-in ones (per layout class).
    #[arg(long = "model")]
    pub models: Vec<PathBuf>,
    /// --eval-only: also evaluate the geometric placer (fitted on the training split) for comparison.
    #[arg(long)]
    pub compare_geometric: bool,
}

impl From<TrainArgs> for TrainConfig {
    /// The training configuration (the evaluation flags stay with [`run`]).
    fn from(a: TrainArgs) -> TrainConfig {
        TrainConfig {
            font: a.font,
            index: a.index,
            layout: a.layout,
            out: a.out,
            init: a.init,
            reset_head: a.reset_head,
            no_switcher: a.no_switcher,
            frame: a.frame.map(Frame::from),
            reset_regressor: a.reset_regressor,
            fixed_parts: a.fixed_parts,
            resume: a.resume,
            epochs: a.epochs,
            batch: a.batch,
            lr: a.lr,
            lr_step: a.lr_step,
            momentum: a.momentum,
            seed: a.seed,
            val_fraction: a.val_fraction,
            image_size: a.image_size,
            channels: a.channels,
            cnn_downsample: a.cnn_downsample,
            hidden: a.hidden,
            fusion: a.fusion.into(),
            flip: a.flip,
            stroke_aug: a.stroke_aug,
            prior_jitter: a.prior_jitter,
            overlap: a.overlap,
            centroid: a.centroid,
            inertia: a.inertia,
            variants: a.variants,
            threads: a.threads,
            limit: a.limit,
            max_minutes: a.max_minutes,
            region: a.region,
        }
    }
}

impl TrainArgs {
    /// `--eval-only` as `fontcomplete eval`: the car placer (and with --compare-geometric the
    /// geometric one) on the held-out split of the layout class at the training seed and
    /// validation fraction, at the training image size, placements applied as pure affine copies
    /// (as the former font-unit evaluation did), JSON on stdout.
    fn eval_args(&self) -> super::eval::EvalArgs {
        let mut placer = vec!["car".to_string()];
        if self.compare_geometric {
            placer.push("geometric".into());
        }
        super::eval::EvalArgs {
            font: self.font.clone(),
            index: self.index,
            placer: Some(placer),
            model: self.models.clone(),
            holdout: self.val_fraction,
            seed: self.seed,
            layouts: Some(vec![self.layout.clone()]),
            max_per_layout: None,
            nested: false,
            three_part: false,
            cut_parts: false,
            size: self.image_size,
            json: true,
            markdown: false,
            proof: None,
            proof_columns: 8,
            location: None,
            ids: None,
            region: self.region.clone(),
            stroke_compensation: 0.0,
            // The model is measured on every validation character, not on what the plan keeps.
            no_rebuild_test: true,
            threads: None,
        }
    }
}

/// `fontcomplete train`: trains (progress on stderr), or with --eval-only runs the evaluation of
/// `fontcomplete eval`; returns the exit code.
pub fn run(a: TrainArgs) -> Result<u8, Error> {
    if a.eval_only {
        return super::eval::run(a.eval_args());
    }
    train(&TrainConfig::from(a))?;
    Ok(0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        args: TrainArgs,
    }

    #[test]
    fn defaults_are_the_library_defaults() {
        let cli = Cli::parse_from(["x", "font.otf", "--layout", "NL02", "-o", "m.safetensors"]);
        let parsed = serde_json::to_value(TrainConfig::from(cli.args)).unwrap();
        let library = serde_json::to_value(TrainConfig { out: Some("m.safetensors".into()), ..TrainConfig::new("font.otf".into(), "NL02") }).unwrap();
        assert_eq!(parsed, library);
    }
}

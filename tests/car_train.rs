//! A tiny end-to-end training run on a fixture font: the loss goes down, the model file loads into
//! the placer, `--resume` continues at the next epoch, NL02 starts from NL01 through the switcher.

use std::path::Path;

use fontcomplete::car::CarPlacer;
use fontcomplete::car::model::ModelFile;
use fontcomplete::car::train::{TrainConfig, train};
use fontcomplete::car::model::Fusion;

fn fixture(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fonts-fixtures").join(name)
}

fn config(out: &Path, layout: &str) -> TrainConfig {
    TrainConfig {
        font: fixture("NotoSansSC-subset.otf"),
        index: 0,
        layout: layout.into(),
        out: Some(out.to_path_buf()),
        init: None,
        reset_head: false,
        no_switcher: false,
        reset_regressor: false,
        fixed_parts: None,
        frame: None,
        resume: false,
        epochs: 3,
        batch: 8,
        lr: 2e-2,
        lr_step: 6,
        momentum: 0.9,
        seed: 30,
        val_fraction: 0.2,
        image_size: 32,
        channels: vec![8, 8],
        cnn_downsample: 1,
        hidden: vec![32],
        fusion: Fusion::Stack,
        flip: 0.0,
        stroke_aug: 0.0,
        prior_jitter: 0.0,
        overlap: None,
        centroid: None,
        inertia: None,
        variants: vec![],
        threads: 0,
        limit: Some(48),
        max_minutes: None,
        region: "G".into(),
    }
}

#[test]
fn tiny_training_run_learns_saves_resumes_and_switches() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("nl01.safetensors");
    let mut cfg = config(&out, "NL01");
    let report = train(&cfg).unwrap();
    assert_eq!(report.epochs.len(), 3);
    assert!(report.train_samples >= 20, "fixture has too few NL01 compositions: {}", report.train_samples);
    let first = report.epochs[0].train_loss.total;
    let last = report.epochs[2].train_loss.total;
    assert!(last < first, "training loss did not decrease: {first} -> {last}");
    let val = report.epochs[2].val["all"];
    assert!(val.n > 0 && val.mae > 0.0 && val.mae < 0.5 && val.iou > 0.0, "{val:?}");

    // The model file carries its config and training record and loads into the placer.
    let mf = ModelFile::read(&out).unwrap();
    assert_eq!(mf.config.layout, "NL01");
    assert!(mf.train_record.unwrap().contains("\"next_epoch\":3"));
    let placer = CarPlacer::only_files(std::slice::from_ref(&out)).unwrap();
    assert_eq!(placer.sources().len(), 1);

    // Resume: two more epochs continue the history at epoch 4.
    cfg.resume = true;
    cfg.epochs = 5;
    let r2 = train(&cfg).unwrap();
    assert_eq!(r2.epochs.iter().map(|e| e.epoch).collect::<Vec<_>>(), vec![1, 2, 3, 4, 5]);

    // NL02 from NL01 through the switcher: the regressor bias is permuted ([a,b,tx,c,d,ty] ->
    // [d,c,ty,b,a,tx]) before training starts.
    let out2 = dir.path().join("nl02.safetensors");
    let mut c2 = config(&out2, "NL02");
    c2.init = Some(out.display().to_string());
    c2.epochs = 1;
    c2.limit = Some(16);
    train(&c2).unwrap();
    assert_eq!(ModelFile::read(&out2).unwrap().config.layout, "NL02");
    let b1: Vec<f32> = mf.tensors["regressor.out.bias"].to_vec1().unwrap();
    let mut t = mf.tensors.clone();
    fontcomplete::car::model::apply_switcher(&mut t, 2).unwrap();
    let b2: Vec<f32> = t["regressor.out.bias"].to_vec1().unwrap();
    assert_eq!(b2[0], b1[4]);
    assert_eq!(b2[2], b1[5]);
    assert_ne!(b1, b2, "switcher left a trained bias unchanged");
}

/// Prior frame: a fresh prior-framed model starts at the geometric prior and learns a correction;
/// the file records the frame, and the placer refuses it without a prior.
#[test]
fn prior_frame_training_run() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("nl01-prior.safetensors");
    let mut cfg = config(&out, "NL01");
    cfg.frame = Some(fontcomplete::car::model::Frame::Prior);
    cfg.epochs = 2;
    let report = train(&cfg).unwrap();
    assert!(report.epochs[1].train_loss.total.is_finite());
    let mf = ModelFile::read(&out).unwrap();
    assert_eq!(mf.config.frame, fontcomplete::car::model::Frame::Prior);
    let placer = CarPlacer::only_files(std::slice::from_ref(&out)).unwrap();
    assert!(placer.needs_prior());
}

/// Loss flags are in the paper's units and override its table per term.
#[test]
fn loss_weight_flags() {
    let out = Path::new("unused.safetensors");
    let mut cfg = config(out, "NL03");
    let paper = fontcomplete::car::train::loss_weights(&cfg);
    assert_eq!(paper, fontcomplete::car::loss::LossWeights::paper("NL03"));
    cfg.overlap = Some(0.0);
    cfg.centroid = Some(0.0);
    cfg.inertia = Some(0.0);
    let pixel_only = fontcomplete::car::train::loss_weights(&cfg);
    assert_eq!((pixel_only.pixel, pixel_only.overlap, pixel_only.centroid, pixel_only.inertia), (1.0, 0.0, 0.0, 0.0));
    let mut cfg = config(out, "NL01");
    cfg.centroid = Some(5e-2);
    let w = fontcomplete::car::train::loss_weights(&cfg);
    assert_eq!((w.overlap, w.centroid, w.inertia), (1.0, 5e-2 * 256.0, 0.0));
}

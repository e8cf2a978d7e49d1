//! The CAR placer's image-space → font-unit conversion, and the placer's batching/iteration logic.

use std::path::Path;

use candle_core::{DType, Device, Tensor};
use candle_nn::{VarBuilder, VarMap};
use fontcomplete::car::model::{self, Car, CarConfig};
use fontcomplete::car::model::{Frame, Fusion};
use fontcomplete::car::{CarPlacer, sampler, theta_to_font_affine, theta_to_font_residual};
use fontcomplete::place::GeometricPlacer;
use fontcomplete::font::SourceFont;
use fontcomplete::layout::{Enclosure, Layout};
use fontcomplete::place::{Part, PlaceRequest, Placer};
use fontcomplete::raster;
use kurbo::{Affine, BezPath, Shape};

fn fixture(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fonts-fixtures").join(name)
}

fn glyph(font: &SourceFont, c: char) -> BezPath {
    let gid = font.cmap()[&(c as u32)];
    font.outline(gid).unwrap()
}

/// Rasterising the outline moved by the converted affine matches the sampler's warp of the centred
/// part image — for several thetas, including skew and translation.
#[test]
fn font_affine_matches_sampler_warp() {
    let font = SourceFont::open(fixture("NotoSansSC-subset.otf"), 0).unwrap();
    let em = font.em_box();
    let size = 96;
    let cmap = font.cmap();
    let ch = ['女', '夭', '口', '木'].into_iter().find(|c| cmap.contains_key(&(*c as u32))).expect("fixture has a test glyph");
    // Shifted like a component drawn in the left half of its glyph, so that the
    // centring matters.
    let mut path = glyph(&font, ch);
    path.apply_affine(Affine::translate((-0.22 * em.width(), 0.08 * em.height())));
    let ink = path.bounding_box();
    let img = Tensor::from_vec(raster::rasterize_centred(&path, em, size), (1, size, size), &Device::Cpu).unwrap();
    for theta in [[1.0f32, 0.0, 0.0, 0.0, 1.0, 0.0], [1.9, 0.0, 0.45, 0.0, 1.15, -0.1], [1.4, 0.15, -0.5, -0.1, 1.6, 0.3]] {
        let th = Tensor::from_vec(theta.to_vec(), (1, 2, 3), &Device::Cpu).unwrap();
        let warped: Vec<f32> = sampler::warp(&img, &th).unwrap().flatten_all().unwrap().to_vec1().unwrap();
        let a = theta_to_font_affine(&theta, em, ink);
        let mut moved = path.clone();
        moved.apply_affine(a);
        let direct = raster::rasterize_em(&moved, em, size);
        let iou = raster::ink_iou(&warped, &direct);
        assert!(iou > 0.95, "theta {theta:?}: IoU {iou}");
        // The same theta without the centring shift (part drawn where its glyph has it) is wrong.
        let wrong = fontcomplete::car::em_to_normalised(em).inverse()
            * fontcomplete::car::theta_affine(&theta).inverse()
            * fontcomplete::car::em_to_normalised(em);
        let mut moved_wrong = path.clone();
        moved_wrong.apply_affine(wrong);
        let iou_wrong = raster::ink_iou(&warped, &raster::rasterize_em(&moved_wrong, em, size));
        assert!(iou_wrong < 0.9, "theta {theta:?}: uncentred conversion also matched (IoU {iou_wrong})");
    }
}

fn fresh_model_file(dir: &Path, layout: &str) -> std::path::PathBuf {
    fresh_model_file_with(dir, layout, Frame::Centred, Fusion::Stack)
}

fn fresh_model_file_with(dir: &Path, layout: &str, frame: Frame, fusion: Fusion) -> std::path::PathBuf {
    let vm = VarMap::new();
    let vb = VarBuilder::from_varmap(&vm, DType::F32, &Device::Cpu);
    let mut cfg = CarConfig::default_for(layout);
    cfg.image_size = 32;
    cfg.channels = vec![4, 8];
    cfg.hidden = vec![16];
    cfg.frame = frame;
    cfg.fusion = fusion;
    let _car = Car::new(cfg.clone(), vb).unwrap();
    let p = dir.join(format!("{layout}-{frame:?}-{fusion:?}.safetensors"));
    model::save_model(&p, &cfg, &vm, None).unwrap();
    p
}

/// Prior frame: the part is drawn where the prior puts it (em box), the sampler warps that image;
/// rasterising the outline moved by prior then the converted correction matches the warp.
#[test]
fn prior_frame_correction_matches_sampler_warp() {
    let font = SourceFont::open(fixture("NotoSansSC-subset.otf"), 0).unwrap();
    let em = font.em_box();
    let size = 96;
    let gid = *font.cmap().values().find(|g| font.outline(**g).is_ok_and(|p| p.elements().len() > 8)).unwrap();
    let path = font.outline(gid).unwrap();
    // A prior like a left slot: narrowed and shifted left.
    let prior = Affine::new([0.48, 0.0, 0.0, 0.95, em.x0 + 0.02 * em.width(), em.y0 + 0.03 * em.height()]);
    let mut placed = path.clone();
    placed.apply_affine(prior);
    let img = Tensor::from_vec(raster::rasterize_em(&placed, em, size), (1, size, size), &Device::Cpu).unwrap();
    for theta in [[1.0f32, 0.0, 0.0, 0.0, 1.0, 0.0], [1.1, 0.0, 0.08, 0.0, 0.95, -0.05], [0.9, 0.05, -0.1, -0.04, 1.05, 0.06]] {
        let th = Tensor::from_vec(theta.to_vec(), (1, 2, 3), &Device::Cpu).unwrap();
        let warped: Vec<f32> = sampler::warp(&img, &th).unwrap().flatten_all().unwrap().to_vec1().unwrap();
        let mut moved = path.clone();
        moved.apply_affine(theta_to_font_residual(&theta, em) * prior);
        let iou = raster::ink_iou(&warped, &raster::rasterize_em(&moved, em, size));
        assert!(iou > 0.95, "theta {theta:?}: IoU {iou}");
    }
}

/// A fresh prior-framed model (zero weights, identity bias) places exactly as its geometric prior,
/// for two-part layouts and for NL04/NL05 (prior for all three parts, one refining invocation);
/// without a prior it is an error, not a guess. A fresh model without fusion, and a fresh
/// three-part model (used directly for NL04), also start at the identity.
#[test]
fn fresh_prior_model_reproduces_the_geometric_prior() {
    let dir = tempfile::tempdir().unwrap();
    let font = SourceFont::open(fixture("NotoSansSC-subset.otf"), 0).unwrap();
    let em = font.em_box();
    let comps = fontcomplete::plan::font_compositions(&font, fontcomplete::ids::IdsTable::builtin(), Default::default());
    let geo = GeometricPlacer::from_compositions(&font, &comps, em);
    let files: Vec<_> = ["NL01", "NL02", "NL03"].iter().map(|l| fresh_model_file_with(dir.path(), l, Frame::Prior, Fusion::Stack)).collect();
    let paths: Vec<BezPath> = font.cmap().values().take(40).filter_map(|g| font.outline(*g).ok()).filter(|p| p.elements().len() > 2).take(3).collect();
    let parts: Vec<Part> = paths.iter().zip(['女', '口', '木']).map(|(p, c)| Part { outline: p, bbox: p.bounding_box(), ch: Some(c) }).collect();
    let reqs = vec![
        PlaceRequest { layout: Layout::LeftRight, parts: vec![parts[0], parts[1]], target: None },
        PlaceRequest { layout: Layout::TopBottom, parts: vec![parts[2], parts[0]], target: None },
        PlaceRequest { layout: Layout::Enclosed(Enclosure::Full), parts: vec![parts[1], parts[2]], target: None },
        PlaceRequest { layout: Layout::LeftMiddleRight, parts: vec![parts[0], parts[1], parts[2]], target: None },
        PlaceRequest { layout: Layout::TopMiddleBottom, parts: vec![parts[2], parts[1], parts[0]], target: None },
    ];
    let bare = CarPlacer::only_files(&files).unwrap();
    assert!(bare.needs_prior());
    assert!(bare.place(em, &reqs).is_err(), "a prior-framed model without a prior must fail");
    let placer = bare.with_prior(GeometricPlacer::from_compositions(&font, &comps, em));
    let want = geo.place(em, &reqs).unwrap();
    let got = placer.place(em, &reqs).unwrap();
    for ((r, w), g) in reqs.iter().zip(&want).zip(&got) {
        for (a, b) in w.iter().zip(g) {
            let d = a.as_coeffs().iter().zip(b.as_coeffs()).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
            assert!(d < 1e-6 * em.width(), "{:?}: {a:?} vs {b:?}", r.layout);
        }
    }
    // No fusion, and a three-part model: identity at the start, like the stacked two-part ones.
    let files = vec![fresh_model_file_with(dir.path(), "NL01", Frame::Centred, Fusion::None), fresh_model_file_with(dir.path(), "NL04", Frame::Centred, Fusion::Stack)];
    let placer = CarPlacer::only_files(&files).unwrap();
    let out = placer.place(em, &reqs[3..4]).unwrap();
    let c = em.center();
    for (p, a) in reqs[3].parts.iter().zip(&out[0]) {
        assert!((*a * p.bbox.center() - c).hypot() < 1e-6 * em.width(), "three-part model: part not centred");
    }
    let out = placer.place(em, &reqs[..1]).unwrap();
    for (p, a) in reqs[0].parts.iter().zip(&out[0]) {
        assert!((*a * p.bbox.center() - c).hypot() < 1e-6 * em.width(), "no-fusion model: part not centred");
    }
}

/// A fresh (identity) model puts every part's ink centre at the em-box centre at scale 1; NL04 runs
/// the NL01 model twice and composes the affines; results are stable across calls (cache).
#[test]
fn placer_identity_model_centres_parts_and_iterates_for_three_parts() {
    let dir = tempfile::tempdir().unwrap();
    let files: Vec<_> = ["NL01", "NL02", "NL03"].iter().map(|l| fresh_model_file(dir.path(), l)).collect();
    let placer = CarPlacer::only_files(&files).unwrap();
    assert_eq!(placer.name(), "car");
    let font = SourceFont::open(fixture("NotoSansSC-subset.otf"), 0).unwrap();
    let em = font.em_box();
    let paths: Vec<BezPath> = font.cmap().values().take(40).filter_map(|g| font.outline(*g).ok()).filter(|p| p.elements().len() > 2).take(3).collect();
    assert_eq!(paths.len(), 3);
    let parts: Vec<Part> = paths.iter().map(|p| Part { outline: p, bbox: p.bounding_box(), ch: None }).collect();
    let reqs = vec![
        PlaceRequest { layout: Layout::LeftRight, parts: vec![parts[0], parts[1]], target: None },
        PlaceRequest { layout: Layout::Enclosed(Enclosure::UpperLeft), parts: vec![parts[1], parts[2]], target: None },
        PlaceRequest { layout: Layout::LeftMiddleRight, parts: vec![parts[0], parts[1], parts[2]], target: None },
        PlaceRequest { layout: Layout::TopBottom, parts: vec![parts[2], parts[0]], target: None },
    ];
    let out = placer.place(em, &reqs).unwrap();
    assert_eq!(out.iter().map(|v| v.len()).collect::<Vec<_>>(), vec![2, 2, 3, 2]);
    let c = em.center();
    for (r, affs) in reqs.iter().zip(&out).take(2) {
        for (p, a) in r.parts.iter().zip(affs) {
            let moved = *a * p.bbox.center();
            assert!((moved - c).hypot() < 1e-6 * em.width(), "{:?}: centre {moved:?} vs {c:?}", r.layout);
            let coeffs = a.as_coeffs();
            assert!((coeffs[0] - 1.0).abs() < 1e-9 && (coeffs[3] - 1.0).abs() < 1e-9);
        }
    }
    // NL04: first two parts centred by stage 1, then the intermediate re-centred by stage 2 — with
    // identity models the composition is again a pure translation.
    for a in &out[2] {
        let k = a.as_coeffs();
        assert!((k[0] - 1.0).abs() < 1e-9 && k[1].abs() < 1e-9 && k[2].abs() < 1e-9 && (k[3] - 1.0).abs() < 1e-9);
    }
    let again = placer.place(em, &reqs).unwrap();
    assert_eq!(out, again);
}

/// The shipped models place left parts left of right parts (and narrower than drawn), top parts
/// above bottom parts, on characters of a font they were not trained on (LXGW WenKai subset).
#[test]
fn builtin_models_put_parts_on_the_right_sides() {
    let font = SourceFont::open(fixture("LXGWWenKai-subset.ttf"), 0).unwrap();
    let em = font.em_box();
    let comps = fontcomplete::plan::font_compositions(&font, fontcomplete::ids::IdsTable::builtin(), Default::default());
    let placer = CarPlacer::builtin().unwrap().with_prior(GeometricPlacer::from_compositions(&font, &comps, em));
    assert_eq!(placer.sources().len(), 3, "{:?}", placer.sources());
    let mut checked = [0usize; 2];
    let mut ok = [0usize; 2];
    for c in comps.iter().filter(|c| matches!(c.layout, Layout::LeftRight | Layout::TopBottom)).take(40) {
        let paths: Vec<BezPath> = c.parts.iter().map(|p| font.outline(p.1).unwrap()).collect();
        if paths.iter().any(|p| p.elements().len() < 2) {
            continue;
        }
        let parts: Vec<Part> = paths.iter().map(|p| Part { outline: p, bbox: p.bounding_box(), ch: None }).collect();
        let a = &placer.place(em, &[PlaceRequest { layout: c.layout, parts: parts.clone(), target: None }]).unwrap()[0];
        let c0 = a[0] * parts[0].bbox.center();
        let c1 = a[1] * parts[1].bbox.center();
        let k = (c.layout == Layout::TopBottom) as usize;
        checked[k] += 1;
        let right_side = if k == 0 { c0.x < c1.x && a[0].as_coeffs()[0] < 1.0 } else { c0.y > c1.y && a[0].as_coeffs()[3] < 1.0 };
        ok[k] += right_side as usize;
    }
    assert!(checked[0] >= 5 && checked[1] >= 3, "too few fixture compositions: {checked:?}");
    assert!(ok[0] * 10 >= checked[0] * 9 && ok[1] * 10 >= checked[1] * 9, "placed on the right side: {ok:?} of {checked:?}");
}

/// The shipped NL03 model's per-variant correction scale: a variant calibrated to 0 is placed
/// exactly at the geometric prior, the others are corrected.
#[test]
fn builtin_nl03_variant_scale_zero_keeps_the_prior() {
    let (name, bytes) = fontcomplete::car::builtin_file("NL03").unwrap();
    let config = model::ModelFile::from_bytes(bytes, Path::new(name)).unwrap().config;
    let font = SourceFont::open(fixture("NotoSansSC-subset.otf"), 0).unwrap();
    let em = font.em_box();
    let comps = fontcomplete::plan::font_compositions(&font, fontcomplete::ids::IdsTable::builtin(), Default::default());
    let geo = GeometricPlacer::from_compositions(&font, &comps, em);
    let placer = CarPlacer::builtin().unwrap().with_prior(GeometricPlacer::from_compositions(&font, &comps, em));
    let (outer, inner) = (glyph(&font, '口'), glyph(&font, '女'));
    let parts = [Part { outline: &outer, bbox: outer.bounding_box(), ch: Some('口') }, Part { outline: &inner, bbox: inner.bounding_box(), ch: Some('女') }];
    let reqs: Vec<PlaceRequest> = Enclosure::ALL.iter().map(|&e| PlaceRequest { layout: Layout::Enclosed(e), parts: parts.to_vec(), target: None }).collect();
    let (want, got) = (geo.place(em, &reqs).unwrap(), placer.place(em, &reqs).unwrap());
    let mut corrected = 0;
    for ((e, w), g) in Enclosure::ALL.iter().zip(&want).zip(&got) {
        let d = w.iter().zip(g).flat_map(|(a, b)| a.as_coeffs().into_iter().zip(b.as_coeffs()).map(|(x, y)| (x - y).abs())).fold(0.0, f64::max);
        if config.scale_for(Some(e.index())) == 0.0 {
            assert!(d < 1e-6 * em.width(), "{e:?}: scale 0 but moved off the prior by {d}");
        } else if d > 1e-3 * em.width() {
            corrected += 1;
        }
    }
    assert!(corrected >= 5, "only {corrected} variants corrected");
}

/// A request's CAR placement does not depend on the other requests of the call: the default's
/// harvest placer asks CAR only about the requests with a part it has no form for, and the
/// composer retries a few glyphs on their own. (Without the regressor's fixed row count, a call
/// with one request summed differently from one with many: last-bit differences that moved
/// points by a font unit.)
#[test]
fn car_placement_does_not_depend_on_the_batch() {
    let font = SourceFont::open(fixture("LXGWWenKai-subset.ttf"), 0).unwrap();
    let em = font.em_box();
    let comps = fontcomplete::plan::font_compositions(&font, fontcomplete::ids::IdsTable::builtin(), Default::default());
    let placer = CarPlacer::builtin().unwrap().with_prior(GeometricPlacer::from_compositions(&font, &comps, em));
    let outlines: Vec<Vec<BezPath>> = comps.iter().take(90).map(|c| c.parts.iter().map(|p| font.outline(p.1).unwrap()).collect()).collect();
    let reqs: Vec<PlaceRequest<'_>> = comps
        .iter()
        .zip(&outlines)
        .map(|(c, o)| PlaceRequest { layout: c.layout, parts: o.iter().zip(&c.parts).map(|(o, p)| Part { outline: o, bbox: o.bounding_box(), ch: Some(p.0) }).collect(), target: None })
        .collect();
    assert!(reqs.len() >= 70, "{} compositions", reqs.len());
    let all = placer.place(em, &reqs).unwrap();
    for (k, r) in reqs.iter().enumerate().step_by(7) {
        let alone = placer.place(em, std::slice::from_ref(r)).unwrap();
        assert_eq!(alone[0], all[k], "request {k} ({:?}) placed alone", r.layout);
    }
    let some: Vec<PlaceRequest<'_>> = reqs.iter().skip(3).step_by(5).cloned().collect();
    let part = placer.place(em, &some).unwrap();
    for (j, k) in (3..reqs.len()).step_by(5).enumerate() {
        assert_eq!(part[j], all[k], "request {k} among a few");
    }
}

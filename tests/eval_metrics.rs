//! `fontcomplete eval`: the metrics on hand-made images with known answers, and an end-to-end
//! evaluation on the LXGW WenKai fixture.

mod common;

use std::collections::HashSet;
use std::sync::Arc;

use common::*;
use fontcomplete::{
    car,
    eval::{self, EvalOptions, EvalPlacer},
    font::SourceFont,
    ids::IdsTable,
    layout::Layout,
    metrics::{chamfer, mae, metrics, mse},
    pipeline::Pipeline,
    place::{GeometricPlacer, NaivePlacer},
    plan,
};

const S: usize = 32;

/// A `S × S` image with the pixels `x0..x1 × y0..y1` set to `v`.
fn rect(x0: usize, y0: usize, x1: usize, y1: usize, v: f32) -> Vec<f32> {
    let mut img = vec![0.0; S * S];
    for y in y0..y1 {
        for x in x0..x1 {
            img[y * S + x] = v;
        }
    }
    img
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

#[test]
fn identical_images() {
    let a = rect(5, 7, 20, 15, 1.0);
    let m = metrics(&a, &a, S);
    assert_eq!(m.mae, 0.0);
    assert_eq!(m.mse, 0.0);
    assert_eq!(m.iou, 1.0);
    assert_eq!(m.chamfer, 0.0);
}

#[test]
fn shifted_square() {
    // 10×10 square, shifted 2 px to the right: overlap 8×10, union 12×10.
    let a = rect(10, 10, 20, 20, 1.0);
    let b = rect(12, 10, 22, 20, 1.0);
    let m = metrics(&a, &b, S);
    assert!(close(m.iou, 80.0 / 120.0), "{}", m.iou);
    // 40 pixels differ by 1.
    assert!(close(m.mae, 40.0 / (S * S) as f64));
    assert!(close(m.mse, 40.0 / (S * S) as f64));
    // Boundary of A: 36 pixels. Distances to B's boundary: left column 10×2; right column
    // 0,1,2,2,2,2,2,2,1,0 (14); top and bottom rows without corners: one pixel at 1 each (2).
    // Sum 36 → mean 1.0, and B → A is the mirror image.
    assert!(close(m.chamfer, 1.0), "{}", m.chamfer);
    assert!(close(chamfer(&b, &a, S), 1.0));
}

#[test]
fn shifted_line_and_grey_values() {
    // A 1-px horizontal line moved 3 px down: every boundary pixel is 3 px away.
    let a = rect(4, 10, 24, 11, 1.0);
    let b = rect(4, 13, 24, 14, 1.0);
    assert!(close(chamfer(&a, &b, S), 3.0));
    assert_eq!(metrics(&a, &b, S).iou, 0.0);
    // Grey values: MAE/MSE use them, IoU and chamfer threshold at 0.5.
    let g = rect(0, 0, S, S, 0.25);
    let z = vec![0.0; S * S];
    assert!(close(mae(&g, &z), 0.25));
    assert!(close(mse(&g, &z), 0.0625));
    let m = metrics(&g, &z, S);
    assert_eq!((m.iou, m.chamfer), (1.0, 0.0), "below threshold: both count as empty");
}

#[test]
fn empty_images_have_defined_values() {
    let z = vec![0.0; S * S];
    let a = rect(3, 3, 6, 6, 1.0);
    let m = metrics(&z, &z, S);
    assert_eq!((m.mae, m.mse, m.iou, m.chamfer), (0.0, 0.0, 1.0, 0.0));
    let m = metrics(&a, &z, S);
    assert_eq!(m.iou, 0.0);
    assert!(close(m.chamfer, S as f64 * 2f64.sqrt()), "one empty image: the diagonal");
    assert!(close(metrics(&z, &a, S).chamfer, m.chamfer));
    // Zero-sized images do not divide by zero.
    let e: Vec<f32> = Vec::new();
    let m = metrics(&e, &e, 0);
    assert_eq!((m.mae, m.mse, m.iou, m.chamfer), (0.0, 0.0, 1.0, 0.0));
    // A full image: its boundary is the image edge.
    let f = rect(0, 0, S, S, 1.0);
    assert_eq!(metrics(&f, &f, S).chamfer, 0.0);
    assert!(metrics(&f, &a, S).chamfer > 0.0);
}

#[test]
fn summary_rmse_is_over_all_pixels() {
    let ms = [eval::Metrics { mae: 0.1, mse: 0.04, iou: 0.5, chamfer: 1.0 }, eval::Metrics { mae: 0.3, mse: 0.16, iou: 1.0, chamfer: 3.0 }];
    let s = eval::Summary::of(&ms);
    assert_eq!(s.n, 2);
    assert!(close(s.mae, 0.2) && close(s.rmse, 0.1f64.sqrt()) && close(s.iou, 0.75) && close(s.chamfer, 2.0));
    let e = eval::Summary::of(&[]);
    assert_eq!((e.n, e.mae, e.rmse), (0, 0.0, 0.0));
}

#[test]
fn end_to_end_on_the_wenkai_fixture() {
    let font = SourceFont::open(fixture("LXGWWenKai-subset.ttf"), 0).unwrap();
    let table = IdsTable::builtin();
    let opts = EvalOptions::default();
    let em = font.em_box();
    let fitted_on = std::cell::Cell::new(0usize);
    let make = |pipe: &Pipeline<'_>| {
        let train = pipe.compositions();
        fitted_on.set(train.len());
        Ok(vec![
            EvalPlacer { name: "geometric".into(), placer: Arc::new(GeometricPlacer::from_compositions(&font, train, em)), reference: None, covers: None, models: Vec::new() },
            EvalPlacer { name: "naive".into(), placer: Arc::new(NaivePlacer), reference: None, covers: None, models: Vec::new() },
        ])
    };
    let dir = tempfile::tempdir().unwrap();
    let r = eval::evaluate(&font, table, &opts, &make, Some((dir.path(), 4))).unwrap();
    eprintln!("{}", r.table());

    // The split is car::data::split per layout class, at seed 30 / 20 %.
    let comps = plan::font_compositions(&font, table, opts.region);
    assert_eq!(r.compositions, comps.len());
    let nl01: Vec<_> = comps.iter().filter(|c| c.layout == Layout::LeftRight).cloned().collect();
    let (_, val01) = car::data::split(nl01, 30, 0.2);
    let (train, val) = eval::holdout_split(&comps, 30, 0.2);
    assert_eq!(fitted_on.get(), train.len(), "geometric is fitted on the training split");
    assert_eq!(r.train + r.held_out, r.compositions);
    assert_eq!(r.held_out, val.len());
    let val_chars: HashSet<char> = val.iter().map(|c| c.ch).collect();
    assert!(train.iter().all(|c| !val_chars.contains(&c.ch)));
    let nested01 = val01.iter().filter(|c| c.parts.iter().any(|p| val_chars.contains(&p.0))).count();
    let row = |l: &str| r.rows.iter().find(|x| x.layout == l).unwrap_or_else(|| panic!("no row {l}"));
    assert_eq!(row("NL01").count, val01.len() - nested01);
    let evaluated: HashSet<char> = r.chars.iter().map(|c| c.ch).collect();
    assert!(val01.iter().filter(|c| !c.parts.iter().any(|p| val_chars.contains(&p.0))).all(|c| evaluated.contains(&c.ch)));
    assert_eq!(r.evaluated + r.nested, r.held_out);
    assert_eq!(row("all").count, r.evaluated);
    assert!(row("NL01").count >= 10, "{}", row("NL01").count);
    assert!(row("all").unbuilt == 0, "every held-out character is buildable from its parts");
    for row in &r.rows {
        for s in row.placers.values() {
            assert_eq!(s.n, row.count - row.unbuilt);
            assert!((0.0..=1.0).contains(&s.iou) && s.mae >= 0.0 && s.chamfer >= 0.0);
        }
    }
    let g = row("NL01").placers["geometric"];
    let n = row("NL01").placers["naive"];
    assert!(g.iou > n.iou, "geometric IoU {} should beat naive {} on NL01", g.iou, n.iou);
    assert!(g.mae < n.mae, "geometric MAE {} vs naive {}", g.mae, n.mae);
    assert!(g.chamfer < n.chamfer, "geometric chamfer {} vs naive {}", g.chamfer, n.chamfer);

    // The tail: per row and placer, the characters over 2 % / 4 % of the em (1.28 / 2.56 px at
    // 64 px), counted from the per-character figures; the list holds the 2 % ones, worst first.
    assert_eq!(r.tail_px, [0.02 * r.size as f64, 0.04 * r.size as f64]);
    for (k, name) in r.placers.iter().enumerate() {
        let all: Vec<f64> = r.chars.iter().filter_map(|c| c.metrics[k]).map(|m| m.chamfer).collect();
        let t = row("all").tail[name];
        assert_eq!(t.n, all.len());
        assert_eq!(t.over_2pct, all.iter().filter(|&&c| c > r.tail_px[0]).count());
        assert_eq!(t.over_4pct, all.iter().filter(|&&c| c > r.tail_px[1]).count());
        assert!(t.over_4pct <= t.over_2pct && (t.share_2pct - t.over_2pct as f64 / t.n as f64).abs() < 1e-12);
        let list = &r.tail[name];
        assert_eq!(list.len(), t.over_2pct);
        assert!(list.windows(2).all(|w| w[0].chamfer >= w[1].chamfer));
    }
    assert!(row("all").tail["naive"].over_2pct > row("all").tail["geometric"].over_2pct, "naive has the longer tail");

    // Proofs: one sheet per strip, an index page that shows them.
    let html = std::fs::read_to_string(dir.path().join("index.html")).unwrap();
    assert!(html.contains("NL01-0.png") && html.contains("worst for naive"));
    assert!(html.contains("worst 48 per placer") && dir.path().join("all-0.png").exists(), "the tail sheet comes first");
    assert!(dir.path().join("NL01-0.png").exists());

    // max-per-layout: a deterministic prefix of the same split.
    let small = EvalOptions { max_per_layout: Some(3), layouts: Some(vec!["NL01".into(), "NL02".into()]), ..EvalOptions::default() };
    let r2 = eval::evaluate(&font, table, &small, &make, None).unwrap();
    assert_eq!(r2.evaluated, 6);
    let first: Vec<char> = r.chars.iter().filter(|c| c.layout == "NL01").take(3).map(|c| c.ch).collect();
    let again: Vec<char> = r2.chars.iter().filter(|c| c.layout == "NL01").map(|c| c.ch).collect();
    assert_eq!(first, again);
}

/// The held-out split is the one `fontcomplete train` validates on: same characters per class.
#[test]
fn holdout_is_the_training_validation_split() {
    let path = fixture("LXGWWenKai-subset.ttf");
    let font = SourceFont::open(&path, 0).unwrap();
    let comps = plan::font_compositions(&font, IdsTable::builtin(), Default::default());
    let (_, val) = eval::holdout_split(&comps, 30, 0.2);
    for layout in ["NL01", "NL02", "NL03"] {
        // `fontcomplete train FONT -o … --layout LAYOUT`: every other flag at its default.
        let c = car::train::TrainConfig { out: Some("/nonexistent.safetensors".into()), ..car::train::TrainConfig::new(path.clone(), layout) };
        let (ds, _, vi) = car::train::layout_data(&c, &font, Default::default()).unwrap();
        let mut theirs: Vec<char> = vi.iter().map(|&i| ds.samples[i].ch).collect();
        let mut ours: Vec<char> = val.iter().filter(|c| c.layout.class() == layout).map(|c| c.ch).collect();
        theirs.sort();
        ours.sort();
        assert_eq!(ours, theirs, "{layout}");
    }
}

#[test]
fn cli_eval_prints_the_table_and_json() {
    let f = fixture("LXGWWenKai-subset.ttf");
    let out = run(&["eval", f.to_str().unwrap(), "--placer", "geometric,naive", "--layouts", "NL01", "--max-per-layout", "5"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("64×64 px") && text.contains("NL01") && text.contains("geometric") && text.contains("naive"), "{text}");
    let out = run(&["eval", f.to_str().unwrap(), "--placer", "naive", "--layouts", "NL02", "--max-per-layout", "2", "--size", "32", "--json"]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["size"], 32);
    assert_eq!(v["evaluated"], 2);
    assert_eq!(v["rows"][0]["layout"], "NL02");
    // A placer that has no model is a usage error when asked for explicitly.
    let out = run(&["eval", f.to_str().unwrap(), "--placer", "car", "--model", "/nonexistent.safetensors"]);
    assert!(!out.status.success());
}

/// The car placer runs through the same path; layouts without a model are not measured for it.
#[test]
fn cli_eval_with_a_car_model_measures_only_its_layouts() {
    use candle_core::{DType, Device};
    use candle_nn::{VarBuilder, VarMap};
    use fontcomplete::car::model::{self, Car, CarConfig};
    let dir = tempfile::tempdir().unwrap();
    let vm = VarMap::new();
    let vb = VarBuilder::from_varmap(&vm, DType::F32, &Device::Cpu);
    let mut cfg = CarConfig::default_for("NL01");
    cfg.image_size = 32;
    cfg.channels = vec![4, 8];
    cfg.hidden = vec![16];
    let _car = Car::new(cfg.clone(), vb).unwrap();
    let m = dir.path().join("nl01.safetensors");
    model::save_model(&m, &cfg, &vm, None).unwrap();
    let f = fixture("LXGWWenKai-subset.ttf");
    let out = run(&["eval", f.to_str().unwrap(), "--model", m.to_str().unwrap(), "--layouts", "NL01,NL02,NL04,NL03-UpperLeft", "--max-per-layout", "3", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // The default list: what users get first, then the placers it is made of.
    assert_eq!(v["placers"], serde_json::json!(["auto", "car", "geometric", "naive"]));
    let row = |l: &str| v["rows"].as_array().unwrap().iter().find(|r| r["layout"] == l).unwrap().clone();
    assert_eq!(row("NL01")["placers"]["car"]["n"], 3);
    assert_eq!(row("NL04")["placers"]["car"]["n"], row("NL04")["count"], "NL04 = NL01 model, iterated");
    // The given model replaces the built-in NL01 one; other classes use the built-in models where
    // there are some, and layouts without a model are not measured for car.
    let placer = fontcomplete::car::CarPlacer::from_files(std::slice::from_ref(&m)).unwrap();
    for l in ["NL02", "NL03-UpperLeft"] {
        let layout = fontcomplete::layout::Layout::from_code(l).unwrap();
        let want = if placer.has_layout(layout) { row(l)["count"].clone() } else { serde_json::json!(0) };
        assert_eq!(row(l)["placers"]["car"]["n"], want, "{l}");
        assert_eq!(row(l)["placers"]["geometric"]["n"], row(l)["count"]);
    }
}

/// `--nested`: held-out characters whose parts are held out too are rebuilt with their parts, by
/// the completion path; the other characters' figures are those of the run without it.
#[test]
fn nested_compositions_are_rebuilt_with_their_parts() {
    let f = fixture("LXGWWenKai-subset.ttf");
    let eval = |extra: &[&str]| -> serde_json::Value {
        let mut args = vec!["eval", f.to_str().unwrap(), "--placer", "geometric", "--holdout", "0.5", "--json"];
        args.extend_from_slice(extra);
        let out = run(&args);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let (off, on) = (eval(&[]), eval(&["--nested"]));
    let nested = on["nested"].as_u64().unwrap();
    assert!(nested > 0, "no nested held-out characters in the fixture at --holdout 0.5");
    assert_eq!(off["evaluated"].as_u64().unwrap() + nested, on["evaluated"].as_u64().unwrap());
    let row = |v: &serde_json::Value, key: &str| v["rows"].as_array().unwrap().iter().find(|r| r["layout"] == key).cloned().unwrap();
    // The direct characters are rebuilt as without --nested, but for a part the font would draw
    // only by its cut from characters that --nested holds out too (疒 from the fixture's ⿸疒X:
    // without --nested they stay in the font, and 疒 is drawn as they draw it).
    let direct = |v: &serde_json::Value| -> std::collections::BTreeMap<String, serde_json::Value> {
        v["chars"].as_array().unwrap().iter().filter(|c| c["nested"] == false).map(|c| (c["ch"].as_str().unwrap().to_string(), c.clone())).collect()
    };
    let (d_off, d_on) = (direct(&off), direct(&on));
    assert_eq!(d_off.keys().collect::<Vec<_>>(), d_on.keys().collect::<Vec<_>>());
    for (ch, a) in &d_off {
        let b = &d_on[ch];
        if a["planned"] == b["planned"] {
            assert_eq!(a["metrics"], b["metrics"], "{ch}");
        } else {
            assert_eq!(a["planned"].as_str(), Some(ch.as_str()), "{ch}: {} / {}", a["planned"], b["planned"]);
        }
    }
    assert_eq!(row(&on, "direct")["placers"]["geometric"]["n"], row(&off, "all")["placers"]["geometric"]["n"]);
    let n = row(&on, "nested");
    assert_eq!(n["count"].as_u64().unwrap(), nested);
    // Some are rebuilt (a part that is itself a composition), and marked.
    assert!(n["unbuilt"].as_u64().unwrap() < nested);
    let chars = on["chars"].as_array().unwrap();
    assert!(chars.iter().any(|c| c["nested"] == true && c["planned"].is_string() && !c["metrics"][0].is_null()));
}

/// `--three-part`: the held-out ⿰ / ⿱ characters one of whose parts the font composes the same way
/// are rebuilt from the three leaves (⿲ / ⿳) and reported in rows NL04 / NL05 only; the real glyph
/// is the truth, and every leaf is a character the reduced font still has.
#[test]
fn three_part_eval_rebuilds_side_by_side_characters_from_their_leaves() {
    let f = fixture("SmileySans-compositions.ttf");
    let out = run(&["eval", f.to_str().unwrap(), "--placer", "geometric", "--three-part", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // 8 on this fixture: readings whose sequence or split part names strokes are left out.
    assert!(v["evaluated"].as_u64().unwrap() >= 5, "{}", v["evaluated"]);
    let chars = v["chars"].as_array().unwrap();
    let held: std::collections::HashSet<String> = chars.iter().map(|c| c["ch"].as_str().unwrap().to_string()).collect();
    for c in chars {
        let layout = c["layout"].as_str().unwrap();
        assert!(layout == "NL04" || layout == "NL05", "{c}");
        let planned: Vec<char> = c["planned"].as_str().unwrap().chars().collect();
        assert_eq!(planned.len(), 4, "an IDC and three leaves: {c}");
        assert_eq!(planned[0], if layout == "NL04" { '⿲' } else { '⿳' });
        assert!(planned[1..].iter().all(|p| !held.contains(&p.to_string())), "a leaf is held out: {c}");
        assert!(planned[1..].iter().all(|&p| fontcomplete::ids::few_strokes(p) != Some(1)), "a single-stroke leaf: {c}");
        let m = &c["metrics"][0];
        assert!(m["chamfer"].as_f64().unwrap() < 10.0, "{c}");
    }
    for r in v["rows"].as_array().unwrap() {
        let l = r["layout"].as_str().unwrap();
        assert!(matches!(l, "NL04" | "NL05" | "all"), "row {l}");
    }
    // Not with --nested (it evaluates what the planner builds).
    assert!(!run(&["eval", f.to_str().unwrap(), "--three-part", "--nested"]).status.success());
}

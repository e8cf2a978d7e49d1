//! Variable fonts in, variable fonts out: the glyf + gvar fixture (Noto Sans SC [wght], merged
//! from the npm package's web subsets by scripts/make_variable.py) completed, and the new glyphs
//! read back from the written font at the default and at wght 900 (skrifa applies gvar as a
//! rasteriser does).

mod common;

use fontcomplete::font::SourceFont;
use fontcomplete::pipeline::{self, Options};
use fontcomplete::raster::rasterize_em;
use kurbo::BezPath;
use read_fonts::TableProvider;
use read_fonts::types::F2Dot14;

const FONT: &str = "NotoSansSC-VF-subset.ttf";

/// Ink IoU of two outlines at 64 px over the em box.
fn iou(a: &BezPath, b: &BezPath, em: kurbo::Rect) -> f64 {
    let (x, y) = (rasterize_em(a, em, 64), rasterize_em(b, em, 64));
    let (mut i, mut u) = (0.0, 0.0);
    for (p, q) in x.iter().zip(&y) {
        let (p, q) = (*p >= 0.5, *q >= 0.5);
        i += (p && q) as u8 as f64;
        u += (p || q) as u8 as f64;
    }
    if u == 0.0 { 1.0 } else { i / u }
}

fn ink(a: &BezPath, em: kurbo::Rect) -> f64 {
    rasterize_em(a, em, 64).iter().filter(|&&v| v >= 0.5).count() as f64
}

#[test]
fn a_completed_variable_font_varies_its_new_glyphs_like_its_own() {
    let font = SourceFont::open(common::fixture(FONT), 0).unwrap();
    let space = font.design_space().expect("a variable font");
    assert_eq!(space.axes.len(), 1);
    assert_eq!(space.font_regions.len(), 1, "the font's own glyphs: one region, wght 100 → 900");
    // New glyphs get a master at each named instance (200 … 900; 100 is the default).
    assert_eq!(space.regions.len(), 8, "{:?}", space.regions);
    let k900 = space.regions.iter().position(|r| r[0].1 == 1.0).unwrap();
    let mut opts = Options::default();
    opts.plan.max_new = Some(300);
    let done = pipeline::complete(&font, &opts).unwrap();
    let counts = done.masters.expect("masters drawn");
    assert_eq!(counts.placed_at_master + counts.default_placement, done.glyphs.len() * space.regions.len());
    let (bytes, _) = done.font.expect("written");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("out.ttf");
    std::fs::write(&path, &bytes).unwrap();
    common::ots_ok(&path).unwrap();
    let out = SourceFont::from_bytes(path.clone(), bytes, 0).unwrap();
    // gvar and HVAR cover every glyph.
    let f = out.font_ref();
    assert_eq!(f.gvar().unwrap().glyph_count(), out.num_glyphs);
    let heavy = [F2Dot14::from_f32(1.0)];
    let at900 = out.at_location(&heavy);
    let source900 = font.at_location(&heavy);
    let em = font.em_box();
    let cmap = out.cmap();
    let (mut n, mut same_default, mut same_master, mut ratio_new, mut ratio_old) = (0, 0.0, 0.0, 0.0, 0.0);
    for g in done.glyphs.iter().filter(|g| g.gid.is_some()) {
        let ch = done.plan.items[g.item].target.unwrap();
        let gid = cmap[&(ch as u32)];
        // The written glyph at the default is the composed one; at wght 900, its master.
        let (d, m) = (out.outline(gid).unwrap(), at900.outline(gid).unwrap());
        same_default += iou(&d, &g.outline.to_path(), em);
        same_master += iou(&m, &g.outline.with_points(&g.masters[k900]).to_path(), em);
        ratio_new += ink(&m, em) / ink(&d, em).max(1.0);
        n += 1;
    }
    // The font's own ideographs gain this much ink from wght 100 to 900.
    let own: Vec<_> = font.cmap().range(0x4E00..=0x9FFF).map(|(_, g)| *g).take(200).collect();
    for &g in &own {
        ratio_old += ink(&source900.outline(g).unwrap(), em) / ink(&font.outline(g).unwrap(), em).max(1.0);
    }
    let n = n as f64;
    let (same_default, same_master, ratio_new, ratio_old) = (same_default / n, same_master / n, ratio_new / n, ratio_old / own.len() as f64);
    assert!(n >= 250.0, "{n} new glyphs");
    assert!(same_default > 0.98, "default: IoU {same_default:.4} with the composed glyphs");
    assert!(same_master > 0.98, "wght 900: IoU {same_master:.4} with the composed masters");
    assert!(ratio_old > 2.0, "the fixture's own glyphs gain {ratio_old:.2}× ink");
    assert!((ratio_new / ratio_old - 1.0).abs() < 0.2, "new glyphs gain {ratio_new:.2}× ink from 100 to 900, the font's own {ratio_old:.2}×");
    // And what completing the font as drawn at 900 builds there is close to the variable font's
    // glyphs at 900 (the same plan, placed at the master).
    let mut close = 0.0;
    let p = pipeline::Pipeline::new(&source900, fontcomplete::ids::IdsTable::builtin(), opts.plan.region);
    let mut static_opts = opts.clone();
    static_opts.write = None;
    let stat = p.complete(&static_opts, &pipeline::Quiet).unwrap();
    let mut m = 0.0;
    for g in stat.glyphs.iter().filter(|g| g.gid.is_some()) {
        let ch = stat.plan.items[g.item].target.unwrap();
        if let Some(&gid) = cmap.get(&(ch as u32)) {
            close += iou(&at900.outline(gid).unwrap(), &g.outline.to_path(), em);
            m += 1.0;
        }
    }
    assert!(m >= 200.0, "{m} characters in both");
    assert!(close / m > 0.88, "wght 900: IoU {:.3} with completing the font drawn at 900", close / m);
}

#[test]
fn cff2_variable_fonts_are_refused_with_a_message() {
    let o = common::run(&[common::fixture("hostile/cff2.otf").to_str().unwrap(), "-o", "/dev/null"]);
    assert_ne!(o.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&o.stderr).contains("CFF2"));
}

#[test]
fn eval_measures_a_variable_font_at_locations_and_refuses_them_on_a_static_one() {
    let vf = common::fixture(FONT);
    let o = common::run(&["eval", vf.to_str().unwrap(), "--placer", "auto", "--location", "wght=100,900", "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let locs = r["locations"].as_array().unwrap();
    assert_eq!(locs.iter().map(|l| l[0].as_str().unwrap()).collect::<Vec<_>>(), ["wght=100", "wght=900"]);
    let iou = |v: &serde_json::Value| v["rows"].as_array().unwrap().iter().find(|row| row["layout"] == "all").unwrap()["placers"]["auto"]["iou"].as_f64().unwrap();
    // At the default the figures are the default's; at 900 heavier glyphs against heavier truth.
    assert!((iou(&locs[0][1]) - iou(&r)).abs() < 1e-9);
    assert!(iou(&locs[1][1]) > 0.5, "IoU at 900: {}", iou(&locs[1][1]));
    let stat = common::fixture("LXGWWenKai-subset.ttf");
    let o = common::run(&["eval", stat.to_str().unwrap(), "--placer", "geometric", "--location", "wght=900"]);
    assert_ne!(o.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not a variable font"), "{}", String::from_utf8_lossy(&o.stderr));
}

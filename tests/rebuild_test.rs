//! The rebuild test on real fixtures: the font's own characters, rebuilt from their parts, tell
//! which parts-in-slots it does not draw the way the layout says; sequences with them are ranked
//! down or their characters skipped, and the test needs a font big enough to tell.

mod common;

use common::*;
use fontcomplete::font::SourceFont;
use fontcomplete::ids::IdsTable;
use fontcomplete::layout::Layout;
use fontcomplete::pipeline::{Options, Pipeline};
use fontcomplete::place::{Part, PlaceRequest};
use fontcomplete::plan::PlanOptions;
use fontcomplete::rebuild;
use kurbo::Shape;

/// 1,786 characters of Smiley Sans, 1,231 of them compositions (fonts-fixtures/README.md).
const BIG: &str = "SmileySans-compositions.ttf";

#[test]
fn a_slot_the_font_draws_crossing_is_distrusted_and_common_slots_are_not() {
    let font = SourceFont::open(fixture(BIG), 0).unwrap();
    let pipe = Pipeline::new(&font, IdsTable::builtin(), Default::default());
    assert!(pipe.compositions().len() >= rebuild::MIN_COMPOSITIONS);
    for placer in ["auto", "geometric"] {
        let d = pipe.distrusted(placer, &Default::default()).unwrap();
        // 一 on top of ⿱: 下 丕 王 … where the 一 touches or crosses what is under it.
        let (median, n) = d.slots[&(Layout::TopBottom, 0, '一')];
        assert!(n >= rebuild::MIN_REBUILDS && median > rebuild::FACTOR * d.font_median, "{placer}: {median} over {n}, font {}", d.font_median);
        // Common components in their usual slots rebuild well (on a 400-character font, 宀 was
        // distrusted: MIN_COMPOSITIONS).
        for slot in [(Layout::LeftRight, 0, '女'), (Layout::LeftRight, 0, '氵'), (Layout::LeftRight, 0, '冫'), (Layout::TopBottom, 0, '宀'), (Layout::TopBottom, 0, '艹')] {
            assert!(!d.slots.contains_key(&slot), "{placer}: {slot:?} distrusted: {:?}", d.slots[&slot]);
        }
    }
}

#[test]
fn distrusted_characters_are_skipped_with_the_reason_and_kept_without_the_test() {
    let dir = tempfile::tempdir().unwrap();
    let input = fixture(BIG);
    let report = dir.path().join("r.json");
    let out = dir.path().join("out.ttf");
    // 亘 ⿱一旦, 兀 ⿱一儿, 丟 ⿱一去, 亍 ⿱一丁 have only such sequences; 妸 ⿰女可 is fine.
    let (input, report, out) = (input.to_str().unwrap(), report.to_str().unwrap(), out.to_str().unwrap());
    let args = |extra: &[&'static str]| [&[input, "-o", out, "--chars", "亘兀丟亍妸", "--report", report, "--log", "error"], extra].concat();
    let o = run(&args(&[]));
    assert_eq!(o.status.code(), Some(3), "{}", String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(report).unwrap()).unwrap();
    let skipped = r["skipped"].as_array().unwrap();
    for c in ["亘", "兀", "丟", "亍"] {
        let s = skipped.iter().find(|s| s["char"] == c).unwrap_or_else(|| panic!("{c} not skipped: {skipped:?}"));
        assert!(s["reason"].as_str().unwrap().contains("一 as part 1 of NL02 is distrusted"), "{s}");
    }
    assert!(!skipped.iter().any(|s| s["char"] == "妸"), "{skipped:?}");
    ots_ok(std::path::Path::new(out)).unwrap();
    let new = SourceFont::open(out, 0).unwrap().cmap();
    assert!(new.contains_key(&('妸' as u32)) && !new.contains_key(&('亘' as u32)));
    // Without the test every one of them is built.
    let o = run(&args(&["--no-rebuild-test"]));
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let new = SourceFont::open(out, 0).unwrap().cmap();
    for c in "亘兀丟亍妸".chars() {
        assert!(new.contains_key(&(c as u32)), "{c} not built with --no-rebuild-test");
    }
}

#[test]
fn a_small_font_judges_no_slot() {
    // 215 compositions: every slot has a handful of rebuilds, placed from few statistics.
    let font = SourceFont::open(fixture("NotoSansSC-subset.otf"), 0).unwrap();
    let pipe = Pipeline::new(&font, IdsTable::builtin(), Default::default());
    assert!(pipe.compositions().len() < rebuild::MIN_COMPOSITIONS);
    assert!(pipe.distrusted("auto", &Default::default()).unwrap().slots.is_empty());
    let with = pipe.plan(&Options { plan_only: true, ..Options::default() }).unwrap();
    let without = pipe.plan(&Options { plan_only: true, rebuild_test: false, plan: PlanOptions::default(), ..Options::default() }).unwrap();
    assert_eq!(with.items.len(), without.items.len());
    assert_eq!(with.skipped.len(), without.skipped.len());
}

#[test]
fn a_harvested_form_never_comes_from_the_character_being_built() {
    // The rebuild test rebuilds characters the font has: cut out of themselves, they would all
    // come back perfect and nothing would be learnt.
    let font = SourceFont::open(fixture(BIG), 0).unwrap();
    let pipe = Pipeline::new(&font, IdsTable::builtin(), Default::default());
    let harvest = pipe.placer("harvest", &[]).unwrap();
    let em = font.em_box();
    let comps: Vec<_> = pipe.compositions().iter().filter(|c| c.layout != Layout::Single).take(400).cloned().collect();
    let outlines: Vec<Vec<kurbo::BezPath>> = comps.iter().map(|c| c.parts.iter().map(|p| font.outline(p.1).unwrap()).collect()).collect();
    let requests = |with_target: bool| -> Vec<PlaceRequest<'_>> {
        comps
            .iter()
            .zip(&outlines)
            .map(|(c, os)| PlaceRequest {
                layout: c.layout,
                parts: c.parts.iter().zip(os).map(|(p, o)| Part { outline: o, bbox: o.bounding_box(), ch: Some(p.0) }).collect(),
                target: with_target.then_some(c.ch),
            })
            .collect()
    };
    let own = |placed: &[Vec<fontcomplete::place::Placed>]| comps.iter().zip(placed).filter(|(c, ps)| ps.iter().any(|p| p.from == Some(c.ch))).count();
    let without = harvest.place_forms(em, &requests(false)).unwrap();
    assert!(own(&without) > 100, "the test needs characters that are their own best source: {}", own(&without));
    let with = harvest.place_forms(em, &requests(true)).unwrap();
    assert_eq!(own(&with), 0);
}

//! Parts the font lacks, drawn by their cut from its own characters: a character the font has
//! no glyph of, which its enclosures draw alike around parts it has (the flag fixture lacks 𢦏
//! and draws 哉 栽 裁 載), is drawn as they draw it, not composed from its sequence.

mod common;

use common::fixture;
use fontcomplete::font::SourceFont;
use fontcomplete::ids::IdsTable;
use fontcomplete::layout::{Enclosure, Layout};
use fontcomplete::pipeline::{Options, Pipeline, Quiet};
use fontcomplete::plan::{PlanOptions, Source};
use fontcomplete::raster::rasterize_em;

/// Ink pixels (≥ 0.5) of an image.
fn ink(img: &[f32]) -> Vec<bool> {
    img.iter().map(|&v| v >= 0.5).collect()
}

#[test]
fn a_wrapper_the_font_lacks_is_drawn_as_its_enclosures_draw_it() {
    let font = SourceFont::open(fixture("NotoSerifSC-flag.otf"), 0).unwrap();
    let pipe = Pipeline::new(&font, IdsTable::builtin(), Default::default());
    let opts = Options { plan: PlanOptions { chars: Some(vec!['𢦏']), ..Default::default() }, ..Options::default() };
    let done = pipe.complete(&opts, &Quiet).unwrap();
    let i = done.plan.items.iter().position(|it| it.target == Some('𢦏')).unwrap_or_else(|| panic!("𢦏 not planned: {:?}", done.plan.skipped));
    let item = &done.plan.items[i];
    let key = ('𢦏', Layout::Enclosed(Enclosure::UpperRight), 0);
    assert_eq!((item.layout, item.parts.len(), item.parts[0].source), (Layout::Single, 1, Source::Cut(key)), "{item:?}");
    let cut = &done.plan.cut.as_ref().expect("the default plans cut parts")[&key];
    assert!("哉栽裁載".contains(cut.from), "cut from {}", cut.from);
    // The glyph is the source's outer group where the source draws it: its ink lies in the
    // source's ink, and it is most of it but not all (the inner part is not drawn).
    let em = font.em_box();
    let gid = font.cmap()[&(cut.from as u32)];
    let src = ink(&rasterize_em(&font.outline(gid).unwrap(), em, 64));
    let glyph = &done.glyphs.iter().find(|g| g.item == i).unwrap();
    let ours = ink(&rasterize_em(&glyph.outline.to_path(), em, 64));
    let n = ours.iter().filter(|&&x| x).count();
    let inside = ours.iter().zip(&src).filter(|(o, s)| **o && **s).count();
    let all = src.iter().filter(|&&x| x).count();
    assert!(inside as f64 >= 0.97 * n as f64, "{inside} of {n} ink pixels inside {}", cut.from);
    assert!((0.3..0.9).contains(&(n as f64 / all as f64)), "{n} of {}'s {all} ink pixels", cut.from);
    // Its own second opinion: nothing placed, nothing to disagree with.
    let check = glyph.check.expect("checked");
    assert_eq!((check.disagree, check.overlap), (0.0, 0.0), "{check:?}");
    // With the CAR or geometric placer it is composed from its sequence, as before.
    let opts = Options { placer: "geometric".into(), ..opts };
    let done = pipe.complete(&opts, &Quiet).unwrap();
    assert!(done.plan.cut.is_none());
    assert!(done.plan.items.iter().all(|it| it.parts.iter().all(|p| !matches!(p.source, Source::Cut(_)))));
}

/// A part the font lacks beside a part it has: the Smiley Sans fixture has no 氵 or 扌 but draws
/// 江 波 活 and 折 拉 拍, so ⿰氵X and ⿰扌X are built with those left parts (the cut serves that
/// slot, an unencoded item; the form comes from one of them), where before they were skipped
/// (氵 atomic, 扌 ⿻𬺰㇀ strokes).
#[test]
fn a_part_the_font_lacks_beside_another_is_drawn_as_its_characters_draw_it() {
    let built = common::complete_chars("SmileySans-compositions.ttf", "河湖扣");
    for (g, from) in built.iter().zip(["江波活", "江波活", "折拉拍"]) {
        let part = &g["parts"][0];
        assert_eq!(part["source"].as_str(), Some("intermediate"), "{g}");
        let h = part["harvested_from"].as_str().unwrap_or_else(|| panic!("{g}"));
        assert!(from.contains(h), "{}: form from {h}", g["char"]);
        common::assert_parts_apart(g["char"].as_str().unwrap(), g);
    }
}

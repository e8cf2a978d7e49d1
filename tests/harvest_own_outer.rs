//! An enclosure's outer part drawn without its own inner part, on a real fixture: Smiley Sans
//! draws 麂 麇 麈 麋 ⿸鹿X with X where 鹿's 比 would be, and 虞 ⿸虍吴 without 虍's inner strokes.
//! The harvest takes that outer group as the form 鹿 (虍) has there (`harvest::References`), so
//! a new ⿸鹿X is drawn the same way; before, 鹿 was placed whole and X lay on its 比, 35–72 % of
//! a part's ink under the other, the glyph a blob with a foreign part.

mod common;

use common::*;
use fontcomplete::font::SourceFont;
use fontcomplete::ids::{IdsTable, Region};
use fontcomplete::layout::{Enclosure, Layout};
use fontcomplete::place::{GeometricPlacer, HarvestPlacer};
use fontcomplete::plan::{compositions_in, inked_chars};
use kurbo::Shape;

#[test]
fn outer_parts_are_drawn_without_the_inner_part_the_new_one_replaces() {
    let chars = "䴟麀麃麐麖虖虜膚";
    for (c, g) in chars.chars().zip(complete_chars("SmileySans-enclosures.ttf", chars)) {
        let seq = g["sequence"].as_str().unwrap();
        assert!(seq.starts_with("⿸鹿") || seq.starts_with("⿸虍"), "{g}");
        // The outer part is a form of the font's own ⿸鹿X / ⿸虍X characters …
        let from = g["parts"][0]["harvested_from"].as_str().unwrap_or_else(|| panic!("{c}: outer part not harvested: {g}"));
        assert!("麂麇麈麋麝鏖虎虏虑虔虚虞".contains(from), "{c}: outer part from {from}");
        // … and the new part does not lie on the strokes it replaces.
        assert_parts_apart(&c.to_string(), &g);
    }
}

/// Noto Sans CJK SC draws its three ⿺尾X characters (屗 屘 𡲥) with the inner part narrow and tall
/// beside 毛's stretched tail, narrower than the stand-alone 寸 子 生: no inner group keeps its
/// component's proportions (`harvest::INNER_ASPECT`). Refused whole, these sources left 尾 with no
/// ⿺ form, and a new ⿺尾X was drawn with the whole 尾 and the inner part on its 毛 (Noto Serif CJK
/// SC's full completion: 53 such glyphs, a fifth of a part's ink under the other). The cut is right
/// (each inner group is its component, contour for contour), so the source gives 尾 its form and
/// the inner group's box says where the new part goes.
#[test]
fn an_outer_part_takes_its_form_from_sources_whose_inner_part_is_drawn_narrower() {
    let g = &complete_chars("NotoSansSC-narrow-inner.otf", "𡳀")[0];
    assert_eq!(g["sequence"], "⿺尾危", "{g}");
    let from = g["parts"][0]["harvested_from"].as_str().unwrap_or_else(|| panic!("尾 not harvested: {g}"));
    assert!("屗屘𡲥".contains(from), "尾 from {from}");
    assert_parts_apart("𡳀", g);
    // 危 goes where the sources hold their inner parts: right of 尾's 丿, over the tail.
    let t = &g["transforms"][1];
    assert!(t[4].as_f64().unwrap() > 300.0, "危 not moved right of 尾's stroke: {t}");
}

/// Noto Serif CJK SC's 𩴾 ⿺鬼蔑 draws 鬼's 厶 inside 蔑's box, under 蔑: as a form of 鬼 it puts
/// that 厶 under every new inner part (37 ⿺鬼X glyphs of the full completion had their X on it).
/// Where 鬼 has another form (魈 ⿺鬼肖 keeps its inner part's box clear), 𩴾 gives none
/// (`harvest::MAX_INNER_BOX_INK`).
#[test]
fn an_outer_form_with_ink_in_its_inner_box_is_not_used_where_there_is_another() {
    let g = &complete_chars("NotoSerifSC-enclosures.otf", "𩳢")[0];
    assert_eq!(g["sequence"], "⿺鬼奄", "{g}");
    assert_eq!(g["parts"][0]["harvested_from"], "魈", "{g}");
    assert_parts_apart("𩳢", g);
}

/// 鶗 ⿺是鳥's cut leaves 是's 日 (a stroke holding two counters) in the inner group. Moving only
/// hole-free strokes back to the outer part (`harvest::detached_to_outer`) moved 鳥's 灬 instead,
/// and 是 without 日 passed the loose checks of an enclosure's outer part: every new ⿺是X was drawn
/// without 日 (TW-Kai's completion: 15; AR PL UKai's: 33, where no other source refused it). A
/// stroke with counters now moves back with them where 是's own ⿺ cut has such a stroke at that
/// height (`harvest::like_own_stroke`), so 鶗 gives 是 whole: as many filled contours and counters
/// as the stand-alone 是, and the new 𠸭 ⿺是口 takes that form. With the rule off, 鶗 gives no form.
/// The Noto Serif enclosure fixture and its harvest.
fn serif_harvest() -> (SourceFont, HarvestPlacer) {
    let font = SourceFont::open(fixture("NotoSerifSC-enclosures.otf"), 0).unwrap();
    let comps = compositions_in(&inked_chars(&font), IdsTable::builtin(), Region::default());
    let em = font.em_box();
    let h = HarvestPlacer::from_compositions(&font, &comps, em, Box::new(GeometricPlacer::from_compositions(&font, &comps, em)));
    (font, h)
}

/// (filled, counters) of an outline: its contours wound as the largest one, and the others.
fn counts(p: &kurbo::BezPath) -> (usize, usize) {
    let cs: Vec<_> = fontcomplete::place::geometric::contours(p).into_iter().filter(|c| c.area().abs() > 0.0).collect();
    let largest = cs.iter().max_by(|a, b| a.bounding_box().area().total_cmp(&b.bounding_box().area())).unwrap().area().signum();
    let filled = cs.iter().filter(|c| c.area().signum() == largest).count();
    (filled, cs.len() - filled)
}

#[test]
fn a_stroke_with_counters_goes_back_to_its_outer_part() {
    let (font, h) = serif_harvest();
    let layout = Layout::Enclosed(Enclosure::LowerLeft);
    let glyph = |c: char| font.outline(font.cmap()[&(c as u32)]).unwrap();
    let shi = glyph('是');
    assert!(counts(&shi).1 >= 2, "是 holds 日's counters: {:?}", counts(&shi));
    let forms = h.forms(layout, 0, '是');
    let from = forms.iter().find(|f| f.source == '鶗').unwrap_or_else(|| panic!("no form of 是 from 鶗: {:?}", forms.iter().map(|f| f.source).collect::<String>()));
    assert_eq!(counts(from.outline), counts(&shi), "是 from 鶗 is not whole");
    // 鳥 keeps its 灬 (its form, where harvested, is whole too).
    let niao = glyph('鳥');
    for f in h.forms(layout, 1, '鳥') {
        assert_eq!(counts(f.outline), counts(&niao), "鳥 from {} is not whole", f.source);
    }
    let g = &complete_chars("NotoSerifSC-enclosures.otf", "𠸭")[0];
    assert_eq!(g["sequence"], "⿺是口", "{g}");
    assert_eq!(g["parts"][0]["harvested_from"], "鶗", "{g}");
    // Not asserted here: where 口 goes. With 鶗 the fixture's only ⿺是X source, 口 takes 鳥's tall
    // box and touches 是's sweep (8 % of its ink; 16 % with 是 placed whole before); the self-check
    // flags it. Full fonts have dozens of ⿺是X sources.
}

/// Noto Serif CJK SC's 尩 ⿺尣王: the cut leaves 尣's dot (above 王, right of 尣's 丿) with 王, and
/// both groups pass as they are — 尣 without its dot (three contours of four) passes the loose
/// checks of an outer part, 王 with a dot (two of one) those of an inner part. Taken so, every new
/// ⿺尣X was drawn without the dot and any character taking 王 from 尩 with a foreign stroke. The
/// counts say a stroke of the outer part is in the inner group, so the repair is taken though the
/// cut passes (`harvest::harvest_one`): 尩 gives 尣 and 王 whole, and 𡯒 ⿺尣日 takes that 尣.
#[test]
fn a_stroke_of_the_outer_part_goes_back_though_the_cut_passes() {
    let (font, h) = serif_harvest();
    let layout = Layout::Enclosed(Enclosure::LowerLeft);
    let glyph = |c: char| font.outline(font.cmap()[&(c as u32)]).unwrap();
    let outer = h.forms(layout, 0, '尣');
    let from = outer.iter().find(|f| f.source == '尩').unwrap_or_else(|| panic!("no form of 尣 from 尩"));
    assert_eq!(counts(from.outline), counts(&glyph('尣')), "尣 from 尩 is not whole");
    for f in h.forms(layout, 1, '王') {
        assert_eq!(counts(f.outline), counts(&glyph('王')), "王 from {} has a stroke of another part", f.source);
    }
    let g = &complete_chars("NotoSerifSC-enclosures.otf", "𡯒")[0];
    assert_eq!(g["sequence"], "⿺尣日", "{g}");
    assert_eq!(g["parts"][0]["harvested_from"], "尩", "{g}");
    // Where 日 goes is not asserted: with 尩 the fixture's only ⿺尣 source, 日 takes 王's box
    // and touches the dot (7 % of its ink; flagged).
}

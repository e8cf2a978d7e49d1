//! A part drawn as a speck: the glyph reads as its other parts, another character (TW-Kai's full
//! completion drew 38 such glyphs, ⿵戊X with X a dot in 戊's corner, ⿺大虫 as 大, ⿴井水 as 井;
//! 14 of them scored as good). Completion leaves such characters out, and every character built on
//! an intermediate with a speck; a part drawn small but readable is kept.
//!
//! The real fixture's compositions, placed by the font's geometric placer with one part shrunk
//! about its centre (the placer TW-Kai's glyphs came from is not reproducible on a fixture's few
//! hundred characters: its own parts there are placed legibly); and where the specks came from,
//! enclosures around a single stroke, on the fixtures' 戌 ⿵戊一 and 犬 ⿺大丶.
//!
//! Parts lying on each other read as no character at all (a blot), and are left out the same way:
//! the fixture's default drawing of ⿵戊X, and its compositions with one part moved onto the other.

mod common;

use common::*;
use fontcomplete::check;
use fontcomplete::compose::{self, MAX_OVERLAP, MIN_PART_SIZE};
use fontcomplete::font::SourceFont;
use fontcomplete::ids::IdsTable;
use fontcomplete::pipeline::{Options, Pipeline, Quiet};
use fontcomplete::place::{PlaceRequest, Placer};
use fontcomplete::plan::{PlanOptions, Source};
use kurbo::{Affine, Rect, Shape};

/// How [`Moving`] moves the last part of a two-part request.
#[derive(Clone, Copy)]
enum Move {
    /// Drawn at this share of its size, about the centre of where the placer put it.
    Shrink(f64),
    /// Onto the first part: its box's centre on the first part's box's centre.
    Onto,
}

/// The geometric placer with the last part of every two-part request (of intermediates only, with
/// `intermediates`) moved by `how`.
struct Moving {
    inner: std::sync::Arc<dyn Placer>,
    how: Move,
    intermediates: bool,
}

impl Placer for Moving {
    fn name(&self) -> &str {
        "moving"
    }
    fn place(&self, em: Rect, requests: &[PlaceRequest<'_>]) -> fontcomplete::error::Result<Vec<Vec<Affine>>> {
        let mut out = self.inner.place(em, requests)?;
        for (ts, r) in out.iter_mut().zip(requests) {
            if ts.len() == 2 && (!self.intermediates || r.target.is_none()) {
                let c = ts[1].transform_rect_bbox(r.parts[1].bbox).center().to_vec2();
                ts[1] = match self.how {
                    Move::Shrink(scale) => Affine::translate(c) * Affine::scale(scale) * Affine::translate(-c) * ts[1],
                    Move::Onto => Affine::translate(ts[0].transform_rect_bbox(r.parts[0].bbox).center().to_vec2() - c) * ts[1],
                };
            }
        }
        Ok(out)
    }
}

#[test]
fn a_part_too_small_to_read_leaves_its_character_out() {
    let font = SourceFont::open(fixture("SmileySans-compositions.ttf"), 0).unwrap();
    let pipe = Pipeline::new(&font, IdsTable::builtin(), Default::default());
    // 𠱣 ⿰口⿹弓土 (an intermediate ⿹弓土 beside 口), 𡘗 ⿺大虫, 𢎥 ⿹弓二, 𫸧 ⿹弓口 — characters the
    // font lacks whose speck-drawn twins TW-Kai's completion had.
    let opts = Options { plan: PlanOptions { chars: Some("𠱣𡘗𢎥𫸧".chars().collect()), ..Default::default() }, rebuild_test: false, ..Options::default() };
    let plan = pipe.plan(&opts).unwrap();
    let built: String = plan.items.iter().filter_map(|i| i.target).collect();
    assert_eq!(built.chars().count(), 4, "{built}");
    // The nested one really is built on an intermediate (⿹弓土).
    assert!(plan.items.iter().any(|i| i.target == Some('𠱣') && i.parts.iter().any(|p| matches!(p.source, Source::Planned(_)))));
    let geometric = pipe.placer("geometric", &[]).unwrap();
    // (scale, intermediates only) → the characters left out.
    for (scale, intermediates, out) in [(1.0, false, ""), (0.6, false, ""), (0.2, false, "𠱣𡘗𢎥𫸧"), (0.2, true, "𠱣")] {
        let placer = Moving { inner: geometric.clone(), how: Move::Shrink(scale), intermediates };
        let mut plan = pipe.plan(&opts).unwrap();
        let mut glyphs = pipe.compose(&plan, &placer, None, &opts.compose, &Quiet).unwrap();
        let n = compose::leave_out_illegible(&mut plan, &mut glyphs, font.num_glyphs);
        let mut skipped: Vec<char> = plan.skipped.iter().filter(|s| s.reason.contains("too small to read")).map(|s| s.ch).collect();
        skipped.sort_unstable();
        let mut want: Vec<char> = out.chars().collect();
        want.sort_unstable();
        assert_eq!((n, &skipped), (want.len(), &want), "scale {scale}, intermediates only {intermediates}");
        // The rest keep their glyphs, renumbered without gaps.
        let encoded: Vec<u32> = glyphs.iter().filter_map(|g| g.gid).map(|g| g.to_u32()).collect();
        assert_eq!(encoded.len(), built.chars().count() - want.len());
        assert!(encoded.iter().all(|&g| g >= font.num_glyphs as u32 && g < font.num_glyphs as u32 + encoded.len() as u32), "{encoded:?}");
    }
    assert!(MIN_PART_SIZE > 0.2 && MIN_PART_SIZE < 0.6);
}

/// Completes `chars` in the fixture `font` with the default placer (with `extra` arguments) and
/// returns the report: exit 0 when every character was built, 3 when some were skipped.
fn complete_report(font: &str, chars: &str, extra: &[&str]) -> serde_json::Value {
    let dir = tempfile::tempdir().unwrap();
    let (report, out) = (dir.path().join("r.json"), dir.path().join("out.ttf"));
    let input = fixture(font);
    let mut args = vec![input.to_str().unwrap(), "-o", out.to_str().unwrap(), "--chars", chars, "--report", report.to_str().unwrap(), "--log", "error"];
    args.extend_from_slice(extra);
    let o = run(&args);
    assert!(matches!(o.status.code(), Some(0 | 3)), "{}", String::from_utf8_lossy(&o.stderr));
    ots_ok(&out).unwrap();
    serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap()
}

/// Why `c` was skipped in a `complete_report`, if it was.
fn skipped_why(r: &serde_json::Value, c: char) -> Option<String> {
    r["skipped"].as_array().unwrap().iter().find(|s| s["char"] == c.to_string()).map(|s| s["reason"].as_str().unwrap().to_string())
}

/// The default placer on the fixture draws no part that small (the fonts' own compositions
/// never do: the threshold is below them), so completion leaves nothing out for it. (Its ⿵戊X
/// and ⿹弓X lie on each other instead: `parts_lying_on_each_other_leave_their_character_out`.)
#[test]
fn the_default_draws_the_fixtures_parts_legibly() {
    let chars = "𠱣𡘗𢎥𫸧𢦓𢦲𤋆";
    let r = complete_report("SmileySans-compositions.ttf", chars, &[]);
    for c in chars.chars() {
        let why = skipped_why(&r, c);
        assert!(!why.as_deref().is_some_and(|w| w.contains("too small to read")), "{c}: {why:?}");
    }
    assert!(skipped_why(&r, '𡘗').is_none(), "⿺大虫 is built");
}

/// Parts lying on each other: neither reads, and the glyph is a blot where the character should
/// be. The fixture has no form of 戊 around a part (its ⿵ characters are 戍 戌 戎 and the like,
/// around a stroke), so the default draws 𢦓 ⿵戊刀 with 刀 on 戊's strokes, and 嘁 ⿰口戚 with an
/// intermediate 戚 ⿵戊尗 drawn so: both are left out, each with why; 𡘗 ⿺大虫 and 坴 ⿱⿱土八土
/// are drawn with their parts apart and kept. The rule needs the self-check's figures: with
/// `--no-check` the glyphs are written as drawn.
#[test]
fn parts_lying_on_each_other_leave_their_character_out() {
    let chars = "𢦓嘁𡘗坴";
    let r = complete_report("SmileySans-compositions.ttf", chars, &[]);
    for c in "𢦓嘁".chars() {
        let why = skipped_why(&r, c).unwrap_or_else(|| panic!("{c} was written"));
        assert!(why.contains("parts lie on each other") && why.contains(&format!("over {:.0} %", 100.0 * MAX_OVERLAP)), "{c}: {why}");
    }
    for c in "𡘗坴".chars() {
        assert_eq!(skipped_why(&r, c), None, "{c}");
    }
    let unchecked = complete_report("SmileySans-compositions.ttf", chars, &["--no-check"]);
    assert!(unchecked["skipped"].as_array().unwrap().is_empty(), "{}", unchecked["skipped"]);
}

/// A stroke lying mostly under another part is not drawn at all, whatever the sequence names:
/// 𦉯 ⿵网一's 一 lands on 网's crossing strokes (51 % of its ink under them on the Noto Serif
/// fixture) and the glyph reads as 网. Parts that name strokes count only over
/// `MAX_STROKE_OVERLAP`, so 旦 ⿱日一, a stroke sequence whose parts lie apart, is built.
#[test]
fn a_stroke_under_another_part_leaves_its_character_out() {
    let r = complete_report("NotoSerifSC-net.otf", "𦉯旦", &[]);
    let why = skipped_why(&r, '𦉯').unwrap_or_else(|| panic!("𦉯 was written"));
    assert!(why.contains("parts lie on each other"), "{why}");
    let built: Vec<&str> = r["generated"].as_array().unwrap().iter().map(|g| g["char"].as_str().unwrap()).collect();
    assert_eq!(built, vec!["旦"]);
    let g = &r["generated"][0];
    assert_eq!(g["sequence"], "⿱日一");
    assert!(g["check"]["figures"]["overlap"].as_f64().unwrap() < compose::MAX_STROKE_OVERLAP, "{g}");
}

/// An enclosure around a part composed in the same run has no room a designer drew: where its
/// inner part overlaps it at all (over `MAX_COMPOSED_OUTER_OVERLAP`, under `MAX_OVERLAP`), the
/// inner part is over the outer part's strokes and the character is left out, and so is every
/// character built on it. On the LXGW WenKai fixture 囧 ⿴𡆦冂 (𡆦 composed ⿴囗八, 冂 over 八) has
/// 16 % of a part's ink under the other, and 朙 ⿰囧月 is built on it; 屙 ⿸尸阿 (6 %) keeps the
/// general bar: its outer part is the font's. An upper-left enclosure around a stack whose bottom
/// part the font has keeps it too (`plan::room_of_own_part`): the Smiley Sans fixture lacks 屵, and
/// 嶏 ⿸屵配 (屵 composed ⿱山厂, 13 %) is built in 厂's room; so is 毤 ⿺兊毛, whose parts lie apart.
#[test]
fn an_inner_part_over_a_composed_outer_part_leaves_its_character_out() {
    let bar = format!("over {:.0} %", 100.0 * compose::MAX_COMPOSED_OUTER_OVERLAP);
    let between = |v: f64| v > compose::MAX_COMPOSED_OUTER_OVERLAP && v < MAX_OVERLAP;
    for (font, chars, left, kept, over) in [("LXGWWenKai-subset.ttf", "囧朙屙", "囧朙", "𡆦阿屙", "屙"), ("SmileySans-compositions.ttf", "嶏毤", "", "屵嶏兊毤", "嶏")] {
        let r = complete_report(font, chars, &[]);
        for c in left.chars() {
            let why = skipped_why(&r, c).unwrap_or_else(|| panic!("{font}: {c} was written"));
            assert!(why.contains("outer part composed here") && why.contains(&bar), "{font}: {c}: {why}");
        }
        let generated = r["generated"].as_array().unwrap();
        let built: String = generated.iter().map(|g| g["char"].as_str().unwrap()).collect();
        assert_eq!(built, kept, "{font}");
        // The kept enclosure overlaps over the new bar: it is held to the general one.
        let overlap = generated.iter().find(|g| g["char"] == over).unwrap()["check"]["figures"]["overlap"].as_f64().unwrap();
        assert!(between(overlap), "{font}: {over} {overlap}");
    }
}

/// Before an enclosure is drawn around a part the font lacks, the character's other sequences are
/// tried: 𣃬's alternative (X) ⿸𭤨升 needs 𭤨 ⿰方𠂉, which the Noto Serif flag fixture lacks, and
/// was drawn with 升 over 方's hook (11 % of a part's ink under the other); its T row ⿰方⿱𠂉升
/// is drawn as the font draws 旗, its parts apart, and 𭤨 is not built for it.
#[test]
fn an_enclosure_around_a_part_the_font_lacks_yields_to_another_sequence() {
    let r = complete_report("NotoSerifSC-flag.otf", "𣃬", &[]);
    let built = r["generated"].as_array().unwrap();
    assert_eq!(built.len(), 1, "{built:?}");
    assert_eq!((built[0]["char"].as_str(), built[0]["sequence"].as_str()), (Some("𣃬"), Some("⿰方⿱𠂉升")));
    assert!(built[0]["check"]["figures"]["overlap"].as_f64().unwrap() < check::RETRY_OVERLAP, "{}", built[0]);
    assert!(r["skipped"].as_array().unwrap().is_empty(), "{}", r["skipped"]);
}

/// An outer part the font lacks takes its form from the font's own characters around a part it
/// has: the flag fixture lacks 𢦏 and draws 哉 栽 裁 載 (⿹𢦏X), so 𢦷 ⿹𢦏方 is built with 𢦏's
/// form from one of them, 方 in the room they keep under 𢦏's long stroke. 𢦏 itself is drawn by
/// its cut from them (`tests/cut_parts.rs`); composed ⿽戈十 on the fixture's few characters it
/// was left out with its parts on each other. Before the forms, 𢦷 was drawn around that
/// composition and left out with it.
#[test]
fn an_outer_part_the_font_lacks_takes_its_form_from_the_fonts_characters() {
    let r = complete_report("NotoSerifSC-flag.otf", "𢦷", &[]);
    let built = r["generated"].as_array().unwrap();
    let g = built.iter().find(|g| g["char"] == "𢦷").unwrap_or_else(|| panic!("{built:?}"));
    assert_eq!(g["sequence"].as_str(), Some("⿹𢦏方"));
    let from = g["parts"][0]["harvested_from"].as_str().unwrap_or_else(|| panic!("{g}"));
    assert!("哉栽裁載".contains(from), "{from}");
    assert!(g["check"]["figures"]["overlap"].as_f64().unwrap() < compose::MAX_COMPOSED_OUTER_OVERLAP, "{g}");
    let own = built.iter().find(|g| g["char"] == "𢦏").unwrap_or_else(|| panic!("𢦏 built as 𢦷's part: {built:?}"));
    assert_eq!((own["layout"].as_str(), own["parts"][0]["source"].as_str()), (Some("NL00"), Some("cut")), "{own}");
}

/// Exactly the glyphs whose parts lie on each other are left out, and every character built on
/// an intermediate drawn so; parts that name strokes (𭅠 ⿱十几: strokes touch and cross where
/// the designer puts them) count only over their own bar. The fixture's compositions are placed by its geometric
/// placer, with the second part moved onto the first.
#[test]
fn every_character_built_on_parts_lying_on_each_other_is_left_out() {
    let font = SourceFont::open(fixture("SmileySans-compositions.ttf"), 0).unwrap();
    let pipe = Pipeline::new(&font, IdsTable::builtin(), Default::default());
    // 嵇 ⿰禾⿱尤山 and 坴 ⿱⿱土八土 are built on an intermediate; 冁 ⿰单展 is not.
    let opts = Options { plan: PlanOptions { chars: Some("嵇坴冁𭅠".chars().collect()), ..Default::default() }, rebuild_test: false, ..Options::default() };
    let plan = pipe.plan(&opts).unwrap();
    let nested = |c: char| plan.items.iter().any(|i| i.target == Some(c) && i.parts.iter().any(|p| matches!(p.source, Source::Planned(_))));
    assert!(nested('嵇') && nested('坴') && !nested('冁'));
    let geometric = pipe.placer("geometric", &[]).unwrap();
    let reference = pipe.reference("auto", &[]).unwrap().expect("the default has a self-check");
    let left_out = |placer: &dyn Placer, checked: bool| {
        let mut plan = pipe.plan(&opts).unwrap();
        let mut glyphs = pipe.compose(&plan, placer, checked.then_some(reference.as_ref()), &opts.compose, &Quiet).unwrap();
        compose::leave_out_illegible(&mut plan, &mut glyphs, font.num_glyphs);
        let mut out: Vec<char> = plan.skipped.iter().filter(|s| s.reason.contains("on each other")).map(|s| s.ch).collect();
        out.sort_unstable();
        out.into_iter().collect::<String>()
    };
    let sorted = |s: &str| {
        let mut v: Vec<char> = s.chars().collect();
        v.sort_unstable();
        v.into_iter().collect::<String>()
    };
    assert_eq!(left_out(geometric.as_ref(), true), "");
    assert_eq!(left_out(&Moving { inner: geometric.clone(), how: Move::Onto, intermediates: false }, true), sorted("嵇坴冁"));
    assert_eq!(left_out(&Moving { inner: geometric.clone(), how: Move::Onto, intermediates: true }, true), sorted("嵇坴"));
    // Without the self-check nothing measures the overlap.
    assert_eq!(left_out(&Moving { inner: geometric.clone(), how: Move::Onto, intermediates: false }, false), "");
}

/// The geometric placer's inner box for an outer part is not learned from characters around a
/// single stroke: an enclosure of the fixture whose two copies give its outer part a box of its
/// own (moving where a new inner part goes) moves nothing when its inner part is read as a
/// stroke (一), as 戌 ⿵戊一 or 犬 ⿺大丶 are.
#[test]
fn enclosures_around_a_stroke_teach_no_inner_box() {
    use fontcomplete::layout::Layout;
    use fontcomplete::place::GeometricPlacer;
    use fontcomplete::place::Part;
    use fontcomplete::plan::{Composition, font_compositions};
    let font = SourceFont::open(fixture("SmileySans-compositions.ttf"), 0).unwrap();
    let em = font.em_box();
    let comps = font_compositions(&font, IdsTable::builtin(), Default::default());
    let kou = font.cmap()[&('口' as u32)];
    let yi = font.cmap()[&('一' as u32)];
    let kou_outline = font.outline(kou).unwrap();
    let with = |extra: Vec<Composition>| GeometricPlacer::from_compositions(&font, &[comps.clone(), extra].concat(), em);
    let place = |p: &GeometricPlacer, c: &Composition| {
        let outer = font.outline(c.parts[0].1).unwrap();
        let parts = vec![Part { outline: &outer, bbox: outer.bounding_box(), ch: Some(c.parts[0].0) }, Part { outline: &kou_outline, bbox: kou_outline.bounding_box(), ch: Some('口') }];
        p.place(em, &[PlaceRequest { layout: c.layout, parts, target: None }]).unwrap().remove(0)
    };
    let base = with(Vec::new());
    let mut tried = 0;
    for c in comps.iter().filter(|c| matches!(c.layout, Layout::Enclosed(_)) && c.parts.len() == 2) {
        let before = place(&base, c);
        if place(&with(vec![c.clone(), c.clone()]), c) == before {
            continue; // its outer part has a box of its own already, or its glyph does not cut
        }
        let stroke = Composition { parts: vec![c.parts[0], ('一', yi)], ..c.clone() };
        assert_eq!(place(&with(vec![stroke.clone(), stroke]), c), before, "{} read as around a stroke taught where 口 goes", c.ch);
        tried += 1;
    }
    assert!(tried >= 5, "only {tried} enclosures of the fixture move their outer part's box");
}

/// A harvested outer form from a character around a single stroke serves requests around a
/// stroke only: Smiley Sans's 犬 ⿺大丶 is harvested (its 大 is a form of the ⿺ slot), and before
/// the rule 𡘗 ⿺大虫 took that 大 and put 虫 where 犬's dot is, at a fifth of its size.
#[test]
fn an_outer_form_around_a_stroke_is_not_given_a_component() {
    use fontcomplete::layout::Layout;
    use fontcomplete::place::{GeometricPlacer, HarvestPlacer, Part};
    let font = SourceFont::open(fixture("SmileySans-strokes.ttf"), 0).unwrap();
    let em = font.em_box();
    let layout = Layout::from_code("NL03-LowerLeft").unwrap();
    let h = HarvestPlacer::from_font(&font, IdsTable::builtin(), Default::default(), Box::new(GeometricPlacer::from_font(&font, IdsTable::builtin(), Default::default()).unwrap())).unwrap();
    assert!(h.forms(layout, 0, '大').iter().any(|f| f.source == '犬'), "the fixture's 犬 is not harvested");
    let cmap = font.cmap();
    let outline = |c: char| font.outline(cmap[&(c as u32)]).unwrap();
    let (da, dot, chong) = (outline('大'), outline('丶'), outline('虫'));
    let place = |inner: &kurbo::BezPath, ch: char| {
        let parts = vec![Part { outline: &da, bbox: da.bounding_box(), ch: Some('大') }, Part { outline: inner, bbox: inner.bounding_box(), ch: Some(ch) }];
        h.place_forms(em, &[PlaceRequest { layout, parts, target: None }]).unwrap().remove(0)
    };
    // Around a stroke, 犬's form is the one to take.
    assert!(place(&dot, '丶')[0].from == Some('犬'));
    // Around a component, not.
    let p = place(&chong, '虫');
    assert_ne!(p[0].from, Some('犬'));
    // And the whole completion does not take it: drawn (without the self-check), 大 is not 犬's
    // form. This fixture has no other ⿺ character to learn from, and the default's fallback lays
    // 虫 on 大's strokes, so the default leaves 𡘗 out.
    let r = complete_report("SmileySans-strokes.ttf", "𡘗", &["--no-check"]);
    let g = &r["generated"][0];
    assert_eq!(g["char"], "𡘗");
    assert!(g["parts"][0].get("harvested_from").is_none_or(|s| s != "犬"), "{g}");
    let r = complete_report("SmileySans-strokes.ttf", "𡘗", &[]);
    assert!(skipped_why(&r, '𡘗').is_some_and(|w| w.contains("on each other")), "{}", r["skipped"]);
}

/// `eval` measures the held-out characters completion would leave out (dropped, they would make
/// the placer that draws the most unreadable glyphs look best), lists them, and marks them in the
/// proofs. The fixture's default draws three of its held-out ⿺ characters with parts on each
/// other (勉 ⿺免力, 题 ⿺是页, 魁 ⿺鬼斗: its few ⿺ sources give those outer parts no room).
#[test]
fn eval_measures_and_marks_what_completion_leaves_out() {
    let dir = tempfile::tempdir().unwrap();
    let input = fixture("SmileySans-compositions.ttf");
    let o = run(&["eval", input.to_str().unwrap(), "--placer", "auto", "--layouts", "NL03-LowerLeft", "--json", "--proof", dir.path().to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let left: Vec<char> = r["illegible"]["auto"].as_array().unwrap().iter().map(|c| c.as_str().unwrap().chars().next().unwrap()).collect();
    assert!(left.contains(&'勉') && left.contains(&'魁'), "{left:?}");
    let chars = r["chars"].as_array().unwrap();
    for c in &left {
        let row = chars.iter().find(|x| x["ch"] == c.to_string()).unwrap_or_else(|| panic!("{c} not in the report"));
        assert!(row["metrics"][0]["chamfer"].as_f64().is_some(), "{c} is measured: {row}");
    }
    let n = chars.len() as u64;
    assert_eq!(r["rows"].as_array().unwrap().iter().find(|x| x["layout"] == "all").unwrap()["placers"]["auto"]["n"], n);
    let html = std::fs::read_to_string(dir.path().join("index.html")).unwrap();
    assert!(html.contains("<b>left out</b> by completion (auto)"));
}

/// A character whose sequence is another encoded character's reads as that one: Smiley Sans's
/// fixture has 田 and 昌, and the table gives 𫭂 ⿴囗十 and 𭥗 ⿱日日 their sequences (the table
/// cannot say how they differ). Built, 𫭂 was drawn as 田 and 𭥗 as 昌; now both are skipped with
/// why, and 旺 ⿰日王 beside them is built.
#[test]
fn a_character_drawn_as_another_is_left_out() {
    let r = complete_report("SmileySans-subset.ttf", "𫭂𭥗旺", &[]);
    let built: Vec<&str> = r["generated"].as_array().unwrap().iter().map(|g| g["char"].as_str().unwrap()).collect();
    for (c, other) in [('𫭂', '田'), ('𭥗', '昌')] {
        let why = skipped_why(&r, c).unwrap_or_else(|| panic!("{c} built: {built:?}"));
        assert!(why.contains(&format!("would be drawn as {other}")), "{c}: {why}");
    }
    assert!(built.contains(&"旺"), "{built:?}");
}

//! The `harvest` placer: positional forms taken from the characters the font has.

mod common;

use fontcomplete::font::SourceFont;
use fontcomplete::ids::{IdsTable, Region};
use fontcomplete::layout::Layout;
use fontcomplete::place::{GeometricPlacer, HarvestPlacer, Part, PlaceRequest, Placer};
use fontcomplete::plan::{compositions_in, inked_chars};
use kurbo::{Affine, Rect, Shape};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

fn harvest(path: &std::path::Path, index: u32) -> (SourceFont, HarvestPlacer, Vec<fontcomplete::plan::Composition>) {
    let font = SourceFont::open(path, index).unwrap();
    let table = IdsTable::builtin();
    let have = inked_chars(&font);
    let comps = compositions_in(&have, table, Region::default());
    let em = font.em_box();
    let geo = GeometricPlacer::from_compositions(&font, &comps, em);
    let h = HarvestPlacer::from_compositions(&font, &comps, em, Box::new(geo));
    (font, h, comps)
}

#[test]
fn harvests_positional_forms_and_uses_them() {
    let (font, h, comps) = harvest(&common::fixture("LXGWWenKai-subset.ttf"), 0);
    assert!(h.num_sources() > 50, "{:?}", h.stats);
    // Hold one ⿰ character out: rebuild it from the others' forms.
    let c = comps.iter().find(|c| c.layout == Layout::LeftRight && !h.forms(Layout::LeftRight, 0, c.parts[0].0).is_empty()).unwrap();
    let left = c.parts[0].0;
    let forms = h.forms(Layout::LeftRight, 0, left);
    for f in &forms {
        assert!(f.iou >= fontcomplete::place::harvest::MIN_FORM_IOU);
        assert!(f.bbox.x1 < font.em_box().center().x + 0.2 * font.em_box().width(), "left forms sit on the left: {f:?}");
    }
    let outlines: Vec<_> = c.parts.iter().map(|p| font.outline(p.1).unwrap()).collect();
    let parts: Vec<Part<'_>> = outlines.iter().zip(&c.parts).map(|(o, p)| Part { outline: o, bbox: o.bounding_box(), ch: Some(p.0) }).collect();
    let req = PlaceRequest { layout: c.layout, parts, target: None };
    let placed = h.place_forms(font.em_box(), &[req]).unwrap();
    assert_eq!(placed.len(), 1);
    assert_eq!(placed[0].len(), 2);
    let form = placed[0][0].outline.as_ref().expect("the left part is a harvested form");
    assert!(forms.iter().any(|f| f.outline.elements() == form.elements()));
    // Parts without a character always fall back (own outline).
    let parts: Vec<Part<'_>> = outlines.iter().map(|o| Part { outline: o, bbox: o.bounding_box(), ch: None }).collect();
    let placed = h.place_forms(font.em_box(), &[PlaceRequest { layout: c.layout, parts, target: None }]).unwrap();
    assert!(placed[0].iter().all(|p| p.outline.is_none()));
}

/// `cargo test --test harvest_forms -- --ignored --nocapture`: harvest statistics on system fonts.
#[test]
#[ignore]
fn harvest_statistics_on_system_fonts() {
    for (p, i) in [
        ("/usr/share/fonts/opentype/noto/NotoSansCJK-Regular.ttc", 2),
        ("/usr/share/fonts/truetype/lxgw-wenkai/LXGWWenKai-Regular.ttf", 0),
        ("/usr/share/fonts/truetype/smiley-sans/SmileySans-Oblique.ttf", 0),
        ("/usr/share/fonts/truetype/wqy/wqy-zenhei.ttc", 0),
        ("/usr/share/fonts/truetype/arphic/ukai.ttc", 0),
    ] {
        let path = std::path::Path::new(p);
        if !path.exists() || std::env::var("HARVEST_FONT").is_ok_and(|f| !p.contains(&f)) {
            continue;
        }
        let t = std::time::Instant::now();
        let (_, h, comps) = harvest(path, i);
        println!("{p}: {} compositions, {} sources harvested in {:.2}s (harvest {:.2}s)", comps.len(), h.num_sources(), t.elapsed().as_secs_f64(), h.stats.seconds);
        println!("  min-IoU histogram of accepted sources: {:?}", h.stats.iou_histogram);
        for (k, v) in &h.stats.per_layout {
            let r = h.stats.rejected.get(k).copied().unwrap_or_default();
            println!("  {k:<16} {:>6} split {:>6} accepted {:>6} (rejected: ink {}, shape {})", v.0, v.1, v.2, r.0, r.1);
        }
    }
}

/// `HARVEST_FONT=path HARVEST_LAYOUT=NL03-LowerLeft cargo test --test harvest_forms dump -- --ignored --nocapture`:
/// writes the contour groups of a few compositions of one layout to /tmp/harvest-*.png.
#[test]
#[ignore]
fn dump_groups() {
    let path = std::env::var("HARVEST_FONT").unwrap_or("/usr/share/fonts/truetype/arphic/ukai.ttc".into());
    let code = std::env::var("HARVEST_LAYOUT").unwrap_or("NL03-LowerLeft".into());
    let layout = Layout::from_code(&code).unwrap();
    let font = SourceFont::open(&path, 0).unwrap();
    let t = std::time::Instant::now();
    let have = inked_chars(&font);
    println!("inked_chars {:.2}s", t.elapsed().as_secs_f64());
    let t = std::time::Instant::now();
    let comps = compositions_in(&have, IdsTable::builtin(), Region::default());
    println!("compositions {:.2}s", t.elapsed().as_secs_f64());
    let t = std::time::Instant::now();
    for c in &comps {
        let _ = font.outline(c.gid);
    }
    println!("outlines {:.2}s", t.elapsed().as_secs_f64());
    let em = font.em_box();
    for c in comps.iter().filter(|c| c.layout == layout).take(12) {
        let o = font.outline(c.gid).unwrap();
        let Some(g) = fontcomplete::place::harvest::split_contour_groups(&o, layout) else {
            println!("{}: no split", c.ch);
            continue;
        };
        let mut img = vec![0f32; 64 * 64 * 3];
        for (k, p) in g.iter().enumerate() {
            let r = fontcomplete::raster::rasterize_em(p, em, 64);
            for y in 0..64 {
                for x in 0..64 {
                    img[y * 192 + k * 64 + x] = r[y * 64 + x];
                }
            }
        }
        let r = fontcomplete::raster::rasterize_em(&o, em, 64);
        for y in 0..64 {
            for x in 0..64 {
                img[y * 192 + 128 + x] = r[y * 64 + x];
            }
        }
        let file = format!("/tmp/harvest-{}.png", c.ch);
        fontcomplete::raster::save_png(std::path::Path::new(&file), &img, 192, 64).unwrap();
        println!("{} {:?} → {file}", c.ch, c.parts.iter().map(|p| p.0).collect::<String>());
    }
}

/// `HARVEST_FONT=path [HARVEST_INDEX=2] HARVEST_LAYOUT=NL02 HARVEST_SLOT=0 HARVEST_CHAR=浦 cargo test --test harvest_forms list_forms -- --ignored --nocapture`
#[test]
#[ignore]
fn list_forms() {
    let path = std::env::var("HARVEST_FONT").unwrap();
    let layout = Layout::from_code(&std::env::var("HARVEST_LAYOUT").unwrap()).unwrap();
    let slot: usize = std::env::var("HARVEST_SLOT").unwrap().parse().unwrap();
    let c = std::env::var("HARVEST_CHAR").unwrap().chars().next().unwrap();
    let index: u32 = std::env::var("HARVEST_INDEX").map_or(0, |i| i.parse().unwrap());
    let (font, h, _) = harvest(std::path::Path::new(&path), index);
    for f in h.forms(layout, slot, c) {
        // Each form drawn at 128 px in the em, to look at.
        let file = format!("/tmp/form-{c}-{}.png", f.source);
        fontcomplete::raster::save_png(std::path::Path::new(&file), &fontcomplete::raster::rasterize_em(f.outline, font.em_box(), 128), 128, 128).unwrap();
        println!("{} iou {:.2} box {:?} → {file}", f.source, f.iou, f.bbox);
    }
}

/// Consensus and partner effects: a harvested form placed where its slot's best candidates put
/// the component (their mean box), each candidate's boundary corrected for its partner
/// (`PartEffects`), is closer to the designer's glyph than the same form where its one source
/// drew it, and closer than the consensus without the correction. Every ⿰ and ⿱ character of
/// the Smiley Sans compositions fixture whose parts both have forms from other characters is
/// rebuilt without its own glyph as a source (`PlaceRequest::target`), each way, and compared with
/// the real glyph (chamfer at 64 px, as `eval`). Measured: 404 characters; mean 0.751 px (default),
/// 0.829 (one source where it drew it), 0.798 (consensus without the partner effects); over 2 %
/// of the em 23, 43 and 34 (the fixture has few candidates per slot; on whole fonts
/// docs/results.md).
#[test]
fn consensus_places_forms_closer_to_the_designers_glyph() {
    let (font, h, comps) = harvest(&common::fixture("SmileySans-compositions.ttf"), 0);
    let em = font.em_box();
    let geo = || Box::new(GeometricPlacer::from_compositions(&font, &comps, em));
    let single = h.with_fallback(geo()).with_consensus(1).with_partner_effects(false);
    let plain = h.with_fallback(geo()).with_partner_effects(false);
    let placers = [&h, &single, &plain];
    let size = 64;
    let mut sums = [0.0f64; 3];
    let mut far = [0usize; 3];
    let mut n = 0;
    for c in comps.iter().filter(|c| matches!(c.layout, Layout::LeftRight | Layout::TopBottom)) {
        let outlines: Vec<_> = c.parts.iter().map(|p| font.outline(p.1).unwrap()).collect();
        let parts: Vec<Part<'_>> = outlines.iter().zip(&c.parts).map(|(o, p)| Part { outline: o, bbox: o.bounding_box(), ch: Some(p.0) }).collect();
        let req = PlaceRequest { layout: c.layout, parts, target: Some(c.ch) };
        let truth = fontcomplete::raster::rasterize_em(&font.outline(c.gid).unwrap(), em, size);
        let mut row = [0.0; 3];
        for (i, p) in placers.into_iter().enumerate() {
            let placed = p.place_forms(em, std::slice::from_ref(&req)).unwrap().remove(0);
            if placed.iter().any(|x| x.outline.is_none()) {
                row[i] = f64::NAN; // a part fell back: not a comparison of harvested forms
                continue;
            }
            let mut glyph = kurbo::BezPath::new();
            for x in &placed {
                let mut o = (**x.outline.as_ref().unwrap()).clone();
                o.apply_affine(x.transform);
                glyph.extend(o);
            }
            row[i] = fontcomplete::metrics::chamfer(&fontcomplete::raster::rasterize_em(&glyph, em, size), &truth, size);
        }
        if row.iter().any(|v| v.is_nan()) {
            continue;
        }
        n += 1;
        for i in 0..3 {
            sums[i] += row[i];
            far[i] += (row[i] > 0.02 * size as f64) as usize;
        }
    }
    assert!(n >= 300, "only {n} characters rebuilt from harvested forms");
    let [best, one, plain] = sums.map(|s| s / n as f64);
    eprintln!("{n} characters: mean chamfer {best:.3} px (default), {one:.3} (one source), {plain:.3} (no partner effects); over 2 % of the em {far:?}");
    assert!(best < 0.98 * one, "consensus {best:.3} px against one source {one:.3} px");
    assert!(best < 0.98 * plain, "partner effects {best:.3} px against none {plain:.3} px");
    assert!(far[0] < far[1] && far[0] < far[2], "far off: {far:?} (default, one source, no partner effects)");
}

/// An enclosure's harvested inner part is its whole component: no contour fewer than the
/// stand-alone component (a cut that gives the outer part a stroke group of the inner one, as
/// 超's 刀 in Noto Sans CJK SC, leaves a piece), and the component's proportions
/// (`harvest::INNER_ASPECT`). Checked on every inner form of the Smiley Sans compositions fixture.
#[test]
fn enclosure_inner_forms_are_whole_components() {
    let (font, h, comps) = harvest(&common::fixture("SmileySans-compositions.ttf"), 0);
    // Contours with ink, as the harvest counts them.
    let filled = |p: &kurbo::BezPath| fontcomplete::place::geometric::contours(p).iter().filter(|c| c.area().abs() > 0.0).count();
    let aspect = |r: kurbo::Rect| (r.width().max(1.0) / r.height().max(1.0)).ln();
    let mut seen = std::collections::HashSet::new();
    let mut checked = 0;
    for c in comps.iter().filter(|c| matches!(c.layout, Layout::Enclosed(_))) {
        let (inner, gid) = c.parts[1];
        if !seen.insert((c.layout, inner)) {
            continue;
        }
        let own = font.outline(gid).unwrap();
        for f in h.forms(c.layout, 1, inner) {
            checked += 1;
            assert!(filled(f.outline) >= filled(&own), "{inner} inner form from {}: {} contours against {}", f.source, filled(f.outline), filled(&own));
            let d = (aspect(f.bbox) - aspect(own.bounding_box())).abs();
            assert!(d <= fontcomplete::place::harvest::INNER_ASPECT + 1e-9, "{inner} inner form from {}: aspect {d:.2} off", f.source);
        }
    }
    assert!(checked >= 50, "only {checked} inner forms");
}

/// A fallback that counts the requests it is asked about.
struct Counting(GeometricPlacer, Arc<AtomicUsize>);

impl Placer for Counting {
    fn name(&self) -> &str {
        "counting"
    }
    fn place(&self, em: Rect, requests: &[PlaceRequest<'_>]) -> fontcomplete::error::Result<Vec<Vec<Affine>>> {
        self.1.fetch_add(requests.len(), Ordering::Relaxed);
        self.0.place(em, requests)
    }
}

/// The fallback (CAR for the default, most of a completion's time) is asked only about the
/// requests with a part that has no harvested form, and a request places the same whether it is
/// asked about alone or among others; the fallback's placement goes along (the self-check's
/// second opinion) exactly where it was asked.
#[test]
fn the_fallback_is_asked_only_where_a_part_needs_it() {
    let font = SourceFont::open(common::fixture("LXGWWenKai-subset.ttf"), 0).unwrap();
    let table = IdsTable::builtin();
    let comps = compositions_in(&inked_chars(&font), table, Region::default());
    let em = font.em_box();
    let asked = Arc::new(AtomicUsize::new(0));
    let h = HarvestPlacer::from_compositions(&font, &comps, em, Box::new(Counting(GeometricPlacer::from_compositions(&font, &comps, em), asked.clone())));
    // Rebuild the font's own compositions (none harvested from itself).
    let outlines: Vec<Vec<kurbo::BezPath>> = comps.iter().map(|c| c.parts.iter().map(|p| font.outline(p.1).unwrap()).collect()).collect();
    let reqs: Vec<PlaceRequest<'_>> = comps
        .iter()
        .zip(&outlines)
        .map(|(c, o)| PlaceRequest { layout: c.layout, parts: o.iter().zip(&c.parts).map(|(o, p)| Part { outline: o, bbox: o.bounding_box(), ch: Some(p.0) }).collect(), target: Some(c.ch) })
        .collect();
    let all = h.place_forms(em, &reqs).unwrap();
    let needing = all.iter().filter(|ps| ps.iter().any(|p| p.outline.is_none())).count();
    let n = asked.load(Ordering::Relaxed);
    assert!(needing > 0 && needing < reqs.len(), "{needing} of {} requests with a fallback part", reqs.len());
    assert!(n >= needing && n < reqs.len(), "fallback asked about {n} of {} requests ({needing} have a fallback part)", reqs.len());
    // The second opinion goes along on every request the fallback was asked about, and those
    // include every request with a fallback part.
    for ps in &all {
        assert!(ps.iter().all(|p| p.reference.is_some()) || ps.iter().all(|p| p.reference.is_none()));
        if ps.iter().any(|p| p.outline.is_none()) {
            assert!(ps[0].reference.is_some(), "a fallback part without the fallback's placement");
        }
    }
    assert_eq!(all.iter().filter(|ps| ps[0].reference.is_some()).count(), n);
    for (k, r) in reqs.iter().enumerate().step_by(11) {
        let alone = h.place_forms(em, std::slice::from_ref(r)).unwrap();
        let key = |ps: &[fontcomplete::place::Placed]| -> Vec<(Affine, Option<char>, Option<usize>)> { ps.iter().map(|p| (p.transform, p.from, p.outline.as_ref().map(|o| o.elements().len()))).collect() };
        assert_eq!(key(&alone[0]), key(&all[k]), "{} placed alone", comps[k].ch);
    }
}

#[test]
fn a_stack_of_three_borrows_the_outer_rows_forms_from_stacks_of_two() {
    // The fixture has two ⿲ characters and no ⿳ one: every row of a ⿳ request borrows.
    let (font, h, comps) = harvest(&common::fixture("SmileySans-compositions.ttf"), 0);
    assert!(comps.iter().all(|c| c.layout != Layout::TopMiddleBottom));
    let tops = |c: char| h.forms(Layout::TopBottom, 0, c);
    let bottoms = |c: char| h.forms(Layout::TopBottom, 1, c);
    // The components most often on top of a ⿱ and at its bottom (other than the top one).
    let count = |slot: usize| {
        let mut n: std::collections::BTreeMap<char, usize> = Default::default();
        for c in comps.iter().filter(|c| c.layout == Layout::TopBottom) {
            *n.entry(c.parts[slot].0).or_default() += 1;
        }
        n
    };
    let (nt, nb) = (count(0), count(1));
    let top = *nt.iter().filter(|(c, _)| !tops(**c).is_empty()).max_by_key(|(c, n)| (**n, std::cmp::Reverse(**c))).unwrap().0;
    let bottom = *nb.iter().filter(|(c, _)| **c != top && !bottoms(**c).is_empty()).max_by_key(|(c, n)| (**n, std::cmp::Reverse(**c))).unwrap().0;
    let middle = *nt.iter().filter(|(c, _)| **c != top && **c != bottom && !tops(**c).is_empty()).max_by_key(|(c, n)| (**n, std::cmp::Reverse(**c))).unwrap().0;
    for (slot, c, two) in [(0, top, tops(top)), (1, middle, tops(middle)), (2, bottom, bottoms(bottom))] {
        let lent = h.forms(Layout::TopMiddleBottom, slot, c);
        assert_eq!(lent.len(), two.len(), "{c} in row {slot}: every ⿱ form lent");
        assert!(lent.iter().zip(&two).all(|(a, b)| a.source == b.source && a.outline.elements() == b.outline.elements()));
    }
    let chars = [top, middle, bottom];
    let cmap = font.cmap();
    let outlines: Vec<kurbo::BezPath> = chars.iter().map(|c| font.outline(cmap[&(*c as u32)]).unwrap()).collect();
    let parts: Vec<Part<'_>> = outlines.iter().zip(chars).map(|(o, c)| Part { outline: o, bbox: o.bounding_box(), ch: Some(c) }).collect();
    let placed = h.place_forms(font.em_box(), &[PlaceRequest { layout: Layout::TopMiddleBottom, parts, target: None }]).unwrap();
    let p = &placed[0];
    for (slot, two) in [(0, tops(top)), (1, tops(middle)), (2, bottoms(bottom))] {
        let from = p[slot].from.unwrap_or_else(|| panic!("row {slot} of ⿳{top}{middle}{bottom} not harvested"));
        assert!(two.iter().any(|f| f.source == from), "row {slot} took its form from {from}, not a ⿱ source");
    }
    // The rows stack top to bottom: each row's ink is below the one above it, reaching into it
    // at most as far as the font's stacks interleave their parts (穴's legs beside the top of the
    // part under it: 3 % of the em in this fixture; 5 % allowed).
    let boxes: Vec<Rect> = p.iter().map(|q| q.transform.transform_rect_bbox(q.outline.as_ref().unwrap().bounding_box())).collect();
    let em = font.em_box();
    for k in 0..2 {
        assert!(boxes[k].center().y > boxes[k + 1].center().y, "{boxes:?}");
        assert!(boxes[k + 1].y1 < boxes[k].y0 + 0.05 * em.height(), "⿳{top}{middle}{bottom}: rows {k} and {} overlap: {boxes:?}, from {:?}", k + 1, p.iter().map(|q| q.from).collect::<Vec<_>>());
    }
    assert!(boxes.iter().all(|b| b.y0 >= em.y0 - 0.05 * em.height() && b.y1 <= em.y1 + 0.05 * em.height()), "{boxes:?}");
}

/// The component with the most harvested forms in `slot` of `layout` (ties: the lowest code point).
fn most_formed(h: &HarvestPlacer, comps: &[fontcomplete::plan::Composition], layout: Layout, slot: usize) -> char {
    let mut cs: Vec<char> = comps.iter().filter(|c| c.layout == layout).map(|c| c.parts[slot].0).collect();
    cs.sort();
    cs.dedup();
    cs.into_iter().max_by_key(|&c| (h.forms(layout, slot, c).len(), std::cmp::Reverse(c))).unwrap()
}

#[test]
fn a_part_the_fallback_places_keeps_its_components_centre_across_the_layout_axis() {
    let (font, h, comps) = harvest(&common::fixture("SmileySans-compositions.ttf"), 0);
    let em = font.em_box();
    let geo = GeometricPlacer::from_compositions(&font, &comps, em);
    let cmap = font.cmap();
    let outline = |c: char| font.outline(cmap[&(c as u32)]).unwrap();
    // 口 drawn off the middle of its glyph (moved right and up by 15 % of the em), as a part
    // without a character: no form can be harvested for it, the fallback places it, beside or
    // over a part with harvested forms. It stays where it is drawn across the layout axis.
    let shift = 0.15 * em.width();
    let odd = Affine::translate((shift, shift)) * outline('口');
    let own = odd.bounding_box().center();
    for (layout, odd_slot) in [(Layout::TopBottom, 0), (Layout::TopBottom, 1), (Layout::LeftRight, 0), (Layout::LeftRight, 1)] {
        let other_slot = 1 - odd_slot;
        // The partner: the component with the most forms in its slot.
        let pc = most_formed(&h, &comps, layout, other_slot);
        let other = outline(pc);
        let mut parts = vec![Part { outline: &other, bbox: other.bounding_box(), ch: Some(pc) }; 2];
        parts[odd_slot] = Part { outline: &odd, bbox: odd.bounding_box(), ch: None };
        let req = PlaceRequest { layout, parts, target: None };
        let placed = &h.place_forms(em, std::slice::from_ref(&req)).unwrap()[0];
        assert!(placed[odd_slot].outline.is_none() && placed[other_slot].outline.is_some(), "{layout:?}: the fallback places only 口");
        let at = placed[odd_slot].transform.transform_rect_bbox(odd.bounding_box()).center();
        let by_fallback = geo.place(em, std::slice::from_ref(&req)).unwrap()[0][odd_slot].transform_rect_bbox(odd.bounding_box()).center();
        let (kept, guessed) = if layout == Layout::TopBottom { (at.x - own.x, by_fallback.x - own.x) } else { (at.y - own.y, by_fallback.y - own.y) };
        assert!(kept.abs() < 1.0, "{layout:?} slot {odd_slot}: 口 moved {kept} across the axis");
        assert!(guessed.abs() > 0.02 * em.width(), "{layout:?} slot {odd_slot}: the fallback alone already keeps the centre ({guessed})");
    }
}

/// A fallback that squeezes the first part of a stack to a strip at its top (as the geometric
/// placer did with 名 of ⿱名井 in TW-Kai, where only 井 had statistics, measured under flat caps).
struct Squeezing(GeometricPlacer, f64);

impl Placer for Squeezing {
    fn name(&self) -> &str {
        "squeezing"
    }
    fn place(&self, em: Rect, requests: &[PlaceRequest<'_>]) -> fontcomplete::error::Result<Vec<Vec<Affine>>> {
        let mut out = self.0.place(em, requests)?;
        for (r, ts) in requests.iter().zip(&mut out) {
            let top = ts[0].transform_rect_bbox(r.parts[0].bbox).y1;
            ts[0] = Affine::translate((0.0, top)) * Affine::scale_non_uniform(1.0, self.1) * Affine::translate((0.0, -top)) * ts[0];
        }
        Ok(out)
    }
}

/// A part the fallback squeezed flat grows back to the row its harvested partner's sources leave
/// it (up to its stand-alone component's height): 口, as a part without a character (no form),
/// on top of the component with the most forms at the bottom of a stack.
#[test]
fn a_part_the_fallback_squeezed_grows_back_to_its_row() {
    let (font, h, comps) = harvest(&common::fixture("SmileySans-compositions.ttf"), 0);
    let em = font.em_box();
    let squeeze = 0.15;
    let h = h.with_fallback(Box::new(Squeezing(GeometricPlacer::from_compositions(&font, &comps, em), squeeze)));
    let cmap = font.cmap();
    let outline = |c: char| font.outline(cmap[&(c as u32)]).unwrap();
    let pc = most_formed(&h, &comps, Layout::TopBottom, 1);
    let (top, bottom) = (outline('口'), outline(pc));
    let parts = vec![Part { outline: &top, bbox: top.bounding_box(), ch: None }, Part { outline: &bottom, bbox: bottom.bounding_box(), ch: Some(pc) }];
    let req = PlaceRequest { layout: Layout::TopBottom, parts, target: None };
    let placed = &h.place_forms(em, std::slice::from_ref(&req)).unwrap()[0];
    assert!(placed[0].outline.is_none() && placed[1].outline.is_some(), "the fallback places only 口");
    let at = placed[0].transform.transform_rect_bbox(top.bounding_box());
    let under = placed[1].transform.transform_rect_bbox(placed[1].outline.as_ref().unwrap().bounding_box());
    let grown = at.height() / top.bounding_box().height();
    assert!(grown > 2.0 * squeeze && grown <= 1.0 + 1e-9, "口 at {grown:.2} of its height (squeezed to {squeeze}): {at:?} over {pc} {under:?}");
    assert!(at.y0 >= under.y1 - 0.02 * em.height(), "口 {at:?} reaches into {pc}'s row {under:?}");
}

/// A part of a stack that no source of the font has in its slot takes a row in proportion to its
/// own height: over the component with the most forms at the bottom of a stack, 口 as a part
/// without a character (so without learned effects) leaves it less room than 口 drawn at 60 %
/// of its height does.
#[test]
fn a_part_without_sources_takes_a_row_by_its_own_height() {
    let (font, h, comps) = harvest(&common::fixture("SmileySans-compositions.ttf"), 0);
    let em = font.em_box();
    let cmap = font.cmap();
    let outline = |c: char| font.outline(cmap[&(c as u32)]).unwrap();
    let pc = most_formed(&h, &comps, Layout::TopBottom, 1);
    let bottom = outline(pc);
    let top_of_bottom = |top: &kurbo::BezPath| -> f64 {
        let parts = vec![Part { outline: top, bbox: top.bounding_box(), ch: None }, Part { outline: &bottom, bbox: bottom.bounding_box(), ch: Some(pc) }];
        let placed = &h.place_forms(em, &[PlaceRequest { layout: Layout::TopBottom, parts, target: None }]).unwrap()[0];
        // Its form, or its own outline where the fit refused the form for the room left.
        let drawn = placed[1].outline.as_deref().unwrap_or(&bottom);
        placed[1].transform.transform_rect_bbox(drawn.bounding_box()).y1
    };
    let tall = outline('口');
    let c = tall.bounding_box().center();
    let flat = Affine::translate((0.0, c.y)) * Affine::scale_non_uniform(1.0, 0.6) * Affine::translate((0.0, -c.y)) * tall.clone();
    let (under_tall, under_flat) = (top_of_bottom(&tall), top_of_bottom(&flat));
    assert!(under_tall < under_flat - 0.02 * em.height(), "{pc} reaches {under_tall} under 口 and {under_flat} under a flatter 口");
}

//! Every part present: a harvested positional form is the whole component, so a composed glyph
//! never lacks a part of its decomposition nor carries a piece of a foreign one.

mod common;

use fontcomplete::font::SourceFont;
use fontcomplete::ids::{IdsTable, Region};
use fontcomplete::layout::Layout;
use fontcomplete::place::harvest::split_contour_groups;
use fontcomplete::plan::{compositions_in, inked_chars};
use kurbo::{BezPath, PathEl, Shape};

fn ncontours(p: &BezPath) -> usize {
    p.elements().iter().filter(|e| matches!(e, PathEl::MoveTo(_))).count()
}

/// `HARVEST_FONT=path [HARVEST_INDEX=n] [HARVEST_CHARS=铡瘻] [HARVEST_ENCLOSED=1] cargo test --release --test harvest_whole groups -- --ignored --nocapture`:
/// per group of the named characters (all when unset: percentiles only), contours, aspect and ink
/// against the stand-alone component; PNGs of the groups in /tmp/whole-*.png. HARVEST_ENCLOSED=1:
/// the outer parts of enclosures only.
#[test]
#[ignore]
fn groups() {
    let path = std::env::var("HARVEST_FONT").unwrap();
    let index: u32 = std::env::var("HARVEST_INDEX").map(|s| s.parse().unwrap()).unwrap_or(0);
    let chars: Vec<char> = std::env::var("HARVEST_CHARS").unwrap_or_default().chars().collect();
    // HARVEST_ENCLOSED=1: enclosures only, outer parts only.
    let enclosed_only = std::env::var("HARVEST_ENCLOSED").is_ok();
    let font = SourceFont::open(&path, index).unwrap();
    let em = font.em_box();
    let have = inked_chars(&font);
    let comps = compositions_in(&have, IdsTable::builtin(), Region::default());
    let mut stats: Vec<(f64, f64, f64)> = Vec::new();
    for c in comps.iter().filter(|c| c.layout != Layout::Single && (chars.is_empty() || chars.contains(&c.ch))) {
        let o = font.outline(c.gid).unwrap();
        let Some(g) = split_contour_groups(&o, c.layout) else {
            if !chars.is_empty() {
                println!("{} {:?}: no split", c.ch, c.layout);
            }
            continue;
        };
        for (k, (p, (pc, pg))) in g.iter().zip(&c.parts).enumerate() {
            if enclosed_only && !(matches!(c.layout, Layout::Enclosed(_)) && k == 0) {
                continue;
            }
            let s = font.outline(*pg).unwrap();
            let (gb, sb) = (p.bounding_box(), s.bounding_box());
            let cr = (ncontours(p) as f64 + 1.0) / (ncontours(&s) as f64 + 1.0);
            let asp = (gb.width() / gb.height()).ln() - (sb.width() / sb.height()).ln();
            // ink against the stand-alone ink at the form's size (geometric mean of the axis scales)
            let lin = ((gb.width() / sb.width()) * (gb.height() / sb.height())).sqrt();
            let ink = p.area().abs() / (s.area().abs() * lin * lin);
            stats.push((cr, asp, ink));
            if !chars.is_empty() {
                println!("{} {:?} slot {k} {pc}: contours {} vs {} (ratio {cr:.2}), Δln aspect {asp:+.2}, ink/size² {ink:.2}, box {gb:?}", c.ch, c.layout, ncontours(p), ncontours(&s));
            }
        }
        if !chars.is_empty() {
            let n = g.len() + 1;
            let mut img = vec![0f32; 96 * 96 * n];
            for (k, p) in g.iter().chain(std::iter::once(&o)).enumerate() {
                let r = fontcomplete::raster::rasterize_em(p, em, 96);
                for y in 0..96 {
                    for x in 0..96 {
                        img[y * 96 * n + k * 96 + x] = r[y * 96 + x];
                    }
                }
            }
            fontcomplete::raster::save_png(std::path::Path::new(&format!("/tmp/whole-{}.png", c.ch)), &img, 96 * n, 96).unwrap();
        }
    }
    if chars.is_empty() {
        for (name, f) in [("contour ratio", 0), ("Δln aspect", 1), ("ink/size²", 2)] {
            let mut v: Vec<f64> = stats.iter().map(|s| [s.0, s.1, s.2][f]).collect();
            v.sort_by(|a, b| a.total_cmp(b));
            let q = |p: f64| v[((v.len() - 1) as f64 * p) as usize];
            println!("{name}: n {} p1 {:.2} p5 {:.2} p25 {:.2} p50 {:.2} p75 {:.2} p95 {:.2} p99 {:.2}", v.len(), q(0.01), q(0.05), q(0.25), q(0.5), q(0.75), q(0.95), q(0.99));
        }
    }
}

fn harvest(path: &std::path::Path, comps: &[fontcomplete::plan::Composition], font: &SourceFont) -> fontcomplete::place::HarvestPlacer {
    let em = font.em_box();
    let geo = fontcomplete::place::GeometricPlacer::from_compositions(font, comps, em);
    let _ = path;
    fontcomplete::place::HarvestPlacer::from_compositions(font, comps, em, Box::new(geo))
}

fn inked(p: &BezPath) -> usize {
    fontcomplete::place::geometric::contours(p).iter().filter(|c| c.area().abs() > 0.0).count()
}

const FIXTURES: [&str; 3] = ["LXGWWenKai-subset.ttf", "NotoSansSC-subset.otf", "SmileySans-subset.ttf"];

/// Every harvested form has the stroke groups of its whole component: none is a piece of it (刂 of
/// 则 cut out of 铡) or carries a piece of its neighbour (钅 with 贝).
#[test]
fn harvested_forms_are_whole_components() {
    let mut bad = Vec::new();
    let mut n = 0;
    for name in FIXTURES {
        let path = common::fixture(name);
        let font = SourceFont::open(&path, 0).unwrap();
        let comps = compositions_in(&inked_chars(&font), IdsTable::builtin(), Region::default());
        let h = harvest(&path, &comps, &font);
        for c in comps.iter().filter(|c| c.layout != Layout::Single) {
            for (slot, (pc, pg)) in c.parts.iter().enumerate() {
                let sn = inked(&font.outline(*pg).unwrap());
                for f in h.forms(c.layout, slot, *pc).into_iter().filter(|f| f.source == c.ch) {
                    n += 1;
                    let g = inked(f.outline);
                    if !fontcomplete::place::harvest::contours_agree(g, sn) {
                        bad.push(format!("{name}: {pc} from {} ({:?} slot {slot}): {g} contours, stand-alone {sn}", c.ch, c.layout));
                    }
                }
            }
        }
    }
    assert!(n > 500, "{n} forms");
    assert!(bad.is_empty(), "{} of {n} forms are not whole:\n{}", bad.len(), bad.join("\n"));
}

/// Hold each character out, harvest the others and rebuild it: every harvested part of the rebuilt
/// glyph is its whole component, placed without a fit beyond the limits.
#[test]
fn held_out_characters_keep_every_part() {
    use fontcomplete::place::{Part, PlaceRequest, Placer};
    let mut bad = Vec::new();
    let mut n = 0;
    for name in FIXTURES {
        let path = common::fixture(name);
        let font = SourceFont::open(&path, 0).unwrap();
        let em = font.em_box();
        let comps = compositions_in(&inked_chars(&font), IdsTable::builtin(), Region::default());
        // Characters with a component some source character of the fixtures splits wrongly (氨: the
        // top stroke of 气 goes with 安; 闵, 闷: the dots of 文 and 心 go with 门; Smiley Sans 灿:
        // 火 is cut in pieces), the failure class of WenQuanYi Zen Hei's 铡 and 瘻.
        let watched = ['气', '火', '心', '文'];
        for (i, c) in comps.iter().enumerate().filter(|(_, c)| c.layout != Layout::Single && c.parts.iter().any(|p| watched.contains(&p.0))) {
            let rest: Vec<_> = comps.iter().enumerate().filter(|&(j, _)| j != i).map(|(_, x)| x.clone()).collect();
            let h = harvest(&path, &rest, &font);
            let outlines: Vec<BezPath> = c.parts.iter().map(|p| font.outline(p.1).unwrap()).collect();
            let parts: Vec<Part<'_>> = outlines.iter().zip(&c.parts).map(|(o, p)| Part { outline: o, bbox: o.bounding_box(), ch: Some(p.0) }).collect();
            let placed = h.place_forms(em, &[PlaceRequest { layout: c.layout, parts, target: None }]).unwrap();
            for (slot, p) in placed[0].iter().enumerate() {
                let Some(o) = &p.outline else { continue };
                n += 1;
                let (g, sn) = (inked(o), inked(&outlines[slot]));
                if !fontcomplete::place::harvest::contours_agree(g, sn) {
                    bad.push(format!("{name}: {} {:?}: {} from {:?} has {g} contours, stand-alone {sn}", c.ch, c.layout, c.parts[slot].0, p.from));
                }
                // placed where a whole component fits: the form's box keeps a plausible share of the em
                let b = p.transform.transform_rect_bbox(o.bounding_box());
                if b.width() < 0.08 * em.width() && b.height() < 0.08 * em.height() {
                    bad.push(format!("{name}: {} slot {slot}: form shrunk to {b:?}", c.ch));
                }
            }
        }
    }
    assert!(n > 40, "{n} harvested parts");
    assert!(bad.is_empty(), "{} of {n} harvested parts are not whole:\n{}", bad.len(), bad.join("\n"));
}

/// 辶 keeps its dot: in ⿺ sources where the dot does not reach the left side (LXGW WenKai and
/// Smiley Sans draw it so in 边 辽 达 近 …), the cut gives it to the inner part; such a source is
/// not harvested, so no 辶 form lacks it (Noto Sans SC, which draws the dot at the left edge, still
/// gives 辶 forms).
#[test]
fn walk_radical_keeps_its_dot() {
    let walk = '辶';
    let mut n = 0;
    for name in FIXTURES {
        let path = common::fixture(name);
        let font = SourceFont::open(&path, 0).unwrap();
        let comps = compositions_in(&inked_chars(&font), IdsTable::builtin(), Region::default());
        let h = harvest(&path, &comps, &font);
        let gid = font.cmap()[&(walk as u32)];
        let sn = inked(&font.outline(gid).unwrap());
        let layout = Layout::from_code("NL03-LowerLeft").unwrap();
        for f in h.forms(layout, 0, walk) {
            n += 1;
            assert_eq!(inked(f.outline), sn, "{name}: 辶 from {} lacks a stroke", f.source);
        }
    }
    assert!(n > 5, "{n} 辶 forms");
}

/// 气's middle stroke reaches neither surrounded side of ⿹, so the cuts of 氧 氨 氮 氖 gave it to
/// the inner part, one contour of three: within the contour tolerance, the 气 form lacked it and
/// new characters built with that form did too (Smiley Sans 氜 ⿹气日 read as 乙 under 日). The
/// stroke goes back to the outer part (the component's own cut says which stroke, its box where):
/// their 气 forms are the whole 气, contour for contour. (氟's designer joined that stroke to 弗:
/// its inner group has 弗's contours exactly, and it stays as drawn.)
#[test]
fn upper_right_enclosure_keeps_its_inner_stroke() {
    let path = common::fixture("SmileySans-compositions.ttf");
    let font = SourceFont::open(&path, 0).unwrap();
    let comps = compositions_in(&inked_chars(&font), IdsTable::builtin(), Region::default());
    let h = harvest(&path, &comps, &font);
    let qi = comps.iter().find_map(|c| c.parts.iter().find(|p| p.0 == '气')).map(|p| p.1).unwrap();
    let want = inked(&font.outline(qi).unwrap());
    let layout = Layout::Enclosed(fontcomplete::layout::Enclosure::UpperRight);
    let forms = h.forms(layout, 0, '气');
    for ch in "氧氨氮氖".chars() {
        let f = forms.iter().find(|f| f.source == ch).unwrap_or_else(|| panic!("no 气 form from {ch}"));
        assert_eq!(inked(f.outline), want, "气 from {ch}: a stroke short");
        let inner = h.forms(layout, 1, comps.iter().find(|c| c.ch == ch).unwrap().parts[1].0);
        let g = inner.iter().find(|f| f.source == ch).unwrap();
        assert!(g.bbox.y1 < f.bbox.y1 - 0.3 * (f.bbox.y1 - f.bbox.y0), "{ch}: the inner part reaches up to 气's strokes");
    }
}

/// Reverses the counters (contours inside another contour of the other direction) of every simple
/// glyph of a TrueType font but those of `keep`'s characters: the fonts' own defect, WenQuanYi Zen
/// Hei's 憴, whose 黽 is drawn so and renders as a blot. Prints how many glyphs it changed.
const BREAK_COUNTERS: &str = r#"import sys
from fontTools.ttLib import TTFont
src, dst, keep = sys.argv[1], sys.argv[2], sys.argv[3]
f = TTFont(src); glyf = f['glyf']; cmap = f.getBestCmap()
keep_names = {cmap[ord(c)] for c in keep}
def area(pts):
    return sum(pts[i][0] * pts[(i + 1) % len(pts)][1] - pts[(i + 1) % len(pts)][0] * pts[i][1] for i in range(len(pts))) / 2
broken = 0
for name in f.getGlyphOrder():
    g = glyf[name]
    if name in keep_names or g.isComposite() or g.numberOfContours < 2:
        continue
    coords, ends, flags = list(g.coordinates), list(g.endPtsOfContours), list(g.flags)
    starts = [0] + [e + 1 for e in ends[:-1]]
    cs = [(s, e) for s, e in zip(starts, ends)]
    boxes = [(min(p[0] for p in coords[s:e + 1]), min(p[1] for p in coords[s:e + 1]), max(p[0] for p in coords[s:e + 1]), max(p[1] for p in coords[s:e + 1])) for s, e in cs]
    areas = [area(coords[s:e + 1]) for s, e in cs]
    changed = False
    for i, (s, e) in enumerate(cs):
        inside = any(j != i and boxes[j][0] <= boxes[i][0] and boxes[j][1] <= boxes[i][1] and boxes[j][2] >= boxes[i][2] and boxes[j][3] >= boxes[i][3] and areas[j] * areas[i] < 0 for j in range(len(cs)))
        if inside:
            coords[s:e + 1] = coords[s:e + 1][::-1]
            flags[s:e + 1] = flags[s:e + 1][::-1]
            changed = True
    if changed:
        from fontTools.ttLib.tables._g_l_y_f import GlyphCoordinates
        g.coordinates = GlyphCoordinates(coords); g.flags = bytearray(flags)
        broken += 1
f.save(dst)
print(broken)
"#;

/// A source glyph that draws a part's counters the outline's way (they add no ink: the font
/// renders the part as a blot) gives that part no form. The Smiley Sans fixture with every glyph's
/// counters reversed but 革's and 月's: 䩗 ⿰革月 took 革 from 鞋 and 月 from 朋, both blots, every
/// other check passing; it is now drawn from the stand-alone components, whose counters read.
#[test]
fn a_form_whose_counters_are_drawn_as_ink_is_not_used() {
    let dir = tempfile::tempdir().unwrap();
    let broken = dir.path().join("broken.ttf");
    let n: usize = String::from_utf8(common::python(BREAK_COUNTERS, &[common::fixture("SmileySans-compositions.ttf").as_os_str(), broken.as_os_str(), std::ffi::OsStr::new("革月")])).unwrap().trim().parse().unwrap();
    assert!(n > 500, "{n} glyphs broken");
    let (out, report) = (dir.path().join("out.ttf"), dir.path().join("r.json"));
    let o = common::run(&[broken.to_str().unwrap(), "-o", out.to_str().unwrap(), "--chars", "䩗", "--report", report.to_str().unwrap(), "--log", "error"]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    let g = &r["generated"][0];
    assert_eq!(g["char"], "䩗");
    for p in g["parts"].as_array().unwrap() {
        assert!(p.get("harvested_from").is_none(), "{} drawn from a source whose counters are ink: {g}", p["text"]);
    }
    // In the untouched fixture the same character is built from harvested forms.
    let g = &common::complete_chars("SmileySans-compositions.ttf", "䩗")[0];
    assert!(g["parts"][1].get("harvested_from").is_some(), "{g}");
}

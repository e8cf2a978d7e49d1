//! End-to-end completion on the real-font fixtures: plan → place → compose → write, then the
//! output is validated (ots-sanitize, fontTools) and compared with the input glyph by glyph.

mod common;

use std::collections::BTreeMap;

use common::*;
use fontcomplete::{
    compose,
    font::SourceFont,
    ids::IdsTable,
    pipeline::{self, Options},
    plan,
    write::WriteOptions,
};
use read_fonts::{FontRef, TableProvider, types::Tag};
use skrifa::GlyphId;

struct Completed {
    src: SourceFont,
    plan: plan::Plan,
    glyphs: Vec<compose::ComposedGlyph>,
    bytes: Vec<u8>,
}

/// Completion with the geometric placer; `stroke` = the stroke compensation (0: pure affine copies).
fn complete(name: &str, flatten: bool, stroke: f64) -> Completed {
    let src = SourceFont::open(fixture(name), 0).unwrap();
    let opts = Options {
        placer: "geometric".into(),
        compose: compose::ComposeOptions { stroke_compensation: stroke },
        write: Some(WriteOptions { flatten, ..Default::default() }),
        ..Options::default()
    };
    let done = pipeline::complete(&src, &opts).unwrap();
    let (bytes, _) = done.font.unwrap();
    Completed { src, plan: done.plan, glyphs: done.glyphs, bytes }
}

fn glyf_slices<'a>(f: &FontRef<'a>) -> Vec<&'a [u8]> {
    let glyf = f.table_data(Tag::new(b"glyf")).unwrap().as_bytes();
    let loca = f.loca(None).unwrap();
    let n = f.maxp().unwrap().num_glyphs() as usize;
    (0..n).map(|i| &glyf[loca.get_raw(i).unwrap() as usize..loca.get_raw(i + 1).unwrap() as usize]).collect()
}

#[test]
fn truetype_completion_is_valid_and_keeps_the_original() {
    for name in ["LXGWWenKai-subset.ttf", "SmileySans-subset.ttf"] {
        let c = complete(name, false, compose::DEFAULT_STROKE_COMPENSATION);
        assert!(c.plan.new_chars() > 1000, "{name}: only {} new characters planned", c.plan.new_chars());
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out.ttf");
        std::fs::write(&out, &c.bytes).unwrap();
        ots_ok(&out).unwrap();
        let cmap_len = fonttools_load(&out).unwrap();

        let before = c.src.font_ref();
        let after = FontRef::new(&c.bytes).unwrap();
        // Every planned character is mapped, to the glyph the writer gave it.
        let cmap: BTreeMap<u32, GlyphId> = after.charmap_mappings();
        assert_eq!(cmap_len, cmap.len());
        for g in &c.glyphs {
            if let Some(ch) = c.plan.items[g.item].target {
                assert_eq!(cmap.get(&(ch as u32)), g.gid.as_ref(), "{name}: {ch} not mapped to its new glyph");
            }
        }
        // Original mappings unchanged.
        for (cp, gid) in c.src.cmap() {
            assert_eq!(cmap.get(&cp), Some(&gid), "{name}: U+{cp:04X} changed");
        }
        // Original glyph data byte-identical (the last glyph may gain up to 3 bytes of padding).
        let (a, b) = (glyf_slices(&before), glyf_slices(&after));
        assert_eq!(b.len(), a.len() + c.plan.new_chars());
        for (i, (x, y)) in a.iter().zip(&b).enumerate() {
            assert!(y.starts_with(x) && y.len() - x.len() < 4, "{name}: glyph {i} changed");
        }
        // Tables we do not touch are copied byte for byte.
        for tag in [b"GSUB", b"GPOS", b"GDEF", b"name", b"gasp"] {
            assert_eq!(before.table_data(Tag::new(tag)).map(|d| d.as_bytes()), after.table_data(Tag::new(tag)).map(|d| d.as_bytes()), "{name}: table {}", String::from_utf8_lossy(tag));
        }
        // Original metrics kept.
        let (hb, ha) = (before.hmtx().unwrap(), after.hmtx().unwrap());
        for gid in 0..c.src.num_glyphs as u32 {
            assert_eq!(hb.advance(GlyphId::new(gid)), ha.advance(GlyphId::new(gid)));
            assert_eq!(hb.side_bearing(GlyphId::new(gid)), ha.side_bearing(GlyphId::new(gid)));
        }
    }
}

trait Mappings {
    fn charmap_mappings(&self) -> BTreeMap<u32, GlyphId>;
}
impl Mappings for FontRef<'_> {
    fn charmap_mappings(&self) -> BTreeMap<u32, GlyphId> {
        use skrifa::MetadataProvider;
        self.charmap().mappings().collect()
    }
}

#[test]
fn new_outlines_are_the_transformed_components() {
    for flatten in [false, true] {
        let c = complete("LXGWWenKai-subset.ttf", flatten, 0.0);
        let out = SourceFont::from_bytes("out.ttf".into(), c.bytes.clone(), 0).unwrap();
        let mut composites = 0;
        for g in c.glyphs.iter().filter(|g| g.gid.is_some()).step_by(7) {
            // Expected: each part's outline (as the output font draws it) under its affine.
            let mut expected = kurbo::BezPath::new();
            for (gid, t) in &g.components {
                expected.extend(compose::transform_path(&out.outline(*gid).unwrap(), *t));
            }
            let drawn = out.outline(g.gid()).unwrap();
            // Point by point; where the simple-glyph writer left out a line that rounding made
            // zero-length, the structures differ and every point must be near one of the other.
            let d = path_distance(&drawn, &expected).unwrap_or_else(|| point_hausdorff(&drawn, &expected));
            // Integer rounding of points and offsets, F2Dot14 scales; a part that is itself a
            // composite is written as its components (one level: the offsets composed), which
            // rounds differently from the part's glyph once per level of depth.
            let depth = c.plan.items[g.item].depth as f64;
            assert!(d <= 0.5 + 1.5 * depth, "glyph {} (flatten {flatten}, depth {}, {:?}): points differ by {d}", g.gid().to_u32(), c.plan.items[g.item].depth, g.components);
            if !flatten && g.components.iter().all(|(_, t)| t.as_coeffs()[..4].iter().all(|v| v.abs() < 2.0)) {
                composites += 1;
            }
        }
        if !flatten {
            assert!(composites > 100);
        }
        // Flattened output contains no composite glyphs.
        if flatten {
            let f = FontRef::new(&c.bytes).unwrap();
            let glyf = f.glyf().unwrap();
            let loca = f.loca(None).unwrap();
            for g in c.glyphs.iter().filter(|g| g.gid.is_some()) {
                let glyph = loca.get_glyf(g.gid(), &glyf).unwrap().unwrap();
                assert!(matches!(glyph, read_fonts::tables::glyf::Glyph::Simple(_)));
            }
        }
    }
}

/// Stroke compensation: composed glyphs come out at the font's own stroke weight (measured as
/// `2 · area / perimeter` over the font's ideographs), pure affine copies lighter; the emboldened
/// glyphs are written as simple glyphs and stay valid.
#[test]
fn stroke_compensation_keeps_the_fonts_weight() {
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let font = SourceFont::open(fixture("LXGWWenKai-subset.ttf"), 0).unwrap();
    let own = median(font.cmap().iter().filter(|(cp, _)| (0x4E00..0xA000).contains(*cp)).filter_map(|(_, g)| font.outline(*g).ok()).map(|o| compose::stroke_width(&o)).collect());
    let weight = |c: &Completed| median(c.glyphs.iter().filter(|g| g.gid.is_some()).map(|g| compose::stroke_width(&g.outline.to_path())).collect());
    let (plain, comp) = (complete("LXGWWenKai-subset.ttf", false, 0.0), complete("LXGWWenKai-subset.ttf", false, compose::DEFAULT_STROKE_COMPENSATION));
    let (wp, wc) = (weight(&plain), weight(&comp));
    eprintln!("stroke width: font {own:.1}, affine copies {wp:.1}, compensated {wc:.1}");
    assert!(wp < 0.85 * own, "affine copies are expected lighter than the font: {wp} vs {own}");
    assert!((wc - own).abs() < (wp - own).abs() / 2.0, "compensation did not restore the weight: {wc} (copies {wp}, font {own})");
    assert!(comp.glyphs.iter().filter(|g| g.gid.is_some()).filter(|g| !g.composable()).count() > comp.glyphs.len() / 2);
}

/// Counts the new glyphs (from glyph id argv[2] on) with points outside their box and the new
/// composites with a new composite among their components.
const NEW_GLYPH_LINT: &str = r#"
import sys
from fontTools.ttLib import TTFont
f = TTFont(sys.argv[1]); glyf = f["glyf"]; first = int(sys.argv[2])
order = f.getGlyphOrder(); gid = {n: i for i, n in enumerate(order)}
out = nested = 0
for name in order[first:]:
    g = glyf[name]
    if g.numberOfContours == 0:
        continue
    coords, _, _ = g.getCoordinates(glyf)
    if any(x < g.xMin or x > g.xMax or y < g.yMin or y > g.yMax for x, y in coords):
        out += 1
    if g.isComposite() and any(gid[c.glyphName] >= first and glyf[c.glyphName].isComposite() for c in g.components):
        nested += 1
print(f"out of bounds {out}, nested {nested}")
"#;

/// `--compact` (shared forms, no stroke compensation) writes the same glyphs as composites: each
/// harvested form the new glyphs use once, unencoded, and the new glyphs as composites of forms
/// and parts, drawn as the flattened output of the same placements draws them; a smaller file.
/// Leaving out characters afterwards (as the pipeline does to make room for the forms) keeps
/// every remaining glyph drawn the same.
#[test]
fn compact_output_shares_forms_and_draws_the_same() {
    let src = SourceFont::open(fixture("SmileySans-subset.ttf"), 0).unwrap();
    let opts = |share_forms: bool| Options {
        compose: compose::ComposeOptions { stroke_compensation: 0.0 },
        write: Some(WriteOptions { share_forms, ..Default::default() }),
        ..Options::default()
    };
    let plain = pipeline::complete(&src, &opts(false)).unwrap();
    let mut compact = pipeline::complete(&src, &opts(true)).unwrap();
    let (pb, _) = plain.font.unwrap();
    let (cb, summary) = compact.font.take().unwrap();
    let n_new = compact.plan.new_chars();
    assert_eq!(n_new, plain.plan.new_chars());
    assert!(summary.shared_forms > 20, "only {} shared forms", summary.shared_forms);
    // Every new glyph is a composite (a transform too large for a composite's F2Dot14 scale
    // leaves a few simple), against only those without a harvested form before.
    let plain_composites = plain.glyphs.iter().filter(|g| g.gid.is_some() && g.composable()).count();
    eprintln!("{n_new} new glyphs: {} composites ({} shared forms), {plain_composites} without sharing", summary.composites, summary.shared_forms);
    assert!(summary.composites * 100 >= n_new * 98 && summary.composites > plain_composites + n_new / 5, "{} composites", summary.composites);
    assert!(cb.len() * 10 < pb.len() * 7, "compact {} bytes, plain {}", cb.len(), pb.len());
    let dir = tempfile::tempdir().unwrap();
    let check = |bytes: &[u8], plan: &plan::Plan, glyphs: &[compose::ComposedGlyph], forms: usize, what: &str| {
        let path = dir.path().join(format!("{what}.ttf"));
        std::fs::write(&path, bytes).unwrap();
        ots_ok(&path).unwrap();
        // The forms are unencoded: the cmap has the source's and the new characters only.
        assert_eq!(fonttools_load(&path).unwrap(), src.cmap().len() + plan.new_chars(), "{what}");
        let out = SourceFont::from_bytes(path.clone(), bytes.to_vec(), 0).unwrap();
        assert_eq!(out.num_glyphs as usize, src.num_glyphs as usize + plan.new_chars() + forms, "{what}");
        // As fontTools reads them: every new glyph's points inside its box (fontbakery's
        // points_out_of_bounds), and no new composite built on a new composite (nested_components).
        let found = python(NEW_GLYPH_LINT, &[path.to_str().unwrap(), &src.num_glyphs.to_string()]);
        assert_eq!(String::from_utf8_lossy(&found).trim(), "out of bounds 0, nested 0", "{what}");
        let flat = SourceFont::from_bytes("plain.ttf".into(), pb.clone(), 0).unwrap();
        let (cmap, flat_cmap) = (out.cmap(), flat.cmap());
        for g in glyphs.iter().filter(|g| g.gid.is_some()) {
            let ch = plan.items[g.item].target.unwrap() as u32;
            assert_eq!(cmap.get(&ch), g.gid.as_ref(), "{what}: U+{ch:04X} not mapped to its glyph");
            let (a, b) = (out.outline(g.gid()).unwrap(), flat.outline(flat_cmap[&ch]).unwrap());
            let d = path_distance(&a, &b).unwrap_or_else(|| point_hausdorff(&a, &b));
            // Both round to integers, differently: the composite its form's points, its offsets
            // and (as skrifa draws it) its transformed points; the flattened glyph its final
            // points, and a composite of it those of each part it is built on (one per depth).
            // Each rounding moves a point up to half a unit on both axes (harvested forms are
            // scaled on both since the consensus), hence the √2.
            let depth = plan.items[g.item].depth as f64;
            assert!(d <= (0.5 + 1.5 * depth) * std::f64::consts::SQRT_2, "{what}: U+{ch:04X} (depth {depth}) drawn {d} units off the flattened glyph");
        }
    };
    check(&cb, &compact.plan, &compact.glyphs, summary.shared_forms, "compact");
    // Leave out the last 40 characters: glyphs built on them draw their parts inline.
    compose::leave_out_last(&mut compact.plan, &mut compact.glyphs, src.num_glyphs, 40);
    assert_eq!(compact.plan.new_chars(), n_new - 40);
    let (tb, ts) = fontcomplete::write::build_font(&src, &compact.plan, &compact.glyphs, &WriteOptions { share_forms: true, ..Default::default() }).unwrap();
    check(&tb, &compact.plan, &compact.glyphs, ts.shared_forms, "trimmed");
}

#[test]
fn the_cli_is_deterministic_and_atomic() {
    let dir = tempfile::tempdir().unwrap();
    let input = fixture("SmileySans-subset.ttf");
    let before = std::fs::read(&input).unwrap();
    let a = dir.path().join("a.ttf");
    let b = dir.path().join("b.ttf");
    for (out, threads) in [(&a, "2"), (&b, "1")] {
        let o = run(&[input.to_str().unwrap(), "-o", out.to_str().unwrap(), "--log", "error", "--threads", threads]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap(), "runs on 1 and 2 threads differ");
    // SOURCE_DATE_EPOCH sets head.modified, and only that.
    let c = dir.path().join("c.ttf");
    let o = bin().args([input.to_str().unwrap(), "-o", c.to_str().unwrap(), "--log", "error"]).env("SOURCE_DATE_EPOCH", "1700000000").output().unwrap();
    assert!(o.status.success());
    let c_bytes = std::fs::read(&c).unwrap();
    let head = FontRef::new(&c_bytes).unwrap().head().unwrap();
    assert_eq!(head.modified().as_secs(), 1_700_000_000 + 2_082_844_800);
    std::fs::remove_file(&c).unwrap();
    assert_eq!(std::fs::read(&input).unwrap(), before, "input modified");
    // No temporary files are left behind.
    let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names.len(), 2, "{names:?}");
    // Refuses to overwrite its input.
    let o = run(&[input.to_str().unwrap(), "-o", input.to_str().unwrap()]);
    assert!(!o.status.success());
    assert_eq!(std::fs::read(&input).unwrap(), before);
}

#[test]
fn requested_characters_and_exit_codes() {
    let dir = tempfile::tempdir().unwrap();
    let input = fixture("LXGWWenKai-subset.ttf");
    let out = dir.path().join("o.ttf");
    // 妖 = 女 + 夭 is buildable from the fixture.
    let o = run(&[input.to_str().unwrap(), "--chars", "妖", "-o", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let f = SourceFont::open(&out, 0).unwrap();
    assert!(f.cmap().contains_key(&('妖' as u32)));
    assert_eq!(f.num_glyphs as usize, SourceFont::open(&input, 0).unwrap().num_glyphs as usize + 1);
    // 龘 cannot be built from the fixture: distinct exit code, the rest is still written.
    let out2 = dir.path().join("o2.ttf");
    let o = run(&[input.to_str().unwrap(), "--chars", "妖龘", "-o", out2.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(3), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("cannot build 龘"));
    // plan --json
    let o = run(&["plan", input.to_str().unwrap(), "--json"]);
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["summary"]["new_chars"].as_u64().unwrap() > 1000);
    assert!(v["summary"]["per_layout"]["NL01"].as_u64().unwrap() > 500);
}

#[test]
fn bad_input_gives_one_line_errors_and_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let good = std::fs::read(fixture("SmileySans-subset.ttf")).unwrap();
    let mut random = Vec::new();
    let mut x: u32 = 12345;
    for _ in 0..4096 {
        x = x.wrapping_mul(1_103_515_245).wrapping_add(12345);
        random.push((x >> 16) as u8);
    }
    let cases: Vec<(&str, Option<Vec<u8>>)> = vec![
        ("missing.ttf", None),
        ("empty.ttf", Some(Vec::new())),
        ("random.ttf", Some(random)),
        ("truncated.ttf", Some(good[..good.len() / 3].to_vec())),
        ("header-only.ttf", Some(good[..200].to_vec())),
    ];
    for (name, data) in cases {
        let input = dir.path().join(name);
        if let Some(d) = &data {
            std::fs::write(&input, d).unwrap();
        }
        let out = dir.path().join(format!("{name}.out"));
        let o = run(&[input.to_str().unwrap(), "-o", out.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{name}: {err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
        let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("error")).collect();
        assert_eq!(lines.len(), 1, "{name}: {err}");
        assert!(lines[0].contains(name), "{name}: error does not name the file: {err}");
        assert!(!out.exists(), "{name}: output written");
    }
    // A font without CJK: nothing to build; the output is still written (the next step of a
    // release pipeline expects its file), with the same glyphs and character map.
    let latin = dir.path().join("latin.ttf");
    let st = std::process::Command::new("pyftsubset")
        .arg(fixture("SmileySans-subset.ttf"))
        .arg("--unicodes=U+0020-007E")
        .arg(format!("--output-file={}", latin.display()))
        .status()
        .expect("pyftsubset (fontTools) is needed by the tests");
    assert!(st.success());
    let out = dir.path().join("latin.out.ttf");
    let o = run(&[latin.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("nothing to build"), "{}", String::from_utf8_lossy(&o.stderr));
    ots_ok(&out).unwrap();
    let (a, b) = (SourceFont::open(&latin, 0).unwrap(), SourceFont::open(&out, 0).unwrap());
    assert_eq!((a.num_glyphs, a.cmap()), (b.num_glyphs, b.cmap()));
    // --dry-run still writes nothing.
    std::fs::remove_file(&out).unwrap();
    let o = run(&[latin.to_str().unwrap(), "-o", out.to_str().unwrap(), "--dry-run"]);
    assert!(o.status.success());
    assert!(!out.exists());
}

#[test]
fn cff_completion_is_valid_and_keeps_the_original() {
    let c = complete("NotoSansSC-subset.otf", false, compose::DEFAULT_STROKE_COMPENSATION);
    assert!(c.plan.new_chars() > 1000);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.otf");
    std::fs::write(&out, &c.bytes).unwrap();
    ots_ok(&out).unwrap();
    fonttools_load(&out).unwrap();
    let after = SourceFont::from_bytes("out.otf".into(), c.bytes.clone(), 0).unwrap();
    assert_eq!(after.flavor, fontcomplete::font::Flavor::Cff);
    // Still CID-keyed, and every new glyph has a CID and an FD.
    let cff = after.table(b"CFF ").unwrap();
    let fds = fontcomplete::font::cff::fd_select(cff).unwrap().expect("CID-keyed output");
    assert_eq!(fds.len(), after.num_glyphs as usize);
    // Old glyphs draw exactly as before.
    for gid in 0..c.src.num_glyphs as u32 {
        let g = GlyphId::new(gid);
        assert_eq!(c.src.outline(g).unwrap(), after.outline(g).unwrap(), "glyph {gid} changed");
    }
    // New glyphs draw as composed (rounded to integers; with stroke compensation the parts are
    // emboldened copies, so the composed outline, not the components, is the reference).
    let cmap = after.cmap();
    for g in c.glyphs.iter().filter(|g| g.gid.is_some()).step_by(5) {
        let expected = &g.outline.to_path();
        let drawn = after.outline(g.gid()).unwrap();
        // Rounding to integers can make a sub-unit line vanish, or a vanishing one appear, so the
        // CFF comparison is over point sets (Hausdorff distance), not point by point.
        let d = point_hausdorff(&drawn, expected);
        assert!(d <= 1.5, "glyph {}: points differ by {d}", g.gid().to_u32());
        let ch = c.plan.items[g.item].target.unwrap();
        assert_eq!(cmap.get(&(ch as u32)), g.gid.as_ref());
    }
    // Vertical metrics extended for the new glyphs.
    let f = FontRef::new(&c.bytes).unwrap();
    let vorg = f.table_data(Tag::new(b"VORG")).expect("VORG kept");
    assert!(vorg.len() >= 8);
    assert_eq!(f.vmtx().unwrap().v_metrics().len(), after.num_glyphs as usize);
}

#[test]
fn split_output_writes_a_valid_companion_font() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["SmileySans-subset.ttf", "NotoSansSC-subset.otf"] {
        let input = fixture(name);
        let ext = dir.path().join(format!("ext-{name}"));
        // The main output may take 100 glyphs; the companion gets the rest.
        let main = dir.path().join(format!("main-{name}"));
        let o = run(&[input.to_str().unwrap(), "-o", main.to_str().unwrap(), "--max-new", "100", "--split-output", ext.to_str().unwrap(), "--log", "error"]);
        assert!(o.status.success(), "{name}: {}", String::from_utf8_lossy(&o.stderr));
        ots_ok(&ext).unwrap();
        fonttools_load(&ext).unwrap();
        let src = SourceFont::open(&input, 0).unwrap();
        let m = SourceFont::open(&main, 0).unwrap();
        let e = SourceFont::open(&ext, 0).unwrap();
        assert_eq!(m.num_glyphs as usize, src.num_glyphs as usize + 100);
        let (src_cmap, main_cmap, ext_cmap) = (src.cmap(), m.cmap(), e.cmap());
        // The companion maps only new characters, none of the source's but the space and no-break
        // space (two empty glyphs with the source's space advance), and together the two outputs
        // hold everything the plan could build.
        let blanks = [0x20u32, 0xA0];
        assert!(ext_cmap.keys().all(|cp| blanks.contains(cp) || !src_cmap.contains_key(cp)));
        assert_eq!(e.num_glyphs as usize, 1 + ext_cmap.len());
        let (fe, fs) = (e.font_ref(), src.font_ref());
        for cp in blanks {
            let g = ext_cmap[&cp];
            assert!(e.outline(g).unwrap().elements().is_empty(), "{name}: U+{cp:04X} has ink");
            assert_eq!(fe.hmtx().unwrap().advance(g), fs.hmtx().unwrap().advance(src_cmap[&0x20]), "{name}: U+{cp:04X}");
        }
        // The plan completion makes (the pipeline's: with the rebuild test), but for the characters
        // composition leaves out as unreadable (`compose::leave_out_illegible`), which are in neither.
        let pipe = pipeline::Pipeline::new(&src, IdsTable::builtin(), Default::default());
        let done = pipe.complete(&Options::default(), &pipeline::Quiet).unwrap();
        let unreadable: Vec<u32> = done.plan.skipped.iter().filter(|s| s.reason.contains("too small to read") || s.reason.contains("on each other")).map(|s| s.ch as u32).collect();
        let all = pipe.plan(&Options { plan_only: true, ..Options::default() }).unwrap();
        for it in all.items.iter().filter_map(|i| i.target).map(|c| c as u32) {
            let written = main_cmap.contains_key(&it) || ext_cmap.contains_key(&it);
            assert_eq!(written, !unreadable.contains(&it), "{name}: U+{it:04X} written: {written}");
        }
        // Same metrics as the main output for the same character.
        let (fm, fe) = (m.font_ref(), e.font_ref());
        let (hm, he) = (fm.hmtx().unwrap(), fe.hmtx().unwrap());
        let (&cp, &g) = ext_cmap.iter().find(|(cp, _)| !blanks.contains(cp)).unwrap();
        assert_eq!(he.advance(g), hm.advance(*main_cmap.iter().find(|(c, _)| !src_cmap.contains_key(c)).unwrap().1));
        assert!(cp > 0);
        // Renamed family.
        use skrifa::MetadataProvider;
        let fam = fe.localized_strings(skrifa::string::StringId::FAMILY_NAME).english_or_first().unwrap().to_string();
        assert!(fam.ends_with(" Ext"), "{fam}");
        // Full-width ideographs and two blanks: monospaced, and PANOSE says so where its family
        // kind is Latin Text (Noto Sans CJK: proportion 0 "any" in the source, 9 in the
        // companion); Smiley Sans's kind is 0 "any", where the digit means nothing: kept.
        let (ps, pe) = (src.table(b"OS/2").unwrap(), e.table(b"OS/2").unwrap());
        assert_eq!(pe[32], ps[32], "{name}: PANOSE family kind");
        assert_eq!(pe[35], if ps[32] == 2 { 9 } else { ps[35] }, "{name}: PANOSE proportion");
        assert!(ps[32] == 2 || name.starts_with("Smiley"), "{name}");
    }
}

/// With a main output and a companion font, `--report` describes both (it described the main
/// output alone: 38,095 of TW-Kai's 64,326 new glyphs were in no report, so a CI gate on it saw
/// under half), `--proof` shows both, and `--chars` exits 0 when the two together hold every
/// requested character (it exited 3 for what the main output left to the companion).
#[test]
fn report_and_proof_describe_main_output_and_companion() {
    let dir = tempfile::tempdir().unwrap();
    let input = fixture("SmileySans-subset.ttf");
    let (main, ext, report, proof) = (dir.path().join("main.ttf"), dir.path().join("ext.otf"), dir.path().join("r.json"), dir.path().join("proof"));
    let chars = "次乲乴妖";
    let args = |out: &std::path::Path| {
        vec![input.to_str().unwrap().to_string(), "-o".into(), out.to_str().unwrap().into(), "--split-output".into(), ext.to_str().unwrap().into(), "--max-new".into(), "2".into(), "--chars".into(), chars.into()]
    };
    let mut a = args(&main);
    a.extend(["--report".into(), report.to_str().unwrap().into(), "--proof".into(), proof.to_str().unwrap().into(), "--log".into(), "error".into()]);
    let o = run(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(o.status.success(), "{:?}: {}", o.status, String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    let src = SourceFont::open(&input, 0).unwrap();
    let (m, e) = (SourceFont::open(&main, 0).unwrap(), SourceFont::open(&ext, 0).unwrap());
    let new_in = |f: &SourceFont| -> BTreeMap<u32, u32> { f.cmap().into_iter().filter(|(cp, _)| !src.cmap().contains_key(cp) && *cp > 0xFF).map(|(cp, g)| (cp, g.to_u32())).collect() };
    let (in_main, in_ext) = (new_in(&m), new_in(&e));
    assert_eq!(in_main.len(), 2, "{in_main:?}");
    assert!(!in_ext.is_empty());
    // Every new glyph of both files, once, with its file and its glyph id there.
    let generated = r["generated"].as_array().unwrap();
    assert_eq!(generated.len(), in_main.len() + in_ext.len());
    for g in generated {
        let cp = g["char"].as_str().unwrap().chars().next().unwrap() as u32;
        let (file, table) = if g["output"].as_str().unwrap().ends_with("main.ttf") { ("main", &in_main) } else { ("ext", &in_ext) };
        assert_eq!(table.get(&cp).copied(), g["gid"].as_u64().map(|v| v as u32), "U+{cp:04X} in {file}");
    }
    assert_eq!(r["new_characters"].as_u64().unwrap() as usize, generated.len());
    assert!(r["output"].as_str().unwrap().ends_with("main.ttf"));
    assert!(r["companion"]["output"].as_str().unwrap().ends_with("ext.otf"));
    assert_eq!(r["companion"]["glyphs_after"].as_u64().unwrap() as u16, e.num_glyphs);
    assert!(r["left_out"].as_array().unwrap().is_empty(), "the companion took what the main output left out");
    assert!(proof.join("index.html").is_file() && proof.join("companion/index.html").is_file());
    // The companion's pages draw its glyphs (they drew glyph ids past its end: blank cells).
    for page in [proof.join("glyphs-1.png"), proof.join("companion/glyphs-1.png")] {
        let mut reader = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&page).unwrap())).read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        let dark = buf[..info.buffer_size()].iter().filter(|&&v| v < 100).count();
        assert!(dark > 1000, "{}: {dark} dark pixels", page.display());
    }
    // Without the companion the same request does not fit: exit 3.
    let alone = run(&[input.to_str().unwrap(), "-o", dir.path().join("alone.ttf").to_str().unwrap(), "--max-new", "2", "--chars", chars, "--log", "error"]);
    assert_eq!(alone.status.code(), Some(3));
}

/// A failure after the main output is built (here the companion's directory does not exist; a
/// variable font, refused now before any work) leaves no file behind: the main output was
/// written before the companion pass ran.
#[test]
fn a_failing_companion_leaves_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let (main, report) = (dir.path().join("main.ttf"), dir.path().join("r.json"));
    for (font, ext) in [("SmileySans-subset.ttf", dir.path().join("missing/ext.otf")), ("NotoSansSC-VF-subset.ttf", dir.path().join("ext.otf"))] {
        let input = fixture(font);
        let o = run(&[input.to_str().unwrap(), "-o", main.to_str().unwrap(), "--max-new", "5", "--split-output", ext.to_str().unwrap(), "--report", report.to_str().unwrap(), "--proof", dir.path().join("proof").to_str().unwrap(), "--log", "error"]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{font}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{font}: one line: {err}");
        let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert!(left.is_empty(), "{font}: {left:?} left behind ({err})");
    }
}

/// A CFF companion font carries no subroutines: nothing in it calls them (new glyphs never do,
/// glyph 0 is encoded again from its outline), and they were most of its size (Noto Serif CJK
/// SC's companion for three characters: 1.26 MB, now 6.8 KB). Every glyph is drawn as before:
/// glyph 0 as the source's, each new glyph as the same character of a main output.
#[test]
fn cff_companion_fonts_carry_no_subroutines() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["NotoSansSC-subset.otf", "NotoSansSC-namekeyed-subset.otf"] {
        let input = fixture(name);
        let (main, ext) = (dir.path().join(format!("main-{name}")), dir.path().join(format!("ext-{name}")));
        for (flag, out) in [("-o", &main), ("--split-output", &ext)] {
            let o = run(&[input.to_str().unwrap(), flag, out.to_str().unwrap(), "--max-new", "20", "--log", "error"]);
            assert!(o.status.success(), "{name} {flag}: {}", String::from_utf8_lossy(&o.stderr));
        }
        ots_ok(&ext).unwrap();
        let script = r#"
import sys
from fontTools.ttLib import TTFont
from fontTools.pens.recordingPen import DecomposingRecordingPen
src, main, ext = (TTFont(p) for p in sys.argv[1:4])
cff = ext['CFF '].cff
top = cff.topDictIndex[0]
privates = [fd.Private for fd in top.FDArray] if hasattr(top, 'FDArray') else [top.Private]
subrs = len(cff.GlobalSubrs) + sum(len(getattr(p, 'Subrs', [])) for p in privates)
def drawn(font, name):
    gs = font.getGlyphSet()
    pen = DecomposingRecordingPen(gs)
    gs[name].draw(pen)
    return pen.value, gs[name].width
same0 = drawn(src, src.getGlyphOrder()[0]) == drawn(ext, ext.getGlyphOrder()[0])
mc, ec = main.getBestCmap(), ext.getBestCmap()
new = [cp for cp in ec if cp > 0xFF]
same = sum(drawn(main, mc[cp]) == drawn(ext, ec[cp]) for cp in new)
print(subrs, same0, len(new), same)
"#;
        let out = python(script, &[&input, &main, &ext]);
        let f: Vec<String> = String::from_utf8_lossy(&out).split_whitespace().map(str::to_string).collect();
        assert_eq!(f[0], "0", "{name}: subroutines left: {f:?}");
        assert_eq!(f[1], "True", "{name}: glyph 0 drawn as the source's");
        assert_eq!(f[2], "20", "{name}: {f:?}");
        assert_eq!(f[3], f[2], "{name}: every new glyph drawn as in the main output: {f:?}");
    }
}

/// A companion font from a source with Macintosh name records in an encoding the name writer
/// cannot write (LXGW WenKai has platform 1, encoding 25, Simplified Chinese): `-o` with
/// `--split-output` completes both fonts (the companion panicked in write-fonts' name writer), the
/// companion drops those records with a warning, keeps the others, and writes them sorted (the
/// order of unsorted sources is covered by the unit test in write/name.rs: fontTools sorts).
#[test]
fn companion_from_a_font_with_mac_chinese_and_unsorted_names() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("macnames.ttf");
    let script = "import sys\nfrom fontTools.ttLib import TTFont\nf=TTFont(sys.argv[1])\nn=f['name']\nn.setName('霞鹜文楷', 1, 1, 25, 33)\nn.setName('Mac Roman Family', 1, 1, 0, 0)\nf.save(sys.argv[2], reorderTables=False)\n";
    python(script, &[fixture("LXGWWenKai-subset.ttf"), input.clone()]);
    let (main, ext) = (dir.path().join("main.ttf"), dir.path().join("ext.ttf"));
    let o = run(&[input.to_str().unwrap(), "-o", main.to_str().unwrap(), "--max-new", "50", "--split-output", ext.to_str().unwrap(), "--log", "warn"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(stderr.contains("platform 1, encoding 25"), "{stderr}");
    ots_ok(&main).unwrap();
    ots_ok(&ext).unwrap();
    fonttools_load(&ext).unwrap();
    let e = SourceFont::open(&ext, 0).unwrap();
    let name = e.font_ref().name().unwrap();
    let recs: Vec<(u16, u16, u16, u16)> = name.name_record().iter().map(|r| (r.platform_id(), r.encoding_id(), r.language_id(), r.name_id().to_u16())).collect();
    assert!(recs.windows(2).all(|w| w[0] <= w[1]), "sorted: {recs:?}");
    assert!(!recs.iter().any(|r| r.0 == 1 && r.1 == 25), "{recs:?}");
    assert!(recs.iter().any(|r| r.0 == 1 && r.1 == 0 && r.3 == 1), "the Mac Roman family is kept: {recs:?}");
}

#[test]
fn user_ids_table_and_region() {
    let dir = tempfile::tempdir().unwrap();
    let input = fixture("LXGWWenKai-subset.ttf");
    // A user table with one buildable character (a private-use code point) and one with a typo.
    let table = dir.path().join("my.ids");
    std::fs::write(&table, "# mine\nU+E000\t\u{E000}\t^⿰女子$(G)\tU+E001\n").unwrap();
    let o = run(&["plan", input.to_str().unwrap(), "--ids", table.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("my.ids:2"), "a malformed user table is an error naming file and line: {err}");
    std::fs::write(&table, "U+E000\t\u{E000}\t^⿰女子$(G)\nU+E001\t\u{E001}\t^⿱女子$(J)\n").unwrap();
    let o = run(&["plan", input.to_str().unwrap(), "--ids", table.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    // Both rows are used: a J-only row is the only candidate of U+E001, so any region takes it.
    assert_eq!(v["summary"]["new_chars"], 2);
    assert_eq!(v["summary"]["per_layout"]["NL01"], 1);
    assert_eq!(v["summary"]["per_layout"]["NL02"], 1);
    // Unknown region is a usage error.
    let o = run(&["plan", input.to_str().unwrap(), "--region", "Q"]);
    assert_eq!(o.status.code(), Some(2));
}

/// A library caller gets what the CLI does from one call (`job::run`): the main output with what
/// fits (`max_new` 5 here), a companion font with everything it left out, and one report listing
/// the new glyphs of both, each in its file, none in both.
#[test]
fn a_library_run_writes_main_output_companion_and_report() {
    use fontcomplete::job;
    let dir = tempfile::tempdir().unwrap();
    let src = SourceFont::open(fixture("SmileySans-subset.ttf"), 0).unwrap();
    let outputs = job::Outputs { font: Some(dir.path().join("main.ttf")), companion: Some(dir.path().join("ext.ttf")), report: Some(dir.path().join("r.json")), proof: None };
    let mut opts = Options::default();
    opts.plan.max_new = Some(5);
    let done = job::run(&src, IdsTable::builtin(), &opts, &outputs, &pipeline::Quiet, pipeline::Stages::start()).unwrap();
    assert_eq!(done.passes.len(), 2);
    assert!(!done.unbuilt, "nothing was asked for by name");
    let (main, ext) = (&done.passes[0], &done.passes[1]);
    assert!(!main.companion && ext.companion);
    assert_eq!(main.plan.summary().new_chars, 5);
    // The companion planned exactly what the main output left out.
    let ext_planned: std::collections::BTreeSet<char> = ext.plan.items.iter().filter_map(|i| i.target).chain(ext.plan.skipped.iter().map(|s| s.ch)).collect();
    let left: std::collections::BTreeSet<char> = main.plan.left_out.iter().copied().collect();
    assert!(left.len() > 1000, "{}", left.len());
    assert!(left.is_subset(&ext_planned), "the companion takes every character left out");
    for out in [outputs.font.as_ref().unwrap(), outputs.companion.as_ref().unwrap()] {
        ots_ok(out).unwrap();
    }
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(outputs.report.as_ref().unwrap()).unwrap()).unwrap();
    let generated = r["generated"].as_array().unwrap();
    let in_file = |f: &std::path::Path| generated.iter().filter(|g| g["output"] == f.display().to_string()).count();
    assert_eq!(in_file(outputs.font.as_ref().unwrap()), 5);
    // Every ideograph the companion maps is listed (besides them it has .notdef and the spaces).
    let ext_font = SourceFont::open(outputs.companion.as_ref().unwrap(), 0).unwrap();
    let mapped = ext_font.cmap().keys().filter(|&&c| c >= 0x2E80).count();
    assert_eq!(in_file(outputs.companion.as_ref().unwrap()), mapped);
    assert_eq!(ext.written.as_ref().unwrap().glyphs_after, ext_font.num_glyphs as usize);
    assert_eq!(r["companion"]["output"], outputs.companion.as_ref().unwrap().display().to_string());
    let chars: std::collections::HashSet<&str> = generated.iter().map(|g| g["char"].as_str().unwrap()).collect();
    assert_eq!(chars.len(), generated.len(), "no character in both outputs");
}

/// A radical form the font lacks is drawn from its full character (`plan::FULL_FORMS`): Smiley
/// Sans has none of 牜 𤣩 𥫗 糹 釒 訁, so 牡 ⿰牜土, 㺭 ⿰𤣩子, 竻 ⿱𥫗力, 䋛 ⿰糹米 and 釗 ⿰釒刂 could
/// not be built (釒 alone kept 2,055 characters out of its full completion) or, for 糹, were
/// built on three dots from its ⿱幺⿲丶丶丶, and 䚴 ⿰訁月 on a copy of 言 made first; now each
/// form is the glyph of 牛 王 竹 糸 金 言. 蝕 ⿰飠虫 stays out: the fixture has no 食 either.
#[test]
fn radical_forms_the_font_lacks_are_drawn_from_their_full_character() {
    let src = SourceFont::open(fixture("SmileySans-subset.ttf"), 0).unwrap();
    let cmap = src.cmap();
    let built = complete_chars("SmileySans-subset.ttf", "牡㺭竻䋛釗䚴");
    for (g, full) in built.iter().zip("牛王竹糸金言".chars()) {
        let gid = cmap[&(full as u32)].to_u32();
        assert_eq!(g["parts"][0]["source"], format!("glyph {gid}"), "{}: {g}", g["char"]);
    }
    let dir = tempfile::tempdir().unwrap();
    let (out, report) = (dir.path().join("out.ttf"), dir.path().join("r.json"));
    let input = fixture("SmileySans-subset.ttf");
    let o = run(&[input.to_str().unwrap(), "-o", out.to_str().unwrap(), "--chars", "蝕", "--report", report.to_str().unwrap(), "--log", "error"]);
    assert_eq!(o.status.code(), Some(3));
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    assert!(r["skipped"][0]["reason"].as_str().unwrap().contains("part 飠 is missing"), "{}", r["skipped"]);
}

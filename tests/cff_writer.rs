//! The CFF writer on real fonts: round trip, appended glyphs, large tables. Checked with skrifa,
//! `ots-sanitize` and fontTools (both required; `.ci/run` installs them).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use fontcomplete::font::cff::fd_of_glyph;
use fontcomplete::write::cff::{NewCffGlyph, extend_cff};
use fontcomplete::write::vorg::extend_vorg;
use kurbo::{Affine, BezPath, PathEl, Point};
use read_fonts::{FontRef, TableProvider, types::Tag};
use skrifa::{
    GlyphId, MetadataProvider,
    instance::{LocationRef, Size},
    outline::{DrawSettings, OutlinePen},
};
use write_fonts::FontBuilder;

const CFF: Tag = Tag::new(b"CFF ");

fn fixture(name: &str) -> Vec<u8> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("fonts-fixtures").join(name);
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn cid_font() -> Vec<u8> {
    fixture("NotoSansSC-subset.otf")
}

fn name_keyed_font() -> Vec<u8> {
    fixture("NotoSansSC-namekeyed-subset.otf")
}

/// The font with some tables replaced (or added); every other table copied.
fn rebuild(font: &[u8], index: u32, replace: &BTreeMap<Tag, Vec<u8>>) -> Vec<u8> {
    let f = FontRef::from_index(font, index).unwrap();
    let mut b = FontBuilder::new();
    for rec in f.table_directory().table_records() {
        let tag = rec.tag();
        if !replace.contains_key(&tag) {
            b.add_raw(tag, f.table_data(tag).unwrap().as_bytes().to_vec());
        }
    }
    for (tag, data) in replace {
        b.add_raw(*tag, data.clone());
    }
    b.build()
}

fn table(font: &[u8], tag: Tag) -> Vec<u8> {
    FontRef::new(font).unwrap().table_data(tag).unwrap().as_bytes().to_vec()
}

/// A path, normalised for comparison: rounded to 1/64 unit, closing lines that end on the
/// subpath's start dropped, empty subpaths dropped.
type Subpath = Vec<(char, Vec<(i64, i64)>)>;

#[derive(Debug, PartialEq)]
struct Norm(Vec<Subpath>);

fn norm(path: &BezPath) -> Norm {
    let q = |p: Point| ((p.x * 64.0).round() as i64, (p.y * 64.0).round() as i64);
    let mut subpaths: Vec<Subpath> = Vec::new();
    let mut cur: Subpath = Vec::new();
    let finish = |cur: &mut Subpath, subpaths: &mut Vec<_>| {
        if let Some((_, start)) = cur.first().cloned()
            && cur.last().is_some_and(|(c, p)| *c == 'L' && *p == start)
        {
            cur.pop();
        }
        if cur.len() > 1 {
            subpaths.push(std::mem::take(cur));
        }
        cur.clear();
    };
    let mut last = Point::ZERO;
    for el in path.elements() {
        match *el {
            PathEl::MoveTo(p) => {
                finish(&mut cur, &mut subpaths);
                cur.push(('M', vec![q(p)]));
                last = p;
            }
            PathEl::LineTo(p) => {
                cur.push(('L', vec![q(p)]));
                last = p;
            }
            PathEl::QuadTo(c, p) => {
                let c1 = last + (c - last) * (2.0 / 3.0);
                let c2 = p + (c - p) * (2.0 / 3.0);
                cur.push(('C', vec![q(c1), q(c2), q(p)]));
                last = p;
            }
            PathEl::CurveTo(c1, c2, p) => {
                cur.push(('C', vec![q(c1), q(c2), q(p)]));
                last = p;
            }
            PathEl::ClosePath => finish(&mut cur, &mut subpaths),
        }
    }
    finish(&mut cur, &mut subpaths);
    Norm(subpaths)
}

/// The input outline as the writer stores it: every point rounded to integers.
fn rounded(path: &BezPath) -> BezPath {
    let r = |p: Point| Point::new(p.x.round(), p.y.round());
    let mut out = BezPath::new();
    let mut last = Point::ZERO;
    for el in path.elements() {
        match *el {
            PathEl::MoveTo(p) => out.move_to(r(p)),
            PathEl::LineTo(p) => out.line_to(r(p)),
            PathEl::QuadTo(c, p) => {
                let c1 = last + (c - last) * (2.0 / 3.0);
                let c2 = p + (c - p) * (2.0 / 3.0);
                out.curve_to(r(c1), r(c2), r(p))
            }
            PathEl::CurveTo(c1, c2, p) => out.curve_to(r(c1), r(c2), r(p)),
            PathEl::ClosePath => out.close_path(),
        }
        if let Some(p) = el.end_point() {
            last = p;
        }
    }
    out
}

struct Pen(BezPath);
impl OutlinePen for Pen {
    fn move_to(&mut self, x: f32, y: f32) {
        self.0.move_to((x as f64, y as f64));
    }
    fn line_to(&mut self, x: f32, y: f32) {
        self.0.line_to((x as f64, y as f64));
    }
    fn quad_to(&mut self, cx0: f32, cy0: f32, x: f32, y: f32) {
        self.0.quad_to((cx0 as f64, cy0 as f64), (x as f64, y as f64));
    }
    fn curve_to(&mut self, cx0: f32, cy0: f32, cx1: f32, cy1: f32, x: f32, y: f32) {
        self.0.curve_to((cx0 as f64, cy0 as f64), (cx1 as f64, cy1 as f64), (x as f64, y as f64));
    }
    fn close(&mut self) {
        self.0.close_path();
    }
}

/// Every glyph's unhinted outline, drawn by skrifa.
fn outlines(font: &[u8], index: u32) -> Vec<BezPath> {
    let f = FontRef::from_index(font, index).unwrap();
    let n = f.maxp().unwrap().num_glyphs();
    let glyphs = f.outline_glyphs();
    (0..n)
        .map(|g| {
            let mut pen = Pen(BezPath::new());
            let glyph = glyphs.get(GlyphId::new(g as u32)).unwrap_or_else(|| panic!("glyph {g} missing"));
            glyph
                .draw(DrawSettings::unhinted(Size::unscaled(), LocationRef::default()), &mut pen)
                .unwrap_or_else(|e| panic!("glyph {g}: {e}"));
            pen.0
        })
        .collect()
}

fn tool(name: &str) -> bool {
    // The validators are part of the test environment (.ci/run installs them): a missing one is a
    // failure, not a skipped check.
    let ok = Command::new(name).arg("--help").output().is_ok();
    assert!(ok, "{name} is not installed (apt-get install opentype-sanitizer)");
    ok
}

fn python_fonttools() -> bool {
    let ok = Command::new("python3").args(["-c", "import fontTools"]).status().is_ok_and(|s| s.success());
    assert!(ok, "python3 with fontTools is not installed (pip install fonttools)");
    ok
}

fn temp_path(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fontcomplete-cff-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Runs ots-sanitize on `font`.
fn assert_ots(font: &[u8], name: &str) {
    if !tool("ots-sanitize") {
        return;
    }
    let path = temp_path(name);
    std::fs::write(&path, font).unwrap();
    let out = Command::new("ots-sanitize").arg(&path).output().unwrap();
    assert!(
        out.status.success(),
        "ots-sanitize {} failed:\n{}{}",
        path.display(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let _ = std::fs::remove_file(&path);
}

/// Runs a fontTools script with the font's path as argv[1]; returns stdout.
fn fonttools(font: &[u8], name: &str, script: &str) -> String {
    let path = temp_path(name);
    std::fs::write(&path, font).unwrap();
    let out = Command::new("python3").arg("-c").arg(script).arg(&path).output().unwrap();
    assert!(out.status.success(), "fontTools on {}:\n{}", path.display(), String::from_utf8_lossy(&out.stderr));
    let _ = std::fs::remove_file(&path);
    String::from_utf8(out.stdout).unwrap()
}

fn assert_round_trip(font: &[u8], index: u32, name: &str) {
    let f = FontRef::from_index(font, index).unwrap();
    let cff = f.table_data(CFF).unwrap().as_bytes().to_vec();
    let t = std::time::Instant::now();
    let out = extend_cff(&cff, &[]).unwrap();
    eprintln!("{name}: extend_cff(&[]) on {} bytes took {:?} → {} bytes", cff.len(), t.elapsed(), out.len());
    // Idempotent: the writer's own output is written back identically.
    assert_eq!(extend_cff(&out, &[]).unwrap(), out, "{name}: second round trip differs");
    let rebuilt = rebuild(font, index, &BTreeMap::from([(CFF, out)]));
    let before = outlines(font, index);
    let after = outlines(&rebuilt, 0);
    assert_eq!(before.len(), after.len());
    for (g, (a, b)) in before.iter().zip(&after).enumerate() {
        assert_eq!(a, b, "{name}: glyph {g} differs after the round trip");
    }
    assert_ots(&rebuilt, &format!("{name}-rt.otf"));
    if python_fonttools() {
        // fontTools decompiles and draws every glyph, with the width from the charstring.
        let script = r#"
import sys
from fontTools.ttLib import TTFont
from fontTools.pens.recordingPen import RecordingPen
f = TTFont(sys.argv[1])
gs = f.getGlyphSet()
td = f['CFF '].cff.topDictIndex[0]
n = 0
for g in f.getGlyphOrder():
    gs[g].draw(RecordingPen())
    n += 1
print(n)
"#;
        let n: usize = fonttools(&rebuilt, &format!("{name}-rt-ft.otf"), script).trim().parse().unwrap();
        assert_eq!(n, before.len());
    }
}

#[test]
fn round_trip_cid_keyed() {
    assert_round_trip(&cid_font(), 0, "cid");
}

#[test]
fn round_trip_name_keyed() {
    assert_round_trip(&name_keyed_font(), 0, "namekeyed");
}

/// The new glyphs' metrics appended to hmtx/vmtx (as long metrics), maxp, hhea, vhea, VORG.
fn append_metrics(font: &[u8], cff: Vec<u8>, new: &[(u16, BezPath)]) -> Vec<u8> {
    let f = FontRef::new(font).unwrap();
    let n_old = f.maxp().unwrap().num_glyphs() as usize;
    let n_new = n_old + new.len();
    let mut replace = BTreeMap::from([(CFF, cff)]);
    let mut maxp = table(font, Tag::new(b"maxp"));
    maxp[4..6].copy_from_slice(&(n_new as u16).to_be_bytes());
    replace.insert(Tag::new(b"maxp"), maxp);
    for (hea, mtx, vertical) in [(b"hhea", b"hmtx", false), (b"vhea", b"vmtx", true)] {
        let Some(hea_data) = f.table_data(Tag::new(hea)) else { continue };
        let mut hea_data = hea_data.as_bytes().to_vec();
        let mtx_data = table(font, Tag::new(mtx));
        let n_long = u16::from_be_bytes([hea_data[34], hea_data[35]]) as usize;
        let mut out = Vec::new();
        let mut last_adv = [0u8; 2];
        for g in 0..n_old {
            if g < n_long {
                out.extend_from_slice(&mtx_data[4 * g..4 * g + 4]);
                last_adv.copy_from_slice(&mtx_data[4 * g..4 * g + 2]);
            } else {
                let o = 4 * n_long + 2 * (g - n_long);
                out.extend_from_slice(&last_adv);
                out.extend_from_slice(&mtx_data[o..o + 2]);
            }
        }
        for (adv, path) in new {
            let bbox = kurbo::Shape::bounding_box(path);
            let (adv, side) = if vertical {
                (1000u16, if path.elements().is_empty() { 0.0 } else { 880.0 - bbox.y1 })
            } else {
                (*adv, if path.elements().is_empty() { 0.0 } else { bbox.x0 })
            };
            out.extend_from_slice(&adv.to_be_bytes());
            out.extend_from_slice(&(side.round() as i16).to_be_bytes());
        }
        hea_data[34..36].copy_from_slice(&(n_new as u16).to_be_bytes());
        replace.insert(Tag::new(hea), hea_data);
        replace.insert(Tag::new(mtx), out);
    }
    if let Some(vorg) = f.table_data(Tag::new(b"VORG")) {
        let origins: Vec<(u16, i16)> = (0..new.len()).map(|k| ((n_old + k) as u16, 880 + k as i16)).collect();
        replace.insert(Tag::new(b"VORG"), extend_vorg(vorg.as_bytes(), &origins).unwrap());
    }
    rebuild(font, 0, &replace)
}

/// Appends three glyphs: a scaled and shifted copy of an ideograph (non-integer coordinates), a
/// quadratic triangle plus a square, and an empty glyph; checks them with skrifa, OTS, fontTools.
fn assert_append(font: &[u8], name: &str) {
    let f = FontRef::new(font).unwrap();
    let cff = f.table_data(CFF).unwrap().as_bytes().to_vec();
    let n_old = f.maxp().unwrap().num_glyphs();
    let before = outlines(font, 0);
    let src_gid = f.charmap().map('好').unwrap().to_u32() as u16;
    let copy = Affine::new([0.5, 0.0, 0.0, 0.5, 123.4, -56.7]) * before[src_gid as usize].clone();
    let mut shapes = BezPath::new();
    shapes.move_to((100.0, 100.0));
    shapes.quad_to((400.0, 700.0), (700.0, 100.0));
    shapes.close_path();
    shapes.move_to((100.0, -100.0));
    shapes.line_to((100.0, -300.0));
    shapes.line_to((300.2, -300.4));
    shapes.line_to((299.6, -99.5));
    shapes.line_to((100.0, -100.0));
    shapes.close_path();
    let empty = BezPath::new();
    let fd = fd_of_glyph(&cff, src_gid).unwrap();
    let last_fd = fd_of_glyph(&cff, n_old - 1).unwrap();
    let new = [
        NewCffGlyph { name: "copy.half", outline: (&copy).into(), advance: 523, fd },
        NewCffGlyph { name: "shapes", outline: (&shapes).into(), advance: 1000, fd: None },
        NewCffGlyph { name: "space.new", outline: (&empty).into(), advance: 250, fd: last_fd },
    ];
    let out = extend_cff(&cff, &new).unwrap();
    assert_eq!(fd_of_glyph(&out, n_old).unwrap(), fd);
    assert_eq!(fd_of_glyph(&out, n_old + 1).unwrap(), fd_of_glyph(&cff, 0).unwrap());
    assert_eq!(fd_of_glyph(&out, n_old + 2).unwrap(), last_fd);
    let metrics: Vec<(u16, BezPath)> = new.iter().map(|g| (g.advance, g.outline.path().into_owned())).collect();
    let built = append_metrics(font, out, &metrics);

    let after = outlines(&built, 0);
    assert_eq!(after.len(), n_old as usize + 3);
    for g in 0..n_old as usize {
        assert_eq!(before[g], after[g], "{name}: old glyph {g} changed");
    }
    for (k, g) in new.iter().enumerate() {
        assert_eq!(
            norm(&after[n_old as usize + k]),
            norm(&rounded(&g.outline.path())),
            "{name}: new glyph {k} ({}) reads back differently",
            g.name
        );
    }
    assert_ots(&built, &format!("{name}-appended-ots.otf"));
    if python_fonttools() {
        let script = r#"
import sys
from fontTools.ttLib import TTFont
from fontTools.pens.recordingPen import RecordingPen
f = TTFont(sys.argv[1])
gs = f.getGlyphSet()
cs = f['CFF '].cff.topDictIndex[0].CharStrings
order = f.getGlyphOrder()
for g in order[-3:]:
    pen = RecordingPen()
    gs[g].draw(pen)
    c = cs[g]
    c.draw(RecordingPen())
    print(g, c.width, sum(len(args) for op, args in pen.value))
"#;
        let text = fonttools(&built, &format!("{name}-appended-ft.otf"), script);
        let lines: Vec<Vec<&str>> = text.lines().map(|l| l.split_whitespace().collect()).collect();
        assert_eq!(lines.len(), 3, "{text}");
        for (k, (line, g)) in lines.iter().zip(&new).enumerate() {
            if fd_of_glyph(&cff, 0).unwrap().is_none() {
                assert_eq!(line[0], g.name, "{text}");
            }
            // fontTools reports the charstring's width (defaultWidthX when omitted).
            assert_eq!(line[1].parse::<f64>().unwrap(), g.advance as f64, "{name}: glyph {k} width: {text}");
            let points: usize = line[2].parse().unwrap();
            let expected: usize =
                norm(&rounded(&g.outline.path())).0.iter().map(|s| s.iter().map(|(_, p)| p.len()).sum::<usize>()).sum();
            assert!(points >= expected, "{name}: glyph {k}: {points} points drawn, {expected} expected");
        }
    }
}

#[test]
fn append_cid_keyed() {
    assert_append(&cid_font(), "cid");
}

#[test]
fn append_name_keyed() {
    assert_append(&name_keyed_font(), "namekeyed");
}

#[test]
fn name_keyed_rejects_duplicate_names() {
    let font = name_keyed_font();
    let cff = table(&font, CFF);
    let p = BezPath::new();
    let g = |name| NewCffGlyph { name, outline: (&p).into(), advance: 0, fd: None };
    assert!(extend_cff(&cff, &[g("uni597D")]).unwrap_err().to_string().contains("already used"));
    assert!(extend_cff(&cff, &[g("x.1"), g("x.1")]).unwrap_err().to_string().contains("already used"));
    assert!(extend_cff(&cff, &[g("bad name")]).is_err());
    // A standard string that is not yet a glyph name gets its standard SID.
    assert!(extend_cff(&cff, &[g("Agrave")]).is_ok());
}

#[test]
fn cid_keyed_rejects_bad_fd() {
    let cff = table(&cid_font(), CFF);
    let p = BezPath::new();
    let err = extend_cff(&cff, &[NewCffGlyph { name: "", outline: (&p).into(), advance: 0, fd: Some(200) }]).unwrap_err().to_string();
    assert!(err.contains("FD 200"), "{err}");
}

/// More than 16 MB of charstrings: CharStrings INDEX offSize 4, FDArray and Private DICT offsets
/// beyond 2^24 in the Top DICT / Font DICTs.
#[test]
fn large_table() {
    let font = cid_font();
    let cff = table(&font, CFF);
    // A zigzag with steps that need two-byte numbers: ~4 bytes per point.
    let mut big = BezPath::new();
    big.move_to((0.0, 0.0));
    for i in 1..2200 {
        big.line_to(((i % 2) as f64 * 900.0, i as f64 * 0.37));
    }
    big.close_path();
    let n = 2700;
    let glyphs: Vec<NewCffGlyph> =
        (0..n).map(|_| NewCffGlyph { name: "", outline: (&big).into(), advance: 1000, fd: None }).collect();
    let out = extend_cff(&cff, &glyphs).unwrap();
    assert!(out.len() > 17_000_000, "{}", out.len());
    use read_fonts::FontRead;
    use read_fonts::ps::cff::{dict, v1::Cff};
    let parsed = Cff::read(read_fonts::FontData::new(&out)).unwrap();
    let top = parsed.top_dicts().get(0).unwrap();
    let mut cs_offset = 0;
    for entry in dict::entries(top, None) {
        if let Ok(dict::Entry::CharstringsOffset(o)) = entry {
            cs_offset = o;
        }
    }
    assert!(cs_offset > 0);
    assert_eq!(out[cs_offset + 2], 4, "CharStrings offSize");
    let metrics: Vec<(u16, BezPath)> = (0..n).map(|_| (1000, big.clone())).collect();
    let built = append_metrics(&font, out, &metrics);
    let all = outlines(&built, 0);
    let expected = norm(&rounded(&big));
    for g in [all.len() - n, all.len() - 1] {
        assert_eq!(norm(&all[g]), expected, "glyph {g}");
    }
    assert_ots(&built, "large.otf");
}

/// The full Noto Sans CJK SC face (65,535 glyphs): round trip as a standalone OTF.
/// Slow (about a minute with ots and fontTools); run with `--ignored`.
#[test]
#[ignore]
fn round_trip_full_noto_sans_cjk() {
    let path = "/usr/share/fonts/opentype/noto/NotoSansCJK-Regular.ttc";
    let data = std::fs::read(path).unwrap_or_else(|e| panic!("{path}: {e} (apt-get install fonts-noto-cjk)"));
    assert_round_trip(&data, 2, "noto-full");
}

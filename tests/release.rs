//! Release-ready output (issue 15): renaming with `--family-name`, read back by fontTools in
//! every name record and CFF name; the licence warning; an output even when nothing is built.

mod common;

use std::path::Path;

use common::*;

/// Name IDs that carry the family, full, PostScript or unique name.
const FAMILY_IDS: &[u64] = &[1, 3, 4, 6, 16, 17, 18, 20, 21, 25];

/// Every name record (platform, encoding, language, name ID, string) and the CFF names
/// (Name INDEX, FullName, FamilyName, FDArray FontNames), as fontTools reads them.
fn names(path: &Path) -> serde_json::Value {
    let script = r#"
import sys, json
from fontTools.ttLib import TTFont
f = TTFont(sys.argv[1])
recs = [[r.platformID, r.platEncID, r.langID, r.nameID, r.toUnicode()] for r in f['name'].names]
cff = []
if 'CFF ' in f:
    c = f['CFF '].cff
    top = c.topDictIndex[0]
    cff = list(c.fontNames) + [getattr(top, 'FullName', ''), getattr(top, 'FamilyName', '')]
    if hasattr(top, 'FDArray'):
        cff += [fd.FontName for fd in top.FDArray if hasattr(fd, 'FontName')]
print(json.dumps({'records': recs, 'cff': cff}))
"#;
    serde_json::from_slice(&python(script, &[path])).unwrap()
}

/// The strings of the records that carry a name (`FAMILY_IDS`) and the CFF names.
fn name_strings(v: &serde_json::Value) -> Vec<(u64, String)> {
    let mut out: Vec<(u64, String)> = v["records"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| FAMILY_IDS.contains(&r[3].as_u64().unwrap()))
        .map(|r| (r[3].as_u64().unwrap(), r[4].as_str().unwrap().to_string()))
        .collect();
    out.extend(v["cff"].as_array().unwrap().iter().map(|s| (0, s.as_str().unwrap().to_string())));
    out
}

/// Adds to `src` the records a real font has and the fixture lacks: a localized family (0x804)
/// of its own, Macintosh records (Mac Roman, and Simplified Chinese, encoding 25, as LXGW WenKai
/// has), and IDs 18, 20, 21 and 25.
fn with_real_names(src: &Path, dst: &Path, family: &str, localized: &str, ps: &str) {
    let script = r#"
import sys
from fontTools.ttLib import TTFont
src, dst, fam, loc, ps = sys.argv[1:6]
f = TTFont(src)
n = f['name']
n.setName(loc, 1, 3, 1, 0x804)
n.setName(loc, 16, 3, 1, 0x804)
n.setName(loc + ' 斜体', 4, 3, 1, 0x804)
n.setName(fam + ' Oblique', 1, 1, 0, 0)
n.setName(fam + ' Oblique', 4, 1, 0, 0)
n.setName(ps + '-Oblique', 6, 1, 0, 0)
n.setName(fam + ' Oblique', 18, 1, 0, 0)
n.setName(loc, 1, 1, 25, 33)
n.setName(ps + '-Oblique-UniGB-UTF16-H', 20, 3, 1, 0x409)
n.setName(fam, 21, 3, 1, 0x409)
n.setName(ps, 25, 3, 1, 0x409)
f.save(dst)
"#;
    python(script, &[src.as_os_str(), dst.as_os_str(), family.as_ref(), localized.as_ref(), ps.as_ref()]);
}

fn assert_renamed(src: &Path, path: &Path, new: &[&str], old: &[&str], suffix: &str) {
    let v = names(path);
    let strings = name_strings(&v);
    assert!(!strings.is_empty());
    for (id, s) in &strings {
        for o in old {
            assert!(!s.contains(o), "{}: name ID {id} {s:?} still holds {o:?}", path.display());
        }
        // Every name but the subfamily (17: "Oblique", "斜体") says the new one.
        if *id != 17 {
            assert!(new.iter().any(|n| s.contains(n)), "{}: name ID {id} {s:?} holds none of {new:?}", path.display());
            assert!(s.contains(suffix), "{}: name ID {id} {s:?} lacks {suffix:?}", path.display());
        }
    }
    // The copyright and licence are the source's: the OFL asks for them to be kept.
    let notices = |v: &serde_json::Value| -> Vec<serde_json::Value> {
        v["records"].as_array().unwrap().iter().filter(|r| (r[3] == 0 || r[3] == 13) && r[0] == 3).cloned().collect()
    };
    let kept = notices(&v);
    assert!(!kept.is_empty());
    assert_eq!(kept, notices(&names(src)), "{}: copyright and licence as in the source", path.display());
}

#[test]
fn family_name_renames_every_record_and_the_companion() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in.ttf");
    with_real_names(&fixture("SmileySans-subset.ttf"), &input, "Fixture Sans", "夹具黑", "FixtureSans");
    let (main, ext) = (dir.path().join("main.ttf"), dir.path().join("ext.ttf"));
    // The companion alone (without -o it takes everything, here the first 30).
    let o = run(&[input.to_str().unwrap(), "--split-output", ext.to_str().unwrap(), "--max-new", "30", "--family-name", "Grin Sans"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = run(&[input.to_str().unwrap(), "-o", main.to_str().unwrap(), "--max-new", "30", "--family-name", "Grin Sans", "--log", "warn"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    // The Simplified Chinese Macintosh record cannot be written: dropped, said so.
    assert!(stderr.contains("renamed font: 1 'name' records of platform 1, encoding 25"), "{stderr}");
    assert!(!stderr.contains("Open Font License"), "no licence warning once renamed: {stderr}");
    let old = ["Fixture", "夹具黑"];
    assert_renamed(&input, &main, &["Grin Sans", "GrinSans"], &old, "");
    assert_renamed(&input, &ext, &["Grin Sans Ext", "GrinSans-Oblique-Ext", "GrinSans", "Grin Sans"], &old, "");
    for f in [&main, &ext] {
        ots_ok(f).unwrap();
        fonttools_load(f).unwrap();
    }
    // Styles are kept: "Fixture Sans Oblique" → "Grin Sans Oblique", "夹具黑 斜体" → "Grin Sans 斜体".
    let v = names(&main);
    let get = |p: u64, l: u64, id: u64| -> String {
        let r = v["records"].as_array().unwrap().iter().find(|r| r[0] == p && r[2] == l && r[3] == id).unwrap_or_else(|| panic!("record {p} {l} {id}"));
        r[4].as_str().unwrap().to_string()
    };
    assert_eq!(get(3, 0x409, 1), "Grin Sans Oblique");
    assert_eq!(get(3, 0x409, 16), "Grin Sans");
    assert_eq!(get(3, 0x409, 6), "GrinSans-Oblique");
    assert_eq!(get(3, 0x409, 20), "GrinSans-Oblique-UniGB-UTF16-H");
    assert_eq!(get(3, 0x409, 25), "GrinSans");
    assert_eq!(get(3, 0x804, 4), "Grin Sans 斜体");
    assert_eq!(get(1, 0, 1), "Grin Sans Oblique");
    assert_eq!(get(1, 0, 6), "GrinSans-Oblique");
    // The unique ID differs from the source's.
    assert_ne!(get(3, 0x409, 3), names(&input)["records"].as_array().unwrap().iter().find(|r| r[0] == 3 && r[3] == 3).unwrap()[4].as_str().unwrap());
    // The companion's family is the new one with " Ext".
    let e = names(&ext);
    assert!(e["records"].as_array().unwrap().iter().any(|r| r[0] == 3 && r[2] == 0x409 && r[3] == 16 && r[4] == "Grin Sans Ext"), "{e}");
}

/// CFF (CID-keyed): the Name INDEX, FullName, FamilyName and every FDArray FontName are renamed
/// too, in the main output and in the companion.
#[test]
fn family_name_renames_the_cff_names() {
    let dir = tempfile::tempdir().unwrap();
    let (main, ext) = (dir.path().join("main.otf"), dir.path().join("ext.otf"));
    let input = fixture("NotoSansSC-subset.otf");
    let before = names(&input);
    assert!(before["cff"].as_array().unwrap().iter().any(|s| s.as_str().unwrap().starts_with("NotoSansCJKjp-Regular-")), "the fixture's FD names: {before}");
    for out in [["-o", main.to_str().unwrap()], ["--split-output", ext.to_str().unwrap()]] {
        let o = run(&[&[input.to_str().unwrap(), "--max-new", "30", "--family-name", "Hei Plus", "--postscript-name", "HeiPlus"], &out[..]].concat());
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    assert_renamed(&input, &main, &["Hei Plus", "HeiPlus"], &["Noto"], "");
    assert_renamed(&input, &ext, &["Hei Plus", "HeiPlus"], &["Noto"], "Ext");
    let v = names(&main);
    let cff: Vec<&str> = v["cff"].as_array().unwrap().iter().map(|s| s.as_str().unwrap()).collect();
    assert_eq!(&cff[..3], ["HeiPlus-Regular", "Hei Plus", "Hei Plus"]);
    assert!(cff[3..].iter().all(|s| s.starts_with("HeiPlus-Regular-")), "{cff:?}");
    assert_eq!(cff.len(), before["cff"].as_array().unwrap().len());
    for f in [&main, &ext] {
        ots_ok(f).unwrap();
        fonttools_load(f).unwrap();
    }
    // The companion's hhea describes its own glyphs, not the source's widest one (fontbakery's
    // maxadvancewidth FAILed on the Noto Sans CJK SC companion: 3000 in hhea, 1000 in hmtx).
    let data = std::fs::read(&ext).unwrap();
    let f = read_fonts::FontRef::new(&data).unwrap();
    use read_fonts::TableProvider;
    let widest = f.hmtx().unwrap().h_metrics().iter().map(|m| m.advance()).max().unwrap();
    assert_eq!(f.hhea().unwrap().advance_width_max().to_u16(), widest);
    // The name-keyed fixture: the same for its Top DICT.
    let out = dir.path().join("nk.otf");
    let o = run(&[fixture("NotoSansSC-namekeyed-subset.otf").to_str().unwrap(), "-o", out.to_str().unwrap(), "--max-new", "10", "--family-name", "Hei Plus"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_renamed(&fixture("NotoSansSC-namekeyed-subset.otf"), &out, &["Hei Plus", "HeiPlus"], &["Noto"], "");
    ots_ok(&out).unwrap();
}

/// Without `--family-name`, an OFL font's completion warns that the output must be renamed to
/// be distributed; bad names are usage errors that write nothing.
#[test]
fn licence_warning_and_bad_names() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.ttf");
    let input = fixture("LXGWWenKai-subset.ttf");
    let o = run(&[input.to_str().unwrap(), "-o", out.to_str().unwrap(), "--max-new", "5"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(stderr.contains("warning: the font is under the SIL Open Font License") && stderr.contains("--family-name"), "{stderr}");
    // Without the name records the output keeps the source's table byte for byte.
    let (a, b) = (std::fs::read(&input).unwrap(), std::fs::read(&out).unwrap());
    let table = |d: &[u8]| read_fonts::FontRef::new(d).unwrap().table_data(read_fonts::types::Tag::new(b"name")).unwrap().as_bytes().to_vec();
    assert_eq!(table(&a), table(&b));
    std::fs::remove_file(&out).unwrap();
    for args in [vec!["--family-name", "文楷"], vec!["--family-name", "Kai", "--postscript-name", "Kai Plus"], vec!["--family-name", " "], vec!["--postscript-name", "X"]] {
        let mut all = vec![input.to_str().unwrap(), "-o", out.to_str().unwrap()];
        all.extend(args.iter().copied());
        let o = run(&all);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.lines().filter(|l| l.starts_with("error")).count(), 1, "{args:?}: {stderr}");
        assert!(!out.exists(), "{args:?}");
    }
    // A Chinese family with an ASCII PostScript name is fine.
    let o = run(&[input.to_str().unwrap(), "-o", out.to_str().unwrap(), "--max-new", "5", "--family-name", "文楷加", "--postscript-name", "WenKaiPlus"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_renamed(&input, &out, &["文楷加", "WenKaiPlus"], &["Fixture"], "");
    let v = names(&out);
    assert!(v["cff"].as_array().unwrap().is_empty());
}

/// The code points the font maps to a glyph with an outline, as fontTools reads them.
fn inked_cmap(path: &Path) -> std::collections::BTreeSet<u32> {
    let script = r#"
import sys, json
from fontTools.ttLib import TTFont
from fontTools.pens.boundsPen import BoundsPen
f = TTFont(sys.argv[1])
gs = f.getGlyphSet()
out = []
for cp, name in f.getBestCmap().items():
    pen = BoundsPen(gs)
    gs[name].draw(pen)
    if pen.bounds is not None:
        out.append(cp)
print(json.dumps(out))
"#;
    serde_json::from_slice(&python(script, &[path])).unwrap()
}

/// `plan --standard` counts, checked against counts made another way: the list read from
/// data/standards/ here, the font's characters by fontTools, and what `--standard` completion
/// really adds (fontTools on the output).
#[test]
fn standard_coverage_matches_an_independent_count() {
    let dir = tempfile::tempdir().unwrap();
    let input = fixture("LXGWWenKai-subset.ttf");
    let list = dir.path().join("list.tsv");
    let o = run(&["plan", input.to_str().unwrap(), "--standard", "tgh-1,gb2312", "--json", "--list", list.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let have = inked_cmap(&input);
    let (out, report) = (dir.path().join("out.ttf"), dir.path().join("r.json"));
    let o = run(&[input.to_str().unwrap(), "--standard", "tgh-1", "-o", out.to_str().unwrap(), "--report", report.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let added: std::collections::BTreeSet<u32> = inked_cmap(&out).difference(&have).copied().collect();
    // Planned, composed, and left out as unreadable (a speck, parts on each other).
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    let unreadable: std::collections::BTreeSet<u32> = r["skipped"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|s| s["reason"].as_str().is_some_and(|w| w.contains("too small to read") || w.contains("on each other")))
        .map(|s| s["char"].as_str().unwrap().chars().next().unwrap() as u32)
        .collect();
    assert!(added.is_disjoint(&unreadable));
    let list_text = std::fs::read_to_string(&list).unwrap();
    for (k, id) in ["tgh-1", "gb2312"].iter().enumerate() {
        let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("data/standards").join(format!("{id}.txt"))).unwrap();
        let chars: std::collections::BTreeSet<u32> = text.lines().filter(|l| !l.starts_with('#')).flat_map(|l| l.chars()).map(|c| c as u32).collect();
        let cov = &v["standards"][k];
        assert_eq!(cov["id"], *id);
        assert_eq!(cov["total"].as_u64().unwrap() as usize, chars.len(), "{id}");
        assert_eq!(cov["in_font"].as_u64().unwrap() as usize, chars.intersection(&have).count(), "{id}");
        let blocked: u64 = cov["blocked"].as_object().unwrap().values().map(|n| n.as_u64().unwrap()).sum();
        let (built, budget) = (cov["built"].as_u64().unwrap(), cov["budget"].as_u64().unwrap());
        assert_eq!(cov["in_font"].as_u64().unwrap() + built + budget + blocked, chars.len() as u64, "{id}: every character counted once");
        // The list has one line per character, with the same counts.
        let lines: Vec<&str> = list_text.lines().filter(|l| l.starts_with(&format!("{id}\t"))).collect();
        assert_eq!(lines.len(), chars.len(), "{id}");
        assert_eq!(lines.iter().filter(|l| l.split('\t').nth(3) == Some("built")).count() as u64, built, "{id}");
        assert!(lines.iter().all(|l| l.split('\t').count() == 5), "{id}");
        if *id == "tgh-1" {
            // What completion restricted to the standard adds of it is what the plan counted, but
            // for what composition leaves out as unreadable (and the other characters it adds are
            // parts those need, e.g. 则 for 侧).
            assert!(built > 100, "{id}: {built}");
            assert_eq!(added.intersection(&chars).count() as u64 + unreadable.intersection(&chars).count() as u64, built, "{id}");
            assert!(unreadable.intersection(&chars).count() < 20, "{id}");
            assert!(added.difference(&chars).count() < added.len() / 4, "{id}: {} of {} added are not in it", added.difference(&chars).count(), added.len());
        }
    }
    let o = run(&["plan", input.to_str().unwrap(), "--standard", "gb9999"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("unknown standard 'gb9999'"));
}

/// A font with glyph names keeps them: post format 2 names at most 65,277 glyphs besides the
/// standard names, so a font near 65,535 glyphs is completed up to there (the rest is left out,
/// as over the budget) and written with its names; `--drop-glyph-names` uses every glyph id and
/// writes format 3.
#[test]
fn glyph_names_are_kept_unless_dropped() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("crowded.ttf");
    // The fixture padded with empty named glyphs to 64,900: room for 635 glyph ids, for fewer names.
    let script = r#"
import sys
from fontTools.ttLib import TTFont
from fontTools.ttLib.tables._g_l_y_f import Glyph
f = TTFont(sys.argv[1])
order = f.getGlyphOrder()
extra = ['pad%05d' % i for i in range(64900 - len(order))]
for n in extra:
    f['glyf'].glyphs[n] = Glyph()
    f['hmtx'].metrics[n] = (0, 0)
    if 'vmtx' in f:
        f['vmtx'].metrics[n] = (0, 0)
f.setGlyphOrder(order + extra)
f['glyf'].glyphOrder = order + extra
f['maxp'].numGlyphs = 64900
f['post'].formatType = 2.0
f.save(sys.argv[2])
"#;
    python(script, &[fixture("LXGWWenKai-subset.ttf"), input.clone()]);
    let plan = |extra: &[&str]| -> serde_json::Value {
        let o = run(&[&["plan", input.to_str().unwrap(), "--json", "--no-rebuild-test"], extra].concat());
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let (kept, dropped) = (plan(&[]), plan(&["--drop-glyph-names"]));
    assert_eq!(kept["summary"]["budget"], 635);
    // 65,277 custom names in all; the font has 64,900 minus its standard-named glyphs.
    let new_kept = kept["summary"]["new_chars"].as_u64().unwrap();
    assert!((300..635).contains(&new_kept), "{kept}");
    assert_eq!(dropped["summary"]["new_chars"], 635);
    for (args, format) in [(vec![], 2.0), (vec!["--drop-glyph-names"], 3.0)] {
        let out = dir.path().join(format!("out{}.ttf", args.len()));
        let o = run(&[&[input.to_str().unwrap(), "-o", out.to_str().unwrap(), "--no-rebuild-test", "--no-check", "--placer", "geometric"], &args[..]].concat());
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{stderr}");
        ots_ok(&out).unwrap();
        let script = "import sys\nfrom fontTools.ttLib import TTFont\nf=TTFont(sys.argv[1])\nprint(f['post'].formatType, f['maxp'].numGlyphs, f.getGlyphOrder()[-1])\n";
        let line = String::from_utf8_lossy(&python(script, &[&out])).to_string();
        let fields: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(fields[0].parse::<f64>().unwrap(), format, "{line}");
        if format == 2.0 {
            assert_eq!(fields[1].parse::<u64>().unwrap(), 64900 + new_kept, "{line}");
            assert!(fields[2].starts_with("uni"), "the new glyphs are named: {line}");
            assert!(stderr.contains("glyph names: post format 2 can name"), "{stderr}");
        } else {
            assert_eq!(fields[1], "65535", "{line}");
        }
    }
}

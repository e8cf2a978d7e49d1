#!/usr/bin/env python3
"""Make the variable test fonts: one glyf + gvar Noto Sans SC from the npm package's web subsets.

`@fontsource-variable/noto-sans-sc` (npm, OFL-1.1, Google's Noto Sans SC [wght]) ships one variable
font cut into 101 WOFF2 subsets for the web: each has its own glyph order, `gvar`, `HVAR`
(implicit glyph-indexed advance deltas, one region) and `cmap`, and the same `fvar` (wght 100–900,
default 100), `avar`, `STAT`, `head`, `hhea`, `OS/2`, `vhea`. This script merges every subset's
ideograph glyphs back into one font:

- glyph order: .notdef, space, then every ideograph of any subset in code point order, named
  `uniXXXX` / `uXXXXX`; each glyph's `glyf` outline, `gvar` variations (all points, phantom
  points included, as stored), `hmtx` and `vmtx` metrics taken from the subset that has it;
- `HVAR` rebuilt glyph-indexed over the new order with each glyph's advance delta set from its
  subset (the region list is the same in every subset: checked);
- one `cmap` (formats 4 and 12); `GSUB`, `GPOS` and `BASE` are dropped (their lookups name each
  subset's own glyph ids; the ideographs' vertical forms and locl substitutions are not needed
  here); every other table from the subset that holds the first ideograph.

Outputs (from the repository root):

    python3 scripts/make_variable.py [--package DIR]
        work-data/NotoSansSC-VF.ttf                the merged font (about 12,300 ideographs; not committed)
        fonts-fixtures/NotoSansSC-VF-subset.ttf    the fixture: make_fixtures.CHARS (305 ideographs)

Without --package the script runs `npm pack @fontsource-variable/noto-sans-sc@5.3.1` in a
temporary folder (needs npm and the npm registry). Needs fontTools and brotli (pip).
"""
import argparse
import glob
import os
import subprocess
import sys
import tarfile
import tempfile

from fontTools import subset
from fontTools.ttLib import TTFont, newTable
from fontTools.ttLib.tables import otTables as ot

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "scripts"))
PACKAGE = "@fontsource-variable/noto-sans-sc@5.3.1"


def ideograph(cp):
    return 0x3400 <= cp <= 0x9FFF or 0xF900 <= cp <= 0xFAFF or 0x20000 <= cp <= 0x3FFFF


def glyph_name(cp):
    return f"uni{cp:04X}" if cp <= 0xFFFF else f"u{cp:05X}"


def fetch(tmp):
    subprocess.run(["npm", "pack", "--silent", PACKAGE], cwd=tmp, check=True, stdout=subprocess.DEVNULL)
    tgz = glob.glob(os.path.join(tmp, "*.tgz"))[0]
    with tarfile.open(tgz) as t:
        t.extractall(tmp, filter="data")
    return os.path.join(tmp, "package")


def regions(font):
    rl = font["HVAR"].table.VarStore.VarRegionList
    return [tuple((r.StartCoord, r.PeakCoord, r.EndCoord) for r in reg.VarRegionAxis) for reg in rl.Region]


def merge(package):
    paths = sorted(glob.glob(os.path.join(package, "files", "*-wght-normal.woff2")))
    if not paths:
        sys.exit(f"{package}: no *-wght-normal.woff2 files")
    owner = {}  # code point -> (font, glyph name)
    fonts = []
    for p in paths:
        f = TTFont(p)
        f.flavor = None
        cmap = f.getBestCmap()
        ide = {cp: g for cp, g in cmap.items() if ideograph(cp)}
        if not ide:
            continue
        fonts.append(f)
        for cp, g in ide.items():
            owner.setdefault(cp, (f, g))
    base = min(fonts, key=lambda f: min(cp for cp in f.getBestCmap() if ideograph(cp)))
    reg = regions(base)
    for f in fonts:
        if regions(f) != reg:
            sys.exit("the subsets' HVAR region lists differ: cannot merge")
    order = [".notdef", "space"]
    cps = sorted(owner)
    order += [glyph_name(cp) for cp in cps]
    glyphs, hm, vm, gv, adv = {}, {}, {}, {}, {}
    for name, src in ((".notdef", (base, ".notdef")), ("space", (base, "space"))):
        f, g = src
        glyphs[name] = f["glyf"][g]
        hm[name] = f["hmtx"][g]
        vm[name] = f["vmtx"][g]
        gv[name] = f["gvar"].variations.get(g, [])
        adv[name] = (f, g)
    for cp, name in zip(cps, order[2:]):
        f, g = owner[cp]
        glyph = f["glyf"][g]
        if glyph.isComposite():
            sys.exit(f"U+{cp:04X}: composite glyph in a subset (not handled)")
        glyphs[name] = glyph
        hm[name] = f["hmtx"][g]
        vm[name] = f["vmtx"][g]
        gv[name] = f["gvar"].variations.get(g, [])
        adv[name] = (f, g)
    # HVAR: one VarData, glyph-indexed (no mapping), each glyph's delta set copied.
    items = []
    for name in order:
        f, g = adv[name]
        fvs = f["HVAR"].table.VarStore
        m = f["HVAR"].table.AdvWidthMap
        idx = m.mapping[g] if m else f.getGlyphID(g)
        outer, inner = (idx >> 16, idx & 0xFFFF) if m else (0, idx)
        vd = fvs.VarData[outer]
        row = vd.Item[inner]
        items.append([row[vd.VarRegionIndex.index(r)] if r in vd.VarRegionIndex else 0 for r in range(len(reg))])
    out = base
    for tag in ("GSUB", "GPOS", "BASE"):
        if tag in out:
            del out[tag]
    out.setGlyphOrder(order)
    out["glyf"].glyphs = glyphs
    out["glyf"].glyphOrder = order
    out["hmtx"].metrics = hm
    out["vmtx"].metrics = vm
    out["gvar"].variations = gv
    vs = out["HVAR"].table.VarStore
    vd = ot.VarData()
    vd.VarRegionIndex = list(range(len(reg)))
    vd.VarRegionCount = len(reg)
    vd.Item = items
    vd.ItemCount = len(items)
    vd.calculateNumShorts()
    vs.VarData = [vd]
    vs.VarDataCount = 1
    out["HVAR"].table.AdvWidthMap = None
    cmap = newTable("cmap")
    cmap.tableVersion = 0
    from fontTools.ttLib.tables._c_m_a_p import cmap_classes
    mapping = {0x20: "space", **{cp: n for cp, n in zip(cps, order[2:])}}
    t4 = cmap_classes[4](4)
    t4.platformID, t4.platEncID, t4.language = 3, 1, 0
    t4.cmap = {cp: n for cp, n in mapping.items() if cp <= 0xFFFF}
    t12 = cmap_classes[12](12)
    t12.platformID, t12.platEncID, t12.language = 3, 10, 0
    t12.cmap = dict(mapping)
    cmap.tables = [t4, t12]
    out["cmap"] = cmap
    out["post"].formatType = 2.0
    out["post"].extraNames = []
    out["post"].mapping = {}
    out["maxp"].numGlyphs = len(order)
    return out, len(cps)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--package", help="an unpacked @fontsource-variable/noto-sans-sc package (default: npm pack)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        package = args.package or fetch(tmp)
        font, n = merge(package)
        os.makedirs(os.path.join(ROOT, "work-data"), exist_ok=True)
        merged = os.path.join(ROOT, "work-data", "NotoSansSC-VF.ttf")
        font.save(merged)
    print(f"{merged}: {n} ideographs, {len(font.getGlyphOrder())} glyphs")
    from make_fixtures import CHARS
    opts = subset.Options()
    opts.glyph_names = True
    opts.notdef_outline = True
    opts.name_IDs = ["*"]
    opts.name_languages = ["*"]
    opts.recalc_timestamp = False
    opts.layout_features = []
    f = TTFont(merged)
    s = subset.Subsetter(opts)
    s.populate(unicodes=[0x20] + [ord(c) for c in CHARS])
    s.subset(f)
    fixture = os.path.join(ROOT, "fonts-fixtures", "NotoSansSC-VF-subset.ttf")
    f.save(fixture)
    print(f"{fixture}: {len(f.getBestCmap())} characters, {len(f.getGlyphOrder())} glyphs, {os.path.getsize(fixture):,} bytes")


if __name__ == "__main__":
    main()

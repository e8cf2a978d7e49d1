#!/usr/bin/env python3
"""Makes a synthetic oblique of a CJK face: a development font for slant-aware placement.

The ideographs (URO and Extension A) and ASCII of one face, every outline sheared by ANGLE
degrees (x += tan(angle) * y, as an oblique design slants its strokes), post.italicAngle and the
hhea caret slope set as an oblique font sets them. Used to decide how parts are placed in an
oblique font on a font that is not an acceptance font (docs/results.md, "Oblique fonts").

    python3 scripts/make_oblique.py /usr/share/fonts/opentype/noto/NotoSerifCJK-Regular.ttc \
        --index 2 --angle 10 -o work-data/fonts/NotoSerifSC-Oblique10.otf
"""
import argparse
import math

from fontTools import subset
from fontTools.pens.t2CharStringPen import T2CharStringPen
from fontTools.pens.transformPen import TransformPen
from fontTools.ttLib import TTFont

ap = argparse.ArgumentParser()
ap.add_argument("font")
ap.add_argument("--index", type=int, default=0)
ap.add_argument("--angle", type=float, default=10.0)
ap.add_argument("-o", "--output", required=True)
a = ap.parse_args()

f = TTFont(a.font, fontNumber=a.index)
unicodes = list(range(0x20, 0x7F)) + list(range(0x3400, 0x4DC0)) + list(range(0x4E00, 0xA000))
opts = subset.Options()
opts.layout_features = []
opts.name_IDs = ["*"]
opts.notdef_outline = True
s = subset.Subsetter(opts)
s.populate(unicodes=unicodes)
s.subset(f)

k = math.tan(math.radians(a.angle))
shear = (1, 0, k, 1, 0, 0)
if "CFF " in f:
    cff = f["CFF "].cff
    top = cff.topDictIndex[0]
    cs = top.CharStrings
    gs = f.getGlyphSet()
    for name in f.getGlyphOrder():
        width = f["hmtx"][name][0]
        private = cs[name].private
        pen = T2CharStringPen(width, gs)
        gs[name].draw(TransformPen(pen, shear))
        new = pen.getCharString(private=private, globalSubrs=cff.GlobalSubrs)
        cs[name] = new
    top.ItalicAngle = -a.angle
else:
    from fontTools.pens.ttGlyphPen import TTGlyphPen
    gs = f.getGlyphSet()
    glyf = f["glyf"]
    new = {}
    for name in f.getGlyphOrder():
        pen = TTGlyphPen(gs)
        gs[name].draw(TransformPen(pen, shear))
        new[name] = pen.glyph()
    for name, g in new.items():
        glyf[name] = g
        # The left side bearing is the glyph's xMin, which the shear moved (TrueType rasterisers
        # place the outline by it).
        g.recalcBounds(glyf)
        f["hmtx"][name] = (f["hmtx"][name][0], getattr(g, "xMin", 0))
f["post"].italicAngle = -a.angle
f["hhea"].caretSlopeRise = 1000
f["hhea"].caretSlopeRun = round(1000 * k)
f.save(a.output)
print(f"{a.output}: {len(f.getGlyphOrder())} glyphs, sheared by {a.angle} degrees (k = {k:.4f})")

"""Convert a CID-keyed CFF subset whose ideographs share one FD into a name-keyed CFF font.

Glyphs of that FD keep their charstrings (and the FD's local subroutines); the others are redrawn
with T2CharStringPen against the new Private DICT. Adds a small custom Encoding."""
import sys
from fontTools.ttLib import TTFont
from fontTools.pens.t2CharStringPen import T2CharStringPen
from fontTools.misc.psCharStrings import T2CharString

src, dst = sys.argv[1], sys.argv[2]
f = TTFont(src)
cff = f['CFF '].cff
td = cff.topDictIndex[0]
cs = td.CharStrings
order = f.getGlyphOrder()
sels = {g: cs.getItemAndSelector(g)[1] for g in order}
keep_fd = max(set(sels.values()), key=lambda s: list(sels.values()).count(s))
priv = td.FDArray[keep_fd].Private
gs = f.getGlyphSet()
hmtx = f['hmtx']
new_cs = {}
for g in order:
    c, sel = cs.getItemAndSelector(g)
    if sel == keep_fd:
        c.decompile()
        new_cs[g] = c
    else:
        pen = T2CharStringPen(hmtx[g][0], gs)
        gs[g].draw(pen)
        t = pen.getCharString(private=priv, globalSubrs=td.GlobalSubrs)
        new_cs[g] = t
    new_cs[g].private = priv
# names from cmap
cmap = f.getBestCmap()
rename = {}
for u, g in cmap.items():
    if g not in rename:
        rename[g] = 'uni%04X' % u if u <= 0xFFFF else 'u%05X' % u
rename['.notdef'] = '.notdef'
new_order = [rename.get(g, g) for g in order]
# Rebuild Top DICT as name-keyed.
for k in ['ROS', 'CIDFontVersion', 'CIDFontRevision', 'CIDFontType', 'CIDCount', 'UIDBase', 'FDArray', 'FDSelect']:
    if k in td.rawDict:
        del td.rawDict[k]
    if hasattr(td, k):
        delattr(td, k)
td.Private = priv
td.charset = new_order
from fontTools.cffLib import CharStrings
csd = CharStrings(None, None, td.GlobalSubrs, priv, None, None)
for g, n in zip(order, new_order):
    csd[n] = new_cs[g]
td.CharStrings = csd
enc = ['.notdef'] * 256
for n in new_order:
    if n.startswith('uni00'):
        enc[int(n[3:], 16)] = n
td.Encoding = enc
name = cff.fontNames[0]
f.setGlyphOrder(new_order)
# rename in other tables by round-tripping through XML-free API
for tag in ['hmtx', 'vmtx']:
    if tag in f:
        t = f[tag]
        t.metrics = {rename.get(g, g): v for g, v in t.metrics.items()}
if 'VORG' in f:
    v = f['VORG']
    v.VOriginRecords = {rename.get(g, g): y for g, y in v.VOriginRecords.items()}
c = f['cmap']
for st in c.tables:
    st.cmap = {u: rename.get(g, g) for u, g in st.cmap.items()}
for tag in ['GSUB', 'GPOS', 'GDEF', 'BASE']:
    if tag in f:
        del f[tag]
f['post'].formatType = 3.0
f.save(dst)
g = TTFont(dst)
td2 = g['CFF '].cff.topDictIndex[0]
print(g.getGlyphOrder(), hasattr(td2, 'ROS'), td2.Private.rawDict, td2.rawDict.get('Encoding'))

#!/usr/bin/env python3
"""Makes the hostile-input corpus in fonts-fixtures/hostile/ (see its README.md).

Every case is derived from the committed fixtures: two tiny bases are subset from them with
fontTools (a TrueType face from SmileySans-subset.ttf, a CID-keyed CFF face from
NotoSansSC-subset.otf, 11 ideographs each), then broken by patching bytes. The output is
deterministic (no timestamps are recalculated), so re-running this script changes nothing.

    python3 scripts/make_hostile.py          # from the repository root

tests/hostile.rs runs the CLI on every file listed in fonts-fixtures/hostile/cases.tsv.
"""

import io
import os
import struct
import sys

from fontTools import subset
from fontTools.ttLib import TTFont, newTable
from fontTools.ttLib.tables._c_m_a_p import cmap_format_12

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FIX = os.path.join(ROOT, "fonts-fixtures")
OUT = os.path.join(FIX, "hostile")
CHARS = "女子口木日月亻氵又寸土"


# --------------------------------------------------------------------------------------------
# sfnt helpers: a font as an ordered list of (tag, bytes), written back with correct checksums.


def read_sfnt(data, offset=0):
    _version, num = struct.unpack(">IH", data[offset:offset + 6])
    tables = []
    for i in range(num):
        tag, _cs, off, length = struct.unpack(">4sIII", data[offset + 12 + 16 * i:offset + 28 + 16 * i])
        tables.append((tag.decode("latin-1"), data[off:off + length]))
    return data[offset:offset + 4], tables


def checksum(b):
    b = b + b"\0" * (-len(b) % 4)
    return sum(struct.unpack(">%dI" % (len(b) // 4), b)) & 0xFFFFFFFF


def write_sfnt(version, tables):
    tables = sorted(tables, key=lambda t: t[0])
    num = len(tables)
    es = max(k for k in range(16) if 2 ** k <= num) if num else 0
    head = version + struct.pack(">HHHH", num, 16 * 2 ** es, es, num * 16 - 16 * 2 ** es)
    off = 12 + 16 * num
    recs, body = b"", b""
    for tag, data in tables:
        if tag == "head" and len(data) >= 12:
            data = data[:8] + b"\0\0\0\0" + data[12:]
        recs += struct.pack(">4sIII", tag.encode("latin-1"), checksum(data), off + len(body), len(data))
        body += data + b"\0" * (-len(data) % 4)
    out = bytearray(head + recs + body)
    # head.checkSumAdjustment
    for i, (tag, data) in enumerate(tables):
        if tag == "head" and len(data) >= 12:
            hoff = struct.unpack(">I", out[12 + 16 * i + 8:12 + 16 * i + 12])[0]
            adj = (0xB1B0AFBA - checksum(bytes(out))) & 0xFFFFFFFF
            out[hoff + 8:hoff + 12] = struct.pack(">I", adj)
    return bytes(out)


def dir_record(data, tag):
    """(index of the record, offset, length) of a table in the directory of a plain sfnt."""
    num = struct.unpack(">H", data[4:6])[0]
    for i in range(num):
        t, _cs, off, length = struct.unpack(">4sIII", data[12 + 16 * i:28 + 16 * i])
        if t == tag.encode("latin-1"):
            return i, off, length
    raise KeyError(tag)


def patch_record(data, tag, offset=None, length=None):
    data = bytearray(data)
    i, off, ln = dir_record(data, tag)
    at = 12 + 16 * i
    if offset is not None:
        data[at + 8:at + 12] = struct.pack(">I", offset & 0xFFFFFFFF)
    if length is not None:
        data[at + 12:at + 16] = struct.pack(">I", length & 0xFFFFFFFF)
    return bytes(data)


def patch_table(base, tag, fn):
    """Rewrites the font with table `tag` replaced by fn(bytes) (None drops it)."""
    version, tables = read_sfnt(base)
    out = []
    for t, d in tables:
        if t == tag:
            d = fn(bytearray(d))
            if d is None:
                continue
        out.append((t, bytes(d)))
    return write_sfnt(version, out)


def add_table(base, tag, data):
    version, tables = read_sfnt(base)
    return write_sfnt(version, tables + [(tag, data)])


def put(b, off, fmt, *v):
    b[off:off + struct.calcsize(fmt)] = struct.pack(fmt, *v)
    return b


def table(base, tag):
    return dict(read_sfnt(base)[1])[tag]


# --------------------------------------------------------------------------------------------
# glyf helpers


def glyf_glyphs(base):
    t = dict(read_sfnt(base)[1])
    long_loca = struct.unpack(">h", t["head"][50:52])[0] == 1
    n = struct.unpack(">H", t["maxp"][4:6])[0]
    loca = t["loca"]
    if long_loca:
        offs = struct.unpack(">%dI" % (n + 1), loca[:4 * (n + 1)])
    else:
        offs = [2 * o for o in struct.unpack(">%dH" % (n + 1), loca[:2 * (n + 1)])]
    return [t["glyf"][offs[i]:offs[i + 1]] for i in range(n)]


def set_glyphs(base, glyphs):
    """Rebuilds glyf/loca (long format) from a list of glyph byte strings."""
    data, offs = b"", [0]
    for g in glyphs:
        data += g + b"\0" * (-len(g) % 4)
        offs.append(len(data))
    version, tables = read_sfnt(base)
    out = []
    for t, d in tables:
        if t == "glyf":
            d = data
        elif t == "loca":
            d = struct.pack(">%dI" % len(offs), *offs)
        elif t == "head":
            d = bytes(put(bytearray(d), 50, ">h", 1))
        out.append((t, d))
    return write_sfnt(version, out)


def composite(refs):
    """A composite glyph (bbox 0,0,1000,1000) referencing `refs`, each at offset (0, 0)."""
    g = struct.pack(">hhhhh", -1, 0, 0, 1000, 1000)
    for k, gid in enumerate(refs):
        flags = 0x0003 | (0x0020 if k + 1 < len(refs) else 0)  # ARG_1_AND_2_ARE_WORDS | ARGS_ARE_XY_VALUES | MORE_COMPONENTS
        g += struct.pack(">HHhh", flags, gid, 0, 0)
    return g


def gid_of(font_bytes, ch):
    f = TTFont(io.BytesIO(font_bytes))
    return f.getGlyphID(f.getBestCmap()[ord(ch)])


# --------------------------------------------------------------------------------------------
# cmap helpers: the bases have one format 4 subtable (3, 1) [+ (0, 3)], we locate it by records.


def cmap_subtables(cmap):
    n = struct.unpack(">H", cmap[2:4])[0]
    recs = []
    for i in range(n):
        pid, eid, off = struct.unpack(">HHI", cmap[4 + 8 * i:12 + 8 * i])
        recs.append((i, pid, eid, off, struct.unpack(">H", cmap[off:off + 2])[0]))
    return recs


def make_bases():
    def sub(src, chars):
        opts = subset.Options()
        opts.glyph_names = True
        opts.notdef_outline = True
        opts.name_IDs = ["*"]
        opts.recalc_timestamp = False
        f = TTFont(src, recalcTimestamp=False)
        s = subset.Subsetter(opts)
        s.populate(text=chars)
        s.subset(f)
        b = io.BytesIO()
        f.save(b)
        return b.getvalue()

    tt = sub(os.path.join(FIX, "SmileySans-subset.ttf"), CHARS)
    cff = sub(os.path.join(FIX, "NotoSansSC-subset.otf"), CHARS)
    return tt, cff


def cases(tt, cff):
    """(file name, bytes, extra CLI args, expectation, what it tests)."""
    out = []

    def case(name, data, what, expect="error", args=""):
        out.append((name, data, args, expect, what))

    case("base.ttf", tt, "the intact TrueType base (control: completes, output passes ots-sanitize)", "ok")
    case("base.otf", cff, "the intact CID-keyed CFF base (control: completes, output passes ots-sanitize)", "ok")

    # Truncations.
    case("empty.ttf", b"", "empty file")
    case("trunc-4.ttf", tt[:4], "4 bytes: sfnt version only")
    case("trunc-directory.ttf", tt[:12 + 16 * 3 + 5], "cut inside the table directory")
    _, goff, glen = dir_record(tt, "glyf")
    case("trunc-glyf.ttf", tt[:goff + glen // 2], "cut in the middle of 'glyf' (later tables past EOF)")
    case("trunc-half.ttf", tt[:len(tt) // 2], "cut at half the file")
    last = max(dir_record(tt, t)[1:] for t, _ in read_sfnt(tt)[1])
    case("trunc-last-table.ttf", tt[:sum(last) - 1], "last byte of the last table missing (1 byte past EOF)")
    case("trunc-padding.ttf", tt[:-1] if len(tt) > sum(last) else tt + b"\0", "last padding byte missing (or one extra byte): harmless, completes", "ok")
    _, coff, clen = dir_record(cff, "CFF ")
    case("trunc-cff.otf", cff[:coff + clen // 2], "cut in the middle of 'CFF '")
    case("trunc-cff-header.otf", cff[:coff + 3], "cut 3 bytes into 'CFF '")

    # Table directory: offsets / lengths past EOF.
    case("dir-glyf-offset.ttf", patch_record(tt, "glyf", offset=len(tt) + 4096), "'glyf' record offset past EOF")
    case("dir-loca-length.ttf", patch_record(tt, "loca", length=0xFFFFFFF0), "'loca' record length 0xFFFFFFF0")
    case("dir-hmtx-wrap.ttf", patch_record(tt, "hmtx", offset=0xFFFFFFF0, length=0x40), "'hmtx' offset + length wraps around 2^32")
    case("dir-cff-length.otf", patch_record(cff, "CFF ", length=len(cff) * 4), "'CFF ' record length past EOF")
    case("dir-numtables.ttf", bytes(put(bytearray(tt), 4, ">H", 0xFFFF)), "numTables 65535 (directory past EOF)")

    # cmap.
    def cmap_patch(fn):
        return patch_table(tt, "cmap", fn)

    def f4(cm):
        return next(r for r in cmap_subtables(cm) if r[4] == 4)

    def bad_sub_offset(cm):
        for i, *_ in cmap_subtables(cm):
            put(cm, 4 + 8 * i + 4, ">I", 0xFFFFFF00)
        return cm

    case("cmap-subtable-offset.ttf", cmap_patch(bad_sub_offset), "every cmap encoding record points past the table")

    def segcount(v):
        def fn(cm):
            return put(cm, f4(cm)[3] + 6, ">H", v)
        return fn

    case("cmap-f4-segcount-huge.ttf", cmap_patch(segcount(0xFFFE)), "format 4 segCountX2 65534 (arrays past the table)")
    case("cmap-f4-segcount-zero.ttf", cmap_patch(segcount(0)), "format 4 segCountX2 0")
    case("cmap-f4-segcount-odd.ttf", cmap_patch(segcount(7)), "format 4 odd segCountX2")

    def f4_length(cm):
        return put(cm, f4(cm)[3] + 2, ">H", 0xFFFF)

    case("cmap-f4-length.ttf", cmap_patch(f4_length), "format 4 subtable length past the table (the length is not needed: completes, the cmap is rebuilt)", "ok")

    def gid_delta(cm):
        # idDelta of every segment += 30000: every code point maps to a glyph id >= numGlyphs.
        off = f4(cm)[3]
        seg = struct.unpack(">H", cm[off + 6:off + 8])[0] // 2
        d = off + 14 + 2 * seg + 2 + 2 * seg
        for k in range(seg - 1):  # keep the 0xFFFF sentinel segment
            v = struct.unpack(">h", cm[d + 2 * k:d + 2 * k + 2])[0]
            put(cm, d + 2 * k, ">H", (v + 30000) & 0xFFFF)
        ro = d + 2 * seg
        for k in range(seg - 1):
            put(cm, ro + 2 * k, ">H", 0)  # idRangeOffset 0: idDelta applies
        return cm

    case("cmap-gid-out-of-range.ttf", cmap_patch(gid_delta), "every mapping points to a glyph id >= numGlyphs (nothing usable)")

    f = TTFont(io.BytesIO(tt), recalcTimestamp=False)
    t12 = cmap_format_12(12)
    t12.platformID, t12.platEncID, t12.format, t12.reserved, t12.language = 3, 10, 12, 0, 0
    t12.cmap = dict(f.getBestCmap())
    f["cmap"].tables = [t12]
    b = io.BytesIO()
    f.save(b)
    tt12 = b.getvalue()

    def ngroups(cm):
        return put(cm, cmap_subtables(cm)[0][3] + 12, ">I", 0xFFFFFFFF)

    case("cmap-f12-ngroups.ttf", patch_table(tt12, "cmap", ngroups), "format 12 only, numGroups 2^32-1")

    # Huge counts.
    def num_glyphs(v):
        return patch_table(tt, "maxp", lambda m: put(m, 4, ">H", v))

    case("maxp-65535.ttf", num_glyphs(0xFFFF), "numGlyphs 65535 with loca/hmtx for 24 glyphs")
    case("maxp-65000.ttf", num_glyphs(65000), "numGlyphs 65000 with loca/hmtx for 24 glyphs (budget left)")
    case("maxp-65535.otf", patch_table(cff, "maxp", lambda m: put(m, 4, ">H", 0xFFFF)), "CFF font, numGlyphs 65535, CharStrings INDEX much shorter")
    case("maxp-component-depth.ttf", patch_table(tt, "maxp", lambda m: put(m, 30, ">H", 0xFFFF)), "maxComponentDepth 65535 (new composites on new composites: depth overflowed u16, found by the mutation test)", "ok")
    case("hhea-hmetrics-huge.ttf", patch_table(tt, "hhea", lambda h: put(h, 34, ">H", 0xFFFF)), "numberOfHMetrics 65535 (> numGlyphs, hmtx far too short)")
    case("hhea-hmetrics-zero.ttf", patch_table(tt, "hhea", lambda h: put(h, 34, ">H", 0)), "numberOfHMetrics 0")

    glyphs = glyf_glyphs(tt)
    n = len(glyphs)
    long_tt = set_glyphs(tt, glyphs)  # same font, long loca, for loca patches

    def loca_entry(k, v):
        return patch_table(long_tt, "loca", lambda l: put(l, 4 * k, ">I", v))

    nu = gid_of(tt, "女")
    case("loca-huge.ttf", loca_entry(nu + 1, 0x7FFFFFF0), "loca entry 0x7FFFFFF0 (glyph 女 ends 2 GB past 'glyf')")
    case("loca-last-huge.ttf", loca_entry(n, 0xFFFFFFFC), "last loca entry 0xFFFFFFFC")
    case("loca-decreasing.ttf", loca_entry(nu + 1, 4), "loca entries decreasing")

    def contours(g):
        # numberOfContours 32767 on a tiny simple glyph
        g = bytearray(g)
        put(g, 0, ">h", 0x7FFF)
        return bytes(g)

    g2 = list(glyphs)
    g2[nu] = contours(g2[nu])
    case("glyf-contours-huge.ttf", set_glyphs(tt, g2), "glyph 女 claims 32767 contours in a few hundred bytes")
    g2 = list(glyphs)
    g2[nu] = bytes(put(bytearray(g2[nu]), 10, ">H", 0xFFFE))  # endPtsOfContours[0] = 65534 points
    case("glyf-points-huge.ttf", set_glyphs(tt, g2), "glyph 女 claims 65535 points in a few hundred bytes")

    # CFF INDEX counts.
    def cff_charstrings(fn):
        def patch(c):
            from fontTools.cffLib import CFFFontSet

            fs = CFFFontSet()
            fs.decompile(io.BytesIO(bytes(c)), None)
            top = fs[fs.fontNames[0]]
            return fn(c, top.rawDict["CharStrings"])
        return patch_table(cff, "CFF ", patch)

    case("cff-charstrings-count.otf", cff_charstrings(lambda c, at: put(c, at, ">HB", 0xFFFF, 4)), "CharStrings INDEX count 65535, offSize 4 (offsets past the table)")
    def last_offset(c, at):
        count, osz = struct.unpack(">HB", c[at:at + 3])
        return put(c, at + 3 + osz * count, ">" + {1: "B", 2: "H", 4: "I"}.get(osz, "I"), {1: 0xFF, 2: 0xFFFF, 4: 0xFFFFFFF0}.get(osz, 0))
    case("cff-charstrings-offset.otf", cff_charstrings(last_offset), "CharStrings INDEX last offset huge")
    case("cff-charstrings-offsize.otf", cff_charstrings(lambda c, at: put(c, at + 2, ">B", 7)), "CharStrings INDEX offSize 7")

    def name_index_count(c):
        hdr = c[2]
        return put(c, hdr, ">HB", 0xFFFF, 4)

    case("cff-name-index.otf", patch_table(cff, "CFF ", name_index_count), "CFF Name INDEX count 65535, offSize 4")

    # Composite glyphs.
    zi = gid_of(tt, "子")
    g2 = list(glyphs)
    g2[nu] = composite([nu])
    case("composite-self.ttf", set_glyphs(tt, g2), "glyph 女 is a composite of itself")
    g2 = list(glyphs)
    g2[nu], g2[zi] = composite([zi]), composite([nu])
    case("composite-cycle.ttf", set_glyphs(tt, g2), "女 → 子 → 女 composite cycle")
    g2 = list(glyphs)
    g2[nu] = composite([60000])
    case("composite-missing.ttf", set_glyphs(tt, g2), "glyph 女 references glyph 60000 (>= numGlyphs)")
    # "Billion laughs": glyph k references glyph k-1 sixty times, over every ideograph of the base.
    ideo = sorted(gid_of(tt, c) for c in CHARS)
    g2 = list(glyphs)
    for a, b in zip(ideo[1:], ideo):
        g2[a] = composite([b] * 60)
    case("composite-bomb.ttf", set_glyphs(tt, g2), "composite fan-out bomb: 10 levels x 60 references (60^10 contours if expanded)")

    # head / sizes.
    case("upem-0.ttf", patch_table(tt, "head", lambda h: put(h, 18, ">H", 0)), "unitsPerEm 0")
    case("upem-huge.ttf", patch_table(tt, "head", lambda h: put(h, 18, ">H", 0xFFFF)), "unitsPerEm 65535")
    case("head-locformat.ttf", patch_table(tt, "head", lambda h: put(h, 50, ">h", 7)), "indexToLocFormat 7")
    case("head-short.ttf", patch_table(tt, "head", lambda h: h[:20]), "'head' 20 bytes long")
    for tag in ["head", "maxp", "cmap", "hhea", "hmtx", "glyf", "loca"]:
        case("zero-%s.ttf" % tag.strip(), patch_table(tt, tag, lambda _d: b""), "zero-length '%s' table" % tag)
    for tag in ["CFF ", "hmtx"]:
        case("zero-%s.otf" % tag.strip(), patch_table(cff, tag, lambda _d: b""), "CFF font, zero-length '%s' table" % tag)
    case("no-glyf.ttf", patch_table(tt, "glyf", lambda _d: None), "'glyf' missing, 'loca' present")

    # Collections.
    def ttc(faces_offsets, payload):
        hdr = b"ttcf" + struct.pack(">HHI", 1, 0, len(faces_offsets)) + b"".join(struct.pack(">I", o) for o in faces_offsets)
        return hdr + payload

    case("ttc-offset-past-eof.ttc", ttc([12 + 4, 1 << 30], b""), "TTC with 2 faces, face 1 at offset 2^30 (past EOF)", args="--index 1")
    case("ttc-offset-past-eof-0.ttc", ttc([0xFFFFFFF0], b""), "TTC with face 0 at offset 0xFFFFFFF0")
    case("ttc-numfonts-huge.ttc", b"ttcf" + struct.pack(">HHI", 1, 0, 0xFFFFFFFF) + struct.pack(">I", 16), "TTC numFonts 2^32-1")

    # Unsupported features.
    from fontTools.ttLib.tables._f_v_a_r import Axis
    f = TTFont(io.BytesIO(tt), recalcTimestamp=False)
    fvar = newTable("fvar")
    ax = Axis()
    ax.axisTag, ax.minValue, ax.defaultValue, ax.maxValue, ax.axisNameID = "wght", 400, 400, 700, 256
    fvar.axes, fvar.instances = [ax], []
    f["fvar"] = fvar
    f["name"].setName("Weight", 256, 3, 1, 0x409)
    b = io.BytesIO()
    f.save(b)
    case("fvar.ttf", b.getvalue(), "fvar with one axis and no gvar: a variable font whose glyphs do not vary (completes, output passes ots-sanitize)", "ok")
    case("cff2.otf", add_table(cff, "CFF2", b"\x02\x00\x05\x00\x00"), "a 'CFF2' table: refused as unsupported")
    case("wrong-magic.ttf", b"wOF2" + tt[4:], "WOFF2 signature on sfnt data")

    # Broken tables the tool copies without reading: completes, output must pass ots-sanitize
    # (which drops a bad GPOS) or the run must fail.
    case("gpos-garbage.ttf", patch_table(tt, "GPOS", lambda d: b"\x00\x01\x00\x00\xff\xff\xff\xff" + bytes(d[8:])), "GPOS with feature/script list offsets past the table: refused (it would be copied as is and fail ots-sanitize)")
    case("gpos-lookup-garbage.ttf", patch_table(tt, "GPOS", lambda d: put(d, 8, ">H", 0x7FF0)), "GPOS lookup list offset past the table: refused")

    return out


def main():
    tt, cff = make_bases()
    os.makedirs(OUT, exist_ok=True)
    for f in os.listdir(OUT):
        if f.endswith((".ttf", ".otf", ".ttc")):
            os.remove(os.path.join(OUT, f))
    rows = []
    for name, data, args, expect, what in cases(tt, cff):
        with open(os.path.join(OUT, name), "wb") as fh:
            fh.write(data)
        rows.append("%s\t%s\t%s\t%s" % (name, expect, args or "-", what))
    with open(os.path.join(OUT, "cases.tsv"), "w", encoding="utf-8") as fh:
        fh.write("# file\texpect (error | ok | ok-or-error)\textra CLI args (- for none)\twhat it tests\n")
        fh.write("\n".join(rows) + "\n")
    total = sum(os.path.getsize(os.path.join(OUT, r.split("\t")[0])) for r in rows)
    print("%d cases, %d bytes in %s" % (len(rows), total, OUT), file=sys.stderr)


if __name__ == "__main__":
    main()

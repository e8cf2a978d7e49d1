#!/usr/bin/env python3
"""Make the small test fonts in fonts-fixtures/ (and, with --gb2312, a bigger uncommitted one).

Sources are the Debian packages (apt-get install fonts-lxgw-wenkai fonts-noto-cjk fonts-smiley-sans):

    fonts-fixtures/LXGWWenKai-subset.ttf   glyf, from LXGWWenKai-Regular.ttf
    fonts-fixtures/NotoSansSC-subset.otf   CID-keyed CFF, face 2 (SC) of NotoSansCJK-Regular.ttc
    fonts-fixtures/SmileySans-subset.ttf   glyf, from SmileySans-Oblique.ttf

All three hold the same characters: ASCII plus the ideographs in CHARS below. CHARS is a fixed,
sorted string, chosen (by `--propose`, from data/ids.txt and the three source fonts) so that the
subset has many common components, many existing composed characters (⿰ ⿱, enclosures, some ⿲)
whose parts are also present, and lacks many characters that are buildable from what it has:
every third candidate of each layout (every second of ⿰) is left out, so the source font holds the
ground truth for those.

Usage (from the repository root):

    python3 scripts/make_fixtures.py                    # writes fonts-fixtures/*, prints counts
    python3 scripts/make_fixtures.py --gb2312 work-data/  # writes work-data/NotoSansSC-GB2312.otf only
    python3 scripts/make_fixtures.py --propose          # recomputes the character choice (prints it)
    python3 scripts/make_fixtures.py --stats FONT...    # counts for any font

Counts printed per font: characters mapped to a non-empty glyph, and the characters the font lacks
that are buildable from it: "single-level" = some IDS row is one IDC whose parts are all present;
"nested" = some row's tree has all its leaves present (and is not single-level); "G rows" only
looks at rows whose source list contains G (falling back to all rows when a character has no G
row); "any rows" looks at every row. Rows with ？ (unrepresentable) or 〾 are never used.
"""
import argparse
import collections
import os
import shutil
import subprocess
import sys

from fontTools import subset
from fontTools.pens.boundsPen import ControlBoundsPen
from fontTools.ttLib import TTFont

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
IDS_PATH = os.path.join(ROOT, "data", "ids.txt")

LXGW = "/usr/share/fonts/truetype/lxgw-wenkai/LXGWWenKai-Regular.ttf"
NOTO = "/usr/share/fonts/opentype/noto/NotoSansCJK-Regular.ttc"
NOTO_SC_FACE = 2  # 0 JP, 1 KR, 2 SC, 3 TC, 4 HK
NOTO_SERIF = "/usr/share/fonts/opentype/noto/NotoSerifCJK-Regular.ttc"  # the same faces
SMILEY = "/usr/share/fonts/truetype/smiley-sans/SmileySans-Oblique.ttf"

# (output name, source path, face index or -1, renames)
# A subset is a Modified Version under the OFL, which may not use a Reserved Font Name as its
# font name: LXGW WenKai reserves "霞鹜" and "LXGW" (Debian copyright file), Smiley Sans reserves
# "Smiley" and "得意黑" (upstream LICENSE). Their family names are replaced in name IDs 1, 3, 4, 6,
# 16-18, 21, 22 (copyright, trademark, designer and licence records stay). Noto Sans CJK's
# licence declares no Reserved Font Name; its names are kept.
FIXTURES = [
    ("LXGWWenKai-subset.ttf", LXGW, -1,
     [("LXGW WenKai", "Fixture WenKai"), ("LXGWWenKai", "FixtureWenKai"),
      ("霞鹜文楷", "Fixture WenKai")]),
    ("NotoSansSC-subset.otf", NOTO, NOTO_SC_FACE, []),
    ("SmileySans-subset.ttf", SMILEY, -1,
     [("Smiley Sans", "Fixture Sans"), ("SmileySans", "FixtureSans"),
      ("得意黑", "Fixture Sans")]),
]
RENAMED_NAME_IDS = {1, 3, 4, 6, 16, 17, 18, 21, 22}
# The rebuild-test fixture (src/rebuild.rs needs a font with over 1,000 compositions; the subsets
# above have 215): Smiley Sans's GB 2312 level-1 characters that are a single-level G composition
# of level-1 characters, and those parts (composition_chars).
COMPOSITIONS_FIXTURE = ("SmileySans-compositions.ttf", SMILEY, -1, FIXTURES[2][3])
# The enclosure fixture (tests/harvest_own_outer.rs): Smiley Sans's characters ⿸鹿X and ⿸虍X (its
# first G-row IDS, single-level), 鹿 and 虍, their inner parts, and the parts of a few ⿸鹿X / ⿸虍X
# characters the font lacks (ENCLOSURE_TARGETS, left out), so that they are buildable.
ENCLOSURES_FIXTURE = ("SmileySans-enclosures.ttf", SMILEY, -1, FIXTURES[2][3])
ENCLOSURE_OUTERS = "鹿虍"
ENCLOSURE_TARGETS = "䴟麀麃麐麖虖虜膚"
# The stroke-enclosure fixture (tests/illegible.rs): Smiley Sans's 犬 (⿺大丶, an enclosure around
# a single stroke, whose harvested 大 leaves the dot's room for the inner part), its parts, and
# the parts of 𡘗 ⿺大虫, which the font lacks.
STROKES_FIXTURE = ("SmileySans-strokes.ttf", SMILEY, -1, FIXTURES[2][3])
STROKES_CHARS = "丶大犬虫"
# The narrow-inner fixture (tests/harvest_own_outer.rs): Noto Sans CJK SC's 屗 屘 𡲥 ⿺尾X, whose
# inner parts are drawn narrower than stand-alone (寸 子 生 beside 毛's stretched tail), 尾, those
# inner parts, and 危 for 𡳀 ⿺尾危, which the font lacks.
NARROW_INNER_FIXTURE = ("NotoSansSC-narrow-inner.otf", NOTO, NOTO_SC_FACE, [])
NARROW_INNER_CHARS = "尾屗屘𡲥寸子生危"
# The Noto Serif enclosure fixture (tests/harvest_own_outer.rs): Noto Serif CJK SC's 𩴾 ⿺鬼蔑,
# which draws 鬼's 厶 inside 蔑's box, and 魈 ⿺鬼肖, which does not, their parts, and 奄 for
# 𩳢 ⿺鬼奄; 鶗 ⿺是鳥, whose cut leaves 是's 日 with 鳥, its parts, and 口 for 𠸭 ⿺是口 (both
# targets are characters the font lacks); 尩 ⿺尣王, whose cut leaves 尣's dot with 王 and passes,
# its parts, and 日 for 𡯒 ⿺尣日.
SERIF_ENCLOSURES_FIXTURE = ("NotoSerifSC-enclosures.otf", NOTO_SERIF, NOTO_SC_FACE, [])
SERIF_ENCLOSURES_CHARS = "鬼蔑𩴾魈肖奄是鳥鶗口尣尩王日"
# The stroke-overlap fixture (tests/illegible.rs): Noto Serif CJK SC's 网 and 一, the parts of
# 𦉯 ⿵网一 (its 一 lands on 网's crossing strokes: the glyph reads as 网), and 日 for 旦 ⿱日一, a
# stroke sequence whose parts do not lie on each other (the font lacks both in the subset).
SERIF_NET_FIXTURE = ("NotoSerifSC-net.otf", NOTO_SERIF, NOTO_SC_FACE, [])
SERIF_NET_CHARS = "网一日"
# The flag fixture (tests/illegible.rs), enclosures around parts it lacks: Noto Serif CJK SC's 方
# 𠂉 升 and 旗 其 — it lacks 𭤨 ⿰方𠂉, so 𣃬's alternative sequence ⿸𭤨升 would be drawn around a
# part composed in the run, and its regional one, ⿰方⿱𠂉升, is drawn as the font draws 旗; and
# 哉 栽 裁 載 with their inner parts 口 木 衣 車 and 戈 十 — it lacks 𢦏, whose forms (the room
# 𢦏X characters take) come from them.
SERIF_FLAG_FIXTURE = ("NotoSerifSC-flag.otf", NOTO_SERIF, NOTO_SC_FACE, [])
SERIF_FLAG_CHARS = "方𠂉升旗其哉栽裁載口木衣車戈十"

# Licence files written next to the fixtures: (file, Debian package, source font, face, notes).
# The text is the OFL-1.1 stanza of the package's /usr/share/doc/PACKAGE/copyright, preceded by the
# source font's own copyright notice (name ID 0) and the package's copyright line.
LICENCES = [
    ("OFL-LXGWWenKai.txt", "fonts-lxgw-wenkai", LXGW, -1,
     'Reserved Font Names "霞鹜" and "LXGW" (Debian copyright file: "Fonts rebuilt from unmodified\n'
     'source code are allowed to use Reserved Font Names"). The subset LXGWWenKai-subset.ttf is a\n'
     'Modified Version and is therefore named "Fixture WenKai".'),
    ("OFL-NotoSansCJK.txt", "fonts-noto-cjk", NOTO, NOTO_SC_FACE,
     "No Reserved Font Name is declared for Noto Sans CJK (Debian copyright file). Noto is a\n"
     "trademark of Google Inc. (name ID 7)."),
    ("OFL-NotoSerifCJK.txt", "fonts-noto-cjk", NOTO_SERIF, NOTO_SC_FACE,
     "No Reserved Font Name is declared for Noto Serif CJK (Debian copyright file). Noto is a\n"
     "trademark of Google Inc. (name ID 7)."),
    ("OFL-SmileySans.txt", "fonts-smiley-sans", SMILEY, -1,
     "Upstream LICENSE (https://github.com/atelier-anchor/smiley-sans): \"Copyright (c) 2022--2024,\n"
     "atelierAnchor <https://atelier-anchor.com>, with Reserved Font Name <Smiley> and <得意黑>.\"\n"
     "The subset SmileySans-subset.ttf is a Modified Version and is therefore named \"Fixture Sans\"."),
]

# Common components (all present in the three source fonts). --propose starts from these.
COMPONENTS = (
    "女子木口亻氵扌日月土禾火心忄言讠门宀艹广囗尸目人大小山石王虫米糸纟金钅田力十又寸工贝车马鸟"
    "犭礻衤辶阝疒冫刂灬攵彳厂夕欠页鱼竹"
)
# Further parts, mostly for enclosed and three-part layouts (匚 勹 冂 气 亠 罒 ...).
EXTRA_COMPONENTS = "匚勹凵冂气斤巳羊戈文乙丁亍八儿几立亠冖爫厶三彡罒了牛辛水巾矢甲"
# Always in: the smoke-test strings 好妈林 and 永和林, and 夭 so that 妖 (= ⿰女夭) is buildable.
ALWAYS = "好妈林永和夭"
# Never in: the examples that should stay buildable.
NEVER = "妖"

# The ideographs of the fixtures (305 characters): output of --propose, sorted by code point.
CHARS = (
    "丁三乙了亍亠亢亨享人亻亿什仄仅仔仙休佃佯儿八冂内冉冖冫冯几凵凼刂划则力劝加勹勾匀匚匝匠匣匹十厂厅"
    "历厕厶去参又口古句另可叵叶叻吕吗吱吹呆员和哒唁囗囚囝因囡固圆土圣坎垃夕多大夭夯奋女奴好如妈委嬲子"
    "字孙季宀安宋宰寸对寺小尸居屎山岁岵工巳巾广庄床庋库庥彡彳心忄思怪戈扌扛扩折拓支攵故敉文斤日旷昌明"
    "昱月木权李杜束杩杰杲林果枯柘橹欠欢气氙氤氨水氵永汉汕江汪沐泅浊渔火灬灯灾灿炅炻烦牛牟牵犭犸狄独王"
    "田甲男甸畋疒疔疬疾痒痔痿目盯眯矢石矿砍硕礻祁祥禾稣立竹米类籽糸纟纣细羊肌肘肛脒艹芏芡苈苗苜茧莘虫"
    "虽蚂蚊衍衤言讠计订讧讪贝车软辛辣辩辫辶边辽达近连迦迷逊速逶邛金钅针钍钕钥钬钿铟门闪闫问闰闲闵闷闼"
    "闽闾阝阳阵陨页香马驭驽鱼鲁鸟鸡鸪麻"
)

ASCII = "".join(chr(c) for c in range(0x20, 0x7F))


# ---------------------------------------------------------------------------------------------
# IDS parsing

IDC_THREE = {"\u2FF2", "\u2FF3"}
IDC_ONE = {"\u2FFE", "\u2FFF"}


def is_idc(tok):
    return len(tok) == 1 and (0x2FF0 <= ord(tok) <= 0x2FFF or ord(tok) == 0x31EF)


def tokenize(s):
    out, i = [], 0
    while i < len(s):
        if s[i] == "{":
            j = s.index("}", i)
            out.append(s[i:j + 1])
            i = j + 1
        else:
            out.append(s[i])
            i += 1
    return out


def parse(tokens, pos=0):
    """Returns (tree, next position); a tree is a component string or (idc, [subtrees])."""
    tok = tokens[pos]
    if is_idc(tok):
        arity = 3 if tok in IDC_THREE else 1 if tok in IDC_ONE else 2
        kids, pos = [], pos + 1
        for _ in range(arity):
            kid, pos = parse(tokens, pos)
            kids.append(kid)
        return (tok, kids), pos
    return tok, pos + 1


def load_ids(path=IDS_PATH):
    """char -> list of (tree, sources); unusable rows (？, 〾, malformed) are dropped."""
    table = {}
    with open(path, encoding="utf-8") as f:
        for line in f:
            if line.startswith("#"):
                continue
            fields = line.rstrip("\n").split("\t")
            if len(fields) < 3:
                continue
            rows = []
            for seq in fields[2:]:
                if not seq.startswith("^") or "$" not in seq:
                    continue
                body, src = seq[1:].split("$", 1)
                if "？" in body or "〾" in body:
                    continue
                toks = tokenize(body)
                try:
                    tree, pos = parse(toks)
                except (IndexError, ValueError):
                    continue
                if pos != len(toks) or tree == fields[1]:
                    continue  # malformed, or atomic (the character itself)
                rows.append((tree, src.strip("()")))
            table[fields[1]] = rows
    return table


def g_rows(rows):
    g = [r for r in rows if "G" in r[1]]
    return g or rows


def leaves(tree):
    if isinstance(tree, str):
        return [tree]
    return [x for kid in tree[1] for x in leaves(kid)]


def single_level(tree):
    return isinstance(tree, tuple) and all(isinstance(k, str) for k in tree[1])


def usable_leaf(tok):
    return not tok.startswith("{") and not is_idc(tok)


def buildable(table, have, g_only):
    """Characters absent from `have` that one IDS row builds from `have`.

    Returns (single-level dict char->idc, nested dict char->idc)."""
    single, nested = {}, {}
    for ch, rows in table.items():
        if ch in have:
            continue
        rows = g_rows(rows) if g_only else rows
        for tree, _src in rows:
            lv = leaves(tree)
            if not all(usable_leaf(t) and t in have for t in lv):
                continue
            if single_level(tree):
                single[ch] = tree[0]
                nested.pop(ch, None)
                break
            nested.setdefault(ch, tree[0])
    return single, nested


def closure(table, have):
    """Everything buildable by repeating single-level and nested builds (any rows)."""
    have = set(have)
    start = len(have)
    while True:
        s, n = buildable(table, have, g_only=False)
        if not s and not n:
            return len(have) - start
        have |= set(s) | set(n)


# ---------------------------------------------------------------------------------------------
# Fonts

def inked_chars(font):
    """Characters whose cmap glyph has outlines (some fonts map code points to empty glyphs)."""
    gs = font.getGlyphSet()
    out = set()
    for cp, name in font.getBestCmap().items():
        pen = ControlBoundsPen(gs)
        gs[name].draw(pen)
        if pen.bounds is not None:
            out.add(chr(cp))
    return out


def cmap_chars(path, face):
    f = TTFont(path, fontNumber=face, lazy=True)
    return {chr(c) for c in f.getBestCmap()}


def make_subset(src, face, text, out_path, renames=()):
    opts = subset.Options()
    opts.glyph_names = True        # keep post format 2 names of the glyf fonts (Noto has none: post 3)
    opts.notdef_outline = True     # keep the real .notdef drawing
    opts.name_IDs = ["*"]          # keep copyright, licence (13) and licence URL (14)
    opts.name_languages = ["*"]
    opts.recalc_timestamp = False
    # Everything else as the subsetter does by default: default layout features, hinting kept,
    # CFF subroutines kept, CID-keyed CFF stays CID-keyed, vhea/vmtx/VORG subsetted and kept.
    font = TTFont(src, fontNumber=face, recalcTimestamp=False)
    sub = subset.Subsetter(opts)
    sub.populate(text=text)
    sub.subset(font)
    for rec in font["name"].names:
        if rec.nameID in RENAMED_NAME_IDS:
            value = rec.toUnicode()
            for old, new in renames:
                value = value.replace(old, new)
            rec.string = value
    font.save(out_path)
    font.close()


def debian_ofl(package):
    """(copyright lines of 'Files: *', OFL text) from a Debian machine-readable copyright file."""
    path = "/usr/share/doc/%s/copyright" % package
    paras = open(path, encoding="utf-8").read().split("\n\n")
    holders, text = [], None
    for para in paras:
        lines = para.strip("\n").split("\n")
        if lines and lines[0] == "Files: *":
            cur = None
            for ln in lines[1:]:
                if ln.startswith("Copyright:"):
                    cur = [ln[len("Copyright:"):].strip()]
                elif cur is not None and ln.startswith(" "):
                    cur.append(ln.strip())
                else:
                    if cur is not None:
                        holders += [c for c in cur if c]
                    cur = None
            if cur:
                holders += [c for c in cur if c]
        if lines and lines[0].startswith("License: ") and len(lines) > 1 and "OPEN FONT LICENSE" in para:
            body = []
            for ln in lines[1:]:
                ln = ln.strip()
                body.append("" if ln == "." else ln)
            text = "\n".join(body).strip() + "\n"
    return holders, text


def write_licences(out_dir):
    for fname, package, src, face, notes in LICENCES:
        holders, text = debian_ofl(package)
        font = TTFont(src, fontNumber=face, lazy=True)
        notice = str(font["name"].getName(0, 3, 1, 0x409) or font["name"].getDebugName(0))
        version = subprocess.run(["dpkg-query", "-W", "-f=${Version}", package],
                                 capture_output=True, text=True).stdout.strip()
        with open(os.path.join(out_dir, fname), "w", encoding="utf-8") as f:
            f.write(notice.strip() + "\n\n")
            f.write("Copyright line of the Debian package %s %s: Copyright %s\n" % (
                package, version, "; ".join(holders)))
            f.write(notes + "\n\n")
            f.write("This Font Software is licensed under the SIL Open Font License, Version 1.1.\n"
                    "This license is copied below, and is also available with a FAQ at:\n"
                    "https://openfontlicense.org\n\n")
            f.write(text)


def describe(path):
    f = TTFont(path)
    info = {"family": f["name"].getDebugName(1), "tables": " ".join(sorted(t.strip() for t in f.keys() if t != "GlyphOrder")),
            "glyphs": f["maxp"].numGlyphs, "post": f["post"].formatType}
    if "CFF " in f:
        top = f["CFF "].cff.topDictIndex[0]
        ros = getattr(top, "ROS", None)
        info["cff"] = ("CID-keyed %s-%s-%s, %d FDs" % (ros + (len(top.FDArray),))) if ros else "name-keyed"
    else:
        info["cff"] = None
    info["chars"] = inked_chars(f)
    return info


def report(path, table, source=None):
    info = describe(path)
    have = info["chars"]
    ideo = sum(1 for c in have if c in table)
    print("%s (%s): %d bytes, %d glyphs, post %s%s" % (
        os.path.relpath(path), info["family"], os.path.getsize(path), info["glyphs"], info["post"],
        ", CFF " + info["cff"] if info["cff"] else ", glyf"))
    print("  tables: %s" % info["tables"])
    print("  characters with outlines: %d (ideographs with an IDS row: %d)" % (len(have), ideo))
    present = collections.Counter()
    for ch in have:
        for tree, _src in g_rows(table.get(ch, [])):
            if single_level(tree) and all(k in have for k in tree[1]):
                present[tree[0]] += 1
                break
    print("  present and single-level composed of present parts (G rows): %d: %s" % (
        sum(present.values()), " ".join("%s %d" % kv for kv in sorted(present.items()))))
    src_chars = cmap_chars(*source) if source else None
    for g_only, label in ((True, "G rows"), (False, "any rows")):
        single, nested = buildable(table, have, g_only)
        by = collections.Counter(single.values())
        line = "  lacks, buildable (%s): single-level %d, nested %d" % (label, len(single), len(nested))
        if src_chars is not None:
            line += "; of the single-level ones %d are in the source font" % len(set(single) & src_chars)
        print(line)
        print("    single-level by layout: " + " ".join("%s %d" % kv for kv in sorted(by.items())))
        if g_only:
            ex = sorted(nested, key=ord)[:12]
            print("    nested examples: " + " ".join(
                "%s=%s" % (c, next("".join(flat(t)) for t, _ in g_rows(table[c])
                                   if all(usable_leaf(x) and x in have for x in leaves(t))))
                for c in ex))
    print("  buildable by repeated single-level and nested builds (any rows): %d" % closure(table, have))
    return info


def flat(tree):
    if isinstance(tree, str):
        return [tree]
    return [tree[0]] + [x for k in tree[1] for x in flat(k)]


def verify(path, text="好妈林"):
    ok = True
    if shutil.which("ots-sanitize"):
        r = subprocess.run(["ots-sanitize", path, os.devnull], capture_output=True, text=True)
        print("  ots-sanitize: exit %d %s" % (r.returncode, (r.stdout + r.stderr).strip()[:200]))
        ok &= r.returncode == 0
    if shutil.which("hb-shape"):
        r = subprocess.run(["hb-shape", path, text], capture_output=True, text=True)
        print("  hb-shape %s: %s" % (text, r.stdout.strip()))
        ok &= r.returncode == 0 and "gid0" not in r.stdout and "[.notdef" not in r.stdout
    return ok


# ---------------------------------------------------------------------------------------------
# Character choice

def propose(table):
    """Recomputes CHARS from data/ids.txt and the three source fonts; deterministic."""
    common = cmap_chars(LXGW, -1) & cmap_chars(NOTO, NOTO_SC_FACE) & cmap_chars(SMILEY, -1)
    comps = [c for c in COMPONENTS + EXTRA_COMPONENTS if c in common]

    def candidates(parts, exclude):
        groups = collections.defaultdict(list)
        for ch, rows in table.items():
            if ch not in common or ch in exclude:
                continue
            for tree, _src in g_rows(rows):
                if single_level(tree) and all(k in parts for k in tree[1]):
                    groups[tree[0]].append(ch)
                    break
        return {k: sorted(v, key=ord) for k, v in groups.items()}

    # Level 1: composed from the base components only; per layout keep two of every three (⿰: one
    # of every two), the others are left out as buildable characters with a reference glyph.
    base = set(COMPONENTS) & common
    level1 = candidates(base, set(comps))
    chosen = set(comps)
    held_out = set()
    for idc, chars in level1.items():
        for i, ch in enumerate(chars):
            out = i % 2 == 1 if idc == "⿰" else i % 3 == 2
            (held_out if out else chosen).add(ch)
    # Level 2: composed from what is chosen so far (plus the extra components); enclosures and
    # three-part layouts are kept two in three, ⿰ and ⿱ one in ten (there are many).
    level2 = candidates(set(chosen), chosen | held_out)
    for idc, chars in level2.items():
        for i, ch in enumerate(chars):
            if (i % 10 == 0) if idc in "⿰⿱" else (i % 3 != 2):
                chosen.add(ch)
    chosen |= set(ALWAYS) & common
    chosen -= set(NEVER)
    return "".join(sorted(chosen, key=ord))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=os.path.join(ROOT, "fonts-fixtures"), help="fixture directory")
    ap.add_argument("--gb2312", metavar="DIR",
                    help="write DIR/NotoSansSC-GB2312.otf (GB 2312 + ASCII, CID-keyed CFF) instead")
    ap.add_argument("--propose", action="store_true", help="print a freshly computed CHARS")
    ap.add_argument("--stats", nargs="+", metavar="FONT", help="print counts for these fonts")
    args = ap.parse_args()
    table = load_ids()

    if args.propose:
        chars = propose(table)
        print("%d characters" % len(chars))
        for i in range(0, len(chars), 48):
            print('    "%s"' % chars[i:i + 48])
        return 0
    if args.stats:
        for p in args.stats:
            report(p, table)
        return 0
    if args.gb2312:
        os.makedirs(args.gb2312, exist_ok=True)
        out = os.path.join(args.gb2312, "NotoSansSC-GB2312.otf")
        make_subset(NOTO, NOTO_SC_FACE, ASCII + gb2312_chars(), out)
        report(out, table, (NOTO, NOTO_SC_FACE))
        return 0 if verify(out) else 1

    missing = [c for c in CHARS if c not in table]
    if missing or list(CHARS) != sorted(set(CHARS), key=ord):
        sys.exit("CHARS must be sorted, unique ideographs with IDS rows (bad: %r)" % missing)
    os.makedirs(args.out, exist_ok=True)
    ok = True
    for name, src, face, renames in FIXTURES:
        out = os.path.join(args.out, name)
        make_subset(src, face, ASCII + CHARS, out, renames)
        info = report(out, table, (src, face))
        lost = set(CHARS) - info["chars"]
        if lost:
            print("  MISSING from subset: " + "".join(sorted(lost)))
            ok = False
        ok &= verify(out)
    # The single-purpose fixtures: (fixture, its characters, the text the shaping check draws).
    single = [
        (COMPOSITIONS_FIXTURE, lambda src, face: composition_chars(table, src, face), None),
        (ENCLOSURES_FIXTURE, lambda src, face: enclosure_chars(table, src, face), "鹿麋虎"),
        (STROKES_FIXTURE, lambda src, face: STROKES_CHARS, "犬大虫"),
        (NARROW_INNER_FIXTURE, lambda src, face: NARROW_INNER_CHARS, "尾屗危"),
        (SERIF_ENCLOSURES_FIXTURE, lambda src, face: SERIF_ENCLOSURES_CHARS, "鬼魈鶗"),
        (SERIF_NET_FIXTURE, lambda src, face: SERIF_NET_CHARS, "网一日"),
        (SERIF_FLAG_FIXTURE, lambda src, face: SERIF_FLAG_CHARS, "方升旗"),
    ]
    for (name, src, face, renames), chars, text in single:
        out = os.path.join(args.out, name)
        make_subset(src, face, ASCII + chars(src, face), out, renames)
        report(out, table, (src, face))
        ok &= verify(out) if text is None else verify(out, text=text)
    write_licences(args.out)
    return 0 if ok else 1


def enclosure_chars(table, src, face):
    """The characters of ENCLOSURES_FIXTURE, sorted (see there)."""
    font = TTFont(src, fontNumber=face, lazy=True)
    have = {chr(c) for c in font.getBestCmap()}
    keep = set(ENCLOSURE_OUTERS)
    for ch, rows in table.items():
        for tree, _ in g_rows(rows)[:1]:
            if not (single_level(tree) and tree[0] == "\u2FF8" and tree[1][0] in ENCLOSURE_OUTERS):
                continue
            if ch in ENCLOSURE_TARGETS:
                keep.update(tree[1][1:])
            elif ch in have and all(k in have for k in tree[1]):
                keep.add(ch)
                keep.update(tree[1])
    keep -= set(ENCLOSURE_TARGETS)
    return "".join(sorted(keep & have, key=ord))


def composition_chars(table, src, face):
    """GB 2312 level-1 characters of the font that have a single-level G-row IDS (its first such
    row) whose parts are level-1 characters of the font, plus those parts; sorted."""
    font = TTFont(src, fontNumber=face, lazy=True)
    have = {chr(c) for c in font.getBestCmap()}
    level1 = [c for c in gb2312_chars(0xB0, 0xD8) if c in have]
    pool = set(level1)
    keep = set()
    for ch in level1:
        for tree, _ in g_rows(table.get(ch, [])):
            if single_level(tree) and all(k in pool and k != ch for k in tree[1]):
                keep.add(ch)
                keep.update(tree[1])
                break
    return "".join(sorted(keep, key=ord))


def gb2312_chars(first=0xA1, end=0xF8):
    """Characters of GB 2312 rows `first`..`end`-1 (default all: the two-byte codes 0xA1A1-0xF7FE
    that decode; level 1 is 0xB0-0xD7)."""
    out = []
    for hi in range(first, end):
        for lo in range(0xA1, 0xFF):
            try:
                out.append(bytes([hi, lo]).decode("gb2312"))
            except UnicodeDecodeError:
                pass
    return "".join(out)


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""Regenerate data/few-strokes.txt: the components of one or two strokes.

The planner needs evidence before it puts such a part in a slot (`plan::Distrusted`): a sequence
that names strokes (斗 ⿽十⺀, 月 ⿵⺆二, 孒 ⿰了一) describes strokes that cross or touch, and is
composed as another shape. Which components are that small is a fact of the writing system, not
of a font, so it is a table:

- every character whose Unihan kTotalStrokes (first value) is 1 or 2 (table
  `unihan_kTotalStrokes` of the npm package @mandel59/mojidata 1.8.1, package/dist/moji.db, from
  the Unicode Character Database's Unihan);
- every CJK Radicals Supplement / Kangxi Radicals form whose unified equivalent (table `radeqv`,
  from the UCD's EquivalentUnifiedIdeograph.txt) has 1 or 2 strokes, with that count;
- the CJK Strokes block (U+31C0–U+31E5), one stroke each;
- ⺀ U+2E80 (two dots; no equivalent in the table), two strokes.

    npm pack @mandel59/mojidata@1.8.1
    tar xzf mandel59-mojidata-1.8.1.tgz package/dist/moji.db
    python3 scripts/extract_strokes.py package/dist/moji.db > data/few-strokes.txt

Output: one line per component, in code point order: `U+5341<TAB>十<TAB>2`.
"""
import sqlite3
import sys


def main():
    db = sys.argv[1] if len(sys.argv) > 1 else "package/dist/moji.db"
    con = sqlite3.connect(db)
    strokes = {u: int(v.split()[0]) for u, v in con.execute("SELECT UCS, value FROM unihan_kTotalStrokes")}
    few = {u: n for u, n in strokes.items() if n <= 2}
    for radical, unified in con.execute("SELECT radical_character, radical_CJKUI FROM radeqv"):
        if strokes.get(unified, 99) <= 2:
            few[radical] = strokes[unified]
    for cp in range(0x31C0, 0x31E6):
        few[chr(cp)] = 1
    few["\u2E80"] = 2
    out = sys.stdout
    out.write("# fontcomplete: components of one or two strokes (Unihan kTotalStrokes, radical equivalents, CJK Strokes)\n")
    out.write("# extracted from @mandel59/mojidata 1.8.1 by scripts/extract_strokes.py; see data/README.md\n")
    for u in sorted(few, key=ord):
        out.write(f"U+{ord(u):04X}\t{u}\t{few[u]}\n")


if __name__ == "__main__":
    main()

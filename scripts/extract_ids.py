#!/usr/bin/env python3
"""Regenerate data/ids.txt, the decomposition table embedded in fontcomplete.

Source: the `ids` table of the npm package @mandel59/mojidata 1.8.1 (package/dist/moji.db), which
holds BabelStone IDS (Andrew West; no copyright claimed) together with the Unicode 17 additions of
mojidata-ids (CC0). Only that table is extracted: the package as a whole mixes licences.

    npm pack @mandel59/mojidata@1.8.1
    tar xzf mandel59-mojidata-1.8.1.tgz package/dist/moji.db
    python3 scripts/extract_ids.py package/dist/moji.db > data/ids.txt

Output format (BabelStone IDS.TXT style), one line per character, rows in code point order:

    U+4E0E<TAB>与<TAB>^⿹{22}一$(GHTKV)<TAB>^⿻{22}一$(J)

Sequences keep the order the database gives (BabelStone's order). Lines starting with '#' are
comments.
"""
import sqlite3
import sys

def main():
    db = sys.argv[1] if len(sys.argv) > 1 else "package/dist/moji.db"
    con = sqlite3.connect(db)
    rows = {}
    # rowid order is the order of the source files.
    for ucs, source, ids in con.execute("SELECT UCS, source, IDS FROM ids ORDER BY rowid"):
        rows.setdefault(ucs, []).append(f"^{ids}$({source})")
    out = sys.stdout
    out.write("# fontcomplete decomposition table: BabelStone IDS + Unicode 17 additions of mojidata-ids\n")
    out.write("# extracted from @mandel59/mojidata 1.8.1 (table `ids`) by scripts/extract_ids.py; see data/README.md\n")
    for ucs in sorted(rows, key=ord):
        out.write(f"U+{ord(ucs):04X}\t{ucs}\t" + "\t".join(rows[ucs]) + "\n")

if __name__ == "__main__":
    main()

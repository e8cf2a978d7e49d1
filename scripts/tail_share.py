#!/usr/bin/env python3
"""Tail of the chamfer distribution in a `fontcomplete eval --json` report.

    python3 scripts/tail_share.py EVAL.json [EVAL2.json ...]

Per layout row and placer: the number of held-out characters, mean IoU, mean chamfer (px at the
report's raster size), and the share of characters whose chamfer exceeds 4 % and 2 % of the em
(2.56 px and 1.28 px at 64 px). A composed glyph that lacks a part, or carries a foreign one, lands
in that tail: its chamfer is large even when the rest of the character is placed well.
With two reports (before, after) of the same font and split, also lists the characters whose
chamfer changed most for the first placer.
"""
import json
import sys


def rows(report):
    size = report.get("size", 64)
    hi, lo = 0.04 * size, 0.02 * size
    placers = report["placers"]
    by_row = {}
    for c in report["chars"]:
        for key in (c["layout"], "all"):
            by_row.setdefault(key, []).append(c)
    out = []
    for key in sorted(by_row, key=lambda k: (k == "all", k)):
        cs = by_row[key]
        for i, p in enumerate(placers):
            ms = [c["metrics"][i] for c in cs if i < len(c["metrics"]) and c["metrics"][i] is not None]
            if not ms:
                continue
            n = len(ms)
            out.append((key, p, n, sum(m["iou"] for m in ms) / n, sum(m["chamfer"] for m in ms) / n,
                        sum(m["chamfer"] > hi for m in ms) / n, sum(m["chamfer"] > lo for m in ms) / n))
    return size, hi, lo, out


def main(paths):
    reports = [json.load(open(p)) for p in paths]
    for path, r in zip(paths, reports):
        size, hi, lo, out = rows(r)
        print(f"{path}: {r['font']} (index {r.get('index', 0)}), {len(r['chars'])} held-out characters, {size} px")
        print(f"  {'row':<6} {'placer':<8} {'n':>5} {'IoU':>6} {'chamfer':>8} {'>' + format(hi, '.2f'):>7} {'>' + format(lo, '.2f'):>7}")
        for key, p, n, iou, ch, t4, t2 in out:
            print(f"  {key:<6} {p:<8} {n:>5} {iou:>6.3f} {ch:>8.3f} {100 * t4:>6.2f}% {100 * t2:>6.2f}%")
    if len(reports) == 2 and reports[0]['font'] == reports[1]['font'] and reports[0].get('index') == reports[1].get('index'):
        a = {c["ch"]: c for c in reports[0]["chars"]}
        b = {c["ch"]: c for c in reports[1]["chars"]}
        d = [(b[k]["metrics"][0]["chamfer"] - a[k]["metrics"][0]["chamfer"], k, a[k]["held_out"]) for k in a
             if k in b and a[k]["metrics"][0] is not None and b[k]["metrics"][0] is not None]
        d.sort()
        print(f"  {reports[0]['placers'][0]}: chamfer improved most: " + " ".join(f"{k}{ids} {x:+.2f}" for x, k, ids in d[:15]))
        print(f"  {reports[0]['placers'][0]}: chamfer worsened most: " + " ".join(f"{k}{ids} {x:+.2f}" for x, k, ids in d[::-1][:15]))
        print(f"  changed: {sum(abs(x) > 1e-9 for x, _, _ in d)} of {len(d)}")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])

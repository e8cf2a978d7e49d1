#!/usr/bin/env python3
"""Pool the characters of some layouts over several `fontcomplete eval --json` reports (one per
font), for layouts too rare in one font to measure (NL04, NL05; docs/results.md, "Nested
compositions"). Each font's figures come from its own run (its own placers); only the means and
tail shares are pooled.

  python3 scripts/pool_layouts.py [--placer auto] [--layouts NL04,NL05] R1.json R2.json ...
"""
import argparse, json

ap = argparse.ArgumentParser()
ap.add_argument("--placer", default="auto")
ap.add_argument("--layouts", default="NL04,NL05")
ap.add_argument("reports", nargs="+")
a = ap.parse_args()
tot = {}
for path in a.reports:
    r = json.load(open(path))
    k = r["placers"].index(a.placer)
    line2, line4 = r["tail_px"]
    for c in r["chars"]:
        if c["layout"] not in a.layouts.split(","):
            continue
        t = tot.setdefault(c["layout"], {"n": 0, "unbuilt": 0, "nested": 0, "iou": 0.0, "chamfer": 0.0, "o2": 0, "o4": 0})
        m = c["metrics"][k]
        if m is None:
            t["unbuilt"] += 1
            continue
        t["n"] += 1
        t["nested"] += bool(c.get("nested"))
        t["iou"] += m["iou"]
        t["chamfer"] += m["chamfer"]
        t["o2"] += m["chamfer"] > line2
        t["o4"] += m["chamfer"] > line4
print("| layout | built | unbuilt | of which nested | IoU | chamfer px | > 2 % | > 4 % |")
print("|---|---:|---:|---:|---:|---:|---:|---:|")
for layout, t in sorted(tot.items()):
    n = max(1, t["n"])
    print(f"| {layout} | {t['n']} | {t['unbuilt']} | {t['nested']} | {t['iou'] / n:.3f} | {t['chamfer'] / n:.3f} | {t['o2'] / n:.1%} | {t['o4'] / n:.1%} |")

#!/usr/bin/env python3
"""Markdown tables from scripts/eval_fonts.sh output: per font, NL01/NL02/NL03 (and the NL03
variants) with every placer's MAE / RMSE / IoU / chamfer, and a summary of CAR vs geometric.

    python3 scripts/eval_tables.py [DIR]
"""
import json
import os
import sys

D = sys.argv[1] if len(sys.argv) > 1 else "work-data/eval"
FONTS = ["noto-sans-sc", "lxgw-wenkai", "smiley-sans", "wqy-zenhei", "arphic-ukai"]
summary = []
for name in FONTS:
    p = os.path.join(D, name + ".json")
    if not os.path.exists(p):
        continue
    r = json.load(open(p))
    print(f"**{name}** — `{r['font']}` face {r['index']}: {r['compositions']} compositions, "
          f"{r['evaluated']} held-out characters evaluated; models {', '.join(r.get('car_models', []))}; {r['seconds']:.0f} s\n")
    print("| layout | n | placer | MAE | RMSE | IoU | chamfer px |")
    print("|---|---|---|---|---|---|---|")
    for row in r["rows"]:
        for k, pl in enumerate(r["placers"]):
            m = row["placers"][pl]
            lay = row["layout"] if k == 0 else ""
            n = row["count"] if k == 0 else ""
            if m["n"] == 0:
                print(f"| {lay} | {n} | {pl} | – | – | – | – |")
            else:
                print(f"| {lay} | {n} | {pl} | {m['mae']:.4f} | {m['rmse']:.4f} | {m['iou']:.3f} | {m['chamfer']:.3f} |")
        if row["layout"] in ("NL01", "NL02", "NL03"):
            c, g = row["placers"].get("car"), row["placers"].get("geometric")
            if c and g and c["n"] and g["n"]:
                summary.append((name, row["layout"], c, g))
    print()
if summary:
    print("**CAR vs geometric** (✓ = CAR better)\n")
    print("| font | layout | IoU car / geo | chamfer car / geo | MAE car / geo | RMSE car / geo |")
    print("|---|---|---|---|---|---|")
    for name, lay, c, g in summary:
        ok = lambda a, b, hi: "✓" if (a > b if hi else a < b) else "✗"
        print(f"| {name} | {lay} | {c['iou']:.3f} / {g['iou']:.3f} {ok(c['iou'], g['iou'], True)} | "
              f"{c['chamfer']:.3f} / {g['chamfer']:.3f} {ok(c['chamfer'], g['chamfer'], False)} | "
              f"{c['mae']:.4f} / {g['mae']:.4f} {ok(c['mae'], g['mae'], False)} | {c['rmse']:.4f} / {g['rmse']:.4f} {ok(c['rmse'], g['rmse'], False)} |")

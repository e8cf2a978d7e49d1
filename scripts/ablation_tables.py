#!/usr/bin/env python3
"""Markdown tables of the ablation runs of scripts/ablations.sh (work-data/ablations/*.json, the
`fontcomplete eval --json` output of each trained variant, plus the final training-time validation
IoU from each model's record).

    python3 scripts/ablation_tables.py [DIR]
"""
import json
import os
import struct
import sys

D = sys.argv[1] if len(sys.argv) > 1 else "work-data/ablations"

GROUPS = [
    ("Losses (NL03, all variants; 8 epochs from the centred NL01 extractor)", "NL03",
     [("loss-pixel", "pixel only"), ("loss-centroid", "+ centroid"), ("loss-inertia", "+ inertia"), ("loss-overlap", "+ overlap (paper's full loss)")]),
    ("Fusion (NL01, 4,000 training characters, 4 epochs from scratch)", "NL01",
     [("fusion-stack", "stack"), ("fusion-adain", "AdaIN"), ("fusion-attention", "cross attention"), ("fusion-none", "none")]),
    ("Fusion in the prior frame (NL01, all training characters, 1 epoch; centred NL01 extractor, fusion and regressor fresh)", "NL01",
     [("fusion-prior-stack", "stack"), ("fusion-prior-adain", "AdaIN"), ("fusion-prior-attention", "cross attention"), ("fusion-prior-none", "none")]),
    ("Switcher (NL02, 4 epochs)", "NL02",
     [("switcher-on", "from NL01, switcher on"), ("switcher-off", "from NL01, switcher off"), ("switcher-scratch", "from scratch")]),
]


def train_record(path):
    with open(path, "rb") as f:
        n = struct.unpack("<Q", f.read(8))[0]
        md = json.loads(f.read(n)).get("__metadata__", {})
    return json.loads(md.get("fontcomplete.train", "{}"))


def row(report, layout, placer="car"):
    for r in report["rows"]:
        if r["layout"] == layout:
            return r["placers"][placer]
    return None


def fmt(m):
    return f"{m['n']} | {m['mae']:.4f} | {m['rmse']:.4f} | {m['iou']:.3f} | {m['chamfer']:.2f}"


for title, layout, runs in GROUPS:
    print(f"**{title}**\n")
    print("| variant | n | MAE | RMSE | IoU | chamfer px | val IoU (training) | minutes |")
    print("|---|---|---|---|---|---|---|---|")
    for name, label in runs:
        j = os.path.join(D, name + ".json")
        if not os.path.exists(j):
            print(f"| {label} | not run | | | | | | |")
            continue
        rep = json.load(open(j))
        m = row(rep, layout)
        rec = train_record(os.path.join(D, name + ".safetensors"))
        val = rec["epochs"][-1]["val"]["all"]["iou"]
        mins = sum(e["seconds"] for e in rec["epochs"]) / 60
        print(f"| {label} | {fmt(m)} | {val:.3f} | {mins:.1f} |")
    print()

# Reruns (scripts/ablations.sh with ABL_DIR=DIR-r2 ... losses): the same commands again.
R2 = D.rstrip("/") + "-r2"
if os.path.isdir(R2):
    print("**Losses, rerun** (the same commands again into `" + R2 + "`: a reproducibility check)\n")
    print("| variant | IoU run 1 | IoU run 2 | mean IoU | chamfer run 1 | chamfer run 2 | mean chamfer |")
    print("|---|---|---|---|---|---|---|")
    for name, label in GROUPS[0][2]:
        a, b = os.path.join(D, name + ".json"), os.path.join(R2, name + ".json")
        if not (os.path.exists(a) and os.path.exists(b)):
            continue
        m1, m2 = row(json.load(open(a)), "NL03"), row(json.load(open(b)), "NL03")
        print(f"| {label} | {m1['iou']:.3f} | {m2['iou']:.3f} | {(m1['iou'] + m2['iou']) / 2:.3f} | "
              f"{m1['chamfer']:.2f} | {m2['chamfer']:.2f} | {(m1['chamfer'] + m2['chamfer']) / 2:.2f} |")
    print()

print("**Iterative invocation vs three-part models (NL04, NL05)**\n")
print("| layout | model | n | MAE | RMSE | IoU | chamfer px |")
print("|---|---|---|---|---|---|---|")
for layout, three in [("NL04", "three-nl04"), ("NL05", "three-nl05")]:
    for label, f in [("iterative NL01/NL02 (centred)", "iterative"), ("three-part, from scratch", three)]:
        j = os.path.join(D, f + ".json")
        if not os.path.exists(j):
            print(f"| {layout} | {label} | not run | | | | |")
            continue
        m = row(json.load(open(j)), layout)
        print(f"| {layout} | {label} | {fmt(m)} |" if m else f"| {layout} | {label} | – | | | | |")
print()

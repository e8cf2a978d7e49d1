#!/usr/bin/env python3
"""Calibrates the inference-only correction scale of the shipped CAR models on development fonts
that are not among the fonts the models are accepted on (models/README.md, "Correction scale"):
Noto Serif CJK SC (song) and TW-Kai (kai, Debian fonts-cns11643-kai).

For each class, copies of the model with `correction_scale` = s are evaluated with
`fontcomplete eval --placer car,geometric --layouts CLASS --model COPY` on each development font's
held-out characters; the scale with the best IoU gain over geometric, weighted by character count
and summed over the fonts, is chosen (chamfer breaks ties). For NL03 the same is done per
enclosure variant (a variant's characters depend only on its own scale, so the per-variant optimum
of separate runs is exact), for variants with at least MIN_VARIANT characters over the fonts;
the others keep the class scale. The chosen values are printed with the command that stores them
(`scripts/set_model_config.py`), and the chosen configuration is evaluated once more to confirm.

    python3 scripts/calibrate_scale.py [BIN] [CLASSES]     # default target/debug/fontcomplete NL01,NL02,NL03
"""
import json
import os
import subprocess
import sys
import tempfile

DEV_FONTS = [
    ("noto-serif-sc", "/usr/share/fonts/opentype/noto/NotoSerifCJK-Regular.ttc", 2),
    ("tw-kai", "/usr/share/fonts/truetype/cns11643/TW-Kai-98_1.ttf", 0),
]
CLASS_SCALES = [0.5, 0.75, 1.0, 1.25]
VARIANT_SCALES = [0.0, 0.25, 0.5, 0.75, 1.0]
MIN_VARIANT = 10
# Enclosure::ALL order (src/layout.rs).
VARIANTS = ["Full", "Above", "Below", "Left", "UpperLeft", "UpperRight", "LowerLeft", "Right", "LowerRight"]


def run(bin_, model, cls, cfg, tmp):
    """{font: eval JSON} for the model copy with `cfg` set."""
    name = os.path.join(tmp, f"{cls}-{abs(hash(json.dumps(cfg, sort_keys=True)))}.safetensors")
    subprocess.run([sys.executable, "scripts/set_model_config.py", model, name] + [f"{k}={json.dumps(v)}" for k, v in cfg.items()], check=True, stdout=subprocess.DEVNULL)
    out = {}
    for font, path, index in DEV_FONTS:
        r = subprocess.run([bin_, "eval", path, "--index", str(index), "--placer", "car,geometric", "--layouts", cls, "--model", name, "--json"], check=True, capture_output=True, text=True)
        out[font] = json.loads(r.stdout)
    return out


def gain(results, layout):
    """(Σ n·ΔIoU, Σ n·Δchamfer, n) of car over geometric for one row code, over the fonts."""
    g = c = n = 0.0
    for r in results.values():
        for row in r["rows"]:
            if row["layout"] == layout:
                car, geo = row["placers"]["car"], row["placers"]["geometric"]
                g += row["count"] * (car["iou"] - geo["iou"])
                c += row["count"] * (car["chamfer"] - geo["chamfer"])
                n += row["count"]
    return g, c, n


def best(cands):
    """The scale with the highest IoU gain, then the lowest chamfer change."""
    return max(cands, key=lambda s: (round(cands[s][0], 6), -cands[s][1]))


def main():
    bin_ = sys.argv[1] if len(sys.argv) > 1 else "target/debug/fontcomplete"
    classes = (sys.argv[2] if len(sys.argv) > 2 else "NL01,NL02,NL03").split(",")
    with tempfile.TemporaryDirectory() as tmp:
        for cls in classes:
            model = f"models/car-{cls.lower()}.safetensors"
            scales = sorted(set(CLASS_SCALES + (VARIANT_SCALES if cls == "NL03" else [])))
            res = {s: run(bin_, model, cls, {"correction_scale": s, "variant_scale": []}, tmp) for s in scales}
            cands = {s: gain(res[s], cls) for s in CLASS_SCALES}
            for s in CLASS_SCALES:
                g, c, n = cands[s]
                per_font = {f: gain({f: res[s][f]}, cls) for f, _, _ in DEV_FONTS}
                per = "  ".join(f"{f}: {fg / max(fn, 1):+.4f}" for f, (fg, _, fn) in per_font.items())
                print(f"{cls} scale {s}: mean IoU gain {g / n:+.4f}, chamfer {c / n:+.4f} px over {int(n)} characters ({per})")
            cls_scale = best(cands)
            cfg = {"correction_scale": cls_scale}
            if cls == "NL03":
                vs = []
                for v in VARIANTS:
                    code = f"NL03-{v}"
                    vc = {s: gain(res[s], code) for s in VARIANT_SCALES}
                    n = vc[VARIANT_SCALES[0]][2]
                    pick = best(vc) if n >= MIN_VARIANT else cls_scale
                    vs.append(pick)
                    row = "  ".join(f"{s}: {vc[s][0] / max(n, 1):+.4f}" for s in VARIANT_SCALES)
                    print(f"  {code:16} n={int(n):4}  {row}  -> {pick}{'' if n >= MIN_VARIANT else ' (too few: class scale)'}")
                cfg["variant_scale"] = vs
            print(f"{cls}: chosen {json.dumps(cfg)}")
            check = run(bin_, model, cls, cfg, tmp)
            g, c, n = gain(check, cls)
            print(f"{cls}: chosen configuration: mean IoU gain {g / n:+.4f}, chamfer {c / n:+.4f} px")
            args = " ".join(f"{k}={json.dumps(v).replace(' ', '')}" for k, v in cfg.items())
            print(f"  python3 scripts/set_model_config.py {model} {model} {args}")


if __name__ == "__main__":
    main()

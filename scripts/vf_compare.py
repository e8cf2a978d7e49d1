#!/usr/bin/env python3
"""Issue 17's check: a completed variable font, instanced, against completing the instanced input.

For each weight W: fontTools' instancer makes the static instance of the input at W and of the
completed variable font at W; `fontcomplete` completes the input's instance (same options);
every new character of the variable completion that the static completion also built is drawn
from both at 64 px/em (FreeType through Pillow) and compared by ink IoU. Prints per weight the mean
IoU, the share under 0.90 and under 0.75, and the worst characters; writes a proof sheet of the
worst 48 per weight (variable instance | static completion, side by side) to OUT/worst-W.png.

    python3 scripts/vf_compare.py VF.ttf COMPLETED.ttf OUT [--weights 100,400,900]
        [--bin target/release/fontcomplete] [-- extra fontcomplete options]
"""
import argparse
import json
import os
import subprocess
import sys

from fontTools.ttLib import TTFont
from fontTools.varLib import instancer
import freetype
import numpy as np
from PIL import Image, ImageDraw, ImageFont

SIZE = 64


class Face:
    """A font drawn unhinted at SIZE px/em (FreeType, freetype-py): hinting would snap stems
    by the outline's point structure, which differs between two equal outlines."""

    def __init__(self, path):
        self.face = freetype.Face(path)
        self.face.set_pixel_sizes(SIZE, SIZE)

    def ink(self, ch):
        f = self.face
        f.load_char(ch, freetype.FT_LOAD_RENDER | freetype.FT_LOAD_NO_HINTING | freetype.FT_LOAD_NO_BITMAP)
        bm = f.glyph.bitmap
        img = Image.new("L", (SIZE * 2, SIZE * 2), 0)
        if bm.width and bm.rows:
            g = Image.frombytes("L", (bm.width, bm.rows), bytes(bm.buffer)) if bm.pitch == bm.width else Image.frombytes("L", (bm.pitch, bm.rows), bytes(bm.buffer)).crop((0, 0, bm.width, bm.rows))
            img.paste(g, (SIZE // 2 + f.glyph.bitmap_left, SIZE + SIZE // 2 - f.glyph.bitmap_top))
        return img


def iou(a, b):
    ia, ib = np.asarray(a) >= 128, np.asarray(b) >= 128
    union = np.count_nonzero(ia | ib)
    return np.count_nonzero(ia & ib) / union if union else 1.0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("vf")
    ap.add_argument("completed")
    ap.add_argument("out")
    ap.add_argument("--weights", default="100,400,900")
    ap.add_argument("--bin", default="target/release/fontcomplete")
    ap.add_argument("--report", help="the variable completion's --report: split the figures by whether the static "
                    "completion made the same choices (sequence, harvested source of every part)")
    ap.add_argument("extra", nargs="*")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    have = set(TTFont(a.vf).getBestCmap())
    new = sorted(set(TTFont(a.completed).getBestCmap()) - have)
    print(f"{len(new)} new characters in {a.completed}")
    rows = []
    for w in [float(x) for x in a.weights.split(",")]:
        tag = f"{w:g}"
        inst_in = os.path.join(a.out, f"input-{tag}.ttf")
        inst_vf = os.path.join(a.out, f"completed-{tag}.ttf")
        static = os.path.join(a.out, f"static-{tag}.ttf")
        instancer.instantiateVariableFont(TTFont(a.vf), {"wght": w}).save(inst_in)
        instancer.instantiateVariableFont(TTFont(a.completed), {"wght": w}).save(inst_vf)
        static_report = os.path.join(a.out, f"static-{tag}.json")
        subprocess.run([a.bin, inst_in, "-o", static, "--report", static_report, *a.extra], check=True, stderr=subprocess.DEVNULL)
        built = set(TTFont(static).getBestCmap()) - have
        both = [c for c in new if c in built]
        fv, fs = Face(inst_vf), Face(static)
        scores = [(iou(fv.ink(chr(c)), fs.ink(chr(c))), c) for c in both]
        scores.sort()
        mean = sum(s for s, _ in scores) / len(scores)
        under = lambda t: sum(s < t for s, _ in scores) / len(scores)
        print(f"wght {tag}: {len(scores)} characters (of {len(new)}; {len(built)} built by the static completion), "
              f"mean IoU {mean:.4f}, under 0.90 {100 * under(0.90):.1f} %, under 0.75 {100 * under(0.75):.1f} %")
        print("  worst: " + " ".join(f"{chr(c)} {s:.2f}" for s, c in scores[:16]))
        if a.report:
            def choices(path):
                r = json.load(open(path))
                return {ord(g["char"]): (g["sequence"], tuple(p.get("harvested_from") for p in g["parts"])) for g in r["generated"]}
            mine, theirs = choices(a.report), choices(static_report)
            same = [(s, c) for s, c in scores if mine.get(c) == theirs.get(c)]
            other = [(s, c) for s, c in scores if mine.get(c) != theirs.get(c)]
            for name, part in (("same choices", same), ("other choices", other)):
                if part:
                    m = sum(s for s, _ in part) / len(part)
                    print(f"  {name}: {len(part)} characters ({100 * len(part) / len(scores):.1f} %), mean IoU {m:.4f}, "
                          f"under 0.90 {100 * sum(s < 0.9 for s, _ in part) / len(part):.1f} %")
        rows.append((tag, mean))
        cell = 96
        sheet = Image.new("L", (cell * 2 * 8, cell * 6), 255)
        big_v, big_s = ImageFont.truetype(inst_vf, 80), ImageFont.truetype(static, 80)
        d = ImageDraw.Draw(sheet)
        for k, (s, c) in enumerate(scores[:48]):
            x, y = (k % 8) * cell * 2, (k // 8) * cell
            d.text((x + 4, y + 4), chr(c), font=big_v, fill=0)
            d.text((x + cell + 4, y + 4), chr(c), font=big_s, fill=90)
            d.text((x + 2, y + cell - 12), f"{s:.2f}", fill=0)
        sheet.save(os.path.join(a.out, f"worst-{tag}.png"))
    return rows


if __name__ == "__main__":
    sys.exit(0 if main() else 1)

#!/usr/bin/env python3
"""Calibration of the self-check (src/check.rs; docs/results.md, "The self-check").

Reads `fontcomplete eval --json` reports and relates each held-out character's self-check
(`chars[].checks`) to its true distance from the designer's glyph (`chars[].metrics` chamfer).

  # fit the model on the development fonts (needs numpy): prints the WEIGHTS, BIAS and
  # FLAG_BELOW of src/check.rs
  python3 scripts/check_calibration.py --fit DEV1.json DEV2.json
  # measure: per report, ROC AUC of the score, and the share of the tail (chamfer over 2 % of
  # the em) and of the other glyphs that the flag threshold catches
  python3 scripts/check_calibration.py R.json...

--placer picks the placer (default auto).
"""
import argparse, json, math

FLAG_SHARE = 0.10  # share of the glyphs under the line that the threshold may flag


def auc(pos, neg):
    """ROC AUC (Mann-Whitney U, ties averaged): the chance a far-off glyph scores worse."""
    if not pos or not neg:
        return float("nan")
    allv = sorted([(v, 1) for v in pos] + [(v, 0) for v in neg])
    rank, i, r_pos = 1, 0, 0.0
    while i < len(allv):
        j = i
        while j < len(allv) and allv[j][0] == allv[i][0]:
            j += 1
        r_pos += (rank + (j - i - 1) / 2) * sum(1 for k in range(i, j) if allv[k][1])
        rank += j - i
        i = j
    return (r_pos - len(pos) * (len(pos) + 1) / 2) / (len(pos) * len(neg))


def load(path, placer):
    r = json.load(open(path))
    k = r["placers"].index(placer)
    line, line4 = r["tail_px"]
    out = []
    for c in r["chars"]:
        m, ch = c["metrics"][k], c["checks"][k]
        if m is None or ch is None or "chamfer" not in m:
            continue
        out.append({"far": m["chamfer"] > line, "far4": m["chamfer"] > line4, "check": ch, "layout": c["layout"], "ch": c["ch"], "chamfer": m["chamfer"]})
    return out


def features(r):
    k, l = r["check"], r["layout"]
    # disagreement with the placer's own fallback, or with the reference (src/check.rs)
    fb = k.get("by_fallback", False)
    d = k["disagree"]
    # ink over the font's median, as a logarithm (a ratio; 1 when the font's is not known)
    ink = math.log(max(k.get("ink", 1.0), 1e-3))
    return [d if fb else 0.0, 0.0 if fb else d, k["overlap"], k["harvested"], float(l == "NL02"), float(l in ("NL04", "NL05")), k["rebuilt"], ink]


NONNEG = [0, 1, 2, 6]


def fit(rows):
    import numpy as np
    X = np.array([features(r) for r in rows])
    y = np.array([r["far"] for r in rows], float)
    mu, sd = X.mean(0), X.std(0) + 1e-9
    Z = np.hstack([(X - mu) / sd, np.ones((len(X), 1))])
    w = np.zeros(Z.shape[1])
    for _ in range(20000):
        p = 1 / (1 + np.exp(-Z @ w))
        w -= Z.T @ (p - y) / len(y) + 1e-3 * np.r_[w[:-1], 0]
        # Disagreement, overlap and the rebuild error are evidence of a defect only: more of them
        # never raises a glyph's score (the overlap retry has already acted on overlap, which can
        # leave its fitted weight below 0 on held-out characters; a glyph with parts on each
        # other must still not score better for it).
        w[NONNEG] = np.maximum(w[NONNEG], 0.0)
    wr = w[:-1] / sd
    b = w[-1] - float(np.sum(w[:-1] * mu / sd))
    scores = 1 - 1 / (1 + np.exp(-(X @ wr + b)))
    good = np.sort(scores[y == 0])
    flag_below = float(good[int(math.floor(FLAG_SHARE * len(good)))])
    print(f"const WEIGHTS: [f64; {len(wr)}] = [" + ", ".join(f"{v:.4f}" for v in wr) + "];")
    print(f"const BIAS: f64 = {b:.4f};")
    print(f"pub const FLAG_BELOW: f64 = {flag_below:.3f};")


def flag_below():
    import re, pathlib
    src = (pathlib.Path(__file__).resolve().parent.parent / "src" / "check.rs").read_text()
    return float(re.search(r"pub const FLAG_BELOW: f64 = ([0-9.]+);", src).group(1))


def report(name, rows, t):
    far = [r for r in rows if r["far"]]
    ok = [r for r in rows if not r["far"]]
    far4 = [r for r in rows if r["far4"]]
    a = auc([-r["check"]["score"] for r in far], [-r["check"]["score"] for r in ok])
    caught = sum(r["check"]["score"] < t for r in far) / max(1, len(far))
    caught4 = sum(r["check"]["score"] < t for r in far4) / max(1, len(far4))
    flagged = sum(r["check"]["score"] < t for r in ok) / max(1, len(ok))
    print(f"| {name} | {len(rows)} | {len(far) / max(1, len(rows)):.1%} | {a:.3f} | {caught:.1%} | {flagged:.1%} | {len(far4)} | {caught4:.0%} |")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--placer", default="auto")
    ap.add_argument("--fit", action="store_true")
    ap.add_argument("reports", nargs="+")
    a = ap.parse_args()
    data = [(p.rsplit("/", 1)[-1].removesuffix(".json"), load(p, a.placer)) for p in a.reports]
    if a.fit:
        fit([r for _, rows in data for r in rows])
        return
    t = flag_below()
    print(f"flag below {t} (src/check.rs)\n")
    print("| font | glyphs | over 2 % | AUC | over 2 % caught | others flagged | over 4 % | caught |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for name, rows in data:
        report(name, rows, t)


if __name__ == "__main__":
    main()

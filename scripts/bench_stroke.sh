#!/usr/bin/env bash
# Stroke compensation's cost: full Smiley Sans completion with the default (0.75) and without (0),
# interleaved (rep 1: k=0, k=0.75; rep 2: …) so that both see the same machine load; medians, and
# the ratio per placer. Release build.
#
#   cargo build --release && scripts/bench_stroke.sh     # REPS=3 PLACERS="auto geometric"
set -euo pipefail
cd "$(dirname "$0")/.."
REPS=${REPS:-3}
PLACERS=${PLACERS:-"auto geometric"}
OUT=${OUT:-target/bench-stroke}
FONT=${FONT:-/usr/share/fonts/truetype/smiley-sans/SmileySans-Oblique.ttf}
for rep in $(seq 1 "$REPS"); do
  for k in 0 0.75; do
    FONTS=$FONT PLACERS=$PLACERS THREADS=2 REPS=1 OUT="$OUT/k$k-r$rep" EXTRA="--stroke-compensation $k" \
      scripts/bench.sh > /dev/null 2>&1
  done
done
python3 - "$OUT" "$REPS" <<'PY'
import csv, statistics, sys
out, reps = sys.argv[1], int(sys.argv[2])
rows = {}
for k in ("0", "0.75"):
    for r in range(1, reps + 1):
        for row in csv.DictReader(open(f"{out}/k{k}-r{r}/runs.tsv"), delimiter="\t"):
            rows.setdefault((row["placer"], k), []).append(row)
print("| placer | stroke compensation | runs | wall s (median) | place+compose s | build s | peak RSS MB | output MB |")
print("|---|---|---|---|---|---|---|---|")
for (p, k), rs in rows.items():
    med = lambda c: statistics.median(float(x[c]) for x in rs)
    print(f"| {p} | {k} | {len(rs)} | {med('wall_s'):.2f} | {med('compose_s'):.2f} | {med('build_s'):.2f} | {med('peak_rss_mb'):.0f} | {med('out_mb'):.1f} |")
for p in sorted({p for p, _ in rows}):
    a = [float(x["wall_s"]) for x in rows[(p, "0.75")]]
    b = [float(x["wall_s"]) for x in rows[(p, "0")]]
    ratios = sorted(x / y for x, y in zip(a, b))
    print(f"\n{p}: wall-time ratio 0.75 / 0 per rep {', '.join(f'{r:.2f}' for r in ratios)} (median {statistics.median(ratios):.2f})")
PY

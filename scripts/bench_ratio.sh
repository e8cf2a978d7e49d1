#!/usr/bin/env bash
# Issue 16's check: full completions with the default placer against `--placer geometric
# --no-check`, interleaved round by round on the same machine (a shared host's speed drifts by
# ±10 % within minutes: a ratio is only meaningful between runs made next to each other).
#
#   cargo build --release && scripts/bench_ratio.sh                 # both fonts, 5 rounds
#   ROUNDS=3 FONTS=/path/a.ttf scripts/bench_ratio.sh
#   BASELINE=/tmp/old-fontcomplete scripts/bench_ratio.sh          # also an older binary, paired
#
# Per round: the default (and BASELINE's default, when given), then geometric --no-check with
# the binary under test; round 0 is a warm-up and not counted. Prints per font the medians of
# wall time, user CPU and peak RSS, and the per-round ratios default / geometric (and default /
# BASELINE). Raw runs go to $OUT/ratio-runs.tsv.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-target/release/fontcomplete}
ROUNDS=${ROUNDS:-5}
FONTS=${FONTS:-"/usr/share/fonts/truetype/smiley-sans/SmileySans-Oblique.ttf /usr/share/fonts/truetype/lxgw-wenkai/LXGWWenKai-Regular.ttf"}
OUT=${OUT:-target/bench}
BASELINE=${BASELINE:-}
mkdir -p "$OUT"
[ -x "$BIN" ] || { echo "no $BIN: cargo build --release first" >&2; exit 1; }
export SOURCE_DATE_EPOCH=${SOURCE_DATE_EPOCH:-1700000000}
runs="$OUT/ratio-runs.tsv"
printf 'font\tround\trun\twall_s\tuser_s\tsys_s\tpeak_kb\n' > "$runs"
for font in $FONTS; do
  name=$(basename "$font" | sed 's/\.[^.]*$//')
  for r in $(seq 0 "$ROUNDS"); do
    kinds=(default)
    [ -n "$BASELINE" ] && kinds+=(baseline)
    kinds+=(geometric)
    for k in "${kinds[@]}"; do
      case $k in
        default) cmd=("$BIN" "$font" -o "$OUT/$name.default.ttf");;
        baseline) cmd=("$BASELINE" "$font" -o "$OUT/$name.baseline.ttf");;
        geometric) cmd=("$BIN" "$font" -o "$OUT/$name.geometric.ttf" --placer geometric --no-check);;
      esac
      t=$( { /usr/bin/time -f '%e %U %S %M' "${cmd[@]}" --log error > /dev/null; } 2>&1 | tail -1 )
      printf '%s\t%s\t%s\t%s\n' "$name" "$r" "$k" "$(tr ' ' '\t' <<< "$t")" >> "$runs"
    done
  done
done
python3 - "$runs" <<'PY'
import csv, statistics, sys
rows = [r for r in csv.DictReader(open(sys.argv[1]), delimiter="\t") if r["round"] != "0"]
for font in dict.fromkeys(r["font"] for r in rows):
    by = {(r["round"], r["run"]): r for r in rows if r["font"] == font}
    rounds = sorted({k[0] for k in by}, key=int)
    kinds = [k for k in ("default", "baseline", "geometric") if (rounds[0], k) in by]
    print(f"{font} ({len(rounds)} rounds)")
    for k in kinds:
        w = [float(by[(r, k)]["wall_s"]) for r in rounds]
        u = [float(by[(r, k)]["user_s"]) for r in rounds]
        m = [int(by[(r, k)]["peak_kb"]) / 1024 for r in rounds]
        print(f"  {k:10s} wall {statistics.median(w):6.2f} s  user {statistics.median(u):6.2f} s  peak {statistics.median(m):5.0f} MiB")
    for other in [k for k in ("geometric", "baseline") if k in kinds]:
        q = [float(by[(r, "default")]["wall_s"]) / float(by[(r, other)]["wall_s"]) for r in rounds]
        print(f"  default / {other}: median {statistics.median(q):.2f} (rounds {min(q):.2f}–{max(q):.2f})")
PY

#!/usr/bin/env bash
# Benchmark: full completion of SmileySans Oblique and LXGW WenKai Regular with the release build.
# Per run: the CLI's stage times (load, plan, placer, place+compose, build, write), new glyphs,
# glyphs per second, peak RSS (/usr/bin/time -v). Every (font, placer, threads) is run REPS times;
# the table gives medians. Raw runs go to $OUT/runs.tsv, the medians to $OUT/medians.md.
#
#   cargo build --release && scripts/bench.sh            # REPS=3 PLACERS="auto harvest car geometric naive" THREADS="1 2"
#   FONTS=/path/a.ttf REPS=1 scripts/bench.sh            # a quick run on one font
#   EXTRA="--stroke-compensation 0" scripts/bench.sh      # extra arguments for every run
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-target/release/fontcomplete}
REPS=${REPS:-3}
THREADS=${THREADS:-"1 2"}
PLACERS=${PLACERS:-"auto harvest car geometric naive"}
FONTS=${FONTS:-"/usr/share/fonts/truetype/smiley-sans/SmileySans-Oblique.ttf /usr/share/fonts/truetype/lxgw-wenkai/LXGWWenKai-Regular.ttf"}
OUT=${OUT:-target/bench}
EXTRA=${EXTRA:-}
mkdir -p "$OUT"
[ -x "$BIN" ] || { echo "no $BIN: cargo build --release first" >&2; exit 1; }
# Only offer placers the CLI has.
avail=$("$BIN" --help | tr -d '\n' | sed -n 's/.*--placer <PLACER>.*possible values: \([^]]*\)\].*/\1/p' | tr -d ',')
runs="$OUT/runs.tsv"
printf 'font\tplacer\tthreads\trep\twall_s\tload_s\tplan_s\tplacer_s\tcompose_s\tbuild_s\twrite_s\tnew_glyphs\tglyphs_per_s\tpeak_rss_mb\tout_mb\n' > "$runs"
for font in $FONTS; do
  name=$(basename "$font" | sed 's/\.[^.]*$//')
  for placer in $PLACERS; do
    case " $avail " in *" $placer "*) ;; *) echo "skip placer $placer (not in this CLI: $avail)" >&2; continue;; esac
    for t in $THREADS; do
      for rep in $(seq 1 "$REPS"); do
        out="$OUT/$name.$placer.t$t.ttf"
        log="$OUT/$name.$placer.t$t.$rep.log"
        # shellcheck disable=SC2086
        /usr/bin/time -v "$BIN" "$font" -o "$out" --placer "$placer" --threads "$t" $EXTRA > /dev/null 2> "$log"
        line=$(grep '^wrote ' "$log" | tail -1)
        # "wrote OUT: 7924 → 65535 glyphs (…), placer P, in 9.1s (load 0.10s, plan 1.20s, …)"
        before=$(sed -n 's/.*: \([0-9]*\) → \([0-9]*\) glyphs.*/\1/p' <<< "$line")
        after=$(sed -n 's/.*: \([0-9]*\) → \([0-9]*\) glyphs.*/\2/p' <<< "$line")
        stage() { sed -n "s/.*[(, ]$1 \([0-9.]*\)s.*/\1/p" <<< "$line"; }
        wall=$(sed -n 's/.*Elapsed (wall clock) time (h:mm:ss or m:ss): \(.*\)/\1/p' "$log" | awk -F: '{ s=0; for (i=1;i<=NF;i++) s=s*60+$i; print s }')
        rss=$(sed -n 's/.*Maximum resident set size (kbytes): \([0-9]*\)/\1/p' "$log")
        new=$((after - before))
        printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$name" "$placer" "$t" "$rep" "$wall" \
          "$(stage load)" "$(stage plan)" "$(stage placer)" "$(stage place+compose)" "$(stage build)" "$(stage write)" \
          "$new" "$(awk -v n="$new" -v w="$wall" 'BEGIN { printf "%.0f", n / w }')" "$(awk -v r="$rss" 'BEGIN { printf "%.0f", r / 1024 }')" "$(awk -v b="$(stat -c %s "$out")" 'BEGIN { printf "%.1f", b / 1048576 }')" >> "$runs"
        tail -1 "$runs" >&2
      done
    done
  done
done
python3 - "$runs" > "$OUT/medians.md" <<'PY'
import csv, statistics, sys
rows = list(csv.DictReader(open(sys.argv[1]), delimiter="\t"))
cols = ["wall_s", "load_s", "plan_s", "placer_s", "compose_s", "build_s", "write_s", "new_glyphs", "glyphs_per_s", "peak_rss_mb", "out_mb"]
print("| font | placer | threads | runs | wall s | load | plan | placer | place+compose | build | write | new glyphs | glyphs/s | peak RSS MB | output MB |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
keys = []
for r in rows:
    k = (r["font"], r["placer"], r["threads"])
    if k not in keys:
        keys.append(k)
for k in keys:
    rs = [r for r in rows if (r["font"], r["placer"], r["threads"]) == k]
    med = []
    for c in cols:
        v = [float(r[c]) for r in rs if r[c]]
        m = statistics.median(v) if v else float("nan")
        med.append("%.0f" % m if c in ("new_glyphs", "glyphs_per_s", "peak_rss_mb") else "%.1f" % m if c == "out_mb" else "%.2f" % m)
    print("| %s | %s | %s | %d | %s |" % (k[0], k[1], k[2], len(rs), " | ".join(med)))
PY
cat "$OUT/medians.md"

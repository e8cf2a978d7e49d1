#!/usr/bin/env bash
# Checks that two builds of fontcomplete write the same bytes: for a refactor that must not change
# behaviour (issue 12), run it with the binary built before and the one built after.
#
#   scripts/check_identical.sh OLD_BIN NEW_BIN [OUT]      # OUT default: work-data/identical
#
# QUICK=1 leaves out the full LXGW WenKai / Smiley Sans completions. REUSE_OLD=1 keeps the
# outputs of OLD_BIN already in OUT/old (the same baseline binary gives the same bytes) and runs
# only NEW_BIN again.
#
# Cases: every placer on the three bundled fixtures (TrueType and both CFF flavours), full
# completions of LXGW WenKai and Smiley Sans with every placer (when the Debian fonts are
# installed), the companion font (-o with --split-output on the fixture), a --flatten run, and
# `eval --json` on the Smiley Sans fixture-free font (wall time removed). Reports (which carry
# timings) are compared with the timing fields removed. Exit 0 when every pair is identical.
set -euo pipefail
OLD=$1
NEW=$2
OUT=${3:-work-data/identical}
if [ "${REUSE_OLD:-0}" = 1 ]; then rm -rf "$OUT/new"; else rm -rf "$OUT"; fi
mkdir -p "$OUT/old" "$OUT/new"
export SOURCE_DATE_EPOCH=1700000000
PLACERS=(auto harvest car geometric naive)
cases=()
for fx in fonts-fixtures/LXGWWenKai-subset.ttf fonts-fixtures/SmileySans-subset.ttf \
          fonts-fixtures/NotoSansSC-subset.otf fonts-fixtures/NotoSansSC-namekeyed-subset.otf; do
  ext=${fx##*.}
  base=$(basename "$fx" ".$ext")
  for p in "${PLACERS[@]}"; do
    cases+=("$base-$p.$ext|$fx|--placer $p")
  done
done
cases+=("LXGWWenKai-subset-flatten.ttf|fonts-fixtures/LXGWWenKai-subset.ttf|--flatten")
cases+=("LXGWWenKai-subset-k0.ttf|fonts-fixtures/LXGWWenKai-subset.ttf|--stroke-compensation 0")
FULL=(/usr/share/fonts/truetype/lxgw-wenkai/LXGWWenKai-Regular.ttf /usr/share/fonts/truetype/smiley-sans/SmileySans-Oblique.ttf)
[ "${QUICK:-0}" = 1 ] && FULL=()
for full in "${FULL[@]}"; do
  [ -f "$full" ] || { echo "missing $full (apt-get install fonts-lxgw-wenkai fonts-smiley-sans)"; exit 1; }
  base=$(basename "$full" .ttf)
  for p in "${PLACERS[@]}"; do
    cases+=("$base-$p.ttf|$full|--placer $p")
  done
done

status=0
compare() { # name
  if cmp -s "$OUT/old/$1" "$OUT/new/$1"; then
    echo "same     $1"
  else
    echo "DIFFERS  $1"
    status=1
  fi
}
# Drops the fields that hold wall times from a JSON report, and the old/new directory from paths.
strip_times() {
  python3 - "$1" <<'EOF'
import json, sys
p = sys.argv[1]
d = json.load(open(p))
def strip(x):
    if isinstance(x, dict):
        return {k: strip(v) for k, v in x.items() if k not in ("timings_ms", "seconds")}
    if isinstance(x, list):
        return [strip(v) for v in x]
    if isinstance(x, str):
        return x.replace("/old/", "/SIDE/").replace("/new/", "/SIDE/")
    return x
json.dump(strip(d), open(p, "w"), indent=1, sort_keys=True, ensure_ascii=False)
EOF
}

for c in "${cases[@]}"; do
  IFS='|' read -r name input args <<< "$c"
  for side in old new; do
    bin=$OLD; [ $side = new ] && bin=$NEW
    [ $side = old ] && [ "${REUSE_OLD:-0}" = 1 ] && [ -f "$OUT/old/$name.json" ] && continue
    # shellcheck disable=SC2086
    "$bin" "$input" -o "$OUT/$side/$name" --report "$OUT/$side/$name.json" --log warn $args
    strip_times "$OUT/$side/$name.json"
  done
  compare "$name"
  compare "$name.json"
done

# Companion font: -o and --split-output together (the main output is capped by --max-new).
for side in old new; do
  bin=$OLD; [ $side = new ] && bin=$NEW
  [ $side = old ] && [ "${REUSE_OLD:-0}" = 1 ] && [ -f "$OUT/old/split.json" ] && continue
  "$bin" fonts-fixtures/LXGWWenKai-subset.ttf -o "$OUT/$side/split-main.ttf" --max-new 300 \
    --split-output "$OUT/$side/split-ext.ttf" --report "$OUT/$side/split.json" --log warn
  strip_times "$OUT/$side/split.json"
done
compare split-main.ttf
compare split-ext.ttf
compare split.json

# Eval: figures per character with every placer (Smiley Sans: 897 held-out characters).
for side in old new; do
  bin=$OLD; [ $side = new ] && bin=$NEW
  [ $side = old ] && [ "${REUSE_OLD:-0}" = 1 ] && [ -f "$OUT/old/eval-fixture.json" ] && continue
  "$bin" eval /usr/share/fonts/truetype/smiley-sans/SmileySans-Oblique.ttf \
    --placer auto,harvest,car,geometric,naive --json > "$OUT/$side/eval-smiley.json"
  strip_times "$OUT/$side/eval-smiley.json"
  "$bin" eval fonts-fixtures/LXGWWenKai-subset.ttf --placer auto,harvest,car,geometric,naive \
    --layouts NL01,NL02,NL03,NL04,NL05 --json > "$OUT/$side/eval-fixture.json"
  strip_times "$OUT/$side/eval-fixture.json"
done
compare eval-smiley.json
compare eval-fixture.json

if [ $status = 0 ]; then echo "all identical"; else echo "some outputs differ"; fi
exit $status

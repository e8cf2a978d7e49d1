#!/usr/bin/env bash
# The CAR acceptance measurement (docs/results.md, "CAR vs geometric"): one `fontcomplete eval`
# run per font — the training font's held-out 20 % and four fonts CAR never saw — with the shipped
# models, every placer of interest in the same run, NL01/NL02/NL03, and proof sheets (16 sample
# characters per layout = 48 per font, plus best/worst strips per placer).
#
#   scripts/eval_fonts.sh [BIN] [OUT]        # default target/debug/fontcomplete, work-data/eval
set -euo pipefail
BIN=${1:-target/debug/fontcomplete}
OUT=${2:-work-data/eval}
PLACERS=${PLACERS:-car,geometric,auto,harvest}
mkdir -p "$OUT"
# shellcheck source=scripts/fonts.sh
source "$(dirname "$0")/fonts.sh"
fonts=("${ACCEPTANCE_FONTS[@]}")
for f in "${fonts[@]}"; do
  IFS='|' read -r name path index <<< "$f"
  "$BIN" eval "$path" --index "$index" --placer "$PLACERS" --layouts NL01,NL02,NL03 \
    --proof "$OUT/$name" --proof-columns 16 --json > "$OUT/$name.json"
  echo "$name done"
done

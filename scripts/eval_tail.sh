#!/usr/bin/env bash
# The tail measurement (docs/results.md, "The tail"): one `fontcomplete eval` run per font on the
# seven fonts of issue 13 — the two development fonts first (Noto Serif CJK SC, TW-Kai: every
# choice is made on these), then the five acceptance fonts — with the default placer and CAR, per
# character figures (--json) and proof sheets that open with each placer's worst 48. Then
# `python3 scripts/tail_share.py OUT/*.json` prints the shares over 2 % and 4 % of the em.
#
#   scripts/eval_tail.sh [BIN] [OUT]        # default target/release/fontcomplete, work-data/tail
#   PLACERS=auto EVAL_ARGS=--nested scripts/eval_tail.sh BIN OUT   # other placers, more eval flags
set -euo pipefail
BIN=${1:-target/release/fontcomplete}
OUT=${2:-work-data/tail}
mkdir -p "$OUT"
# shellcheck source=scripts/fonts.sh
source "$(dirname "$0")/fonts.sh"
fonts=("${DEV_FONTS[@]}" "${ACCEPTANCE_FONTS[@]}")
for f in "${fonts[@]}"; do
  IFS='|' read -r name path index <<< "$f"
  # shellcheck disable=SC2086 # EVAL_ARGS is a list of flags
  "$BIN" eval "$path" --index "$index" --placer "${PLACERS:-auto,car}" --json ${EVAL_ARGS:-} \
    --proof "$OUT/$name" --proof-columns 16 > "$OUT/$name.json"
  echo "$name done"
done

#!/usr/bin/env bash
# The paper's ablations (docs/results.md, "Ablations"), on Noto Sans CJK SC Regular, in the
# paper's formulation (centred part images). Short runs: every variant of one ablation gets the
# same data, epochs and start, so the rows compare with each other, not with the shipped models.
# Each run trains into work-data/ablations/NAME.safetensors and is then measured by
# `fontcomplete eval` (held-out 20 %, seed 30 = the training's validation split) into NAME.json.
#
#   scripts/ablations.sh [BIN] [THREADS] [GROUP...]     groups: losses fusion switcher three fusion-prior
set -euo pipefail
BIN=${1:-target/debug/fontcomplete}
THREADS=${2:-1}
shift $(( $# > 2 ? 2 : $# )) || true
GROUPS_=${*:-losses fusion switcher three fusion-prior}
FONT=/usr/share/fonts/opentype/noto/NotoSansCJK-Regular.ttc
D=${ABL_DIR:-work-data/ablations}
mkdir -p "$D"
run() { # name layout eval-layouts train-args...
  local name=$1 layout=$2 evl=$3; shift 3
  "$BIN" train "$FONT" --index 2 --layout "$layout" --threads "$THREADS" -o "$D/$name.safetensors" "$@" \
    2>&1 | grep -v '^\s*$' > "$D/$name.log"
  "$BIN" eval "$FONT" --index 2 --placer car --model "$D/$name.safetensors" --layouts "$evl" --threads "$THREADS" --json > "$D/$name.json"
  echo "$name done"
}
for g in $GROUPS_; do
  case $g in
  losses) # NL03 (as the paper), from the centred NL01 extractor like the shipped NL03 model.
    # --flip 0: NL03 was not flipped when these ran (flips with mirrored variants came later).
    common=(--init models/centred/car-nl01.safetensors --reset-head --epochs 8 --flip 0)
    run loss-pixel NL03 NL03 "${common[@]}" --overlap 0 --centroid 0 --inertia 0
    run loss-centroid NL03 NL03 "${common[@]}" --overlap 0 --inertia 0
    run loss-inertia NL03 NL03 "${common[@]}" --overlap 0
    run loss-overlap NL03 NL03 "${common[@]}"
    ;;
  fusion) # NL01 from scratch on 4,000 training characters.
    for f in stack adain attention none; do
      run fusion-$f NL01 NL01 --fusion $f --limit 4000 --epochs 4
    done
    ;;
  fusion-prior) # NL01 in the shipped (prior) frame: the centred NL01 extractor, fusion and
    # regressor fresh, 1 epoch on all training characters.
    for f in stack adain attention none; do
      run fusion-prior-$f NL01 NL01 --frame prior --init models/centred/car-nl01.safetensors --reset-regressor --fusion $f --epochs 1
    done
    ;;
  switcher) # NL02 from the centred NL01 model with and without the switcher, and from scratch.
    run switcher-on NL02 NL02 --init models/centred/car-nl01.safetensors --epochs 4
    run switcher-off NL02 NL02 --init models/centred/car-nl01.safetensors --no-switcher --epochs 4
    run switcher-scratch NL02 NL02 --epochs 4
    ;;
  three) # Three-part models from scratch vs iterative invocation of the centred NL01/NL02 models.
    run three-nl04 NL04 NL04 --epochs 30
    run three-nl05 NL05 NL05 --epochs 30
    "$BIN" eval "$FONT" --index 2 --placer car --model models/centred/car-nl01.safetensors,models/centred/car-nl02.safetensors \
      --layouts NL04,NL05 --threads "$THREADS" --json > "$D/iterative.json"
    echo "iterative done"
    ;;
  esac
done

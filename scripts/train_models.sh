#!/usr/bin/env bash
# Trains the shipped CAR models (prior frame: a correction of the font's own geometric
# placement, see models/README.md) on Noto Sans CJK SC Regular (face 2 of the Debian
# fonts-noto-cjk collection). Reproduces models/car-nl0{1,2,3}.safetensors.
#
#   scripts/train_models.sh [BIN] [THREADS]
#
# BIN defaults to target/debug/fontcomplete (the dev profile builds dependencies at opt-level 3).
# The NL01/NL02/NL03 runs are independent (each starts from the centred model of its own class,
# with a fresh zero/identity last layer) and run one after the other. As run here NL01 went in two
# steps (--epochs 6, then --resume with the same arguments and --epochs 12, stopped after epoch 10);
# NL03 was trained with the same arguments into work-data/nl03x/noflip-nocm.safetensors and copied.
set -euo pipefail
BIN=${1:-target/debug/fontcomplete}
THREADS=${2:-1}
FONT=/usr/share/fonts/opentype/noto/NotoSansCJK-Regular.ttc
mkdir -p work-data/train
train() { # layout epochs init [extra args]
  local layout=$1 epochs=$2 init=$3; shift 3
  "$BIN" train "$FONT" --index 2 --layout "$layout" --frame prior --init "$init" --reset-head \
    --epochs "$epochs" --threads "$THREADS" -o "models/car-$(echo "$layout" | tr A-Z a-z).safetensors" "$@" \
    2>&1 | tee "work-data/train/$layout.log"
}
train NL01 10 models/centred/car-nl01.safetensors
train NL02 10 models/centred/car-nl02.safetensors
# NL03: pixel + overlap losses only, no flips (chosen on the development font Noto Serif SC over
# the paper's centroid/inertia weights and over flips; models/README.md, "NL03 selection").
train NL03 15 models/centred/car-nl03.safetensors --centroid 0 --inertia 0 --flip 0
# Inference-only correction scales (chosen on the development fonts Noto Serif SC and TW-Kai, not on
# the acceptance fonts; models/README.md "Correction scale"): NL01/NL02 stay at 1.0, NL03 is
#   python3 scripts/calibrate_scale.py target/debug/fontcomplete NL03   # prints the command below
python3 scripts/set_model_config.py models/car-nl03.safetensors models/car-nl03.safetensors \
  correction_scale=0.75 'variant_scale=[0.0,0.5,0.75,0.75,0.75,0.75,1.0,0.75,0.75]'

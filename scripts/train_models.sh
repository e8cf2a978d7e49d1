#!/usr/bin/env bash
# Trains the shipped CAR models (prior frame: a correction of the font's own geometric
# placement, see models/README.md) on Noto Sans CJK SC Regular (face 2 of the Debian
# fonts-noto-cjk collection). Reproduces models/car-nl0{1,2,3}.safetensors.
#
#   scripts/train_models.sh [BIN] [THREADS]
#
# BIN defaults to target/debug/fontcomplete (the dev profile builds dependencies at opt-level 3).
# The NL01/NL02/NL03 runs are independent (each starts from the centred model of its own class,
# with a fresh zero/identity last layer) and run one after the other.
set -euo pipefail
BIN=${1:-target/debug/fontcomplete}
THREADS=${2:-1}
FONT=/usr/share/fonts/opentype/noto/NotoSansCJK-Regular.ttc
mkdir -p work-data/train
train() { # layout epochs init
  "$BIN" train "$FONT" --index 2 --layout "$1" --frame prior --init "$3" --reset-head \
    --epochs "$2" --threads "$THREADS" -o "models/car-$(echo "$1" | tr A-Z a-z).safetensors" \
    2>&1 | tee "work-data/train/$1.log"
}
train NL01 10 models/centred/car-nl01.safetensors
train NL02 10 models/centred/car-nl02.safetensors
train NL03 15 models/centred/car-nl03.safetensors

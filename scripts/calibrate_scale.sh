#!/usr/bin/env bash
# Calibrates the inference-only correction scale of the shipped CAR models on the development
# font Noto Serif CJK SC (song; not one of the fonts the models are accepted on): for each class,
# copies of the model with correction_scale in {0.5, 0.75, 1, 1.25} are evaluated on its held-out
# characters; the best IoU (chamfer breaking ties) is the value to ship
# (`scripts/set_model_config.py models/car-nl0X.safetensors models/car-nl0X.safetensors correction_scale=S`).
#
#   scripts/calibrate_scale.sh [BIN]
set -euo pipefail
BIN=${1:-target/debug/fontcomplete}
DEV=/usr/share/fonts/opentype/noto/NotoSerifCJK-Regular.ttc
T=$(mktemp -d)
for l in nl01 nl02 nl03; do
  for s in 0.5 0.75 1.0 1.25; do
    python3 scripts/set_model_config.py "models/car-$l.safetensors" "$T/car-$l.safetensors" correction_scale=$s
    "$BIN" eval "$DEV" --index 2 --placer car,geometric --layouts "${l^^}" --model "$T/car-$l.safetensors" --json > "$T/$l-$s.json"
    python3 -c "
import json,sys; r=json.load(open('$T/$l-$s.json')); row=[x for x in r['rows'] if x['layout']=='${l^^}'][0]
c=row['placers']['car']; g=row['placers']['geometric']
print(f\"${l^^} scale $s: car IoU {c['iou']:.4f} chamfer {c['chamfer']:.3f} | geometric {g['iou']:.4f} {g['chamfer']:.3f}\")"
  done
done
rm -rf "$T"

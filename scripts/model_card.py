#!/usr/bin/env python3
"""Prints the per-epoch training record of CAR model files (the `fontcomplete.train` metadata that
`fontcomplete train` writes into every .safetensors) as Markdown tables, for models/README.md.

    python3 scripts/model_card.py models/car-nl01.safetensors [more.safetensors ...]
"""
import json
import struct
import sys


def metadata(path):
    with open(path, "rb") as f:
        n = struct.unpack("<Q", f.read(8))[0]
        return json.loads(f.read(n)).get("__metadata__", {})


def main(paths):
    for p in paths:
        md = metadata(p)
        cfg = json.loads(md["fontcomplete.car"])
        rec = json.loads(md.get("fontcomplete.train", "{}"))
        if not rec:
            print(f"**{p}**: no training record\n")
            continue
        args = rec["config"]
        eps = rec["epochs"]
        total = sum(e["seconds"] for e in eps) / 60
        init = args.get("init")
        print(f"**{cfg['layout']}** (`{p}`) — {rec['train_samples']} train / {rec['val_samples']} val, "
              f"{len(eps)} epochs, {total:.1f} min, mean step {rec['mean_step_seconds']:.2f} s "
              f"(batch {args['batch']}, {args['threads'] or 'all'} thread(s)), frame {cfg.get('frame', 'centred')}, "
              f"fusion {cfg['fusion']}, init {init}{' (head reset)' if args.get('reset_head') else ''}\n")
        print("| epoch | lr | train loss | pixel | overlap | centroid | inertia | val MAE | val RMSE | val IoU | s |")
        print("|---|---|---|---|---|---|---|---|---|---|---|")
        for e in eps:
            t, v = e["train_loss"], e["val"]["all"]
            print(f"| {e['epoch']} | {e['lr']:.1e} | {t['total']:.4f} | {t['pixel']:.4f} | {t['overlap']:.4f} | "
                  f"{t['centroid']:.4f} | {t['inertia']:.5f} | {v['mae']:.4f} | {v['rmse']:.4f} | {v['iou']:.4f} | {e['seconds']:.0f} |")
        print()


if __name__ == "__main__":
    main(sys.argv[1:])

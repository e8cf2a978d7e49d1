#!/usr/bin/env python3
"""Sets fields of a CAR model file's configuration (the `fontcomplete.car` metadata JSON of the
safetensors file), e.g. the inference-only `correction_scale`; tensors are copied unchanged.

    python3 scripts/set_model_config.py IN.safetensors OUT.safetensors correction_scale=0.75
"""
import json
import struct
import sys


def main(src, dst, assignments):
    with open(src, "rb") as f:
        n = struct.unpack("<Q", f.read(8))[0]
        header = json.loads(f.read(n))
        data = f.read()
    cfg = json.loads(header["__metadata__"]["fontcomplete.car"])
    for a in assignments:
        k, v = a.split("=", 1)
        cfg[k] = json.loads(v)
    header["__metadata__"]["fontcomplete.car"] = json.dumps(cfg, separators=(",", ":"))
    h = json.dumps(header, separators=(",", ":")).encode()
    h += b" " * (-len(h) % 8)
    with open(dst, "wb") as f:
        f.write(struct.pack("<Q", len(h)))
        f.write(h)
        f.write(data)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], sys.argv[3:])

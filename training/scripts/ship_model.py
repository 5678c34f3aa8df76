#!/usr/bin/env python3
"""Copy a trained model folder into the binary's built-in models, with f16 weights.

Usage: python training/scripts/ship_model.py MODEL_DIR crates/mocap-model/models/NAME

Writes NAME/model.json (unchanged but for a `shipped` note) and NAME/model.safetensors with
every floating tensor stored as float16 (half the size; mocap-model widens to f32 on load).
Prints the largest absolute change that the f16 rounding made, so the precision loss is known.
"""
import json
import sys
from pathlib import Path

import torch
from safetensors.torch import load_file, save_file


def main() -> int:
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    src, dst = Path(sys.argv[1]), Path(sys.argv[2])
    tensors = load_file(str(src / "model.safetensors"))
    out, worst = {}, 0.0
    for k, v in tensors.items():
        if v.is_floating_point():
            h = v.to(torch.float16)
            worst = max(worst, (h.float() - v.float()).abs().max().item())
            out[k] = h.contiguous()
        else:
            out[k] = v.contiguous()
    meta = json.loads((src / "model.json").read_text())
    meta.setdefault("training", {})["shipped"] = {"weights": "float16", "max_abs_rounding": worst}
    dst.mkdir(parents=True, exist_ok=True)
    save_file(out, str(dst / "model.safetensors"))
    (dst / "model.json").write_text(json.dumps(meta, indent=1) + "\n")
    size = (dst / "model.safetensors").stat().st_size
    print(json.dumps({"model": meta.get("name"), "bytes": size, "max_abs_rounding": worst}))
    return 0


if __name__ == "__main__":
    sys.exit(main())

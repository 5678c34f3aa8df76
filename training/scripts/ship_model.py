#!/usr/bin/env python3
"""Copy a trained model folder into the binary's built-in models, with f16 weights.

Usage: python training/scripts/ship_model.py MODEL_DIR crates/mocap-model/models/NAME [--step N]

Writes NAME/model.json (unchanged but for a `shipped` note and the labelling step) and
NAME/model.safetensors with
every floating tensor stored as float16 (half the size; mocap-model widens to f32 on load).
Prints the largest absolute change that the f16 rounding made, so the precision loss is known.
"""
import json
import sys
from pathlib import Path

import torch
from safetensors.torch import load_file, save_file


def main() -> int:
    args = sys.argv[1:]
    step = 15
    if "--step" in args:
        i = args.index("--step")
        step = int(args[i + 1])
        del args[i : i + 2]
    if len(args) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    src, dst = Path(args[0]), Path(args[1])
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
    # The step only places windows (features do not depend on it): training used a sparse
    # step (one window per trajectory piece or so); labelling spreads windows of 10 frames
    # at most 15 apart over every piece (both ends seen; same accuracy as a step of 10 with
    # a third fewer windows).
    trained_step = meta["features"].get("step")
    meta["features"]["step"] = step
    meta.setdefault("training", {})["shipped"] = {
        "weights": "float16",
        "max_abs_rounding": worst,
        "trained_with_step": trained_step,
        "labelling_step": step,
    }
    dst.mkdir(parents=True, exist_ok=True)
    save_file(out, str(dst / "model.safetensors"))
    (dst / "model.json").write_text(json.dumps(meta, indent=1) + "\n")
    size = (dst / "model.safetensors").stat().st_size
    print(json.dumps({"model": meta.get("name"), "bytes": size, "max_abs_rounding": worst}))
    return 0


if __name__ == "__main__":
    sys.exit(main())

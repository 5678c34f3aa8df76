#!/usr/bin/env python3
"""Write the torch/Rust parity fixture (crates/mocap-model/tests/fixtures/parity/README.md).

Output (default: crates/mocap-model/tests/fixtures/parity/ of this repository):
``model.json``, ``model.safetensors``, ``model.pt`` (a small LabelNet, L=3 H=64 FC=64 F=38 C=12,
briefly trained on random data so that BatchNorm running statistics are non-trivial and the
probabilities are far from uniform) and ``io.safetensors`` with ``x`` f32 [B,T,F] (zero after
each length), ``lengths`` i64 [B] (varied, many < T), ``logits`` f32 [B,C] and ``probs`` f32 [B,C]
computed by torch in eval mode.

    python training/scripts/make_parity_fixture.py [--out DIR] [--seed 0]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "training"))

import torch  # noqa: E402
from safetensors.torch import save_file  # noqa: E402

from mocap_train.export import write_model  # noqa: E402
from mocap_train.model import Architecture, LabelNet  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=ROOT / "crates/mocap-model/tests/fixtures/parity")
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    L, H, FC, C, B, T = 3, 64, 64, 12, 64, 10
    # a real mocap-features FeatureConfig: variant relative, K = 6 neighbours -> F = 2 + 6 K = 38
    features = {"variant": "relative", "neighbours": 6, "window": T, "step": 5, "max_gap": 3,
                "filter": {"enabled": True, "order": 2, "cutoff_hz": 6.0},
                "scales": {"position": 0.1145, "velocity": 0.0116, "acceleration": 0.0130,
                           "own_velocity": 0.0070, "own_acceleration": 0.0100, "windows": 5000},
                "unlabelled_class": False, "markerset": "parity", "rate_scaled": True, "vertical": "auto",
                "heading_min_speed": 0.2, "exclude_model_outputs": True}
    F = 2 + 6 * features["neighbours"]
    torch.manual_seed(a.seed)
    torch.set_num_threads(1)
    model = LabelNet(Architecture(input_size=F, classes=C, hidden=H, layers=L, fc=FC, dropout=0.17))

    # brief training on a random but learnable problem: class means in feature space
    means = torch.randn(C, F) * 0.4
    opt = torch.optim.Adam(model.parameters(), lr=3e-3)
    model.train()
    for _ in range(60):
        y = torch.randint(0, C, (32,))
        lengths = torch.randint(1, T + 1, (32,))
        x = means[y][:, None, :] + torch.randn(32, T, F)
        x[torch.arange(T)[None, :] >= lengths[:, None]] = 0
        loss = torch.nn.functional.cross_entropy(model(x, lengths), y)
        opt.zero_grad()
        loss.backward()
        opt.step()
    with torch.no_grad():  # make every BN parameter clearly non-default
        model.bn.weight.mul_(torch.empty(FC).uniform_(0.7, 1.3))
        model.bn.bias.add_(torch.empty(FC).uniform_(-0.2, 0.2))
    model.eval()

    y = torch.arange(B) % C
    lengths = torch.tensor([T if i % 3 == 0 else 1 + (i * 7) % T for i in range(B)], dtype=torch.int64)
    x = means[y][:, None, :] + torch.randn(B, T, F)
    x[torch.arange(T)[None, :] >= lengths[:, None]] = 0
    with torch.inference_mode():
        logits = model(x, lengths)
        probs = torch.softmax(logits, dim=-1)

    classes = [f"M{i:02d}" for i in range(C)]
    manifest = {
        "classes": classes,
        "markerset": {"name": "parity", "markers": [{"label": c, "description": f"parity marker {c}"} for c in classes]},
        "config": features,
    }
    summary = {"data": {"name": "random (make_parity_fixture.py)"}, "preset": "parity", "epochs": 0,
               "metrics": {"final_train_loss": float(loss.detach())}, "time_s": 0.0, "seed": a.seed,
               "torch": torch.__version__}
    write_model(a.out, model, manifest, summary, name="parity")
    save_file({"x": x.contiguous(), "lengths": lengths, "logits": logits.contiguous(), "probs": probs.contiguous()},
              str(a.out / "io.safetensors"))
    pmax = probs.max(1).values
    info = {"out": str(a.out.relative_to(ROOT)) if a.out.is_relative_to(ROOT) else str(a.out),
            "B": B, "T": T, "F": F, "C": C, "short": int((lengths < T).sum()),
            "max_prob_mean": round(float(pmax.mean()), 4), "max_prob_min": round(float(pmax.min()), 4),
            "bn_running_var_range": [round(float(model.bn.running_var.min()), 4), round(float(model.bn.running_var.max()), 4)],
            "bytes": sum(p.stat().st_size for p in a.out.iterdir())}
    print(json.dumps(info))
    return 0


if __name__ == "__main__":
    sys.exit(main())

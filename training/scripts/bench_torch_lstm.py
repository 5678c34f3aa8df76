#!/usr/bin/env python3
"""Torch inference throughput of the labelling network, for the side-by-side comparison with
the Rust (candle / hand-written) implementations in crates/mocap-model.

Default case: 3,000 windows, T=10, F=120, LSTM 3x256, FC 256, 39 classes, eval mode under
``torch.inference_mode()``, batch = all windows, threads 1 and 2, best of ``--repeat`` runs.
Prints one JSON object: {"case": {...}, "results": [{"threads", "seconds", "windows_per_s"}, ...]}.

    python training/scripts/bench_torch_lstm.py [--windows 3000] [--T 10] [--F 120] [--threads 1,2]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import torch  # noqa: E402

from mocap_train.model import Architecture, LabelNet  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--windows", type=int, default=3000)
    ap.add_argument("--T", type=int, default=10)
    ap.add_argument("--F", type=int, default=120)
    ap.add_argument("--hidden", type=int, default=256)
    ap.add_argument("--layers", type=int, default=3)
    ap.add_argument("--fc", type=int, default=256)
    ap.add_argument("--classes", type=int, default=39)
    ap.add_argument("--batch", type=int, default=0, help="0 = all windows in one batch")
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--short", type=float, default=0.0, help="fraction of windows shorter than T (packing)")
    a = ap.parse_args()

    torch.manual_seed(0)
    model = LabelNet(Architecture(a.F, a.classes, a.hidden, a.layers, a.fc, 0.17)).eval()
    x = torch.randn(a.windows, a.T, a.F)
    lengths = torch.full((a.windows,), a.T, dtype=torch.int64)
    n_short = int(a.short * a.windows)
    if n_short:
        lengths[:n_short] = torch.randint(1, a.T, (n_short,))
    batch = a.batch or a.windows
    results = []
    for th in [int(t) for t in a.threads.split(",")]:
        torch.set_num_threads(th)
        best = float("inf")
        with torch.inference_mode():
            model(x[:batch], lengths[:batch])  # warm-up
            for _ in range(a.repeat):
                t0 = time.perf_counter()
                for lo in range(0, a.windows, batch):
                    model(x[lo:lo + batch], lengths[lo:lo + batch])
                best = min(best, time.perf_counter() - t0)
        results.append({"threads": th, "seconds": round(best, 4), "windows_per_s": round(a.windows / best, 1)})
    case = {"windows": a.windows, "T": a.T, "F": a.F, "hidden": a.hidden, "layers": a.layers, "fc": a.fc,
            "classes": a.classes, "batch": batch, "short_fraction": a.short, "repeat": a.repeat,
            "torch": torch.__version__}
    print(json.dumps({"case": case, "results": results}))
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""Compare the training presets on a synthetic-but-learnable windows problem.

Writes a toy windows export (docs/FORMATS.md), trains each preset on it with the thesis network and
prints/writes a JSON with per-epoch validation curves, wall time and training throughput.

    python training/scripts/bench_presets.py --windows 50000 --epochs 3 --out bench.json
    python training/scripts/bench_presets.py --throughput-only --windows 4000
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import torch  # noqa: E402

from mocap_train.data import load_windows, write_windows  # noqa: E402
from mocap_train.toy import make_toy  # noqa: E402
from mocap_train.train import make_config, train  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--windows", type=int, default=50000)
    ap.add_argument("--features", type=int, default=100)
    ap.add_argument("--classes", type=int, default=39)
    ap.add_argument("--trials", type=int, default=40)
    ap.add_argument("--noise", type=float, default=2.0)
    ap.add_argument("--epochs", type=int, default=3, help="epochs actually run per preset")
    ap.add_argument("--presets", default="thesis,fast")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--override", action="append", default=[], help="preset:key=value (e.g. fast:batch=256)")
    ap.add_argument("--out", type=Path)
    args = ap.parse_args()

    d = make_toy(n=args.windows, T=10, F=args.features, C=args.classes, trials=args.trials,
                 noise=args.noise, seed=1)
    classes = d.pop("classes")
    results = {"windows": args.windows, "features": args.features, "classes": args.classes,
               "trials": args.trials, "noise": args.noise, "threads": args.threads,
               "torch": torch.__version__, "runs": []}
    with tempfile.TemporaryDirectory() as tmp:
        write_windows(Path(tmp) / "w", classes=classes, **d)
        ws = load_windows(Path(tmp) / "w")
        for name in args.presets.split(","):
            preset, _, tag = name.partition("@")
            over = {}
            for o in args.override:
                p, _, kv = o.partition(":")
                if p == name:
                    k, _, v = kv.partition("=")
                    over[k] = type(getattr(make_config(preset), k))(v)
            cfg = make_config(preset, threads=args.threads, **over)
            t0 = time.perf_counter()
            c0 = time.process_time()
            r = train(ws, Path(tmp) / f"m-{name}", cfg, stop_after=args.epochs, export=False, progress=False)
            run = {"preset": name, "config": {k: getattr(cfg, k) for k in ("optimizer", "lr", "batch", "schedule", "epochs")},
                   "wall_s": round(time.perf_counter() - t0, 1), "cpu_s": round(time.process_time() - c0, 1),
                   "curve": [{k: h[k] for k in ("epoch", "train_loss", "train_acc", "val_loss", "val_acc", "time_s", "windows_per_s", "train_cpu_s")}
                             for h in r.history]}
            results["runs"].append(run)
            print(json.dumps(run), flush=True)
    if args.out:
        args.out.write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Command line: ``python -m mocap_train {train,tune,convert,interpolate,presets} ...``.

Exit codes: 0 ok, 1 training/settings error, 2 usage or bad data, 3 optional dependency missing
(ray for ``tune``).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def _add_common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--windows", required=True, type=Path, help="folder written by `mocap-label windows`")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=0, help="torch threads (0 = all cores)")


def _overrides(a: argparse.Namespace) -> dict:
    keys = ("epochs", "batch", "optimizer", "lr", "momentum", "weight_decay", "schedule", "grad_clip",
            "hidden", "layers", "fc", "dropout", "val_fraction", "test_fraction", "epoch_windows")
    return {k: getattr(a, k, None) for k in keys}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m mocap_train", description="Train the mocap-label LSTM labeller.")
    sub = ap.add_subparsers(dest="cmd", required=True)

    t = sub.add_parser("train", help="train a model on exported windows")
    _add_common(t)
    t.add_argument("--out", required=True, type=Path, help="model folder (also holds checkpoints and logs)")
    t.add_argument("--preset", default=None, help="thesis | fast (default: fast)")
    t.add_argument("--resume", action="store_true", help="continue from OUT/checkpoints/last.pt")
    t.add_argument("--init", type=Path, default=None,
                   help="a model folder whose weights start training (fine-tuning; same network)")
    t.add_argument("--more-windows", action="append", default=[], type=Path, metavar="DIR",
                   help="another windows folder of the same features to train on too (repeatable)")
    t.add_argument("--keep-in-train", action="append", default=[], metavar="PREFIX",
                   help="trials whose path starts with PREFIX always train (repeatable)")
    t.add_argument("--stop-after", type=int, default=None, help="train at most N epochs in this run")
    t.add_argument("--no-progress", action="store_true")
    t.add_argument("--keep-checkpoints", action="store_true", help="keep every epoch's checkpoint, not only last.pt")
    t.add_argument("--device", choices=("auto", "cpu", "cuda"), default="cpu",
                   help="where to train: cpu (default), cuda, or auto (CUDA when torch finds one)")
    for name, typ in (("epochs", int), ("batch", int), ("optimizer", str), ("lr", float), ("momentum", float),
                      ("weight-decay", float), ("schedule", str), ("grad-clip", float), ("hidden", int),
                      ("layers", int), ("fc", int), ("dropout", float), ("val-fraction", float),
                      ("test-fraction", float)):
        t.add_argument(f"--{name}", type=typ, default=None)
    t.add_argument("--epoch-windows", type=int, default=None, metavar="N",
                   help="training windows per epoch (default 0: all); fewer make an epoch's time "
                        "independent of the set's size, and the epochs walk on through the shuffled set")

    u = sub.add_parser("tune", help="Ray Tune search over the thesis's hyperparameters (needs ray)")
    _add_common(u)
    u.add_argument("--out", required=True, type=Path, help="folder for the search results")
    u.add_argument("--samples", type=int, default=16)
    u.add_argument("--epochs", type=int, default=3, help="max epochs per trial")
    u.add_argument("--cpus-per-trial", type=float, default=1.0)

    c = sub.add_parser("convert", help="model.pt or a checkpoint -> model folder with model.safetensors")
    c.add_argument("source", type=Path, help="a model folder / model.pt (next to model.json) or checkpoints/last.pt")
    c.add_argument("--out", type=Path, help="output folder (default: the source's folder)")
    c.add_argument("--windows", type=Path, help="windows folder (required for a checkpoint: manifest gives labels)")

    i = sub.add_parser("interpolate",
                       help="(1 - alpha) x BASE + alpha x TUNED: a model between a model and its fine-tuned copy")
    i.add_argument("--base", required=True, type=Path, help="the model folder fine-tuning started from")
    i.add_argument("--tuned", required=True, type=Path, help="its fine-tuned copy (`train --init BASE`)")
    i.add_argument("--alpha", required=True, type=float, help="weight of the tuned copy, 0 to 1")
    i.add_argument("--out", required=True, type=Path, help="model folder to write")

    sub.add_parser("presets", help="print the presets as JSON")

    a = ap.parse_args(argv)
    from .data import DataError
    from .export import ModelError
    from .train import TrainError

    try:
        if a.cmd == "presets":
            from .train import DEFAULT_PRESET, PRESETS
            print(json.dumps({"default": DEFAULT_PRESET, "presets": PRESETS}, indent=1))
            return 0
        if a.cmd == "train":
            from .train import DEFAULT_PRESET, make_config, train
            cfg = make_config(a.preset or DEFAULT_PRESET, seed=a.seed, threads=a.threads, **_overrides(a))
            r = train(a.windows, a.out, cfg, resume=a.resume, stop_after=a.stop_after,
                      progress=False if a.no_progress else None,
                      keep_checkpoints=a.keep_checkpoints, device=a.device, init=a.init,
                      keep_in_train=a.keep_in_train, more_windows=a.more_windows)
            print(json.dumps({"finished": r.finished, "epochs": r.epochs_done, "out": str(a.out),
                              "val_acc": r.history[-1]["val_acc"] if r.history else None,
                              "test_acc": r.test["acc"] if r.test else None, "time_s": round(r.time_s, 1)}))
            return 0
        if a.cmd == "tune":
            from .tune import RayMissing, tune
            try:
                best = tune(a.windows, a.out, samples=a.samples, max_epochs=a.epochs, seed=a.seed,
                            cpus_per_trial=a.cpus_per_trial, threads=a.threads)
            except RayMissing as e:
                print(f"mocap_train tune: {e}", file=sys.stderr)
                return 3
            print(json.dumps(best, indent=1))
            return 0
        if a.cmd == "convert":
            return _convert(a)
        if a.cmd == "interpolate":
            from .interpolate import interpolate
            out = interpolate(a.base, a.tuned, a.alpha, a.out)
            print(json.dumps({"out": str(out), "alpha": a.alpha}))
            return 0
    except (DataError, ModelError) as e:
        print(f"mocap_train: {e}", file=sys.stderr)
        return 2
    except TrainError as e:
        print(f"mocap_train: {e}", file=sys.stderr)
        return 1
    return 2


def _convert(a: argparse.Namespace) -> int:
    import torch

    from .data import load_manifest
    from .export import ModelError, checkpoint_to_model, load_model, write_model

    src: Path = a.source
    if src.is_file() and src.suffix == ".pt":
        obj = torch.load(src, map_location="cpu", weights_only=False)
        if isinstance(obj, dict) and obj.get("format") == "mocap-label-checkpoint/1":
            if a.windows is None:
                raise ModelError("converting a checkpoint needs --windows (the manifest gives the labels)")
            out = a.out or src.parent.parent
            checkpoint_to_model(src, load_manifest(a.windows), out)
            print(f"wrote {out}")
            return 0
        src = src.parent
    model, meta = load_model(src)  # prefers model.safetensors; falls back to model.pt
    out = a.out or src
    manifest = {"classes": meta["classes"], "config": meta["features"], "markerset": meta["markerset"]}
    write_model(out, model, manifest, meta.get("training", {}), name=meta.get("name"))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

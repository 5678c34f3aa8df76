"""Optional Ray Tune search over the thesis's hyperparameters (chapter 5.3.8): LSTM layers,
units, FC nodes, dropout, learning rate, momentum and batch size, with ASHA early stopping.

Only used when ``ray`` is importable; otherwise ``tune`` raises ``RayMissing`` with an install hint.
"""

from __future__ import annotations

import json
import os
from pathlib import Path


class RayMissing(RuntimeError):
    """ray[tune] is not installed."""


#: The search space (thesis ranges: layers 1-3, units 64-512, FC 64-256, dropout 0.15-0.19,
#: momentum 0.5-0.9, batch 5-50; learning rate on a log scale).
SPACE = {
    "layers": ("choice", [1, 2, 3]),
    "hidden": ("choice", [64, 128, 256, 512]),
    "fc": ("choice", [64, 128, 256]),
    "dropout": ("uniform", 0.15, 0.19),
    "lr": ("loguniform", 1e-5, 1e-2),
    "momentum": ("uniform", 0.5, 0.9),
    "batch": ("choice", [5, 10, 20, 30, 50]),
}


def _import_ray():
    try:
        import ray  # noqa: F401
        from ray import tune as rtune
    except ImportError as e:
        raise RayMissing("ray is not installed; `pip install 'ray[tune]'` to use the search "
                         f"(training itself does not need it) [{e}]") from e
    return rtune


def _space(rtune) -> dict:
    out = {}
    for k, spec in SPACE.items():
        kind, *args = spec
        out[k] = getattr(rtune, kind)(*args)
    return out


def _report(metrics: dict) -> None:
    from ray import tune as rtune
    rep = getattr(rtune, "report", None)
    if rep is None:  # older ray
        from ray.air import session
        rep = session.report
    rep(metrics)


def tune(windows: str | os.PathLike, out: str | os.PathLike, *, samples: int = 16, max_epochs: int = 3,
         seed: int = 0, cpus_per_trial: float = 1.0, threads: int = 0, optimizer: str = "sgd") -> dict:
    """Run the search; every trial trains the thesis network with SGD (the thesis's optimiser)
    for up to ``max_epochs`` epochs and reports validation accuracy after each. Writes
    ``best.json`` into ``out`` and returns it."""
    rtune = _import_ray()
    from ray.tune.schedulers import ASHAScheduler

    from .data import load_windows
    from .train import make_config, train

    windows = str(Path(windows).resolve())
    out = Path(out).resolve()
    out.mkdir(parents=True, exist_ok=True)

    def trainable(config: dict) -> None:
        ws = load_windows(windows)
        cfg = make_config("thesis", epochs=max_epochs, seed=seed, optimizer=optimizer,
                          threads=threads or max(1, int(cpus_per_trial)),
                          **{k: config[k] for k in SPACE})
        trial_dir = Path(os.getcwd()) / "run"
        for e in range(max_epochs):
            r = train(ws, trial_dir, cfg, resume=e > 0, stop_after=1, export=False, progress=False,
                      log=lambda s: None)
            h = r.history[-1]
            _report({"val_acc": h["val_acc"] or 0.0, "val_loss": h["val_loss"] or 0.0,
                     "train_loss": h["train_loss"], "epoch": h["epoch"]})

    tuner = rtune.Tuner(
        rtune.with_resources(trainable, {"cpu": cpus_per_trial}),
        param_space=_space(rtune),
        tune_config=rtune.TuneConfig(metric="val_acc", mode="max", num_samples=samples,
                                     scheduler=ASHAScheduler(max_t=max_epochs, grace_period=1)),
    )
    results = tuner.fit()
    best = results.get_best_result(metric="val_acc", mode="max")
    summary = {"best_config": {k: best.config[k] for k in SPACE}, "val_acc": best.metrics.get("val_acc"),
               "val_loss": best.metrics.get("val_loss"), "samples": samples, "max_epochs": max_epochs}
    (out / "best.json").write_text(json.dumps(summary, indent=1))
    return summary

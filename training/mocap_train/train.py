"""Training loop with presets, per-epoch checkpoints, exact resume and CSV/JSON logs.

Determinism: the model is initialised from ``seed``; epoch ``e`` visits the training windows in
the order ``randperm(n, seed, e)``; dropout draws from torch's global generator whose state is
saved in every checkpoint. A run killed at any point and resumed with ``resume=True`` therefore
ends with the same weights as an uninterrupted run (same thread count, same machine kind).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import random
import sys
import time
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Callable

import numpy as np
import torch
from torch import nn

from .data import Split, WindowSet, batches, load_windows, merge_windows, split_by_trial
from .model import Architecture, LabelNet

#: The presets. ``thesis`` is chapter 5.3.9/6 of the thesis verbatim (3 x 256 LSTM, FC 256);
#: ``fast`` is the default, chosen from the measurements in training/README.md: Adam with a
#: one-cycle schedule, batch 128, and a 3 x 128 LSTM with FC 128 (on the 100-trial ior-full
#: set it reached the test accuracy of 3 x 256, 0.897, in 873 s instead of 3095 s; labelling
#: is about 3.5 times faster too).
PRESETS: dict[str, dict] = {
    "thesis": dict(optimizer="sgd", lr=1e-4, momentum=0.9, weight_decay=0.0, batch=5, epochs=10,
                   schedule="none", grad_clip=0.0, hidden=256, fc=256),
    "fast": dict(optimizer="adam", lr=3e-3, momentum=0.9, weight_decay=0.0, batch=128, epochs=7,
                 schedule="onecycle", grad_clip=1.0, hidden=128, fc=128),
}
DEFAULT_PRESET = "fast"

CHECKPOINT_FORMAT = "mocap-label-checkpoint/1"


class TrainError(RuntimeError):
    """Training cannot start or resume (bad settings, incompatible checkpoint)."""


@dataclass
class TrainConfig:
    """Every setting of a training run (stored in checkpoints and in model.json)."""

    preset: str = DEFAULT_PRESET
    epochs: int = 10
    batch: int = 128
    optimizer: str = "adam"  # sgd | adam | adamw
    lr: float = 3e-3
    momentum: float = 0.9  # SGD momentum (Adam: beta1)
    weight_decay: float = 0.0
    schedule: str = "onecycle"  # none | cosine | onecycle (per batch)
    grad_clip: float = 1.0  # max gradient norm; 0 = off
    hidden: int = 256
    layers: int = 3
    fc: int = 256
    dropout: float = 0.17
    seed: int = 0
    threads: int = 0  # 0 = all cores
    val_fraction: float = 0.15
    test_fraction: float = 0.15
    eval_batch: int = 2048
    #: Training windows one epoch visits (0: all of them). With fewer windows than the training
    #: set, consecutive epochs walk on through the shuffled set (every window is visited once
    #: before any twice), so the time of an epoch no longer grows with the marker set's size.
    epoch_windows: int = 0

    def architecture(self, input_size: int, classes: int) -> Architecture:
        return Architecture(input_size=input_size, classes=classes, hidden=self.hidden,
                            layers=self.layers, fc=self.fc, dropout=self.dropout)

    def validate(self) -> None:
        if self.optimizer not in ("sgd", "adam", "adamw"):
            raise TrainError(f"unknown optimizer {self.optimizer!r} (sgd, adam, adamw)")
        if self.schedule not in ("none", "cosine", "onecycle"):
            raise TrainError(f"unknown schedule {self.schedule!r} (none, cosine, onecycle)")
        if self.epochs < 1 or self.batch < 2 or self.lr <= 0:
            raise TrainError("epochs >= 1, batch >= 2 and lr > 0 are required")
        if self.epoch_windows < 0 or self.epoch_windows == 1:
            raise TrainError(f"epoch_windows must be 0 (all) or at least 2, not {self.epoch_windows}")


def make_config(preset: str = DEFAULT_PRESET, **overrides) -> TrainConfig:
    """The config of ``preset`` with ``overrides`` (None values are ignored)."""
    if preset not in PRESETS:
        raise TrainError(f"unknown preset {preset!r}; choose one of {sorted(PRESETS)}")
    names = {f.name for f in fields(TrainConfig)}
    bad = set(overrides) - names
    if bad:
        raise TrainError(f"unknown settings {sorted(bad)}")
    cfg = TrainConfig(preset=preset, **PRESETS[preset])
    cfg = replace(cfg, **{k: v for k, v in overrides.items() if v is not None})
    cfg.validate()
    return cfg


@dataclass
class TrainResult:
    """What a (possibly partial) run produced."""

    model: LabelNet
    history: list[dict]
    finished: bool
    epochs_done: int
    test: dict | None
    split: Split
    time_s: float


# ---------------------------------------------------------------------------------------------
def _threads(n: int) -> int:
    n = n if n and n > 0 else (os.cpu_count() or 1)
    torch.set_num_threads(n)
    return n


def resolve_device(name: str) -> torch.device:
    """The torch device of ``--device``: ``cpu`` (the tested default), ``cuda`` (an error when
    torch finds none), or ``auto`` (CUDA when there is one, else the CPU)."""
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if name == "cpu":
        return torch.device("cpu")
    if name == "cuda":
        if not torch.cuda.is_available():
            raise TrainError("device cuda: torch finds no CUDA device (torch.cuda.is_available() is False); "
                             "use --device cpu or --device auto")
        return torch.device("cuda")
    raise TrainError(f"unknown device {name!r} (auto, cpu, cuda)")


def _epoch_order(n: int, seed: int, epoch: int) -> torch.Tensor:
    g = torch.Generator().manual_seed(int(seed) * 1_000_003 + int(epoch))
    return torch.randperm(n, generator=g)


def _epoch_windows(n: int, per_epoch: int) -> int:
    """Windows an epoch visits: ``per_epoch`` when it is set and below ``n``, else ``n``."""
    return n if per_epoch <= 0 or per_epoch >= n else per_epoch


def epoch_indices(n: int, per_epoch: int, seed: int, epoch: int) -> torch.Tensor:
    """The training windows epoch ``epoch`` visits, in order.

    With ``per_epoch`` 0 or at least ``n``: every window, in the order ``randperm(n, seed, epoch)``.
    Else the epochs walk on through an endless sequence of shuffled passes over the set (pass
    ``p`` in the order ``randperm(n, seed, p)``) and epoch ``e`` takes its ``per_epoch`` windows
    ``e * per_epoch ..``: every window is visited once before any window twice, and an epoch's
    windows depend only on its number (a resumed run visits the same ones).
    """
    k = _epoch_windows(n, per_epoch)
    if k == n:
        return _epoch_order(n, seed, epoch)
    lo, parts = epoch * k, []
    while k > 0:
        p, off = divmod(lo, n)
        take = min(k, n - off)
        parts.append(_epoch_order(n, seed, p)[off:off + take])
        lo, k = lo + take, k - take
    return torch.cat(parts)


def _make_optimizer(cfg: TrainConfig, model: nn.Module) -> torch.optim.Optimizer:
    if cfg.optimizer == "sgd":
        return torch.optim.SGD(model.parameters(), lr=cfg.lr, momentum=cfg.momentum, weight_decay=cfg.weight_decay)
    cls = torch.optim.Adam if cfg.optimizer == "adam" else torch.optim.AdamW
    return cls(model.parameters(), lr=cfg.lr, betas=(cfg.momentum, 0.999), weight_decay=cfg.weight_decay)


def _steps_per_epoch(n: int, batch: int) -> int:
    steps = math.ceil(n / batch)
    if n % batch == 1:
        steps -= 1  # the singleton batch is dropped
    return max(steps, 1)


def _make_scheduler(cfg: TrainConfig, opt: torch.optim.Optimizer, steps_per_epoch: int):
    total = cfg.epochs * steps_per_epoch
    if cfg.schedule == "onecycle":
        return torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=cfg.lr, total_steps=total, pct_start=0.25,
                                                   cycle_momentum=False)
    if cfg.schedule == "cosine":
        return torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=total)
    return None


@torch.inference_mode()
def evaluate(model: LabelNet, ws: WindowSet, batch: int = 2048) -> dict:
    """Eval-mode loss, accuracy and per-class accuracy (None for classes absent from ``ws``)."""
    C = model.arch.classes
    if len(ws) == 0:
        return {"loss": None, "acc": None, "per_class": [None] * C, "windows": 0}
    was = model.training
    model.eval()
    dev = next(model.parameters()).device
    loss_sum, correct = 0.0, torch.zeros(C, dtype=torch.int64)
    count = torch.zeros(C, dtype=torch.int64)
    for x, lengths, y in batches(ws, batch):
        logits = model(x.to(dev), lengths).cpu()
        loss_sum += float(nn.functional.cross_entropy(logits, y, reduction="sum"))
        hit = logits.argmax(1) == y
        count += torch.bincount(y, minlength=C)
        correct += torch.bincount(y[hit], minlength=C)
    model.train(was)
    n = int(count.sum())
    per_class = [float(c) / float(k) if k else None for c, k in zip(correct.tolist(), count.tolist())]
    return {"loss": loss_sum / n, "acc": float(correct.sum()) / n, "per_class": per_class, "windows": n}


def _atomic_write_bytes(path: Path, data: bytes) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def _atomic_save(obj, path: Path) -> None:
    buf = io.BytesIO()
    torch.save(obj, buf)
    _atomic_write_bytes(path, buf.getvalue())


def _data_fingerprint(ws: WindowSet) -> dict:
    return {"windows": len(ws), "window": ws.window, "features": ws.features, "classes": ws.classes,
            "y_sum": int(ws.y.sum()), "trial_sum": int(ws.trial.sum()),
            "x_sum": float(ws.x.double().sum())}


def write_logs(out: Path, history: list[dict], classes: list[str]) -> None:
    """Rewrite ``train-log.json`` and ``train-log.csv`` from the full history."""
    _atomic_write_bytes(out / "train-log.json", json.dumps(history, indent=1).encode())
    buf = io.StringIO()
    cols = ["epoch", "train_loss", "train_acc", "val_loss", "val_acc", "lr", "time_s", "windows_per_s",
            "train_cpu_s"]
    w = csv.writer(buf)
    w.writerow(cols + [f"val_acc[{c}]" for c in classes])
    for h in history:
        pc = h["val_per_class"]
        w.writerow([h[c] if h[c] is not None else "" for c in cols] + ["" if a is None else f"{a:.6f}" for a in pc])
    _atomic_write_bytes(out / "train-log.csv", buf.getvalue().encode())


def _load_init(model: LabelNet, init: str | os.PathLike, log: Callable[[str], None]) -> None:
    """Copy the weights of the model folder ``init`` into ``model`` (same architecture)."""
    from .export import ModelError, load_model

    try:
        src, meta = load_model(init)
    except (ModelError, OSError, KeyError) as e:
        raise TrainError(f"--init {init}: {e}") from e
    a, b = src.arch, model.arch
    mine = (a.input_size, a.classes, a.hidden, a.layers, a.fc)
    theirs = (b.input_size, b.classes, b.hidden, b.layers, b.fc)
    if mine != theirs:
        raise TrainError(f"--init {init}: its network (inputs, classes, hidden, layers, fc) = {mine}, "
                         f"these windows and settings give {theirs}")
    model.load_state_dict(src.state_dict())
    log(f"starting from the weights of {init} ({meta.get('name', '?')})")


# ---------------------------------------------------------------------------------------------
def train(
    windows: str | os.PathLike | WindowSet,
    out: str | os.PathLike,
    cfg: TrainConfig,
    *,
    resume: bool = False,
    stop_after: int | None = None,
    progress: bool | None = None,
    export: bool = True,
    keep_checkpoints: bool = False,
    log: Callable[[str], None] | None = None,
    device: str = "cpu",
    init: str | os.PathLike | None = None,
    keep_in_train: tuple[str, ...] | list[str] = (),
    more_windows: tuple[str | os.PathLike, ...] | list[str | os.PathLike] = (),
) -> TrainResult:
    """Train on a windows folder (or a loaded WindowSet) and write ``out``:
    ``checkpoints/last.pt`` after every epoch, ``train-log.{csv,json}``, and when all epochs are
    done the model folder of docs/FORMATS.md (``model.json``, ``model.safetensors``, ``model.pt``).

    ``resume``: continue from ``out/checkpoints/last.pt`` (a missing checkpoint starts afresh).
    ``stop_after``: train at most this many epochs in this call (training in tranches).
    ``keep_checkpoints``: also keep ``checkpoints/epoch-NNNN.pt`` of every epoch.
    ``device``: ``cpu`` (default), ``cuda`` or ``auto`` (:func:`resolve_device`); checkpoints and
    the exported model are device-independent (a run may resume on another device).
    ``init``: a model folder whose weights start the run (fine-tuning): its architecture must
    be the one ``cfg`` and the windows give (features, classes, hidden, layers, fc), else
    :class:`TrainError`. A resumed run continues from its checkpoint instead.
    ``keep_in_train``: path prefixes; the trials of the windows manifest whose path starts with
    one always train (never validate or test).
    ``more_windows``: further windows folders of the same features, merged in (:func:`merge_windows`).
    """
    cfg.validate()
    dev = resolve_device(device)
    log = log or (lambda s: print(s, file=sys.stderr, flush=True))
    out = Path(out)
    (out / "checkpoints").mkdir(parents=True, exist_ok=True)
    threads = _threads(cfg.threads)
    t_start = time.perf_counter()

    ws = windows if isinstance(windows, WindowSet) else load_windows(windows)
    if more_windows:
        ws = merge_windows([ws] + [load_windows(w) for w in more_windows])
    data_name = ws.manifest.get("name") or (Path(windows).name if not isinstance(windows, WindowSet) else "windows")
    keep = [int(t["index"]) for t in ws.manifest.get("trials", [])
            if any(str(t.get("path", "")).startswith(str(p)) for p in keep_in_train)]
    split = split_by_trial(ws.trial, cfg.val_fraction, cfg.test_fraction, cfg.seed, keep=keep)
    if keep:
        log(f"{len(keep)} trial(s) under {', '.join(map(str, keep_in_train))} always train")
    train_ws, val_ws, test_ws = ws.subset(split.train), ws.subset(split.val), ws.subset(split.test)
    if len(split.val_trials) == 0:
        log(f"warning: {len(split.train_trials)} trial(s) only: no validation/test split is possible "
            "(the split is by trial); validation metrics will be n/a")
    if len(train_ws) < 2:
        raise TrainError(f"only {len(train_ws)} training windows")
    arch = cfg.architecture(ws.features, ws.n_classes)
    fingerprint = _data_fingerprint(ws)

    torch.manual_seed(cfg.seed)
    random.seed(cfg.seed)
    np.random.seed(cfg.seed % 2**32)
    model = LabelNet(arch)
    if init is not None:
        _load_init(model, init, log)
    model = model.to(dev)
    opt = _make_optimizer(cfg, model)
    per_epoch = _epoch_windows(len(train_ws), cfg.epoch_windows)
    spe = _steps_per_epoch(per_epoch, cfg.batch)
    sched = _make_scheduler(cfg, opt, spe)
    history: list[dict] = []
    start_epoch = 0
    elapsed_before = 0.0

    ckpt_path = out / "checkpoints" / "last.pt"
    if resume and ckpt_path.is_file():
        ck = torch.load(ckpt_path, map_location="cpu", weights_only=False)
        if ck.get("format") != CHECKPOINT_FORMAT:
            raise TrainError(f"{ckpt_path}: not a mocap-label checkpoint")
        old = TrainConfig(**ck["config"])
        a, b = asdict(old), asdict(cfg)
        for k in ("threads", "eval_batch", "epochs"):
            a.pop(k), b.pop(k)
        if a != b:
            diff = {k: (a[k], b[k]) for k in a if a[k] != b[k]}
            raise TrainError(f"{ckpt_path}: settings differ from the checkpoint's (checkpoint, now): {diff}")
        if old.epochs != cfg.epochs and cfg.schedule != "none":
            raise TrainError(f"the {cfg.schedule} schedule was planned for {old.epochs} epochs; "
                             f"resume with --epochs {old.epochs} (or train afresh)")
        if ck["data"] != fingerprint:
            raise TrainError(f"{ckpt_path}: the windows differ from those the checkpoint was trained on")
        if old.threads != cfg.threads:
            log(f"note: checkpoint was made with threads={old.threads}, now {cfg.threads}; "
                "results may differ in the last bits")
        model.load_state_dict(ck["model"])
        opt.load_state_dict(ck["optimizer"])
        if sched is not None:
            sched.load_state_dict(ck["scheduler"])
        torch.set_rng_state(ck["rng"]["torch"])
        np.random.set_state(ck["rng"]["numpy"])
        random.setstate(ck["rng"]["python"])
        history = ck["history"]
        start_epoch = ck["epoch"]
        elapsed_before = ck.get("time_s", 0.0)
        log(f"resuming from {ckpt_path} after epoch {start_epoch}")
    elif resume:
        log(f"no checkpoint at {ckpt_path}; starting afresh")

    if progress is None:
        progress = sys.stderr.isatty()
    tqdm = None
    if progress:
        try:
            from tqdm import tqdm  # noqa: F811
        except ImportError:
            tqdm = None

    log(f"training {arch} on {len(train_ws)} windows ({len(split.train_trials)} trials), "
        f"validating on {len(val_ws)} ({len(split.val_trials)} trials), test {len(test_ws)} "
        f"({len(split.test_trials)} trials); preset {cfg.preset}, {cfg.optimizer} lr {cfg.lr}, "
        f"batch {cfg.batch}, {threads} threads, device {dev.type}"
        + (f"; {per_epoch} windows per epoch" if per_epoch < len(train_ws) else ""))

    end_epoch = cfg.epochs if stop_after is None else min(cfg.epochs, start_epoch + stop_after)
    model.train()
    for epoch in range(start_epoch, end_epoch):
        t0 = time.perf_counter()
        c0 = time.process_time()
        order = epoch_indices(len(train_ws), cfg.epoch_windows, cfg.seed, epoch)
        it = batches(train_ws, cfg.batch, order, drop_singleton=True)
        bar = tqdm(it, total=spe, desc=f"epoch {epoch + 1}/{cfg.epochs}", unit="batch", leave=False) if tqdm else None
        loss_sum, correct, seen = 0.0, 0, 0
        for x, lengths, y in (bar if bar is not None else it):
            x, y = x.to(dev), y.to(dev)
            opt.zero_grad(set_to_none=True)
            logits = model(x, lengths)
            loss = nn.functional.cross_entropy(logits, y)
            loss.backward()
            if cfg.grad_clip > 0:
                nn.utils.clip_grad_norm_(model.parameters(), cfg.grad_clip)
            opt.step()
            if sched is not None:
                sched.step()
            n = y.shape[0]
            loss_sum += float(loss.detach()) * n
            correct += int((logits.detach().argmax(1) == y).sum())
            seen += n
            if bar is not None:
                bar.set_postfix(loss=f"{loss_sum / seen:.4f}", acc=f"{correct / seen:.3f}", refresh=False)
        if bar is not None:
            bar.close()
        train_time = time.perf_counter() - t0
        train_cpu = time.process_time() - c0
        val = evaluate(model, val_ws, cfg.eval_batch)
        rec = {
            "epoch": epoch + 1,
            "train_loss": loss_sum / seen,
            "train_acc": correct / seen,
            "val_loss": val["loss"],
            "val_acc": val["acc"],
            "val_per_class": val["per_class"],
            "lr": opt.param_groups[0]["lr"],
            "time_s": round(time.perf_counter() - t0, 3),
            "windows": seen,
            "windows_per_s": round(seen / train_time, 1),
            "train_cpu_s": round(train_cpu, 3),
        }
        history.append(rec)
        va = "n/a" if val["acc"] is None else f"{val['acc']:.4f}"
        vl = "n/a" if val["loss"] is None else f"{val['loss']:.4f}"
        log(f"epoch {epoch + 1}/{cfg.epochs}: train loss {rec['train_loss']:.4f} acc {rec['train_acc']:.4f}, "
            f"val loss {vl} acc {va}, {rec['time_s']:.1f} s")
        ck = {
            "format": CHECKPOINT_FORMAT,
            "epoch": epoch + 1,
            "loss": rec["train_loss"],
            "config": asdict(cfg),
            "architecture": arch.to_json(),
            "data": fingerprint,
            "model": model.state_dict(),
            "optimizer": opt.state_dict(),
            "scheduler": sched.state_dict() if sched is not None else None,
            "rng": {"torch": torch.get_rng_state(), "numpy": np.random.get_state(), "python": random.getstate()},
            "history": history,
            "time_s": elapsed_before + (time.perf_counter() - t_start),
        }
        _atomic_save(ck, ckpt_path)
        if keep_checkpoints:
            _atomic_write_bytes(out / "checkpoints" / f"epoch-{epoch + 1:04d}.pt", ckpt_path.read_bytes())
        write_logs(out, history, ws.classes)

    done = len(history)
    finished = done >= cfg.epochs
    total_time = elapsed_before + (time.perf_counter() - t_start)
    test = None
    if finished:
        t = evaluate(model, test_ws, cfg.eval_batch)
        test = {"loss": t["loss"], "acc": t["acc"], "per_class": t["per_class"], "windows": t["windows"]}
        model = model.cpu()
        if export:
            from .export import write_model
            summary = {
                "data": {"name": data_name, "windows": len(ws), "window": ws.window, "features": ws.features,
                         "train": {"windows": len(train_ws), "trials": split.train_trials},
                         "val": {"windows": len(val_ws), "trials": split.val_trials},
                         "test": {"windows": len(test_ws), "trials": split.test_trials}},
                "preset": cfg.preset,
                "config": asdict(cfg),
                "epochs": done,
                "metrics": {"final": {k: history[-1][k] for k in ("train_loss", "train_acc", "val_loss", "val_acc")},
                            "test": test, "history": history},
                "time_s": round(total_time, 2),
                "seed": cfg.seed,
                "threads": threads,
                "device": dev.type,
                "torch": torch.__version__,
            }
            write_model(out, model, ws.manifest, summary)
            ta = "n/a" if test["acc"] is None else f"{test['acc']:.4f}"
            log(f"wrote model to {out} (test acc {ta}, {total_time:.0f} s)")
    else:
        log(f"stopped after epoch {done} of {cfg.epochs}; continue with --resume")
    return TrainResult(model, history, finished, done, test, split, total_time)

"""Reading (and, for tests and benchmarks, writing) the windows export of docs/FORMATS.md.

A windows folder holds ``manifest.json`` and shards ``windows-00000.safetensors``, ... with the
tensors ``x`` f32 [N,T,F] (zeros after ``lengths[i]``), ``lengths`` i64 [N], ``y`` i64 [N],
``trial`` i64 [N], ``marker`` i64 [N], ``start`` i64 [N].

The split into train / validation / test is made BY TRIAL: all windows of one trial go to the
same split, because windows of one trial are strongly correlated.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator, Sequence

import numpy as np
import torch
from safetensors import SafetensorError
from safetensors.numpy import load_file, save_file

FORMAT = "mocap-label-windows/1"
SHARD_KEYS = ("x", "lengths", "y", "trial", "marker", "start")


class DataError(ValueError):
    """A windows folder is missing, malformed or inconsistent with its manifest."""


@dataclass
class WindowSet:
    """All windows of an export, concatenated over shards (CPU tensors)."""

    x: torch.Tensor  # f32 [N, T, F]
    lengths: torch.Tensor  # i64 [N], 1 <= len <= T
    y: torch.Tensor  # i64 [N], 0 <= y < C
    trial: torch.Tensor  # i64 [N]
    marker: torch.Tensor  # i64 [N]
    start: torch.Tensor  # i64 [N]
    manifest: dict = field(default_factory=dict)

    @property
    def classes(self) -> list[str]:
        return list(self.manifest["classes"])

    @property
    def n_classes(self) -> int:
        return len(self.manifest["classes"])

    @property
    def window(self) -> int:
        return int(self.x.shape[1])

    @property
    def features(self) -> int:
        return int(self.x.shape[2])

    def __len__(self) -> int:
        return int(self.y.shape[0])

    def subset(self, idx: torch.Tensor) -> "WindowSet":
        """The windows at ``idx`` (a copy), same manifest."""
        return WindowSet(
            self.x[idx], self.lengths[idx], self.y[idx], self.trial[idx], self.marker[idx],
            self.start[idx], self.manifest,
        )


def _check(cond: bool, msg: str) -> None:
    if not cond:
        raise DataError(msg)


def load_manifest(directory: str | os.PathLike) -> dict:
    """Read and validate ``manifest.json`` of a windows folder."""
    path = Path(directory) / "manifest.json"
    _check(path.is_file(), f"{path}: no manifest.json (is this a `mocap-label windows` folder?)")
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise DataError(f"{path}: cannot read manifest: {e}") from e
    _check(isinstance(manifest, dict), f"{path}: manifest is not a JSON object")
    _check(manifest.get("format") == FORMAT,
           f"{path}: format is {manifest.get('format')!r}, expected {FORMAT!r}")
    for key in ("classes", "shards", "windows", "window", "features", "config"):
        _check(key in manifest, f"{path}: manifest lacks {key!r}")
    _check(isinstance(manifest["classes"], list) and len(manifest["classes"]) >= 2,
           f"{path}: 'classes' must list at least 2 labels")
    _check(isinstance(manifest["shards"], list), f"{path}: 'shards' must be a list")
    for k in ("windows", "window", "features"):
        _check(isinstance(manifest[k], int) and manifest[k] >= 0, f"{path}: {k!r} must be an integer >= 0")
    _check(manifest["window"] >= 1 and manifest["features"] >= 1, f"{path}: window and features must be >= 1")
    return manifest


def load_windows(directory: str | os.PathLike) -> WindowSet:
    """Load every shard listed in the manifest; checks dtypes, shapes, counts and value ranges."""
    directory = Path(directory)
    manifest = load_manifest(directory)
    T, F, C = manifest["window"], manifest["features"], len(manifest["classes"])
    parts: dict[str, list[np.ndarray]] = {k: [] for k in SHARD_KEYS}
    total = 0
    for i, shard in enumerate(manifest["shards"]):
        _check(isinstance(shard, dict) and isinstance(shard.get("file"), str)
               and isinstance(shard.get("windows"), int),
               f"{directory}: shard entry {i} must be {{'file': str, 'windows': int}}")
        name = shard["file"]
        _check("/" not in name and "\\" not in name and name not in ("", ".", ".."),
               f"{directory}: shard file name {name!r} must be a plain file name")
        path = directory / name
        _check(path.is_file(), f"{path}: shard listed in manifest is missing")
        try:
            tensors = load_file(str(path))
        except (SafetensorError, OSError, ValueError) as e:
            raise DataError(f"{path}: not a readable safetensors file: {e}") from e
        n = shard["windows"]
        for k in SHARD_KEYS:
            _check(k in tensors, f"{path}: tensor {k!r} missing")
        x = tensors["x"]
        _check(x.dtype == np.float32 and x.shape == (n, T, F),
               f"{path}: x is {x.dtype} {list(x.shape)}, expected float32 [{n}, {T}, {F}]")
        for k in SHARD_KEYS[1:]:
            a = tensors[k]
            _check(a.dtype == np.int64 and a.shape == (n,),
                   f"{path}: {k} is {a.dtype} {list(a.shape)}, expected int64 [{n}]")
        if n:
            lens, y = tensors["lengths"], tensors["y"]
            _check(int(lens.min()) >= 1 and int(lens.max()) <= T, f"{path}: lengths outside 1..={T}")
            _check(int(y.min()) >= 0 and int(y.max()) < C, f"{path}: class index outside 0..{C}")
            _check(bool(np.isfinite(x).all()), f"{path}: x contains NaN or inf")
        for k in SHARD_KEYS:
            parts[k].append(tensors[k])
        total += n
    _check(total == manifest["windows"], f"{directory}: shards hold {total} windows, manifest says {manifest['windows']}")
    _check(total > 0, f"{directory}: no windows")
    cat = {k: torch.from_numpy(np.concatenate(v)) for k, v in parts.items()}
    return WindowSet(cat["x"], cat["lengths"], cat["y"], cat["trial"], cat["marker"], cat["start"], manifest)


def merge_windows(sets: Sequence[WindowSet]) -> WindowSet:
    """One window set of several exports made with the same features (a fine-tuning run's
    synthetic windows and the lab's own, cut at another step): classes, window, features and
    feature configuration must agree. Trial ids of each later set are offset past the earlier
    ones', and the manifest lists every set's trials with their new index (and the first set's
    configuration: the sets may differ in their step only)."""
    _check(len(sets) > 0, "no window sets to merge")
    first = sets[0].manifest
    out_trials: list[dict] = []
    parts: dict[str, list[torch.Tensor]] = {k: [] for k in SHARD_KEYS}
    offset = 0
    for ws in sets:
        m = ws.manifest
        for key in ("classes", "window", "features"):
            _check(m.get(key) == first.get(key), f"the window sets differ in {key!r}: they cannot be merged")
        mine = {k: v for k, v in (m.get("config") or {}).items() if k != "step"}
        theirs = {k: v for k, v in (first.get("config") or {}).items() if k != "step"}
        _check(mine == theirs, "the window sets differ in their feature configuration: they cannot be merged")
        n_trials = max([int(t["index"]) for t in m.get("trials", [])] + [int(ws.trial.max()) if len(ws) else -1]) + 1
        for t in m.get("trials", []):
            out_trials.append(dict(t, index=int(t["index"]) + offset))
        parts["x"].append(ws.x)
        parts["lengths"].append(ws.lengths)
        parts["y"].append(ws.y)
        parts["trial"].append(ws.trial + offset)
        parts["marker"].append(ws.marker)
        parts["start"].append(ws.start)
        offset += n_trials
    cat = {k: torch.cat(v) for k, v in parts.items()}
    manifest = dict(first, trials=out_trials, windows=int(cat["y"].shape[0]), shards=[])
    return WindowSet(cat["x"], cat["lengths"], cat["y"], cat["trial"], cat["marker"], cat["start"], manifest)


def write_windows(
    directory: str | os.PathLike,
    *,
    x: np.ndarray,
    lengths: np.ndarray,
    y: np.ndarray,
    trial: np.ndarray,
    marker: np.ndarray | None = None,
    start: np.ndarray | None = None,
    classes: Sequence[str],
    config: dict | None = None,
    markerset: dict | None = None,
    trials: list[dict] | None = None,
    shard_size: int = 100_000,
) -> dict:
    """Write a windows folder in the docs/FORMATS.md format (for tests, benchmarks and toy data).

    ``x`` is zeroed after each window's length before writing. Returns the manifest.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    x = np.ascontiguousarray(x, dtype=np.float32).copy()
    N, T, F = x.shape
    lengths = np.asarray(lengths, dtype=np.int64)
    x[np.arange(T)[None, :] >= lengths[:, None]] = 0.0
    y = np.asarray(y, dtype=np.int64)
    trial = np.asarray(trial, dtype=np.int64)
    marker = y.copy() if marker is None else np.asarray(marker, dtype=np.int64)
    start = np.zeros(N, dtype=np.int64) if start is None else np.asarray(start, dtype=np.int64)
    shards = []
    for s, lo in enumerate(range(0, N, shard_size)):
        hi = min(N, lo + shard_size)
        name = f"windows-{s:05d}.safetensors"
        save_file({"x": x[lo:hi], "lengths": lengths[lo:hi], "y": y[lo:hi], "trial": trial[lo:hi],
                   "marker": marker[lo:hi], "start": start[lo:hi]}, str(directory / name))
        shards.append({"file": name, "windows": hi - lo})
    if trials is None:
        trials = [{"index": int(t), "path": f"trial-{int(t)}.c3d", "frames": 0, "rate": 100.0}
                  for t in np.unique(trial)]
    if markerset is None:
        markerset = {"name": "toy", "markers": [{"label": c, "description": ""} for c in classes]}
    manifest = {
        "format": FORMAT,
        "config": config if config is not None else {"window": T, "unlabelled_class": False},
        "classes": list(classes),
        "markerset": markerset,
        "trials": trials,
        "shards": shards,
        "windows": N,
        "window": T,
        "features": F,
    }
    (directory / "manifest.json").write_text(json.dumps(manifest, indent=1), encoding="utf-8")
    return manifest


@dataclass
class Split:
    """Window indices of the three splits and the trials each holds."""

    train: torch.Tensor
    val: torch.Tensor
    test: torch.Tensor
    train_trials: list[int]
    val_trials: list[int]
    test_trials: list[int]


def split_by_trial(trial: torch.Tensor, val: float = 0.15, test: float = 0.15, seed: int = 0,
                   keep: tuple[int, ...] | list[int] = ()) -> Split:
    """Assign whole trials to train / validation / test (never splitting a trial).

    Trials ``keep`` always go to training (a lab's few labelled trials when fine-tuning); the
    fractions apply to the others.

    Trials are shuffled with ``seed``; the validation and test splits get ``round(frac * n_trials)``
    trials, at least one each when there are at least 3 trials (2 trials: train + validation,
    1 trial: everything is training and validation/test are empty).
    """
    _check(0.0 <= val < 1.0 and 0.0 <= test < 1.0 and val + test < 1.0, "val and test fractions must be in [0,1) and sum < 1")
    ids = torch.unique(trial)
    kept = torch.tensor(sorted(set(int(k) for k in keep)), dtype=ids.dtype)
    kept = kept[torch.isin(kept, ids)]
    ids = ids[~torch.isin(ids, kept)]
    n = int(ids.numel())
    g = torch.Generator().manual_seed(int(seed))
    ids = ids[torch.randperm(n, generator=g)]
    n_val = int(round(val * n)) if n >= 2 else 0
    n_test = int(round(test * n)) if n >= 3 else 0
    if n >= 2 and val > 0:
        n_val = max(1, n_val)
    if n >= 3 and test > 0:
        n_test = max(1, n_test)
    while n - n_val - n_test < (1 if kept.numel() == 0 else 0):
        if n_test > n_val:
            n_test -= 1
        else:
            n_val -= 1
    val_ids, test_ids, train_ids = ids[:n_val], ids[n_val:n_val + n_test], ids[n_val + n_test:]
    train_ids = torch.cat([train_ids, kept])

    def where(sel: torch.Tensor) -> torch.Tensor:
        return torch.nonzero(torch.isin(trial, sel), as_tuple=False).flatten()

    return Split(where(train_ids), where(val_ids), where(test_ids),
                 sorted(int(t) for t in train_ids), sorted(int(t) for t in val_ids),
                 sorted(int(t) for t in test_ids))


class WindowDataset(torch.utils.data.Dataset):
    """Per-window access: item i is ``(x[i, :len_i], y_i, len_i)`` (the unpadded sequence)."""

    def __init__(self, ws: WindowSet):
        self.ws = ws

    def __len__(self) -> int:
        return len(self.ws)

    def __getitem__(self, i: int):
        n = int(self.ws.lengths[i])
        return self.ws.x[i, :n], int(self.ws.y[i]), n


def collate(batch: Sequence[tuple[torch.Tensor, int, int]]):
    """Zero-padding collate (thesis §5.3.7): list of (x [len_i, F], y, len) ->
    (x_pad [B, max len, F], lengths i64 [B], y i64 [B])."""
    xs = [b[0] for b in batch]
    x = torch.nn.utils.rnn.pad_sequence(xs, batch_first=True, padding_value=0.0)
    lengths = torch.tensor([b[2] for b in batch], dtype=torch.int64)
    y = torch.tensor([b[1] for b in batch], dtype=torch.int64)
    return x, lengths, y


def batches(ws: WindowSet, batch_size: int, order: torch.Tensor | None = None,
            drop_singleton: bool = False) -> Iterator[tuple[torch.Tensor, torch.Tensor, torch.Tensor]]:
    """Fast batching straight from the padded tensors; yields the same (x_pad, lengths, y) as
    ``collate`` would (padded to the longest window of the batch).

    ``order``: the windows to visit, in order (default all, 0..N). ``drop_singleton``: skip a
    last batch of one window (BatchNorm cannot train on a batch of one).
    """
    if order is None:
        order = torch.arange(len(ws))
    n = len(order)
    for lo in range(0, n, batch_size):
        idx = order[lo:lo + batch_size]
        if drop_singleton and idx.numel() == 1:
            continue
        lengths = ws.lengths[idx]
        tmax = int(lengths.max())
        yield ws.x[idx, :tmax], lengths, ws.y[idx]

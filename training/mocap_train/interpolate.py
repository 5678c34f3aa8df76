"""Weight interpolation between a model and a fine-tuned copy of it (WiSE-FT).

``(1 - alpha) * base + alpha * tuned`` for every floating tensor (LSTM, fully connected and
BatchNorm weights and statistics), the tuned model's integer tensors. A fine-tuned copy
stays in its base's basin, so the models between them are models too (Wortsman et al.
2022, "Robust fine-tuning of zero-shot models"): the base keeps what it knew, the tuned copy
brings what the fine-tuning data taught, and a small ``alpha`` often labels data that
neither saw better than both ends. The built-in plug-in-gait model is such a model
(docs/HISTORY.md, "A fine-tuned copy, interpolated").

Both folders must hold the same network, classes and features (variant, neighbours,
window, own-block options and scales: the fine-tuning run of ``train --init`` keeps them);
the window ``step`` and settings the variant does not use may differ.
"""

from __future__ import annotations

import os
from pathlib import Path

import torch

from .export import ModelError, load_model, write_model
from .model import LabelNet


#: The feature settings that decide the numbers the network sees (the rest, such as the
#: window step or settings a variant does not use, may differ between the two folders).
_FEATURE_KEYS = ("variant", "neighbours", "window", "scales", "own_height", "facing", "rate_scaled",
                 "unlabelled_class")


def _features_seen(meta: dict) -> dict:
    """The features' settings that the network's inputs depend on, with the spelling of files
    written before the variant was one name (``"body"`` with ``"local_heading": true`` is
    ``"local"``) made today's."""
    f = dict(meta.get("features", {}))
    if f.get("variant") == "body" and f.get("local_heading"):
        f["variant"] = "local"
    return {k: f.get(k) for k in _FEATURE_KEYS}


def interpolate(base: str | os.PathLike, tuned: str | os.PathLike, alpha: float,
                out: str | os.PathLike) -> Path:
    """Write into ``out`` the model ``(1 - alpha) * base + alpha * tuned`` (``0 <= alpha <= 1``),
    with the tuned model's model.json (its features, classes and marker set) and an
    ``interpolated`` note in its training summary. Raises :class:`ModelError` when the two
    are not one network with one set of classes and features."""
    if not (0.0 <= alpha <= 1.0):
        raise ModelError(f"alpha {alpha} is not between 0 and 1")
    mb, jb = load_model(base)
    mt, jt = load_model(tuned)
    if mb.arch != mt.arch:
        raise ModelError(f"{base} and {tuned} are different networks ({mb.arch} and {mt.arch})")
    if jb.get("classes") != jt.get("classes"):
        raise ModelError(f"{base} and {tuned} have different classes")
    if _features_seen(jb) != _features_seen(jt):
        raise ModelError(f"{base} and {tuned} have different features (variant, options or scales)")
    sb, st = mb.state_dict(), mt.state_dict()
    mixed = {}
    for k, t in st.items():
        b = sb[k]
        if t.is_floating_point():
            mixed[k] = ((1.0 - alpha) * b.double() + alpha * t.double()).to(t.dtype)
        else:
            mixed[k] = t.clone()
    model = LabelNet(mt.arch)
    model.load_state_dict(mixed)
    model.eval()
    summary = dict(jt.get("training", {}))
    summary["interpolated"] = {"base": str(jb.get("name")), "base_training": jb.get("training", {}).get("config"),
                               "alpha": alpha}
    manifest = {"classes": jt["classes"], "config": jt["features"], "markerset": jt["markerset"]}
    return write_model(out, model, manifest, summary, name=jt.get("name"))


def max_abs_difference(a: LabelNet, b: LabelNet) -> float:
    """Largest absolute difference between two networks' floating tensors."""
    sa, sb = a.state_dict(), b.state_dict()
    return max((sa[k].double() - sb[k].double()).abs().max().item() for k in sa if sa[k].is_floating_point())


__all__ = ["interpolate", "max_abs_difference"]

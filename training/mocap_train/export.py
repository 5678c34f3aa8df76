"""Writing and reading the trained-model folder (docs/FORMATS.md, "Model folder").

``model.json`` + ``model.safetensors`` (canonical, f32) + ``model.pt`` (``torch.save(state_dict)``,
same keys). ``bn.num_batches_tracked`` is stored too (i64); readers ignore it.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import torch
from safetensors.torch import load_file, save_file

from .model import Architecture, LabelNet

MODEL_FORMAT = "mocap-label-model/1"


class ModelError(ValueError):
    """A model folder is missing or malformed."""


def model_json(model: LabelNet, manifest: dict, summary: dict, name: str | None = None) -> dict:
    """The model.json object for ``model`` trained on windows with ``manifest``."""
    config = manifest.get("config", {})
    classes = list(manifest["classes"])
    unl = bool(config.get("unlabelled_class", False)) if isinstance(config, dict) else False
    markerset = manifest.get("markerset", {})
    if name is None:
        name = (markerset.get("name") if isinstance(markerset, dict) else None) or "mocap-label-model"
    return {
        "format": MODEL_FORMAT,
        "name": name,
        "architecture": model.arch.to_json(),
        "classes": classes,
        "unlabelled_class": unl,
        "markerset": markerset,
        "features": config,
        "training": summary,
    }


def _tmp(path: Path) -> Path:
    return path.with_name(path.name + ".tmp")


def write_model(out: str | os.PathLike, model: LabelNet, manifest: dict, summary: dict,
                name: str | None = None, pt: bool = True) -> Path:
    """Write model.json, model.safetensors (and model.pt) into ``out`` (each file atomically)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if len(manifest["classes"]) != model.arch.classes:
        raise ModelError(f"{len(manifest['classes'])} class labels for a model with {model.arch.classes} outputs")
    sd = {k: v.detach().contiguous().cpu() for k, v in model.state_dict().items()}
    meta = {"format": MODEL_FORMAT}
    save_file(sd, str(_tmp(out / "model.safetensors")), metadata=meta)
    os.replace(_tmp(out / "model.safetensors"), out / "model.safetensors")
    if pt:
        torch.save(sd, _tmp(out / "model.pt"))
        os.replace(_tmp(out / "model.pt"), out / "model.pt")
    js = model_json(model, manifest, summary, name)
    _tmp(out / "model.json").write_text(json.dumps(js, indent=1, allow_nan=False), encoding="utf-8")
    os.replace(_tmp(out / "model.json"), out / "model.json")
    return out


def load_model(directory: str | os.PathLike) -> tuple[LabelNet, dict]:
    """Load a model folder (model.safetensors, else model.pt) in eval mode; returns (model, model.json)."""
    d = Path(directory)
    try:
        meta = json.loads((d / "model.json").read_text(encoding="utf-8"))
    except (OSError, ValueError) as e:
        raise ModelError(f"{d / 'model.json'}: {e}") from e
    if meta.get("format") != MODEL_FORMAT:
        raise ModelError(f"{d / 'model.json'}: format {meta.get('format')!r}, expected {MODEL_FORMAT!r}")
    arch = Architecture.from_json(meta["architecture"])
    if (d / "model.safetensors").is_file():
        sd = load_file(str(d / "model.safetensors"))
    elif (d / "model.pt").is_file():
        sd = torch.load(d / "model.pt", map_location="cpu", weights_only=True)
    else:
        raise ModelError(f"{d}: neither model.safetensors nor model.pt")
    model = LabelNet(arch)
    model.load_state_dict(sd)
    model.eval()
    return model, meta


def checkpoint_to_model(checkpoint: str | os.PathLike, windows_manifest: dict, out: str | os.PathLike) -> Path:
    """Export the model of a training checkpoint (e.g. an unfinished run) as a model folder."""
    ck = torch.load(checkpoint, map_location="cpu", weights_only=False)
    arch = Architecture.from_json(ck["architecture"])
    model = LabelNet(arch)
    model.load_state_dict(ck["model"])
    summary = {"preset": ck["config"].get("preset"), "config": ck["config"], "epochs": ck["epoch"],
               "metrics": {"history": ck["history"]}, "time_s": ck.get("time_s"),
               "seed": ck["config"].get("seed"), "from_checkpoint": True}
    return write_model(out, model, windows_manifest, summary)

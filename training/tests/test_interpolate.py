import json

import pytest
import torch

from mocap_train.__main__ import main
from mocap_train.export import ModelError, load_model, write_model
from mocap_train.interpolate import interpolate, max_abs_difference
from mocap_train.model import Architecture, LabelNet

CLASSES = ["A", "B", "C", "unlabelled"]
FEATURES = {"variant": "body", "window": 6, "step": 80, "unlabelled_class": True,
            "scales": {"position": 0.2, "velocity": 0.5}}


def folder(tmp_path, name, seed, features=FEATURES, hidden=12):
    torch.manual_seed(seed)
    m = LabelNet(Architecture(input_size=8, classes=len(CLASSES), hidden=hidden, layers=2, fc=9, dropout=0.1))
    with torch.no_grad():
        m.bn.running_mean.uniform_(-0.5, 0.5)
        m.bn.running_var.uniform_(0.5, 2.0)
    manifest = {"classes": CLASSES, "config": features, "markerset": {"name": "toy"}}
    return write_model(tmp_path / name, m, manifest, {"seed": seed}, name="toy")


def test_ends_are_the_two_models_and_the_middle_is_their_mean(tmp_path):
    base, tuned = folder(tmp_path, "base", 1), folder(tmp_path, "tuned", 2)
    mb, _ = load_model(base)
    mt, _ = load_model(tuned)
    m0, _ = load_model(interpolate(base, tuned, 0.0, tmp_path / "a0"))
    m1, _ = load_model(interpolate(base, tuned, 1.0, tmp_path / "a1"))
    assert max_abs_difference(m0, mb) < 1e-7
    assert max_abs_difference(m1, mt) < 1e-7
    assert max_abs_difference(mb, mt) > 0.01  # the two differ, so the checks above can fail
    half, meta = load_model(interpolate(base, tuned, 0.25, tmp_path / "a25"))
    sb, st, sh = mb.state_dict(), mt.state_dict(), half.state_dict()
    for k in sh:
        if sh[k].is_floating_point():
            assert torch.allclose(sh[k], 0.75 * sb[k] + 0.25 * st[k], atol=1e-6), k
    assert meta["training"]["interpolated"]["alpha"] == 0.25
    assert meta["classes"] == CLASSES and meta["features"] == FEATURES
    # Its outputs lie between: the probabilities are those of a working network.
    x = torch.randn(5, 6, 8)
    p = half.predict_proba(x, torch.tensor([6, 6, 3, 1, 6]))
    assert torch.allclose(p.sum(1), torch.ones(5), atol=1e-6)


def test_only_the_step_may_differ(tmp_path):
    base = folder(tmp_path, "base", 1, features={**FEATURES, "step": 15})
    tuned = folder(tmp_path, "tuned", 2)
    interpolate(base, tuned, 0.5, tmp_path / "ok")
    # The spelling of older model files: "body" turned by the local heading is "local".
    legacy = folder(tmp_path, "legacy", 5, features={**FEATURES, "variant": "body", "local_heading": True,
                                                      "heading_min_speed": 1e9})
    local = folder(tmp_path, "local", 6, features={**FEATURES, "variant": "local", "heading_min_speed": 0.2})
    interpolate(legacy, local, 0.5, tmp_path / "ok2")
    with pytest.raises(ModelError, match="different features"):
        interpolate(base, local, 0.5, tmp_path / "w")  # "body" (not turned) against "local"
    other_scales = folder(tmp_path, "scales", 3, features={**FEATURES, "scales": {"position": 0.3, "velocity": 0.5}})
    with pytest.raises(ModelError, match="different features"):
        interpolate(base, other_scales, 0.5, tmp_path / "x")
    wider = folder(tmp_path, "wider", 4, hidden=16)
    with pytest.raises(ModelError, match="different networks"):
        interpolate(base, wider, 0.5, tmp_path / "y")
    with pytest.raises(ModelError, match="between 0 and 1"):
        interpolate(base, tuned, 1.5, tmp_path / "z")


def test_command_line(tmp_path, capsys):
    base, tuned = folder(tmp_path, "base", 1), folder(tmp_path, "tuned", 2)
    assert main(["interpolate", "--base", str(base), "--tuned", str(tuned), "--alpha", "0.25",
                 "--out", str(tmp_path / "out")]) == 0
    assert json.loads(capsys.readouterr().out)["alpha"] == 0.25
    assert (tmp_path / "out" / "model.safetensors").is_file()
    assert main(["interpolate", "--base", str(base), "--tuned", str(tmp_path / "missing"), "--alpha", "0.25",
                 "--out", str(tmp_path / "out2")]) == 2

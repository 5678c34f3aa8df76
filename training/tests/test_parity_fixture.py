from pathlib import Path

import pytest
import torch
from safetensors.torch import load_file

from mocap_train.export import load_model

FIXTURE = Path(__file__).resolve().parents[2] / "crates/mocap-model/tests/fixtures/parity"


def test_committed_parity_fixture_reproduces():
    if not (FIXTURE / "io.safetensors").is_file():
        pytest.skip(f"SKIP: {FIXTURE} not found")
    model, meta = load_model(FIXTURE)
    io = load_file(str(FIXTURE / "io.safetensors"))
    B, T, F = io["x"].shape
    assert (B, T, F) == (64, 10, 38) and meta["architecture"]["input_size"] == F
    assert int((io["lengths"] < T).sum()) > 0 and int(io["lengths"].min()) >= 1
    assert io["probs"].shape == (B, len(meta["classes"]))
    with torch.inference_mode():
        logits = model(io["x"], io["lengths"])
    assert torch.allclose(logits, io["logits"], atol=1e-5)
    assert torch.allclose(torch.softmax(logits, -1), io["probs"], atol=1e-6)
    assert float(io["probs"].max(1).values.min()) < 0.9  # not saturated
    assert float(io["probs"].max(1).values.mean()) > 2.0 / len(meta["classes"])  # not uniform
    pt = torch.load(FIXTURE / "model.pt", weights_only=True)
    assert all(torch.equal(pt[k], v) for k, v in model.state_dict().items())

import sys
from pathlib import Path

import pytest
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from mocap_train.data import write_windows  # noqa: E402
from mocap_train.toy import make_toy  # noqa: E402

torch.set_num_threads(1)


@pytest.fixture
def tiny_windows(tmp_path):
    """A tiny windows export in the docs/FORMATS.md format (2 shards, varied lengths, 8 trials)."""
    d = make_toy(n=360, T=6, F=8, C=4, trials=8, seed=3, noise=0.5, static=1.0)
    classes = d.pop("classes")
    write_windows(tmp_path / "windows", classes=classes, shard_size=200, **d)
    return tmp_path / "windows"

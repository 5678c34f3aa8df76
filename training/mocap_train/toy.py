"""A synthetic but learnable windows problem (for tests and for the preset benchmark).

Class ``c`` has a static prototype ``p_c`` and a temporal pattern ``q_c * sin(w_c t + phase)``;
each trial adds its own offset and phases (so windows of a trial are correlated, as in real
data) and every frame gets Gaussian noise. Lengths are mostly T, some shorter.
"""

from __future__ import annotations

import numpy as np


def make_toy(n: int = 2000, T: int = 10, F: int = 24, C: int = 6, trials: int = 10, seed: int = 0,
             noise: float = 1.0, static: float = 0.35, short_fraction: float = 0.2) -> dict:
    """Arrays for ``data.write_windows``: x [n,T,F] f32, lengths, y, trial, marker, start, classes."""
    rng = np.random.default_rng(seed)
    proto = rng.normal(size=(C, F))
    q = rng.normal(size=(C, F))
    w = rng.uniform(0.2, 1.2, size=(C, 1))
    trial_off = rng.normal(scale=0.5, size=(trials, F))
    trial_phase = rng.uniform(0, 2 * np.pi, size=(trials, C))
    y = rng.integers(0, C, size=n)
    tr = np.sort(rng.integers(0, trials, size=n))
    start = rng.integers(0, 1000, size=n)
    t = np.arange(T)[None, :, None] + start[:, None, None]
    phase = trial_phase[tr, y][:, None, None]
    x = (static * proto[y][:, None, :]
         + q[y][:, None, :] * np.sin(w[y][:, None, :] * t + phase)
         + trial_off[tr][:, None, :]
         + noise * rng.normal(size=(n, T, F)))
    lengths = np.full(n, T, dtype=np.int64)
    short = rng.random(n) < short_fraction
    lengths[short] = rng.integers(1, T, size=int(short.sum())) if T > 1 else T
    x[np.arange(T)[None, :] >= lengths[:, None]] = 0.0
    return {"x": x.astype(np.float32), "lengths": lengths, "y": y.astype(np.int64), "trial": tr.astype(np.int64),
            "marker": y.astype(np.int64), "start": start.astype(np.int64),
            "classes": [f"M{c:02d}" for c in range(C)]}

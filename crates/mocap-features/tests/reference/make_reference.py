#!/usr/bin/env python3
"""Reference vectors for the Butterworth design and filtfilt of mocap-features.

Writes butter_filtfilt.json next to this script: for several orders, cut-offs, rates
and signal lengths (including runs shorter than scipy's default pad length, filtered
with padlen = len - 1 as mocap-features does), the coefficients of
scipy.signal.butter(order, cutoff / (rate / 2)), lfilter_zi, the input signal and
scipy.signal.filtfilt(b, a, x, padtype="odd", padlen=min(3 * (order + 1), len - 1)).

Usage: python3 make_reference.py   (needs numpy and scipy)
"""
import json
import os

import numpy as np
from scipy import signal


def main():
    rng = np.random.default_rng(20261213)
    cases = []
    for order in (1, 2, 3, 4):
        for rate, cutoff in ((100.0, 6.0), (60.0, 6.0), (500.0, 6.0), (250.0, 20.0), (100.0, 45.0)):
            for n in (1, 2, 3, 5, 9, 12, 15, 40, 257):
                t = np.arange(n) / rate
                # Metres, as mocap-features filters (prepare converts to metres first).
                x = (
                    0.5 * np.sin(2 * np.pi * 0.9 * t + order)
                    + 0.03 * np.sin(2 * np.pi * 11.0 * t)
                    + rng.normal(0.0, 0.002, n)
                    + 0.12
                )
                wn = cutoff / (rate / 2.0)
                b, a = signal.butter(order, wn)
                padlen = min(3 * max(len(a), len(b)), n - 1)
                y = signal.filtfilt(b, a, x, padtype="odd", padlen=padlen)
                cases.append(
                    {
                        "order": order,
                        "rate": rate,
                        "cutoff": cutoff,
                        "b": b.tolist(),
                        "a": a.tolist(),
                        "zi": signal.lfilter_zi(b, a).tolist(),
                        "padlen": padlen,
                        "x": x.tolist(),
                        "y": y.tolist(),
                    }
                )
    out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "butter_filtfilt.json")
    with open(out, "w") as f:
        json.dump({"scipy": __import__("scipy").__version__, "cases": cases}, f, indent=None)
    print(f"wrote {len(cases)} cases to {out}")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Reads one C3D file with one independent reader and saves what it saw as .npz.

Usage: python peer_read.py {c3d|ezc3d} FILE OUT.npz

Run in a child process by peer_roundtrip.py: ezc3d can abort the whole process (a C++
exception), and py-c3d can loop or raise on odd files; the parent only sees an exit code.
Saved arrays: `xyz` (frames x points x 3, NaN where the reader says the sample is
invalid), `valid` (frames x points), `analog` (samples x channels), and `meta` (a JSON
string: labels, point rate, analog rate, first and last frame, channel labels).
"""
import json
import sys
import warnings

import numpy as np


def strings(values):
    return [str(s).strip() for s in values]


def read_pyc3d(path):
    import c3d

    with open(path, "rb") as handle:
        r = c3d.Reader(handle)
        labels = []
        for key in ["POINT:LABELS"] + [f"POINT:LABELS{k}" for k in range(2, 20)]:
            p = r.get(key)
            if p is None:
                if key != "POINT:LABELS":
                    break
                continue
            labels += strings(p.string_array) if len(p.dimensions) >= 2 else [p.string_value.strip()]
        n = r.point_used
        labels = (labels + [""] * n)[:n]
        xyz, valid, analog = [], [], []
        for _, points, ana in r.read_frames(copy=True):
            v = points[:, 3] >= 0
            p = np.where(v[:, None], points[:, :3], np.nan)
            xyz.append(p)
            valid.append(v)
            if r.analog_used > 0:
                analog.append(np.asarray(ana, dtype=np.float64).T)
        nc = r.analog_used if r.analog_used > 0 else 0
        alabels = []
        p = r.get("ANALOG:LABELS")
        if p is not None and nc:
            alabels = strings(p.string_array) if len(p.dimensions) >= 2 else [p.string_value.strip()]
        meta = {
            "labels": labels,
            "rate": float(r.point_rate),
            "analog_rate": float(r.analog_rate) if nc else 0.0,
            "first_frame": int(r.first_frame),
            "last_frame": int(r.last_frame),
            "analog_labels": (alabels + [""] * nc)[:nc],
        }
    nf = len(xyz)
    xyz = np.array(xyz, dtype=np.float64).reshape(nf, n, 3)
    valid = np.array(valid, dtype=bool).reshape(nf, n)
    analog = np.concatenate(analog, axis=0) if analog else np.zeros((0, nc))
    return xyz, valid, analog, meta


def read_ezc3d(path):
    import ezc3d

    c = ezc3d.c3d(str(path))
    pts = c["data"]["points"]  # 4 x n x frames
    res = c["data"]["meta_points"]["residuals"]  # 1 x n x frames
    n, nf = pts.shape[1], pts.shape[2]
    xyz = np.transpose(pts[:3], (2, 1, 0)).astype(np.float64)
    valid = np.isfinite(xyz).all(axis=2)
    if res.size:
        valid &= np.transpose(res[0], (1, 0)) >= 0
    xyz[~valid] = np.nan
    params = c["parameters"]
    labels = []
    for key in ["LABELS"] + [f"LABELS{k}" for k in range(2, 20)]:
        if key in params["POINT"]:
            labels += strings(params["POINT"][key]["value"])
        elif key != "LABELS":
            break
    ana = c["data"]["analogs"]
    analog = ana[0].T.astype(np.float64) if ana.size else np.zeros((0, ana.shape[1] if ana.ndim == 3 else 0))
    nc = analog.shape[1]
    alabels = strings(params["ANALOG"]["LABELS"]["value"]) if "ANALOG" in params and "LABELS" in params["ANALOG"] else []
    h = c["header"]
    meta = {
        "labels": (labels + [""] * n)[:n],
        "rate": float(h["points"]["frame_rate"]),
        "analog_rate": float(h["analogs"]["frame_rate"]) if nc else 0.0,
        "first_frame": int(h["points"]["first_frame"]) + 1,
        "last_frame": int(h["points"]["last_frame"]) + 1,
        "analog_labels": (alabels + [""] * nc)[:nc],
    }
    return xyz, valid, analog, meta


def main():
    reader, path, out = sys.argv[1:4]
    warnings.simplefilter("ignore")
    xyz, valid, analog, meta = (read_pyc3d if reader == "c3d" else read_ezc3d)(path)
    np.savez(out, xyz=xyz, valid=valid, analog=analog, meta=np.array(json.dumps(meta)))


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Writes time-shifted copies of a TRC trial, so that windows exported at a sparse step
start at every offset of a short real trial.

Usage: python training/scripts/shifted_copies.py TRIAL.trc OUT_DIR [--every 2] [--span 80]

Copy k starts k x EVERY frames later (k = 0 .. SPAN / EVERY - 1), its NumFrames updated;
together, with `mocap-label windows --step SPAN`, they give the windows of a step of
EVERY frames. `scripts/train-default-models` uses it for the one real CMU trial in the
cmu-41 model's training set (cmu/85_02.c3d, subject 85; CMU's terms allow training).
"""
import argparse
from pathlib import Path


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("trial")
    ap.add_argument("out_dir")
    ap.add_argument("--every", type=int, default=2)
    ap.add_argument("--span", type=int, default=80)
    a = ap.parse_args()
    src = Path(a.trial)
    lines = src.read_text().splitlines()
    head = lines[:6]
    rows = [line for line in lines[6:] if line.strip()]
    out = Path(a.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    keys, values = head[1].split("\t"), head[2].split("\t")
    n = 0
    for k in range(0, a.span, a.every):
        if k >= len(rows):
            break
        vals = list(values)
        if "NumFrames" in keys:
            vals[keys.index("NumFrames")] = str(len(rows) - k)
        text = "\n".join(head[:2] + ["\t".join(vals)] + head[3:] + rows[k:]) + "\n"
        (out / f"{src.stem}_from{k:02d}.trc").write_text(text)
        n += 1
    print(f"wrote {n} copies of {src} to {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

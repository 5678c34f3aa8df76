#!/usr/bin/env python3
"""Round trip of every corpus C3D file through `mocap-label convert`, judged by two
independent readers (py-c3d and ezc3d, pinned in requirements.txt).

Usage: python peer_roundtrip.py --bin MOCAP_LABEL [--corpus DIR] [--generated]
                                [--known FILE] [--only SUBSTRING] [--jobs N] [--keep DIR]

For every *.c3d under DIR (sorted), each peer reads the source in a child process
(peer_read.py; ezc3d can abort its process). A source that no peer reads is counted as
"not peer-readable" and skipped. Otherwise `convert SRC OUT.c3d` must succeed, and every
peer that read the source must read OUT and see the same thing: frame count, first frame,
point labels, point rate, analog channel count, labels and rate, the pattern of valid
samples, coordinates of valid samples within 1e-3 of the file's unit, analog values within
1e-4 (relative, at least 1e-4 absolute).

With --generated, the files our commands write from the repository's own data (a
`synth` trial and a two-subject one, `label` outputs of those, of the C3D sample, of a TRC and of a TDF trial, `convert`
outputs of a TRC and a TDF trial) must open in both peers with the frames, points,
labels and point rate our `info --json` reports; this part needs no corpus.

Intended differences are listed in the known-differences file (JSON: path relative to DIR
-> {"peer": "c3d"|"ezc3d"|"both", "checks": [...], "reason": "..."}). A listed difference
that no longer happens is reported too, so the list stays true. Exits 1 on any problem.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
PEERS = ("c3d", "ezc3d")
TIMEOUT_S = 120


def peer_read(peer, path, out):
    """Runs peer_read.py in a child; returns (data or None, error text)."""
    try:
        r = subprocess.run(
            [sys.executable, str(HERE / "peer_read.py"), peer, str(path), str(out)],
            capture_output=True,
            text=True,
            timeout=TIMEOUT_S,
        )
    except subprocess.TimeoutExpired:
        return None, f"timed out after {TIMEOUT_S} s"
    if r.returncode != 0:
        last = (r.stderr.strip().splitlines() or [f"exit {r.returncode}"])[-1]
        return None, last[:200]
    with np.load(out) as z:
        return {
            "xyz": z["xyz"],
            "valid": z["valid"],
            "analog": z["analog"],
            "meta": json.loads(str(z["meta"])),
        }, ""


def compare(src, ours):
    """The checks that differ between two peer reads, each with a short explanation."""
    diffs = {}
    ms, mo = src["meta"], ours["meta"]
    if src["valid"].shape != ours["valid"].shape:
        diffs["shape"] = f"frames x points {src['valid'].shape} -> {ours['valid'].shape}"
        return diffs
    if ms["first_frame"] != mo["first_frame"]:
        diffs["first_frame"] = f"{ms['first_frame']} -> {mo['first_frame']}"
    if ms["labels"] != mo["labels"]:
        bad = [i for i, (a, b) in enumerate(zip(ms["labels"], mo["labels"])) if a != b]
        i = bad[0]
        diffs["labels"] = f"{len(bad)} differ, first #{i}: {ms['labels'][i]!r} -> {mo['labels'][i]!r}"
    if not np.isclose(ms["rate"], mo["rate"], rtol=1e-6):
        diffs["rate"] = f"{ms['rate']} -> {mo['rate']}"
    vs, vo = src["valid"], ours["valid"]
    if not np.array_equal(vs, vo):
        lost = int((vs & ~vo).sum())
        gained = int((~vs & vo).sum())
        diffs["valid"] = f"{lost} valid samples became gaps, {gained} gaps became samples"
    both = vs & vo
    if both.any():
        d = np.abs(src["xyz"][both] - ours["xyz"][both])
        worst = float(np.nanmax(d)) if d.size else 0.0
        if not np.isfinite(worst) or worst > 1e-3:
            diffs["points"] = f"coordinates differ by up to {worst:.4g}"
    a, b = src["analog"], ours["analog"]
    if a.shape[1] != b.shape[1]:
        diffs["analog_channels"] = f"{a.shape[1]} -> {b.shape[1]} channels"
    else:
        if a.shape[1] and ms["analog_labels"] != mo["analog_labels"]:
            diffs["analog_labels"] = "channel labels differ"
        if a.shape[1] and not np.isclose(ms["analog_rate"], mo["analog_rate"], rtol=1e-6):
            diffs["analog_rate"] = f"{ms['analog_rate']} -> {mo['analog_rate']}"
        if a.shape != b.shape:
            diffs["analog"] = f"analog samples {a.shape} -> {b.shape}"
        elif a.size:
            fa, fb = np.isfinite(a), np.isfinite(b)
            ok = fa & fb
            d = np.abs(a[ok] - b[ok]) / np.maximum(1.0, np.abs(a[ok]))
            worst = float(d.max()) if d.size else 0.0
            if not np.array_equal(fa, fb) or worst > 1e-4:
                diffs["analog"] = f"values differ by up to {worst:.3g} (relative)"
    return diffs


def check_file(args, path, rel, known):
    """Returns (status, lines): status one of identical, known, unreadable, problem."""
    lines, problems = [], []
    entry = known.get(rel, {})
    known_peers = {"both": PEERS}.get(entry.get("peer"), (entry.get("peer"),))
    known_checks = set(entry.get("checks", []))
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        sources = {}
        for peer in PEERS:
            data, err = peer_read(peer, path, tmp / f"src-{peer}.npz")
            if data is not None:
                sources[peer] = data
        if not sources:
            return "unreadable", [f"{rel}: no peer reads the source; skipped"]
        out = tmp / "ours.c3d"
        r = subprocess.run([args.bin, "convert", str(path), str(out)], capture_output=True, text=True)
        if r.returncode != 0:
            return "problem", [f"{rel}: convert failed: {r.stderr.strip()[:300]}"]
        if args.keep:
            keep = Path(args.keep) / rel.replace("/", "__")
            keep.write_bytes(out.read_bytes())
        seen_known = set()
        for peer, src in sources.items():
            ours, err = peer_read(peer, out, tmp / f"ours-{peer}.npz")
            if ours is None:
                problems.append(f"{rel} [{peer}]: reads the source but not our output: {err}")
                continue
            for check, what in compare(src, ours).items():
                if peer in known_peers and check in known_checks:
                    seen_known.add(check)
                    lines.append(f"{rel} [{peer}]: known: {check}: {what}")
                else:
                    problems.append(f"{rel} [{peer}]: {check}: {what}")
        stale = known_checks - seen_known
        if entry and stale and any(p in sources for p in known_peers):
            problems.append(f"{rel}: listed as a known difference ({', '.join(sorted(stale))}) but it no longer differs; update the list")
    if problems:
        return "problem", lines + problems
    return ("known" if lines else "identical"), lines


REPO = HERE.parent.parent


def generated_outputs(args, tmp):
    """Writes what our commands write, from the repository's data; yields (name, path)."""
    sample = REPO / "data/samples/nexgen-walk.c3d"
    trc = REPO / "crates/mocap-io/tests/data/walk1-excerpt.trc"
    tdf = REPO / "crates/mocap-io/tests/data/gait9-small.tdf"
    jobs = [
        ("synth plug-in-gait gait", ["synth", "--markerset", "plug-in-gait", "--task", "gait",
                                     "--frames", "120", "--seed", "5", "-o", "synth.c3d"], "synth.c3d"),
        ("synth ior-full static 50 Hz", ["synth", "--markerset", "ior-full", "--task", "static",
                                         "--frames", "60", "--rate", "50", "--seed", "6", "-o", "synth50.c3d"], "synth50.c3d"),
        ("synth two subjects", ["synth", "--subjects", "2", "--task", "gait", "--frames", "150",
                                "--seed", "7", "-o", "synth2.c3d"], "synth2.c3d"),
        ("label two subjects", ["label", "synth2.c3d", "--model", "plug-in-gait",
                                "-o", "label2.c3d"], "label2.c3d"),
        ("label C3D sample", ["label", str(sample), "-o", "label.c3d"], "label.c3d"),
        ("label TRC", ["label", str(trc), "-o", "label-trc.c3d"], "label-trc.c3d"),
        ("label TDF (metres)", ["label", str(tdf), "--model", "ior-full", "-o", "label-tdf.c3d"], "label-tdf.c3d"),
        ("convert TRC", ["convert", str(trc), "trc.c3d"], "trc.c3d"),
        ("convert TDF", ["convert", str(tdf), "tdf.c3d"], "tdf.c3d"),
    ]
    for name, cmd, out in jobs:
        r = subprocess.run([args.bin] + cmd, capture_output=True, text=True, cwd=tmp)
        yield name, (tmp / out if r.returncode == 0 else None), r.stderr.strip()[-300:]


def check_generated(args):
    problems, ok = [], 0
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for name, path, err in generated_outputs(args, tmp):
            if path is None:
                problems.append(f"generated {name}: the command failed: {err}")
                continue
            r = subprocess.run([args.bin, "info", "--json", str(path)], capture_output=True, text=True)
            info = json.loads(r.stdout)
            bad = []
            for peer in PEERS:
                data, perr = peer_read(peer, path, tmp / f"{path.stem}-{peer}.npz")
                if data is None:
                    bad.append(f"[{peer}] cannot read it: {perr}")
                    continue
                m = data["meta"]
                if data["valid"].shape != (info["frames"], info["points"]):
                    bad.append(f"[{peer}] frames x points {data['valid'].shape}, info says {(info['frames'], info['points'])}")
                if m["labels"] != [l.strip() for l in info["labels"]]:
                    bad.append(f"[{peer}] labels differ from info's")
                if not np.isclose(m["rate"], info["rate"], rtol=1e-6):
                    bad.append(f"[{peer}] rate {m['rate']}, info says {info['rate']}")
            if bad:
                problems += [f"generated {name}: {b}" for b in bad]
            else:
                ok += 1
                print(f"  generated {name}: both peers read {info['frames']} frames x {info['points']} points")
    for p in problems:
        print("PROBLEM " + p)
    return ok, len(problems)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bin", required=True)
    ap.add_argument("--corpus", default="")
    ap.add_argument("--generated", action="store_true")
    ap.add_argument("--known", default=str(HERE / "peer_roundtrip_known.json"))
    ap.add_argument("--only", default="")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--keep", default="")
    args = ap.parse_args()
    args.bin = str(Path(args.bin).resolve())
    gen_ok = gen_bad = 0
    if args.generated:
        gen_ok, gen_bad = check_generated(args)
        print(f"generated outputs: {gen_ok} open in both peers, {gen_bad} problems")
    if not args.corpus:
        print(f"{gen_ok} passed, {gen_bad} failed")
        sys.exit(1 if gen_bad else 0)
    corpus = Path(args.corpus)
    known = json.loads(Path(args.known).read_text()) if Path(args.known).exists() else {}
    known.pop("_comment", None)
    files = sorted(p for p in corpus.rglob("*") if p.suffix.lower() == ".c3d" and p.is_file())
    files = [p for p in files if args.only in str(p.relative_to(corpus))]
    missing = [k for k in known if not (corpus / k).exists()]
    rels = [str(p.relative_to(corpus)) for p in files]
    with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        results = list(pool.map(lambda pr: check_file(args, pr[0], pr[1], known), zip(files, rels)))
    counts = {"identical": 0, "known": 0, "unreadable": 0, "problem": 0}
    for status, lines in results:
        counts[status] += 1
        for line in lines:
            print(("PROBLEM " if status == "problem" and "known:" not in line else "  ") + line)
    for k in missing if not args.only else []:
        print(f"PROBLEM {k}: in the known-differences list but not in the corpus")
        counts["problem"] += 1
    readable = counts["identical"] + counts["known"] + counts["problem"]
    print(
        f"peer round trip: {counts['identical']} of {readable} peer-readable files identical, "
        f"{counts['known']} with documented differences only, {counts['problem']} with problems; "
        f"{counts['unreadable']} not peer-readable"
    )
    passed = counts["identical"] + counts["known"] + gen_ok
    failed = counts["problem"] + gen_bad
    print(f"{passed} passed, {failed} failed")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()

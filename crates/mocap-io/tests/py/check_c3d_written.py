#!/usr/bin/env python3
"""Cross-check C3D files written by mocap-io against independent readers.

Usage: python check_c3d_written.py DIR

DIR holds pairs NAME.c3d + NAME.json written by the Rust test
`crates/mocap-io/tests/crosscheck_dump.rs` (MOCAP_C3D_CROSSCHECK_DIR=DIR). For every pair,
the `c3d` PyPI package (py-c3d) must read the file and give the same point count, frame
count and range, rates, labels, coordinates, residuals (validity and value), camera masks,
analog labels and samples, and events as the JSON; when `ezc3d` is importable it must
agree too (ezc3d does not read MIPS files: those are skipped for it). Exits 1 on any
difference, printing each; prints one line per file and reader otherwise.
"""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

import c3d

try:
    import ezc3d
except ImportError:  # optional
    ezc3d = None

PROBLEMS = []


def problem(name, reader, what):
    PROBLEMS.append(f"{name} [{reader}]: {what}")


def close(a, b, tol):
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    return a.shape == b.shape and np.all(np.abs(a - b) <= tol * np.maximum(1.0, np.abs(b)))


def expected_arrays(d):
    nf, npnt = d["frames"], len(d["labels"])
    xyz = np.full((nf, npnt, 3), np.nan)
    valid = np.zeros((nf, npnt), bool)
    for f, row in enumerate(d["points"]):
        for p, v in enumerate(row):
            if v is not None:
                xyz[f, p] = v
                valid[f, p] = True
    res = np.array([[np.nan if r is None else r for r in row] for row in d["residuals"]]).reshape(nf, npnt)
    cams = np.array(d["cameras"], dtype=np.int64).reshape(nf, npnt)
    nc = len(d["analog_labels"])
    if nc:
        ana = np.array([[np.nan if v is None else v for v in row] for row in d["analog"]], dtype=np.float64)
        ana = ana.reshape(-1, nc)
    else:
        ana = np.zeros((0, 0))
    return xyz, valid, res, cams, ana


def string_list(reader, key):
    p = reader.get(key)
    if p is None:
        return []
    if p.dimensions and len(p.dimensions) >= 2:
        return [s.strip() for s in p.string_array]
    return [p.string_value.strip()]


def check_pyc3d(path, d):
    name = path.name
    xyz, valid, res, cams, ana = expected_arrays(d)
    with open(path, "rb") as h:
        r = c3d.Reader(h)
        labels = string_list(r, "POINT:LABELS")
        for k in range(2, 10):
            if r.get(f"POINT:LABELS{k}") is None:
                break
            labels += string_list(r, f"POINT:LABELS{k}")
        if labels != d["labels"]:
            problem(name, "c3d", f"labels {labels[:5]}... vs {d['labels'][:5]}...")
        if r.point_used != len(d["labels"]):
            problem(name, "c3d", f"point_used {r.point_used} vs {len(d['labels'])}")
        if abs(r.point_rate - d["rate"]) > 1e-4 * d["rate"]:
            problem(name, "c3d", f"rate {r.point_rate} vs {d['rate']}")
        if r.first_frame != d["first_frame"] or r.frame_count != d["frames"]:
            problem(name, "c3d", f"frames {r.first_frame}+{r.frame_count} vs {d['first_frame']}+{d['frames']}")
        nc = len(d["analog_labels"])
        if r.analog_used != nc:
            problem(name, "c3d", f"analog_used {r.analog_used} vs {nc}")
        if nc and string_list(r, "ANALOG:LABELS") != d["analog_labels"]:
            problem(name, "c3d", "analog labels differ")
        if nc and abs(r.analog_rate - d["analog_rate"]) > 1e-4 * d["analog_rate"]:
            problem(name, "c3d", f"analog rate {r.analog_rate} vs {d['analog_rate']}")
        got_xyz, got_res, got_cam, got_ana = [], [], [], []
        for _, pts, an in r.read_frames():
            got_xyz.append(pts[:, :3].copy())
            got_res.append(pts[:, 3].copy())
            got_cam.append(pts[:, 4].copy())
            if nc:
                got_ana.append(np.asarray(an, dtype=np.float64).reshape(nc, -1).T.copy())
        gx = np.array(got_xyz).reshape(xyz.shape)
        gr = np.array(got_res).reshape(res.shape)
        gc = np.array(got_cam).reshape(cams.shape)
        gvalid = gr >= 0
        if not np.array_equal(gvalid, valid):
            problem(name, "c3d", f"validity differs at {int((gvalid != valid).sum())} samples")
        both = gvalid & valid
        tol = 1e-6 if d["storage"] == "float" else 1e-6
        if not close(gx[both], xyz[both], tol):
            problem(name, "c3d", f"coordinates differ (max {np.nanmax(np.abs(gx[both] - xyz[both]))})")
        if not close(gr[both], res[both], 1e-5):
            problem(name, "c3d", "residuals differ")
        if not np.array_equal(gc[both].astype(np.int64), cams[both] & 0x7F):
            problem(name, "c3d", "camera masks differ")
        if nc:
            ga = np.concatenate(got_ana, axis=0)
            if not close(ga, ana, 1e-5):
                problem(name, "c3d", f"analog differs (max {np.max(np.abs(ga - ana))})")
        # Events from the EVENT group.
        ev = d["events"]
        if ev:
            if r.get("EVENT:USED") is not None:
                times = r.get("EVENT:TIMES").float_array.reshape(-1, 2)
                lab = string_list(r, "EVENT:LABELS")
                ctx = string_list(r, "EVENT:CONTEXTS")
                t = (times[:, 0] * 60 + times[:, 1]).tolist()
            else:  # header events only
                n = int(r.header.event_count)
                lab = [str(x).strip() for x in r.header.event_labels[:n]]
                ctx = [""] * n
                t = [float(x) for x in r.header.event_timings[:n]]
            want = [(e["label"], e["context"], e["time"]) for e in ev]
            got = list(zip(lab, ctx, t))
            if len(got) != len(want) or any(
                a[0] != b[0] or a[1] != b[1] or abs(a[2] - b[2]) > 1e-6 for a, b in zip(got, want)
            ):
                problem(name, "c3d", f"events {got} vs {want}")
    print(f"{name:<40} c3d    ok" if not any(p.startswith(name + " [c3d]") for p in PROBLEMS) else f"{name:<40} c3d    DIFFERS")


def check_ezc3d(path, d):
    name = path.name
    if d["processor"] == "MIPS":
        print(f"{name:<40} ezc3d  skipped (ezc3d does not read MIPS)")
        return
    xyz, valid, res, cams, ana = expected_arrays(d)
    try:
        e = ezc3d.c3d(str(path))
    except Exception as ex:  # noqa: BLE001
        problem(name, "ezc3d", f"cannot read: {ex}")
        print(f"{name:<40} ezc3d  FAILS")
        return
    p = e["parameters"]
    labels = list(p["POINT"]["LABELS"]["value"])
    for k in range(2, 10):
        if f"LABELS{k}" not in p["POINT"]:
            break
        labels += list(p["POINT"][f"LABELS{k}"]["value"])
    labels = [s.strip() for s in labels]
    if labels != d["labels"]:
        problem(name, "ezc3d", f"labels {labels[:5]}... vs {d['labels'][:5]}...")
    pts = e["data"]["points"]  # 4 x points x frames
    if not d["labels"] and not d["analog_labels"]:
        # Nothing is stored per frame: ezc3d counts no frame (the header's range is all
        # that says how many there were; py-c3d and we read it).
        if pts.shape[1:] != (0, 0):
            problem(name, "ezc3d", f"points shape {pts.shape} for a file with nothing per frame")
        print(f"{name:<40} ezc3d  ok (no data per frame: 0 frames)")
        return
    if pts.shape[2] != d["frames"] or pts.shape[1] != len(d["labels"]):
        problem(name, "ezc3d", f"points shape {pts.shape}")
        return
    gx = np.transpose(pts[:3], (2, 1, 0))
    gr = np.transpose(e["data"]["meta_points"]["residuals"][0], (1, 0))
    gvalid = np.all(np.isfinite(gx), axis=2) & (gr >= 0)
    if not np.array_equal(gvalid, valid):
        problem(name, "ezc3d", f"validity differs at {int((gvalid != valid).sum())} samples")
    both = gvalid & valid
    if not close(gx[both], xyz[both], 1e-6):
        problem(name, "ezc3d", "coordinates differ")
    # Residual values are not compared with ezc3d: it splits the residual word into
    # (camera byte, residual byte) the other way round from C3D.org, BTK and py-c3d, and
    # for float storage reads the float's raw bytes as two words. Validity is compared.
    rate = float(np.ravel(p["POINT"]["RATE"]["value"])[0])
    if abs(rate - d["rate"]) > 1e-4 * d["rate"]:
        problem(name, "ezc3d", f"rate {rate}")
    nc = len(d["analog_labels"])
    if nc:
        ga = np.asarray(e["data"]["analogs"][0], dtype=np.float64).T  # samples x channels
        if not close(ga, ana, 1e-5):
            problem(name, "ezc3d", "analog differs")
        alab = [s.strip() for s in p["ANALOG"]["LABELS"]["value"]]
        if alab != d["analog_labels"]:
            problem(name, "ezc3d", "analog labels differ")
    if d["events"]:
        if "EVENT" in p and "USED" in p["EVENT"]:
            ev = p["EVENT"]
            lab = [s.strip() for s in ev["LABELS"]["value"]]
            t = np.asarray(ev["TIMES"]["value"], dtype=np.float64)
            t = t.reshape(2, -1, order="F") if t.ndim == 1 else t
            times = (t[0] * 60 + t[1]).tolist()
        else:  # header events only
            n = len(d["events"])
            lab = [s.strip() for s in e["header"]["events"]["events_label"][:n]]
            times = [float(x) for x in e["header"]["events"]["events_time"][:n]]
        want = [(x["label"], x["time"]) for x in d["events"]]
        if len(lab) != len(want) or any(a != b[0] or abs(tt - b[1]) > 1e-6 for a, tt, b in zip(lab, times, want)):
            problem(name, "ezc3d", f"events {list(zip(lab, times))} vs {want}")
    print(f"{name:<40} ezc3d  ok" if not any(p_.startswith(name + " [ezc3d]") for p_ in PROBLEMS) else f"{name:<40} ezc3d  DIFFERS")


def check_one(json_path):
    """Checks one dump with both readers in this process; returns the problem count."""
    d = json.loads(Path(json_path).read_text())
    path = Path(json_path).parent / d["file"]
    try:
        check_pyc3d(path, d)
    except Exception as ex:  # noqa: BLE001
        problem(path.name, "c3d", f"raised {type(ex).__name__}: {ex}")
    if ezc3d is not None:
        try:
            check_ezc3d(path, d)
        except Exception as ex:  # noqa: BLE001
            problem(path.name, "ezc3d", f"raised {type(ex).__name__}: {ex}")
    for p in PROBLEMS:
        print("PROBLEM", p)
    return len(PROBLEMS)


def main():
    if len(sys.argv) == 3 and sys.argv[1] == "--one":
        return 1 if check_one(sys.argv[2]) else 0
    if len(sys.argv) != 2:
        print(__doc__)
        return 2
    folder = Path(sys.argv[1])
    pairs = sorted(folder.glob("*.json"))
    if not pairs:
        print(f"no .json dumps in {folder}")
        return 1
    # Each file in a child process: ezc3d can abort the process (a C++ exception).
    failed = 0
    for j in pairs:
        r = subprocess.run([sys.executable, __file__, "--one", str(j)], capture_output=True, text=True)
        sys.stdout.write(r.stdout)
        if r.returncode != 0:
            failed += 1
            if not r.stdout.count("PROBLEM"):
                tail = (r.stderr.strip().splitlines() or [f"exit {r.returncode}"])[-1]
                print(f"PROBLEM {j.stem}: a reader aborted the process ({r.returncode}): {tail}")
    if ezc3d is None:
        print("ezc3d not installed: checked with py-c3d only")
    print(f"{len(pairs)} files, {failed} with problems")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

"""Makes the small TDF fixtures of tests/tdf.rs from BTKData's gait9.tdf.

Usage: python make_tdf_fixtures.py PATH/TO/gait9.tdf OUTDIR

Independent of the Rust reader: parses gait9.tdf with struct, keeps its first three
blocks byte for byte, and writes
- gait9-small.tdf: those blocks plus a Data3D block (format 1, by track, with links)
  holding the first 120 frames of all 30 tracks;
- gait9-small-byframe.tdf: the same data as a Data3D block of format 3 (by frame);
  plus, after it, an EMG block (format 2) with the first 600 samples of the 6 EMG
  channels (so that write-back must shift the offset of a following block);
- gait9-small.json: the expected figures (frames, tracks, rate, labels, valid
  samples, and some sample values) for the tests.
"""
import json
import math
import struct
import sys

KEEP_FRAMES = 120
KEEP_EMG = 600
src = open(sys.argv[1], "rb").read()
out = sys.argv[2]

n = struct.unpack_from("<i", src, 20)[0]
entries = [struct.unpack_from("<IIii", src, 64 + 288 * i) for i in range(n)]
d3 = [e for e in entries if e[0] == 5 and e[1] != 0][0]
off = d3[2]
nf, rate, start, nt = struct.unpack_from("<iifi", src, off)
header = bytearray(src[off:off + 80])
p = off + 80
nl = struct.unpack_from("<i", src, p)[0]
link_bytes = src[p:p + 8 + 8 * nl]
p += 8 + 8 * nl
tracks = []
for t in range(nt):
    label = src[p:p + 256]
    p += 256
    ns = struct.unpack_from("<i", src, p)[0]
    p += 8
    segs = struct.unpack_from("<%di" % (2 * ns), src, p)
    p += 8 * ns
    data = [None] * nf
    for s in range(ns):
        first, count = segs[2 * s], segs[2 * s + 1]
        for k in range(count):
            data[first + k] = struct.unpack_from("<3f", src, p)
            p += 12
    tracks.append((label, data[:KEEP_FRAMES]))

struct.pack_into("<i", header, 0, KEEP_FRAMES)

emg = [e for e in entries if e[0] == 11 and e[1] == 2][0]
eo = emg[2]
nc, erate, estart, ens = struct.unpack_from("<iifi", src, eo)
emg_head = bytearray(src[eo:eo + 16 + 2 * nc + 256 * nc])
struct.pack_into("<i", emg_head, 12, KEEP_EMG)
emg_data_at = eo + 16 + 2 * nc + 256 * nc
emg_block = bytes(emg_head) + src[emg_data_at:emg_data_at + 4 * nc * KEEP_EMG]
emg_values = [struct.unpack_from("<%df" % nc, src, emg_data_at + 4 * nc * k) for k in range(KEEP_EMG)]


def by_track():
    b = bytearray(header) + link_bytes
    for label, data in tracks:
        segs = []
        f = 0
        while f < KEEP_FRAMES:
            if data[f] is not None:
                s = f
                while f < KEEP_FRAMES and data[f] is not None:
                    f += 1
                segs.append((s, f - s))
            else:
                f += 1
        b += label + struct.pack("<ii", len(segs), 0)
        for s in segs:
            b += struct.pack("<ii", *s)
        for s, c in segs:
            for f in range(s, s + c):
                b += struct.pack("<3f", *data[f])
    return bytes(b)


def by_frame():
    b = bytearray(header) + link_bytes
    for label, _ in tracks:
        b += label
    for f in range(KEEP_FRAMES):
        for _, data in tracks:
            b += struct.pack("<3f", *(data[f] or (0.0, 0.0, 0.0)))
    return bytes(b)


def tdf(d3block, fmt):
    kept = [e for e in entries if e[0] in (6, 2, 7) and e[1] != 0]
    table = []
    blocks = b""
    pos = 64 + 288 * 6
    for e in kept:
        table.append((e[0], e[1], pos, e[3], 64 + 288 * entries.index(e)))
        blocks += src[e[2]:e[2] + e[3]]
        pos += e[3]
    table.append((5, fmt, pos, len(d3block), 64 + 288 * entries.index(d3)))
    blocks += d3block
    pos += len(d3block)
    table.append((11, 2, pos, len(emg_block), 64 + 288 * entries.index(emg)))
    blocks += emg_block
    end = pos + len(emg_block)
    b = bytearray(src[:64])
    struct.pack_into("<i", b, 20, 6)
    for t, f, o, s, at in table:
        b += struct.pack("<IIii", t, f, o, s) + src[at + 16:at + 288]
    for _ in range(6 - len(table)):
        b += struct.pack("<IIii", 0, 0, end, 0) + bytes(272)
    return bytes(b) + blocks


open(out + "/gait9-small.tdf", "wb").write(tdf(by_track(), 1))
open(out + "/gait9-small-byframe.tdf", "wb").write(tdf(by_frame(), 3))
labels = [l.split(b"\0")[0].decode("latin-1").strip() for l, _ in tracks]
valid = sum(1 for _, d in tracks for v in d if v is not None)
samples = []
for t, f in [(0, 111), (2, 0), (8, 66), (19, 119), (29, 0), (24, 50)]:
    v = tracks[t][1][f]
    samples.append({"track": t, "frame": f, "xyz": list(v) if v else None})
json.dump(
    {
        "frames": KEEP_FRAMES,
        "tracks": nt,
        "rate": rate,
        "start_time": start,
        "links": nl,
        "labels": labels,
        "valid_samples": valid,
        "samples": samples,
        "emg_channels": nc,
        "emg_rate": erate,
        "emg_labels": [
            emg_head[16 + 2 * nc + 256 * c:16 + 2 * nc + 256 * (c + 1)].split(b"\0")[0].decode()
            for c in range(nc)
        ],
        # The analog data cover the 120 3D frames: 120 * 1000 / 250 = 480 samples.
        "analog_samples": KEEP_FRAMES * erate // rate,
        "emg_sample_300": list(emg_values[300]),
    },
    open(out + "/gait9-small.json", "w"),
    indent=1,
)

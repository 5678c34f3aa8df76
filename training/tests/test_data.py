import json

import numpy as np
import pytest
import torch
from safetensors.numpy import load_file, save_file

from mocap_train.data import (DataError, WindowDataset, batches, collate, load_windows, split_by_trial,
                              write_windows)


def test_round_trip_over_shards(tiny_windows):
    ws = load_windows(tiny_windows)
    man = json.loads((tiny_windows / "manifest.json").read_text())
    assert len(man["shards"]) == 2 and man["windows"] == 360 == len(ws)
    assert ws.x.shape == (360, 6, 8) and ws.x.dtype == torch.float32
    assert ws.n_classes == 4 and ws.window == 6 and ws.features == 8
    # zeros after each window's length (the writer enforces the contract)
    t = torch.arange(6)[None, :, None].expand(360, 6, 8)
    assert bool((ws.x[t >= ws.lengths[:, None, None]] == 0).all())
    assert int(ws.lengths.min()) >= 1 and int(ws.lengths.max()) == 6 and int(ws.lengths.min()) < 6


def _corrupt(tiny_windows, key, value):
    path = tiny_windows / "windows-00001.safetensors"
    t = load_file(str(path))
    t[key] = value(t[key])
    save_file(t, str(path))


@pytest.mark.parametrize("key,value,msg", [
    ("y", lambda a: a.astype(np.int32), "expected int64"),
    ("lengths", lambda a: np.where(np.arange(a.size) == 0, 99, a), "lengths outside"),
    ("y", lambda a: np.where(np.arange(a.size) == 0, 4, a), "class index"),
    ("x", lambda a: np.where(np.arange(a.size).reshape(a.shape) == 0, np.nan, a).astype(np.float32), "NaN"),
    ("x", lambda a: a[:, :5].copy(), "expected float32"),
])
def test_bad_shards_are_named(tiny_windows, key, value, msg):
    _corrupt(tiny_windows, key, value)
    with pytest.raises(DataError, match=msg):
        load_windows(tiny_windows)


def test_bad_manifests_are_named(tiny_windows):
    man_path = tiny_windows / "manifest.json"
    man = json.loads(man_path.read_text())
    with pytest.raises(DataError, match="no manifest"):
        load_windows(tiny_windows / "nope")
    for change, msg in [({"format": "other/1"}, "format"), ({"windows": 361}, "manifest says"),
                        ({"shards": [{"file": "../x", "windows": 1}]}, "plain file name"),
                        ({"shards": [{"file": "missing.safetensors", "windows": 360}]}, "missing")]:
        man_path.write_text(json.dumps({**man, **change}))
        with pytest.raises(DataError, match=msg):
            load_windows(tiny_windows)
    man_path.write_text("{not json")
    with pytest.raises(DataError, match="cannot read"):
        load_windows(tiny_windows)
    (tiny_windows / "windows-00000.safetensors").write_bytes(b"\xff" * 20)
    man_path.write_text(json.dumps(man))
    with pytest.raises(DataError, match="safetensors"):
        load_windows(tiny_windows)


def test_split_is_by_trial_and_deterministic():
    trial = torch.tensor(np.repeat(np.arange(20), 7))
    s = split_by_trial(trial, 0.15, 0.15, seed=5)
    assert len(s.val_trials) == 3 and len(s.test_trials) == 3 and len(s.train_trials) == 14
    sets = [set(trial[i].tolist()) for i in (s.train, s.val, s.test)]
    assert sets[0].isdisjoint(sets[1]) and sets[0].isdisjoint(sets[2]) and sets[1].isdisjoint(sets[2])
    assert sorted(torch.cat([s.train, s.val, s.test]).tolist()) == list(range(140))
    assert sets[1] == set(s.val_trials)
    s2 = split_by_trial(trial, 0.15, 0.15, seed=5)
    assert torch.equal(s.val, s2.val) and torch.equal(s.test, s2.test)
    one = split_by_trial(torch.zeros(5, dtype=torch.int64))
    assert one.train.numel() == 5 and one.val.numel() == 0 and one.test.numel() == 0
    two = split_by_trial(torch.tensor([0, 0, 1, 1]))
    assert len(two.train_trials) == 1 and len(two.val_trials) == 1 and two.test.numel() == 0
    with pytest.raises(DataError):
        split_by_trial(trial, 0.6, 0.5)


def test_collate_pads_with_zeros_and_keeps_lengths():
    items = [(torch.ones(3, 2), 1, 3), (torch.full((5, 2), 2.0), 0, 5), (torch.ones(1, 2), 2, 1)]
    x, lengths, y = collate(items)
    assert x.shape == (3, 5, 2)
    assert lengths.tolist() == [3, 5, 1] and y.tolist() == [1, 0, 2]
    assert bool((x[0, 3:] == 0).all()) and bool((x[2, 1:] == 0).all()) and bool((x[1] == 2).all())


def test_fast_batches_equal_dataset_plus_collate(tiny_windows):
    ws = load_windows(tiny_windows)
    ds = WindowDataset(ws)
    order = torch.randperm(len(ws), generator=torch.Generator().manual_seed(0))
    for bi, (x, lengths, y) in enumerate(batches(ws, 7, order)):
        idx = order[bi * 7:(bi + 1) * 7]
        xc, lc, yc = collate([ds[int(i)] for i in idx])
        assert torch.equal(x, xc) and torch.equal(lengths, lc) and torch.equal(y, yc)
    # a singleton last batch is dropped only on request
    n = len(list(batches(ws, 359)))
    assert n == 2 and len(list(batches(ws, 359, drop_singleton=True))) == 1


def test_writer_zeroes_padding(tmp_path):
    x = np.ones((2, 3, 2), np.float32)
    write_windows(tmp_path, x=x, lengths=np.array([1, 3]), y=np.array([0, 1]), trial=np.array([0, 1]),
                  classes=["a", "b"])
    ws = load_windows(tmp_path)
    assert ws.x[0, 1:].abs().sum() == 0 and ws.x[1].sum() == 6


def test_kept_trials_always_train():
    trial = torch.arange(10).repeat_interleave(3)
    for seed in range(5):
        s = split_by_trial(trial, 0.3, 0.3, seed, keep=[7, 9])
        assert {7, 9} <= set(s.train_trials)
        assert not {7, 9} & set(s.val_trials + s.test_trials)
        assert sorted(s.train_trials + s.val_trials + s.test_trials) == list(range(10))
    # Without keep, the same split as before.
    a, b = split_by_trial(trial, 0.3, 0.3, 1), split_by_trial(trial, 0.3, 0.3, 1, keep=[])
    assert (a.train_trials, a.val_trials, a.test_trials) == (b.train_trials, b.val_trials, b.test_trials)
    assert torch.equal(a.train, b.train)


def test_two_exports_merge_with_their_trials_renumbered(tmp_path):
    from mocap_train.data import merge_windows, write_windows
    from mocap_train.toy import make_toy

    sets = []
    for k, n in enumerate((60, 30)):
        d = make_toy(n=n, T=6, F=8, C=4, trials=3, seed=k, noise=0.5, static=1.0)
        classes = d.pop("classes")
        trials = [{"index": i, "path": f"set{k}/t{i}.c3d"} for i in range(3)]
        write_windows(tmp_path / f"w{k}", classes=classes, trials=trials, **d)
        sets.append(load_windows(tmp_path / f"w{k}"))
    m = merge_windows(sets)
    assert len(m) == 90 and m.n_classes == 4
    assert torch.equal(m.x[60:], sets[1].x) and torch.equal(m.trial[60:], sets[1].trial + 3)
    assert [t["index"] for t in m.manifest["trials"]] == list(range(6))
    assert m.manifest["trials"][4]["path"] == "set1/t1.c3d"
    bad = load_windows(tmp_path / "w1")
    bad.manifest = dict(bad.manifest, window=7)
    with pytest.raises(DataError, match="window"):
        merge_windows([sets[0], bad])

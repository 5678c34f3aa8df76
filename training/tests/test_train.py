import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch
from safetensors.torch import load_file

from mocap_train.__main__ import main as cli
from mocap_train.data import load_windows
from mocap_train.export import load_model
from mocap_train.model import LabelNet
from mocap_train.train import TrainError, evaluate, make_config, train

ROOT = Path(__file__).resolve().parents[1]
SMALL = dict(hidden=16, layers=2, fc=16, threads=1, dropout=0.2)


def quiet(_):
    pass


def test_two_epochs_lower_the_loss_and_write_the_model(tiny_windows, tmp_path):
    cfg = make_config("fast", epochs=2, batch=16, lr=1e-2, **SMALL)
    ws = load_windows(tiny_windows)
    torch.manual_seed(cfg.seed)
    untrained = LabelNet(cfg.architecture(ws.features, ws.n_classes))
    before = evaluate(untrained, ws)
    out = tmp_path / "model"
    r = train(tiny_windows, out, cfg, progress=False, log=quiet)
    assert r.finished and r.epochs_done == 2
    h = r.history
    assert h[1]["train_loss"] < h[0]["train_loss"]
    assert h[1]["val_loss"] < 0.8 * before["loss"], (before, h)
    assert h[1]["val_acc"] > 0.5 > before["acc"]

    meta = json.loads((out / "model.json").read_text())
    assert meta["format"] == "mocap-label-model/1"
    assert meta["architecture"] == {"input_size": 8, "classes": 4, "hidden": 16, "layers": 2, "fc": 16, "dropout": 0.2}
    assert meta["classes"] == ws.classes and meta["unlabelled_class"] is False
    assert meta["features"] == ws.manifest["config"] and meta["markerset"] == ws.manifest["markerset"]
    assert meta["training"]["preset"] == "fast" and meta["training"]["epochs"] == 2
    tr = meta["training"]["data"]
    assert set(tr["train"]["trials"]).isdisjoint(tr["val"]["trials"] + tr["test"]["trials"])
    sd = load_file(str(out / "model.safetensors"))
    pt = torch.load(out / "model.pt", weights_only=True)
    assert set(sd) == set(pt) == set(r.model.state_dict())
    assert sd["lstm.weight_ih_l1"].shape == (64, 16) and sd["fc2.weight"].shape == (4, 16)
    m, _ = load_model(out)
    r.model.eval()
    x, lengths = ws.x[:20], ws.lengths[:20]
    assert torch.equal(m(x, lengths), r.model(x, lengths))

    rows = list(csv.reader((out / "train-log.csv").open()))
    assert rows[0][:5] == ["epoch", "train_loss", "train_acc", "val_loss", "val_acc"]
    assert len(rows) == 3 and rows[0][-1] == f"val_acc[{ws.classes[-1]}]"
    log = json.loads((out / "train-log.json").read_text())
    assert len(log) == 2 and len(log[1]["val_per_class"]) == 4


@pytest.mark.parametrize("preset", ["fast", "thesis"])
def test_resume_equals_uninterrupted(tiny_windows, tmp_path, preset):
    extra = {"batch": 16, "lr": 1e-2} if preset == "fast" else {"batch": 10}
    cfg = make_config(preset, epochs=3, **SMALL, **extra)
    a = train(tiny_windows, tmp_path / "a", cfg, progress=False, log=quiet)
    part = train(tiny_windows, tmp_path / "b", cfg, stop_after=2, progress=False, log=quiet)
    assert not part.finished and not (tmp_path / "b" / "model.json").exists()
    b = train(tiny_windows, tmp_path / "b", cfg, resume=True, progress=False, log=quiet)
    assert b.finished and b.epochs_done == 3
    sa, sb = a.model.state_dict(), b.model.state_dict()
    for k in sa:
        assert torch.equal(sa[k], sb[k]), k
    assert [h["train_loss"] for h in a.history] == [h["train_loss"] for h in b.history]
    # an unrelated seed gives other weights (the comparison above can fail)
    c = train(tiny_windows, tmp_path / "c", make_config(preset, epochs=1, seed=1, **SMALL, **extra),
              progress=False, log=quiet)
    assert not torch.equal(c.model.state_dict()["fc2.weight"], sa["fc2.weight"])


def test_resume_refuses_other_settings(tiny_windows, tmp_path):
    cfg = make_config("fast", epochs=2, batch=16, **SMALL)
    train(tiny_windows, tmp_path / "m", cfg, stop_after=1, progress=False, log=quiet)
    with pytest.raises(TrainError, match="lr"):
        train(tiny_windows, tmp_path / "m", make_config("fast", epochs=2, batch=16, lr=0.1, **SMALL),
              resume=True, progress=False, log=quiet)
    with pytest.raises(TrainError, match="planned for 2 epochs"):
        train(tiny_windows, tmp_path / "m", make_config("fast", epochs=4, batch=16, **SMALL),
              resume=True, progress=False, log=quiet)


def test_killed_cli_run_resumes_to_the_same_result(tiny_windows, tmp_path):
    """SIGKILL a real CLI run after its first checkpoint, resume it, compare with an uninterrupted run."""
    out = tmp_path / "killed"
    args = [sys.executable, "-m", "mocap_train", "train", "--windows", str(tiny_windows), "--out", str(out),
            "--epochs", "4", "--batch", "16", "--hidden", "16", "--layers", "2", "--fc", "16",
            "--dropout", "0.2", "--threads", "1", "--no-progress"]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    p = subprocess.Popen(args, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    ckpt = out / "checkpoints" / "last.pt"
    deadline = time.time() + 60
    while not ckpt.exists() and p.poll() is None and time.time() < deadline:
        time.sleep(0.02)
    p.send_signal(signal.SIGKILL)
    p.wait()
    assert not (out / "model.json").exists(), "run finished before it could be killed"
    r = subprocess.run(args + ["--resume"], env=env, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "resuming from" in r.stderr
    cfg = make_config("fast", epochs=4, batch=16, **SMALL)
    ref = train(tiny_windows, tmp_path / "ref", cfg, progress=False, log=quiet)
    got = load_file(str(out / "model.safetensors"))
    for k, v in ref.model.state_dict().items():
        assert torch.equal(got[k], v), k


def test_cli_errors_and_tune_without_ray(tiny_windows, tmp_path, capsys):
    assert cli(["train", "--windows", str(tmp_path / "none"), "--out", str(tmp_path / "o")]) == 2
    assert "no manifest.json" in capsys.readouterr().err
    assert cli(["train", "--windows", str(tiny_windows), "--out", str(tmp_path / "o"), "--preset", "nope"]) == 1
    try:
        import ray  # noqa: F401
        pytest.skip("ray is installed")
    except ImportError:
        pass
    assert cli(["tune", "--windows", str(tiny_windows), "--out", str(tmp_path / "t")]) == 3
    assert "ray is not installed" in capsys.readouterr().err


def test_convert_pt_to_safetensors(tiny_windows, tmp_path):
    cfg = make_config("fast", epochs=1, batch=16, **SMALL)
    train(tiny_windows, tmp_path / "m", cfg, stop_after=1, progress=False, log=quiet)
    # an unfinished run: export its checkpoint, then re-create safetensors from model.pt alone
    ck = tmp_path / "m" / "checkpoints" / "last.pt"
    assert cli(["convert", str(ck), "--windows", str(tiny_windows), "--out", str(tmp_path / "x")]) == 0
    ref = load_file(str(tmp_path / "x" / "model.safetensors"))
    (tmp_path / "x" / "model.safetensors").unlink()
    assert cli(["convert", str(tmp_path / "x" / "model.pt")]) == 0
    again = load_file(str(tmp_path / "x" / "model.safetensors"))
    assert set(ref) == set(again) and all(torch.equal(ref[k], again[k]) for k in ref)


def test_tune_search_with_ray(tiny_windows, tmp_path):
    """A real (tiny) Ray Tune search when ray is installed: 2 samples x 1 epoch, best.json
    holds a configuration from the search space. Skipped without ray (CI installs only the
    pinned requirements)."""
    pytest.importorskip("ray")
    from mocap_train.tune import SPACE, tune

    best = tune(tiny_windows, tmp_path / "t", samples=2, max_epochs=1, cpus_per_trial=1)
    saved = json.loads((tmp_path / "t" / "best.json").read_text())
    assert saved == best
    cfg = best["best_config"]
    assert set(cfg) == set(SPACE)
    assert cfg["layers"] in SPACE["layers"][1] and cfg["batch"] in SPACE["batch"][1]
    assert 0.15 <= cfg["dropout"] <= 0.19 and 1e-5 <= cfg["lr"] <= 1e-2
    assert 0.0 <= best["val_acc"] <= 1.0


def test_device_auto_is_the_cpu_here_cuda_refused_without_one_and_results_match(tiny_windows, tmp_path):
    from mocap_train.train import resolve_device
    assert resolve_device("cpu").type == "cpu"
    assert resolve_device("auto").type == ("cuda" if torch.cuda.is_available() else "cpu")
    with pytest.raises(TrainError, match="unknown device"):
        resolve_device("tpu")
    if not torch.cuda.is_available():
        with pytest.raises(TrainError, match="no CUDA device"):
            resolve_device("cuda")
        assert cli(["train", "--windows", str(tiny_windows), "--out", str(tmp_path / "c"), "--device", "cuda"]) == 1
    cfg = make_config("fast", epochs=1, batch=16, lr=1e-2, **SMALL)
    a = train(tiny_windows, tmp_path / "a", cfg, progress=False, log=quiet, device="cpu")
    b = train(tiny_windows, tmp_path / "b", cfg, progress=False, log=quiet, device="auto")
    meta = json.loads((tmp_path / "b" / "model.json").read_text())
    assert meta["training"]["device"] == resolve_device("auto").type
    if resolve_device("auto").type == "cpu":
        # The same device gives the same weights.
        for k, v in a.model.state_dict().items():
            assert torch.equal(v, b.model.state_dict()[k]), k


def test_init_starts_from_a_model_and_refuses_another_network(tiny_windows, tmp_path):
    cfg = make_config("fast", epochs=2, batch=16, lr=1e-2, **SMALL)
    ws = load_windows(tiny_windows)
    train(tiny_windows, tmp_path / "first", cfg, progress=False, log=quiet)
    # One epoch at a tiny learning rate from the first model's weights keeps them (the
    # batch-norm running statistics move with any learning rate, so the weights are
    # compared); from fresh weights it does not reach them.
    tiny = make_config("fast", epochs=1, batch=16, lr=1e-7, schedule="none", **SMALL)
    train(tiny_windows, tmp_path / "tuned", tiny, progress=False, log=quiet, init=tmp_path / "first")
    train(tiny_windows, tmp_path / "fresh", tiny, progress=False, log=quiet)
    weights = {n: dict(load_model(tmp_path / n)[0].named_parameters()) for n in ("first", "tuned", "fresh")}

    def gap(a, b):
        return max(float((weights[a][k] - weights[b][k]).abs().max()) for k in weights[a])

    assert gap("first", "tuned") < 1e-4
    assert gap("first", "fresh") > 0.1
    assert evaluate(load_model(tmp_path / "tuned")[0], ws)["acc"] > 0.5
    other = make_config("fast", epochs=1, batch=16, **dict(SMALL, hidden=8, fc=8))
    with pytest.raises(TrainError, match="--init"):
        train(tiny_windows, tmp_path / "other", other, progress=False, log=quiet, init=tmp_path / "first")
    with pytest.raises(TrainError, match="--init"):
        train(tiny_windows, tmp_path / "none", tiny, progress=False, log=quiet, init=tmp_path / "missing")


def test_epoch_windows_walk_through_the_set_once_before_twice():
    from mocap_train.train import epoch_indices
    n, k = 23, 7
    seen = torch.cat([epoch_indices(n, k, 5, e) for e in range(6)])  # 42 windows: 1 pass + 19
    assert all(len(epoch_indices(n, k, 5, e)) == k for e in range(6))
    assert sorted(seen[:n].tolist()) == list(range(n))  # the first 23 are every window once
    assert len(set(seen[n:].tolist())) == 42 - n  # then the second pass, no repeats within it
    assert torch.equal(epoch_indices(n, k, 5, 4), seen[28:35])  # an epoch depends only on its number
    assert torch.equal(epoch_indices(n, 0, 5, 2), epoch_indices(n, n + 4, 5, 2))  # all windows
    assert sorted(epoch_indices(n, 0, 5, 2).tolist()) == list(range(n))


def test_epoch_windows_bound_an_epoch_and_resume(tiny_windows, tmp_path):
    ws = load_windows(tiny_windows)
    cfg = make_config("fast", epochs=3, batch=16, lr=1e-2, epoch_windows=40, **SMALL)
    a = train(tiny_windows, tmp_path / "a", cfg, progress=False, log=quiet)
    assert a.finished and len(ws) > 100
    full = train(tiny_windows, tmp_path / "f", make_config("fast", epochs=1, batch=16, lr=1e-2, **SMALL),
                 progress=False, log=quiet)
    assert [h["windows"] for h in a.history] == [40, 40, 40]
    assert full.history[0]["windows"] == len(full.split.train) > 40
    assert json.loads((tmp_path / "a" / "model.json").read_text())["training"]["config"]["epoch_windows"] == 40
    part = train(tiny_windows, tmp_path / "b", cfg, stop_after=1, progress=False, log=quiet)
    assert not part.finished
    b = train(tiny_windows, tmp_path / "b", cfg, resume=True, progress=False, log=quiet)
    for k, v in a.model.state_dict().items():
        assert torch.equal(v, b.model.state_dict()[k]), k
    assert not torch.equal(a.model.state_dict()["fc2.weight"], full.model.state_dict()["fc2.weight"])
    with pytest.raises(TrainError, match="epoch_windows"):
        make_config("fast", epoch_windows=1)

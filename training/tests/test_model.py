import pytest
import torch

from mocap_train.model import Architecture, LabelNet


def make(F=7, C=5, H=12, L=3, FC=9, p=0.2, seed=0):
    torch.manual_seed(seed)
    m = LabelNet(Architecture(input_size=F, classes=C, hidden=H, layers=L, fc=FC, dropout=p))
    # non-trivial BatchNorm statistics so eval mode is not an identity
    with torch.no_grad():
        m.bn.running_mean.uniform_(-0.5, 0.5)
        m.bn.running_var.uniform_(0.5, 2.0)
        m.bn.weight.uniform_(0.5, 1.5)
        m.bn.bias.uniform_(-0.2, 0.2)
    return m


def test_output_shape_and_state_dict_names():
    m = make(F=7, C=5, H=12, L=3, FC=9)
    x = torch.randn(4, 10, 7)
    out = m(x, torch.tensor([10, 3, 1, 7]))
    assert out.shape == (4, 5)
    sd = m.state_dict()
    for k in range(3):
        assert sd[f"lstm.weight_ih_l{k}"].shape == (48, 7 if k == 0 else 12)
        assert sd[f"lstm.weight_hh_l{k}"].shape == (48, 12)
        assert sd[f"lstm.bias_ih_l{k}"].shape == (48,)
        assert sd[f"lstm.bias_hh_l{k}"].shape == (48,)
    assert sd["fc1.weight"].shape == (9, 12)
    assert sd["bn.running_var"].shape == (9,)
    assert sd["fc2.weight"].shape == (5, 9)
    assert "lstm.weight_ih_l3" not in sd
    p = m.predict_proba(x, torch.tensor([10, 3, 1, 7]))
    assert torch.allclose(p.sum(1), torch.ones(4), atol=1e-6)
    assert m.training  # predict_proba restores the mode


def test_padding_does_not_change_outputs():
    m = make().eval()
    T, F = 10, 7
    seqs = [torch.randn(n, F) for n in (4, 10, 1, 7)]
    alone = torch.cat([m(s[None], torch.tensor([s.shape[0]])) for s in seqs])
    # padded to T with GARBAGE after each length: the garbage must not matter
    x = torch.randn(len(seqs), T, F) * 100
    for i, s in enumerate(seqs):
        x[i, : s.shape[0]] = s
    lengths = torch.tensor([s.shape[0] for s in seqs])
    padded = m(x, lengths)
    assert torch.allclose(alone, padded, atol=1e-5), (alone - padded).abs().max()
    # and the batch order does not matter (enforce_sorted=False restores it)
    perm = torch.tensor([2, 0, 3, 1])
    assert torch.allclose(m(x[perm], lengths[perm]), padded[perm], atol=1e-5)


def test_last_true_frame_equals_manual_lstm_output():
    m = make().eval()
    x = torch.randn(3, 8, 7)
    lengths = torch.tensor([8, 5, 2])
    h = m.last_hidden(x, lengths)
    out, _ = m.lstm(x)  # unpacked: step t only sees frames <= t
    manual = out[torch.arange(3), lengths - 1]
    assert torch.allclose(h, manual, atol=1e-6)


def test_full_length_fast_path_matches_packing():
    m = make().eval()
    x = torch.randn(5, 6, 7)
    full = m(x, torch.full((5,), 6))
    # force the packed path by adding one dummy shorter sequence
    x2 = torch.cat([x, torch.randn(1, 6, 7)])
    packed = m(x2, torch.tensor([6, 6, 6, 6, 6, 3]))[:5]
    assert torch.allclose(full, packed, atol=1e-6)


def test_dropout_only_between_layers_and_invalid_sizes():
    assert make(L=1, p=0.3).lstm.dropout == 0.0
    assert make(L=2, p=0.3).lstm.dropout == pytest.approx(0.3)
    with pytest.raises(ValueError):
        LabelNet(Architecture(input_size=0, classes=3))
    with pytest.raises(ValueError):
        LabelNet(Architecture(input_size=3, classes=3, dropout=1.0))
    with pytest.raises(ValueError):
        make()(torch.randn(2, 3), torch.tensor([3, 3]))

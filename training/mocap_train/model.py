"""The thesis's network (chapter 5.3.6): stacked LSTM -> fc1 -> BatchNorm1d -> ReLU -> fc2.

Tensor names are those of the model folder in docs/FORMATS.md (``lstm.*``, ``fc1.*``, ``bn.*``, ``fc2.*``).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
from torch import nn
from torch.nn.utils.rnn import pack_padded_sequence


@dataclass(frozen=True)
class Architecture:
    """Every size of the network (the ``architecture`` object of model.json)."""

    input_size: int
    classes: int
    hidden: int = 256
    layers: int = 3
    fc: int = 256
    dropout: float = 0.17

    def to_json(self) -> dict:
        return asdict(self)

    @staticmethod
    def from_json(d: dict) -> "Architecture":
        return Architecture(**{k: d[k] for k in ("input_size", "classes", "hidden", "layers", "fc", "dropout")})


class LabelNet(nn.Module):
    """LSTM (batch_first, ``layers`` x ``hidden``, dropout between layers) over a window; the
    output at each sequence's last TRUE frame goes through fc1 -> BatchNorm1d -> ReLU -> fc2
    (logits; softmax gives the label probabilities)."""

    def __init__(self, arch: Architecture):
        super().__init__()
        if min(arch.input_size, arch.classes, arch.hidden, arch.layers, arch.fc) < 1:
            raise ValueError(f"every size must be >= 1: {arch}")
        if not 0.0 <= arch.dropout < 1.0:
            raise ValueError(f"dropout must be in [0, 1): {arch.dropout}")
        self.arch = arch
        self.lstm = nn.LSTM(arch.input_size, arch.hidden, num_layers=arch.layers, batch_first=True,
                            dropout=arch.dropout if arch.layers > 1 else 0.0)
        self.fc1 = nn.Linear(arch.hidden, arch.fc)
        self.bn = nn.BatchNorm1d(arch.fc)
        self.fc2 = nn.Linear(arch.fc, arch.classes)

    def last_hidden(self, x: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        """Last-layer LSTM output at frame ``lengths[i]-1`` of each sequence: [B, hidden].

        Frames after a sequence's length never influence its result (pack_padded_sequence).
        When every sequence fills ``x`` (all lengths == x.shape[1]) packing is skipped, which is
        the same computation, only faster.
        """
        if x.dim() != 3 or lengths.dim() != 1 or lengths.shape[0] != x.shape[0]:
            raise ValueError(f"x must be [B,T,F] and lengths [B]; got {list(x.shape)}, {list(lengths.shape)}")
        T = x.shape[1]
        lengths = lengths.to("cpu", torch.int64)
        if bool((lengths == T).all()):
            out, _ = self.lstm(x)
            return out[:, -1]
        packed = pack_padded_sequence(x, lengths, batch_first=True, enforce_sorted=False)
        _, (h, _) = self.lstm(packed)  # h: [layers, B, H] in the original batch order
        return h[-1]

    def forward(self, x: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        """Logits [B, classes] for zero-padded windows ``x`` [B, T, F] with true ``lengths`` [B]."""
        h = self.last_hidden(x, lengths)
        return self.fc2(torch.relu(self.bn(self.fc1(h))))

    @torch.inference_mode()
    def predict_proba(self, x: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        """Softmax probabilities in eval mode (restores the previous mode)."""
        was = self.training
        self.eval()
        try:
            return torch.softmax(self.forward(x, lengths), dim=-1)
        finally:
            self.train(was)

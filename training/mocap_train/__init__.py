"""mocap_train: trains the mocap-label LSTM marker labeller on exported windows.

Modules: ``data`` (windows export, split by trial, collate), ``model`` (the network),
``train`` (presets, checkpoints, resume, logs), ``export`` (model folder), ``tune`` (Ray Tune).
"""

from .data import DataError, WindowSet, collate, load_windows, split_by_trial, write_windows
from .model import Architecture, LabelNet
from .train import PRESETS, TrainConfig, TrainError, make_config, train

__version__ = "0.1.0"
__all__ = [
    "Architecture", "DataError", "LabelNet", "PRESETS", "TrainConfig", "TrainError", "WindowSet",
    "collate", "load_windows", "make_config", "split_by_trial", "train", "write_windows",
]

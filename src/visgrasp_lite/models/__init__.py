"""Neural network models, written in plain torch (torchvision does not install beside torch here)."""

from .cnn import GripCNN, StochasticPool2d, parse_code

__all__ = ["GripCNN", "StochasticPool2d", "parse_code"]

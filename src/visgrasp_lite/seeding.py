"""One function that seeds every random number generator the project uses."""

from __future__ import annotations

import os
import random

import numpy as np


def seed_everything(seed: int) -> np.random.Generator:
    """Seed Python's ``random``, NumPy's global state and torch; return a fresh NumPy Generator.

    Every experiment calls this first, so that the same profile and seed give the same numbers.
    New code should draw from the returned Generator rather than from global state.
    """
    seed = int(seed)
    random.seed(seed)
    np.random.seed(seed % (2**32))
    os.environ["PYTHONHASHSEED"] = str(seed)
    try:
        import torch
    except ImportError:  # torch is a dependency, but keep data-only use light
        pass
    else:
        torch.manual_seed(seed)
    return np.random.default_rng(seed)

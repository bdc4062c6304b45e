"""One training loop for the classifiers: mini-batch SGD with momentum and L2 weight decay
(the thesis's Tikhonov term, 3.4.3), deterministic given the seed, with a progress bar."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import torch
from torch import nn
from tqdm.auto import tqdm


@dataclass(frozen=True)
class TrainSettings:
    """Optimiser settings; build them from a profile's ``CNNConfig`` with :meth:`from_config`."""

    epochs: int
    batch_size: int = 64
    lr: float = 0.05
    momentum: float = 0.9
    weight_decay: float = 5e-4

    @classmethod
    def from_config(cls, cnn) -> "TrainSettings":
        return cls(cnn.epochs, cnn.batch_size, cnn.lr, cnn.momentum, cnn.weight_decay)


def fit(model: nn.Module, X: np.ndarray, y: np.ndarray, settings: TrainSettings, seed: int = 0,
        progress: bool = False, desc: str = "training", class_weights: bool = False,
        transform: Callable[[np.ndarray], torch.Tensor] | None = None) -> dict:
    """Train ``model`` in place on ``X`` (N, C, H, W) float32 and integer labels ``y``.

    ``transform`` turns a batch of raw inputs (say uint8 images) into the network's tensor, so
    large image sets need not be converted up front.  ``class_weights`` weights the loss by
    inverse class frequency.  Returns the per-epoch mean training loss."""
    if len(X) != len(y):
        raise ValueError(f"{len(X)} inputs for {len(y)} labels")
    g = torch.Generator().manual_seed(int(seed))
    to_tensor = transform or (lambda b: torch.as_tensor(b, dtype=torch.float32))
    Xt = X if transform is not None else torch.as_tensor(X, dtype=torch.float32)
    model.to(memory_format=torch.channels_last)  # about 30 % faster for these convnets on CPU
    yt = torch.as_tensor(y, dtype=torch.long)
    weight = None
    if class_weights:
        counts = torch.bincount(yt, minlength=model.n_classes).float().clamp(min=1)
        weight = counts.sum() / (len(counts) * counts)
    loss_fn = nn.CrossEntropyLoss(weight=weight)
    opt = torch.optim.SGD(model.parameters(), lr=settings.lr, momentum=settings.momentum,
                          weight_decay=settings.weight_decay)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=max(1, settings.epochs))
    history = []
    model.train()
    for _ in tqdm(range(settings.epochs), desc=desc, disable=not progress, leave=False):
        order = torch.randperm(len(Xt), generator=g)
        total, n = 0.0, 0
        for start in range(0, len(order), settings.batch_size):
            idx = order[start:start + settings.batch_size]
            opt.zero_grad()
            batch = to_tensor(Xt[idx.numpy()] if transform is not None else Xt[idx])
            loss = loss_fn(model(batch.contiguous(memory_format=torch.channels_last)), yt[idx])
            loss.backward()
            opt.step()
            total += loss.item() * len(idx)
            n += len(idx)
        sched.step()
        history.append(total / max(1, n))
    model.eval()
    return {"loss": history}


@torch.no_grad()
def predict_proba(model: nn.Module, X: np.ndarray, batch_size: int = 512,
                  transform: Callable[[np.ndarray], torch.Tensor] | None = None) -> np.ndarray:
    """Softmax probabilities (N, classes) in evaluation mode."""
    model.eval()
    to_tensor = transform or (lambda b: torch.as_tensor(b, dtype=torch.float32))
    out = [torch.softmax(model(to_tensor(X[i:i + batch_size]).contiguous(memory_format=torch.channels_last)), 1)
           for i in range(0, len(X), batch_size)]
    return torch.cat(out).numpy() if out else np.zeros((0, getattr(model, "n_classes", 0)))


def init_seed(base: int, fold: int, init: int) -> int:
    """The seed of weight initialisation ``init`` in fold ``fold``: distinct and reproducible."""
    return int(np.random.SeedSequence([base, fold, init]).generate_state(1)[0])

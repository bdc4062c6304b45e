"""The one training loop of the package, its optimisers and the one probability helper.

:func:`fit` runs epochs over batches that the caller builds (so a grip classifier's images and
labels, and a grasp network's augmented crops and belief maps, go through the same loop) and
minimises the caller's loss.  :func:`fit_classifier` is that loop with cross-entropy on arrays
of images and labels: mini-batch SGD with momentum and L2 weight decay (the thesis's Tikhonov
term, 3.4.3), deterministic given the seed, with a progress bar.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Iterable

import numpy as np
import torch
from torch import nn
from tqdm.auto import tqdm

from .devices import to_device

Batch = tuple[torch.Tensor, torch.Tensor]


@dataclass(frozen=True)
class TrainSettings:
    """Optimiser settings.  ``optimizer`` is ``sgd`` (with ``momentum``) or ``adam``;
    ``schedule`` is ``cosine`` (annealed to zero over the epochs, stepped per epoch),
    ``constant``, or ``onecycle`` (warm up to ``lr`` over the first 30 % of the steps, then
    anneal; stepped per batch, so it needs ``steps_per_epoch``)."""

    epochs: int
    batch_size: int = 64
    lr: float = 0.05
    momentum: float = 0.9
    weight_decay: float = 5e-4
    optimizer: str = "sgd"
    schedule: str = "cosine"
    steps_per_epoch: int = 0  # batches per epoch, for the one-cycle schedule

    @classmethod
    def from_config(cls, cnn) -> "TrainSettings":
        """The grip CNN's settings from a profile's ``CNNConfig``."""
        return cls(cnn.epochs, cnn.batch_size, cnn.lr, cnn.momentum, cnn.weight_decay, "sgd", cnn.schedule)


def make_optimizer(params: Iterable[nn.Parameter], s: TrainSettings) -> torch.optim.Optimizer:
    """The optimiser ``s`` names, over ``params``."""
    params = [p for p in params if p.requires_grad]
    if s.optimizer == "sgd":
        return torch.optim.SGD(params, lr=s.lr, momentum=s.momentum, weight_decay=s.weight_decay)
    if s.optimizer == "adam":
        return torch.optim.Adam(params, lr=s.lr, weight_decay=s.weight_decay, foreach=True)  # foreach: 4x faster on CPU
    raise ValueError(f"unknown optimizer {s.optimizer!r}; choose sgd or adam")


def make_schedule(opt: torch.optim.Optimizer, s: TrainSettings):
    """The learning-rate schedule ``s`` names, or None.  ``cosine`` is stepped once per epoch,
    ``onecycle`` once per batch (see :func:`fit`)."""
    if s.schedule == "cosine":
        return torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=max(1, s.epochs))
    if s.schedule == "onecycle":
        if s.steps_per_epoch < 1:
            raise ValueError("the onecycle schedule needs steps_per_epoch >= 1")
        return torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=s.lr, epochs=max(1, s.epochs),
                                                   steps_per_epoch=s.steps_per_epoch)
    if s.schedule == "constant":
        return None
    raise ValueError(f"unknown schedule {s.schedule!r}; choose cosine, onecycle or constant")


def step(model: nn.Module, opt: torch.optim.Optimizer, loss_fn: Callable[[torch.Tensor, torch.Tensor], torch.Tensor],
         inputs: torch.Tensor, targets: torch.Tensor) -> float:
    """One optimiser step on one batch; returns the batch's loss."""
    opt.zero_grad()
    inputs, targets = to_device(inputs), to_device(targets)
    loss = loss_fn(model(inputs), targets)
    loss.backward()
    opt.step()
    return loss.item()


def fit(model: nn.Module, batches: Callable[[int], Iterable[Batch]],
        loss_fn: Callable[[torch.Tensor, torch.Tensor], torch.Tensor], settings: TrainSettings,
        progress: bool = False, desc: str = "training",
        after_epoch: Callable[[int, nn.Module], None] | None = None) -> dict[str, list[float]]:
    """Train ``model`` in place: for each epoch, every ``(inputs, targets)`` of ``batches(epoch)``
    takes one optimiser step on ``loss_fn(model(inputs), targets)``.  The model is in training
    mode during the epochs (a module may keep parts frozen in its own ``train``) and in
    evaluation mode afterwards.  ``after_epoch(epoch, model)`` is called after each epoch (to
    look at the model on the way).  The model, each batch and the loss go to the run's device
    (:func:`~visgrasp_lite.devices.to_device`).  Returns the mean loss of each epoch (weighted by batch size,
    counted from the targets: inputs may be a tuple of feature maps)."""
    to_device(model)
    if isinstance(loss_fn, nn.Module):
        to_device(loss_fn)
    opt = make_optimizer(model.parameters(), settings)
    sched = make_schedule(opt, settings)
    per_batch = settings.schedule == "onecycle"
    history: list[float] = []
    bar = tqdm(range(settings.epochs), desc=desc, disable=not progress, leave=False)
    for epoch in bar:
        model.train()
        total, n = 0.0, 0
        for b, (inputs, targets) in enumerate(batches(epoch)):
            total += step(model, opt, loss_fn, inputs, targets) * len(targets)
            n += len(targets)
            if per_batch and epoch * settings.steps_per_epoch + b + 1 < sched.total_steps:
                sched.step()
        if sched is not None and not per_batch:
            sched.step()
        history.append(total / max(1, n))
        bar.set_postfix(loss=f"{history[-1]:.3g}")
        if after_epoch is not None:
            after_epoch(epoch, model)
            model.train()
    model.eval()
    return {"loss": history}


def _float_tensor(batch: np.ndarray) -> torch.Tensor:
    return torch.as_tensor(batch, dtype=torch.float32)


def fit_classifier(model: nn.Module, X: np.ndarray, y: np.ndarray, settings: TrainSettings, seed: int = 0,
                   progress: bool = False, desc: str = "training", class_weights: bool = False,
                   transform: Callable[[np.ndarray], torch.Tensor] | None = None) -> dict[str, list[float]]:
    """Train a classifier in place on ``X`` (N, C, H, W) float32 and integer labels ``y`` with
    cross-entropy, shuffling with a generator seeded by ``seed``.

    ``transform`` turns a batch of raw inputs (say uint8 images) into the network's tensor, so
    large image sets need not be converted up front.  ``class_weights`` weights the loss by
    inverse class frequency."""
    if len(X) != len(y):
        raise ValueError(f"{len(X)} inputs for {len(y)} labels")
    g = torch.Generator().manual_seed(int(seed))
    to_tensor = transform or _float_tensor
    Xt = X if transform is not None else _float_tensor(X)
    model.to(memory_format=torch.channels_last)  # about 30 % faster for these convnets on CPU
    yt = torch.as_tensor(y, dtype=torch.long)
    weight = None
    if class_weights:
        counts = torch.bincount(yt, minlength=model.n_classes).float().clamp(min=1)
        weight = counts.sum() / (len(counts) * counts)

    def batches(_epoch: int) -> Iterable[Batch]:
        order = torch.randperm(len(Xt), generator=g)
        for start in range(0, len(order), settings.batch_size):
            idx = order[start:start + settings.batch_size]
            batch = to_tensor(Xt[idx.numpy()] if transform is not None else Xt[idx])
            yield batch.contiguous(memory_format=torch.channels_last), yt[idx]

    return fit(model, batches, nn.CrossEntropyLoss(weight=weight), settings, progress, desc)


def probabilities(logits: torch.Tensor) -> torch.Tensor:
    """Class probabilities from logits (softmax over the last dimension): the one place the
    package turns network outputs into probabilities."""
    return torch.softmax(logits, dim=-1)


@torch.no_grad()
def predict(model: nn.Module, X: np.ndarray, batch_size: int = 512,
            transform: Callable[[np.ndarray], torch.Tensor] | None = None,
            channels_last: bool = True) -> torch.Tensor:
    """Raw outputs of ``model`` on ``X`` in evaluation mode, batched (an empty tensor for no
    input), computed on the run's device and returned on the CPU."""
    to_device(model).eval()
    to_tensor = transform or _float_tensor
    fmt = torch.channels_last if channels_last else torch.contiguous_format
    out = [model(to_device(to_tensor(X[i:i + batch_size]).contiguous(memory_format=fmt))).cpu()
           for i in range(0, len(X), batch_size)]
    return torch.cat(out) if out else torch.zeros(0)


def predict_proba(model: nn.Module, X: np.ndarray, batch_size: int = 512,
                  transform: Callable[[np.ndarray], torch.Tensor] | None = None) -> np.ndarray:
    """Class probabilities (N, classes) of a classifier on ``X``."""
    if len(X) == 0:
        return np.zeros((0, getattr(model, "n_classes", 0)), np.float32)
    return probabilities(predict(model, X, batch_size, transform)).numpy()


def init_seed(base: int, *coords: int) -> int:
    """The seed of one cell of a grid (say fold ``f``, initialisation ``r``): distinct and
    reproducible for every coordinate tuple."""
    return int(np.random.SeedSequence([base, *coords]).generate_state(1)[0])

"""The grasp networks' losses: the L2 distance of each predicted belief map to the target
(Eq 4.2) and the soft hindsight meta-loss over M hypotheses (Eq 4.4)."""

from __future__ import annotations

import torch


def map_loss(pred: torch.Tensor, target: torch.Tensor, fg_weight: float = 0.0) -> torch.Tensor:
    """Eq 4.2: squared L2 distance of each hypothesis map to the target, per sample: (N, M).

    ``fg_weight > 0`` weights each pixel by ``1 + fg_weight * target``, so that the few pixels
    of the plates are not outvoted by the empty background (the CPU profiles' recipe)."""
    sq = (pred - target[:, None]) ** 2
    if fg_weight:
        sq = sq * (1.0 + fg_weight * target[:, None])
    return sq.flatten(2).sum(-1)


def meta_loss(pred: torch.Tensor, target: torch.Tensor, eps: float = 0.05, fg_weight: float = 0.0) -> torch.Tensor:
    """Eq 4.4, the soft hindsight loss: (1 - eps) times the best hypothesis's loss plus
    eps / (M - 1) times each other's, averaged over the batch; the plain L2 loss for M = 1."""
    losses = map_loss(pred, target, fg_weight)
    m = losses.shape[1]
    if m == 1:
        return losses[:, 0].mean()
    best = losses.argmin(dim=1, keepdim=True)
    w = torch.full_like(losses, eps / (m - 1))
    w.scatter_(1, best, 1.0 - eps)
    return (w * losses).sum(1).mean()

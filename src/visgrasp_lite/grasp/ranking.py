"""Ranking grasp hypotheses (thesis 4.3.4): fit a two-component Gaussian mixture to each
predicted map, treating the map as a density over pixel positions, and rank the maps by the
fit's likelihood.  The EM is written out (weighted points, which scikit-learn's
GaussianMixture does not take); a test checks it against scikit-learn on points sampled from
the map."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Sequence

import numpy as np

if TYPE_CHECKING:
    from .beliefmap import BeliefMapCodec
    from .geometry import GraspRectangle


@dataclass
class GMMFit:
    weights: np.ndarray  # (K,)
    means: np.ndarray  # (K, 2) as (x, y)
    covs: np.ndarray  # (K, 2, 2)
    log_likelihood: float  # map-weighted mean log-likelihood per unit of mass


_LOG_2PI_2 = 2 * np.log(2 * np.pi)


def _log_joint(xs: np.ndarray, ys: np.ndarray, pis: np.ndarray, means: np.ndarray, covs: np.ndarray) -> np.ndarray:
    """(K, n): log pi_j + the log-density of 2-D Gaussian j (its 2 x 2 inverse written out)
    at the points (``xs``, ``ys``), all components at once.  Laid out component by row, so
    that reducing over the components is a sum of rows: the same arithmetic as one column
    per component (for fewer than 8 components, which numpy's sum along a row adds one by
    one), without numpy's slow reductions along a short last axis."""
    a, b, c = covs[:, 0, 0, None], covs[:, 0, 1, None], covs[:, 1, 1, None]
    det = a * c - b * b
    dx, dy = xs - means[:, 0, None], ys - means[:, 1, None]
    quad = (c * dx * dx - 2 * b * dx * dy + a * dy * dy) / det
    return np.log(pis + 1e-300)[:, None] + -0.5 * (quad + np.log(det) + _LOG_2PI_2)


def fit_gmm(m: np.ndarray, k: int = 2, iters: int = 30, reg: float = 0.25, floor: float = 0.0) -> GMMFit:
    """Weighted EM on pixel coordinates with weights ``max(map - floor, 0)``."""
    m = np.asarray(m, np.float64)
    ys, xs = np.nonzero(m > floor)
    w = m[ys, xs] - floor
    if w.sum() <= 0 or len(w) < k:
        return GMMFit(np.full(k, 1 / k), np.zeros((k, 2)), np.tile(np.eye(2), (k, 1, 1)), -np.inf)
    x = np.stack([xs, ys], 1).astype(np.float64)
    px, py = x[:, 0].copy(), x[:, 1].copy()
    w = w / w.sum()
    # initialise at the strongest pixel and the weighted point farthest from it
    first = x[np.argmax(w)]
    second = x[np.argmax(w * ((x - first) ** 2).sum(1))]
    means = np.stack([first, second])[:k] if k == 2 else x[np.random.default_rng(0).choice(len(x), k, p=w)]
    covs = np.tile(np.eye(2) * 4.0, (k, 1, 1))
    pis = np.full(k, 1 / k)
    ridge = reg * np.eye(2)
    for _ in range(iters):
        logp = _log_joint(px, py, pis, means, covs)  # E step: responsibilities, (K, n)
        resp = np.exp(logp - logp.max(0))
        resp /= resp.sum(0)
        r = np.ascontiguousarray((resp * w).T)  # M step, on (n, K)
        nk = r.sum(0) + 1e-12
        pis = nk / nk.sum()
        means = (r.T @ x) / nk[:, None]
        for j in range(k):
            d = x - means[j]
            covs[j] = (r[:, j, None] * d).T @ d / nk[j] + ridge
    logp = _log_joint(px, py, pis, means, covs)
    mx = logp.max(0)
    ll = float((w * (mx + np.log(np.exp(logp - mx).sum(0)))).sum())
    return GMMFit(pis, means, covs, ll)


def rank_hypotheses(maps: np.ndarray, decodable: Sequence[bool] | None = None,
                    clear: Sequence[bool] | None = None) -> tuple[np.ndarray, list[GMMFit]]:
    """Order (best first) of M maps (M, H, W) by their two-component fit's likelihood, and the fits.

    Each map is first clipped to its values above 10 % of its own peak, so that the fit sees
    the shape of the map, not its floor.  With ``decodable`` (one flag per map: does it decode
    to a rectangle?), maps that do not decode are ranked after those that do, since a deformed
    map cannot be the prediction; with ``clear`` too (:meth:`BeliefMapCodec.read`), the clear
    maps that decode come first: the likelihood orders the maps within each of the three groups."""
    fits = []
    for m in maps:
        peak = float(np.max(m))
        fits.append(fit_gmm(m, floor=0.1 * peak) if peak > 0 else fit_gmm(np.zeros_like(m)))
    scores = np.array([f.log_likelihood for f in fits])
    order = np.argsort(-scores, kind="stable")
    if decodable is not None or clear is not None:
        decodable = [True] * len(order) if decodable is None else decodable
        clear = [True] * len(order) if clear is None else clear
        group = [0 if decodable[h] and clear[h] else 1 if decodable[h] else 2 for h in range(len(order))]
        order = np.array(sorted(order, key=lambda h: group[h]), dtype=int)  # (a stable sort)
    return order, fits


def rank_by_consistency(maps: np.ndarray, codec: BeliefMapCodec,
                        decoded: Sequence[GraspRectangle | None] | None = None) -> np.ndarray:
    """This book's alternative to the thesis's ranking: order maps by how close each is to the
    belief map of the rectangle it decodes to (squared distance; deformed maps last).
    ``decoded`` passes rectangles already decoded from ``maps``."""
    rects = decoded if decoded is not None else [codec.decode(m) for m in maps]
    scores = [-np.inf if r is None else -float(((m - codec.encode(r)) ** 2).sum()) for m, r in zip(maps, rects)]
    return np.argsort(-np.array(scores), kind="stable")

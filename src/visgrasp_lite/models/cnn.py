"""The thesis's small grip-classification CNNs (3.3.1, 3.4.1) and the Table 3.3 variants.

A variant is named by its XYZWH code: X convolution layers, Y pooling layers, activation Z
(T tanh, S sigmoid, R ReLU), pooling W (M max, A average, S stochastic) and H local response
normalisation (L) or not (N).  ``11RMN`` is the one-layer CNN, ``21RMN`` the two-layer CNN of
3.4.1 (two convolutions, one pooling at the end), ``22RMN`` pools after both convolutions.
Convolutions are 'valid' 5x5 with 5 filters; the second convolution gives each of the first
layer's 5 maps its own 5 filters, hence the 25 maps of Fig 3.17.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import nn

ACTIVATIONS = {"T": nn.Tanh, "S": nn.Sigmoid, "R": nn.ReLU}
TABLE33_CODES = ("11TAN", "11RMN", "22TAN", "22RMN", "21RMN", "22RML")


@dataclass(frozen=True)
class ArchCode:
    convs: int
    pools: int
    activation: str
    pooling: str
    lrn: bool

    def __str__(self) -> str:
        return f"{self.convs}{self.pools}{self.activation}{self.pooling}{'L' if self.lrn else 'N'}"


def parse_code(code: str) -> ArchCode:
    """Parse an XYZWH code such as ``21RMN``; ``ValueError`` says what is wrong."""
    c = code.strip().upper()
    if len(c) != 5:
        raise ValueError(f"architecture code {code!r} must have 5 characters XYZWH, e.g. 21RMN")
    if c[0] not in "12" or c[1] not in "12" or int(c[1]) > int(c[0]):
        raise ValueError(f"{code!r}: 1 or 2 convolution layers, and no more pooling layers than convolutions")
    if c[2] not in ACTIVATIONS:
        raise ValueError(f"{code!r}: activation must be T (tanh), S (sigmoid) or R (ReLU)")
    if c[3] not in "MAS":
        raise ValueError(f"{code!r}: pooling must be M (max), A (average) or S (stochastic)")
    if c[4] not in "LN":
        raise ValueError(f"{code!r}: last letter L (local response normalisation) or N (none)")
    return ArchCode(int(c[0]), int(c[1]), c[2], c[3], c[4] == "L")


class StochasticPool2d(nn.Module):
    """Stochastic pooling (Zeiler and Fergus 2013) over non-overlapping ``k x k`` windows.

    Training: in each window one activation is drawn with probability proportional to its
    (non-negative part of the) value.  Evaluation: the probability-weighted average of the
    window.  A window of zeros gives zero.
    """

    def __init__(self, kernel_size: int = 2):
        super().__init__()
        self.k = kernel_size

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        n, c, h, w = x.shape
        k = self.k
        h2, w2 = h // k, w // k
        x = x[:, :, : h2 * k, : w2 * k]
        win = x.reshape(n, c, h2, k, w2, k).permute(0, 1, 2, 4, 3, 5).reshape(n, c, h2, w2, k * k)
        pos = win.clamp(min=0)
        total = pos.sum(-1, keepdim=True)
        probs = torch.where(total > 0, pos / total.clamp(min=1e-12), torch.full_like(pos, 1.0 / (k * k)))
        if self.training:
            flat = probs.reshape(-1, k * k)
            idx = torch.multinomial(flat, 1).reshape(n, c, h2, w2, 1)
            out = torch.gather(win, -1, idx).squeeze(-1)
            return torch.where(total.squeeze(-1) > 0, out, torch.zeros_like(out))
        return (probs * pos).sum(-1)

    def extra_repr(self) -> str:
        return f"kernel_size={self.k}"


class _GroupedConvFunction(torch.autograd.Function):
    """A 'valid', stride-1 grouped convolution with one input channel per group, whose input
    gradient is one dense convolution of the output gradient with the groups' flipped filters
    laid out block-diagonally.  On this CPU oneDNN's grouped input gradient takes about twice as
    long for the two-layer CNN's second layer (its whole backward about 1.5 times); the sums are
    the same (the zeros of the block diagonal add nothing), and the weight and bias gradients
    are oneDNN's own."""

    @staticmethod
    def forward(ctx, x: torch.Tensor, weight: torch.Tensor, bias: torch.Tensor | None,
                groups: int) -> torch.Tensor:
        ctx.save_for_backward(x, weight)
        ctx.groups, ctx.has_bias = groups, bias is not None
        return F.conv2d(x, weight, bias, groups=groups)

    @staticmethod
    def backward(ctx, grad: torch.Tensor):
        x, weight = ctx.saved_tensors
        g = ctx.groups
        cout, _, kh, kw = weight.shape
        grad_x = None
        if ctx.needs_input_grad[0]:
            blocks = weight.new_zeros(g, g, cout // g, kh, kw)
            idx = torch.arange(g)
            blocks[idx, idx] = weight.reshape(g, cout // g, kh, kw).flip(-1, -2)
            grad_x = F.conv2d(grad, blocks.reshape(g, cout, kh, kw), padding=(kh - 1, kw - 1))
        mask = [False, bool(ctx.needs_input_grad[1]), bool(ctx.needs_input_grad[2]) and ctx.has_bias]
        _, grad_w, grad_b = torch.ops.aten.convolution_backward(
            grad, x, weight, [cout] if ctx.has_bias else None, [1, 1], [0, 0], [1, 1], False, [0, 0], g, mask)
        return grad_x, grad_w, grad_b, None


class GroupedConv2d(nn.Conv2d):
    """``nn.Conv2d`` with one input channel per group (the two-layer CNN's second layer: each of
    the first layer's maps its own filters), 'valid' and stride 1.  The same outputs as
    ``nn.Conv2d``, its gradients to float rounding (the same products, summed in another order
    on some CPUs: checked by a test), and the same parameters (a saved network loads either
    way); on the CPU its training step is faster (:class:`_GroupedConvFunction`)."""

    def __init__(self, in_channels: int, out_channels: int, kernel_size: int, groups: int):
        super().__init__(in_channels, out_channels, kernel_size, groups=groups)
        if in_channels != groups:
            raise ValueError(f"GroupedConv2d needs one input channel per group, not {in_channels} for {groups} groups")

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if x.device.type == "cpu" and torch.is_grad_enabled() and (x.requires_grad or self.weight.requires_grad):
            return _GroupedConvFunction.apply(x, self.weight, self.bias, self.groups)
        return super().forward(x)


def _pool(kind: str) -> nn.Module:
    return {"M": nn.MaxPool2d(2), "A": nn.AvgPool2d(2), "S": StochasticPool2d(2)}[kind]


def _activate_and_pool(code: ArchCode, pool: bool) -> list[nn.Module]:
    """The activation after a convolution, then its pooling when ``pool``.  Max pooling commutes
    with every activation here (all are non-decreasing), so it goes first where it is max: the
    same outputs and the same gradients, bit for bit (checked by a test), with the activation on
    a quarter of the values (a sixth less training time for the two-layer CNN on this CPU)."""
    act = ACTIVATIONS[code.activation]()
    if not pool:
        return [act]
    return [_pool(code.pooling), act] if code.pooling == "M" else [act, _pool(code.pooling)]


class GripCNN(nn.Module):
    """A small CNN built from an XYZWH code, ending in a linear layer and softmax.

    ``forward`` returns logits; ``features`` the maps before the classifier (Fig 3.17).
    """

    def __init__(self, code: str = "21RMN", in_shape: tuple[int, int] = (36, 48), n_classes: int = 4,
                 filters: int = 5, kernel_size: int = 5):
        super().__init__()
        self.code = parse_code(code)
        self.in_shape = tuple(in_shape)
        self.n_classes = n_classes
        a = self.code
        layers: list[nn.Module] = [nn.Conv2d(1, filters, kernel_size)]
        layers += _activate_and_pool(a, pool=a.convs == 1 or a.pools == 2)
        if a.lrn:
            layers.append(nn.LocalResponseNorm(size=min(5, filters)))
        channels = filters
        if a.convs == 2:
            layers.append(GroupedConv2d(filters, filters * filters, kernel_size, groups=filters))
            layers += _activate_and_pool(a, pool=True)
            if a.lrn:
                layers.append(nn.LocalResponseNorm(size=5))
            channels = filters * filters
        self.features = nn.Sequential(*layers)
        with torch.no_grad():
            n_feat = self.features(torch.zeros(1, 1, *self.in_shape)).numel()
        self.channels = channels
        self.classifier = nn.Linear(n_feat, n_classes)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.classifier(self.features(x).flatten(1))

    def feature_maps(self, x: torch.Tensor, after: str = "conv2") -> torch.Tensor:
        """Activations after the last convolution (before its pooling), for pictures like Fig 3.17."""
        convs = [i for i, m in enumerate(self.features) if isinstance(m, nn.Conv2d)]
        stop = convs[-1] if after == "conv2" else convs[0]
        act = next(m for m in self.features[stop:] if isinstance(m, tuple(ACTIVATIONS.values())))
        return act(self.features[:stop + 1](x))

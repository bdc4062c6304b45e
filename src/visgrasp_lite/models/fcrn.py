"""The fully convolutional residual network of Laina et al. (2016) for grasp belief maps
(thesis 4.3.2, Fig 4.4): an encoder, then up-projection residual blocks back to half the input
resolution, and M output maps (the last layer replicated M times, 4.3.3).

Encoders: EfficientNet-Lite0 with ImageNet weights (the default; the thesis used ResNet-50,
see :mod:`visgrasp_lite.models.pretrained`), or ResNet-18 / ResNet-50 written here, from
random weights.  ``skips=True`` adds long skip connections from the encoder (the thesis's
ablation, 4.5.4)."""

from __future__ import annotations

import torch
from torch import nn

from .resnet import resnet


class UpProjection(nn.Module):
    """Laina's up-projection: unpool x2 (zeros between values), then a residual pair of
    branches (5x5 conv, ReLU, 3x3 conv) + (5x5 conv), summed and ReLU'd.

    A 5x5 convolution of the zero-interleaved map is exactly a transposed convolution of stride
    2 on the map itself (with the kernel flipped), which skips the three quarters of the
    products that multiply an inserted zero: about 3.5 times faster on a CPU.  :meth:`unpool`
    keeps the literal first step for the test that checks the two agree."""

    def __init__(self, cin: int, cout: int):
        super().__init__()
        self.a1 = nn.ConvTranspose2d(cin, cout, 5, stride=2, padding=2, output_padding=1, bias=False)
        self.bn_a1 = nn.BatchNorm2d(cout)
        self.a2 = nn.Conv2d(cout, cout, 3, padding=1, bias=False)
        self.bn_a2 = nn.BatchNorm2d(cout)
        self.b = nn.ConvTranspose2d(cin, cout, 5, stride=2, padding=2, output_padding=1, bias=False)
        self.bn_b = nn.BatchNorm2d(cout)

    @staticmethod
    def unpool(x: torch.Tensor) -> torch.Tensor:
        """Laina's unpooling: each value at the top-left of a 2 x 2 block of zeros."""
        n, c, h, w = x.shape
        out = x.new_zeros(n, c, 2 * h, 2 * w)
        out[:, :, ::2, ::2] = x
        return out

    @staticmethod
    def as_convolution(tconv: nn.ConvTranspose2d) -> nn.Conv2d:
        """The 5x5 convolution that, applied to :meth:`unpool`'s output, equals ``tconv``."""
        conv = nn.Conv2d(tconv.in_channels, tconv.out_channels, 5, padding=2, bias=False)
        with torch.no_grad():
            conv.weight.copy_(tconv.weight.flip(-1, -2).transpose(0, 1))
        return conv

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        a = self.bn_a2(self.a2(torch.relu(self.bn_a1(self.a1(x)))))
        return torch.relu(a + self.bn_b(self.b(x)))


class LiteEncoderFeatures(nn.Module):
    """EfficientNet-Lite0 trunk; returns the last feature of each resolution (strides 4, 8, 16, 32)."""

    def __init__(self, pretrained: bool = True):
        super().__init__()
        from .pretrained import efficientnet_lite0

        self.net = efficientnet_lite0(pretrained)

    def forward(self, x: torch.Tensor) -> list[torch.Tensor]:
        n = self.net
        h_in = x.shape[-1]
        x = n._swish(n._bn0(n._conv_stem(x)))
        by_stride: dict[int, torch.Tensor] = {}
        for block in n._blocks:
            x = block(x)
            by_stride[h_in // x.shape[-1]] = x
        x = n._swish(n._bn1(n._conv_head(x)))
        by_stride[h_in // x.shape[-1]] = x
        return [by_stride[s] for s in (4, 8, 16, 32)]


LITE_CHANNELS = [24, 40, 112, 1280]


class ResNetEncoder(nn.Module):
    """A hand-written ResNet returning its four stages (strides 4, 8, 16, 32)."""

    def __init__(self, depth: int = 18):
        super().__init__()
        self.net = resnet(depth, n_classes=1)
        self.channels = self.net.stage_channels

    def forward(self, x: torch.Tensor) -> list[torch.Tensor]:
        return self.net.stage_features(x)


class FCRN(nn.Module):
    """Encoder, a 1x1 bottleneck, four up-projections to half the input resolution, M maps.

    Thesis chapter 5's heads are optional: ``depth`` adds a one-channel depth map beside the M
    grasp maps (the multi-task FCRN, Fig 5.1); ``classes > 0`` adds a grip classifier on pooled
    features (design A2): of the encoder's last map (``class_from="encoder"``, the thesis) or of
    the first up-projection (``"decoder"``, a shared layer that trains when the encoder is frozen).
    :meth:`forward` returns the grasp maps only; :meth:`forward_tasks` every head's output."""

    def __init__(self, hypotheses: int = 1, encoder: str = "lite0", pretrained: bool = True, skips: bool = False,
                 width: int = 256, dropout: float = 0.0, depth: bool = False, classes: int = 0,
                 class_from: str = "encoder", class_dropout: float = 0.5):
        super().__init__()
        if class_from not in ("encoder", "decoder"):
            raise ValueError(f"class_from must be 'encoder' or 'decoder', got {class_from!r}")
        self.hypotheses, self.encoder_name, self.skips, self.width = hypotheses, encoder, skips, width
        self.has_depth, self.classes, self.class_from = bool(depth), int(classes), class_from
        self.encoder_frozen = False
        if encoder == "lite0":
            self.encoder, chans = LiteEncoderFeatures(pretrained), LITE_CHANNELS
        elif encoder in ("resnet18", "resnet50"):
            self.encoder = ResNetEncoder(int(encoder[6:]))
            chans = self.encoder.channels
        else:
            raise ValueError(f"unknown encoder {encoder!r}; choose lite0, resnet18 or resnet50")
        widths = [width, width // 2, width // 4, width // 8, width // 16]
        self.bottleneck = nn.Sequential(nn.Conv2d(chans[3], widths[0], 1, bias=False), nn.BatchNorm2d(widths[0]))
        self.up = nn.ModuleList([UpProjection(widths[i], widths[i + 1]) for i in range(4)])
        self.skip_proj = nn.ModuleList([nn.Conv2d(c, widths[i + 1], 1) for i, c in enumerate(chans[2::-1])]) if skips else None
        self.dropout = nn.Dropout2d(dropout) if dropout > 0 else nn.Identity()
        self.head = nn.Conv2d(widths[4], hypotheses, 3, padding=1)
        nn.init.normal_(self.head.weight, std=1e-3)  # start near the empty map, not at a loss of hundreds
        nn.init.zeros_(self.head.bias)
        self.depth_head = nn.Conv2d(widths[4], 1, 3, padding=1) if depth else None
        pooled = chans[3] if class_from == "encoder" else widths[1]
        self.class_head = nn.Sequential(nn.Dropout(class_dropout), nn.Linear(pooled, classes)) if classes else None

    def start_from(self, other: "FCRN") -> "FCRN":
        """Start from ``other``'s weights (a network of the same shape and M): fine-tuning."""
        self.load_state_dict(other.state_dict())
        return self

    def freeze_encoder(self) -> "FCRN":
        """Keep the encoder's weights and batch-norm statistics as they are: only the decoder learns."""
        self.encoder.requires_grad_(False)
        self.encoder_frozen = True
        self.encoder.eval()
        return self

    def train(self, mode: bool = True) -> "FCRN":
        super().train(mode)
        if self.encoder_frozen:
            self.encoder.eval()
        return self

    def features(self, x: torch.Tensor) -> list[torch.Tensor]:
        """The encoder's four feature maps (strides 4, 8, 16, 32) of a batch of images."""
        return self.encoder(x)

    def decode(self, features: list[torch.Tensor] | tuple[torch.Tensor, ...]) -> torch.Tensor:
        """The M belief maps (N, M, H/2, W/2) from :meth:`features`: with a frozen encoder,
        features computed once can be decoded for every epoch."""
        return self.decode_tasks(features)["maps"]

    def decode_tasks(self, features: list[torch.Tensor] | tuple[torch.Tensor, ...]) -> dict[str, torch.Tensor]:
        """Every head's output from :meth:`features`: ``maps`` (N, M, H/2, W/2), and where the
        network has them ``depth`` (N, H/2, W/2) and the grip ``logits`` (N, classes)."""
        f4, f8, f16, f32 = features
        y = self.bottleneck(f32)
        skips = [f16, f8, f4]
        out: dict[str, torch.Tensor] = {}
        for i, up in enumerate(self.up):
            y = up(y)
            if i == 0 and self.class_head is not None and self.class_from == "decoder":
                out["logits"] = self.class_head(y.mean((2, 3)))
            if self.skip_proj is not None and i < 3:
                y = y + self.skip_proj[i](skips[i])
        y = self.dropout(y)
        out["maps"] = self.head(y)
        if self.depth_head is not None:
            out["depth"] = self.depth_head(y)[:, 0]
        if self.class_head is not None and self.class_from == "encoder":
            out["logits"] = self.class_head(f32.mean((2, 3)))
        return out

    def forward_tasks(self, x: torch.Tensor) -> dict[str, torch.Tensor]:
        """:meth:`decode_tasks` of a batch of images."""
        return self.decode_tasks(self.features(x))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.decode(self.features(x))  # (N, M, H/2, W/2)

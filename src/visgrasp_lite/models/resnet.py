"""ResNet-18 (He et al. 2016) written in torch, to train from random weights as the control
that separates 'deep' from 'pretrained' in the transfer-learning chapter."""

from __future__ import annotations

import torch
from torch import nn


class BasicBlock(nn.Module):
    """Two 3x3 convolutions with batch norm and an identity (or 1x1 projection) shortcut."""

    def __init__(self, cin: int, cout: int, stride: int = 1):
        super().__init__()
        self.conv1 = nn.Conv2d(cin, cout, 3, stride, 1, bias=False)
        self.bn1 = nn.BatchNorm2d(cout)
        self.conv2 = nn.Conv2d(cout, cout, 3, 1, 1, bias=False)
        self.bn2 = nn.BatchNorm2d(cout)
        self.short = nn.Identity() if stride == 1 and cin == cout else nn.Sequential(
            nn.Conv2d(cin, cout, 1, stride, bias=False), nn.BatchNorm2d(cout))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = torch.relu(self.bn1(self.conv1(x)))
        return torch.relu(self.bn2(self.conv2(y)) + self.short(x))


class ResNet18(nn.Module):
    """ResNet-18: a 7x7 stem, four stages of two basic blocks (64, 128, 256, 512), global pooling."""

    def __init__(self, n_classes: int = 4, in_channels: int = 3):
        super().__init__()
        self.n_classes = n_classes
        self.stem = nn.Sequential(nn.Conv2d(in_channels, 64, 7, 2, 3, bias=False), nn.BatchNorm2d(64),
                                  nn.ReLU(inplace=True), nn.MaxPool2d(3, 2, 1))
        stages, cin = [], 64
        for cout, stride in ((64, 1), (128, 2), (256, 2), (512, 2)):
            stages += [BasicBlock(cin, cout, stride), BasicBlock(cout, cout)]
            cin = cout
        self.stages = nn.Sequential(*stages)
        self.fc = nn.Linear(512, n_classes)

    stage_channels = [64, 128, 256, 512]

    def stage_features(self, x: torch.Tensor) -> list[torch.Tensor]:
        """The output of each of the four stages (strides 4, 8, 16, 32)."""
        x = self.stem(x)
        feats = []
        for i in range(4):
            x = self.stages[2 * i + 1](self.stages[2 * i](x))
            feats.append(x)
        return feats

    def forward_features(self, x: torch.Tensor) -> torch.Tensor:
        return torch.flatten(nn.functional.adaptive_avg_pool2d(self.stages(self.stem(x)), 1), 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.fc(self.forward_features(x))


class Bottleneck(nn.Module):
    """1x1, 3x3, 1x1 convolutions (expansion 4) with a projection shortcut when needed (ResNet-50)."""

    expansion = 4

    def __init__(self, cin: int, width: int, stride: int = 1):
        super().__init__()
        cout = width * self.expansion
        self.body = nn.Sequential(
            nn.Conv2d(cin, width, 1, bias=False), nn.BatchNorm2d(width), nn.ReLU(inplace=True),
            nn.Conv2d(width, width, 3, stride, 1, bias=False), nn.BatchNorm2d(width), nn.ReLU(inplace=True),
            nn.Conv2d(width, cout, 1, bias=False), nn.BatchNorm2d(cout))
        self.short = nn.Identity() if stride == 1 and cin == cout else nn.Sequential(
            nn.Conv2d(cin, cout, 1, stride, bias=False), nn.BatchNorm2d(cout))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.relu(self.body(x) + self.short(x))


class ResNet(nn.Module):
    """ResNet-50 (bottleneck blocks 3, 4, 6, 3) with the same interface as :class:`ResNet18`."""

    def __init__(self, layers=(3, 4, 6, 3), n_classes: int = 4):
        super().__init__()
        self.n_classes = n_classes
        self.stem = nn.Sequential(nn.Conv2d(3, 64, 7, 2, 3, bias=False), nn.BatchNorm2d(64), nn.ReLU(inplace=True),
                                  nn.MaxPool2d(3, 2, 1))
        stages, cin = [], 64
        for i, (n, width) in enumerate(zip(layers, (64, 128, 256, 512))):
            blocks = []
            for j in range(n):
                blocks.append(Bottleneck(cin, width, 2 if (j == 0 and i > 0) else 1))
                cin = width * Bottleneck.expansion
            stages.append(nn.Sequential(*blocks))
        self.stages = nn.Sequential(*stages)
        self.fc = nn.Linear(cin, n_classes)

    stage_channels = [256, 512, 1024, 2048]

    def stage_features(self, x: torch.Tensor) -> list[torch.Tensor]:
        """The output of each of the four stages (strides 4, 8, 16, 32)."""
        x = self.stem(x)
        feats = []
        for stage in self.stages:
            x = stage(x)
            feats.append(x)
        return feats

    def forward_features(self, x):
        return torch.flatten(nn.functional.adaptive_avg_pool2d(self.stages(self.stem(x)), 1), 1)

    def forward(self, x):
        return self.fc(self.forward_features(x))


def resnet(depth: int, n_classes: int = 4) -> nn.Module:
    """ResNet-18 or ResNet-50 from random weights."""
    if depth == 18:
        return ResNet18(n_classes)
    if depth == 50:
        return ResNet((3, 4, 6, 3), n_classes)
    raise ValueError("depth must be 18 or 50")

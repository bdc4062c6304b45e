"""GG-CNN, the peer that chapter 4's FCRN is rerun against: Morrison, Corke and Leitner, "Closing
the loop for robotic grasping: a real-time, generative grasp synthesis approach", RSS 2018.

A small fully convolutional network (three strided convolutions, three transposed ones, about
62 k parameters with a depth input) that predicts, at every pixel of its input, a grasp quality,
the grasp angle as (cos 2 theta, sin 2 theta) and the gripper opening.  Written here from the
paper's description (filter sizes 9, 5, 3, 3, 5, 9; 32, 16, 8, 8, 16, 32 filters; strides 3, 2,
2, 2, 2, 3); it takes the same RGB crops as the FCRN here (three input channels: about 67 k
parameters), so the two are scored on the same inputs.
"""

from __future__ import annotations

import torch
from torch import nn

FILTER_SIZES = (9, 5, 3, 3, 5, 9)
FILTERS = (32, 16, 8, 8, 16, 32)
STRIDES = (3, 2, 2, 2, 2, 3)


class GGCNN(nn.Module):
    """Four maps (N, 4, H, W) at the input's resolution: quality, cos 2 theta, sin 2 theta and
    the opening (in units of :attr:`width_scale` pixels).  An input whose sides are not
    multiples of 12 (the strides 3 x 2 x 2) is padded on the right and bottom by repeating its
    edge, and the maps are cut back to its size."""

    width_scale = 50.0  # opening maps hold width / width_scale, so they live near [0, 1]

    def __init__(self, in_channels: int = 3):
        super().__init__()
        k, f, s = FILTER_SIZES, FILTERS, STRIDES
        self.encoder = nn.Sequential(
            nn.Conv2d(in_channels, f[0], k[0], stride=s[0], padding=3), nn.ReLU(inplace=True),
            nn.Conv2d(f[0], f[1], k[1], stride=s[1], padding=2), nn.ReLU(inplace=True),
            nn.Conv2d(f[1], f[2], k[2], stride=s[2], padding=1), nn.ReLU(inplace=True))
        self.decoder = nn.Sequential(
            nn.ConvTranspose2d(f[2], f[3], k[3], stride=s[3], padding=1, output_padding=1), nn.ReLU(inplace=True),
            nn.ConvTranspose2d(f[3], f[4], k[4], stride=s[4], padding=2, output_padding=1), nn.ReLU(inplace=True),
            nn.ConvTranspose2d(f[4], f[5], k[5], stride=s[5], padding=3, output_padding=1), nn.ReLU(inplace=True))
        self.head = nn.Conv2d(f[5], 4, kernel_size=2)  # quality, cos 2theta, sin 2theta, width

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h, w = x.shape[-2:]
        ph, pw = -h % 12, -w % 12
        if ph or pw:
            x = nn.functional.pad(x, (0, pw, 0, ph), mode="replicate")
        return self.head(self.decoder(self.encoder(x)))[..., :h, :w]

#!/usr/bin/env python3
"""PyTorch's side of the attention model's speed comparison (BENCHMARKS.md, "Attention model:
burn against PyTorch"): the same networks as `gazeflow bench attention`, in PyTorch eager on the
CPU, on the same input sizes, so the two can be timed side by side on one machine.

- `resnet18`: segmentation_models_pytorch's UnetPlusPlus over ResNet18 with scSE, the paper's
  decoder (256, 128, 64, 32, 16), one output channel, on 1x3x320x864 (the paper's crop, padded
  to a multiple of 32) -- the architecture gazeflow's `resnet18` preset reproduces key by key.
- `small`: gazeflow's `small` preset built in PyTorch: ResNet18 at a quarter of the width
  (16, 16, 32, 64, 128 channels), smp's own UnetPlusPlus decoder with scSE and channels
  (64, 32, 16, 16, 8), a 3x3 head and the learned 96x224 centre prior added to the logits, on
  1x3x96x224. smp squeezes an scSE on c channels to c // 16, which is 0 for the last block's 8
  (and fails to run); gazeflow keeps max(1, c // 16), and so does this script. The parameter
  count is checked against gazeflow's (1,047,284).

Not part of CI. Set up once (PyPI's torch wheel is large):

    python3 -m venv target/torch-venv
    target/torch-venv/bin/pip install torch==2.15.0 segmentation-models-pytorch
    target/torch-venv/bin/python scripts/torch_attention_speed.py --threads 1
    RAYON_NUM_THREADS=1 target/release/gazeflow bench attention --presets small,resnet18

Prints one JSON object per case (`preset`, `threads`, `params`, `ms_per_frame` = median of the
timed runs, `p99_ms`), like `gazeflow bench --json`.
"""

import argparse
import warnings
import json
import statistics
import time

import segmentation_models_pytorch as smp
import torch
import torch.nn as nn
import torch.nn.functional as F
from segmentation_models_pytorch.decoders.unetplusplus.decoder import UnetPlusPlusDecoder

SMALL_PARAMS = 1_047_284


class BasicBlock(nn.Module):
    """torchvision's BasicBlock, at any width."""

    def __init__(self, cin, cout, stride):
        super().__init__()
        self.conv1 = nn.Conv2d(cin, cout, 3, stride, 1, bias=False)
        self.bn1 = nn.BatchNorm2d(cout)
        self.conv2 = nn.Conv2d(cout, cout, 3, 1, 1, bias=False)
        self.bn2 = nn.BatchNorm2d(cout)
        self.downsample = None
        if stride != 1 or cin != cout:
            self.downsample = nn.Sequential(
                nn.Conv2d(cin, cout, 1, stride, bias=False), nn.BatchNorm2d(cout)
            )

    def forward(self, x):
        y = F.relu(self.bn1(self.conv1(x)))
        y = self.bn2(self.conv2(y))
        return F.relu(y + (x if self.downsample is None else self.downsample(x)))


class NarrowResNet18(nn.Module):
    """ResNet18 with `w` stem channels; returns smp's feature list (input, 1/2 ... 1/32)."""

    def __init__(self, w):
        super().__init__()
        self.conv1 = nn.Conv2d(3, w, 7, 2, 3, bias=False)
        self.bn1 = nn.BatchNorm2d(w)
        self.maxpool = nn.MaxPool2d(3, 2, 1)
        widths = [w, 2 * w, 4 * w, 8 * w]
        layers, cin = [], w
        for i, c in enumerate(widths):
            stride = 1 if i == 0 else 2
            layers.append(nn.Sequential(BasicBlock(cin, c, stride), BasicBlock(c, c, 1)))
            cin = c
        self.layer1, self.layer2, self.layer3, self.layer4 = layers
        self.out_channels = (3, w, w, 2 * w, 4 * w, 8 * w)

    def forward(self, x):
        f1 = F.relu(self.bn1(self.conv1(x)))
        f2 = self.layer1(self.maxpool(f1))
        f3 = self.layer2(f2)
        f4 = self.layer3(f3)
        f5 = self.layer4(f4)
        return [x, f1, f2, f3, f4, f5]


def make_decoder(encoder_channels, decoder_channels):
    """smp's UnetPlusPlus decoder with scSE (its keyword for batch norm changed in smp 0.5)."""
    kwargs = dict(
        encoder_channels=encoder_channels,
        decoder_channels=decoder_channels,
        n_blocks=5,
        attention_type="scse",
    )
    try:
        return UnetPlusPlusDecoder(**kwargs, use_norm="batchnorm")
    except TypeError:
        return UnetPlusPlusDecoder(**kwargs, use_batchnorm=True)


def widen_squeezes(module):
    """scSE gates squeezed to 0 channels get 1, as in gazeflow."""
    for m in module.modules():
        cse = getattr(m, "cSE", None)
        if cse is not None and cse[1].out_channels == 0:
            c = cse[1].in_channels
            cse[1] = nn.Conv2d(c, 1, 1)
            cse[3] = nn.Conv2d(1, c, 1)


class SmallAttention(nn.Module):
    """gazeflow's `small` preset."""

    def __init__(self):
        super().__init__()
        self.encoder = NarrowResNet18(16)
        self.decoder = make_decoder(self.encoder.out_channels, (64, 32, 16, 16, 8))
        widen_squeezes(self.decoder)
        self.segmentation_head = nn.Conv2d(8, 1, 3, padding=1)
        self.centre_prior = nn.Parameter(torch.zeros(1, 1, 96, 224))

    def forward(self, x):
        y = self.segmentation_head(self.decoder(self.encoder(x)))
        p = self.centre_prior
        if p.shape[2:] != y.shape[2:]:
            p = F.interpolate(p, size=y.shape[2:], mode="bilinear", align_corners=False)
        return y + p


def build(preset):
    if preset == "small":
        return SmallAttention(), (1, 3, 96, 224)
    if preset == "resnet18":
        model = smp.UnetPlusPlus(
            encoder_name="resnet18",
            encoder_weights=None,
            decoder_attention_type="scse",
            classes=1,
        )
        return model, (1, 3, 320, 864)
    raise SystemExit(f"unknown preset {preset} (small, resnet18)")


def time_case(preset, threads, runs):
    torch.set_num_threads(threads)
    model, shape = build(preset)
    params = sum(p.numel() for p in model.parameters())
    if preset == "small" and params != SMALL_PARAMS:
        raise SystemExit(f"small has {params} parameters here, gazeflow's has {SMALL_PARAMS}")
    model.eval()
    x = torch.rand(*shape)
    times = []
    with torch.inference_mode():
        for _ in range(2):
            model(x)
        for _ in range(runs):
            t = time.perf_counter()
            model(x)
            times.append((time.perf_counter() - t) * 1e3)
    times.sort()
    return {
        "preset": preset,
        "threads": threads,
        "input": "x".join(str(d) for d in shape),
        "params": params,
        "ms_per_frame": statistics.median(times),
        "p99_ms": times[min(len(times) - 1, round(0.99 * (len(times) - 1)))],
        "torch": torch.__version__,
        "smp": smp.__version__,
    }


def main():
    warnings.filterwarnings("ignore", message="Initializing zero-element tensors")
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--presets", default="small,resnet18")
    ap.add_argument("--threads", default="1,2", help="comma-separated thread counts")
    ap.add_argument("--runs", type=int, default=10)
    a = ap.parse_args()
    for preset in a.presets.split(","):
        for threads in (int(t) for t in a.threads.split(",")):
            print(json.dumps(time_case(preset, threads, a.runs)), flush=True)


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""PyTorch's side of the models' speed comparison (BENCHMARKS.md, "burn against PyTorch"): the
same networks as `gazeflow bench attention|detector|policy`, in PyTorch eager on the CPU, on the
same input sizes, so the two can be timed side by side on one machine. Every model's parameter
count is checked against gazeflow's.

- `attention-resnet18`: segmentation_models_pytorch's UnetPlusPlus over ResNet18 with scSE, the
  paper's decoder (256, 128, 64, 32, 16), one output channel, on 1x3x320x864 (the paper's crop,
  padded to a multiple of 32) -- the architecture gazeflow's `resnet18` preset reproduces key by
  key.
- `attention-small`: gazeflow's `small` preset built in PyTorch: ResNet18 at a quarter of the
  width (16, 16, 32, 64, 128 channels), smp's own UnetPlusPlus decoder with scSE and channels
  (64, 32, 16, 16, 8), a 3x3 head and the learned 96x224 centre prior added to the logits, on
  1x3x96x224. smp squeezes an scSE on c channels to c // 16, which is 0 for the last block's 8
  (and fails to run); gazeflow keeps max(1, c // 16), and so does this script.
- `detector-tiny`, `detector-small`: gazeflow's YOLOv7-tiny (`shared/detect`: ELAN stages,
  SPPCSP, the PANet neck, implicit heads; LeakyReLU 0.1) with 4 input channels (RGB and the
  attention map) and 2 classes, at width 1.0 on 1x4x384x640 and at width 0.25 on 1x4x192x320.
- `policy-paper`, `policy-small`: gazeflow's agent (`shared/policy`): ResNet18 (width 64, or 16),
  global average pooling, an embedding, ReLU layers, a linear head to steering and speed, on
  1x3x180x320 and 1x3x90x160.

Not part of CI. Set up once (PyPI's torch wheel is large):

    python3 -m venv target/torch-venv
    target/torch-venv/bin/pip install torch==2.15.0 segmentation-models-pytorch
    target/torch-venv/bin/python scripts/torch_speed.py --threads 1,2
    RAYON_NUM_THREADS=1 target/release/gazeflow bench attention --presets small,resnet18

Prints one JSON object per case (`model`, `threads`, `params`, `ms_per_frame` = median of the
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


MODELS = (
    "attention-small",
    "attention-resnet18",
    "detector-small",
    "detector-tiny",
    "policy-small",
    "policy-paper",
)
# gazeflow's counts (`gazeflow bench detector|policy --json`, `params`).
DETECTOR_SMALL_PARAMS = 382_926
POLICY_PAPER_PARAMS = 11_349_122
POLICY_SMALL_PARAMS = 716_658


class Conv(nn.Module):
    """YOLOv7's Conv: convolution, batch norm (eps 1e-3), LeakyReLU 0.1."""

    def __init__(self, cin, cout, k, s):
        super().__init__()
        self.conv = nn.Conv2d(cin, cout, k, s, k // 2, bias=False)
        self.bn = nn.BatchNorm2d(cout, eps=1e-3, momentum=0.03)

    def forward(self, x):
        return F.leaky_relu(self.bn(self.conv(x)), 0.1)


class Elan(nn.Module):
    """YOLOv7-tiny's ELAN block: two 1x1 branches, two 3x3 on the second, all four joined."""

    def __init__(self, cin, c):
        super().__init__()
        self.a, self.b = Conv(cin, c, 1, 1), Conv(cin, c, 1, 1)
        self.b1, self.b2 = Conv(c, c, 3, 1), Conv(c, c, 3, 1)
        self.out = Conv(4 * c, 2 * c, 1, 1)

    def forward(self, x):
        a, b = self.a(x), self.b(x)
        b1 = self.b1(b)
        b2 = self.b2(b1)
        return self.out(torch.cat([b2, b1, b, a], 1))


class SppCsp(nn.Module):
    """YOLOv7-tiny's SPPCSPC: max pools of 5, 9, 13 on one branch, a 1x1 shortcut."""

    def __init__(self, cin, c):
        super().__init__()
        self.shortcut, self.reduce = Conv(cin, c, 1, 1), Conv(cin, c, 1, 1)
        self.pooled, self.out = Conv(4 * c, c, 1, 1), Conv(2 * c, c, 1, 1)
        self.pools = nn.ModuleList(nn.MaxPool2d(k, 1, k // 2) for k in (13, 9, 5))

    def forward(self, x):
        shortcut, r = self.shortcut(x), self.reduce(x)
        pooled = self.pooled(torch.cat([p(r) for p in self.pools] + [r], 1))
        return self.out(torch.cat([pooled, shortcut], 1))


class Head(nn.Module):
    """YOLOR's implicit head: add, 1x1 convolution, multiply; three anchors a cell."""

    def __init__(self, c, outputs):
        super().__init__()
        self.outputs = outputs
        self.implicit_add = nn.Parameter(torch.zeros(1, c, 1, 1))
        self.conv = nn.Conv2d(c, 3 * outputs, 1)
        self.implicit_mul = nn.Parameter(torch.ones(1, 3 * outputs, 1, 1))

    def forward(self, x):
        y = self.conv(x + self.implicit_add) * self.implicit_mul
        n, _, h, w = y.shape
        return y.reshape(n, 3, self.outputs, h, w).permute(0, 1, 3, 4, 2)


class Detector(nn.Module):
    """gazeflow's YOLOv7-tiny (`shared/detect/src/yolo.rs`), layer for layer."""

    def __init__(self, in_channels, classes, width):
        super().__init__()

        def c(n):
            return max(1, round(n * width / 8)) * 8

        self.stem1, self.stem2 = Conv(in_channels, c(32), 3, 2), Conv(c(32), c(64), 3, 2)
        self.stages = nn.ModuleList(
            [Elan(c(64), c(32)), Elan(c(64), c(64)), Elan(c(128), c(128)), Elan(c(256), c(256))]
        )
        self.pool = nn.MaxPool2d(2, 2)
        self.spp = SppCsp(c(512), c(256))
        self.up4, self.lateral4 = Conv(c(256), c(128), 1, 1), Conv(c(256), c(128), 1, 1)
        self.top4 = Elan(c(256), c(64))
        self.up3, self.lateral3 = Conv(c(128), c(64), 1, 1), Conv(c(128), c(64), 1, 1)
        self.top3 = Elan(c(128), c(32))
        self.down4, self.bottom4 = Conv(c(64), c(128), 3, 2), Elan(c(256), c(64))
        self.down5, self.bottom5 = Conv(c(128), c(256), 3, 2), Elan(c(512), c(128))
        self.outs = nn.ModuleList(
            [Conv(c(64), c(128), 3, 1), Conv(c(128), c(256), 3, 1), Conv(c(256), c(512), 3, 1)]
        )
        self.heads = nn.ModuleList(Head(c(n), 5 + classes) for n in (128, 256, 512))

    def forward(self, x):
        x = self.stages[0](self.stem2(self.stem1(x)))
        p3 = self.stages[1](self.pool(x))
        p4 = self.stages[2](self.pool(p3))
        p5 = self.stages[3](self.pool(p4))
        s5 = self.spp(p5)
        up = F.interpolate(self.up4(s5), scale_factor=2.0, mode="nearest")
        t4 = self.top4(torch.cat([self.lateral4(p4), up], 1))
        up = F.interpolate(self.up3(t4), scale_factor=2.0, mode="nearest")
        t3 = self.top3(torch.cat([self.lateral3(p3), up], 1))
        b4 = self.bottom4(torch.cat([self.down4(t3), t4], 1))
        b5 = self.bottom5(torch.cat([self.down5(b4), s5], 1))
        feats = [o(f) for o, f in zip(self.outs, (t3, b4, b5))]
        return [h(f) for h, f in zip(self.heads, feats)]


class Policy(nn.Module):
    """gazeflow's agent (`shared/policy/src/model.rs`): ResNet18, pooled, embedded, a head."""

    def __init__(self, width, embedding, hidden):
        super().__init__()
        self.encoder = NarrowResNet18(width)
        self.embedding = nn.Linear(8 * width, embedding)
        sizes = (embedding,) + tuple(hidden)
        self.fc = nn.ModuleList(nn.Linear(a, b) for a, b in zip(sizes, sizes[1:]))
        self.head = nn.Linear(sizes[-1], 2)

    def forward(self, x):
        y = F.relu(self.embedding(self.encoder(x)[-1].mean(dim=(2, 3))))
        for layer in self.fc:
            y = F.relu(layer(y))
        return self.head(y)


def build(name):
    """The network, its input shape, and gazeflow's parameter count for it."""
    if name == "attention-small":
        return SmallAttention(), (1, 3, 96, 224), 1_047_284
    if name == "attention-resnet18":
        model = smp.UnetPlusPlus(
            encoder_name="resnet18",
            encoder_weights=None,
            decoder_attention_type="scse",
            classes=1,
        )
        return model, (1, 3, 320, 864), 16_173_172
    if name == "detector-tiny":
        return Detector(4, 2, 1.0), (1, 4, 384, 640), 6_017_982
    if name == "detector-small":
        return Detector(4, 2, 0.25), (1, 4, 192, 320), DETECTOR_SMALL_PARAMS
    if name == "policy-paper":
        return Policy(64, 256, (128, 64)), (1, 3, 180, 320), POLICY_PAPER_PARAMS
    if name == "policy-small":
        return Policy(16, 64, (64, 32)), (1, 3, 90, 160), POLICY_SMALL_PARAMS
    raise SystemExit(f"unknown model {name} ({', '.join(MODELS)})")


def time_case(name, threads, runs):
    torch.set_num_threads(threads)
    model, shape, expected = build(name)
    params = sum(p.numel() for p in model.parameters())
    if params != expected:
        raise SystemExit(f"{name} has {params} parameters here, gazeflow's has {expected}")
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
        "model": name,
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
    ap.add_argument("--models", default=",".join(MODELS))
    ap.add_argument("--threads", default="1,2", help="comma-separated thread counts")
    ap.add_argument("--runs", type=int, default=10)
    a = ap.parse_args()
    for name in a.models.split(","):
        for threads in (int(t) for t in a.threads.split(",")):
            print(json.dumps(time_case(name, threads, a.runs)), flush=True)


if __name__ == "__main__":
    main()

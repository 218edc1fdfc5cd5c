#!/usr/bin/python3
"""Builds untrained TorchScript models for pose_aware_depth, each with its model contract inside.

Run with Debian's interpreter (/usr/bin/python3, python3-torch 1.13, the same version as LibTorch).
The C++ trainer (`padepth train`) trains any module that follows the contract: input N x C x H x W,
output N x 1 x H x W normalised depth in [-1, 1] (tanh), see CONVENTIONS.md. This script only
defines our own architectures and writes them scripted, with random initial weights from --seed.

Architectures:
  unet     encoder-decoder with skip connections in the spirit of the paper's UNet: `--poolings`
           2x2 max-poolings, widths base * 2^level, two 3x3 conv + BatchNorm + ReLU per level,
           bilinear upsampling + concatenation on the way up. Input sides must divide by 2^poolings.
  unet_lite  the unet with a 1x1 convolution before each upsampling that brings the coarse features
           to the skip's width: each decoder block takes 2 w channels instead of 3 w. ~30 % less
           forward time on one CPU thread at 160 x 120 (the shipped robot models use it).
  compact  the same topology with depthwise-separable 3x3 convolutions (a robot-CPU variant).
  unet_gn  the unet with GroupNorm (4 groups) instead of BatchNorm: no running statistics, so
           data-parallel training with per-rank batch B on N ranks computes what one process does
           with batch N x B (the distributed tests use it).
  posenet  a ResNet18-style regressor RGB -> (pitch, roll, height), for CPP_pred.

--weights-from PARENT.pt makes a depth model at another input size (--width, --height) that starts from
a trained parent's weights: the architectures are fully convolutional, so every weight carries over.
Architecture, pose encoding, CPP ceiling and depth range come from the parent's contract (the other
flags must not contradict it); `padepth train --init` then fine-tunes it at the new size (the robot
recipe's quality model, scripts/train_robot_models.sh).

Examples:
  /usr/bin/python3 scripts/make_models.py --arch unet --encoding cpp --width 160 --height 120 --out /tmp/unet_cpp.pt
  /usr/bin/python3 scripts/make_models.py --weights-from models/default_cpp_pda.pt --width 256 --height 192 --out /tmp/q.pt
  /usr/bin/python3 scripts/make_models.py --arch posenet --width 160 --height 120 --out /tmp/pose.pt
"""
import argparse
import hashlib
import io
import json
import os
import sys

import torch
import torch.nn as nn
import torch.nn.functional as F

import model_source_paths  # this folder's (python puts the script's folder on sys.path)

CONTRACT_FILE = "pose_aware_depth_contract.json"
CONTRACT_FORMAT = "pose_aware_depth.model/1"

# Channels after RGB for each pose encoding (CONVENTIONS.md, "CPP encoding").
ENCODING_CHANNELS = {
    "none": ["r", "g", "b"],
    "cpp": ["r", "g", "b", "cpp_atan"],
    "clip": ["r", "g", "b", "cpp_clip"],
    "naive": ["r", "g", "b", "naive_pitch", "naive_roll", "naive_height"],
    "blind": ["cpp_atan"],
}


def norm(cout, group_norm):
    return nn.GroupNorm(4 if cout % 4 == 0 else 1, cout) if group_norm else nn.BatchNorm2d(cout)


def conv_block(cin, cout, separable, group_norm=False):
    if group_norm:
        return nn.Sequential(
            nn.Conv2d(cin, cout, 3, padding=1, bias=False), norm(cout, True), nn.ReLU(inplace=True),
            nn.Conv2d(cout, cout, 3, padding=1, bias=False), norm(cout, True), nn.ReLU(inplace=True))
    if separable:
        return nn.Sequential(
            nn.Conv2d(cin, cin, 3, padding=1, groups=cin, bias=False),
            nn.Conv2d(cin, cout, 1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True),
            nn.Conv2d(cout, cout, 3, padding=1, groups=cout, bias=False),
            nn.Conv2d(cout, cout, 1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True))
    return nn.Sequential(
        nn.Conv2d(cin, cout, 3, padding=1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True),
        nn.Conv2d(cout, cout, 3, padding=1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


class UNet(nn.Module):
    """lite: before each upsampling a 1x1 convolution brings the coarse features down to the skip's
    width, so every decoder block takes 2 w channels instead of 3 w (unet_lite). The decoder's first
    convolutions at the finer levels are most of the network's cost; on one CPU thread at 160 x 120
    the lite decoder's forward takes ~30 % less with 8 % fewer parameters."""

    def __init__(self, in_channels: int, base: int, poolings: int, separable: bool,
                 group_norm: bool = False, lite: bool = False):
        super().__init__()
        widths = [base * (2 ** i) for i in range(poolings + 1)]
        # The first block is always a full convolution: it is the layer CPP changes (one more input).
        self.down = nn.ModuleList([conv_block(in_channels, widths[0], False, group_norm)] +
                                  [conv_block(widths[i - 1], widths[i], separable, group_norm)
                                   for i in range(1, poolings + 1)])
        coarse = [widths[i] if lite else widths[i + 1] for i in reversed(range(poolings))]
        self.reduce = nn.ModuleList([nn.Conv2d(widths[i + 1], widths[i], 1) if lite else nn.Identity()
                                     for i in reversed(range(poolings))])
        self.up = nn.ModuleList([conv_block(c + widths[i], widths[i], separable, group_norm)
                                 for c, i in zip(coarse, reversed(range(poolings)))])
        self.head = nn.Conv2d(widths[0], 1, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        skips = []
        n = len(self.down)
        for i, block in enumerate(self.down):
            x = block(x)
            if i < n - 1:
                skips.append(x)
                x = F.max_pool2d(x, 2)
        for reduce, block in zip(self.reduce, self.up):
            skip = skips.pop()
            x = F.interpolate(reduce(x), size=[skip.shape[2], skip.shape[3]], mode="bilinear",
                              align_corners=False)
            x = block(torch.cat([x, skip], dim=1))
        return torch.tanh(self.head(x))


class BasicBlock(nn.Module):
    def __init__(self, cin, cout, stride):
        super().__init__()
        self.conv1 = nn.Conv2d(cin, cout, 3, stride, 1, bias=False)
        self.bn1 = nn.BatchNorm2d(cout)
        self.conv2 = nn.Conv2d(cout, cout, 3, 1, 1, bias=False)
        self.bn2 = nn.BatchNorm2d(cout)
        self.short = nn.Sequential()
        if stride != 1 or cin != cout:
            self.short = nn.Sequential(nn.Conv2d(cin, cout, 1, stride, bias=False), nn.BatchNorm2d(cout))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = F.relu(self.bn1(self.conv1(x)))
        y = self.bn2(self.conv2(y))
        return F.relu(y + self.short(x))


class PoseNet(nn.Module):
    """ResNet18 layout (2-2-2-2 basic blocks), narrower. Output: pitch (rad), roll (rad), height (m).

    The head predicts offsets from a level camera at 1.5 m so that the untrained output is plausible."""

    def __init__(self, base: int):
        super().__init__()
        w = [base, base * 2, base * 4, base * 8]
        self.stem = nn.Sequential(nn.Conv2d(3, w[0], 7, 2, 3, bias=False), nn.BatchNorm2d(w[0]),
                                  nn.ReLU(inplace=True), nn.MaxPool2d(3, 2, 1))
        layers = []
        cin = w[0]
        for i, c in enumerate(w):
            layers += [BasicBlock(cin, c, 1 if i == 0 else 2), BasicBlock(c, c, 1)]
            cin = c
        self.layers = nn.Sequential(*layers)
        self.fc = nn.Linear(cin, 3)
        self.register_buffer("offset", torch.tensor([1.5707963267948966, 0.0, 1.5]))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = self.layers(self.stem(x))
        y = torch.flatten(F.adaptive_avg_pool2d(y, 1), 1)
        return self.fc(y) + self.offset


def make_unet(args):
    """The channel layout and an initialised UNet-family depth model for args (arch, encoding, base,
    poolings, width, height)."""
    div = 2 ** args.poolings
    if args.width % div or args.height % div:
        sys.exit("make_models.py: --width %d and --height %d must divide by 2^poolings = %d"
                 % (args.width, args.height, div))
    layout = ENCODING_CHANNELS[args.encoding]
    return layout, UNet(len(layout), args.base, args.poolings, args.arch == "compact",
                        args.arch == "unet_gn", args.arch == "unet_lite")


def build(args):
    torch.manual_seed(args.seed)
    if getattr(args, "weights_from", None) is not None:
        model, contract = resize_from(args)
    elif args.arch == "posenet":
        model = PoseNet(args.base)
        contract = {
            "format": CONTRACT_FORMAT, "kind": "pose",
            "architecture": {"name": "posenet", "base_width": args.base, "blocks": [2, 2, 2, 2]},
            "input": {"width": args.width, "height": args.height, "channels": 3,
                      "layout": ["r", "g", "b"], "rgb_range": [-1.0, 1.0]},
            "output": {"layout": ["pitch_rad", "roll_rad", "height_m"]},
        }
    else:
        layout, model = make_unet(args)
        contract = {
            "format": CONTRACT_FORMAT, "kind": "depth",
            "architecture": {"name": args.arch, "base_width": args.base, "poolings": args.poolings},
            "input": {"width": args.width, "height": args.height, "channels": len(layout),
                      "layout": layout, "rgb_range": [-1.0, 1.0]},
            "pose_encoding": args.encoding,
            "ceiling_m": args.ceiling, "clip_tau_m": args.tau,
            "depth": {"min_m": 1.0, "max_m": 10.0, "normalisation": "linear_to_tanh_range",
                      "formula": "y' = ((y - 1) / 9 - 0.5) * 2"},
        }
    contract["parameters"] = int(sum(p.numel() for p in model.parameters()))
    if getattr(args, "weights_from", None) is None:
        contract["init_seed"] = args.seed
    contract["training"] = None
    model.eval()
    scripted = torch.jit.script(model)
    # A forward on a dummy batch catches shape mistakes now rather than in C++.
    c = contract["input"]["channels"]
    with torch.no_grad():
        y = scripted(torch.zeros(1, c, args.height, args.width))
    expected = (1, 3) if args.arch == "posenet" else (1, 1, args.height, args.width)
    if tuple(y.shape) != expected:
        sys.exit("make_models.py: output shape %s, expected %s" % (tuple(y.shape), expected))
    scripted.save(args.out, _extra_files={CONTRACT_FILE: json.dumps(contract, indent=1)})
    model_source_paths.rewrite(args.out)  # no paths of this machine in the file
    print("wrote %s: %s, %d parameters, input %dx%dx%d" % (
        args.out, args.arch, contract["parameters"], c, args.height, args.width))


def read_contract(path):
    """The parent module, its contract and the SHA-256 of its file (one read of the file)."""
    extra = {CONTRACT_FILE: ""}
    try:
        with open(path, "rb") as f:
            data = f.read()
        module = torch.jit.load(io.BytesIO(data), map_location="cpu", _extra_files=extra)
    except Exception as e:  # noqa: BLE001 - torch raises several kinds for a bad file
        sys.exit("make_models.py: --weights-from %s: cannot load it as a TorchScript model (%s)" % (path, e))
    if not extra[CONTRACT_FILE]:
        sys.exit("make_models.py: --weights-from %s: no %s inside; it is not a pose_aware_depth model"
                 % (path, CONTRACT_FILE))
    return module, json.loads(extra[CONTRACT_FILE]), hashlib.sha256(data).hexdigest()


def resize_from(args):
    """The parent's weights and contract at a new input size (see the module docstring)."""
    parent, pc, digest = read_contract(args.weights_from)
    if pc.get("kind") != "depth":
        sys.exit("make_models.py: --weights-from %s is a %s model; only depth models can be resized"
                 % (args.weights_from, pc.get("kind")))
    arch = pc["architecture"]
    given = {"arch": arch["name"], "base": arch["base_width"], "poolings": arch["poolings"],
             "encoding": pc["pose_encoding"]}
    for k, v in given.items():
        if getattr(args, k) is not None and getattr(args, k) != v:
            sys.exit("make_models.py: --%s %s contradicts --weights-from %s (%s); leave it out"
                     % (k, getattr(args, k), args.weights_from, v))
        setattr(args, k, v)
    args.ceiling, args.tau = pc["ceiling_m"], pc["clip_tau_m"]
    _, model = make_unet(args)
    model.load_state_dict(parent.state_dict(), strict=True)
    contract = {k: v for k, v in pc.items() if k not in ("training", "input")}
    contract["input"] = dict(pc["input"], width=args.width, height=args.height)
    contract["weights_from"] = {"model": os.path.basename(args.weights_from), "sha256": digest,
                                "input": [pc["input"]["width"], pc["input"]["height"]],
                                "training": pc.get("training")}
    contract["training"] = None
    return model, contract


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--arch", choices=["unet", "unet_lite", "compact", "unet_gn", "posenet"], default=None,
                   help="unet_lite: 1x1 reductions before each upsampling (a cheaper decoder)")
    p.add_argument("--encoding", choices=sorted(ENCODING_CHANNELS), default=None,
                   help="pose channels beside RGB (depth models only; default cpp)")
    p.add_argument("--width", type=int, default=160, help="model input width, pixels")
    p.add_argument("--height", type=int, default=120, help="model input height, pixels")
    p.add_argument("--base", type=int, default=None, help="width of the first level (default 16)")
    p.add_argument("--poolings", type=int, default=None, help="number of 2x2 poolings (unet, compact; default 3)")
    p.add_argument("--ceiling", type=float, default=3.0, help="CPP ceiling height C, m")
    p.add_argument("--tau", type=float, default=20.0, help="CPP-Clip tau, m")
    p.add_argument("--seed", type=int, default=0, help="weight initialisation seed")
    p.add_argument("--weights-from", metavar="PARENT.pt", default=None,
                   help="start from a trained depth model's weights at this --width / --height")
    p.add_argument("--out", required=True, help="output .pt")
    args = p.parse_args()
    if args.weights_from is None:
        for k, v in (("arch", "unet"), ("encoding", "cpp"), ("base", 16), ("poolings", 3)):
            if getattr(args, k) is None:
                setattr(args, k, v)
    build(args)


if __name__ == "__main__":
    main()

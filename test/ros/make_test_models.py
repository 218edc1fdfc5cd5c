#!/usr/bin/python3
"""Makes the small untrained TorchScript models the ROS-layer tests load (one interpreter start).

Usage: make_test_models.py OUT_DIR   (run by CMake before the ROS tests; about 5 s)

  tiny_cpp.pt       UNet base 4, 2 poolings, 32x24, cpp (RGB + CPP atan), ceiling 3.0, seed 1
  tiny_cpp_c25.pt   the same weights (seed 1) with ceiling 2.5 in its contract (ceiling override test)
  tiny_clip.pt      the same net with the CPP-Clip encoding, seed 2
  tiny_none.pt      RGB-only (vanilla, 3 channels), seed 3
  tiny_range.pt     tiny_cpp with a 0.5-20 m depth range in its contract
  default_cpp_pda_x1.3.pt
                    the shipped models/default_cpp_pda.pt with its contract's depth range x1.3 (its log
                    normalisation then puts every depth 30 % further: a metric model off in scale)
  pose.pt           pose regressor (posenet, 32x24)
  slow_cpp.pt       UNet base 32, 3 poolings, 320x240, cpp: a forward of ~0.1-0.3 s on 1 thread, so a
                    30 Hz input must drop frames (drop test)
  floor_relative.pt RGB-only, 32x24, output kind relative_inverse_depth: 3 x the floor disparity of a
                    camera at pitch 70 deg, roll 0, height 1.2 m (model intrinsics f 25, centred), plus
                    0.1, times 1 + 2 % noise per pixel and forward (floor alignment tests)
  floor_metric.pt   RGB + CPP (both ignored), 32x24, metric: the floor of pitch 70 deg, roll 0, height 1.2 m
                    (f 25) with a table top 0.5 m high and a wall at 6 m, 2 % noise (pose self-check tests)
  nan_output.pt     tiny_cpp's contract, every output pixel NaN (a model that scores nothing)
  no_contract.pt    TorchScript without the contract extra file
  corrupt.pt        a text file named .pt
"""
import argparse
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "scripts"))

import torch  # noqa: E402
import make_models as mm  # noqa: E402


def make(out, arch="unet", enc="cpp", width=32, height=24, base=4, poolings=2, ceiling=3.0, seed=1):
    mm.build(argparse.Namespace(arch=arch, encoding=enc, width=width, height=height, base=base,
                                poolings=poolings, ceiling=ceiling, tau=20.0, seed=seed, out=out))


def main():
    out = sys.argv[1]
    os.makedirs(out, exist_ok=True)
    make(os.path.join(out, "tiny_cpp.pt"))
    make(os.path.join(out, "tiny_cpp_c25.pt"), ceiling=2.5)
    make(os.path.join(out, "tiny_clip.pt"), enc="clip", seed=2)
    make(os.path.join(out, "tiny_none.pt"), enc="none", seed=3)
    make(os.path.join(out, "pose.pt"), arch="posenet", enc="none", base=4, seed=5)
    make(os.path.join(out, "slow_cpp.pt"), width=320, height=240, base=32, poolings=3, seed=6)

    # tiny_cpp with another depth range in its contract.
    files = {mm.CONTRACT_FILE: ""}
    m = torch.jit.load(os.path.join(out, "tiny_cpp.pt"), _extra_files=files)
    contract = json.loads(files[mm.CONTRACT_FILE])
    contract["depth"]["min_m"] = 0.5
    contract["depth"]["max_m"] = 20.0
    torch.jit.save(m, os.path.join(out, "tiny_range.pt"), _extra_files={mm.CONTRACT_FILE: json.dumps(contract)})

    # The shipped default with a scale error: the same weights, its depth range x1.3.
    files = {mm.CONTRACT_FILE: ""}
    m = torch.jit.load(os.path.join(HERE, "..", "..", "models", "default_cpp_pda.pt"), _extra_files=files)
    contract = json.loads(files[mm.CONTRACT_FILE])
    contract["depth"]["min_m"] *= 1.3
    contract["depth"]["max_m"] *= 1.3
    torch.jit.save(m, os.path.join(out, "default_cpp_pda_x1.3.pt"),
                   _extra_files={mm.CONTRACT_FILE: json.dumps(contract)})

    # A relative inverse-depth "network" that sees a floor: the image is ignored.
    import math
    pitch, height, f = math.radians(70.0), 1.2, 25.0
    g = (0.0, math.sin(pitch), math.cos(pitch))
    disp = torch.zeros(1, 1, 24, 32)
    for v in range(24):
        for u in range(32):
            s = g[1] * (v - 11.5) / f + g[2]
            disp[0, 0, v, u] = s / height if s > 0.1 else 0.02

    class FloorRelative(torch.nn.Module):
        def __init__(self, d):
            super().__init__()
            self.register_buffer("disp", d)

        def forward(self, x: torch.Tensor) -> torch.Tensor:
            y = 3.0 * self.disp + 0.1
            return y * (1.0 + 0.02 * torch.randn_like(y)) + 0.0 * x[:, 0:1]

    rel = {"format": mm.CONTRACT_FORMAT, "kind": "depth", "architecture": {"name": "floor_relative"},
           "input": {"width": 32, "height": 24, "channels": 3}, "pose_encoding": "none",
           "output": {"kind": "relative_inverse_depth"}, "depth": {"min_m": 1.0, "max_m": 10.0}}
    torch.jit.script(FloorRelative(disp)).save(os.path.join(out, "floor_relative.pt"),
                                               _extra_files={mm.CONTRACT_FILE: json.dumps(rel)})

    # A metric pose model (RGB + CPP, both ignored) that "sees" a room from pitch 70 deg, roll 0,
    # height 1.2 m (model intrinsics f 25, centred): the floor, a table top 0.5 m high in the lower
    # left, a far wall at 6 m above the floor's horizon band; 2 % noise per pixel and forward. The
    # output is the contract's normalised depth y' = ((z - 1) / 9 - 0.5) * 2 (pose self-check tests).
    depth = torch.zeros(1, 1, 24, 32)
    for v in range(24):
        for u in range(32):
            s = g[1] * (v - 11.5) / f + g[2]
            z = height / s if s > 0 else 1e9
            if 15 <= v <= 20 and 2 <= u <= 11:
                z = (height - 0.5) / s  # the table top: a plane 0.5 m above the floor
            depth[0, 0, v, u] = min(z, 6.0)
    norm = ((depth - 1.0) / 9.0 - 0.5) * 2.0

    class FloorMetric(torch.nn.Module):
        def __init__(self, d):
            super().__init__()
            self.register_buffer("norm", d)

        def forward(self, x: torch.Tensor) -> torch.Tensor:
            z = (self.norm / 2.0 + 0.5) * 9.0 + 1.0
            z = z * (1.0 + 0.02 * torch.randn_like(z))
            return ((z - 1.0) / 9.0 - 0.5) * 2.0 + 0.0 * x[:, 0:1]

    files = {mm.CONTRACT_FILE: ""}
    torch.jit.load(os.path.join(out, "tiny_cpp.pt"), _extra_files=files)
    metric = json.loads(files[mm.CONTRACT_FILE])
    metric["architecture"] = {"name": "floor_metric"}
    torch.jit.script(FloorMetric(norm)).save(os.path.join(out, "floor_metric.pt"),
                                             _extra_files={mm.CONTRACT_FILE: json.dumps(metric)})

    class NanOutput(torch.nn.Module):
        def forward(self, x: torch.Tensor) -> torch.Tensor:
            return torch.full_like(x[:, 0:1], float("nan"))

    nan = dict(metric)
    nan["architecture"] = {"name": "nan_output"}
    torch.jit.script(NanOutput()).save(os.path.join(out, "nan_output.pt"),
                                       _extra_files={mm.CONTRACT_FILE: json.dumps(nan)})

    class Plain(torch.nn.Module):
        def forward(self, x: torch.Tensor) -> torch.Tensor:
            return torch.tanh(x[:, 0:1])

    torch.jit.script(Plain()).save(os.path.join(out, "no_contract.pt"))
    with open(os.path.join(out, "corrupt.pt"), "w") as f:
        f.write("this is not a TorchScript archive\n")
    with open(os.path.join(out, "stamp"), "w") as f:
        f.write("ok\n")


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""Adds a pose_aware_depth model contract to any TorchScript depth network, weights unchanged.

Run with Debian's interpreter (/usr/bin/python3, python3-torch 1.13, the same version as LibTorch).
The network must take N x 3 x H x W RGB (normalised as --mean/--std say, or [-1, 1] without them) and
return depth-like output N x 1 x H x W or N x H x W (MiDaS style). Outputs of another spatial size or
without the channel axis are adapted by a small scripted wrapper (unsqueeze, bilinear resize to the
input size) that holds the original module: its weights are stored as they were.

Output kinds (the contract's output.kind; see docs/MODELS.md, "Model output kinds"):
  metric_depth            the project's own convention: tanh output in [-1, 1] over the depth range
  relative_depth          depth up to an unknown scale
  relative_inverse_depth  inverse depth up to scale and shift (MiDaS, DPT, Depth Anything relative)
Relative models are aligned to metres at run time from the camera pose prior (floor alignment).

Examples:
  /usr/bin/python3 scripts/wrap_model.py --model midas_small.pt --out midas_wrapped.pt \\
      --output relative_inverse_depth --width 256 --height 192 \\
      --mean 0.485,0.456,0.406 --std 0.229,0.224,0.225
  /usr/bin/python3 scripts/wrap_model.py --model depth_anything_vits.pt --out da.pt \\
      --output relative_inverse_depth --multiple 14 --width 518 --height 392 \\
      --mean 0.485,0.456,0.406 --std 0.229,0.224,0.225
"""
import argparse
import hashlib
import json
import math
import os
import sys

import model_source_paths  # this folder's (python puts the script's folder on sys.path); no torch

CONTRACT_FILE = "pose_aware_depth_contract.json"
CONTRACT_FORMAT = "pose_aware_depth.model/1"
KINDS = ["metric_depth", "relative_depth", "relative_inverse_depth"]

# The contract loader's bounds (ModelContract in include/pose_aware_depth/inference/model_contract.h;
# test_relative_model.cpp checks that these agree): a contract outside them is refused by padepth at
# load, so it is refused here before it is written.
MAX_INPUT_SIDE = 4096
MAX_INPUT_PIXELS = 1 << 23
MAX_LENGTH_M = 1000.0
MAX_ABS_MEAN = 10.0
MIN_STD = 1e-4
MAX_STD = 1e4


def make_adapter(inner):
    """A scripted module making the output N x 1 x H x W at the input's size; `inner` is kept as is."""
    import torch
    import torch.nn.functional as F

    class Adapter(torch.nn.Module):
        def __init__(self, inner):
            super().__init__()
            self.inner = inner

        def forward(self, x: torch.Tensor) -> torch.Tensor:
            y = self.inner(x)
            if y.dim() == 3:
                y = y.unsqueeze(1)
            if y.shape[2] != x.shape[2] or y.shape[3] != x.shape[3]:
                y = F.interpolate(y, size=[x.shape[2], x.shape[3]], mode="bilinear", align_corners=False)
            return y

    return torch.jit.script(Adapter(inner))


def triple(text, flag):
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        sys.exit("wrap_model.py: %s '%s' must be three numbers r,g,b" % (flag, text))
    if len(values) != 3:
        sys.exit("wrap_model.py: %s needs 3 values (r,g,b), got %d" % (flag, len(values)))
    if not all(math.isfinite(v) for v in values):
        sys.exit("wrap_model.py: %s values must be finite" % flag)
    return values


def fail(message):
    sys.exit("wrap_model.py: " + message)


def values_may_be_negative(argv, flags):
    """['--std', '-0.2,0.2,0.2'] -> ['--std=-0.2,0.2,0.2']: argparse takes a value starting with '-'
    that is not a plain negative number for a flag, and would report a missing value."""
    out = []
    i = 0
    while i < len(argv):
        if argv[i] in flags and i + 1 < len(argv) and argv[i + 1].startswith("-") and argv[i + 1][1:2].isdigit():
            out.append(argv[i] + "=" + argv[i + 1])
            i += 2
            continue
        out.append(argv[i])
        i += 1
    return out


def file_record(path):
    """The wrapped file by name and content digest: a contract never records where it was made."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return {"name": os.path.basename(path), "digest": "sha256:" + digest.hexdigest()}


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--model", required=True, help="input TorchScript file (torch.jit.trace / torch.jit.script)")
    p.add_argument("--out", required=True, help="output .pt with the contract inside")
    p.add_argument("--output", required=True, choices=KINDS, help="what the network outputs")
    p.add_argument("--width", type=int, help="model input width, pixels (with --multiple: the largest width)")
    p.add_argument("--height", type=int, help="model input height, pixels (with --multiple: the largest height)")
    p.add_argument("--multiple", type=int,
                   help="the network takes any size whose sides divide by M (14 for ViT, 32 for CNN encoders); "
                        "each image gets the largest such size within --width x --height keeping its aspect "
                        "(default bound: the largest multiples of M within 640 x 480)")
    p.add_argument("--mean", help="per-channel mean r,g,b of x / 255 (e.g. ImageNet 0.485,0.456,0.406)")
    p.add_argument("--std", help="per-channel std r,g,b (e.g. ImageNet 0.229,0.224,0.225); with --mean")
    p.add_argument("--min-depth-m", type=float, default=1.0,
                   help="depth range the output is clamped to and scored on, m (relative kinds)")
    p.add_argument("--max-depth-m", type=float, default=10.0, help="upper end of that range, m")
    p.add_argument("--name", default="wrapped", help="architecture name recorded in the contract")
    a = p.parse_args(values_may_be_negative(sys.argv[1:], ("--mean", "--std", "--min-depth-m", "--max-depth-m")))

    if (a.mean is None) != (a.std is None):
        sys.exit("wrap_model.py: give --mean and --std together (or neither for RGB in [-1, 1])")
    if a.multiple is not None:
        if a.multiple < 1:
            sys.exit("wrap_model.py: --multiple must be a positive integer")
        if a.width is None and a.height is None:
            a.width, a.height = 640 // a.multiple * a.multiple, 480 // a.multiple * a.multiple
    if a.width is None or a.height is None:
        sys.exit("wrap_model.py: give --width and --height (or --multiple M)")
    if not (0 < a.width <= MAX_INPUT_SIDE and 0 < a.height <= MAX_INPUT_SIDE):
        fail("--width %d and --height %d must be in 1..%d pixels (padepth refuses larger inputs)"
             % (a.width, a.height, MAX_INPUT_SIDE))
    if a.width * a.height > MAX_INPUT_PIXELS:
        fail("--width x --height = %d pixels is more than padepth accepts (%d, e.g. 4096 x 2048)"
             % (a.width * a.height, MAX_INPUT_PIXELS))
    if a.multiple is not None and (a.width % a.multiple or a.height % a.multiple):
        sys.exit("wrap_model.py: --width %d and --height %d must divide by --multiple %d"
                 % (a.width, a.height, a.multiple))
    if not (0 < a.min_depth_m < a.max_depth_m <= MAX_LENGTH_M):
        fail("need 0 < --min-depth-m < --max-depth-m <= %g m, got %g and %g" % (MAX_LENGTH_M, a.min_depth_m,
                                                                                 a.max_depth_m))
    mean = std = None
    if a.mean is not None:
        mean, std = triple(a.mean, "--mean"), triple(a.std, "--std")
        if not all(abs(v) <= MAX_ABS_MEAN for v in mean):
            fail("--mean values must lie in [-%g, %g] (of x / 255, e.g. ImageNet 0.485,0.456,0.406), got %s"
                 % (MAX_ABS_MEAN, MAX_ABS_MEAN, a.mean))
        if not all(MIN_STD <= v <= MAX_STD for v in std):
            fail("--std values must lie in [%g, %g] (of x / 255, e.g. ImageNet 0.229,0.224,0.225), got %s"
                 % (MIN_STD, MAX_STD, a.std))
    out_dir = os.path.dirname(os.path.abspath(a.out))
    if not os.path.isdir(out_dir):
        fail("--out '%s': the folder '%s' does not exist; create it first" % (a.out, out_dir))
    if os.path.isdir(a.out):
        fail("--out '%s' is a folder; give the path of the .pt file to write" % a.out)
    if os.path.exists(a.out) and os.path.samefile(a.out, a.model):
        fail("--out '%s' is the input --model: writing there would destroy it; choose another --out" % a.out)

    import torch  # after the flag checks: a wrong flag is reported without the slow import

    if os.path.exists(a.out):
        # Replaced only when it is a model with a contract (padepth's rule for model outputs).
        existing = {CONTRACT_FILE: ""}
        try:
            torch.jit.load(a.out, map_location="cpu", _extra_files=existing)
        except Exception:  # noqa: BLE001 - whatever it is, it is not a model we wrote
            existing[CONTRACT_FILE] = ""
        if not existing[CONTRACT_FILE]:
            fail("--out '%s' exists and is not a model with a pose_aware_depth contract; choose a new --out, or "
                 "move it away first" % a.out)

    extra = {CONTRACT_FILE: ""}
    try:
        module = torch.jit.load(a.model, map_location="cpu", _extra_files=extra)
    except Exception as e:  # noqa: BLE001 - any load failure is the user's file
        sys.exit("wrap_model.py: '%s' is not a TorchScript file torch %s can load (%s); export it with "
                 "torch.jit.trace or torch.jit.script first" % (a.model, torch.__version__, str(e).splitlines()[0]))
    module.eval()
    x = torch.zeros(1, 3, a.height, a.width)
    try:
        with torch.no_grad():
            y = module(x)
    except Exception as e:  # noqa: BLE001
        sys.exit("wrap_model.py: forward on a 1x3x%dx%d input failed (%s); check --width/--height"
                 % (a.height, a.width, str(e).splitlines()[0]))
    if not isinstance(y, torch.Tensor):
        fail("the network returns a %s, not a tensor; wrap it so that forward returns the depth tensor "
             "(N x 1 x H x W or N x H x W)" % type(y).__name__)
    if y.dim() not in (3, 4) or (y.dim() == 4 and y.shape[1] != 1):
        shape = " x ".join(str(int(v)) for v in y.shape)
        hint = ""
        if y.dim() == 4 and y.shape[-1] == 1:
            hint = " (channels last: permute to N x 1 x H x W in the network)"
        elif y.dim() == 4:
            hint = " (%d channels: a depth network returns one)" % int(y.shape[1])
        fail("the output on a 1 x 3 x %d x %d input has shape %s, not N x 1 x H x W or N x H x W depth%s"
             % (a.height, a.width, shape, hint))
    wrapped = module
    if y.dim() == 3 or tuple(y.shape[-2:]) != (a.height, a.width):
        wrapped = make_adapter(module)
        with torch.no_grad():
            y = wrapped(x)
    if not torch.isfinite(y).all():
        sys.exit("wrap_model.py: the output on a zero input is not finite (NaN or inf); the model or its "
                 "export is broken")

    contract = {}
    if extra[CONTRACT_FILE]:
        try:
            contract = json.loads(extra[CONTRACT_FILE])
        except ValueError:
            contract = {}
    contract.update({"format": CONTRACT_FORMAT, "kind": "depth", "pose_encoding": "none"})
    arch = contract.get("architecture") if isinstance(contract.get("architecture"), dict) else {}
    arch["name"] = arch.get("name", a.name) if a.name == "wrapped" else a.name
    contract["architecture"] = arch
    inp = {"width": a.width, "height": a.height, "channels": 3, "layout": ["r", "g", "b"]}
    if mean is not None:
        inp["mean"] = mean
        inp["std"] = std
    else:
        inp["rgb_range"] = [-1.0, 1.0]
    if a.multiple is not None:
        inp["size_multiple"] = a.multiple
    contract["input"] = inp
    contract["output"] = {"kind": a.output}
    depth = contract.get("depth") if isinstance(contract.get("depth"), dict) else {}
    depth.update({"min_m": a.min_depth_m, "max_m": a.max_depth_m})
    if a.output != "metric_depth":
        depth.pop("normalisation", None)
        depth.pop("formula", None)
    contract["depth"] = depth
    contract["wrapped_from"] = file_record(a.model)
    contract.setdefault("training", None)
    wrapped.save(a.out, _extra_files={CONTRACT_FILE: json.dumps(contract, indent=1)})
    model_source_paths.rewrite(a.out)  # no paths of this machine in the file
    print("wrote %s: output %s, input 3x%dx%d%s%s" % (
        a.out, a.output, a.height, a.width,
        ", size multiple %d" % a.multiple if a.multiple else "",
        ", mean/std normalisation" if a.mean is not None else ", RGB in [-1, 1]"))


if __name__ == "__main__":
    main()

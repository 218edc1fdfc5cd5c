#!/usr/bin/env python3
"""Contact sheet of a dataset folder (docs/DATASET.md): every frame's RGB with its depth below it,
small, in a grid, as one PNG (256 colours, so that it stays small enough for the docs).

Usage: scripts/dataset_contact_sheet.py DATASET OUT.png [--columns 10] [--thumb 96] [--max-depth-m 10]

Depth (16-bit PNG, millimetres, 0 = invalid) is coloured dark blue (0.5 m) through green and yellow to
light yellow (--max-depth-m) on a log scale; invalid pixels are black. Needs numpy and PIL (python3-numpy, python3-pil).
"""
import argparse
import csv
import os
import sys

import numpy as np
from PIL import Image


# Near to far: dark blue, blue, green, yellow, light yellow (log depth from 0.5 m to the maximum).
STOPS = np.array([[20, 20, 90], [30, 90, 200], [40, 170, 110], [230, 210, 50], [255, 250, 200]], dtype=np.float32)


def colour_depth(depth_m, max_depth_m):
    valid = depth_m > 0
    t = np.log(np.clip(depth_m, 0.5, max_depth_m) / 0.5) / np.log(max_depth_m / 0.5)
    x = t * (len(STOPS) - 1)
    k = np.clip(np.floor(x).astype(int), 0, len(STOPS) - 2)
    f = (x - k)[..., None]
    rgb = STOPS[k] * (1 - f) + STOPS[k + 1] * f
    rgb[~valid] = 0
    return rgb.astype(np.uint8)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("dataset")
    ap.add_argument("out")
    ap.add_argument("--columns", type=int, default=10)
    ap.add_argument("--thumb", type=int, default=96, help="thumbnail width in pixels")
    ap.add_argument("--max-depth-m", type=float, default=10.0)
    a = ap.parse_args()
    frames = os.path.join(a.dataset, "frames.csv")
    if not os.path.isfile(frames):
        print("dataset_contact_sheet: %s has no frames.csv" % a.dataset, file=sys.stderr)
        return 2
    with open(frames, newline="") as f:
        ids = [int(r["id"]) for r in csv.DictReader(f)]
    if not ids:
        print("dataset_contact_sheet: %s has no frames" % a.dataset, file=sys.stderr)
        return 2
    cells = []
    for i in ids:
        rgb = Image.open(os.path.join(a.dataset, "rgb", "%06d.png" % i)).convert("RGB")
        w = a.thumb
        h = max(1, round(rgb.height * w / rgb.width))
        mm = np.asarray(Image.open(os.path.join(a.dataset, "depth", "%06d.png" % i)), dtype=np.float32)
        depth = Image.fromarray(colour_depth(mm / 1000.0, a.max_depth_m))
        cells.append((rgb.resize((w, h), Image.LANCZOS), depth.resize((w, h), Image.NEAREST)))
    w, h = cells[0][0].size
    cols = min(a.columns, len(cells))
    rows = (len(cells) + cols - 1) // cols
    sheet = Image.new("RGB", (cols * (w + 2), rows * (2 * h + 4)), (255, 255, 255))
    for k, (rgb, depth) in enumerate(cells):
        x, y = (k % cols) * (w + 2), (k // cols) * (2 * h + 4)
        sheet.paste(rgb, (x, y))
        sheet.paste(depth, (x, y + h))
    sheet.quantize(colors=256, method=Image.MEDIANCUT).save(a.out, optimize=True)
    print("wrote %s (%d frames)" % (a.out, len(cells)))
    return 0


if __name__ == "__main__":
    sys.exit(main())

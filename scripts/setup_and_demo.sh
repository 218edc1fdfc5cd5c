#!/bin/bash
# The README's first command: installs the Debian packages (unattended), builds Release in build/,
# then runs the main job: a short synthetic sequence bag (camera, IMU, tf, ground-truth depth) is
# generated (a hand-held camera that looks down and rolls: poses the interiornet-trained models
# rarely saw) and replayed through the nodelet's per-frame pipeline with the pose from the simulated
# IMU, for the shipped CPP + PDA model and the RGB-only model side by side; the comparison table is
# printed and the report and plot are written to DEMO_DIR (default: demo_out/).
set -euo pipefail
# shellcheck source=scripts/build_paths.sh
source "$(dirname "${BASH_SOURCE[0]}")/build_paths.sh"
ROOT="$PADEPTH_ROOT"
export BUILD_DIR DEVEL_DIR
DEMO_DIR="${DEMO_DIR:-$ROOT/demo_out}"
export PATH="/usr/bin:$PATH"
# One LibTorch thread per process is fastest on a small shared machine (see docs/PERFORMANCE.md).
export OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-PASSIVE}"

"$ROOT/scripts/install_deps.sh"
"$ROOT/scripts/build.sh"
PADEPTH="$PADEPTH_BIN"
mkdir -p "$DEMO_DIR"

echo
echo "== 1/2: a 20 s hand-held synthetic sequence at 15 Hz (scannet preset, seed 7) =="
"$PADEPTH" synth-bag --preset scannet --seconds 20 --rate 15 --seed 7 --out "$DEMO_DIR/demo.bag"

echo
echo "== 2/2: replay with the pose from the IMU: CPP + PDA model vs RGB-only model =="
"$PADEPTH" bag-eval --bag "$DEMO_DIR/demo.bag" \
  --model "$ROOT/models/default_cpp_pda.pt" --model "$ROOT/models/default_vanilla.pt" \
  --pose-source imu --report "$DEMO_DIR/report"

echo
echo "report: $DEMO_DIR/report/report.md   metrics: $DEMO_DIR/report/metrics.json"
echo "plot:   $DEMO_DIR/report/breakdown.png"

#!/bin/bash
# Resident-memory soak of the DepthNodelet (issue 5; figures in docs/PERFORMANCE.md; not part of CI):
# the nodelet in its own manager on a live synthetic_camera (launch/synthetic_camera.launch) at
# RATE Hz and WIDTH x HEIGHT, with the IMU pose, for MINUTES minutes, while scripts/soak_monitor.py
# samples the manager's VmRSS, the depth rate and latency, and the nodelet's diagnostics.
#
# Usage: scripts/soak_nodelet.sh [OUT_DIR]   (default build/soak; writes soak.csv, soak.json, launch.log)
# Environment: MINUTES (10), RATE (30), WIDTH (640), HEIGHT (480), MODEL (models/default_cpp_pda.pt),
#   RENDER_THREADS (1, the camera node's renderer), THREADS (num_threads of the nodelet; empty: config/default.yaml's 0 = one per core), BUILD_DIR (build), PORT (11411, its own roscore).
# Needs a built workspace (scripts/build.sh).
set -euo pipefail
# shellcheck source=scripts/build_paths.sh
source "$(dirname "${BASH_SOURCE[0]}")/build_paths.sh"
ROOT="$PADEPTH_ROOT"
OUT="${1:-$BUILD_DIR/soak}"
MINUTES="${MINUTES:-10}"; RATE="${RATE:-30}"; WIDTH="${WIDTH:-640}"; HEIGHT="${HEIGHT:-480}"
MODEL="${MODEL:-$ROOT/models/default_cpp_pda.pt}"; THREADS="${THREADS:-}"; PORT="${PORT:-11411}"
RENDER_THREADS="${RENDER_THREADS:-1}"
export PATH="/usr/bin:$PATH" OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-PASSIVE}"
export ROS_HOSTNAME=localhost ROS_MASTER_URI="http://localhost:$PORT"
[ -f "$DEVEL_DIR/setup.bash" ] || { echo "soak_nodelet: no $DEVEL_DIR/setup.bash; run scripts/build.sh first" >&2; exit 1; }
# shellcheck disable=SC1091
set +u; source "$DEVEL_DIR/setup.bash"; set -u
mkdir -p "$OUT"
SECONDS_TOTAL=$(awk -v m="$MINUTES" 'BEGIN { printf "%d", m * 60 }')
pids=()
cleanup() { for p in "${pids[@]}"; do kill -INT "$p" 2>/dev/null || true; done; sleep 2; for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; }
trap cleanup EXIT
roscore -p "$PORT" > "$OUT/roscore.log" 2>&1 & pids+=($!)
for _ in $(seq 50); do rosparam list > /dev/null 2>&1 && break; sleep 0.2; done
# The camera runs 60 s longer than the watch, so the sequence never ends while measured.
roslaunch pose_aware_depth synthetic_camera.launch rate:="$RATE" width:="$WIDTH" height:="$HEIGHT" \
  seconds:=$((SECONDS_TOTAL + 60)) model:="$MODEL" num_threads:="$THREADS" render_threads:="$RENDER_THREADS" > "$OUT/launch.log" 2>&1 & pids+=($!)
echo "soak_nodelet: ${MINUTES} min at ${RATE} Hz, ${WIDTH}x${HEIGHT}, model $MODEL; samples in $OUT/soak.csv" >&2
/usr/bin/python3 "$ROOT/scripts/soak_monitor.py" --seconds "$SECONDS_TOTAL" --csv "$OUT/soak.csv" --json "$OUT/soak.json"

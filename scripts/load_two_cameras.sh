#!/bin/bash
# Load report of docs/PERFORMANCE.md (not part of CI): two DepthNodelets in one nodelet manager
# (launch/load_two_cameras.launch) on two 30 Hz cameras, each a `padepth synth-bag` bag replayed with
# `rosbag play --loop` (so no rendering takes the cores while measured), for MINUTES minutes, while
# scripts/load_monitor.py measures per camera the depth rate, the latency p50 / p99 and the drops, and
# samples the manager's VmRSS.
#
# Usage: scripts/load_two_cameras.sh [OUT_DIR]   (default build/load; writes load.csv, load.json, logs;
#        the bags cam1.bag, cam2.bag are made there once and reused)
# Environment: MINUTES (10), RATE (30), WIDTH (320), HEIGHT (240), BAG_SECONDS (10, the loop length),
#   MODEL (models/default_cpp_pda.pt), THREADS (1: LibTorch threads, process-wide, shared by both
#   nodelets), PORT (11421, its own roscore), NICE (10: niceness of everything it starts).
# Needs a built workspace (scripts/build.sh).
set -euo pipefail
# shellcheck source=scripts/build_paths.sh
source "$(dirname "${BASH_SOURCE[0]}")/build_paths.sh"
ROOT="$PADEPTH_ROOT"
OUT="${1:-$BUILD_DIR/load}"
MINUTES="${MINUTES:-10}"; RATE="${RATE:-30}"; WIDTH="${WIDTH:-320}"; HEIGHT="${HEIGHT:-240}"
BAG_SECONDS="${BAG_SECONDS:-10}"; MODEL="${MODEL:-$ROOT/models/default_cpp_pda.pt}"
THREADS="${THREADS:-1}"; PORT="${PORT:-11421}"; NICE="${NICE:-10}"
export PATH="/usr/bin:$PATH" OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-PASSIVE}"
export ROS_HOSTNAME=localhost ROS_MASTER_URI="http://localhost:$PORT"
[ -f "$DEVEL_DIR/setup.bash" ] || { echo "load_two_cameras: no $DEVEL_DIR/setup.bash; run scripts/build.sh first" >&2; exit 1; }
# shellcheck disable=SC1091
set +u; source "$DEVEL_DIR/setup.bash"; set -u
mkdir -p "$OUT"
run() { nice -n "$NICE" "$@"; }
for cam in 1 2; do
  bag="$OUT/cam$cam.bag"
  if [ ! -f "$bag" ]; then
    echo "load_two_cameras: making $bag (${BAG_SECONDS} s at ${RATE} Hz, ${WIDTH}x${HEIGHT}, seed $cam)" >&2
    run "$PADEPTH_BIN" synth-bag --seconds "$BAG_SECONDS" --rate "$RATE" --width "$WIDTH" --height "$HEIGHT" \
      --seed "$cam" --threads 1 --quiet --out "$bag.tmp.bag"
    mv "$bag.tmp.bag" "$bag"
  fi
done
SECONDS_TOTAL=$(awk -v m="$MINUTES" 'BEGIN { printf "%d", m * 60 }')
pids=()
cleanup() { for p in "${pids[@]}"; do kill -INT "$p" 2>/dev/null || true; done; sleep 2; for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; }
trap cleanup EXIT
nice -n "$NICE" roscore -p "$PORT" > "$OUT/roscore.log" 2>&1 & pids+=($!)
for _ in $(seq 50); do rosparam list > /dev/null 2>&1 && break; sleep 0.2; done
nice -n "$NICE" roslaunch pose_aware_depth load_two_cameras.launch model:="$MODEL" num_threads:="$THREADS" > "$OUT/launch.log" 2>&1 & pids+=($!)
sleep 5
for cam in 1 2; do
  # Only what the nodelets use (the ground-truth depth stays in the bag), renamed into /camN.
  nice -n "$NICE" rosbag play --loop --quiet "$OUT/cam$cam.bag" \
    /camera/color/image_raw:=/cam$cam/color/image_raw /camera/color/camera_info:=/cam$cam/color/camera_info \
    /imu/data_raw:=/cam$cam/imu __name:=play_cam$cam \
    --topics /camera/color/image_raw /camera/color/camera_info /imu/data_raw /tf_static \
    > "$OUT/play_cam$cam.log" 2>&1 & pids+=($!)
done
echo "load_two_cameras: ${MINUTES} min, two cameras at ${RATE} Hz, ${WIDTH}x${HEIGHT}, model $MODEL, ${THREADS} LibTorch thread(s); samples in $OUT/load.csv" >&2
nice -n "$NICE" /usr/bin/python3 "$ROOT/scripts/load_monitor.py" --seconds "$SECONDS_TOTAL" --csv "$OUT/load.csv" --json "$OUT/load.json"

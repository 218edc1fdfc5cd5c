#!/bin/bash
# The mount-transfer experiment (docs/MOUNT_TRANSFER.md): a robot's own recordings are as pose-biased as
# data gets (one camera, one mount). Fine-tune both shipped parents on a recording at mount A, then
# move the camera to mount B and see which fine-tuned model still gives depth:
#   1. synth-bag --preset robot: TRAIN_ROOMS training bags at mount A (rooms 0 .. TRAIN_ROOMS-1 of
#      --seed), and one test bag at mount A and one at mount B, both in room TRAIN_ROOMS (a room the
#      training never saw; the same room for both mounts, so only the mount differs);
#   2. bag-to-dataset of each training bag (the nodelet's IMU pose prior per frame), merged into one
#      dataset (scripts/merge_datasets.py);
#   3. fine-tune both parents with the README recipe ("Your robot's data": --init PARENT --lr 1e-4
#      --freeze-bn, batch BATCH, --steps steps, the same frames and seed): default_cpp_pda with CPP (mode
#      both, as its parent), default_vanilla RGB-only (mode vanilla);
#   4. bag-eval of the two parents and the two fine-tuned models side by side on each test bag (pose
#      from the simulated IMU, as the nodelet; depth 1-10 m);
#   5. DIR/mount_transfer.json, DIR/report.md (table, targets, sizes, wall times, machine) and
#      DIR/mount_b_breakdown.png (AbsRel per true pitch bin of the four models on mount B).
#
# Usage: scripts/mount_transfer.sh --out DIR [--mount-a H,P] [--mount-b H,P] [--steps N] [--seed S]
#                                  [--threads N]
#   --out DIR       results folder (created); the work (bags, datasets, models, evaluations, logs) goes
#                   to DIR/intermediate/ and is kept (about 0.7 GB at the defaults; delete it when done)
#   --mount-a H,P   the training mount, also tested: camera height above the floor (m, (0.05, 3)) and
#                   pitch (deg, (0, 180), 90 = level). Default 0.45,90: a small ground robot
#   --mount-b H,P   the changed mount. Default 1.2,65: a mast looking down
#   --steps N       fine-tuning steps of each model (default 300)
#   --seed S        rooms, trajectories, IMU noise and the trainings' seed (default 1)
#   --threads N     LibTorch threads of the trainings and evaluations, and render threads (default 2)
# Environment: the sizes TRAIN_ROOMS (2), TRAIN_SECONDS (60, per room), TEST_SECONDS (60), RATE (5 Hz),
# WIDTH, HEIGHT (320, 240), BATCH (8), VAL_EVERY (50); PARENT_CPP, PARENT_VANILLA (models/default_cpp_pda.pt,
# models/default_vanilla.pt); PADEPTH (devel/lib/pose_aware_depth/padepth), NICE (10). An intermediate folder
# records the flags and sizes (config.txt) and refuses other ones.
#
# Resumption: rerun the same command. Every step writes under a temporary name and is skipped once its
# output exists; a training stopped by SIGINT or SIGTERM checkpoints (MODEL.pt.ckpt) and resumes.
# Failure: the script stops at the first failing step, names it and its log, keeps DIR/intermediate and exits 1
# (2 for bad flags). The defaults take about 13 min of CPU: 13 min alone on a 2-core machine, longer when
# it is shared (docs/MOUNT_TRANSFER.md has the figures).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PADEPTH="${PADEPTH:-$ROOT/devel/lib/pose_aware_depth/padepth}"
PY=/usr/bin/python3
export PATH="/usr/bin:$PATH"

usage() { sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed '$d' | sed 's/^# \{0,1\}//'; }
bad() { echo "mount_transfer: $*" >&2; exit 2; }
OUT=""; MOUNT_A="0.45,90"; MOUNT_B="1.2,65"; STEPS=300; SEED=1; THREADS=2
while [ $# -gt 0 ]; do
  case "$1" in
    --out) OUT="${2:?--out needs a folder}"; shift ;;
    --mount-a) MOUNT_A="${2:?--mount-a needs H,P}"; shift ;;
    --mount-b) MOUNT_B="${2:?--mount-b needs H,P}"; shift ;;
    --steps) STEPS="${2:?--steps needs a number}"; shift ;;
    --seed) SEED="${2:?--seed needs a number}"; shift ;;
    --threads) THREADS="${2:?--threads needs a number}"; shift ;;
    -h|--help) usage; exit 0 ;;
    *) bad "unknown argument '$1' (see --help)" ;;
  esac
  shift
done
[ -n "$OUT" ] || bad "--out DIR is required (see --help)"
positive() { case "$2" in ''|*[!0-9]*|0) bad "$1 must be a positive integer, got '$2'" ;; esac; }
positive --steps "$STEPS"; positive --threads "$THREADS"
case "$SEED" in ''|*[!0-9]*) bad "--seed must be an integer >= 0, got '$SEED'" ;; esac
# H,P -> "H P"; the bounds themselves are synth-bag's (checked below, before any work).
mount_words() {
  local flag="$1" v="$2"
  [[ "$v" =~ ^[0-9]*\.?[0-9]+,[0-9]*\.?[0-9]+$ ]] || bad "$flag '$v': expected HEIGHT_M,PITCH_DEG, e.g. 1.2,65"
  echo "${v%,*} ${v#*,}"
}
read -r HA PA <<< "$(mount_words --mount-a "$MOUNT_A")"
read -r HB PB <<< "$(mount_words --mount-b "$MOUNT_B")"

TRAIN_ROOMS="${TRAIN_ROOMS:-2}"; TRAIN_SECONDS="${TRAIN_SECONDS:-60}"; TEST_SECONDS="${TEST_SECONDS:-60}"
RATE="${RATE:-5}"; WIDTH="${WIDTH:-320}"; HEIGHT="${HEIGHT:-240}"; BATCH="${BATCH:-8}"; VAL_EVERY="${VAL_EVERY:-50}"
PARENT_CPP="${PARENT_CPP:-$ROOT/models/default_cpp_pda.pt}"; PARENT_VANILLA="${PARENT_VANILLA:-$ROOT/models/default_vanilla.pt}"
NICE="${NICE:-10}"
positive TRAIN_ROOMS "$TRAIN_ROOMS"; positive BATCH "$BATCH"; positive VAL_EVERY "$VAL_EVERY"
[ -x "$PADEPTH" ] || { echo "mount_transfer: no padepth at $PADEPTH (build first: scripts/build.sh, or set PADEPTH)" >&2; exit 1; }
for m in "$PARENT_CPP" "$PARENT_VANILLA"; do [ -f "$m" ] || bad "no parent model $m"; done
# Mount bounds: ask synth-bag itself (exit 2 with the bound), so the script and the tool never disagree.
for m in "$HA $PA" "$HB $PB"; do
  read -r h p <<< "$m"
  msg="$("$PADEPTH" synth-bag --preset robot --mount-height-m "$h" --mount-pitch-deg "$p" --seconds 0 --out /dev/null 2>&1)" \
    || case "$msg" in *mount*) bad "$msg" ;; esac
done

OUT="$(realpath -m "$OUT")"; WORK="$OUT/intermediate"
LOGS="$WORK/logs"; RUN="$WORK/run"; DRY=0
mkdir -p "$WORK/bags" "$WORK/data" "$WORK/models" "$WORK/evals" "$LOGS" "$RUN"
# shellcheck source=scripts/long_run_jobs.sh
source "$ROOT/scripts/long_run_jobs.sh"
exec 9> "$WORK/.lock"
flock -n 9 || { echo "mount_transfer: another run holds $WORK/.lock" >&2; exit 1; }
rm -f "$RUN"/*.pid
config_text() {
  local v
  for v in HA PA HB PB STEPS SEED TRAIN_ROOMS TRAIN_SECONDS TEST_SECONDS RATE WIDTH HEIGHT BATCH VAL_EVERY; do
    printf '%s=%s\n' "$v" "${!v}"
  done
  printf 'PARENT_CPP=%s\nPARENT_VANILLA=%s\n' "$(sha256sum < "$PARENT_CPP" | cut -c1-16)" \
    "$(sha256sum < "$PARENT_VANILLA" | cut -c1-16)"
}
jobs_check_config "$WORK" mount_transfer --out
# The progress log also records the machine's load (the run may share its cores with other work).
say() {
  echo "[mount_transfer $(date +%H:%M:%S)] $*" >&2
  echo "$(date -u +%FT%TZ) load $(cut -d' ' -f1 /proc/loadavg 2>/dev/null || echo ?) $*" >> "$LOGS/progress.log"
}
jobs_trap_stop

# step NAME OUTPUT CMD...: skipped when OUTPUT exists; else CMD runs niced (its log: LOGS/NAME.log) and
# its wall time is recorded. CMD writes OUTPUT.tmp* and the step renames it, so nothing half-done looks
# finished. A failure names the step and its log and ends the script with the intermediate folder kept.
step() {
  local name="$1" output="$2" t0 rc=0 log; shift 2
  [ -e "$output" ] && return 0
  log="$(logfile "${name// /_}")"
  say "$name"
  t0=$(date +%s)
  run "$@" >> "$log" 2>&1 || rc=$?
  if [ "$STOP" = 1 ]; then say "stopped during '$name'; run the same command again to continue"; exit 130; fi
  if [ "$rc" != 0 ]; then
    say "step '$name' FAILED (exit $rc); log: $log; the intermediate folder $WORK is kept for inspection"
    tail -n 15 "$log" >&2 || true
    exit 1
  fi
  printf '%s\t%s\n' "$name" "$(( $(date +%s) - t0 ))" >> "$LOGS/times.txt"
}
finish() {  # OUTPUT: the step's temporary output becomes the output
  [ -e "$1.tmp" ] && mv "$1.tmp" "$1"
  return 0
}

# ---- 1. bags ----------------------------------------------------------------------------------------
bag() {  # name scene seconds height pitch
  local out="$WORK/bags/$1.bag"
  step "synth-bag $1" "$out" "$PADEPTH" synth-bag --preset robot --mount-height-m "$4" --mount-pitch-deg "$5" \
    --seed "$SEED" --scene "$2" --seconds "$3" --rate "$RATE" --width "$WIDTH" --height "$HEIGHT" \
    --threads "$THREADS" --quiet --out "$out.tmp"
  finish "$out"
}
for ((r = 0; r < TRAIN_ROOMS; r++)); do bag "train_a_room$r" "$r" "$TRAIN_SECONDS" "$HA" "$PA"; done
bag test_a "$TRAIN_ROOMS" "$TEST_SECONDS" "$HA" "$PA"
bag test_b "$TRAIN_ROOMS" "$TEST_SECONDS" "$HB" "$PB"

# ---- 2. the training dataset --------------------------------------------------------------------------
DATASETS=()
for ((r = 0; r < TRAIN_ROOMS; r++)); do
  d="$WORK/data/train_a_room$r"
  step "bag-to-dataset room$r" "$d" "$PADEPTH" bag-to-dataset --bag "$WORK/bags/train_a_room$r.bag" --out "$d.tmp" \
    --overwrite --scene-id "$r" --val-fraction 0.15 --test-fraction 0 --quiet
  finish "$d"
  DATASETS+=("$d")
done
DATA="$WORK/data/train_a"
step "merge datasets" "$DATA" "$PY" "$ROOT/scripts/merge_datasets.py" --out "$DATA.tmp" --splits train,val "${DATASETS[@]}"
finish "$DATA"

# ---- 3. fine-tuning ---------------------------------------------------------------------------------
cp -n "$PARENT_CPP" "$WORK/models/parent_cpp_pda.pt"
cp -n "$PARENT_VANILLA" "$WORK/models/parent_vanilla.pt"
finetune() {  # name mode parent
  local out="$WORK/models/$1.pt" resume=()
  [ -f "$out.ckpt" ] && resume=(--resume)
  step "fine-tune $1" "$out.done" "$PADEPTH" train --data "$DATA" --train-list splits/train.txt \
    --val-list splits/val.txt --mode "$2" --init "$WORK/models/$3.pt" --lr 1e-4 --freeze-bn --batch "$BATCH" \
    --epochs 100000 --max-steps "$STEPS" --val-every "$VAL_EVERY" --threads "$THREADS" --workers 1 \
    --seed "$SEED" --quiet --out "$out" "${resume[@]}"
  touch "$out.done"
}
finetune finetuned_cpp_pda both parent_cpp_pda
finetune finetuned_vanilla vanilla parent_vanilla

# ---- 4. evaluations ---------------------------------------------------------------------------------
for mount in a b; do
  e="$WORK/evals/test_$mount"
  step "bag-eval test_$mount" "$e" "$PADEPTH" bag-eval --bag "$WORK/bags/test_$mount.bag" \
    --model "$WORK/models/parent_cpp_pda.pt" --model "$WORK/models/parent_vanilla.pt" \
    --model "$WORK/models/finetuned_cpp_pda.pt" --model "$WORK/models/finetuned_vanilla.pt" \
    --threads "$THREADS" --quiet --report "$e.tmp"
  finish "$e"
done

# ---- 5. the results ---------------------------------------------------------------------------------
# Always rewritten (cheap), so a rerun reflects the intermediate folder as it is.
say "report"
run "$PY" "$ROOT/scripts/mount_transfer_report.py" --work "$WORK" --out "$OUT" > "$LOGS/report.log" 2>&1 || {
  say "step 'report' FAILED; log: $LOGS/report.log; the intermediate folder $WORK is kept for inspection"
  cat "$LOGS/report.log" >&2
  exit 1
}
cat "$LOGS/report.log"
say "done: $OUT/mount_transfer.json, $OUT/report.md, $OUT/mount_b_breakdown.png"

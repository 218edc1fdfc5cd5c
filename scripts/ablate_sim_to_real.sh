#!/bin/bash
# The effect of each sim-to-real measure on the synthetic tests, on a short budget: the robot recipe
# (scripts/train_robot_models.sh: CPP + PDA, unet_lite base 16, 160x120, depth 0.25-10 m log, cosine decay
# after a warm-up) trained four times, with the two measures switched on and off:
#   none          training data rendered with synth's defaults (today's look), no photometric augmentation
#   photometric   the same data, --photometric all
#   realism       data rendered with --realism all, no photometric augmentation
#   both          --realism all data and --photometric all (the shipped models' recipe, shorter)
# Each model is scored on the robot models' Natural and Uniform test sets (synth's defaults, seeds 23
# and 24) over 1-10 m and 0.25-1 m; scripts/sim_to_real_ablation_report.py writes the table.
#
# Usage: scripts/ablate_sim_to_real.sh [--work DIR] [--robot-work DIR] [--jobs N] [--results FILE]
#                                      [--collect-only] [--dry-run]
#   --work DIR        ablation work folder (default build_ablation/, outside git)
#   --robot-work DIR  the robot training's work folder (default build_robot/): its --realism all training
#                     data and its test sets are used as they are (run train_robot_models.sh first, or at
#                     least until it has rendered them); the defaults-look training data is rendered here
#                     with the same preset, count and seed
#   --jobs N          trainings side by side, one thread each (default 2)
#   --results FILE    markdown written at the end (default docs/SIM_TO_REAL_ABLATION.md)
#   --collect-only    only rewrite the markdown from what the work folder holds
#   --dry-run         print the commands, run nothing
# Environment: PADEPTH (default devel/lib/pose_aware_depth/padepth), NICE (default 19), STEPS (default
# 1000 per model), VAL_EVERY (default 250), ARCH (default unet_lite, as the robot models), WARMUP (default
# 300 steps, as the robot models; below STEPS). Resumable like the robot training: run it again; a training
# without MODEL.pt.done resumes from its checkpoint, evaluations whose JSON exists are skipped; SIGINT /
# SIGTERM checkpoints the running trainings.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PADEPTH="${PADEPTH:-$ROOT/devel/lib/pose_aware_depth/padepth}"
PY=/usr/bin/python3
export PATH="/usr/bin:$PATH"
export OMP_WAIT_POLICY=PASSIVE

WORK="$ROOT/build_ablation"; ROBOT_WORK="$ROOT/build_robot"; JOBS=2
RESULTS="$ROOT/docs/SIM_TO_REAL_ABLATION.md"; COLLECT_ONLY=0; DRY=0
while [ $# -gt 0 ]; do
  case "$1" in
    --work) WORK="${2:?--work needs a folder}"; shift ;;
    --robot-work) ROBOT_WORK="${2:?--robot-work needs a folder}"; shift ;;
    --jobs) JOBS="${2:?--jobs needs a number}"; shift ;;
    --results) RESULTS="${2:?--results needs a file}"; shift ;;
    --collect-only) COLLECT_ONLY=1 ;;
    --dry-run) DRY=1 ;;
    -h|--help) sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed '$d' | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "ablate_sim_to_real: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
  shift
done
case "$JOBS" in ''|*[!0-9]*|0) echo "ablate_sim_to_real: --jobs must be a positive integer" >&2; exit 2 ;; esac
NICE="${NICE:-19}"; STEPS="${STEPS:-1000}"; VAL_EVERY="${VAL_EVERY:-250}"; ARCH="${ARCH:-unet_lite}"; WARMUP="${WARMUP:-300}"
case "$STEPS$VAL_EVERY$WARMUP" in *[!0-9]*) echo "ablate_sim_to_real: STEPS, VAL_EVERY and WARMUP must be whole numbers" >&2; exit 2 ;; esac

WORK="$(realpath -m "$WORK")"; ROBOT_WORK="$(realpath -m "$ROBOT_WORK")"
MODELS="$WORK/models"; LOGS="$WORK/logs"; EVALS="$WORK/evals"
DATA_REAL="$ROBOT_WORK/data/natural"; DATA_PLAIN="$WORK/data/natural_defaults"
TEST_NAT="$ROBOT_WORK/data/natural_test"; TEST_UNI="$ROBOT_WORK/data/uniform_test"
collect() {
  [ "$DRY" = 1 ] && return 0
  "$PY" "$ROOT/scripts/sim_to_real_ablation_report.py" --work "$WORK" --robot-work "$ROBOT_WORK" \
    --out "$RESULTS" || echo "ablate_sim_to_real: report FAILED" >&2
}
if [ "$COLLECT_ONLY" = 1 ]; then collect; exit 0; fi
say() { echo "[ablate_sim_to_real $(date +%H:%M:%S)] $*" >&2; }

# The robot training's config says how its training data was rendered; the defaults-look copy must
# match it in everything but the realism options.
cfg="$ROBOT_WORK/config.txt"
if [ "$DRY" = 0 ]; then
  for f in "$cfg" "$DATA_REAL/frames.csv" "$TEST_NAT/frames.csv" "$TEST_UNI/frames.csv"; do
    [ -f "$f" ] || { echo "ablate_sim_to_real: $f is missing: run scripts/train_robot_models.sh until it has rendered its data (or pass --robot-work)" >&2; exit 1; }
  done
  [ -x "$PADEPTH" ] || { echo "ablate_sim_to_real: no padepth at $PADEPTH (build first: scripts/build.sh)" >&2; exit 1; }
  mkdir -p "$WORK/data" "$MODELS" "$LOGS" "$EVALS" "$WORK/run"; rm -f "$WORK/run"/*.pid
  exec 9> "$WORK/.lock"
  flock -n 9 || { echo "ablate_sim_to_real: another run holds $WORK/.lock" >&2; exit 1; }
  printf 'STEPS=%s\nVAL_EVERY=%s\nARCH=%s\nWARMUP=%s\n' "$STEPS" "$VAL_EVERY" "$ARCH" "$WARMUP" > "$WORK/config.txt.new"
  if [ -f "$WORK/config.txt" ] && ! diff -q "$WORK/config.txt" "$WORK/config.txt.new" > /dev/null; then
    echo "ablate_sim_to_real: $WORK was made with other sizes:" >&2; diff "$WORK/config.txt" "$WORK/config.txt.new" >&2 || true
    rm -f "$WORK/config.txt.new"; exit 2
  fi
  mv "$WORK/config.txt.new" "$WORK/config.txt"
  N_NATURAL="$(sed -n 's/^N_NATURAL=//p' "$cfg")"
else
  N_NATURAL=4000
fi

RUN="$WORK/run"
# shellcheck source=scripts/long_run_jobs.sh
source "$ROOT/scripts/long_run_jobs.sh"
jobs_trap_stop

# Same preset, count and seed as the robot training data (train_robot_models.sh: interiornet, seed 21).
if [ "$DRY" = 1 ] || [ ! -f "$DATA_PLAIN/frames.csv" ]; then
  say "render the defaults-look training data ($N_NATURAL frames, seed 21) -> $DATA_PLAIN"
  [ "$DRY" = 1 ] || rm -rf "$DATA_PLAIN.tmp"
  run "$PADEPTH" synth --preset interiornet --count "$N_NATURAL" --seed 21 --threads 2 --quiet --out "$DATA_PLAIN.tmp"
  [ "$DRY" = 1 ] || mv "$DATA_PLAIN.tmp" "$DATA_PLAIN"
fi

variant() {  # name data photometric(on|off)
  local name="$1" data="$2" photo="$3" out="$MODELS/$1.pt" resume=() extra=() ts range tag js
  [ "$photo" = on ] && extra=(--photometric all)
  if [ ! -f "$out.done" ]; then
    [ -f "$out.ckpt" ] && resume=(--resume)
    [ "$DRY" = 1 ] || say "train $name ($STEPS steps)${resume:+, resuming}"
    run "$PADEPTH" train --data "$data" --train-list splits/train.txt --val-list splits/val.txt \
      --mode both --arch "$ARCH" --base 16 --poolings 3 --width 160 --height 120 --epochs 100000 \
      --max-steps "$STEPS" --lr-steps "$STEPS" --val-every "$VAL_EVERY" --batch 8 \
      --depth-range 0.25,10 --depth-normalisation log --lr-schedule cosine --warmup-steps "$WARMUP" --lr 1e-3 \
      --lr-min-factor 0.01 "${extra[@]}" --threads 1 --workers 1 --seed 1 --out "$out" "${resume[@]}" \
      >> "$(logfile "$name")" 2>&1 || return $?
    [ "$DRY" = 1 ] || touch "$out.done"
  fi
  for ts in natural uniform; do
    for range in 1,10 0.25,1; do
      tag="range_${range/,/_}"; js="$EVALS/$name--${ts}_test--$tag.json"
      [ -f "$js" ] && [ "$DRY" = 0 ] && continue
      if [ "$ts" = natural ]; then data="$TEST_NAT"; else data="$TEST_UNI"; fi
      run "$PADEPTH" eval --model "$out" --data "$data" --list splits/all.txt --depth-range "$range" \
        --threads 1 --batch 8 --quiet --json "$js.tmp" >> "$(logfile eval)" 2>&1 || return $?
      [ "$DRY" = 1 ] || mv "$js.tmp" "$js"
    done
  done
}

VARIANTS=("none $DATA_PLAIN off" "photometric $DATA_PLAIN on" "realism $DATA_REAL off" "both $DATA_REAL on")
if [ "$DRY" = 1 ]; then
  # shellcheck disable=SC2086
  for v in "${VARIANTS[@]}"; do echo "  variant $v"; variant $v; done
  exit 0
fi
say "start: ${#VARIANTS[@]} variants, $STEPS steps each, $JOBS side by side, nice $NICE"
rc=0
for v in "${VARIANTS[@]}"; do
  [ "$STOP" = 1 ] && break
  while [ "$(jobs -rp | wc -l)" -ge "$JOBS" ]; do wait -n || rc=1; done
  [ "$STOP" = 1 ] && break   # a stop while waiting for a free slot
  # shellcheck disable=SC2086
  ( trap '' INT TERM; variant $v ) &
done
while [ "$(jobs -rp | wc -l)" -gt 0 ]; do wait -n || rc=1; done
collect
if [ "$STOP" = 1 ]; then say "stopped; run the same command again to continue"; exit 130; fi
[ "$rc" = 0 ] && say "all done" || say "a variant failed (see $LOGS/)"
exit "$rc"

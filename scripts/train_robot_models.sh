#!/bin/bash
# Trains the robot models with the sim-to-real recipe (docs/TRAINING.md), resumable across any number
# of interruptions, and writes their interim figures into docs/ROBOT_TRAINING.md as it goes:
#   default_cpp_pda   UNet (unet_lite: the cheaper decoder) base 16, 3 poolings, 160x120, mode both
#                     (CPP + PDA): the fast model
#   default_vanilla   the same, RGB only (mode vanilla), the same recipe, for A/B
#   quality_cpp_pda   default_cpp_pda's weights at a larger input (QUALITY_W x QUALITY_H, make_models.py
#                     --weights-from), fine-tuned there on Natural + Uniform, mode both, in two cosine
#                     cycles: quality_cpp_pda.stage1 (STEPS_QUALITY steps with stage 2's schedule), then
#                     quality_cpp_pda from its weights (STEPS_QUALITY2 steps from QUALITY2_LR)
#   pose_regressor    posenet base 16, 160x120, on Natural + Uniform poses (train-pose --pda)
# Data: padepth synth --realism all (every generator realism option) in procedural rooms, or rooms
# furnished with catalogue models (SCENES=furniture), or both merged (SCENES=both; docs/FURNISHED_ROOMS.md).
# Recipe of the depth models, in
# two stages, each the best weights by validation:
#   stage 1 (MODEL.stage1.pt): from scratch on Natural train (selected by Natural val), cosine decay
#     from 1e-3 over STAGE1_HORIZON steps after a 300-step warm-up, stopped after STAGE1_STEPS;
#   stage 2 (MODEL.pt): from stage 1's weights on Natural + Uniform train (scripts/merge_datasets.py;
#     selected by Natural + Uniform val), cosine decay from STAGE2_LR to STAGE2_LR x
#     STAGE2_LR_MIN_FACTOR over STAGE2_STEPS after a STAGE2_WARMUP-step warm-up, 16 frames per step;
#     the PDA models with PDA_SCHEME (replace: each frame once, warped with probability 0.5, so they see
#     as many distinct frames as the RGB-only model; joint: 8 frames as original + warped view).
# Robot cameras take any pose, so the robot models see Uniform poses in training (the paper
# reproduction, scripts/reproduce_paper.sh, trains on Natural only, as the paper). Both stages: depth
# [0.25, 10] m, log normalisation; photometric augmentation (all operations); Adam betas (0.5, 0.999);
# 16 inputs per step (stage 1: CPP + PDA 8 frames in PDA's joint scheme, RGB-only 16 frames; stage 2
# and the quality model: 16 frames, PDA_SCHEME); LibTorch threads per training: --threads (default 1).
#
# Usage: scripts/train_robot_models.sh [--work DIR] [--jobs N] [--threads N] [--results FILE]
#                                      [--collect-only] [--dry-run]
#   --work DIR      work folder (default build_robot/, outside git; datasets, models, logs, evals)
#   --jobs N        trainings side by side (default 2)
#   --threads N     LibTorch threads of each training and evaluation (default 1; e.g. --jobs 1
#                   --threads 2 when one training is left on two cores). Not part of the recipe: a
#                   training may resume with another count
#   --results FILE  markdown written as it goes (default docs/ROBOT_TRAINING.md)
#   --collect-only  only rewrite the markdown from what the work folder holds
#   --dry-run       print the plan and the commands, run nothing
# Environment: PADEPTH (default devel/lib/pose_aware_depth/padepth), NICE (default 19), and the sizes
# below (STAGE1_*, STAGE2_*, STEPS_QUALITY, STEPS_QUALITY2, QUALITY2_LR, STEPS_POSE, QUALITY_W, QUALITY_H, ARCH, N_NATURAL,
# N_UNIFORM, VAL_EVERY, SYNTH_FLAGS, PDA_SCHEME, SCENES, FURNITURE_SYNTH_FLAGS): a work folder records them
# (config.txt) and refuses other ones.
# SCENES=procedural (default) | furniture | both: the rooms of the training data. furniture renders
# Natural and Uniform in furnished rooms (padepth synth --scenes furniture FURNITURE_SYNTH_FLAGS; the
# procedural realism flags do not apply there); both trains on the procedural and the furnished sets
# merged. With furniture or both, every depth model is also evaluated on furnished Natural and Uniform
# test sets (seeds 23 and 24), and the interim figure is taken on the furnished Uniform test as well.
#
# Resumption: run the same command again. Datasets are kept, a training without MODEL.pt.done resumes
# from MODEL.pt.ckpt (written after every epoch and on SIGINT / SIGTERM), evaluations whose JSON exists
# are skipped. SIGINT or SIGTERM to the script checkpoints the running trainings (exit 130). A lock
# keeps two runs off one work folder. To run it detached:
#   setsid nohup nice -n 19 scripts/train_robot_models.sh > build_robot/run.log 2>&1 &
#
# While trainings run, every MONITOR_S seconds (default 900) the script scores each model's current
# best weights (MODEL.pt, rewritten at every better validation) on the Uniform test set over 1-10 m and
# rewrites the results markdown (scripts/robot_training_report.py): validation curves, interim and
# final test figures. Final evaluations per depth model: Natural and Uniform tests over 1-10 m (the
# issue's targets), 0.25-1 m (near range) and 0.25-10 m (the model's range).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PADEPTH="${PADEPTH:-$ROOT/devel/lib/pose_aware_depth/padepth}"
PY=/usr/bin/python3
export PATH="/usr/bin:$PATH"
export OMP_WAIT_POLICY=PASSIVE   # single-thread trainings side by side, no OpenMP spin-waiting

WORK="$ROOT/build_robot"; JOBS=2; THREADS=1; RESULTS="$ROOT/docs/ROBOT_TRAINING.md"; COLLECT_ONLY=0; DRY=0
while [ $# -gt 0 ]; do
  case "$1" in
    --work) WORK="${2:?--work needs a folder}"; shift ;;
    --jobs) JOBS="${2:?--jobs needs a number}"; shift ;;
    --threads) THREADS="${2:?--threads needs a number}"; shift ;;
    --results) RESULTS="${2:?--results needs a file}"; shift ;;
    --collect-only) COLLECT_ONLY=1 ;;
    --dry-run) DRY=1 ;;
    -h|--help) sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed '$d' | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "train_robot_models: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
  shift
done
case "$JOBS" in ''|*[!0-9]*|0) echo "train_robot_models: --jobs must be a positive integer" >&2; exit 2 ;; esac
case "$THREADS" in ''|*[!0-9]*|0) echo "train_robot_models: --threads must be a positive integer" >&2; exit 2 ;; esac

# ---- configuration ----------------------------------------------------------------------------------
NICE="${NICE:-19}"
MONITOR_S="${MONITOR_S:-900}"
# About 1.8-2.4 s per step at 160x120 (16 inputs) on one core. Stage 1 was planned as one 8000-step
# Natural run; its Uniform figure stopped improving by step 2000-2500 while Natural validation still
# fell (docs/ROBOT_TRAINING.md), so it ends at STAGE1_STEPS with the 8000-step schedule's learning
# rate, and stage 2 adds Uniform poses: ~1.5 + ~1.7 core-hours per model, inside the 12-16 budget.
STAGE1_HORIZON="${STAGE1_HORIZON:-8000}"
STAGE1_STEPS="${STAGE1_STEPS:-2500}"
STAGE2_STEPS="${STAGE2_STEPS:-3000}"
STAGE2_LR="${STAGE2_LR:-5e-4}"; STAGE2_WARMUP="${STAGE2_WARMUP:-100}"; STAGE2_LR_MIN_FACTOR="${STAGE2_LR_MIN_FACTOR:-0.02}"
# PDA's batch scheme in stage 2 and for the quality model (padepth train --pda-scheme): the joint
# scheme's 8 distinct frames per step held the pose-aware model below its RGB-only twin
# (docs/TRAINING.md, "PDA's batch scheme").
PDA_SCHEME="${PDA_SCHEME:-replace}"
STEPS_QUALITY="${STEPS_QUALITY:-1500}"    # ~2.6x the pixels per step, from default_cpp_pda's weights
# The quality model's first cycle ended level with the fast model (Uniform) and below it (Natural) with
# validation still falling (.195, .178, .164 at steps 500, 1000, 1500): a second cycle from its weights.
STEPS_QUALITY2="${STEPS_QUALITY2:-2500}"; QUALITY2_LR="${QUALITY2_LR:-2.5e-4}"
STEPS_POSE="${STEPS_POSE:-4000}"
QUALITY_W="${QUALITY_W:-256}"; QUALITY_H="${QUALITY_H:-192}"
# make_models.py architecture of the depth models: unet_lite's forward takes ~30 % less than unet's on
# one thread at 160 x 120 (the >= 25 Hz target of the fast model; docs/PERFORMANCE.md), and so does a
# training step.
ARCH="${ARCH:-unet_lite}"
N_NATURAL="${N_NATURAL:-4000}"            # interiornet preset, seed 21, 320x240, synth's scene-wise split
N_UNIFORM="${N_UNIFORM:-2400}"            # uniform preset, seed 22
N_TEST="${N_TEST:-600}"                   # each test set: interiornet seed 23, uniform seed 24, defaults
VAL_EVERY="${VAL_EVERY:-500}"
SYNTH_FLAGS="${SYNTH_FLAGS---realism all}"  # generator realism (docs/TRAINING.md); SYNTH_FLAGS= for none
SCENES="${SCENES:-procedural}"              # procedural | furniture | both (the rooms of the training data)
FURNITURE_SYNTH_FLAGS="${FURNITURE_SYNTH_FLAGS-}"  # extra synth flags of the furnished sets, e.g. --furniture-density 1.5
case "$SCENES" in procedural|furniture|both) ;; *) echo "train_robot_models: SCENES must be procedural, furniture or both" >&2; exit 2 ;; esac
WARMUP=300; LR=1e-3; LR_MIN_FACTOR=0.01; SEED=1
RECIPE=(--depth-range 0.25,10 --depth-normalisation log --photometric all --lr-schedule cosine)
STAGE1_LR=(--warmup-steps "$WARMUP" --lr "$LR" --lr-min-factor "$LR_MIN_FACTOR")
STAGE2_LR_FLAGS=(--warmup-steps "$STAGE2_WARMUP" --lr "$STAGE2_LR" --lr-min-factor "$STAGE2_LR_MIN_FACTOR")
config_text() {
  local v
  for v in STAGE1_HORIZON STAGE1_STEPS STAGE2_STEPS STAGE2_LR STAGE2_WARMUP STAGE2_LR_MIN_FACTOR STEPS_QUALITY \
           STEPS_POSE QUALITY_W QUALITY_H ARCH N_NATURAL N_UNIFORM N_TEST VAL_EVERY SYNTH_FLAGS WARMUP LR \
           LR_MIN_FACTOR SEED PDA_SCHEME STEPS_QUALITY2 QUALITY2_LR; do
    printf '%s=%s\n' "$v" "${!v}"
  done
  # Only furnished runs name their rooms, so that procedural work folders keep their config.txt.
  if [ "$SCENES" != procedural ]; then
    printf 'SCENES=%s\nFURNITURE_SYNTH_FLAGS=%s\n' "$SCENES" "$FURNITURE_SYNTH_FLAGS"
  fi
}

WORK="$(realpath -m "$WORK")"
DATA_NAT="$WORK/data/natural"; DATA_UNI="$WORK/data/uniform"   # training data (realism on)
DATA_NAT_F="$WORK/data/natural_furniture"; DATA_UNI_F="$WORK/data/uniform_furniture"  # furnished rooms
case "$SCENES" in
  furniture) DATA_NAT_TRAIN="$DATA_NAT_F"; DATA_UNI_TRAIN="$DATA_UNI_F" ;;
  both) DATA_NAT_TRAIN="$WORK/data/natural_both"; DATA_UNI_TRAIN="$WORK/data/uniform_both" ;;
  *) DATA_NAT_TRAIN="$DATA_NAT"; DATA_UNI_TRAIN="$DATA_UNI" ;;
esac
DATA_BOTH="$WORK/data/natural_uniform"                          # the two merged (stage 2, pose regressor)
TEST_NAT="$WORK/data/natural_test"; TEST_UNI="$WORK/data/uniform_test"  # test sets: synth's defaults
TEST_NAT_F="$WORK/data/natural_furniture_test"; TEST_UNI_F="$WORK/data/uniform_furniture_test"
MODELS="$WORK/models"; LOGS="$WORK/logs"; EVALS="$WORK/evals"; RUN="$WORK/run"
say() { echo "[train_robot_models $(date +%H:%M:%S)] $*" >&2; [ "$DRY" = 1 ] || echo "$(date -u +%FT%TZ) $*" >> "$LOGS/progress.log"; }
collect() {
  [ "$DRY" = 1 ] && return 0
  "$PY" "$ROOT/scripts/robot_training_report.py" --work "$WORK" --out "$RESULTS" >> "$LOGS/collect.log" 2>&1 \
    || say "report FAILED (see $LOGS/collect.log)"
}
# shellcheck source=scripts/long_run_jobs.sh
source "$ROOT/scripts/long_run_jobs.sh"

# A dry run leaves no work folder behind (a later real run would take it for one begun).
if [ "$DRY" = 0 ]; then
  mkdir -p "$WORK/data" "$MODELS" "$LOGS" "$EVALS" "$RUN"
  exec 9> "$WORK/.lock"
  flock -n 9 || { echo "train_robot_models: another run holds $WORK/.lock" >&2; exit 1; }
  rm -f "$RUN"/*.pid
  jobs_check_config "$WORK" train_robot_models --work
  [ -x "$PADEPTH" ] || { echo "train_robot_models: no padepth at $PADEPTH (build first: scripts/build.sh)" >&2; exit 1; }
fi
if [ "$COLLECT_ONLY" = 1 ]; then collect; exit 0; fi

# ---- stopping (scripts/long_run_jobs.sh) -------------------------------------------------------------
declare -A PIDS=()
jobs_trap_stop

# ---- data -------------------------------------------------------------------------------------------
make_data() {  # dir preset count seed [synth flags...]
  local dir="$1" preset="$2" count="$3" seed="$4"; shift 4
  [ -f "$dir/frames.csv" ] && [ "$DRY" = 0 ] && return 0
  say "render $preset: $count frames (seed $seed${*:+, $*}) -> $dir"
  [ "$DRY" = 1 ] || rm -rf "$dir.tmp"
  run "$PADEPTH" synth --preset "$preset" --count "$count" --seed "$seed" --threads 2 --quiet \
    --out "$dir.tmp" --preview "$WORK/data/preview_$(basename "$dir").png" "$@" || exit 130
  if [ "$DRY" = 0 ]; then
    # Every frame of the folder, for the test sets (frames.csv: id in the first column, one header row).
    tail -n +2 "$dir.tmp/frames.csv" | cut -d, -f1 > "$dir.tmp/splits/all.txt"
    mv "$dir.tmp" "$dir"
  fi
}
merge_data() {  # out sources...
  local out="$1"; shift
  if [ ! -f "$out/frames.csv" ] || [ "$DRY" = 1 ]; then
    say "merge $* -> $out"
    run "$PY" "$ROOT/scripts/merge_datasets.py" --out "$out" "$@" || exit 1
  fi
}
if [ "$SCENES" != furniture ]; then
  # shellcheck disable=SC2086
  make_data "$DATA_NAT" interiornet "$N_NATURAL" 21 $SYNTH_FLAGS
  # shellcheck disable=SC2086
  make_data "$DATA_UNI" uniform "$N_UNIFORM" 22 $SYNTH_FLAGS
fi
if [ "$SCENES" != procedural ]; then
  # shellcheck disable=SC2086
  make_data "$DATA_NAT_F" interiornet "$N_NATURAL" 21 --scenes furniture $FURNITURE_SYNTH_FLAGS
  # shellcheck disable=SC2086
  make_data "$DATA_UNI_F" uniform "$N_UNIFORM" 22 --scenes furniture $FURNITURE_SYNTH_FLAGS
fi
if [ "$SCENES" = both ]; then
  merge_data "$DATA_NAT_TRAIN" "$DATA_NAT" "$DATA_NAT_F"
  merge_data "$DATA_UNI_TRAIN" "$DATA_UNI" "$DATA_UNI_F"
fi
merge_data "$DATA_BOTH" "$DATA_NAT_TRAIN" "$DATA_UNI_TRAIN"
# The tests of the issue's targets: rendered with synth's defaults (today's look), rooms of other seeds.
make_data "$TEST_NAT" interiornet "$N_TEST" 23
make_data "$TEST_UNI" uniform "$N_TEST" 24
if [ "$SCENES" != procedural ]; then
  make_data "$TEST_NAT_F" interiornet "$N_TEST" 23 --scenes furniture
  make_data "$TEST_UNI_F" uniform "$N_TEST" 24 --scenes furniture
fi

# ---- trainings --------------------------------------------------------------------------------------

# One training of the recipe, resumable: train_run NAME EXTRA_FLAGS... (MODELS/NAME.pt, LOGS/NAME.log).
train_run() {
  local name="$1" out resume=(); shift
  out="$MODELS/$name.pt"
  [ -f "$out.done" ] && return 0
  [ -f "$out.ckpt" ] && resume=(--resume)
  [ "$DRY" = 0 ] && say "train $name${resume:+, resuming}"
  run "$PADEPTH" train "$@" --epochs 100000 --val-every "$VAL_EVERY" "${RECIPE[@]}" --threads "$THREADS" --workers 1 \
    --seed "$SEED" --out "$out" "${resume[@]}" >> "$(logfile "$name")" 2>&1 || return $?
  [ "$DRY" = 1 ] || touch "$out.done"
}

# Stage 2's batch: 16 frames; the PDA models in PDA_SCHEME.
stage2_batch() {  # mode
  if [ "$1" = both ] && [ "$PDA_SCHEME" = replace ]; then echo "--batch 16 --pda-scheme replace --pda-prob 0.5"
  elif [ "$1" = both ]; then echo "--batch 8"
  else echo "--batch 16"; fi
}

train_depth() {  # name mode batch: stage 1 (batch frames) from scratch on Natural, stage 2 on Natural + Uniform
  local name="$1" mode="$2" batch="$3" b2
  read -r -a b2 <<< "$(stage2_batch "$mode")"
  train_run "$name.stage1" --data "$DATA_NAT_TRAIN" --train-list splits/train.txt --val-list splits/val.txt \
    --mode "$mode" --arch "$ARCH" --base 16 --poolings 3 --width 160 --height 120 --batch "$batch" \
    --max-steps "$STAGE1_STEPS" --lr-steps "$STAGE1_HORIZON" "${STAGE1_LR[@]}" || return $?
  train_run "$name" --data "$DATA_BOTH" --train-list splits/train.txt --val-list splits/val.txt \
    --mode "$mode" --init "$MODELS/$name.stage1.pt" "${b2[@]}" \
    --max-steps "$STAGE2_STEPS" --lr-steps "$STAGE2_STEPS" "${STAGE2_LR_FLAGS[@]}"
}

# The quality model: default_cpp_pda's weights at QUALITY_W x QUALITY_H, fine-tuned on Natural +
# Uniform with stage 2's schedule (quality_cpp_pda.stage1), then a second cosine cycle from those
# weights (quality_cpp_pda). Waits for default_cpp_pda (the jobs run side by side).
train_quality() {
  local init="$MODELS/quality_cpp_pda.init.pt" b2
  read -r -a b2 <<< "$(stage2_batch both)"
  [ -f "$MODELS/quality_cpp_pda.pt.done" ] && return 0
  while [ "$DRY" = 0 ] && [ ! -f "$MODELS/default_cpp_pda.pt.done" ]; do
    [ -f "$RUN/stop" ] && return 130
    sleep 30
  done
  if [ ! -f "$MODELS/quality_cpp_pda.stage1.pt.done" ] && { [ ! -f "$init" ] || [ "$DRY" = 1 ]; }; then
    run "$PY" "$ROOT/scripts/make_models.py" --weights-from "$MODELS/default_cpp_pda.pt" \
      --width "$QUALITY_W" --height "$QUALITY_H" --out "$init" >> "$(logfile quality_cpp_pda.stage1)" 2>&1 || return $?
  fi
  train_run quality_cpp_pda.stage1 --data "$DATA_BOTH" --train-list splits/train.txt --val-list splits/val.txt \
    --mode both --init "$init" "${b2[@]}" --max-steps "$STEPS_QUALITY" --lr-steps "$STEPS_QUALITY" \
    "${STAGE2_LR_FLAGS[@]}" || return $?
  train_run quality_cpp_pda --data "$DATA_BOTH" --train-list splits/train.txt --val-list splits/val.txt \
    --mode both --init "$MODELS/quality_cpp_pda.stage1.pt" "${b2[@]}" --max-steps "$STEPS_QUALITY2" \
    --lr-steps "$STEPS_QUALITY2" --warmup-steps "$STAGE2_WARMUP" --lr "$QUALITY2_LR" \
    --lr-min-factor "$STAGE2_LR_MIN_FACTOR"
}

train_pose() {
  local out="$MODELS/pose_regressor.pt" resume=()
  [ -f "$out.done" ] && return 0
  [ -f "$out.ckpt" ] && resume=(--resume)
  [ "$DRY" = 0 ] && say "train-pose pose_regressor (Natural + Uniform poses, $STEPS_POSE steps)${resume:+, resuming}"
  run "$PADEPTH" train-pose --data "$DATA_BOTH" --train-list splits/train.txt --val-list splits/val.txt \
    --base 16 --width 160 --height 120 --epochs 100000 --max-steps "$STEPS_POSE" --lr-steps "$STEPS_POSE" \
    --val-every "$VAL_EVERY" --batch 16 --pda --photometric all --lr-schedule cosine --warmup-steps "$WARMUP" \
    --lr "$LR" --lr-min-factor "$LR_MIN_FACTOR" --threads "$THREADS" --workers 1 --seed "$SEED" --out "$out" \
    "${resume[@]}" >> "$(logfile pose_regressor)" 2>&1 || return $?
  [ "$DRY" = 1 ] || touch "$out.done"
}

eval_depth() {  # name testset(natural|uniform|natural_furniture|uniform_furniture) range tag
  local name="$1" ts="$2" range="$3" tag="$4" data js
  case "$ts" in
    natural) data="$TEST_NAT" ;;
    natural_furniture) data="$TEST_NAT_F" ;;
    uniform_furniture) data="$TEST_UNI_F" ;;
    *) data="$TEST_UNI" ;;
  esac
  js="$EVALS/$name--${ts}_test--$tag.json"
  [ -f "$js" ] && [ "$DRY" = 0 ] && return 0
  run "$PADEPTH" eval --model "$MODELS/$name.pt" --data "$data" --list splits/all.txt --depth-range "$range" \
    --breakdown pitch --threads "$THREADS" --batch 8 --quiet --json "$js.tmp" >> "$(logfile eval)" 2>&1 || return $?
  [ "$DRY" = 1 ] || mv "$js.tmp" "$js"
}

TEST_SETS=(natural uniform)
[ "$SCENES" = procedural ] || TEST_SETS+=(natural_furniture uniform_furniture)
final_evals() {  # name
  local ts
  for ts in "${TEST_SETS[@]}"; do
    eval_depth "$1" "$ts" 1,10 range_1_10
    eval_depth "$1" "$ts" 0.25,1 range_0.25_1
    eval_depth "$1" "$ts" 0.25,10 range_0.25_10
  done
}

# Interim: the current best weights on the Uniform test over 1-10 m, named by the best step.
interim_eval() {  # name
  local name="$1" m="$MODELS/$1.pt" step js ts data
  [ -f "$m" ] || return 0
  # The best step from the training log ("validation at step N: loss X  [best, saved ...]").
  step="$(grep -o 'validation at step [0-9]*: loss [^ ]*  \[best' "$LOGS/$name.log" 2>/dev/null | tail -1 |
          sed 's/validation at step \([0-9]*\).*/\1/')" || true
  [ -n "$step" ] || return 0
  for ts in uniform uniform_furniture; do
    if [ "$ts" = uniform ]; then data="$TEST_UNI"; else data="$TEST_UNI_F"; fi
    [ "$ts" = uniform_furniture ] && [ "$SCENES" = procedural ] && continue
    js="$EVALS/interim/$name--${ts}_test--range_1_10--best_$step.json"
    [ -f "$js" ] && continue
    mkdir -p "$EVALS/interim"
    cp "$m" "$EVALS/interim/.$name.pt"   # the trainer may replace MODEL.pt while we score it
    nice -n "$NICE" "$PADEPTH" eval --model "$EVALS/interim/.$name.pt" --data "$data" --list splits/all.txt \
      --depth-range 1,10 --breakdown pitch --threads "$THREADS" --batch 8 --quiet --json "$js.tmp" >> "$LOGS/eval.log" 2>&1 \
      && mv "$js.tmp" "$js" || say "interim eval of $name on $ts failed (see $LOGS/eval.log)"
  done
}

job() {  # kind name...
  case "$1" in
    depth) shift; train_depth "$@" && final_evals "$1" ;;
    quality) train_quality && final_evals quality_cpp_pda.stage1 && final_evals quality_cpp_pda ;;
    pose) train_pose ;;
  esac
}

# The quality model starts from default_cpp_pda's weights: last, so that it rarely waits.
JOBS_LIST=("depth default_cpp_pda both 8"
           "depth default_vanilla vanilla 16"
           "pose pose_regressor"
           "quality")
case "$PDA_SCHEME" in joint|replace) ;; *) echo "train_robot_models: PDA_SCHEME must be joint or replace" >&2; exit 2 ;; esac
if [ "$DRY" = 1 ]; then
  for j in "${JOBS_LIST[@]}"; do
    echo "  $j"
    # shellcheck disable=SC2086
    job $j
  done
  exit 0
fi

say "start: $JOBS side by side, nice $NICE, padepth $PADEPTH (git $(git -C "$ROOT" rev-parse --short HEAD 2>/dev/null || echo ?))"
collect
next=0
last_monitor=$(date +%s)
while :; do
  # Start jobs while there is room.
  while [ "$STOP" = 0 ] && [ "${#PIDS[@]}" -lt "$JOBS" ] && [ "$next" -lt "${#JOBS_LIST[@]}" ]; do
    # shellcheck disable=SC2086
    ( trap '' INT TERM; job ${JOBS_LIST[$next]} ) &
    PIDS[$!]="${JOBS_LIST[$next]}"
    next=$((next + 1))
  done
  [ "${#PIDS[@]}" -eq 0 ] && break
  sleep 20 || true
  for p in "${!PIDS[@]}"; do
    if ! kill -0 "$p" 2>/dev/null; then
      rc=0; wait "$p" || rc=$?
      say "job '${PIDS[$p]}' ended (exit $rc)"
      unset "PIDS[$p]"
    fi
  done
  if [ $(( $(date +%s) - last_monitor )) -ge "$MONITOR_S" ] && [ "$STOP" = 0 ]; then
    for n in default_cpp_pda.stage1 default_vanilla.stage1 default_cpp_pda default_vanilla quality_cpp_pda.stage1 \
             quality_cpp_pda; do
      interim_eval "$n"
    done
    collect
    last_monitor=$(date +%s)
  fi
done
collect
if [ "$STOP" = 1 ]; then say "stopped; run the same command again to continue"; exit 130; fi
say "all done"

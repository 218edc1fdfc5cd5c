#!/bin/bash
# Reproduces the 1-10 m demonstrator models (the shipped models before the robot recipe; git history,
# commit 7b37199; today's shipped ones come from scripts/train_robot_models.sh) from nothing: generates
# the interiornet training set with the project's own generator, then trains
#   models/default_cpp_pda.pt   mode both (CPP + PDA)
#   models/default_vanilla.pt   mode vanilla (same architecture, RGB only), for A/B comparison
#   models/pose_regressor.pt    RGB -> pitch, roll, height (for pose_source predicted / CPP_pred)
# Every step is resumable: run it again after an interruption and it continues where it stopped
# (datasets are kept, training resumes from MODEL.pt.ckpt). Deterministic for the same seed and
# thread count (THREADS, default 2).
#
# Usage: scripts/make_default_models.sh [WORK_DIR]   (default WORK_DIR: build/default_models)
# Environment: PADEPTH (the padepth binary), THREADS, STEPS_BOTH, STEPS_VANILLA, STEPS_POSE, OUT_DIR
# (default models/).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
WORK="${1:-$ROOT/build/default_models}"
OUT_DIR="${OUT_DIR:-$ROOT/models}"
PADEPTH="${PADEPTH:-$ROOT/devel/lib/pose_aware_depth/padepth}"
THREADS="${THREADS:-1}"
# Steps per model. PDA's joint scheme puts every frame in twice (original + warped view), so the
# CPP + PDA model sees 400 x 16 = 6400 inputs and the RGB-only model 600 x 8 = 4800.
STEPS_BOTH="${STEPS_BOTH:-400}"
STEPS_VANILLA="${STEPS_VANILLA:-600}"
STEPS_POSE="${STEPS_POSE:-300}"
export PATH="/usr/bin:$PATH"
# Two single-threaded trainings side by side use both cores without OpenMP spin-waiting stalls
# (with 2 intra-op threads on a shared 2-core machine a step can take 3-5x longer).
export OMP_WAIT_POLICY=PASSIVE
mkdir -p "$WORK" "$OUT_DIR"
DATA="$WORK/interiornet_2400"

if [ ! -f "$DATA/frames.csv" ]; then
  rm -rf "$DATA"
  "$PADEPTH" synth --preset interiornet --count 2400 --seed 1 --threads "$THREADS" --out "$DATA" --quiet
fi

train_depth() {  # mode out steps
  local mode="$1" out="$2" steps="$3" resume=()
  if [ -f "$out.done" ]; then echo "make_default_models: $out done"; return; fi
  if [ -f "$out.ckpt" ]; then resume=(--resume); fi
  "$PADEPTH" train --data "$DATA" --train-list "$DATA/splits/train.txt" --val-list "$DATA/splits/val.txt" \
    --mode "$mode" --arch unet --base 16 --poolings 3 --width 160 --height 120 \
    --epochs 1000 --max-steps "$steps" --val-every 200 --batch 8 --lr 1e-3 \
    --threads "$THREADS" --workers 1 --seed 1 --quiet --out "$out" "${resume[@]}" > "$out.log" 2>&1
  touch "$out.done"
}

train_depth both "$WORK/default_cpp_pda.pt" "$STEPS_BOTH" &
pid_both=$!
train_depth vanilla "$WORK/default_vanilla.pt" "$STEPS_VANILLA"
wait "$pid_both"

if [ ! -f "$WORK/pose_regressor.pt.done" ]; then
  resume=()
  if [ -f "$WORK/pose_regressor.pt.ckpt" ]; then resume=(--resume); fi
  "$PADEPTH" train-pose --data "$DATA" --train-list "$DATA/splits/train.txt" --val-list "$DATA/splits/val.txt" \
    --base 16 --width 160 --height 120 --epochs 1000 --max-steps "$STEPS_POSE" --val-every 100 --batch 16 \
    --lr 1e-3 --threads "$THREADS" --seed 1 --quiet --out "$WORK/pose_regressor.pt" "${resume[@]}" \
    > "$WORK/pose_regressor.pt.log" 2>&1
  touch "$WORK/pose_regressor.pt.done"
fi

for m in default_cpp_pda default_vanilla pose_regressor; do
  cp "$WORK/$m.pt" "$OUT_DIR/$m.pt"
done
echo "make_default_models: wrote $OUT_DIR/{default_cpp_pda,default_vanilla,pose_regressor}.pt"

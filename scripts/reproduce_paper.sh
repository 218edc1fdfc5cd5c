#!/bin/bash
# Reproduces the experiments of "Camera Pose Matters: Improving Depth Prediction by Mitigating Pose
# Distribution Bias" (Zhao, Kong, Fowlkes, CVPR 2021) on the project's synthetic benchmark, end to end,
# with the padepth tools only, and writes docs/RESULTS.md (issue 7).
#
# Usage: scripts/reproduce_paper.sh [--quick] [--work DIR] [--jobs N] [--results FILE]
#                                   [--dry-run] [--collect-only]
#   --quick         smoke run (~10 min on 2 loaded cores): tiny sets, 8 steps, 1 seed. Writes
#                   docs/RESULTS_quick.md (clearly labelled: not results).
#   --work DIR      work folder (default build_paper/full, with --quick build_paper/quick; its own
#                   folder so that cleaning a build folder never deletes a long run).
#   --jobs N        trainings / evaluations side by side, one LibTorch thread each (default 2).
#   --results FILE  markdown to write (default docs/RESULTS.md, with --quick docs/RESULTS_quick.md);
#                   figures go to a folder beside it (docs/results/, docs/results_quick/).
#   --dry-run       print the plan (every command, [done] or [todo]) and check, without running
#                   anything, that every flag the plan uses exists in `padepth <verb> --help` and that
#                   the collector works (paper_results.py selftest). Takes seconds; CI-able.
#   --collect-only  only rewrite the results markdown from what the work folder holds.
# Environment: PADEPTH (default devel/lib/pose_aware_depth/padepth).
#
# What it runs (CONVENTIONS.md: subsets, binning, metrics, pose noise, validation split):
#  1. Benchmark: one large pose pool (`padepth poses --preset interiornet`); a scene-wise split of it
#     (`padepth subset --split train|validation|test`, one --split-seed) gives Natural train / val /
#     test, Uniform test, Restricted train / val / test; only those rows are rendered, into ONE dataset
#     folder (each pool row once; the lists select the subsets; synth's own splits/ are not used).
#  2. Table 1 (train Natural; test Natural, Uniform): Vanilla, +RS, +CDA, +PDA, +Naive, +CPP, +Both.
#     Table 2 (train Restricted; test Restricted, Natural): Vanilla, +CPP, +CDA, +PDA, +Both.
#     Table 3: compact architecture, Vanilla and +Both (CPP + PDA); UNet rows from Table 1.
#     Blind (CPP map only) vs the average depth map of the training frames.
#     Noise resilience: the CPP models under uniform pitch / height noise (levels below).
#     CPP_pred: the CPP models with the pose regressor's pose (`padepth train-pose`).
#     Per-pitch breakdown plots (Vanilla, PDA, CPP, Both): every eval writes --plot; the collector
#     draws the combined figure.
#     Seeds: 3 for Vanilla, PDA, CPP, Both (Tables 1 and 2), 1 for the others (Table 3, RS, CDA,
#     Naive, blind, pose regressor).
#  3. scripts/paper_results.py collect -> the results markdown (after every seed round and at exit).
#
# Sizes (full run). Chosen so the whole run fits ~6 h on the 2-core development machine with its cores
# free: projected from the quick run's measured step and frame times (docs/RESULTS_quick.md: unet
# ~0.56 CPU s per step, with PDA ~1.6, compact 0.9 / 2.2, eval ~0.05 CPU s per frame) at ~5.2 h on
# two free cores, ~7.4 h if each process gets 70 % of a core, ~13 h at the load of the session that
# measured it (load average 7-8 on 2 cores). A loaded machine stretches it; the run then spans sessions.
#   images 128 x 96 px, fx = fy = 120 (the 320 x 240 / f = 300 field of view), model input the same;
#   UNet and compact: base width 16, 3 poolings; posenet base 16;
#   pose pool 80000 rows (2667 rooms), split seed 7; Natural train / val / test 3000 / 300 / 600,
#   Uniform test 600, Restricted train / val / test 1200 / 120 / 300 (6120 rendered frames at most);
#   depth models: 1000 steps of batch 8 (2.7 epochs of Natural train, 6.7 of Restricted), Adam
#   lr 1e-3, validation every 200 steps, best validation loss kept; pose regressor 800 steps of 16;
#   noise: pitch 1 2.5 5 10 20 deg, height 0.05 0.1 0.2 0.4 m, on both test sets, all CPP seeds;
#   31 depth trainings + 1 pose regressor, 122 evaluations.
# Quick: same resolution and architectures (so its step times project the full run), pool 8000,
#   Natural 96 / 16 / 24, Uniform 24, Restricted 64 / 8 / 16, 8 steps, 1 seed, noise pitch 5 20,
#   height 0.1 0.4.
#
# Caching and resumption: every step is skipped when its output exists (pool, subset CSVs, the
# rendered dataset, each eval JSON; a configuration whose eval JSONs all exist is skipped entirely).
# A training without MODEL.pt.done resumes from MODEL.pt.ckpt (`padepth train --resume`; the trainer
# checkpoints at every epoch end and on SIGINT). Ctrl-C or SIGTERM: the running trainings get SIGINT
# (they write their checkpoint and exit 130), evaluations are stopped, the markdown is rewritten, the
# script exits 130; run the same command again (same --work) to continue, now or after a
# reboot. Outputs are written to temporary names and renamed, so a killed step never looks finished.
# The work folder records its configuration (config.txt); a run with other sizes refuses to reuse it.
# A lock (flock on WORK/.lock) keeps two runs off one work folder.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PADEPTH_FROM_ENV="${PADEPTH:-}"
PADEPTH="${PADEPTH:-$ROOT/devel/lib/pose_aware_depth/padepth}"
PY=/usr/bin/python3
COLLECTOR="$ROOT/scripts/paper_results.py"
# shellcheck source=paper_commands.sh
. "$ROOT/scripts/paper_commands.sh"
export PATH="/usr/bin:$PATH"
export OMP_WAIT_POLICY=PASSIVE   # single-thread trainings side by side, no OpenMP spin-waiting

MODE=full; WORK=""; JOBS=2; RESULTS=""; DRY=0; COLLECT_ONLY=0
INVOCATION="scripts/reproduce_paper.sh $*"
usage() { sed -n '2,/^# Environment/p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; }
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) MODE=quick ;;
    --work) WORK="${2:?--work needs a folder}"; shift ;;
    --jobs) JOBS="${2:?--jobs needs a number}"; shift ;;
    --results) RESULTS="${2:?--results needs a file}"; shift ;;
    --dry-run) DRY=1 ;;
    --collect-only) COLLECT_ONLY=1 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "reproduce_paper: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
  shift
done
case "$JOBS" in ''|*[!0-9]*|0) echo "reproduce_paper: --jobs must be a positive integer" >&2; exit 2 ;; esac

# ---------------------------------------------------------------------------------------------------
# Configuration
# ---------------------------------------------------------------------------------------------------
load_config() {  # full | quick
  PRESET=interiornet; POOL_SEED=2021; SPLIT_SEED=7
  W=128; H=96; FX=120; BASE=16; POOLINGS=3; BATCH=8; LR=1e-3; POSE_BATCH=16
  SEEDS_OTHER="1"; SEEDS_T3="1"
  if [ "$1" = quick ]; then
    POOL_COUNT=8000
    N_NAT_TRAIN=96; N_NAT_VAL=16; N_NAT_TEST=24; N_UNI_TEST=24
    N_RES_TRAIN=64; N_RES_VAL=8; N_RES_TEST=16
    STEPS=8; VAL_EVERY=0; POSE_STEPS=8
    SEEDS_MAIN="1"
    NOISE_PITCH="5 20"; NOISE_HEIGHT="0.1 0.4"
  else
    POOL_COUNT=80000
    N_NAT_TRAIN=3000; N_NAT_VAL=300; N_NAT_TEST=600; N_UNI_TEST=600
    N_RES_TRAIN=1200; N_RES_VAL=120; N_RES_TEST=300
    STEPS=1000; VAL_EVERY=200; POSE_STEPS=800
    SEEDS_MAIN="1 2 3"
    NOISE_PITCH="1 2.5 5 10 20"; NOISE_HEIGHT="0.05 0.1 0.2 0.4"
  fi
  N_TOTAL_FRAMES=$((N_NAT_TRAIN + N_NAT_VAL + N_NAT_TEST + N_UNI_TEST + N_RES_TRAIN + N_RES_VAL + N_RES_TEST))
}
config_text() {
  local v
  for v in MODE PRESET POOL_SEED SPLIT_SEED POOL_COUNT W H FX BASE POOLINGS BATCH LR STEPS VAL_EVERY \
           POSE_STEPS POSE_BATCH N_NAT_TRAIN N_NAT_VAL N_NAT_TEST N_UNI_TEST N_RES_TRAIN N_RES_VAL N_RES_TEST \
           N_TOTAL_FRAMES SEEDS_MAIN SEEDS_OTHER SEEDS_T3 NOISE_PITCH NOISE_HEIGHT; do
    printf '%s=%s\n' "$v" "${!v}"
  done
}
load_config "$MODE"
if [ -z "$WORK" ]; then
  if [ "$MODE" = quick ]; then WORK="$ROOT/build_paper/quick"; else WORK="$ROOT/build_paper/full"; fi
fi
WORK="$(realpath -m "$WORK")"
if [ -z "$RESULTS" ]; then
  if [ "$MODE" = quick ]; then RESULTS="$ROOT/docs/RESULTS_quick.md"; else RESULTS="$ROOT/docs/RESULTS.md"; fi
fi
case "$RESULTS" in /*) ;; *) RESULTS="$PWD/$RESULTS" ;; esac
ASSETS="$(dirname "$RESULTS")/results"
if [ "$MODE" = quick ]; then ASSETS+="_quick"; fi
BENCH="$WORK/bench"; DATA="$BENCH/data"; LISTS="$BENCH/lists"
MODELS="$WORK/models"; EVALS="$WORK/evals"; LOGS="$WORK/logs"; RUN="$WORK/run"

# ---------------------------------------------------------------------------------------------------
# Running commands: logged, timed (wall and CPU), interruptible, dry-run aware
# ---------------------------------------------------------------------------------------------------
STOP=0
DRY_CMDS=""
say() { [ "$DRY" = 1 ] && return 0; echo "[reproduce_paper $(date +%H:%M:%S)] $*" >&2; echo "$(date -u +%FT%TZ) $*" >> "$LOGS/progress.log"; }
child_cpu() {  # VAR: "user sys" of this shell's reaped children (`times` must run here, not in a subshell)
  local f="$RUN/times.$BASHPID"
  times > "$f"
  printf -v "$1" '%s' "$(awk 'NR==2 { for (i=1;i<=2;i++) { split($i, b, "m"); sub("s","",b[2]); printf "%s%.3f", (i>1?" ":""), b[1]*60+b[2] } }' "$f")"
  rm -f "$f"
}
fsub() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.3f", a - b }'; }
# run_cmd LABEL KIND LOGFILE APPEND(0|1) -- argv...   KIND: train (SIGINT on stop) or other (SIGTERM)
run_cmd() {
  local label="$1" kind="$2" logf="$3" append="$4"; shift 5
  if [ "$DRY" = 1 ]; then
    printf '    %s\n' "$(printf '%q ' "$@")"
    DRY_CMDS+="$(printf '%s\x1f' "$@")"$'\n'
    return 0
  fi
  [ -e "$RUN/STOP" ] && return 130
  printf '%s\t%s\n' "$label" "$(printf '%q ' "$@")" >> "$LOGS/commands.log"
  local t0 t1 c0 c1 pid rc=0
  t0=$(date +%s.%N); child_cpu c0
  # Own session: a signal to the whole process group reaches only this script, whose trap then
  # gives the trainings SIGINT (checkpoint) instead of killing them mid-epoch.
  if [ "$append" = 1 ]; then
    echo "=== $(date -u +%FT%TZ) $label" >> "$logf"
    setsid "$@" >> "$logf" 2>&1 &
  else
    setsid "$@" > "$logf" 2>&1 &
  fi
  pid=$!
  echo "$kind" > "$RUN/$pid.pid"
  if [ -e "$RUN/STOP" ]; then  # a stop that came while starting
    if [ "$kind" = train ]; then kill -INT "$pid" 2>/dev/null || true; else kill -TERM "$pid" 2>/dev/null || true; fi
  fi
  wait "$pid" || rc=$?
  rm -f "$RUN/$pid.pid"
  t1=$(date +%s.%N); child_cpu c1
  printf '%s\t%s\t%s\t%s\t%s\t%s\n' "$label" "$t0" "$(fsub "$t1" "$t0")" "$(fsub "${c1% *}" "${c0% *}")" \
    "$(fsub "${c1#* }" "${c0#* }")" "$rc" >> "$LOGS/times.tsv"
  if [ "$rc" -ne 0 ]; then
    if [ "$rc" -eq 130 ] || [ "$rc" -eq 143 ]; then
      say "$label: interrupted (exit $rc)"
    else
      say "$label: FAILED (exit $rc), log $logf"
      printf '%s\texit %s\t%s\n' "$label" "$rc" "$logf" >> "$LOGS/failed.txt"
    fi
  fi
  return "$rc"
}
on_signal() {
  STOP=1
  touch "$RUN/STOP"
  say "stop requested: checkpointing running trainings, stopping evaluations"
  local f pid
  for f in "$RUN"/*.pid; do
    [ -e "$f" ] || continue
    pid="$(basename "$f" .pid)"
    if [ "$(cat "$f" 2>/dev/null)" = train ]; then kill -INT "$pid" 2>/dev/null || true
    else kill -TERM "$pid" 2>/dev/null || true; fi
  done
}

# ---------------------------------------------------------------------------------------------------
# The plan: one row per training / evaluation (plan.tsv, read by the collector)
# ---------------------------------------------------------------------------------------------------
# Configurations: TABLE TRAINSET ARCH MODE METHOD SEEDCLASS
CONFIGS=(
  "t1 natural unet vanilla Vanilla main"
  "t1 natural unet cpp +CPP main"
  "t1 natural unet pda +PDA main"
  "t1 natural unet both +Both main"
  "t1 natural unet rs +RS other"
  "t1 natural unet cda +CDA other"
  "t1 natural unet naive +Naive other"
  "t2 restricted unet vanilla Vanilla main"
  "t2 restricted unet cpp +CPP main"
  "t2 restricted unet pda +PDA main"
  "t2 restricted unet both +Both main"
  "t2 restricted unet cda +CDA other"
  "t3 natural compact vanilla Compact_Vanilla t3"
  "t3 natural compact both Compact_+Both t3"
  "blind natural unet blind Blind other"
)
seeds_of() { case "$1" in main) echo "$SEEDS_MAIN" ;; t3) echo "$SEEDS_T3" ;; *) echo "$SEEDS_OTHER" ;; esac; }
tests_of() { if [ "$1" = restricted ]; then echo "restricted_test natural_test"; else echo "natural_test uniform_test"; fi; }
model_name() { echo "$1-$2-$3-s$4"; }   # trainset arch mode seed
max_seed() { local s m=1; for s in $SEEDS_MAIN $SEEDS_OTHER $SEEDS_T3; do [ "$s" -gt "$m" ] && m=$s; done; echo "$m"; }
POSE_MODEL_NAME="natural-posenet-s1"

plan_row() {  # kind name table method arch mode trainset seed testset variant level model json steps batch
  local IFS=$'\t'; echo "$*"
}
emit_plan() {  # the whole plan for the current configuration, WORK-relative paths resolved
  local c table trainset arch mode method sc seed ts m name v lv
  printf '#kind\tname\ttable\tmethod\tarch\tmode\ttrainset\tseed\ttestset\tvariant\tlevel\tmodel\tjson\tsteps\tbatch\n'
  for c in "${CONFIGS[@]}"; do
    read -r table trainset arch mode method sc <<< "$c"
    method="${method//_/ }"
    for seed in $(seeds_of "$sc"); do
      m="$(model_name "$trainset" "$arch" "$mode" "$seed")"
      plan_row train "$m" "$table" "$method" "$arch" "$mode" "$trainset" "$seed" - - 0 "$MODELS/$m.pt" - "$STEPS" "$BATCH"
      for ts in $(tests_of "$trainset"); do
        name="$m--$ts"
        plan_row eval "$name" "$table" "$method" "$arch" "$mode" "$trainset" "$seed" "$ts" clean 0 "$MODELS/$m.pt" \
          "$EVALS/$name.json" - -
      done
    done
  done
  plan_row pose "$POSE_MODEL_NAME" pose Posenet posenet pose natural 1 - - 0 "$MODELS/$POSE_MODEL_NAME.pt" - \
    "$POSE_STEPS" "$POSE_BATCH"
  for seed in $SEEDS_MAIN; do
    m="$(model_name natural unet cpp "$seed")"
    for ts in natural_test uniform_test; do
      for lv in $NOISE_PITCH; do
        name="$m--$ts--noise_pitch_$lv"
        plan_row eval "$name" noise +CPP unet cpp natural "$seed" "$ts" noise_pitch "$lv" "$MODELS/$m.pt" "$EVALS/$name.json" - -
      done
      for lv in $NOISE_HEIGHT; do
        name="$m--$ts--noise_height_$lv"
        plan_row eval "$name" noise +CPP unet cpp natural "$seed" "$ts" noise_height "$lv" "$MODELS/$m.pt" "$EVALS/$name.json" - -
      done
      name="$m--$ts--pred"
      plan_row eval "$name" pred CPP_pred unet cpp natural "$seed" "$ts" pred 0 "$MODELS/$m.pt" "$EVALS/$name.json" - -
    done
  done
}

# ---------------------------------------------------------------------------------------------------
# Steps
# ---------------------------------------------------------------------------------------------------
mark() { if [ -e "$1" ]; then echo "[done]"; else echo "[todo]"; fi; }

build_benchmark() {
  local s kind split count seed out
  say "benchmark: pool of $POOL_COUNT $PRESET poses, subsets, rendering (work $WORK)"
  [ "$DRY" = 1 ] && echo "  pose pool $(mark "$BENCH/pool.csv")"
  if [ ! -f "$BENCH/pool.csv" ] || [ "$DRY" = 1 ]; then
    run_cmd data:poses other "$LOGS/data_poses.log" 0 -- "$PADEPTH" poses --preset "$PRESET" --count "$POOL_COUNT" \
      --seed "$POOL_SEED" --threads "$JOBS" --out "$BENCH/pool.tmp.csv"
    [ "$DRY" = 1 ] || mv "$BENCH/pool.tmp.csv" "$BENCH/pool.csv"
  fi
  # NAME KIND SPLIT COUNT SEED
  for s in "natural_train natural train $N_NAT_TRAIN 101" "natural_val natural validation $N_NAT_VAL 102" \
           "natural_test natural test $N_NAT_TEST 103" "uniform_test uniform test $N_UNI_TEST 104" \
           "restricted_train restricted train $N_RES_TRAIN 105" "restricted_val restricted validation $N_RES_VAL 106" \
           "restricted_test restricted test $N_RES_TEST 107"; do
    read -r out kind split count seed <<< "$s"
    [ "$DRY" = 1 ] && echo "  subset $out $(mark "$BENCH/subsets/$out.csv")"
    if [ ! -f "$BENCH/subsets/$out.csv" ] || [ "$DRY" = 1 ]; then
      run_cmd "data:subset_$out" other "$LOGS/data_subset_$out.log" 0 -- "$PADEPTH" subset --pool "$BENCH/pool.csv" \
        --kind "$kind" --count "$count" --seed "$seed" --split "$split" --split-seed "$SPLIT_SEED" \
        --out "$BENCH/subsets/$out.tmp.csv"
      [ "$DRY" = 1 ] || mv "$BENCH/subsets/$out.tmp.csv" "$BENCH/subsets/$out.csv"
    fi
  done
  [ "$DRY" = 1 ] && echo "  union + lists $(mark "$BENCH/render.csv")"
  if [ ! -f "$BENCH/render.csv" ] || [ "$DRY" = 1 ]; then
    local args=()
    for s in natural_train natural_val natural_test uniform_test restricted_train restricted_val restricted_test; do
      args+=("$s=$BENCH/subsets/$s.csv")
    done
    run_cmd data:prepare other "$LOGS/data_prepare.log" 0 -- "$PY" "$COLLECTOR" prepare --pool "$BENCH/pool.csv" \
      --union "$BENCH/render.tmp.csv" --lists-dir "$LISTS" "${args[@]}"
    [ "$DRY" = 1 ] || mv "$BENCH/render.tmp.csv" "$BENCH/render.csv"
  fi
  [ "$DRY" = 1 ] && echo "  render $(mark "$DATA/frames.csv")"
  if [ ! -f "$DATA/frames.csv" ] || [ "$DRY" = 1 ]; then
    [ "$DRY" = 1 ] || rm -rf "$DATA.tmp"
    run_cmd data:synth other "$LOGS/data_synth.log" 0 -- "$PADEPTH" synth --poses "$BENCH/render.csv" --out "$DATA.tmp" \
      --width "$W" --height "$H" --fx "$FX" --threads "$JOBS" --quiet --preview "$BENCH/preview.png"
    [ "$DRY" = 1 ] || mv "$DATA.tmp" "$DATA"
  fi
}

train_model() {  # trainset arch mode seed
  local trainset="$1" arch="$2" mode="$3" seed="$4" m out resume=()
  m="$(model_name "$trainset" "$arch" "$mode" "$seed")"; out="$MODELS/$m.pt"
  [ -f "$out.done" ] && [ "$DRY" = 0 ] && return 0
  [ -f "$out.ckpt" ] && resume=(--resume)
  [ "$DRY" = 1 ] && echo "  train $m $(mark "$out.done")"
  [ "$DRY" = 1 ] && [ -f "$out.done" ] && return 0
  say "train $m${resume:+ (resuming)}"
  local argv=()
  paper_train_argv argv "$PADEPTH" "$DATA" "$LISTS" "$trainset" "$arch" "$mode" "$seed" "$STEPS" "$out"
  run_cmd "train:$m" train "$out.log" 1 -- "${argv[@]}" --quiet "${resume[@]}" || return $?
  [ "$DRY" = 1 ] || touch "$out.done"
}

train_pose() {
  local out="$MODELS/$POSE_MODEL_NAME.pt" resume=()
  [ -f "$out.done" ] && [ "$DRY" = 0 ] && return 0
  [ -f "$out.ckpt" ] && resume=(--resume)
  [ "$DRY" = 1 ] && echo "  train-pose $POSE_MODEL_NAME $(mark "$out.done")"
  [ "$DRY" = 1 ] && [ -f "$out.done" ] && return 0
  say "train-pose $POSE_MODEL_NAME${resume:+ (resuming)}"
  run_cmd "train:$POSE_MODEL_NAME" train "$out.log" 1 -- "$PADEPTH" train-pose --data "$DATA" \
    --train-list "$LISTS/natural_train.txt" --val-list "$LISTS/natural_val.txt" --base "$BASE" --width "$W" \
    --height "$H" --epochs 1000 --max-steps "$POSE_STEPS" --val-every "$VAL_EVERY" --batch "$POSE_BATCH" --lr "$LR" \
    --threads 1 --workers 1 --seed 1 --quiet --out "$out" "${resume[@]}" || return $?
  [ "$DRY" = 1 ] || touch "$out.done"
}

eval_model() {  # model_name testset variant level [extra eval flags...]
  local m="$1" ts="$2" variant="$3" lv="$4" name js tmp extra=(); shift 4
  case "$variant" in
    clean) name="$m--$ts" ;;
    noise_pitch|noise_height) name="$m--$ts--${variant}_$lv" ;;
    *) name="$m--$ts--$variant" ;;
  esac
  js="$EVALS/$name.json"
  [ "$DRY" = 1 ] && echo "  eval $name $(mark "$js")"
  [ -f "$js" ] && return 0
  tmp="$EVALS/.tmp.$name"
  case "$variant" in
    clean) extra=(--report "$tmp.md" --plot "$tmp.png") ;;
    noise_pitch) extra=(--pose-noise-pitch-deg "$lv" --noise-seed 1) ;;
    noise_height) extra=(--pose-noise-height-m "$lv" --noise-seed 1) ;;
    pred) extra=(--pose-source predicted --pose-model "$MODELS/$POSE_MODEL_NAME.pt") ;;
  esac
  local argv=()
  paper_eval_argv argv "$PADEPTH" "$MODELS/$m.pt" "$DATA" "$LISTS/$ts.txt" "$tmp.json"
  run_cmd "eval:$name" other "$LOGS/eval_$name.log" 0 -- "${argv[@]}" "${extra[@]}" "$@" || return $?
  if [ "$DRY" = 0 ]; then
    [ -f "$tmp.md" ] && mv "$tmp.md" "$EVALS/$name.md"
    [ -f "$tmp.png" ] && mv "$tmp.png" "$EVALS/$name.png"
    mv "$tmp.json" "$js"
  fi
}

# A configuration job: train (or resume) one model, then its test-set evaluations.
job_config() {  # table trainset arch mode seed
  local table="$1" trainset="$2" arch="$3" mode="$4" seed="$5" m ts all=1 extra=()
  m="$(model_name "$trainset" "$arch" "$mode" "$seed")"
  for ts in $(tests_of "$trainset"); do [ -f "$EVALS/$m--$ts.json" ] || all=0; done
  if [ "$all" = 1 ]; then [ "$DRY" = 1 ] && echo "  $m: all results exist [done]"; return 0; fi
  train_model "$trainset" "$arch" "$mode" "$seed" || return $?
  [ "$mode" = blind ] && extra=(--baseline-list "$LISTS/${trainset}_train.txt")
  for ts in $(tests_of "$trainset"); do
    [ "$STOP" = 1 ] && return 130
    eval_model "$m" "$ts" clean 0 "${extra[@]}" || return $?
  done
}
# The CPP model's extra evaluations: pose noise and the predicted pose.
job_cpp_extras() {  # seed
  local m lv ts
  m="$(model_name natural unet cpp "$1")"
  if [ "$DRY" = 0 ] && [ ! -f "$MODELS/$m.pt.done" ]; then
    say "$m is not trained (see its log): its noise and predicted-pose evaluations wait for the next run"
    return 1
  fi
  for ts in natural_test uniform_test; do
    for lv in $NOISE_PITCH; do eval_model "$m" "$ts" noise_pitch "$lv" || return $?; done
    for lv in $NOISE_HEIGHT; do eval_model "$m" "$ts" noise_height "$lv" || return $?; done
    eval_model "$m" "$ts" pred 0 || return $?
  done
}

run_pool() {  # job strings; at most JOBS at a time; failures are recorded, the others go on
  local j
  if [ "$DRY" = 1 ]; then for j in "$@"; do $j || true; done; return 0; fi
  for j in "$@"; do
    [ "$STOP" = 1 ] && break
    while [ "$(jobs -rp | wc -l)" -ge "$JOBS" ]; do
      wait -n 2>/dev/null || true
      [ "$STOP" = 1 ] && break 2
    done
    ( $j ) &
  done
  while [ -n "$(jobs -rp)" ]; do wait 2>/dev/null || true; done
}

collect() {
  [ "$DRY" = 1 ] && return 0
  "$PY" "$COLLECTOR" collect --work "$WORK" --out "$RESULTS" --assets "$ASSETS" --mode "$MODE" \
    >> "$LOGS/collect.log" 2>&1 || say "collector FAILED (see $LOGS/collect.log)"
}

write_versions() {
  {
    echo "session $(date -u +%FT%TZ) mode $MODE"
    echo "command: $INVOCATION${PADEPTH_FROM_ENV:+ (PADEPTH=$PADEPTH)}"
    echo "padepth: $("$PADEPTH" --version 2>&1 | head -1) ($PADEPTH)"
    echo "git: $(git -C "$ROOT" rev-parse HEAD 2>/dev/null || echo unknown)$(git -C "$ROOT" diff --quiet HEAD -- src include scripts 2>/dev/null || echo ' (uncommitted changes in src/include/scripts)')"
    echo "packages: $(dpkg-query -W -f '${Package} ${Version}; ' libtorch-dev python3-torch libopencv-core-dev libeigen3-dev 2>/dev/null)"
    echo "os: $(. /etc/os-release && echo "$PRETTY_NAME"), kernel $(uname -r)"
    echo "cpu: $(nproc) x $(lscpu 2>/dev/null | sed -n 's/^Model name: *//p' | head -1)"
    echo "python: $($PY --version 2>&1), bash $BASH_VERSION"
    echo "load average at start: $(cut -d' ' -f1-3 /proc/loadavg)"
    echo
  } >> "$LOGS/versions.txt"
}

# ---------------------------------------------------------------------------------------------------
# Main
# ---------------------------------------------------------------------------------------------------
if [ "$DRY" = 1 ]; then
  [ -x "$PADEPTH" ] || { echo "reproduce_paper: no padepth at $PADEPTH (set PADEPTH or build: scripts/build.sh)" >&2; exit 1; }
  echo "reproduce_paper --dry-run: mode $MODE, work $WORK, results $RESULTS"
  config_text | sed 's/^/  /'
  echo "plan ([done] = output exists, [todo] = would run):"
  build_benchmark
  for ((r = 1; r <= $(max_seed); r++)); do
    echo " seed round $r"
    if [ "$r" = 1 ]; then train_pose; fi
    for c in "${CONFIGS[@]}"; do
      read -r table trainset arch mode method sc <<< "$c"
      for seed in $(seeds_of "$sc"); do
        if [ "$seed" = "$r" ]; then job_config "$table" "$trainset" "$arch" "$mode" "$seed"; fi
      done
    done
    for seed in $SEEDS_MAIN; do if [ "$seed" = "$r" ]; then job_cpp_extras "$seed"; fi; done
  done
  n_train=$(emit_plan | grep -c -P '^(train|pose)\t'); n_eval=$(emit_plan | grep -c -P '^eval\t')
  echo "plan: $n_train trainings, $n_eval evaluations"
  # Every flag the plan uses must exist in `padepth <verb> --help`.
  bad=0; checked=0
  declare -A HELP=() SEEN_FLAG=()
  while IFS= read -r line; do
    [ -n "$line" ] || continue
    IFS=$'\x1f' read -r -a argv <<< "$line"
    [ "${argv[0]}" = "$PADEPTH" ] || continue
    verb="${argv[1]}"
    [ -n "${HELP[$verb]+x}" ] || HELP[$verb]="$("$PADEPTH" "$verb" --help 2>&1 || true)"
    for a in "${argv[@]:2}"; do
      case "$a" in
        --*) checked=$((checked + 1))
             # Each (verb, flag) pair is looked up once: the plan uses the same few flags ~1900 times.
             [ -n "${SEEN_FLAG["$verb $a"]+x}" ] && continue
             SEEN_FLAG["$verb $a"]=1
             if ! grep -q -E -- "(^|[[:space:]])$a([[:space:]]|$)" <<< "${HELP[$verb]}"; then
               echo "reproduce_paper --dry-run: padepth $verb has no flag $a" >&2; bad=1
             fi ;;
      esac
    done
  done <<< "$DRY_CMDS"
  "$PY" "$COLLECTOR" selftest || bad=1
  if [ "$bad" = 0 ]; then echo "reproduce_paper --dry-run: ok ($checked flag uses checked against padepth --help)"; fi
  exit "$bad"
fi

[ -x "$PADEPTH" ] || { echo "reproduce_paper: no padepth at $PADEPTH (set PADEPTH or build: scripts/build.sh)" >&2; exit 1; }
mkdir -p "$BENCH/subsets" "$LISTS" "$MODELS" "$EVALS" "$LOGS" "$RUN"
exec 9> "$WORK/.lock"
flock -n 9 || { echo "reproduce_paper: another run (or a training it started, still running) holds $WORK/.lock" >&2; exit 1; }
rm -f "$RUN"/*.pid "$RUN"/times.* "$RUN/STOP"
if [ -f "$WORK/config.txt" ]; then
  if ! diff <(grep -v '^INVOCATION=' "$WORK/config.txt") <(config_text) > /dev/null; then
    echo "reproduce_paper: $WORK was made with another configuration:" >&2
    diff <(grep -v '^INVOCATION=' "$WORK/config.txt") <(config_text) >&2 || true
    echo "use another --work folder (or delete this one)" >&2
    exit 2
  fi
else
  config_text > "$WORK/config.txt"
fi
emit_plan > "$WORK/plan.tsv"
if [ "$MODE" = quick ]; then  # the full run's plan and sizes, for the collector's time projection
  ( load_config full; MODE=full; emit_plan > "$WORK/plan_full.tsv"; config_text > "$WORK/config_full.txt" )
fi
if [ "$COLLECT_ONLY" = 1 ]; then collect; cat "$LOGS/collect.log" | tail -1; exit 0; fi

SESSION_START=$(date +%s); SESSION_START_UTC=$(date -u +%FT%TZ); LOAD0="$(cut -d' ' -f1-3 /proc/loadavg)"
[ -f "$LOGS/sessions.tsv" ] || printf 'start_utc\tend_utc\twall_s\texit\tload_start\tload_end\tmode\n' > "$LOGS/sessions.tsv"
finish() {
  local rc=$?
  trap - EXIT INT TERM
  while [ -n "$(jobs -rp)" ]; do wait 2>/dev/null || true; done
  [ "$STOP" = 1 ] && rc=130
  printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$SESSION_START_UTC" "$(date -u +%FT%TZ)" "$(( $(date +%s) - SESSION_START ))" \
    "$rc" "$LOAD0" "$(cut -d' ' -f1-3 /proc/loadavg)" "$MODE" >> "$LOGS/sessions.tsv"
  collect
  say "session ends (exit $rc); results: $RESULTS"
  exit "$rc"
}
trap on_signal INT TERM
trap finish EXIT
write_versions
say "mode $MODE, $JOBS side by side, padepth $PADEPTH"

build_benchmark
for ((r = 1; r <= $(max_seed); r++)); do
  [ "$STOP" = 1 ] && break
  jobs_list=()
  [ "$r" = 1 ] && jobs_list+=("train_pose")
  for c in "${CONFIGS[@]}"; do
    read -r table trainset arch mode method sc <<< "$c"
    for seed in $(seeds_of "$sc"); do
      [ "$seed" = "$r" ] && jobs_list+=("job_config $table $trainset $arch $mode $seed")
    done
  done
  say "seed round $r: ${#jobs_list[@]} jobs"
  run_pool "${jobs_list[@]}"
  [ "$STOP" = 1 ] && break
  extras=()
  for seed in $SEEDS_MAIN; do [ "$seed" = "$r" ] && extras+=("job_cpp_extras $seed"); done
  [ "${#extras[@]}" -gt 0 ] && run_pool "${extras[@]}"
  collect
done
if [ -s "$LOGS/failed.txt" ] && [ "$STOP" = 0 ]; then
  say "some steps failed (see $LOGS/failed.txt); rerun to retry them"
  exit 1
fi
exit 0

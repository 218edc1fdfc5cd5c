#!/usr/bin/env bash
# Side experiment of the paper reproduction (docs/RESULTS.md, "PDA and training length"): does PDA's
# deficit on Natural training shrink with longer training? Continues the full run's seed-1 Vanilla and
# PDA UNets (Natural train, 1000 steps) to --steps optimiser steps with the very same flags, compares
# their validation losses step by step, then scores the models selected on validation on the two test
# sets. Runs on copies: the full run's models and tables stay as they are.
#
#   scripts/pda_training_length.sh [--work build_paper/full] [--out build_paper/pda_length] [--steps 2000]
#
# Needs a finished seed-1 Vanilla and PDA of the full run (scripts/reproduce_paper.sh). Resumable and
# extendable: rerunning (with the same or a larger --steps) continues from the checkpoints in --out;
# the training logs accumulate, so the validation table covers every step since the full run's.
# PADEPTH selects the padepth binary as in reproduce_paper.sh.
set -euo pipefail

root="$(cd "$(dirname "$0")/.." && pwd)"
work="$root/build_paper/full"
out="$root/build_paper/pda_length"
steps=2000
while [[ $# -gt 0 ]]; do
  case "$1" in
    --work) work="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --steps) steps="$2"; shift 2 ;;
    -h|--help) sed -n 2,12p "$0"; exit 0 ;;
    *) echo "pda_training_length.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
padepth="${PADEPTH:-$root/devel/lib/pose_aware_depth/padepth}"
[[ -x "$padepth" ]] || { echo "pda_training_length.sh: no padepth at '$padepth' (build with scripts/build.sh or set PADEPTH)" >&2; exit 1; }
# The same command and numbers the full run trained with: its command from the shared definition, its
# sizes from its config, rather than repeating either.
# shellcheck source=paper_commands.sh
. "$root/scripts/paper_commands.sh"
config="$work/config.txt"
[[ -f "$config" ]] || { echo "pda_training_length.sh: '$config' not found: run scripts/reproduce_paper.sh first (or pass --work)" >&2; exit 1; }
# KEY=value lines; some values hold spaces (seed lists), so read the keys needed instead of sourcing.
cfg() {
  local v
  v="$(sed -n "s/^$1=//p" "$config" | tail -n 1)"
  [[ -n "$v" ]] || { echo "pda_training_length.sh: '$config' has no $1" >&2; exit 1; }
  printf '%s' "$v"
}
STEPS="$(cfg STEPS)"; BASE="$(cfg BASE)"; POOLINGS="$(cfg POOLINGS)"; W="$(cfg W)"; H="$(cfg H)"
VAL_EVERY="$(cfg VAL_EVERY)"; BATCH="$(cfg BATCH)"; LR="$(cfg LR)"
if ! [[ "$steps" =~ ^[0-9]+$ ]] || (( steps <= STEPS )); then
  echo "pda_training_length.sh: --steps $steps must be a whole number above the full run's $STEPS" >&2; exit 2
fi
mkdir -p "$out"
lists="$work/bench/lists"

for mode in vanilla pda; do
  name="natural-unet-$mode-s1"
  src="$work/models/$name.pt"
  if [[ ! -f "$src.done" ]]; then
    echo "pda_training_length.sh: $src is not finished yet: let reproduce_paper.sh train it first" >&2; exit 1
  fi
  # Start from the full run's checkpoint once; later calls resume from our own copy.
  [[ -f "$out/$name.pt.ckpt" ]] || cp "$src" "$src.ckpt" "$out/"
done

train_one() {
  local mode="$1" name="natural-unet-$1-s1"
  [[ -f "$out/$name.pt.done.$steps" ]] && return 0
  local argv=()
  paper_train_argv argv "$padepth" "$work/bench/data" "$lists" natural unet "$mode" 1 "$steps" "$out/$name.pt"
  # Not --quiet: the validation table below is read from these logs.
  "${argv[@]}" --resume >> "$out/$mode.train.log" 2>&1
  touch "$out/$name.pt.done.$steps"
}
train_one vanilla & vanilla_pid=$!
train_one pda & pda_pid=$!
# A stopped or failed training must not be scored as if it had reached --steps.
rc=0
wait "$vanilla_pid" || rc=$?
wait "$pda_pid" || rc=$?
if (( rc != 0 )); then
  echo "pda_training_length.sh: a training stopped (exit $rc; logs in $out); rerun the same command to continue from its checkpoint" >&2
  exit "$rc"
fi

for mode in vanilla pda; do
  name="natural-unet-$mode-s1"
  for t in natural_test uniform_test; do
    json="$out/$name-$steps--$t.json"
    [[ -f "$json" ]] && continue
    paper_eval_argv argv "$padepth" "$out/$name.pt" "$work/bench/data" "$lists/$t.txt" "$json.tmp"
    "${argv[@]}" > /dev/null
    mv "$json.tmp" "$json"
  done
done

/usr/bin/python3 - "$out" "$steps" <<'EOF'
import json, re, sys
out, steps = sys.argv[1], sys.argv[2]
hist = {}
for mode in ("vanilla", "pda"):
    text = open(f"{out}/{mode}.train.log", encoding="utf-8", errors="replace").read().replace("\r", "\n")
    hist[mode] = {int(s): float(v) for s, v in re.findall(r"validation at step (\d+): loss ([0-9.eE+-]+)", text)}
print(f"validation loss (L1, normalised depth, natural_val), steps after the full run's checkpoint:")
print("| step | Vanilla | PDA | PDA - Vanilla |\n|---|---|---|---|")
for s in sorted(set(hist["vanilla"]) & set(hist["pda"])):
    v, p = hist["vanilla"][s], hist["pda"][s]
    print(f"| {s} | {v:.4f} | {p:.4f} | {p - v:+.4f} |")
print(f"\npooled AbsRel of the models selected on validation (best validation loss up to step {steps}):")
print("| model | natural_test | uniform_test |\n|---|---|---|")
for mode in ("vanilla", "pda"):
    cells = []
    for t in ("natural_test", "uniform_test"):
        j = json.load(open(f"{out}/natural-unet-{mode}-s1-{steps}--{t}.json"))
        cells.append(f"{j['metrics']['pooled']['abs_rel']:.4f}")
    print(f"| {mode} | " + " | ".join(cells) + " |")
EOF

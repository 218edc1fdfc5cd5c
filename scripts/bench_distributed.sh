#!/bin/bash
# Data-parallel training throughput (docs/PERFORMANCE.md, "Data-parallel training"): samples per second
# of 1 process x 1 thread, 1 process x 2 threads and 2 ranks x 1 thread (padepth train --nproc 2), the
# default UNet (base 16, 3 poolings, mode cpp) at 160 x 120, one data worker per rank, global batch 8.
# The three configurations run interleaved, REPEATS times each; the script prints every run and the
# median per configuration, and the communication time per step of the 2-rank runs.
# Usage: scripts/bench_distributed.sh [WORKDIR] (default: a temporary folder); STEPS, REPEATS override.
set -euo pipefail
export PATH="/usr/bin:$PATH"
# shellcheck source=scripts/build_paths.sh
source "$(dirname "${BASH_SOURCE[0]}")/build_paths.sh"
PADEPTH="${PADEPTH:-$PADEPTH_BIN}"
STEPS="${STEPS:-12}"
REPEATS="${REPEATS:-3}"
WORK="${1:-$(mktemp -d /tmp/padepth_bench_dist_XXXXXX)}"
mkdir -p "$WORK"
if [ ! -f "$WORK/data/frames.csv" ]; then
  "$PADEPTH" synth --preset interiornet --count 120 --seed 1 --width 160 --height 120 --fx 150 \
    --out "$WORK/data" --quiet > /dev/null
fi
if [ ! -f "$WORK/unet.pt" ]; then
  /usr/bin/python3 "$PADEPTH_ROOT/scripts/make_models.py" --arch unet --encoding cpp --width 160 --height 120 \
    --base 16 --poolings 3 --seed 1 --out "$WORK/unet.pt" > /dev/null
fi
common=(train --data "$WORK/data" --train-list splits/train.txt --val-list splits/val.txt --mode cpp
        --init "$WORK/unet.pt" --workers 1 --seed 1 --epochs 1000 --max-steps "$STEPS" --val-every 100000 --quiet)
run() {  # name, extra flags...
  local name=$1; shift
  local log="$WORK/$name.log"
  OMP_WAIT_POLICY=PASSIVE "$PADEPTH" "${common[@]}" --out "$WORK/$name.pt" "$@" > "$log" 2>&1
  local sps
  if grep -q "data parallel" "$log"; then
    sps=$(sed -n 's/.*about \([0-9.]*\) inputs\/s over all ranks.*/\1/p' "$log")
    comm=$(sed -n 's/.*global batch [0-9]*; \([0-9.]*\) s per step in collectives.*(\([0-9.]*\) %.*/\1 s (\2 %)/p' "$log")
  else
    sps=$(sed -n 's/^  \([0-9.]*\) inputs\/s.*/\1/p' "$log")
    comm="-"
  fi
  local step
  step=$(sed -n 's/.*per step: \([0-9.]*\) s compute.*/\1/p' "$log")
  echo "$name $sps $step $comm"
}
: > "$WORK/results.txt"
for rep in $(seq "$REPEATS"); do
  for cfg in p1t1 p1t2 r2t1; do
    rm -f "$WORK/$cfg.pt" "$WORK/$cfg.pt.ckpt"
    case $cfg in
      p1t1) line=$(run p1t1 --threads 1 --batch 8) ;;
      p1t2) line=$(run p1t2 --threads 2 --batch 8) ;;
      r2t1) line=$(run r2t1 --threads 1 --batch 4 --nproc 2) ;;
    esac
    echo "run $rep: $line (load $(cut -d' ' -f1 /proc/loadavg))" | tee -a "$WORK/results.txt"
  done
done
echo "medians (samples/s):"
for cfg in p1t1 p1t2 r2t1; do
  grep " $cfg " "$WORK/results.txt" | awk '{print $4}' | sort -g | awk -v c="$cfg" \
    '{v[NR]=$1} END {m = NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2; print "  " c, m}'
done

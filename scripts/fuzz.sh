#!/bin/bash
# Builds the libFuzzer targets (fuzz/fuzz_*.cpp, one per reader) with clang++ in build_fuzz/ and runs
# each for SECONDS (default 60) from its seed corpus in fuzz/corpus/<reader>/; new inputs that reach new
# code go to build_fuzz/corpus/<reader>/ (not into the repository). Exits non-zero when a target
# crashes, leaks, trips AddressSanitizer / UndefinedBehaviorSanitizer or breaks one of its properties;
# the input that did is saved as build_fuzz/crashes/<reader>/crash-* (make it a regression test).
#   scripts/fuzz.sh [SECONDS] [TARGET...]     e.g. scripts/fuzz.sh 10; scripts/fuzz.sh 600 npy tiff
# Environment: BUILD_DIR (default build_fuzz/), JOBS, FUZZ_RSS_LIMIT_MB (default 2048).
set -uo pipefail
PADEPTH_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${BUILD_DIR:-$PADEPTH_ROOT/build_fuzz}"
# shellcheck source=scripts/build_paths.sh
source "$PADEPTH_ROOT/scripts/build_paths.sh"
export BUILD_DIR DEVEL_DIR
export PATH="/usr/bin:$PATH"
seconds="${1:-60}"
shift || true
case "$seconds" in ''|*[!0-9]*) echo "fuzz.sh: SECONDS must be a whole number, got '$seconds'" >&2; exit 2 ;; esac
if ! command -v clang++ > /dev/null; then
  echo "fuzz.sh: clang++ is missing (apt-get install clang libfuzzer-14-dev; scripts/install_deps.sh has them)" >&2
  exit 1
fi
t0=$(date +%s)
CXX=clang++ PADEPTH_BUILD_TARGETS=padepth_fuzzers "$PADEPTH_ROOT/scripts/build.sh" \
  -DCMAKE_CXX_COMPILER=clang++ -DPADEPTH_BUILD_FUZZERS=ON -DPADEPTH_SANITIZE="address;undefined" \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCATKIN_ENABLE_TESTING=OFF -DPADEPTH_BUILD_BENCHMARKS=OFF ||
  { echo "fuzz.sh: building the fuzz targets failed" >&2; exit 1; }
t1=$(date +%s)
echo "fuzz.sh: built in $((t1 - t0)) s"

targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  for src in "$PADEPTH_ROOT"/fuzz/fuzz_*.cpp; do n=$(basename "$src" .cpp); targets+=("${n#fuzz_}"); done
fi
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:allocator_may_return_null=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
failed=()
for t in "${targets[@]}"; do
  exe="$BUILD_DIR/fuzz/fuzz_$t"
  seeds="$PADEPTH_ROOT/fuzz/corpus/$t"
  work="$BUILD_DIR/corpus/$t"
  crashes="$BUILD_DIR/crashes/$t"
  mkdir -p "$work" "$crashes"
  [ -x "$exe" ] || { echo "fuzz.sh: no target $exe" >&2; failed+=("$t"); continue; }
  dict=()
  [ -f "$PADEPTH_ROOT/fuzz/$t.dict" ] && dict=(-dict="$PADEPTH_ROOT/fuzz/$t.dict")
  echo "fuzz.sh: $t for $seconds s"
  # -close_fd_mask=3: the readers' own output stays out of the log; libFuzzer's report is kept.
  if "$exe" "$work" "$seeds" -max_total_time="$seconds" -timeout=10 -rss_limit_mb="${FUZZ_RSS_LIMIT_MB:-2048}" \
      -max_len=65536 -print_final_stats=1 -artifact_prefix="$crashes/" "${dict[@]}" > "$BUILD_DIR/fuzz_$t.log" 2>&1; then
    grep -E "^stat::number_of_executed_units|^stat::new_units_added|cov:" "$BUILD_DIR/fuzz_$t.log" | tail -n 3
  else
    echo "fuzz.sh: $t FAILED (see $BUILD_DIR/fuzz_$t.log; input saved in $crashes/)" >&2
    tail -n 40 "$BUILD_DIR/fuzz_$t.log" >&2
    failed+=("$t")
  fi
done
echo "fuzz.sh: ${#targets[@]} targets, ${#failed[@]} failed${failed:+: ${failed[*]}}; total $(($(date +%s) - t0)) s"
[ ${#failed[@]} -eq 0 ]

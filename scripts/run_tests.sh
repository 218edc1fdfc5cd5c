#!/bin/bash
# The README's test command: installs the Debian packages (unattended), builds the package the way a
# ROS user does, in a catkin workspace (scripts/catkin_workspace.sh: WS/src/pose_aware_depth holds a
# copy of this checkout, `catkin_make` Release; WS defaults to build/.catkin_ws), runs every test
# (gtest and rostest) in that workspace and exits non-zero when any test fails or none ran.
# `catkin_make run_tests` style targets exit 0 on failures, so the verdict comes from
# catkin_test_results over the XML results (TOOLCHAIN.md pitfall 10).
# Environment: PADEPTH_TEST_WS (the workspace), JOBS (compile jobs, default: all cores).
#
#   --sanitize            AddressSanitizer + UndefinedBehaviorSanitizer build in build_sanitize/ (devel
#                         space inside it); runs the gtest suites test_core and test_ros_unit (and the
#                         padepth runs they make) with every finding fatal. The LibTorch layer's own
#                         library is built without sanitizers (its Torch files are most of the build).
#   --with-torch-tests    with --sanitize: instrument the LibTorch layer too and also run test_inference
#                         (slow: each Torch file ~10 s, 1 GB to build).
#   --sanitize=core       the same, core layer alone (no ROS, no Torch) in build_sanitize_core/: test_core
#                         only, a few minutes from scratch (what CI runs; the full --sanitize build takes
#                         over an hour on 2 cores; docs/TESTING.md, "Sanitizers and fuzzing").
#   --sanitize=thread     ThreadSanitizer build in build_tsan/ (core only, no Torch: Debian's LibTorch and
#                         its OpenMP are not instrumented); runs test_threads (the worker hand-off tests).
# Suppressions (third-party code only, each with its reason) are in test/sanitizers/.
set -uo pipefail
mode=all
with_torch=0
for arg in "$@"; do
  case "$arg" in
    --sanitize|--sanitize=address) mode=asan ;;
    --sanitize=core) mode=asan_core ;;
    --sanitize=thread) mode=tsan ;;
    --with-torch-tests) with_torch=1 ;;
    -h|--help) sed -n '2,19p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "run_tests: unknown argument '$arg' (see --help)" >&2; exit 2 ;;
  esac
done
if [ "$with_torch" = 1 ] && [ "$mode" != asan ]; then
  echo "run_tests: --with-torch-tests goes with --sanitize" >&2; exit 2
fi
PADEPTH_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
ROOT="$PADEPTH_ROOT"
WS="${PADEPTH_TEST_WS:-$ROOT/build/.catkin_ws}"
export PATH="/usr/bin:$PATH"
# One LibTorch/OpenMP thread pool per process must not spin while the other test processes run.
export OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-PASSIVE}"
export ROS_HOSTNAME=localhost ROS_MASTER_URI="${ROS_MASTER_URI:-http://localhost:11311}"
JOBS="${JOBS:-$(nproc)}"

"$ROOT/scripts/install_deps.sh" || { echo "run_tests: dependency install failed" >&2; exit 1; }

if [ "$mode" != all ]; then
case "$mode" in
  asan) BUILD_DIR="${PADEPTH_SANITIZE_BUILD_DIR:-$PADEPTH_ROOT/build_sanitize}" ;;
  asan_core) BUILD_DIR="${PADEPTH_SANITIZE_CORE_BUILD_DIR:-$PADEPTH_ROOT/build_sanitize_core}" ;;
  tsan) BUILD_DIR="${PADEPTH_TSAN_BUILD_DIR:-$PADEPTH_ROOT/build_tsan}" ;;
esac
# shellcheck source=scripts/build_paths.sh
source "$ROOT/scripts/build_paths.sh"
export BUILD_DIR DEVEL_DIR  # scripts/build.sh reads them
fi

# The tests and every program they start make their scratch files under one fresh folder (TMPDIR), so
# that a run leaves nothing in the system's temp folder and a test that does not clean up is named
# (test/common/scratch_dir.h removes the tests' folders; PADEPTH_KEEP_TEST_FILES=1 keeps them, and
# the check with them).
scratch_begin() {
  TEST_TMP="$1"
  rm -rf "$TEST_TMP" && mkdir -p "$TEST_TMP" || { echo "run_tests: cannot make $TEST_TMP" >&2; return 1; }
  export TMPDIR="$TEST_TMP"
}
scratch_check() {
  [ -n "${PADEPTH_KEEP_TEST_FILES:-}" ] && return 0
  local left
  left=$(find "$TEST_TMP" -mindepth 1 -maxdepth 1 -printf '%f\n' | sort | head -n 20)
  if [ -n "$left" ]; then
    echo "run_tests: the tests left these in $TEST_TMP; each test must remove its scratch files:" >&2
    echo "$left" | sed 's/^/  /' >&2
    return 1
  fi
  rm -rf "$TEST_TMP"
}

# Sanitizer runs: build the named gtest suites in their own folder, run them one by one. A finding
# exits with status 86, which no test expects from padepth, so a report inside a padepth run that a
# test makes fails that test too.
run_sanitized() {
  local flags="$1"; shift
  local suites=("$@")
  local t0 t1 t2 failed=0
  t0=$(date +%s)
  # build.sh passes cmake arguments on the first configure only; a kept build folder takes this run's
  # choices (e.g. --with-torch-tests after a run without) here.
  if [ -f "$BUILD_DIR/CMakeCache.txt" ] && [ ${#EXTRA_CMAKE_ARGS[@]} -gt 0 ]; then
    cmake -B "$BUILD_DIR" "${EXTRA_CMAKE_ARGS[@]}" > /dev/null || { echo "run_tests: cmake reconfigure of $BUILD_DIR failed" >&2; return 1; }
  fi
  if ! PADEPTH_BUILD_TARGETS="${suites[*]}" "$ROOT/scripts/build.sh" -DPADEPTH_SANITIZE="$flags" \
      -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPADEPTH_BUILD_BENCHMARKS=OFF "${EXTRA_CMAKE_ARGS[@]}"; then
    echo "run_tests: sanitizer build failed" >&2; return 1
  fi
  t1=$(date +%s)
  # shellcheck disable=SC1091
  set +u; source "$DEVEL_DIR/setup.bash"; set -u
  rm -rf "$BUILD_DIR/test_results"; mkdir -p "$BUILD_DIR/test_results"
  scratch_begin "$BUILD_DIR/test_tmp" || return 1
  local sup="$ROOT/test/sanitizers"
  export ASAN_OPTIONS="exitcode=86:halt_on_error=1:detect_leaks=1:strict_string_checks=1:check_initialization_order=1:suppressions=$sup/asan.supp"
  export LSAN_OPTIONS="suppressions=$sup/lsan.supp:print_suppressions=0"
  export UBSAN_OPTIONS="exitcode=86:halt_on_error=1:print_stacktrace=1:suppressions=$sup/ubsan.supp"
  export TSAN_OPTIONS="exitcode=86:halt_on_error=1:second_deadlock_stack=1:suppressions=$sup/tsan.supp"
  for s in "${suites[@]}"; do
    echo "run_tests: $s ($flags)"
    if ! "$DEVEL_DIR/lib/pose_aware_depth/$s" --gtest_output="xml:$BUILD_DIR/test_results/$s.xml"; then
      echo "run_tests: $s FAILED under $flags" >&2; failed=1
    fi
  done
  scratch_check || failed=1
  t2=$(date +%s)
  echo "run_tests: $flags: build $((t1 - t0)) s, tests $((t2 - t1)) s, total $((t2 - t0)) s"
  /usr/bin/python3 "$ROOT/scripts/count_test_results.py" "$BUILD_DIR/test_results" || failed=1
  return "$failed"
}

EXTRA_CMAKE_ARGS=()
case "$mode" in
  asan)
    suites=(test_core test_ros_unit)
    # Without --with-torch-tests the LibTorch layer's library is built uninstrumented: the ROS tests
    # link it, and its Torch files would be most of the build.
    EXTRA_CMAKE_ARGS=(-DPADEPTH_SANITIZE_TORCH_LAYER=OFF)
    [ "$with_torch" = 1 ] && { suites+=(test_inference); EXTRA_CMAKE_ARGS=(-DPADEPTH_SANITIZE_TORCH_LAYER=ON); }
    run_sanitized "address;undefined" "${suites[@]}"; exit $? ;;
  asan_core)
    EXTRA_CMAKE_ARGS=(-DPADEPTH_WITH_TORCH=OFF -DPADEPTH_WITH_ROS=OFF)
    run_sanitized "address;undefined" test_core; exit $? ;;
  tsan)
    EXTRA_CMAKE_ARGS=(-DPADEPTH_WITH_TORCH=OFF -DPADEPTH_WITH_ROS=OFF)
    run_sanitized "thread" test_threads; exit $? ;;
esac

start=$(date +%s)
JOBS="$JOBS" "$ROOT/scripts/catkin_workspace.sh" "$WS" || { echo "run_tests: catkin_make in $WS failed" >&2; exit 1; }

# shellcheck disable=SC1091
set +u; source "$WS/devel/setup.bash"; set -u
rm -rf "$WS/build/test_results"
# Compile the test executables in parallel, then run them one at a time (rostests share a port).
cmake --build "$WS/build" --target tests -j "$JOBS"
echo "run_tests: workspace built in $(( $(date +%s) - start )) s"
scratch_begin "$WS/build/test_tmp" || exit 1
cmake --build "$WS/build" --target run_tests -- -j1
build_rc=$?
scratch_check
scratch_rc=$?
catkin_test_results --verbose "$WS/build/test_results" > "$WS/build/test_summary.txt" 2>&1
verdict=$?
tail -n 30 "$WS/build/test_summary.txt"
/usr/bin/python3 "$ROOT/scripts/count_test_results.py" "$WS/build/test_results"
count_rc=$?
echo "run_tests: $(( $(date +%s) - start )) s in all"
if [ "$build_rc" -ne 0 ]; then echo "run_tests: building or running the tests failed (exit $build_rc; see above)" >&2; exit 1; fi
if [ "$verdict" -ne 0 ] || [ "$count_rc" -ne 0 ] || [ "$scratch_rc" -ne 0 ]; then exit 1; fi
exit 0

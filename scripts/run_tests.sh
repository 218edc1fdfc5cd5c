#!/bin/bash
# The README's test command: installs the Debian packages (unattended), builds Release in build/,
# runs every test (gtest and rostest) and exits non-zero when any test fails or none ran.
# `catkin_make run_tests` style targets exit 0 on failures, so the verdict comes from
# catkin_test_results over the XML results (TOOLCHAIN.md pitfall 10).
set -uo pipefail
# shellcheck source=scripts/build_paths.sh
source "$(dirname "${BASH_SOURCE[0]}")/build_paths.sh"
ROOT="$PADEPTH_ROOT"
export BUILD_DIR DEVEL_DIR
export PATH="/usr/bin:$PATH"
# One LibTorch/OpenMP thread pool per process must not spin while the other test processes run.
export OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-PASSIVE}"
export ROS_HOSTNAME=localhost ROS_MASTER_URI="${ROS_MASTER_URI:-http://localhost:11311}"

"$ROOT/scripts/install_deps.sh" || { echo "run_tests: dependency install failed" >&2; exit 1; }
"$ROOT/scripts/build.sh" || { echo "run_tests: build failed" >&2; exit 1; }

# shellcheck disable=SC1091
set +u; source "$DEVEL_DIR/setup.bash"; set -u
rm -rf "$BUILD_DIR/test_results"
# Compile the test executables in parallel, then run them one at a time (rostests share a port).
cmake --build "$BUILD_DIR" --target tests -j "${JOBS:-$(nproc)}"
cmake --build "$BUILD_DIR" --target run_tests -- -j1
build_rc=$?
catkin_test_results --verbose "$BUILD_DIR/test_results" > "$BUILD_DIR/test_summary.txt" 2>&1
verdict=$?
tail -n 30 "$BUILD_DIR/test_summary.txt"
/usr/bin/python3 "$ROOT/scripts/count_test_results.py" "$BUILD_DIR/test_results"
count_rc=$?
if [ "$build_rc" -ne 0 ]; then echo "run_tests: building or running the tests failed (exit $build_rc; see above)" >&2; exit 1; fi
if [ "$verdict" -ne 0 ] || [ "$count_rc" -ne 0 ]; then exit 1; fi
exit 0

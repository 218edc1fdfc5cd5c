#!/bin/bash
# The README's test command: installs the Debian packages (unattended), builds the package the way a
# ROS user does, in a catkin workspace (scripts/catkin_workspace.sh: WS/src/pose_aware_depth holds a
# copy of this checkout, `catkin_make` Release; WS defaults to build/catkin_ws), runs every test
# (gtest and rostest) in that workspace and exits non-zero when any test fails or none ran.
# `catkin_make run_tests` style targets exit 0 on failures, so the verdict comes from
# catkin_test_results over the XML results (TOOLCHAIN.md pitfall 10).
# Environment: PADEPTH_TEST_WS (the workspace), JOBS (compile jobs, default: all cores).
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
WS="${PADEPTH_TEST_WS:-$ROOT/build/catkin_ws}"
export PATH="/usr/bin:$PATH"
# One LibTorch/OpenMP thread pool per process must not spin while the other test processes run.
export OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-PASSIVE}"
export ROS_HOSTNAME=localhost ROS_MASTER_URI="${ROS_MASTER_URI:-http://localhost:11311}"
JOBS="${JOBS:-$(nproc)}"

"$ROOT/scripts/install_deps.sh" || { echo "run_tests: dependency install failed" >&2; exit 1; }
start=$(date +%s)
JOBS="$JOBS" "$ROOT/scripts/catkin_workspace.sh" "$WS" || { echo "run_tests: catkin_make in $WS failed" >&2; exit 1; }

# shellcheck disable=SC1091
set +u; source "$WS/devel/setup.bash"; set -u
rm -rf "$WS/build/test_results"
# Compile the test executables in parallel, then run them one at a time (rostests share a port).
cmake --build "$WS/build" --target tests -j "$JOBS"
echo "run_tests: workspace built in $(( $(date +%s) - start )) s"
cmake --build "$WS/build" --target run_tests -- -j1
build_rc=$?
catkin_test_results --verbose "$WS/build/test_results" > "$WS/build/test_summary.txt" 2>&1
verdict=$?
tail -n 30 "$WS/build/test_summary.txt"
/usr/bin/python3 "$ROOT/scripts/count_test_results.py" "$WS/build/test_results"
count_rc=$?
echo "run_tests: $(( $(date +%s) - start )) s in all"
if [ "$build_rc" -ne 0 ]; then echo "run_tests: building or running the tests failed (exit $build_rc; see above)" >&2; exit 1; fi
if [ "$verdict" -ne 0 ] || [ "$count_rc" -ne 0 ]; then exit 1; fi
exit 0

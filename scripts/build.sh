#!/bin/bash
# Configures and builds pose_aware_depth (Release) as a standalone catkin package: all three layers
# (core, LibTorch, ROS), the CMake default. CMake builds in $BUILD_DIR (default build/), the catkin
# devel space goes to $DEVEL_DIR (default devel/; see scripts/build_paths.sh). In a catkin workspace
# use catkin_make / catkin build instead: they build the same targets. Extra arguments go to cmake on
# the first configure (e.g. -DPADEPTH_WITH_ROS=OFF -DPADEPTH_WITH_TORCH=OFF: core only).
# ccache, when installed, is used as the compiler launcher (PADEPTH_CCACHE=0: off).
# PADEPTH_BUILD_TARGETS="a b": build only these targets (and what they need) instead of all.
set -euo pipefail
# shellcheck source=scripts/build_paths.sh
source "$(dirname "${BASH_SOURCE[0]}")/build_paths.sh"
ROOT="$PADEPTH_ROOT"
# Debian's python3 must come first: a pyenv python3 on PATH lacks catkin_pkg (TOOLCHAIN.md pitfall 1).
export PATH="/usr/bin:$PATH"
JOBS="${JOBS:-$(nproc)}"
launcher=()
if [ "${PADEPTH_CCACHE:-1}" != "0" ] && command -v ccache > /dev/null; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi
mkdir -p "$BUILD_DIR" "$DEVEL_DIR"
# Build outputs are not package sources: catkin, catkin_lint and rospack skip folders holding this file.
touch "$BUILD_DIR/CATKIN_IGNORE" "$DEVEL_DIR/CATKIN_IGNORE"
if [ ! -f "$BUILD_DIR/CMakeCache.txt" ]; then
  if ! cmake -S "$ROOT" -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release \
      -DPYTHON_EXECUTABLE=/usr/bin/python3 -DPython3_EXECUTABLE=/usr/bin/python3 \
      -DCATKIN_DEVEL_PREFIX="$DEVEL_DIR" "${launcher[@]}" "$@"; then
    # A failed configure leaves a cache that poisons the next attempt.
    rm -rf "$BUILD_DIR"
    echo "build.sh: cmake configure failed (see above); removed $BUILD_DIR" >&2
    exit 1
  fi
fi
targets=()
# shellcheck disable=SC2206
if [ -n "${PADEPTH_BUILD_TARGETS:-}" ]; then targets=(--target ${PADEPTH_BUILD_TARGETS}); fi
cmake --build "$BUILD_DIR" -j "$JOBS" "${targets[@]}"
echo "build.sh: built in $BUILD_DIR; devel space $DEVEL_DIR; padepth is $PADEPTH_BIN"

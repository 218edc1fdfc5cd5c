# Sourced by the scripts: where scripts/build.sh builds and where its catkin devel space lies.
#   BUILD_DIR  the CMake build folder (default: build/ in the package)
#   DEVEL_DIR  the catkin devel space (default: devel/ beside the default build/, else $BUILD_DIR/devel)
# The default devel space is not under build/: rosrun ignores every file below <package>/build/, so a
# devel space there gives "Couldn't find executable named padepth". The layout is a catkin
# workspace's (build/ and devel/ side by side), inside the package folder.
# shellcheck shell=bash
PADEPTH_ROOT="${PADEPTH_ROOT:-$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)}"
if [ -z "${BUILD_DIR:-}" ]; then
  BUILD_DIR="$PADEPTH_ROOT/build"
  DEVEL_DIR="${DEVEL_DIR:-$PADEPTH_ROOT/devel}"
else
  DEVEL_DIR="${DEVEL_DIR:-$BUILD_DIR/devel}"
fi
PADEPTH_BIN="$DEVEL_DIR/lib/pose_aware_depth/padepth"

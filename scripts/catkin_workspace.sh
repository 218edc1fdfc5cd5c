#!/bin/bash
# Builds pose_aware_depth the way a ROS user does: a catkin workspace WS (default build/.catkin_ws)
# whose src/pose_aware_depth holds a copy of this checkout's files (tracked and untracked, not
# ignored), then `catkin_make` (Release) in WS. Rerunning refreshes the copy (rsync keeps the times of
# unchanged files, so the rebuild is incremental). The test suite runs in this workspace
# (scripts/run_tests.sh): rosrun, roslaunch, rostest and pluginlib see the package exactly as in a
# user's workspace. The default folder's name starts with a dot because roslaunch finds a package's
# launch files by walking its whole folder, skipping only dot-folders: a copy anywhere else inside the
# checkout makes `roslaunch pose_aware_depth depth.launch` from the checkout fail with "multiple files
# named [depth.launch]" (checked below). Extra arguments go to catkin_make (e.g. a target: `tests`, `run_tests`).
# Environment: JOBS (default: all cores), PADEPTH_CCACHE=0 to build without ccache, CATKIN_TOOL=build to
# build with catkin-tools (`catkin build`, its own build/ and devel/ layout) instead of catkin_make.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
WS="${1:-$ROOT/build/.catkin_ws}"
shift || true
export PATH="/usr/bin:$PATH"
JOBS="${JOBS:-$(nproc)}"
CATKIN_TOOL="${CATKIN_TOOL:-make}"
case "$CATKIN_TOOL" in
  make) command -v catkin_make > /dev/null || { echo "catkin_workspace: catkin_make not found; run scripts/install_deps.sh" >&2; exit 1; } ;;
  build) command -v catkin > /dev/null || { echo "catkin_workspace: catkin (catkin-tools) not found; run scripts/install_deps.sh" >&2; exit 1; } ;;
  *) echo "catkin_workspace: CATKIN_TOOL must be make or build, got '$CATKIN_TOOL'" >&2; exit 2 ;;
esac
command -v rsync > /dev/null || { echo "catkin_workspace: rsync not found; run scripts/install_deps.sh" >&2; exit 1; }
mkdir -p "$WS/src/pose_aware_depth"
list="$(mktemp)"
trap 'rm -f "$list"' EXIT
if git -C "$ROOT" rev-parse --is-inside-work-tree > /dev/null 2>&1; then
  git -C "$ROOT" ls-files -z --cached --others --exclude-standard > "$list"
else
  # Not a git checkout (a source tarball): everything but build outputs.
  (cd "$ROOT" && find . -path ./build -prune -o -path ./devel -prune -o -path ./install -prune \
      -o -path './build_*' -prune -o -path ./demo_out -prune -o -path ./.git -prune -o -type f -printf '%P\0') > "$list"
fi
rsync -a --from0 --files-from="$list" "$ROOT/" "$WS/src/pose_aware_depth/"
# Files that left the checkout leave the copy too (rsync --files-from deletes nothing).
wanted="$(mktemp)"; present="$(mktemp)"
trap 'rm -f "$list" "$wanted" "$present"' EXIT
sort -z "$list" > "$wanted"
(cd "$WS/src/pose_aware_depth" && find . -type f -printf '%P\0' | sort -z) > "$present"
(cd "$WS/src/pose_aware_depth" && comm -z -23 "$present" "$wanted" | xargs -0 -r rm -f --)
args=(-DCMAKE_BUILD_TYPE=Release -DPYTHON_EXECUTABLE=/usr/bin/python3 -DPython3_EXECUTABLE=/usr/bin/python3)
if [ "${PADEPTH_CCACHE:-1}" != "0" ] && command -v ccache > /dev/null; then
  args+=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi
cd "$WS"
if [ "$CATKIN_TOOL" = build ]; then
  [ -d .catkin_tools ] || catkin init > /dev/null
  catkin config --cmake-args "${args[@]}" > /dev/null
  catkin build --no-status -j"$JOBS" "$@"
else
  catkin_make "${args[@]}" -j"$JOBS" "$@"
fi
# The checkout itself must still resolve its launch files to one file each (see above).
if [ -f "$ROOT/package.xml" ]; then
  ROS_PACKAGE_PATH="$ROOT" /usr/bin/python3 - "$ROOT" <<'PY' || exit 1
import sys, roslib.packages
matches = roslib.packages.find_resource("pose_aware_depth", "depth.launch")
if len(matches) != 1:
    sys.exit("catkin_workspace: roslaunch would see %d depth.launch files in %s: %s; keep workspace "
             "copies in a dot-folder or outside the package" % (len(matches), sys.argv[1], ", ".join(matches)))
PY
fi

#!/bin/bash
# Screenshot of rviz under Xvfb for the README: runs a launch file (with rviz:=true) on its own ROS
# master, waits, grabs the screen with ImageMagick's `import` and writes a small PNG.
#
#   scripts/rviz_screenshot.sh OUT.png WAIT_S LAUNCH_ARGS...
#   scripts/rviz_screenshot.sh docs/images/rviz_synthetic.png 40 synthetic_camera.launch rate:=5 rviz:=true
#   scripts/rviz_screenshot.sh docs/images/rviz_replay.png 40 replay_eval.launch bag:=$PWD/demo.bag rviz:=true rate:=0.5
#
# Needs rviz, xvfb and imagemagick (apt-get install rviz xvfb imagemagick), a built devel space and
# a free TCP port (PADEPTH_ROS_PORT, default 11411). Not part of the tests (software GL is slow).
set -euo pipefail
export PATH="/usr/bin:$PATH"
if [ $# -lt 3 ]; then
  sed -n 2,10p "$0" >&2
  exit 2
fi
out="$1"
wait_s="$2"
shift 2
# shellcheck source=scripts/build_paths.sh
source "$(dirname "${BASH_SOURCE[0]}")/build_paths.sh"
# setup.bash reads unset variables: source it without -u.
set +u
# shellcheck disable=SC1091
source "$DEVEL_DIR/setup.bash"
set -u
port="${PADEPTH_ROS_PORT:-11411}"
export ROS_MASTER_URI="http://localhost:$port" ROS_HOSTNAME=localhost
raw="$(mktemp --suffix=.png)"
# Inside Xvfb: the launch in the background, the screenshot after wait_s, then stop rviz before Xvfb.
xvfb-run -a -s "-screen 0 1280x960x24" bash -c '
  roslaunch -p "$1" pose_aware_depth "${@:4}" > /dev/null 2>&1 &
  pid=$!
  sleep "$2"
  import -window root "$3"
  kill -INT "$pid"; wait "$pid" || true' _ "$port" "$wait_s" "$raw" "$@"
# 256 colours keep the PNG small (the README wants < 300 KB).
convert "$raw" -colors 256 "PNG8:$out"
rm -f "$raw"
ls -l "$out"

#!/bin/bash
# Installs every Debian 12 package pose_aware_depth needs to build, test and run its demo.
# Unattended; uses sudo only when not root. Safe to run again (apt skips what is installed).
set -euo pipefail
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
PKGS=(
  g++ cmake make pkg-config
  catkin ros-message-generation ros-message-runtime ros-std-msgs libroscpp-dev
  libnodeletlib-dev libnodeletlib-tools libimage-transport-dev libcv-bridge-dev
  libsensor-msgs-dev libstd-msgs-dev libgeometry-msgs-dev libdiagnostic-updater-dev
  libdiagnostic-msgs-dev libtf2-ros-dev libtf2-eigen-dev libtf2-geometry-msgs-dev libtf2-msgs-dev
  libmessage-filters-dev librosbag-dev librostest-dev libgtest-dev libbenchmark-dev
  libtorch-dev libgloo-dev libopencv-dev libeigen3-dev nlohmann-json3-dev
  python3-rostest python3-roslaunch python3-rostopic python3-rosnode python3-rosservice
  python3-rosbag python3-rospy python3-tf2-msgs python3-nodelet rosbash python3-numpy python3-torch
  libdepth-image-proc-dev
  python3-sensor-msgs python3-diagnostic-msgs
  rsync ccache catkin-lint
  libdynamic-reconfigure-config-init-mutex-dev python3-dynamic-reconfigure
  clang libfuzzer-14-dev
  # Furnished rooms (padepth synth --scenes furniture, docs/FURNISHED_ROOMS.md): the Sweet Home 3D
  # catalogues, Assimp (OBJ / MTL) and libzip; Embree 3 (the ray tracer) exists on amd64 only.
  sweethome3d-furniture libassimp-dev libzip-dev python3-pil
)
if [ "$(dpkg --print-architecture 2>/dev/null || echo unknown)" = amd64 ]; then
  PKGS+=(libembree-dev)
fi
if [ "${PADEPTH_SKIP_APT:-0}" = "1" ]; then
  echo "install_deps: PADEPTH_SKIP_APT=1, not installing"; exit 0
fi
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#PKGS[@]} packages already installed"; exit 0
fi
echo "install_deps: installing ${#missing[@]} packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -o Acquire::Retries=3
$SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends -o Acquire::Retries=3 "${missing[@]}"

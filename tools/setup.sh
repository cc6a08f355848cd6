#!/usr/bin/env bash
# setup.sh — installs every Debian package rcac needs to build, test and benchmark (idempotent).
# It must never download anything but Debian packages through apt-get.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config
  libmujoco-dev libqhull-dev libosmesa6-dev
  libeigen3-dev libboost-dev libspdlog-dev libfmt-dev
  libcli11-dev libyaml-cpp-dev nlohmann-json3-dev libpng-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  python3-matplotlib python3-numpy python3-yaml ffmpeg
  libopenmpi-dev openmpi-bin
  slurmctld slurmd slurm-client munge
  qemu-user
)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done

if [ "${#missing[@]}" -eq 0 ]; then
  echo "setup: all ${#PACKAGES[@]} packages already installed"
  exit 0
fi

echo "setup: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "setup: done"

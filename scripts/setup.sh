#!/usr/bin/env bash
# Installs the Debian packages spacearm builds against (idempotent, non-interactive).
set -euo pipefail
packages=(
  build-essential cmake ninja-build pkg-config
  qt6-base-dev qt6-svg-dev libqt6opengl6-dev libgl-dev fonts-dejavu-core fonts-dejavu-extra
  libqcustomplot-dev libeigen3-dev coinor-libipopt-dev libosmesa6-dev liburdfdom-dev
  libgtest-dev libbenchmark-dev nlohmann-json3-dev
  xvfb xauth imagemagick poppler-utils
  clang libfuzzer-14-dev
  slurm-wlm munge
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "spacearm setup: installing ${missing[*]}" >&2
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -q
  $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

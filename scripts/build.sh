#!/usr/bin/env bash
# Installs what is missing, configures and builds spacearm into build/ (or $SPACEARM_BUILD_DIR).
# Extra arguments go to CMake's configure step, e.g. -DSPACEARM_BUILD_GUI=OFF.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${SPACEARM_BUILD_DIR:-$root/build}"
"$root/scripts/setup.sh"
generator=()
if command -v ninja >/dev/null 2>&1 && [ ! -f "$build/Makefile" ]; then generator=(-G Ninja); fi
cmake -S "$root" -B "$build" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
cmake --build "$build" -j "$(nproc)"

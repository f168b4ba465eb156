#!/usr/bin/env bash
# The main job: builds spacearm and opens the studio on the paper's scenario. Without a
# display (or without the GUI), runs the paper's comparison headlessly and writes a report.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${SPACEARM_BUILD_DIR:-$root/build}"
"$root/scripts/build.sh"
scenario="$root/resources/scenarios/paper_square.json"
if [ -n "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ] && [ -x "$build/app/spacearm" ]; then
  exec "$build/app/spacearm" "$scenario" "$@"
fi
out="${SPACEARM_OUT:-$root/results/paper_square}"
echo "No display: running the paper scenario headlessly into $out" >&2
cli="$build/app/spacearm-cli"
if "$cli" help | grep -q "^  spacearm-cli report"; then
  exec "$cli" report "$scenario" --out "$out" \
    --controllers nmpc,msac:geometric_transpose,msac:geometric_inverse,msac:dynamic_transpose,msac:dynamic_inverse
fi
exec "$cli" run "$scenario" --out "$out"

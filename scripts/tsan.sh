#!/usr/bin/env bash
# The core's threaded parts under ThreadSanitizer: studies on two threads (the core's
# runner, sweeps with Ipopt, Monte Carlo, shards), the delayed and compared runs and the
# NMPC linearising on two threads, as the command line runs them. Builds build-tsan/ (clang;
# the core, the CLI and its tests: the core's own tests are not built here, the command line
# runs the same threaded code) and runs those tests; exit 0 when no data race was reported.
# No suppressions: every frame is ours or instrumented.
#
#   scripts/tsan.sh
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${SPACEARM_TSAN_BUILD_DIR:-$root/build-tsan}"
"$root/scripts/setup.sh"
generator=()
if command -v ninja >/dev/null 2>&1 && [ ! -f "$build/Makefile" ]; then generator=(-G Ninja); fi
cmake -S "$root" -B "$build" "${generator[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DSPACEARM_SANITIZE_THREAD=ON -DSPACEARM_BUILD_GUI=OFF -DSPACEARM_BUILD_RENDER=OFF -DSPACEARM_BUILD_BENCH=OFF \
  -DBUILD_TESTING=ON >/dev/null
cmake --build "$build" --target spacearm_cli_tests spacearm-cli -j "$(nproc)" >/dev/null
export TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1"
cd "$build"
ctest --output-on-failure -j 2 --timeout 900 -R '^(Cli|SpatialRunCli)\..*(Study|MonteCarlo|Sweep|Shard|Compare|Delay|Threads)'

#!/usr/bin/env bash
# The threaded parts under ThreadSanitizer: studies on two threads (core runner, sweep,
# Monte Carlo, compare), the studio's simulation worker, its compare lanes, live tuning and
# its study panel. Builds build-tsan/ (clang) with what it needs and runs those tests;
# exit 0 when no data race was reported.
#
#   scripts/tsan.sh
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${SPACEARM_TSAN_BUILD_DIR:-$root/build-tsan}"
"$root/scripts/setup.sh"
generator=()
if command -v ninja >/dev/null 2>&1 && [ ! -f "$build/Makefile" ]; then generator=(-G Ninja); fi
cmake -S "$root" -B "$build" "${generator[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DSPACEARM_SANITIZE_THREAD=ON -DSPACEARM_BUILD_RENDER=OFF -DSPACEARM_BUILD_BENCH=OFF -DBUILD_TESTING=ON >/dev/null
cmake --build "$build" --target spacearm_core_tests spacearm_cli_tests spacearm-cli tst_runs tst_live_tuning tst_study \
  -j "$(nproc)" >/dev/null
# Qt's libraries are not instrumented: what happens inside them is not judged (their locks
# and atomics are invisible to the sanitizer); everything of ours is.
export TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 suppressions=$root/tests/tsan.supp"
cd "$build"
QT_QPA_PLATFORM=offscreen SPACEARM_NO_OPEN=1 ctest --output-on-failure -j 2 --timeout 900 \
  -R 'Study|MonteCarlo|Sweep|Shard|Compare|Delay|ui\.tst_runs|ui\.tst_live_tuning|ui\.tst_study'

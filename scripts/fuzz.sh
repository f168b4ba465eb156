#!/usr/bin/env bash
# Fuzzes one of the readers for a number of seconds, with AddressSanitizer and
# UndefinedBehaviorSanitizer: scripts/fuzz.sh TARGET SECONDS, or --list for the targets.
# scripts/fuzz.sh --ci runs every target for a fixed number of inputs from a fixed seed, so
# that the outcome does not depend on the machine's speed, as many at a time as there are
# cores. Builds what it needs into build-fuzz/ (clang, libFuzzer). Exit 0 when nothing was
# found; a finding is saved under build-fuzz/findings/TARGET/ and the exit status is non-zero.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
targets=(fuzz_scenario fuzz_set fuzz_torque_csv fuzz_states_csv fuzz_run)
if [ "${1:-}" = "--list" ]; then printf '%s\n' "${targets[@]}"; exit 0; fi
build="${SPACEARM_FUZZ_BUILD_DIR:-$root/build-fuzz}"

# Configures build-fuzz/ and builds the given targets.
build_targets() {
  "$root/scripts/setup.sh"
  local generator=()
  if command -v ninja >/dev/null 2>&1 && [ ! -f "$build/Makefile" ]; then generator=(-G Ninja); fi
  cmake -S "$root" -B "$build" "${generator[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
    -DSPACEARM_BUILD_FUZZ=ON -DSPACEARM_BUILD_GUI=OFF -DSPACEARM_BUILD_RENDER=ON \
    -DSPACEARM_BUILD_BENCH=OFF -DBUILD_TESTING=ON >/dev/null
  local args=()
  for t in "$@"; do args+=(--target "$t"); done
  cmake --build "$build" "${args[@]}" -j "$(nproc)" >/dev/null
}

# Fuzzes one built target: for `seconds`, or with SPACEARM_FUZZ_RUNS set for that many
# inputs from a fixed seed and the shipped seeds alone.
fuzz_target() {
  local target="$1" seconds="$2"
  # New inputs go to a working corpus; the shipped seeds are only read.
  local work="$build/corpus/$target" findings="$build/findings/$target"
  mkdir -p "$work" "$findings"
  local seeds="$root/tests/fuzz/corpus/$target"
  local budget=(-max_total_time="$seconds")
  if [ -n "${SPACEARM_FUZZ_RUNS:-}" ]; then
    rm -rf "$work" && mkdir -p "$work"
    budget=(-runs="$SPACEARM_FUZZ_RUNS" -seed=1)
  fi
  echo "fuzzing $target (${budget[*]})" >&2
  (cd "$findings" &&
    "$build/tests/fuzz/$target" "$work" "$seeds" -dict="$root/tests/fuzz/scenario.dict" "${budget[@]}" \
      -timeout="${SPACEARM_FUZZ_TIMEOUT:-1}" -rss_limit_mb=2048 -artifact_prefix="$findings/" 2>"$findings/log.txt") ||
    { tail -40 "$findings/log.txt" >&2; echo "fuzz: $target found a problem; the input is in $findings" >&2; return 1; }
  echo "$target: $(grep -E '^Done' "$findings/log.txt" || true)" >&2
}

if [ "${1:-}" = "--ci" ]; then
  build_targets "${targets[@]}"
  export SPACEARM_FUZZ_RUNS=30000 SPACEARM_FUZZ_TIMEOUT=10
  # Each fuzzer runs on one thread: as many at once as there are cores, each leaving its
  # exit status beside its findings.
  for t in "${targets[@]}"; do
    while [ "$(jobs -rp | wc -l)" -ge "$(nproc)" ]; do wait -n || true; done
    mkdir -p "$build/findings/$t"
    rm -f "$build/findings/$t/status"
    (fuzz_target "$t" 0 && echo 0 >"$build/findings/$t/status" || echo 1 >"$build/findings/$t/status") &
  done
  wait
  for t in "${targets[@]}"; do [ "$(cat "$build/findings/$t/status" 2>/dev/null)" = 0 ] || exit 1; done
  exit 0
fi
if [ $# -ne 2 ] || ! printf '%s\n' "${targets[@]}" | grep -qx "$1" || ! [[ "$2" =~ ^[0-9]+$ ]]; then
  echo "usage: scripts/fuzz.sh TARGET SECONDS (targets: ${targets[*]}), or scripts/fuzz.sh --list" >&2
  exit 2
fi
build_targets "$1"
fuzz_target "$1" "$2"

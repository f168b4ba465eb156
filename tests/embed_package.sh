#!/usr/bin/env bash
# The core as others use it: installed into a prefix, found by find_package(spacearm) from
# the standalone project in examples/, built and run.
set -euo pipefail
source_dir="$1" build_dir="$2" work="$3"
rm -rf "$work"
cmake --install "$build_dir" --prefix "$work/prefix" >/dev/null
cmake -S "$source_dir/examples" -B "$work/build" -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$work/build" >/dev/null
out="$("$work/build/embed_nmpc")"
echo "$out"
# Eleven lines of torques, every call solved, the first one the paper run's start torque.
test "$(grep -c ' ok$' <<<"$out")" -eq 11
grep -q '^t = 0.00 s  u = (+2.90' <<<"$out"
# A controller type of one's own: read from the file with its own keys, run, and checked.
out="$("$work/build/custom_controller")"
echo "$out"
grep -q '^controller hold, kp 40, kd 8$' <<<"$out"
grep -q 'joints are [0-9.]*e-0[4-9] rad from their start' <<<"$out"
grep -q '^refused: .*controller.hold.kp' <<<"$out"

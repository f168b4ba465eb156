#!/usr/bin/env bash
# The test command: installs what is missing, builds everything and runs every test.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${SPACEARM_BUILD_DIR:-$root/build}"
"$root/scripts/build.sh" "$@"
cd "$build"
QT_QPA_PLATFORM=offscreen ctest --output-on-failure -j 2 --timeout 900
echo "build and tests done after $SECONDS s" >&2
# The readers fuzzed for a fixed number of inputs (AddressSanitizer, UndefinedBehaviorSanitizer).
"$root/scripts/fuzz.sh" --ci
echo "fuzzing done after $SECONDS s" >&2
# The core's, the renderer's and the command line's tests again in that sanitized build; the
# slowest (about twenty-two minutes of processor time there), each a long run of code that a
# shorter test also covers sanitized, run in the ordinary build only. LeakSanitizer leaves out
# what fontconfig and OSMesa keep for themselves (tests/sanitizers/lsan.supp).
fuzz_build="${SPACEARM_FUZZ_BUILD_DIR:-$root/build-fuzz}"
cmake --build "$fuzz_build" --target spacearm_core_tests spacearm_render_tests spacearm_cli_tests spacearm-cli \
  -j "$(nproc)" >/dev/null
cd "$fuzz_build"
sanitized_tests=(ctest --output-on-failure -j 2 --timeout 900
  -E 'RtiOnRandomLinearOcps|ShippedPanelScenarioPlans|KeepsManipulabilityAboveItsBound|ExactHessianTracksTheSquare|TorqueRateWeightLowersTheTorqueRate|TorqueRateLimitBoundsTheAppliedTorque|Tune.OneGainMatchesAFineScan|QuaternionStaysUnitOverA100sRun|TheSixDofArmTracksItsSquareByRealTimeIterations|SpatialRunCli.RunWritesTheSpatialTimeseries|TheOrientationWeightsHoldTheTool|TheToolTurnsToItsTargetOrientation|TheApproachGoesAroundThePanel|ThePlanarArmInSpaceIsPlanned|PlanWritesTheSpatialPlan|AdaptiveGainsStayBoundedOver200Seconds|PaperFindings.NmpcTracksTheSquareBetterWithGentleTorques|NormalAndLognormalDrawsHaveTheirMoments|Findings.EachConditionRunsAsItSays|TuneSearchesASpatialControllersGains')
# Mesa's llvmpipe rasterizes on the calling thread (LP_NUM_THREADS=0): with its worker
# threads alive at exit, LeakSanitizer's tracer crashed in two of three runs of a report test.
export LSAN_OPTIONS="suppressions=$root/tests/sanitizers/lsan.supp" QT_QPA_PLATFORM=offscreen LP_NUM_THREADS=0
log="$fuzz_build/sanitized-tests.log"
if ! "${sanitized_tests[@]}" --output-log "$log"; then
  # LeakSanitizer's stop-the-world tracer itself sometimes crashes at a process's exit
  # ("Tracer caught signal 11"), a fault of the runtime that reports no leak. Only then are
  # the failed tests run once more; any other failure, or a second one, fails.
  grep -q 'LeakSanitizer has encountered a fatal error' "$log" || exit 1
  echo "LeakSanitizer's tracer crashed; running the failed tests once more" >&2
  "${sanitized_tests[@]}" --rerun-failed
fi
echo "sanitized tests done after $SECONDS s" >&2
# The core's threaded parts (studies on two threads, Ipopt's serialised solves) under
# ThreadSanitizer.
"$root/scripts/tsan.sh"

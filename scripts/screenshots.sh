#!/usr/bin/env bash
# Takes the README's screenshots of the real spacearm window under Xvfb.
#
#   scripts/screenshots.sh BUILD_DIR [OUT_DIR]
#
# BUILD_DIR holds a built app/spacearm (this script builds nothing); OUT_DIR defaults to
# the repository's screenshots/. Writes main-window.png (the paper's square mid-run with
# NMPC; main-window-1280x800.png the same in a 1280 × 800 window), compare.png (NMPC against
# MSAC, overlaid, the time cursor at t = 7.05 s; compare-1280x800.png and compare-2560x1440.png
# the same at those sizes), signals.png and signals-1280x800.png (the Signals tab on that
# comparison), baseline.png (a run against a pinned baseline), study.png (a grid study's heat
# map), designer.png (the trajectory designer with the planner's path around obstacles) and
# spatial-studio.png (the 6-DoF arm's square, NMPC against MSAC J_Mᵀ, in the 3-D scene) and
# designer-spatial.png (the designer on the 6-DoF arm's polyline, in its plane).
# Needs Xvfb and ImageMagick's `import`.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:?usage: scripts/screenshots.sh BUILD_DIR [OUT_DIR]}"
out="${2:-$here/screenshots}"
app="$build/app/spacearm"
[ -x "$app" ] || { echo "screenshots: no executable at $app (build the 'spacearm' target first)" >&2; exit 2; }
command -v Xvfb >/dev/null || { echo "screenshots: Xvfb is not installed" >&2; exit 2; }
command -v import >/dev/null || { echo "screenshots: ImageMagick's import is not installed" >&2; exit 2; }
mkdir -p "$out"
work="$(mktemp -d)"
size="1600x1000"
screen="2560x1440"  # the largest window taken

# A display of our own: Xvfb picks a free number and writes it to fd 3.
exec 3> "$work/display"
Xvfb -displayfd 3 -screen 0 "${screen}x24" -nolisten tcp >"$work/xvfb.log" 2>&1 &
xvfb_pid=$!
app_pid=""
cleanup() {
  [ -n "$app_pid" ] && kill "$app_pid" 2>/dev/null && wait "$app_pid" 2>/dev/null || true
  kill "$xvfb_pid" 2>/dev/null || true
  wait "$xvfb_pid" 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT
for _ in $(seq 1 50); do [ -s "$work/display" ] && break; sleep 0.1; done
export DISPLAY=":$(head -n1 "$work/display")"
export QT_QPA_PLATFORM=xcb SPACEARM_NO_OPEN=1

# shot NAME TIMEOUT_S ARGS... : starts the app with fresh settings at the window size
# $shot_size (default: the screen's), waits until it reports the requested state, captures
# the window's part of the screen, closes the app.
shot() {
  local name="$1" timeout="$2" window="${shot_size:-$size}"
  shift 2
  local ready="$work/$name.ready"
  rm -f "$ready" "$work/settings.ini"
  "$app" --settings "$work/settings.ini" --window-size "$window" --ready-file "$ready" "$@" >"$work/$name.log" 2>&1 &
  app_pid=$!
  local waited=0
  while [ ! -f "$ready" ]; do
    if ! kill -0 "$app_pid" 2>/dev/null; then
      echo "screenshots: spacearm exited early for $name:" >&2
      cat "$work/$name.log" >&2
      exit 1
    fi
    sleep 0.5
    waited=$((waited + 1))
    if [ "$waited" -gt $((timeout * 2)) ]; then
      echo "screenshots: $name did not reach its state in ${timeout}s" >&2
      exit 1
    fi
  done
  import -window root -crop "${window}+0+0" +repage "$out/$name.png"
  kill "$app_pid" 2>/dev/null || true
  wait "$app_pid" 2>/dev/null || true
  app_pid=""
  echo "screenshots: wrote $out/$name.png"
}

paper="$here/resources/scenarios/paper_square.json"

# 1. The paper's square with NMPC, paused mid-run (in the second side's middle).
shot main-window 300 "$paper" --run --speed 1 --pause-at 7.5

# 1b. The same on a 1280 × 800 screen: the parameters keep their three columns.
shot_size=1280x800 shot main-window-1280x800 300 "$paper" --run --speed 1 --pause-at 7.5

# 2. NMPC against MSAC (inverse of the dynamic Jacobian), both runs to the end, the time
#    cursor on the second corner: the plots read out there and the scene shows that instant.
shot compare 600 "$paper" --compare --against msac:dynamic_inverse --cursor-at 7.05

# 3. A study in the studio: the tracking error over the NMPC's horizon and intervals.
shot study 300 "$paper" --set simulation.control_period=0.01 \
  --study-grid "controller.horizon=0.5,0.75,1,1.5,2;controller.intervals=10,20,30,40"

# 2b. The same at 1280 × 800 and on a 2560 × 1440 screen.
shot_size=1280x800 shot compare-1280x800 600 "$paper" --compare --against msac:dynamic_inverse --cursor-at 7.05
shot_size=2560x1440 shot compare-2560x1440 600 "$paper" --compare --against msac:dynamic_inverse --cursor-at 7.05

# 2c. The Signals tab on the same comparison: joint angles, torques and MSAC's adaptive
#     gain, one strip per unit, the time cursor on the second corner.
shot signals 600 "$paper" --compare --against msac:dynamic_inverse --cursor-at 7.05 --signals q1,q2,u1,u2,kp_norm
shot_size=1280x800 shot signals-1280x800 600 "$paper" --compare --against msac:dynamic_inverse --cursor-at 7.05 \
  --signals q1,q2,u1,u2,kp_norm

# 2d. Tuning against a pinned baseline: the NMPC as shipped is the baseline (grey, dotted),
#     then its horizon doubled; the metrics table colours what got better or worse.
shot baseline 600 "$paper" --run --baseline-then "controller.horizon=2" --cursor-at 7.05

# 3b. The 6-DoF arm's square in the studio: NMPC against MSAC (transpose of the geometric
#     Jacobian), the 3-D scene framed on the path, the time cursor on the second side.
shot spatial-studio 600 "$here/resources/scenarios/spatial_square.json" --compare --against msac:geometric_transpose \
  --zoom-reference --cursor-at 9

# 3c. The designer on the 6-DoF arm's polyline, drawn in the polyline's best-fit plane.
shot designer-spatial 300 "$here/resources/scenarios/spatial_polyline.json" --designer --zoom-reference

# 4. The designer: the optimal planner's path around three keep-out zones (a solar panel
#    of the target), over the reachable workspace, with its time law.
shot designer 300 "$here/resources/scenarios/plan_around_panel.json" --designer --zoom-reference

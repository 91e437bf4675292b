#!/usr/bin/env bash
# The closed-loop outcome counts, as before: the study tools/sweep/studies/closed_loop.yaml with
# its axes taken from the environment, flown by the sweep tool (docs/sweep.md). A closed-loop
# claim is such a count, never one flight.
#
#   tools/closed_loop_sweep.sh OUT_DIR [sweep run options: --resume, --force, --workers N, --scheduler ADDR]
#   WORLDS="indoor road forest forest_dense" WORLD_SEEDS="1 2 3" PLANNERS="aware agnostic" \
#   CANDIDATES="3000 20000" RUNS=10 SEED=1 tools/closed_loop_sweep.sh OUT_DIR
#   YAW_MODES="goal velocity" tools/closed_loop_sweep.sh OUT_DIR   # paplan sim --yaw-mode
#   VMAXES="2 3 5" PLANNERS=aware tools/closed_loop_sweep.sh OUT_DIR  # paplan sim --v-max
#   SIM_ARGS="--depth-sensor d435 --invalid-depth occupied" tools/closed_loop_sweep.sh OUT_DIR
#
# Unset variables keep the study's axes (the four worlds, world seeds 1-3, both planners, 3000
# candidates, 10 runs, seed 1); YAW_MODES and VMAXES add their axis (unset: paplan sim's own
# defaults) and their columns. Writes OUT_DIR/cells/<cell>/ (one `paplan sim` each, its record in
# cell.json), OUT_DIR/summary.md (also printed: one row per world, planner, candidate count, and
# yaw rule and v_max when they are swept, summed over the world seeds: runs, goals, stalls,
# collisions, timeouts, VIO failures, mean speed, the smallest true clearance), with VMAXES also
# OUT_DIR/speed.md (success against speed), and OUT_DIR/study.json, the study flown. Another run
# into OUT_DIR needs --resume (keeps the cells whose record matches) or --force. PAPLAN (default
# build/tools/paplan) is the binary.
set -euo pipefail

if [ $# -lt 1 ] || [[ $1 == -* ]]; then
  echo "usage: $0 OUT_DIR [sweep run options]   (WORLDS, WORLD_SEEDS, PLANNERS, CANDIDATES, YAW_MODES, VMAXES, RUNS, SEED, SIM_ARGS from the environment)" >&2
  exit 2
fi
out=$1
shift
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
study=$(mktemp --suffix=.json)
trap 'rm -f "$study"' EXIT
/usr/bin/python3 "$root/tools/sweep/from_env.py" "$root/tools/sweep/studies/closed_loop.yaml" "$study"
/usr/bin/python3 "$root/tools/sweep/sweep.py" run "$study" "$out" "$@"

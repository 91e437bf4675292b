#!/usr/bin/env bash
# The fault sweep (docs/results/faults.md), as before: the study tools/sweep/studies/faults.yaml
# (each fault class of docs/safety.md's contract alone, then all together, in every world x
# world seed x planner) with its axes taken from the environment, flown by the sweep tool
# (docs/sweep.md).
#
#   tools/fault_sweep.sh OUT_DIR [sweep run options: --resume, --force, --workers N, --scheduler ADDR]
#   CLASSES="none depth_drop gust" WORLDS="indoor road forest" WORLD_SEEDS="1 2 3" RUNS=10 \
#   tools/fault_sweep.sh OUT_DIR
#
# Classes (the study's axis `class`): none, depth_drop, depth_blind, latency, vio
# (vio_jump;vio_reset), starve, gust (gust:mps=1.5;wind on the rigid-body vehicle), all
# (all;gust:mps=1.5). The cells run on the sweep tool's workers (one per core by default; the
# old JOBS is --workers). Writes OUT_DIR/cells/<cell>/ and OUT_DIR/faults.md (also printed): one
# row per class and planner, summed over the worlds and world seeds. PAPLAN is the binary.
set -euo pipefail

if [ $# -lt 1 ] || [[ $1 == -* ]]; then
  echo "usage: $0 OUT_DIR [sweep run options]   (CLASSES, WORLDS, WORLD_SEEDS, PLANNERS, RUNS, SEED from the environment)" >&2
  exit 2
fi
if [ -n "${JOBS:-}" ]; then
  echo "$0: JOBS: the cells run on the sweep tool's workers: pass --workers $JOBS" >&2
  exit 2
fi
out=$1
shift
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
study=$(mktemp --suffix=.json)
trap 'rm -f "$study"' EXIT
/usr/bin/python3 "$root/tools/sweep/from_env.py" "$root/tools/sweep/studies/faults.yaml" "$study"
/usr/bin/python3 "$root/tools/sweep/sweep.py" run "$study" "$out" "$@"

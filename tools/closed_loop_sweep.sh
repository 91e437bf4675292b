#!/usr/bin/env bash
# Flies `paplan sim` over worlds × world seeds × planners × candidate counts and counts the
# outcomes: runs, goals, stalls, collisions, timeouts, VIO failures, and the minimum clearance of
# the true path to any obstacle (per run it is metrics.json's min_clearance_m; a collision is a
# clearance at or below the true radius, 0.26 m). A closed-loop claim is such a count, never
# one flight.
#
#   tools/closed_loop_sweep.sh OUT_DIR
#   WORLDS="indoor road forest" WORLD_SEEDS="1 2 3" PLANNERS="aware agnostic" \
#   CANDIDATES="3000 20000" RUNS=10 SEED=1 tools/closed_loop_sweep.sh OUT_DIR
#
# Writes OUT_DIR/<world>_ws<seed>_<planner>_c<candidates>/ (paplan sim's own outputs) and
# OUT_DIR/summary.md (one row per world, planner and candidate count, summed over world seeds),
# which it also prints. Progress goes to stderr. PAPLAN (default build/tools/paplan) is the binary.
set -euo pipefail

if [ $# -ne 1 ]; then
  echo "usage: $0 OUT_DIR   (WORLDS, WORLD_SEEDS, PLANNERS, CANDIDATES, RUNS, SEED from the environment)" >&2
  exit 2
fi
out=$1
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
paplan=${PAPLAN:-$root/build/tools/paplan}
worlds=${WORLDS:-indoor road forest}
world_seeds=${WORLD_SEEDS:-1 2 3}
planners=${PLANNERS:-aware agnostic}
candidates=${CANDIDATES:-3000}
runs=${RUNS:-10}
seed=${SEED:-1}
[ -x "$paplan" ] || { echo "$0: PAPLAN: $paplan is not an executable (run tools/setup.sh first)" >&2; exit 2; }
mkdir -p "$out"

for w in $worlds; do
  for ws in $world_seeds; do
    for p in $planners; do
      for c in $candidates; do
        dir="$out/${w}_ws${ws}_${p}_c${c}"
        echo "sweep: $w world seed $ws, $p, $c candidates, $runs runs" >&2
        "$paplan" sim --world "$w" --world-seed "$ws" --planner "$p" --candidates "$c" --runs "$runs" \
          --seed "$seed" --out "$dir" >"$dir.summary.json" 2>"$dir.log" || { echo "$0: paplan sim failed, see $dir.log" >&2; exit 1; }
      done
    done
  done
done

python3 - "$out" <<'EOF'
import json, os, sys
from collections import defaultdict

out = sys.argv[1]
rows = defaultdict(lambda: defaultdict(float))
clear = defaultdict(lambda: float("inf"))
for name in sorted(os.listdir(out)):
    path = os.path.join(out, name, "metrics.json")
    if not os.path.isfile(path):
        continue
    m = json.load(open(path))
    c = name.rsplit("_c", 1)[1]
    key = (m["world"], m["planner"], c)
    r = rows[key]
    for run in m["runs"]:
        r["runs"] += 1
        r["goal"] += run["end"] == "goal"
        r["stalled"] += run["end"] == "stalled"
        r["collision"] += run["end"] == "collision"
        r["timeout"] += run["end"] == "timeout"
        r["vio_failure"] += run["end"] == "vio_failure"
        r["speed"] += run["mean_speed_m_s"]
        clear[key] = min(clear[key], run["min_clearance_m"])
        clear[m["world"]] = min(clear[m["world"]], run["min_clearance_m"])
lines = ["| world | planner | candidates | runs | goal | stalled | collision | timeout | VIO failure | mean speed m/s | min clearance m |",
         "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
for key in sorted(rows):
    r = rows[key]
    n = r["runs"]
    lines.append("| %s | %s | %s | %d | %d | %d | %d | %d | %d | %.2f | %.3f |" % (
        key + (n, r["goal"], r["stalled"], r["collision"], r["timeout"], r["vio_failure"], r["speed"] / n, clear[key])))
worlds = sorted({k[0] for k in rows})
lines.append("")
lines.append("Minimum clearance per world (true radius 0.26 m): " +
             ", ".join("%s %.3f m" % (w, clear[w]) for w in worlds))
text = "\n".join(lines) + "\n"
open(os.path.join(out, "summary.md"), "w").write(text)
print(text, end="")
EOF

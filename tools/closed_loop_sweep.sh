#!/usr/bin/env bash
# Flies `paplan sim` over worlds × world seeds × planners × candidate counts × yaw rules ×
# speed limits and counts the outcomes: runs, goals, stalls, collisions, timeouts, VIO failures,
# and the minimum clearance of the true path to any obstacle (per run it is metrics.json's
# min_clearance_m; a collision is a clearance at or below the true radius, 0.26 m). A
# closed-loop claim is such a count, never one flight.
#
#   tools/closed_loop_sweep.sh OUT_DIR
#   WORLDS="indoor road forest forest_dense" WORLD_SEEDS="1 2 3" PLANNERS="aware agnostic" \
#   CANDIDATES="3000 20000" RUNS=10 SEED=1 tools/closed_loop_sweep.sh OUT_DIR
#   YAW_MODES="goal velocity" tools/closed_loop_sweep.sh OUT_DIR   # paplan sim --yaw-mode
#   VMAXES="2 3 5" PLANNERS=aware tools/closed_loop_sweep.sh OUT_DIR  # paplan sim --v-max
#   SIM_ARGS="--depth-sensor d435 --invalid-depth occupied" tools/closed_loop_sweep.sh OUT_DIR
#                     # more paplan sim options for every flight (named in <folder>.params.json)
#
# WORLDS defaults to the paper's three worlds and forest_dense (docs/simulator.md, "Worlds"; its
# runs mostly stall early, and it adds about a third to the time). YAW_MODES and VMAXES are unset
# by default: paplan sim's own defaults (the goal rule, the planner config's v_max), and the
# folders keep their names. When set, each value is flown and the folder names end in _y<mode>
# and _v<v_max>.
#
# Writes OUT_DIR/<world>_ws<seed>_<planner>_c<candidates>[_y<mode>][_v<v_max>]/ (paplan sim's
# own outputs, with <folder>.params.json naming its settings) and OUT_DIR/summary.md, which it
# also prints: one row per world, planner, candidate count (and yaw rule and v_max when they
# are swept), summed over world seeds; with VMAXES also "Success against speed", one row per
# v_max in each world, planner and yaw rule (success = goal reached; the outcome shares and the
# mean speed).
# Progress goes to stderr. PAPLAN (default build/tools/paplan) is the binary.
set -euo pipefail

if [ $# -ne 1 ]; then
  echo "usage: $0 OUT_DIR   (WORLDS, WORLD_SEEDS, PLANNERS, CANDIDATES, YAW_MODES, VMAXES, RUNS, SEED from the environment)" >&2
  exit 2
fi
out=$1
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
paplan=${PAPLAN:-$root/build/tools/paplan}
worlds=${WORLDS:-indoor road forest forest_dense}
world_seeds=${WORLD_SEEDS:-1 2 3}
planners=${PLANNERS:-aware agnostic}
candidates=${CANDIDATES:-3000}
yaw_modes=${YAW_MODES:-}
vmaxes=${VMAXES:-}
runs=${RUNS:-10}
seed=${SEED:-1}
read -r -a sim_args <<<"${SIM_ARGS:-}"
[ -x "$paplan" ] || { echo "$0: PAPLAN: $paplan is not an executable (run tools/setup.sh first)" >&2; exit 2; }
for y in $yaw_modes; do
  case $y in goal | velocity | aware) ;; *) echo "$0: YAW_MODES: expected goal, velocity or aware, got \"$y\"" >&2; exit 2 ;; esac
done
for v in $vmaxes; do
  [[ $v =~ ^[0-9]+([.][0-9]+)?$ ]] && [[ ! $v =~ ^0+([.]0+)?$ ]] ||
    { echo "$0: VMAXES: expected speeds > 0 in m/s, got \"$v\"" >&2; exit 2; }
done
mkdir -p "$out"

# "-" stands for "not given": paplan sim's default, no folder suffix.
for w in $worlds; do
  for ws in $world_seeds; do
    for p in $planners; do
      for c in $candidates; do
        for y in ${yaw_modes:--}; do
          for v in ${vmaxes:--}; do
            dir="$out/${w}_ws${ws}_${p}_c${c}"
            extra=()
            if [ "$y" != - ]; then dir+="_y$y"; extra+=(--yaw-mode "$y"); fi
            if [ "$v" != - ]; then dir+="_v$v"; extra+=(--v-max "$v"); fi
            echo "sweep: $w world seed $ws, $p, $c candidates, yaw ${y/#-/default}, v_max ${v/#-/default}, $runs runs" >&2
            printf '{"world": "%s", "world_seed": %s, "planner": "%s", "candidates": %s, "yaw_mode": "%s", "v_max": "%s", "sim_args": "%s"}\n' \
              "$w" "$ws" "$p" "$c" "${y/#-/default}" "${v/#-/default}" "${SIM_ARGS:-}" >"$dir.params.json"
            "$paplan" sim --world "$w" --world-seed "$ws" --planner "$p" --candidates "$c" --runs "$runs" \
              --seed "$seed" "${extra[@]}" "${sim_args[@]}" --out "$dir" >"$dir.summary.json" 2>"$dir.log" ||
              { echo "$0: paplan sim failed, see $dir.log" >&2; exit 1; }
          done
        done
      done
    done
  done
done

python3 - "$out" "$vmaxes" <<'EOF'
import json, os, sys
from collections import defaultdict

out, vmaxes = sys.argv[1], sys.argv[2].split()
rows = defaultdict(lambda: defaultdict(float))
clear = defaultdict(lambda: float("inf"))
for name in sorted(os.listdir(out)):
    path = os.path.join(out, name, "metrics.json")
    params_path = os.path.join(out, name + ".params.json")
    if not os.path.isfile(path):
        continue
    m = json.load(open(path))
    if os.path.isfile(params_path):
        prm = json.load(open(params_path))
    else:  # a folder of an older sweep: <world>_ws<seed>_<planner>_c<candidates>
        prm = {"candidates": name.rsplit("_c", 1)[1], "yaw_mode": "default", "v_max": "default"}
    key = (m["world"], m["planner"], str(prm["candidates"]), prm["yaw_mode"], prm["v_max"])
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

def vkey(v):
    return (0, float(v)) if v != "default" else (1, 0.0)

order = sorted(rows, key=lambda k: (k[0], k[1], int(k[2]), k[3], vkey(k[4])))
# The yaw and v_max columns only when the sweep has them (the default table stays as it was).
with_yaw = any(k[3] != "default" for k in rows)
with_v = any(k[4] != "default" for k in rows)
ids = lambda k: list(k[:3]) + ([k[3]] if with_yaw else []) + ([k[4]] if with_v else [])
head = ["world", "planner", "candidates"] + (["yaw"] if with_yaw else []) + (["v_max m/s"] if with_v else [])
cols = head + ["runs", "goal", "stalled", "collision", "timeout", "VIO failure", "mean speed m/s", "min clearance m"]
lines = ["| " + " | ".join(cols) + " |", "|" + " --- |" * len(cols)]
for key in order:
    r = rows[key]
    n = r["runs"]
    cells = ids(key) + ["%d" % n] + ["%d" % r[f] for f in ("goal", "stalled", "collision", "timeout", "vio_failure")]
    cells += ["%.2f" % (r["speed"] / n), "%.3f" % clear[key]]
    lines.append("| " + " | ".join(cells) + " |")
worlds = sorted({k[0] for k in rows})
lines.append("")
lines.append("Minimum clearance per world (true radius 0.26 m): " +
             ", ".join("%s %.3f m" % (w, clear[w]) for w in worlds))
if vmaxes:
    cols = head + ["runs", "success", "stalled", "collision", "VIO failure", "timeout", "mean speed m/s"]
    lines += ["", "### Success against speed", "",
              "Success = goal reached; each outcome as a share of the runs; mean speed over all runs "
              "(a stalled run's up to where its rest began).", "",
              "| " + " | ".join(cols) + " |", "|" + " --- |" * len(cols)]
    for key in order:
        if key[4] == "default":
            continue
        r = rows[key]
        n = r["runs"]
        cells = ids(key) + ["%d" % n]
        cells += ["%.0f %%" % (100.0 * r[f] / n) for f in ("goal", "stalled", "collision", "vio_failure", "timeout")]
        cells += ["%.2f" % (r["speed"] / n)]
        lines.append("| " + " | ".join(cells) + " |")
text = "\n".join(lines) + "\n"
summary = os.path.join(out, "summary.md")
with open(summary + ".tmp", "w") as f:  # atomic: a killed sweep never leaves a torn summary
    f.write(text)
os.replace(summary + ".tmp", summary)
print(text, end="")
EOF

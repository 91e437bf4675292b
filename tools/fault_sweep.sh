#!/usr/bin/env bash
# The fault sweep (docs/results/faults.md): each fault class of docs/scheduler.md's contract
# alone, then all together, injected by `paplan sim --faults` (docs/simulator.md, "Faults") in
# every world × world seed × planner of tools/closed_loop_sweep.sh, at the default (flight)
# settings, and one table of what happened per class.
#
#   tools/fault_sweep.sh OUT_DIR
#   CLASSES="none depth_drop gust" WORLDS="indoor road forest" WORLD_SEEDS="1 2 3" RUNS=10 \
#   JOBS=2 tools/fault_sweep.sh OUT_DIR
#
# Classes (each a --faults spec at its defaults; gust flies the rigid-body vehicle, whose
# dynamics the gust and the wind act on):
#   none         no faults (the baseline of the same flights)
#   depth_drop   depth_drop
#   depth_blind  depth_blind
#   latency      latency
#   vio          vio_jump;vio_reset
#   starve       starve
#   gust         gust:mps=1.5;wind, --vehicle rigid (a 1.5 m/s push displaces the vehicle by at
#                most 0.17 m, inside the planning margin of 0.2 m: docs/results/faults.md)
#   all          all;gust:mps=1.5
# JOBS classes run at once (default 2). OUT_DIR/<class>/ holds closed_loop_sweep.sh's folders;
# OUT_DIR/faults.md (also printed) has one row per class and planner, summed over the worlds
# and world seeds: runs, goals, safe stops (stalled: at rest, nothing left that clears),
# timeouts, collisions, VIO failures, the smallest true clearance, the frames at which a fault
# acted and how the planner answered (the frames.csv `response` labels). PAPLAN is the binary.
set -euo pipefail

if [ $# -ne 1 ]; then
  echo "usage: $0 OUT_DIR   (CLASSES, WORLDS, WORLD_SEEDS, PLANNERS, RUNS, SEED, JOBS from the environment)" >&2
  exit 2
fi
out=$1
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
classes=${CLASSES:-none depth_drop depth_blind latency vio starve gust all}
jobs=${JOBS:-2}
export WORLDS=${WORLDS:-indoor road forest}
[[ $jobs =~ ^[1-9][0-9]*$ ]] || { echo "$0: JOBS: expected a count >= 1, got \"$jobs\"" >&2; exit 2; }

spec_of() {
  case $1 in
    none) echo "" ;;
    depth_drop | depth_blind | latency | starve) echo "--faults $1" ;;
    all) echo "--faults all;gust:mps=1.5" ;;
    vio) echo "--faults vio_jump;vio_reset" ;;
    gust) echo "--faults gust:mps=1.5;wind --vehicle rigid" ;;
    *) return 1 ;;
  esac
}
for c in $classes; do
  spec_of "$c" >/dev/null || { echo "$0: CLASSES: unknown class \"$c\" (none depth_drop depth_blind latency vio starve gust all)" >&2; exit 2; }
done
mkdir -p "$out"

running=0
for c in $classes; do
  echo "faults: class $c: $(spec_of "$c")" >&2
  SIM_ARGS="$(spec_of "$c")" "$root/tools/closed_loop_sweep.sh" "$out/$c" >"$out/$c.summary.md" 2>"$out/$c.log" &
  running=$((running + 1))
  if [ "$running" -ge "$jobs" ]; then
    wait -n || { echo "$0: a class failed, see $out/*.log" >&2; exit 1; }
    running=$((running - 1))
  fi
done
while [ "$running" -gt 0 ]; do
  wait -n || { echo "$0: a class failed, see $out/*.log" >&2; exit 1; }
  running=$((running - 1))
done

/usr/bin/python3 - "$out" $classes <<'EOF'
import collections, csv, glob, json, math, os, sys
out, classes = sys.argv[1], sys.argv[2:]
lines = ["# Faults in flight: outcomes per fault class", "",
         "| class | planner | runs | goal | safe stop | timeout | collision | VIO failure | min clearance (m) | "
         "fault frames | responses |",
         "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
for c in classes:
    rows = collections.OrderedDict()
    for params_path in sorted(glob.glob(os.path.join(out, c, "*.params.json"))):
        folder = params_path[:-len(".params.json")]
        prm = json.load(open(params_path))
        m = json.load(open(os.path.join(folder, "metrics.json")))
        r = rows.setdefault(prm["planner"], collections.Counter(clear=math.inf))
        for run in m["runs"]:
            r["runs"] += 1
            r[run["end"]] += 1
            r["clear"] = min(r["clear"], run["min_clearance_m"])
        with open(os.path.join(folder, "frames.csv"), newline="") as f:
            for row in csv.DictReader(f):
                if row.get("injected"):
                    r["injected"] += 1
                for part in filter(None, row.get("response", "").split("+")):
                    r["resp:" + part] += 1
    for planner, r in rows.items():
        n = r["runs"]
        resp = ", ".join("%s %d" % (k[5:], v) for k, v in sorted(r.items()) if k.startswith("resp:")) or "-"
        lines.append("| %s | %s | %d | %d | %d | %d | %d | %d | %.3f | %d | %s |" % (
            c, planner, n, r["goal"], r["stalled"], r["timeout"], r["collision"], r["vio_failure"], r["clear"],
            r["injected"], resp))
text = "\n".join(lines) + "\n"
path = os.path.join(out, "faults.md")
with open(path + ".tmp", "w") as f:
    f.write(text)
os.replace(path + ".tmp", path)
print(text, end="")
EOF

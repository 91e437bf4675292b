#!/usr/bin/env bash
# Fingerprints of the seeded outputs, to show that a restructuring changed nothing:
#
#   test/output_fingerprint.sh BUILD_DIR [OUT_DIR]
#
# Runs, in deterministic mode: `paplan plan` on the demo frame and on three real kitchen frames
# with 1 and 2 threads, `paplan run` on the kitchen stream (the 50 real frames), `paplan demo`,
# `paplan cost` on the demo's candidates with the scalar and the SIMD backend, and `paplan sim`
# on the indoor and forest worlds with the aware and the agnostic planner (2 runs each). Prints
# one md5 per output, with the wall-clock fields taken out (`stage_ms`, `overrun_ms`, the sim's
# timing columns). Compare the lines of two builds with `diff`; OUT_DIR keeps the outputs.
set -euo pipefail
if [ $# -lt 1 ] || [ $# -gt 2 ]; then
  echo "usage: test/output_fingerprint.sh BUILD_DIR [OUT_DIR]" >&2
  exit 2
fi
build="$(cd "$1" && pwd)"
paplan="$build/tools/paplan"
writer="$build/test/run_command_test"
for f in "$paplan" "$writer"; do
  [ -x "$f" ] || { echo "output_fingerprint: no $f (build first: tools/setup.sh)" >&2; exit 2; }
done
out="${2:-$(mktemp -d)}"
mkdir -p "$out"
py=/usr/bin/python3

# Drops the wall-clock fields from JSON (one document or one per line) and from CSV columns.
strip() {
  "$py" - "$1" <<'EOF'
import csv, io, json, os, re, sys
path = sys.argv[1]
TIMING = ("stage_ms", "overrun_ms", "wall_s", "elapsed_s", "frame_ms", "mesh_ms", "plan_ms",
          "setup_ms", "time_ms", "ms")
def clean(v):
    if isinstance(v, dict):
        return {k: clean(x) for k, x in v.items()
                if not (k in TIMING or k.endswith("_ms") or k.endswith("_wall_s"))}
    if isinstance(v, list):
        return [clean(x) for x in v]
    return v
text = open(path).read()
if path.endswith(".csv"):
    rows = list(csv.reader(io.StringIO(text)))
    keep = [i for i, name in enumerate(rows[0]) if not (name.endswith("_ms") or name in TIMING)]
    sys.stdout.write("\n".join(",".join(r[i] for i in keep) for r in rows) + "\n")
elif path.endswith(".txt"):  # the demo's table: its last column is the frame's wall time
    text = text.replace(os.path.dirname(path), "OUT")
    sys.stdout.write("\n".join(re.sub(r"[|][ 0-9.]+$", "|", l) for l in text.splitlines()) + "\n")
else:
    try:
        docs = [json.loads(text)]
    except ValueError:
        docs = [json.loads(l) for l in text.splitlines() if l.strip()]
    for d in docs:
        sys.stdout.write(json.dumps(clean(d), sort_keys=True) + "\n")
EOF
}
sum() {  # NAME FILE
  printf '%s  %s\n' "$(strip "$2" | md5sum | cut -d' ' -f1)" "$1"
}

"$paplan" demo --seed 1 --png "" --write-frame "$out/demo" > "$out/demo.txt" 2>&1
sum "demo --seed 1" "$out/demo.txt"
for t in 1 2; do
  "$paplan" plan "$out/demo/frame.json" --threads $t > "$out/plan_demo_t$t.json"
  sum "plan demo frame, $t threads" "$out/plan_demo_t$t.json"
done

PAPLAN_KITCHEN_STREAM="$out/kitchen.jsonl" \
  "$writer" --gtest_filter=RunCommandKitchen.PlansEveryFrameFromTheFirstPlanOnInDeterministicMode >/dev/null
"$paplan" run "$out/kitchen.jsonl" > "$out/run_kitchen.jsonl"
sum "run kitchen stream" "$out/run_kitchen.jsonl"
"$py" - "$out" <<'EOF'
import json, os, sys
out = sys.argv[1]
frames = [json.loads(l) for l in open(os.path.join(out, "kitchen.jsonl")) if l.strip()]
for k in (1, 25, 49):
    frame = dict(frames[0], **frames[k])
    frame.pop("t", None)
    json.dump(frame, open(os.path.join(out, "kitchen%d.json" % k), "w"))
EOF
for k in 1 25 49; do
  for t in 1 2; do
    "$paplan" plan "$out/kitchen$k.json" --threads $t > "$out/plan_kitchen${k}_t$t.json"
    sum "plan kitchen frame $k, $t threads" "$out/plan_kitchen${k}_t$t.json"
  done
done

# The cost scenario: the demo frame's camera and features, the candidate that plan chose and two
# variations of it.
"$py" - "$out" <<'EOF'
import json, os, sys
out = sys.argv[1]
frame = json.load(open(os.path.join(out, "demo", "frame.json")))
best = json.load(open(os.path.join(out, "plan_demo_t1.json")))["best"]
cand = {k: best[k] for k in ("p0", "v0", "a0", "pf", "T")}
scenario = {"camera": frame.get("vio_camera", frame["camera"]), "goal": frame["goal"],
            "features": frame["features"]}
scenario["candidates"] = [cand, dict(cand, T=cand["T"] * 1.5), dict(cand, pf=cand["p0"])]
json.dump(scenario, open(os.path.join(out, "cost.json"), "w"))
EOF
for b in scalar simd; do
  "$paplan" cost "$out/cost.json" --backend $b > "$out/cost_$b.json"
  sum "cost, $b" "$out/cost_$b.json"
done

for world in indoor forest; do
  for planner in aware agnostic; do
    d="$out/sim_${world}_$planner"
    "$paplan" sim --world $world --planner $planner --runs 2 --seed 1 --out "$d" 2>/dev/null >/dev/null
    sum "sim $world $planner metrics.json" "$d/metrics.json"
    sum "sim $world $planner frames.csv" "$d/frames.csv"
  done
done

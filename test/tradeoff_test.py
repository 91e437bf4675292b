#!/usr/bin/python3
"""tools/sim/tradeoff.py's equal-speed reading, without flights: interpolation between the agnostic
points, the end point within 5 % in speed, nothing beyond, the standard errors, the pooled mean
and standard error of a point's runs, the paplan sim command lines of a point and the agnostic
curve's own yaw rule (a fake paplan).

    test/tradeoff_test.py SOURCE_DIR
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(sys.argv[1], "tools", "sim"))
import tradeoff  # noqa: E402


def point(speed, error, se):
    return {"speed_m_s": speed, "error_m": error, "error_se_m": se}


def close(a, b):
    assert a is not None and abs(a - b) < 1e-12, (a, b)


agnostic = [point(2.0, 0.010, 0.002), point(1.0, 0.020, 0.001), point(3.0, None, None)]
# Halfway between 1 and 2 m/s (the unsorted list and the point without a value do not matter).
e, se = tradeoff.agnostic_at(agnostic, 1.5, "error_m")
close(e, 0.015)
close(se, math.hypot(0.5 * 0.001, 0.5 * 0.002))
# At a point's speed: that point.
e, se = tradeoff.agnostic_at(agnostic, 2.0, "error_m")
close(e, 0.010)
close(se, 0.002)
# Just past the fast end (2.08 m/s: the end is 3.8 % slower) and the slow end (0.96 m/s: 4.2 % faster).
close(tradeoff.agnostic_at(agnostic, 2.08, "error_m")[0], 0.010)
close(tradeoff.agnostic_at(agnostic, 0.96, "error_m")[0], 0.020)
# Further out: no agnostic value to compare with.
assert tradeoff.agnostic_at(agnostic, 2.2, "error_m") == (None, None)
assert tradeoff.agnostic_at(agnostic, 0.9, "error_m") == (None, None)

m, se = tradeoff.mean_and_se([1.0, 2.0, 3.0, None])
close(m, 2.0)
close(se, 1.0 / math.sqrt(3.0))
assert tradeoff.mean_and_se([]) == (None, None)
assert tradeoff.mean_and_se([4.0]) == (4.0, 0.0)

# The comparison: an aware point 20 % below the agnostic curve in every error.
aware = [{"speed_m_s": 1.5}]
curve = [{"speed_m_s": s} for s in (1.0, 2.0)]
for key, _, _ in tradeoff.ERRORS:
    aware[0][key], aware[0][key.replace("_m", "_se_m")] = 0.012, 0.0
    for p, v in zip(curve, (0.020, 0.010)):
        p[key], p[key.replace("_m", "_se_m")] = v, 0.0
tradeoff.compare(aware, curve)
for name in ("error", "rms_error", "pos_std"):
    close(aware[0]["%s_difference" % name], -0.2)
    close(aware[0]["%s_difference_se" % name], 0.0)
close(aware[0]["difference"], -0.2)
# fly(): one paplan sim per world seed, with the yaw rule and --sim-args, the runs pooled. A fake
# paplan records its arguments and writes a metrics.json of two runs, one whose VIO failed.
with tempfile.TemporaryDirectory() as tmp:
    fake = os.path.join(tmp, "paplan")
    with open(fake, "w") as f:
        f.write("""#!/bin/sh
echo "$@" >> "%s/calls"
while [ "$1" != --out ]; do shift; done
cat > "$2/metrics.json" <<'JSON'
{"runs": [{"vio_failure": false, "goal_reached": true, "mean_speed_m_s": 2.0, "final_pos_error_m": 0.01,
           "rms_pos_error_m": 0.005, "mean_pos_std_m": 0.02},
          {"vio_failure": true, "goal_reached": false, "mean_speed_m_s": 9.0, "final_pos_error_m": 9.0,
           "rms_pos_error_m": 9.0, "mean_pos_std_m": 9.0}]}
JSON
""" % tmp)
    os.chmod(fake, 0o755)
    # The yaw rule is fly()'s argument, not args.yaw_mode: the agnostic curve may fly another.
    args = argparse.Namespace(runs=2, seed=5, world_seeds=[1, 2], yaw_mode="goal", resume=False,
                              sim_args=["--vio-map", "true"])
    p = tradeoff.fly(fake, os.path.join(tmp, "out"), "road", args, "aware", ["--planner", "aware", "--k-perc", "30"])
    with open(os.path.join(tmp, "calls")) as f:
        calls = f.read().splitlines()
    assert len(calls) == 2, calls
    for ws, call in zip((1, 2), calls):
        want = ("sim --world road --runs 2 --seed 5 --world-seed %d --yaw-mode aware --out %s/out/ws%d "
                "--planner aware --k-perc 30 --vio-map true" % (ws, tmp, ws))
        assert call == want, (call, want)
    assert (p["runs"], p["vio_failures"], p["goal_reached"]) == (4, 2, 2), p
    close(p["speed_m_s"], 2.0)
    close(p["error_m"], 0.01)
    close(p["rms_error_m"], 0.005)
    close(p["error_se_m"], 0.0)

    # --agnostic-yaw-mode: the aware points fly --yaw-mode, the agnostic curve its own rule, and
    # tradeoff.json and tradeoff.md name both; a bad rule is one line and exit 2.
    os.remove(os.path.join(tmp, "calls"))
    script = os.path.join(sys.argv[1], "tools", "sim", "tradeoff.py")
    out = os.path.join(tmp, "mixed")
    done = subprocess.run([sys.executable, script, out, "--worlds", "road", "--runs", "1", "--k-percs", "0,30",
                           "--v-maxes", "2", "--yaw-mode", "aware", "--agnostic-yaw-mode", "goal", "--paplan", fake],
                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    assert done.returncode == 0, done
    with open(os.path.join(tmp, "calls")) as f:
        calls = f.read().splitlines()
    rules = [(c.split(" --planner ")[1].split()[0], c.split(" --yaw-mode ")[1].split()[0]) for c in calls]
    assert rules == [("aware", "aware"), ("aware", "aware"), ("agnostic", "goal")], rules
    with open(os.path.join(out, "tradeoff.json")) as f:
        r = json.load(f)
    assert (r["yaw_mode"], r["agnostic_yaw_mode"]) == ("aware", "goal"), r
    with open(os.path.join(out, "tradeoff.md")) as f:
        assert "yaw rule aware (the agnostic curve: goal)" in f.read()
    done = subprocess.run([sys.executable, script, out, "--agnostic-yaw-mode", "sideways", "--paplan", fake],
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and "--agnostic-yaw-mode" in done.stderr, done
print("tradeoff: ok")

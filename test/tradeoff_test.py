#!/usr/bin/python3
"""tools/sim/tradeoff.py's equal-speed reading, without flights: interpolation between the agnostic
points, the end point within 5 % in speed, nothing beyond, the standard errors, the pooled mean
and standard error of a point's runs, the table with the agnostic curve's own yaw rule, and the
command's usage line (it flies the study tools/sweep/studies/tradeoff.yaml; the flights are
test/sweep_test.py's, ctest SimTradeoff).

    test/tradeoff_test.py SOURCE_DIR
"""
import math
import os
import subprocess
import sys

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
# point(): a point pools its cells' runs; the runs whose VIO failed count, but not in the means.
good = {"vio_failure": False, "goal_reached": True, "mean_speed_m_s": 2.0, "final_pos_error_m": 0.01,
        "rms_pos_error_m": 0.005, "mean_pos_std_m": 0.02}
bad = {"vio_failure": True, "goal_reached": False, "mean_speed_m_s": 9.0, "final_pos_error_m": 9.0,
       "rms_pos_error_m": 9.0, "mean_pos_std_m": 9.0}
p = tradeoff.point([good, bad, dict(good), dict(bad)])
assert (p["runs"], p["vio_failures"], p["goal_reached"]) == (4, 2, 2), p
close(p["speed_m_s"], 2.0)
close(p["error_m"], 0.01)
close(p["rms_error_m"], 0.005)
close(p["error_se_m"], 0.0)

# markdown(): the table names both yaw rules when the agnostic curve flew its own, and the figure.
result = {"runs": 2, "seed": 5, "world_seeds": [1, 2], "yaw_mode": "aware", "agnostic_yaw_mode": "goal",
          "worlds": {"road": {"aware": [dict(k_perc=30.0, v_max=5.0, **p)], "agnostic": [dict(k_perc=0.0, v_max=2.0, **p)]}}}
tradeoff.compare(result["worlds"]["road"]["aware"], result["worlds"]["road"]["agnostic"])
text = tradeoff.markdown(result, "tradeoff.png")
assert "yaw rule aware (the agnostic curve: goal)" in text, text
assert "| road | aware | 30 | 5 | 2.00 | 10.0 ± 0.0 | 5.0 ± 0.0 | 20.0 | 2 / 4 | 2 | +0 ± 0 % |" in text, text
assert "| road | agnostic | 0 | 2 | 2.00 |" in text and text.endswith("![position error against mean speed](tradeoff.png)\n")

# The command is a wrapper of the study tools/sweep/studies/tradeoff.yaml: without OUT, one line, exit 2.
script = os.path.join(sys.argv[1], "tools", "sim", "tradeoff.py")
done = subprocess.run([sys.executable, script], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
assert done.returncode == 2 and done.stderr.count("\n") == 1 and "tradeoff.yaml" in done.stderr, done
print("tradeoff: ok")

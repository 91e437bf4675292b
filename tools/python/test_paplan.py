"""The Python module `paplan` (tools/python/paplan_module.cc), run by ctest as python_module_test
with PYTHONPATH on the folder of the built paplan*.so.

Run by hand, from tools/python: PYTHONPATH=../../build/python /usr/bin/python3 -m unittest -v test_paplan
"""
import math
import os
import re
import unittest

import numpy as np

import paplan

# The scene of test/plan_command_test.cc: 160x120 (f = 96.66, the RAPPIDS planning camera), a
# wall at 8 m with a 0.6 m wide pillar at 3 m, slightly left of the centre.
CAMERA = {"fx": 96.66, "fy": 96.66, "cx": 80, "cy": 60, "width": 160, "height": 120}
CONFIG = {"candidates": 300, "seed": 7, "invalid_depth": "max_range"}
GOAL = [10.0, 0.0, 1.5]


def depth_mm():
    d = np.full((120, 160), 8000, dtype=np.uint16)
    d[:, 60:80] = 3000
    return d


def landmarks():
    return np.array([[8.0, -3.0 + 0.4 * (i % 16), 0.2 + 0.5 * (i // 16)] for i in range(80)])


def state(t=0.0):
    return {"p": [0.5 * t, 0.0, 1.5], "v": [0.5, 0.0, 0.0], "a": [0.0, 0.0, 0.0], "yaw": 0.0}


def counts_add_up(c):
    return c["generated"] == (c["pruned"] + c["infeasible"] + c["colliding"] +
                              c["perception_degenerate"] + c["evaluated"])


class PlannerTest(unittest.TestCase):
    def test_plan_returns_the_plan_output_with_counters_that_add_up(self):
        planner = paplan.Planner(CONFIG)
        out = planner.plan(depth_mm(), CAMERA, state(), GOAL, landmarks())
        self.assertEqual(out["status"], "ok")
        best = out["best"]
        for k in ("p0", "v0", "a0", "pf"):
            self.assertEqual(len(best[k]), 3, k)
        # c_tot = k_perc c_perc + c_speed (SPEC §7), plus rest_cost for a tight rest.
        config = planner.config
        extra = best["c_tot"] - config["k_perc"] * best["c_perc"] - best["c_speed"]
        self.assertTrue(abs(extra) < 1e-9 or abs(extra - config["rest_cost"]) < 1e-9, best)
        c = out["counters"]
        self.assertEqual(c["generated"], 300)
        self.assertTrue(counts_add_up(c), c)
        self.assertGreater(c["colliding"], 0)  # the pillar and the wall reject some candidates
        self.assertIn(out["backend"], ("scalar", "simd", "cuda"))
        # The chosen end point keeps clear of the pillar (x = 3 m, |y| <= 0.3 m).
        x, y = best["pf"][0], best["pf"][1]
        self.assertFalse(x > 3.0 - 0.46 and abs(y) < 0.3 + 0.46, best["pf"])

    def test_metres_and_millimetres_give_the_same_choice(self):
        planner = paplan.Planner(CONFIG)
        mm = planner.plan(depth_mm(), CAMERA, state(), GOAL, landmarks())
        metres = planner.plan(depth_mm().astype(np.float32) * 1e-3, CAMERA, state(), GOAL, landmarks())
        cm = planner.plan((depth_mm() // 10).astype(np.uint16), CAMERA, state(), GOAL, landmarks(),
                          depth_scale_m=0.01)
        self.assertEqual(mm["best"], metres["best"])
        self.assertEqual(mm["best"], cm["best"])
        self.assertEqual(mm["counters"]["evaluated"], metres["counters"]["evaluated"])

    def test_step_keeps_the_receding_horizon_state(self):
        planner = paplan.Planner(CONFIG)
        first = planner.step(depth_mm(), CAMERA, state(0.0), GOAL, landmarks(), 0.0)
        self.assertEqual(first["step"], "new_plan")
        self.assertTrue(first["switched"])
        self.assertEqual(first["t"], 0.0)
        self.assertEqual(first["incumbent"]["t_start"], 0.0)
        for k in (1, 2, 3):
            t = k / 15.0
            out = planner.step(depth_mm(), CAMERA, state(t), GOAL, landmarks(), t)
            self.assertEqual(out["status"], "ok")
            self.assertIn(out["step"], ("new_plan", "incumbent_kept"))
            self.assertEqual(out["t"], t)
            self.assertEqual(out["switched"], out["step"] == "new_plan")
            self.assertLessEqual(out["incumbent"]["t_start"], t)
        # A time going backwards is a fault of the stream: rejected, as by `paplan run`.
        back = planner.step(depth_mm(), CAMERA, state(), GOAL, landmarks(), 0.0)
        self.assertEqual(back["status"], "rejected")
        self.assertRegex(back["error"], r"^t: 0 s is before the last planned frame's")
        self.assertFalse(back["faults"]["gap"])
        # The estimator lost: stop and hold, no search.
        lost = planner.step(depth_mm(), CAMERA, state(0.3), GOAL, landmarks(), 0.3, vio_lost=True)
        self.assertEqual(lost["status"], "holding")
        self.assertTrue(lost["faults"]["vio_lost"])
        self.assertEqual(lost["counters"]["generated"], 0)
        uncertain = planner.step(depth_mm(), CAMERA, state(0.4), GOAL, landmarks(), 0.4, position_std=2.0)
        self.assertTrue(uncertain["faults"]["vio_lost"])
        with self.assertRaisesRegex(ValueError, r"^position_std: "):
            planner.step(depth_mm(), CAMERA, state(0.5), GOAL, landmarks(), 0.5, position_std=-1.0)
        planner.reset()  # a new flight: the clock may start again
        self.assertEqual(planner.step(depth_mm(), CAMERA, state(), GOAL, landmarks(), 0.0)["step"], "new_plan")

    def test_verify_passes_the_choice_and_fails_a_trajectory_through_the_pillar(self):
        planner = paplan.Planner(CONFIG)
        out = planner.plan(depth_mm(), CAMERA, state(), GOAL, landmarks())
        verdict = planner.verify(depth_mm(), CAMERA, state(), out["best"])
        self.assertTrue(verdict["free"], verdict)
        self.assertGreater(verdict["samples"], 0)
        # Straight into the pillar at x = 3 m: its samples beyond 2.5 m are within radius_plan.
        through = {"p0": [0, 0, 1.5], "v0": [0.5, 0, 0], "a0": [0, 0, 0], "pf": [3.2, 0, 1.5], "T": 3.0}
        verdict = planner.verify(depth_mm(), CAMERA, state(), through)
        self.assertFalse(verdict["free"], verdict)
        self.assertGreater(verdict["max_violation_m"], 0.1)
        # The same image in metres: the same verdict.
        metres = planner.verify(depth_mm().astype(np.float32) * 1e-3, CAMERA, state(), through)
        self.assertEqual(metres["free"], verdict["free"])
        with self.assertRaisesRegex(ValueError, r"^trajectory\.T: must be a finite number > 0"):
            planner.verify(depth_mm(), CAMERA, state(), dict(through, T=0.0))
        with self.assertRaisesRegex(ValueError, r"^trajectory\.pf: missing required field"):
            planner.verify(depth_mm(), CAMERA, state(), {k: v for k, v in through.items() if k != "pf"})

    def test_goal_reached(self):
        out = paplan.Planner(CONFIG).step(depth_mm(), CAMERA, state(), [0.1, 0.0, 1.5], landmarks(), 0.0)
        self.assertEqual(out["status"], "goal_reached")
        self.assertEqual(out["step"], "goal_reached")

    def test_bad_input_raises_value_error_naming_the_field(self):
        planner = paplan.Planner(CONFIG)

        def plan(depth=None, camera=CAMERA, st=None, goal=GOAL, lm=None):
            return planner.plan(depth_mm() if depth is None else depth, camera,
                                state() if st is None else st, goal, landmarks() if lm is None else lm)

        cases = [
            (lambda: plan(st={"p": [0, 0, 1.5], "a": [0, 0, 0], "yaw": 0.0}), r"^state\.v: missing required field"),
            (lambda: plan(st=dict(state(), q_WB=[1, 0, 0])), r"^state\.q_WB: expected \[w, x, y, z\]"),
            (lambda: plan(camera=dict(CAMERA, width=320)), r"^camera\.width: 320 does not match the depth image width 160"),
            (lambda: plan(camera=dict(CAMERA, fxx=1)), r"^camera\.fxx"),
            (lambda: plan(goal=[1, 2]), r"^goal"),
            (lambda: plan(lm=np.array([[math.nan, 0.0, 1.0]])), r"^landmarks\[0\]"),
            (lambda: plan(depth=np.zeros((120, 160), dtype=np.int32)), r"^depth: dtype must be float32"),
            (lambda: plan(depth=np.zeros(160, dtype=np.float32)), r"^depth: expected a 2-D array"),
            (lambda: paplan.Planner({"radius_plan": 0.1}), r"^config\.radius_plan"),
            (lambda: paplan.Planner({"k_percc": 1}), r"^config\.k_percc"),
            (lambda: paplan.Planner(CONFIG, backend="gpu"), r"^backend"),
        ]
        for call, pattern in cases:
            with self.subTest(pattern=pattern):
                with self.assertRaisesRegex(ValueError, pattern):
                    call()


class CostTest(unittest.TestCase):
    SCENARIO = {
        "camera": {"fx": 386, "fy": 386, "cx": 320, "cy": 240, "width": 640, "height": 480},
        "goal": [10, 0, 1.2],
        "features": [[6, -1 + 0.25 * i, 0.5 + 0.2 * (i % 5)] for i in range(12)],
        "candidates": [{"p0": [0, 0, 1.2], "v0": [1, 0, 0], "pf": [3, 0, 1.2], "T": 2.0},
                       {"p0": [0, 0, 1.2], "pf": [3, 1, 1.2], "T": 2.5}],
    }

    def test_returns_the_cost_output(self):
        out = paplan.cost(self.SCENARIO)
        self.assertEqual(len(out["candidates"]), 2)
        for c in out["candidates"]:
            self.assertIsInstance(c["c_speed"], float)
            self.assertTrue(c["c_perc"] is None or c["c_perc"] >= 0.0)
            self.assertGreater(len(c["samples"]), 0)

    def test_bad_scenario_names_the_field(self):
        bad = dict(self.SCENARIO, candidates=[{"p0": [0, 0, 1.2], "pf": [3, 0, 1.2], "T": -1.0}])
        with self.assertRaisesRegex(ValueError, r"^candidates\[0\]\.T: must be in \(0, 60\]"):
            paplan.cost(bad)


class ConfigTest(unittest.TestCase):
    def test_the_default_planner_is_the_flight_profile(self):
        c = paplan.Planner().config
        self.assertEqual(c["profile"], "flight")
        self.assertEqual(c["tilt_max_deg"], 25.0)
        self.assertEqual(c["yaw_mode"], "aware")
        self.assertIsNone(c["candidates"])  # budget mode
        p = paplan.Planner({"profile": "paper", "rescue_candidates": 4}).config
        self.assertEqual(p["profile"], "paper")
        self.assertEqual(p["tilt_max_deg"], 90.0)
        self.assertEqual(p["rescue_candidates"], 4)  # an option over the profile
        self.assertEqual(paplan.Planner(p).config, p)  # what it prints, it reads back

    def test_each_step_draws_its_own_seed_and_reset_starts_again(self):
        planner = paplan.Planner(CONFIG)
        first = [planner.step(depth_mm(), CAMERA, state(0.0), GOAL, landmarks(), 0.0)]
        first.append(planner.step(depth_mm(), CAMERA, state(0.0), GOAL, landmarks(), 0.0))
        planner.reset()
        again = [planner.step(depth_mm(), CAMERA, state(0.0), GOAL, landmarks(), 0.0)]
        again.append(planner.step(depth_mm(), CAMERA, state(0.0), GOAL, landmarks(), 0.0))
        for a, b in zip(first, again):
            self.assertEqual(a["best"], b["best"])
            self.assertEqual(a["counters"]["infeasible"], b["counters"]["infeasible"])
        # Frame 1 plans the same frame with another seed: another search, not a copy of frame 0's.
        once = paplan.Planner(CONFIG).plan(depth_mm(), CAMERA, state(0.0), GOAL, landmarks())
        self.assertNotEqual((first[1]["counters"]["infeasible"], first[1]["counters"]["colliding"]),
                            (once["counters"]["infeasible"], once["counters"]["colliding"]))

    def test_bad_configuration_names_the_option(self):
        with self.assertRaisesRegex(ValueError, r"^config\.profile: expected flight or paper"):
            paplan.Planner({"profile": "race"})
        with self.assertRaisesRegex(ValueError, r"^config\.rescue_candidates"):
            paplan.Planner({"rescue_candidates": -1})
        with self.assertRaisesRegex(ValueError, r"^config\.yaw_mode"):
            paplan.sim(config={"yaw_mode": "spin"})
        with self.assertRaisesRegex(ValueError, r"^config\.seed: the simulator derives"):
            paplan.sim(config={"seed": 3})


class SimTest(unittest.TestCase):
    def test_the_planner_object_reaches_the_simulated_planner(self):
        slow = paplan.sim(world="plane", runs=1, seed=3, candidates=200, max_duration_s=4.0,
                          config={"v_max": 0.8, "yaw_mode": "goal"})
        self.assertLessEqual(slow["runs"][0]["mean_speed_m_s"], 0.8)
        fast = paplan.sim(world="plane", runs=1, seed=3, candidates=200, max_duration_s=4.0)
        self.assertGreater(fast["runs"][0]["mean_speed_m_s"], 0.8)

    def test_flies_a_short_run_and_returns_the_metrics(self):
        out = paplan.sim(world="indoor", planner="aware", runs=1, seed=3, candidates=200, max_duration_s=2.0)
        self.assertEqual(out["planner"], "aware")
        self.assertEqual(len(out["runs"]), 1)
        self.assertEqual(out["summary"]["runs"], 1)
        self.assertIn("mean_pos_std_m", out["summary"])

    def test_bad_options_name_the_option(self):
        with self.assertRaisesRegex(ValueError, r"^planner: expected aware or agnostic"):
            paplan.sim(planner="smart")
        with self.assertRaisesRegex(ValueError, r"^runs: must be >= 1"):
            paplan.sim(runs=0)
        with self.assertRaisesRegex(ValueError, r"^world: "):
            paplan.sim(world="moon")


class ReadmeTest(unittest.TestCase):
    def test_the_readme_example_runs(self):
        with open(os.environ.get("PAPLAN_README", "../../README.md"), encoding="utf-8") as f:
            readme = f.read()
        section = readme.index("### Python")
        block = re.search(r"```python\n(.*?)```", readme[section:], re.S)
        self.assertIsNotNone(block, "README.md: no python block after ### Python")
        scope = {}
        exec(compile(block.group(1), "README.md", "exec"), scope)  # noqa: S102 (our own README)
        self.assertEqual(scope["out"]["status"], "ok")


if __name__ == "__main__":
    unittest.main()

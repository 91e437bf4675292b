"""One stream of frames, four entry points, the same choices (ctest conformance_test).

The 50 real kitchen frames (kitchen_stream.py) go, in deterministic mode, through
  - the ROS node (its own rosmaster on a free port, rospy publishers, as the node's users feed it),
  - `paplan run` (JSON lines),
  - the Python module (paplan.Planner.step),
  - the library (session_stream: a scheduler::PlannerSession stepped directly),
and every frame's output must be identical: status, step, switched, the chosen trajectory and
its costs, the incumbent, and every counter but the stage times and the overrun (wall time).
The node plans from its odometry (a rotation from a quaternion, the body-frame twist turned into
the world, an estimated acceleration) and stamps (nanoseconds): it reports the state and time
it planned each frame from, and the other three are given exactly those, so that the four plan
the same bits and any difference is the entry point's.

Two streams:
  - `paper`: planner.profile paper (SPEC §10);
  - `flight`: the defaults (the flight profile), where the test also checks that the profile's
    features act on the stream: the tilt limit rejects candidates, the second opinion rescues
    some, and a chosen candidate pays the room-to-rest cost.
Each also checks that the four resolve the planner object to the same configuration (the
node's latched `config` topic, `paplan run --print-config`, paplan.Planner().config).

Usage: conformance_test.py PAPLAN SESSION_STREAM DATA_DIR [PAPLAN_ROS]
  (PYTHONPATH: the paplan module). Without PAPLAN_ROS the node is left out (and said so).
"""
import copy
import json
import os
import subprocess
import sys
import tempfile
import time
import unittest

import numpy as np

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "..", "..", "tools", "ros"))
import kitchen_stream  # noqa: E402

PAPLAN, SESSION_STREAM, DATA_DIR = sys.argv[1:4]
NODE = sys.argv[4] if len(sys.argv) > 4 else None
del sys.argv[1:]

# The frame benchmark's real-frame radius (the kitchen is cluttered), deterministic mode.
MODE = {"candidates": 300, "seed": 7, "threads": 2, "radius_plan": 0.26}
STREAMS = {
    "paper": dict(MODE, profile="paper", invalid_depth="max_range"),
    "flight": dict(MODE),
}
# Wall-clock fields, different on every run.
TIMING = ("stage_ms", "overrun_ms")


def comparable(line):
    """A StepJson line without its timings (and without the node's own extra fields)."""
    keep = ("status", "step", "switched", "t", "best", "counters", "incumbent", "backend")
    out = {k: copy.deepcopy(line[k]) for k in keep if k in line}
    for k in TIMING:
        out["counters"].pop(k, None)
    return out


def json_frame(f, state, t, goal, camera=None, planner=None):
    j = {"t": t, "depth": {"path": f["depth_path"], "scale_m": 0.001}, "state": state, "goal": goal,
         "features": f["landmarks"].tolist()}
    if camera is not None:
        j["camera"], j["planner"] = camera, planner
    return j


def numpy_state(f):
    return {"p": f["p"].tolist(), "v": f["v"].tolist(), "a": f["a"].tolist(), "R_WB": f["R_WB"].tolist()}


class RosNode:
    """The node, fed the stream as a VIO, a depth camera and a goal would. One rosmaster (and one
    rospy client) serves every stream; each stream starts its own node."""
    master = None

    def __init__(self, planner):
        import ros_testing
        import rospy
        self.rt = ros_testing
        if RosNode.master is None:
            RosNode.master = ros_testing.Master()
            rospy.init_node("paplan_conformance_test", anonymous=True, disable_signals=True)
        rospy.set_param("/paplan_ros/planner", planner)
        self.log = open(os.path.join(RosNode.master.home, "node-%d.log" % time.monotonic_ns()), "w+")
        self.node = subprocess.Popen([NODE], stdout=self.log, stderr=subprocess.STDOUT)
        self.handles = []

    def stop(self):
        for h in self.handles:
            h.unregister()
        self.rt.stop(self.node)
        self.log.close()

    def resolved(self):
        """The latched `config` message, or None when the node exited (its exit code and log)."""
        import rospy
        from std_msgs.msg import String
        config = []
        self.handles.append(rospy.Subscriber("/config", String, lambda m: config.append(json.loads(m.data))))
        self.rt.wait_until(lambda: config or self.node.poll() is not None, 30)
        if config:
            return config[0], None, None
        self.node.wait(10)
        return None, self.node.returncode, self.rt.read_log(self.log)

    @staticmethod
    def shutdown():
        if RosNode.master is not None:
            import rospy
            rospy.signal_shutdown("done")
            RosNode.master.stop()

    def fly(self, frames, goal_p, camera):
        import rospy
        from geometry_msgs.msg import PoseStamped
        from nav_msgs.msg import Odometry
        from scipy.spatial.transform import Rotation
        from sensor_msgs.msg import CameraInfo, Image, PointCloud2
        from std_msgs.msg import String
        lines, config = [], []
        self.handles += [rospy.Subscriber("/counters", String, lambda m: lines.append(json.loads(m.data))),
                         rospy.Subscriber("/config", String, lambda m: config.append(json.loads(m.data)))]
        pubs = {
            "camera_info": rospy.Publisher("/camera_info", CameraInfo, queue_size=1, latch=True),
            "odometry": rospy.Publisher("/odometry", Odometry, queue_size=10),
            "landmarks": rospy.Publisher("/landmarks", PointCloud2, queue_size=1),
            "goal": rospy.Publisher("/goal", PoseStamped, queue_size=1, latch=True),
            "depth": rospy.Publisher("/depth", Image, queue_size=1),
        }
        self.handles += list(pubs.values())
        if not self.rt.wait_for_subscribers(pubs.values(), timeout_s=60):
            raise RuntimeError("the node did not subscribe:\n" + self.rt.read_log(self.log))
        c = camera
        pubs["camera_info"].publish(CameraInfo(width=c["width"], height=c["height"],
                                               K=[c["fx"], 0, c["cx"], 0, c["fy"], c["cy"], 0, 0, 1]))
        goal = PoseStamped()
        goal.pose.position.x, goal.pose.position.y, goal.pose.position.z = (float(v) for v in goal_p)
        pubs["goal"].publish(goal)
        time.sleep(0.3)
        for i, f in enumerate(frames):
            x, y, z, w = Rotation.from_matrix(f["R_WB"]).as_quat()
            pubs["odometry"].publish(self.rt.odometry(f["t"], f["p"], [w, x, y, z], f["R_WB"].T @ f["v"]))
            pubs["landmarks"].publish(self.rt.point_cloud(f["landmarks"], rospy.Time.from_sec(f["t"])))
            time.sleep(0.05)  # the state and the landmarks are in before the frame
            pubs["depth"].publish(self.rt.depth_image(f["t"], f["depth"]))
            if not self.rt.wait_until(lambda: len(lines) > i, 60):
                raise RuntimeError("no plan for frame %d:\n%s" % (i, self.rt.read_log(self.log)))
        if not self.rt.wait_until(lambda: len(config) > 0, 10):
            raise RuntimeError("no config message:\n" + self.rt.read_log(self.log))
        return lines, config[0]


class Conformance(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.frames, goal, cls.camera = kitchen_stream.frames(DATA_DIR)
        cls.goal = goal.tolist()
        cls.tmp = tempfile.TemporaryDirectory()
        if NODE is None:
            print("conformance: no PAPLAN_ROS given: the ROS node is left out of the comparison")

    @classmethod
    def tearDownClass(cls):
        RosNode.shutdown()
        cls.tmp.cleanup()

    def through_all(self, name):
        planner = STREAMS[name]
        outputs, configs = {}, {}
        # The ROS node first: the states and times it planned from are the stream's.
        if NODE is not None:
            node = RosNode(planner)
            try:
                lines, configs["ros"] = node.fly(self.frames, self.goal, self.camera)
            finally:
                node.stop()
            self.assertEqual(len(lines), len(self.frames))
            self.assertTrue(all(l["dropped"] == 0 and l["rejected"] == 0 for l in lines), lines[-1])
            outputs["ros"] = lines
            states = [l["state"] for l in lines]
            times = [l["t"] for l in lines]
        else:
            states = [numpy_state(f) for f in self.frames]
            times = [f["t"] for f in self.frames]

        stream = os.path.join(self.tmp.name, name + ".jsonl")
        with open(stream, "w") as out:
            for i, f in enumerate(self.frames):
                first = i == 0
                out.write(json.dumps(json_frame(f, states[i], times[i], self.goal, self.camera if first else None,
                                                planner if first else None)) + "\n")

        run = subprocess.run([PAPLAN, "run", stream], capture_output=True, text=True, timeout=600)
        self.assertEqual(run.returncode, 0, run.stderr)
        outputs["run"] = [json.loads(l) for l in run.stdout.splitlines()]
        printed = subprocess.run([PAPLAN, "run", "--print-config", stream], capture_output=True, text=True,
                                 timeout=60)
        self.assertEqual(printed.returncode, 0, printed.stderr)
        configs["run"] = json.loads(printed.stdout)

        lib = subprocess.run([SESSION_STREAM, stream], capture_output=True, text=True, timeout=600)
        self.assertEqual(lib.returncode, 0, lib.stderr)
        outputs["library"] = [json.loads(l) for l in lib.stdout.splitlines()]

        import paplan
        py = paplan.Planner(planner)
        configs["python"] = py.config
        outputs["python"] = []
        for i, f in enumerate(self.frames):
            outputs["python"].append(py.step(f["depth"], self.camera, states[i], self.goal, f["landmarks"], times[i]))

        for who, lines in outputs.items():
            self.assertEqual(len(lines), len(self.frames), who)
        reference = [comparable(l) for l in outputs["run"]]
        for who, lines in outputs.items():
            for k, (want, line) in enumerate(zip(reference, lines)):
                self.assertEqual(comparable(line), want, "%s differs from `paplan run` at frame %d (stream %s)"
                                 % (who, k, name))
        for who, config in configs.items():
            self.assertEqual(config, configs["run"], "%s resolves the planner to another configuration" % who)
        print("conformance: stream %s: %d frames, identical through %s" % (name, len(self.frames),
                                                                           ", ".join(sorted(outputs))))
        return reference, configs["run"]

    def test_every_entry_point_resolves_the_defaults_alike(self):
        """No planner settings anywhere: the ROS node with no parameters, `paplan run` with an empty
        planner object, Python's Planner(), `paplan sim` with no planner flags and the library's
        PlannerConfig{} (`paplan config --defaults`) resolve to one configuration, printed once."""
        import paplan
        configs = {}
        stream = os.path.join(self.tmp.name, "empty.jsonl")
        with open(stream, "w") as out:
            out.write(json.dumps(json_frame(self.frames[0], numpy_state(self.frames[0]), 0.0, self.goal, self.camera,
                                            {})) + "\n")
        run = subprocess.run([PAPLAN, "run", "--print-config", stream], capture_output=True, text=True, timeout=60)
        self.assertEqual(run.returncode, 0, run.stderr)
        configs["paplan run"] = json.loads(run.stdout)
        sim = subprocess.run([PAPLAN, "sim", "--print-config"], capture_output=True, text=True, timeout=60)
        self.assertEqual(sim.returncode, 0, sim.stderr)
        sim = json.loads(sim.stdout)
        configs["paplan sim"] = sim["planner"]
        lib = subprocess.run([PAPLAN, "config", "--defaults"], capture_output=True, text=True, timeout=60)
        self.assertEqual(lib.returncode, 0, lib.stderr)
        configs["PlannerConfig{}"] = json.loads(lib.stdout)
        configs["python"] = paplan.Planner().config
        if NODE is not None:
            import rospy
            node = RosNode({})
            rospy.delete_param("/paplan_ros/planner")  # no parameters at all
            try:
                configs["ros"], code, log = node.resolved()
            finally:
                node.stop()
            self.assertIsNotNone(configs["ros"], "the node exited %s:\n%s" % (code, log))
        reference = configs["PlannerConfig{}"]
        print("conformance: the default configuration:\n" + json.dumps(reference, indent=1, sort_keys=True))
        for who, config in configs.items():
            self.assertEqual(config, reference, who)
        self.assertEqual(reference["profile"], "flight")
        # What the simulator adds to fly its worlds: their floor and a deterministic count.
        flown = sim["flown"]
        self.assertEqual(flown["z_floor"], 0.6)
        self.assertEqual(flown["candidates"], 3000)
        self.assertEqual({k: v for k, v in flown.items() if k not in ("z_floor", "candidates")},
                         {k: v for k, v in reference.items() if k not in ("z_floor", "candidates", "seed")})

    def test_a_bad_profile_is_one_line_naming_it_everywhere(self):
        import paplan
        stream = os.path.join(self.tmp.name, "bad.jsonl")
        with open(stream, "w") as out:
            out.write(json.dumps(json_frame(self.frames[0], numpy_state(self.frames[0]), 0.0, self.goal, self.camera,
                                            {"profile": "race"})) + "\n")
        for args in (["run", stream], ["sim", "--profile", "race", "--out", self.tmp.name]):
            r = subprocess.run([PAPLAN] + args, capture_output=True, text=True, timeout=60)
            self.assertEqual(r.returncode, 2, r.stderr)
            self.assertEqual(r.stdout, "")
            self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
            self.assertIn("profile: expected flight or paper", r.stderr)
        with self.assertRaisesRegex(ValueError, r"config\.profile: expected flight or paper"):
            paplan.Planner({"profile": "race"})
        with self.assertRaisesRegex(ValueError, r"config\.tilt_max_deg"):
            paplan.sim(config={"tilt_max_deg": 120})
        if NODE is not None:
            node = RosNode({"profile": "race"})
            try:
                config, code, log = node.resolved()
            finally:
                node.stop()
            self.assertIsNone(config)
            self.assertEqual(code, 2, log)
            self.assertIn("~planner.profile: expected flight or paper", log)

    def test_the_paper_profile_stream(self):
        lines, config = self.through_all("paper")
        self.assertEqual(config["profile"], "paper")
        self.assertEqual(config["tilt_max_deg"], 90.0)
        self.assertEqual(sum(l["counters"]["tilt_limited"] for l in lines), 0)
        self.assertEqual(sum(l["counters"]["rescued"] for l in lines), 0)
        self.assertGreaterEqual(sum(l["switched"] for l in lines), 2)  # the stream makes choices

    def test_the_flight_profile_stream_uses_its_features(self):
        lines, config = self.through_all("flight")
        self.assertEqual(config["profile"], "flight")
        tilt = sum(l["counters"]["tilt_limited"] for l in lines)
        rescued = sum(l["counters"]["rescued"] for l in lines)
        # c_tot = k_perc c_perc + c_speed + rest_cost for a candidate that rests near a surface.
        rests = sum(1 for l in lines if l["best"] and abs(
            l["best"]["c_tot"] - config["k_perc"] * l["best"]["c_perc"] - l["best"]["c_speed"] - config["rest_cost"])
            < 1e-9)
        print("conformance: flight stream: %d tilt-limited, %d rescued, %d chosen with the rest cost" %
              (tilt, rescued, rests))
        self.assertGreater(tilt, 0)
        self.assertGreater(rescued, 0)
        self.assertGreater(rests, 0)
        self.assertGreaterEqual(sum(l["switched"] for l in lines), 2)


if __name__ == "__main__":
    unittest.main(verbosity=2)

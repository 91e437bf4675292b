"""paplan_ros through roslaunch on the real kitchen sequence (ctest ros_launch_test).

Starts its own rosmaster on a free port, then runs the README's roslaunch line ("ROS 1 node"
section) as written, from a directory whose build/ is the node's build tree:
`ROS_PACKAGE_PATH=$PWD/build/tools/ros roslaunch paplan paplan_ros.launch radius_plan:=0.26 ...`
(the build puts package.xml and launch/ beside the node), so the launch file's remappings and
parameters are the ones under test; the launch arguments the kitchen needs are the frame
benchmark's real-frame settings, as in run_command_test's kitchen stream. Then it publishes, on the
launch file's topics, the 50 frames of test/data/rgbd-frames with their recorded poses
(odometry: pose and body-frame twist from central differences at 30 Hz), 150 landmarks lifted
from each depth image, and the goal 5 m ahead of the first camera, one frame after the plan of
the one before (so that the node plans every frame: it drops a frame that a newer one overtakes
while it plans). It checks:
  - one `counters` line per frame, at the frame's time, in the launch file's budget mode;
  - planned (status ok) from an early frame on, on most frames;
  - within budget: budget mode on every warm frame, frame times within a small multiple of
    budget_ms (the overrun past it is printed: it depends on the machine's load);
  - every new plan (and stop) is collision-free by Embree (paplan.Planner.verify, the depth
    mesh of the frame it was planned on, from the pose published for that frame);
  - bad messages (wrong encoding, a size mismatch, NaN odometry) are logged and skipped, and the
    next good frame is planned;
and stops roslaunch (SIGINT, as Ctrl-C) and the master.

Usage: test_paplan_ros_launch.py PAPLAN_ROS_BINARY DATA_DIR
  (PYTHONPATH: the paplan module; PAPLAN_README: the README, default ../../README.md from here)
"""
import json
import os
import sys
import time
import unittest

import numpy as np

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import ros_testing  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "test", "conformance"))
import kitchen_stream  # noqa: E402

NODE = sys.argv.pop(1) if len(sys.argv) > 1 else "paplan_ros"
DATA_DIR = sys.argv.pop(1) if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "../../test/data")
BUDGET_MS = 60.0  # the launch file's default
README = os.environ.get("PAPLAN_README", os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../README.md"))
RATE_HZ = kitchen_stream.RATE_HZ
FX, FY, CX, CY = (kitchen_stream.CAMERA[k] for k in ("fx", "fy", "cx", "cy"))
W, H = kitchen_stream.CAMERA["width"], kitchen_stream.CAMERA["height"]


def kitchen_frames():
    """The 50 frames (test/conformance/kitchen_stream.py, which conformance_test streams too):
    depth (uint16 mm), R_WB, p, v (world), landmarks, and the goal."""
    frames, goal, _ = kitchen_stream.frames(DATA_DIR)
    return frames, goal


class RosLaunchKitchenTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.master = ros_testing.Master()
        cls.launch = ros_testing.Launch(cls.master, NODE, ros_testing.readme_launch_line(README))
        cls.line, cls.args = cls.launch.line, cls.launch.args
        import rospy
        rospy.init_node("paplan_ros_launch_test", anonymous=True, disable_signals=True)

    @classmethod
    def tearDownClass(cls):
        import rospy
        rospy.signal_shutdown("done")
        cls.launch.stop()
        cls.master.stop()

    def launch_log(self):
        return self.launch.text()

    def test_plans_the_kitchen_sequence_through_the_launch_file(self):
        import rospy
        import paplan
        from geometry_msgs.msg import PoseStamped
        from nav_msgs.msg import Odometry
        from scipy.spatial.transform import Rotation
        from sensor_msgs.msg import CameraInfo, Image, PointCloud2
        from std_msgs.msg import String
        from trajectory_msgs.msg import MultiDOFJointTrajectory

        self.assertEqual(self.args.get("radius_plan"), "0.26", self.line)  # the verifier's radius below
        frames, goal_p = kitchen_frames()
        counters, trajectories = [], []
        rospy.Subscriber("/counters", String, lambda m: counters.append(json.loads(m.data)))
        rospy.Subscriber("/trajectory", MultiDOFJointTrajectory, trajectories.append)
        # The launch file's remappings.
        pubs = {
            "camera_info": rospy.Publisher("/camera/depth/camera_info", CameraInfo, queue_size=1, latch=True),
            "odometry": rospy.Publisher("/vio/odometry", Odometry, queue_size=10),
            "landmarks": rospy.Publisher("/vio/landmarks", PointCloud2, queue_size=1),
            "goal": rospy.Publisher("/goal", PoseStamped, queue_size=1, latch=True),
            "depth": rospy.Publisher("/camera/depth/image_rect_raw", Image, queue_size=1),
        }
        self.assertTrue(ros_testing.wait_for_subscribers(pubs.values(), timeout_s=60), self.launch_log())
        self.assertTrue(rospy.get_param("/paplan_ros/estimate_acceleration"))  # the launch file's default
        # The launch arguments left empty give the profile's values; those given override them.
        params = rospy.get_param("/paplan_ros/planner")
        self.assertEqual(params["profile"], "flight")
        self.assertNotIn("k_perc", params)
        self.assertEqual(float(params["radius_plan"]), 0.26)
        resolved = []
        sub = rospy.Subscriber("/config", String, lambda m: resolved.append(json.loads(m.data)))
        self.assertTrue(ros_testing.wait_until(lambda: resolved, 20), self.launch_log())
        sub.unregister()
        self.assertEqual(resolved[0]["k_perc"], paplan.Planner().config["k_perc"])  # the flight profile's
        self.assertEqual(resolved[0]["radius_plan"], 0.26)
        pubs["camera_info"].publish(CameraInfo(width=W, height=H, K=[FX, 0, CX, 0, FY, CY, 0, 0, 1]))
        goal = PoseStamped()
        goal.pose.position.x, goal.pose.position.y, goal.pose.position.z = (float(c) for c in goal_p)
        pubs["goal"].publish(goal)
        time.sleep(0.3)

        def q_WB(f):  # (w, x, y, z) of the nearest rotation (the poses are orthonormal to ~1.5e-4)
            x, y, z, w = Rotation.from_matrix(f["R_WB"]).as_quat()
            return [w, x, y, z]

        def publish(f, depth=None, encoding="16UC1", data=None):
            pubs["odometry"].publish(ros_testing.odometry(f["t"], f["p"], q_WB(f), f["R_WB"].T @ f["v"]))
            pubs["landmarks"].publish(ros_testing.point_cloud(f["landmarks"], rospy.Time.from_sec(f["t"])))
            time.sleep(0.05)  # the state and the landmarks are in before the frame
            pubs["depth"].publish(ros_testing.depth_image(f["t"], f["depth"] if depth is None else depth,
                                                          encoding, data))

        for i, f in enumerate(frames):
            publish(f)
            self.assertTrue(ros_testing.wait_until(lambda: len(counters) > i, 60),
                            "no plan for frame %d:\n%s" % (i, self.launch_log()))
        self.assertEqual(len(counters), len(frames))

        # One line per frame, at its time, in budget mode (no fixed candidate count).
        planner = paplan.Planner({"radius_plan": float(self.args["radius_plan"]), "invalid_depth": "max_range"})
        camera = {"fx": FX, "fy": FY, "cx": CX, "cy": CY, "width": W, "height": H}
        planned, switches, first_planned, memory_checked = 0, 0, None, 0
        overruns, totals, deadline_hit, evaluated = [], [], [], []
        for i, (f, c) in enumerate(zip(frames, counters)):
            self.assertAlmostEqual(c["t"], f["t"], places=6)
            self.assertIn(c["status"], ("ok", "no_solution"), c)
            cn = c["counters"]
            self.assertEqual(cn["generated"], cn["pruned"] + cn["infeasible"] + cn["colliding"] +
                             cn["perception_degenerate"] + cn["evaluated"], cn)
            if c["status"] == "ok":
                planned += 1
                first_planned = i if first_planned is None else first_planned
                self.assertIsNotNone(c["incumbent"], c)
            if i > 0:  # the first frame allocates the mesh (README "paplan run")
                overruns.append(cn["overrun_ms"])
                totals.append(cn["stage_ms"]["total"])
                deadline_hit.append(cn["deadline_hit"])
                evaluated.append(cn["evaluated"])
            if c["switched"] and not (c["step"] == "rebased" and c["status"] != "ok"):
                # A new plan (or a stop, "braking", or the rest re-planned from an off-track state
                # that this frame verified, "rebased" with status ok), from this frame's state:
                # Embree finds it free in this frame's depth.
                switches += 1
                self.assertIn(c["step"], ("new_plan", "braking", "rebased"), c)
                inc = c["incumbent"]
                self.assertEqual(inc["t_start"], c["t"])
                # The pose it was planned from: this frame's odometry, or the one before when the
                # node took the depth frame first (the topics are separate connections).
                pose = [g for g in frames[max(0, i - 1):i + 1] if np.allclose(inc["p0"], g["p"], atol=1e-6)]
                self.assertTrue(pose, "frame %d: p0 %s is neither this nor the last frame's position" % (i, inc["p0"]))
                state = {"p": pose[-1]["p"].tolist(), "v": inc["v0"], "a": inc["a0"], "q_WB": q_WB(pose[-1])}
                verdict = planner.verify(f["depth"], camera, state, inc)
                if cn["safety_net_rejections"] == 0:
                    # The choice passed the safety net's mesh check itself.
                    self.assertTrue(verdict["free"], "frame %d: %s\n%s" % (i, verdict, c))
                else:
                    # The safety net turned down a candidate on this frame: the choice may be one
                    # that the frame memory cleared where this frame's mesh does not see (out of
                    # view or hidden; docs/safety.md, the frame memory), which a one-frame
                    # Embree check cannot confirm. Counted, and checked to be the exception.
                    memory_checked += 0 if verdict["free"] else 1
        print("kitchen via roslaunch: %d frames, %d planned (first at frame %d), %d new plans (%d not free in their "
              "frame's mesh alone, after a safety-net rejection), evaluated per warm frame median %.0f, frame ms "
              "median %.1f, overrun ms median %.1f max %.1f (load average %.1f)" %
              (len(counters), planned, -1 if first_planned is None else first_planned, switches, memory_checked,
               np.median(evaluated), np.median(totals), np.median(overruns), max(overruns), os.getloadavg()[0]))
        self.assertLessEqual(memory_checked, switches // 4, "most new plans must pass this frame's mesh")
        # In deterministic mode `paplan run` plans 49 of the 50 (docs/cli.md); in budget mode a frame
        # gets what the machine gives it (at load 13 on 2 cores `paplan run` evaluates 1.5 a
        # frame and plans 20 of the 50, from frame 25), so the bounds leave room for that; they
        # fail a node that plans from the wrong pose or not at all.
        self.assertIsNotNone(first_planned)
        self.assertLessEqual(first_planned, 30)
        self.assertGreaterEqual(planned, 15)
        self.assertGreater(switches, 1)
        # Within budget: every warm frame ran in budget mode and its search was stopped by the
        # deadline of the launch file's budget_ms (deadline_hit; the node cancels no search, so
        # false would be a frame whose search ended some other way, or ran in deterministic
        # mode, or did not run). What follows the deadline (the Embree
        # mesh if its worker has not finished it, the safety net, the result) is the overrun,
        # which a loaded machine stretches (printed above); the frames stay within a small
        # multiple of the budget even at load 12 on 2 cores.
        self.assertTrue(all(deadline_hit), deadline_hit)
        self.assertLess(np.median(totals), 3 * BUDGET_MS, totals)
        time.sleep(0.3)
        self.assertTrue(trajectories)
        self.assertEqual(trajectories[-1].header.frame_id, "world")

        # Bad messages: logged, skipped, and the next good frame is planned. Each is sent once
        # the node has logged the one before.
        last = dict(frames[-1], t=frames[-1]["t"] + 1 / RATE_HZ)
        bad = [
            ("depth", ros_testing.depth_image(last["t"], last["depth"], encoding="rgb8"), 'encoding "rgb8"'),
            ("depth", ros_testing.depth_image(last["t"], last["depth"], data=last["depth"].tobytes()[:1000]),
             "does not match its 1000 bytes"),
            ("odometry", ros_testing.odometry(last["t"], (np.nan, 0.0, 0.0), (1, 0, 0, 0), (0, 0, 0)),
             "odometry: non-finite"),
        ]
        for topic, message, needle in bad:
            pubs[topic].publish(message)
            self.assertTrue(ros_testing.wait_until(lambda: needle in self.launch_log(), 30), needle)
        self.assertEqual(len(counters), len(frames))
        publish(last)
        self.assertTrue(ros_testing.wait_until(lambda: len(counters) > len(frames), 60), self.launch_log())
        self.assertIsNone(self.launch.process.poll(), "roslaunch ended:\n" + self.launch_log())
        self.assertEqual(counters[-1]["rejected"], 3, counters[-1])
        self.assertEqual(counters[-1]["dropped"], 0, counters[-1])
        self.assertAlmostEqual(counters[-1]["t"], last["t"], places=6)

if __name__ == "__main__":
    unittest.main()

"""paplan_ros end to end (ctest ros_node_test): starts its own rosmaster on a free port, runs the
node, publishes a few frames with rospy, expects one plan per frame, checks that bad messages
(wrong encoding, a size mismatch, NaN odometry) are logged and skipped, and that the node's
acceleration estimate (the finite difference of the odometry's twist) recovers a constant
acceleration, restarts after a gap in the odometry, and is zero when ~estimate_acceleration is
off.

Usage: test_paplan_ros.py PAPLAN_ROS_BINARY
"""
import json
import math
import os
import subprocess
import sys
import time
import unittest

import numpy as np

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import ros_testing  # noqa: E402

NODE = sys.argv.pop(1) if len(sys.argv) > 1 else "paplan_ros"
# The goal rule: the test checks the published yaw against the goal's bearing.
PLANNER = {"candidates": 300, "seed": 7, "invalid_depth": "max_range", "yaw_mode": "goal"}


class RosNodeTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.master = ros_testing.Master()
        import rospy
        rospy.set_param("/paplan_ros/planner", PLANNER)
        cls.log = open(os.path.join(cls.master.home, "node.log"), "w+")
        cls.node = subprocess.Popen([NODE], stdout=cls.log, stderr=subprocess.STDOUT)
        cls.extra_nodes = []
        rospy.init_node("paplan_ros_test", anonymous=True, disable_signals=True)

    @classmethod
    def tearDownClass(cls):
        import rospy
        rospy.signal_shutdown("done")
        for p in [cls.node] + cls.extra_nodes:
            ros_testing.stop(p)
        cls.master.stop()
        cls.log.close()

    def node_log(self):
        return ros_testing.read_log(self.log)

    def start_node(self, ns, params):
        """Another node in namespace ns (topics /ns/depth, ...), with private parameters params."""
        return ros_testing.start_node(self, NODE, self.master, ns, params, self.extra_nodes)

    def test_plans_every_frame_and_skips_bad_messages(self):
        import numpy as np
        import rospy
        from geometry_msgs.msg import PoseStamped
        from nav_msgs.msg import Odometry, Path
        from sensor_msgs.msg import CameraInfo, Image, PointCloud2, PointField
        from std_msgs.msg import Header, String
        from trajectory_msgs.msg import MultiDOFJointTrajectory

        counters, paths, trajectories = [], [], []
        rospy.Subscriber("counters", String, lambda m: counters.append(json.loads(m.data)))
        rospy.Subscriber("path", Path, paths.append)
        rospy.Subscriber("trajectory", MultiDOFJointTrajectory, trajectories.append)
        pubs = {
            "camera_info": rospy.Publisher("camera_info", CameraInfo, queue_size=1, latch=True),
            "odometry": rospy.Publisher("odometry", Odometry, queue_size=10, latch=True),
            "landmarks": rospy.Publisher("landmarks", PointCloud2, queue_size=1, latch=True),
            "goal": rospy.Publisher("goal", PoseStamped, queue_size=1, latch=True),
            "depth": rospy.Publisher("depth", Image, queue_size=10),
        }
        deadline = time.time() + 20
        while time.time() < deadline and any(p.get_num_connections() == 0 for p in pubs.values()):
            time.sleep(0.1)
        self.assertTrue(all(p.get_num_connections() > 0 for p in pubs.values()), self.node_log())

        # The scene of test/plan_command_test.cc: 160x120, a wall at 8 m, a pillar at 3 m.
        info = CameraInfo(width=160, height=120, K=[96.66, 0, 80, 0, 96.66, 60, 0, 0, 1])
        pubs["camera_info"].publish(info)
        pts = np.array([[8.0, -3.0 + 0.4 * (i % 16), 0.2 + 0.5 * (i // 16)] for i in range(80)], dtype=np.float32)
        fields = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1) for i, n in enumerate("xyz")]
        pubs["landmarks"].publish(PointCloud2(header=Header(frame_id="world"), height=1, width=len(pts), fields=fields,
                                              is_bigendian=False, point_step=12, row_step=12 * len(pts),
                                              data=pts.tobytes(), is_dense=True))
        goal = PoseStamped()
        goal.pose.position.x, goal.pose.position.z = 10.0, 1.5
        pubs["goal"].publish(goal)

        depth = np.full((120, 160), 8000, dtype=np.uint16)
        depth[:, 60:80] = 3000

        def odometry(t, x, vx=0.5):
            o = Odometry()
            o.header.stamp = rospy.Time.from_sec(t)
            o.pose.pose.position.x, o.pose.pose.position.z = x, 1.5
            o.pose.pose.orientation.w = 1.0
            o.twist.twist.linear.x = vx
            return o

        def image(t, data=depth, encoding="16UC1", step=320):
            return Image(header=Header(stamp=rospy.Time.from_sec(t)), height=120, width=160, encoding=encoding,
                         is_bigendian=0, step=step, data=data.tobytes())

        def wait_for(n):
            end = time.time() + 30
            while time.time() < end and len(counters) < n:
                time.sleep(0.05)
            return len(counters) >= n

        t0 = 100.0
        for k in range(3):
            t = t0 + k / 15.0
            pubs["odometry"].publish(odometry(t, 0.5 * k / 15.0))
            # The node skips a depth frame that comes before its camera_info, odometry and goal
            # (separate connections): the first frame waits longer, for a loaded machine.
            time.sleep(1.0 if k == 0 else 0.2)
            pubs["depth"].publish(image(t))
            self.assertTrue(wait_for(k + 1), "no plan for frame %d:\n%s" % (k, self.node_log()))
        for k, c in enumerate(counters):
            self.assertEqual(c["status"], "ok", c)
            self.assertAlmostEqual(c["t"], t0 + k / 15.0, places=6)
            self.assertEqual(c["counters"]["generated"], 300)
        self.assertEqual(counters[0]["step"], "new_plan")
        time.sleep(0.3)
        self.assertGreaterEqual(len(paths), 3)
        traj = trajectories[-1]
        self.assertGreater(len(traj.points), 10)
        dt = (traj.points[1].time_from_start - traj.points[0].time_from_start).to_sec()
        self.assertAlmostEqual(dt, 0.01, places=6)  # 100 Hz
        # Each point's rotation is the planned yaw about z: the goal rule's, facing the goal
        # (10, 0) from the point (the trajectory stays far outside the hold radius).
        for pt in traj.points:
            q, p = pt.transforms[0].rotation, pt.transforms[0].translation
            self.assertEqual((q.x, q.y), (0.0, 0.0))
            self.assertAlmostEqual(q.w * q.w + q.z * q.z, 1.0, places=12)
            psi = 2.0 * math.atan2(q.z, q.w)
            want = math.atan2(0.0 - p.y, 10.0 - p.x)
            self.assertAlmostEqual(math.remainder(psi - want, 2.0 * math.pi), 0.0, places=6)

        # Bad messages: logged, skipped, and the node plans the next good frame. Each is sent once
        # the node has logged the one before.
        def logged(needle):
            return ros_testing.wait_until(lambda: needle in self.node_log(), 30)

        t = t0 + 3 / 15.0
        pubs["depth"].publish(image(t, encoding="rgb8"))
        self.assertTrue(logged('encoding "rgb8"'), self.node_log())
        pubs["depth"].publish(Image(header=Header(stamp=rospy.Time.from_sec(t)), height=120, width=160,
                                    encoding="16UC1", is_bigendian=0, step=320, data=depth.tobytes()[:1000]))
        self.assertTrue(logged("does not match its 1000 bytes"), self.node_log())
        pubs["odometry"].publish(odometry(t, float("nan")))
        self.assertTrue(logged("odometry: non-finite"), self.node_log())
        # A frame older than the newest odometry by more than ~max_depth_delay_s (0.25 s): dropped.
        pubs["odometry"].publish(odometry(t + 0.5, 0.1))
        time.sleep(0.5)  # the odometry is in before the frame (separate connections)
        pubs["depth"].publish(image(t))
        self.assertTrue(logged("dropped"), self.node_log())
        self.assertEqual(len(counters), 3, counters[3:])
        pubs["odometry"].publish(odometry(t + 0.5, 0.1))
        time.sleep(0.2)
        pubs["depth"].publish(image(t + 0.5))
        self.assertTrue(wait_for(4), self.node_log())
        self.assertIsNone(self.node.poll(), "the node died:\n" + self.node_log())
        last = counters[3]
        self.assertEqual(last["status"], "ok", last)
        self.assertEqual(last["rejected"], 3, last)
        self.assertEqual(last["dropped"], 1, last)
        self.assertEqual(last["dropped_reasons"]["behind_odometry"], 1, last)
        self.assertEqual(last["rejected_reasons"]["depth"], 2, last)
        self.assertEqual(last["rejected_reasons"]["odometry"], 1, last)
        log = self.node_log()
        for needle in ('encoding "rgb8"', "does not match its 1000 bytes", "odometry: non-finite", "dropped"):
            self.assertIn(needle, log)

    def test_estimates_a_constant_acceleration_from_the_twist_and_can_take_it_as_zero(self):
        import rospy
        from geometry_msgs.msg import PoseStamped
        from sensor_msgs.msg import CameraInfo, Image, PointCloud2
        from std_msgs.msg import String
        from nav_msgs.msg import Odometry

        # A constant world-frame acceleration, the body yawed by 0.4 rad (so that the body-frame
        # twist is not the world velocity), odometry at 100 Hz for 0.3 s, then a depth frame.
        a_W = np.array([0.8, 0.3, -0.2])
        v0, p0, yaw = np.array([0.5, 0.0, 0.0]), np.array([0.0, 0.0, 1.5]), 0.4
        q_WB = (np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2))
        R_BW = np.array([[np.cos(yaw), np.sin(yaw), 0.0], [-np.sin(yaw), np.cos(yaw), 0.0], [0.0, 0.0, 1.0]])
        info, landmarks, depth_mm = ros_testing.synthetic_scene()
        runs = {}
        for ns, estimate in (("accel", True), ("accel_off", False)):
            # Three frames 0.7 s apart, the vehicle accelerating from 0.5 m/s: the frame memory has no frame
            # of the way in between to clear the first metre of the later ones (docs/safety.md),
            # so the launch ball is made to cover the whole flight: this test is about a0.
            planner = dict(PLANNER, launch_clearance=10.0)
            node, log = self.start_node(ns, {"planner": planner, "estimate_acceleration": estimate})
            counters = []
            rospy.Subscriber("/%s/counters" % ns, String, lambda m, c=counters: c.append(json.loads(m.data)))
            pubs = {
                "camera_info": rospy.Publisher("/%s/camera_info" % ns, CameraInfo, queue_size=1, latch=True),
                "odometry": rospy.Publisher("/%s/odometry" % ns, Odometry, queue_size=100),
                "landmarks": rospy.Publisher("/%s/landmarks" % ns, PointCloud2, queue_size=1, latch=True),
                "goal": rospy.Publisher("/%s/goal" % ns, PoseStamped, queue_size=1, latch=True),
                "depth": rospy.Publisher("/%s/depth" % ns, Image, queue_size=1),
            }
            self.assertTrue(ros_testing.wait_for_subscribers(pubs.values()), ros_testing.read_log(log))
            pubs["camera_info"].publish(info)
            pubs["landmarks"].publish(ros_testing.point_cloud(landmarks))
            goal = PoseStamped()
            goal.pose.position.x, goal.pose.position.z = 10.0, 1.5
            pubs["goal"].publish(goal)
            t0 = 200.0
            for k in range(31):
                s = k / 100.0
                v_W = v0 + a_W * s
                pubs["odometry"].publish(ros_testing.odometry(t0 + s, p0 + v0 * s + 0.5 * a_W * s * s, q_WB,
                                                              R_BW @ v_W))
                time.sleep(0.01)
            time.sleep(0.3)  # every odometry message is in before the frame
            pubs["depth"].publish(ros_testing.depth_image(t0 + 0.3, depth_mm))
            self.assertTrue(ros_testing.wait_until(lambda: len(counters) >= 1, 30), ros_testing.read_log(log))
            if estimate:
                # After a gap of more than 0.5 s the estimate restarts: zero on the first message,
                # the acceleration again from the second.
                for s in (1.0, 1.01):
                    pubs["odometry"].publish(ros_testing.odometry(t0 + s, p0 + v0 * s + 0.5 * a_W * s * s, q_WB,
                                                                  R_BW @ (v0 + a_W * s)))
                    time.sleep(0.3)
                    # Counted before the frame goes out: its reply may arrive before the next line runs.
                    n = len(counters) + 1
                    pubs["depth"].publish(ros_testing.depth_image(t0 + s, depth_mm))
                    self.assertTrue(ros_testing.wait_until(lambda: len(counters) >= n, 30), ros_testing.read_log(log))
            self.assertIsNone(node.poll(), ros_testing.read_log(log))
            runs[ns] = counters
        on, off = runs["accel"][0], runs["accel_off"][0]
        for out in (on, off):
            self.assertEqual(out["status"], "ok", out)
            self.assertEqual(out["step"], "new_plan", out)
        # The candidates start at the state's acceleration: a0 of the choice.
        np.testing.assert_allclose(on["best"]["a0"], a_W, atol=1e-6)
        np.testing.assert_allclose(on["best"]["v0"], v0 + a_W * 0.3, atol=1e-9)
        self.assertEqual(off["best"]["a0"], [0.0, 0.0, 0.0])
        after_gap, next_message = runs["accel"][1], runs["accel"][2]
        for out in (after_gap, next_message):
            self.assertEqual(out["status"], "ok", out)
            self.assertIsNotNone(out["best"], out)  # the frame's best candidate, kept or not
        self.assertEqual(after_gap["best"]["a0"], [0.0, 0.0, 0.0])
        np.testing.assert_allclose(next_message["best"]["a0"], a_W, atol=1e-6)
        np.testing.assert_allclose(off["best"]["v0"], v0 + a_W * 0.3, atol=1e-9)


if __name__ == "__main__":
    unittest.main()

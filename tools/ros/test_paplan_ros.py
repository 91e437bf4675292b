"""paplan_ros end to end (ctest ros_node_test): starts its own rosmaster on a free port, runs the
node, publishes a few frames with rospy, expects one plan per frame, and checks that bad
messages (wrong encoding, a size mismatch, NaN odometry) are logged and skipped.

Usage: test_paplan_ros.py PAPLAN_ROS_BINARY
"""
import json
import os
import socket
import subprocess
import sys
import tempfile
import time
import unittest
import warnings

NODE = sys.argv.pop(1) if len(sys.argv) > 1 else "paplan_ros"


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class RosNodeTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        warnings.simplefilter("ignore", ResourceWarning)  # rospy's XML-RPC sockets
        warnings.simplefilter("ignore", DeprecationWarning)
        cls.port = free_port()
        os.environ["ROS_MASTER_URI"] = "http://127.0.0.1:%d" % cls.port
        os.environ["ROS_IP"] = "127.0.0.1"
        os.environ["ROS_HOME"] = tempfile.mkdtemp(prefix="paplan_ros_")
        cls.master = subprocess.Popen([sys.executable, "-c", "import rosmaster; rosmaster.rosmaster_main()",
                                       "--core", "-p", str(cls.port)],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        import rosgraph
        for _ in range(100):
            if rosgraph.is_master_online():
                break
            time.sleep(0.1)
        else:
            raise RuntimeError("rosmaster did not start")
        import rospy
        rospy.set_param("/paplan_ros/planner", {"candidates": 300, "seed": 7, "invalid_depth": "max_range"})
        cls.log = open(os.path.join(os.environ["ROS_HOME"], "node.log"), "w+")
        cls.node = subprocess.Popen([NODE], stdout=cls.log, stderr=subprocess.STDOUT)
        rospy.init_node("paplan_ros_test", anonymous=True, disable_signals=True)

    @classmethod
    def tearDownClass(cls):
        import rospy
        rospy.signal_shutdown("done")
        for p in (cls.node, cls.master):
            p.terminate()
            try:
                p.wait(10)
            except subprocess.TimeoutExpired:
                p.kill()
        cls.log.close()

    def node_log(self):
        self.log.flush()
        with open(self.log.name) as f:
            return f.read()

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
            time.sleep(0.2)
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

        # Bad messages: logged, skipped, and the node plans the next good frame.
        t = t0 + 3 / 15.0
        pubs["depth"].publish(image(t, encoding="rgb8"))
        time.sleep(0.3)  # the node keeps one depth frame in its queue
        pubs["depth"].publish(Image(header=Header(stamp=rospy.Time.from_sec(t)), height=120, width=160,
                                    encoding="16UC1", is_bigendian=0, step=320, data=depth.tobytes()[:1000]))
        pubs["odometry"].publish(odometry(t, float("nan")))
        time.sleep(0.5)
        # A frame older than the odometry by more than one period: dropped.
        pubs["odometry"].publish(odometry(t + 0.5, 0.1))
        time.sleep(0.2)
        pubs["depth"].publish(image(t))
        time.sleep(0.5)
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
        log = self.node_log()
        for needle in ('encoding "rgb8"', "does not match its 1000 bytes", "odometry: non-finite", "dropped"):
            self.assertIn(needle, log)


if __name__ == "__main__":
    unittest.main()

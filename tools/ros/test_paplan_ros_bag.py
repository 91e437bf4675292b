"""A recorded flight replayed as a real rosbag into the launch file's node (ctest ros_bag_test).

Writes the 50 real kitchen frames as a rosbag (tools/ros/kitchen_bag.py: depth and camera_info
at 30 Hz, odometry at 120 Hz, landmarks, a latched goal, each recorded a little after its stamp
as drivers deliver them), starts its own rosmaster on a free port, runs the README's roslaunch
line (its "ROS 1 node" section) and then `rosbag play` on the bag at real time, as a user with a
recorded flight would. The vehicle does not follow the plans (the bag is what it is), so every
frame's state is off the plan before it. It checks, from what the node publishes alone:
  - every depth frame of the bag is accounted for: the last counters line has received 50 and
    planned + dropped + rejected = 50, none pending; each drop has a reason (late, the ones it
    overtook, among them); one counters line per stepped frame, at a frame's stamp, in order;
  - each planned frame is paired with the odometry at its stamp (the latest at or before it):
    its state is the bag's odometry at the frame's stamp, never a later one;
  - every trajectory published starts at the bag's odometry at its frame's stamp, within the
    resolved ~planner/off_track_m and off_track_mps, and ends at rest.
and stops roslaunch (SIGINT, as Ctrl-C) and the master.

Usage: test_paplan_ros_bag.py PAPLAN_ROS_BINARY DATA_DIR
  (PAPLAN_README: the README, default ../../README.md from here)
"""
import bisect
import json
import os
import subprocess
import sys
import time
import unittest

import numpy as np

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import kitchen_bag  # noqa: E402
import ros_testing  # noqa: E402

NODE = sys.argv.pop(1) if len(sys.argv) > 1 else "paplan_ros"
DATA_DIR = sys.argv.pop(1) if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "../../test/data")
README = os.environ.get("PAPLAN_README", os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../README.md"))
DROP_REASONS = ("late", "behind_odometry", "no_odometry", "waiting_for_inputs")


def point_state(pt):
    tr, v = pt.transforms[0].translation, pt.velocities[0].linear
    return np.array([tr.x, tr.y, tr.z]), np.array([v.x, v.y, v.z])


class RosbagReplayTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.master = ros_testing.Master()
        cls.bag = os.path.join(cls.master.home, "kitchen.bag")
        cls.frames, _, cls.odometry = kitchen_bag.write(cls.bag, DATA_DIR)
        cls.launch = ros_testing.Launch(cls.master, NODE, ros_testing.readme_launch_line(README))
        import rospy
        rospy.init_node("paplan_ros_bag_test", anonymous=True, disable_signals=True)

    @classmethod
    def tearDownClass(cls):
        import rospy
        rospy.signal_shutdown("done")
        cls.launch.stop()
        cls.master.stop()

    def odometry_at(self, t):
        """The bag's odometry row at or before t (what the node must pair a frame at t with)."""
        i = bisect.bisect_right([r[0] for r in self.odometry], t + 1e-9) - 1
        self.assertGreaterEqual(i, 0, t)
        return self.odometry[i]

    def test_every_frame_of_a_replayed_bag_is_counted_and_every_plan_starts_at_the_odometry(self):
        import rospy
        from std_msgs.msg import String
        from trajectory_msgs.msg import MultiDOFJointTrajectory

        counters, trajectories, config = [], [], []
        rospy.Subscriber("/counters", String, lambda m: counters.append(json.loads(m.data)))
        rospy.Subscriber("/trajectory", MultiDOFJointTrajectory, trajectories.append)
        rospy.Subscriber("/config", String, lambda m: config.append(json.loads(m.data)))
        # The node is up (its latched config) before the bag plays.
        self.assertTrue(ros_testing.wait_until(lambda: config, 60), self.launch.text())
        off_m, off_mps = config[0]["off_track_m"], config[0]["off_track_mps"]
        span = self.frames[-1]["t"] - self.frames[0]["t"]
        log = open(os.path.join(self.master.home, "rosbag.log"), "w+")
        self.addCleanup(log.close)
        start = time.time()
        # --delay: time for the node to connect to the player's topics before the first message.
        play = subprocess.run(["rosbag", "play", "--quiet", "--delay", "2", self.bag], stdout=log,
                              stderr=subprocess.STDOUT, timeout=120)
        played = time.time() - start
        self.assertEqual(play.returncode, 0, ros_testing.read_log(log))
        last_t = self.frames[-1]["t"]
        self.assertTrue(ros_testing.wait_until(lambda: counters and counters[-1]["t"] >= last_t - 1e-6, 60),
                        "the last frame was not stepped:\n" + self.launch.text())
        time.sleep(0.5)  # its trajectory

        # Every depth frame accounted for: nothing lost in roscpp's queue, nothing uncounted.
        last = counters[-1]
        frames = last["depth_frames"]
        accounting = {"depth_frames": frames, "dropped_reasons": last["dropped_reasons"]}
        self.assertEqual(frames["received"], len(self.frames), accounting)
        self.assertEqual(frames["pending"], 0, accounting)
        self.assertEqual(frames["planned"] + frames["dropped"] + frames["rejected"], len(self.frames), accounting)
        self.assertEqual(frames["rejected"], 0, accounting)  # a bag plays in stamp order
        self.assertEqual(sum(last["dropped_reasons"][k] for k in DROP_REASONS), frames["dropped"], accounting)
        self.assertEqual(len(counters), frames["planned"], [c["t"] for c in counters])
        stamps = [f["t"] for f in self.frames]
        ts = [c["t"] for c in counters]
        self.assertEqual(ts, sorted(set(ts)))
        for t in ts:
            self.assertTrue(any(abs(t - s) < 1e-6 for s in stamps), t)
        self.assertGreaterEqual(frames["planned"], 10, accounting)

        # Paired at the stamp: the state is the bag's odometry at or before the frame's stamp.
        for c in counters:
            t_odo, p, v, _ = self.odometry_at(c["t"])
            self.assertLessEqual(c["odometry"]["stamp"], c["t"] + 1e-9, c)
            self.assertAlmostEqual(c["odometry"]["stamp"], t_odo, places=6, msg=c)
            np.testing.assert_allclose(c["state"]["p"], p, atol=1e-6, err_msg=str(c["t"]))
            # The twist is in the body frame, turned back by the message's quaternion: the nearest
            # rotation to the recorded one (orthonormal to ~1.5e-4), so to a few 1e-6 m/s.
            np.testing.assert_allclose(c["state"]["v"], v, atol=1e-4, err_msg=str(c["t"]))

        # Every trajectory published starts at the odometry at its frame's stamp and ends at rest.
        self.assertGreaterEqual(len(trajectories), frames["planned"] - 1)
        errors_m, errors_mps = [], []
        for tr in trajectories:
            t = tr.header.stamp.to_sec()
            _, p, v, _ = self.odometry_at(t)
            p0, v0 = point_state(tr.points[0])
            _, v_end = point_state(tr.points[-1])
            errors_m.append(np.linalg.norm(p0 - p))
            errors_mps.append(np.linalg.norm(v0 - v))
            self.assertLessEqual(errors_m[-1], off_m + 1e-6, "frame at %.3f s starts %.3f m from the odometry" %
                                 (t, errors_m[-1]))
            self.assertLessEqual(errors_mps[-1], off_mps + 1e-6, "frame at %.3f s starts %.3f m/s from the "
                                 "odometry" % (t, errors_mps[-1]))
            np.testing.assert_allclose(v_end, 0.0, atol=1e-6)
        print("rosbag replay: %d frames over %.2f s played in %.2f s (2 s delay), planned %d, dropped %s, "
              "%d trajectories, start error max %.3f m, %.3f m/s, off_track on %d frames (load average %.1f)" %
              (len(self.frames), span, played, frames["planned"],
               {k: v for k, v in last["dropped_reasons"].items() if v}, len(trajectories), max(errors_m),
               max(errors_mps), sum(1 for c in counters if c["faults"]["off_track"]), os.getloadavg()[0]))
        self.assertIsNone(self.launch.process.poll(), "roslaunch ended:\n" + self.launch.text())


if __name__ == "__main__":
    unittest.main()

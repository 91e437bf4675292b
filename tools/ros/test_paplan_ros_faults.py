"""paplan_ros under faulty inputs (ctest ros_faults_test): the node's side of the planner's fault
contract (tools/ros/paplan_ros.cc, "Frames and faults"; docs/safety.md, "Faults in flight").
Starts its own rosmaster on a free port and one node per test (a namespace each), publishes the
synthetic scene of test/plan_command_test.cc with rospy, and checks:
  - depth stops: the node warns that no depth frame has come for ~depth_timeout_s, says where
    the last trajectory published ends at rest (its last point is at rest), goes on, and the
    next frame reports the gap;
  - odometry stops: frames whose odometry is older than ~max_odometry_age_s are counted
    (stale_odometry), the session holds (status "holding", faults.vio_lost) and the trajectory
    published ends at rest; planning goes on when the odometry is back;
  - an odometry jump of 0.3 m (odometry that followed the plan exactly, then jumps sideways):
    faults.off_track, and the trajectory published starts at the new odometry;
  - odometry that does not follow the plans (it stays still while the plans fly on): every
    trajectory published starts within ~planner/off_track_m, off_track_mps of the odometry;
  - depth stamps out of order and duplicated: rejected with the reason (a counters line with
    status "rejected", no trajectory), and the node plans the next frame;
  - depth published faster than the node plans: every frame accounted for, planned + dropped
    (by reason, late among them) + rejected = published, and the node plans the newest;
  - depth paired with the odometry at its stamp (the latest at or before it, waited for when the
    image comes first), not with odometry
    taken after the image, and that odometry's pose covariance as position_std_m (over
    vio_max_std_m: holding).

Usage: test_paplan_ros_faults.py PAPLAN_ROS_BINARY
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

NODE = sys.argv.pop(1) if len(sys.argv) > 1 else "paplan_ros"
PLANNER = {"candidates": 300, "seed": 7, "invalid_depth": "max_range"}
P0 = np.array([0.0, 0.0, 1.5])
IDENTITY = (1.0, 0.0, 0.0, 0.0)
OFF_TRACK_M, OFF_TRACK_MPS = 0.15, 0.5  # the planner's defaults
TIMEOUT = 60  # s, for anything the node does: generous, for a loaded 2-core machine
# The odometry and the depth are separate connections: where a frame must be paired with the
# odometry just sent, that odometry is sent this long before it.
SETTLE = 0.5


def point_state(pt):
    """(p, v, a) of a MultiDOFJointTrajectoryPoint."""
    tr, v, a = pt.transforms[0].translation, pt.velocities[0].linear, pt.accelerations[0].linear
    return np.array([tr.x, tr.y, tr.z]), np.array([v.x, v.y, v.z]), np.array([a.x, a.y, a.z])


class Rig:
    """One node in namespace ns with the scene's camera_info, landmarks and goal published, its
    counters and trajectories collected."""

    def __init__(self, test, ns, params=None, depth_queue=10):
        import rospy
        from geometry_msgs.msg import PoseStamped
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import CameraInfo, Image, PointCloud2
        from std_msgs.msg import String
        from trajectory_msgs.msg import MultiDOFJointTrajectory
        params = dict(params or {})
        params.setdefault("planner", PLANNER)
        self.test = test
        self.node, self.log = ros_testing.start_node(test, NODE, test.master, ns, params, test.nodes)
        self.counters, self.trajectories = [], []
        self.depth_sent = 0
        self.subs = [
            rospy.Subscriber("/%s/counters" % ns, String, lambda m: self.counters.append(json.loads(m.data))),
            rospy.Subscriber("/%s/trajectory" % ns, MultiDOFJointTrajectory, self.trajectories.append),
        ]
        self.pubs = {
            "camera_info": rospy.Publisher("/%s/camera_info" % ns, CameraInfo, queue_size=1, latch=True),
            "odometry": rospy.Publisher("/%s/odometry" % ns, Odometry, queue_size=200),
            "landmarks": rospy.Publisher("/%s/landmarks" % ns, PointCloud2, queue_size=1, latch=True),
            "goal": rospy.Publisher("/%s/goal" % ns, PoseStamped, queue_size=1, latch=True),
            "depth": rospy.Publisher("/%s/depth" % ns, Image, queue_size=depth_queue),
        }
        test.addCleanup(self.close)
        test.assertTrue(ros_testing.wait_for_subscribers(self.pubs.values(), TIMEOUT), self.text())
        test.assertTrue(ros_testing.wait_until(lambda: all(s.get_num_connections() > 0 for s in self.subs), TIMEOUT),
                        self.text())
        self.info, landmarks, self.depth_mm = ros_testing.synthetic_scene()
        self.pubs["camera_info"].publish(self.info)
        self.pubs["landmarks"].publish(ros_testing.point_cloud(landmarks))
        goal = PoseStamped()
        goal.pose.position.x, goal.pose.position.z = 10.0, 1.5
        self.pubs["goal"].publish(goal)

    def close(self):
        for s in self.subs:
            s.unregister()
        for p in self.pubs.values():
            p.unregister()
        ros_testing.stop(self.node)

    def text(self):
        return ros_testing.read_log(self.log)

    def odometry(self, t, p, v=(0.0, 0.0, 0.0), covariance=None):
        o = ros_testing.odometry(t, p, IDENTITY, v)  # identity attitude: the body twist is the world's
        if covariance is not None:
            o.pose.covariance = [float(c) for c in covariance]
        self.pubs["odometry"].publish(o)

    def depth(self, t):
        self.depth_sent += 1
        self.pubs["depth"].publish(ros_testing.depth_image(t, self.depth_mm))

    def wait(self, predicate, what):
        self.test.assertTrue(ros_testing.wait_until(predicate, TIMEOUT), "%s:\n%s" % (what, self.text()))

    def wait_line(self, n, what="no counters line"):
        """The n-th counters line (1-based)."""
        self.wait(lambda: len(self.counters) >= n, "%s (%d expected, %d came)" % (what, n, len(self.counters)))
        return self.counters[n - 1]

    def trajectory_at(self, t):
        """The trajectory published for the frame at t."""
        found = []

        def have():
            found[:] = [j for j in self.trajectories if abs(j.header.stamp.to_sec() - t) < 1e-6]
            return bool(found)

        self.wait(have, "no trajectory for the frame at %.3f s" % t)
        return found[-1]

    def frame(self, t, p, v=(0.0, 0.0, 0.0), covariance=None, settle=0.0):
        """Odometry at t, then the depth frame at t; its counters line."""
        n = len(self.counters) + 1
        self.odometry(t, p, v, covariance)
        if settle:
            time.sleep(settle)
        self.depth(t)
        return self.wait_line(n, "no plan for the frame at %.3f s" % t)

    def first_frame(self, t, p=P0):
        """The first frame: the node drops depth that comes before its camera_info, odometry and
        goal (separate connections), so it is sent again (the same stamp) until one is planned;
        then every one sent is accounted for (a copy after the planned one is rejected as a
        duplicate, a counters line of its own), so that the lines that follow are the test's."""
        self.odometry(t, p)
        time.sleep(SETTLE)
        end = time.time() + TIMEOUT
        while time.time() < end and not self.counters:
            self.depth(t)
            ros_testing.wait_until(lambda: self.counters, 3.0)
        self.test.assertTrue(self.counters, self.text())
        if self.depth_sent > 1:
            self.wait(lambda: self.counters[-1]["depth_frames"]["received"] == self.depth_sent and
                      self.counters[-1]["depth_frames"]["pending"] == 0, "the first frame's copies")
        return self.counters[0]

    def alive(self):
        self.test.assertIsNone(self.node.poll(), "the node died:\n" + self.text())


class RosFaultsTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.master = ros_testing.Master()
        import rospy
        rospy.init_node("paplan_ros_faults_test", anonymous=True, disable_signals=True)
        cls.nodes = []
        cls.started = time.time()

    @classmethod
    def tearDownClass(cls):
        import rospy
        rospy.signal_shutdown("done")
        for p in cls.nodes:
            ros_testing.stop(p)
        cls.master.stop()
        print("ros_faults_test: %.1f s in all" % (time.time() - cls.started))

    def setUp(self):
        self.t_start = time.time()

    def tearDown(self):
        print("%s: %.1f s" % (self.id().split(".")[-1], time.time() - self.t_start))

    def test_depth_stops(self):
        rig = Rig(self, "depth_stops", {"depth_timeout_s": 0.5})
        t0 = 10.0
        rig.first_frame(t0)
        for k in (1, 2):
            rig.frame(t0 + k / 15.0, P0)
        last_t = t0 + 2 / 15.0
        # No depth: the timer's warning, where the last trajectory ends, and no crash.
        rig.wait(lambda: "the last trajectory published (frame at %.3f s) ends at rest" % last_t in rig.text(),
                 "no warning that the depth stopped")
        rig.alive()
        self.assertIn("no depth frame for", rig.text())
        self.assertIn("(~depth_timeout_s 0.50)", rig.text())
        last = rig.trajectory_at(last_t)
        _, v_end, a_end = point_state(last.points[-1])
        np.testing.assert_allclose(v_end, 0.0, atol=1e-6)
        np.testing.assert_allclose(a_end, 0.0, atol=1e-6)
        # Depth again: planned, the gap reported.
        t = last_t + 2.0
        out = rig.frame(t, P0, settle=SETTLE)
        self.assertGreaterEqual(out["depth_timeouts"], 1, out)  # 1 unless the machine stalled between frames
        self.assertTrue(out["faults"]["gap"], out)
        self.assertAlmostEqual(out["faults"]["gap_s"], 2.0, places=6)
        self.assertIn(out["status"], ("ok", "no_solution"), out)
        rig.wait(lambda: any("depth frames again" in l and "since the node started" not in l
                             for l in rig.text().splitlines()), "no depth-again line")
        rig.alive()

    def test_odometry_stops(self):
        rig = Rig(self, "odometry_stops", {"max_odometry_age_s": 0.15})
        t0 = 20.0
        rig.first_frame(t0)
        for k in (1, 2):
            rig.frame(t0 + k / 15.0, P0)
        self.assertEqual(rig.counters[-1].get("stale_odometry", 0), 0, rig.counters[-1])
        planned = rig.counters[-1].get("depth_frames", {}).get("planned")
        last_odometry = t0 + 2 / 15.0
        # Depth goes on, the odometry does not: from 0.15 s on, the frames are held.
        n = len(rig.counters)
        for k, t in enumerate((last_odometry + 0.3, last_odometry + 0.4)):
            rig.depth(t)
            out = rig.wait_line(n + k + 1, "no line for the frame at %.3f s" % t)
            self.assertEqual(out["status"], "holding", out)
            self.assertTrue(out["faults"]["vio_lost"], out)
            self.assertEqual(out["stale_odometry"], k + 1, out)
            self.assertAlmostEqual(out["odometry"]["stamp"], last_odometry, places=6)
            self.assertAlmostEqual(out["odometry"]["age_s"], t - last_odometry, places=6)
            self.assertEqual(out["depth_frames"]["planned"], planned + k + 1, out)  # held, not dropped
            traj = rig.trajectory_at(t)
            _, v_end, a_end = point_state(traj.points[-1])
            np.testing.assert_allclose(v_end, 0.0, atol=1e-6)  # the stop ends at rest
            np.testing.assert_allclose(a_end, 0.0, atol=1e-6)
            self.assertLess(out["published"]["end_speed_mps"], 1e-6, out)
        self.assertIn("stale odometry", rig.text())
        # The odometry is back: planned from it again.
        out = rig.frame(last_odometry + 0.5, P0, settle=SETTLE)
        self.assertNotEqual(out["status"], "holding", out)
        self.assertFalse(out["faults"]["vio_lost"], out)
        self.assertEqual(out["stale_odometry"], 2, out)
        rig.alive()

    def test_odometry_jump_replans_from_the_new_odometry(self):
        rig = Rig(self, "jump")
        dt = 0.07  # 7 points of the 100 Hz trajectory
        t0 = 30.0
        rig.first_frame(t0)
        # The odometry follows the plan exactly: the state the last trajectory gives at the next frame.
        traj = rig.trajectory_at(t0)
        p, v, _ = point_state(traj.points[7])
        followed = rig.frame(t0 + dt, p, v, settle=SETTLE)
        # Then it jumps 0.3 m sideways.
        traj = rig.trajectory_at(t0 + dt)
        p, v, _ = point_state(traj.points[7])
        jumped = p + np.array([0.0, 0.3, 0.0])
        t = t0 + 2 * dt
        out = rig.frame(t, jumped, v, settle=SETTLE)
        np.testing.assert_allclose(out["state"]["p"], jumped, atol=1e-9)
        first = point_state(rig.trajectory_at(t).points[0])
        self.assertLessEqual(np.linalg.norm(first[0] - jumped), OFF_TRACK_M, (first, out))
        self.assertLessEqual(np.linalg.norm(first[1] - v), OFF_TRACK_MPS, (first, out))
        self.assertFalse(followed["faults"]["off_track"], followed)
        self.assertLess(followed["faults"]["track_error_m"], 1e-6, followed)
        self.assertTrue(out["faults"]["off_track"], out)
        self.assertAlmostEqual(out["faults"]["track_error_m"], 0.3, places=6)
        self.assertTrue(out["switched"], out)
        self.assertLessEqual(out["published"]["start_error_m"], OFF_TRACK_M, out)
        self.assertIn("off the trajectory flown", rig.text())
        rig.alive()

    def test_published_trajectory_starts_at_odometry_that_does_not_follow_the_plan(self):
        rig = Rig(self, "still")
        t0 = 40.0
        rig.first_frame(t0)
        # The vehicle does not move, whatever the plans say.
        for k in range(1, 10):
            rig.frame(t0 + k / 15.0, P0)
        starts = []
        for c in rig.counters:
            if c["incumbent"] is None:
                continue
            p, v, _ = point_state(rig.trajectory_at(c["t"]).points[0])
            starts.append((c["t"], np.linalg.norm(p - P0), np.linalg.norm(v)))
        self.assertGreaterEqual(len(starts), 8, rig.counters)
        for t, e_p, e_v in starts:
            self.assertLessEqual(e_p, OFF_TRACK_M + 1e-9, (t, e_p, e_v, starts))
            self.assertLessEqual(e_v, OFF_TRACK_MPS + 1e-9, (t, e_p, e_v, starts))
        rig.alive()

    def test_out_of_order_and_duplicate_stamps(self):
        rig = Rig(self, "order")
        t0 = 50.0
        rig.first_frame(t0)
        before = rig.frame(t0 + 1 / 15.0, P0)
        rig.trajectory_at(t0 + 1 / 15.0)  # in (a connection of its own) before they are counted
        n_traj = len(rig.trajectories)
        reasons = before["rejected_reasons"]
        n = len(rig.counters)
        rig.depth(t0 + 0.5 / 15.0)  # before the last planned frame
        out = rig.wait_line(n + 1, "no line for the out-of-order frame")
        self.assertEqual(out["status"], "rejected", out)
        self.assertTrue(out["faults"]["reject_reason"], out)
        self.assertEqual(out["rejected_reasons"]["out_of_order"], reasons["out_of_order"] + 1, out)
        rig.depth(t0 + 1 / 15.0)  # the last planned frame's stamp again
        out = rig.wait_line(n + 2, "no line for the duplicate frame")
        self.assertEqual(out["status"], "rejected", out)
        self.assertEqual(out["rejected_reasons"]["duplicate"], reasons["duplicate"] + 1, out)
        self.assertEqual(out["rejected"], before["rejected"] + 2, out)
        self.assertEqual(out["depth_frames"]["rejected"], before["depth_frames"]["rejected"] + 2, out)
        out = rig.frame(t0 + 2 / 15.0, P0)
        self.assertIn(out["status"], ("ok", "no_solution"), out)
        self.assertAlmostEqual(out["t"], t0 + 2 / 15.0, places=6)
        rig.trajectory_at(t0 + 2 / 15.0)
        # Nothing published for the rejected frames: one trajectory for the last frame.
        self.assertEqual(len(rig.trajectories), n_traj + 1)
        self.assertIn("rejected (out_of_order)", rig.text())
        self.assertIn("rejected (duplicate)", rig.text())
        rig.alive()

    def test_every_frame_accounted_when_depth_comes_faster_than_planned(self):
        # 2000 candidates a frame: a plan takes longer than the 5 ms between frames.
        # The node's depth queue holds what comes during a plan even on a loaded machine.
        rig = Rig(self, "burst", {"planner": dict(PLANNER, candidates=2000), "depth_queue_size": 100},
                  depth_queue=200)
        t0 = 60.0
        rig.first_frame(t0)
        frames = 60
        times = [t0 + (k + 1) / 30.0 for k in range(frames)]
        for t in times:
            rig.odometry(t, P0)
            rig.depth(t)
            time.sleep(0.005)

        # The newest frame is planned last (a frame is dropped only when a newer one came after it).
        rig.wait(lambda: abs(rig.counters[-1]["t"] - times[-1]) < 1e-6,
                 "the last frame is not planned (last line %s)" % json.dumps(rig.counters[-1]))
        last = rig.counters[-1]
        published = rig.depth_sent  # the burst's, and the first frame's (sent until one was planned)
        planned = len([c for c in rig.counters if c["status"] != "rejected"])  # a counters line each
        # Every frame published: planned, dropped or rejected.
        self.assertEqual(planned + last["dropped"] + last["rejected"], published, last)
        d = last["depth_frames"]
        self.assertEqual(d, {"received": published, "planned": planned, "dropped": last["dropped"],
                             "rejected": last["rejected"], "pending": 0})
        self.assertEqual(d["dropped"], sum(last["dropped_reasons"].values()), last)
        self.assertGreater(last["dropped_reasons"]["late"], 0, last)  # it could not keep up
        # The newest frame is planned, and the frames planned are in order.
        ts = [c["t"] for c in rig.counters]
        self.assertEqual(ts, sorted(ts))
        self.assertAlmostEqual(ts[-1], times[-1], places=6)
        print("burst: %d frames sent, %d planned, %d dropped late" % (published, planned,
                                                                     last["dropped_reasons"]["late"]))
        rig.alive()

    def test_depth_is_paired_with_the_odometry_at_its_stamp(self):
        rig = Rig(self, "pairing")
        t0 = 70.0
        rig.first_frame(t0)
        t = t0 + 1 / 15.0
        a = P0 + np.array([0.02, 0.0, 0.0])
        b = P0 + np.array([0.1, 0.05, 0.0])
        cov = np.zeros(36)
        cov[0], cov[7], cov[14] = 0.01, 0.04, 0.09  # std 0.1, 0.2, 0.3 m
        rig.odometry(t, a, covariance=cov)
        rig.odometry(t + 0.03, b)  # taken after the image
        time.sleep(SETTLE)  # both are in before the image
        n = len(rig.counters) + 1
        rig.depth(t)
        out = rig.wait_line(n)
        np.testing.assert_allclose(out["state"]["p"], a, atol=1e-9)
        self.assertAlmostEqual(out["odometry"]["stamp"], t, places=6)
        self.assertEqual(out["odometry"]["age_s"], 0.0)
        self.assertAlmostEqual(out["odometry"]["position_std_m"], 0.2, places=9)
        # The next frame, after b: b, with no covariance.
        n += 1
        rig.depth(t + 0.05)
        out = rig.wait_line(n)
        np.testing.assert_allclose(out["state"]["p"], b, atol=1e-9)
        self.assertAlmostEqual(out["odometry"]["stamp"], t + 0.03, places=6)
        self.assertIsNone(out["odometry"]["position_std_m"], out)
        # A position std over vio_max_std_m (0.5 m): the estimator is lost, the session holds.
        cov[0], cov[7], cov[14] = 0.36, 0.36, 0.36  # 0.6 m
        out = rig.frame(t + 0.1, b, covariance=cov, settle=SETTLE)
        self.assertAlmostEqual(out["odometry"]["position_std_m"], 0.6, places=9)
        self.assertTrue(out["faults"]["vio_lost"], out)
        self.assertEqual(out["status"], "holding", out)
        self.assertEqual(out["stale_odometry"], 0, out)
        # The image before the odometry at its stamp: the frame waits for it (at most
        # ~max_odometry_age_s, 0.2 s) instead of taking the older one.
        c = P0 + np.array([0.15, 0.05, 0.0])
        n = len(rig.counters) + 1
        rig.depth(t + 0.15)
        time.sleep(0.05)
        rig.odometry(t + 0.15, c)
        out = rig.wait_line(n)
        self.assertAlmostEqual(out["odometry"]["stamp"], t + 0.15, places=6, msg=out)
        np.testing.assert_allclose(out["state"]["p"], c, atol=1e-9)
        rig.alive()


if __name__ == "__main__":
    unittest.main()

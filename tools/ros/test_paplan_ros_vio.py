"""paplan_ros with the landmark messages of open-source VIOs, and its rviz markers (ctest
ros_vio_markers_test). Starts its own rosmaster on a free port and the node, and publishes with
rospy:
  - a sensor_msgs/PointCloud with an "id" channel (VINS-Fusion's message), VINS-Fusion's
    keyframe layout (one unnamed channel per point, the id fifth), and sensor_msgs/PointCloud2
    clouds with an id field and a covariance, all nine c_00 ... c_22 or ROVIO's upper triangle:
    the node's counters say how many features each frame was planned with and how many carried
    an id and a covariance; points with a non-finite position, id or covariance are left out;
  - malformed clouds (a field of an unknown datatype, an integer covariance field, part of the
    covariance fields, an id channel of the wrong length, a non-integral id): each is logged,
    counted in `rejected`, and the frames keep the last good cloud;
  - odometry whose twist is in the world frame (child_frame_id = the header's frame, as
    VINS-Fusion's): the frame starts at that velocity, not at the body-frame reading of it;
  - with a subscriber on `markers`: each MarkerArray's trajectory marker goes through exactly
    the points of the trajectory published for the same frame; the pyramids and the features in
    view are there on a frame with a wall; the candidates are at most ~markers_max_candidates,
    coloured one by one; a cloud in the odometry's body frame (ROVIO's) is moved into the world;
  - without one (or with ~markers false) the node records no candidates and publishes no
    markers (counters candidates_recorded and markers_published stay 0);
  - launch/paplan.rviz shows /markers and /path in the fixed frame world.

Usage: test_paplan_ros_vio.py PAPLAN_ROS_BINARY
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
PLANNER = {"candidates": 300, "seed": 7, "invalid_depth": "max_range"}
HERE = os.path.dirname(os.path.abspath(__file__))
# PointField datatypes and their numpy types.
DTYPES = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 8: "f8"}
COV_FULL = ["c_%d%d" % (i, j) for i in range(3) for j in range(3)]
COV_UPPER = ["c_00", "c_01", "c_02", "c_11", "c_12", "c_22"]  # ROVIO's rovio/pcl


def cloud2(columns, frame_id="world", datatype_override=None):
    """A PointCloud2 from columns [(name, datatype, values)], packed in that order (one row)."""
    from sensor_msgs.msg import PointCloud2, PointField
    from std_msgs.msg import Header
    n = len(columns[0][2])
    dtype = np.dtype([(name, DTYPES[dt]) for name, dt, _ in columns])
    data = np.zeros(n, dtype=dtype)
    for name, _, values in columns:
        data[name] = values
    fields = [PointField(name=name, offset=dtype.fields[name][1], datatype=dt, count=1) for name, dt, _ in columns]
    for f in fields:
        if datatype_override and f.name in datatype_override:
            f.datatype = datatype_override[f.name]
    return PointCloud2(header=Header(frame_id=frame_id), height=1, width=n, fields=fields, is_bigendian=False,
                       point_step=dtype.itemsize, row_step=dtype.itemsize * n, data=data.tobytes(), is_dense=False)


def cloud1(points, channels=(), frame_id="world"):
    """A sensor_msgs/PointCloud: points (n, 3), channels [(name, values)]."""
    from geometry_msgs.msg import Point32
    from sensor_msgs.msg import ChannelFloat32, PointCloud
    from std_msgs.msg import Header
    return PointCloud(header=Header(frame_id=frame_id), points=[Point32(*map(float, p)) for p in points],
                      channels=[ChannelFloat32(name=name, values=[float(v) for v in values])
                                for name, values in channels])


def xyz_columns(points):
    pts = np.asarray(points, dtype=np.float32)
    return [(n, 7, pts[:, i]) for i, n in enumerate("xyz")]


def covariances(n):
    """n symmetric positive-definite 3x3 matrices, m²."""
    rng = np.random.default_rng(3)
    out = []
    for _ in range(n):
        a = rng.normal(size=(3, 3)) * 0.05
        out.append(a @ a.T + 1e-3 * np.eye(3))
    return np.array(out)


class Run:
    """One node in namespace ns with its publishers and the counters it sent."""

    def __init__(self, test, ns, params):
        import rospy
        from geometry_msgs.msg import PoseStamped
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import CameraInfo, Image, PointCloud, PointCloud2
        from std_msgs.msg import String
        self.test, self.ns = test, ns
        self.node, self.log = test.start_node(ns, params)
        self.counters = []
        self.subs = [rospy.Subscriber("/%s/counters" % ns, String, lambda m: self.counters.append(json.loads(m.data)))]
        topic = lambda name: "/%s/%s" % (ns, name)  # noqa: E731
        self.pubs = {
            "camera_info": rospy.Publisher(topic("camera_info"), CameraInfo, queue_size=1, latch=True),
            "odometry": rospy.Publisher(topic("odometry"), Odometry, queue_size=10, latch=True),
            "landmarks": rospy.Publisher(topic("landmarks"), PointCloud2, queue_size=1, latch=True),
            "landmarks_cloud": rospy.Publisher(topic("landmarks_cloud"), PointCloud, queue_size=1, latch=True),
            "goal": rospy.Publisher(topic("goal"), PoseStamped, queue_size=1, latch=True),
            "depth": rospy.Publisher(topic("depth"), Image, queue_size=1),
        }
        test.assertTrue(ros_testing.wait_for_subscribers(self.pubs.values()), self.text())
        self.info, self.landmarks, self.depth_mm = ros_testing.synthetic_scene()
        self.pubs["camera_info"].publish(self.info)
        goal = PoseStamped()
        goal.pose.position.x, goal.pose.position.z = 10.0, 1.5
        self.pubs["goal"].publish(goal)
        self.t = 100.0

    def text(self):
        return ros_testing.read_log(self.log)

    def odometry(self, t, yaw=0.0, v_body=(0.5, 0.0, 0.0), child="base_link"):
        q = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
        o = ros_testing.odometry(t, (0.5 * (t - 100.0), 0.0, 1.5), q, v_body)
        o.child_frame_id = child
        return o

    def plan(self, **odometry):
        """Publishes the odometry and a depth frame 1/15 s after the last; the frame's counters."""
        self.t += 1.0 / 15.0
        n = len(self.counters) + 1
        self.pubs["odometry"].publish(self.odometry(self.t, **odometry))
        time.sleep(0.3)  # the odometry is in before the frame (separate connections)
        self.pubs["depth"].publish(ros_testing.depth_image(self.t, self.depth_mm))
        self.test.assertTrue(ros_testing.wait_until(lambda: len(self.counters) >= n, 30),
                             "no plan for the frame at %.3f:\n%s" % (self.t, self.text()))
        out = self.counters[-1]
        self.test.assertEqual(out["status"], "ok", out)
        return out

    def plan_until(self, predicate, frames=6, **odometry):
        """Plans frames until one's counters satisfy predicate (a cloud on another connection
        may arrive a frame late); that frame's counters."""
        for _ in range(frames):
            out = self.plan(**odometry)
            if predicate(out):
                return out
        self.test.fail("no frame satisfied the condition; last counters %s\n%s" % (out, self.text()))

    def send_cloud(self, topic, msg):
        self.pubs[topic].publish(msg)
        time.sleep(0.3)

    def logged(self, needle):
        return ros_testing.wait_until(lambda: needle in self.text(), 30)


class RosVioMarkersTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.master = ros_testing.Master()
        import rospy
        cls.extra_nodes = []
        rospy.init_node("paplan_ros_vio_test", anonymous=True, disable_signals=True)

    @classmethod
    def tearDownClass(cls):
        import rospy
        rospy.signal_shutdown("done")
        for p in cls.extra_nodes:
            ros_testing.stop(p)
        cls.master.stop()

    def start_node(self, ns, params):
        """A node in namespace ns (topics /ns/depth, ...), with private parameters params."""
        return ros_testing.start_node(self, NODE, self.master, ns, params, self.extra_nodes)

    def test_reads_ids_and_covariances_of_the_vio_clouds_and_rejects_malformed_ones(self):
        # The acceleration is taken as zero: the twist's frame changes on the last frame.
        run = Run(self, "vio", {"planner": PLANNER, "estimate_acceleration": False})
        lm = run.landmarks
        n = len(lm)
        ids = np.arange(1000, 1000 + n)
        nan = [float("nan")] * 3

        # VINS-Fusion's message with an id channel (and a channel the node ignores); two
        # non-finite points are left out with their ids.
        pts = np.vstack([lm, [nan, [np.inf, 0.0, 1.0]]])
        run.send_cloud("landmarks_cloud", cloud1(pts, [("intensity", np.ones(n + 2)),
                                                       ("id", np.append(ids, [1, 2]))]))
        out = run.plan_until(lambda c: c["landmarks"] == n)
        self.assertEqual((out["landmarks_with_id"], out["landmarks_with_covariance"]), (n, 0), out)
        # No subscriber on markers: nothing is recorded or built.
        self.assertEqual((out["candidates_recorded"], out["markers_published"]), (0, 0), out)

        # VINS-Fusion's keyframe layout: one unnamed channel per point, (x, y, u, v, id).
        run.send_cloud("landmarks_cloud", cloud1(lm[:50], [("", [0.1, 0.2, 30.0, 40.0, i]) for i in ids[:50]]))
        out = run.plan_until(lambda c: c["landmarks"] == 50)
        self.assertEqual((out["landmarks_with_id"], out["landmarks_with_covariance"]), (50, 0), out)
        # Points only, as VINS-Fusion's point_cloud.
        run.send_cloud("landmarks_cloud", cloud1(lm[:40]))
        out = run.plan_until(lambda c: c["landmarks"] == 40)
        self.assertEqual((out["landmarks_with_id"], out["landmarks_with_covariance"]), (0, 0), out)

        # PointCloud2: an int32 id first, all nine covariance fields; a NaN point and a point with
        # a NaN covariance are left out.
        cov = covariances(n + 2)
        cov[n + 1, 1, 2] = np.nan
        pts = np.vstack([lm, [nan, lm[0]]])
        cols = [("id", 5, np.append(ids, [7, 8]))] + xyz_columns(pts) + [
            (name, 7, cov[:, int(name[2]), int(name[3])]) for name in COV_FULL]
        run.send_cloud("landmarks", cloud2(cols))
        out = run.plan_until(lambda c: c["landmarks_with_covariance"] == n)
        self.assertEqual((out["landmarks"], out["landmarks_with_id"]), (n, n), out)

        # ROVIO's layout: its other fields, a float id, the upper triangle in float64 (ROVIO
        # writes float32; either is read), only the first 60 points.
        m = 60
        cols = ([("id", 7, ids[:m].astype(np.float32)), ("camId", 5, np.zeros(m)), ("rgb", 6, np.zeros(m)),
                 ("status", 6, np.zeros(m))] + xyz_columns(lm[:m]) +
                [("b_x", 7, np.zeros(m)), ("b_y", 7, np.zeros(m)), ("b_z", 7, np.ones(m)), ("d", 7, np.ones(m))] +
                [(name, 8, cov[:m, int(name[2]), int(name[3])]) for name in COV_UPPER] + [("c_d", 7, np.ones(m))])
        run.send_cloud("landmarks", cloud2(cols))
        out = run.plan_until(lambda c: c["landmarks"] == m)
        self.assertEqual((out["landmarks_with_id"], out["landmarks_with_covariance"]), (m, m), out)

        # Malformed clouds: each one logged and counted; the frames keep ROVIO's cloud.
        rejected = out["rejected"]
        bad = [
            ("landmarks", cloud2([("id", 5, ids)] + xyz_columns(lm), datatype_override={"id": 9}),
             'field "id" has datatype 9'),
            ("landmarks", cloud2(xyz_columns(lm) + [(name, 5, np.ones(n)) for name in COV_FULL]),
             'field "c_00" has datatype 5'),
            ("landmarks", cloud2(xyz_columns(lm) + [(name, 7, np.ones(n)) for name in ("c_00", "c_11", "c_22")]),
             "partial covariance fields (c_00, c_11, c_22)"),
            ("landmarks", cloud2([("id", 7, ids + 0.5)] + xyz_columns(lm)), "is not an integer"),
            ("landmarks_cloud", cloud1(lm, [("id", ids[:-1])]), 'channel "id" has %d values for %d points' % (n - 1, n)),
        ]
        for topic, msg, needle in bad:
            run.pubs[topic].publish(msg)
            self.assertTrue(run.logged(needle), "%s not logged:\n%s" % (needle, run.text()))
        out = run.plan()
        self.assertEqual(out["rejected"], rejected + len(bad), out)
        self.assertEqual((out["landmarks"], out["landmarks_with_id"], out["landmarks_with_covariance"]), (m, m, m), out)

        # The twist in the world frame (child_frame_id = the header's, as VINS-Fusion's), the
        # body yawed: the frame starts at the twist as it is; in the body frame it is rotated.
        v = (0.4, 0.2, 0.0)
        yaw = 0.5
        out = run.plan(yaw=yaw, v_body=v, child="world")
        self.assertIsNotNone(out["best"], out)
        np.testing.assert_allclose(out["best"]["v0"], v, atol=1e-12)
        out = run.plan(yaw=yaw, v_body=v, child="base_link")
        self.assertIsNotNone(out["best"], out)
        rotated = (math.cos(yaw) * v[0] - math.sin(yaw) * v[1], math.sin(yaw) * v[0] + math.cos(yaw) * v[1], 0.0)
        np.testing.assert_allclose(out["best"]["v0"], rotated, atol=1e-12)
        self.assertIsNone(run.node.poll(), run.text())

    def test_markers_show_the_published_trajectory_pyramids_candidates_and_features(self):
        import rospy
        from trajectory_msgs.msg import MultiDOFJointTrajectory
        from visualization_msgs.msg import Marker, MarkerArray
        max_candidates = 50
        run = Run(self, "viz", {"planner": PLANNER, "markers_max_candidates": max_candidates})
        markers, trajectories = {}, {}
        sub = rospy.Subscriber("/viz/markers", MarkerArray, lambda m: markers.setdefault(
            m.markers[0].header.stamp.to_nsec(), m))
        rospy.Subscriber("/viz/trajectory", MultiDOFJointTrajectory,
                         lambda m: trajectories.setdefault(m.header.stamp.to_nsec(), m))
        self.assertTrue(ros_testing.wait_until(lambda: sub.get_num_connections() > 0, 20), run.text())
        # ROVIO's cloud is in its IMU frame, the odometry's child frame: the node moves it into
        # the world with the odometry's pose (yawed by 0.2 rad, at (0.5 (t - 100), 0, 1.5)).
        yaw = 0.2
        run.pubs["odometry"].publish(run.odometry(run.t, yaw=yaw, child="imu"))
        time.sleep(0.3)
        p = np.array([0.5 * (run.t - 100.0), 0.0, 1.5])
        R = np.array([[math.cos(yaw), -math.sin(yaw), 0.0], [math.sin(yaw), math.cos(yaw), 0.0], [0.0, 0.0, 1.0]])
        lm_body = (run.landmarks - p) @ R  # R^T (x_W - p), row by row
        cols = [("id", 5, np.arange(len(lm_body)))] + xyz_columns(lm_body) + [
            (name, 7, np.full(len(lm_body), 0.01 if name[2] == name[3] else 0.0)) for name in COV_UPPER]
        run.send_cloud("landmarks", cloud2(cols, frame_id="/imu"))

        frames = []
        for _ in range(3):
            out = run.plan(yaw=yaw, child="imu")
            stamp = rospy.Time.from_sec(run.t).to_nsec()
            self.assertTrue(ros_testing.wait_until(lambda: stamp in markers and stamp in trajectories, 10),
                            "no markers or trajectory for the frame:\n%s" % run.text())
            frames.append((out, markers[stamp], trajectories[stamp]))
        for k, (out, array, traj) in enumerate(frames):
            self.assertEqual(out["markers_published"], k + 1, out)
            self.assertEqual(out["candidates_recorded"], out["counters"]["generated"], out)
            by_ns = {m.ns: m for m in array.markers}
            self.assertEqual(sorted(by_ns), ["candidates", "features", "pyramids", "trajectory"])
            for m in array.markers:
                self.assertEqual(m.header.frame_id, "world")
                self.assertEqual(m.action, Marker.ADD, m.ns)
            # The trajectory marker: exactly the published points.
            line = by_ns["trajectory"]
            self.assertEqual(line.type, Marker.LINE_STRIP)
            self.assertGreater(len(traj.points), 10)
            self.assertEqual(len(line.points), len(traj.points))
            for q, pt in zip(line.points, traj.points):
                tr = pt.transforms[0].translation
                for a, b in ((q.x, tr.x), (q.y, tr.y), (q.z, tr.z)):
                    self.assertAlmostEqual(a, b, places=6)
            # Pyramids: eight edges each, ahead of the camera towards the wall at 8 m.
            pyr = by_ns["pyramids"]
            self.assertEqual(pyr.type, Marker.LINE_LIST)
            self.assertGreater(len(pyr.points), 0)
            self.assertEqual(len(pyr.points) % 16, 0)
            xs = [q.x for q in pyr.points]
            self.assertGreater(max(xs), 2.0)
            # Features in view: on the wall, each one a landmark moved back into the world.
            feats = by_ns["features"]
            self.assertEqual(feats.type, Marker.POINTS)
            self.assertGreater(len(feats.points), 10)
            for q in feats.points:
                d = np.min(np.linalg.norm(run.landmarks - np.array([q.x, q.y, q.z]), axis=1))
                self.assertLess(d, 1e-4, (q.x, q.y, q.z))
            # Candidates: the sample, one colour per point.
            cand = by_ns["candidates"]
            self.assertEqual(cand.type, Marker.POINTS)
            self.assertEqual(len(cand.points), min(max_candidates, out["counters"]["generated"]))
            self.assertEqual(len(cand.colors), len(cand.points))
            self.assertGreater(len({(c.r, c.g, c.b) for c in cand.colors}), 2)

        # ~markers false: no markers topic, nothing recorded, even with a subscriber waiting.
        off = Run(self, "viz_off", {"planner": PLANNER, "markers": False})
        off_markers = []
        rospy.Subscriber("/viz_off/markers", MarkerArray, off_markers.append)
        off.send_cloud("landmarks", ros_testing.point_cloud(off.landmarks))
        for out in (off.plan_until(lambda c: c["landmarks"] == len(off.landmarks)), off.plan()):
            self.assertEqual((out["candidates_recorded"], out["markers_published"]), (0, 0), out)
        self.assertEqual(off_markers, [])
        self.assertIsNone(run.node.poll(), run.text())

    def test_the_rviz_config_shows_the_markers_and_the_path_in_the_world(self):
        import yaml
        with open(os.path.join(HERE, "launch", "paplan.rviz")) as f:
            cfg = yaml.safe_load(f)
        vm = cfg["Visualization Manager"]
        self.assertEqual(vm["Global Options"]["Fixed Frame"], "world")
        displays = {d["Class"]: d for d in vm["Displays"]}
        self.assertEqual(displays["rviz/MarkerArray"]["Marker Topic"], "/markers")
        self.assertEqual(displays["rviz/Path"]["Topic"], "/path")
        with open(os.path.join(HERE, "launch", "paplan_ros.launch")) as f:
            self.assertIn("$(find paplan)/launch/paplan.rviz", f.read())


if __name__ == "__main__":
    unittest.main()

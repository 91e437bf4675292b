#!/usr/bin/python3
"""Writes the 50 real kitchen frames (test/data/rgbd-frames, the stream of
test/conformance/kitchen_stream.py) as a rosbag on the topics of launch/paplan_ros.launch, as a
recorded flight would give them, so that `rosbag play` replays it into the node at real time:

  /camera/depth/image_rect_raw  sensor_msgs/Image 16UC1 (mm), 30 Hz, recorded CAMERA_DELAY_S
                                after its stamp (the driver's latency)
  /camera/depth/camera_info     sensor_msgs/CameraInfo with every image, as drivers publish it
  /vio/odometry                 nav_msgs/Odometry at ODOMETRY_HZ (120): the recorded poses
                                interpolated (position and velocity linearly, the rotation by
                                slerp), the twist in the body frame; one at every image's stamp,
                                recorded ODOMETRY_DELAY_S after it
  /vio/landmarks                sensor_msgs/PointCloud2 (world frame), the frame's 150 landmarks,
                                recorded LANDMARK_DELAY_S after the image's stamp
  /goal                         geometry_msgs/PoseStamped, latched, once at the start

  tools/ros/kitchen_bag.py OUT.bag [DATA_DIR]   # DATA_DIR: test/data
  rosbag play OUT.bag                           # beside `roslaunch paplan paplan_ros.launch ...`

write(path, data_dir) returns the frames and the odometry written ((t, p, v_world, R_WB) rows),
for a test to compare what the node publishes with.
"""
import os
import sys

import numpy as np

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "..", "..", "test", "conformance"))
import kitchen_stream  # noqa: E402
import ros_testing  # noqa: E402

ODOMETRY_HZ = 120.0
ODOMETRY_DELAY_S = 0.002
LANDMARK_DELAY_S = 0.015
CAMERA_DELAY_S = 0.030
TOPICS = {
    "depth": "/camera/depth/image_rect_raw",
    "camera_info": "/camera/depth/camera_info",
    "odometry": "/vio/odometry",
    "landmarks": "/vio/landmarks",
    "goal": "/goal",
}


def odometry_rows(frames):
    """(t, p, v_world, R_WB) at ODOMETRY_HZ over the frames' span, the frames' own stamps among
    them: between two frames, p and v linear in t and R_WB by slerp."""
    from scipy.spatial.transform import Rotation, Slerp
    ts = np.array([f["t"] for f in frames])
    per_frame = int(round(ODOMETRY_HZ / kitchen_stream.RATE_HZ))
    rotations = Rotation.from_matrix(np.stack([f["R_WB"] for f in frames]))
    slerp = Slerp(ts, rotations)
    rows = []
    for i in range(len(frames)):
        steps = per_frame if i + 1 < len(frames) else 1
        for k in range(steps):
            s = k / per_frame
            t = ts[i] if k == 0 else ts[i] + s * (ts[i + 1] - ts[i])
            if k == 0:
                p, v, R = frames[i]["p"], frames[i]["v"], frames[i]["R_WB"]
            else:
                p = (1 - s) * frames[i]["p"] + s * frames[i + 1]["p"]
                v = (1 - s) * frames[i]["v"] + s * frames[i + 1]["v"]
                R = slerp([t]).as_matrix()[0]
            rows.append((float(t), np.asarray(p, float), np.asarray(v, float), np.asarray(R, float)))
    return rows


def q_wxyz(R):
    from scipy.spatial.transform import Rotation
    x, y, z, w = Rotation.from_matrix(R).as_quat()
    return (w, x, y, z)


def write(path, data_dir):
    """The bag at path (written to path.tmp, then renamed); returns (frames, goal, odometry rows)."""
    import rosbag
    import rospy
    from geometry_msgs.msg import PoseStamped
    from sensor_msgs.msg import CameraInfo
    frames, goal_p, camera = kitchen_stream.frames(data_dir)
    rows = odometry_rows(frames)
    fx, fy, cx, cy = (camera[k] for k in ("fx", "fy", "cx", "cy"))
    tmp = path + ".tmp"
    with rosbag.Bag(tmp, "w") as bag:
        goal = PoseStamped()
        goal.header.stamp = rospy.Time.from_sec(frames[0]["t"])
        goal.header.frame_id = "world"
        goal.pose.position.x, goal.pose.position.y, goal.pose.position.z = (float(c) for c in goal_p)
        goal.pose.orientation.w = 1.0
        # Latched, as a goal publisher would be: `rosbag play` publishes it latched, so the node
        # gets it whenever it connects.
        header = {"topic": TOPICS["goal"], "type": goal._type, "md5sum": goal._md5sum,
                  "message_definition": goal._full_text, "latching": "1"}
        bag.write(TOPICS["goal"], goal, rospy.Time.from_sec(frames[0]["t"] - 0.5), connection_header=header)
        messages = []
        for t, p, v, R in rows:
            messages.append((t + ODOMETRY_DELAY_S, TOPICS["odometry"], ros_testing.odometry(t, p, q_wxyz(R), R.T @ v)))
        for f in frames:
            stamp = rospy.Time.from_sec(f["t"])
            messages.append((f["t"] + LANDMARK_DELAY_S, TOPICS["landmarks"],
                             ros_testing.point_cloud(f["landmarks"], stamp)))
            info = CameraInfo(width=camera["width"], height=camera["height"], K=[fx, 0, cx, 0, fy, cy, 0, 0, 1])
            info.header.stamp = stamp
            messages.append((f["t"] + CAMERA_DELAY_S, TOPICS["camera_info"], info))
            messages.append((f["t"] + CAMERA_DELAY_S, TOPICS["depth"], ros_testing.depth_image(f["t"], f["depth"])))
        for t, topic, msg in sorted(messages, key=lambda m: m[0]):  # stable: info before its image
            bag.write(topic, msg, rospy.Time.from_sec(t))
    os.replace(tmp, path)
    return frames, goal_p, rows


def main(argv):
    if len(argv) not in (2, 3):
        print("usage: kitchen_bag.py OUT.bag [DATA_DIR]", file=sys.stderr)
        return 2
    data_dir = argv[2] if len(argv) == 3 else os.path.join(HERE, "..", "..", "test", "data")
    if not os.path.isdir(os.path.join(data_dir, "rgbd-frames")):
        print("kitchen_bag: DATA_DIR: no rgbd-frames folder in %s" % data_dir, file=sys.stderr)
        return 2
    frames, _, rows = write(argv[1], data_dir)
    print("kitchen_bag: %s: %d depth frames, %d odometry messages over %.2f s" %
          (argv[1], len(frames), len(rows), frames[-1]["t"] - frames[0]["t"]))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))

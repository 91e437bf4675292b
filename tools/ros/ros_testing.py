"""What the paplan_ros tests share: a rosmaster of their own on a free port (started and stopped
by the test, so that a test never talks to a master it did not start), the synthetic scene of
test/plan_command_test.cc as ROS messages, and waiting for the node.
"""
import os
import socket
import subprocess
import sys
import tempfile
import time
import warnings


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Master:
    """rosmaster on a free port of 127.0.0.1; ROS_MASTER_URI, ROS_IP and ROS_HOME (a fresh
    directory: logs and the rospkg cache) are set in os.environ for the test and what it starts."""

    def __init__(self):
        warnings.simplefilter("ignore", ResourceWarning)  # rospy's XML-RPC sockets
        warnings.simplefilter("ignore", DeprecationWarning)
        self.port = free_port()
        os.environ["ROS_MASTER_URI"] = "http://127.0.0.1:%d" % self.port
        os.environ["ROS_IP"] = "127.0.0.1"
        os.environ["ROS_HOME"] = tempfile.mkdtemp(prefix="paplan_ros_")
        self.home = os.environ["ROS_HOME"]
        self.process = subprocess.Popen([sys.executable, "-c", "import rosmaster; rosmaster.rosmaster_main()",
                                         "--core", "-p", str(self.port)],
                                        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        import rosgraph
        for _ in range(100):
            if rosgraph.is_master_online():
                return
            time.sleep(0.1)
        self.stop()
        raise RuntimeError("rosmaster did not start on port %d" % self.port)

    def stop(self):
        stop(self.process)


def stop(process, timeout=10):
    """Ends a process this test started: SIGTERM, then SIGKILL after timeout s."""
    if process.poll() is not None:
        return
    process.terminate()
    try:
        process.wait(timeout)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()


def start_node(test, node, master, ns, params, nodes):
    """The node binary in namespace ns (topics /ns/depth, ...), with private parameters params,
    logging to MASTER_HOME/ns.log (closed when the test ends); appended to nodes, which the test
    stops. Returns (process, log)."""
    import rospy
    for k, v in params.items():
        rospy.set_param("/%s/paplan_ros/%s" % (ns, k), v)
    log = open(os.path.join(master.home, ns + ".log"), "w+")
    test.addCleanup(log.close)
    process = subprocess.Popen([node, "__ns:=/" + ns], stdout=log, stderr=subprocess.STDOUT)
    nodes.append(process)
    return process, log


def read_log(f):
    f.flush()
    with open(f.name) as g:
        return g.read()


def wait_until(predicate, timeout_s):
    end = time.time() + timeout_s
    while time.time() < end:
        if predicate():
            return True
        time.sleep(0.05)
    return predicate()


# The scene of test/plan_command_test.cc: 160x120 (f = 96.66), a wall at 8 m, a pillar at 3 m,
# 80 landmarks on the wall, the goal 10 m ahead.
def synthetic_scene():
    import numpy as np
    from sensor_msgs.msg import CameraInfo
    info = CameraInfo(width=160, height=120, K=[96.66, 0, 80, 0, 96.66, 60, 0, 0, 1])
    landmarks = np.array([[8.0, -3.0 + 0.4 * (i % 16), 0.2 + 0.5 * (i // 16)] for i in range(80)])
    depth_mm = np.full((120, 160), 8000, dtype=np.uint16)
    depth_mm[:, 60:80] = 3000
    return info, landmarks, depth_mm


def point_cloud(points, stamp=None):
    import numpy as np
    from sensor_msgs.msg import PointCloud2, PointField
    from std_msgs.msg import Header
    pts = np.asarray(points, dtype=np.float32).reshape(-1, 3)
    fields = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1) for i, n in enumerate("xyz")]
    header = Header(frame_id="world")
    if stamp is not None:
        header.stamp = stamp
    return PointCloud2(header=header, height=1, width=len(pts), fields=fields, is_bigendian=False, point_step=12,
                       row_step=12 * len(pts), data=pts.tobytes(), is_dense=True)


def depth_image(t, depth_mm, encoding="16UC1", data=None):
    import rospy
    from sensor_msgs.msg import Image
    from std_msgs.msg import Header
    h, w = depth_mm.shape
    return Image(header=Header(stamp=rospy.Time.from_sec(t)), height=h, width=w, encoding=encoding, is_bigendian=0,
                 step=2 * w, data=depth_mm.tobytes() if data is None else data)


def odometry(t, p, q_wxyz, v_body):
    """nav_msgs/Odometry at time t: position p, orientation q (w, x, y, z), the twist in the body
    frame (REP 105)."""
    import rospy
    from nav_msgs.msg import Odometry
    o = Odometry()
    o.header.stamp = rospy.Time.from_sec(t)
    o.header.frame_id = "world"
    o.child_frame_id = "base_link"
    o.pose.pose.position.x, o.pose.pose.position.y, o.pose.pose.position.z = (float(x) for x in p)
    o.pose.pose.orientation.w, o.pose.pose.orientation.x, o.pose.pose.orientation.y, o.pose.pose.orientation.z = (
        float(x) for x in q_wxyz)
    o.twist.twist.linear.x, o.twist.twist.linear.y, o.twist.twist.linear.z = (float(x) for x in v_body)
    return o


def wait_for_subscribers(publishers, timeout_s=20):
    return wait_until(lambda: all(p.get_num_connections() > 0 for p in publishers), timeout_s)


def readme_launch_line(readme):
    """The roslaunch line of the README's "ROS 1 node" section (its sh block)."""
    import re
    with open(readme, encoding="utf-8") as f:
        text = f.read()
    section = text.index("### ROS 1 node")
    block = re.search(r"```sh\n(.*?)```", text[section:], re.S)
    if block is None:
        raise RuntimeError(readme + ": no sh block in the ROS 1 node section")
    lines = [l for l in block.group(1).splitlines() if "roslaunch paplan paplan_ros.launch" in l]
    if len(lines) != 1:
        raise RuntimeError(readme + ": the ROS 1 node block has no single roslaunch line")
    return lines[0]


class Launch:
    """A shell line (the README's roslaunch line) run as the README says, from a directory whose
    build/ is the node's build tree (the build puts package.xml and launch/ beside the node, so
    ROS_PACKAGE_PATH=$PWD/build/tools/ros finds the package), in its own process group so that
    stop() reaches the shell, roslaunch and the node with SIGINT, as Ctrl-C does. Its output goes
    to MASTER_HOME/roslaunch.log (text())."""

    def __init__(self, master, node, line):
        import shlex
        node_dir = os.path.dirname(os.path.abspath(node))
        if not node_dir.endswith(os.path.join("tools", "ros")):
            raise RuntimeError(node + ": expected BUILD/tools/ros/paplan_ros")
        self.line = line
        self.args = dict(a.split(":=", 1) for a in shlex.split(line) if ":=" in a)
        root = os.path.join(master.home, "repo")  # the README's working directory
        os.mkdir(root)
        os.symlink(os.path.dirname(os.path.dirname(node_dir)), os.path.join(root, "build"))
        self.log = open(os.path.join(master.home, "roslaunch.log"), "w+")
        self.process = subprocess.Popen(["sh", "-c", line], cwd=root, stdout=self.log, stderr=subprocess.STDOUT,
                                        start_new_session=True)

    def text(self):
        return read_log(self.log)

    def stop(self):
        import signal
        if self.process.poll() is None:
            os.killpg(self.process.pid, signal.SIGINT)
            try:
                self.process.wait(30)
            except subprocess.TimeoutExpired:
                os.killpg(self.process.pid, signal.SIGKILL)
                self.process.wait()
        self.log.close()

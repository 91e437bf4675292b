"""The 50 real kitchen frames of test/data/rgbd-frames as a planner stream, the same bits for
every entry point: depth (uint16 mm), the recorded pose turned into a z-up world, the velocity
from central differences at 30 Hz, 150 landmarks lifted from the depth image (rounded to
float32, as a PointCloud2 carries them), and the goal 5 m ahead of the first camera.

frames(data_dir) -> (frames, goal, camera): each frame a dict with t, depth (np.uint16 [H, W]),
depth_path, p, v, a, R_WB (np arrays) and landmarks (np.float64 [N, 3], float32-exact).
"""
import os

import numpy as np

FIRST, END = 150, 200  # frames [FIRST, END)
RATE_HZ = 30.0
# The forward mount (core/camera.cc ForwardCameraRotation): columns are the camera axes in B.
R_BC = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
CAMERA = {"fx": 585.0, "fy": 585.0, "cx": 320.0, "cy": 240.0, "width": 640, "height": 480}


def frames(data_dir):
    import cv2
    rgbd = os.path.join(data_dir, "rgbd-frames")
    W, H = CAMERA["width"], CAMERA["height"]
    R, p, depth, paths = [], [], [], []
    for k in range(FIRST, END):
        m = np.loadtxt(os.path.join(rgbd, "frame-%06d.pose.txt" % k))
        R_WC = R_BC @ m[:3, :3]
        R.append(R_WC @ R_BC.T)
        p.append(R_BC @ m[:3, 3])  # t_BC = 0
        path = os.path.join(rgbd, "frame-%06d.depth.png" % k)
        d = cv2.imread(path, cv2.IMREAD_UNCHANGED)
        if d is None or d.dtype != np.uint16 or d.shape != (H, W):
            raise RuntimeError("frame %d: not a %dx%d 16-bit depth image" % (k, W, H))
        depth.append(d)
        paths.append(os.path.abspath(path))
    n = len(p)
    out = []
    fx, fy, cx, cy = CAMERA["fx"], CAMERA["fy"], CAMERA["cx"], CAMERA["cy"]
    for i in range(n):
        lo, hi = max(0, i - 1), min(n - 1, i + 1)
        v = (p[hi] - p[lo]) * (RATE_HZ / (hi - lo))
        rng = np.random.default_rng(FIRST + i)
        metres = depth[i].astype(np.float64) * 1e-3
        us, vs = rng.integers(0, W, 20000), rng.integers(0, H, 20000)
        z = metres[vs, us]
        keep = (z > 0.3) & (z < 10.0)
        us, vs, z = us[keep][:150], vs[keep][:150], z[keep][:150]
        x_C = np.stack([(us - cx) / fx * z, (vs - cy) / fy * z, z], axis=1)
        landmarks = (x_C @ (R[i] @ R_BC).T + p[i]).astype(np.float32).astype(np.float64)
        out.append({"t": 100.0 + i / RATE_HZ, "depth": depth[i], "depth_path": paths[i], "p": p[i], "v": v,
                    "a": np.zeros(3), "R_WB": R[i], "landmarks": landmarks})
    goal = p[0] + 5.0 * (R[0] @ R_BC)[:, 2]
    return out, goal, dict(CAMERA)

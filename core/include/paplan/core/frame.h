// One planning frame: the FRAME.json of SPEC §9, read by `paplan plan` and `paplan verify`, by
// each line of a `paplan run` stream, and by the Python module.
//
// {
//   "depth":   {"path": "frame.depth.png", "scale_m": 0.001},
//   "camera":  {"fx": ..., "fy": ..., "cx": ..., "cy": ..., "width": ..., "height": ..., ...},
//   "state":   {"p": [3], "v": [3], "a": [3], "R_WB": [[3],[3],[3]] or "q_WB": [w,x,y,z] or "yaw": rad},
//   "goal":    [3],
//   "features": [[3], ...],
//   "planner": {...}        (optional: the flight profile and any option of planner_options.h)
//   "vio_camera": {...}     (optional, as `camera`: the camera whose features the perception
//                            cost uses, when it is not the depth camera; SPEC is silent)
// }
// Units SI, world frame W (z up) for the state, goal and features; matrices row-major.
// - depth.path is absolute or relative to the directory of the JSON file. The image is 16UC1
//   (times depth.scale_m, default 0.001: millimetres) or 32FC1 (metres), and the planner's
//   invalid-depth policy (planner.invalid_depth, invalid_depth_m, max_range_m) is applied as it
//   is read (depth_image.h). It is taken by `camera` at the current pose, so its size must be
//   camera.width × camera.height.
// - state.R_WB is the body attitude. Without it, the attitude follows from state.a and
//   state.yaw by differential flatness (SPEC §3, AttitudeFromAcceleration). `yaw` is the
//   vehicle's current yaw: state.yaw when given, else SPEC §3's ψ of R_WB (YawOfAttitude,
//   flatness.h: the heading of x_C, not of the tilted body x axis). state.q_WB
//   ([w, x, y, z], normalised) may be given instead of R_WB; an R_WB orthonormal only to 1e-3
//   is projected onto the nearest rotation (one note on stderr per process).
// Errors name the field: "depth.path: no such file: ...", "camera.width: 640 does not match the
// depth image width 160", "state.v: missing required field", ... (kInvalidArgument or
// kNotFound; the CLI turns both into exit code 2). Unknown fields are errors.
#pragma once

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "paplan/core/camera.h"
#include "paplan/core/candidate_sampler.h"
#include "paplan/core/config.h"
#include "paplan/core/depth_image.h"
#include "paplan/core/status.h"
#include "paplan/core/types.h"

namespace paplan::core {

struct Frame {
  DepthImage depth;
  Camera camera;
  std::optional<Camera> vio_camera;  // perception's camera when it is not `camera`
  VehicleState state;  // world frame
  double yaw = 0.0;    // rad, the current yaw
  Vec3 goal = Vec3::Zero();
  std::vector<Vec3> features;  // world frame
  PlannerConfig planner;
  // The estimator's health, the optional `vio` object: {"lost": bool, "position_std": m}
  // (scheduler::FrameData's vio_lost and position_std_m; NaN when not given).
  bool vio_lost = false;
  double position_std_m = std::numeric_limits<double>::quiet_NaN();

  // The camera pose at capture (the current pose): x_W = R_WC x_C + t_WC.
  Mat3 R_WC() const { return state.R_WB * camera.R_BC; }
  Vec3 t_WC() const { return state.p + state.R_WB * camera.t_BC; }
};

// Reads FRAME.json and the depth image it names.
Expected<Frame> LoadFrame(const std::string& json_path);
// The same from parsed JSON; base_dir resolves a relative depth.path ("" = working directory).
Expected<Frame> ParseFrame(const nlohmann::json& j, const std::string& base_dir);
// The `state` object alone, its fields named under `path` ("state.v: ..."), and the current yaw.
Expected<VehicleState> ParseState(const nlohmann::json& j, const std::string& path, double* yaw);

// The rotation nearest to R (U Vᵀ of its SVD; its determinant may be −1 for a reflection), and
// in *off (optional) the largest |σ − 1| of R's singular values: how far R is from orthonormal.
// A state's R_WB within 1e-3 of a rotation is read as this rotation.
Mat3 NearestRotation(const Mat3& R, double* off = nullptr);

}  // namespace paplan::core

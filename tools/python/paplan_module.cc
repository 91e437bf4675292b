// The Python module `paplan` (pybind11): the planner session, the cost scenario and the
// simulator, with the CLI's JSON contract (SPEC §9).
//
//   import numpy as np, paplan
//   planner = paplan.Planner({"budget_ms": 60})               # the FRAME.json `planner` block
//   out = planner.plan(depth, camera, state, goal, landmarks)   # == `paplan plan` output
//   out = planner.step(depth, camera, state, goal, landmarks, t)  # == one `paplan run` line
//   planner.verify(depth, camera, state, out["best"])         # Embree's verdict on a trajectory
//   paplan.cost(scenario)                                       # == `paplan cost` output
//   paplan.sim(world="indoor", planner="aware", runs=1, seed=1) # the simulator's metrics.json
//
// Dicts are converted to JSON and read by the same readers as the CLI (core/config.h,
// core/frame.h), so bad input raises ValueError with the CLI's message, which names the field
// ("state.v: missing required field"); the field paths start at the argument's name (config,
// camera, state, goal, landmarks). depth is an [H, W] array: float32/float64 metres, or uint16
// in units of depth_scale_m (default 1e-3: millimetres), 0 (and 65535) invalid; the planner's
// invalid-depth policy (config.invalid_depth) applies. All vectors in the world frame.
// The GIL is released while a frame or a simulation runs.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "cli_common.h"
#include "paplan/core/config.h"
#include "paplan/core/cost_scenario.h"
#include "paplan/core/frame.h"
#include "paplan/core/json_reader.h"
#include "paplan/core/planner_options.h"
#include "paplan/kernels/depth_mesh.h"
#include "paplan/scheduler/cost_evaluation.h"
#include "paplan/scheduler/planner_session.h"
#include "sim/closed_loop.h"
#include "sim/faults.h"
#include "sim/report.h"
#include "sim/worlds.h"
#include "sim_planner.h"

namespace py = pybind11;
using nlohmann::json;

namespace paplan::python {

namespace {

[[noreturn]] void Fail(const std::string& message) { throw py::value_error(message); }

void Check(const core::Status& s) {
  if (!s.ok()) Fail(s.message());
}
template <typename T>
T Value(core::Expected<T> e) {
  Check(e.status());
  return std::move(e).value();
}

// A Python value as JSON: dicts, lists, tuples, numbers, strings, None, and anything with
// tolist() (numpy arrays and scalars).
json ToJson(py::handle h, const std::string& path) {
  if (h.is_none()) return nullptr;
  if (py::isinstance<py::bool_>(h)) return h.cast<bool>();
  if (py::isinstance<py::int_>(h)) return h.cast<long long>();
  if (py::isinstance<py::float_>(h)) return h.cast<double>();
  if (py::isinstance<py::str>(h)) return h.cast<std::string>();
  if (py::isinstance<py::dict>(h)) {
    json o = json::object();
    for (const auto& item : h.cast<py::dict>()) {
      if (!py::isinstance<py::str>(item.first)) Fail((path.empty() ? "(top level)" : path) + ": keys must be strings");
      const std::string key = item.first.cast<std::string>();
      o[key] = ToJson(item.second, path.empty() ? key : path + "." + key);
    }
    return o;
  }
  if (py::isinstance<py::list>(h) || py::isinstance<py::tuple>(h)) {
    json a = json::array();
    std::size_t i = 0;
    for (const auto& e : h) a.push_back(ToJson(e, path + "[" + std::to_string(i++) + "]"));
    return a;
  }
  if (py::hasattr(h, "tolist")) return ToJson(h.attr("tolist")(), path);
  Fail(path + ": cannot be read as JSON (a " + std::string(py::str(h.get_type().attr("__name__"))) + ")");
}

py::object FromJson(const json& j) {
  switch (j.type()) {
    case json::value_t::null: return py::none();
    case json::value_t::boolean: return py::bool_(j.get<bool>());
    case json::value_t::number_integer: return py::int_(j.get<long long>());
    case json::value_t::number_unsigned: return py::int_(j.get<unsigned long long>());
    case json::value_t::number_float: return py::float_(j.get<double>());
    case json::value_t::string: return py::str(j.get_ref<const std::string&>());
    case json::value_t::array: {
      py::list l;
      for (const json& e : j) l.append(FromJson(e));
      return std::move(l);
    }
    case json::value_t::object: {
      py::dict d;
      for (auto it = j.begin(); it != j.end(); ++it) d[py::str(it.key())] = FromJson(it.value());
      return std::move(d);
    }
    default: return py::none();
  }
}

kernels::Backend Backend(const std::string& name) {
  try {
    return tools::ResolveBackend(name);
  } catch (const tools::UsageError& e) {
    Fail(std::string(e.what()).replace(0, 2, ""));  // "--backend: ..." → "backend: ..."
  }
}

// The depth array as a DepthImage of the camera's size, under the planner's depth policy.
core::DepthImage ReadDepth(const py::array& depth, double scale_m, const core::Camera& camera,
                           const core::DepthPolicy& policy) {
  if (depth.ndim() != 2) Fail("depth: expected a 2-D array [H, W], got " + std::to_string(depth.ndim()) + " dimensions");
  py::array a;
  int type = 0;
  if (depth.dtype().is(py::dtype::of<std::uint16_t>())) {
    a = py::array_t<std::uint16_t, py::array::c_style>::ensure(depth);
    type = CV_16UC1;
  } else if (depth.dtype().is(py::dtype::of<float>()) || depth.dtype().is(py::dtype::of<double>())) {
    a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(depth);
    type = CV_32FC1;
  } else {
    Fail("depth: dtype must be float32 (metres) or uint16 (depth_scale_m units), got " +
         std::string(py::str(depth.dtype())));
  }
  const int h = static_cast<int>(a.shape(0)), w = static_cast<int>(a.shape(1));
  if (w != camera.width)
    Fail("camera.width: " + std::to_string(camera.width) + " does not match the depth image width " + std::to_string(w));
  if (h != camera.height)
    Fail("camera.height: " + std::to_string(camera.height) + " does not match the depth image height " +
         std::to_string(h));
  const cv::Mat mat(h, w, type, const_cast<void*>(a.data()));
  return Value(core::DepthImage::FromMat(mat, scale_m, policy));
}

class Planner {
 public:
  Planner(const py::object& config, const std::string& backend) {
    const json j = config.is_none() ? json::object() : ToJson(config, "config");
    backend_ = Backend(backend);
    session_ = std::make_unique<scheduler::PlannerSession>(Value(core::ParsePlannerConfig(j, "config")), backend_);
  }

  py::object Plan(const py::array& depth, const py::object& camera, const py::object& state, const py::object& goal,
                  const py::object& landmarks, double depth_scale_m, const py::object& vio_camera) {
    const auto arrival = scheduler::PlannerSession::Clock::now();
    const Input in = Read(depth, camera, state, goal, landmarks, depth_scale_m, vio_camera);
    core::Expected<scheduler::FrameResult> r = core::Status::InvalidArgument("");
    {
      py::gil_scoped_release release;
      r = session_->Plan(in.data, in.depth, arrival);
    }
    return FromJson(tools::PlanJson(Value(std::move(r)), backend_));
  }

  py::object Step(const py::array& depth, const py::object& camera, const py::object& state, const py::object& goal,
                  const py::object& landmarks, double t, double depth_scale_m, const py::object& vio_camera,
                  bool vio_lost, const py::object& position_std) {
    const auto arrival = scheduler::PlannerSession::Clock::now();
    if (!std::isfinite(t)) Fail("t: expected a finite number");
    Input in = Read(depth, camera, state, goal, landmarks, depth_scale_m, vio_camera);
    in.data.vio_lost = vio_lost;
    if (!position_std.is_none()) {
      const double sd = position_std.cast<double>();
      if (!(sd >= 0.0 && std::isfinite(sd))) Fail("position_std: must be a finite number >= 0");
      in.data.position_std_m = sd;
    }
    core::Expected<scheduler::StepResult> r = core::Status::InvalidArgument("");
    {
      py::gil_scoped_release release;
      r = session_->Step(in.data, in.depth, t, arrival);
    }
    const scheduler::StepResult step = Value(std::move(r));
    return FromJson(tools::StepJson(step, session_->incumbent(), t, backend_));
  }

  // Embree's verdict on a trajectory (a `best` or `incumbent` dict: p0, v0, a0, pf, T, world
  // frame) against the depth image taken by `camera` at `state`, as the planner's safety net
  // checks its choice (frame_collision.h): the depth mesh of the whole image, the planning
  // radius, samples at most radius_plan/4 apart along the path, within the soundness tolerance.
  py::object Verify(const py::array& depth, const py::object& camera, const py::object& state,
                    const py::object& trajectory, double depth_scale_m) const {
    const core::Camera cam = Value(core::ParseCamera(ToJson(camera, "camera"), "camera"));
    double yaw = 0.0;
    const core::VehicleState st = Value(core::ParseState(ToJson(state, "state"), "state", &yaw));
    core::Trajectory traj;
    try {
      const json j = ToJson(trajectory, "trajectory");
      const core::JsonObject o(j, "trajectory");
      const double T = o.Number("T");
      if (!(std::isfinite(T) && T > 0.0)) o.Fail("T", "must be a finite number > 0");
      traj = core::Trajectory::MinJerk(o.Vector3("p0"), o.Vector3("v0"), o.Vector3("a0"), o.Vector3("pf"), T);
    } catch (const core::FieldError& e) {
      Fail(e.what());
    }
    if (!(std::isfinite(depth_scale_m) && depth_scale_m > 0.0)) Fail("depth_scale_m: must be a finite number > 0");
    const core::PlannerConfig& config = session_->config();
    const core::DepthImage image = ReadDepth(depth, depth_scale_m, cam, config.depth);
    kernels::TrajectoryCheck check;
    {
      py::gil_scoped_release release;
      kernels::DepthMeshParams params;
      params.min_check_depth = config.min_check_depth;
      auto mesh = kernels::DepthMesh::Build(image, cam, params);
      if (!mesh.ok()) throw std::runtime_error(mesh.status().message());
      const core::Mat3 R_WC = st.R_WB * cam.R_BC;
      const core::Vec3 t_WC = st.p + st.R_WB * cam.t_BC;
      check = (*mesh)->CheckTrajectory(traj.Transformed(R_WC.transpose(), t_WC), config.radius_plan,
                                       config.radius_plan / 4.0);
    }
    return FromJson(json{{"free", check.free_within_tolerance()},
                         {"samples", check.samples},
                         {"max_violation_m", check.max_violation_m}});
  }

  void Reset() { session_->Reset(); }
  double margin_ms() const { return session_->margin_ms(); }
  py::object Config() const { return FromJson(core::PlannerConfigJson(session_->config())); }
  std::string backend() const { return kernels::ToString(backend_); }

 private:
  struct Input {
    scheduler::FrameData data;
    core::DepthImage depth;
  };

  Input Read(const py::array& depth, const py::object& camera, const py::object& state, const py::object& goal,
             const py::object& landmarks, double depth_scale_m, const py::object& vio_camera) const {
    Input in;
    in.data.camera = Value(core::ParseCamera(ToJson(camera, "camera"), "camera"));
    if (!vio_camera.is_none()) in.data.vio_camera = Value(core::ParseCamera(ToJson(vio_camera, "vio_camera"), "vio_camera"));
    in.data.state = Value(core::ParseState(ToJson(state, "state"), "state", &in.data.yaw.angle));
    const json holder{{"goal", ToJson(goal, "goal")}};
    try {
      in.data.goal = core::JsonObject(holder, "").Vector3("goal");
    } catch (const core::FieldError& e) {
      Fail(e.what());
    }
    in.data.features = Value(core::ParseFeatures(ToJson(landmarks, "landmarks"), "landmarks"));
    if (!(std::isfinite(depth_scale_m) && depth_scale_m > 0.0)) Fail("depth_scale_m: must be a finite number > 0");
    in.depth = ReadDepth(depth, depth_scale_m, in.data.camera, session_->config().depth);
    return in;
  }

  kernels::Backend backend_ = kernels::Backend::kScalar;
  std::unique_ptr<scheduler::PlannerSession> session_;
};

py::object Cost(const py::object& scenario, const std::string& backend_name) {
  const json j = ToJson(scenario, "");
  const kernels::Backend backend = Backend(backend_name);
  const core::CostScenario sc = Value(core::ParseCostScenario(j));
  auto engine = kernels::MakePerceptionEngine(backend);
  Check(engine.status());
  core::Expected<std::vector<scheduler::CandidateCost>> costs = core::Status::InvalidArgument("");
  {
    py::gil_scoped_release release;
    costs = scheduler::EvaluateCostScenario(sc, **engine);
  }
  return FromJson(tools::CostJson(Value(std::move(costs))));
}

// `paplan sim` for one planner: the flights' metrics.json document (sim/report.h), nothing
// written to disk. The keyword names are the CLI's options without the dashes; config is the
// `planner` object (as `paplan sim --planner FILE.json` takes it: the yaw rule, the profile, any
// option), read by the same reader (tools/sim_planner.h ResolveSimPlanner).
py::object Sim(const std::string& world_name, const std::string& planner, int runs, unsigned long long seed,
               unsigned long long world_seed, const py::object& candidates, const py::object& threads,
               const py::object& exposure_ms, const py::object& max_duration_s, const std::string& backend_name,
               const py::object& config, const std::string& faults) {
  if (planner != "aware" && planner != "agnostic")
    Fail("planner: expected aware or agnostic, got \"" + planner + "\"");
  if (runs < 1) Fail("runs: must be >= 1, got " + std::to_string(runs));
  json pj = config.is_none() ? json::object() : ToJson(config, "config");
  if (!pj.is_object()) Fail("config: expected a dict (the `planner` object)");
  if (!candidates.is_none()) {
    pj["candidates"] = ToJson(candidates, "candidates");
    pj.erase("budget_ms");
  }
  if (!threads.is_none()) pj["threads"] = ToJson(threads, "threads");
  tools::SimPlannerOptions popt = Value(tools::ResolveSimPlanner(pj, "config"));
  const kernels::Backend backend = Backend(backend_name);
  auto world = sim::MakeWorld(world_name, world_seed);
  if (!world.ok()) Fail("world: " + world.status().message());

  sim::SimOptions so = sim::DefaultSimOptions(*world);
  so.planner = planner;
  so.k_perc = planner == "aware" ? popt.config.k_perc : 0.0;
  tools::FollowPlanner(popt.config, &so);
  so.runs = runs;
  so.seed = seed;
  so.world_seed = world_seed;
  if (!exposure_ms.is_none()) so.features.camera.exposure_s = exposure_ms.cast<double>() * 1e-3;
  if (!max_duration_s.is_none()) so.max_duration_s = max_duration_s.cast<double>();
  auto parsed_faults = sim::ParseFaults(faults);
  if (!parsed_faults.ok()) Fail("faults: " + parsed_faults.status().message());
  so.faults = std::move(parsed_faults).value();
  Check(so.Validate());

  popt.backend = backend;
  core::Expected<sim::SimResult> r = core::Status::InvalidArgument("");
  {
    py::gil_scoped_release release;
    r = sim::RunSimulation(*world, so, tools::MakeSimPlanner(popt));
  }
  if (!r.ok()) throw std::runtime_error(r.status().message());
  return FromJson(sim::MetricsDocument({std::move(r).value()}));
}

}  // namespace
}  // namespace paplan::python

PYBIND11_MODULE(paplan, m) {
  using namespace paplan::python;
  m.doc() = "paplan: perception-aware receding-horizon trajectory planning (the paplan CLI's JSON contract)";

  py::class_<Planner>(m, "Planner",
                      "The planner across frames (scheduler::PlannerSession). config: the FRAME.json `planner` "
                      "block as a dict (the flight profile's defaults, docs/configuration.md); backend: "
                      "scalar|simd|cuda, '' = the fastest available. Step k since construction or reset() plans "
                      "with the seed FrameSeed(config seed, k), as `paplan run` does.")
      .def(py::init<const py::object&, const std::string&>(), py::arg("config") = py::none(), py::arg("backend") = "")
      .def("plan", &Planner::Plan, py::arg("depth"), py::arg("camera"), py::arg("state"), py::arg("goal"),
           py::arg("landmarks"), py::kw_only(), py::arg("depth_scale_m") = 1e-3, py::arg("vio_camera") = py::none(),
           "One frame, no receding-horizon state: the `paplan plan` output as a dict.")
      .def("step", &Planner::Step, py::arg("depth"), py::arg("camera"), py::arg("state"), py::arg("goal"),
           py::arg("landmarks"), py::arg("t"), py::kw_only(), py::arg("depth_scale_m") = 1e-3,
           py::arg("vio_camera") = py::none(), py::arg("vio_lost") = false, py::arg("position_std") = py::none(),
           "One receding-horizon step at capture time t (s): one `paplan run` output line as a dict (status, step, "
           "switched, t, faults, best, counters, incumbent, backend). A t not after the last step's is rejected "
           "(status 'rejected'); vio_lost, or a position_std (m) over the planner's vio_max_std_m, stops and holds "
           "(docs/safety.md, 'Faults in flight').")
      .def("verify", &Planner::Verify, py::arg("depth"), py::arg("camera"), py::arg("state"), py::arg("trajectory"),
           py::kw_only(), py::arg("depth_scale_m") = 1e-3,
           "Embree's verdict on a trajectory dict (p0, v0, a0, pf, T: a `best` or `incumbent`) against the depth "
           "image taken at `state`, as the safety net checks a choice: {free, samples, max_violation_m}.")
      .def("reset", &Planner::Reset, "Forgets the incumbent (a new flight); the next step is frame 0 again.")
      .def_property_readonly("config", &Planner::Config,
                             "The resolved configuration as a `planner` dict (profile and every option), as "
                             "`paplan config` prints it.")
      .def_property_readonly("margin_ms", &Planner::margin_ms, "The budget-mode margin in use, ms.")
      .def_property_readonly("backend", &Planner::backend);

  m.def("cost", &Cost, py::arg("scenario"), py::kw_only(), py::arg("backend") = "",
        "The `paplan cost` output for a SCENARIO.json dict.");
  m.def("sim", &Sim, py::kw_only(), py::arg("world") = "indoor", py::arg("planner") = "aware", py::arg("runs") = 1,
        py::arg("seed") = 1ULL, py::arg("world_seed") = 1ULL, py::arg("candidates") = py::none(),
        py::arg("threads") = py::none(), py::arg("exposure_ms") = py::none(), py::arg("max_duration_s") = py::none(),
        py::arg("backend") = "", py::arg("config") = py::none(), py::arg("faults") = "",
        "Flies the closed loop (`paplan sim` for one planner); returns the metrics.json document as a dict. config: "
        "the `planner` object as a dict (profile, yaw_mode, any option of docs/configuration.md); candidates: per "
        "frame (default: config's, else 3000); faults: `paplan sim --faults`'s SPEC (docs/simulator.md, "
        "\"Faults\"; default none).");
}

// The `paplan` subcommands. Each returns the process exit code and throws UsageError for bad
// input (see cli_common.h).
#pragma once

#include <string>

namespace paplan::tools {

struct CostOptions {
  std::string scenario_path;
  std::string backend;  // "" = fastest available
};
int RunCost(const CostOptions& opt);

struct PlanOptions {
  std::string frame_path;
  int threads = -1;     // -1: planner.threads from the file
  std::string backend;  // "" = fastest available
};
int RunPlan(const PlanOptions& opt);

// `paplan run [FILE|DIR|-]`: the streaming planner (SPEC §9, docs/input_formats.md).
struct StreamOptions {
  std::string input = "-";  // a JSON-lines file, a directory of FRAME.json files, or "-" (stdin)
  int threads = -1;         // -1: planner.threads of the first frame
  std::string backend;      // "" = fastest available
};
int RunStream(const StreamOptions& opt);

struct SimCommandOptions {
  std::string world = "indoor";
  std::string planner = "aware";  // aware (k_perc 100) | agnostic (k_perc 0)
  bool compare = false;           // run both and write the comparison table
  double k_perc = -1.0;           // >= 0: this k_perc for --planner's runs (the trade-off curve); < 0: the planner's
  double exposure_ms = -1.0;      // < 0: the world's default light level
  // --exposure-sweep "0.05,0.5,2" (ms): the same runs at each exposure, into DIR/exp_<ms>/,
  // plus DIR/sweep.json, sweep.md and sweep.png (sim/sweep.h). Excludes --exposure-ms.
  std::string exposure_sweep;
  bool exposure_sweep_given = false;
  int runs = 1;
  unsigned long long seed = 1;
  unsigned long long world_seed = 1;
  std::string out;
  long long candidates = 3000;    // per frame, deterministic mode (docs/simulator.md)
  double budget_ms = 0.0;         // > 0: budget mode instead, to this per-frame budget
  int threads = 0;                // 0: all cores
  double max_duration_s = 0.0;    // 0: the simulator's default
  bool verbose = false;           // per-frame planner counters on stderr
  std::string backend;
  // Simulator fidelity (docs/simulator.md); the defaults are the simulator's original behaviour.
  std::string depth_sensor = "default";  // sim::DepthSensorModel: default | ideal | d435
  int latency_frames = 0;                // plans start this many frame periods after their frame
  std::string vehicle = "perfect";       // perfect (tracks the plan exactly) | rigid (sim/vehicle.h)
  std::string vio_map = "estimated";     // estimated (triangulated) | true (the oracle map, sim/vio.h)
  std::string yaw_mode = "goal";  // goal|velocity|aware: the yaw rule planned and flown (core/yaw_policy.h)
  double yaw_spread = -1.0;       // rad, planner.yaw_spread under the aware rule; < 0: the planner's default
  double v_max = 0.0;             // m/s; 0: the planner config's default (planner.v_max)
  // planner.tilt_max_deg (core::WithinTiltLimit; docs/scheduler.md, "The tilt limit"); 90: none.
  double tilt_max_deg = 25.0;
  // How candidates are sampled (core/candidate_sampler.h; docs/simulator.md, "The flight settings"):
  // level, or SPEC §2's body; and the altitude band around the goal's height, m (0: none).
  std::string sampling_attitude = "level";
  double altitude_band = 0.6;
  double rest_clearance = 0.4;  // m, planner.rest_clearance (docs/scheduler.md, "Room to rest"); 0: off
  int rescue_candidates = 64;   // planner.rescue_candidates (docs/scheduler.md); 0: off
};
int RunSim(const SimCommandOptions& opt);
// The --world help: the catalogue's worlds, the test worlds apart.
std::string SimWorldHelp();

struct DemoOptions {
  unsigned long long seed = 1;
  long long candidates = 2000;
  std::string png = "paplan_demo.png";  // "" = no picture
  std::string write_frame;               // a directory: the frame as FRAME.json + depth.png
  std::string backend;
};
int RunDemo(const DemoOptions& opt);

// `paplan verify FRAME.json --candidates N --seed S`: pyramid verdicts against Embree (SPEC §9).
struct VerifyOptions {
  std::string frame_path;
  long long candidates = 1000;
  unsigned long long seed = 0;
  std::string backend;  // scalar|simd|cuda: accepted (SPEC §9); collision has one implementation
};
int RunVerify(const VerifyOptions& opt);

}  // namespace paplan::tools

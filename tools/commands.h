// The `paplan` subcommands. Each returns the process exit code and throws UsageError for bad
// input (see cli_common.h).
#pragma once

#include <map>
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
  bool print_config = false;  // print the first frame's resolved planner configuration, plan nothing
  int threads = -1;         // -1: planner.threads of the first frame
  std::string backend;      // "" = fastest available
};
int RunStream(const StreamOptions& opt);

struct SimCommandOptions {
  std::string world = "indoor";
  // aware (k_perc: the planner's, the flight profile's 30) | agnostic (k_perc 0) | FILE.json, a
  // `planner` object as FRAME.json has it (SPEC §9), flown as aware unless its k_perc is 0.
  std::string planner = "aware";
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
  long long candidates = 0;       // > 0: per frame, deterministic mode; 0: the planner's, else kSimCandidates
  double budget_ms = 0.0;         // > 0: budget mode instead, to this per-frame budget
  int threads = -1;               // >= 0: worker threads (0: all cores); < 0: the planner's
  double max_duration_s = 0.0;    // 0: the simulator's default
  bool verbose = false;           // per-frame planner counters on stderr
  bool print_config = false;      // print the resolved planner configuration and fly nothing
  std::string backend;
  // --profile and the planner options' own flags (core/planner_options.h: --tilt-max-deg,
  // --yaw-mode, ...), as given: name → text. They override --planner FILE.json's values.
  std::string profile;
  std::map<std::string, std::string> planner_flags;
  // Simulator fidelity (docs/simulator.md); the defaults are the simulator's original behaviour.
  std::string depth_sensor = "default";  // sim::DepthSensorModel: default | ideal | d435
  int latency_frames = 0;                // plans start this many frame periods after their frame
  std::string vehicle = "perfect";       // perfect (tracks the plan exactly) | rigid (sim/vehicle.h)
  std::string vio_map = "estimated";     // estimated (triangulated) | true (the oracle map, sim/vio.h)
  std::string faults;                    // --faults SPEC (sim/faults.h); "" none
};
int RunSim(const SimCommandOptions& opt);
// The --world help: the catalogue's worlds, the test worlds apart.
std::string SimWorldHelp();

// `paplan config [FILE.json]`: the planner configuration a `planner` object (default {})
// resolves to, as JSON; --defaults: the library's PlannerConfig{}; --markdown:
// docs/configuration.md.
struct ConfigOptions {
  std::string file;
  bool defaults = false;
  bool markdown = false;
};
int RunConfig(const ConfigOptions& opt);

struct DemoOptions {
  unsigned long long seed = 1;
  long long candidates = 2000;
  std::string png = "paplan_demo.png";  // "" = no picture
  std::string write_frame;               // a directory: the frame as FRAME.json + depth.png
  std::string profile = "flight";        // the planner's profile: flight or paper (SPEC §10)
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

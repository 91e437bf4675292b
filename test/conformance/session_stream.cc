// The library's side of the conformance test (conformance_test.py): the frames of a JSON-lines
// stream, as `paplan run` takes it, stepped through one scheduler::PlannerSession built from
// the first frame's `planner` object, with no CLI in between. One StepJson line per frame
// (tools/cli_common.h), which the test compares with `paplan run`, Python and the ROS node.
//
//   session_stream FRAMES.jsonl
#include <cstdio>
#include <fstream>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "paplan/core/frame.h"
#include "paplan/kernels/perception_engine.h"
#include "paplan/scheduler/planner_session.h"

int main(int argc, char** argv) {
  using namespace paplan;
  if (argc != 2) {
    std::fprintf(stderr, "usage: session_stream FRAMES.jsonl\n");
    return 2;
  }
  std::ifstream in(argv[1]);
  if (!in) {
    std::fprintf(stderr, "session_stream: cannot read %s\n", argv[1]);
    return 2;
  }
  const kernels::Backend backend = kernels::FastestBackend();
  std::optional<scheduler::PlannerSession> session;
  nlohmann::json planner, camera;
  std::string line;
  for (int k = 0; std::getline(in, line); ++k) {
    nlohmann::json j = nlohmann::json::parse(line);
    if (k == 0) {
      planner = j["planner"];
      camera = j["camera"];
    } else {
      j["planner"] = planner;
      j["camera"] = camera;
    }
    const double t = j["t"].get<double>();
    j.erase("t");
    auto frame = core::ParseFrame(j, ".");
    if (!frame.ok()) {
      std::fprintf(stderr, "session_stream: frame %d: %s\n", k, frame.status().message().c_str());
      return 2;
    }
    if (!session) session.emplace(frame->planner, backend);
    const auto step = session->Step(scheduler::FrameDataOf(*frame), frame->depth, t);
    if (!step.ok()) {
      std::fprintf(stderr, "session_stream: frame %d: %s\n", k, step.status().message().c_str());
      return 1;
    }
    std::printf("%s\n", tools::StepJson(*step, session->incumbent(), t, backend).dump().c_str());
  }
  return 0;
}

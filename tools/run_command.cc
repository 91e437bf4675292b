// `paplan run [FILE|DIR|-] [--threads N] [--backend B]`: the streaming planner (SPEC §9). One
// scheduler::PlannerSession lives across the frames (the incumbent, the mesh storage, the
// measured margin); each input frame is one receding-horizon step and one output line.
//
// Input (docs/input_formats.md, "paplan run"): JSON lines, one FRAME.json object per line plus
// `t` (s, the capture time, increasing), from stdin ("-" or no argument) or FILE; or DIR,
// whose *.json frames are taken in name order (there `t` defaults to k / 15 s for the k-th
// frame). A relative depth.path resolves against the stream file's directory (DIR for a
// directory, the working directory for stdin). The first frame's `planner` configures the
// session; a later frame may omit `planner`, `camera` and `vio_camera` (the first frame's are
// used), and a `planner` that differs from the first frame's is an error naming the field.
//
// Output: one JSON line per input frame, flushed per line (cli_common.h StepJson). A bad first
// frame ends the run with one stderr line and exit 2, as for `plan`. A bad later frame gets its
// own line {"t", "status": "error", "error": "<field>: <message>"} and a stderr line that names
// the line or file ("frames.jsonl:3: state.v: missing required field"); the stream goes on, and
// the run exits 2 at its end (docs/decisions.md). A fault of the stream is not bad input: a
// frame whose t is not after the last planned frame's gets the line {"status": "rejected",
// "error": "t: ..."} (and a stderr line), and a gap, a jump of the state or an all-invalid
// image are planned as the fault contract says (docs/safety.md, "Faults in flight"), each
// line's "faults" saying what was noticed.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "commands.h"
#include "paplan/core/frame.h"
#include "paplan/core/json_reader.h"
#include "paplan/core/planner_options.h"
#include "paplan/scheduler/planner_session.h"

namespace paplan::tools {

namespace {

namespace fs = std::filesystem;

// One input frame: where it came from ("frames.jsonl:3", "dir/f.json") and its parsed JSON, or
// the message (without the label) of why it could not be read.
struct InputFrame {
  std::string label;
  core::Expected<nlohmann::json> json = core::Status::InvalidArgument("");
};

// Strips "label: " from a message that names its source.
std::string WithoutLabel(const std::string& message, const std::string& label) {
  const std::string prefix = label + ": ";
  return message.rfind(prefix, 0) == 0 ? message.substr(prefix.size()) : message;
}

// The frames of a JSON-lines stream or of a directory, one at a time.
class FrameSource {
 public:
  explicit FrameSource(const std::string& input) {
    if (input.empty() || input == "-") {
      in_ = &std::cin;
      name_ = "<stdin>";
      return;
    }
    std::error_code ec;
    if (fs::is_directory(input, ec)) {
      directory_ = true;
      base_dir_ = input;
      for (const fs::directory_entry& e : fs::directory_iterator(input, ec)) {
        std::error_code entry_ec;
        if (e.path().extension() == ".json" && e.is_regular_file(entry_ec)) files_.push_back(e.path());
      }
      if (ec) throw UsageError(input + ": cannot list the directory: " + ec.message());
      std::sort(files_.begin(), files_.end());
      if (files_.empty()) throw UsageError(input + ": no *.json frames in the directory");
      return;
    }
    file_.open(input, std::ios::binary);
    if (!file_) throw UsageError(input + ": cannot open file");
    in_ = &file_;
    name_ = input;
    base_dir_ = fs::path(input).parent_path().string();
  }

  bool directory() const { return directory_; }
  const std::string& base_dir() const { return base_dir_; }

  // The next frame; false at the end of the input. Blank lines are skipped (and counted).
  bool Next(InputFrame* out) {
    if (directory_) {
      if (next_file_ >= files_.size()) return false;
      const fs::path& p = files_[next_file_++];
      out->label = p.string();
      out->json = core::ReadJsonFile(p.string());
      if (!out->json.ok()) out->json = core::Status::InvalidArgument(WithoutLabel(out->json.status().message(), out->label));
      return true;
    }
    std::string line;
    while (std::getline(*in_, line)) {
      ++line_;
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      out->label = name_ + ":" + std::to_string(line_);
      out->json = core::ParseJsonText(line, out->label);
      if (!out->json.ok()) out->json = core::Status::InvalidArgument(WithoutLabel(out->json.status().message(), out->label));
      return true;
    }
    return false;
  }

 private:
  bool directory_ = false;
  std::vector<fs::path> files_;
  std::size_t next_file_ = 0;
  std::ifstream file_;
  std::istream* in_ = nullptr;
  std::string name_, base_dir_;
  long long line_ = 0;
};

// The first frame's blocks that later frames may omit.
struct Inherited {
  nlohmann::json planner = nlohmann::json::object();
  std::optional<nlohmann::json> camera, vio_camera;
};

// The first key whose value differs between the two planner blocks (a key one of them lacks
// counts as differing), or "".
std::string FirstDifference(const nlohmann::json& a, const nlohmann::json& b) {
  std::set<std::string> keys;
  for (auto it = a.begin(); it != a.end(); ++it) keys.insert(it.key());
  for (auto it = b.begin(); it != b.end(); ++it) keys.insert(it.key());
  for (const std::string& k : keys) {
    const auto ia = a.find(k), ib = b.find(k);
    if (ia == a.end() || ib == b.end() || *ia != *ib) return k;
  }
  return "";
}

// Takes `t` out of the frame and fills in what the first frame configured. Throws FieldError.
double PrepareFrame(nlohmann::json* j, bool first, double default_t, Inherited* inh) {
  const core::JsonObject o(*j, "");
  double t = default_t;
  if (o.Has("t") || default_t < 0.0) t = o.Number("t");
  j->erase("t");
  if (first) {
    if (o.Has("planner")) inh->planner = o.Raw("planner");
    if (o.Has("camera")) inh->camera = o.Raw("camera");
    if (o.Has("vio_camera")) inh->vio_camera = o.Raw("vio_camera");
    return t;
  }
  if (o.Has("planner")) {
    const nlohmann::json& p = o.Raw("planner");
    if (!p.is_object()) o.Fail("planner", std::string("expected an object, got ") + p.type_name());
    const std::string key = FirstDifference(inh->planner, p);
    if (!key.empty())
      throw core::FieldError("planner." + key +
                             ": differs from the first frame's planner (the planner is configured once, by the first "
                             "frame; omit planner or repeat it unchanged)");
  } else {
    (*j)["planner"] = inh->planner;
  }
  if (!o.Has("camera")) {
    if (inh->camera) (*j)["camera"] = *inh->camera;
    if (inh->vio_camera && !o.Has("vio_camera")) (*j)["vio_camera"] = *inh->vio_camera;
  }
  return t;
}

void WriteLine(const nlohmann::json& j) {
  const std::string text = j.dump() + "\n";
  std::fwrite(text.data(), 1, text.size(), stdout);
  std::fflush(stdout);
}

}  // namespace

int RunStream(const StreamOptions& opt) {
  const kernels::Backend backend = ResolveBackend(opt.backend);
  FrameSource source(opt.input);
  std::optional<scheduler::PlannerSession> session;
  Inherited inherited;
  bool any_error = false;
  InputFrame in;
  for (long long k = 0; source.Next(&in); ++k) {
    const bool first = !session.has_value();
    std::optional<double> t;
    std::string error;
    core::Frame frame;
    if (!in.json.ok()) {
      error = in.json.status().message();
    } else {
      try {
        nlohmann::json& j = *in.json;
        t = PrepareFrame(&j, first, source.directory() ? core::kFramePeriodS * static_cast<double>(k) : -1.0,
                         &inherited);
        auto parsed = core::ParseFrame(j, source.base_dir());
        if (parsed.ok()) frame = std::move(parsed).value();
        else error = parsed.status().message();
      } catch (const core::FieldError& e) {
        error = e.what();
      }
    }

    std::optional<nlohmann::json> line;
    if (error.empty()) {
      if (first) {
        if (opt.threads >= 0) frame.planner.threads = opt.threads;
        if (opt.print_config) {
          PrintJson(core::PlannerConfigJson(frame.planner));
          return 0;
        }
        session.emplace(frame.planner, backend);
      }
      // The budget counts from here: the frame has arrived and its depth image is decoded.
      const auto arrival = std::chrono::steady_clock::now();
      const auto step = session->Step(scheduler::FrameDataOf(frame), frame.depth, *t, arrival);
      if (step.ok()) {
        line = StepJson(*step, session->incumbent(), *t, backend);
        // A fault of the stream (a stamp out of order, a gap, a jump of the state, a blind
        // image) is the stream's, not a bad input: its line says what the planner did.
        if (step->status == scheduler::StepStatus::kRejected)
          std::fprintf(stderr, "paplan: %s: %s; the frame is not planned\n", in.label.c_str(),
                       step->faults.reject_reason.c_str());
      } else {
        error = step.status().message();
      }
    }
    if (!error.empty()) {
      if (first) throw UsageError(in.label + ": " + error);  // no configuration: nothing to plan with
      std::fprintf(stderr, "paplan: %s: %s\n", in.label.c_str(), error.c_str());
      any_error = true;
      line = nlohmann::json{{"t", t ? nlohmann::json(*t) : nlohmann::json(nullptr)}, {"status", "error"}, {"error", error}};
    }
    WriteLine(*line);
  }
  return any_error ? kExitBadInput : 0;
}

}  // namespace paplan::tools

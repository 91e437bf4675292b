#include "sim/figures.h"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>

extern char** environ;

namespace paplan::sim {

std::string DefaultPython() {
  const char* env = std::getenv("PAPLAN_SIM_PYTHON");
  return env != nullptr && *env != '\0' ? env : "/usr/bin/python3";
}

const std::vector<std::string>& FigureFiles(const std::string& mode) {
  static const std::vector<std::string> kRun = {"top_down.png", "features_in_view.png", "pos_std.png",
                                                "angular_velocity.png"};
  static const std::vector<std::string> kSweep = {"sweep.png"};
  static const std::vector<std::string> kNone;
  return mode == "run" ? kRun : mode == "sweep" ? kSweep : kNone;
}

bool Plotter::Draw(const std::string& mode, const std::string& dir, std::vector<std::string>* written) {
  if (!warning_.empty()) return false;
  namespace fs = std::filesystem;
  std::error_code ec;
  for (const std::string& f : FigureFiles(mode)) fs::remove(fs::path(dir) / f, ec);  // no stale figures

  std::string script = PlotScript();
  std::vector<char*> argv = {python_.data(), const_cast<char*>("-c"), script.data(),
                             const_cast<char*>(mode.c_str()), const_cast<char*>(dir.c_str()), nullptr};
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, STDERR_FILENO, STDOUT_FILENO);
  pid_t pid = 0;
  const int spawned = python_.find('/') == std::string::npos
                          ? posix_spawnp(&pid, python_.c_str(), &actions, nullptr, argv.data(), environ)
                          : posix_spawn(&pid, python_.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  int code = 127;
  if (spawned == 0) {
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  }
  const std::string hint = "; the data are in frames.csv, and tools/sim/plot_run.py draws them";
  if (spawned != 0 || code == 127) {
    warning_ = "no figures: cannot run " + python_ + (spawned != 0 ? std::string(" (") + std::strerror(spawned) + ")" : "") +
               " (install python3 and python3-matplotlib, or set PAPLAN_SIM_PYTHON)" + hint;
  } else if (code == 3) {
    warning_ = "no figures: " + python_ + " has no matplotlib (install python3-matplotlib)" + hint;
  } else if (code != 0) {
    warning_ = "no figures: the plot script failed in " + dir + " (exit " + std::to_string(code) + ")" + hint;
  } else {
    for (const std::string& f : FigureFiles(mode))
      if (fs::exists(fs::path(dir) / f, ec) && written) written->push_back(f);
    return true;
  }
  return false;
}

}  // namespace paplan::sim

// The simulator's figures (docs/simulator.md, "Figures"): drawn by matplotlib from the files a
// run writes, by the script tools/sim/plot_run.py. The library carries a copy of the script (it
// is compiled in, so an installed paplan needs no source tree) and runs it with a Python 3
// interpreter: $PAPLAN_SIM_PYTHON when set, else /usr/bin/python3 (Debian's python3 with
// python3-matplotlib, which tools/setup.sh installs; a python3 earlier on PATH, e.g. pyenv's,
// may not have matplotlib).
//
//   "run" DIR:   DIR/frames.csv and DIR/world.json (records.h) → top_down.png,
//                features_in_view.png, pos_std.png, angular_velocity.png
//   "sweep" DIR: DIR/sweep.json (sweep.h) → sweep.png
//
// Figures are a convenience, not a result: a missing interpreter, a missing matplotlib or a
// failing script is a warning (one line, Plotter::warning()), never an error, and after the
// first one the Plotter draws nothing more (one warning per command). The script's stdout goes
// to stderr, so that the command's stdout stays its JSON.
#pragma once

#include <string>
#include <vector>

namespace paplan::sim {

// The text of tools/sim/plot_run.py as it was when the library was built.
const char* PlotScript();

// $PAPLAN_SIM_PYTHON, or /usr/bin/python3.
std::string DefaultPython();

class Plotter {
 public:
  explicit Plotter(std::string python = DefaultPython()) : python_(std::move(python)) {}

  // Runs the script in `mode` ("run" or "sweep") on dir; the names of the PNGs it wrote there
  // are appended to *written (in the order above). False, with warning() set, when it drew
  // nothing; at once after an earlier failure.
  bool Draw(const std::string& mode, const std::string& dir, std::vector<std::string>* written);

  const std::string& warning() const { return warning_; }
  const std::string& python() const { return python_; }

 private:
  std::string python_;
  std::string warning_;
};

// The figure files of a mode, in order.
const std::vector<std::string>& FigureFiles(const std::string& mode);

}  // namespace paplan::sim

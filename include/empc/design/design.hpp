#pragma once
// The paper's design procedure (Section 3.2 and 4) on one spec, step by step: model and discretisation,
// DLQR tuning, horizon choice, sampling time, constraints (online MPC against DLQR), explicit MPC,
// closed loop with the explicit MPC, a slice of its partition, offset-free tracking. Every number goes
// into FOLDER/summary.json; the folder also gets the CSV traces, the solution files, a report
// (report.md) and the figures (PNG, drawn by figures.py with Python and matplotlib). See docs/design.md.
#include <filesystem>
#include <functional>
#include <string_view>
#include <string>
#include <vector>

namespace empc::design {

struct DesignSettings {
  std::string spec;                                ///< the problem spec (TOML)
  std::vector<std::string> sets;                   ///< spec overrides KEY=VALUE (as `empc ... --set`)
  std::filesystem::path output;                    ///< the folder to write (created when missing)
  std::vector<int> horizons{4, 5};                 ///< explicit MPC horizons (step 6), each in 1..10
  std::string constraint_reference = "step:0.85";  ///< the step of step 5 (step:A[:T0])
  long timing_samples = 4000;                      ///< random parameters per evaluation timing (step 6)
  bool draw_figures = true;                        ///< run figures.py (it is written either way)
  /// The Python interpreter for figures.py; empty: $EMPC_PYTHON, else /usr/bin/python3, else python3.
  std::string python;
  /// Called before each step (its 1-based index, the step count, its title), and with index 0 before the
  /// figures are drawn (the title is then the command line).
  std::function<void(int step, int steps, const std::string& title)> step_progress;
  /// Called with a line of detail on a step's result (the regions of each explicit law of step 6).
  std::function<void(const std::string& line)> detail;
  /// Called about once a second during a long mpQP solve of step 6 (horizon, regions, pending, seconds).
  std::function<void(int horizon, long regions, long pending, double seconds)> solve_progress;

  /// Throws empc::Error naming the setting and the reason when a setting is out of range.
  void validate() const;
};

/// Whether and how figures.py drew the figures.
struct FigureReport {
  bool drawn = false;
  bool failed = false;  ///< the script ran and failed (not a missing interpreter or matplotlib)
  std::string python;   ///< the interpreter it ran with
  std::string note;     ///< why the figures were not drawn (empty when drawn)
  double seconds = 0;
};

struct DesignResult {
  std::filesystem::path folder;
  std::string summary_json;        ///< the contents of FOLDER/summary.json
  std::vector<std::string> files;  ///< every file written, relative to the folder
  FigureReport figures;
  double seconds = 0;

  /// The summary lines that `empc design` prints (generated from the summary's numbers).
  std::string summary_text() const;
};

/// Runs the procedure and writes the folder. Throws empc::Error (an InputError for a bad spec) when a
/// setting or the spec is invalid or a step cannot run; a figure script that fails is reported in
/// DesignResult::figures, not thrown.
DesignResult run_design(const DesignSettings& settings);

/// The figure files that figures.py draws, in the order of the steps.
const std::vector<std::string>& figure_files();

/// The figure script written as FOLDER/figures.py (python/empc/design_figures.py, embedded at build time).
std::string_view figures_script();

}  // namespace empc::design

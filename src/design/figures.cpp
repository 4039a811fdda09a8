#include "design/figures.hpp"

#include <fmt/format.h>
#include <spawn.h>
#include <sys/wait.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <system_error>
#include <vector>

#include "design_figures_py.hpp"

extern char** environ;

namespace empc::design {

std::string_view figures_script() { return kDesignFiguresPy; }

const std::vector<std::string>& figure_files() {
  static const std::vector<std::string> files{"model_poles.png",      "dlqr_tuning.png",
                                              "horizon.png",          "sampling_time.png",
                                              "constraints.png",      "explicit.png",
                                              "closed_loop_step.png", "closed_loop_ramp.png",
                                              "closed_loop_sine.png", "closed_loop_constrained_step.png",
                                              "partition_slice.png",  "offset_free.png"};
  return files;
}

std::string python_interpreter(const std::string& chosen) {
  if (!chosen.empty()) return chosen;
  const char* env = std::getenv("EMPC_PYTHON");
  if (env && *env) return env;
  return std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
}

FigureReport draw_figures(const std::string& python, const std::filesystem::path& folder) {
  const auto t0 = std::chrono::steady_clock::now();
  FigureReport f;
  f.python = python;
  const std::string script = (folder / "figures.py").string(), dir = folder.string();
  std::vector<char*> argv{const_cast<char*>(f.python.c_str()), const_cast<char*>(script.c_str()),
                          const_cast<char*>(dir.c_str()), nullptr};
  pid_t pid = 0;
  const int err = ::posix_spawnp(&pid, f.python.c_str(), nullptr, nullptr, argv.data(), environ);
  if (err != 0) {
    f.note = fmt::format("{} could not be run ({}); set EMPC_PYTHON to a Python 3 with matplotlib", f.python,
                         std::generic_category().message(err));
    return f;
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
    f.drawn = true;
  } else if (WIFEXITED(status) && WEXITSTATUS(status) == 3) {
    f.note = fmt::format("{} has no matplotlib/numpy (Debian: apt-get install python3-matplotlib)", f.python);
  } else if (WIFEXITED(status) && WEXITSTATUS(status) == 127) {
    f.note = fmt::format("{} could not be run; set EMPC_PYTHON to a Python 3 with matplotlib", f.python);
  } else {
    f.failed = true;
    f.note = WIFEXITED(status) ? fmt::format("figures.py failed with exit status {}", WEXITSTATUS(status))
                               : fmt::format("figures.py was killed by signal {}", WTERMSIG(status));
  }
  f.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return f;
}

}  // namespace empc::design

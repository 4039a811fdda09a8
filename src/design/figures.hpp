#pragma once
// Drawing the design's figures: FOLDER/figures.py run by a Python interpreter (internal to src/design).
#include <filesystem>
#include <string>

#include "empc/design/design.hpp"

namespace empc::design {

/// $EMPC_PYTHON, else Debian's /usr/bin/python3 (where python3-matplotlib lives), else python3 on the
/// PATH; `chosen` when it is not empty.
std::string python_interpreter(const std::string& chosen);

/// Runs `python FOLDER/figures.py FOLDER`. Exit status 3 from the script: matplotlib (or numpy) is
/// missing, reported as a note; another failure sets `failed`.
FigureReport draw_figures(const std::string& python, const std::filesystem::path& folder);

}  // namespace empc::design

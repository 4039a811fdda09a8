#pragma once
// Runs the built `empc` binary (EMPC_CLI) with stdin, stdout and stderr redirected to files in a
// per-process scratch folder, and returns the exit status and both outputs.
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <nlohmann/json.hpp>
#include <vector>

namespace empc::cli_test {

inline const std::string kFlexibleJoint = std::string(EMPC_SOURCE_DIR) + "/examples/flexible_joint.toml";

struct CliResult {
  int status = -1;  ///< exit status, or 128 + signal when the process was killed by a signal
  std::string out, err;
};

/// A scratch folder for this test process (created on first use, removed at exit).
inline const std::filesystem::path& scratch_dir() {
  static const std::filesystem::path dir = [] {
    std::string name = "empc_cli_tests_";
    name.append(std::to_string(::getpid()));
    auto d = std::filesystem::temp_directory_path() / name;
    std::filesystem::create_directories(d);
    static struct Cleanup {
      std::filesystem::path p;
      ~Cleanup() {
        std::error_code ec;
        std::filesystem::remove_all(p, ec);
      }
    } cleanup{d};
    return d;
  }();
  return dir;
}

inline std::string quote(const std::string& s) {
  std::string q(1, '\'');
  for (char c : s) {
    if (c == '\'') {
      q.append("'\\''");
    } else {
      q.push_back(c);
    }
  }
  q.push_back('\'');
  return q;
}

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline void write_text(const std::filesystem::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

/// `empc ARGS... < stdin_text`.
inline CliResult run_cli(const std::vector<std::string>& args, const std::string& stdin_text = "") {
  const auto dir = scratch_dir();
  const auto in = dir / "stdin.txt", out = dir / "stdout.txt", err = dir / "stderr.txt";
  write_text(in, stdin_text);
  std::string cmd = quote(EMPC_CLI);
  for (const auto& a : args) cmd.append(" ").append(quote(a));
  cmd.append(" <").append(quote(in.string())).append(" >").append(quote(out.string()));
  cmd.append(" 2>").append(quote(err.string()));
  const int raw = std::system(cmd.c_str());
  CliResult r;
  if (raw != -1 && WIFEXITED(raw)) r.status = WEXITSTATUS(raw);
  if (raw != -1 && WIFSIGNALED(raw)) r.status = 128 + WTERMSIG(raw);
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

/// A file of tests/data/bad/.
inline std::string bad_file(const std::string& name) {
  std::string path(EMPC_SOURCE_DIR);
  path.append("/tests/data/bad/").append(name);
  return path;
}

/// stdout parsed as JSON (a test failure, and null, when it is not).
inline nlohmann::json parse_json(const CliResult& r) {
  try {
    return nlohmann::json::parse(r.out);
  } catch (const std::exception& e) {
    ADD_FAILURE() << "stdout is not JSON: " << r.out << "\nstderr: " << r.err;
    return {};
  }
}

}  // namespace empc::cli_test

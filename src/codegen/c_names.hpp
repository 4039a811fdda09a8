#pragma once
// Names and files of generated C, shared by the law's and the observer's writers (internal).
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "empc/core/atomic_file.hpp"
#include "empc/core/error.hpp"

namespace empc::codegen::detail {

/// A C identifier of at most 40 characters that is no C99 keyword (a prefix of generated names).
inline bool is_c_identifier(const std::string& s) {
  static const std::array<const char*, 37> keywords = {
      "auto",     "break",  "case",     "char",   "const",  "continue", "default",   "do",     "double",  "else",
      "enum",     "extern", "float",    "for",    "goto",   "if",       "inline",    "int",    "long",    "register",
      "restrict", "return", "short",    "signed", "sizeof", "static",   "struct",    "switch", "typedef", "union",
      "unsigned", "void",   "volatile", "while",  "_Bool",  "_Complex", "_Imaginary"};
  if (s.empty() || s.size() > 40) return false;
  if (!(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
  return std::find(keywords.begin(), keywords.end(), s) == keywords.end();
}

/// The macro spelling of a prefix.
inline std::string upper_case(const std::string& s) {
  std::string u = s;
  for (char& c : u) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return u;
}

/// Writes each (name, text) into `folder` (created when missing), each atomically; returns the paths.
inline std::vector<std::string> write_files(const std::string& folder,
                                            const std::vector<std::pair<std::string, const std::string*>>& files) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (!fs::is_directory(folder))
    throw Error(fmt::format("{}: cannot create the folder: {}", folder, ec ? ec.message() : "not a folder"));
  std::vector<std::string> paths;
  for (const auto& [name, text] : files) {
    const std::string path = (fs::path(folder) / name).string();
    write_file_atomic(path, *text);
    paths.push_back(path);
  }
  return paths;
}

}  // namespace empc::codegen::detail

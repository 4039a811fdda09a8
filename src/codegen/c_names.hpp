#pragma once
// Names in generated C, shared by the law's and the observer's writers (internal).
#include <algorithm>
#include <array>
#include <cctype>
#include <string>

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

}  // namespace empc::codegen::detail

#include "codegen/c_template.hpp"

#include <fmt/format.h>

#include <cctype>
#include <vector>

#include "empc/core/error.hpp"

namespace empc::codegen {

namespace c_template_detail {

bool is_identifier_char(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

// The line without leading blanks.
std::string_view trimmed(std::string_view line) {
  std::size_t i = 0;
  while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
  return line.substr(i);
}

// Whether the directive `#if COND` holds; COND is NAME or !NAME of a feature.
bool condition_holds(std::string_view cond, const std::map<std::string, bool>& features) {
  const bool negated = !cond.empty() && cond.front() == '!';
  const std::string name(negated ? cond.substr(1) : cond);
  const auto it = features.find(name);
  if (it == features.end()) throw Error(fmt::format("C template: #if on '{}', which is no feature", name));
  return it->second != negated;
}

// The lines of the branches taken, without the directives.
std::string resolve_features(std::string_view body, const std::map<std::string, bool>& features) {
  struct Branch {
    bool outer_active, taken, in_else;
  };
  std::vector<Branch> open;
  bool active = true;
  std::string out;
  std::size_t pos = 0;
  while (pos < body.size()) {
    const std::size_t end = body.find('\n', pos);
    const std::size_t next = end == std::string_view::npos ? body.size() : end + 1;
    const std::string_view line = body.substr(pos, next - pos);
    std::string_view code = trimmed(line);
    while (!code.empty() && (code.back() == '\n' || code.back() == ' ')) code.remove_suffix(1);
    pos = next;
    if (code.substr(0, 4) == "#if ") {
      const bool holds = condition_holds(trimmed(code.substr(4)), features);
      open.push_back({active, holds, false});
      active = active && holds;
    } else if (code == "#else") {
      if (open.empty() || open.back().in_else) throw Error("C template: #else without #if");
      open.back().in_else = true;
      active = open.back().outer_active && !open.back().taken;
    } else if (code == "#endif") {
      if (open.empty()) throw Error("C template: #endif without #if");
      active = open.back().outer_active;
      open.pop_back();
    } else if (active) {
      out += line;
    }
  }
  if (!open.empty()) throw Error("C template: #if without #endif");
  return out;
}

// Identifiers replaced by their values or given the prefix.
std::string rename_identifiers(const std::string& text, const std::map<std::string, std::string>& values,
                               const std::string& prefix, const std::string& macro) {
  std::string out;
  std::size_t i = 0;
  while (i < text.size()) {
    if (!is_identifier_char(text[i])) {
      out += text[i++];
      continue;
    }
    std::size_t j = i;
    while (j < text.size() && is_identifier_char(text[j])) ++j;
    const std::string word = text.substr(i, j - i);
    i = j;
    if (const auto it = values.find(word); it != values.end())
      out += it->second;
    else if (word.compare(0, 5, "empc_") == 0)
      out += prefix + "_" + word.substr(5);
    else if (word.compare(0, 5, "EMPC_") == 0)
      out += macro + "_" + word.substr(5);
    else
      out += word;
  }
  return out;
}

}  // namespace c_template_detail

std::string specialise_c_template(std::string_view templ, const std::map<std::string, bool>& features,
                                  const std::map<std::string, std::string>& values, const std::string& prefix,
                                  const std::string& macro) {
  using namespace c_template_detail;
  std::size_t pos = 0;
  for (;;) {
    if (pos >= templ.size()) throw Error("C template: no preamble line (/* ---)");
    const std::size_t end = templ.find('\n', pos);
    const std::size_t next = end == std::string_view::npos ? templ.size() : end + 1;
    const bool marker = templ.substr(pos, 6) == "/* ---";
    pos = next;
    if (marker) break;
  }
  return rename_identifiers(resolve_features(templ.substr(pos), features), values, prefix, macro);
}

}  // namespace empc::codegen

#pragma once
// Reading a spec's TOML tables (spec.cpp): typed values with checks, every error an InputError naming
// the file, the dotted key and the reason; unknown keys rejected with a suggestion; `--set KEY=VALUE`
// overrides applied to the parsed document.
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "empc/core/types.hpp"

namespace empc::io::detail {

/// "a string", "an integer", ... : a node's kind as error messages name it.
std::string type_name(const toml::node& n);

/// One TOML table (null: an absent table, every key at its fallback) read as `prefix.key` of `file`.
class TableReader {
public:
  /// Throws InputError on a key not in `known` (naming the closest known one).
  TableReader(const toml::table* table, std::string prefix, const std::string& file,
              const std::vector<std::string>& known);

  bool has(const std::string& key) const { return table_ && table_->contains(key); }
  std::string full(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }
  [[noreturn]] void fail(const std::string& key, const std::string& reason) const;
  const toml::node* node(const std::string& key) const { return table_ ? table_->get(key) : nullptr; }
  /// A sub-table (null when absent).
  const toml::table* table(const std::string& key) const;

  double number_of(const toml::node& n, const std::string& key, bool allow_infinite) const;
  double number(const std::string& key, double fallback, bool allow_infinite = false) const;
  double required_number(const std::string& key) const;
  double positive(const std::string& key, double fallback) const;
  long integer(const std::string& key, long fallback, long lo, long hi) const;
  bool boolean(const std::string& key, bool fallback) const;
  /// A string, one of `allowed` when that is not empty.
  std::string string(const std::string& key, const std::string& fallback,
                     const std::vector<std::string>& allowed = {}) const;
  /// A vector of `size` entries (size < 0: any); a scalar broadcasts when `broadcast`. Empty when absent.
  Vector vector(const std::string& key, Index size, bool broadcast, bool allow_infinite) const;
  /// A rows x cols matrix (rows/cols < 0: any) given as an array of rows. When `square_shorthand`,
  /// a scalar s means s*I and a flat array its diagonal. Empty when absent.
  Matrix matrix(const std::string& key, Index rows, Index cols, bool square_shorthand) const;
  /// An array of `size` strings (size < 0: any). Empty when absent.
  std::vector<std::string> names(const std::string& key, Index size) const;

private:
  const toml::table* table_;
  std::string prefix_;
  const std::string& file_;
};

/// Applies one `--set KEY=VALUE` (a dotted key; the value as TOML, or as a string when it is not).
void apply_override(toml::table& root, const std::string& text, const std::string& file);

}  // namespace empc::io::detail

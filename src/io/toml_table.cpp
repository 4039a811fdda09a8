// The TOML table reader of specs (toml_table.hpp).
#include "io/toml_table.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "empc/core/error.hpp"
#include "empc/core/text.hpp"

namespace empc::io::detail {

std::string type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a number";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::array: return "an array";
    case toml::node_type::table: return "a table";
    default: return "a date or time";
  }
}

TableReader::TableReader(const toml::table* table, std::string prefix, const std::string& file,
                         const std::vector<std::string>& known)
    : table_(table), prefix_(std::move(prefix)), file_(file) {
  if (!table_) return;
  for (const auto& [k, v] : *table_) {
    const std::string key(k.str());
    if (std::find(known.begin(), known.end(), key) != known.end()) continue;
    const std::string hint = closest_match(key, known);
    throw InputError(file_, full(key),
                     hint.empty() ? "unknown key" : fmt::format("unknown key (did you mean '{}'?)", hint));
  }
}

void TableReader::fail(const std::string& key, const std::string& reason) const {
  throw InputError(file_, full(key), reason);
}

const toml::table* TableReader::table(const std::string& key) const {
  const toml::node* n = node(key);
  if (!n) return nullptr;
  if (!n->is_table()) fail(key, fmt::format("expected a table, got {}", type_name(*n)));
  return n->as_table();
}

double TableReader::number_of(const toml::node& n, const std::string& key, bool allow_infinite) const {
  double x;
  if (auto i = n.as_integer())
    x = static_cast<double>(i->get());
  else if (auto f = n.as_floating_point())
    x = f->get();
  else
    fail(key, fmt::format("expected a number, got {}", type_name(n)));
  if (std::isnan(x) || (!allow_infinite && std::isinf(x))) fail(key, fmt::format("must be finite, got {}", x));
  return x;
}

double TableReader::number(const std::string& key, double fallback, bool allow_infinite) const {
  const toml::node* n = node(key);
  return n ? number_of(*n, key, allow_infinite) : fallback;
}

double TableReader::required_number(const std::string& key) const {
  if (!has(key)) fail(key, "missing (a number is required)");
  return number(key, 0.0);
}

double TableReader::positive(const std::string& key, double fallback) const {
  const double x = number(key, fallback);
  if (!(x > 0)) fail(key, fmt::format("must be positive, got {}", x));
  return x;
}

long TableReader::integer(const std::string& key, long fallback, long lo, long hi) const {
  const toml::node* n = node(key);
  if (!n) return fallback;
  long v = 0;
  if (auto i = n->as_integer()) {
    v = static_cast<long>(i->get());
  } else if (auto f = n->as_floating_point(); f && std::floor(f->get()) == f->get() && std::abs(f->get()) < 1e15) {
    v = static_cast<long>(f->get());
  } else {
    fail(key, fmt::format("expected an integer, got {}", type_name(*n)));
  }
  if (v < lo || v > hi) fail(key, fmt::format("must be between {} and {}, got {}", lo, hi, v));
  return v;
}

bool TableReader::boolean(const std::string& key, bool fallback) const {
  const toml::node* n = node(key);
  if (!n) return fallback;
  if (auto b = n->as_boolean()) return b->get();
  fail(key, fmt::format("expected true or false, got {}", type_name(*n)));
}

std::string TableReader::string(const std::string& key, const std::string& fallback,
                                const std::vector<std::string>& allowed) const {
  const toml::node* n = node(key);
  if (!n) return fallback;
  auto s = n->as_string();
  if (!s) fail(key, fmt::format("expected a string, got {}", type_name(*n)));
  std::string v = s->get();
  if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), v) == allowed.end()) {
    const std::string hint = closest_match(v, allowed);
    fail(key, fmt::format("'{}' is not one of {}{}", v, fmt::join(allowed, ", "),
                          hint.empty() ? "" : fmt::format(" (did you mean '{}'?)", hint)));
  }
  return v;
}

Vector TableReader::vector(const std::string& key, Index size, bool broadcast, bool allow_infinite) const {
  const toml::node* n = node(key);
  if (!n) return {};
  if (!n->is_array()) {
    if (!broadcast || size < 0) fail(key, fmt::format("expected an array of numbers, got {}", type_name(*n)));
    return Vector::Constant(size, number_of(*n, key, allow_infinite));
  }
  const auto& a = *n->as_array();
  if (size >= 0 && static_cast<Index>(a.size()) != size)
    fail(key, fmt::format("expected {} entries, got {}", size, a.size()));
  Vector v(static_cast<Index>(a.size()));
  for (std::size_t i = 0; i < a.size(); ++i)
    v(static_cast<Index>(i)) = number_of(a[i], fmt::format("{}[{}]", key, i), allow_infinite);
  return v;
}

Matrix TableReader::matrix(const std::string& key, Index rows, Index cols, bool square_shorthand) const {
  const toml::node* n = node(key);
  if (!n) return {};
  if (square_shorthand && rows >= 0 && rows == cols) {
    if (!n->is_array()) return Matrix::Identity(rows, rows) * number_of(*n, key, false);
    const auto& a = *n->as_array();
    if (a.empty() || !a[0].is_array()) return vector(key, rows, false, false).asDiagonal();
  }
  if (!n->is_array()) fail(key, fmt::format("expected an array of rows, got {}", type_name(*n)));
  const auto& a = *n->as_array();
  if (rows >= 0 && static_cast<Index>(a.size()) != rows)
    fail(key, fmt::format("expected {} rows, got {}", rows, a.size()));
  Index c = cols;
  Matrix m;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const std::string rk = fmt::format("{}[{}]", key, i);
    const auto* row = a[i].as_array();
    if (!row) fail(rk, fmt::format("expected a row (an array of numbers), got {}", type_name(a[i])));
    if (c < 0) c = static_cast<Index>(row->size());
    if (static_cast<Index>(row->size()) != c) fail(rk, fmt::format("expected {} columns, got {}", c, row->size()));
    if (i == 0) m.resize(static_cast<Index>(a.size()), c);
    for (std::size_t j = 0; j < row->size(); ++j)
      m(static_cast<Index>(i), static_cast<Index>(j)) = number_of((*row)[j], fmt::format("{}[{}]", rk, j), false);
  }
  if (a.empty()) m.resize(0, std::max<Index>(cols, 0));
  return m;
}

std::vector<std::string> TableReader::names(const std::string& key, Index size) const {
  const toml::node* n = node(key);
  if (!n) return {};
  const auto* a = n->as_array();
  if (!a) fail(key, fmt::format("expected an array of strings, got {}", type_name(*n)));
  if (size >= 0 && static_cast<Index>(a->size()) != size)
    fail(key, fmt::format("expected {} names, got {}", size, a->size()));
  std::vector<std::string> out;
  for (std::size_t i = 0; i < a->size(); ++i) {
    auto s = (*a)[i].as_string();
    if (!s) fail(fmt::format("{}[{}]", key, i), "expected a string");
    out.push_back(s->get());
  }
  return out;
}

void apply_override(toml::table& root, const std::string& text, const std::string& file) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError(file, text, "--set expects KEY=VALUE (for example mpc.horizon=4)");
  std::string key = text.substr(0, eq);
  const std::string value = text.substr(eq + 1);
  key.erase(0, key.find_first_not_of(" \t"));
  key.erase(key.find_last_not_of(" \t") + 1);
  std::vector<std::string> parts;
  for (std::size_t start = 0;;) {
    const auto dot = key.find('.', start);
    parts.push_back(key.substr(start, dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  for (const auto& p : parts)
    if (p.empty()) throw InputError(file, key, "--set: empty part in the dotted key");
  toml::table holder;
  try {
    holder = toml::parse("v = " + value);
  } catch (const toml::parse_error&) {
    holder = toml::table{};
    holder.insert("v", value);  // not TOML: take the text as a string
  }
  toml::table* t = &root;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    toml::node* n = t->get(parts[i]);
    if (!n) {
      t->insert(parts[i], toml::table{});
      n = t->get(parts[i]);
    }
    if (!n->is_table()) throw InputError(file, key, fmt::format("--set: '{}' is not a table", parts[i]));
    t = n->as_table();
  }
  t->insert_or_assign(parts.back(), *holder.get("v"));
}

}  // namespace empc::io::detail

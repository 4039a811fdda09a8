// The JSON text format of solution files (version 1; docs/formats.md).
#include <fmt/format.h>

#include <array>
#include <cmath>
#include <iterator>
#include <limits>
#include <optional>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/json_util.hpp"
#include "empc/core/error.hpp"
#include "solution_formats.hpp"
#include "solution_metadata.hpp"

namespace empc::explicit_ {

namespace {

// The regions are the bulk of a file (hundreds of thousands on large problems, some KB each): their
// text is appended directly, in exactly the form nlohmann's dump gives (its own shortest-digits
// conversion; a non-finite number as null), without building a JSON tree per region: with the
// header put in front in place, a 419 MB file of 100 000 regions serializes in 3.1 s instead of 6.5 s.
void put_number(std::string& out, double x) {
  if (!std::isfinite(x)) {
    out += "null";
    return;
  }
  std::array<char, 64> buf;
  const char* end = nlohmann::detail::to_chars(buf.data(), buf.data() + buf.size(), x);
  out.append(buf.data(), static_cast<std::size_t>(end - buf.data()));
}

void put_vector(std::string& out, const Vector& v) {
  out += '[';
  for (Index i = 0; i < v.size(); ++i) {
    if (i > 0) out += ',';
    put_number(out, v(i));
  }
  out += ']';
}

void put_matrix(std::string& out, const Matrix& m) {
  out += '[';
  for (Index i = 0; i < m.rows(); ++i) {
    if (i > 0) out += ',';
    out += '[';
    for (Index j = 0; j < m.cols(); ++j) {
      if (j > 0) out += ',';
      put_number(out, m(i, j));
    }
    out += ']';
  }
  out += ']';
}

void put_integers(std::string& out, const std::vector<int>& v) {
  out += '[';
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i > 0) out += ',';
    fmt::format_to(std::back_inserter(out), "{}", v[i]);
  }
  out += ']';
}

void put_region(std::string& out, const mpqp::CriticalRegion& r) {
  out += R"({"active_set":)";
  put_integers(out, r.active_set);
  out += R"(,"E":)";
  put_matrix(out, r.E);
  out += R"(,"e":)";
  put_vector(out, r.e);
  out += R"(,"K":)";
  put_matrix(out, r.K);
  out += R"(,"k":)";
  put_vector(out, r.k);
  if (r.K_dual.size() > 0) {
    out += R"(,"K_dual":)";
    put_matrix(out, r.K_dual);
    out += R"(,"k_dual":)";
    put_vector(out, r.k_dual);
  }
  out += R"(,"center":)";
  put_vector(out, r.center);
  out += R"(,"radius":)";
  put_number(out, r.radius);
  out += R"(,"neighbours":)";
  put_integers(out, r.neighbours);
  out += '}';
}

// The ranges of n, m and p, streamed before the regions.
constexpr std::array<const char*, 3> kDimName{"n", "m", "p"};
constexpr std::array<long, 3> kDimLo{1, 0, 1}, kDimHi{kMaxVariables, kMaxConstraints, kMaxParameters};

// One element of "regions"; a neighbour is checked against the number of regions by the caller.
mpqp::CriticalRegion read_region(const nlohmann::json& j, const std::string& path, std::size_t i, long n, long m,
                                 long p) {
  const JsonReader rr(j, path, {"active_set", "E", "e", "K", "k", "K_dual", "k_dual", "center", "radius", "neighbours"},
                      fmt::format("regions[{}]", i));
  mpqp::CriticalRegion reg;
  reg.active_set = rr.integers("active_set", 0, m - 1);
  reg.E = rr.matrix("E", -1, p);
  reg.e = rr.vector("e", reg.E.rows(), false);
  reg.K = rr.matrix("K", n, p);
  reg.k = rr.vector("k", n, false);
  if (rr.has("K_dual")) {
    reg.K_dual = rr.matrix("K_dual", static_cast<Index>(reg.active_set.size()), p);
    reg.k_dual = rr.vector("k_dual", static_cast<Index>(reg.active_set.size()), false);
  }
  reg.center = rr.vector("center", p, false);
  reg.radius = rr.number("radius");
  reg.neighbours = rr.integers("neighbours", -1, std::numeric_limits<int>::max());
  if (static_cast<Index>(reg.neighbours.size()) != reg.E.rows())
    rr.fail("neighbours",
            fmt::format("expected {} entries (one per row of E), got {}", reg.E.rows(), reg.neighbours.size()));
  return reg;
}

}  // namespace

std::string serialize_solution_json(const SolutionFile& f) {
  const auto& s = f.solution;
  const nlohmann::ordered_json j = solution_metadata(f);
  // The regions are appended as text (put_region); the whole is the text of dumping one tree with
  // "regions" as its last key.
  std::string payload = j.dump();
  payload.pop_back();       // the closing brace
  std::size_t numbers = 0;  // a generous size estimate (pages not written to cost no memory)
  for (const auto& r : s.regions)
    numbers += static_cast<std::size_t>(r.E.size() + r.e.size() + r.K.size() + r.k.size() + r.K_dual.size() +
                                        r.k_dual.size() + r.center.size()) +
               r.active_set.size() + r.neighbours.size() + 1;
  payload.reserve(payload.size() + 26 * numbers + 128 * s.regions.size() + 320);  // 320: the header too
  payload += R"(,"regions":[)";
  for (std::size_t i = 0; i < s.regions.size(); ++i) {
    if (i > 0) payload += ',';
    put_region(payload, s.regions[i]);
  }
  payload += "]}";
  nlohmann::ordered_json header;
  header["format"] = "empc-solution";
  header["version"] = kSolutionJsonVersion;
  header["bytes"] = payload.size();
  header["checksum"] = fmt::format("fnv1a64:{:016x}", fnv1a64(payload));
  // In front of the payload, within the capacity reserved for it: no second buffer of its size.
  payload.insert(0, header.dump() + "\n");
  return payload;
}

SolutionFile parse_solution_json(std::string_view text, const std::string& path) {
  const auto nl = text.find('\n');
  if (nl == std::string_view::npos) throw InputError(path, "", "not an empc solution file (no header line)");
  nlohmann::json header;
  try {
    header = nlohmann::json::parse(text.substr(0, nl));
  } catch (const nlohmann::json::exception&) {
    throw InputError(path, "", "not an empc solution file (the header line is not JSON)");
  }
  if (!header.is_object() || !header.contains("format") || !header["format"].is_string() ||
      header["format"].get<std::string>() != "empc-solution")
    throw InputError(path, "format", "not an empc solution file");
  if (!header.contains("version") || !header["version"].is_number_integer())
    throw InputError(path, "version", "missing or not an integer");
  const long version = header["version"].get<long>();
  if (version != kSolutionJsonVersion)
    throw InputError(path, "version",
                     fmt::format("JSON format version {} is not supported (this empc reads JSON version {} and "
                                 "binary version {})",
                                 version, kSolutionJsonVersion, kSolutionBinaryVersion));
  if (!header.contains("bytes") || !header["bytes"].is_number_unsigned())
    throw InputError(path, "bytes", "missing or not a byte count");
  const std::string_view payload = text.substr(nl + 1);
  const auto bytes = header["bytes"].get<std::size_t>();
  if (payload.size() < bytes)
    throw InputError(path, "", fmt::format("truncated: {} of {} payload bytes", payload.size(), bytes));
  if (payload.size() > bytes)
    throw InputError(path, "", fmt::format("{} unexpected bytes after the payload", payload.size() - bytes));
  const std::string want =
      header.contains("checksum") && header["checksum"].is_string() ? header["checksum"].get<std::string>() : "";
  const std::string got = fmt::format("fnv1a64:{:016x}", fnv1a64(payload));
  if (want != got)
    throw InputError(path, "checksum", fmt::format("mismatch (file says {}, content is {}): corrupted", want, got));
  nlohmann::json j;
  // The regions are the bulk of a file. Each is converted as soon as the parser has read it and then
  // dropped from the JSON tree, so a large file never becomes a tree of all its regions. Converting
  // needs n, m and p, which a file written here gives before the regions; when they come later (or
  // are not valid) the regions stay in the tree and are converted after the other keys are checked.
  std::vector<mpqp::CriticalRegion> streamed;
  std::optional<std::array<long, 3>> dims;  // n, m, p as read before "regions"
  {
    std::array<long, 3> seen{0, -1, 0};
    std::string top_key;
    bool in_regions = false;
    int regions_arrays = 0;
    using Event = nlohmann::json::parse_event_t;
    const auto callback = [&](int depth, Event event, nlohmann::json& parsed) -> bool {
      if (depth == 1 && event == Event::key) {
        top_key = parsed.get<std::string>();
      } else if (depth == 1 && event == Event::value && !in_regions) {
        for (std::size_t d = 0; d < 3; ++d)  // a value out of range leaves the regions for later
          if (top_key == kDimName[d]) {
            const bool ok =
                parsed.is_number_integer() && parsed.get<long>() >= kDimLo[d] && parsed.get<long>() <= kDimHi[d];
            seen[d] = ok ? parsed.get<long>() : kDimLo[d] - 1;
          }
      } else if (depth == 1 && event == Event::array_start && top_key == "regions") {
        if (++regions_arrays > 1) throw InputError(path, "regions", "appears more than once");
        in_regions = true;
        if (seen[0] >= 1 && seen[1] >= 0 && seen[2] >= 1) dims = seen;
      } else if (depth == 1 && event == Event::array_end) {
        in_regions = false;
      } else if (in_regions && dims && depth == 2 &&
                 (event == Event::object_end || event == Event::array_end || event == Event::value)) {
        streamed.push_back(read_region(parsed, path, streamed.size(), (*dims)[0], (*dims)[1], (*dims)[2]));
        return false;  // read: not kept in the tree
      }
      return true;
    };
    try {
      j = nlohmann::json::parse(payload, callback);
    } catch (const nlohmann::json::exception&) {
      throw InputError(path, "", "payload is not valid JSON");
    }
  }
  SolutionFile f = read_solution_metadata(j, path, {"regions"});
  auto& s = f.solution;
  if (!j.contains("regions")) throw InputError(path, "regions", "missing");
  const auto& regions = j.at("regions");
  if (!regions.is_array()) throw InputError(path, "regions", "expected an array");
  if (dims && ((*dims)[0] != s.n || (*dims)[1] != s.m || (*dims)[2] != s.p))
    throw InputError(path, "regions", "n, m or p is given twice with different values");
  s.regions = std::move(streamed);
  for (std::size_t i = 0; i < regions.size(); ++i) s.regions.push_back(read_region(regions[i], path, i, s.n, s.m, s.p));
  check_region_references(f, path);
  return f;
}

}  // namespace empc::explicit_

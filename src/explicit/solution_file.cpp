#include "empc/explicit/solution_file.hpp"

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <iterator>
#include <limits>
#include <optional>
#include <tuple>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/json_util.hpp"
#include "empc/core/atomic_file.hpp"
#include "empc/core/error.hpp"

namespace empc::explicit_ {

std::uint64_t fnv1a64(std::string_view bytes) {
  std::uint64_t h = 14695981039346656037ULL;
  for (unsigned char c : bytes) h = (h ^ c) * 1099511628211ULL;
  return h;
}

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

// The ranges of n, m and p in a solution file.
constexpr std::array<const char*, 3> kDimName{"n", "m", "p"};
constexpr std::array<long, 3> kDimLo{1, 0, 1}, kDimHi{1L << 20, 1L << 24, 1L << 20};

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

std::string serialize_solution(const SolutionFile& f) {
  const auto& s = f.solution;
  nlohmann::ordered_json j;
  j["kind"] = f.kind;
  j["source"] = f.source;
  j["name"] = f.name;
  j["status"] = std::string(mpqp::to_string(s.status));
  j["n"] = s.n;
  j["m"] = s.m;
  j["p"] = s.p;
  j["n_output"] = f.n_output;
  j["output_names"] = f.output_names;
  j["parameter_names"] = s.parameter_names;
  j["theta_lb"] = to_json(s.theta_lb);
  j["theta_ub"] = to_json(s.theta_ub);
  j["theta_A"] = to_json(s.theta_A);
  j["theta_b"] = to_json(s.theta_b);
  j["layout"] = {{"x_offset", f.layout.x_offset},           {"nx", f.layout.nx},
                 {"u_prev_offset", f.layout.u_prev_offset}, {"nu_prev", f.layout.nu_prev},
                 {"r_offset", f.layout.r_offset},           {"nr", f.layout.nr}};
  if (f.layout.nd > 0) {
    j["layout"]["d_offset"] = f.layout.d_offset;
    j["layout"]["nd"] = f.layout.nd;
  }
  j["u_min"] = to_json(f.u_min);
  j["u_max"] = to_json(f.u_max);
  if (f.du_min.size() > 0) j["du_min"] = to_json(f.du_min);
  if (f.du_max.size() > 0) j["du_max"] = to_json(f.du_max);
  j["dt"] = f.dt;
  if (!f.observer.empty())
    j["observer"] = {{"nx", f.observer.nx},        {"nd", f.observer.nd},        {"A", to_json(f.observer.A)},
                     {"B", to_json(f.observer.B)}, {"C", to_json(f.observer.C)}, {"L", to_json(f.observer.L)}};
  if (!f.problem.empty()) {
    nlohmann::ordered_json pr = nlohmann::ordered_json::object();
    for (const auto& part : f.problem) pr[part.key] = part.hash;
    j["problem"] = pr;
  }
  const auto& d = s.diagnostics;
  j["diagnostics"] = {{"regions", d.regions},
                      {"active_sets_tried", d.active_sets_tried},
                      {"active_sets_accepted", d.active_sets_accepted},
                      {"lower_dimensional", d.lower_dimensional},
                      {"licq_violations", d.licq_violations},
                      {"weakly_active", d.weakly_active},
                      {"equivalent_bases", d.equivalent_bases},
                      {"non_finite_laws", d.non_finite_laws},
                      {"lps_solved", d.lps_solved},
                      {"ldps_solved", d.ldps_solved},
                      {"seconds", d.seconds}};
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
  header["version"] = kSolutionFormatVersion;
  header["bytes"] = payload.size();
  header["checksum"] = fmt::format("fnv1a64:{:016x}", fnv1a64(payload));
  // In front of the payload, within the capacity reserved for it: no second buffer of its size.
  payload.insert(0, header.dump() + "\n");
  return payload;
}

SolutionFile parse_solution(std::string_view text, const std::string& path) {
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
  if (version != kSolutionFormatVersion)
    throw InputError(path, "version",
                     fmt::format("format version {} is not supported (this empc reads version {})", version,
                                 kSolutionFormatVersion));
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
  const JsonReader r(j, path, {"kind",        "source",   "name",         "status",          "n",        "m",
                               "p",           "n_output", "output_names", "parameter_names", "theta_lb", "theta_ub",
                               "theta_A",     "theta_b",  "layout",       "u_min",           "u_max",    "dt",
                               "diagnostics", "regions",  "du_min",       "du_max",          "problem",  "observer"});
  SolutionFile f;
  f.kind = r.string("kind", "");
  if (f.kind != "mpc" && f.kind != "mpqp") r.fail("kind", "must be \"mpc\" or \"mpqp\"");
  f.source = r.string("source", "");
  f.name = r.string("name", "");
  auto& s = f.solution;
  const std::string status = r.string("status", "");
  bool known = false;
  for (auto st : {mpqp::MpqpStatus::solved, mpqp::MpqpStatus::time_limit, mpqp::MpqpStatus::region_limit,
                  mpqp::MpqpStatus::no_feasible_parameter, mpqp::MpqpStatus::numerical_error})
    if (status == mpqp::to_string(st)) s.status = st, known = true;
  if (!known) r.fail("status", fmt::format("unknown status '{}'", status));
  s.n = r.integer("n", kDimLo[0], kDimHi[0]);
  s.m = r.integer("m", kDimLo[1], kDimHi[1]);
  s.p = r.integer("p", kDimLo[2], kDimHi[2]);
  f.n_output = r.integer("n_output", 1, s.n);
  f.output_names = r.strings("output_names", -1);
  s.parameter_names = r.strings("parameter_names", s.p);
  s.theta_lb = r.vector("theta_lb", s.p, true, -std::numeric_limits<double>::infinity());
  s.theta_ub = r.vector("theta_ub", s.p, true, std::numeric_limits<double>::infinity());
  s.theta_A = r.matrix("theta_A", -1, s.p);
  if (s.theta_A.cols() != s.p) s.theta_A.resize(0, s.p);
  s.theta_b = r.vector("theta_b", s.theta_A.rows(), false);
  const JsonReader lay(r.at("layout"), path,
                       {"x_offset", "nx", "u_prev_offset", "nu_prev", "r_offset", "nr", "d_offset", "nd"}, "layout");
  f.layout.x_offset = lay.integer("x_offset", 0, s.p);
  f.layout.nx = lay.integer("nx", 0, s.p);
  f.layout.u_prev_offset = lay.integer("u_prev_offset", -1, s.p);
  f.layout.nu_prev = lay.integer("nu_prev", 0, s.p);
  f.layout.r_offset = lay.integer("r_offset", -1, s.p);
  f.layout.nr = lay.integer("nr", 0, s.p);
  if (lay.has("nd")) {
    f.layout.nd = lay.integer("nd", 0, s.p);
    f.layout.d_offset = lay.integer("d_offset", -1, s.p);
  }
  const auto in_range = [&](Index offset, Index count) { return offset >= 0 && offset + count <= s.p; };
  if (!in_range(f.layout.x_offset, f.layout.nx) ||
      (f.layout.nu_prev > 0 && !in_range(f.layout.u_prev_offset, f.layout.nu_prev)) ||
      (f.layout.nr > 0 && !in_range(f.layout.r_offset, f.layout.nr)) ||
      (f.layout.nd > 0 && !in_range(f.layout.d_offset, f.layout.nd)))
    r.fail("layout", fmt::format("a part lies outside the {} parameters", s.p));
  if (f.kind == "mpc" && f.layout.size() != s.p)
    r.fail("layout", fmt::format("x, u_prev, r and d make {} parameters, but p is {}", f.layout.size(), s.p));
  if (r.has("observer")) {
    const JsonReader ob(r.at("observer"), path, {"nx", "nd", "A", "B", "C", "L"}, "observer");
    auto& o = f.observer;
    o.nx = ob.integer("nx", 1, s.p);
    o.nd = ob.integer("nd", 1, s.p);
    const Index na = o.nx + o.nd;
    o.A = ob.matrix("A", na, na);
    o.B = ob.matrix("B", na, f.n_output);
    o.C = ob.matrix("C", -1, na);
    o.L = ob.matrix("L", na, o.C.rows());
    if (o.nx != f.layout.nx || o.nd != f.layout.nd)
      r.fail("observer", fmt::format("estimates {} states and {} disturbances, the layout has {} and {}", o.nx, o.nd,
                                     f.layout.nx, f.layout.nd));
    try {
      o.validate();
    } catch (const Error& e) {
      r.fail("observer", e.what());
    }
  } else if (f.kind == "mpc" && f.layout.nd > 0) {
    r.fail("observer", "missing: the layout has a disturbance, and its estimate needs the observer");
  }
  f.u_min = r.vector("u_min", -1, true, -std::numeric_limits<double>::infinity());
  f.u_max = r.vector("u_max", -1, true, std::numeric_limits<double>::infinity());
  if (f.u_min.size() != 0 && f.u_min.size() != f.n_output)
    r.fail("u_min", fmt::format("expected {} entries (or none), got {}", f.n_output, f.u_min.size()));
  if (f.u_max.size() != 0 && f.u_max.size() != f.n_output)
    r.fail("u_max", fmt::format("expected {} entries (or none), got {}", f.n_output, f.u_max.size()));
  for (auto [key, v, missing] :
       {std::tuple{"du_min", &f.du_min, -INFINITY}, std::tuple{"du_max", &f.du_max, INFINITY}}) {
    if (!r.has(key)) continue;
    *v = r.vector(key, -1, true, missing);
    if (v->size() != f.layout.nu_prev)
      r.fail(key, fmt::format("expected {} entries (one per entry of u_prev), got {}", f.layout.nu_prev, v->size()));
  }
  f.dt = r.number("dt");
  if (r.has("problem")) {
    const auto& pr = r.at("problem");
    if (!pr.is_object()) r.fail("problem", "expected an object of hashes");
    for (const auto& [key, value] : pr.items()) {
      if (!value.is_string()) r.fail("problem", fmt::format("'{}': expected a hash string", key));
      f.problem.push_back({key, value.get<std::string>()});
    }
  }
  const JsonReader dg(r.at("diagnostics"), path,
                      {"regions", "active_sets_tried", "active_sets_accepted", "lower_dimensional", "licq_violations",
                       "weakly_active", "equivalent_bases", "non_finite_laws", "lps_solved", "ldps_solved", "seconds"},
                      "diagnostics");
  auto& d = s.diagnostics;
  d.regions = dg.integer("regions", 0, 1L << 40);
  d.active_sets_tried = dg.integer("active_sets_tried", 0, 1L << 50);
  d.active_sets_accepted = dg.integer("active_sets_accepted", 0, 1L << 50);
  d.lower_dimensional = dg.integer("lower_dimensional", 0, 1L << 50);
  d.licq_violations = dg.integer("licq_violations", 0, 1L << 50);
  d.weakly_active = dg.integer("weakly_active", 0, 1L << 50);
  if (dg.has("equivalent_bases")) d.equivalent_bases = dg.integer("equivalent_bases", 0, 1L << 50);
  if (dg.has("non_finite_laws")) d.non_finite_laws = dg.integer("non_finite_laws", 0, 1L << 50);
  d.lps_solved = dg.integer("lps_solved", 0, 1L << 50);
  d.ldps_solved = dg.integer("ldps_solved", 0, 1L << 50);
  d.seconds = dg.number("seconds");
  const auto& regions = r.at("regions");
  if (!regions.is_array()) r.fail("regions", "expected an array");
  if (dims && ((*dims)[0] != s.n || (*dims)[1] != s.m || (*dims)[2] != s.p))
    r.fail("regions", "n, m or p is given twice with different values");
  s.regions = std::move(streamed);
  for (std::size_t i = 0; i < regions.size(); ++i) s.regions.push_back(read_region(regions[i], path, i, s.n, s.m, s.p));
  const long last = static_cast<long>(s.regions.size()) - 1;
  for (std::size_t i = 0; i < s.regions.size(); ++i) {
    const auto& nb = s.regions[i].neighbours;
    for (std::size_t q = 0; q < nb.size(); ++q)
      if (nb[q] > last)
        throw InputError(path, fmt::format("regions[{}].neighbours[{}]", i, q),
                         fmt::format("must be between -1 and {}", last));
  }
  if (static_cast<long>(s.regions.size()) != d.regions)
    r.fail("regions", fmt::format("{} regions, but diagnostics.regions says {}", s.regions.size(), d.regions));
  return f;
}

void save_solution(const std::string& path, const SolutionFile& file) {
  write_file_atomic(path, serialize_solution(file));
}

SolutionFile load_solution(const std::string& path) { return parse_solution(read_file(path), path); }

namespace {

void install_limits(const Vector& u_min, const Vector& u_max, const Vector& du_min, const Vector& du_max,
                    const mpc::ParameterLayout& L, ExplicitController& law) {
  const Index q = law.n_output();
  if (u_min.size() == q && u_max.size() == q) law.set_output_bounds(u_min, u_max);
  std::vector<OutputLimit> limits;
  if (L.nu_prev == q && L.u_prev_offset >= 0) {
    for (Index i = 0; i < q; ++i) {
      Vector a = Vector::Zero(law.n_parameter());
      a(L.u_prev_offset + i) = 1.0;
      if (du_max.size() == q && std::isfinite(du_max(i))) limits.push_back({i, a, du_max(i), true});
      if (du_min.size() == q && std::isfinite(du_min(i))) limits.push_back({i, a, du_min(i), false});
    }
  }
  law.set_output_limits(std::move(limits));
}

}  // namespace

void install_mpc_limits(const SolutionFile& file, ExplicitController& law) {
  if (file.kind != "mpc") return;
  install_limits(file.u_min, file.u_max, file.du_min, file.du_max, file.layout, law);
}

void install_mpc_limits(const mpc::MpcProblem& problem, const mpc::ParameterLayout& layout, ExplicitController& law) {
  install_limits(problem.u_min, problem.u_max, problem.du_min, problem.du_max, layout, law);
}

}  // namespace empc::explicit_

#include "empc/mpc/fingerprint.hpp"

#include <fmt/format.h>

#include <cstdint>
#include <cstring>
#include <type_traits>

namespace empc::mpc {
namespace {

// FNV-1a over bytes, fed piece by piece.
class Hash {
public:
  void bytes(const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) h_ = (h_ ^ p[i]) * 0x100000001B3ULL;
  }
  void integer(long v) { bytes(&v, sizeof v); }
  void real(double v) {
    if (v == 0.0) v = 0.0;  // (-0 and +0 alike)
    bytes(&v, sizeof v);
  }
  void matrix(const Matrix& m) {
    integer(m.rows());
    integer(m.cols());
    for (Index j = 0; j < m.cols(); ++j)
      for (Index i = 0; i < m.rows(); ++i) real(m(i, j));
  }
  void vector(const Vector& v) {
    integer(v.size());
    for (Index i = 0; i < v.size(); ++i) real(v(i));
  }
  std::string text() const { return fmt::format("fnv1a64:{:016x}", h_); }

private:
  std::uint64_t h_ = 0xCBF29CE484222325ULL;
};

}  // namespace

std::vector<FingerprintPart> fingerprint(const ParametricQp& qp) {
  std::vector<FingerprintPart> out;
  const auto part = [&](const char* key, const auto& value) {
    Hash h;
    if constexpr (std::is_same_v<std::decay_t<decltype(value)>, Matrix>)
      h.matrix(value);
    else
      h.vector(value);
    out.push_back({key, h.text()});
  };
  part("qp.H", qp.H);
  part("qp.f", qp.f);
  part("qp.F", qp.F);
  part("qp.A", qp.A);
  part("qp.b", qp.b);
  part("qp.B", qp.B);
  part("qp.theta_lb", qp.theta_lb);
  part("qp.theta_ub", qp.theta_ub);
  part("qp.theta_A", qp.theta_A);
  part("qp.theta_b", qp.theta_b);
  return out;
}

std::vector<FingerprintPart> fingerprint(const MpcProblem& p) {
  std::vector<FingerprintPart> out;
  auto part = [&](const char* key, auto&& feed) {
    Hash h;
    feed(h);
    out.push_back({key, h.text()});
  };
  part("model.A", [&](Hash& h) { h.matrix(p.model.A); });
  part("model.B", [&](Hash& h) { h.matrix(p.model.B); });
  part("model.C", [&](Hash& h) { h.matrix(p.model.C); });
  part("model.D", [&](Hash& h) { h.matrix(p.model.D); });
  part("model.dt", [&](Hash& h) { h.real(p.model.dt); });
  part("mpc.horizon", [&](Hash& h) { h.integer(p.horizon); });
  part("mpc.Q", [&](Hash& h) { h.matrix(p.Q); });
  part("mpc.R", [&](Hash& h) { h.matrix(p.R); });
  part("mpc.terminal", [&](Hash& h) { h.matrix(p.P); });
  part("mpc.track", [&](Hash& h) {
    h.integer(static_cast<long>(p.tracked_outputs.size()));
    for (int i : p.tracked_outputs) h.integer(i);
  });
  if (p.terminal_set != "none")  // (absent from files of problems without one)
    part("mpc.terminal_set", [&](Hash& h) { h.bytes(p.terminal_set.data(), p.terminal_set.size()); });
  if (p.disturbance != "none")  // (likewise)
    part("mpc.disturbance", [&](Hash& h) {
      h.bytes(p.disturbance.data(), p.disturbance.size());
      h.vector(p.d_lb);
      h.vector(p.d_ub);
    });
  part("mpc.u_min", [&](Hash& h) { h.vector(p.u_min); });
  part("mpc.u_max", [&](Hash& h) { h.vector(p.u_max); });
  part("mpc.du_min", [&](Hash& h) { h.vector(p.du_min); });
  part("mpc.du_max", [&](Hash& h) { h.vector(p.du_max); });
  part("mpc.x_min", [&](Hash& h) { h.vector(p.x_min); });
  part("mpc.x_max", [&](Hash& h) { h.vector(p.x_max); });
  part("mpc.y_min", [&](Hash& h) { h.vector(p.y_min); });
  part("mpc.y_max", [&](Hash& h) { h.vector(p.y_max); });
  part("mpc.soft", [&](Hash& h) {
    h.integer(p.soft_states);
    h.integer(p.soft_outputs);
    h.real(p.soft_quadratic_weight);
    h.real(p.soft_linear_weight);
  });
  part("mpc.move_blocks", [&](Hash& h) {
    h.integer(static_cast<long>(p.move_blocks.size()));
    for (int b : p.move_blocks) h.integer(b);
  });
  part("mpc.region", [&](Hash& h) {
    for (const Vector* v : {&p.x_lb, &p.x_ub, &p.u_prev_lb, &p.u_prev_ub, &p.r_lb, &p.r_ub}) h.vector(*v);
  });
  return out;
}

std::string first_difference(const std::vector<FingerprintPart>& recorded,
                             const std::vector<FingerprintPart>& current) {
  for (const auto& c : current) {
    bool same = false;
    for (const auto& r : recorded)
      if (r.key == c.key) {
        same = r.hash == c.hash;
        break;
      }
    if (!same) return c.key;
  }
  for (const auto& r : recorded) {  // a part the current problem does not have (e.g. a terminal set)
    bool found = false;
    for (const auto& c : current) found = found || c.key == r.key;
    if (!found) return r.key;
  }
  return "";
}

}  // namespace empc::mpc

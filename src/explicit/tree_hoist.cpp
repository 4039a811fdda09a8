// Hoisting shared boundary checks above the law leaves that make them (tree_hoist.hpp): bottom-up,
// the checks that every law leaf below each node makes; top-down, the tree again with those checks
// tested once, each as a node whose failing side is the outside leaf, above the highest node that
// shares them, and removed from the leaves below.
#include "explicit/tree_hoist.hpp"

#include <algorithm>
#include <iterator>
#include <utility>
#include <vector>

namespace empc::explicit_::detail {
namespace {

// A test above fewer law leaves than this stores more than the checks it replaces.
constexpr int kMinHoistLeaves = 3;

class Hoister {
public:
  Hoister(const SearchTree& t, double tol)
      : t_(t), tol_(tol), plane_of_code_(2 * static_cast<std::size_t>(t.hyperplanes.rows()), -1) {}

  SearchTree run(HoistCounts& counts) {
    find_shared_checks();
    out_.p = t_.p;
    out_.leaf_regions = t_.leaf_regions;
    out_.leaf_law = t_.leaf_law;
    out_.leaf_checks = t_.leaf_checks;
    out_.leaf_lattice = t_.leaf_lattice;
    out_.leaf_lattice_terms = t_.leaf_lattice_terms;
    out_.single_leaf = t_.single_leaf;
    emit(0, {});
    store_hyperplanes();
    counts = counts_;
    return std::move(out_);
  }

private:
  // Bottom-up: common_[i], the sorted checks made by every law leaf below node i; any_[i] when no
  // leaf below constrains the choice (only outside leaves: they answer "outside" whatever is tested
  // first); law_leaves_[i], the law leaves below it.
  void find_shared_checks() {
    const auto nodes = static_cast<std::size_t>(t_.n_nodes());
    common_.assign(nodes, {});
    any_.assign(nodes, 0);
    law_leaves_.assign(nodes, 0);
    std::vector<int> a, b;
    for (std::size_t i = nodes; i-- > 0;) {
      for (int c : {t_.node_true[i], t_.node_false[i]})
        law_leaves_[i] += c >= 0 ? law_leaves_[static_cast<std::size_t>(c)] : t_.is_law_leaf(-(c + 1)) ? 1 : 0;
      bool fa = false, fb = false;
      child_checks(t_.node_true[i], a, fa);
      child_checks(t_.node_false[i], b, fb);
      if (fa && fb) {
        any_[i] = 1;
      } else if (fa) {
        common_[i] = b;
      } else if (fb) {
        common_[i] = a;
      } else {
        std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(common_[i]));
      }
    }
  }

  // The checks shared below child c (sorted), `free` when it constrains nothing.
  void child_checks(int c, std::vector<int>& out, bool& free) const {
    free = false;
    out.clear();
    if (c >= 0) {
      free = any_[static_cast<std::size_t>(c)] != 0;
      out = common_[static_cast<std::size_t>(c)];
      return;
    }
    const auto lu = static_cast<std::size_t>(-(c + 1));
    if (t_.is_law_leaf(static_cast<Index>(lu))) {
      out = t_.leaf_checks[lu];
      std::sort(out.begin(), out.end());
      out.erase(std::unique(out.begin(), out.end()), out.end());
    } else {
      free = t_.leaf_regions[lu].empty();  // an outside leaf; a region leaf checks its regions
    }
  }

  // Emits the subtree of old child c with the checks in `done` (sorted) already tested above.
  int emit(int c, const std::vector<int>& done) {
    if (c < 0) {
      const auto lu = static_cast<std::size_t>(-(c + 1));
      if (t_.is_law_leaf(static_cast<Index>(lu)) && !done.empty()) remove_done(out_.leaf_checks[lu], done);
      return c;
    }
    const auto cu = static_cast<std::size_t>(c);
    std::vector<int> add;
    if (!any_[cu] && law_leaves_[cu] >= kMinHoistLeaves)
      std::set_difference(common_[cu].begin(), common_[cu].end(), done.begin(), done.end(), std::back_inserter(add));
    int first = -1, prev = -1;
    for (int code : add) {
      const int n = add_node(plane_for(code));
      out_.node_false[static_cast<std::size_t>(n)] = outside_leaf();
      if (prev >= 0) out_.node_true[static_cast<std::size_t>(prev)] = n;
      if (first < 0) first = n;
      prev = n;
      ++counts_.tests;
    }
    const int m = add_node(t_.node_hyperplane[cu]);
    if (prev >= 0) out_.node_true[static_cast<std::size_t>(prev)] = m;
    std::vector<int> below;
    std::set_union(done.begin(), done.end(), add.begin(), add.end(), std::back_inserter(below));
    const int tc = emit(t_.node_true[cu], below);
    out_.node_true[static_cast<std::size_t>(m)] = tc;
    const int fc = emit(t_.node_false[cu], below);
    out_.node_false[static_cast<std::size_t>(m)] = fc;
    return first >= 0 ? first : m;
  }

  void remove_done(std::vector<int>& checks, const std::vector<int>& done) {
    const std::size_t before = checks.size();
    checks.erase(std::remove_if(checks.begin(), checks.end(),
                                [&](int code) { return std::binary_search(done.begin(), done.end(), code); }),
                 checks.end());
    counts_.checks_removed += static_cast<long>(before - checks.size());
  }

  // The hyperplane that tests check `code` with the leaf tolerance, added on first use.
  int plane_for(int code) {
    int& id = plane_of_code_[static_cast<std::size_t>(code)];
    if (id < 0) {
      const Index h = code >> 1;
      const double off = t_.offsets(h);
      if (code & 1) {
        extra_.emplace_back(-t_.hyperplanes.row(h).transpose(), -(off - tol_));
      } else {
        extra_.emplace_back(t_.hyperplanes.row(h).transpose(), off + tol_);
      }
      id = static_cast<int>(t_.hyperplanes.rows()) + static_cast<int>(extra_.size()) - 1;
    }
    return id;
  }

  int add_node(int plane) {
    out_.node_hyperplane.push_back(plane);
    out_.node_true.push_back(0);
    out_.node_false.push_back(0);
    return static_cast<int>(out_.node_hyperplane.size()) - 1;
  }

  // One outside leaf serves every hoisted test.
  int outside_leaf() {
    if (outside_ == 0) {
      out_.leaf_regions.emplace_back();
      out_.leaf_law.push_back(-1);
      out_.leaf_checks.emplace_back();
      if (!out_.leaf_lattice.empty()) {
        out_.leaf_lattice.emplace_back();
        out_.leaf_lattice_terms.emplace_back();
      }
      outside_ = -static_cast<int>(out_.leaf_regions.size());
    }
    return outside_;
  }

  // The old hyperplanes, then those of the hoisted checks.
  void store_hyperplanes() {
    const Index h0 = t_.hyperplanes.rows();
    out_.hyperplanes.resize(h0 + static_cast<Index>(extra_.size()), t_.p);
    out_.offsets.resize(h0 + static_cast<Index>(extra_.size()));
    out_.hyperplanes.topRows(h0) = t_.hyperplanes;
    out_.offsets.head(h0) = t_.offsets;
    for (std::size_t k = 0; k < extra_.size(); ++k) {
      out_.hyperplanes.row(h0 + static_cast<Index>(k)) = extra_[k].first.transpose();
      out_.offsets(h0 + static_cast<Index>(k)) = extra_[k].second;
    }
  }

  const SearchTree& t_;
  double tol_;
  std::vector<std::vector<int>> common_;
  std::vector<char> any_;
  std::vector<int> law_leaves_;
  std::vector<int> plane_of_code_;                // check code -> its hyperplane in out_, or -1
  std::vector<std::pair<Vector, double>> extra_;  // hyperplanes of the hoisted checks
  int outside_ = 0;                               // the outside leaf's code, 0 before it exists
  SearchTree out_;
  HoistCounts counts_;
};

}  // namespace

HoistCounts hoist_checks(SearchTree& tree, double tol) {
  HoistCounts counts;
  if (tree.n_nodes() == 0) return counts;
  SearchTree out = Hoister(tree, tol).run(counts);
  tree = std::move(out);
  return counts;
}

}  // namespace empc::explicit_::detail

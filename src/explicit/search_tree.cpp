// The search tree's own members (its one validity check, SearchTree::fault, its lattice fields' check
// and the tests on the path to each node), its settings' check, and the entry points build_search_tree
// and install_search_tree. The builder is detail::Builder (tree_builder.hpp), which lists the files of
// its steps.
#include <cmath>

#include <fmt/format.h>

#include "empc/core/error.hpp"
#include "empc/explicit/explicit_controller.hpp"
#include "explicit/tree_builder.hpp"

namespace empc::explicit_ {

std::string SearchTree::lattice_fault(Index n_regions, Index n_output) const {
  if (!leaf_lattice.empty() && static_cast<Index>(leaf_lattice.size()) != n_leaves())
    return "leaf_lattice must be empty or have one entry per leaf";
  if (leaf_lattice_terms.size() != leaf_lattice.size())
    return "leaf_lattice_terms must have one entry per leaf_lattice entry";
  for (std::size_t lu = 0; lu < leaf_lattice.size(); ++lu) {
    const auto& lat = leaf_lattice[lu];
    const auto& terms = leaf_lattice_terms[lu];
    if (lat.empty()) {
      if (!terms.empty()) return fmt::format("leaf {}: lattice terms without lattice laws", lu);
      continue;
    }
    if (n_output != 1) return "lattice leaves need a law with one output";
    if (!is_law_leaf(static_cast<Index>(lu)) || lat.size() < 2 ||
        lat.size() > static_cast<std::size_t>(kMaxLatticeLaws) || lat.front() != leaf_law[lu])
      return fmt::format("leaf {}: a lattice leaf is a law leaf listing 2 to {} law regions, its own first", lu,
                         kMaxLatticeLaws);
    for (int r : lat)
      if (r < 0 || r >= n_regions)
        return fmt::format("leaf {}: lattice law region {}, the controller has {}", lu, r, n_regions);
    if (terms.empty()) return fmt::format("leaf {}: a lattice leaf without terms", lu);
    for (unsigned m : terms)
      if (m == 0 || (m >> lat.size()) != 0)
        return fmt::format("leaf {}: lattice term {} names laws the leaf does not have", lu, m);
  }
  return {};
}

std::vector<int> SearchTree::node_depths() const {
  std::vector<int> depth(node_hyperplane.size(), 1);
  for (std::size_t i = 0; i < depth.size(); ++i)
    for (int c : {node_true[i], node_false[i]})
      if (c >= 0) depth[static_cast<std::size_t>(c)] = depth[i] + 1;
  return depth;
}

void TreeSettings::validate() const {
  require(max_depth >= 0, "build_search_tree: max_depth must be >= 0");
  require(max_candidates >= 1, "build_search_tree: max_candidates must be >= 1");
  require(shortlist >= 1, "build_search_tree: shortlist must be >= 1");
  require(tolerance >= 0, "build_search_tree: tolerance must be >= 0");
  require(balance >= 0 && std::isfinite(balance), "build_search_tree: balance must be >= 0");
  require(max_path_tests >= 0, "build_search_tree: max_path_tests must be >= 0");
  require(time_limit >= 0 && std::isfinite(time_limit), "build_search_tree: time_limit must be >= 0 (0: none)");
  require(max_nodes >= 0, "build_search_tree: max_nodes must be >= 0 (0: none)");
  require(threads >= 0, "build_search_tree: threads must be >= 0 (0: one per hardware thread)");
  require(lattice_path_tests >= 0, "build_search_tree: lattice_path_tests must be >= 0");
  require(max_lattice_laws >= 1 && max_lattice_laws <= SearchTree::kMaxLatticeLaws,
          fmt::format("build_search_tree: max_lattice_laws must be between 1 and {}", SearchTree::kMaxLatticeLaws));
}

SearchTree build_search_tree(const ExplicitController& law, const TreeSettings& settings, TreeReport* report) {
  settings.validate();
  require(law.n_parameter() >= 1, "build_search_tree: the controller is empty");
  if (settings.leaf_check == LeafCheck::boundary)
    require(law.complete(), "build_search_tree: boundary leaf checks need a complete controller");
  return detail::Builder(law, settings).run(report);
}

void install_search_tree(ExplicitController& law, const TreeSettings& settings, TreeReport* report) {
  law.set_search_tree(build_search_tree(law, settings, report));
}

std::string SearchTree::fault(Index n_parameter, Index n_regions, Index n_output) const {
  if (p != n_parameter) return fmt::format("the tree has {} parameters, the controller {}", p, n_parameter);
  const Index h = hyperplanes.rows();
  if (hyperplanes.cols() != p && h > 0)
    return fmt::format("hyperplanes: expected {} columns, got {}", p, hyperplanes.cols());
  if (offsets.size() != h) return fmt::format("offsets: expected {} entries, got {}", h, offsets.size());
  const Index nodes = n_nodes(), leaves = n_leaves();
  if (static_cast<Index>(node_true.size()) != nodes || static_cast<Index>(node_false.size()) != nodes)
    return "node_hyperplane, node_true and node_false must have one entry per node";
  if (leaves < 1) return "the tree has no leaf";
  if (nodes == 0 && !(single_leaf >= 0 && single_leaf < leaves))
    return fmt::format("a tree without internal node needs single_leaf, one of its {} leaves (got {})", leaves,
                       single_leaf);
  for (Index i = 0; i < nodes; ++i) {
    const auto iu = static_cast<std::size_t>(i);
    if (node_hyperplane[iu] < 0 || node_hyperplane[iu] >= h)
      return fmt::format("node {} tests hyperplane {}, the tree has {}", i, node_hyperplane[iu], h);
    for (int c : {node_true[iu], node_false[iu]}) {
      if (c < 0 && -(static_cast<Index>(c) + 1) >= leaves)
        return fmt::format("node {} has leaf child {}, the tree has {} leaves", i, -(c + 1), leaves);
      if (c >= 0 && (c <= i || c >= nodes))
        return fmt::format("node {} has child node {}: children come after their parent and below {} nodes", i, c,
                           nodes);
    }
  }
  if (!leaf_law.empty() && static_cast<Index>(leaf_law.size()) != leaves)
    return "leaf_law must be empty or have one entry per leaf";
  if (!leaf_checks.empty() && static_cast<Index>(leaf_checks.size()) != leaves)
    return "leaf_checks must be empty or have one entry per leaf";
  for (Index l = 0; l < leaves; ++l) {
    const auto lu = static_cast<std::size_t>(l);
    for (int r : leaf_regions[lu])
      if (r < 0 || r >= n_regions)
        return fmt::format("leaf {} lists region {}, the controller has {}", l, r, n_regions);
    if (!is_law_leaf(l)) continue;
    if (leaf_law[lu] >= n_regions || !leaf_regions[lu].empty())
      return fmt::format("leaf {}: a law leaf needs a law region below {} and no region list", l, n_regions);
    if (lu < leaf_checks.size())
      for (int code : leaf_checks[lu])
        if (code < 0 || code / 2 >= h)
          return fmt::format("leaf {} checks hyperplane code {}, the tree has {} hyperplanes", l, code, h);
  }
  return lattice_fault(n_regions, n_output);
}

}  // namespace empc::explicit_

// empc design, step 6: the explicit law against the online solver on a 128 KiB target: the float tables
// that `empc codegen` emits for each (the explicit law with its MPC clamps, its point-symmetric half when
// the law is odd, and its search tree; the online MPC's condensed QP), so that the report can say up to
// which horizon the explicit table fits and where the online C takes over.
#include "empc/codegen/codegen.hpp"
#include "empc/codegen/online_codegen.hpp"
#include "design/context.hpp"
#include "empc/core/error.hpp"
#include "empc/explicit/search_tree.hpp"
#include "empc/explicit/solution_file.hpp"
#include "empc/explicit/symmetry.hpp"

namespace empc::design {
namespace {
constexpr double kTreeSeconds = 120.0;  // a tree's build at most (long horizons)
}  // namespace

json target_size_json(const ExplicitLaw& L, const mpc::CondensedMpc& cm) {
  explicit_::ExplicitController law = L.law;
  explicit_::install_mpc_limits(L.file, law);
  bool halved = false;
  try {
    law = explicit_::symmetric_half(law);  // codegen's --symmetry auto
    halved = true;
  } catch (const Error&) {
  }
  explicit_::TreeReport tree_report;
  explicit_::TreeSettings ts;
  ts.time_limit = kTreeSeconds;  // then the nodes left are region leaves: larger tables, said in the report
  const explicit_::SearchTree tree = explicit_::build_search_tree(law, ts, &tree_report);
  law.set_search_tree(tree);
  codegen::CodegenSettings es;
  es.real = codegen::RealType::float32;
  const codegen::GeneratedCode ex = codegen::generate_c(law, tree, es);
  codegen::OnlineCodegenSettings os;
  os.real = codegen::RealType::float32;
  const codegen::GeneratedOnlineCode on = codegen::generate_online_c(cm, os);
  return {{"budget_bytes", kTargetBytes},
          {"explicit",
           {{"table_bytes", ex.stats.table_bytes},
            {"point_symmetric_half", halved},
            {"tree_nodes", tree_report.nodes},
            {"tree_seconds", tree_report.seconds},
            {"tree_timed_out", tree_report.timed_out},
            {"worst_halfspace_tests", law.tree_cost().max_halfspace_tests},
            {"fits", ex.stats.table_bytes <= kTargetBytes}}},
          {"online",
           {{"table_bytes", on.report.table_bytes},
            {"workspace_bytes", on.report.workspace_bytes},
            {"fits", on.report.table_bytes <= kTargetBytes}}}};
}

}  // namespace empc::design

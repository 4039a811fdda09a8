// Subtrees as tasks (tree_builder.hpp). The subtrees of two nodes neither of which lies below the
// other are independent: built from the same parts and path, each is the same wherever and whenever
// it is built. So a node with at most 1/kTaskShare of the root's parts becomes a task, left as a
// placeholder leaf while the top of the tree is built (its large nodes settle their parts' sides on
// all threads, exact_sides); then the tasks run, one per thread at a time and the largest first,
// each on a worker's copy of the builder; last, the tree is assembled depth first, each placeholder
// replaced by its task's subtree, and its hyperplanes numbered by first use. Which nodes become tasks
// does not depend on the threads, nor does the order of assembly: the tree is the same for any
// number of threads, and the same as one built without tasks.
#include <algorithm>
#include <memory>
#include <mutex>
#include <numeric>

#include "explicit/tree_builder.hpp"

namespace empc::explicit_::detail {

int Builder::defer(std::vector<Part>& parts, int depth, int stalls, long max_checks) {
  Task task;
  task.parts = std::move(parts);
  task.depth = depth;
  task.stalls = stalls;
  task.max_checks = max_checks;
  task.path = path_;
  const int leaf = push_leaf({}, -1, {});
  leaf_task_.back() = static_cast<int>(tasks_.size());
  tasks_.push_back(std::move(task));
  return leaf;
}

void Builder::make_worker() {
  pool_ = std::make_shared<mpqp::WorkPool>(1);
  workers_ = 1;
  defer_ = false;
  s_.progress = nullptr;
  tree_ = {};
  tree_.p = p_;
  leaf_task_.clear();
  leaf_point_.clear();
  fragments_.clear();
  lps_ = pruned_ = check_splits_ = 0;
  done_ = 0.0;
}

Builder::Fragment Builder::run_task(Task& task) {
  Fragment f;
  f.base = static_cast<int>(planes_.size());
  path_ = task.path;
  for (const auto& [pl, sg] : path_) on_path_[static_cast<std::size_t>(pl)] = 1;
  f.root = build(task.parts, task.depth, task.stalls, task.max_checks);
  for (const auto& [pl, sg] : path_) on_path_[static_cast<std::size_t>(pl)] = 0;
  path_.clear();
  task.parts = {};
  f.tree = std::move(tree_);
  f.leaf_point = std::move(leaf_point_);
  tree_ = {};
  tree_.p = p_;
  leaf_task_.clear();
  leaf_point_.clear();
  // The planes its check splits made: kept with the fragment, dropped from this worker's numbering.
  const auto base = static_cast<std::size_t>(f.base);
  f.planes.assign(planes_.begin() + f.base, planes_.end());
  f.number.assign(f.planes.size(), -1);
  planes_.resize(base);
  used_.resize(base);
  on_path_.resize(base);
  weight_.resize(base);
  f.lps = lps_;
  f.pruned = pruned_;
  f.check_splits = check_splits_;
  f.done = done_;
  f.timed_out = timed_out_;
  lps_ = pruned_ = check_splits_ = 0;
  done_ = 0.0;
  return f;
}

void Builder::run_tasks() {
  if (tasks_.empty()) return;
  std::vector<Task> tasks = std::move(tasks_);
  tasks_.clear();
  std::vector<std::size_t> order(tasks.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return tasks[a].parts.size() > tasks[b].parts.size(); });
  // One copy of the builder per worker, made before the workers start.
  std::vector<std::unique_ptr<Builder>> workers;
  for (int w = 0; w < workers_; ++w) {
    workers.push_back(std::make_unique<Builder>(*this));
    workers.back()->make_worker();
  }
  fragments_.assign(tasks.size(), Fragment());
  std::mutex mutex;  // the counts of the tasks finished so far, for the progress
  double done = done_;
  long nodes = static_cast<long>(tree_.n_nodes()), leaves = static_cast<long>(tree_.n_leaves());
  auto left = static_cast<long>(tasks.size());
  // Worker 0 is this thread: its builder reports the finished tasks and its own task so far.
  if (s_.progress)
    workers.front()->s_.progress = [&](long n, long l, long, double t, double d) {
      std::lock_guard<std::mutex> lock(mutex);
      s_.progress(nodes + n, leaves + l, left, t, done + d);
    };
  pool_->run(
      order.size(),
      [&](int worker, std::size_t i) {
        const std::size_t k = order[i];
        Fragment f = workers[static_cast<std::size_t>(worker)]->run_task(tasks[k]);
        std::lock_guard<std::mutex> lock(mutex);
        done += f.done;
        nodes += static_cast<long>(f.tree.n_nodes());
        leaves += static_cast<long>(f.tree.n_leaves());
        --left;
        fragments_[k] = std::move(f);
        if (worker == 0 && s_.progress) s_.progress(nodes, leaves, left, elapsed(), done);  // this thread only
      },
      2);
  for (const Fragment& f : fragments_) {
    lps_ += f.lps;
    pruned_ += f.pruned;
    check_splits_ += f.check_splits;
    done_ += f.done;
    timed_out_ = timed_out_ || f.timed_out;
  }
}

SearchTree Builder::assemble_from(int top) {
  SearchTree out;
  out.p = p_;
  const SearchTree top_tree = std::move(tree_);
  const std::vector<double> top_points = std::move(leaf_point_);
  leaf_point_.clear();  // refilled in the assembled tree's order
  top_points_ = &top_points;
  const int root = emit(top_tree, top, nullptr, out);
  top_points_ = nullptr;
  if (root < 0) out.single_leaf = -(root + 1);
  fragments_.clear();
  leaf_task_.clear();
  return out;
}

int Builder::global_plane(int pl, Fragment* f) {
  if (f == nullptr || pl < f->base) return pl;
  int& n = f->number[static_cast<std::size_t>(pl - f->base)];
  if (n < 0) {
    n = static_cast<int>(planes_.size());
    planes_.push_back(f->planes[static_cast<std::size_t>(pl - f->base)]);
    used_.push_back(-1);
    on_path_.push_back(0);
    weight_.push_back(0);
  }
  return n;
}

// Node or leaf `code` of t (a fragment's when f is given) and all below it, appended to `out` in the
// order they were made: a node before its true subtree, that before its false one.
int Builder::emit(const SearchTree& t, int code, Fragment* f, SearchTree& out) {
  if (code >= 0) {
    const auto i = static_cast<std::size_t>(code);
    const int node = static_cast<int>(out.node_hyperplane.size());
    out.node_hyperplane.push_back(plane_id(global_plane(t.node_hyperplane[i], f)));
    out.node_true.push_back(0);
    out.node_false.push_back(0);
    const int tc = emit(t, t.node_true[i], f, out);
    const int fc = emit(t, t.node_false[i], f, out);
    out.node_true[static_cast<std::size_t>(node)] = tc;
    out.node_false[static_cast<std::size_t>(node)] = fc;
    return node;
  }
  const auto l = static_cast<std::size_t>(-(code + 1));
  if (f == nullptr && leaf_task_[l] >= 0) {
    Fragment& g = fragments_[static_cast<std::size_t>(leaf_task_[l])];
    return emit(g.tree, g.root, &g, out);
  }
  std::vector<int> checks;
  for (int c : t.leaf_checks[l]) checks.push_back(2 * plane_id(global_plane(c >> 1, f)) + (c & 1));
  std::sort(checks.begin(), checks.end());
  const double* point = (f ? f->leaf_point.data() : top_points_->data()) + l * static_cast<std::size_t>(p_);
  leaf_point_.insert(leaf_point_.end(), point, point + p_);
  out.leaf_regions.push_back(t.leaf_regions[l]);
  out.leaf_law.push_back(t.leaf_law[l]);
  out.leaf_checks.push_back(std::move(checks));
  return -static_cast<int>(out.leaf_regions.size());
}

}  // namespace empc::explicit_::detail

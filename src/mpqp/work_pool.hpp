#pragma once
// The worker threads of the mpQP exploration (see WorkPool).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace empc::mpqp {

inline int thread_count(int requested) {
  if (requested > 0) return std::min(requested, 64);
  const unsigned hw = std::thread::hardware_concurrency();
  return static_cast<int>(std::clamp(hw, 1U, 16U));
}

// A fixed set of threads that runs batches of independent items: run(count, fn) calls
// fn(worker, item) for every item < count, the calling thread taking part as worker 0, and returns
// when all are done. Small batches run on the calling thread alone. The exploration runs one batch
// per level of its search, often hundreds of short ones, so both sides spin briefly (tens of
// microseconds) before they sleep: a sleeping thread takes far longer than that to wake.
class WorkPool {
public:
  explicit WorkPool(int threads) {
    for (int t = 1; t < threads; ++t) threads_.emplace_back([this, t] { loop(t); });
  }
  ~WorkPool() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      quit_.store(true);
    }
    wake_.notify_all();
    for (auto& th : threads_) th.join();
  }
  WorkPool(const WorkPool&) = delete;
  WorkPool& operator=(const WorkPool&) = delete;

  /// `parallel_from`: the smallest batch worth waking the threads for (a few long items are).
  void run(std::size_t count, const std::function<void(int, std::size_t)>& fn, std::size_t parallel_from = 8) {
    start(count, fn, parallel_from);
    finish();
  }
  /// Starts a batch on the pool's own threads and returns at once; the caller may do other work,
  /// then must call finish(), which takes part in the batch as worker 0 and waits for its end. `fn`
  /// must live until then. Small batches wait for finish() and run on the caller alone.
  void start(std::size_t count, const std::function<void(int, std::size_t)>& fn, std::size_t parallel_from = 8) {
    started_ = !threads_.empty() && count >= std::max<std::size_t>(parallel_from, 2);
    if (!started_) {
      fn_ = &fn;
      count_ = count;
      next_.store(0);
      return;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      fn_ = &fn;
      count_ = count;
      next_.store(0);
      busy_.store(static_cast<int>(threads_.size()));
      generation_.fetch_add(1);
    }
    wake_.notify_all();
  }
  void finish() {
    if (fn_ == nullptr) return;
    work(0);
    if (started_) {
      spin([&] { return busy_.load() == 0; });
      std::unique_lock<std::mutex> lock(mutex_);
      done_.wait(lock, [&] { return busy_.load() == 0; });
    }
    fn_ = nullptr;
  }

private:
  // Spins until `ready()` or about 50 microseconds have passed.
  template <class Ready>
  static void spin(Ready ready) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::microseconds(50);
    while (!ready()) {
      for (int k = 0; k < 64 && !ready(); ++k) std::this_thread::yield();
      if (std::chrono::steady_clock::now() > until) return;
    }
  }
  void work(int worker) {
    for (std::size_t j; (j = next_.fetch_add(1)) < count_;) (*fn_)(worker, j);
  }
  void loop(int worker) {
    std::uint64_t seen = 0;
    for (;;) {
      spin([&] { return quit_.load() || generation_.load() != seen; });
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return quit_.load() || generation_.load() != seen; });
        if (quit_.load()) return;
        seen = generation_.load();
      }
      work(worker);
      if (busy_.fetch_sub(1) == 1) {
        std::lock_guard<std::mutex> lock(mutex_);
        done_.notify_one();
      }
    }
  }
  std::vector<std::thread> threads_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  const std::function<void(int, std::size_t)>* fn_ = nullptr;
  std::size_t count_ = 0;
  std::atomic<std::size_t> next_{0};
  std::atomic<int> busy_{0};
  std::atomic<std::uint64_t> generation_{0};
  std::atomic<bool> quit_{false};
  bool started_ = false;
};

}  // namespace empc::mpqp

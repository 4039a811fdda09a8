#pragma once
// The active sets the mpQP exploration has met: bit masks of a fixed number of words in one pool,
// with an open-addressing hash index (linear probing, load <= 1/2), allocated in blocks marked for
// transparent huge pages; no allocation per set.
#include <algorithm>
#include <cstdint>
#include <utility>
#include <vector>

#include "core/huge_pages.hpp"
#include "empc/core/types.hpp"

namespace empc::mpqp {

inline std::uint64_t mix64(std::uint64_t x) {  // the splitmix64 finaliser
  x ^= x >> 30;
  x *= 0xBF58476D1CE4E5B9ULL;
  x ^= x >> 27;
  x *= 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

class ActiveSetPool {
public:
  // (one word at least: a problem without constraints has the empty set, which is stored too)
  explicit ActiveSetPool(Index m)
      : words_(std::max<std::size_t>(1, static_cast<std::size_t>((m + 63) / 64))), index_(1024, -1) {}
  std::size_t words() const { return words_; }
  /// Adds the mask (words() words) unless present; returns its id and whether it was new.
  std::pair<int, bool> insert(const std::uint64_t* key) {
    if (2 * (size_ + 1) > index_.size()) grow();
    std::size_t slot = hash(key) & (index_.size() - 1);
    while (index_[slot] >= 0) {
      if (std::equal(key, key + words_, get(index_[slot]))) return {index_[slot], false};
      slot = (slot + 1) & (index_.size() - 1);
    }
    const int id = static_cast<int>(size_++);
    pool_.insert(pool_.end(), key, key + words_);
    index_[slot] = id;
    return {id, true};
  }
  const std::uint64_t* get(int id) const { return pool_.data() + static_cast<std::size_t>(id) * words_; }
  /// The id of the mask, or -1 when it was never added.
  int find(const std::uint64_t* key) const {
    std::size_t slot = hash(key) & (index_.size() - 1);
    while (index_[slot] >= 0) {
      if (std::equal(key, key + words_, get(index_[slot]))) return index_[slot];
      slot = (slot + 1) & (index_.size() - 1);
    }
    return -1;
  }
  std::size_t size() const { return size_; }

private:
  std::size_t hash(const std::uint64_t* key) const {
    std::uint64_t h = 0x9E3779B97F4A7C15ULL;
    for (std::size_t i = 0; i < words_; ++i) h = mix64(h ^ key[i]);
    return static_cast<std::size_t>(h);
  }
  void grow() {
    std::vector<int, detail::HugePageAllocator<int>> bigger(2 * index_.size(), -1);
    for (std::size_t id = 0; id < size_; ++id) {
      std::size_t slot = hash(get(static_cast<int>(id))) & (bigger.size() - 1);
      while (bigger[slot] >= 0) slot = (slot + 1) & (bigger.size() - 1);
      bigger[slot] = static_cast<int>(id);
    }
    index_.swap(bigger);
  }
  std::size_t words_;
  std::vector<std::uint64_t, detail::HugePageAllocator<std::uint64_t>> pool_;
  std::vector<int, detail::HugePageAllocator<int>> index_;
  std::size_t size_ = 0;
};

}  // namespace empc::mpqp

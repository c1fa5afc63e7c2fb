/// Independent work items on a few threads, deterministically: worker w (this thread is worker 0)
/// takes items w, w + workers, ..., so each item is written by one thread only and the result
/// does not depend on the split. @file
#pragma once

#include <algorithm>
#include <thread>
#include <vector>

namespace facereg {

/// std::thread::hardware_concurrency(), at least 1.
inline int default_workers() { return std::max(1, static_cast<int>(std::thread::hardware_concurrency())); }

template <typename T, typename Fn>
void for_each_parallel(std::vector<T>& items, int workers, const Fn& fn) {
  std::vector<std::thread> pool;
  const size_t step = static_cast<size_t>(std::max(1, workers));
  for (size_t w = 1; w < step && w < items.size(); ++w)
    pool.emplace_back([&, w] {
      for (size_t i = w; i < items.size(); i += step) fn(items[i]);
    });
  for (size_t i = 0; i < items.size(); i += step) fn(items[i]);
  for (auto& t : pool) t.join();
}

}  // namespace facereg

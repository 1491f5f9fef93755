// Runs fn(i) for i in [0, n) on `threads` threads; results are placed by index, so the outcome
// does not depend on the thread count. The first exception is rethrown after the join.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace hydtune::tune {

// `on_main(done)`, if given, is called on the calling thread after each item it ran (the
// calling thread works too), with the number of items finished so far: for progress reports.
template <class F, class P>
void ParallelFor(std::size_t n, int threads, const F& fn, const P& on_main) {
  const int t = std::max(1, std::min<int>(threads, static_cast<int>(n)));
  std::atomic<std::size_t> next{0}, done{0};
  std::exception_ptr err;
  std::mutex mu;
  auto work = [&](bool main) {
    for (std::size_t i; (i = next.fetch_add(1)) < n;) {
      try {
        fn(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mu);
        if (!err) err = std::current_exception();
      }
      const std::size_t d = done.fetch_add(1) + 1;
      if (main) on_main(d);
    }
  };
  std::vector<std::thread> pool;
  for (int k = 1; k < t; ++k) pool.emplace_back(work, false);
  work(true);
  for (auto& th : pool) th.join();
  if (err) std::rethrow_exception(err);
}

template <class F>
void ParallelFor(std::size_t n, int threads, const F& fn) {
  ParallelFor(n, threads, fn, [](std::size_t) {});
}

}  // namespace hydtune::tune

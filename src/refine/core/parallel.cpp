#include "refine/core/parallel.h"

#include <algorithm>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include "refine/core/cpu_quota.h"

namespace refine {

int effective_threads(int requested) {
  if (requested > 0) return requested;
  static const int available = available_cpus();
  return available;
}

void parallel_for(std::size_t n, int threads, const std::function<void(std::size_t)>& fn) {
  const std::size_t workers =
      std::min<std::size_t>(static_cast<std::size_t>(effective_threads(threads)), n);
  if (workers <= 1) {
    for (std::size_t i = 0; i < n; ++i) fn(i);
    return;
  }
  std::exception_ptr first_error;
  std::mutex error_mutex;
  std::vector<std::thread> pool;
  // Interleaved chunks of 64 balance work whose cost varies along the index (mesh regions).
  constexpr std::size_t kChunk = 64;
  for (std::size_t w = 0; w < workers; ++w) {
    pool.emplace_back([&, w] {
      try {
        for (std::size_t start = w * kChunk; start < n; start += workers * kChunk) {
          const std::size_t end = std::min(n, start + kChunk);
          for (std::size_t i = start; i < end; ++i) fn(i);
        }
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!first_error) first_error = std::current_exception();
      }
    });
  }
  for (auto& t : pool) t.join();
  if (first_error) std::rethrow_exception(first_error);
}

}  // namespace refine

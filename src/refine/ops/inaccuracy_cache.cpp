#include "refine/ops/inaccuracy_cache.h"

#include <cstdint>
#include <cstring>

namespace refine {

std::size_t InaccuracyCache::Hash::operator()(const Corners& c) const {
  // FNV-1a over the coordinates' bits: equal keys are bitwise equal corners.
  std::uint64_t h = 1469598103934665603ull;
  for (const double x : c) {
    std::uint64_t bits;
    std::memcpy(&bits, &x, sizeof bits);
    h = (h ^ bits) * 1099511628211ull;
  }
  return static_cast<std::size_t>(h ^ (h >> 29));
}

bool InaccuracyCache::BitwiseEqual::operator()(const Corners& a, const Corners& b) const {
  return std::memcmp(a.data(), b.data(), sizeof(Corners)) == 0;
}

const double* InaccuracyCache::find(const Corners& c) {
  const auto it = previous_.find(c);
  if (it == previous_.end()) return nullptr;
  ++reused_;
  return &it->second;
}

void InaccuracyCache::begin() {
  previous_ = std::move(current_);
  current_.clear();
  reused_ = 0;
}

void InaccuracyCache::store(const Corners& c, double distance_mm) {
  current_[c] = distance_mm;
}

}  // namespace refine

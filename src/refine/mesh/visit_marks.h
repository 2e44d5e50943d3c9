#pragma once
// Marks the faces one query has met, per thread and per kind of grid (`Owner`): a query's
// cells hold a face several times, and it reports each once.
#include <algorithm>
#include <cstddef>
#include <vector>

namespace refine {

class VisitMarks {
 public:
  // A fresh visit over faces 0 .. faces - 1.
  template <class Owner>
  static VisitMarks begin(std::size_t faces) {
    thread_local std::vector<unsigned> seen;
    thread_local unsigned stamp = 0;
    if (seen.size() < faces) seen.resize(faces, 0);
    if (++stamp == 0) {  // wrapped: forget every mark
      std::fill(seen.begin(), seen.end(), 0);
      stamp = 1;
    }
    return VisitMarks(seen, stamp);
  }
  bool first_time(int face) {
    if (seen_[face] == stamp_) return false;
    seen_[face] = stamp_;
    return true;
  }

 private:
  VisitMarks(std::vector<unsigned>& seen, unsigned stamp) : seen_(seen), stamp_(stamp) {}
  std::vector<unsigned>& seen_;
  unsigned stamp_;
};

}  // namespace refine

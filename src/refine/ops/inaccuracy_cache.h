#pragma once
// The inaccuracy of METHOD.md section 3 is measured after every step, and most steps change
// few triangles: an edge swap flips some, a remesh splits and collapses some, and only ED
// and smoothing move every vertex. This remembers each triangle's measured distance by the
// exact coordinates of its corners (in their order, which the centroid's rounding follows), so
// a row re-measures only the triangles that changed and its mean is the same to the bit.
#include <array>
#include <cstddef>
#include <unordered_map>

namespace refine {

class InaccuracyCache {
 public:
  using Corners = std::array<double, 9>;
  // The distance measured for these corners by the previous measurement, or nullptr (counted
  // in reused()). Not thread-safe: called between the parallel measurements.
  const double* find(const Corners& c);
  // Starts a new measurement: what is not stored again before the next one is forgotten.
  void begin();
  void store(const Corners& c, double distance_mm);
  // How many triangles the last measurement took from the previous one.
  std::size_t reused() const { return reused_; }

 private:
  // Keys are equal when their bits are (so -0.0 is not 0.0, and NaN finds itself).
  struct Hash {
    std::size_t operator()(const Corners& c) const;
  };
  struct BitwiseEqual {
    bool operator()(const Corners& a, const Corners& b) const;
  };
  std::unordered_map<Corners, double, Hash, BitwiseEqual> previous_, current_;
  std::size_t reused_ = 0;
};

}  // namespace refine

// crossings_added (mesh_checks.h): a step's change of the crossing count, from the triangles it
// changed.
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <vector>

#include "refine/mesh/mesh_checks.h"

namespace refine {
namespace {

std::uint64_t mix(std::uint64_t x) {  // splitmix64's finaliser
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

std::uint64_t point_hash(const Vec3& p) {
  std::uint64_t h = 0;
  for (int a = 0; a < 3; ++a) {
    const double x = p[a];
    std::uint64_t bits;
    std::memcpy(&bits, &x, sizeof bits);
    h = mix(h ^ bits ^ (0x9e3779b97f4a7c15ull * (a + 1)));
  }
  return h;
}

// A triangle as its three corners, whatever its vertex numbers and orientation (the crossing
// test ignores both): the sum of its corners' hashes. Two different triangles share a 64-bit
// key with a chance of about 1e-9 on meshes of a million triangles; the cost of such a
// collision is one change of the count missed.
std::vector<std::uint64_t> keys_of(const TriangleSoup& m) {
  std::vector<std::uint64_t> keys(m.triangles.size());
  for (std::size_t f = 0; f < keys.size(); ++f) {
    const Triangle& t = m.triangles[f];
    keys[f] = point_hash(m.positions[t[0]]) + point_hash(m.positions[t[1]]) +
              point_hash(m.positions[t[2]]);
  }
  return keys;
}

// The keys held by a different number of triangles in the two meshes (sorted keys `a`, `b`):
// one merge of the two lists, in key order.
std::vector<std::uint64_t> keys_changed(const std::vector<std::uint64_t>& a,
                                        const std::vector<std::uint64_t>& b) {
  std::vector<std::uint64_t> out;
  std::size_t i = 0, j = 0;
  while (i < a.size() || j < b.size()) {
    const std::uint64_t key = j == b.size() || (i < a.size() && a[i] < b[j]) ? a[i] : b[j];
    std::size_t in_a = 0, in_b = 0;
    while (i < a.size() && a[i] == key) ++i, ++in_a;
    while (j < b.size() && b[j] == key) ++j, ++in_b;
    if (in_a != in_b) out.push_back(key);
  }
  return out;
}

// The triangles of a mesh (keys `mine`) whose key is one of `changed` (sorted; a step changes
// few): a key held by a different number of triangles in the two meshes marks all of them
// changed (coincident triangles, a sheet's copies). Two binary searches per triangle over
// the whole sorted lists, missing the cache, took 1.3 s of the 512^3 remesh row.
std::vector<int> changed_triangles(const std::vector<std::uint64_t>& mine,
                                   const std::vector<std::uint64_t>& changed) {
  std::vector<int> out;
  if (changed.empty()) return out;
  for (std::size_t f = 0; f < mine.size(); ++f)
    if (std::binary_search(changed.begin(), changed.end(), mine[f]))
      out.push_back(static_cast<int>(f));
  return out;
}

}  // namespace

int crossings_added(const TriangleSoup& before, const TriangleSoup& after) {
  const std::vector<std::uint64_t> keys_before = keys_of(before), keys_after = keys_of(after);
  std::vector<std::uint64_t> sorted_before = keys_before, sorted_after = keys_after;
  std::sort(sorted_before.begin(), sorted_before.end());
  std::sort(sorted_after.begin(), sorted_after.end());
  const std::vector<std::uint64_t> changed = keys_changed(sorted_before, sorted_after);
  const auto in_after = crossing_pairs_involving(after, changed_triangles(keys_after, changed));
  const auto in_before = crossing_pairs_involving(before, changed_triangles(keys_before, changed));
  return static_cast<int>(in_after.size()) - static_cast<int>(in_before.size());
}

}  // namespace refine

#pragma once
// What makes the phantoms' initial meshes poor on purpose, shared by every shape: a
// deterministic random source and random legal edge flips that spoil the valences.
#include <cstdint>
#include <random>

#include "refine/mesh/triangle_soup.h"

namespace refine::phantom_detail {

// Deterministic across standard libraries (std::normal_distribution is not).
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}
  double uniform() { return (engine_() >> 11) * (1.0 / 9007199254740992.0); }
  double normal();

 private:
  std::mt19937_64 engine_;
};

// About `fraction` * 1.5 flips per triangle, each only of a convex quad (the new triangles
// face the way the old ones did) and never below valence 4, so the mesh stays an embedded
// manifold while a regular mesh's valence-6 vertices become 4..8 as on hand-made meshes.
void random_convex_flips(TriangleSoup& m, double fraction, Rng& rng);

}  // namespace refine::phantom_detail

// The inaccuracy cache (issue 15): a table row after ES or RM measures only the triangles
// that changed, and its mean equals the uncached one to the bit.
#include <gtest/gtest.h>

#include "refine/mesh/mesh.h"
#include "refine/ops/edge_detector.h"
#include "refine/ops/inaccuracy_cache.h"
#include "refine/ops/remesh.h"
#include "refine/phantom/phantom.h"

using namespace refine;

namespace {

// The paper's sphere with its poor mesh put on the edge by one ED.
class InaccuracyCacheOnASphere : public ::testing::Test {
 protected:
  static EdgeDetectorParams params() {
    EdgeDetectorParams p;
    p.max_distance_mm = 3;
    return p;
  }
  const PhantomSpec spec = paper_sphere_spec();
  const Volume v = render_phantom(spec);
  const ScaleSpaceEdgeDetector ed{v, params()};
  Mesh m = initial_mesh(spec.objects[0], {});
  void SetUp() override { ed.apply(m); }
};

}  // namespace

// Issue 15, part 2: a row after ES or RM measures only the triangles that changed. The cached
// mean equals the uncached one to the bit, after a flip and after one vertex moved.
TEST_F(InaccuracyCacheOnASphere, RemeasuresOnlyChangedTriangles) {
  const std::size_t faces = m.n_faces();
  InaccuracyCache cache;
  const double first = ed.mean_inaccuracy_mm(m, 0, &cache);
  EXPECT_EQ(cache.reused(), 0u);
  EXPECT_EQ(ed.mean_inaccuracy_mm(m, 0, &cache), first);
  EXPECT_EQ(cache.reused(), faces);
  EdgeHandle flip;
  for (const EdgeHandle e : m.edges())
    if (m.is_flip_ok(e)) {
      flip = e;
      break;
    }
  ASSERT_TRUE(flip.is_valid());
  m.flip(flip);
  EXPECT_EQ(ed.mean_inaccuracy_mm(m, 0, &cache), ed.mean_inaccuracy_mm(m));
  EXPECT_EQ(cache.reused(), faces - 2);
  const VertexHandle moved(7);
  m.set_position(7, m.position(7) * 1.001);
  EXPECT_EQ(ed.mean_inaccuracy_mm(m, 0, &cache), ed.mean_inaccuracy_mm(m));
  EXPECT_EQ(cache.reused(), faces - m.valence(moved));
}

// The cache under subsampling (more triangles than max_triangles): after a remesh the strided
// subset is other triangles, and the cached mean still equals the uncached one to the bit.
TEST_F(InaccuracyCacheOnASphere, FollowsTheSubsetThroughARemesh) {
  constexpr std::size_t kSubset = 300;
  ASSERT_GT(m.n_faces(), kSubset);
  InaccuracyCache cache;
  ed.mean_inaccuracy_mm(m, kSubset, &cache);
  RemeshParams rp;
  rp.target_edge_mm = 0.7 * mean_edge_length(m);
  const auto s = remesh_resolution(m, rp);
  ASSERT_GT(s.splits, 0);
  EXPECT_EQ(ed.mean_inaccuracy_mm(m, kSubset, &cache), ed.mean_inaccuracy_mm(m, kSubset));
  EXPECT_LT(cache.reused(), kSubset);  // other triangles, most of them new
  EXPECT_EQ(ed.mean_inaccuracy_mm(m, kSubset, &cache), ed.mean_inaccuracy_mm(m, kSubset));
  EXPECT_EQ(cache.reused(), kSubset);
}

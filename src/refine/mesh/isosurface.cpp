#include "refine/mesh/isosurface.h"

#include <algorithm>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <unordered_map>

#include "refine/mesh/mesh_checks.h"

namespace refine {
namespace {

// Corner c of a cube is (c & 1, c >> 1 & 1, c >> 2 & 1); the six tetrahedra share the
// diagonal 0-7 and walk one axis at a time from 0 to 7.
constexpr int kTetrahedra[6][4] = {{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7},
                                   {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}};

class Extractor {
 public:
  Extractor(const Volume& v, double threshold, bool below, const InsideMask* mask)
      : v_(v), threshold_(threshold), below_(below), mask_(mask) {}

  TriangleSoup run() {
    const auto& n = v_.size();
    // Cubes from -1 to n-1 along each axis: the padding layer closes surfaces at the border.
    for (int k = -1; k < n[2]; ++k)
      for (int j = -1; j < n[1]; ++j)
        for (int i = -1; i < n[0]; ++i) cube(i, j, k);
    return std::move(mesh_);
  }

 private:
  bool inside(int i, int j, int k) const {
    return mask_ ? mask_->at(i, j, k) : field_inside(i, j, k);
  }
  bool field_inside(int i, int j, int k) const {
    const auto& n = v_.size();
    if (i < 0 || j < 0 || k < 0 || i >= n[0] || j >= n[1] || k >= n[2]) return false;
    const float x = v_.at(i, j, k);
    return below_ ? x <= threshold_ : x >= threshold_;
  }
  double value(int i, int j, int k) const {
    const auto& n = v_.size();
    if (i < 0 || j < 0 || k < 0 || i >= n[0] || j >= n[1] || k >= n[2])
      return below_ ? std::numeric_limits<double>::max() : std::numeric_limits<double>::lowest();
    return v_.at(i, j, k);
  }

  struct Corner {
    int i, j, k;
    bool in;
  };

  // The mesh vertex on the edge between grid corners a (inside) and b (outside).
  int vertex(const Corner& a, const Corner& b) {
    const auto& n = v_.size();
    auto id = [&](const Corner& c) {
      return (static_cast<std::uint64_t>(c.k + 1) * (n[1] + 2) + (c.j + 1)) * (n[0] + 2) +
             (c.i + 1);
    };
    const std::uint64_t ia = id(a), ib = id(b);
    const auto edge = std::make_pair(std::min(ia, ib), std::max(ia, ib));
    const auto it = index_.find(edge);
    if (it != index_.end()) return it->second;
    const double va = value(a.i, a.j, a.k), vb = value(b.i, b.j, b.k);
    double t = 0.5;
    // Where the mask was changed (a filled cavity, a closed gap) the field does not cross
    // the threshold along the edge: the vertex goes midway.
    const bool crossing = !mask_ || (field_inside(a.i, a.j, a.k) && !field_inside(b.i, b.j, b.k));
    if (crossing && std::abs(vb) < 1e300 && std::abs(va) < 1e300 && vb != va)
      t = (threshold_ - va) / (vb - va);
    t = std::clamp(t, 0.02, 0.98);
    const Vec3 p{a.i + t * (b.i - a.i), a.j + t * (b.j - a.j), a.k + t * (b.k - a.k)};
    mesh_.positions.push_back(v_.index_to_world(p));
    const int idx = static_cast<int>(mesh_.positions.size()) - 1;
    index_.emplace(edge, idx);
    return idx;
  }

  // Adds the triangle with its normal pointing from `in` towards `out`.
  void triangle(int a, int b, int c, const Corner& in, const Corner& out) {
    const auto& P = mesh_.positions;
    const Vec3 n = cross(P[b] - P[a], P[c] - P[a]);
    const Vec3 d = v_.index_to_world({double(out.i), double(out.j), double(out.k)}) -
                   v_.index_to_world({double(in.i), double(in.j), double(in.k)});
    if (dot(n, d) >= 0)
      mesh_.triangles.push_back({a, b, c});
    else
      mesh_.triangles.push_back({a, c, b});
  }

  void cube(int i, int j, int k) {
    Corner c[8];
    int count = 0;
    for (int q = 0; q < 8; ++q) {
      c[q] = {i + (q & 1), j + (q >> 1 & 1), k + (q >> 2 & 1), false};
      c[q].in = inside(c[q].i, c[q].j, c[q].k);
      count += c[q].in;
    }
    if (count == 0 || count == 8) return;
    for (const auto& tet : kTetrahedra) {
      Corner in[4], out[4];
      int ni = 0, no = 0;
      for (int q : tet) (c[q].in ? in[ni++] : out[no++]) = c[q];
      if (ni == 0 || no == 0) continue;
      if (ni == 1) {
        triangle(vertex(in[0], out[0]), vertex(in[0], out[1]), vertex(in[0], out[2]), in[0],
                 out[0]);
      } else if (no == 1) {
        triangle(vertex(in[0], out[0]), vertex(in[1], out[0]), vertex(in[2], out[0]), in[0],
                 out[0]);
      } else {  // two in, two out: the quad (a,c) (a,d) (b,d) (b,c)
        const int ac = vertex(in[0], out[0]), ad = vertex(in[0], out[1]);
        const int bd = vertex(in[1], out[1]), bc = vertex(in[1], out[0]);
        triangle(ac, ad, bd, in[0], out[0]);
        triangle(ac, bd, bc, in[1], out[0]);
      }
    }
  }

  struct PairHash {
    std::size_t operator()(const std::pair<std::uint64_t, std::uint64_t>& p) const {
      return std::hash<std::uint64_t>()(p.first * 0x9E3779B97F4A7C15ull ^ p.second);
    }
  };

  const Volume& v_;
  double threshold_;
  bool below_;
  const InsideMask* mask_;
  TriangleSoup mesh_;
  std::unordered_map<std::pair<std::uint64_t, std::uint64_t>, int, PairHash> index_;
};

int find_root(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

}  // namespace

TriangleSoup isosurface(const Volume& field, double threshold, bool inside_below) {
  return Extractor(field, threshold, inside_below, nullptr).run();
}

TriangleSoup isosurface(const Volume& field, double threshold, bool inside_below,
                        const InsideMask& inside) {
  if (inside.size != field.size())
    throw std::invalid_argument("isosurface: the mask's grid is not the field's");
  return Extractor(field, threshold, inside_below, &inside).run();
}

int keep_largest_component(TriangleSoup& mesh) {
  const int n = static_cast<int>(mesh.positions.size());
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  for (const auto& t : mesh.triangles) {
    parent[find_root(parent, t[0])] = find_root(parent, t[1]);
    parent[find_root(parent, t[1])] = find_root(parent, t[2]);
  }
  std::vector<int> size(n, 0);
  for (const auto& t : mesh.triangles) ++size[find_root(parent, t[0])];
  const int best = static_cast<int>(std::max_element(size.begin(), size.end()) - size.begin());
  int components = 0;
  for (int v = 0; v < n; ++v) components += size[v] > 0 && find_root(parent, v) == v;
  std::vector<Triangle> kept;
  for (const auto& t : mesh.triangles)
    if (find_root(parent, t[0]) == best) kept.push_back(t);
  mesh.triangles = std::move(kept);
  remove_unreferenced_vertices(mesh);
  return components - 1;
}

}  // namespace refine

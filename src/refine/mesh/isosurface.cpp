#include "refine/mesh/isosurface.h"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <utility>
#include <vector>

#include "refine/mesh/mesh_checks.h"
#include "refine/mesh/topology.h"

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
    const std::size_t plane = static_cast<std::size_t>(n[0] + 2) * (n[1] + 2) * kDirections;
    for (auto& layer : layer_) layer.assign(plane, -1);
    // Which lattice points are inside, a plane at a time (with the padding): each point of the
    // grid is a corner of eight cubes, and nearly every cube is wholly in or out.
    const std::size_t points = static_cast<std::size_t>(n[0] + 2) * (n[1] + 2);
    std::vector<char> below(points), above(points);
    auto fill = [&](std::vector<char>& flags, int k) {
      for (int j = -1; j <= n[1]; ++j)
        for (int i = -1; i <= n[0]; ++i) flags[point(i, j)] = inside(i, j, k);
    };
    fill(above, -1);
    // Cubes from -1 to n-1 along each axis: the padding layer closes surfaces at the border.
    for (int k = -1; k < n[2]; ++k) {
      std::swap(below, above);
      fill(above, k + 1);
      for (int j = -1; j < n[1]; ++j)
        for (int i = -1; i < n[0]; ++i) {
          const std::size_t p = point(i, j), row = static_cast<std::size_t>(n[0] + 2);
          const int count = below[p] + below[p + 1] + below[p + row] + below[p + row + 1] +
                            above[p] + above[p + 1] + above[p + row] + above[p + row + 1];
          if (count != 0 && count != 8) cube(i, j, k, below, above);
        }
      // The next cubes' lower plane is this one's upper plane; the old lower one, emptied
      // where it was set, becomes their upper plane.
      for (const std::size_t at : set_[lower_]) layer_[lower_][at] = -1;
      set_[lower_].clear();
      lower_ = 1 - lower_;
      lower_plane_ = k + 1;
    }
    return std::move(mesh_);
  }

 private:
  std::size_t point(int i, int j) const {
    return static_cast<std::size_t>(j + 1) * (v_.size()[0] + 2) + (i + 1);
  }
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

  // The slot of the edge between grid corners a and b: the tetrahedra's edges all run from a
  // corner towards +x, +y and +z, one of seven directions from their lower corner, which lies
  // in this row of cubes' lower or upper lattice plane.
  std::pair<int, std::size_t> slot(const Corner& a, const Corner& b) const {
    const Corner& lo = a.i + a.j + a.k < b.i + b.j + b.k ? a : b;
    const Corner& hi = &lo == &a ? b : a;
    const int direction = (hi.i - lo.i) | (hi.j - lo.j) << 1 | (hi.k - lo.k) << 2;  // 1..7
    const auto& n = v_.size();
    const std::size_t at =
        (static_cast<std::size_t>(lo.j + 1) * (n[0] + 2) + (lo.i + 1)) * kDirections +
        (direction - 1);
    return {lo.k == lower_plane_ ? lower_ : 1 - lower_, at};
  }

  // The mesh vertex on the edge between grid corners a (inside) and b (outside).
  int vertex(const Corner& a, const Corner& b) {
    const auto [layer, at] = slot(a, b);
    int& known = layer_[layer][at];
    if (known >= 0) return known;
    set_[layer].push_back(at);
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
    known = static_cast<int>(mesh_.positions.size()) - 1;
    return known;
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

  // A cube some of whose corners are inside: `below` and `above` say which, in its planes.
  void cube(int i, int j, int k, const std::vector<char>& below, const std::vector<char>& above) {
    Corner c[8];
    for (int q = 0; q < 8; ++q) {
      c[q] = {i + (q & 1), j + (q >> 1 & 1), k + (q >> 2 & 1), false};
      c[q].in = (q >> 2 ? above : below)[point(c[q].i, c[q].j)] != 0;
    }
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

  static constexpr int kDirections = 7;

  const Volume& v_;
  double threshold_;
  bool below_;
  const InsideMask* mask_;
  TriangleSoup mesh_;
  // The vertex on each edge whose lower corner lies in the lattice plane k = lower_plane_
  // (layer_[lower_]) or the next (the other layer), -1 where none yet, and where each layer
  // was set: two planes of the grid instead of a hash map over every edge (0.5 s of the 4.3 s
  // of a 512^3 threshold start's iso-surface; testing each corner eight times took 1.9 s).
  std::vector<int> layer_[2];
  std::vector<std::size_t> set_[2];
  int lower_ = 0, lower_plane_ = -1;
};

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
  std::vector<int> parent = triangle_union_find(mesh);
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

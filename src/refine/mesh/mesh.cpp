#include "refine/mesh/mesh.h"

#include <OpenMesh/Core/System/omstream.hh>
#include <algorithm>
#include <limits>

#include "refine/core/errors.h"
#include "refine/mesh/half_edge_build.h"

namespace refine {

Mesh::Mesh() {
  // OpenMesh reports refused faces and collapses on its own streams; we act on its return
  // values and report through ours.
  static const bool silenced = [] {
    omerr().disable();
    omlog().disable();
    omout().disable();
    return true;
  }();
  (void)silenced;
  add_property(travel_mm_, "refine:travel_mm");
  add_property(ed_position_, "refine:ed_position");
  add_property(wall_clear_at_, "refine:wall_clear_at");
  add_property(wall_thickness_mm_, "refine:wall_thickness_mm");
  add_property(shape_remainder_, "refine:shape_remainder");
  add_property(edge_status_, "refine:edge_status");
  add_property(held_back_, "refine:held_back");
  add_property(on_scan_cap_, "refine:on_scan_cap");
}

Mesh Mesh::from_soup(const TriangleSoup& soup, const std::string& source) {
  Mesh m;
  m.assign_soup(soup, source);
  return m;
}

namespace {
constexpr int kArrayBuildValence = 256;
}  // namespace

void Mesh::assign_soup(const TriangleSoup& soup, const std::string& source) {
  Mesh& m = *this;
  m.clear();
  handles_cut_ = 0;
  m.reserve(soup.positions.size(), soup.positions.size() + soup.triangles.size(),
            soup.triangles.size());
  for (const Vec3& p : soup.positions) {
    const VertexHandle v = m.add_vertex(p);
    m.reset_vertex_state(v);
    m.set_on_scan_cap(v, false);
  }
  // The first triangle with a corner out of range; those before it are added.
  const int n = static_cast<int>(soup.positions.size());
  std::size_t bad = 0;
  while (bad < soup.triangles.size() &&
         std::all_of(soup.triangles[bad].begin(), soup.triangles[bad].end(),
                     [&](int c) { return c >= 0 && c < n; }))
    ++bad;
  auto refuse = [&](std::size_t f) {
    throw InvalidInput(source + ": triangle " + std::to_string(f) +
                       " makes the mesh a non-manifold or inconsistently oriented");
  };
  // add_face walks a corner's halfedges for each triangle: fine up to a few hundred, and
  // faster than building its connectivity on arrays first (2.1 against 3.1 s at 5M triangles);
  // past that, the arrays (half_edge_build.h), which give the same mesh.
  std::vector<int> valence(soup.positions.size(), 0);
  int most = 0;
  for (std::size_t f = 0; f < bad; ++f)
    for (int c : soup.triangles[f]) most = std::max(most, ++valence[c]);
  if (most < kArrayBuildValence) {
    for (std::size_t f = 0; f < bad; ++f) {
      const Triangle& t = soup.triangles[f];
      if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0] ||
          !m.add_face(VertexHandle(t[0]), VertexHandle(t[1]), VertexHandle(t[2])).is_valid())
        refuse(f);
    }
    if (bad < soup.triangles.size())
      throw InvalidInput(source + ": triangle " + std::to_string(bad) + " has a bad index");
    return;
  }
  HalfEdgeArrays h;
  const int refused = build_half_edges(soup.positions.size(), soup.triangles, bad, h);
  // add_face's connectivity, entered directly.
  for (std::size_t e = 0; e < h.edges(); ++e)
    m.new_edge(VertexHandle(h.to_vertex[2 * e + 1]), VertexHandle(h.to_vertex[2 * e]));
  for (std::size_t f = 0; f < h.face_halfedge.size(); ++f)
    m.set_halfedge_handle(m.new_face(), HalfedgeHandle(h.face_halfedge[f]));
  for (std::size_t i = 0; i < h.to_vertex.size(); ++i) {
    const HalfedgeHandle he(static_cast<int>(i));
    if (h.next[i] >= 0) m.set_next_halfedge_handle(he, HalfedgeHandle(h.next[i]));
    if (h.face[i] >= 0) m.set_face_handle(he, FaceHandle(h.face[i]));
  }
  // set_next_halfedge_handle set each next's previous too, in halfedge order: add_face's are
  // the ones it set last.
  for (std::size_t i = 0; i < h.to_vertex.size(); ++i)
    if (h.prev[i] >= 0)
      m.set_prev_halfedge_handle(HalfedgeHandle(static_cast<int>(i)), HalfedgeHandle(h.prev[i]));
  for (std::size_t v = 0; v < h.vertex_halfedge.size(); ++v)
    if (h.vertex_halfedge[v] >= 0)
      m.set_halfedge_handle(VertexHandle(static_cast<int>(v)),
                            HalfedgeHandle(h.vertex_halfedge[v]));
  if (refused >= 0) refuse(static_cast<std::size_t>(refused));
  if (bad < soup.triangles.size())
    throw InvalidInput(source + ": triangle " + std::to_string(bad) + " has a bad index");
}

TriangleSoup Mesh::to_soup() const {
  return {positions(), triangles()};
}

const std::vector<Triangle> Mesh::triangles() const {
  std::vector<Triangle> t;
  t.reserve(n_faces());
  for (const FaceHandle f : faces()) t.push_back(triangle(f));
  return t;
}

void Mesh::reset_vertex_state(VertexHandle v) {
  travel_mm(v) = 0;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  ed_position(v) = Vec3{nan, nan, nan};
  wall_clear_at(v) = Vec3{nan, nan, nan};
  shape_remainder(v) = ShapeRemainder{};
  wall_thickness_mm(v) = nan;
  edge_status(v) = EdgeStatus::NotDetected;
  set_held_back(v, false);
}

std::vector<char> Mesh::scan_cap_flags() const {
  // Indexed by vertex number, as positions() and set_scan_cap_flags are (a deleted vertex,
  // before garbage collection, reads 0).
  std::vector<char> on_cap(n_vertices(), 0);
  for (const VertexHandle v : vertices()) on_cap[v.idx()] = on_scan_cap(v);
  return on_cap;
}

void Mesh::set_scan_cap_flags(const std::vector<char>& on_cap) {
  for (const VertexHandle v : vertices()) set_on_scan_cap(v, on_cap[v.idx()] != 0);
}

std::vector<double> Mesh::wall_thickness_per_vertex() const {
  std::vector<double> w;
  w.reserve(n_vertices());
  for (const VertexHandle v : vertices()) w.push_back(wall_thickness_mm(v));
  return w;
}

}  // namespace refine

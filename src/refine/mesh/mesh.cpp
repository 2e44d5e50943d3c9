#include "refine/mesh/mesh.h"

#include <OpenMesh/Core/System/omstream.hh>
#include <limits>

#include "refine/core/errors.h"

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
  add_property(edge_status_, "refine:edge_status");
  add_property(held_back_, "refine:held_back");
  add_property(on_scan_cap_, "refine:on_scan_cap");
}

Mesh Mesh::from_soup(const TriangleSoup& soup, const std::string& source) {
  Mesh m;
  m.assign_soup(soup, source);
  return m;
}

void Mesh::assign_soup(const TriangleSoup& soup, const std::string& source) {
  Mesh& m = *this;
  m.clear();
  m.reserve(soup.positions.size(), soup.positions.size() + soup.triangles.size(),
            soup.triangles.size());
  for (const Vec3& p : soup.positions) {
    const VertexHandle v = m.add_vertex(p);
    m.reset_vertex_state(v);
    m.set_on_scan_cap(v, false);
  }
  for (std::size_t f = 0; f < soup.triangles.size(); ++f) {
    const Triangle& t = soup.triangles[f];
    const int n = static_cast<int>(soup.positions.size());
    for (int c : t)
      if (c < 0 || c >= n)
        throw InvalidInput(source + ": triangle " + std::to_string(f) + " has a bad index");
    if (!m.add_face(VertexHandle(t[0]), VertexHandle(t[1]), VertexHandle(t[2])).is_valid())
      throw InvalidInput(source + ": triangle " + std::to_string(f) +
                         " makes the mesh a non-manifold or inconsistently oriented");
  }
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
  wall_thickness_mm(v) = nan;
  edge_status(v) = EdgeStatus::NotDetected;
  set_held_back(v, false);
}

std::vector<double> Mesh::wall_thickness_per_vertex() const {
  std::vector<double> w;
  w.reserve(n_vertices());
  for (const VertexHandle v : vertices()) w.push_back(wall_thickness_mm(v));
  return w;
}

}  // namespace refine

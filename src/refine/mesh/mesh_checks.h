#pragma once
// Validity checks, kept apart from the operators that must preserve validity.
#include <string>

#include "refine/mesh/mesh.h"
#include "refine/volume/volume.h"

namespace refine {

// Throws InvalidInput naming `source` and the first failed check: finite coordinates, valid
// indices, no degenerate or duplicate triangles, every edge on at most two triangles, every
// vertex a single fan (2-manifold), consistent orientation.
void validate_mesh(const Mesh& mesh, const std::string& source);

// Drops vertices no triangle uses (renumbering the rest); returns how many were dropped.
int remove_unreferenced_vertices(Mesh& mesh);

// Throws InvalidInput unless every vertex lies inside the volume's sampled grid.
void check_mesh_inside_volume(const Mesh& mesh, const Volume& volume, const std::string& source);

// Number of triangles whose normal points against the reference normal of the same triangle
// (a "geometric error" in the paper's words). Sizes must match.
int count_inverted_triangles(const Mesh& mesh, const std::vector<Vec3>& reference_normals);

std::vector<Vec3> triangle_normals(const Mesh& mesh);

// Pairs of non-adjacent triangles that intersect (uniform-grid broad phase).
int count_self_intersections(const Mesh& mesh);

}  // namespace refine

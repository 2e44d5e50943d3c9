#pragma once
// Validity checks, kept apart from the operators that must preserve validity.
#include <string>
#include <utility>
#include <vector>

#include "refine/mesh/triangle_soup.h"
#include "refine/volume/volume.h"

namespace refine {

class Mesh;

// Throws InvalidInput naming `source` and the first failed check: finite coordinates, valid
// indices, no degenerate or duplicate triangles, every edge on at most two triangles, every
// vertex a single fan (2-manifold), consistent orientation.
void validate_mesh(const TriangleSoup& mesh, const std::string& source);
// The same checks on a half-edge mesh (after the operators, before writing).
void validate_mesh(const Mesh& mesh, const std::string& source);

// Drops vertices no triangle uses (renumbering the rest); returns how many were dropped.
int remove_unreferenced_vertices(TriangleSoup& mesh);

// Objects touching the scan's border have iso-surfaces half a voxel beyond the first voxel
// centre, and ED keeps a vertex in place whose search leaves the volume: so vertices outside
// the sampled grid are accepted. Throws InvalidInput when no vertex lies inside the grid (a
// mesh in the wrong place or coordinate system); returns how many lie more than
// `capture_mm` outside it.
int check_mesh_inside_volume(const std::vector<Vec3>& positions, const Volume& volume,
                             double capture_mm, const std::string& source);

std::vector<Vec3> triangle_normals(const Mesh& mesh);
// Area-weighted unit vertex normals (the mesh's orientation); zero where they cancel.
std::vector<Vec3> vertex_normals(const Mesh& mesh);
// The same with the vertices at `at` (one position per vertex) instead of where they are.
std::vector<Vec3> vertex_normals(const Mesh& mesh, const Vec3* at);
std::vector<Vec3> vertex_normals(const TriangleSoup& soup);
std::vector<Vec3> vertex_normals(const std::vector<Triangle>& triangles, const Vec3* at,
                                 std::size_t vertices);

// Triangles folded over: the normal points against the mean normal of the triangles that
// share its edges.
std::vector<char> folded_triangles(const Mesh& mesh, const std::vector<Vec3>& normals);
inline std::vector<char> folded_triangles(const Mesh& mesh) {
  return folded_triangles(mesh, triangle_normals(mesh));
}

// Geometric errors made by a vertex move (the paper's "inversion"): triangles that were not
// folded before (per `folded_before`) and whose normal now points against its normal before.
// Triangles already folded that a step unfolds are not errors. Sizes must match.
int count_inverted_triangles(const Mesh& mesh, const std::vector<Vec3>& normals_before,
                             const std::vector<char>& folded_before);

// Pairs of triangles that cross (see triangles_cross: pairs sharing an edge never count;
// pairs sharing a vertex count when they meet beyond it), uniform-grid broad phase.
int count_self_intersections(const Mesh& mesh);
int count_self_intersections(const TriangleSoup& mesh);
// The crossing pairs themselves (lower triangle number first, in increasing order).
std::vector<std::pair<int, int>> crossing_pairs(const TriangleSoup& mesh);
// The crossing pairs with at least one triangle in `subset` (triangle numbers, no repeats), in
// the same order: the subset in a grid, every triangle a query (one box test for those
// outside the subset's box).
std::vector<std::pair<int, int>> crossing_pairs_involving(const TriangleSoup& mesh,
                                                          const std::vector<int>& subset);
// How many more pairs cross in `after` than in `before` (negative: fewer), counted only where
// they differ: a triangle whose three corners (as points) are found in the other mesh too, as
// many times, is the same triangle there, and pairs of such triangles cross in both or in
// neither. Meshes related by any local change (RM, the angle repair) compare at the cost of
// the change. Not for steps that merge coincident vertices: triangles_cross reads shared
// vertex numbers, which such a step changes without moving a corner.
int crossings_added(const TriangleSoup& before, const TriangleSoup& after);

}  // namespace refine

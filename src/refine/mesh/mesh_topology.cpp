// The topology measures on the half-edge mesh: the soup's, on its triangles (a linear
// union-find, or a sort of the edges for the summary; both far below one operator step).
#include "refine/mesh/mesh.h"
#include "refine/mesh/topology.h"

namespace refine {

std::vector<int> vertex_components(const Mesh& mesh, int* count) {
  return vertex_components(mesh.to_soup(), count);
}

TopologySummary summarize_topology(const Mesh& mesh) {
  return summarize_topology(mesh.to_soup());
}

}  // namespace refine

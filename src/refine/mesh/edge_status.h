#pragma once
// What the last edge detection (ED) did with a vertex; a per-vertex property of the mesh.
#include <cstdint>

namespace refine {

// Found and Crowded move a vertex onto the edge; the others leave it at the best position the
// search could justify (its start, or the coarse maximum).
enum class EdgeStatus : std::uint8_t {
  Found,
  Crowded,       // found next to another edge (thin wall): localised again at one voxel length
  Flat,          // no grey-value gradient at the start: left where it was
  Outside,       // the start or the search left the volume, or a cap where the scan ends:
                 // left where it was
  Unbracketed,   // no gradient maximum inside the final window: kept at the coarse maximum
  CaptureLimit,  // the edge lies beyond D along the line: moved to D towards it, no further
  ThinWall,      // a thin wall's two edges fitted together (wall_fit.h): on its own fitted edge
  NotDetected,   // no ED has run since the vertex was made (the input's, a split's)
};

// The statuses that put a vertex on an edge.
inline bool on_an_edge(EdgeStatus s) {
  return s == EdgeStatus::Found || s == EdgeStatus::Crowded || s == EdgeStatus::ThinWall;
}

}  // namespace refine

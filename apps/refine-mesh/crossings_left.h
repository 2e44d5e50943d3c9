#pragma once
// After the protocol: the crossing pairs the input brought and no step removed (sheets the
// repair split apart a tenth of an edge apart, folds no move undoes). The mesh has changed
// since the input's excision was tried (crossing_excision.h), and a cut that was refused then
// often goes through now (ch2's decimated surface: 1 pair left, 32 triangles cut, 0 after).
#include <optional>

#include "refine/protocol/protocol.h"
#include "refine/volume/volume.h"
#include "run_config.h"

namespace refine {

struct CrossingsLeft {
  int after_protocol = 0;     // crossing triangle pairs of the protocol's result
  int excised_triangles = 0;  // cut out around them (0: no cut was taken)
  int after = 0;              // of the mesh written
};

// Cuts out the crossing pairs of `result.mesh` with the triangles around them, fills the holes
// again and runs the protocol once more on that mesh. Returns its result when it crosses
// itself less than `left.after` (then `left` is updated); nullopt when the cut is refused or
// gains nothing.
std::optional<ProtocolResult> excise_crossings_left(const ProtocolResult& result,
                                                    CrossingsLeft& left, const RunConfig& config,
                                                    const Volume& volume,
                                                    const ScaleSpaceEdgeDetector& detector,
                                                    const ProtocolParams& params,
                                                    const RowCallback& on_row);

}  // namespace refine

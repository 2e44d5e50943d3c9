#pragma once
// After the protocol: the holes the repair could not close on the input, where no patch fitted
// (the rim folded over the hole, thin handles around it). By then the rim lies on the edge and
// thin handles next to it may be cut (handle_cut.h), and the same fill often goes through
// (ch2's decimated flying-edges surface: its last hole, 18 edges round, closes on the refined
// mesh after it stayed open on the input).
#include <optional>

#include "refine/protocol/protocol.h"
#include "refine/volume/volume.h"
#include "run_config.h"

namespace refine {

struct HolesLeft {
  int after_protocol = 0;  // boundary loops of the protocol's result
  int filled = 0;          // of them, filled between the runs (0: no second run was kept)
  int after = 0;           // boundary loops of the mesh written
};

// Fills the holes of `result.mesh` (hole_filling.h) and runs the protocol once more on that
// mesh (second_run.h). Returns the record of both runs when the second run's mesh has fewer
// holes, crosses itself no more than `crossings` and reaches the target if the first did (then
// `left.filled` and `left.after` are updated); nullopt when no hole could be filled or the second
// run gains nothing. `left.after_protocol` is set either way.
std::optional<ProtocolResult> fill_holes_left(const ProtocolResult& result, int crossings,
                                              HolesLeft& left, const RunConfig& config,
                                              const Volume& volume,
                                              const ScaleSpaceEdgeDetector& detector,
                                              const ProtocolParams& params,
                                              const RowCallback& on_row);

}  // namespace refine

#pragma once
// The protocol once more, on a mesh made from a first run's result where the first run left
// something a whole-mesh step can mend only between runs: crossing pairs cut out
// (crossings_left.h) or holes filled again (holes_left.h).
#include "refine/protocol/protocol.h"

namespace refine {

// Runs the protocol on `changed` with the cycles `first` left, at least `min_cycles` (and at
// most --max-cycles), after giving the
// vertices `first.mesh` and `changed` have in common (by position) their ED state: status,
// where the ED put them, travel since, so that the second run's first ED starts them at the
// scale of their motion. Returns one record of both runs: the input's figures, every row, the
// time of both, the second run's mesh and stop reason.
ProtocolResult run_again(const ProtocolResult& first, Mesh& changed,
                         const ScaleSpaceEdgeDetector& detector, const ProtocolParams& params,
                         const RowCallback& on_row, int min_cycles = 1);

}  // namespace refine

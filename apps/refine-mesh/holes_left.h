#pragma once
// After the protocol: the holes the repair could not close on the input, where no patch fitted
// (the rim folded over the hole, thin handles around it). By then the rim lies on the edge and
// thin handles next to it may be cut (handle_cut.h), and the same fill often goes through
// (ch2's decimated flying-edges surface: its last hole, 18 edges round, closes on the refined
// mesh after it stayed open on the input).
#include <optional>
#include <string>

#include "crossings_left.h"
#include "refine/mesh/hole_filling.h"
#include "refine/mesh/mesh.h"
#include "refine/protocol/protocol.h"
#include "refine/volume/volume.h"
#include "run_config.h"

namespace refine {

struct HolesLeft {
  bool tried = false;      // not with --strict, --keep-holes or --steps
  int after_protocol = 0;  // boundary loops of the protocol's result
  int filled = 0;          // of them, filled between the runs (0: no second run was kept)
  int after = 0;           // boundary loops of the mesh written
};

struct HolesClosed {
  int open_before = 0;      // boundary loops
  int handles_cut = 0;      // within two rings of the holes no patch fitted at first
  bool cuts_tried = false;  // holes were left open, and --cut-handles allowed cuts
  HoleFillStats fill;       // filled, capped, widened, left_open: over both fills
};

// The holes of `mesh` filled (hole_filling.h; the caps flagged on `mesh` stay caps and are not
// widened over); where holes get no patch, the handle loops within two rings of the boundary
// are cut (as --cut-handles allows: `params`) and those holes filled again (the cuts are kept
// only if that fills one). The closed mesh (named `name` in its checks), its handles_cut
// counter `mesh`'s plus these, when a hole was filled, the genus is `mesh`'s less the cuts,
// the components are the same and it crosses itself no more than `mesh` (`crossings` pairs,
// counted already); else nullopt.
std::optional<Mesh> close_holes(const Mesh& mesh, int crossings, const Volume& volume,
                                double capture_mm, const ProtocolParams& params,
                                const std::string& name, HolesClosed& stats);

// Fills the holes of `result.mesh` (hole_filling.h) and runs the protocol once more on that
// mesh (second_run.h), with the cycles the first run left but at least half of --max-cycles.
// Returns the record of both runs when the second run's mesh has fewer holes, crosses itself no
// more than `crossings.after` (the count of `result.mesh`) and reaches the target if the first did
// (then `crossings.after`, `left.filled` and `left.after` are updated); nullopt when no hole could
// be filled or the second run gains nothing. `left.after_protocol` is set either way.
std::optional<ProtocolResult> fill_holes_left(const ProtocolResult& result,
                                              CrossingsLeft& crossings, HolesLeft& left,
                                              const RunConfig& config, const Volume& volume,
                                              const ScaleSpaceEdgeDetector& detector,
                                              const ProtocolParams& params,
                                              const RowCallback& on_row);

}  // namespace refine

#pragma once
// After the protocol: the crossing pairs the input brought and no step removed (sheets the
// repair split apart a tenth of an edge apart, folds no move undoes). The mesh has changed
// since the input's excision was tried (crossing_excision.h), and a cut that was refused then
// often goes through now (ch2's decimated surface with --quality 0.8: 3 pairs left, 30
// triangles cut, 0 after).
#include <optional>
#include <string>

#include "refine/mesh/crossing_excision.h"
#include "refine/protocol/protocol.h"
#include "refine/volume/volume.h"
#include "run_config.h"

namespace refine {

// The cut itself, before the protocol (the input's) and after it: `mesh`'s crossing pairs cut
// out with the triangles around them and the holes filled (crossing_excision.h), scan-cap
// flags kept. The cut mesh (named `source` in its checks) when the cut was applied; `stats`
// either way. Handles the mesh crossed itself through may be cut where --cut-handles allows
// cuts at all; the cut mesh counts them (Mesh::handles_cut).
std::optional<Mesh> cut_out_crossings(const Mesh& mesh, const RunConfig& config,
                                      const Volume& volume, const std::string& source,
                                      ExcisionStats& stats);

// For the log: "; N thin handle(s) ... cut" where the cut took any, else empty.
std::string handles_cut_text(const ExcisionStats& x);

struct CrossingsLeft {
  int after_protocol = 0;     // crossing triangle pairs of the protocol's result
  int excised_triangles = 0;  // cut out around them (0: no cut was taken)
  int after = 0;              // of the mesh written
};

// Cuts out the crossing pairs of `result.mesh` with the triangles around them, fills the holes
// again and runs the protocol once more on that mesh, with the cycles the first run left.
// Returns one record of both runs (the input's figures, all rows, the time of both, the second
// run's mesh) when the second crosses itself less than `left.after` and reaches the target if
// the first did (then `left` is updated); nullopt when the cut is refused or gains nothing.
// The vertices the cut keeps keep their ED state (status, where the ED put them, travel
// since): the second run's first ED starts them at the scale of their motion.
std::optional<ProtocolResult> excise_crossings_left(const ProtocolResult& result,
                                                    CrossingsLeft& left, const RunConfig& config,
                                                    const Volume& volume,
                                                    const ScaleSpaceEdgeDetector& detector,
                                                    const ProtocolParams& params,
                                                    const RowCallback& on_row);

}  // namespace refine

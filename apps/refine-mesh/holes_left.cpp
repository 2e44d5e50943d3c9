#include "holes_left.h"

#include <algorithm>
#include <string>

#include "refine/core/log.h"
#include "refine/mesh/hole_filling.h"
#include "refine/mesh/mesh.h"
#include "refine/mesh/mesh_checks.h"
#include "refine/mesh/position_set.h"
#include "refine/mesh/topology.h"
#include "refine/mesh/triangle_index.h"
#include "refine/ops/handle_cut.h"
#include "refine/ops/remesh.h"
#include "second_run.h"

namespace refine {
std::optional<Mesh> close_holes(const Mesh& mesh, int crossings, const Volume& volume,
                                double capture_mm, const ProtocolParams& params,
                                const std::string& name, HolesClosed& stats) {
  stats = {};
  if (std::none_of(mesh.halfedges_begin(), mesh.halfedges_end(),
                   [&](const HalfedgeHandle h) { return mesh.is_boundary(h); }))
    return std::nullopt;
  TriangleSoup soup = mesh.to_soup();
  stats.open_before = static_cast<int>(boundary_loops(soup).size());
  // The caps made before stay caps, and a widened hole may not take them in.
  PositionSet caps(soup.positions, mesh.scan_cap_flags());
  HoleFillParams hp{&volume, capture_mm, [&caps](const Vec3& p) { return caps.contains(p); }};
  stats.fill = fill_holes(soup, hp);
  // The caps made now stay caps too (a second fill may renumber the vertices).
  auto remember_caps = [&caps](const TriangleSoup& filled, const HoleFillStats& f) {
    for (const int v : f.cap_vertices) caps.insert(filled.positions[v]);
  };
  remember_caps(soup, stats.fill);
  // A filled soup as the mesh to return: its caps flagged, its cuts counted; nullopt unless the
  // genus is `mesh`'s less the cuts (filling keeps it), the components are the same and it
  // crosses itself no more.
  const TopologySummary before = summarize_topology(mesh);
  auto closed_from = [&](const TriangleSoup& filled, int cuts) -> std::optional<Mesh> {
    const TopologySummary after = summarize_topology(filled);
    if (after.genus != before.genus - cuts || after.components != before.components)
      return std::nullopt;
    Mesh m = Mesh::from_soup(filled, name);
    m.set_scan_cap_flags(caps.flags(m.positions()));
    m.add_handles_cut(mesh.handles_cut() + cuts);
    if (count_self_intersections(m) > crossings) return std::nullopt;
    return m;
  };
  // Where holes get no patch, handles within two rings of them may be what blocks their bands'
  // widening (ch2's decimated surface): those are cut as --cut-handles allows, and the holes
  // still open filled again; the cuts are taken only if that fills one.
  std::optional<Mesh> first;  // what the first fill closed, when it closed something sound
  if (stats.fill.filled > 0) first = closed_from(soup, 0);
  if (stats.fill.left_open > 0 && (stats.fill.filled == 0 || first) && params.may_cut_handles()) {
    stats.cuts_tried = true;
    Mesh cut = first ? *first : mesh;
    const double limit = params.max_handle_perimeter_mm > 0
                             ? params.max_handle_perimeter_mm
                             : kHandleCutEdges * mean_edge_length(cut);
    const std::vector<char> near = vertices_near_boundary(cut, 2);
    TriangleIndex index(cut.positions(), cut.triangles());
    const int cuts = cut_thin_handles(cut, limit, &index, &near).cut;
    if (cuts > 0) {
      cut.garbage_collection();
      TriangleSoup cut_soup = cut.to_soup();
      const HoleFillStats again = fill_holes(cut_soup, hp);
      if (again.filled > 0) {
        remember_caps(cut_soup, again);
        if (std::optional<Mesh> closed = closed_from(cut_soup, cuts)) {
          stats.handles_cut = cuts;
          stats.fill.filled += again.filled;
          stats.fill.capped += again.capped;
          stats.fill.widened += again.widened;
          stats.fill.left_open = again.left_open;
          return closed;
        }
      }
    }
  }
  // Without cuts: what the first fill closed, if anything.
  return first;
}

std::optional<ProtocolResult> fill_holes_left(const ProtocolResult& result,
                                              CrossingsLeft& crossings, HolesLeft& left,
                                              const RunConfig& config, const Volume& volume,
                                              const ScaleSpaceEdgeDetector& detector,
                                              const ProtocolParams& params,
                                              const RowCallback& on_row) {
  auto log = logger();
  left.tried = true;
  HolesClosed closing;
  std::optional<Mesh> closed =
      close_holes(result.mesh, crossings.after, volume, capture_distance_mm(config, volume), params,
                  "refined mesh with its holes filled", closing);
  const int open = closing.open_before;
  left.after_protocol = left.after = open;
  if (!closed) {
    if (open > 0)
      log->info("{} hole(s) left open after the protocol; no patch closes one now{}", open,
                closing.cuts_tried ? " (nor with the thin handles next to them cut)" : "");
    return std::nullopt;
  }
  const HoleFillStats& filled = closing.fill;
  if (closing.handles_cut > 0)
    log->warn("{} thin handle(s) within two rings of the holes cut so that a patch fits",
              closing.handles_cut);
  Mesh& mesh = *closed;
  log->warn(
      "{} hole(s) left open after the protocol; {} filled now ({} widened first, {} capped "
      "at the scan's border); the protocol runs again on that mesh",
      open, filled.filled, filled.widened, filled.capped);
  // A mesh with a hole newly closed has to settle again (remeshing: a few cycles, a plateau's
  // patience, then cycles that cut the thin handles), whatever the first run left of
  // --max-cycles: half of them at least (ch2's flying edges reached 20 degrees in the tenth of a
  // second run that was given 9).
  ProtocolResult again =
      run_again(result, mesh, detector, params, on_row, (params.max_cycles + 1) / 2);
  const int holes_now = static_cast<int>(boundary_loops(again.mesh.to_soup()).size());
  const int crossings_now = count_self_intersections(again.mesh);
  if (holes_now >= open || crossings_now > crossings.after ||
      (result.target_reached && !again.target_reached)) {
    log->info(
        "the protocol's second run leaves {} hole(s) and {} crossing pairs{}; the first run's "
        "mesh is kept",
        holes_now, crossings_now,
        result.target_reached && !again.target_reached ? " and misses the target" : "");
    return std::nullopt;
  }
  crossings.after = crossings_now;
  left.filled = open - holes_now;
  left.after = holes_now;
  again.stop_reason = "after filling " + std::to_string(open - holes_now) +
                      " hole(s) a first run left open: " + again.stop_reason;
  return again;
}

}  // namespace refine

#include "refine/protocol/mesh_from_scan.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "refine/core/errors.h"
#include "refine/core/log.h"
#include "refine/mesh/isosurface.h"
#include "refine/mesh/mesh.h"
#include "refine/mesh/mesh_checks.h"
#include "refine/mesh/untangle.h"
#include "refine/ops/edge_swap.h"
#include "refine/ops/remesh.h"
#include "refine/ops/smoothing.h"

namespace refine {

namespace {

// The first coarsening pass makes most of the collapses (1.24M -> 259k vertices on the 512^3
// bench), each moving a vertex by a fraction of a voxel: where the iso-surface's sheets lie
// apart, none of them would cross. It runs without the checks per collapse (8 of its 12.7 s
// there) and its result is counted once. Where sheets lie a voxel apart some cross (ch2's
// head: 23 pairs); those are untangled (untangle.h: their corners step toward their rings'
// centroids, by at most a target edge and the first ED's region of capture), and if any are
// left the pass is made again from the iso-surface with the checks. (A second try
// with checks only near the first try's crossings crossed 24 mm away: the collapses run in
// the iso-surface's scan order, and a change carries along it. The second pass's longer
// collapses crossed on the bench: it is always checked.)
void coarsen_first(Mesh& m, const TriangleSoup& surface, const std::string& name,
                   const RemeshParams& rp, const ScanMeshParams& params, ScanMeshStats& s) {
  RemeshParams unchecked = rp;
  unchecked.prevent_crossings = false;
  remesh_resolution(m, unchecked);
  auto crossing = crossing_pairs(m.to_soup());
  if (crossing.empty()) return;
  s.first_pass_crossings = static_cast<int>(crossing.size());
  UntangleStats u;
  u.before = u.after = s.first_pass_crossings;
  if (params.untangle_first_pass)
    u = untangle(
        m,
        params.capture_mm > 0 ? std::min(params.capture_mm, rp.target_edge_mm) : rp.target_edge_mm,
        params.threads, std::move(crossing));
  s.first_pass_crossings_left = u.after;
  s.first_pass_checked = u.after > 0;
  logger()->debug(
      "coarsening pass 1 without crossing checks: {} pairs of triangles cross; {} after "
      "untangling ({} vertices moved){}",
      u.before, u.after, u.moved_vertices, u.after > 0 ? ": made again with the checks" : "");
  if (u.after == 0) return;
  m.assign_soup(surface, name);
  remesh_resolution(m, rp);
  s.first_pass_crossings_left = count_self_intersections(m);  // local checks: not all pairs
}

}  // namespace

Mesh mesh_from_threshold(const Volume& field, const ScanMeshParams& params, ScanMeshStats* stats) {
  if (!(params.target_edge_mm > 0))
    throw InvalidParameter("the initial mesh needs a target edge length > 0");
  auto secs = [](auto a, auto b) { return std::chrono::duration<double>(b - a).count(); };
  auto log = logger();
  const auto start = std::chrono::steady_clock::now();
  InsideMask mask = threshold_mask(field, params.threshold, params.inside_below);
  if (mask.count_inside() == 0)
    throw InvalidInput("no voxel lies on the inside of threshold " +
                       std::to_string(params.threshold));
  ScanMeshStats s;
  TopologyControlParams tp = params.topology;
  tp.threads = params.threads;
  s.topology = control_topology(mask, tp);
  if (mask.count_inside() == 0)
    throw InvalidInput("nothing is left inside threshold " + std::to_string(params.threshold) +
                       " after the opening of " + std::to_string(tp.open_mm) + " mm");
  const auto masked = std::chrono::steady_clock::now();
  s.topology_seconds = secs(start, masked);
  log->debug("inside-mask and topology control: {:.2f} s", s.topology_seconds);
  TriangleSoup surface = isosurface(field, params.threshold, params.inside_below, mask);
  s.isosurface_vertices = static_cast<int>(surface.positions.size());
  if (!params.keep_all_components) s.components_dropped = keep_largest_component(surface);
  const std::string name = "the iso-surface at " + std::to_string(params.threshold);
  Mesh m = Mesh::from_soup(surface, name);
  const auto extracted = std::chrono::steady_clock::now();
  s.isosurface_seconds = secs(masked, extracted);
  log->debug("iso-surface: {} vertices, {:.2f} s", s.isosurface_vertices, s.isosurface_seconds);
  // The iso-surface has edges of a fraction of a voxel: collapse towards the target, with
  // swaps and tangential smoothing between passes so that collapses keep finding room,
  // until the vertex count settles (2 % per pass) or 20 passes.
  RemeshParams rp;
  rp.target_edge_mm = params.target_edge_mm;
  SmoothingParams sp;
  sp.kind = SmoothingKind::Tangential;
  sp.threads = params.threads;
  for (int pass = 0; pass < 20; ++pass) {
    const int before = static_cast<int>(m.n_vertices());
    const auto t0 = std::chrono::steady_clock::now();
    if (pass == 0) {
      coarsen_first(m, surface, name, rp, params, s);
    } else {
      remesh_resolution(m, rp);
    }
    const auto t1 = std::chrono::steady_clock::now();
    swap_edges(m);
    const auto t2 = std::chrono::steady_clock::now();
    for (int k = 0; k < 3; ++k) smooth(m, sp);
    const auto t3 = std::chrono::steady_clock::now();
    log->debug("coarsening pass {}: {} -> {} vertices (RM {:.2f} s, ES {:.2f} s, 3 S_T {:.2f} s)",
               pass + 1, before, m.n_vertices(), secs(t0, t1), secs(t1, t2), secs(t2, t3));
    ++s.coarsening_passes;
    if (std::abs(static_cast<int>(m.n_vertices()) - before) <= 0.02 * before) break;
  }
  s.coarsening_seconds = secs(extracted, std::chrono::steady_clock::now());
  if (stats) *stats = s;
  return m;
}

// One byte per voxel: the indicator of a whole-body label map would be 2 GB as float.
Volume label_indicator(const Volume& labels, double label) {
  std::vector<std::uint8_t> inside(labels.voxel_count());
  for (std::size_t i = 0; i < inside.size(); ++i)
    inside[i] = std::abs(labels.value(i) - label) < 0.5 ? 1 : 0;
  return Volume(labels.size(), labels.spacing(), labels.origin(), labels.direction(),
                std::move(inside));
}

}  // namespace refine

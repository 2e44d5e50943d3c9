#include "refine/protocol/mesh_from_scan.h"

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "refine/core/errors.h"
#include "refine/core/log.h"
#include "refine/mesh/isosurface.h"
#include "refine/mesh/mesh.h"
#include "refine/ops/edge_swap.h"
#include "refine/ops/remesh.h"
#include "refine/ops/smoothing.h"

namespace refine {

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
  Mesh m = Mesh::from_soup(surface, "the iso-surface at " + std::to_string(params.threshold));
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
    remesh_resolution(m, rp);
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

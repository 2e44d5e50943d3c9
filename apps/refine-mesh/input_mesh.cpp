#include "input_mesh.h"

#include <spdlog/fmt/fmt.h>

#include <algorithm>
#include <chrono>

#include "crossings_left.h"
#include "refine/core/errors.h"
#include "refine/core/log.h"
#include "refine/mesh/hole_zipping.h"
#include "refine/mesh/mesh_checks.h"
#include "refine/mesh/mesh_io.h"
#include "refine/mesh/untangle.h"
#include "refine/ops/remesh.h"
#include "refine/protocol/mesh_from_scan.h"
#include "refine/volume/volume_io.h"

namespace refine {
namespace {

void log_topology_control(const std::string& name, const ScanMeshStats& stats) {
  const TopologyControlStats& t = stats.topology;
  auto describe = [](const MaskTopology& m) {
    return std::to_string(m.surfaces) + " surfaces (" + std::to_string(m.objects) + " objects, " +
           std::to_string(m.cavities) + " cavities), genus " + std::to_string(m.genus);
  };
  auto log = logger();
  log->info("{}: inside-mask {}", name, describe(t.before));
  log->info(
      "{}: after topology control ({} cavities filled: {} voxels; closing changed {}, "
      "opening {} voxels; {:.1f} s): {}",
      name, t.filled.cavities, t.filled.voxels, t.closed_voxels, t.opened_voxels,
      stats.topology_seconds, describe(t.after));
}

// What untangling left: cut out and filled again (crossing_excision.h).
void excise(InputMesh& in, const RunConfig& c, const Volume& volume) {
  ExcisionStats x;
  std::optional<Mesh> cut = cut_out_crossings(in.mesh, c, volume, c.mesh_path, x);
  if (!cut) {
    logger()->info(
        "{}: cutting out the {} crossing pairs left and filling the holes again would not "
        "cross less, or would change the topology or leave a new hole; the mesh stays as "
        "untangled",
        c.mesh_path, x.before);
    return;
  }
  in.mesh = std::move(*cut);
  in.self_intersections = x.after;
  in.excised_triangles = x.removed_triangles;
  in.handles_cut_with_crossings = x.handles_cut;
  in.repair.holes.left_open = x.open_loops;
  in.beyond_capture = check_mesh_inside_volume(in.mesh.positions(), volume,
                                               capture_distance_mm(c, volume), c.mesh_path);
  logger()->warn(
      "{}: {} crossing pairs left after untangling; {} after cutting out {} triangles around "
      "them and filling the holes with {} ({} holes open, {} of them grown by the cut{})",
      c.mesh_path, x.before, x.after, x.removed_triangles, x.added_triangles, x.open_loops,
      x.holes_grown, handles_cut_text(x));
}

// The holes the repair (and the excision) left open: their slits zipped, the rest filled again
// (hole_zipping.h).
void zip_holes_left_open(InputMesh& in, const RunConfig& c, const Volume& volume) {
  // Most meshes are closed by now: a look at the half-edge mesh, not a soup of 5M triangles.
  const auto vertices = in.mesh.vertices();
  if (std::none_of(vertices.begin(), vertices.end(),
                   [&](VertexHandle v) { return in.mesh.is_boundary(v); }))
    return;
  TriangleSoup soup = in.mesh.to_soup();
  std::vector<char> on_cap = in.mesh.scan_cap_flags();
  const std::optional<OpenHoleZipStats> z = zip_open_holes(
      soup, on_cap, {&volume, capture_distance_mm(c, volume), {}}, in.self_intersections);
  if (!z) return;
  const int handles_cut = in.mesh.handles_cut();
  in.mesh.assign_soup(soup, c.mesh_path);
  in.mesh.add_handles_cut(handles_cut);
  in.mesh.set_scan_cap_flags(on_cap);
  in.zipped = z->zipped;
  HoleFillStats& holes = in.repair.holes;
  holes.filled += z->filled.filled;
  holes.capped += z->filled.capped;
  holes.added_vertices += z->filled.added_vertices;
  holes.added_triangles += z->filled.added_triangles;
  holes.widened += z->filled.widened;
  holes.replaced_triangles += z->filled.replaced_triangles;
  holes.dropped_vertices += z->filled.dropped_vertices;
  holes.left_open = z->loops_after;
  holes.cap_vertices.clear();  // numbered as before the zips; the mesh carries the flags
  in.self_intersections = z->crossings_after;
  in.repair.reversed_components += z->reversed_components;
  in.beyond_capture = check_mesh_inside_volume(in.mesh.positions(), volume,
                                               capture_distance_mm(c, volume), c.mesh_path);
  logger()->warn(
      "{}: {} holes were left open; {} pairs of their rim vertices welded to zip slits ({} "
      "boundary edges closed; {} welds refused that would cross), then {} filled: {} open",
      c.mesh_path, z->loops_before, z->zipped.welds, z->zipped.closed_edges,
      z->zipped.refused_crossing, z->filled.filled, z->loops_after);
}

}  // namespace

InputMesh load_input_mesh(const RunConfig& c, const Volume& volume) {
  auto log = logger();
  InputMesh in;
  if (!c.mesh_path.empty()) {
    in.name = c.mesh_path;
    // Seconds per stage, for --verbose: on a 200k-vertex mesh these checks take seconds.
    std::string stage_seconds;
    auto lap = [&stage_seconds, t = std::chrono::steady_clock::now()](const char* stage) mutable {
      const auto now = std::chrono::steady_clock::now();
      stage_seconds += fmt::format("{}{} {:.2f}", stage_seconds.empty() ? "" : ", ", stage,
                                   std::chrono::duration<double>(now - t).count());
      t = now;
    };
    std::optional<CoordinateSpace> tag;
    // As read, a file may not be a manifold; the repair (or --strict's check) makes sure it
    // is before the half-edge mesh is built.
    TriangleSoup soup = read_mesh(c.mesh_path, &tag);
    const CoordinateSpace space = c.mesh_space.value_or(tag.value_or(CoordinateSpace::LPS));
    if (c.mesh_space && tag && *tag != *c.mesh_space)
      log->warn("{}: tagged SPACE={} but read as {} (--mesh-space)", c.mesh_path, space_name(*tag),
                space_name(space));
    lap("read");
    convert_space(soup.positions, space, CoordinateSpace::LPS);
    if (space != CoordinateSpace::LPS) log->info("{}: read as RAS, converted to LPS", c.mesh_path);
    if (c.strict) {
      if (const int dropped = remove_unreferenced_vertices(soup))
        log->warn("{}: ignored {} vertices that no triangle uses", c.mesh_path, dropped);
      validate_mesh(soup, c.mesh_path);
    } else {
      RepairParams rp;
      rp.min_component_triangles = c.min_component_triangles;
      rp.fill_holes = !c.keep_holes;
      rp.holes = {&volume, capture_distance_mm(c, volume), {}};
      in.repair = repair_mesh(soup, rp, c.mesh_path);
      if (in.repair.changed()) log->warn("{}: repaired: {}", c.mesh_path, in.repair.summary());
    }
    lap(c.strict ? "check" : "repair");
    in.beyond_capture = check_mesh_inside_volume(soup.positions, volume,
                                                 capture_distance_mm(c, volume), c.mesh_path);
    in.mesh.assign_soup(soup, c.mesh_path);
    for (int v : in.repair.holes.cap_vertices) in.mesh.set_on_scan_cap(VertexHandle(v), true);
    if (in.beyond_capture)
      log->warn("{}: {} vertices lie more than D outside the scan; they stay where they are",
                c.mesh_path, in.beyond_capture);
    lap("half-edge mesh");
    std::vector<std::pair<int, int>> crossing = crossing_pairs(in.mesh.to_soup());
    lap("crossings");
    in.input_self_intersections = in.self_intersections = in.after_untangling =
        static_cast<int>(crossing.size());
    if (in.self_intersections && !c.strict) {
      // The vertices of crossing triangles are off the surface already; at most D away, the
      // first ED still reaches the edge from there.
      const UntangleStats u =
          untangle(in.mesh, capture_distance_mm(c, volume), c.threads, std::move(crossing));
      in.self_intersections = in.after_untangling = u.after;
      in.untangled_vertices = u.moved_vertices;
      log->warn(
          "{}: {} pairs of triangles cross; {} after untangling ({} vertices moved, by at "
          "most D)",
          c.mesh_path, u.before, u.after, u.moved_vertices);
      lap("untangling");
      if (u.after > 0 && !c.keep_holes) {
        excise(in, c, volume);
        lap("excision");
      }
    }
    if (!c.strict && !c.keep_holes) {
      zip_holes_left_open(in, c, volume);
      lap("zipping");
    }
    if (in.self_intersections)
      log->warn("{}: {} pairs of triangles cross; every step is guarded not to add to them",
                c.mesh_path, in.self_intersections);
    // The mesh's own resolution, never an absolute constant.
    in.default_edge_mm = mean_edge_length(in.mesh);
    log->debug("{}: seconds: {}", c.mesh_path, stage_seconds);
    return in;
  }
  in.from_scan = true;
  // Two voxel lengths: fine enough for the surface's curvature on anatomy, coarse enough
  // that ED's windows of neighbouring vertices do not all overlap.
  in.default_edge_mm = 2 * volume.max_spacing();
  ScanMeshParams sp;
  sp.target_edge_mm = c.edge_length_mm > 0 ? c.edge_length_mm : in.default_edge_mm;
  sp.keep_all_components = c.init_all_components;
  sp.threads = c.threads;
  sp.capture_mm = capture_distance_mm(c, volume);
  sp.topology.fill_cavities = !c.init_keep_cavities;
  sp.topology.close_mm = c.init_close_mm;
  sp.topology.open_mm = c.init_open_mm;
  ScanMeshStats stats;
  if (c.init_threshold) {
    sp.threshold = *c.init_threshold;
    sp.inside_below = c.edge.polarity == Polarity::DarkInside;
    in.name = "threshold " + std::to_string(sp.threshold) + " of " + c.volume_path;
    try {
      in.mesh = mesh_from_threshold(volume, sp, &stats);
    } catch (const InvalidInput& e) {
      throw InvalidInput(c.volume_path + ": " + e.what());
    }
  } else {
    const Volume labels = read_volume(c.init_labels_path, c.volume_options);
    sp.threshold = 0.5;
    in.name = "label " + std::to_string(*c.init_label) + " of " + c.init_labels_path;
    try {
      in.mesh = mesh_from_threshold(label_indicator(labels, *c.init_label), sp, &stats);
    } catch (const InvalidInput&) {
      throw InvalidInput(c.init_labels_path + ": no voxel has label " +
                         std::to_string(*c.init_label));
    }
  }
  log_topology_control(in.name, stats);
  log->info(
      "{}: iso-surface of {} vertices{} in {:.1f} s, coarsened in {} passes ({:.1f} s) to {} "
      "vertices",
      in.name, stats.isosurface_vertices,
      stats.components_dropped
          ? " (" + std::to_string(stats.components_dropped) + " smaller components dropped)"
          : std::string(),
      stats.isosurface_seconds, stats.coarsening_passes, stats.coarsening_seconds,
      in.mesh.n_vertices());
  in.scan = stats;
  validate_mesh(in.mesh, in.name);  // by construction; a failure here is a bug
  return in;
}

}  // namespace refine

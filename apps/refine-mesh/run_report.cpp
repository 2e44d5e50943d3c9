#include "run_report.h"

#include <nlohmann/json.hpp>

#include "refine/core/sha256.h"
#include "refine/protocol/report.h"

namespace refine {
namespace {

using Json = nlohmann::ordered_json;

Json parameters(const RunConfig& c, const ResolvedOptions& resolved,
                const std::vector<double>& scales_mm) {
  Json out = Json::object();
  for (const Option& o : refine_mesh_options())
    std::visit([&](const auto& v) { out[o.report_key()] = v; }, reported_value(o, c, resolved));
  out["scales_mm"] = scales_mm;
  return out;
}

Json repair(const RepairStats& r, const HoleZipStats& zipped, bool ran) {
  return {{"ran", ran},
          {"merged_vertices", r.merged_vertices},
          {"collapsed_degenerate", r.collapsed_degenerate},
          {"dropped_repeated", r.dropped_repeated},
          {"dropped_duplicates", r.dropped_duplicates},
          {"split_vertices", r.split_vertices},
          {"flipped_triangles", r.flipped_triangles},
          {"reversed_components", r.reversed_components},
          {"dropped_components", r.dropped_components},
          {"dropped_component_triangles", r.dropped_component_triangles},
          {"dropped_unreferenced", r.dropped_unreferenced},
          {"holes_filled", r.holes.filled},
          {"holes_capped_at_scan_border", r.holes.capped},
          {"holes_left_open", r.holes.left_open},
          {"holes_widened", r.holes.widened},
          {"hole_band_triangles_replaced", r.holes.replaced_triangles},
          {"hole_band_vertices_dropped", r.holes.dropped_vertices},
          {"hole_vertices_added", r.holes.added_vertices},
          {"slit_welds", zipped.welds},
          {"slit_edges_closed", zipped.closed_edges}};
}

Json mask_topology(const MaskTopology& t) {
  return {{"surfaces", t.surfaces},
          {"objects", t.objects},
          {"cavities", t.cavities},
          {"genus", t.genus}};
}

// How the initial mesh was made from the scan (--init-*); null for a given MESH.
Json init_surface(const std::optional<ScanMeshStats>& s) {
  if (!s) return nullptr;
  const TopologyControlStats& t = s->topology;
  return {{"mask_before", mask_topology(t.before)},
          {"mask_after", mask_topology(t.after)},
          {"cavities_filled", t.filled.cavities},
          {"cavity_voxels", t.filled.voxels},
          {"closed_voxels", t.closed_voxels},
          {"opened_voxels", t.opened_voxels},
          {"isosurface_vertices", s->isosurface_vertices},
          {"components_dropped", s->components_dropped},
          {"coarsening_passes", s->coarsening_passes},
          {"seconds",
           {{"topology_control", s->topology_seconds},
            {"isosurface", s->isosurface_seconds},
            {"coarsening", s->coarsening_seconds}}}};
}

Json vec3(const Vec3& v) {
  return Json::array({v.x, v.y, v.z});
}

Json blur_estimate(const std::optional<BlurEstimate>& b) {
  if (!b) return nullptr;
  return {{"psf_sigma_mm", vec3(b->psf_sigma_mm)},
          {"standard_error_mm2", vec3(b->standard_error_mm2)},
          {"candidates", b->candidates},
          {"used", b->used},
          {"from_walls", b->from_walls},
          {"wall_profiles", b->wall_profiles},
          {"warning", b->warning.empty() ? Json(nullptr) : Json(b->warning)}};
}

}  // namespace

std::vector<std::pair<std::string, std::string>> report_parameters_text(
    const RunConfig& c, const ResolvedOptions& resolved, const std::vector<double>& scales_mm) {
  std::vector<std::pair<std::string, std::string>> out;
  const Json all = parameters(c, resolved, scales_mm);  // items() does not extend its life
  for (const auto& [key, value] : all.items())
    out.emplace_back(key, value.dump(-1, ' ', false, Json::error_handler_t::replace));
  return out;
}

void write_run_report(const RunConfig& c, const ResolvedOptions& resolved,
                      const std::vector<double>& scales_mm, const InputMesh& input,
                      const ProtocolResult& result, const CrossingsLeft& crossings,
                      const HolesLeft& holes, const std::optional<BlurEstimate>& blur,
                      const Vec3& psf_used_mm,
                      const std::vector<std::pair<std::string, double>>& timings) {
  std::vector<ReportInput> inputs;
  auto add_input = [&](const char* role, const std::string& path) {
    ReportInput in{role, path, 0, {}};
    in.sha256 = sha256_of_path(path, &in.bytes);
    inputs.push_back(in);
  };
  add_input("volume", c.volume_path);
  if (!c.mesh_path.empty()) add_input("mesh", c.mesh_path);
  if (!c.init_labels_path.empty()) add_input("labels", c.init_labels_path);
  write_report(
      c.report_path, result, parameters(c, resolved, scales_mm), timings, inputs,
      {{"repair", repair(input.repair, input.zipped, !c.strict && !input.from_scan)},
       {"self_intersections",
        {{"before", input.input_self_intersections},
         {"after_untangling", input.after_untangling},
         {"untangled_vertices", input.untangled_vertices},
         {"excised_triangles", input.excised_triangles},
         {"after_excision", input.self_intersections},
         {"after_protocol", crossings.after_protocol},
         {"excised_after_protocol", crossings.excised_triangles},
         {"after", crossings.after}}},
       {"topology_changes",
        {{"handles_cut", result.mesh.handles_cut()},
         {"handles_cut_before_protocol", input.handles_cut_with_crossings},
         {"holes_open_after_protocol", holes.tried ? Json(holes.after_protocol) : Json(nullptr)},
         {"holes_filled_after_protocol", holes.tried ? Json(holes.filled) : Json(nullptr)}}},
       {"vertices_beyond_capture", input.beyond_capture},
       {"init_surface", init_surface(input.scan)},
       {"psf_used_mm", vec3(psf_used_mm)},
       {"blur_estimate", blur_estimate(blur)}});
}

}  // namespace refine

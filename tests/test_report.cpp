// The JSON report as other programs read it: valid JSON whatever the numbers and paths are,
// and every number reading back to the double that was written.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "refine/protocol/report.h"
#include "test_support.h"

using namespace refine;
using namespace refine::testing;

TEST(Report, NumbersReadBackExactlyAndNonFiniteOnesAreNull) {
  const std::vector<double> values = {0.1,
                                      1e-7,
                                      1.0 / 3.0,
                                      0.80000000000000004,
                                      std::numeric_limits<double>::denorm_min(),
                                      std::numeric_limits<double>::max(),
                                      -2.5e-300};
  ProtocolResult result;
  for (double v : values) {
    StepRow row;
    row.operation = "ED";
    row.mean_q_area = v;
    row.inaccuracy_mm = std::nan("");
    row.max_move_mm = std::numeric_limits<double>::infinity();
    result.rows.push_back(row);
  }
  result.stop_reason = "a \"quoted\"\nreason\twith\x01 controls";
  const std::string dir = scratch_dir("report");
  const std::string path = dir + "/r.json";
  write_report(path, result, {{"volume", dir + "/odd \"name\\.nrrd"}, {"psf_mm", 1e-7}},
               {{"read_volume", 0.25}}, {{"volume", "v.nrrd", 12, std::string(64, 'a')}},
               {{"self_intersections", {{"before", 3}, {"after", 0}}}});
  const nlohmann::json r = nlohmann::json::parse(read_text(path));  // throws if not JSON
  ASSERT_EQ(r["steps"].size(), values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    EXPECT_EQ(r["steps"][i]["mean_q_area"].get<double>(), values[i]) << i;
    EXPECT_TRUE(r["steps"][i]["inaccuracy_mm"].is_null());
    EXPECT_TRUE(r["steps"][i]["max_move_mm"].is_null());
    EXPECT_TRUE(r["steps"][i].contains("edge_status"));
  }
  EXPECT_EQ(r["stop_reason"], result.stop_reason);
  EXPECT_EQ(r["parameters"]["volume"], dir + "/odd \"name\\.nrrd");
  EXPECT_EQ(r["parameters"]["psf_mm"].get<double>(), 1e-7);
  EXPECT_EQ(r["inputs"][0]["bytes"], 12);
  EXPECT_EQ(r["self_intersections"]["before"], 3);
  EXPECT_EQ(r["seconds"]["read_volume"].get<double>(), 0.25);
  for (const char* stage : {"edge_detection", "edge_swap", "smoothing", "remesh", "measure"})
    EXPECT_TRUE(r["seconds"].contains(stage)) << stage;
  EXPECT_EQ(r["quality_after"]["q_area_histogram"].size(), 10u);
}
